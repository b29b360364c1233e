//! Mass-spring deformable bodies for springsph (paper eqs. 6–7).
//!
//! This crate will hold the SoA body state, springs built by a connection radius, the
//! spring + damper force, fixed particles, and explicit and implicit (faer) integrators.
//!
//! ```
//! assert_eq!(springsph_softbody::CRATE, "springsph-softbody");
//! ```

/// The crate's name, for diagnostics.
pub const CRATE: &str = "springsph-softbody";
