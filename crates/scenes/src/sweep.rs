//! The speed-against-error sweep (`springsph bench`): `dam-break`, `hydrostatic` and
//! `membrane` at several resolutions, with each pressure solver and time-step policy, each run
//! timed by the runner and scored by the scene's own error measures. Writes
//! `speed-vs-error.csv`, `speed-vs-error.md` and plots of wall time per simulated second
//! against each error.

use crate::plots::{draw_both, Series};
use crate::runner::{run, Progress, RunOptions, Summary};
use crate::{builtin, SceneError};
use serde::Serialize;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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
    /// The overrides that make it from the built-in scene.
    pub overrides: Vec<String>,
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

/// IISPH at `tolerance` with the default Chebyshev acceleration, without a search skin (its
/// steps move particles past one nearly every step: measured on dam-break L/20, 2.0-2.7 ms of
/// search a step without, 4.0-4.1 ms with 0.2 h, rescanning at 98 % of the steps; since the
/// search falls back to bare scans by itself there, 2.4-2.6 ms with it).
fn iisph(tolerance: f64) -> String {
    iisph_with(tolerance, springsph_fluid::DEFAULT_SPECTRAL_RADIUS)
}

/// [`iisph`] with the given Chebyshev spectral radius (0: plain relaxed Jacobi).
fn iisph_with(tolerance: f64, spectral_radius: f32) -> String {
    format!(
        "fluid.solver={{ iisph = {{ max_density_error = {tolerance}, max_iterations = 100, relaxation = 0.5, spectral_radius = {spectral_radius} }} }}"
    )
}

/// No search skin (for the incompressible runs, see [`iisph`]).
fn no_skin() -> String {
    "fluid.search_skin=0".into()
}

fn adaptive(max_dt: f64) -> String {
    format!("fluid.time_step={{ adaptive = {{ cfl = 0.4, min_dt = 1e-6, max_dt = {max_dt} }} }}")
}

fn fixed(dt: f64) -> String {
    format!("fluid.time_step={{ fixed = {{ dt = {dt} }} }}")
}

/// Dam-break overrides for a column width of `L/divisions` (L = 0.146 m): spacing, support
/// radius 2d, slab depth 6d.
fn dam_break_resolution(divisions: u32) -> Vec<String> {
    let d = 0.146 / f64::from(divisions);
    let depth = 6.0 * d;
    vec![
        format!("fluid.particle_spacing={d}"),
        format!("fluid.support_radius={}", 2.0 * d),
        format!("tank.max=[0.584, 0.4, {depth}]"),
        format!("water.max=[0.146, 0.292, {depth}]"),
    ]
}

/// The full sweep (about five minutes on two cores).
pub fn default_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    let mut add = |scene: &'static str,
                   resolution: &str,
                   base: &[String],
                   solver: &str,
                   policy: &str,
                   extra: &[String]| {
        let mut overrides = base.to_vec();
        overrides.extend_from_slice(extra);
        cases.push(Case {
            scene,
            resolution: resolution.into(),
            solver: solver.into(),
            policy: policy.into(),
            overrides,
        });
    };
    for divisions in [15u32, 20, 30] {
        let label = format!("L/{divisions}");
        let base = dam_break_resolution(divisions);
        let d = 0.146 / f64::from(divisions);
        add("dam-break", &label, &base, "WCSPH c=30", "adaptive", &[]);
        add(
            "dam-break",
            &label,
            &base,
            "IISPH 0.1%",
            "adaptive",
            &[iisph(0.001), no_skin(), adaptive(0.004)],
        );
        if divisions == 20 {
            add(
                "dam-break",
                &label,
                &base,
                "WCSPH c=30",
                "fixed 0.4d/c",
                &[fixed(0.4 * d / 30.0)],
            );
            add(
                "dam-break",
                &label,
                &base,
                "WCSPH c=60",
                "adaptive",
                &["fluid.sound_speed=60".into()],
            );
            add(
                "dam-break",
                &label,
                &base,
                "IISPH 0.05%",
                "adaptive",
                &[iisph(0.0005), no_skin(), adaptive(0.004)],
            );
            add(
                "dam-break",
                &label,
                &base,
                "IISPH 0.01%",
                "adaptive",
                &[iisph(0.0001), no_skin(), adaptive(0.004)],
            );
            add(
                "dam-break",
                &label,
                &base,
                "IISPH 0.01% Jacobi",
                "adaptive",
                &[iisph_with(0.0001, 0.0), no_skin(), adaptive(0.004)],
            );
        }
        if divisions != 30 {
            add(
                "dam-break",
                &label,
                &base,
                "IISPH 0.1%",
                "fixed 2 ms",
                &[iisph(0.001), no_skin(), fixed(0.002)],
            );
        }
    }
    for (label, d) in [("d=2cm", 0.02f64), ("d=1cm", 0.01)] {
        let base = vec![
            format!("fluid.particle_spacing={d}"),
            format!("fluid.support_radius={}", 2.0 * d),
        ];
        add("hydrostatic", label, &base, "WCSPH c=50", "adaptive", &[]);
        add(
            "hydrostatic",
            label,
            &base,
            "IISPH 0.1%",
            "adaptive",
            &[iisph(0.001), no_skin(), adaptive(0.004)],
        );
        add(
            "hydrostatic",
            label,
            &base,
            "IISPH 0.1%",
            "fixed 4 ms",
            &[iisph(0.001), no_skin(), fixed(0.004)],
        );
        if d == 0.01 {
            add(
                "hydrostatic",
                label,
                &base,
                "IISPH 0.01%",
                "adaptive",
                &[iisph(0.0001), no_skin(), adaptive(0.004)],
            );
            add(
                "hydrostatic",
                label,
                &base,
                "IISPH 0.01% Jacobi",
                "adaptive",
                &[iisph_with(0.0001, 0.0), no_skin(), adaptive(0.004)],
            );
        }
    }
    let stiffness = vec!["body.stiffness=5".to_string()];
    add(
        "membrane",
        "d=1cm",
        &stiffness,
        "WCSPH c=30",
        "adaptive",
        &[],
    );
    add(
        "membrane",
        "d=1cm",
        &stiffness,
        "IISPH 0.1%",
        "adaptive",
        &[iisph(0.001), no_skin(), adaptive(0.002)],
    );
    add(
        "membrane",
        "d=1cm",
        &stiffness,
        "IISPH 0.1%",
        "fixed 1 ms",
        &[iisph(0.001), no_skin(), fixed(0.001)],
    );
    cases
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

fn metric(summary: &Summary, key: &str) -> Option<f64> {
    summary.metrics.get(key).and_then(Value::as_f64)
}

fn row_of(case: &Case, summary: &Summary, dir: &Path) -> Result<Row, SceneError> {
    let table = crate::plots::MetricsTable::read(&dir.join("metrics.csv"))?;
    let mean_density_error = table
        .column("mean_density_error")
        .filter(|c| !c.is_empty())
        .map_or(f64::NAN, |c| c.iter().sum::<f64>() / c.len() as f64);
    let penetrated = metric(summary, "max_penetrated_fluid_particles")
        .or_else(|| metric(summary, "max_outside_tank_particles"))
        .unwrap_or(0.0);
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
        front_rms_error: metric(summary, "front_rms_error"),
        bottom_pressure_error: metric(summary, "bottom_pressure_error"),
        penetrated_particles: penetrated,
        max_body_stretch: metric(summary, "max_body_stretch"),
    })
}

/// Runs `cases` (each into `options.out_dir/FOLDER`, frames and pictures off, simulated for
/// `duration` seconds if given, else the scene's own duration), calling `progress` with the
/// case number as runs advance; returns a row per case.
pub fn sweep(
    cases: &[Case],
    duration: Option<f64>,
    options: &RunOptions,
    progress: &mut (dyn FnMut(usize, &Progress) + Send),
) -> Result<Vec<Row>, SceneError> {
    let mut scenes = Vec::with_capacity(cases.len());
    for case in cases {
        let mut scene = builtin(case.scene)?;
        for o in case
            .overrides
            .iter()
            .map(String::as_str)
            .chain(["output.frames=false", "output.render.pictures=0"])
        {
            scene = scene.with_override(o)?;
        }
        if let Some(t) = duration {
            scene.duration = t;
        }
        scene.validate()?;
        scenes.push(scene);
    }
    for case in cases {
        let dir = options.out_dir.join(case.folder());
        if dir.join("summary.json").exists() && !options.force {
            return Err(SceneError::OutputExists(dir));
        }
    }
    let mut rows = Vec::with_capacity(cases.len());
    for (k, (case, scene)) in cases.iter().zip(&scenes).enumerate() {
        let dir = options.out_dir.join(case.folder());
        log::info!(
            "bench run {}/{}: {} {} {} {}",
            k + 1,
            cases.len(),
            case.scene,
            case.resolution,
            case.solver,
            case.policy
        );
        let run_options = RunOptions {
            out_dir: dir.clone(),
            ..options.clone()
        };
        let summary = run(scene, &run_options, &mut |p| progress(k, p))?;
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
pub fn plot(rows: &[Row], dir: &Path) -> Result<Vec<PathBuf>, SceneError> {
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
) -> Result<Vec<PathBuf>, SceneError> {
    std::fs::create_dir_all(dir).map_err(|e| SceneError::io(dir, e))?;
    let csv = dir.join("speed-vs-error.csv");
    crate::output::write_bytes(&csv, to_csv(rows).as_bytes())?;
    let md = dir.join("speed-vs-error.md");
    crate::output::write_bytes(&md, to_markdown(rows, command, machine).as_bytes())?;
    let mut files = vec![csv, md];
    files.extend(plot(rows, dir)?);
    Ok(files)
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
            let mut scene = builtin(case.scene).unwrap();
            for o in &case.overrides {
                scene = scene.with_override(o).unwrap();
            }
            scene.validate().unwrap();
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
                    || (c.scene == "membrane" && c.policy == "fixed 1 ms")
            })
            .collect();
        assert_eq!(cases.len(), 4);
        let options = RunOptions::new(&dir);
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
            Err(SceneError::OutputExists(_))
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
