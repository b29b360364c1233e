//! `metrics.csv`: a header line of column names, then a line per output frame. Values are
//! written as Rust's shortest round-trip decimal, so reading them back gives the same `f64`.

use crate::error::OutputError;
use springsph_scenes::metrics::MetricsTable;
use std::path::Path;

/// The table as CSV text.
pub fn to_csv(table: &MetricsTable) -> String {
    let mut text = table.header().join(",");
    text.push('\n');
    for row in table.rows() {
        let cells: Vec<String> = row.iter().map(|v| format!("{v}")).collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    text
}

/// Parses CSV text written by [`to_csv`].
pub fn parse_csv(text: &str) -> Result<MetricsTable, String> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<String> = match lines.next() {
        Some(h) => h.split(',').map(|c| c.trim().to_string()).collect(),
        None => return Ok(MetricsTable::default()),
    };
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        let row = line
            .split(',')
            .map(|c| c.trim().parse::<f64>())
            .collect::<Result<Vec<f64>, _>>()
            .map_err(|e| format!("line {}: {e}", k + 2))?;
        if row.len() != header.len() {
            return Err(format!(
                "line {}: {} values for {} columns",
                k + 2,
                row.len(),
                header.len()
            ));
        }
        rows.push(row);
    }
    Ok(MetricsTable::new(header, rows))
}

/// Reads a `metrics.csv`.
pub fn read_csv(path: &Path) -> Result<MetricsTable, OutputError> {
    let text = std::fs::read_to_string(path).map_err(|e| OutputError::io(path, e))?;
    parse_csv(&text).map_err(|e| OutputError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_round_trips_bit_for_bit() {
        let mut table = MetricsTable::default();
        table.push(&[("time_s", 0.0), ("energy", 0.1 + 0.2)]);
        table.push(&[("time_s", 1.0 / 3.0), ("energy", f64::NAN)]);
        let back = parse_csv(&to_csv(&table)).unwrap();
        assert_eq!(back.header(), table.header());
        assert_eq!(back.rows()[0], table.rows()[0]);
        assert_eq!(back.rows()[1][0].to_bits(), (1.0f64 / 3.0).to_bits());
        assert!(back.rows()[1][1].is_nan());
        assert!(parse_csv("a,b\n1\n").is_err());
    }
}
