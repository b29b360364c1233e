//! The scenes of springsph as a library: the scene model, the built-in scenes, overrides,
//! validation, building a simulation from a scene, actuation, metrics and the run loop. It
//! does no I/O: files, pictures and the command live in `springsph-io`,
//! `springsph-pictures` and `springsph`, which plug into the run loop as [`RunSink`]s.
//!
//! A [`Scene`] is plain data (serde, `deny_unknown_fields`). The built-in scenes are the
//! repository's `scenes/*.toml` files, compiled in ([`builtin`]). [`Scene::with_override`]
//! edits any field by its key path (an unknown key is an error naming the nearest valid one)
//! and [`Scene::validate`] checks every value against its rule, naming the key. [`build`]
//! turns a scene into a [`Simulation`] (fluid, tank walls, the body and its coupling), and
//! [`run`] steps it to the scene's duration, recording [`metrics`] at every output frame and
//! calling the sinks at each stage; [`resume`] continues from a [`RunState`].
//!
//! Scenes: `hydrostatic` (still water: bottom pressure against ρ0 g H), `dam-break` (surge
//! front against two published experiments, see [`experiments`]), the paper's three, fluid
//! and mass-spring bodies coupled by `springsph-coupling` (`coupling.length_ratio_threshold =
//! false` is the method without the paper's threshold): `membrane` (Fig. 2), `falling-box`
//! (Fig. 3: an elastic box falls into water and floats) and `jellyfish` (Figs. 4–5: a pulsing
//! bell swims), and `box-drop` / `box-drop-iisph`, references for speed comparisons.
//!
//! # What the metrics mean
//! Every scene ([`metrics::FluidReport`]): kinetic energy, density error (compression
//! `max(ρ − ρ0, 0)/ρ0`), largest speed, fluid particles outside the tank. Scenes with a body
//! ([`metrics::BodyReport`]): fluid on the wrong side of the body, largest spring stretch,
//! extremes of `L_dens`. "Wrong side" is:
//! - a sheet (`membrane`): below the lowest body particle within a horizontal distance of
//!   3 l0 (or below the lowest body particle of all where none is that close) by more than
//!   l0/2; the membrane's rim spans the tank, so that is fluid that went through it;
//! - a box (`falling-box`): inside it, i.e. the nearest body particle (within 2 l0) is an
//!   interior one, not on the lattice's faces, however the box has deformed;
//! - a bell (`jellyfish`): the distinct fluid particles that crossed the membrane (not round
//!   its rim) since the start, checked every step ([`metrics::BellCrossings`]).
//!
//! Each kind adds its own: the dam-break front and its RMS error against the experiments, the
//! hydrostatic bottom pressure against ρ0 g H, the falling box's submerged fraction, free
//! surface and settling time, the jellyfish's rise per pulse.
//!
//! # Example
//! ```
//! use springsph_scenes::{builtin, run, RunOptions};
//!
//! let scene = builtin("hydrostatic")?
//!     .with_override("duration=0.002")?
//!     .with_override("fluid.particle_spacing=0.02")?
//!     .with_override("fluid.support_radius=0.04")?;
//! assert!(builtin("hydrostatic")?.with_override("fluid.sound_sped=3").is_err());
//! let finished = run(&scene, &RunOptions::default(), &mut [])?;
//! assert!(finished.summary.steps > 0);
//! assert!(finished.summary.metrics.fluid.max_speed_m_s.is_finite());
//! # Ok::<(), springsph_scenes::SceneError>(())
//! ```
#![warn(missing_docs)]

mod actuation;
mod build;
mod builtin;
mod emitter;
mod error;
pub mod experiments;
mod mesh;
mod mesh_fill;
pub mod metrics;
mod model;
mod obstacles;
mod overrides;
mod points;
mod runner;
mod simulation;
mod sink;
mod state;
mod summary;
mod validate;
mod variants;

pub use actuation::Pulse;
pub use build::build;
pub use builtin::{builtin, builtin_mesh_file, builtin_names, builtin_text};
pub use emitter::Emitter;
pub use error::SceneError;
pub use mesh::{unit_cube, TriangleMesh};
pub use model::{
    BlockSettings, BodyIntegrator, BodySettings, BodyShape, BodyVolumeModel, ColorBy,
    CouplingSettings, EmitterSettings, FixedParticles, HeightGauge, MaterialSettings, MeshFill,
    ObstacleSettings, OutputSettings, PressureSensor, ProbeSettings, PulseSettings, RenderSettings,
    Scene, SceneKind, TankSettings,
};
pub use points::centroid;
pub use runner::{resume, run, Finished, RunOptions};
pub use simulation::{BodyLayout, Setup, Simulation, SimulationSnapshot};
pub use sink::{Frame, RunSink, RunView, SinkError};
pub use state::{RunRecord, RunState};
pub use summary::{Progress, Summary};
pub use validate::MAX_PARTICLES;
pub use variants::{expand_variants, Variant};
