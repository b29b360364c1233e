//! The fluid solver: the [`FluidSolver`] itself (construction, accessors, the neighbour
//! search that starts every step and the dispatch to the pressure solver, snapshots,
//! diagnostics) and its parts, each a file of its own:
//! - `core`: the solver's state and what both pressure solvers share (time step, boundary
//!   pressures, partner forces, finiteness);
//! - `wcsph`: the weakly compressible step (paper eqs. 3–5); `iisph`: the incompressible one;
//! - leaves used by both and by the partner passes: `eos` (state equation), `pairs` (pair
//!   forms), `walls` (boundary passes), `lanes` (four-lane helpers), `records` (packed
//!   copies of what the pair passes read of a neighbour), `pair_groups` (IISPH's fluid pairs
//!   in groups of four, gradients by lanes), `kernel_set` (the kernels of a step), `scratch`
//!   (per-step buffers).

mod core;
pub(crate) mod eos;
#[cfg(target_arch = "x86_64")]
mod fill8;
mod iisph;
pub(crate) mod kernel_set;
pub(crate) mod lanes;
pub(crate) mod pair_group;
pub(crate) mod pair_groups;
pub(crate) mod pairs;
pub(crate) mod records;
pub(crate) mod scratch;
pub(crate) mod walls;
mod wcsph;

pub use self::core::{FluidSolver, StepLimit, StepReport};
#[cfg(test)]
pub(crate) use iisph::ChebyshevWeights;

use self::core::max_length;
use self::kernel_set::{Kernels, ScaledCubic};
use self::scratch::{IisphScratch, PairTerms, WallRecords};
use crate::boundary::Boundary;
use crate::error::{deterministic_sum, FluidError};
use crate::params::FluidParams;
use crate::partner::PartnerParticles;
use crate::state::FluidState;
use crate::timing::{Lap, PhaseTimes};
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use springsph_kernels::{Poly6, SmoothingKernel, Spiky, Viscosity};
use springsph_neighbors::{NeighborList, NeighborSearch, PairFilter};

/// Whole-fluid diagnostics, reduced in `f64` over fixed chunks (thread-count independent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluidDiagnostics {
    /// `Σ ½ m |v|²` (J).
    pub kinetic_energy: f64,
    /// Gravitational potential energy `Σ m (−g·x)` (J), zero at the origin. With
    /// `kinetic_energy` it is the fluid's mechanical energy, which viscosity, the walls'
    /// friction and the incompressibility constraint can only lower (a weakly compressible
    /// fluid also stores some as compression): a rise beyond the start is energy the scheme
    /// put in.
    pub potential_energy: f64,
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
            cubic: ScaledCubic::matching(&poly6, h, params.particle_spacing)?,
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
        let wall_records = WallRecords::new(&boundary);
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
            density_records: Vec::new(),
            wall_records,
            velocity_damping: 0.0,
            partners: None,
            time: 0.0,
            steps: 0,
            phase_times: PhaseTimes::default(),
            iisph: IisphScratch::default(),
            last_step_max_speed: 0.0,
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
    /// spring adjacency. With `among_themselves` false the partners are not searched against
    /// each other at all (no [`partner_neighbors`](Self::partner_neighbors)): the SPH sums
    /// need only their fluid and wall neighbours, and a body much finer than the fluid would
    /// otherwise have hundreds of body neighbours per particle within the support radius.
    pub fn enable_partners(
        &mut self,
        filter: Option<PairFilter>,
        among_themselves: bool,
    ) -> Result<(), FluidError> {
        if self.partners.is_some() {
            return Err(FluidError::InvalidParameter {
                name: "partners",
                value: 0.0,
                rule: "already enabled",
            });
        }
        let set = self.search.add_set();
        self.search.enable_search(self.fluid_set, &[set])?;
        if among_themselves {
            self.search
                .enable_search(set, &[self.fluid_set, set, self.wall_set])?;
        } else {
            self.search
                .enable_search(set, &[self.fluid_set, self.wall_set])?;
        }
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

    /// The partner particles' neighbours among themselves from the last step's search, the
    /// pair filter's pairs (spring partners) excluded; `None` without partners, when they are
    /// not searched among themselves, or before the first step.
    pub fn partner_neighbors(&self) -> Option<&NeighborList> {
        let partner = self.partners.as_ref()?;
        self.search.neighbors(partner.set, partner.set).ok()
    }

    /// SPH forces (N) on the partner particles from the last step: pressure and viscosity from
    /// the fluid, wall pressure and contact. No gravity.
    pub fn partner_forces(&self) -> &[Vec3] {
        self.partners.as_ref().map_or(&[], |p| &p.forces)
    }

    /// The fluid's share of [`partner_forces`](Self::partner_forces) (N): pressure and
    /// viscosity of the fluid particles on each partner, without the walls'.
    pub fn partner_fluid_forces(&self) -> &[Vec3] {
        self.partners.as_ref().map_or(&[], |p| &p.fluid_forces)
    }

    /// Adds fluid particles at `positions` with `velocities`, of the lattice mass at the
    /// solver's spacing and its rest density, with the next free ids (`len..len + k`, so the
    /// ids stay a permutation of `0..n`). The arrays grow as `Vec`s do, by doubling, not at
    /// every call. Densities and pressures are computed by the next step.
    pub fn add_particles(
        &mut self,
        positions: &[Vec3],
        velocities: &[Vec3],
    ) -> Result<std::ops::Range<u32>, FluidError> {
        if positions.len() != velocities.len() {
            return Err(FluidError::LengthMismatch {
                name: "velocities",
                expected: positions.len(),
                found: velocities.len(),
            });
        }
        if let Some(k) = positions
            .iter()
            .chain(velocities)
            .position(|v| !v.is_finite())
        {
            return Err(FluidError::InvalidParameter {
                name: "added particle",
                value: k as f64,
                rule: "positions and velocities must be finite",
            });
        }
        let n = self.state.len();
        let end = n + positions.len();
        if end > u32::MAX as usize {
            return Err(FluidError::LengthMismatch {
                name: "positions",
                expected: u32::MAX as usize,
                found: end,
            });
        }
        let mass = crate::sampling::lattice_mass(&self.params)?;
        let rest = self.params.rest_density;
        let s = &mut self.state;
        s.positions.extend_from_slice(positions);
        s.velocities.extend_from_slice(velocities);
        s.masses.resize(end, mass);
        s.rest_densities.resize(end, rest);
        s.densities.resize(end, rest);
        s.pressures.resize(end, 0.0);
        s.accelerations.resize(end, Vec3::ZERO);
        s.ids.extend(n as u32..end as u32);
        Ok(n as u32..end as u32)
    }

    /// Sets a uniform velocity damping `γ` (1/s, ≥ 0): each step multiplies velocities by
    /// `1/(1 + γ dt)`. A settling aid for preparing resting states (0 turns it off; it is off
    /// by default and costs nothing then beyond one multiply).
    pub fn set_velocity_damping(&mut self, damping: f32) -> Result<(), FluidError> {
        crate::error::check_non_negative("velocity_damping", damping)?;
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

    /// The largest particle speed (m/s) as the last [`step`](Self::step) left the velocities
    /// (or [`restore`](Self::restore) put them back; 0 before either), found by the step's own
    /// integration pass. Velocities changed since through [`state_mut`](Self::state_mut), and
    /// particles added since, are not in it.
    pub fn last_step_max_speed(&self) -> f32 {
        self.last_step_max_speed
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
        // The search's sets: fluid, walls and, with partners, the partners.
        let set_count = if self.partners.is_some() { 3 } else { 2 };
        // With the skin, reorder just before the search scans the grid: the candidate lists
        // are rebuilt then anyway, and the scan reads a set already in its cell order (no
        // sorting of its rows). A reorder between scans would cost a scan of its own.
        let reorder = if interval == 0 {
            false
        } else if self.search.skin() > 0.0 {
            let sets = [
                &self.state.positions[..],
                self.boundary.positions(),
                partner_positions,
            ];
            self.search.next_update_scans(&sets[..set_count])?
        } else {
            self.steps > 0 && self.steps.is_multiple_of(interval)
        };
        if reorder {
            // From the positions alone, not from the search's binning, which is as old as its
            // last grid scan.
            let perm = springsph_neighbors::cell_order_of(
                &self.state.positions,
                self.search.scan_radius(),
            )?;
            self.state.permute(&perm)?;
        }
        let counts_before = self.search.counts();
        let sets = [
            &self.state.positions[..],
            self.boundary.positions(),
            partner_positions,
        ];
        self.search.update(&sets[..set_count])?;
        if let (Some(partner), Some(input)) = (self.partners.as_mut(), partners.as_ref()) {
            partner.set_masses(input, self.params.rest_density);
        }
        let counts = self.search.counts();
        let rebuilt = counts.rebuilds > counts_before.rebuilds;
        let refreshed = counts.refreshes > counts_before.refreshes;
        self.phase_times.search_rebuilds += u64::from(rebuilt);
        self.phase_times.search_refreshes += u64::from(refreshed);
        let searched = lap.lap(&mut self.phase_times.search);
        if rebuilt {
            self.phase_times.search_rebuild_time += searched;
        } else if refreshed {
            self.phase_times.search_refresh_time += searched;
        }
        if self.params.solver.is_incompressible() {
            self.step_iisph(partners, lap)
        } else {
            self.step_wcsph(partners, lap)
        }
    }

    /// Makes the next step search its neighbours from scratch, as a solver's first step
    /// does ([`NeighborSearch::start_afresh`](springsph_neighbors::NeighborSearch::start_afresh)):
    /// with the Verlet skin the particles are reordered before each grid scan, so when the
    /// scans happen shapes the storage order and the sums' rounding. Call it where a
    /// checkpoint is written: a solver rebuilt from that checkpoint then steps bit for bit as
    /// this one. It changes no result beyond rounding.
    pub fn restart_neighbor_search(&mut self) {
        self.search.start_afresh();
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
        // Particles may have been added since the snapshot, or before it (an emitter): the
        // state takes the snapshot's count.
        let n = snapshot.positions.len();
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
        crate::error::check_non_negative("velocity_damping", snapshot.velocity_damping)?;
        if !(snapshot.time.is_finite() && snapshot.time >= 0.0) {
            return Err(FluidError::InvalidParameter {
                name: "time",
                value: snapshot.time,
                rule: "must be finite and >= 0",
            });
        }
        let s = &mut self.state;
        s.positions.resize(n, Vec3::ZERO);
        s.velocities.resize(n, Vec3::ZERO);
        s.masses.resize(n, 0.0);
        s.rest_densities.resize(n, 0.0);
        s.ids.resize(n, 0);
        s.densities.resize(n, self.params.rest_density);
        s.pressures.resize(n, 0.0);
        s.accelerations.resize(n, Vec3::ZERO);
        s.positions.copy_from_slice(&snapshot.positions);
        s.velocities.copy_from_slice(&snapshot.velocities);
        s.masses.copy_from_slice(&snapshot.masses);
        s.rest_densities.copy_from_slice(&snapshot.rest_densities);
        s.ids.copy_from_slice(&snapshot.ids);
        self.time = snapshot.time;
        self.steps = snapshot.steps;
        self.velocity_damping = snapshot.velocity_damping;
        self.last_step_max_speed = max_length(&self.state.velocities);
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
        let gravity = self.params.gravity_vector().as_dvec3();
        let potential_energy = deterministic_sum(n, |i| {
            -f64::from(s.masses[i]) * gravity.dot(s.positions[i].as_dvec3())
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
            potential_energy,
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
