//! What a finished run reports: counts, timings and the scene's metrics.

use crate::metrics::SceneReport;
use serde::ser::{Error as _, SerializeMap as _};
use serde::{Serialize, Serializer};
use std::collections::BTreeMap;

/// Reported to progress sinks after every output frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Simulated time so far (s).
    pub time: f64,
    /// Simulated time to reach (s).
    pub duration: f64,
    /// Steps so far.
    pub steps: u64,
    /// Wall-clock time so far (s).
    pub wall_time_s: f64,
    /// Particle-steps per wall-clock second so far.
    pub particle_steps_per_s: f64,
}

/// What a finished run reports (`summary.json`).
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Body particles.
    pub body_particles: usize,
    /// Wall particles.
    pub wall_particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time (s).
    pub simulated_time_s: f64,
    /// Wall-clock time of the simulation loop, output included (s).
    pub wall_time_s: f64,
    /// Fluid particles × steps / wall time.
    pub particle_steps_per_s: f64,
    /// Worker threads.
    pub threads: usize,
    /// Wall-clock milliseconds per step in each phase of the fluid solver (search, density,
    /// boundary, forces, pressure_solve, integrate, total), with the share of steps whose
    /// search scanned the grid and the pressure iterations per step; over the steps of this
    /// run or, after a resume, of its last leg.
    pub fluid_phase_ms_per_step: BTreeMap<String, f64>,
    /// The scene's metrics.
    pub metrics: SceneReport,
}

/// The counts and timings in this order, then the metrics' fields in alphabetical order.
impl Serialize for Summary {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let metrics = self.metrics.to_json();
        let mut map = serializer.serialize_map(Some(10 + metrics.len()))?;
        map.serialize_entry("scene", &self.scene)?;
        map.serialize_entry("fluid_particles", &self.fluid_particles)?;
        map.serialize_entry("body_particles", &self.body_particles)?;
        map.serialize_entry("wall_particles", &self.wall_particles)?;
        map.serialize_entry("steps", &self.steps)?;
        map.serialize_entry("simulated_time_s", &self.simulated_time_s)?;
        map.serialize_entry("wall_time_s", &self.wall_time_s)?;
        map.serialize_entry("particle_steps_per_s", &self.particle_steps_per_s)?;
        map.serialize_entry("threads", &self.threads)?;
        map.serialize_entry("fluid_phase_ms_per_step", &self.fluid_phase_ms_per_step)?;
        for (key, value) in &metrics {
            if key == "scene" {
                return Err(S::Error::custom("a metric named `scene`"));
            }
            map.serialize_entry(key, value)?;
        }
        map.end()
    }
}

/// Milliseconds per step in each phase of the fluid solver.
pub(crate) fn phase_ms_per_step(times: &springsph_fluid::PhaseTimes) -> BTreeMap<String, f64> {
    let steps = times.steps.max(1) as f64;
    let mut out: BTreeMap<String, f64> = times
        .phases()
        .iter()
        .map(|(name, t)| (name.to_string(), t.as_secs_f64() * 1e3 / steps))
        .collect();
    out.insert("total".into(), times.total().as_secs_f64() * 1e3 / steps);
    out.insert(
        "search_rebuilds_per_step".into(),
        times.search_rebuilds as f64 / steps,
    );
    out.insert(
        "search_refreshes_per_step".into(),
        times.search_refreshes as f64 / steps,
    );
    if times.pressure_iterations > 0 {
        out.insert(
            "pressure_iterations_per_step".into(),
            times.pressure_iterations as f64 / steps,
        );
    }
    out
}
