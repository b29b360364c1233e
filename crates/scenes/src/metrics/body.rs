//! What every scene with a body measures of it: fluid on the wrong side of it (as its layout
//! defines: below a sheet, inside a solid, through a bell), its centroid, its springs' stretch
//! and the length-ratio densities.

use super::falling_box::{free_surface_of, inside_solid, submerged_fraction};
use super::jellyfish::BellCrossings;
use super::membrane::below_membrane;
use super::probe::{FrameRow, Metric, MetricsTable};
use crate::points::centroid;
use crate::simulation::{BodyLayout, Simulation};
use serde::{Deserialize, Serialize};

/// The body's metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyMetrics {
    /// A bell's crossings, checked every step.
    crossings: Option<BellCrossings>,
    max_penetrated: usize,
    max_stretch: f32,
    min_l_dens: f32,
    max_l_dens: f32,
}

/// The body over the run (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodyReport {
    /// Fluid particles on the wrong side of the body at the end (see the crate docs).
    pub penetrated_fluid_particles: usize,
    /// The most of those at any output frame.
    pub max_penetrated_fluid_particles: usize,
    /// Largest `|r|/r0` over springs and output frames.
    pub max_body_stretch: f32,
    /// Smallest `L_dens` over the output frames.
    pub min_length_ratio_density: f32,
    /// Largest `L_dens` over the output frames.
    pub max_length_ratio_density: f32,
    /// Whether the length-ratio threshold was on.
    pub length_ratio_threshold: bool,
}

impl BodyMetrics {
    /// For the body of `sim` as built (a bell's crossings start from its rest shape).
    pub fn new(sim: &Simulation) -> Self {
        let crossings = match (sim.layout(), sim.body()) {
            (Some(BodyLayout::Bell { centre, .. }), Some(b)) => Some(BellCrossings::new(
                b.state().positions(),
                *centre,
                sim.setup().body_spacing,
                sim.setup().support_radius,
                sim.fluid().state().len(),
            )),
            _ => None,
        };
        Self {
            crossings,
            max_penetrated: 0,
            max_stretch: 1.0,
            min_l_dens: 1.0,
            max_l_dens: 1.0,
        }
    }

    /// Fluid particles on the wrong side of the body now.
    fn penetrated(&self, sim: &Simulation) -> usize {
        let (Some(body), Some(layout)) = (sim.body(), sim.layout()) else {
            return 0;
        };
        let fluid = sim.fluid().state().positions();
        let (positions, l0) = (body.state().positions(), sim.setup().body_spacing);
        match layout {
            BodyLayout::Box { interior } => inside_solid(fluid, positions, interior, l0),
            BodyLayout::Bell { .. } => self.crossings.as_ref().map_or(0, BellCrossings::crossed),
            BodyLayout::Sheet => below_membrane(fluid, positions, l0),
        }
    }
}

impl Metric for BodyMetrics {
    type Report = BodyReport;

    fn at_frame(&mut self, sim: &Simulation, _time: f64, row: &mut FrameRow) {
        let Some(body) = sim.body() else {
            return;
        };
        let positions = body.state().positions();
        let penetrated = self.penetrated(sim);
        row.push(("body_centroid_y_m", centroid(positions).y));
        if let Some(BodyLayout::Box { .. }) = sim.layout() {
            let fraction = free_surface_of(sim).map_or(f64::NAN, |s| {
                submerged_fraction(positions, s, sim.setup().body_spacing)
            });
            row.push(("submerged_fraction", fraction));
        }
        self.max_penetrated = self.max_penetrated.max(penetrated);
        let stretch = body.springs().max_stretch(positions).unwrap_or(1.0);
        self.max_stretch = self.max_stretch.max(stretch);
        let l = sim.coupled().length_ratio_densities();
        let (lo, hi) = l.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |a, &v| {
            (a.0.min(v), a.1.max(v))
        });
        if !l.is_empty() {
            self.min_l_dens = self.min_l_dens.min(lo);
            self.max_l_dens = self.max_l_dens.max(hi);
        }
        row.extend([
            ("penetrated_fluid_particles", penetrated as f64),
            ("max_body_stretch", f64::from(stretch)),
            ("min_length_ratio_density", f64::from(lo)),
        ]);
    }

    fn after_step(&mut self, sim: &Simulation, _dt: f32) {
        if let (Some(c), Some(body)) = (self.crossings.as_mut(), sim.body()) {
            let s = sim.fluid().state();
            c.update(s.positions(), s.ids(), body.state().positions());
        }
    }

    fn report(&self, sim: &Simulation, _table: &MetricsTable) -> BodyReport {
        BodyReport {
            penetrated_fluid_particles: self.penetrated(sim),
            max_penetrated_fluid_particles: self.max_penetrated,
            max_body_stretch: self.max_stretch,
            min_length_ratio_density: self.min_l_dens,
            max_length_ratio_density: self.max_l_dens,
            length_ratio_threshold: sim.coupled().params().length_ratio_threshold,
        }
    }
}
