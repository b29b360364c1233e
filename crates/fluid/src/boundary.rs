//! Static boundary particles after Akinci et al. 2012.

use crate::{check_positive, FluidError};
use glam::Vec3;
use springsph_kernels::{Poly6, SmoothingKernel};
use springsph_neighbors::NeighborSearch;

/// Static wall particles with their volumes `V_b = 1 / Σ_b' W(x_b − x_b')` (the sum over wall
/// neighbours within the support, `b` itself included). A fluid particle `i` sees wall particle
/// `b` as mass `ψ_b = ρ0_i V_b` in its density sum and as a mirror of itself (pressure `p_i`,
/// density `ρ_i`) in its pressure force, so walls push back as hard as the fluid presses and
/// sparse or single-layer walls are compensated by larger volumes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Boundary {
    positions: Vec<Vec3>,
    volumes: Vec<f32>,
}

impl Boundary {
    /// Wall particles at `positions`, volumes computed with the poly6 kernel of support
    /// `support_radius` (m).
    pub fn new(positions: Vec<Vec3>, support_radius: f32) -> Result<Self, FluidError> {
        check_positive("support_radius", support_radius)?;
        let poly6 = Poly6::new(support_radius)?;
        let mut search = NeighborSearch::new(support_radius)?;
        let set = search.add_set();
        search.enable_search(set, &[set])?;
        search.update(&[&positions])?;
        let list = search.neighbors(set, set)?;
        let w0 = poly6.value_r2(0.0);
        let volumes = (0..positions.len())
            .map(|b| {
                let sum: f32 = list
                    .neighbors(b)
                    .iter()
                    .map(|&c| poly6.value(positions[b] - positions[c as usize]))
                    .sum();
                1.0 / (w0 + sum)
            })
            .collect();
        Ok(Self { positions, volumes })
    }

    /// No walls.
    pub fn empty() -> Self {
        Self::default()
    }

    /// Number of wall particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True with no wall particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Wall particle positions (m).
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Wall particle volumes (m³).
    pub fn volumes(&self) -> &[f32] {
        &self.volumes
    }
}
