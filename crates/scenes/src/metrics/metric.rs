//! The one trait every metric implements, and the row of `metrics.csv` it adds to.

use crate::simulation::Simulation;
use serde::Serialize;

/// One output frame's metrics: `(column, value)` in column order.
pub type FrameRow = Vec<(&'static str, f64)>;

/// A measurement over a run: sampled at each output frame (its columns of `metrics.csv`),
/// optionally updated after every step, and reported once at the end (its fields of
/// `summary.json`). Its state is part of a checkpoint, so it is plain serde data.
pub trait Metric {
    /// What the metric reports at the end of the run.
    type Report: Serialize;

    /// At an output frame at `time`: adds this metric's columns to `row` and keeps what its
    /// report needs.
    fn at_frame(&mut self, sim: &Simulation, time: f64, row: &mut FrameRow);

    /// After every step of length `dt` (s).
    fn after_step(&mut self, _sim: &Simulation, _dt: f32) {}

    /// The report at the end of the run; `table` holds every frame's row (all metrics').
    fn report(&self, sim: &Simulation, table: &MetricsTable) -> Self::Report;
}

/// The per-frame metrics of a run so far: what `metrics.csv` holds, a row per output frame.
#[derive(Debug, Default, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct MetricsTable {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl MetricsTable {
    /// A table with these columns and rows (each row as long as the header).
    pub fn new(header: Vec<String>, rows: Vec<Vec<f64>>) -> Self {
        Self { header, rows }
    }
    /// Appends a row; the first row sets the columns.
    pub fn push(&mut self, row: &[(&str, f64)]) {
        if self.header.is_empty() {
            self.header = row.iter().map(|(k, _)| k.to_string()).collect();
        }
        self.rows.push(row.iter().map(|(_, v)| *v).collect());
    }
    /// The column names.
    pub fn header(&self) -> &[String] {
        &self.header
    }
    /// The rows, in frame order.
    pub fn rows(&self) -> &[Vec<f64>] {
        &self.rows
    }
    /// The values of column `name`, if there is one.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.header.iter().position(|h| h == name)?;
        Some(self.rows.iter().filter_map(|r| r.get(k).copied()).collect())
    }
}
