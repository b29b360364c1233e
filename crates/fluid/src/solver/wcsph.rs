//! The weakly compressible step: paper eq. 3 (density), eq. 4 (state equation), eq. 5
//! (pressure force) with Müller's viscosity, walls and gravity, and symplectic Euler.

use super::core::{integrate, partner_view, FluidSolver, StepReport};
use super::eos::pressure;
use super::lanes::{add_packed_kernel_terms, gather4, quads, sum_lanes, LaneGradient, LaneValue};
use super::pairs::{wall_contact_factor4, wall_contact_term, PressurePair};
use super::records::{lanes4, pack_with_weights};
use super::scratch::{PairTerms, WallRecords};
use crate::error::FluidError;
use crate::params::{FluidParams, PressureForce, WcsphKernels};
use crate::partner::{FluidPairs, PartnerParticles, PartnerView};
use crate::state::FluidState;
use crate::timing::Lap;
use glam::{Vec3, Vec4};
use rayon::prelude::*;
use springsph_kernels::{KernelLaplacian, Viscosity};
use springsph_neighbors::NeighborList;

impl FluidSolver {
    /// The WCSPH step, after the neighbour search, with the kernels
    /// [`FluidParams::wcsph_kernels`] names.
    pub(super) fn step_wcsph(
        &mut self,
        partners: Option<PartnerParticles<'_>>,
        lap: Lap,
    ) -> Result<StepReport, FluidError> {
        let kernels = self.kernels;
        match self.params.wcsph_kernels {
            WcsphKernels::Muller => {
                self.step_wcsph_with(kernels.poly6, kernels.spiky, partners, lap)
            }
            WcsphKernels::CubicSpline => {
                self.step_wcsph_with(kernels.cubic, kernels.cubic, partners, lap)
            }
        }
    }

    /// The WCSPH step with `density` for the density sums and `gradient` for the pressure
    /// force: densities and pressures (eqs. 3–4), wall and partner pressures, forces (eq. 5,
    /// viscosity, walls, gravity), time step, symplectic Euler.
    fn step_wcsph_with(
        &mut self,
        density: impl LaneValue + Sync,
        gradient: impl LaneGradient,
        partners: Option<PartnerParticles<'_>>,
        mut lap: Lap,
    ) -> Result<StepReport, FluidError> {
        let fluid_lists = self.search.neighbors(self.fluid_set, self.fluid_set)?;
        let wall_lists = self.search.neighbors(self.fluid_set, self.wall_set)?;
        density_and_pressure(
            &self.params,
            &density,
            &mut self.state,
            &self.wall_records.geometry,
            fluid_lists,
            wall_lists,
            partner_view(&self.search, self.fluid_set, &self.partners, &partners)?,
            &mut self.density_records,
        );
        self.pair_terms.update(
            &self.state,
            self.params.pressure_force == PressureForce::Muller,
        );
        lap.lap(&mut self.phase_times.density);
        // Partner and wall pressures extrapolate this step's fluid pressures.
        self.boundary_pressures(partners.as_ref())?;
        self.wall_records
            .update(&self.boundary, &self.wall_densities, &self.wall_pressures);
        let fluid_lists = self.search.neighbors(self.fluid_set, self.fluid_set)?;
        let wall_lists = self.search.neighbors(self.fluid_set, self.wall_set)?;
        lap.lap(&mut self.phase_times.boundary);
        accelerations(
            &self.params,
            (&gradient, &self.kernels.viscosity),
            &mut self.state,
            &self.wall_records,
            fluid_lists,
            wall_lists,
            partner_view(&self.search, self.fluid_set, &self.partners, &partners)?,
            &self.pair_terms,
        );
        self.compute_partner_forces(partners.as_ref(), FluidPairs::Wcsph, &gradient)?;
        lap.lap(&mut self.phase_times.forces);
        let (dt, limit) = self.choose_dt();
        let (finite, max_speed2) = integrate(&mut self.state, dt, self.velocity_damping);
        self.last_step_max_speed = max_speed2.sqrt();
        self.time += f64::from(dt);
        self.steps += 1;
        if !finite {
            self.check_finite()?;
        }
        lap.lap(&mut self.phase_times.integrate);
        self.phase_times.steps += 1;
        Ok(StepReport {
            dt,
            limit,
            time: self.time,
            pressure_iterations: 0,
        })
    }
}

/// Paper eq. 3 (`ρ_i = Σ_j m_j W`, self included, `W` poly6 with the paper's kernels) plus the
/// walls' `ψ_b = ρ0_i V_b`, then eq. 4 (or Tait) for the pressure. `packed` is filled with
/// the fluid's `(x, m)` for the sums (`records::pack_with_weights`).
#[multiversion::multiversion(targets("x86_64+avx+avx2"))]
#[allow(clippy::too_many_arguments)]
fn density_and_pressure<D: LaneValue + Sync>(
    params: &FluidParams,
    kernel: &D,
    state: &mut FluidState,
    wall_records: &[Vec4],
    fluid_lists: &NeighborList,
    wall_lists: &NeighborList,
    partners: Option<PartnerView<'_>>,
    packed: &mut Vec<Vec4>,
) {
    let FluidState {
        positions,
        masses,
        densities,
        pressures,
        rest_densities,
        ..
    } = state;
    let (positions, masses, rest_densities) = (&*positions, &*masses, &*rest_densities);
    let w0 = kernel.value1(Vec3::ZERO);
    pack_with_weights(positions, masses, packed);
    let packed = &*packed;
    densities
        .par_iter_mut()
        .zip(pressures.par_iter_mut())
        .enumerate()
        .for_each(|(i, (density, p))| {
            let x = positions[i];
            let mut rho = masses[i] * w0;
            rho = add_packed_kernel_terms::<true>(rho, kernel, x, fluid_lists.neighbors(i), packed);
            let wall = add_packed_kernel_terms::<true>(
                0.0,
                kernel,
                x,
                wall_lists.neighbors(i),
                wall_records,
            );
            rho += rest_densities[i] * wall;
            if let Some(partner) = &partners {
                for &b in partner.lists.neighbors(i) {
                    let b = b as usize;
                    rho += partner.masses[b] * kernel.value1(x - partner.positions[b]);
                }
            }
            *density = rho;
            *p = pressure(params, rho, rest_densities[i]);
        });
}

/// Paper eq. 5 (symmetric pressure force with `gradient`, the spiky one with the paper's
/// kernels), the Müller viscosity force,
/// the wall pressure (and friction, if `boundary_viscosity > 0`), and gravity, divided by the
/// density: accelerations. A wall particle acts as mass `ψ_b = ρ0_i V_b` with its own density
/// and pressure in the same symmetric form as a fluid neighbour.
///
/// Compiled for AVX-512 too: the same four-lane code, but with 32 vector registers its six
/// running sums, the particle's splats and the kernel constants stay in registers instead of
/// spilling to the stack; each operation rounds as in the AVX2 clone, so the bits are the same
/// (box-drop's metrics.csv is).
#[multiversion::multiversion(targets("x86_64+avx+avx2+avx512f+avx512vl", "x86_64+avx+avx2"))]
#[allow(clippy::too_many_arguments)]
fn accelerations<G: LaneGradient>(
    params: &FluidParams,
    (gradient, viscosity): (&G, &Viscosity),
    state: &mut FluidState,
    walls: &WallRecords,
    fluid_lists: &NeighborList,
    wall_lists: &NeighborList,
    partners: Option<PartnerView<'_>>,
    terms: &PairTerms,
) {
    let FluidState {
        positions,
        velocities,
        masses,
        densities,
        pressures,
        accelerations,
        rest_densities,
        ..
    } = state;
    let (positions, velocities, masses, densities, pressures, rest_densities) = (
        &*positions,
        &*velocities,
        &*masses,
        &*densities,
        &*pressures,
        &*rest_densities,
    );
    let mu = params.viscosity;
    let mu_wall = params.boundary_viscosity;
    let d = params.particle_spacing;
    let contact =
        params.wall_contact_stiffness * params.sound_speed * params.sound_speed / (d * d * d * d);
    let gravity = params.gravity_vector();
    let muller = params.pressure_force == PressureForce::Muller;
    let fluid_rest_density = params.rest_density;
    accelerations
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, acceleration)| {
            let (x, v, rho, p) = (positions[i], velocities[i], densities[i], pressures[i]);
            let inv_rho = 1.0 / rho;
            let pairing = PressurePair::new(muller, p, rho);
            let pair = |m: f32, rho_j: f32, p_j: f32| pairing.factor(m, rho_j, p_j);
            let mut pressure_sum = Vec3::ZERO;
            let mut viscous_sum = Vec3::ZERO;
            let records = &terms.records;
            // `p_i/ρ_i²` with the symmetric form (unused with Müller's, whose records carry `p`).
            let p_over_i = records[i].position_and_pressure.w;
            let half_inv_rho = 0.5 * inv_rho;
            // Symmetric: m_j (p_i/ρ_i² + p_j/ρ_j²); Müller: (m_j/ρ_j)(p_i + p_j)/(2ρ_i).
            // Four pairs at a time (the kernels' four-lane forms), each neighbour's data from
            // its packed record, summed by lanes (`lanes`' module documentation); the row's
            // last pairs one at a time.
            let (fluid_quads, rest) = quads(fluid_lists.neighbors(i));
            let (px, py, pz) = (Vec4::splat(x.x), Vec4::splat(x.y), Vec4::splat(x.z));
            let (vx, vy, vz) = (Vec4::splat(v.x), Vec4::splat(v.y), Vec4::splat(v.z));
            let mut pressure_lanes = [Vec4::ZERO; 3];
            let mut viscous_lanes = [Vec4::ZERO; 3];
            for j in fluid_quads {
                let record = |k: usize| &records[j[k]];
                let [qx, qy, qz, q] = lanes4([0, 1, 2, 3].map(|k| record(k).position_and_pressure));
                let (rx, ry, rz) = (px - qx, py - qy, pz - qz);
                let r2 = rx * rx + ry * ry + rz * rz;
                let [ux, uy, uz, volumes] =
                    lanes4([0, 1, 2, 3].map(|k| record(k).velocity_and_volume));
                let factor = if muller {
                    volumes * (Vec4::splat(p) + q) * Vec4::splat(half_inv_rho)
                } else {
                    let masses = match terms.common_mass {
                        Some(m) => Vec4::splat(m),
                        None => gather4(j, |j| masses[j]),
                    };
                    masses * (Vec4::splat(p_over_i) + q)
                };
                let g = gradient.factors4(r2) * factor;
                pressure_lanes[0] += rx * g;
                pressure_lanes[1] += ry * g;
                pressure_lanes[2] += rz * g;
                if mu > 0.0 {
                    let w = volumes * viscosity.laplacian_r2_x4(r2);
                    viscous_lanes[0] += (ux - vx) * w;
                    viscous_lanes[1] += (uy - vy) * w;
                    viscous_lanes[2] += (uz - vz) * w;
                }
            }
            pressure_sum += sum_lanes(pressure_lanes);
            viscous_sum += sum_lanes(viscous_lanes);
            for &j in rest {
                let j = j as usize;
                let (position_and_q, velocity_and_volume) = (
                    records[j].position_and_pressure,
                    records[j].velocity_and_volume,
                );
                let (q, volume) = (position_and_q.w, velocity_and_volume.w);
                let r = x - position_and_q.truncate();
                let r2 = r.length_squared();
                let factor = if muller {
                    volume * (p + q) * half_inv_rho
                } else {
                    masses[j] * (p_over_i + q)
                };
                pressure_sum += r * (gradient.factor1(r2) * factor);
                if mu > 0.0 {
                    viscous_sum += (velocity_and_volume.truncate() - v)
                        * (volume * viscosity.laplacian_r2(r2));
                }
            }
            // Partner (body) particles: like fluid neighbours, with their threshold-scaled mass
            // in the pressure term (their unscaled one in viscosity), their extrapolated
            // pressure and its density; the forces on them are their opposites (`partner.rs`).
            // Closer than half a fluid spacing (a body's lattice spacing in the paper's
            // scenes) they also repel as walls do (the walls' contact potential with the
            // partner's scaled volume), so that a fast or rarefied fluid particle, whose own
            // pressure is low, cannot slip between a body's particles into it; a gap that a
            // stretch has opened to a fluid spacing stays open (the threshold's business).
            let mut partner_contact = Vec3::ZERO;
            if let Some(partner) = &partners {
                for &b in partner.lists.neighbors(i) {
                    let b = b as usize;
                    let r = x - partner.positions[b];
                    let (m_b, rho_b) = (partner.masses[b], partner.densities[b]);
                    partner_contact += wall_contact_term(r, 0.5 * d, m_b / fluid_rest_density);
                    pressure_sum += gradient.gradient1(r) * pair(m_b, rho_b, partner.pressures[b]);
                    if mu > 0.0 {
                        viscous_sum += (partner.velocities[b] - v)
                            * (partner.viscous_masses[b] / rho_b * viscosity.laplacian(r));
                    }
                }
            }
            let (wall_pressure, wall_friction, wall_contact) = wall_terms(
                walls,
                (gradient, viscosity),
                (mu_wall, d),
                (x, v, rest_densities[i]),
                &pairing,
                wall_lists.neighbors(i),
            );
            *acceleration = gravity - pressure_sum - wall_pressure
                + (wall_contact + partner_contact) * contact
                + viscous_sum * (mu * inv_rho)
                + wall_friction * (mu_wall * inv_rho);
        });
}

/// The walls' part of a fluid particle's acceleration, before the division by its density
/// where that applies: the pressure sum, the friction sum and the contact term over its wall
/// neighbours `neighbors` (mass ψ_b = ρ0_i V_b, the walls' own density and pressure), four
/// pairs at a time summed by lanes, then the last pairs one at a time.
#[inline(always)]
fn wall_terms<G: LaneGradient>(
    walls: &WallRecords,
    (gradient, viscosity): (&G, &Viscosity),
    (mu_wall, d): (f32, f32),
    (x, v, rest_density): (Vec3, Vec3, f32),
    pairing: &PressurePair,
    neighbors: &[u32],
) -> (Vec3, Vec3, Vec3) {
    let (geometry, state) = (&walls.geometry, &walls.state);
    let mut pressure_lanes = [Vec4::ZERO; 3];
    let mut friction_lanes = [Vec4::ZERO; 3];
    let mut contact_lanes = [Vec4::ZERO; 3];
    let (px, py, pz) = (Vec4::splat(x.x), Vec4::splat(x.y), Vec4::splat(x.z));
    let (wall_quads, rest) = quads(neighbors);
    for b in wall_quads {
        let [qx, qy, qz, volumes] = lanes4(b.map(|b| geometry[b]));
        let [densities, pressures, friction, _] = lanes4(b.map(|b| state[b]));
        let (rx, ry, rz) = (px - qx, py - qy, pz - qz);
        let r2 = rx * rx + ry * ry + rz * rz;
        let contact = wall_contact_factor4(r2, d, volumes);
        contact_lanes[0] += rx * contact;
        contact_lanes[1] += ry * contact;
        contact_lanes[2] += rz * contact;
        let psi = Vec4::splat(rest_density) * volumes;
        let factor = pairing.factor4(psi, densities, pressures);
        let [gx, gy, gz] = gradient.gradients4(rx, ry, rz);
        pressure_lanes[0] += gx * factor;
        pressure_lanes[1] += gy * factor;
        pressure_lanes[2] += gz * factor;
        if mu_wall > 0.0 {
            let w = friction * volumes * viscosity.laplacian_r2_x4(r2);
            friction_lanes[0] -= Vec4::splat(v.x) * w;
            friction_lanes[1] -= Vec4::splat(v.y) * w;
            friction_lanes[2] -= Vec4::splat(v.z) * w;
        }
    }
    let mut wall_pressure = sum_lanes(pressure_lanes);
    let mut wall_friction = sum_lanes(friction_lanes);
    let mut wall_contact = sum_lanes(contact_lanes);
    for &b in rest {
        let b = b as usize;
        let (position_and_volume, rho_p_friction) = (geometry[b], state[b]);
        let volume = position_and_volume.w;
        let r = x - position_and_volume.truncate();
        wall_contact += wall_contact_term(r, d, volume);
        let psi = rest_density * volume;
        wall_pressure +=
            gradient.gradient1(r) * pairing.factor(psi, rho_p_friction.x, rho_p_friction.y);
        if mu_wall > 0.0 {
            wall_friction -= v * (rho_p_friction.z * volume * viscosity.laplacian(r));
        }
    }
    (wall_pressure, wall_friction, wall_contact)
}
