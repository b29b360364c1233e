//! The command line: subcommands and their flags (clap).

use crate::error::CliError;
use clap::{Parser, Subcommand};
use springsph_io::{load_meshes, load_scene};
use springsph_scenes::Scene;
use std::path::PathBuf;

/// The command line.
#[derive(Parser)]
#[command(
    name = "springsph",
    version,
    about = "Fluids coupled with stretchable bodies, all as particles"
)]
pub struct Cli {
    #[command(subcommand)]
    /// The subcommand.
    pub command: Command,
    /// More log output (-v: debug, -vv: trace); `SPRINGSPH_LOG` overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    /// Print nothing but errors (no progress bar, no summary).
    #[arg(short, long, global = true)]
    pub quiet: bool,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// List the built-in scenes.
    List,
    /// Print a scene with every parameter, as TOML.
    Show {
        /// Scene name (see `springsph list`) or a scene TOML file.
        scene: String,
        /// Override a parameter: key.path=value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
    /// Run a scene and write its output.
    Run(RunArgs),
    /// Run a scene once per listed value and put the runs side by side, e.g.
    /// `compare membrane --set coupling.length_ratio_threshold=true,false` (the paper's Fig. 2).
    Compare(RunArgs),
    /// Continue an interrupted run from its checkpoint (DIR/checkpoint.bin).
    Resume {
        /// The run's output folder.
        dir: PathBuf,
        /// Worker threads [default: as many as the interrupted run had, which makes the result
        /// bit-identical to an uninterrupted run].
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Redraw the plots of a finished run's metrics.csv into DIR/plots/.
    Plot {
        /// A run's output folder.
        dir: PathBuf,
    },
    /// Speed against error: run dam-break, hydrostatic and membrane at several resolutions
    /// with each pressure solver and time-step policy, and write speed-vs-error.{csv,md} and
    /// plots (about five minutes on two cores).
    Bench {
        /// Output folder [default: out/bench].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads [default: one per core].
        #[arg(long)]
        threads: Option<usize>,
        /// Simulate every run for SECONDS instead of its scene's duration (a quick look; the
        /// errors then mean less).
        #[arg(long, value_name = "SECONDS")]
        time: Option<f64>,
        /// Only the runs of this scene (repeatable).
        #[arg(long = "scene", value_name = "NAME")]
        scenes: Vec<String>,
        /// Replace earlier runs in the output folder.
        #[arg(long)]
        force: bool,
    },
}

/// What `run` and `compare` take.
#[derive(clap::Args)]
pub struct RunArgs {
    /// Scene name (see `springsph list`) or a scene TOML file.
    pub scene: String,
    /// Output folder [default: out/SCENE-NAME, compare: out/compare-SCENE-NAME].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Simulated time in seconds (overrides the scene's duration).
    #[arg(long, value_name = "SECONDS")]
    pub time: Option<f64>,
    /// Worker threads [default: one per core].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output frames per simulated second (overrides output.fps).
    #[arg(long)]
    pub fps: Option<f64>,
    /// Replace a finished or interrupted run in the output folder.
    #[arg(long)]
    pub force: bool,
    /// Write a checkpoint every SECONDS of simulated time (`springsph resume DIR` continues
    /// from the latest).
    #[arg(long, value_name = "SECONDS")]
    pub checkpoint_every: Option<f64>,
    /// Override a parameter: key.path=value (repeatable); for compare, key.path=a,b,... lists
    /// the values to run.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

impl RunArgs {
    /// The scene with `overrides`, `--time` and `--fps` applied.
    pub fn scene(&self, overrides: &[String]) -> Result<Scene, CliError> {
        let mut scene = load(&self.scene, overrides)?;
        if let Some(t) = self.time {
            scene.duration = t;
        }
        if let Some(f) = self.fps {
            scene.output.fps = f;
        }
        Ok(scene)
    }
}

/// Loads a scene by name or file and applies `overrides` (`key.path=value`).
pub fn load(name: &str, overrides: &[String]) -> Result<Scene, CliError> {
    let mut scene = load_scene(name)?;
    for o in overrides {
        scene = scene.with_override(o)?;
    }
    // A mesh an override names, relative to the scene file's folder (or to the working folder
    // for a built-in scene).
    let path = std::path::Path::new(name);
    let base = match path.parent() {
        Some(parent) if path.is_file() => parent.to_path_buf(),
        _ => PathBuf::from("."),
    };
    load_meshes(&mut scene, &base)?;
    Ok(scene)
}
