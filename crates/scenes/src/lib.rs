//! The built-in scenes of springsph and the `springsph` command.
//!
//! A [`Scene`] is plain data (serde, `deny_unknown_fields`): `springsph show` prints it as TOML,
//! `--set key.path=value` edits any field through [`Scene::with_override`] (an unknown key is an
//! error that names the nearest valid one), and [`run`] simulates it, writing
//! `summary.json`, `metrics.csv`, ParaView frames (`frames.pvd`, `frames/*.vtu`), optional
//! binary PLY frames (`output.ply`) and PNG pictures ([`render`]: `renders/*.png`,
//! `contact_sheet.png`) and plots of `metrics.csv` ([`plots`]: `plots/*.png` and `.svg`)
//! into an output folder, refusing one that holds a finished run unless
//! [`RunOptions::force`] is set. [`compare()`] runs variants of a scene (`--set key=a,b`) and puts
//! their pictures, plots and summaries side by side. Progress goes to a callback; the library
//! logs through `log` and never prints.
//!
//! Scenes now: `hydrostatic` (still water in a tank: bottom pressure against ρ0 g H),
//! `dam-break` (Koshizuka & Oka 1996 geometry: surge front against two published experiments,
//! see [`validation`]), and the paper's three, fluid and mass-spring bodies coupled by
//! `springsph-coupling` (`coupling.length_ratio_threshold=false` is the method without the
//! paper's threshold): `membrane` (Fig. 2), `falling-box` (Fig. 3: an elastic box falls into
//! water and floats) and `jellyfish` (Figs. 4–5: a pulsing bell swims).
//!
//! # Metrics in `summary.json`
//! Every scene: the counts and timings of [`Summary`], `kinetic_energy_j`, `max_speed_m_s`,
//! `max_density_error` and `mean_density_error` (compression `max(ρ − ρ0, 0)/ρ0` at the end;
//! see `springsph_fluid::FluidDiagnostics`), `outside_tank_particles` and
//! `max_outside_tank_particles` (fluid particles beyond the centres of the first wall layer,
//! half a spacing behind the tank's inner faces; at the end and the most over the output frames).
//!
//! - `hydrostatic`: `bottom_pressure_pa` is the mean pressure of the bottom layer of fluid
//!   particles (centres within one spacing of the floor), extrapolated to the floor by
//!   `ρ0 g ȳ` (ȳ the layer's mean height), averaged over every step after the settling phase
//!   (weighted by the step); `bottom_pressure_final_pa` is the same at the last step;
//!   `expected_bottom_pressure_pa` = ρ0 g H with H the initial water depth;
//!   `bottom_pressure_error` their relative difference.
//! - scenes with a body: `penetrated_fluid_particles` (fluid on the wrong side of the body,
//!   below), its maximum over the output frames `max_penetrated_fluid_particles`,
//!   `max_body_stretch` (largest `|r|/r0` over springs and frames), `min_length_ratio_density`
//!   and `max_length_ratio_density` (extremes of `L_dens` over the run),
//!   `length_ratio_threshold`; `metrics.csv` adds `body_centroid_y_m`. "Wrong side" is:
//!   - a sheet (`membrane`): below the lowest body particle within a horizontal distance of
//!     3 l0 (or below the lowest body particle of all where none is that close) by more than
//!     l0/2; the membrane's rim spans the tank, so that is fluid that went through it;
//!   - a box (`falling-box`): inside it, i.e. the nearest body particle (within 2 l0) is an
//!     interior one, not on the lattice's faces, however the box has deformed;
//!   - a bell (`jellyfish`): the distinct fluid particles that crossed the membrane (not round
//!     its rim) since the start, checked every step: near the bell (within the support
//!     radius of a body particle) a fluid particle's side is the sign of its offset from the
//!     nearest body particle along that particle's outward normal from the bell's centre; a
//!     change of side between two steps, both near a body particle not within 2 l0 of the rim,
//!     is a crossing. Water flows in and out of the opening freely.
//! - `falling-box`: `submerged_fraction` (each body particle stands for a cube of side l0;
//!   the share of that volume below the free surface), `free_surface_height_m` (by mass: the
//!   depth the fluid particles farther than the support radius from the box and the side walls
//!   would fill at rest density over that area, since SPH's top particle layer sags up to half a
//!   spacing below where the water's mass, and so its pressure, reaches), `floor_gap_m`
//!   (lowest body particle minus l0/2 above the floor), `settle_time_s` (the first output
//!   time after which the body's centroid height stays within 0.2 l0 of its final value;
//!   `null` if it never does), `body_centroid_y_m`.
//! - `jellyfish`: `pulses` (pulse periods completed after the settling phase, when pulsing
//!   starts), `displacement_per_pulse_m` (rise of the body's centroid along the axis
//!   `axis` = +y from the first pulse's start to the last complete pulse's end, over the
//!   pulses) and `pulse_displacements_m` (the rise in each pulse, from the output frames
//!   nearest the pulse boundaries).
//! - `dam-break`: `front_positions`, `[T, Z]` per output frame with `T = t √(2g/L)` and
//!   `Z = (x_max + d/2 − x_wall)/L`; `front_rms_error` (both experiments), `front_rms_error_ko`,
//!   `front_rms_error_mm`: RMS of the relative error `(Z_sim − Z_exp)/Z_exp` over the
//!   experimental points inside the simulated range, the simulated curve linearly interpolated.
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

mod body_metrics;
pub mod checkpoint;
pub mod compare;
mod output;
pub mod plots;
pub mod render;
mod runner;
mod scene;
pub mod sweep;
pub mod validate;
pub mod validation;

pub use compare::{compare, expand_variants, Comparison, Variant};
pub use runner::{resume, run, Progress, RunOptions, Summary};
pub use scene::{
    builtin, builtin_names, load_scene, BlockSettings, BodyIntegrator, BodySettings, BodyShape,
    BodyVolumeModel, CouplingSettings, FixedParticles, OutputSettings, PulseSettings, Scene,
    SceneKind, TankSettings,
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
    /// A scene value that breaks its rule ([`Scene::validate`]).
    #[error("invalid value for `{key}` = {value}: {rule}")]
    InvalidValue {
        /// The scene key, e.g. `fluid.particle_spacing`.
        key: String,
        /// The value given.
        value: String,
        /// The rule it breaks.
        rule: String,
    },
    /// From the fluid solver.
    #[error(transparent)]
    Fluid(#[from] springsph_fluid::FluidError),
    /// From the bodies.
    #[error(transparent)]
    Body(#[from] springsph_softbody::BodyError),
    /// From the coupling.
    #[error(transparent)]
    Coupling(#[from] springsph_coupling::CouplingError),
    /// The output folder holds a finished run and overwriting was not asked for.
    #[error("{} holds a finished run (summary.json); pass --force to replace it, or --out another folder", .0.display())]
    OutputExists(PathBuf),
    /// The output folder holds an interrupted run (a checkpoint) and replacing it was not
    /// asked for.
    #[error("{} holds an interrupted run (checkpoint.bin): `springsph resume {}` continues it; pass --force to replace it, or --out another folder", .0.display(), .0.display())]
    InterruptedRunExists(PathBuf),
    /// The simulation blew up: a non-finite value or a particle faster than the scene allows.
    #[error("the simulation blew up in step {step} (t = {time:.6} s): {kind} particle {id} reached {what}; {saved}")]
    BlowUp {
        /// The step that failed (1-based).
        step: u64,
        /// Simulated time before that step (s).
        time: f64,
        /// `fluid` or `body`.
        kind: &'static str,
        /// The particle's stable id.
        id: u32,
        /// Which quantity went wrong, and how.
        what: String,
        /// Where the last good state was written.
        saved: String,
    },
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
