//! `springsph`: list, show and run the built-in scenes.

use clap::{Parser, Subcommand};
use springsph_scenes::{
    builtin, builtin_names, load_scene, run, Progress, RunOptions, Scene, SceneError,
};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "springsph",
    version,
    about = "Fluids coupled with stretchable bodies, all as particles"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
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
    Run {
        /// Scene name (see `springsph list`) or a scene TOML file.
        scene: String,
        /// Output folder [default: out/<scene>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Simulated time in seconds (overrides the scene's duration).
        #[arg(long, value_name = "SECONDS")]
        time: Option<f64>,
        /// Worker threads [default: one per core].
        #[arg(long)]
        threads: Option<usize>,
        /// Output frames per simulated second (overrides output.fps).
        #[arg(long)]
        fps: Option<f64>,
        /// Replace a finished run in the output folder.
        #[arg(long)]
        force: bool,
        /// Override a parameter: key.path=value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// Print nothing but errors.
        #[arg(short, long)]
        quiet: bool,
    },
}

fn load(name: &str, overrides: &[String]) -> Result<Scene, SceneError> {
    let mut scene = load_scene(name)?;
    for o in overrides {
        scene = scene.with_override(o)?;
    }
    Ok(scene)
}

fn main() -> ExitCode {
    match real_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("springsph: error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn real_main() -> Result<(), SceneError> {
    match Cli::parse().command {
        Command::List => {
            for name in builtin_names() {
                println!("{name:<14} {}", builtin(name)?.description);
            }
        }
        Command::Show { scene, overrides } => {
            print!("{}", load(&scene, &overrides)?.to_toml()?);
        }
        Command::Run {
            scene,
            out,
            time,
            threads,
            fps,
            force,
            overrides,
            quiet,
        } => {
            let mut scene = load(&scene, &overrides)?;
            if let Some(t) = time {
                scene.duration = t;
            }
            if let Some(f) = fps {
                scene.output.fps = f;
            }
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
            let options = RunOptions {
                out_dir: out.clone(),
                threads,
                force,
            };
            let mut report = |p: &Progress| {
                if !quiet {
                    let done = (p.time / p.duration).min(1.0);
                    let eta = if done > 0.0 {
                        p.wall_time_s * (1.0 - done) / done
                    } else {
                        0.0
                    };
                    eprint!(
                        "\r  t = {:.4} / {:.4} s  {:5.1} %  steps {}  {:.2e} particle-steps/s  ETA {:.0} s   ",
                        p.time,
                        p.duration,
                        100.0 * done,
                        p.steps,
                        p.particle_steps_per_s,
                        eta
                    );
                    let _ = std::io::stderr().flush();
                }
            };
            let summary = run(&scene, &options, &mut report)?;
            if !quiet {
                eprintln!();
                println!(
                    "{}: {} fluid + {} body + {} wall particles, {} steps, {:.3} s simulated in {:.1} s ({:.2e} particle-steps/s, {} threads)",
                    summary.scene,
                    summary.fluid_particles,
                    summary.body_particles,
                    summary.wall_particles,
                    summary.steps,
                    summary.simulated_time_s,
                    summary.wall_time_s,
                    summary.particle_steps_per_s,
                    summary.threads
                );
                for key in [
                    "front_rms_error",
                    "front_rms_error_ko",
                    "front_rms_error_mm",
                    "bottom_pressure_pa",
                    "expected_bottom_pressure_pa",
                    "max_density_error",
                    "outside_tank_particles",
                    "max_penetrated_fluid_particles",
                    "max_body_stretch",
                    "min_length_ratio_density",
                    "submerged_fraction",
                    "settle_time_s",
                    "pulses",
                    "displacement_per_pulse_m",
                ] {
                    if let Some(v) = summary.metrics.get(key) {
                        println!("  {key} = {v}");
                    }
                }
                println!(
                    "output in {}: summary.json, metrics.csv{}",
                    out.display(),
                    if scene.output.frames {
                        ", frames.pvd (open in ParaView), walls.vtu"
                    } else {
                        ""
                    }
                );
            }
        }
    }
    Ok(())
}
