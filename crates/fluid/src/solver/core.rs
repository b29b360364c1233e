//! The solver's state, and the parts of a step both pressure solvers share.

use super::kernel_set::Kernels;
use super::lanes::LaneGradient;
use super::scratch::{IisphScratch, PairTerms, WallRecords};
use super::walls::{wall_density_and_pressure, Walls};
use crate::boundary::Boundary;
use crate::error::FluidError;
use crate::params::{FluidParams, TimeStepPolicy};
use crate::partner::{PartnerParticles, PartnerSet, PartnerView};
use crate::state::FluidState;
use crate::timing::PhaseTimes;
use glam::{Vec3, Vec4};
use rayon::prelude::*;
use springsph_neighbors::{NeighborSearch, SetId};

/// What limited a step's size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepLimit {
    /// A fixed step was asked for.
    Fixed,
    /// The CFL condition (particle and sound speed).
    Cfl,
    /// The force (acceleration) condition.
    Force,
    /// The viscous diffusion condition.
    Viscosity,
    /// The policy's upper bound.
    MaxDt,
    /// The policy's lower bound: the conditions asked for less, so the step may be unstable.
    MinDt,
}

/// The outcome of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// The step taken (s).
    pub dt: f32,
    /// What chose it.
    pub limit: StepLimit,
    /// Simulated time after the step (s).
    pub time: f64,
    /// Pressure iterations of the incompressible solver (0 for WCSPH).
    pub pressure_iterations: u32,
}

/// A weakly compressible SPH fluid in a static boundary. See the crate documentation.
#[derive(Debug)]
pub struct FluidSolver {
    pub(super) params: FluidParams,
    pub(super) kernels: Kernels,
    pub(super) state: FluidState,
    pub(super) boundary: Boundary,
    pub(super) search: NeighborSearch,
    pub(super) fluid_set: SetId,
    pub(super) wall_set: SetId,
    /// Each wall particle's density from the walls alone, `ρ0 Σ_b' V_b' W_bb'` (self included).
    pub(super) wall_base_density: Vec<f32>,
    pub(super) wall_densities: Vec<f32>,
    pub(super) wall_pressures: Vec<f32>,
    /// Per fluid particle, this step: the force pass's packed records, with `p/ρ²` and `m/ρ`
    /// so that the pass divides per particle, not per pair.
    pub(super) pair_terms: PairTerms,
    /// Per fluid particle, this step: `(x, m)` packed for the density sums
    /// (`records::pack_with_weights`).
    pub(super) density_records: Vec<Vec4>,
    /// The walls packed for the WCSPH passes.
    pub(super) wall_records: WallRecords,
    pub(super) velocity_damping: f32,
    pub(super) partners: Option<PartnerSet>,
    pub(super) time: f64,
    pub(super) steps: u64,
    pub(super) phase_times: PhaseTimes,
    pub(super) iisph: IisphScratch,
    /// The largest particle speed (m/s) as the last step (or restore) left the velocities.
    pub(super) last_step_max_speed: f32,
}

impl FluidSolver {
    /// Wall and partner densities and pressures from this step's fluid (see
    /// `wall_density_and_pressure` and `partner_pressures`).
    pub(super) fn boundary_pressures(
        &mut self,
        partners: Option<&PartnerParticles<'_>>,
    ) -> Result<(), FluidError> {
        if let (Some(partner), Some(input)) = (self.partners.as_mut(), partners) {
            crate::partner::partner_pressures(
                &self.params,
                &self.kernels,
                &self.state,
                &self.search,
                self.fluid_set,
                partner,
                input,
            )?;
        }
        wall_density_and_pressure(
            &self.params,
            &self.kernels,
            &self.state,
            &self.boundary,
            self.search.neighbors(self.wall_set, self.fluid_set)?,
            &self.wall_base_density,
            &mut self.wall_densities,
            &mut self.wall_pressures,
        );
        Ok(())
    }

    /// The SPH forces on the partners, if any, with the fluid's pairs as `fluid_pairs` says.
    pub(super) fn compute_partner_forces(
        &mut self,
        partners: Option<&PartnerParticles<'_>>,
        fluid_pairs: crate::partner::FluidPairs,
        gradient: &impl LaneGradient,
    ) -> Result<(), FluidError> {
        if let (Some(partner), Some(input)) = (self.partners.as_mut(), partners) {
            crate::partner::partner_forces(
                &self.params,
                (gradient, &self.kernels.viscosity),
                &self.state,
                Walls {
                    boundary: &self.boundary,
                    densities: &self.wall_densities,
                    pressures: &self.wall_pressures,
                },
                &self.search,
                (self.fluid_set, self.wall_set),
                partner,
                input,
                fluid_pairs,
            )?;
        }
        Ok(())
    }

    pub(super) fn choose_dt(&self) -> (f32, StepLimit) {
        match self.params.time_step {
            TimeStepPolicy::Fixed { dt } => (dt, StepLimit::Fixed),
            TimeStepPolicy::Adaptive {
                cfl,
                min_dt,
                max_dt,
            } => {
                let d = self.params.particle_spacing;
                let v_max = max_length(&self.state.velocities);
                let a_max = max_length(&self.state.accelerations);
                let mut best = (max_dt, StepLimit::MaxDt);
                let mut consider = |dt: f32, limit| {
                    if dt < best.0 {
                        best = (dt, limit);
                    }
                };
                if self.params.solver.is_incompressible() {
                    // No sound speed: the flow alone limits the step.
                    if v_max > 0.0 {
                        consider(cfl * d / v_max, StepLimit::Cfl);
                    }
                } else {
                    consider(cfl * d / (self.params.sound_speed + v_max), StepLimit::Cfl);
                }
                if a_max > 0.0 {
                    consider(0.25 * (d / a_max).sqrt(), StepLimit::Force);
                }
                if self.params.viscosity > 0.0 {
                    let nu = self.params.viscosity / self.params.rest_density;
                    consider(0.125 * d * d / nu, StepLimit::Viscosity);
                }
                if best.0 < min_dt {
                    (min_dt, StepLimit::MinDt)
                } else {
                    best
                }
            }
        }
    }

    pub(super) fn check_finite(&self) -> Result<(), FluidError> {
        let bad = |quantity: &'static str, index: usize| FluidError::Diverged {
            quantity,
            index,
            id: self.state.ids[index],
            step: self.steps,
            time: self.time,
        };
        if let Some(i) = self
            .state
            .positions
            .par_iter()
            .position_first(|p| !p.is_finite())
        {
            return Err(bad("position", i));
        }
        if let Some(i) = self
            .state
            .velocities
            .par_iter()
            .position_first(|v| !v.is_finite())
        {
            return Err(bad("velocity", i));
        }
        Ok(())
    }
}

/// The fluid passes' view of the partners, if there are any this step.
pub(super) fn partner_view<'a>(
    search: &'a NeighborSearch,
    fluid_set: SetId,
    partner: &'a Option<crate::partner::PartnerSet>,
    input: &Option<PartnerParticles<'a>>,
) -> Result<Option<PartnerView<'a>>, FluidError> {
    Ok(match (partner, input) {
        (Some(partner), Some(input)) => Some(PartnerView {
            lists: search.neighbors(fluid_set, partner.set)?,
            positions: input.positions,
            velocities: input.velocities,
            masses: &partner.scaled_masses,
            viscous_masses: &partner.masses,
            densities: &partner.densities,
            pressures: &partner.pressures,
        }),
        _ => None,
    })
}

/// Largest `|v|` of a slice (0 for an empty one); a maximum, so independent of thread count.
pub(super) fn max_length(values: &[Vec3]) -> f32 {
    values
        .par_iter()
        .map(|v| v.length_squared())
        .reduce(|| 0.0, f32::max)
        .sqrt()
}

/// Symplectic Euler: `v += a dt`, then `x += v dt`.
///
/// With `damping > 0` (1/s) the new velocity is also multiplied by `1/(1 + damping·dt)`
/// (implicit drag, stable for any step): a settling aid, zero by default.
/// Returns whether every new position and velocity is finite, and the largest new `|v|²`
/// (m²/s²; a maximum, so independent of thread count): the same pass finds both.
pub(super) fn integrate(state: &mut FluidState, dt: f32, damping: f32) -> (bool, f32) {
    let keep = 1.0 / (1.0 + damping * dt);
    state
        .velocities
        .par_iter_mut()
        .zip(state.positions.par_iter_mut())
        .zip(state.accelerations.par_iter())
        .with_min_len(1024)
        .map(|((v, x), a)| {
            *v = (*v + *a * dt) * keep;
            *x += *v * dt;
            (x.is_finite() & v.is_finite(), v.length_squared())
        })
        .reduce(|| (true, 0.0), |a, b| (a.0 & b.0, a.1.max(b.1)))
}
