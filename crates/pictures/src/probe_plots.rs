//! Plots of a run's probes (`probes.csv`): one plot per kind, every probe of that kind a line.

use crate::plots::{draw_both, Series};
use springsph_io::OutputError;
use springsph_scenes::metrics::{ProbeKind, ProbeMetrics};
use std::path::{Path, PathBuf};

/// Writes `plots/probe_heights.png` (water heights, m) and `plots/probe_pressures.png`
/// (pressures, Pa), with `.svg` beside them, for the kinds the run has; returns the files.
pub fn plot_probes(probes: &ProbeMetrics, plots_dir: &Path) -> Result<Vec<PathBuf>, OutputError> {
    std::fs::create_dir_all(plots_dir).map_err(|e| OutputError::io(plots_dir, e))?;
    let mut written = Vec::new();
    for (stem, title, y_desc, wanted) in [
        (
            "probe_heights",
            "Water height at the gauges",
            "height above the floor (m)",
            true,
        ),
        (
            "probe_pressures",
            "Pressure at the sensors",
            "pressure (Pa)",
            false,
        ),
    ] {
        let series: Vec<Series> = probes
            .probes()
            .filter(|(_, kind)| matches!(kind, ProbeKind::Height { .. }) == wanted)
            .filter_map(|(name, _)| {
                Some(Series {
                    legend: name.to_string(),
                    points: probes.series(name)?,
                    markers: false,
                })
            })
            .collect();
        if series.iter().all(|s| s.points.is_empty()) {
            continue;
        }
        written.extend(draw_both(
            plots_dir,
            stem,
            title,
            ("time (s)", y_desc),
            &series,
        )?);
    }
    Ok(written)
}
