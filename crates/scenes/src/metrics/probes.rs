//! The scene's `[[probes]]`: water-height gauges and pressure sensors, sampled at a fixed
//! rate into their own table (`probes.csv`), as the gauges of a tank experiment record.
//!
//! - **Height** at `(x, z)`: along the vertical line, the SPH occupancies of the fluid,
//!   `φ_f(y) = Σ_j V_j W(x − x_j)` (`V_j = m_j/ρ0`, the rest volume), and of the wall and obstacle particles,
//!   `φ_w` (their volumes), give the fluid's share of the space the walls leave open,
//!   `f = φ_f / (1 − φ_w)`, taken as 1 where walls fill more than three quarters of the
//!   kernel (through an obstacle, which then counts as wet). The height is the length of the
//!   line, from the tank floor up, where `f ≥ 1/2` (sampled every quarter fluid spacing, `f`
//!   linear between samples): the wetted length, which is what a resistance wave gauge
//!   measures. For one free surface it is that surface's height, the kernel-smoothed surface
//!   being where `f` is one half; unlike "the first height where `f` falls below one half",
//!   it does not drop to an air pocket's height in a breaking flow, and spray thinner than
//!   the kernel adds nothing. Dividing by the open space makes a gauge on a wall's face read
//!   the water, not the wall.
//!   A dry floor reads 0; the line ends at a closed tank's lid; body particles are not part
//!   of it.
//! - **Pressure** at a point: the Shepard-normalised fluid pressure
//!   `Σ_j p_j V_j W / Σ_j V_j W` (rest volumes) over the fluid particles within the support radius, the usual
//!   SPH sensor; 0 (a dry sensor) where the fluid fills less than a quarter of the kernel,
//!   `Σ_j V_j W < 1/4` (a submerged sensor on a wall sees one half): a lone splash particle,
//!   whose pressure says nothing of the wall's load, makes no reading.
//!
//! `W` is the density kernel (poly6) of the scene's support radius.

use super::metric::{FrameRow, Metric, MetricsTable};
use crate::model::{ProbeSettings, Scene};
use crate::simulation::Simulation;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use springsph_kernels::{Poly6, SmoothingKernel};

/// What one probe measures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ProbeKind {
    /// Water height (m above the tank floor) on the vertical line at `(x, z)`.
    Height {
        /// x of the line (m).
        x: f32,
        /// z of the line (m).
        z: f32,
    },
    /// Fluid pressure (Pa) at a point.
    Pressure {
        /// The point (m).
        position: [f32; 3],
    },
}

impl ProbeKind {
    /// The kind a probe's settings name (`None` if they name neither or both).
    pub fn of(settings: &ProbeSettings) -> Option<Self> {
        match (settings.height, settings.pressure) {
            (Some(h), None) => Some(Self::Height { x: h.x, z: h.z }),
            (None, Some(p)) => Some(Self::Pressure {
                position: p.position,
            }),
            _ => None,
        }
    }
}

/// The probes' samples so far, taken at the first step at or after each multiple of the
/// sampling interval (the row holds that step's own time).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProbeMetrics {
    names: Vec<String>,
    kinds: Vec<ProbeKind>,
    interval: f64,
    next_sample: f64,
    /// Per sample: its time, then one value per probe.
    rows: Vec<Vec<f64>>,
}

/// What the probes report in `summary.json` (their series are in `probes.csv`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProbeReport {
    /// Samples taken.
    pub probe_samples: usize,
    /// Each probe's largest value over the run (m or Pa), by name.
    pub probe_maxima: std::collections::BTreeMap<String, f64>,
}

impl ProbeMetrics {
    /// The scene's probes, if it has any (the scene is validated: each names one kind).
    pub fn new(scene: &Scene) -> Option<Self> {
        if scene.probes.is_empty() {
            return None;
        }
        Some(Self {
            names: scene.probes.iter().map(|p| p.name.clone()).collect(),
            kinds: scene.probes.iter().filter_map(ProbeKind::of).collect(),
            interval: 1.0 / scene.output.probe_rate,
            next_sample: 0.0,
            rows: Vec::new(),
        })
    }

    /// The samples as a table: `t_s`, then a column per probe, named as in the scene.
    pub fn table(&self) -> MetricsTable {
        let mut header = vec!["t_s".to_string()];
        header.extend(self.names.iter().cloned());
        MetricsTable::new(header, self.rows.clone())
    }

    /// Probe names with their kinds, in column order.
    pub fn probes(&self) -> impl Iterator<Item = (&str, ProbeKind)> {
        self.names
            .iter()
            .map(String::as_str)
            .zip(self.kinds.iter().copied())
    }

    /// The series of probe `name`: `(t_s, value)` per sample.
    pub fn series(&self, name: &str) -> Option<Vec<(f64, f64)>> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| (r[0], r[k + 1])).collect())
    }

    fn sample_if_due(&mut self, sim: &Simulation) {
        let time = sim.time();
        if time + 1e-12 < self.next_sample {
            return;
        }
        let mut row = Vec::with_capacity(self.kinds.len() + 1);
        row.push(time);
        row.extend(self.kinds.iter().map(|kind| match *kind {
            ProbeKind::Height { x, z } => water_height(sim, x, z),
            ProbeKind::Pressure { position } => probe_pressure(sim, Vec3::from_array(position)),
        }));
        self.rows.push(row);
        while self.next_sample <= time + 1e-12 {
            self.next_sample += self.interval;
        }
    }
}

impl Metric for ProbeMetrics {
    type Report = ProbeReport;

    fn at_frame(&mut self, sim: &Simulation, _time: f64, _row: &mut FrameRow) {
        self.sample_if_due(sim);
    }

    fn after_step(&mut self, sim: &Simulation, _dt: f32) {
        self.sample_if_due(sim);
    }

    fn report(&self, _sim: &Simulation, _table: &MetricsTable) -> ProbeReport {
        let probe_maxima = self
            .names
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let max = self
                    .rows
                    .iter()
                    .map(|r| r[k + 1])
                    .fold(f64::NEG_INFINITY, f64::max);
                (name.clone(), max)
            })
            .collect();
        ProbeReport {
            probe_samples: self.rows.len(),
            probe_maxima,
        }
    }
}

/// The simulation's density kernel (its support radius was checked when it was built).
fn kernel(sim: &Simulation) -> Option<Poly6> {
    Poly6::new(sim.setup().support_radius).ok()
}

/// A fluid particle's volume `m/ρ0`: its rest volume (the summed density is deficient near a
/// free surface, which would inflate the surface particles' volumes; the fluid is compressed
/// by a small fraction of a per cent elsewhere).
fn fluid_volumes(sim: &Simulation) -> impl Iterator<Item = f32> + '_ {
    let state = sim.fluid().state();
    state
        .masses()
        .iter()
        .zip(state.rest_densities())
        .map(|(&m, &rho0)| m / rho0)
}

/// The water height (m above the tank floor) on the vertical line at `(x, z)`: the integral up
/// the line of the fluid's share of the space the walls leave open (see the module's doc).
pub fn water_height(sim: &Simulation, x: f32, z: f32) -> f64 {
    let Some(w) = kernel(sim) else {
        return 0.0;
    };
    let setup = sim.setup();
    let h = setup.support_radius;
    let horizontal = |p: &Vec3| (p.x - x).powi(2) + (p.z - z).powi(2);
    // (height, squared horizontal distance, volume, is it a wall) of every particle near the
    // line, by height.
    let mut column: Vec<(f32, f32, f32, bool)> = Vec::new();
    let fluid = sim.fluid().state();
    for (p, v) in fluid.positions().iter().zip(fluid_volumes(sim)) {
        if horizontal(p) < h * h {
            column.push((p.y, horizontal(p), v, false));
        }
    }
    let walls = sim.fluid().boundary();
    for (p, &v) in walls.positions().iter().zip(walls.volumes()) {
        if horizontal(p) < h * h {
            column.push((p.y, horizontal(p), v, true));
        }
    }
    column.sort_by(|a, b| a.0.total_cmp(&b.0));
    // The fluid's share of the open space at height y; 1 where walls fill more than three
    // quarters of the kernel (inside a wall or an obstacle, which the scan passes through).
    let wet_fraction = |y: f32| -> f32 {
        let first = column.partition_point(|c| c.0 < y - h);
        let (mut fluid, mut wall) = (0.0f32, 0.0f32);
        for &(cy, r2, v, is_wall) in column[first..].iter().take_while(|c| c.0 <= y + h) {
            let phi = v * w.value_r2(r2 + (cy - y).powi(2));
            if is_wall {
                wall += phi;
            } else {
                fluid += phi;
            }
        }
        let open = 1.0 - wall;
        if open < 0.25 {
            1.0
        } else {
            fluid / open
        }
    };
    let floor = setup.tank_min.y;
    let step = 0.25 * setup.fluid_spacing;
    // Up to the lid's face in a closed tank (inside the lid is no water).
    let mut top = column.last().map_or(floor, |c| c.0) + h;
    if !sim.setup().open_top {
        top = top.min(setup.tank_max.y);
    }
    let samples = ((top - floor) / step).ceil().max(0.0) as usize;
    // The length of the line where the share is at least one half, with `f` linear between
    // samples.
    let fractions: Vec<f32> = (0..=samples)
        .map(|k| wet_fraction(floor + k as f32 * step))
        .collect();
    let integral: f32 = fractions
        .windows(2)
        .map(|pair| {
            let (a, b) = (pair[0], pair[1]);
            match (a >= 0.5, b >= 0.5) {
                (true, true) => step,
                (false, false) => 0.0,
                (true, false) => (a - 0.5) / (a - b) * step,
                (false, true) => (b - 0.5) / (b - a) * step,
            }
        })
        .sum();
    f64::from(integral)
}

/// The share of a pressure sensor's kernel, `Σ_j V_j W`, the fluid must fill for a reading:
/// a quarter, half of what a sensor on a submerged wall sees (the wall takes the other half).
/// One splash particle fills at most `V W(0)`, 0.2 at `h = 2d`, and makes no reading.
pub const MIN_SENSOR_FILL: f64 = 0.25;

/// The Shepard-normalised fluid pressure at `point` (Pa): 0 where the fluid fills less than
/// [`MIN_SENSOR_FILL`] of the kernel (see the module's doc).
pub fn probe_pressure(sim: &Simulation, point: Vec3) -> f64 {
    let Some(w) = kernel(sim) else {
        return 0.0;
    };
    let h2 = sim.setup().support_radius.powi(2);
    let fluid = sim.fluid().state();
    let (mut weighted, mut weights) = (0.0f64, 0.0f64);
    for ((p, &pressure), v) in fluid
        .positions()
        .iter()
        .zip(fluid.pressures())
        .zip(fluid_volumes(sim))
    {
        let r2 = (*p - point).length_squared();
        if r2 < h2 {
            let weight = f64::from(v * w.value_r2(r2));
            weighted += weight * f64::from(pressure);
            weights += weight;
        }
    }
    if weights >= MIN_SENSOR_FILL {
        weighted / weights
    } else {
        0.0
    }
}
