//! `elastic-gate`: the free end of a rubber gate against Antoci et al. 2007, and fluid that
//! crossed the gate.

use super::crossings::SideChanges;
use super::metric::{FrameRow, Metric, MetricsTable};
use crate::experiments::{gate_tip, gate_tip_rms_error};
use crate::points::PointGrid;
use crate::simulation::Simulation;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Interval between samples of the gate's free end (s): 200 over the experiment's 0.4 s.
pub const GATE_SAMPLE_INTERVAL: f64 = 0.002;

/// Interval between checks for fluid crossing the gate (s): fluid at 2 m/s (the default run's
/// fastest at an output frame was 1.3 m/s) moves 1 mm in it, less than the gate's 5 mm
/// thickness, so no particle passes from one side to the other between two checks unseen.
pub const CROSSING_CHECK_INTERVAL: f64 = 0.0005;

/// The gate's free end over the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ElasticGateMetrics {
    /// Body 0's particles of the free end: the free particles of the lowest row.
    tip: Vec<usize>,
    /// Their centroid at the start (m).
    start: [f64; 2],
    /// `[t, dx, dy]` per sample.
    samples: Vec<[f64; 3]>,
    /// Fluid that crossed the gate, checked every [`CROSSING_CHECK_INTERVAL`].
    crossings: GateCrossings,
    /// Crossing checks done.
    checks: u64,
}

/// The gate's free end against the experiment (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ElasticGateReport {
    /// `[t (s), dx (m), dy (m)]` of the free end's centroid every 2 ms: dx downstream (+x)
    /// positive, dy upward positive.
    pub gate_tip: Vec<[f64; 3]>,
    /// RMS of the simulated minus the measured horizontal displacement (m) at the
    /// experiment's times within the run.
    pub tip_dx_rms_error_m: f64,
    /// The same for the vertical displacement (m).
    pub tip_dy_rms_error_m: f64,
    /// Experimental points compared: dx, dy.
    pub tip_points_compared: [usize; 2],
    /// Largest horizontal displacement (m) and its time (s).
    pub tip_dx_peak_m: f64,
    /// Time of the largest horizontal displacement (s).
    pub tip_dx_peak_time_s: f64,
    /// Largest vertical displacement (m).
    pub tip_dy_peak_m: f64,
    /// Time of the largest vertical displacement (s).
    pub tip_dy_peak_time_s: f64,
    /// Distinct fluid particles that crossed the gate or the wall above it, not round its free
    /// end ([`GateCrossings`]), checked every 0.5 ms.
    pub gate_crossed_particles: usize,
}

impl ElasticGateMetrics {
    /// The metrics of `sim` as built (body 0 is the gate).
    pub fn new(sim: &Simulation) -> Self {
        let Some(body) = sim.bodies().first() else {
            return Self {
                tip: Vec::new(),
                start: [0.0; 2],
                samples: Vec::new(),
                crossings: GateCrossings::default(),
                checks: 0,
            };
        };
        let l0 = sim.setup().body_spacings[0];
        let state = body.state();
        let free = |i: &usize| !state.fixed()[*i];
        let lowest = (0..state.len())
            .filter(free)
            .map(|i| state.positions()[i].y)
            .fold(f32::INFINITY, f32::min);
        let tip: Vec<usize> = (0..state.len())
            .filter(free)
            .filter(|&i| state.positions()[i].y < lowest + 0.5 * l0)
            .collect();
        let start = centroid(state.positions(), &tip);
        let d = sim.setup().fluid_spacing;
        let mut metrics = Self {
            tip,
            start,
            samples: Vec::new(),
            crossings: GateCrossings::new(
                state.positions(),
                l0,
                2.0 * d,
                sim.fluid().state().len(),
            ),
            checks: 1,
        };
        metrics.crossings.update(sim);
        metrics.sample(sim);
        metrics
    }

    fn displacement(&self, sim: &Simulation) -> [f64; 2] {
        let Some(body) = sim.bodies().first() else {
            return [f64::NAN; 2];
        };
        let now = centroid(body.state().positions(), &self.tip);
        [now[0] - self.start[0], now[1] - self.start[1]]
    }

    fn sample(&mut self, sim: &Simulation) {
        let [dx, dy] = self.displacement(sim);
        self.samples.push([sim.time(), dx, dy]);
    }
}

fn centroid(positions: &[Vec3], of: &[usize]) -> [f64; 2] {
    if of.is_empty() {
        return [f64::NAN; 2];
    }
    let n = of.len() as f64;
    let (x, y) = of.iter().fold((0.0, 0.0), |(x, y), &i| {
        (x + f64::from(positions[i].x), y + f64::from(positions[i].y))
    });
    [x / n, y / n]
}

/// Counts fluid particles that cross a gate (the scene's first body, a lattice hanging in the
/// x–y plane) or the wall above it, not round its free end.
///
/// Each rest row of the body (particles at one height at rest) has a centreline point, the
/// centroid of its particles now, and a downstream normal, perpendicular in the x–y plane to
/// the line through its neighbour rows' points. A fluid particle within `near` of a body
/// particle has a side: the sign of its offset from its nearest body particle along that
/// particle's row normal. A crossing is a change of side between two consecutive steps at
/// which the particle was near the body both times and its nearest body particle was not in
/// the lowest two rows (where the water flows round the free end). Particles that leave the
/// body's neighbourhood forget their side.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GateCrossings {
    near: f32,
    /// Rest row of each body particle (0 the lowest).
    rows: Vec<u32>,
    /// Each fluid particle's side and the ones that changed it.
    changes: SideChanges,
}

impl GateCrossings {
    /// For a gate at rest (`body_rest`, spacing `l0`), fluid particles within `near` of it
    /// counting as near, and fluid ids below `fluid_count`.
    pub fn new(body_rest: &[Vec3], l0: f32, near: f32, fluid_count: usize) -> Self {
        let lowest = body_rest.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
        let rows = body_rest
            .iter()
            .map(|p| ((p.y - lowest) / l0).round().max(0.0) as u32)
            .collect();
        Self {
            near,
            rows,
            changes: SideChanges::new(fluid_count),
        }
    }

    /// The downstream normal of each rest row, from the body's positions now.
    fn normals(&self, body: &[Vec3]) -> Vec<Vec3> {
        let count = self.rows.iter().max().map_or(0, |&r| r as usize + 1);
        let mut sums = vec![(Vec3::ZERO, 0u32); count];
        for (p, &r) in body.iter().zip(&self.rows) {
            sums[r as usize].0 += *p;
            sums[r as usize].1 += 1;
        }
        let points: Vec<Vec3> = sums.iter().map(|(s, n)| *s / (*n).max(1) as f32).collect();
        (0..count)
            .map(|r| {
                let (below, above) = (r.saturating_sub(1), (r + 1).min(count - 1));
                let up = points[above] - points[below];
                let normal = Vec3::new(up.y, -up.x, 0.0).normalize_or_zero();
                if normal == Vec3::ZERO {
                    Vec3::X
                } else {
                    normal
                }
            })
            .collect()
    }

    /// Checks the fluid of `sim` against its first body now.
    pub fn update(&mut self, sim: &Simulation) {
        let Some(body) = sim.bodies().first() else {
            return;
        };
        let state = sim.fluid().state();
        self.check(state.positions(), state.ids(), body.state().positions());
    }

    /// Checks fluid `positions` with particle `ids` against the gate's `body` positions.
    pub fn check(&mut self, positions: &[Vec3], ids: &[u32], body: &[Vec3]) {
        if body.len() != self.rows.len() {
            return;
        }
        let normals = self.normals(body);
        let grid = PointGrid::new(body, self.near);
        for (p, &id) in positions.iter().zip(ids) {
            if !self.changes.tracks(id) {
                continue;
            }
            let side = match grid.nearest(*p) {
                Some((k, _)) if self.rows[k] >= 2 => {
                    let normal = normals[self.rows[k] as usize];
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

/// The fluid's force (N) along +x on the free particles of the first body (the part of the
/// gate that bends), summed in `f64`; at rest under a still column of depth `H` it is the
/// hydrostatic `ρ g w (H a − a²/2)` on a gate of height `a` and width `w`.
fn free_gate_force_x(sim: &Simulation) -> f64 {
    let Some(body) = sim.bodies().first() else {
        return 0.0;
    };
    let forces = sim.fluid().partner_fluid_forces();
    body.state()
        .fixed()
        .iter()
        .zip(forces)
        .filter(|(&fixed, _)| !fixed)
        .map(|(_, f)| f64::from(f.x))
        .sum()
}

impl Metric for ElasticGateMetrics {
    type Report = ElasticGateReport;

    fn at_frame(&mut self, sim: &Simulation, _time: f64, row: &mut FrameRow) {
        let [dx, dy] = self.displacement(sim);
        row.extend([
            ("gate_tip_dx_m", dx),
            ("gate_tip_dy_m", dy),
            ("gate_fluid_force_x_n", free_gate_force_x(sim)),
        ]);
    }

    fn after_step(&mut self, sim: &Simulation, _dt: f32) {
        if sim.time() >= self.checks as f64 * CROSSING_CHECK_INTERVAL - 1e-9 {
            self.crossings.update(sim);
            self.checks += 1;
        }
        let next = self.samples.len() as f64 * GATE_SAMPLE_INTERVAL;
        if sim.time() >= next - 1e-9 {
            self.sample(sim);
        }
    }

    fn report(&self, _sim: &Simulation, _table: &MetricsTable) -> ElasticGateReport {
        let curve =
            |k: usize| -> Vec<[f64; 2]> { self.samples.iter().map(|s| [s[0], s[k]]).collect() };
        let (dx_rms, dx_n) = gate_tip_rms_error(&curve(1), "dx");
        let (dy_rms, dy_n) = gate_tip_rms_error(&curve(2), "dy");
        let peak = |k: usize| {
            self.samples.iter().filter(|s| s[k].is_finite()).fold(
                [f64::NAN, f64::NEG_INFINITY],
                |best, s| {
                    if s[k] > best[1] {
                        [s[0], s[k]]
                    } else {
                        best
                    }
                },
            )
        };
        let (dx_peak, dy_peak) = (peak(1), peak(2));
        ElasticGateReport {
            gate_tip: self.samples.clone(),
            tip_dx_rms_error_m: dx_rms,
            tip_dy_rms_error_m: dy_rms,
            tip_points_compared: [dx_n, dy_n],
            tip_dx_peak_m: dx_peak[1],
            tip_dx_peak_time_s: dx_peak[0],
            tip_dy_peak_m: dy_peak[1],
            tip_dy_peak_time_s: dy_peak[0],
            gate_crossed_particles: self.crossings.crossed(),
        }
    }
}

/// The measured peaks `(t, value)` of the gate-tip series `dx` or `dy`.
pub fn measured_gate_peak(series: &str) -> Option<(f64, f64)> {
    gate_tip()
        .into_iter()
        .filter(|d| d.0 == series)
        .map(|d| (d.1, d.2))
        .reduce(|a, b| if b.1 > a.1 { b } else { a })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fluid_pushed_through_the_gate_counts_and_fluid_round_its_end_does_not() {
        let l0 = 0.00125;
        // A vertical gate 4 particles thick (x from 0.1) and 40 rows high.
        let body = springsph_softbody::shapes::box_lattice(Vec3::new(0.1, 0.0, 0.0), 4, 40, 1, l0)
            .unwrap();
        let mut crossings = GateCrossings::new(&body, l0, 0.005, 2);
        let ids = [0u32, 1];
        // Particle 0 goes through the gate at mid-height; particle 1 passes under its lowest
        // row, from upstream to downstream.
        for x in [0.097f32, 0.099, 0.1015, 0.1035, 0.106, 0.108] {
            let fluid = [Vec3::new(x, 0.025, 0.0), Vec3::new(x, -0.001, 0.0)];
            crossings.check(&fluid, &ids, &body);
        }
        assert_eq!(crossings.crossed(), 1);
        // Tilted 30° downstream about its top, the same holds: sides follow the gate.
        let (top, angle) = (Vec3::new(0.1, 0.05, 0.0), 30f32.to_radians());
        let tilted: Vec<Vec3> = body
            .iter()
            .map(|p| {
                let r = *p - top;
                top + Vec3::new(
                    r.x * angle.cos() - r.y * angle.sin(),
                    r.x * angle.sin() + r.y * angle.cos(),
                    0.0,
                )
            })
            .collect();
        let mut again = GateCrossings::new(&body, l0, 0.005, 2);
        let centre = tilted[2 + 4 * 20];
        let normal = Vec3::new(angle.cos(), angle.sin(), 0.0);
        for s in [-0.004f32, -0.002, 0.0, 0.002, 0.004] {
            let fluid = [centre + normal * s, Vec3::new(0.2, 0.2, 0.0)];
            again.check(&fluid, &ids, &tilted);
        }
        assert_eq!(again.crossed(), 1);
    }
}
