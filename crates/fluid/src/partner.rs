//! Partner particles: body particles that take part in the SPH sums (the coupling's side of
//! the fluid), with their own masses and per-particle rest densities.

use crate::boundary::Boundary;
use crate::error::check_positive;
use crate::error::FluidError;
use crate::params::FluidParams;
use crate::params::PressureForce;
use crate::solver::eos::{density_for_pressure, pressure};
use crate::solver::kernel_set::Kernels;
use crate::solver::pairs::{wall_contact_term, PressurePair};
use crate::solver::walls::{FluidSeen, Walls};
use crate::state::FluidState;
use glam::Vec3;
use rayon::prelude::*;
use springsph_kernels::{KernelGradient, KernelLaplacian, SmoothingKernel};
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
    /// Rest densities, the "density threshold" of each particle (kg/m³).
    pub rest_densities: &'a [f32],
    /// Bonded pairs (the spring adjacency, CSR offsets and indices): excluded from each other's
    /// pressure and viscosity by the search's pair filter, they still count in each other's
    /// density, so a body at rest reads about its rest density and a stretched one reads less
    /// (what the paper's length-ratio threshold compensates).
    pub bonded: Option<(&'a [usize], &'a [u32])>,
    /// Whether partners push each other (pressure and viscosity between non-bonded partner
    /// pairs, e.g. two bodies colliding). Off, partners interact with the fluid and walls only.
    pub self_interaction: bool,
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
        if let Some((offsets, indices)) = self.bonded {
            if offsets.len() != n + 1
                || offsets.last() != Some(&indices.len())
                || indices.iter().any(|&j| j as usize >= n)
            {
                return Err(FluidError::LengthMismatch {
                    name: "partner bonded adjacency",
                    expected: n + 1,
                    found: offsets.len(),
                });
            }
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
    /// SPH masses `ψ_b = ρ0 V_b`.
    pub(crate) masses: &'a [f32],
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
    /// `ψ_b = ρ0 V_b` of the last step.
    pub(crate) masses: Vec<f32>,
}

impl PartnerSet {
    /// `ψ_b = ρ0 V_b` for this step.
    pub(crate) fn set_masses(&mut self, volumes: &[f32], rest_density: f32) {
        self.masses.clear();
        self.masses.extend(volumes.iter().map(|v| v * rest_density));
    }

    pub(crate) fn new(set: SetId) -> Self {
        Self {
            set,
            densities: Vec::new(),
            pressures: Vec::new(),
            forces: Vec::new(),
            masses: Vec::new(),
        }
    }
}

/// Partner pressures, as for a wall (`wall_density_and_pressure`): the larger of
/// - the state equation at the partner's own rest density (its "density threshold") of
///   `ρ_b = ψ_b W(0) + Σ_fluid m W + Σ_partners ψ W + Σ_walls ρ0_b V W`, spring partners
///   included (`bonded`; they are no pressure candidates of each other, but a stretched body
///   reading less density is what the paper's threshold compensates); and
/// - the fluid's pressure extrapolated to the partner (Adami et al. 2012:
///   `Σ_f (p_f + ρ_f g·(x_b − x_f)) W / Σ_f W`), so a body at rest in still water feels the
///   hydrostatic pressure, as a wall does, and floats at the depth Archimedes gives.
///
/// The density kept with it is the one the state equation gives that pressure at the fluid's
/// rest density (as for walls), used in the pair forces.
#[allow(clippy::too_many_arguments)]
pub(crate) fn partner_density_and_pressure(
    params: &FluidParams,
    kernels: &Kernels,
    fluid: &FluidState,
    boundary: &Boundary,
    search: &NeighborSearch,
    (fluid_set, wall_set): (SetId, SetId),
    partner: &mut PartnerSet,
    input: &PartnerParticles<'_>,
) -> Result<(), FluidError> {
    let to_fluid = search.neighbors(partner.set, fluid_set)?;
    let to_partner = search.neighbors(partner.set, partner.set)?;
    let to_wall = search.neighbors(partner.set, wall_set)?;
    let n = input.positions.len();
    partner.densities.resize(n, 0.0);
    partner.pressures.resize(n, 0.0);
    let psi = &partner.masses;
    let poly6 = kernels.poly6;
    let w0 = poly6.value_r2(0.0);
    let (fx, fm) = (fluid.positions(), fluid.masses());
    let (frho, fp) = (fluid.densities(), fluid.pressures());
    let (wx, wv) = (boundary.positions(), boundary.volumes());
    let gravity = params.gravity_vector();
    let mut clamped = params.clone();
    clamped.clamp_negative_pressure = true;
    partner
        .densities
        .par_iter_mut()
        .zip(partner.pressures.par_iter_mut())
        .enumerate()
        .for_each(|(b, (density, p))| {
            let x = input.positions[b];
            let seen = FluidSeen::gather(
                &poly6,
                psi[b] * w0,
                x,
                to_fluid.neighbors(b),
                (fx, fm, frho, fp),
                gravity,
            );
            let mut rho = seen.density;
            for &c in to_partner.neighbors(b) {
                rho += psi[c as usize] * poly6.value(x - input.positions[c as usize]);
            }
            if let Some((offsets, indices)) = input.bonded {
                for &c in &indices[offsets[b]..offsets[b + 1]] {
                    rho += psi[c as usize] * poly6.value(x - input.positions[c as usize]);
                }
            }
            let mut wall = 0.0;
            for &w in to_wall.neighbors(b) {
                wall += wv[w as usize] * poly6.value(x - wx[w as usize]);
            }
            rho += input.rest_densities[b] * wall;
            *p = pressure(&clamped, rho, input.rest_densities[b])
                .max(seen.extrapolated_pressure)
                .max(0.0);
            *density = density_for_pressure(params, *p, params.rest_density);
        });
    Ok(())
}

/// How the fluid's pairs act on partners in [`partner_forces`].
#[derive(Clone, Copy)]
pub(crate) enum FluidPairs<'a> {
    /// WCSPH: the symmetric pair form with the partner's own density and pressure.
    Wcsph,
    /// IISPH: the partner is a boundary of mass `psi[b]` (threshold-scaled) mirroring the
    /// fluid particle's pressure, `F_b = m_i psi_b 2 p_i/ρ_i² ∇W_ib`; viscosity with the
    /// partner's unscaled volume `ψ_b/ρ0`.
    Mirrored {
        /// The scaled boundary masses (kg).
        psi: &'a [f32],
    },
}

/// SPH forces on the partners (N), the exact opposites of their pairs' forces on the fluid:
/// pressure (same pair form as the fluid) and viscosity with fluid and non-excluded partners,
/// wall pressure, and the wall contact potential.
#[allow(clippy::too_many_arguments)]
pub(crate) fn partner_forces(
    params: &FluidParams,
    kernels: &Kernels,
    fluid: &FluidState,
    walls: Walls<'_>,
    search: &NeighborSearch,
    (fluid_set, wall_set): (SetId, SetId),
    partner: &mut PartnerSet,
    input: &PartnerParticles<'_>,
    fluid_pairs: FluidPairs<'_>,
) -> Result<(), FluidError> {
    let to_fluid = search.neighbors(partner.set, fluid_set)?;
    let to_partner = search.neighbors(partner.set, partner.set)?;
    let to_wall = search.neighbors(partner.set, wall_set)?;
    let n = input.positions.len();
    partner.forces.resize(n, Vec3::ZERO);
    let rest = params.rest_density;
    let (spiky, viscosity) = (kernels.spiky, kernels.viscosity);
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
    let (densities, pressures, psi) = (&partner.densities, &partner.pressures, &partner.masses);
    partner
        .forces
        .par_iter_mut()
        .enumerate()
        .for_each(|(b, force)| {
            let (x, v, m, rho, p) = (
                input.positions[b],
                input.velocities[b],
                psi[b],
                densities[b],
                pressures[b],
            );
            let inv_rho = 1.0 / rho;
            let pairing = PressurePair::new(muller, p, rho);
            let pair = |m_j: f32, rho_j: f32, p_j: f32| pairing.factor(m_j, rho_j, p_j);
            let mut pressure_sum = Vec3::ZERO;
            let mut viscous_sum = Vec3::ZERO;
            let mut mirrored_viscous = Vec3::ZERO;
            match fluid_pairs {
                FluidPairs::Wcsph => {
                    for &i in to_fluid.neighbors(b) {
                        let i = i as usize;
                        let r = x - fx[i];
                        pressure_sum += spiky.gradient(r) * pair(fm[i], frho[i], fp[i]);
                        if mu > 0.0 {
                            viscous_sum += (fv[i] - v) * (fm[i] / frho[i] * viscosity.laplacian(r));
                        }
                    }
                }
                FluidPairs::Mirrored { psi: scaled } => {
                    let scale = scaled[b] / m;
                    for &i in to_fluid.neighbors(b) {
                        let i = i as usize;
                        let r = x - fx[i];
                        let p_over = fp[i] / (frho[i] * frho[i]);
                        pressure_sum += spiky.gradient(r) * (fm[i] * scale * 2.0 * p_over);
                        if mu > 0.0 {
                            mirrored_viscous +=
                                (fv[i] - v) * (fm[i] / frho[i] * viscosity.laplacian(r));
                        }
                    }
                }
            }
            let self_pairs = if input.self_interaction {
                to_partner.neighbors(b)
            } else {
                &[]
            };
            for &c in self_pairs {
                let c = c as usize;
                let r = x - input.positions[c];
                pressure_sum += spiky.gradient(r) * pair(psi[c], densities[c], pressures[c]);
                if mu > 0.0 {
                    viscous_sum += (input.velocities[c] - v)
                        * (psi[c] / densities[c] * viscosity.laplacian(r));
                }
            }
            let mut wall_contact = Vec3::ZERO;
            for &w in to_wall.neighbors(b) {
                let w = w as usize;
                let r = x - wx[w];
                wall_contact += wall_contact_term(r, d, wvol[w]);
                let psi = input.rest_densities[b] * wvol[w];
                pressure_sum +=
                    spiky.gradient(r) * pair(psi, walls.densities[w], walls.pressures[w]);
            }
            *force = (-pressure_sum + viscous_sum * (mu * inv_rho) + wall_contact * contact) * m
                + mirrored_viscous * (mu * m / rest);
        });
    Ok(())
}
