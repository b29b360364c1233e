//! Several runs' pictures side by side (`springsph compare`).

use crate::labels::{draw_labels, vertical_line, Label};
use image::{Rgb, RgbImage};
use springsph_io::OutputError;
use std::path::{Path, PathBuf};

/// The renders of a run folder, in frame order.
fn renders_of(dir: &Path) -> Result<Vec<(u64, PathBuf)>, OutputError> {
    let folder = dir.join("renders");
    if !folder.exists() {
        return Ok(Vec::new());
    }
    let mut found = Vec::new();
    for entry in std::fs::read_dir(&folder).map_err(|e| OutputError::io(&folder, e))? {
        let path = entry.map_err(|e| OutputError::io(&folder, e))?.path();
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

/// The pictures of several runs (`(label, run folder)`) in columns, a row per picture time,
/// each column headed by its label and each row by its time; `None` when a run has none.
pub fn side_by_side(runs: &[(String, PathBuf)], fps: f64) -> Result<Option<RgbImage>, OutputError> {
    let mut columns = Vec::with_capacity(runs.len());
    for (_, dir) in runs {
        let mut pictures = Vec::new();
        for (frame, path) in renders_of(dir)? {
            let image = image::open(&path)
                .map_err(|e| OutputError::io(&path, e))?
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
    let mut labels: Vec<Label> = runs
        .iter()
        .enumerate()
        .map(|(c, (label, _))| (label.clone(), (c as i32 * w as i32 + 10, 10), 20))
        .collect();
    for (r, (frame, _)) in columns[0].iter().take(rows).enumerate() {
        let y = (HEADER + r as u32 * h) as i32 + 8;
        labels.push((format!("t = {:.2} s", *frame as f64 / fps), (10, y), 16));
    }
    let mut sheet = draw_labels(sheet, &labels)?;
    // Thin separators between the columns.
    for c in 1..runs.len() as u32 {
        vertical_line(&mut sheet, c * w, 2);
    }
    Ok(Some(sheet))
}
