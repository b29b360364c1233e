//! `jellyfish`: a pulsing bell (the scene's first body) swims; how far it rises per pulse, and fluid that crossed its
//! membrane.

use super::crossings::SideChanges;
use super::metric::{FrameRow, Metric, MetricsTable};
use crate::points::{centroid, PointGrid};
use crate::simulation::Simulation;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// The bell's swimming (its state is the run's metrics table).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JellyfishMetrics;

/// How the bell swam (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JellyfishReport {
    /// Pulse periods completed after the settling phase, when pulsing starts.
    pub pulses: u64,
    /// Rise of the body's centroid along `axis` from the first pulse's start to the last
    /// complete pulse's end, over the pulses (m).
    pub displacement_per_pulse_m: f64,
    /// The rise in each pulse, from the output frames nearest the pulse boundaries (m).
    pub pulse_displacements_m: Vec<f64>,
    /// The swimming axis.
    pub axis: [f64; 3],
}

impl Metric for JellyfishMetrics {
    type Report = JellyfishReport;

    fn at_frame(&mut self, _sim: &Simulation, _time: f64, _row: &mut FrameRow) {}

    fn report(&self, sim: &Simulation, table: &MetricsTable) -> JellyfishReport {
        let track: Vec<(f64, f64)> =
            match (table.column("time_s"), table.column("body_centroid_y_m")) {
                (Some(t), Some(y)) => t.into_iter().zip(y).collect(),
                _ => Vec::new(),
            };
        let t0 = sim.setup().settle_time;
        let period = sim.pulse(0).map_or(f64::INFINITY, |p| p.period());
        let pulses = sim
            .pulse(0)
            .map_or(0, |p| p.completed((sim.time() - t0).max(0.0)));
        // Centroid height at a time: the nearest output frame's.
        let at = |t: f64| {
            track
                .iter()
                .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
                .map_or(0.0, |(_, y)| *y)
        };
        let boundary = |k: u64| t0 + k as f64 * period;
        let per_pulse: Vec<f64> = (0..pulses)
            .map(|k| at(boundary(k + 1)) - at(boundary(k)))
            .collect();
        let rise = at(boundary(pulses)) - at(boundary(0));
        JellyfishReport {
            pulses,
            displacement_per_pulse_m: if pulses > 0 {
                rise / pulses as f64
            } else {
                0.0
            },
            pulse_displacements_m: per_pulse,
            axis: [0.0, 1.0, 0.0],
        }
    }
}

/// Counts fluid particles that cross the bell's membrane (not around its rim).
///
/// A fluid particle near the bell (within `near` of a body particle) has a side: the sign of
/// its offset from the nearest body particle along that particle's outward normal (from the
/// bell's centre, which moves with the body). A crossing is a change of side between two
/// consecutive checks at which the particle was near the bell both times and its nearest body
/// particle was not on the rim (the lowest `2 l0` of the bell at rest, where water flows
/// round the edge legitimately). Particles that leave the bell's neighbourhood forget their
/// side.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BellCrossings {
    near: f32,
    rim: Vec<bool>,
    /// Offset from the body's centroid to the bell's centre.
    centre_offset: Vec3,
    /// Each fluid particle's side and the ones that changed it.
    changes: SideChanges,
}

impl BellCrossings {
    /// For a bell at rest (`body_rest`, about `centre`, spacing `l0`), fluid particles within
    /// `near` of it counting as near, and fluid ids below `fluid_count`.
    pub fn new(body_rest: &[Vec3], centre: Vec3, l0: f32, near: f32, fluid_count: usize) -> Self {
        let rim = body_rest
            .iter()
            .map(|p| p.y - centre.y < 2.0 * l0)
            .collect();
        let offset = centre - centroid(body_rest).as_vec3();
        Self {
            near,
            rim,
            centre_offset: offset,
            changes: SideChanges::new(fluid_count),
        }
    }

    /// Checks the fluid (`positions` with particle `ids`) against the body now.
    pub fn update(&mut self, positions: &[Vec3], ids: &[u32], body: &[Vec3]) {
        let centre = centroid(body).as_vec3() + self.centre_offset;
        let grid = PointGrid::new(body, self.near);
        for (p, &id) in positions.iter().zip(ids) {
            if !self.changes.tracks(id) {
                continue;
            }
            let side = match grid.nearest(*p) {
                Some((k, _)) if !self.rim[k] => {
                    let normal = (body[k] - centre).normalize_or_zero();
                    if (*p - body[k]).dot(normal) >= 0.0 {
                        1
                    } else {
                        -1
                    }
                }
                _ => 0,
            };
            self.changes.record(id, side);
        }
    }

    /// Distinct fluid particles that have crossed so far.
    pub fn crossed(&self) -> usize {
        self.changes.crossed()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_particle_pushed_through_the_bell_is_counted_once() {
        let l0 = 0.005;
        let body = springsph_softbody::shapes::hemisphere(Vec3::ZERO, 0.04, l0).unwrap();
        let mut crossings = BellCrossings::new(&body, Vec3::ZERO, l0, 0.02, 2);
        let ids = [0u32, 1];
        // Particle 0 goes from inside to outside through the dome; 1 stays inside.
        for r in [0.035f32, 0.038, 0.042, 0.045] {
            let fluid = [Vec3::new(0.0, r, 0.0), Vec3::new(0.0, 0.02, 0.0)];
            crossings.update(&fluid, &ids, &body);
        }
        assert_eq!(crossings.crossed(), 1);
    }
}
