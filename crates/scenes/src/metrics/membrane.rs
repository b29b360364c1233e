//! `membrane`: fluid that went through a sheet spanning the tank, and the load on it.

use super::metric::{FrameRow, Metric, MetricsTable};
use crate::simulation::Simulation;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Fluid particles below the membrane: below the lowest body particle within a horizontal
/// distance of `3 l0` (or, with none that close, below the lowest body particle of all) by
/// more than half a body spacing.
pub fn below_membrane(fluid: &[Vec3], body: &[Vec3], l0: f32) -> usize {
    if body.is_empty() {
        return 0;
    }
    let cell = 3.0 * l0;
    let key = |p: &Vec3| ((p.x / cell).floor() as i64, (p.z / cell).floor() as i64);
    let mut bins: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (k, p) in body.iter().enumerate() {
        bins.entry(key(p)).or_default().push(k);
    }
    let lowest = body.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    fluid
        .iter()
        .filter(|p| {
            let (cx, cz) = key(p);
            let mut local = f32::INFINITY;
            for dx in -1..=1 {
                for dz in -1..=1 {
                    for &k in bins
                        .get(&(cx + dx, cz + dz))
                        .map_or(&[][..], |v| v.as_slice())
                    {
                        let q = body[k];
                        if (q.x - p.x).powi(2) + (q.z - p.z).powi(2) < cell * cell {
                            local = local.min(q.y);
                        }
                    }
                }
            }
            let surface = if local.is_finite() { local } else { lowest };
            p.y < surface - 0.5 * l0
        })
        .count()
}

/// The load on a membrane once the water rests on it: over the last quarter of the run
/// (from `window_start`), time means of the fluid's vertical force on the bodies, of the
/// weight of the fluid they carry (every fluid particle not below them) and of the largest
/// spring stretch. Water at rest on a membrane presses on it with exactly its weight (the side
/// walls carry none of it at rest: their pressure is horizontal and their friction needs
/// motion), whatever the coupling's density threshold: that is what the ratio checks.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MembraneMetrics {
    /// Where the window starts (s).
    window_start: f64,
    /// Σ F dt, Σ W dt, Σ stretch dt over the window (N·s, N·s, s).
    force_time: f64,
    weight_time: f64,
    stretch_time: f64,
    /// Σ dt over the window (s).
    time: f64,
}

/// The load on the membrane (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MembraneReport {
    /// Time mean over the last quarter of the run of the fluid's downward force on the bodies
    /// (N): pressure and viscosity, fixed particles included.
    pub membrane_fluid_force_n: f64,
    /// Time mean over the same window of the weight of the fluid above the membrane (N).
    pub membrane_carried_weight_n: f64,
    /// `membrane_fluid_force_n / membrane_carried_weight_n` (1 for water at rest).
    pub membrane_load_ratio: f64,
    /// Time mean over the same window of the largest spring stretch `|r|/r0`.
    pub membrane_late_max_stretch: f64,
}

impl MembraneMetrics {
    /// For a run of `duration` seconds.
    pub fn new(duration: f64) -> Self {
        Self {
            window_start: 0.75 * duration,
            ..Self::default()
        }
    }
}

/// The fluid's downward force on all bodies (N) and the weight of the fluid above them (N).
fn load(sim: &Simulation) -> (f64, f64) {
    let force: f64 = sim
        .fluid()
        .partner_fluid_forces()
        .iter()
        .map(|f| -f64::from(f.y))
        .sum();
    let fluid = sim.fluid().state();
    let mut below = 0usize;
    for (k, body) in sim.bodies().iter().enumerate() {
        below += below_membrane(
            fluid.positions(),
            body.state().positions(),
            sim.setup().body_spacings[k],
        );
    }
    let carried = fluid.len().saturating_sub(below);
    let mass = fluid.masses().first().map_or(0.0, |&m| f64::from(m));
    (force, mass * sim.setup().gravity * carried as f64)
}

impl Metric for MembraneMetrics {
    type Report = MembraneReport;

    fn at_frame(&mut self, sim: &Simulation, _time: f64, row: &mut FrameRow) {
        let (force, weight) = load(sim);
        row.push(("fluid_force_on_body_n", force));
        row.push(("carried_fluid_weight_n", weight));
    }

    fn after_step(&mut self, sim: &Simulation, dt: f32) {
        if sim.time() < self.window_start || sim.is_settling() {
            return;
        }
        let dt = f64::from(dt);
        let (force, weight) = load(sim);
        self.force_time += force * dt;
        self.weight_time += weight * dt;
        self.stretch_time += f64::from(largest_stretch(sim)) * dt;
        self.time += dt;
    }

    fn report(&self, _sim: &Simulation, _table: &MetricsTable) -> MembraneReport {
        let mean = |x: f64| {
            if self.time > 0.0 {
                x / self.time
            } else {
                f64::NAN
            }
        };
        let (force, weight) = (mean(self.force_time), mean(self.weight_time));
        MembraneReport {
            membrane_fluid_force_n: force,
            membrane_carried_weight_n: weight,
            membrane_load_ratio: force / weight,
            membrane_late_max_stretch: mean(self.stretch_time),
        }
    }
}

/// The largest spring stretch `|r|/r0` of all bodies (a body without springs counts as 1).
pub(super) fn largest_stretch(sim: &Simulation) -> f32 {
    sim.bodies()
        .iter()
        .map(|b| {
            b.springs()
                .max_stretch(b.state().positions())
                .unwrap_or(1.0)
        })
        .fold(f32::NEG_INFINITY, f32::max)
}
