//! `springsph`: list, show, run and compare scenes.

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use springsph_scenes::{
    builtin, builtin_names, compare, expand_variants, load_scene, resume, run, Progress,
    RunOptions, Scene, SceneError, Summary,
};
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
    /// More log output (-v: debug, -vv: trace); `SPRINGSPH_LOG` overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    /// Print nothing but errors (no progress bar, no summary).
    #[arg(short, long, global = true)]
    quiet: bool,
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

#[derive(clap::Args)]
struct RunArgs {
    /// Scene name (see `springsph list`) or a scene TOML file.
    scene: String,
    /// Output folder [default: out/SCENE-NAME, compare: out/compare-SCENE-NAME].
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
    /// Replace a finished or interrupted run in the output folder.
    #[arg(long)]
    force: bool,
    /// Write a checkpoint every SECONDS of simulated time (`springsph resume DIR` continues
    /// from the latest).
    #[arg(long, value_name = "SECONDS")]
    checkpoint_every: Option<f64>,
    /// Override a parameter: key.path=value (repeatable); for compare, key.path=a,b,... lists
    /// the values to run.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

impl RunArgs {
    /// The scene with `overrides`, `--time` and `--fps` applied.
    fn scene(&self, overrides: &[String]) -> Result<Scene, SceneError> {
        let mut scene = load(&self.scene, overrides)?;
        if let Some(t) = self.time {
            scene.duration = t;
        }
        if let Some(f) = self.fps {
            scene.output.fps = f;
        }
        Ok(scene)
    }

    fn options(&self, default_out: PathBuf) -> RunOptions {
        RunOptions {
            out_dir: self.out.clone().unwrap_or(default_out),
            threads: self.threads,
            force: self.force,
            checkpoint_every: self.checkpoint_every,
        }
    }
}

fn load(name: &str, overrides: &[String]) -> Result<Scene, SceneError> {
    let mut scene = load_scene(name)?;
    for o in overrides {
        scene = scene.with_override(o)?;
    }
    Ok(scene)
}

/// The CPU model (from /proc/cpuinfo where there is one), the core count and the threads used.
fn machine_description(threads: Option<usize>) -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!(
        "{model}, {cores} cores, {} threads, springsph {}",
        threads.unwrap_or(cores),
        env!("CARGO_PKG_VERSION")
    )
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

/// Logs through env_logger, hiding the progress bar while a line is written so that log lines
/// and the bar never share a terminal line.
struct BarLogger {
    inner: env_logger::Logger,
    bar: ProgressBar,
}

impl log::Log for BarLogger {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        self.inner.enabled(metadata)
    }

    fn log(&self, record: &log::Record) {
        if self.inner.matches(record) {
            self.bar.suspend(|| self.inner.log(record));
        }
    }

    fn flush(&self) {
        self.inner.flush();
    }
}

fn init_logging(verbose: u8, quiet: bool, bar: ProgressBar) {
    let level = match (quiet, verbose) {
        (true, _) => log::LevelFilter::Error,
        (false, 0) => log::LevelFilter::Info,
        (false, 1) => log::LevelFilter::Debug,
        (false, _) => log::LevelFilter::Trace,
    };
    let inner = env_logger::Builder::new()
        .filter_level(level)
        .format_timestamp(None)
        .format_target(false)
        .parse_env("SPRINGSPH_LOG")
        .build();
    let max_level = inner.filter();
    // Only fails if a logger is already set, and none is at this point.
    if log::set_boxed_logger(Box::new(BarLogger { inner, bar })).is_ok() {
        log::set_max_level(max_level);
    }
}

fn progress_bar(quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {percent:>3}% {msg} ETA {eta}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
}

/// Shows one progress report on the bar.
fn report(bar: &ProgressBar, prefix: &str, p: &Progress) {
    let done = (p.time / p.duration).clamp(0.0, 1.0);
    bar.set_position((1000.0 * done) as u64);
    bar.set_message(format!(
        "{prefix}t = {:.3}/{:.3} s, {} steps, {:.2e} particle-steps/s",
        p.time, p.duration, p.steps, p.particle_steps_per_s
    ));
}

/// The run's counts, speed and headline metrics.
fn print_summary(summary: &Summary) {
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
}

fn real_main() -> Result<(), SceneError> {
    let cli = Cli::parse();
    let bar = progress_bar(cli.quiet);
    init_logging(cli.verbose, cli.quiet, bar.clone());
    let quiet = cli.quiet;
    match cli.command {
        Command::List => {
            for name in builtin_names() {
                println!("{name:<14} {}", builtin(name)?.description);
            }
        }
        Command::Show { scene, overrides } => {
            print!("{}", load(&scene, &overrides)?.to_toml()?);
        }
        Command::Run(args) => {
            let scene = args.scene(&args.overrides)?;
            let options = args.options(PathBuf::from("out").join(&scene.name));
            let summary = run(&scene, &options, &mut |p| report(&bar, "", p));
            bar.finish_and_clear();
            let summary = summary?;
            if !quiet {
                print_summary(&summary);
                let out = &options.out_dir;
                let pictures = scene.output.render.as_ref().is_some_and(|r| r.pictures > 0);
                println!(
                    "output in {}: {}summary.json, metrics.csv, plots/{}{}",
                    out.display(),
                    if pictures {
                        "contact_sheet.png, renders/, "
                    } else {
                        ""
                    },
                    if scene.output.frames {
                        ", frames.pvd (open in ParaView), walls.vtu"
                    } else {
                        ""
                    },
                    if scene.output.frames && scene.output.ply {
                        ", frames/*.ply"
                    } else {
                        ""
                    }
                );
            }
        }
        Command::Resume { dir, threads } => {
            let summary = resume(&dir, threads, &mut |p| report(&bar, "", p));
            bar.finish_and_clear();
            let summary = summary?;
            if !quiet {
                print_summary(&summary);
                println!("output in {}", dir.display());
            }
        }
        Command::Plot { dir } => {
            let written = springsph_scenes::plots::write_plots(&dir)?;
            if !quiet {
                println!(
                    "{} plots (PNG and SVG) in {}",
                    written.len() / 2,
                    dir.join("plots").display()
                );
            }
        }
        Command::Bench {
            out,
            threads,
            time,
            scenes,
            force,
        } => {
            let mut cases = springsph_scenes::sweep::default_cases();
            if !scenes.is_empty() {
                for name in &scenes {
                    if !cases.iter().any(|c| c.scene == name.as_str()) {
                        return Err(SceneError::Invalid(format!(
                            "the sweep has no scene `{name}` (it runs dam-break, hydrostatic, membrane)"
                        )));
                    }
                }
                cases.retain(|c| scenes.iter().any(|s| s == c.scene));
            }
            let options = RunOptions {
                out_dir: out.unwrap_or_else(|| PathBuf::from("out").join("bench")),
                threads,
                force,
                checkpoint_every: None,
            };
            let count = cases.len();
            let rows = springsph_scenes::sweep::sweep(&cases, time, &options, &mut |k, p| {
                report(&bar, &format!("run {}/{count} ", k + 1), p)
            });
            bar.finish_and_clear();
            let rows = rows?;
            let command = std::env::args()
                .skip(1)
                .fold(String::from("springsph"), |acc, a| acc + " " + &a);
            let files = springsph_scenes::sweep::write_report(
                &rows,
                &options.out_dir,
                &command,
                &machine_description(threads),
            )?;
            if !quiet {
                print!(
                    "{}",
                    springsph_scenes::sweep::to_markdown(
                        &rows,
                        &command,
                        &machine_description(threads)
                    )
                );
                println!(
                    "written: {}",
                    files
                        .iter()
                        .map(|f| f.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
        Command::Compare(args) => {
            let (shared, variants) = expand_variants(&args.overrides)?;
            let scene = args.scene(&shared)?;
            let options =
                args.options(PathBuf::from("out").join(format!("compare-{}", scene.name)));
            let count = variants.len();
            let comparison = compare(&scene, &variants, &options, &mut |k, p| {
                report(&bar, &format!("run {}/{count} ", k + 1), p)
            });
            bar.finish_and_clear();
            let comparison = comparison?;
            if !quiet {
                for (variant, summary, dir) in &comparison.runs {
                    println!("[{}] in {}", variant.label, dir.display());
                    print_summary(summary);
                }
                println!(
                    "side by side in {}: {}compare.md, plots/",
                    options.out_dir.display(),
                    if comparison.pictures.is_some() {
                        "compare.png, "
                    } else {
                        ""
                    }
                );
            }
        }
    }
    Ok(())
}
