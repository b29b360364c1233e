//! The built-in scenes of springsph and the `springsph` command.
//!
//! ```
//! assert_eq!(springsph_scenes::CRATE, "springsph-scenes");
//! ```

/// The crate's name, for diagnostics.
pub const CRATE: &str = "springsph-scenes";
