//! Per-step buffers of the solvers, kept and reused between steps.

use super::pair_groups::PairGroups;
use super::records::{pack_with_weights, ForceRecord};
use crate::boundary::Boundary;
use crate::state::FluidState;
use glam::{Vec3, Vec4};
use rayon::prelude::*;

/// What the force pass reads of each fluid particle as a neighbour, computed once per step
/// after the densities, so that the pass divides per particle, not per pair.
#[derive(Debug, Default)]
pub(crate) struct PairTerms {
    /// `(x, p/ρ²)` (or `(x, p)` for Müller's pressure force) and `(v, m/ρ)`, packed.
    pub(crate) records: Vec<ForceRecord>,
    /// The mass (kg) every particle has, if they all have the same (the usual case): the
    /// symmetric pressure force then splats it instead of gathering four masses per quad,
    /// the same values either way.
    pub(crate) common_mass: Option<f32>,
}

impl PairTerms {
    /// This step's records; they carry `p/ρ²` (Pa·m⁶/kg²), or `p` (Pa) with `muller`.
    pub(crate) fn update(&mut self, state: &FluidState, muller: bool) {
        self.records.resize(state.len(), ForceRecord::default());
        // The records and whether every mass is the first one's, in one pass.
        let first = state.masses.first().map(|m| m.to_bits());
        let all_equal = self
            .records
            .par_iter_mut()
            .enumerate()
            .map(|(i, record)| {
                let inv_rho = 1.0 / state.densities[i];
                let p = state.pressures[i];
                let q = if muller { p } else { p * inv_rho * inv_rho };
                *record = ForceRecord {
                    position_and_pressure: state.positions[i].extend(q),
                    velocity_and_volume: state.velocities[i].extend(state.masses[i] * inv_rho),
                };
                Some(state.masses[i].to_bits()) == first
            })
            .reduce(|| true, |a, b| a && b);
        self.common_mass = state.masses.first().copied().filter(|_| all_equal);
    }
}

/// The walls packed for the WCSPH passes, which load four wall neighbours' records and
/// transpose them into lanes, as they do the fluid's, instead of gathering each value on its
/// own: the same values, so the same sums.
#[derive(Debug, Default)]
pub(crate) struct WallRecords {
    /// `(x, V)` of each wall particle (m, m³), in the solver's wall order; the walls are
    /// static, so it is packed once.
    pub(crate) geometry: Vec<Vec4>,
    /// `(ρ, p, friction factor, 0)` of each wall particle this step (kg/m³, Pa, 1).
    pub(crate) state: Vec<Vec4>,
}

impl WallRecords {
    /// The geometry records of `boundary`; the state ones come with each [`update`](Self::update).
    pub(crate) fn new(boundary: &Boundary) -> Self {
        let mut geometry = Vec::new();
        pack_with_weights(boundary.positions(), boundary.volumes(), &mut geometry);
        Self {
            geometry,
            state: Vec::new(),
        }
    }

    /// This step's state records from the walls' `densities` and `pressures`.
    pub(crate) fn update(&mut self, boundary: &Boundary, densities: &[f32], pressures: &[f32]) {
        let friction = boundary.friction_factors();
        self.state.resize(densities.len(), Vec4::ZERO);
        self.state
            .par_iter_mut()
            .zip(densities.par_iter().zip(pressures))
            .zip(friction.par_iter())
            .for_each(|((record, (&rho, &p)), &f)| *record = Vec4::new(rho, p, f, 0.0));
    }
}

/// Buffers of the IISPH step, reused from step to step.
#[derive(Debug, Default)]
pub(crate) struct IisphScratch {
    /// Advected velocities `v*` (m/s) with the mass `m` (kg) as `w`, what the set-up reads
    /// of a neighbour, loaded four at a time as lanes.
    pub(crate) advected: Vec<Vec4>,
    /// Source terms `s_i` (kg/m³).
    pub(crate) source: Vec<f32>,
    /// Diagonal `a_ii` (kg/m³ per Pa).
    pub(crate) diagonal: Vec<f32>,
    /// `B_i = Σ_k ψ_k ∇W_ik` over walls and partners (kg/m⁴).
    pub(crate) boundary_gradient: Vec<Vec3>,
    /// Pressure accelerations `a^p` (m/s²), `w` zero (so four load as lanes).
    pub(crate) pressure_acceleration: Vec<Vec4>,
    /// The iterate `p` (Pa).
    pub(crate) pressure: Vec<f32>,
    /// The iterate before `pressure` (Pa), for the Chebyshev extrapolation.
    pub(crate) previous_pressure: Vec<f32>,
    /// Per-particle compression of the last iteration.
    pub(crate) compression: Vec<f32>,
    /// The fluid pairs in groups of four with `m_j ∇W_ij` by lanes: computed once per step,
    /// read by the set-up and every iteration.
    pub(crate) pairs: PairGroups,
    /// `(v, m/ρ)` of each particle (m/s, m³), what the viscosity reads of a neighbour, loaded
    /// four at a time as lanes.
    pub(crate) velocity_volume: Vec<Vec4>,
    /// `p/ρ²` of the current iterate.
    pub(crate) pressure_over_density2: Vec<f32>,
}
