//! `dam-break`: the surge front against Koshizuka & Oka 1996 and Martin & Moyce 1952.

use super::metric::{FrameRow, Metric, MetricsTable};
use crate::experiments::front_rms_error;
use crate::simulation::Simulation;
use serde::{Deserialize, Serialize};

/// The front's track over the output frames.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DamBreakMetrics {
    fronts: Vec<[f64; 2]>,
}

/// The front against the experiments (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DamBreakReport {
    /// `[T, Z]` per output frame: `T = t √(2g/L)`, `Z = (x_max + d/2 − x_wall)/L`.
    pub front_positions: Vec<[f64; 2]>,
    /// RMS of the relative error `(Z_sim − Z_exp)/Z_exp` over both experiments' points inside
    /// the simulated range, the simulated curve linearly interpolated.
    pub front_rms_error: f64,
    /// The same against Koshizuka & Oka alone.
    pub front_rms_error_ko: f64,
    /// The same against Martin & Moyce alone.
    pub front_rms_error_mm: f64,
    /// Points compared: both, KO, MM.
    pub front_points_compared: [usize; 3],
    /// The column width L (m).
    pub column_width_m: f32,
}

/// `(T, Z)` of the surge front: largest x plus half a spacing, from the left wall, over L.
fn front(sim: &Simulation, time: f64) -> [f64; 2] {
    let s = sim.setup();
    let l = f64::from(s.water_width);
    let max_x = sim
        .fluid()
        .state()
        .positions()
        .iter()
        .map(|p| p.x)
        .fold(f32::NEG_INFINITY, f32::max);
    let z = (f64::from(max_x) + 0.5 * f64::from(s.fluid_spacing) - f64::from(s.tank_min.x)) / l;
    [time * (2.0 * s.gravity / l).sqrt(), z]
}

impl Metric for DamBreakMetrics {
    type Report = DamBreakReport;

    fn at_frame(&mut self, sim: &Simulation, time: f64, row: &mut FrameRow) {
        let f = front(sim, time);
        self.fronts.push(f);
        row.extend([("front_t", f[0]), ("front_z", f[1])]);
    }

    fn report(&self, sim: &Simulation, _table: &MetricsTable) -> DamBreakReport {
        let (all, n_all) = front_rms_error(&self.fronts, None);
        let (ko, n_ko) = front_rms_error(&self.fronts, Some("KO"));
        let (mm, n_mm) = front_rms_error(&self.fronts, Some("MM"));
        DamBreakReport {
            front_positions: self.fronts.clone(),
            front_rms_error: all,
            front_rms_error_ko: ko,
            front_rms_error_mm: mm,
            front_points_compared: [n_all, n_ko, n_mm],
            column_width_m: sim.setup().water_width,
        }
    }
}
