//! Static boundary particles after Akinci et al. 2012.

use crate::error::check_positive;
use crate::error::FluidError;
use glam::Vec3;
use springsph_kernels::{Poly6, SmoothingKernel};
use springsph_neighbors::NeighborSearch;

/// Static wall particles with a volume `V_b` each. A fluid particle `i` sees wall particle `b`
/// as mass `ψ_b = ρ0_i V_b` in its density sum and as a mirror of itself (pressure `p_i`,
/// density `ρ_i`) in its pressure force (Akinci et al. 2012), so walls push back as hard as the
/// fluid presses.
///
/// Two ways to set the volumes:
/// - [`Boundary::new`], Akinci's `V_b = 1 / Σ_b' W(x_b − x_b')` over wall neighbours (`b`
///   included): meant for a *single* layer of wall particles, whose missing neighbours it
///   compensates with larger volumes.
/// - [`Boundary::with_volume`], one volume for all, normally the fluid lattice's `m/ρ0`: for
///   walls of as many layers as the support needs (two for `h = 2d`), sampled like the fluid,
///   so a fluid particle by a wall sees the same density as one deep inside. This is what the
///   scenes use. Measured (`a_resting_block_without_gravity_stays_at_rest`: a 0.1 m cube of
///   water filling a closed tank, no gravity, d = 1 cm, h = 2d, 200 steps): two layers with the
///   lattice volume keep every particle below 10⁻³ m/s; one layer with Akinci volumes lets
///   spurious speeds reach about 7 m/s with this stiff state equation, because the
///   single-layer compensation leaves density errors of a few per cent next to the wall.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Boundary {
    positions: Vec<Vec3>,
    volumes: Vec<f32>,
    /// Per-particle multiplier of `FluidParams::boundary_viscosity` (1 by default).
    friction: Vec<f32>,
}

impl Boundary {
    /// Wall particles at `positions` with Akinci volumes from the poly6 kernel of support
    /// `support_radius` (m): for single-layer walls.
    pub fn new(positions: Vec<Vec3>, support_radius: f32) -> Result<Self, FluidError> {
        let volumes = akinci_volumes(&positions, support_radius)?;
        let friction = vec![1.0; positions.len()];
        Ok(Self {
            positions,
            volumes,
            friction,
        })
    }

    /// Wall particles at `positions` that all have volume `volume` (m³).
    pub fn with_volume(positions: Vec<Vec3>, volume: f32) -> Result<Self, FluidError> {
        check_positive("wall volume", volume)?;
        let volumes = vec![volume; positions.len()];
        let friction = vec![1.0; positions.len()];
        Ok(Self {
            positions,
            volumes,
            friction,
        })
    }

    /// Sets per-particle multipliers (each in `[0, 1]`) of the fluid's `boundary_viscosity`:
    /// e.g. a no-slip floor (1) with free-slip side walls (0).
    pub fn with_friction_factors(mut self, factors: Vec<f32>) -> Result<Self, FluidError> {
        if factors.len() != self.positions.len() {
            return Err(FluidError::LengthMismatch {
                name: "friction factors",
                expected: self.positions.len(),
                found: factors.len(),
            });
        }
        if let Some(&bad) = factors.iter().find(|f| !(0.0..=1.0).contains(*f)) {
            return Err(FluidError::InvalidParameter {
                name: "friction factor",
                value: f64::from(bad),
                rule: "must be in [0, 1]",
            });
        }
        self.friction = factors;
        Ok(self)
    }

    /// Per-particle multipliers of the boundary viscosity.
    pub fn friction_factors(&self) -> &[f32] {
        &self.friction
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

    /// Puts the particles into the order of `perm` (new → old).
    pub(crate) fn permute(
        &mut self,
        perm: &springsph_neighbors::Permutation,
    ) -> Result<(), FluidError> {
        perm.apply_all(&mut [&mut self.positions, &mut self.volumes, &mut self.friction])?;
        Ok(())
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

/// Akinci et al. 2012 volumes `V_b = 1 / Σ_b' W_poly6(x_b − x_b')` over the particles within
/// `support_radius` (m), `b` itself included: the volume that lets a one-layer sampling of a
/// surface stand for the solid behind it.
pub fn akinci_volumes(positions: &[Vec3], support_radius: f32) -> Result<Vec<f32>, FluidError> {
    check_positive("support_radius", support_radius)?;
    let poly6 = Poly6::new(support_radius)?;
    let mut search = NeighborSearch::new(support_radius)?;
    let set = search.add_set();
    search.enable_search(set, &[set])?;
    search.update(&[positions])?;
    let list = search.neighbors(set, set)?;
    let w0 = poly6.value_r2(0.0);
    Ok((0..positions.len())
        .map(|b| {
            let sum: f32 = list
                .neighbors(b)
                .iter()
                .map(|&c| poly6.value(positions[b] - positions[c as usize]))
                .sum();
            1.0 / (w0 + sum)
        })
        .collect())
}
