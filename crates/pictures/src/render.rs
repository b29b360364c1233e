//! Pictures without ParaView: a small software point splatter (perspective camera, z-buffer,
//! one shaded disc per particle) and a contact sheet of the run.

use glam::Vec3;
use image::{Rgb, RgbImage};
use springsph_io::{atomically, OutputError};
use springsph_scenes::{ColorBy, RenderSettings, Simulation};
use std::path::Path;

/// One set of particles to draw.
pub struct Splats<'a> {
    /// Particle centres (m).
    pub positions: &'a [Vec3],
    /// Particle radius (m).
    pub radius: f32,
    /// Colour of each particle.
    pub color: &'a dyn Fn(usize) -> [f32; 3],
}

/// Colour of fluid particle `pressure` on a scale up to `max_pressure`.
pub fn fluid_color(settings: &RenderSettings, pressure: f32, max_pressure: f32) -> [f32; 3] {
    match settings.color_by {
        ColorBy::Pressure => {
            let t = (pressure / max_pressure.max(1e-6)).clamp(0.0, 1.0);
            [0.1 + 0.5 * t, 0.25 + 0.65 * t, 0.55 + 0.45 * t]
        }
        _ => [0.2, 0.45, 0.9],
    }
}

/// Colour of a body particle stretched `stretch` (|r|/r0).
pub fn body_color(settings: &RenderSettings, stretch: f32) -> [f32; 3] {
    match settings.color_by {
        ColorBy::Stretch => {
            let t = (stretch - 1.0).clamp(0.0, 1.0);
            [1.0, 0.6 * (1.0 - t), 0.1]
        }
        _ => [1.0, 0.55, 0.1],
    }
}

/// Renders the particle sets into a picture: perspective projection, nearest disc wins,
/// shaded as spheres lit from the camera.
pub fn render(settings: &RenderSettings, sets: &[Splats<'_>]) -> RgbImage {
    let camera = Camera::new(settings);
    let (w, h) = (settings.width as usize, settings.height as usize);
    let (eye, forward, right, up, focal) = (
        camera.eye,
        camera.forward,
        camera.right,
        camera.up,
        camera.focal,
    );
    let mut depth = vec![f32::INFINITY; w * h];
    let mut pixels = vec![[0.96f32, 0.96, 0.94]; w * h];
    for set in sets {
        for (k, p) in set.positions.iter().enumerate() {
            let rel = *p - eye;
            let z = rel.dot(forward);
            if z <= set.radius {
                continue;
            }
            let cx = 0.5 * w as f32 + focal * rel.dot(right) / z;
            let cy = 0.5 * h as f32 - focal * rel.dot(up) / z;
            let r = (focal * set.radius / z).max(0.75);
            let color = (set.color)(k);
            let (x0, x1) = (
                (cx - r).floor().max(0.0),
                (cx + r).ceil().min(w as f32 - 1.0),
            );
            let (y0, y1) = (
                (cy - r).floor().max(0.0),
                (cy + r).ceil().min(h as f32 - 1.0),
            );
            if x0 > x1 || y0 > y1 {
                continue;
            }
            for y in y0 as usize..=y1 as usize {
                for x in x0 as usize..=x1 as usize {
                    let (dx, dy) = ((x as f32 - cx) / r, (y as f32 - cy) / r);
                    let d2 = dx * dx + dy * dy;
                    if d2 > 1.0 {
                        continue;
                    }
                    let bulge = (1.0 - d2).sqrt();
                    let zp = z - bulge * set.radius;
                    let slot = y * w + x;
                    if zp < depth[slot] {
                        depth[slot] = zp;
                        let shade = 0.45 + 0.55 * bulge;
                        pixels[slot] = color.map(|c| c * shade);
                    }
                }
            }
        }
    }
    let mut image = RgbImage::new(settings.width, settings.height);
    for (slot, c) in pixels.iter().enumerate() {
        let px = c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
        image.put_pixel((slot % w) as u32, (slot / w) as u32, Rgb(px));
    }
    image
}

/// A picture of the fluid (coloured by pressure up to its 98th percentile, so that single
/// particles' spikes do not wash out the scale) and the body (by stretch) of `sim` now, with the
/// tank's inner faces outlined.
pub fn picture(settings: &RenderSettings, sim: &Simulation) -> RgbImage {
    let state = sim.fluid().state();
    let pressures = state.pressures();
    let mut sorted = pressures.to_vec();
    sorted.sort_by(f32::total_cmp);
    let max_pressure = sorted
        .get(sorted.len().saturating_sub(1) * 98 / 100)
        .copied()
        .unwrap_or(0.0);
    let fluid_color = |k: usize| fluid_color(settings, pressures[k], max_pressure);
    let setup = sim.setup();
    let mut sets = vec![Splats {
        positions: state.positions(),
        radius: 0.5 * setup.fluid_spacing,
        color: &fluid_color,
    }];
    let stretch = sim.body_stretch();
    let body_color = |k: usize| body_color(settings, stretch[k]);
    // One set per body (its own particle radius), coloured from the shared stretch array.
    let mut offset = 0;
    let mut body_colors = Vec::new();
    for body in sim.bodies() {
        body_colors.push((offset, body.state().len()));
        offset += body.state().len();
    }
    let shifted: Vec<_> = body_colors
        .iter()
        .map(|&(start, _)| move |k: usize| body_color(start + k))
        .collect();
    for ((body, color), &l0) in sim.bodies().iter().zip(&shifted).zip(&setup.body_spacings) {
        sets.push(Splats {
            positions: body.state().positions(),
            radius: 0.5 * l0,
            color,
        });
    }
    // Obstacles in grey, like solid walls (the tank itself is only outlined).
    let obstacle_color = |_: usize| [0.6f32, 0.6, 0.6];
    if !setup.obstacle_particles.is_empty() {
        sets.push(Splats {
            positions: &setup.obstacle_particles,
            radius: 0.5 * setup.fluid_spacing,
            color: &obstacle_color,
        });
    }
    let mut image = render(settings, &sets);
    draw_box(
        &mut image,
        settings,
        setup.tank_min,
        setup.tank_max,
        Rgb([70, 70, 70]),
    );
    image
}

/// The perspective camera of a scene's pictures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    /// Focal length (pixels).
    focal: f32,
    width: f32,
    height: f32,
}

impl Camera {
    /// The camera of `settings`: at `eye`, looking at `target`, `y` up.
    pub fn new(settings: &RenderSettings) -> Self {
        let eye = Vec3::from_array(settings.eye);
        let forward = (Vec3::from_array(settings.target) - eye).normalize();
        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
        let up = right.cross(forward);
        let height = settings.height as f32;
        Self {
            eye,
            forward,
            right,
            up,
            focal: 0.5 * height / (0.5 * settings.fov_deg.to_radians()).tan(),
            width: settings.width as f32,
            height,
        }
    }

    /// Where `p` lands on the picture (pixels from the top left) and its depth along the view
    /// (m), or `None` behind the camera.
    pub fn project(&self, p: Vec3) -> Option<(f32, f32, f32)> {
        let rel = p - self.eye;
        let z = rel.dot(self.forward);
        (z > 1e-6).then(|| {
            (
                0.5 * self.width + self.focal * rel.dot(self.right) / z,
                0.5 * self.height - self.focal * rel.dot(self.up) / z,
                z,
            )
        })
    }
}

/// Draws the twelve edges of the box `[min, max]` (m) onto `image` in `color`, over whatever
/// is drawn there (so an obstacle or a tank's wall shows through the water).
pub fn draw_box(
    image: &mut RgbImage,
    settings: &RenderSettings,
    min: Vec3,
    max: Vec3,
    color: Rgb<u8>,
) {
    let camera = Camera::new(settings);
    let corner = |k: usize| {
        Vec3::new(
            if k & 1 == 0 { min.x } else { max.x },
            if k & 2 == 0 { min.y } else { max.y },
            if k & 4 == 0 { min.z } else { max.z },
        )
    };
    let (w, h) = image.dimensions();
    for a in 0..8usize {
        for bit in [1usize, 2, 4] {
            let b = a | bit;
            if b == a {
                continue;
            }
            // Sampled along the edge, so that an edge reaching behind the camera is clipped.
            const SAMPLES: usize = 400;
            for s in 0..=SAMPLES {
                let p = corner(a).lerp(corner(b), s as f32 / SAMPLES as f32);
                if let Some((x, y, _)) = camera.project(p) {
                    if x >= 0.0 && y >= 0.0 && x < w as f32 && y < h as f32 {
                        image.put_pixel(x as u32, y as u32, color);
                    }
                }
            }
        }
    }
}

/// Saves a picture as PNG.
pub fn save(image: &RgbImage, path: &Path) -> Result<(), OutputError> {
    atomically(path, |tmp| {
        image.save(tmp).map_err(|e| OutputError::io(path, e))
    })
}

/// Tiles pictures (all the same size) into a sheet of `columns` columns.
pub fn contact_sheet(pictures: &[RgbImage], columns: usize) -> Option<RgbImage> {
    let first = pictures.first()?;
    let (w, h) = first.dimensions();
    let columns = columns.clamp(1, pictures.len());
    let rows = pictures.len().div_ceil(columns);
    let mut sheet = RgbImage::from_pixel(w * columns as u32, h * rows as u32, Rgb([255; 3]));
    for (k, picture) in pictures.iter().enumerate() {
        let (cx, cy) = ((k % columns) as u32 * w, (k / columns) as u32 * h);
        image::imageops::replace(&mut sheet, picture, i64::from(cx), i64::from(cy));
    }
    Some(sheet)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_particle_in_view_colours_the_middle_and_leaves_the_corners() {
        let mut settings = RenderSettings::looking_at([0.0; 3], [1.0; 3]);
        settings.target = [0.0; 3];
        settings.width = 64;
        settings.height = 48;
        let positions = [Vec3::ZERO];
        let color = |_: usize| [1.0, 0.0, 0.0];
        let image = render(
            &settings,
            &[Splats {
                positions: &positions,
                radius: 0.2,
                color: &color,
            }],
        );
        let middle = image.get_pixel(32, 24);
        assert!(middle[0] > 200 && middle[1] < 50, "{middle:?}");
        assert_eq!(image.get_pixel(0, 0), &Rgb([245, 245, 240]));
        let sheet = contact_sheet(&[image.clone(), image.clone(), image], 2).unwrap();
        assert_eq!(sheet.dimensions(), (128, 96));
    }
}
