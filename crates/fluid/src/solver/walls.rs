//! Boundary passes: what a wall (or body) particle sees of the fluid, and the walls' densities
//! and pressures.

use super::eos::{density_for_pressure, pressure};
use super::kernel_set::Kernels;
use crate::boundary::Boundary;
use crate::params::FluidParams;
use crate::state::FluidState;
use glam::Vec3;
use rayon::prelude::*;
use springsph_kernels::{Poly6, SmoothingKernel};
use springsph_neighbors::NeighborList;

/// What a boundary (wall or body) particle sees of the fluid around it.
pub(crate) struct FluidSeen {
    /// `base + Σ_f m_f W` (kg/m³), summed in neighbour order from `base`.
    pub(crate) density: f32,
    /// The fluid's pressure extrapolated to the particle (Adami et al. 2012):
    /// `Σ_f (p_f + ρ_f g·(x − x_f)) W / Σ_f W`, 0 without fluid neighbours (Pa).
    pub(crate) extrapolated_pressure: f32,
}

impl FluidSeen {
    /// Sums over the fluid neighbours `neighbors` of a particle at `x`, the density from
    /// `base`; `fluid` is the fluid's positions, masses, densities and pressures.
    pub(crate) fn gather(
        poly6: &Poly6,
        base: f32,
        x: Vec3,
        neighbors: &[u32],
        (positions, masses, densities, pressures): (&[Vec3], &[f32], &[f32], &[f32]),
        gravity: Vec3,
    ) -> Self {
        let (mut density, mut weight, mut p_sum, mut g_sum) = (base, 0.0f32, 0.0f32, 0.0f32);
        for &i in neighbors {
            let i = i as usize;
            let r = x - positions[i];
            let w = poly6.value(r);
            density += masses[i] * w;
            weight += w;
            p_sum += pressures[i] * w;
            g_sum += densities[i] * gravity.dot(r) * w;
        }
        let extrapolated_pressure = if weight > 0.0 {
            (p_sum + g_sum) / weight
        } else {
            0.0
        };
        Self {
            density,
            extrapolated_pressure,
        }
    }
}

/// The walls as the force pass sees them.
pub(crate) struct Walls<'a> {
    pub(crate) boundary: &'a Boundary,
    pub(crate) densities: &'a [f32],
    pub(crate) pressures: &'a [f32],
}

/// Wall densities `ρ_b = ρ0 Σ_b' V_b' W_bb' + Σ_i m_i W_bi` and wall pressures, the larger of
/// - Adami et al. 2012's extrapolation from the fluid, `(Σ_i p_i W_bi + g · Σ_i ρ_i (x_b − x_i)
///   W_bi) / Σ_i W_bi`, which gives the hydrostatic pressure at a floor, and
/// - the state equation at the wall's own density, so a wall pushes back wherever fluid comes
///   closer than the lattice spacing, whatever the fluid particle's pressure (splashing,
///   rarefied particles cannot slip into a wall);
///
/// clamped at zero: walls never pull.
#[multiversion::multiversion(targets("x86_64+avx+avx2"))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn wall_density_and_pressure(
    params: &FluidParams,
    kernels: &Kernels,
    state: &FluidState,
    boundary: &Boundary,
    wall_to_fluid: &NeighborList,
    base: &[f32],
    densities: &mut [f32],
    pressures: &mut [f32],
) {
    let poly6 = kernels.poly6;
    let (positions, masses) = (state.positions(), state.masses());
    let (fluid_densities, fluid_pressures) = (state.densities(), state.pressures());
    let gravity = params.gravity_vector();
    let wall_positions = boundary.positions();
    let rest = params.rest_density;
    let mut clamped = params.clone();
    clamped.clamp_negative_pressure = true;
    densities
        .par_iter_mut()
        .zip(pressures.par_iter_mut())
        .enumerate()
        .for_each(|(b, (density, p))| {
            let x = wall_positions[b];
            let seen = FluidSeen::gather(
                &poly6,
                base[b],
                x,
                wall_to_fluid.neighbors(b),
                (positions, masses, fluid_densities, fluid_pressures),
                gravity,
            );
            let rho = seen.density;
            *p = pressure(&clamped, rho, rest)
                .max(seen.extrapolated_pressure)
                .max(0.0);
            // The density that goes with that pressure (inverse state equation).
            *density = density_for_pressure(params, *p, rest);
        });
}
