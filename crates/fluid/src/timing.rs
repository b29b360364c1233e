//! Wall-clock time spent in each phase of the solver's steps: the solver's own profile.

use std::time::{Duration, Instant};

/// Accumulated wall-clock time per phase of [`FluidSolver`](crate::solver::FluidSolver) steps since
/// the solver was built or [`reset`](PhaseTimes::reset). Measured with [`Instant`] around each
/// phase (a few hundred nanoseconds per step); the figures depend on the machine and load, and
/// nothing in the simulation depends on them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PhaseTimes {
    /// Reordering into cell order, grid binning and neighbour lists.
    pub search: Duration,
    /// Fluid densities and pressures (state equation), or the incompressible solver's setup
    /// (densities, source terms, diagonal).
    pub density: Duration,
    /// Wall and partner densities and pressures.
    pub boundary: Duration,
    /// Accelerations of the fluid (and forces on partners).
    pub forces: Duration,
    /// The incompressible solver's pressure iterations (zero for WCSPH).
    pub pressure_solve: Duration,
    /// Time-step choice, integration and the finiteness check.
    pub integrate: Duration,
    /// Steps measured.
    pub steps: u64,
    /// Pressure iterations of the incompressible solver, summed over the steps.
    pub pressure_iterations: u64,
    /// Steps whose neighbour search scanned the grid (all of them without a search skin;
    /// with one, the others filtered the skin's candidates or refreshed a few particles).
    pub search_rebuilds: u64,
    /// Steps whose neighbour search, with a skin, searched only the few particles that moved
    /// far since the last scan and kept everyone else's candidates (no grid scan).
    pub search_refreshes: u64,
    /// The part of [`search`](Self::search) spent in the steps counted by
    /// [`search_rebuilds`](Self::search_rebuilds).
    pub search_rebuild_time: Duration,
    /// The part of [`search`](Self::search) spent in the steps counted by
    /// [`search_refreshes`](Self::search_refreshes). The rest of it went to the steps that
    /// only filtered the skin's candidates.
    pub search_refresh_time: Duration,
}

impl PhaseTimes {
    /// The sum of all phases.
    pub fn total(&self) -> Duration {
        self.search
            + self.density
            + self.boundary
            + self.forces
            + self.pressure_solve
            + self.integrate
    }

    /// Zeroes every figure.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// `(name, time)` for each phase, in step order.
    pub fn phases(&self) -> [(&'static str, Duration); 6] {
        [
            ("search", self.search),
            ("density", self.density),
            ("boundary", self.boundary),
            ("forces", self.forces),
            ("pressure_solve", self.pressure_solve),
            ("integrate", self.integrate),
        ]
    }
}

/// A stopwatch that adds the time since its last lap to a phase.
pub(crate) struct Lap(Instant);

impl Lap {
    pub(crate) fn start() -> Self {
        Self(Instant::now())
    }

    /// Adds the time since the last lap to `phase` and starts the next lap; returns that time.
    pub(crate) fn lap(&mut self, phase: &mut Duration) -> Duration {
        let now = Instant::now();
        let elapsed = now - self.0;
        *phase += elapsed;
        self.0 = now;
        elapsed
    }
}
