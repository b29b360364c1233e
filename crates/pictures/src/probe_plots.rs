//! Plots of a run's probes (`probes.csv`): one plot per kind, every probe of that kind a line,
//! and the `lobovsky` sensor over the experiment's band.

use crate::plots::{draw_both, Series};
use springsph_io::OutputError;
use springsph_scenes::experiments;
use springsph_scenes::metrics::{LobovskyMetrics, ProbeKind, ProbeMetrics};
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

/// Writes `plots/lobovsky_pressure.png` (and `.svg`): the scene's wall sensor as
/// `p/(ρ0 g H)` against `t √(g/H)`, over the experiment's 2.5 %, median and 97.5 % curves
/// (Lobovsky et al. 2014).
pub fn plot_lobovsky(
    lobovsky: &LobovskyMetrics,
    probes: &ProbeMetrics,
    plots_dir: &Path,
) -> Result<Vec<PathBuf>, OutputError> {
    std::fs::create_dir_all(plots_dir).map_err(|e| OutputError::io(plots_dir, e))?;
    let band = experiments::lobovsky_sensor2();
    let end = lobovsky
        .p_star_curve(probes)
        .last()
        .map_or(f64::INFINITY, |p| p.0);
    let curve = |legend: &str, pick: fn(&experiments::PressureBand) -> f64| Series {
        legend: legend.to_string(),
        points: band
            .iter()
            .filter(|b| b.t_star <= end)
            .map(|b| (b.t_star, pick(b)))
            .collect(),
        markers: false,
    };
    let series = vec![
        curve("Lobovsky et al. 2014, 2.5 %", |b| b.p2_5),
        curve("median", |b| b.median),
        curve("97.5 %", |b| b.p97_5),
        Series {
            legend: "springsph".to_string(),
            points: lobovsky.p_star_curve(probes),
            markers: false,
        },
    ];
    Ok(draw_both(
        plots_dir,
        "lobovsky_pressure",
        "Dam break: pressure on the downstream wall, 15 mm up",
        ("t·√(g/H)", "p/(ρ0 g H)"),
        &series,
    )?
    .to_vec())
}
