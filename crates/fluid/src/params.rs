//! Fluid parameters.

use crate::error::check_non_negative;
use crate::error::check_positive;
use crate::error::FluidError;
use glam::Vec3;

/// The state equation `p(ρ)` with per-particle rest density `ρ0_i`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum EquationOfState {
    /// The paper's eq. 4, `p = k (ρ − ρ0_i)` with `k = c²` (c the sound speed).
    Linear,
    /// Tait, `p = B ((ρ/ρ0_i)^7 − 1)` with `B = ρ0_i c² / 7`.
    Tait,
}

/// The discrete pressure force.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum PressureForce {
    /// The paper's eq. 5 (Müller et al. 2003), `−Σ m_j (p_i + p_j)/(2ρ_j) ∇W`. Momentum
    /// conserving, but in a full neighbourhood it recovers only half of `∇p` (the `p_i` half sums
    /// to zero), so still water settles at up to twice the hydrostatic pressure (measured +50 %
    /// in the `hydrostatic` scene).
    Muller,
    /// The standard symmetric form `−ρ_i Σ m_j (p_i/ρ_i² + p_j/ρ_j²) ∇W`: momentum conserving
    /// and consistent, `∇p` in full. The default: the `hydrostatic` scene settles within 3 %
    /// of ρ0 g H with it, against +50 % with [`PressureForce::Muller`] (same walls, c = 50 m/s).
    Symmetric,
}

/// The kernels of the weakly compressible step's density sum and pressure gradient. IISPH
/// always uses [`WcsphKernels::CubicSpline`]'s kernel for both. The viscosity force uses
/// Müller's viscosity Laplacian with either.
///
/// ```
/// use glam::Vec3;
/// use springsph_fluid::*;
///
/// // Water at rest in a tank, with a support of three spacings.
/// let mut params = FluidParams::water(0.02);
/// params.wcsph_kernels = WcsphKernels::CubicSpline;
/// params.support_radius = 3.0 * params.particle_spacing;
/// let d = params.particle_spacing;
/// let block = sampling::block(Vec3::ZERO, Vec3::new(0.1, 0.1, 0.1), d)?;
/// let mass = sampling::lattice_mass(&params)?;
/// let fluid = FluidState::new(block, mass, params.rest_density)?;
/// let walls = sampling::box_tank(Vec3::ZERO, Vec3::new(0.1, 0.2, 0.1), d, 3, false)?;
/// let boundary = Boundary::with_volume(walls, mass / params.rest_density)?;
/// let mut solver = FluidSolver::new(params, fluid, boundary)?;
/// for _ in 0..20 {
///     solver.step()?;
/// }
/// assert!(solver.diagnostics().max_density_error < 0.01);
/// # Ok::<(), FluidError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum WcsphKernels {
    /// The paper's (Müller et al. 2003): poly6 for the density (eq. 3), the spiky gradient for
    /// the pressure force (eq. 5). The two kernels' discrete sums do not match: on the rest
    /// lattice at `h = 2d` the spiky gradient recovers only 1/1.056 of the `∇p` that goes with the
    /// poly6 density, so still water settles a few percent above `ρ0 g H`; and with `h` above about
    /// `2d` still water under gravity is unstable (docs/performance.md, "Kernels").
    #[default]
    Muller,
    /// One cubic spline (Monaghan 1992) for the density and its own gradient for the pressure
    /// force, scaled so that an interior particle of the rest lattice sums to the same density
    /// as with poly6 (the kernel the particle masses are calibrated for). Still water settles
    /// within 1 % of `ρ0 g H` and stays still with `h` up to `3d` (docs/performance.md).
    CubicSpline,
}

/// How the time step is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "kebab-case", deny_unknown_fields)
)]
pub enum TimeStepPolicy {
    /// Always this step (s).
    Fixed {
        /// The time step (s).
        dt: f32,
    },
    /// The smallest of the CFL condition `cfl · d / (c + v_max)` (d the particle spacing), the
    /// force condition `0.25 √(d / a_max)` and the viscous condition `0.125 d² ρ0 / μ`,
    /// clamped to `[min_dt, max_dt]`.
    Adaptive {
        /// CFL number, typically 0.2–0.5.
        cfl: f32,
        /// Lower bound (s).
        min_dt: f32,
        /// Upper bound (s).
        max_dt: f32,
    },
}

/// The default [`PressureSolver::Iisph`] `spectral_radius` of the Chebyshev acceleration: the
/// fewest iterations on `box-drop-iisph` among the radii tried (docs/performance.md).
pub const DEFAULT_SPECTRAL_RADIUS: f32 = 0.95;

#[cfg(feature = "serde")]
fn default_spectral_radius() -> f32 {
    DEFAULT_SPECTRAL_RADIUS
}

/// The default [`PressureSolver::Iisph`] `warm_start`: the fraction of the last step's
/// pressure each step's solve starts from (docs/performance.md compares it with Ihmsen et
/// al.'s 0.5).
pub const DEFAULT_WARM_START: f32 = 0.5;

#[cfg(feature = "serde")]
fn default_warm_start() -> f32 {
    DEFAULT_WARM_START
}

/// How pressures are found.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "kebab-case", deny_unknown_fields)
)]
pub enum PressureSolver {
    /// Weakly compressible SPH: pressures from the state equation at each particle's density
    /// (paper eq. 4, or Tait). Needs a step below the acoustic CFL limit `d / c`.
    #[default]
    Wcsph,
    /// Implicit incompressible SPH (Ihmsen et al. 2014): each step solves the pressure Poisson
    /// equation `Δt² ∇·(∇p/ρ) = ρ0_i − ρ*_i` by relaxed Jacobi iterations (Chebyshev-
    /// accelerated, see `spectral_radius`), with walls and body particles as boundaries that
    /// mirror the fluid particle's pressure (walls adding its hydrostatic part, see
    /// [`FluidParams::iisph_hydrostatic_walls`]), until the mean predicted compression is below
    /// `max_density_error`. The step is limited by the flow
    /// speed only (`cfl · d / v_max`), not by the sound speed. Each fluid particle's own rest
    /// density `ρ0_i` is its target; a body particle of rest density `ρ0_b` (the coupling's
    /// length-ratio threshold) counts with `ρ0/ρ0_b` times its SPH mass, so a stretched body
    /// (lower threshold) holds the fluid off as the state equation's higher pressure does in
    /// WCSPH.
    Iisph {
        /// Target mean compression `max(ρ − ρ0_i, 0)/ρ0_i` over the fluid (e.g. 0.001).
        max_density_error: f32,
        /// Most Jacobi iterations per step (at least 2 are always taken).
        max_iterations: u32,
        /// Jacobi relaxation factor ω in (0, 1] (Ihmsen et al. use 0.5).
        relaxation: f32,
        /// The relaxed Jacobi iteration's spectral radius as Chebyshev acceleration assumes
        /// it, in [0, 1); 0 turns the acceleration off. Closer to 1 helps slow, deep modes
        /// (a tall still column) but overshoots more; an iteration whose compression grows
        /// past where its run of extrapolations began falls back to plain steps. Default
        /// [`DEFAULT_SPECTRAL_RADIUS`].
        #[cfg_attr(feature = "serde", serde(default = "default_spectral_radius"))]
        spectral_radius: f32,
        /// The fraction of the last step's pressure each step's solve starts from, in
        /// [0, 1]: 0 starts from zero pressure, Ihmsen et al. use 0.5. Default
        /// [`DEFAULT_WARM_START`].
        #[cfg_attr(feature = "serde", serde(default = "default_warm_start"))]
        warm_start: f32,
    },
}

impl PressureSolver {
    /// IISPH at a 0.1 % mean density error, at most 100 iterations, ω = 0.5.
    ///
    /// ```
    /// use glam::Vec3;
    /// use springsph_fluid::*;
    ///
    /// let mut params = FluidParams::water(0.02);
    /// params.solver = PressureSolver::iisph();
    /// params.time_step = TimeStepPolicy::Fixed { dt: 0.004 }; // 20× the WCSPH step here
    /// let d = params.particle_spacing;
    /// let block = sampling::block(Vec3::ZERO, Vec3::new(0.1, 0.1, 0.1), d)?;
    /// let mass = sampling::lattice_mass(&params)?;
    /// let fluid = FluidState::new(block, mass, params.rest_density)?;
    /// let walls = sampling::box_tank(Vec3::ZERO, Vec3::new(0.1, 0.2, 0.1), d, 2, false)?;
    /// let boundary = Boundary::with_volume(walls, mass / params.rest_density)?;
    /// let mut solver = FluidSolver::new(params, fluid, boundary)?;
    /// for _ in 0..25 {
    ///     let report = solver.step()?;
    ///     assert!(report.pressure_iterations >= 2);
    /// }
    /// assert!(solver.diagnostics().mean_density_error < 0.005);
    /// # Ok::<(), FluidError>(())
    /// ```
    pub fn iisph() -> Self {
        Self::Iisph {
            max_density_error: 0.001,
            max_iterations: 100,
            relaxation: 0.5,
            spectral_radius: DEFAULT_SPECTRAL_RADIUS,
            warm_start: DEFAULT_WARM_START,
        }
    }

    /// True for an incompressible solver (the step ignores the sound speed).
    pub fn is_incompressible(&self) -> bool {
        !matches!(self, Self::Wcsph)
    }
}

/// Parameters of the SPH fluid. All SI.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct FluidParams {
    /// Initial particle spacing `d` (m): sets the mass and the CFL length.
    pub particle_spacing: f32,
    /// Kernel support radius `h` (m), usually 2 d.
    pub support_radius: f32,
    /// Rest density `ρ0` (kg/m³) of new particles.
    pub rest_density: f32,
    /// Numerical sound speed `c` (m/s); about ten times the largest flow speed keeps density
    /// errors near 1 %.
    pub sound_speed: f32,
    /// The state equation.
    pub equation_of_state: EquationOfState,
    /// The pressure force discretisation.
    pub pressure_force: PressureForce,
    /// Clamp negative pressures to zero (no tension at the free surface).
    pub clamp_negative_pressure: bool,
    /// Dynamic viscosity `μ` (Pa·s) of the Müller viscosity force between fluid particles.
    /// Weakly compressible SPH needs it well above water's 10⁻³ Pa·s to damp acoustic noise:
    /// with `c = 25 m/s`, `d = 1 cm`, `μ = 1 Pa·s` (ν = 10⁻³ m²/s, like an artificial viscosity
    /// α ≈ 0.02) still water stays at rest, while `μ ≤ 0.5 Pa·s` lets spurious motion grow
    /// (measured with the `hydrostatic` scene).
    pub viscosity: f32,
    /// Dynamic viscosity (Pa·s) between fluid and wall particles: 0 is a free-slip wall.
    pub boundary_viscosity: f32,
    /// Scale of the short-range wall contact force (0 turns it off). Each wall particle closer
    /// than one spacing `d` pushes a fluid particle away with `(V_b/d³)(c²/d)(1 − r/d)²`
    /// times this: a conservative potential that is zero for fluid resting on the wall
    /// lattice and stops lone splash particles, whose own pressure is zero, from passing
    /// through the wall (they otherwise do: `walls_hold_water_in_a_closed_tank`).
    pub wall_contact_stiffness: f32,
    /// Gravity (m/s²).
    pub gravity: [f32; 3],
    /// Time-step policy.
    pub time_step: TimeStepPolicy,
    /// Reorder particles into grid-cell order every this many steps (0: never). With the
    /// Verlet skin on (`search_skin > 0`), any non-zero value reorders just before each
    /// grid scan of the search instead, when the lists are rebuilt anyway.
    pub reorder_interval: u32,
    /// Verlet skin of the neighbour search, as a fraction of the support radius (0: off).
    /// With a skin `s·h`, the grid is scanned for pairs closer than `(1 + s)·h` only when the
    /// two largest moves since the last scan add up to `s·h`; the steps between filter those
    /// candidates. The neighbour lists are the same as with no skin; the periodic reorder sorts
    /// by cells of `(1 + s)·h`, so the particle order, and with it the rounding of the sums,
    /// differs from a run without a skin.
    /// The default 0.2 was the fastest on `box-drop`'s whole second among the skins tried
    /// (docs/performance.md). Long steps (IISPH at 4 ms) move particles past any useful
    /// skin every step or two; the search then scans without the skin by itself (see
    /// `NeighborSearch::set_skin`), and 0 saves only the skin's occasional retries.
    /// Must be 0 or in `[0.001, 1]`.
    #[cfg_attr(feature = "serde", serde(default = "default_search_skin"))]
    pub search_skin: f32,
    /// The pressure solver (WCSPH unless set).
    #[cfg_attr(feature = "serde", serde(default))]
    pub solver: PressureSolver,
    /// IISPH only: a wall particle's pressure is the fluid particle's own plus its hydrostatic
    /// part `ρ_i g·(x_b − x_i)` (true, the default), or the fluid particle's own alone (false,
    /// mirrored, which reads still water's floor pressure too high; the measurements are in
    /// docs/performance.md). WCSPH's walls always extrapolate the fluid's pressures with that
    /// part (Adami et al. 2012), whatever this is.
    #[cfg_attr(feature = "serde", serde(default = "default_true"))]
    pub iisph_hydrostatic_walls: bool,
    /// WCSPH only: the density and pressure-gradient kernels (the paper's Müller pair unless
    /// set). IISPH always uses the cubic spline.
    #[cfg_attr(feature = "serde", serde(default))]
    pub wcsph_kernels: WcsphKernels,
}

#[cfg(feature = "serde")]
fn default_true() -> bool {
    true
}

/// The default [`FluidParams::search_skin`], a fraction of the support radius.
pub const DEFAULT_SEARCH_SKIN: f32 = 0.2;

#[cfg(feature = "serde")]
fn default_search_skin() -> f32 {
    DEFAULT_SEARCH_SKIN
}

impl FluidParams {
    /// Water-like defaults for spacing `d`: `h = 2d`, `ρ0 = 1000`, `c = 25 m/s`, linear state
    /// equation (paper eq. 4), the paper's kernels ([`WcsphKernels::Muller`]), the symmetric pressure
    /// force (see [`PressureForce`]), with negative-pressure clamp, `μ = 1 Pa·s` (see [`FluidParams::viscosity`]), free-slip walls, gravity −9.81 y,
    /// adaptive step with CFL 0.4 in `[10⁻⁶, 10⁻³]` s.
    pub fn water(particle_spacing: f32) -> Self {
        Self {
            particle_spacing,
            support_radius: 2.0 * particle_spacing,
            rest_density: 1000.0,
            sound_speed: 25.0,
            equation_of_state: EquationOfState::Linear,
            pressure_force: PressureForce::Symmetric,
            clamp_negative_pressure: true,
            viscosity: 1.0,
            boundary_viscosity: 0.0,
            wall_contact_stiffness: 1.0,
            gravity: [0.0, -9.81, 0.0],
            time_step: TimeStepPolicy::Adaptive {
                cfl: 0.4,
                min_dt: 1e-6,
                max_dt: 1e-3,
            },
            reorder_interval: 32,
            search_skin: DEFAULT_SEARCH_SKIN,
            solver: PressureSolver::Wcsph,
            iisph_hydrostatic_walls: true,
            wcsph_kernels: WcsphKernels::Muller,
        }
    }

    /// Gravity as a vector.
    pub fn gravity_vector(&self) -> Vec3 {
        Vec3::from_array(self.gravity)
    }

    /// Checks every parameter against its valid range.
    pub fn validate(&self) -> Result<(), FluidError> {
        check_positive("particle_spacing", self.particle_spacing)?;
        check_positive("support_radius", self.support_radius)?;
        if self.support_radius < self.particle_spacing {
            return Err(FluidError::InvalidParameter {
                name: "support_radius",
                value: f64::from(self.support_radius),
                rule: "must be at least particle_spacing (2 × is usual)",
            });
        }
        // Neighbour counts grow as (h/d)³: at 10 d, over 4,000 per particle.
        if self.support_radius > 10.0 * self.particle_spacing {
            return Err(FluidError::InvalidParameter {
                name: "support_radius",
                value: f64::from(self.support_radius),
                rule: "must be at most 10 × particle_spacing (2 × is usual)",
            });
        }
        check_positive("rest_density", self.rest_density)?;
        check_positive("sound_speed", self.sound_speed)?;
        check_non_negative("viscosity", self.viscosity)?;
        check_non_negative("boundary_viscosity", self.boundary_viscosity)?;
        check_non_negative("wall_contact_stiffness", self.wall_contact_stiffness)?;
        if !(self.search_skin == 0.0 || (0.001..=1.0).contains(&self.search_skin)) {
            return Err(FluidError::InvalidParameter {
                name: "search_skin",
                value: f64::from(self.search_skin),
                rule: "must be 0 (off) or in [0.001, 1] (a fraction of support_radius)",
            });
        }
        if !self.gravity.iter().all(|g| g.is_finite()) {
            return Err(FluidError::InvalidParameter {
                name: "gravity",
                value: f64::NAN,
                rule: "must be finite",
            });
        }
        if let PressureSolver::Iisph {
            max_density_error,
            max_iterations,
            relaxation,
            spectral_radius,
            warm_start,
        } = self.solver
        {
            check_positive("solver.max_density_error", max_density_error)?;
            if max_density_error >= 1.0 {
                return Err(FluidError::InvalidParameter {
                    name: "solver.max_density_error",
                    value: f64::from(max_density_error),
                    rule: "must be below 1 (it is a fraction: 0.001 is 0.1 %)",
                });
            }
            if max_iterations == 0 {
                return Err(FluidError::InvalidParameter {
                    name: "solver.max_iterations",
                    value: 0.0,
                    rule: "must be at least 1",
                });
            }
            check_positive("solver.relaxation", relaxation)?;
            if relaxation > 1.0 {
                return Err(FluidError::InvalidParameter {
                    name: "solver.relaxation",
                    value: f64::from(relaxation),
                    rule: "must be in (0, 1]",
                });
            }
            if !(0.0..1.0).contains(&spectral_radius) {
                return Err(FluidError::InvalidParameter {
                    name: "solver.spectral_radius",
                    value: f64::from(spectral_radius),
                    rule: "must be in [0, 1) (0 turns the Chebyshev acceleration off)",
                });
            }
            if !(0.0..=1.0).contains(&warm_start) {
                return Err(FluidError::InvalidParameter {
                    name: "solver.warm_start",
                    value: f64::from(warm_start),
                    rule: "must be in [0, 1] (a fraction of the last step's pressure)",
                });
            }
        }
        match self.time_step {
            TimeStepPolicy::Fixed { dt } => check_positive("time_step.dt", dt)?,
            TimeStepPolicy::Adaptive {
                cfl,
                min_dt,
                max_dt,
            } => {
                check_positive("time_step.cfl", cfl)?;
                check_positive("time_step.min_dt", min_dt)?;
                check_positive("time_step.max_dt", max_dt)?;
                if min_dt > max_dt {
                    return Err(FluidError::InvalidParameter {
                        name: "time_step.min_dt",
                        value: f64::from(min_dt),
                        rule: "must not exceed time_step.max_dt",
                    });
                }
            }
        }
        Ok(())
    }
}
