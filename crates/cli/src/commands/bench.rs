//! `springsph bench`: the speed-against-error sweep: `dam-break`, `hydrostatic` and
//! `membrane` at several resolutions, with each pressure solver and time-step policy, each run
//! timed by the runner and scored by the scene's own error measures. Writes
//! `speed-vs-error.csv`, `speed-vs-error.md` and plots of wall time per simulated second
//! against each error.

use super::run::{run_into, Target};
use crate::error::CliError;
use crate::terminal::report;
use indicatif::ProgressBar;
use serde::Serialize;
use springsph_fluid::{
    PressureSolver, TimeStepPolicy, DEFAULT_SPECTRAL_RADIUS, DEFAULT_WARM_START,
};
use springsph_io::{read_csv, write_bytes, OutputError, OutputFolder};
use springsph_pictures::plots::{draw_both, Series};
use springsph_scenes::metrics::KindReport;
use springsph_scenes::{builtin, Progress, Scene, Summary};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One change a sweep case makes to its built-in scene.
#[derive(Debug, Clone, PartialEq)]
pub enum Edit {
    /// Particle spacing d and support radius 2d (m).
    Spacing(f64),
    /// The dam-break at column width L/`divisions` (L = 0.146 m): spacing d, support 2d, a
    /// slab 6d deep.
    DamBreakResolution(u32),
    /// The pressure solver.
    Solver(PressureSolver),
    /// The time-step policy.
    TimeStep(TimeStepPolicy),
    /// The neighbour search's skin, as a multiple of the support radius.
    SearchSkin(f32),
    /// The fluid's sound speed (m/s).
    SoundSpeed(f32),
}

impl Edit {
    /// Applies the change. Lengths are computed in `f64` and rounded to `f32` once, as a scene
    /// file's values are.
    pub fn apply(&self, scene: &mut Scene) {
        match *self {
            Edit::Spacing(d) => {
                scene.fluid.particle_spacing = d as f32;
                scene.fluid.support_radius = (2.0 * d) as f32;
            }
            Edit::DamBreakResolution(divisions) => {
                let d = 0.146 / f64::from(divisions);
                Edit::Spacing(d).apply(scene);
                let depth = (6.0 * d) as f32;
                scene.tank.max = [0.584f64 as f32, 0.4f64 as f32, depth];
                scene.water.max = [0.146f64 as f32, 0.292f64 as f32, depth];
            }
            Edit::Solver(solver) => scene.fluid.solver = solver,
            Edit::TimeStep(policy) => scene.fluid.time_step = policy,
            Edit::SearchSkin(skin) => scene.fluid.search_skin = skin,
            Edit::SoundSpeed(c) => scene.fluid.sound_speed = c,
        }
    }
}

/// One run of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Built-in scene name.
    pub scene: &'static str,
    /// Resolution label (e.g. `L/20`, `d = 1 cm`).
    pub resolution: String,
    /// Pressure solver label (e.g. `WCSPH c = 30`, `IISPH 0.1 %`).
    pub solver: String,
    /// Time-step policy label (e.g. `adaptive`, `fixed 2 ms`).
    pub policy: String,
    /// The changes that make it from the built-in scene.
    pub edits: Vec<Edit>,
}

impl Case {
    /// The run's folder name.
    pub fn folder(&self) -> String {
        format!(
            "{}_{}_{}_{}",
            self.scene, self.resolution, self.solver, self.policy
        )
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' {
                c
            } else {
                '-'
            }
        })
        .collect()
    }
}

/// IISPH at `tolerance` with the default Chebyshev acceleration.
fn iisph(tolerance: f32) -> Edit {
    iisph_with(tolerance, DEFAULT_SPECTRAL_RADIUS)
}

/// [`iisph`] with the given Chebyshev spectral radius (0: plain relaxed Jacobi).
fn iisph_with(tolerance: f32, spectral_radius: f32) -> Edit {
    Edit::Solver(PressureSolver::Iisph {
        max_density_error: tolerance,
        max_iterations: 100,
        relaxation: 0.5,
        spectral_radius,
        warm_start: DEFAULT_WARM_START,
    })
}

/// No search skin, for the incompressible runs: their steps move particles past one nearly
/// every step (see docs/performance.md).
fn no_skin() -> Edit {
    Edit::SearchSkin(0.0)
}

fn adaptive(max_dt: f32) -> Edit {
    Edit::TimeStep(TimeStepPolicy::Adaptive {
        cfl: 0.4,
        min_dt: 1e-6,
        max_dt,
    })
}

fn fixed(dt: f64) -> Edit {
    Edit::TimeStep(TimeStepPolicy::Fixed { dt: dt as f32 })
}

/// The full sweep (about five minutes on two cores).
pub fn default_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    dam_break_cases(&mut cases);
    hydrostatic_cases(&mut cases);
    membrane_cases(&mut cases);
    cases
}

/// Appends the case of `scene` at `resolution` (made by `base`) with `solver` and `policy`
/// (made by `extra`).
fn add(
    cases: &mut Vec<Case>,
    scene: &'static str,
    (resolution, base): (&str, &[Edit]),
    solver: &str,
    policy: &str,
    extra: &[Edit],
) {
    let mut edits = base.to_vec();
    edits.extend_from_slice(extra);
    cases.push(Case {
        scene,
        resolution: resolution.into(),
        solver: solver.into(),
        policy: policy.into(),
        edits,
    });
}

/// The dam-break at L/15, L/20 and L/30.
fn dam_break_cases(cases: &mut Vec<Case>) {
    for divisions in [15u32, 20, 30] {
        let label = format!("L/{divisions}");
        let base = [Edit::DamBreakResolution(divisions)];
        let d = 0.146 / f64::from(divisions);
        add(
            cases,
            "dam-break",
            (&label, &base),
            "WCSPH c=30",
            "adaptive",
            &[],
        );
        add(
            cases,
            "dam-break",
            (&label, &base),
            "IISPH 0.1%",
            "adaptive",
            &[iisph(0.001), no_skin(), adaptive(0.004)],
        );
        if divisions == 20 {
            add(
                cases,
                "dam-break",
                (&label, &base),
                "WCSPH c=30",
                "fixed 0.4d/c",
                &[fixed(0.4 * d / 30.0)],
            );
            add(
                cases,
                "dam-break",
                (&label, &base),
                "WCSPH c=60",
                "adaptive",
                &[Edit::SoundSpeed(60.0)],
            );
            add(
                cases,
                "dam-break",
                (&label, &base),
                "IISPH 0.05%",
                "adaptive",
                &[iisph(0.0005), no_skin(), adaptive(0.004)],
            );
            add(
                cases,
                "dam-break",
                (&label, &base),
                "IISPH 0.01%",
                "adaptive",
                &[iisph(0.0001), no_skin(), adaptive(0.004)],
            );
            add(
                cases,
                "dam-break",
                (&label, &base),
                "IISPH 0.01% Jacobi",
                "adaptive",
                &[iisph_with(0.0001, 0.0), no_skin(), adaptive(0.004)],
            );
        }
        if divisions != 30 {
            add(
                cases,
                "dam-break",
                (&label, &base),
                "IISPH 0.1%",
                "fixed 2 ms",
                &[iisph(0.001), no_skin(), fixed(0.002)],
            );
        }
    }
}

/// The hydrostatic column at d = 2 cm and 1 cm.
fn hydrostatic_cases(cases: &mut Vec<Case>) {
    for (label, d) in [("d=2cm", 0.02f64), ("d=1cm", 0.01)] {
        let base = [Edit::Spacing(d)];
        add(
            cases,
            "hydrostatic",
            (label, &base),
            "WCSPH c=50",
            "adaptive",
            &[],
        );
        add(
            cases,
            "hydrostatic",
            (label, &base),
            "IISPH 0.1%",
            "adaptive",
            &[iisph(0.001), no_skin(), adaptive(0.004)],
        );
        add(
            cases,
            "hydrostatic",
            (label, &base),
            "IISPH 0.1%",
            "fixed 4 ms",
            &[iisph(0.001), no_skin(), fixed(0.004)],
        );
        if d == 0.01 {
            add(
                cases,
                "hydrostatic",
                (label, &base),
                "IISPH 0.01%",
                "adaptive",
                &[iisph(0.0001), no_skin(), adaptive(0.004)],
            );
            add(
                cases,
                "hydrostatic",
                (label, &base),
                "IISPH 0.01% Jacobi",
                "adaptive",
                &[iisph_with(0.0001, 0.0), no_skin(), adaptive(0.004)],
            );
        }
    }
}

/// The membrane at its scene's resolution, under its pour. IISPH's steps stay at most 0.5 ms:
/// the coupling is explicit and the loaded membrane limits the step (at up to 1 ms its
/// stretch runs away; docs/performance.md).
fn membrane_cases(cases: &mut Vec<Case>) {
    add(
        cases,
        "membrane",
        ("d=1cm", &[]),
        "WCSPH c=30",
        "adaptive",
        &[],
    );
    add(
        cases,
        "membrane",
        ("d=1cm", &[]),
        "IISPH 0.1%",
        "adaptive",
        &[iisph(0.001), no_skin(), adaptive(0.0005)],
    );
    add(
        cases,
        "membrane",
        ("d=1cm", &[]),
        "IISPH 0.1%",
        "fixed 0.5 ms",
        &[iisph(0.001), no_skin(), fixed(0.0005)],
    );
}

/// One row of the report.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Row {
    /// Scene.
    pub scene: String,
    /// Resolution label.
    pub resolution: String,
    /// Solver label.
    pub solver: String,
    /// Time-step policy label.
    pub policy: String,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Wall-clock time of the run, output included (s).
    pub wall_s: f64,
    /// Wall-clock seconds per simulated second.
    pub wall_per_simulated_s: f64,
    /// Fluid particle-steps per wall-clock second.
    pub particle_steps_per_s: f64,
    /// Pressure iterations per step (0 for WCSPH).
    pub pressure_iterations_per_step: f64,
    /// Mean over the output frames of the mean compression `max(ρ − ρ0, 0)/ρ0`.
    pub mean_density_error: f64,
    /// Dam-break: RMS of the front against both experiments (fraction of L); else empty.
    pub front_rms_error: Option<f64>,
    /// Hydrostatic: relative error of the settled bottom pressure against ρ0 g H; else empty.
    pub bottom_pressure_error: Option<f64>,
    /// Membrane: most fluid particles through the membrane at once; else particles outside
    /// the tank at most.
    pub penetrated_particles: f64,
    /// Scenes with a body: the largest spring stretch (current / rest length) over the run;
    /// else empty. A solver that keeps the fluid out by letting the membrane overstretch
    /// shows here.
    pub max_body_stretch: Option<f64>,
}

fn row_of(case: &Case, summary: &Summary, dir: &Path) -> Result<Row, CliError> {
    let table = read_csv(&OutputFolder::new(dir).metrics())?;
    let mean_density_error = table
        .column("mean_density_error")
        .filter(|c| !c.is_empty())
        .map_or(f64::NAN, |c| c.iter().sum::<f64>() / c.len() as f64);
    let m = &summary.metrics;
    let penetrated = m
        .body
        .as_ref()
        .map_or(m.fluid.max_outside_tank_particles, |b| {
            b.max_penetrated_fluid_particles
        }) as f64;
    let (front_rms_error, bottom_pressure_error) = match &m.kind {
        Some(KindReport::DamBreak(r)) => (Some(r.front_rms_error), None),
        Some(KindReport::Hydrostatic(r)) => (None, Some(r.bottom_pressure_error)),
        _ => (None, None),
    };
    Ok(Row {
        scene: case.scene.into(),
        resolution: case.resolution.clone(),
        solver: case.solver.clone(),
        policy: case.policy.clone(),
        fluid_particles: summary.fluid_particles,
        steps: summary.steps,
        simulated_s: summary.simulated_time_s,
        wall_s: summary.wall_time_s,
        wall_per_simulated_s: summary.wall_time_s / summary.simulated_time_s.max(1e-12),
        particle_steps_per_s: summary.particle_steps_per_s,
        pressure_iterations_per_step: summary
            .fluid_phase_ms_per_step
            .get("pressure_iterations_per_step")
            .copied()
            .unwrap_or(0.0),
        mean_density_error,
        // NaN (no experimental point compared) is written as an empty cell, as before.
        front_rms_error: front_rms_error.filter(|v| v.is_finite()),
        bottom_pressure_error,
        penetrated_particles: penetrated,
        max_body_stretch: m.body.as_ref().map(|b| f64::from(b.max_body_stretch)),
    })
}

/// The scene of a case: its built-in scene with its edits, no frames or pictures, simulated
/// for `duration` seconds if given.
pub fn scene_of(case: &Case, duration: Option<f64>) -> Result<Scene, CliError> {
    let mut scene = builtin(case.scene)?;
    for edit in &case.edits {
        edit.apply(&mut scene);
    }
    scene.output.frames = false;
    if let Some(render) = &mut scene.output.render {
        render.pictures = 0;
    }
    if let Some(t) = duration {
        scene.duration = t;
    }
    scene.validate()?;
    Ok(scene)
}

/// Runs `cases` (each into `target.dir/FOLDER`, frames and pictures off, simulated for
/// `duration` seconds if given, else the scene's own duration), calling `progress` with the
/// case number as runs advance; returns a row per case.
pub fn sweep(
    cases: &[Case],
    duration: Option<f64>,
    target: &Target,
    progress: &mut (dyn FnMut(usize, &Progress) + Send),
) -> Result<Vec<Row>, CliError> {
    let scenes = cases
        .iter()
        .map(|case| scene_of(case, duration))
        .collect::<Result<Vec<_>, _>>()?;
    for case in cases {
        let folder = OutputFolder::new(target.dir.join(case.folder()));
        if folder.holds_finished_run() && !target.replace {
            return Err(OutputError::FinishedRunExists(folder.root().to_path_buf()).into());
        }
    }
    let mut rows = Vec::with_capacity(cases.len());
    for (k, (case, scene)) in cases.iter().zip(&scenes).enumerate() {
        let dir = target.dir.join(case.folder());
        log::info!(
            "bench run {}/{}: {} {} {} {}",
            k + 1,
            cases.len(),
            case.scene,
            case.resolution,
            case.solver,
            case.policy
        );
        let run_target = Target {
            dir: dir.clone(),
            ..target.clone()
        };
        let summary = run_into(scene, &run_target, &mut |p| progress(k, p))?;
        rows.push(row_of(case, &summary, &dir)?);
    }
    Ok(rows)
}

fn optional(value: Option<f64>, digits: usize) -> String {
    value.map_or(String::new(), |v| format!("{v:.digits$}"))
}

/// The rows as CSV (a header line, then a line per row).
pub fn to_csv(rows: &[Row]) -> String {
    let mut out = String::from(
        "scene,resolution,solver,policy,fluid_particles,steps,simulated_s,wall_s,\
         wall_per_simulated_s,particle_steps_per_s,pressure_iterations_per_step,\
         mean_density_error,front_rms_error,bottom_pressure_error,penetrated_particles,\
         max_body_stretch\n",
    );
    for r in rows {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{:.4},{:.3},{:.3},{:.4e},{:.2},{:.6},{},{},{},{}",
            r.scene,
            r.resolution,
            r.solver,
            r.policy,
            r.fluid_particles,
            r.steps,
            r.simulated_s,
            r.wall_s,
            r.wall_per_simulated_s,
            r.particle_steps_per_s,
            r.pressure_iterations_per_step,
            r.mean_density_error,
            optional(r.front_rms_error, 5),
            optional(r.bottom_pressure_error, 5),
            r.penetrated_particles,
            optional(r.max_body_stretch, 4)
        );
    }
    out
}

/// The rows as a Markdown table under a heading that names the command and the machine.
pub fn to_markdown(rows: &[Row], command: &str, machine: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# Speed against error\n");
    let _ = writeln!(out, "Command: `{command}`. Machine: {machine}.\n");
    let _ = writeln!(
        out,
        "Wall time is the runner's own, output included (frames and pictures off). Errors: \
         dam-break front RMS against both experiments (fraction of L), hydrostatic settled \
         bottom pressure against ρ0 g H, the frames' mean compression (mean over frames of \
         the particles' mean `max(ρ − ρ0, 0)/ρ0`), particles through the membrane (or \
         outside the tank) at most, and the membrane's largest spring stretch.\n"
    );
    let _ = writeln!(
        out,
        "| scene | resolution | solver | time step | fluid | steps | wall s / sim s | \
         particle-steps/s | iterations/step | mean density error | front RMS | bottom p error \
         | penetrated | max stretch |"
    );
    let _ = writeln!(
        out,
        "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {:.2} | {:.2e} | {:.1} | {:.3} % | {} | {} | {} | {} |",
            r.scene,
            r.resolution,
            r.solver,
            r.policy,
            r.fluid_particles,
            r.steps,
            r.wall_per_simulated_s,
            r.particle_steps_per_s,
            r.pressure_iterations_per_step,
            100.0 * r.mean_density_error,
            optional(r.front_rms_error, 4),
            r.bottom_pressure_error
                .map_or(String::new(), |e| format!("{:+.1} %", 100.0 * e)),
            r.penetrated_particles,
            optional(r.max_body_stretch, 2)
        );
    }
    out
}

/// Plots of wall seconds per simulated second (x) against each error (y), a series per solver
/// and policy: `speed-vs-error-{front,pressure,density,penetration}.{png,svg}` in `dir`.
pub fn plot(rows: &[Row], dir: &Path) -> Result<Vec<PathBuf>, OutputError> {
    type Pick = fn(&Row) -> Option<f64>;
    let plots: [(&str, &str, &str, Pick); 4] = [
        (
            "front",
            "dam-break: front against the experiments",
            "front RMS error (fraction of L)",
            |r| r.front_rms_error,
        ),
        (
            "pressure",
            "hydrostatic: settled bottom pressure",
            "|bottom pressure error| (%)",
            |r| r.bottom_pressure_error.map(|e| 100.0 * e.abs()),
        ),
        (
            "density",
            "all scenes: mean compression",
            "mean density error (%)",
            |r| Some(100.0 * r.mean_density_error).filter(|v| v.is_finite()),
        ),
        (
            "penetration",
            "membrane: fluid through the body",
            "penetrated particles (max)",
            |r| (r.scene == "membrane").then_some(r.penetrated_particles),
        ),
    ];
    let mut written = Vec::new();
    for (stem, title, y, pick) in plots {
        let mut series: Vec<Series> = Vec::new();
        for r in rows {
            let Some(value) = pick(r) else { continue };
            let legend = format!("{}, {}", r.solver, r.policy);
            let point = (r.wall_per_simulated_s, value);
            match series.iter_mut().find(|s| s.legend == legend) {
                Some(s) => s.points.push(point),
                None => series.push(Series {
                    legend,
                    points: vec![point],
                    markers: true,
                }),
            }
        }
        if series.is_empty() {
            continue;
        }
        written.extend(draw_both(
            dir,
            &format!("speed-vs-error-{stem}"),
            title,
            ("wall-clock seconds per simulated second", y),
            &series,
        )?);
    }
    Ok(written)
}

/// Writes the CSV, the Markdown table and the plots into `dir`; returns the files.
pub fn write_report(
    rows: &[Row],
    dir: &Path,
    command: &str,
    machine: &str,
) -> Result<Vec<PathBuf>, OutputError> {
    std::fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, e))?;
    let csv = dir.join("speed-vs-error.csv");
    write_bytes(&csv, to_csv(rows).as_bytes())?;
    let md = dir.join("speed-vs-error.md");
    write_bytes(&md, to_markdown(rows, command, machine).as_bytes())?;
    let mut files = vec![csv, md];
    files.extend(plot(rows, dir)?);
    Ok(files)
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

/// What `springsph bench` was asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchArgs {
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads.
    pub threads: Option<usize>,
    /// Simulated time of every run instead of its scene's duration.
    pub time: Option<f64>,
    /// Only the runs of these scenes.
    pub scenes: Vec<String>,
    /// Replace earlier runs.
    pub force: bool,
}

/// `springsph bench`.
pub fn command(args: &BenchArgs, bar: &ProgressBar, quiet: bool) -> Result<(), CliError> {
    let mut cases = default_cases();
    if !args.scenes.is_empty() {
        for name in &args.scenes {
            if !cases.iter().any(|c| c.scene == name.as_str()) {
                return Err(CliError::Usage(format!(
                    "the sweep has no scene `{name}`; pass --scene dam-break, hydrostatic or membrane"
                )));
            }
        }
        cases.retain(|c| args.scenes.iter().any(|s| s == c.scene));
    }
    let target = Target {
        dir: args.out.clone(),
        replace: args.force,
        threads: args.threads,
        checkpoint_every: None,
    };
    let count = cases.len();
    let rows = sweep(&cases, args.time, &target, &mut |k, p| {
        report(bar, &format!("run {}/{count} ", k + 1), p)
    });
    bar.finish_and_clear();
    let rows = rows?;
    let command = std::env::args()
        .skip(1)
        .fold(String::from("springsph"), |acc, a| acc + " " + &a);
    let machine = machine_description(args.threads);
    let files = write_report(&rows, &target.dir, &command, &machine)?;
    if !quiet {
        print!("{}", to_markdown(&rows, &command, &machine));
        println!(
            "written: {}",
            files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_case_is_a_valid_scene_with_a_distinct_folder() {
        let cases = default_cases();
        let mut folders: Vec<String> = cases.iter().map(Case::folder).collect();
        folders.sort();
        folders.dedup();
        assert_eq!(folders.len(), cases.len());
        for case in &cases {
            scene_of(case, None).unwrap();
        }
        assert!(cases.iter().any(|c| c.solver.starts_with("IISPH")));
        for scene in ["dam-break", "hydrostatic", "membrane"] {
            assert!(cases.iter().any(|c| c.scene == scene), "{scene}");
        }
    }

    #[test]
    fn a_short_sweep_writes_the_table_the_csv_and_plots() {
        let dir = std::env::temp_dir().join(format!("springsph-sweep-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let cases: Vec<Case> = default_cases()
            .into_iter()
            .filter(|c| {
                (c.scene == "hydrostatic" && c.resolution == "d=2cm" && c.policy != "adaptive")
                    || (c.scene == "dam-break" && c.resolution == "L/15" && c.policy == "adaptive")
                    || (c.scene == "membrane" && c.policy == "fixed 0.5 ms")
            })
            .collect();
        assert_eq!(cases.len(), 4);
        let options = Target::new(&dir);
        let rows = sweep(&cases, Some(0.02), &options, &mut |_, _| {}).unwrap();
        assert_eq!(rows.len(), 4);
        for r in &rows {
            assert!(r.steps > 0 && r.wall_s > 0.0 && r.mean_density_error.is_finite());
            // Only the membrane has a body, and so a stretch.
            let stretch = r.max_body_stretch;
            assert_eq!(stretch.is_some(), r.scene == "membrane", "{r:?}");
            assert!(stretch.is_none_or(|s| (0.5..5.0).contains(&s)), "{r:?}");
        }
        let iisph = rows.iter().find(|r| r.solver.starts_with("IISPH")).unwrap();
        assert!(iisph.pressure_iterations_per_step >= 2.0);
        let files = write_report(&rows, &dir, "test", "test machine").unwrap();
        let csv = std::fs::read_to_string(dir.join("speed-vs-error.csv")).unwrap();
        assert_eq!(csv.lines().count(), 5, "{csv}");
        for line in csv.lines() {
            assert_eq!(line.split(',').count(), 16, "{line}");
        }
        let md = std::fs::read_to_string(dir.join("speed-vs-error.md")).unwrap();
        assert!(
            md.contains("| hydrostatic | d=2cm | IISPH 0.1% | fixed 4 ms |"),
            "{md}"
        );
        for stem in ["front", "pressure", "density"] {
            for ext in ["png", "svg"] {
                let f = dir.join(format!("speed-vs-error-{stem}.{ext}"));
                assert!(
                    files.contains(&f) && f.metadata().unwrap().len() > 1000,
                    "{f:?}"
                );
            }
        }
        // A second sweep into the same folder is refused.
        assert!(matches!(
            sweep(&cases, Some(0.02), &options, &mut |_, _| {}),
            Err(CliError::Output(OutputError::FinishedRunExists(_)))
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
