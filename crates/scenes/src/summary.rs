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
    // The search's milliseconds per step of each kind: a grid scan, a refresh of the fast
    // particles, a filter of the skin's candidates (a reorder counts in the kind of its
    // step: with the skin, a grid scan).
    let ms_each = |time: std::time::Duration, count: u64| {
        (count > 0).then(|| time.as_secs_f64() * 1e3 / count as f64)
    };
    let filters = times
        .steps
        .saturating_sub(times.search_rebuilds + times.search_refreshes);
    let filter_time = times
        .search
        .saturating_sub(times.search_rebuild_time + times.search_refresh_time);
    for (key, value) in [
        (
            "search_ms_per_rebuild",
            ms_each(times.search_rebuild_time, times.search_rebuilds),
        ),
        (
            "search_ms_per_refresh",
            ms_each(times.search_refresh_time, times.search_refreshes),
        ),
        ("search_ms_per_filter", ms_each(filter_time, filters)),
    ] {
        if let Some(value) = value {
            out.insert(key.into(), value);
        }
    }
    if times.pressure_iterations > 0 {
        out.insert(
            "pressure_iterations_per_step".into(),
            times.pressure_iterations as f64 / steps,
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn the_search_is_split_by_the_kind_of_step() {
        let ms = Duration::from_millis;
        let times = springsph_fluid::PhaseTimes {
            search: ms(100),
            steps: 20,
            search_rebuilds: 4,
            search_refreshes: 6,
            search_rebuild_time: ms(60),
            search_refresh_time: ms(30),
            ..Default::default()
        };
        let out = phase_ms_per_step(&times);
        let close = |key: &str, expected: f64| {
            let value = out[key];
            assert!((value - expected).abs() < 1e-9, "{key}: {value}");
        };
        close("search", 5.0);
        close("search_ms_per_rebuild", 15.0);
        close("search_ms_per_refresh", 5.0);
        // The other 10 steps filtered, in the other 10 ms.
        close("search_ms_per_filter", 1.0);
        // Without a skin every step is a rebuild: no refresh or filter figure.
        let plain = springsph_fluid::PhaseTimes {
            search: ms(40),
            steps: 10,
            search_rebuilds: 10,
            search_rebuild_time: ms(40),
            ..Default::default()
        };
        let out = phase_ms_per_step(&plain);
        assert_eq!(out["search_ms_per_rebuild"], 4.0);
        assert!(!out.contains_key("search_ms_per_refresh"));
        assert!(!out.contains_key("search_ms_per_filter"));
    }
}
