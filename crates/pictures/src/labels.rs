//! Text on pictures: the contact sheet's times, the comparison's column and row labels.

use crate::plots::ensure_font;
use image::{Rgb, RgbImage};
use plotters::prelude::*;
use springsph_io::OutputError;

/// A label: its text, its top-left corner (pixels) and its size (pixels).
pub type Label = (String, (i32, i32), u32);

/// Writes `labels` onto `image` in black (DejaVu Sans).
pub fn draw_labels(image: RgbImage, labels: &[Label]) -> Result<RgbImage, OutputError> {
    ensure_font()?;
    let (width, height) = image.dimensions();
    let mut raw = image.into_raw();
    {
        let root = BitMapBackend::with_buffer(&mut raw, (width, height)).into_drawing_area();
        for (text, at, size) in labels {
            root.draw(&Text::new(text.as_str(), *at, ("sans-serif", *size)))
                .map_err(|e| OutputError::io("picture label", e))?;
        }
        root.present()
            .map_err(|e| OutputError::io("picture label", e))?;
    }
    RgbImage::from_raw(width, height, raw)
        .ok_or_else(|| OutputError::io("picture label", "picture buffer has the wrong size"))
}

/// Tiles pictures taken at times `(t, picture)` (all the same size) into a sheet of `columns`
/// columns, each labelled with its time; `None` without pictures.
pub fn labelled_contact_sheet(
    pictures: &[(f64, RgbImage)],
    columns: usize,
) -> Result<Option<RgbImage>, OutputError> {
    let images: Vec<RgbImage> = pictures.iter().map(|(_, p)| p.clone()).collect();
    let Some(sheet) = crate::render::contact_sheet(&images, columns) else {
        return Ok(None);
    };
    let (w, h) = images[0].dimensions();
    let columns = columns.clamp(1, images.len());
    let labels: Vec<Label> = pictures
        .iter()
        .enumerate()
        .map(|(k, (t, _))| {
            let (x, y) = ((k % columns) as u32 * w, (k / columns) as u32 * h);
            (format!("t = {t:.2} s"), (x as i32 + 8, y as i32 + 6), 18)
        })
        .collect();
    draw_labels(sheet, &labels).map(Some)
}

/// Draws a vertical line `thickness` pixels wide at `x` over the whole height.
pub(crate) fn vertical_line(image: &mut RgbImage, x: u32, thickness: u32) {
    let (w, h) = image.dimensions();
    for dx in 0..thickness {
        let column = (x + dx).saturating_sub(thickness / 2);
        if column < w {
            for y in 0..h {
                image.put_pixel(column, y, Rgb([0, 0, 0]));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_tile_of_the_sheet_gets_its_time_in_dark_pixels() {
        let blank = RgbImage::from_pixel(120, 80, Rgb([255; 3]));
        let sheet = labelled_contact_sheet(&[(0.0, blank.clone()), (0.5, blank)], 2)
            .unwrap()
            .unwrap();
        assert_eq!(sheet.dimensions(), (240, 80));
        let dark_in = |x0: u32| {
            (x0..x0 + 120)
                .flat_map(|x| (0..30).map(move |y| (x, y)))
                .filter(|&(x, y)| sheet.get_pixel(x, y).0[0] < 128)
                .count()
        };
        assert!(dark_in(0) > 20 && dark_in(120) > 20);
        assert!(labelled_contact_sheet(&[], 3).unwrap().is_none());
    }
}
