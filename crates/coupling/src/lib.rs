//! Fluid–body coupling for springsph: the paper's spring-aware bucket search and length-ratio
//! density threshold (eqs. 8–10), wiring `springsph-fluid` and `springsph-softbody` together.
//!
//! ```
//! assert_eq!(springsph_coupling::CRATE, "springsph-coupling");
//! ```

/// The crate's name, for diagnostics.
pub const CRATE: &str = "springsph-coupling";
