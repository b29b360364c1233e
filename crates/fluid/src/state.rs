//! The structure-of-arrays fluid state.

use crate::error::check_positive;
use crate::error::FluidError;
use glam::Vec3;
use springsph_neighbors::Permutation;

/// SoA fluid particle state. Every array has one entry per particle; the solver keeps them in
/// step (and reorders them together, with `ids` recording each particle's identity).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FluidState {
    pub(crate) positions: Vec<Vec3>,
    pub(crate) velocities: Vec<Vec3>,
    pub(crate) masses: Vec<f32>,
    pub(crate) densities: Vec<f32>,
    pub(crate) pressures: Vec<f32>,
    pub(crate) accelerations: Vec<Vec3>,
    pub(crate) rest_densities: Vec<f32>,
    pub(crate) ids: Vec<u32>,
}

impl FluidState {
    /// Particles at `positions` at rest, each of mass `mass` (kg) and rest density
    /// `rest_density` (kg/m³); ids are `0..n`.
    pub fn new(positions: Vec<Vec3>, mass: f32, rest_density: f32) -> Result<Self, FluidError> {
        check_positive("mass", mass)?;
        check_positive("rest_density", rest_density)?;
        let n = positions.len();
        if n > u32::MAX as usize {
            return Err(FluidError::LengthMismatch {
                name: "positions",
                expected: u32::MAX as usize,
                found: n,
            });
        }
        Ok(Self {
            positions,
            velocities: vec![Vec3::ZERO; n],
            masses: vec![mass; n],
            densities: vec![rest_density; n],
            pressures: vec![0.0; n],
            accelerations: vec![Vec3::ZERO; n],
            rest_densities: vec![rest_density; n],
            ids: (0..n as u32).collect(),
        })
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True with no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Positions (m).
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }
    /// Velocities (m/s).
    pub fn velocities(&self) -> &[Vec3] {
        &self.velocities
    }
    /// Masses (kg).
    pub fn masses(&self) -> &[f32] {
        &self.masses
    }
    /// Densities (kg/m³) from the last step.
    pub fn densities(&self) -> &[f32] {
        &self.densities
    }
    /// Pressures (Pa) from the last step.
    pub fn pressures(&self) -> &[f32] {
        &self.pressures
    }
    /// Accelerations (m/s²) from the last step.
    pub fn accelerations(&self) -> &[Vec3] {
        &self.accelerations
    }
    /// Per-particle rest densities `ρ0_i` (kg/m³).
    pub fn rest_densities(&self) -> &[f32] {
        &self.rest_densities
    }
    /// Stable particle ids (unchanged by reordering).
    pub fn ids(&self) -> &[u32] {
        &self.ids
    }

    /// Positions, for editing in place (the solver checks them for finiteness each step).
    pub fn positions_mut(&mut self) -> &mut [Vec3] {
        &mut self.positions
    }
    /// Velocities, for editing in place.
    pub fn velocities_mut(&mut self) -> &mut [Vec3] {
        &mut self.velocities
    }
    /// Masses, for editing in place.
    pub fn masses_mut(&mut self) -> &mut [f32] {
        &mut self.masses
    }
    /// Per-particle rest densities, for editing in place (the coupling writes them).
    pub fn rest_densities_mut(&mut self) -> &mut [f32] {
        &mut self.rest_densities
    }

    /// Index of the particle with stable id `id`, if present (linear search).
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.ids.iter().position(|&i| i == id)
    }

    /// Checks masses and rest densities are positive and finite.
    pub(crate) fn validate(&self) -> Result<(), FluidError> {
        for &m in &self.masses {
            check_positive("mass", m)?;
        }
        for &r in &self.rest_densities {
            check_positive("rest_density", r)?;
        }
        Ok(())
    }

    /// Reorders every array by `perm`.
    pub(crate) fn permute(&mut self, perm: &Permutation) -> Result<(), FluidError> {
        perm.apply_all(&mut [
            &mut self.positions,
            &mut self.velocities,
            &mut self.masses,
            &mut self.densities,
            &mut self.pressures,
            &mut self.accelerations,
            &mut self.rest_densities,
            &mut self.ids,
        ])?;
        Ok(())
    }
}
