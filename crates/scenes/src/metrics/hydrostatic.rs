//! `hydrostatic`: the pressure on the floor of still water against ρ0 g H.

use super::metric::{FrameRow, Metric, MetricsTable};
use crate::simulation::Simulation;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// The settled bottom pressure, a time mean over every step after the settling phase.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HydrostaticMetrics {
    /// Σ p dt over the settled steps (Pa·s).
    pressure_time: f64,
    /// Settled steps.
    steps: usize,
    /// Σ dt over them (s).
    time: f64,
}

/// The floor pressure against ρ0 g H (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HydrostaticReport {
    /// Mean over the settled steps (weighted by the step) of [`bottom_pressure`] (Pa).
    pub bottom_pressure_pa: f64,
    /// The same at the last step (Pa).
    pub bottom_pressure_final_pa: f64,
    /// ρ0 g H with H the initial water depth (Pa).
    pub expected_bottom_pressure_pa: f64,
    /// `(measured − expected)/expected`.
    pub bottom_pressure_error: f64,
}

/// Mean pressure of the bottom layer of fluid particles (centres within one spacing of the
/// floor) at least `margin` from the side walls, extrapolated from the layer's mean height ȳ to
/// the floor by `ρ0 g ȳ` (Pa); 0 without such particles.
pub fn bottom_pressure(sim: &Simulation, margin: f32) -> f64 {
    let s = sim.setup();
    let floor = s.tank_min.y;
    // The inner faces, computed as the first wall layer's centres moved back by half a
    // spacing (the same `f32` rounding as `outside_tank`'s bounds).
    let half = Vec3::splat(0.5 * s.fluid_spacing);
    let (lo, hi) = ((s.tank_min - half) + half, (s.tank_max + half) - half);
    let away_from_sides = |p: &Vec3| {
        p.x > lo.x + margin && p.x < hi.x - margin && p.z > lo.z + margin && p.z < hi.z - margin
    };
    let state = sim.fluid().state();
    let (mut p, mut y, mut n) = (0.0f64, 0.0f64, 0usize);
    for (pos, &pr) in state.positions().iter().zip(state.pressures()) {
        if pos.y < floor + s.fluid_spacing && away_from_sides(pos) {
            p += f64::from(pr);
            y += f64::from(pos.y - floor);
            n += 1;
        }
    }
    if n == 0 {
        return 0.0;
    }
    p / n as f64 + f64::from(s.rest_density) * s.gravity * y / n as f64
}

impl Metric for HydrostaticMetrics {
    type Report = HydrostaticReport;

    fn at_frame(&mut self, sim: &Simulation, _time: f64, row: &mut FrameRow) {
        row.extend([
            ("bottom_pressure_pa", bottom_pressure(sim, 0.0)),
            (
                "bottom_pressure_centre_pa",
                bottom_pressure(sim, sim.setup().support_radius),
            ),
        ]);
    }

    fn after_step(&mut self, sim: &Simulation, dt: f32) {
        if !sim.is_settling() {
            self.pressure_time += bottom_pressure(sim, 0.0) * f64::from(dt);
            self.steps += 1;
            self.time += f64::from(dt);
        }
    }

    fn report(&self, sim: &Simulation, _table: &MetricsTable) -> HydrostaticReport {
        let final_pressure = bottom_pressure(sim, 0.0);
        let measured = if self.steps > 0 && self.time > 0.0 {
            self.pressure_time / self.time
        } else {
            final_pressure
        };
        let s = sim.setup();
        let expected = f64::from(s.rest_density) * s.gravity * f64::from(s.water_height);
        HydrostaticReport {
            bottom_pressure_pa: measured,
            bottom_pressure_final_pa: final_pressure,
            expected_bottom_pressure_pa: expected,
            bottom_pressure_error: (measured - expected) / expected,
        }
    }
}
