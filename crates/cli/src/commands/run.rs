//! `springsph run`: a scene into an output folder, with every sink (files, pictures,
//! progress). [`run_into`] and [`resume_in`] are what every subcommand that runs uses.

use crate::args::RunArgs;
use crate::error::CliError;
use crate::terminal::{report, ProgressSink};
use indicatif::ProgressBar;
use springsph_io::{read_checkpoint, FolderSink, OutputError, OutputFolder};
use springsph_pictures::PictureSink;
use springsph_scenes::{metrics::KindReport, resume, run, Progress, RunOptions, Scene, Summary};
use std::path::{Path, PathBuf};

/// Where and how a run goes.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// The output folder.
    pub dir: PathBuf,
    /// Replace a finished or interrupted run there.
    pub replace: bool,
    /// Worker threads (`None`: one per core).
    pub threads: Option<usize>,
    /// Checkpoint every this many simulated seconds.
    pub checkpoint_every: Option<f64>,
}

impl Target {
    /// Default options writing into `dir`.
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self {
            dir: dir.into(),
            replace: false,
            threads: None,
            checkpoint_every: None,
        }
    }
}

impl Target {
    /// Where and how `args` ask to run: into `--out`, or else `default_out`.
    pub fn of(args: &RunArgs, default_out: PathBuf) -> Self {
        Self {
            dir: args.out.clone().unwrap_or(default_out),
            replace: args.force,
            threads: args.threads,
            checkpoint_every: args.checkpoint_every,
        }
    }
}

/// Runs `scene` into `target.dir`: pictures, files and `progress` after every output frame.
pub fn run_into(
    scene: &Scene,
    target: &Target,
    progress: &mut (dyn FnMut(&Progress) + Send),
) -> Result<Summary, CliError> {
    let folder = OutputFolder::new(&target.dir);
    let mut pictures = PictureSink::new(folder.clone());
    let mut files = FolderSink::new(folder, target.replace);
    let mut bar = ProgressSink(progress);
    let options = RunOptions {
        threads: target.threads,
        checkpoint_every: target.checkpoint_every,
    };
    let finished = run(scene, &options, &mut [&mut pictures, &mut files, &mut bar])?;
    Ok(finished.summary)
}

/// Continues the interrupted run in `dir` from its checkpoint, on `threads` worker threads
/// (`None`: as many as it had, which makes the result bit-identical to an uninterrupted run).
/// Refuses a finished run.
pub fn resume_in(
    dir: &Path,
    threads: Option<usize>,
    progress: &mut (dyn FnMut(&Progress) + Send),
) -> Result<Summary, CliError> {
    let folder = OutputFolder::new(dir);
    if folder.holds_finished_run() {
        return Err(OutputError::FinishedRunExists(dir.to_path_buf()).into());
    }
    let state = read_checkpoint(&folder.checkpoint())?;
    let mut pictures = PictureSink::new(folder.clone());
    let mut files = FolderSink::new(folder, false);
    let mut bar = ProgressSink(progress);
    let finished = resume(state, threads, &mut [&mut pictures, &mut files, &mut bar])?;
    Ok(finished.summary)
}

/// The headline numbers of a run's metrics, as `(key, value)`.
pub fn headline(summary: &Summary) -> Vec<(&'static str, String)> {
    let m = &summary.metrics;
    let mut lines = Vec::new();
    let opt = |v: Option<f64>| v.map_or("null".to_string(), |v| v.to_string());
    match &m.kind {
        Some(KindReport::DamBreak(r)) => lines.extend([
            ("front_rms_error", r.front_rms_error.to_string()),
            ("front_rms_error_ko", r.front_rms_error_ko.to_string()),
            ("front_rms_error_mm", r.front_rms_error_mm.to_string()),
        ]),
        Some(KindReport::Hydrostatic(r)) => lines.extend([
            ("bottom_pressure_pa", r.bottom_pressure_pa.to_string()),
            (
                "expected_bottom_pressure_pa",
                r.expected_bottom_pressure_pa.to_string(),
            ),
        ]),
        Some(KindReport::Lobovsky(r)) => lines.extend([
            ("impact_t_star", r.impact_t_star.to_string()),
            (
                "experiment_impact_t_star",
                r.experiment_impact_t_star.to_string(),
            ),
            ("mean_p_star", r.mean_p_star.to_string()),
            (
                "experiment_mean_p_star",
                r.experiment_mean_p_star.to_string(),
            ),
        ]),
        _ => {}
    }
    lines.push(("max_density_error", m.fluid.max_density_error.to_string()));
    lines.push((
        "outside_tank_particles",
        m.fluid.outside_tank_particles.to_string(),
    ));
    if let Some(b) = &m.body {
        lines.extend([
            (
                "max_penetrated_fluid_particles",
                b.max_penetrated_fluid_particles.to_string(),
            ),
            ("max_body_stretch", b.max_body_stretch.to_string()),
            (
                "min_length_ratio_density",
                b.min_length_ratio_density.to_string(),
            ),
        ]);
    }
    match &m.kind {
        Some(KindReport::FallingBox(r)) => lines.extend([
            ("submerged_fraction", opt(r.submerged_fraction)),
            ("settle_time_s", opt(r.settle_time_s)),
        ]),
        Some(KindReport::Jellyfish(r)) => lines.extend([
            ("pulses", r.pulses.to_string()),
            (
                "displacement_per_pulse_m",
                r.displacement_per_pulse_m.to_string(),
            ),
        ]),
        _ => {}
    }
    lines
}

/// The run's counts, speed and headline metrics.
pub fn print_summary(summary: &Summary) {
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
    for (key, value) in headline(summary) {
        println!("  {key} = {value}");
    }
}

/// `springsph run`.
pub fn command(args: &RunArgs, bar: &ProgressBar, quiet: bool) -> Result<(), CliError> {
    let scene = args.scene(&args.overrides)?;
    let target = Target::of(args, PathBuf::from("out").join(&scene.name));
    let summary = run_into(&scene, &target, &mut |p| report(bar, "", p));
    bar.finish_and_clear();
    let summary = summary?;
    if !quiet {
        print_summary(&summary);
        let pictures = scene.output.render.as_ref().is_some_and(|r| r.pictures > 0);
        println!(
            "output in {}: {}summary.json, metrics.csv, plots/{}{}",
            target.dir.display(),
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
    Ok(())
}
