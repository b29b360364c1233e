//! What every scene measures of its fluid: energy, momentum, density error, speed, and the
//! particles that left the tank.

use super::metric::{FrameRow, Metric, MetricsTable};
use crate::simulation::{Setup, Simulation};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// The fluid's metrics.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FluidMetrics {
    max_outside: usize,
}

/// The fluid at the end of the run (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FluidReport {
    /// `Σ ½ m |v|²` (J).
    pub kinetic_energy_j: f64,
    /// Gravitational potential energy `Σ m (−g·x)` (J), zero at the origin
    /// ([`springsph_fluid::FluidDiagnostics::potential_energy`]).
    pub potential_energy_j: f64,
    /// Largest compression `max(ρ − ρ0, 0)/ρ0`.
    pub max_density_error: f64,
    /// Mean compression.
    pub mean_density_error: f64,
    /// Largest speed (m/s).
    pub max_speed_m_s: f64,
    /// Fluid particles beyond the centres of the first wall layer, half a spacing behind the
    /// tank's inner faces.
    pub outside_tank_particles: usize,
    /// The most of those at any output frame.
    pub max_outside_tank_particles: usize,
}

/// Fluid particles beyond the first wall layer's centres.
fn outside_count(setup: &Setup, positions: &[Vec3]) -> usize {
    let half = Vec3::splat(0.5 * setup.fluid_spacing);
    let (lo, hi) = (setup.tank_min - half, setup.tank_max + half);
    positions
        .iter()
        .filter(|p| !(p.cmpgt(lo).all() && p.cmplt(hi).all()))
        .count()
}

impl Metric for FluidMetrics {
    type Report = FluidReport;

    fn at_frame(&mut self, sim: &Simulation, _time: f64, row: &mut FrameRow) {
        let diag = sim.fluid().diagnostics();
        let outside = outside_count(sim.setup(), sim.fluid().state().positions());
        self.max_outside = self.max_outside.max(outside);
        row.extend([
            ("kinetic_energy_j", diag.kinetic_energy),
            ("potential_energy_j", diag.potential_energy),
            ("momentum_x", diag.momentum.x),
            ("momentum_y", diag.momentum.y),
            ("momentum_z", diag.momentum.z),
            ("max_density_error", diag.max_density_error),
            ("mean_density_error", diag.mean_density_error),
            ("max_speed_m_s", diag.max_speed),
            ("outside_tank", outside as f64),
        ]);
    }

    fn report(&self, sim: &Simulation, _table: &MetricsTable) -> FluidReport {
        let diag = sim.fluid().diagnostics();
        FluidReport {
            kinetic_energy_j: diag.kinetic_energy,
            potential_energy_j: diag.potential_energy,
            max_density_error: diag.max_density_error,
            mean_density_error: diag.mean_density_error,
            max_speed_m_s: diag.max_speed,
            outside_tank_particles: outside_count(sim.setup(), sim.fluid().state().positions()),
            max_outside_tank_particles: self.max_outside,
        }
    }
}
