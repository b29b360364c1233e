//! Partner particles: body particles that take part in the SPH sums (the coupling's side of
//! the fluid), with their own masses and per-particle rest densities.

use crate::error::check_positive;
use crate::error::FluidError;
use crate::params::FluidParams;
use crate::params::PressureForce;
use crate::solver::eos::density_for_pressure;
use crate::solver::kernel_set::Kernels;
use crate::solver::lanes::LaneGradient;
use crate::solver::pairs::{wall_contact_term, PressurePair};
use crate::solver::walls::{FluidSeen, Walls};
use crate::state::FluidState;
use glam::Vec3;
use rayon::prelude::*;
use springsph_kernels::{KernelLaplacian, Viscosity};
use springsph_neighbors::{NeighborList, NeighborSearch, SetId};

/// The partner particles of one step, borrowed from their owner (the soft bodies).
#[derive(Debug, Clone, Copy)]
pub struct PartnerParticles<'a> {
    /// Positions (m).
    pub positions: &'a [Vec3],
    /// Velocities (m/s).
    pub velocities: &'a [Vec3],
    /// SPH volumes `V_b` (m³): in every SPH sum a partner counts as mass `ψ_b = ρ0 V_b` (ρ0 the
    /// fluid's rest density), like a wall particle (Akinci et al. 2012), whatever its physical
    /// mass, so a thin body presents the fluid as much density as the fluid it displaces.
    pub volumes: &'a [f32],
    /// Rest densities, the "density threshold" of each particle (kg/m³): a partner whose
    /// threshold is `L ρ0` counts in the fluid's density and pressure sums with the boundary
    /// mass `ψ_b / L` (see [`PartnerParticles::volumes`]), so a stretched body (`L < 1`)
    /// weighs more to the fluid and holds it off, a compressed one (`L > 1`) less.
    pub rest_densities: &'a [f32],
}

impl PartnerParticles<'_> {
    pub(crate) fn validate(&self) -> Result<(), FluidError> {
        let n = self.positions.len();
        for (name, len) in [
            ("partner velocities", self.velocities.len()),
            ("partner volumes", self.volumes.len()),
            ("partner rest densities", self.rest_densities.len()),
        ] {
            if len != n {
                return Err(FluidError::LengthMismatch {
                    name,
                    expected: n,
                    found: len,
                });
            }
        }
        for &v in self.volumes {
            check_positive("partner volume", v)?;
        }
        for &r in self.rest_densities {
            check_positive("partner rest density", r)?;
        }
        Ok(())
    }
}

/// What the fluid passes need of the partners.
#[derive(Clone, Copy)]
pub(crate) struct PartnerView<'a> {
    /// Fluid → partner neighbour lists.
    pub(crate) lists: &'a NeighborList,
    pub(crate) positions: &'a [Vec3],
    pub(crate) velocities: &'a [Vec3],
    /// Boundary masses in the density and pressure sums, `ψ_b ρ0 / ρ0_b` (threshold-scaled).
    pub(crate) masses: &'a [f32],
    /// Boundary masses in the viscosity sums, `ψ_b = ρ0 V_b` (unscaled).
    pub(crate) viscous_masses: &'a [f32],
    pub(crate) densities: &'a [f32],
    pub(crate) pressures: &'a [f32],
}

/// The solver's partner set and per-step results.
#[derive(Debug)]
pub(crate) struct PartnerSet {
    pub(crate) set: SetId,
    pub(crate) densities: Vec<f32>,
    pub(crate) pressures: Vec<f32>,
    pub(crate) forces: Vec<Vec3>,
    /// The fluid's share of `forces` (N).
    pub(crate) fluid_forces: Vec<Vec3>,
    /// `ψ_b = ρ0 V_b` of the last step.
    pub(crate) masses: Vec<f32>,
    /// `ψ_b ρ0 / ρ0_b`: the masses scaled by the partners' thresholds.
    pub(crate) scaled_masses: Vec<f32>,
}

impl PartnerSet {
    /// `ψ_b = ρ0 V_b` and the threshold-scaled `ψ_b ρ0 / ρ0_b` for this step.
    pub(crate) fn set_masses(&mut self, input: &PartnerParticles<'_>, rest_density: f32) {
        self.masses.clear();
        self.masses
            .extend(input.volumes.iter().map(|v| v * rest_density));
        self.scaled_masses.clear();
        self.scaled_masses.extend(
            self.masses
                .iter()
                .zip(input.rest_densities)
                .map(|(&psi, &rest_b)| psi * rest_density / rest_b),
        );
    }

    pub(crate) fn new(set: SetId) -> Self {
        Self {
            set,
            densities: Vec::new(),
            pressures: Vec::new(),
            forces: Vec::new(),
            fluid_forces: Vec::new(),
            masses: Vec::new(),
            scaled_masses: Vec::new(),
        }
    }
}

/// Partner pressures: the fluid's pressure extrapolated to each partner (Adami et al. 2012,
/// `Σ_f (p_f + ρ_f g·(x_b − x_f)) W / Σ_f W`, as at a wall), clamped at zero, so a body at
/// rest in still water feels the hydrostatic pressure and floats at the depth Archimedes
/// gives. Partners have no state equation of their own: the fluid's pressure near them rises
/// because they count in its density (with their threshold-scaled masses), and that is what
/// holds the fluid off. (A state equation at a thin body's own density would read a stretched
/// sheet's density, which falls as 1/λ², against a threshold that falls as 1/λ³: a pressure
/// `c² ρ0 (1/λ² − 1/λ³)` with no fluid near, 6.8·10⁴ Pa at 10 % stretch with c = 30 m/s,
/// that pushed the fluid off and the sheet apart in its plane.)
///
/// The density kept with it is the one the state equation gives that pressure at the fluid's
/// rest density (as for walls), used in the pair forces.
pub(crate) fn partner_pressures(
    params: &FluidParams,
    kernels: &Kernels,
    fluid: &FluidState,
    search: &NeighborSearch,
    fluid_set: SetId,
    partner: &mut PartnerSet,
    input: &PartnerParticles<'_>,
) -> Result<(), FluidError> {
    let to_fluid = search.neighbors(partner.set, fluid_set)?;
    let n = input.positions.len();
    partner.densities.resize(n, 0.0);
    partner.pressures.resize(n, 0.0);
    let poly6 = kernels.poly6;
    let fluid_arrays = (
        fluid.positions(),
        fluid.masses(),
        fluid.densities(),
        fluid.pressures(),
    );
    let gravity = params.gravity_vector();
    partner
        .densities
        .par_iter_mut()
        .zip(partner.pressures.par_iter_mut())
        .enumerate()
        .for_each(|(b, (density, p))| {
            let seen = FluidSeen::gather(
                &poly6,
                0.0,
                input.positions[b],
                to_fluid.neighbors(b),
                fluid_arrays,
                gravity,
            );
            *p = seen.extrapolated_pressure.max(0.0);
            *density = density_for_pressure(params, *p, params.rest_density);
        });
    Ok(())
}

/// How the fluid's pairs act on partners in [`partner_forces`].
#[derive(Clone, Copy)]
pub(crate) enum FluidPairs {
    /// WCSPH: the symmetric pair form with the partner's extrapolated pressure.
    Wcsph,
    /// IISPH: the partner is a boundary mirroring the fluid particle's pressure,
    /// `F_b = m_i ψ'_b 2 p_i/ρ_i² ∇W_ib`.
    Mirrored,
}

/// SPH forces on the partners (N), the exact opposites of their pairs' forces on the fluid:
/// pressure with the threshold-scaled masses `ψ'_b`, viscosity with the unscaled `ψ_b`, and
/// with WCSPH the walls' contact potential within half a fluid spacing, with the scaled volume
/// `ψ'_b/ρ0` (`fluid_forces`, the fluid's share, kept apart); and from the walls their
/// pressure and contact potential.
#[allow(clippy::too_many_arguments)]
pub(crate) fn partner_forces(
    params: &FluidParams,
    (gradient, viscosity): (&impl LaneGradient, &Viscosity),
    fluid: &FluidState,
    walls: Walls<'_>,
    search: &NeighborSearch,
    (fluid_set, wall_set): (SetId, SetId),
    partner: &mut PartnerSet,
    input: &PartnerParticles<'_>,
    fluid_pairs: FluidPairs,
) -> Result<(), FluidError> {
    let to_fluid = search.neighbors(partner.set, fluid_set)?;
    let to_wall = search.neighbors(partner.set, wall_set)?;
    let n = input.positions.len();
    partner.forces.resize(n, Vec3::ZERO);
    partner.fluid_forces.resize(n, Vec3::ZERO);
    let rest = params.rest_density;
    let muller = params.pressure_force == PressureForce::Muller;
    let mu = params.viscosity;
    let d = params.particle_spacing;
    let contact =
        params.wall_contact_stiffness * params.sound_speed * params.sound_speed / (d * d * d * d);
    let (fx, fv, fm, frho, fp) = (
        fluid.positions(),
        fluid.velocities(),
        fluid.masses(),
        fluid.densities(),
        fluid.pressures(),
    );
    let (wx, wvol) = (walls.boundary.positions(), walls.boundary.volumes());
    let (densities, pressures) = (&partner.densities, &partner.pressures);
    let (psi, scaled) = (&partner.masses, &partner.scaled_masses);
    partner
        .forces
        .par_iter_mut()
        .zip(partner.fluid_forces.par_iter_mut())
        .enumerate()
        .for_each(|(b, (force, fluid_force))| {
            let (x, v, rho, p) = (
                input.positions[b],
                input.velocities[b],
                densities[b],
                pressures[b],
            );
            let pairing = PressurePair::new(muller, p, rho);
            let pair = |m_j: f32, rho_j: f32, p_j: f32| pairing.factor(m_j, rho_j, p_j);
            let mut pressure_sum = Vec3::ZERO;
            let mut viscous_sum = Vec3::ZERO;
            let mut fluid_contact = Vec3::ZERO;
            for &i in to_fluid.neighbors(b) {
                let i = i as usize;
                let r = x - fx[i];
                if let FluidPairs::Wcsph = fluid_pairs {
                    fluid_contact += wall_contact_term(r, 0.5 * d, fm[i]);
                }
                pressure_sum += gradient.gradient1(r)
                    * match fluid_pairs {
                        FluidPairs::Wcsph => pair(fm[i], frho[i], fp[i]),
                        FluidPairs::Mirrored => fm[i] * 2.0 * fp[i] / (frho[i] * frho[i]),
                    };
                if mu > 0.0 {
                    viscous_sum += (fv[i] - v) * (fm[i] / frho[i] * viscosity.laplacian(r));
                }
            }
            let viscous_factor = match fluid_pairs {
                FluidPairs::Wcsph => mu / rho,
                FluidPairs::Mirrored => mu / rest,
            };
            *fluid_force = -pressure_sum * scaled[b]
                + fluid_contact * (contact * scaled[b] / rest)
                + viscous_sum * (viscous_factor * psi[b]);
            let mut wall_pressure = Vec3::ZERO;
            let mut wall_contact = Vec3::ZERO;
            for &w in to_wall.neighbors(b) {
                let w = w as usize;
                let r = x - wx[w];
                wall_contact += wall_contact_term(r, d, wvol[w]);
                wall_pressure += gradient.gradient1(r)
                    * pair(rest * wvol[w], walls.densities[w], walls.pressures[w]);
            }
            *force = *fluid_force + (wall_contact * contact - wall_pressure) * psi[b];
        });
    Ok(())
}
