//! Runs of one scene that differ in a few parameters, shown side by side: the paper's Fig. 2
//! (membrane with and without the length-ratio threshold) in one call.
//!
//! `--set key=a,b` lists the values to compare; several listed keys give every combination.
//! Each variant runs into its own folder under the comparison's; `compare.png` puts their
//! pictures in columns (a row per picture time), `plots/` draws their metrics over each other
//! and `compare.md` tables their summaries.

use crate::plots::{self, MetricsTable};
use crate::render;
use crate::runner::{run, Progress, RunOptions, Summary};
use crate::{Scene, SceneError};
use image::{Rgb, RgbImage};
use plotters::prelude::*;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One run of a comparison: a label and the overrides that make it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Variant {
    /// What tells this run apart, e.g. `coupling.length_ratio_threshold=false`.
    pub label: String,
    /// `key=value` overrides applied to the base scene.
    pub overrides: Vec<String>,
}

impl Variant {
    /// The variant's folder name inside the comparison folder.
    pub fn folder(&self) -> String {
        self.label
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "._=-".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    }
}

/// Splits `value` at commas that are not inside brackets or quotes (`[1,2,3]` stays whole).
fn split_top_level(value: &str) -> Vec<String> {
    let (mut parts, mut current) = (Vec::new(), String::new());
    let (mut depth, mut quote) = (0i32, None::<char>);
    for c in value.chars() {
        match (c, quote) {
            ('"' | '\'', None) => quote = Some(c),
            (q, Some(open)) if q == open => quote = None,
            ('[' | '{', None) => depth += 1,
            (']' | '}', None) => depth -= 1,
            (',', None) if depth == 0 => {
                parts.push(std::mem::take(&mut current).trim().to_string());
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    parts.push(current.trim().to_string());
    parts
}

/// Splits `--set` arguments into those every run shares and the variants: each argument whose
/// value lists several comma-separated values multiplies the variants (every combination, in
/// the order given). Fails when nothing varies or a listed value is empty.
pub fn expand_variants(overrides: &[String]) -> Result<(Vec<String>, Vec<Variant>), SceneError> {
    let mut shared = Vec::new();
    let mut variants = vec![Variant {
        label: String::new(),
        overrides: Vec::new(),
    }];
    for o in overrides {
        let (key, value) = o
            .split_once('=')
            .map(|(k, v)| (k.trim(), v.trim()))
            .filter(|(k, v)| !k.is_empty() && !v.is_empty())
            .ok_or_else(|| SceneError::MalformedOverride(o.clone()))?;
        let values = split_top_level(value);
        if values.len() == 1 {
            shared.push(o.clone());
            continue;
        }
        if values.iter().any(String::is_empty) {
            return Err(SceneError::MalformedOverride(o.clone()));
        }
        variants = variants
            .iter()
            .flat_map(|v| {
                values.iter().map(move |value| {
                    let assignment = format!("{key}={value}");
                    let label = if v.label.is_empty() {
                        assignment.clone()
                    } else {
                        format!("{} {assignment}", v.label)
                    };
                    let mut overrides = v.overrides.clone();
                    overrides.push(assignment);
                    Variant { label, overrides }
                })
            })
            .collect();
    }
    if variants.len() < 2 {
        return Err(SceneError::Invalid(
            "nothing to compare: give at least one --set key=value1,value2".into(),
        ));
    }
    const MAX_VARIANTS: usize = 8;
    if variants.len() > MAX_VARIANTS {
        return Err(SceneError::Invalid(format!(
            "{} combinations to compare; at most {MAX_VARIANTS}",
            variants.len()
        )));
    }
    Ok((shared, variants))
}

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

/// Runs `base` once per variant into `options.out_dir/VARIANT/` and writes the side-by-side
/// outputs into `options.out_dir`. `progress` hears the variant's index with each report.
pub fn compare(
    base: &Scene,
    variants: &[Variant],
    options: &RunOptions,
    progress: &mut (dyn FnMut(usize, &Progress) + Send),
) -> Result<Comparison, SceneError> {
    let out = &options.out_dir;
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
        let dir = out.join(v.folder());
        if dir.join("summary.json").exists() && !options.force {
            return Err(SceneError::OutputExists(dir));
        }
    }
    let mut runs = Vec::with_capacity(variants.len());
    for (k, (v, scene)) in variants.iter().zip(&scenes).enumerate() {
        let dir = out.join(v.folder());
        let run_options = RunOptions {
            out_dir: dir.clone(),
            ..options.clone()
        };
        log::info!("comparison run {}/{}: {}", k + 1, variants.len(), v.label);
        let summary = run(scene, &run_options, &mut |p| progress(k, p))?;
        runs.push((v.clone(), summary, dir));
    }
    let pictures = side_by_side(&runs, scenes[0].output.fps)?;
    let pictures = match pictures {
        Some(image) => {
            let path = out.join("compare.png");
            render::save(&image, &path)?;
            Some(path)
        }
        None => None,
    };
    let tables = runs
        .iter()
        .map(|(v, _, dir)| {
            Ok((
                v.label.clone(),
                MetricsTable::read(&dir.join("metrics.csv"))?,
            ))
        })
        .collect::<Result<Vec<_>, SceneError>>()?;
    let plots_dir = out.join("plots");
    if plots_dir.exists() {
        std::fs::remove_dir_all(&plots_dir).map_err(|e| SceneError::io(&plots_dir, e))?;
    }
    let plots = plots::plot_runs(&tables, &plots_dir)?;
    let table = out.join("compare.md");
    crate::output::write_bytes(&table, summary_table(&base.name, &runs).as_bytes())?;
    Ok(Comparison {
        runs,
        pictures,
        plots,
        table,
    })
}

/// The renders of a run folder, in frame order.
fn renders_of(dir: &Path) -> Result<Vec<(u64, PathBuf)>, SceneError> {
    let folder = dir.join("renders");
    if !folder.exists() {
        return Ok(Vec::new());
    }
    let mut found = Vec::new();
    for entry in std::fs::read_dir(&folder).map_err(|e| SceneError::io(&folder, e))? {
        let path = entry.map_err(|e| SceneError::io(&folder, e))?.path();
        let frame = path
            .file_stem()
            .and_then(|s| s.to_str())
            .and_then(|s| s.strip_prefix("render_"))
            .and_then(|s| s.parse::<u64>().ok());
        if let Some(frame) = frame {
            found.push((frame, path));
        }
    }
    found.sort();
    Ok(found)
}

/// Height of the band above each column that names its variant (pixels).
const HEADER: u32 = 40;

/// The variants' pictures in columns, a row per picture, labelled.
fn side_by_side(
    runs: &[(Variant, Summary, PathBuf)],
    fps: f64,
) -> Result<Option<RgbImage>, SceneError> {
    let mut columns = Vec::with_capacity(runs.len());
    for (_, _, dir) in runs {
        let mut pictures = Vec::new();
        for (frame, path) in renders_of(dir)? {
            let image = image::open(&path)
                .map_err(|e| SceneError::io(&path, e))?
                .to_rgb8();
            pictures.push((frame, image));
        }
        columns.push(pictures);
    }
    let rows = columns.iter().map(Vec::len).min().unwrap_or(0);
    let Some((_, first)) = columns.first().and_then(|c| c.first()) else {
        return Ok(None);
    };
    if rows == 0 {
        return Ok(None);
    }
    let (w, h) = first.dimensions();
    let (width, height) = (w * runs.len() as u32, HEADER + h * rows as u32);
    let mut sheet = RgbImage::from_pixel(width, height, Rgb([255; 3]));
    for (c, pictures) in columns.iter().enumerate() {
        for (r, (_, picture)) in pictures.iter().take(rows).enumerate() {
            let (x, y) = (c as u32 * w, HEADER + r as u32 * h);
            image::imageops::replace(&mut sheet, picture, i64::from(x), i64::from(y));
        }
    }
    let mut labels: Vec<(String, (i32, i32), u32)> = runs
        .iter()
        .enumerate()
        .map(|(c, (v, _, _))| (v.label.clone(), (c as i32 * w as i32 + 10, 10), 20))
        .collect();
    for (r, (frame, _)) in columns[0].iter().take(rows).enumerate() {
        let y = (HEADER + r as u32 * h) as i32 + 8;
        labels.push((format!("t = {:.2} s", *frame as f64 / fps), (10, y), 16));
    }
    plots::ensure_font()?;
    let mut raw = sheet.into_raw();
    {
        let root = BitMapBackend::with_buffer(&mut raw, (width, height)).into_drawing_area();
        for (text, at, size) in &labels {
            root.draw(&Text::new(text.as_str(), *at, ("sans-serif", *size)))
                .map_err(|e| SceneError::io("compare.png", e))?;
        }
        // Thin separators between the columns.
        for c in 1..runs.len() as i32 {
            let x = c * w as i32;
            root.draw(&PathElement::new(
                vec![(x, 0), (x, height as i32)],
                BLACK.stroke_width(2),
            ))
            .map_err(|e| SceneError::io("compare.png", e))?;
        }
        root.present()
            .map_err(|e| SceneError::io("compare.png", e))?;
    }
    Ok(RgbImage::from_raw(width, height, raw))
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
    let mut keys: Vec<&String> = runs
        .iter()
        .flat_map(|r| r.1.metrics.iter())
        .filter(|(_, v)| matches!(v, Value::Number(_) | Value::Bool(_) | Value::Null))
        .map(|(k, _)| k)
        .collect();
    keys.sort();
    keys.dedup();
    for key in keys {
        let cells = runs
            .iter()
            .map(|r| match r.1.metrics.get(key) {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn listed_values_become_variants_and_arrays_stay_whole() {
        let (shared, variants) = expand_variants(&strings(&[
            "coupling.length_ratio_threshold=true,false",
            "output.render.eye=[1,2,3]",
            "body.stiffness=5, 50",
        ]))
        .unwrap();
        assert_eq!(shared, strings(&["output.render.eye=[1,2,3]"]));
        let labels: Vec<&str> = variants.iter().map(|v| v.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "coupling.length_ratio_threshold=true body.stiffness=5",
                "coupling.length_ratio_threshold=true body.stiffness=50",
                "coupling.length_ratio_threshold=false body.stiffness=5",
                "coupling.length_ratio_threshold=false body.stiffness=50",
            ]
        );
        assert_eq!(
            variants[1].overrides,
            strings(&["coupling.length_ratio_threshold=true", "body.stiffness=50"])
        );
        assert_eq!(
            variants[0].folder(),
            "coupling.length_ratio_threshold=true_body.stiffness=5"
        );
        let (_, arrays) =
            expand_variants(&strings(&["output.render.eye=[1,2,3],[4,5,6]"])).unwrap();
        assert_eq!(arrays[1].overrides, strings(&["output.render.eye=[4,5,6]"]));
    }

    #[test]
    fn nothing_to_compare_or_empty_values_are_errors() {
        assert!(matches!(
            expand_variants(&strings(&["body.stiffness=5"])),
            Err(SceneError::Invalid(_))
        ));
        assert!(matches!(
            expand_variants(&strings(&["body.stiffness=5,"])),
            Err(SceneError::MalformedOverride(_))
        ));
        assert!(matches!(
            expand_variants(&strings(&["a=1,2", "b=1,2", "c=1,2", "d=1,2"])),
            Err(SceneError::Invalid(_))
        ));
    }
}
