//! `springsph`, the command: list, show, run, resume and compare scenes, redraw plots, and
//! the speed-against-error sweep. Each subcommand is a module of [`commands`]; every one
//! that runs a scene goes through [`commands::run::run_into`], which plugs the file, picture
//! and progress sinks into the scene library's run loop. Errors end the command with one
//! line, the error and the flag that mends it ([`CliError::line`]).
//!
//! # Example
//! ```
//! use springsph::commands::run::{run_into, Target};
//! use springsph_scenes::builtin;
//!
//! let dir = std::env::temp_dir().join(format!("springsph-cli-doc-{}", std::process::id()));
//! let scene = builtin("hydrostatic")?
//!     .with_override("duration=0.002")?
//!     .with_override("fluid.particle_spacing=0.02")?
//!     .with_override("fluid.support_radius=0.04")?;
//! let summary = run_into(&scene, &Target::new(&dir), &mut |_| {})?;
//! assert!(summary.steps > 0 && dir.join("summary.json").exists());
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok::<(), springsph::CliError>(())
//! ```
#![warn(missing_docs)]

pub mod args;
pub mod commands;
mod error;
mod terminal;

pub use error::CliError;

use args::{Cli, Command};
use clap::Parser as _;
use std::process::ExitCode;

/// Parses the command line, runs the subcommand and turns an error into one line on
/// standard error and a non-zero exit.
pub fn main() -> ExitCode {
    match execute(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("springsph: error: {}", e.line());
            ExitCode::FAILURE
        }
    }
}

/// Runs one parsed command line.
pub fn execute(cli: Cli) -> Result<(), CliError> {
    let bar = terminal::progress_bar(cli.quiet);
    terminal::init_logging(cli.verbose, cli.quiet, bar.clone());
    let quiet = cli.quiet;
    match cli.command {
        Command::List => commands::show::list(),
        Command::Show { scene, overrides } => commands::show::show(&scene, &overrides),
        Command::Run(args) => commands::run::command(&args, &bar, quiet),
        Command::Resume { dir, threads } => commands::resume::command(&dir, threads, &bar, quiet),
        Command::Plot { dir } => commands::plot::command(&dir, quiet),
        Command::Compare(args) => commands::compare::command(&args, &bar, quiet),
        Command::Bench {
            out,
            threads,
            time,
            scenes,
            force,
        } => {
            let args = commands::bench::BenchArgs {
                out: out.unwrap_or_else(|| std::path::PathBuf::from("out").join("bench")),
                threads,
                time,
                scenes,
                force,
            };
            commands::bench::command(&args, &bar, quiet)
        }
    }
}
