//! Weakly compressible SPH fluid for springsph (Müller et al. 2003; paper eqs. 1–5).
//!
//! This crate will hold the SoA fluid state and the WCSPH step (density by poly6 summation,
//! state equation, symmetric spiky pressure force, viscosity Laplacian, boundary particles after
//! Akinci et al. 2012, CFL time step). It builds on `springsph-kernels` and
//! `springsph-neighbors`; see `ARCHITECTURE.md`.
//!
//! ```
//! // The fluid crate is not yet filled; its dependencies already are:
//! assert_eq!(springsph_fluid::CRATE, "springsph-fluid");
//! ```

/// The crate's name, for diagnostics.
pub const CRATE: &str = "springsph-fluid";
