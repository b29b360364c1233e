//! The WCSPH step.

use crate::{
    deterministic_sum, Boundary, EquationOfState, FluidError, FluidParams, FluidState,
    PressureForce, TimeStepPolicy,
};
use glam::{DVec3, Vec3, Vec4};
use rayon::prelude::*;
use springsph_kernels::{
    KernelGradient, KernelLaplacian, Poly6, SmoothingKernel, Spiky, Viscosity,
};
use springsph_neighbors::{NeighborList, NeighborSearch, PairFilter, SetId};

mod iisph;
#[cfg(test)]
pub(crate) use iisph::ChebyshevWeights;

use crate::partner::PartnerView;
use crate::timing::{Lap, PhaseTimes};
use crate::PartnerParticles;

/// What limited a step's size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepLimit {
    /// A fixed step was asked for.
    Fixed,
    /// The CFL condition (particle and sound speed).
    Cfl,
    /// The force (acceleration) condition.
    Force,
    /// The viscous diffusion condition.
    Viscosity,
    /// The policy's upper bound.
    MaxDt,
    /// The policy's lower bound: the conditions asked for less, so the step may be unstable.
    MinDt,
}

/// The outcome of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// The step taken (s).
    pub dt: f32,
    /// What chose it.
    pub limit: StepLimit,
    /// Simulated time after the step (s).
    pub time: f64,
    /// Pressure iterations of the incompressible solver (0 for WCSPH).
    pub pressure_iterations: u32,
}

/// Whole-fluid diagnostics, reduced in `f64` over fixed chunks (thread-count independent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluidDiagnostics {
    /// `Σ ½ m |v|²` (J).
    pub kinetic_energy: f64,
    /// `Σ m v` (kg·m/s).
    pub momentum: DVec3,
    /// Largest compression `max(ρ − ρ0_i, 0)/ρ0_i` over the particles. Rarefaction is left
    /// out: particles at a free surface lack neighbours and read low by construction.
    pub max_density_error: f64,
    /// Mean compression `max(ρ − ρ0_i, 0)/ρ0_i` over all particles.
    pub mean_density_error: f64,
    /// Largest speed (m/s).
    pub max_speed: f64,
}

/// The kernels a WCSPH step uses, built once for the support radius.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Kernels {
    pub(crate) poly6: Poly6,
    pub(crate) spiky: Spiky,
    pub(crate) viscosity: Viscosity,
    /// The incompressible solver's kernel: density and every gradient from one kernel, so the
    /// predicted density change is the derivative of the density sum.
    pub(crate) cubic: iisph::ScaledCubic,
}

/// What carries a [`FluidSolver`] from one step to the next, for checkpoints: see
/// [`FluidSolver::snapshot_into`] and [`FluidSolver::restore`].
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FluidSnapshot {
    /// Positions (m), in storage order.
    pub positions: Vec<Vec3>,
    /// Velocities (m/s).
    pub velocities: Vec<Vec3>,
    /// Masses (kg).
    pub masses: Vec<f32>,
    /// Per-particle rest densities (kg/m³).
    pub rest_densities: Vec<f32>,
    /// Stable ids (storage order changes with reordering).
    pub ids: Vec<u32>,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Velocity damping (1/s).
    pub velocity_damping: f32,
}

/// A weakly compressible SPH fluid in a static boundary. See the crate documentation.
#[derive(Debug)]
pub struct FluidSolver {
    params: FluidParams,
    kernels: Kernels,
    state: FluidState,
    boundary: Boundary,
    search: NeighborSearch,
    fluid_set: SetId,
    wall_set: SetId,
    /// Each wall particle's density from the walls alone, `ρ0 Σ_b' V_b' W_bb'` (self included).
    wall_base_density: Vec<f32>,
    wall_densities: Vec<f32>,
    wall_pressures: Vec<f32>,
    /// Per fluid particle, this step: `p/ρ²` and `m/ρ`, so the force pass divides per
    /// particle, not per pair.
    pair_terms: PairTerms,
    velocity_damping: f32,
    partners: Option<crate::partner::PartnerSet>,
    time: f64,
    steps: u64,
    phase_times: PhaseTimes,
    iisph: iisph::IisphScratch,
}

impl FluidSolver {
    /// A solver for `state` inside `boundary`. Densities and pressures are computed on the first
    /// step.
    pub fn new(
        params: FluidParams,
        state: FluidState,
        boundary: Boundary,
    ) -> Result<Self, FluidError> {
        params.validate()?;
        state.validate()?;
        let h = params.support_radius;
        let poly6 = Poly6::new(h)?;
        let kernels = Kernels {
            poly6,
            spiky: Spiky::new(h)?,
            viscosity: Viscosity::new(h)?,
            cubic: iisph::ScaledCubic::matching(&poly6, h, params.particle_spacing)?,
        };
        let mut search = NeighborSearch::new(h)?;
        let fluid_set = search.add_set();
        let wall_set = search.add_set();
        search.enable_search(fluid_set, &[fluid_set, wall_set])?;
        search.enable_search(wall_set, &[wall_set])?;
        search.update(&[&[], boundary.positions()])?;
        // Walls in the grid's cell order: every list that targets them comes out ascending
        // (no sorting per query) and their sums read memory in order.
        let mut boundary = boundary;
        boundary.permute(&search.cell_order(wall_set)?)?;
        search.update(&[&[], boundary.positions()])?;
        let wall_lists = search.neighbors(wall_set, wall_set)?;
        let w0 = kernels.poly6.value_r2(0.0);
        let (wp, wv) = (boundary.positions(), boundary.volumes());
        let wall_base_density: Vec<f32> = (0..boundary.len())
            .map(|b| {
                let sum: f32 = wall_lists
                    .neighbors(b)
                    .iter()
                    .map(|&c| wv[c as usize] * kernels.poly6.value(wp[b] - wp[c as usize]))
                    .sum();
                params.rest_density * (wv[b] * w0 + sum)
            })
            .collect();
        search.disable_search(wall_set, wall_set)?;
        search.enable_search(wall_set, &[fluid_set])?;
        search.set_skin(params.search_skin * h)?;
        let n_walls = boundary.len();
        Ok(Self {
            params,
            kernels,
            state,
            boundary,
            search,
            fluid_set,
            wall_set,
            wall_densities: wall_base_density.clone(),
            wall_base_density,
            wall_pressures: vec![0.0; n_walls],
            pair_terms: PairTerms::default(),
            velocity_damping: 0.0,
            partners: None,
            time: 0.0,
            steps: 0,
            phase_times: PhaseTimes::default(),
            iisph: iisph::IisphScratch::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &FluidParams {
        &self.params
    }

    /// The particle state.
    pub fn state(&self) -> &FluidState {
        &self.state
    }

    /// The particle state, for editing (positions, velocities, masses, rest densities).
    pub fn state_mut(&mut self) -> &mut FluidState {
        &mut self.state
    }

    /// The walls, in the solver's storage order (the neighbour grid's cell order, which the
    /// solver puts them in when it is built; [`wall_densities`](Self::wall_densities) and
    /// [`wall_pressures`](Self::wall_pressures) follow it).
    pub fn boundary(&self) -> &Boundary {
        &self.boundary
    }

    /// Registers partner (body) particles: from now on steps take them with
    /// [`step_with_partners`](Self::step_with_partners). `filter` excludes pairs among the
    /// partners from each other's neighbours: the paper's spring-aware search, fed with the
    /// spring adjacency.
    pub fn enable_partners(&mut self, filter: Option<PairFilter>) -> Result<(), FluidError> {
        if self.partners.is_some() {
            return Err(FluidError::InvalidParameter {
                name: "partners",
                value: 0.0,
                rule: "already enabled",
            });
        }
        let set = self.search.add_set();
        self.search.enable_search(self.fluid_set, &[set])?;
        self.search
            .enable_search(set, &[self.fluid_set, set, self.wall_set])?;
        self.search.set_pair_filter(set, filter)?;
        self.partners = Some(crate::partner::PartnerSet::new(set));
        Ok(())
    }

    /// Densities (kg/m³) of the partner particles from the last step.
    pub fn partner_densities(&self) -> &[f32] {
        self.partners.as_ref().map_or(&[], |p| &p.densities)
    }

    /// Pressures (Pa) of the partner particles from the last step.
    pub fn partner_pressures(&self) -> &[f32] {
        self.partners.as_ref().map_or(&[], |p| &p.pressures)
    }

    /// SPH forces (N) on the partner particles from the last step: pressure and viscosity from
    /// fluid and non-excluded partners, wall pressure and contact. No gravity.
    pub fn partner_forces(&self) -> &[Vec3] {
        self.partners.as_ref().map_or(&[], |p| &p.forces)
    }

    /// Sets a uniform velocity damping `γ` (1/s, ≥ 0): each step multiplies velocities by
    /// `1/(1 + γ dt)`. A settling aid for preparing resting states (0 turns it off; it is off
    /// by default and costs nothing then beyond one multiply).
    pub fn set_velocity_damping(&mut self, damping: f32) -> Result<(), FluidError> {
        crate::check_non_negative("velocity_damping", damping)?;
        self.velocity_damping = damping;
        Ok(())
    }

    /// Wall particle densities (kg/m³) from the last step.
    pub fn wall_densities(&self) -> &[f32] {
        &self.wall_densities
    }

    /// Wall particle pressures (Pa, never negative) from the last step.
    pub fn wall_pressures(&self) -> &[f32] {
        &self.wall_pressures
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Wall-clock time spent in each phase of the steps so far: the solver's profile.
    pub fn phase_times(&self) -> &PhaseTimes {
        &self.phase_times
    }

    /// Zeroes [`phase_times`](Self::phase_times) (say, after a warm-up).
    pub fn reset_phase_times(&mut self) {
        self.phase_times.reset();
    }

    /// Advances the fluid by one step. Fails if partner particles were enabled: use
    /// [`step_with_partners`](Self::step_with_partners) then.
    pub fn step(&mut self) -> Result<StepReport, FluidError> {
        if self.partners.is_some() {
            return Err(FluidError::InvalidParameter {
                name: "partners",
                value: 0.0,
                rule: "partners are enabled: call step_with_partners",
            });
        }
        self.step_impl(None)
    }

    /// Advances the fluid by one step together with the partner (body) particles, which act
    /// as SPH particles of their own mass and rest density; afterwards
    /// [`partner_forces`](Self::partner_forces) holds the SPH forces on them, equal and
    /// opposite to theirs on the fluid. The partners themselves are not moved.
    pub fn step_with_partners(
        &mut self,
        partners: PartnerParticles<'_>,
    ) -> Result<StepReport, FluidError> {
        self.step_impl(Some(partners))
    }

    fn step_impl(
        &mut self,
        partners: Option<PartnerParticles<'_>>,
    ) -> Result<StepReport, FluidError> {
        self.state.validate()?;
        let partner_positions: &[Vec3] = match (&self.partners, &partners) {
            (Some(_), Some(p)) => {
                p.validate()?;
                p.positions
            }
            (None, None) => &[],
            (None, Some(_)) => {
                return Err(FluidError::InvalidParameter {
                    name: "partners",
                    value: 0.0,
                    rule: "call enable_partners before step_with_partners",
                })
            }
            (Some(_), None) => unreachable!("step() refuses this case"),
        };
        let mut lap = Lap::start();
        let interval = u64::from(self.params.reorder_interval);
        if interval > 0 && self.steps > 0 && self.steps % interval == 0 {
            // From the positions alone: the search's own binning is as old as its last grid
            // scan, which a skin makes depend on the run's history (a resumed run would differ).
            let perm = springsph_neighbors::cell_order_of(
                &self.state.positions,
                self.search.scan_radius(),
            )?;
            self.state.permute(&perm)?;
        }
        let rebuilds_before = self.search.counts().rebuilds;
        match self.partners.as_ref().map(|p| p.set) {
            Some(_) => self.search.update(&[
                &self.state.positions,
                self.boundary.positions(),
                partner_positions,
            ])?,
            None => self
                .search
                .update(&[&self.state.positions, self.boundary.positions()])?,
        }
        let fluid_lists = self.search.neighbors(self.fluid_set, self.fluid_set)?;
        let wall_lists = self.search.neighbors(self.fluid_set, self.wall_set)?;
        if let (Some(partner), Some(input)) = (self.partners.as_mut(), partners.as_ref()) {
            partner.set_masses(input.volumes, self.params.rest_density);
        }
        self.phase_times.search_rebuilds += self.search.counts().rebuilds - rebuilds_before;
        lap.lap(&mut self.phase_times.search);
        if self.params.solver.is_incompressible() {
            return self.step_iisph(partners, lap);
        }
        density_and_pressure(
            &self.params,
            &self.kernels,
            &mut self.state,
            &self.boundary,
            fluid_lists,
            wall_lists,
            partner_view(&self.search, self.fluid_set, &self.partners, &partners)?,
        );
        self.pair_terms.update(&self.state);
        lap.lap(&mut self.phase_times.density);
        // Partner and wall pressures extrapolate this step's fluid pressures.
        self.boundary_pressures(partners.as_ref())?;
        let fluid_lists = self.search.neighbors(self.fluid_set, self.fluid_set)?;
        let wall_lists = self.search.neighbors(self.fluid_set, self.wall_set)?;
        lap.lap(&mut self.phase_times.boundary);
        accelerations(
            &self.params,
            &self.kernels,
            &mut self.state,
            Walls {
                boundary: &self.boundary,
                densities: &self.wall_densities,
                pressures: &self.wall_pressures,
            },
            fluid_lists,
            wall_lists,
            partner_view(&self.search, self.fluid_set, &self.partners, &partners)?,
            &self.pair_terms,
        );
        self.compute_partner_forces(partners.as_ref(), crate::partner::FluidPairs::Wcsph)?;
        lap.lap(&mut self.phase_times.forces);
        let (dt, limit) = self.choose_dt();
        let finite = integrate(&mut self.state, dt, self.velocity_damping);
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

    /// Wall and partner densities and pressures from this step's fluid (see
    /// `wall_density_and_pressure` and `partner_density_and_pressure`).
    fn boundary_pressures(
        &mut self,
        partners: Option<&PartnerParticles<'_>>,
    ) -> Result<(), FluidError> {
        if let (Some(partner), Some(input)) = (self.partners.as_mut(), partners) {
            crate::partner::partner_density_and_pressure(
                &self.params,
                &self.kernels,
                &self.state,
                &self.boundary,
                &self.search,
                (self.fluid_set, self.wall_set),
                partner,
                input,
            )?;
        }
        wall_density_and_pressure(
            &self.params,
            &self.kernels,
            &self.state,
            &self.boundary,
            self.search.neighbors(self.wall_set, self.fluid_set)?,
            &self.wall_base_density,
            &mut self.wall_densities,
            &mut self.wall_pressures,
        );
        Ok(())
    }

    /// The SPH forces on the partners, if any, with the fluid's pairs as `fluid_pairs` says.
    fn compute_partner_forces(
        &mut self,
        partners: Option<&PartnerParticles<'_>>,
        fluid_pairs: crate::partner::FluidPairs<'_>,
    ) -> Result<(), FluidError> {
        if let (Some(partner), Some(input)) = (self.partners.as_mut(), partners) {
            crate::partner::partner_forces(
                &self.params,
                &self.kernels,
                &self.state,
                Walls {
                    boundary: &self.boundary,
                    densities: &self.wall_densities,
                    pressures: &self.wall_pressures,
                },
                &self.search,
                (self.fluid_set, self.wall_set),
                partner,
                input,
                fluid_pairs,
            )?;
        }
        Ok(())
    }

    fn choose_dt(&self) -> (f32, StepLimit) {
        match self.params.time_step {
            TimeStepPolicy::Fixed { dt } => (dt, StepLimit::Fixed),
            TimeStepPolicy::Adaptive {
                cfl,
                min_dt,
                max_dt,
            } => {
                let d = self.params.particle_spacing;
                let v_max = max_length(&self.state.velocities);
                let a_max = max_length(&self.state.accelerations);
                let mut best = (max_dt, StepLimit::MaxDt);
                let mut consider = |dt: f32, limit| {
                    if dt < best.0 {
                        best = (dt, limit);
                    }
                };
                if self.params.solver.is_incompressible() {
                    // No sound speed: the flow alone limits the step.
                    if v_max > 0.0 {
                        consider(cfl * d / v_max, StepLimit::Cfl);
                    }
                } else {
                    consider(cfl * d / (self.params.sound_speed + v_max), StepLimit::Cfl);
                }
                if a_max > 0.0 {
                    consider(0.25 * (d / a_max).sqrt(), StepLimit::Force);
                }
                if self.params.viscosity > 0.0 {
                    let nu = self.params.viscosity / self.params.rest_density;
                    consider(0.125 * d * d / nu, StepLimit::Viscosity);
                }
                if best.0 < min_dt {
                    (min_dt, StepLimit::MinDt)
                } else {
                    best
                }
            }
        }
    }

    fn check_finite(&self) -> Result<(), FluidError> {
        let bad = |quantity: &'static str, index: usize| FluidError::Diverged {
            quantity,
            index,
            id: self.state.ids[index],
            step: self.steps,
            time: self.time,
        };
        if let Some(i) = self
            .state
            .positions
            .par_iter()
            .position_first(|p| !p.is_finite())
        {
            return Err(bad("position", i));
        }
        if let Some(i) = self
            .state
            .velocities
            .par_iter()
            .position_first(|v| !v.is_finite())
        {
            return Err(bad("velocity", i));
        }
        Ok(())
    }

    /// Copies what carries over from one step to the next into `snapshot`, reusing its
    /// buffers: the particle arrays in storage order, the clock and the velocity damping.
    /// Densities, pressures and accelerations are recomputed by every step, so they are not
    /// kept. [`FluidSolver::restore`] puts it back.
    pub fn snapshot_into(&self, snapshot: &mut FluidSnapshot) {
        let s = &self.state;
        let copy = |dst: &mut Vec<Vec3>, src: &[Vec3]| {
            dst.clear();
            dst.extend_from_slice(src);
        };
        copy(&mut snapshot.positions, &s.positions);
        copy(&mut snapshot.velocities, &s.velocities);
        snapshot.masses.clear();
        snapshot.masses.extend_from_slice(&s.masses);
        snapshot.rest_densities.clear();
        snapshot.rest_densities.extend_from_slice(&s.rest_densities);
        snapshot.ids.clear();
        snapshot.ids.extend_from_slice(&s.ids);
        snapshot.time = self.time;
        snapshot.steps = self.steps;
        snapshot.velocity_damping = self.velocity_damping;
    }

    /// A new [`FluidSnapshot`] of the solver.
    pub fn snapshot(&self) -> FluidSnapshot {
        let mut snapshot = FluidSnapshot::default();
        self.snapshot_into(&mut snapshot);
        snapshot
    }

    /// Puts a [`FluidSnapshot`] of a solver built the same way (same particle count) back:
    /// the following steps are bit-identical to those the snapshotted solver would have
    /// taken with the same thread count. Fails, changing nothing, if the snapshot does not fit.
    pub fn restore(&mut self, snapshot: &FluidSnapshot) -> Result<(), FluidError> {
        let n = self.state.len();
        let lengths = [
            ("positions", snapshot.positions.len()),
            ("velocities", snapshot.velocities.len()),
            ("masses", snapshot.masses.len()),
            ("rest_densities", snapshot.rest_densities.len()),
            ("ids", snapshot.ids.len()),
        ];
        for (name, found) in lengths {
            if found != n {
                return Err(FluidError::LengthMismatch {
                    name,
                    expected: n,
                    found,
                });
            }
        }
        let mut seen = vec![false; n];
        for &id in &snapshot.ids {
            match seen.get_mut(id as usize) {
                Some(slot) if !*slot => *slot = true,
                _ => {
                    return Err(FluidError::InvalidParameter {
                        name: "ids",
                        value: f64::from(id),
                        rule: "must be a permutation of 0..n",
                    })
                }
            }
        }
        crate::check_non_negative("velocity_damping", snapshot.velocity_damping)?;
        if !(snapshot.time.is_finite() && snapshot.time >= 0.0) {
            return Err(FluidError::InvalidParameter {
                name: "time",
                value: snapshot.time,
                rule: "must be finite and >= 0",
            });
        }
        let s = &mut self.state;
        s.positions.copy_from_slice(&snapshot.positions);
        s.velocities.copy_from_slice(&snapshot.velocities);
        s.masses.copy_from_slice(&snapshot.masses);
        s.rest_densities.copy_from_slice(&snapshot.rest_densities);
        s.ids.copy_from_slice(&snapshot.ids);
        self.time = snapshot.time;
        self.steps = snapshot.steps;
        self.velocity_damping = snapshot.velocity_damping;
        self.state.validate()?;
        self.check_finite()
    }

    /// Energy, momentum and density error of the current state.
    pub fn diagnostics(&self) -> FluidDiagnostics {
        let s = &self.state;
        let n = s.len();
        let kinetic_energy = deterministic_sum(n, |i| {
            0.5 * f64::from(s.masses[i]) * f64::from(s.velocities[i].length_squared())
        });
        let momentum = DVec3::new(
            deterministic_sum(n, |i| f64::from(s.masses[i]) * f64::from(s.velocities[i].x)),
            deterministic_sum(n, |i| f64::from(s.masses[i]) * f64::from(s.velocities[i].y)),
            deterministic_sum(n, |i| f64::from(s.masses[i]) * f64::from(s.velocities[i].z)),
        );
        let compression = |i: usize| {
            let rest = f64::from(s.rest_densities[i]);
            ((f64::from(s.densities[i]) - rest) / rest).max(0.0)
        };
        let max_density_error = (0..n)
            .into_par_iter()
            .map(compression)
            .reduce(|| 0.0, f64::max);
        let mean_density_error = if n == 0 {
            0.0
        } else {
            deterministic_sum(n, compression) / n as f64
        };
        FluidDiagnostics {
            kinetic_energy,
            momentum,
            max_density_error,
            mean_density_error,
            max_speed: f64::from(max_length(&s.velocities)),
        }
    }

    /// Total angular momentum `Σ m x × v` about the origin (kg·m²/s).
    pub fn angular_momentum(&self) -> DVec3 {
        let s = &self.state;
        let n = s.len();
        let l = |i: usize| {
            s.positions[i].as_dvec3().cross(s.velocities[i].as_dvec3()) * f64::from(s.masses[i])
        };
        DVec3::new(
            deterministic_sum(n, |i| l(i).x),
            deterministic_sum(n, |i| l(i).y),
            deterministic_sum(n, |i| l(i).z),
        )
    }
}

/// Largest `|v|` of a slice (0 for an empty one); a maximum, so independent of thread count.
fn max_length(values: &[Vec3]) -> f32 {
    values
        .par_iter()
        .map(|v| v.length_squared())
        .reduce(|| 0.0, f32::max)
        .sqrt()
}

/// The inverse of the state equation (unclamped branch): the density at pressure `p`.
#[inline(always)]
pub(crate) fn density_for_pressure(params: &FluidParams, p: f32, rest_density: f32) -> f32 {
    let c2 = params.sound_speed * params.sound_speed;
    match params.equation_of_state {
        EquationOfState::Linear => rest_density + p / c2,
        EquationOfState::Tait => {
            rest_density
                * (1.0 + 7.0 * p / (rest_density * c2))
                    .max(0.0)
                    .powf(1.0 / 7.0)
        }
    }
}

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

/// The fluid passes' view of the partners, if there are any this step.
fn partner_view<'a>(
    search: &'a NeighborSearch,
    fluid_set: SetId,
    partner: &'a Option<crate::partner::PartnerSet>,
    input: &Option<PartnerParticles<'a>>,
) -> Result<Option<PartnerView<'a>>, FluidError> {
    Ok(match (partner, input) {
        (Some(partner), Some(input)) => Some(PartnerView {
            lists: search.neighbors(fluid_set, partner.set)?,
            positions: input.positions,
            velocities: input.velocities,
            masses: &partner.masses,
            densities: &partner.densities,
            pressures: &partner.pressures,
        }),
        _ => None,
    })
}

/// The state equation with per-particle rest density.
#[inline(always)]
pub(crate) fn pressure(params: &FluidParams, density: f32, rest_density: f32) -> f32 {
    let c2 = params.sound_speed * params.sound_speed;
    let p = match params.equation_of_state {
        EquationOfState::Linear => c2 * (density - rest_density),
        EquationOfState::Tait => {
            let ratio = density / rest_density;
            let r2 = ratio * ratio;
            let r7 = r2 * r2 * r2 * ratio;
            rest_density * c2 / 7.0 * (r7 - 1.0)
        }
    };
    if params.clamp_negative_pressure {
        p.max(0.0)
    } else {
        p
    }
}

/// The pair factor of the pressure force for particle `i`: Müller (eq. 5)
/// `(m_j/ρ_j)(p_i + p_j)/(2ρ_i)` or symmetric `m_j (p_i/ρ_i² + p_j/ρ_j²)`; the acceleration is
/// `−Σ_j factor · ∇W_ij`. Shared by the fluid and partner passes, so mixed pairs are exactly
/// opposite.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PressurePair {
    muller: bool,
    p: f32,
    inv_rho: f32,
    p_over_rho2: f32,
}

impl PressurePair {
    #[inline(always)]
    pub(crate) fn new(muller: bool, p: f32, rho: f32) -> Self {
        let inv_rho = 1.0 / rho;
        Self {
            muller,
            p,
            inv_rho,
            p_over_rho2: p * inv_rho * inv_rho,
        }
    }

    #[inline(always)]
    pub(crate) fn factor(&self, m_j: f32, rho_j: f32, p_j: f32) -> f32 {
        if self.muller {
            m_j / rho_j * (self.p + p_j) * (0.5 * self.inv_rho)
        } else {
            m_j * (self.p_over_rho2 + p_j / (rho_j * rho_j))
        }
    }

    /// [`factor`](Self::factor) of four neighbours, lane by lane bit-for-bit.
    #[inline(always)]
    pub(crate) fn factor4(&self, m_j: Vec4, rho_j: Vec4, p_j: Vec4) -> Vec4 {
        if self.muller {
            m_j / rho_j * (Vec4::splat(self.p) + p_j) * Vec4::splat(0.5 * self.inv_rho)
        } else {
            m_j * (Vec4::splat(self.p_over_rho2) + p_j / (rho_j * rho_j))
        }
    }
}

/// [`wall_contact_term`] of four wall particles at squared distances `r2`, as the factor of
/// `r` per lane: lane by lane bit-for-bit the one-pair form.
#[inline(always)]
fn wall_contact_factor4(r2: Vec4, d: f32, volume: Vec4) -> Vec4 {
    let dist = springsph_kernels::sqrt_x4(r2);
    let gap = Vec4::ONE - dist / Vec4::splat(d);
    let factor = volume * gap * gap / dist;
    let inside = dist.cmplt(Vec4::splat(d)) & dist.cmpgt(Vec4::ZERO);
    Vec4::select(inside, factor, Vec4::ZERO)
}

/// The wall contact term of one wall particle at `r = x − x_b`: `V_b (1 − |r|/d)² r̂` inside
/// one spacing `d`, zero beyond (scaled by `stiffness · c²/d⁴` by the caller).
#[inline(always)]
pub(crate) fn wall_contact_term(r: Vec3, d: f32, volume: f32) -> Vec3 {
    let dist = r.length();
    if dist < d && dist > 0.0 {
        let gap = 1.0 - dist / d;
        r * (volume * gap * gap / dist)
    } else {
        Vec3::ZERO
    }
}

/// Per-particle factors of the pair forces, computed once per step after the densities.
#[derive(Debug, Default)]
pub(crate) struct PairTerms {
    /// `p/ρ²` (Pa·m⁶/kg²).
    pub(crate) pressure_over_density2: Vec<f32>,
    /// `m/ρ` (m³).
    pub(crate) volume: Vec<f32>,
}

impl PairTerms {
    pub(crate) fn update(&mut self, state: &FluidState) {
        let n = state.len();
        self.pressure_over_density2.resize(n, 0.0);
        self.volume.resize(n, 0.0);
        self.pressure_over_density2
            .par_iter_mut()
            .zip(self.volume.par_iter_mut())
            .enumerate()
            .for_each(|(i, (p_over, volume))| {
                let inv_rho = 1.0 / state.densities[i];
                *p_over = state.pressures[i] * inv_rho * inv_rho;
                *volume = state.masses[i] * inv_rho;
            });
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
#[allow(clippy::too_many_arguments)]
fn wall_density_and_pressure(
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

/// Paper eq. 3 (`ρ_i = Σ_j m_j W_poly6`, self included) plus the walls' `ψ_b = ρ0_i V_b`, then
/// eq. 4 (or Tait) for the pressure.
fn density_and_pressure(
    params: &FluidParams,
    kernels: &Kernels,
    state: &mut FluidState,
    boundary: &Boundary,
    fluid_lists: &NeighborList,
    wall_lists: &NeighborList,
    partners: Option<PartnerView<'_>>,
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
    let (wall_positions, wall_volumes) = (boundary.positions(), boundary.volumes());
    let poly6 = kernels.poly6;
    let w0 = poly6.value_r2(0.0);
    densities
        .par_iter_mut()
        .zip(pressures.par_iter_mut())
        .enumerate()
        .for_each(|(i, (density, p))| {
            let x = positions[i];
            let mut rho = masses[i] * w0;
            rho = add_kernel_terms(rho, &poly6, x, fluid_lists.neighbors(i), positions, masses);
            let wall = add_kernel_terms(
                0.0,
                &poly6,
                x,
                wall_lists.neighbors(i),
                wall_positions,
                wall_volumes,
            );
            rho += rest_densities[i] * wall;
            if let Some(partner) = &partners {
                for &b in partner.lists.neighbors(i) {
                    let b = b as usize;
                    rho += partner.masses[b] * poly6.value(x - partner.positions[b]);
                }
            }
            *density = rho;
            *p = pressure(params, rho, rest_densities[i]);
        });
}

/// A kernel value as the weighted sums see it: four lanes at once and one pair, the lanes
/// bit-for-bit the one-pair form.
pub(crate) trait LaneValue {
    /// `W` of four squared distances.
    fn values4(&self, r2: Vec4) -> Vec4;
    /// `W(r)` of one separation.
    fn value1(&self, r: Vec3) -> f32;
}

impl LaneValue for Poly6 {
    #[inline(always)]
    fn values4(&self, r2: Vec4) -> Vec4 {
        self.value_r2_x4(r2)
    }

    #[inline(always)]
    fn value1(&self, r: Vec3) -> f32 {
        self.value(r)
    }
}

/// `sum + Σ_j weights_j W(x − positions_j)` over `neighbors`, added in list order; four pairs
/// at a time, bit-for-bit the one-pair loop.
#[inline(always)]
pub(crate) fn add_kernel_terms(
    mut sum: f32,
    kernel: &impl LaneValue,
    x: Vec3,
    neighbors: &[u32],
    positions: &[Vec3],
    weights: &[f32],
) -> f32 {
    let (whole, rest) = quads(neighbors);
    for j in whole {
        let [rx, ry, rz] = separations4(x, positions, j);
        let terms = gather4(j, |j| weights[j]) * kernel.values4(rx * rx + ry * ry + rz * rz);
        for term in terms.to_array() {
            sum += term;
        }
    }
    for &j in rest {
        let j = j as usize;
        sum += weights[j] * kernel.value1(x - positions[j]);
    }
    sum
}

/// Paper eq. 5 (symmetric pressure force with the spiky gradient), the Müller viscosity force,
/// the wall pressure (and friction, if `boundary_viscosity > 0`), and gravity, divided by the
/// density: accelerations. A wall particle acts as mass `ψ_b = ρ0_i V_b` with its own density
/// and pressure in the same symmetric form as a fluid neighbour.
#[allow(clippy::too_many_arguments)]
fn accelerations(
    params: &FluidParams,
    kernels: &Kernels,
    state: &mut FluidState,
    walls: Walls<'_>,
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
    let (wall_positions, wall_volumes) = (walls.boundary.positions(), walls.boundary.volumes());
    let (wall_densities, wall_pressures) = (walls.densities, walls.pressures);
    let Kernels {
        spiky, viscosity, ..
    } = *kernels;
    let mu = params.viscosity;
    let mu_wall = params.boundary_viscosity;
    let wall_friction_factors = walls.boundary.friction_factors();
    let d = params.particle_spacing;
    let contact =
        params.wall_contact_stiffness * params.sound_speed * params.sound_speed / (d * d * d * d);
    let gravity = params.gravity_vector();
    let muller = params.pressure_force == PressureForce::Muller;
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
            let (p_over, volume) = (&terms.pressure_over_density2, &terms.volume);
            let p_over_i = p_over[i];
            let half_inv_rho = 0.5 * inv_rho;
            // Symmetric: m_j (p_i/ρ_i² + p_j/ρ_j²); Müller: (m_j/ρ_j)(p_i + p_j)/(2ρ_i).
            // Four pairs at a time (the kernels' four-lane forms), summed lane by lane in
            // list order: bit-for-bit the one-pair loop below, in less time.
            let (fluid_quads, rest) = quads(fluid_lists.neighbors(i));
            for j in fluid_quads {
                let [rx, ry, rz] = separations4(x, positions, j);
                let r2 = rx * rx + ry * ry + rz * rz;
                let factor = if muller {
                    gather4(j, |j| volume[j])
                        * (Vec4::splat(p) + gather4(j, |j| pressures[j]))
                        * Vec4::splat(half_inv_rho)
                } else {
                    gather4(j, |j| masses[j]) * (Vec4::splat(p_over_i) + gather4(j, |j| p_over[j]))
                };
                let g = spiky.gradient_factor_r2_x4(r2) * factor;
                add_lanes(&mut pressure_sum, rx * g, ry * g, rz * g);
                if mu > 0.0 {
                    let w = gather4(j, |j| volume[j]) * viscosity.laplacian_r2_x4(r2);
                    add_relative_velocity_terms(&mut viscous_sum, velocities, v, j, w);
                }
            }
            for &j in rest {
                let j = j as usize;
                let r = x - positions[j];
                let r2 = r.length_squared();
                let factor = if muller {
                    volume[j] * (p + pressures[j]) * half_inv_rho
                } else {
                    masses[j] * (p_over_i + p_over[j])
                };
                pressure_sum += r * (spiky.gradient_factor_r2(r2) * factor);
                if mu > 0.0 {
                    viscous_sum += (velocities[j] - v) * (volume[j] * viscosity.laplacian_r2(r2));
                }
            }
            // Partner (body) particles: like fluid neighbours, with their own mass, density and
            // pressure; the forces on them are computed symmetrically in `partner.rs`.
            if let Some(partner) = &partners {
                for &b in partner.lists.neighbors(i) {
                    let b = b as usize;
                    let r = x - partner.positions[b];
                    let (m_b, rho_b) = (partner.masses[b], partner.densities[b]);
                    pressure_sum += spiky.gradient(r) * pair(m_b, rho_b, partner.pressures[b]);
                    if mu > 0.0 {
                        viscous_sum +=
                            (partner.velocities[b] - v) * (m_b / rho_b * viscosity.laplacian(r));
                    }
                }
            }
            // Walls: mass ψ_b = ρ0_i V_b, their own density and pressure.
            let mut wall_pressure = Vec3::ZERO;
            let mut wall_friction = Vec3::ZERO;
            let mut wall_contact = Vec3::ZERO;
            // Four wall pairs at a time, lane by lane the one-pair loop below.
            let (wall_quads, rest) = quads(wall_lists.neighbors(i));
            for b in wall_quads {
                let [rx, ry, rz] = separations4(x, wall_positions, b);
                let r2 = rx * rx + ry * ry + rz * rz;
                let volumes = gather4(b, |b| wall_volumes[b]);
                let contact = wall_contact_factor4(r2, d, volumes);
                add_lanes(&mut wall_contact, rx * contact, ry * contact, rz * contact);
                let psi = Vec4::splat(rest_densities[i]) * volumes;
                let factor = pairing.factor4(
                    psi,
                    gather4(b, |b| wall_densities[b]),
                    gather4(b, |b| wall_pressures[b]),
                );
                let g = spiky.gradient_factor_r2_x4(r2);
                add_lanes(
                    &mut wall_pressure,
                    rx * g * factor,
                    ry * g * factor,
                    rz * g * factor,
                );
                if mu_wall > 0.0 {
                    let w = gather4(b, |b| wall_friction_factors[b])
                        * volumes
                        * viscosity.laplacian_r2_x4(r2);
                    let (wx, wy, wz) = (
                        Vec4::splat(v.x) * w,
                        Vec4::splat(v.y) * w,
                        Vec4::splat(v.z) * w,
                    );
                    add_lanes(&mut wall_friction, -wx, -wy, -wz);
                }
            }
            for &b in rest {
                let b = b as usize;
                let r = x - wall_positions[b];
                wall_contact += wall_contact_term(r, d, wall_volumes[b]);
                let psi = rest_densities[i] * wall_volumes[b];
                wall_pressure +=
                    spiky.gradient(r) * pair(psi, wall_densities[b], wall_pressures[b]);
                if mu_wall > 0.0 {
                    wall_friction -=
                        v * (wall_friction_factors[b] * wall_volumes[b] * viscosity.laplacian(r));
                }
            }
            *acceleration = gravity - pressure_sum - wall_pressure
                + wall_contact * contact
                + viscous_sum * (mu * inv_rho)
                + wall_friction * (mu_wall * inv_rho);
        });
}

/// A neighbour row as whole quads of indices, for the four-lane loops, and the rest.
#[inline(always)]
fn quads(row: &[u32]) -> (impl Iterator<Item = [usize; 4]> + '_, &[u32]) {
    let (quads, rest) = row.split_at(row.len() & !3);
    let quads = quads
        .chunks_exact(4)
        .map(|q| [q[0] as usize, q[1] as usize, q[2] as usize, q[3] as usize]);
    (quads, rest)
}

/// `f` of four neighbours, one per lane.
#[inline(always)]
fn gather4(j: [usize; 4], f: impl Fn(usize) -> f32) -> Vec4 {
    Vec4::new(f(j[0]), f(j[1]), f(j[2]), f(j[3]))
}

/// `x − positions[j]` of four neighbours, by component (x, y, z), one pair per lane.
#[inline(always)]
fn separations4(x: Vec3, positions: &[Vec3], j: [usize; 4]) -> [Vec4; 3] {
    [
        Vec4::splat(x.x) - gather4(j, |j| positions[j].x),
        Vec4::splat(x.y) - gather4(j, |j| positions[j].y),
        Vec4::splat(x.z) - gather4(j, |j| positions[j].z),
    ]
}

/// Adds `(velocities_j − v) w_j` of four neighbours, lane 0 first (`add_lanes`).
#[inline(always)]
pub(crate) fn add_relative_velocity_terms(
    sum: &mut Vec3,
    velocities: &[Vec3],
    v: Vec3,
    j: [usize; 4],
    w: Vec4,
) {
    add_lanes(
        sum,
        (gather4(j, |j| velocities[j].x) - Vec4::splat(v.x)) * w,
        (gather4(j, |j| velocities[j].y) - Vec4::splat(v.y)) * w,
        (gather4(j, |j| velocities[j].z) - Vec4::splat(v.z)) * w,
    );
}

/// Adds four pairs' terms, lane 0 first, to `sum`: the order a one-pair loop adds them in.
#[inline(always)]
fn add_lanes(sum: &mut Vec3, x: Vec4, y: Vec4, z: Vec4) {
    let (x, y, z) = (x.to_array(), y.to_array(), z.to_array());
    for k in 0..4 {
        *sum += Vec3::new(x[k], y[k], z[k]);
    }
}

/// Symplectic Euler: `v += a dt`, then `x += v dt`.
///
/// With `damping > 0` (1/s) the new velocity is also multiplied by `1/(1 + damping·dt)`
/// (implicit drag, stable for any step): a settling aid, zero by default.
/// Returns whether every new position and velocity is finite (the same pass checks them).
fn integrate(state: &mut FluidState, dt: f32, damping: f32) -> bool {
    let keep = 1.0 / (1.0 + damping * dt);
    state
        .velocities
        .par_iter_mut()
        .zip(state.positions.par_iter_mut())
        .zip(state.accelerations.par_iter())
        .with_min_len(1024)
        .map(|((v, x), a)| {
            *v = (*v + *a * dt) * keep;
            *x += *v * dt;
            x.is_finite() & v.is_finite()
        })
        .reduce(|| true, |a, b| a & b)
}
