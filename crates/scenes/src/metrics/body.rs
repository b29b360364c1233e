//! What every scene with a body measures of it: fluid on the wrong side of it (as its layout
//! defines: below a sheet, inside a solid, through a bell), its centroid, its springs' stretch
//! and the length-ratio densities.

use super::falling_box::{free_surface_of, inside_solid, submerged_fraction};
use super::jellyfish::BellCrossings;
use super::membrane::{below_membrane, largest_stretch};
use super::metric::{FrameRow, Metric, MetricsTable};
use crate::points::centroid;
use crate::simulation::{BodyLayout, Simulation};
use serde::{Deserialize, Serialize};

/// The bodies' metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyMetrics {
    /// Each bell's crossings, checked every step (`None` for the other bodies).
    crossings: Vec<Option<BellCrossings>>,
    max_penetrated: usize,
    max_stretch: f32,
    min_l_dens: f32,
    max_l_dens: f32,
    min_contact: f32,
}

/// The bodies over the run (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodyReport {
    /// How many bodies the scene has.
    pub bodies: usize,
    /// Fluid particles on the wrong side of a body at the end, summed over the bodies (see the
    /// crate docs).
    pub penetrated_fluid_particles: usize,
    /// The most of those at any output frame.
    pub max_penetrated_fluid_particles: usize,
    /// Largest `|r|/r0` over every body's springs and the output frames.
    pub max_body_stretch: f32,
    /// Smallest `L_dens` over the output frames.
    pub min_length_ratio_density: f32,
    /// Largest `L_dens` over the output frames.
    pub max_length_ratio_density: f32,
    /// Whether the length-ratio threshold was on.
    pub length_ratio_threshold: bool,
    /// The smallest distance over the output frames between two body particles (of one body
    /// or of two) that no spring joins and that are at least 3 springs apart
    /// (`CoupledSimulation::closest_contact`); `null` when no such pair ever came within the
    /// support radius (m).
    pub min_contact_distance_m: f32,
    /// The bodies' particle spacing l0, the smallest where they differ (m): contact keeps
    /// particles about this far apart.
    pub body_spacing_m: f32,
}

impl BodyMetrics {
    /// For the bodies of `sim` as built (a bell's crossings start from its rest shape).
    pub fn new(sim: &Simulation) -> Self {
        let setup = sim.setup();
        let crossings = sim
            .layouts()
            .iter()
            .zip(sim.bodies())
            .zip(&setup.body_spacings)
            .map(|((layout, body), &l0)| match layout {
                BodyLayout::Bell { centre, .. } => Some(BellCrossings::new(
                    body.state().positions(),
                    *centre,
                    l0,
                    setup.support_radius,
                    sim.fluid().state().len(),
                )),
                _ => None,
            })
            .collect();
        Self {
            crossings,
            max_penetrated: 0,
            max_stretch: 1.0,
            min_l_dens: 1.0,
            max_l_dens: 1.0,
            min_contact: f32::INFINITY,
        }
    }

    /// Fluid particles on the wrong side of body `k` now.
    fn penetrated_by(&self, sim: &Simulation, k: usize) -> usize {
        let fluid = sim.fluid().state().positions();
        let positions = sim.bodies()[k].state().positions();
        let l0 = sim.setup().body_spacings[k];
        match &sim.layouts()[k] {
            BodyLayout::Box { interior } => inside_solid(fluid, positions, interior, l0),
            BodyLayout::Bell { .. } => self.crossings[k].as_ref().map_or(0, BellCrossings::crossed),
            BodyLayout::Sheet => below_membrane(fluid, positions, l0),
            BodyLayout::Surface => 0,
        }
    }

    /// Fluid particles on the wrong side of any body now, summed over the bodies.
    fn penetrated(&self, sim: &Simulation) -> usize {
        (0..sim.bodies().len())
            .map(|k| self.penetrated_by(sim, k))
            .sum()
    }
}

/// Bodies with a centroid column of their own in `metrics.csv`; the others count in the
/// summed and extreme columns only.
pub const CENTROID_COLUMNS: usize = 8;

/// The name of body `k`'s centroid column: `body_centroid_y_m` for the first body,
/// `body_K_centroid_y_m` for the next seven; `None` past [`CENTROID_COLUMNS`].
pub fn centroid_column(k: usize) -> Option<&'static str> {
    const NAMES: [&str; 8] = [
        "body_centroid_y_m",
        "body_1_centroid_y_m",
        "body_2_centroid_y_m",
        "body_3_centroid_y_m",
        "body_4_centroid_y_m",
        "body_5_centroid_y_m",
        "body_6_centroid_y_m",
        "body_7_centroid_y_m",
    ];
    NAMES.get(k).copied()
}

impl Metric for BodyMetrics {
    type Report = BodyReport;

    fn at_frame(&mut self, sim: &Simulation, _time: f64, row: &mut FrameRow) {
        if sim.bodies().is_empty() {
            return;
        }
        let penetrated = self.penetrated(sim);
        for (k, body) in sim.bodies().iter().enumerate() {
            let positions = body.state().positions();
            if let Some(name) = centroid_column(k) {
                row.push((name, centroid(positions).y));
            }
            if k == 0 {
                if let BodyLayout::Box { .. } = sim.layouts()[0] {
                    let fraction = free_surface_of(sim).map_or(f64::NAN, |s| {
                        submerged_fraction(positions, s, sim.setup().body_spacings[0])
                    });
                    row.push(("submerged_fraction", fraction));
                }
            }
        }
        self.max_penetrated = self.max_penetrated.max(penetrated);
        let stretch = largest_stretch(sim);
        self.max_stretch = self.max_stretch.max(stretch);
        let l = sim.coupled().length_ratio_densities();
        let (lo, hi) = l.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |a, &v| {
            (a.0.min(v), a.1.max(v))
        });
        if !l.is_empty() {
            self.min_l_dens = self.min_l_dens.min(lo);
            self.max_l_dens = self.max_l_dens.max(hi);
        }
        let contact = sim.coupled().closest_contact();
        self.min_contact = self.min_contact.min(contact);
        row.extend([
            ("penetrated_fluid_particles", penetrated as f64),
            ("max_body_stretch", f64::from(stretch)),
            ("min_length_ratio_density", f64::from(lo)),
            ("contact_distance_m", f64::from(contact)),
        ]);
    }

    fn after_step(&mut self, sim: &Simulation, _dt: f32) {
        let s = sim.fluid().state();
        for (c, body) in self.crossings.iter_mut().zip(sim.bodies()) {
            if let Some(c) = c {
                c.update(s.positions(), s.ids(), body.state().positions());
            }
        }
    }

    fn report(&self, sim: &Simulation, _table: &MetricsTable) -> BodyReport {
        BodyReport {
            bodies: sim.bodies().len(),
            penetrated_fluid_particles: self.penetrated(sim),
            max_penetrated_fluid_particles: self.max_penetrated,
            max_body_stretch: self.max_stretch,
            min_length_ratio_density: self.min_l_dens,
            max_length_ratio_density: self.max_l_dens,
            length_ratio_threshold: sim.coupled().params().length_ratio_threshold,
            min_contact_distance_m: self.min_contact,
            body_spacing_m: sim
                .setup()
                .body_spacings
                .iter()
                .copied()
                .fold(f32::INFINITY, f32::min),
        }
    }
}
