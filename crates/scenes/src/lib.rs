//! The built-in scenes of springsph and the `springsph` command.
//!
//! A [`Scene`] is plain data (serde, `deny_unknown_fields`): `springsph show` prints it as TOML,
//! `--set key.path=value` edits any field through [`Scene::with_override`] (an unknown key is an
//! error that names the nearest valid one), and [`run`] simulates it, writing
//! `summary.json`, `metrics.csv` and ParaView frames into an output folder.
//!
//! Scenes now: `hydrostatic` (still water in a tank: bottom pressure against ρ0 g H) and
//! `dam-break` (Koshizuka & Oka 1996 geometry: surge front against two published experiments,
//! see [`validation`]).
//!
//! # Example
//! ```no_run
//! use springsph_scenes::{builtin, run, RunOptions};
//!
//! let scene = builtin("dam-break")?.with_override("fluid.sound_speed=30")?;
//! let summary = run(&scene, &RunOptions::new("out/dam-break"), &mut |_| {})?;
//! println!("front RMS error {:?}", summary.metrics.get("front_rms_error"));
//! # Ok::<(), springsph_scenes::SceneError>(())
//! ```
//! A quick one that runs as a doc test:
//! ```
//! use springsph_scenes::builtin;
//! let scene = builtin("hydrostatic")?.with_override("duration=0.01")?;
//! assert_eq!(scene.duration, 0.01);
//! assert!(builtin("hydrostatic")?.with_override("fluid.sound_sped=3").is_err());
//! # Ok::<(), springsph_scenes::SceneError>(())
//! ```

mod output;
mod runner;
mod scene;
pub mod validation;

pub use runner::{run, Progress, RunOptions, Summary};
pub use scene::{
    builtin, builtin_names, BlockSettings, OutputSettings, Scene, SceneKind, TankSettings,
};

use std::path::PathBuf;

/// Errors of scene handling and running.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// No built-in scene of that name.
    #[error("unknown scene `{name}`; built-in scenes: {known}")]
    UnknownScene {
        /// The name asked for.
        name: String,
        /// The built-in names, comma separated.
        known: String,
    },
    /// An override or scene key that does not exist.
    #[error("unknown key `{key}`{}", suggestion.as_ref().map(|s| format!("; did you mean `{s}`?")).unwrap_or_default())]
    UnknownKey {
        /// The key path given.
        key: String,
        /// The nearest valid key, if one is close.
        suggestion: Option<String>,
    },
    /// A malformed `--set` argument.
    #[error("malformed override `{0}`: expected key.path=value")]
    MalformedOverride(String),
    /// A value of the wrong type or out of range.
    #[error("invalid scene: {0}")]
    Invalid(String),
    /// From the fluid solver.
    #[error(transparent)]
    Fluid(#[from] springsph_fluid::FluidError),
    /// A file could not be written or read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl SceneError {
    pub(crate) fn io(path: impl Into<PathBuf>, err: impl std::fmt::Display) -> Self {
        Self::Io {
            path: path.into(),
            message: err.to_string(),
        }
    }
}
