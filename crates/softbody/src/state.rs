//! The structure-of-arrays body state.

use crate::error::check_positive;
use crate::error::BodyError;
use glam::Vec3;

/// SoA body particle state; all arrays have one entry per particle.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BodyState {
    pub(crate) positions: Vec<Vec3>,
    pub(crate) velocities: Vec<Vec3>,
    pub(crate) masses: Vec<f32>,
    pub(crate) fixed: Vec<bool>,
    pub(crate) ids: Vec<u32>,
    pub(crate) external_forces: Vec<Vec3>,
}

impl BodyState {
    /// Particles at rest at `positions`, each of mass `mass` (kg), none fixed, ids `0..n`.
    pub fn new(positions: Vec<Vec3>, mass: f32) -> Result<Self, BodyError> {
        check_positive("mass", mass)?;
        let n = positions.len();
        if n > u32::MAX as usize {
            return Err(BodyError::SizeMismatch {
                name: "particles",
                expected: u32::MAX as usize,
                found: n,
            });
        }
        if let Some(index) = positions.iter().position(|p| !p.is_finite()) {
            return Err(BodyError::Diverged {
                quantity: "position",
                index,
                id: index as u32,
            });
        }
        Ok(Self {
            positions,
            velocities: vec![Vec3::ZERO; n],
            masses: vec![mass; n],
            fixed: vec![false; n],
            ids: (0..n as u32).collect(),
            external_forces: vec![Vec3::ZERO; n],
        })
    }

    /// Marks particles as fixed: they never move and their velocity stays zero.
    pub fn fix(&mut self, indices: &[usize]) -> Result<(), BodyError> {
        if let Some(&bad) = indices.iter().find(|&&i| i >= self.len()) {
            return Err(BodyError::SizeMismatch {
                name: "fixed particle index",
                expected: self.len(),
                found: bad,
            });
        }
        for &i in indices {
            self.fixed[i] = true;
            self.velocities[i] = Vec3::ZERO;
        }
        Ok(())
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
    /// Fixed flags.
    pub fn fixed(&self) -> &[bool] {
        &self.fixed
    }
    /// Stable ids.
    pub fn ids(&self) -> &[u32] {
        &self.ids
    }
    /// External forces (N) applied at the next step, e.g. fluid pressure from the coupling.
    pub fn external_forces(&self) -> &[Vec3] {
        &self.external_forces
    }
    /// External forces, for the coupling to fill.
    pub fn external_forces_mut(&mut self) -> &mut [Vec3] {
        &mut self.external_forces
    }
    /// Velocities, for editing (fixed particles are reset to zero at the next step).
    pub fn velocities_mut(&mut self) -> &mut [Vec3] {
        &mut self.velocities
    }
    /// Positions, for editing.
    pub fn positions_mut(&mut self) -> &mut [Vec3] {
        &mut self.positions
    }
    /// Masses, for editing (must stay positive).
    pub fn masses_mut(&mut self) -> &mut [f32] {
        &mut self.masses
    }

    pub(crate) fn validate(&self) -> Result<(), BodyError> {
        for &m in &self.masses {
            check_positive("mass", m)?;
        }
        Ok(())
    }
}
