//! Implicit incompressible SPH (Ihmsen, Cornelis, Solenthaler, Horvath & Teschner 2014,
//! "Implicit incompressible SPH", IEEE TVCG 20(3)), in the two-pass relaxed-Jacobi form of
//! Koschier et al.'s SPH tutorial (Eurographics 2019), with walls and body particles as
//! boundaries (Akinci et al. 2012) that mirror the fluid particle's pressure. A wall
//! particle's pressure is that plus its hydrostatic part `ρ_i g·(x_b − x_i)` (the increase of
//! Adami et al.'s extrapolation for a fluid at rest), a known force computed with gravity
//! before the solve; without it still water read 8.6 % high at the floor of the `hydrostatic`
//! column, with it 0.4 % low (`FluidParams::iisph_hydrostatic_walls`, on by default). Body
//! particles mirror only (their reaction would need the same term, and they are not at rest).
//!
//! With `ψ_k` the boundary masses (walls `ρ0_i V_b`, body particles `ρ0 V_b · ρ0/ρ0_b`),
//! `B_i = Σ_k ψ_k ∇W_ik` and `a^p_i = −Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²) ∇W_ij − 2 (p_i/ρ_i²) B_i`,
//! each step solves `(A p)_i = s_i` for `p ≥ 0`, where
//! - `s_i = ρ0_i − ρ_i − Δt [Σ_j m_j (v*_i − v*_j)·∇W_ij + Σ_k ψ_k (v*_i − v_k)·∇W_ik]`
//!   (the compression the advected velocities `v* = v + Δt a_nonpressure` would bring), and
//! - `(A p)_i = Δt² [Σ_j m_j (a^p_i − a^p_j)·∇W_ij + a^p_i·B_i]`,
//!
//! by `p_i ← max(0, p_i + ω (s_i − (A p)_i) / a_ii)` with the diagonal
//! `a_ii = −Δt²/ρ_i² [(Σ_j m_j ∇W_ij + B_i)·(Σ_j m_j ∇W_ij + 2 B_i) + m_i Σ_j m_j |∇W_ij|²]`,
//! warm-started from a fraction (`warm_start`) of the last step's pressure, and, unless the solver's `spectral_radius`
//! is 0, accelerated by Chebyshev extrapolation ([`ChebyshevWeights`]; what it saves is in
//! docs/performance.md). The fluid pairs' `m_j ∇W_ij` are computed once per step into groups
//! of four (`pair_groups`), which the set-up and both passes of each iteration read four
//! pairs at a time; the same pass over the pairs adds the fluid's density sums and keeps the
//! viscosity kernel's Laplacians for the viscosity. Each particle's lanes are added in a fixed
//! order, so a run does not depend on the thread count.

use super::core::{integrate, partner_view, FluidSolver, StepReport};
use super::kernel_set::Kernels;
use super::lanes::{add_kernel_terms, add_lanes, gather4};
use super::pair_groups::{lane_sum, lane_sum3};
use super::records::{lanes4, pack_with_weights};
use super::scratch::IisphScratch;
use crate::error::{deterministic_sum, FluidError};
use crate::params::PressureSolver;
use crate::partner::{PartnerParticles, PartnerView};
use crate::state::FluidState;
use crate::timing::Lap;
use glam::{Vec3, Vec4};
use rayon::prelude::*;
use springsph_kernels::KernelLaplacian;
use springsph_neighbors::NeighborList;

/// What one fluid particle sees of the other fluid particles, walls and partners.
struct Neighborhood<'a> {
    fluid: &'a NeighborList,
    walls: &'a NeighborList,
    /// The fluid's positions and masses packed, `(x, m)` per particle
    /// (`records::pack_with_weights`), for the pair groups' gradients and density sums.
    fluid_records: &'a [Vec4],
    /// Partners with their threshold-scaled boundary masses.
    partners: Option<PartnerView<'a>>,
    /// Partner masses `ψ_b = ρ0 V_b` before the scaling.
    partner_unscaled_masses: &'a [f32],
}

impl FluidSolver {
    /// The IISPH step, after the neighbour search.
    pub(super) fn step_iisph(
        &mut self,
        partners: Option<PartnerParticles<'_>>,
        mut lap: Lap,
    ) -> Result<StepReport, FluidError> {
        let PressureSolver::Iisph {
            max_density_error,
            max_iterations,
            relaxation,
            spectral_radius,
            warm_start,
        } = self.params.solver
        else {
            unreachable!("step_iisph is only called for the IISPH solver")
        };
        let mut scratch = std::mem::take(&mut self.iisph);
        // Warm start: a fraction of the last step's pressure (the state keeps it, reordered).
        start_from(&mut scratch.pressure, &self.state.pressures, warm_start);
        pack_with_weights(
            &self.state.positions,
            &self.state.masses,
            &mut self.density_records,
        );
        let hood = Neighborhood {
            fluid: self.search.neighbors(self.fluid_set, self.fluid_set)?,
            walls: self.search.neighbors(self.fluid_set, self.wall_set)?,
            fluid_records: &self.density_records,
            partners: partner_view(&self.search, self.fluid_set, &self.partners, &partners)?,
            partner_unscaled_masses: self.partners.as_ref().map_or(&[], |p| &p.masses),
        };
        let ctx = Context {
            params: &self.params,
            kernels: &self.kernels,
            boundary: &self.boundary,
        };
        // One pass over the fluid pairs for their gradients, the density sums and the
        // viscosity's Laplacians.
        let viscosity = (self.params.viscosity > 0.0).then_some(&self.kernels.viscosity);
        scratch.pairs.rebuild(
            hood.fluid,
            &self.kernels.cubic,
            viscosity,
            hood.fluid_records,
        );
        densities(&ctx, &mut self.state, &hood, &mut scratch);
        non_pressure_accelerations(&ctx, &mut self.state, &hood, &scratch);
        let (dt, limit) = self.choose_dt();
        setup(&ctx, &self.state, &hood, dt, &mut scratch);
        #[cfg(test)]
        check_first_accelerations(&self.state, &mut scratch);
        lap.lap(&mut self.phase_times.density);

        let mut iterations = 0u32;
        let mut chebyshev = ChebyshevWeights::new(spectral_radius);
        // The compression where the current run of extrapolations started.
        let mut run_start_error = f64::INFINITY;
        let mut relaxation = relaxation;
        let mut divergence = DivergenceGuard::new(max_density_error);
        // Whether `scratch.pressure_acceleration` is that of the final pressures.
        let mut accelerations_current = false;
        // Written by every update, read only from the first extrapolated one on.
        scratch
            .previous_pressure
            .resize(scratch.pressure.len(), 0.0);
        // `setup` left the warm start's pressure accelerations.
        let mut first_accelerations_done = true;
        loop {
            let weight = chebyshev.next_weight();
            if !std::mem::take(&mut first_accelerations_done) {
                pressure_accelerations(&self.state, &mut scratch);
            }
            let error = jacobi_update(&self.state, dt, relaxation, weight, &mut scratch);
            iterations += 1;
            if (iterations >= 2 && error <= f64::from(max_density_error))
                || iterations >= max_iterations.max(2)
            {
                if weight != 1.0 {
                    // Keep the iterate whose compression met the tolerance rather than its
                    // extrapolation, which no residual has checked; its pressure
                    // accelerations are the ones this iteration began with.
                    std::mem::swap(&mut scratch.pressure, &mut scratch.previous_pressure);
                    accelerations_current = true;
                }
                break;
            }
            if weight == 1.0 {
                if divergence.diverged(error) {
                    // Start the step's solve again, from its warm start, at half the relaxation.
                    relaxation *= 0.5;
                    start_from(&mut scratch.pressure, &self.state.pressures, warm_start);
                    chebyshev.restart();
                    run_start_error = f64::INFINITY;
                    continue;
                }
                run_start_error = error;
            } else if error > run_start_error {
                // The extrapolation made the iterate worse than where it began (clamped
                // pressures, a radius too close to 1): back to plain Jacobi steps.
                chebyshev.restart();
                run_start_error = error;
            }
        }
        if !accelerations_current {
            pressure_accelerations(&self.state, &mut scratch);
        }
        lap.lap(&mut self.phase_times.pressure_solve);

        // Accelerations = non-pressure + pressure; the state keeps the final pressures.
        self.state
            .accelerations
            .par_iter_mut()
            .zip(scratch.pressure_acceleration.par_iter())
            .for_each(|(a, ap)| *a += ap.truncate());
        self.state.pressures.copy_from_slice(&scratch.pressure);
        lap.lap(&mut self.phase_times.forces);

        // Walls and partners read the solved pressures (outputs, body forces).
        self.boundary_pressures(partners.as_ref())?;
        lap.lap(&mut self.phase_times.boundary);
        // The fluid's pairs with partners used the cubic spline's gradient (`setup`),
        // so their opposites on the partners use it too.
        let cubic = self.kernels.cubic;
        self.compute_partner_forces(
            partners.as_ref(),
            crate::partner::FluidPairs::Mirrored,
            &cubic,
        )?;
        lap.lap(&mut self.phase_times.forces);
        let (finite, max_speed2) = integrate(&mut self.state, dt, self.velocity_damping);
        self.last_step_max_speed = max_speed2.sqrt();
        self.time += f64::from(dt);
        self.steps += 1;
        self.iisph = scratch;
        if !finite {
            self.check_finite()?;
        }
        lap.lap(&mut self.phase_times.integrate);
        self.phase_times.steps += 1;
        self.phase_times.pressure_iterations += u64::from(iterations);
        Ok(StepReport {
            dt,
            limit,
            time: self.time,
            pressure_iterations: iterations,
        })
    }
}

/// In the crate's tests, every IISPH step checks that `setup`'s first pressure accelerations
/// are [`pressure_accelerations`]' bit for bit.
#[cfg(test)]
fn check_first_accelerations(s: &FluidState, scratch: &mut IisphScratch) {
    let fused = scratch.pressure_acceleration.clone();
    pressure_accelerations(s, scratch);
    for (i, (a, b)) in fused.iter().zip(&scratch.pressure_acceleration).enumerate() {
        assert_eq!(
            a.to_array().map(f32::to_bits),
            b.to_array().map(f32::to_bits),
            "particle {i}: setup's first pressure acceleration {a} against {b}"
        );
    }
}

/// `pressure` = `warm_start` times the last step's `pressures`.
fn start_from(pressure: &mut Vec<f32>, pressures: &[f32], warm_start: f32) {
    pressure.clear();
    pressure.extend(pressures.iter().map(|&p| warm_start * p));
}

/// The solver's fixed parts the passes read.
struct Context<'a> {
    params: &'a crate::params::FluidParams,
    kernels: &'a Kernels,
    boundary: &'a crate::boundary::Boundary,
}

/// Gravity, viscosity (fluid and partners) and wall friction: written into the state's
/// accelerations. The WCSPH wall contact force is left out: the pressure solve keeps the fluid
/// out of the walls, and that stiff explicit spring (`c²/d` scale) is unstable at the steps
/// IISPH takes (measured: still water in `hydrostatic` moved at up to 0.5 m/s with it at a
/// 4 ms step, 0.15 m/s without).
#[multiversion::multiversion(targets("x86_64+avx+avx2"))]
fn non_pressure_accelerations(
    ctx: &Context<'_>,
    state: &mut FluidState,
    hood: &Neighborhood<'_>,
    scratch: &IisphScratch,
) {
    let FluidState {
        positions,
        velocities,
        densities,
        accelerations,
        rest_densities,
        ..
    } = state;
    let (positions, velocities, densities, rest_densities) =
        (&*positions, &*velocities, &*densities, &*rest_densities);
    let params = ctx.params;
    let viscosity = ctx.kernels.viscosity;
    let cubic = ctx.kernels.cubic;
    let hydrostatic_walls = params.iisph_hydrostatic_walls;
    let (mu, mu_wall) = (params.viscosity, params.boundary_viscosity);
    let (wall_positions, wall_volumes) = (ctx.boundary.positions(), ctx.boundary.volumes());
    let friction = ctx.boundary.friction_factors();
    let gravity = params.gravity_vector();
    let rest = params.rest_density;
    let (pairs, velocity_volume) = (&scratch.pairs, &scratch.velocity_volume);
    accelerations
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, acceleration)| {
            let (x, v) = (positions[i], velocities[i]);
            let inv_rho = 1.0 / densities[i];
            let mut viscous = Vec3::ZERO;
            if mu > 0.0 {
                // Four pairs at a time from the groups' Laplacians (zero in the padding
                // lanes), lane by lane the one-pair sum `Σ_j (v_j − v_i) m_j/ρ_j ∇²W_ij`.
                let (vx, vy, vz) = (Vec4::splat(v.x), Vec4::splat(v.y), Vec4::splat(v.z));
                for (group, laplacian) in pairs.row(i).iter().zip(pairs.laplacian_row(i)) {
                    let [wx, wy, wz, volume] =
                        lanes4(group.neighbors().map(|j| velocity_volume[j]));
                    let w = volume * *laplacian;
                    add_lanes(&mut viscous, (wx - vx) * w, (wy - vy) * w, (wz - vz) * w);
                }
                if let Some(partner) = &hood.partners {
                    for &b in partner.lists.neighbors(i) {
                        let b = b as usize;
                        // The partner's own SPH volume ψ_b/ρ0, unscaled by its threshold.
                        viscous += (partner.velocities[b] - v)
                            * (hood.partner_unscaled_masses[b] / rest
                                * viscosity.laplacian(x - partner.positions[b]));
                    }
                }
            }
            // One pass over the walls for their friction and their hydrostatic part: a wall
            // particle's pressure is the fluid particle's own plus `ρ_i g·(x_b − x_i)` (the
            // rest of the module's mirrored pressure), whose force
            // `−Σ_b ψ_b (ρ_i g·(x_b − x_i)/ρ_i²) ∇W_ib` does not depend on the pressures and
            // so enters here, with gravity, before the solve.
            let (mut wall_friction, mut hydrostatic) = (Vec3::ZERO, Vec3::ZERO);
            if mu_wall > 0.0 || hydrostatic_walls {
                for &b in hood.walls.neighbors(i) {
                    let b = b as usize;
                    let r = x - wall_positions[b];
                    if mu_wall > 0.0 {
                        wall_friction -=
                            v * (friction[b] * wall_volumes[b] * viscosity.laplacian(r));
                    }
                    if hydrostatic_walls {
                        hydrostatic -= cubic.gradient(r) * (wall_volumes[b] * gravity.dot(-r));
                    }
                }
            }
            *acceleration = gravity
                + viscous * (mu * inv_rho)
                + wall_friction * (mu_wall * inv_rho)
                + hydrostatic * rest_densities[i] * inv_rho;
        });
}

/// Densities with the solver's kernel: `ρ_i = Σ_j m_j W_ij` (self included, the pair groups'
/// kernel sums) plus walls `ρ0_i V_b` and partners `ψ'_b`; and each particle's `(v, m/ρ)`.
#[multiversion::multiversion(targets("x86_64+avx+avx2"))]
fn densities(
    ctx: &Context<'_>,
    state: &mut FluidState,
    hood: &Neighborhood<'_>,
    scratch: &mut IisphScratch,
) {
    let kernel = ctx.kernels.cubic;
    let (wall_positions, wall_volumes) = (ctx.boundary.positions(), ctx.boundary.volumes());
    let FluidState {
        positions,
        velocities,
        masses,
        densities,
        rest_densities,
        ..
    } = state;
    let (positions, velocities, masses, rest_densities) =
        (&*positions, &*velocities, &*masses, &*rest_densities);
    let pairs = &scratch.pairs;
    scratch.velocity_volume.resize(positions.len(), Vec4::ZERO);
    densities
        .par_iter_mut()
        .zip(scratch.velocity_volume.par_iter_mut())
        .enumerate()
        .for_each(|(i, (density, velocity_volume))| {
            let x = positions[i];
            let mut rho = pairs.kernel_sum(i);
            let wall = add_kernel_terms::<false>(
                0.0,
                &kernel,
                x,
                hood.walls.neighbors(i),
                wall_positions,
                wall_volumes,
            );
            rho += rest_densities[i] * wall;
            if let Some(partner) = &hood.partners {
                for &b in partner.lists.neighbors(i) {
                    let b = b as usize;
                    rho += partner.masses[b] * kernel.value(x - partner.positions[b]);
                }
            }
            *density = rho;
            *velocity_volume = velocities[i].extend(masses[i] / rho);
        });
}

/// Advected velocities, the fluid pairs' mass-weighted gradients, source terms, boundary
/// gradients and diagonals; and, in the same pass over the pairs, the first iteration's
/// pressure accelerations from the warm start (what [`pressure_accelerations`] would give, the
/// same sums in the same order), which saves that iteration one pass over the pair groups.
#[multiversion::multiversion(targets("x86_64+avx+avx2"))]
fn setup(
    ctx: &Context<'_>,
    s: &FluidState,
    hood: &Neighborhood<'_>,
    dt: f32,
    scratch: &mut IisphScratch,
) {
    let n = s.len();
    scratch.advected.resize(n, Vec4::ZERO);
    scratch
        .advected
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, v)| *v = (s.velocities[i] + s.accelerations[i] * dt).extend(s.masses[i]));
    scratch.source.resize(n, 0.0);
    scratch.diagonal.resize(n, 0.0);
    scratch.boundary_gradient.resize(n, Vec3::ZERO);
    scratch.pressure_acceleration.resize(n, Vec4::ZERO);
    scratch.compression.resize(n, 0.0);
    scratch.pressure_over_density2.resize(n, 0.0);
    pressures_over_density2(s, scratch);
    let kernel = ctx.kernels.cubic;
    let (pairs, p_over) = (&scratch.pairs, &scratch.pressure_over_density2);
    let advected = &scratch.advected;
    let (wall_positions, wall_volumes) = (ctx.boundary.positions(), ctx.boundary.volumes());
    scratch
        .source
        .par_iter_mut()
        .zip(scratch.diagonal.par_iter_mut())
        .zip(scratch.boundary_gradient.par_iter_mut())
        .zip(scratch.pressure_acceleration.par_iter_mut())
        .enumerate()
        .for_each(|(i, (((source, diagonal), boundary_gradient), ap))| {
            let (x, v, m, rho, rest) = (
                s.positions[i],
                advected[i].truncate(),
                s.masses[i],
                s.densities[i],
                s.rest_densities[i],
            );
            // Four pairs a lane each: `Σ m_j (v*_i − v*_j)·∇W_ij`, `Σ m_j ∇W_ij` and
            // `m_j |∇W_ij|² = |m_j ∇W_ij|² / m_j` (zero in the padding lanes).
            let (vx, vy, vz) = (Vec4::splat(v.x), Vec4::splat(v.y), Vec4::splat(v.z));
            let mut lanes = [Vec4::ZERO; 5];
            // The pressure accelerations' lanes, as in `pressure_accelerations`.
            let (p_over_i, mut pressure_lanes) = (p_over[i], [Vec4::ZERO; 3]);
            let q = Vec4::splat(p_over_i);
            for group in pairs.row(i) {
                let j = group.neighbors();
                let [gx, gy, gz] = group.mass_gradient;
                let [wx, wy, wz, mj] = lanes4(j.map(|j| advected[j]));
                lanes[0] += (vx - wx) * gx + (vy - wy) * gy + (vz - wz) * gz;
                lanes[1] += gx;
                lanes[2] += gy;
                lanes[3] += gz;
                lanes[4] += (gx * gx + gy * gy + gz * gz) / mj;
                let w = q + gather4(j, |j| p_over[j]);
                for (sum, g) in pressure_lanes.iter_mut().zip(group.mass_gradient) {
                    *sum += g * w;
                }
            }
            let mut divergence = lane_sum(lanes[0]);
            let fluid_gradient = lane_sum3(lanes[1], lanes[2], lanes[3]);
            let gradient2 = lane_sum(lanes[4]);
            let mut boundary = Vec3::ZERO;
            for &b in hood.walls.neighbors(i) {
                let b = b as usize;
                let psi = rest * wall_volumes[b];
                let grad = kernel.gradient(x - wall_positions[b]);
                divergence += psi * v.dot(grad);
                boundary += grad * psi;
            }
            if let Some(partner) = &hood.partners {
                for &b in partner.lists.neighbors(i) {
                    let b = b as usize;
                    let psi = partner.masses[b];
                    let grad = kernel.gradient(x - partner.positions[b]);
                    divergence += psi * (v - partner.velocities[b]).dot(grad);
                    boundary += grad * psi;
                }
            }
            *source = rest - rho - dt * divergence;
            let inv_rho2 = 1.0 / (rho * rho);
            *diagonal = -dt
                * dt
                * inv_rho2
                * ((fluid_gradient + boundary).dot(fluid_gradient + 2.0 * boundary)
                    + m * gradient2);
            *boundary_gradient = boundary;
            let [sx, sy, sz] = pressure_lanes;
            *ap = pressure_acceleration(lane_sum3(sx, sy, sz), boundary, p_over_i);
        });
}

/// Watches the plain (unextrapolated) iterations of one step's solve for divergence. Relaxed
/// Jacobi converges only while the relaxation ω times the largest eigenvalue of `D⁻¹A` stays
/// below 2, and a kernel wider than two spacings couples each particle to more neighbours, so
/// that the default ω = 0.5 diverged at 2.5 d (docs/performance.md). A converging solve's
/// compression falls; a plain iteration that reads more than [`Self::FACTOR`] times the
/// smallest compression the step has seen (or the tolerance, if larger) is diverging: the
/// caller halves ω and starts again, at most [`Self::MAX_RESTARTS`] times a step.
#[derive(Debug, Clone, Copy)]
struct DivergenceGuard {
    tolerance: f64,
    smallest: f64,
    restarts: u32,
}

impl DivergenceGuard {
    /// How far past its smallest value a plain iteration's compression must grow.
    const FACTOR: f64 = 10.0;
    /// Halvings of ω per step at most (ω/16 after them).
    const MAX_RESTARTS: u32 = 4;

    fn new(tolerance: f32) -> Self {
        Self {
            tolerance: f64::from(tolerance),
            smallest: f64::INFINITY,
            restarts: 0,
        }
    }

    /// True if `error`, a plain iteration's mean compression, shows divergence and a restart
    /// is left; it then counts the restart and forgets the errors seen.
    fn diverged(&mut self, error: f64) -> bool {
        let limit = Self::FACTOR * self.smallest.max(self.tolerance);
        if error > limit && self.restarts < Self::MAX_RESTARTS {
            self.restarts += 1;
            self.smallest = f64::INFINITY;
            return true;
        }
        self.smallest = self.smallest.min(error);
        false
    }
}

/// The weights of Chebyshev semi-iterative acceleration (Golub & Varga 1961; Wang 2015 applies
/// it to position-based dynamics) of a stationary iteration of spectral radius `ρ`: the
/// iterate becomes `p_{k+1} = ω_{k+1} (p̂_{k+1} − p_{k−1}) + p_{k−1}`, `p̂_{k+1}` being the plain
/// update of `p_k`, with `ω = 1` for the first [`Self::PLAIN_ITERATIONS`], then `2/(2 − ρ²)`
/// and `ω_{k+1} = 4/(4 − ρ² ω_k)`, which falls towards `2/(1 + √(1 − ρ²))`. A radius of 0
/// gives plain iterations (`ω = 1`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ChebyshevWeights {
    radius2: f32,
    weight: f32,
    index: u32,
}

impl ChebyshevWeights {
    /// Plain iterations before the extrapolation starts (after each restart too). A step that
    /// converges in two, as a resting fluid's do, is then plain Jacobi. Measured on the
    /// membrane with IISPH (`body.stiffness=5`, 0.8 s, about 2.5 iterations a step): starting
    /// at the second iteration left the resting water with 4–6 times the kinetic energy of
    /// plain Jacobi (0.012–0.016 against 0.0027 J, fluid jittering at up to 1.2 m/s); starting
    /// at the third, with the revert below, 0.0034 J. On `box-drop-iisph` it costs 6.81
    /// iterations a step instead of 6.73.
    const PLAIN_ITERATIONS: u32 = 2;

    /// The weights for spectral radius `spectral_radius` in [0, 1).
    pub(crate) fn new(spectral_radius: f32) -> Self {
        Self {
            radius2: spectral_radius * spectral_radius,
            weight: 1.0,
            index: 0,
        }
    }

    /// The weight of the next iteration.
    pub(crate) fn next_weight(&mut self) -> f32 {
        self.weight = match self.index {
            _ if self.radius2 == 0.0 => 1.0,
            k if k < Self::PLAIN_ITERATIONS => 1.0,
            Self::PLAIN_ITERATIONS => 2.0 / (2.0 - self.radius2),
            _ => 4.0 / (4.0 - self.radius2 * self.weight),
        };
        self.index += 1;
        self.weight
    }

    /// Starts the sequence again from `ω = 1`.
    pub(crate) fn restart(&mut self) {
        self.index = 0;
    }
}

/// `p_i / ρ_i²` of the current iterate, into `scratch.pressure_over_density2`.
fn pressures_over_density2(s: &FluidState, scratch: &mut IisphScratch) {
    scratch
        .pressure_over_density2
        .par_iter_mut()
        .zip(scratch.pressure.par_iter())
        .zip(s.densities.par_iter())
        .for_each(|((q, &p), &rho)| *q = p / (rho * rho));
}

/// `a^p_i` from the fluid pairs' sum `Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²) ∇W_ij`, the boundary
/// gradient `B_i` and `p_i/ρ_i²`.
#[inline(always)]
fn pressure_acceleration(fluid_sum: Vec3, boundary: Vec3, p_over_i: f32) -> Vec4 {
    (-fluid_sum - boundary * (2.0 * p_over_i)).extend(0.0)
}

/// `a^p` from the current iterate.
fn pressure_accelerations(s: &FluidState, scratch: &mut IisphScratch) {
    pressures_over_density2(s, scratch);
    let (p_over, boundary) = (&scratch.pressure_over_density2, &scratch.boundary_gradient);
    let pairs = &scratch.pairs;
    scratch
        .pressure_acceleration
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, ap)| {
            let p_over_i = p_over[i];
            let q = Vec4::splat(p_over_i);
            let mut sums = [Vec4::ZERO; 3];
            for group in pairs.row(i) {
                let w = q + gather4(group.neighbors(), |j| p_over[j]);
                for (sum, g) in sums.iter_mut().zip(group.mass_gradient) {
                    *sum += g * w;
                }
            }
            let sum = lane_sum3(sums[0], sums[1], sums[2]);
            *ap = pressure_acceleration(sum, boundary[i], p_over_i);
        });
}

/// One relaxed Jacobi update of the pressures, extrapolated with the Chebyshev `weight`
/// (1: none) from the iterate before; returns the mean predicted compression before the
/// update.
fn jacobi_update(
    s: &FluidState,
    dt: f32,
    relaxation: f32,
    weight: f32,
    scratch: &mut IisphScratch,
) -> f64 {
    let n = s.len();
    let IisphScratch {
        source,
        diagonal,
        boundary_gradient,
        pressure_acceleration,
        pressure,
        previous_pressure,
        compression,
        pairs,
        ..
    } = scratch;
    let (source, diagonal, boundary, ap) = (
        &*source,
        &*diagonal,
        &*boundary_gradient,
        &*pressure_acceleration,
    );
    let dt2 = dt * dt;
    pressure
        .par_iter_mut()
        .zip(previous_pressure.par_iter_mut())
        .zip(compression.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((p, previous), error))| {
            let a_i = ap[i];
            let (ax, ay, az) = (Vec4::splat(a_i.x), Vec4::splat(a_i.y), Vec4::splat(a_i.z));
            let mut lanes = Vec4::ZERO;
            for group in pairs.row(i) {
                let [bx, by, bz, _] = lanes4(group.neighbors().map(|j| ap[j]));
                let [gx, gy, gz] = group.mass_gradient;
                lanes += (ax - bx) * gx + (ay - by) * gy + (az - bz) * gz;
            }
            let product = a_i.truncate().dot(boundary[i]) + lane_sum(lanes);
            let residual = source[i] - dt2 * product;
            *error = (-residual).max(0.0) / s.rest_densities[i];
            let a = diagonal[i];
            let old = *p;
            *p = if a < 0.0 {
                let jacobi = old + relaxation * residual / a;
                let next = if weight == 1.0 {
                    jacobi
                } else {
                    weight * (jacobi - *previous) + *previous
                };
                if next.is_finite() {
                    next.max(0.0)
                } else {
                    0.0
                }
            } else {
                0.0
            };
            *previous = old;
        });
    if n == 0 {
        0.0
    } else {
        deterministic_sum(n, |i| f64::from(compression[i])) / n as f64
    }
}

#[cfg(test)]
mod divergence_tests {
    use super::DivergenceGuard;

    #[test]
    fn a_converging_solve_never_restarts() {
        let mut guard = DivergenceGuard::new(1e-3);
        // Falling compressions, and one that rises from below the tolerance to 5 times it
        // (clamped pressures can do that): neither is divergence.
        for error in [0.05, 0.02, 0.01, 0.004, 0.002, 0.0011, 1e-5, 5e-3, 1e-3] {
            assert!(!guard.diverged(error), "restarted at {error}");
        }
    }

    #[test]
    fn a_diverging_solve_restarts_at_most_four_times() {
        let mut guard = DivergenceGuard::new(1e-3);
        let mut restarts = 0;
        let mut error = 0.002;
        for _ in 0..200 {
            if guard.diverged(error) {
                restarts += 1;
                error = 0.002;
            } else {
                error *= 1.5;
            }
        }
        assert_eq!(restarts, DivergenceGuard::MAX_RESTARTS);
        // The first restart comes once the compression has grown tenfold past its smallest.
        let mut guard = DivergenceGuard::new(1e-3);
        assert!(!guard.diverged(0.002));
        assert!(!guard.diverged(0.0199));
        assert!(guard.diverged(0.0201));
    }
}
