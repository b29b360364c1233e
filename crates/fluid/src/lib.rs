//! Weakly compressible SPH fluid for springsph (Müller, Charypar & Gross 2003; paper eqs. 1–5).
//!
//! - [`FluidState`]: the structure-of-arrays particle state (positions, velocities, masses,
//!   densities, pressures, accelerations, per-particle rest densities, stable ids).
//! - [`Boundary`]: static wall particles after Akinci et al. 2012, each with a volume from its
//!   wall neighbours; [`sampling`] makes box tanks, box obstacles and fluid blocks.
//! - [`FluidSolver`]: one WCSPH step = neighbour search, density by poly6 summation (eq. 3),
//!   state equation (eq. 4, or Tait), symmetric spiky pressure force (eq. 5), viscosity by the
//!   viscosity-kernel Laplacian, gravity, symplectic Euler, with a CFL/force/viscosity time step
//!   or a fixed one. One parallel pass per quantity over the CSR neighbour lists; no atomics and
//!   no allocation per step (buffers are reused). [`FluidSolver::phase_times`] is its own
//!   profile (time per phase). [`WcsphKernels::CubicSpline`] replaces poly6 and spiky by one
//!   cubic spline, which keeps still water at rest for supports above 2 spacings and reads its
//!   hydrostatic pressure without the Müller pair's bias.
//! - [`PressureSolver::Iisph`]: implicit incompressible SPH (Ihmsen et al. 2014) instead of the
//!   state equation, at steps limited by the flow speed rather than the sound speed; each
//!   particle's own rest density is its target, and body particles' thresholds scale their
//!   boundary mass.
//!
//! Determinism: every per-particle quantity is a gather over its ascending neighbour list, and
//! the only reductions that feed back into the state (max speed, max acceleration for the time
//! step) are maxima, which do not depend on order; so a run is bit-identical for any thread
//! count. Diagnostic sums use fixed chunks ([`deterministic_sum`]).
//!
//! # Example: a small block of water settling in a closed box
//! ```
//! use glam::Vec3;
//! use springsph_fluid::{sampling, Boundary, FluidParams, FluidSolver, FluidState};
//!
//! let params = FluidParams::water(0.02); // 2 cm particle spacing
//! let d = params.particle_spacing;
//! let block = sampling::block(Vec3::ZERO, Vec3::new(0.1, 0.1, 0.1), d)?;
//! let mass = sampling::lattice_mass(&params)?;
//! let fluid = FluidState::new(block, mass, params.rest_density)?;
//! let walls = sampling::box_tank(Vec3::ZERO, Vec3::new(0.1, 0.2, 0.1), d, 2, false)?;
//! let boundary = Boundary::with_volume(walls, mass / params.rest_density)?;
//! let mut solver = FluidSolver::new(params, fluid, boundary)?;
//! for _ in 0..20 {
//!     solver.step()?;
//! }
//! assert!(solver.time() > 0.0);
//! assert!(solver.state().positions().iter().all(|p| p.y > 0.0));
//! # Ok::<(), springsph_fluid::FluidError>(())
//! ```
#![warn(missing_docs)]

mod boundary;
mod error;
mod params;
mod partner;
pub mod sampling;
mod solver;
mod state;
mod timing;

pub use boundary::{akinci_volumes, Boundary};
pub use error::{deterministic_sum, FluidError};
pub use params::{
    EquationOfState, FluidParams, PressureForce, PressureSolver, TimeStepPolicy, WcsphKernels,
    DEFAULT_SEARCH_SKIN, DEFAULT_SPECTRAL_RADIUS, DEFAULT_WARM_START,
};
pub use partner::PartnerParticles;
pub use solver::{FluidDiagnostics, FluidSnapshot, FluidSolver, StepLimit, StepReport};
pub use state::FluidState;
pub use timing::PhaseTimes;

#[cfg(test)]
mod tests;

#[cfg(test)]
mod iisph_tests;
