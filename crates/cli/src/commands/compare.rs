//! Runs of one scene that differ in a few parameters, shown side by side: the paper's Fig. 2
//! (membrane with and without the length-ratio threshold) in one call.
//!
//! `--set key=a,b` lists the values to compare; several listed keys give every combination.
//! Each variant runs into its own folder under the comparison's; `compare.png` puts their
//! pictures in columns (a row per picture time), `plots/` draws their metrics over each other
//! and `compare.md` tables their summaries.

use super::run::{print_summary, run_into, Target};
use crate::args::RunArgs;
use crate::error::CliError;
use crate::terminal::report;
use indicatif::ProgressBar;
use serde_json::Value;
use springsph_io::{read_csv, write_bytes, OutputError, OutputFolder};
use springsph_pictures::{plots::plot_runs, render::save, side_by_side};
use springsph_scenes::{expand_variants, Progress, Scene, Summary, Variant};
use std::fmt::Write as _;
use std::path::PathBuf;

/// What a comparison wrote.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// Each variant with its run's summary and folder.
    pub runs: Vec<(Variant, Summary, PathBuf)>,
    /// The side-by-side pictures, when the scene renders any.
    pub pictures: Option<PathBuf>,
    /// The overlaid metric plots (PNG and SVG).
    pub plots: Vec<PathBuf>,
    /// The table of summaries (`compare.md`).
    pub table: PathBuf,
}

/// Runs `base` once per variant into `target.dir/VARIANT/` and writes the side-by-side
/// outputs into `target.dir`. `progress` hears the variant's index with each report.
pub fn compare(
    base: &Scene,
    variants: &[Variant],
    target: &Target,
    progress: &mut (dyn FnMut(usize, &Progress) + Send),
) -> Result<Comparison, CliError> {
    let out = &target.dir;
    let mut scenes = Vec::with_capacity(variants.len());
    for v in variants {
        let mut scene = base.clone();
        for o in &v.overrides {
            scene = scene.with_override(o)?;
        }
        // Refuse a bad variant before the first one runs.
        scene.validate()?;
        scenes.push(scene);
    }
    // Check every folder first so that no run is wasted on a refusal at the second variant.
    for v in variants {
        let folder = OutputFolder::new(out.join(v.folder()));
        if folder.holds_finished_run() && !target.replace {
            return Err(OutputError::FinishedRunExists(folder.root().to_path_buf()).into());
        }
    }
    let mut runs = Vec::with_capacity(variants.len());
    for (k, (v, scene)) in variants.iter().zip(&scenes).enumerate() {
        let dir = out.join(v.folder());
        let run_target = Target {
            dir: dir.clone(),
            ..target.clone()
        };
        log::info!("comparison run {}/{}: {}", k + 1, variants.len(), v.label);
        let summary = run_into(scene, &run_target, &mut |p| progress(k, p))?;
        runs.push((v.clone(), summary, dir));
    }
    let columns: Vec<(String, PathBuf)> = runs
        .iter()
        .map(|(v, _, dir)| (v.label.clone(), dir.clone()))
        .collect();
    let pictures = match side_by_side(&columns, scenes[0].output.fps)? {
        Some(image) => {
            let path = out.join("compare.png");
            save(&image, &path)?;
            Some(path)
        }
        None => None,
    };
    let tables = runs
        .iter()
        .map(|(v, _, dir)| {
            Ok((
                v.label.clone(),
                read_csv(&OutputFolder::new(dir).metrics())?,
            ))
        })
        .collect::<Result<Vec<_>, OutputError>>()?;
    let plots_dir = out.join("plots");
    if plots_dir.exists() {
        std::fs::remove_dir_all(&plots_dir).map_err(|e| OutputError::io(&plots_dir, e))?;
    }
    let plots = plot_runs(&tables, &plots_dir)?;
    let table = out.join("compare.md");
    write_bytes(&table, summary_table(&base.name, &runs).as_bytes())?;
    Ok(Comparison {
        runs,
        pictures,
        plots,
        table,
    })
}

/// `springsph compare SCENE --set KEY=A,B ...`.
pub fn command(args: &RunArgs, bar: &ProgressBar, quiet: bool) -> Result<(), CliError> {
    let (shared, variants) = expand_variants(&args.overrides)?;
    let scene = args.scene(&shared)?;
    let target = Target::of(
        args,
        PathBuf::from("out").join(format!("compare-{}", scene.name)),
    );
    let count = variants.len();
    let comparison = compare(&scene, &variants, &target, &mut |k, p| {
        report(bar, &format!("run {}/{count} ", k + 1), p)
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
            target.dir.display(),
            if comparison.pictures.is_some() {
                "compare.png, "
            } else {
                ""
            }
        );
    }
    Ok(())
}

/// A Markdown table: a row per summary metric, a column per variant.
fn summary_table(scene: &str, runs: &[(Variant, Summary, PathBuf)]) -> String {
    let mut text = format!("# Comparison of `{scene}` runs\n\n| |");
    for (v, _, _) in runs {
        let _ = write!(text, " `{}` |", v.label);
    }
    text.push_str("\n|---|");
    text.push_str(&"---|".repeat(runs.len()));
    text.push('\n');
    let mut row = |name: &str, cells: Vec<String>| {
        let _ = writeln!(text, "| {name} | {} |", cells.join(" | "));
    };
    row(
        "wall time (s)",
        runs.iter()
            .map(|r| format!("{:.1}", r.1.wall_time_s))
            .collect(),
    );
    row(
        "steps",
        runs.iter().map(|r| r.1.steps.to_string()).collect(),
    );
    // Numbers and flags; the description and per-frame arrays would not fit a cell.
    let metrics: Vec<serde_json::Map<String, Value>> =
        runs.iter().map(|r| r.1.metrics.to_json()).collect();
    let mut keys: Vec<&String> = metrics
        .iter()
        .flat_map(|m| m.iter())
        .filter(|(_, v)| matches!(v, Value::Number(_) | Value::Bool(_) | Value::Null))
        .map(|(k, _)| k)
        .collect();
    keys.sort();
    keys.dedup();
    for key in keys {
        let cells = metrics
            .iter()
            .map(|m| match m.get(key) {
                Some(Value::Number(n)) => match n.as_f64() {
                    Some(x) if x.fract() == 0.0 && x.abs() < 1e9 => format!("{x:.0}"),
                    Some(x) => format!("{x:.4}"),
                    None => n.to_string(),
                },
                Some(other) => other.to_string(),
                None => "–".to_string(),
            })
            .collect();
        row(key, cells);
    }
    text
}
