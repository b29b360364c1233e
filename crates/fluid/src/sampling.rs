//! Particle samplers: fluid blocks, box tanks and box obstacles made of wall particles.

use crate::error::check_positive;
use crate::error::FluidError;
use crate::params::FluidParams;
use glam::Vec3;
use springsph_kernels::{Poly6, SmoothingKernel};

/// Cell-centred lattice points of spacing `d` filling the box `[min, max]`: the first point sits
/// `d/2` inside each face, so a block touching a wall's surface keeps `d` from its particles.
pub fn block(min: Vec3, max: Vec3, spacing: f32) -> Result<Vec<Vec3>, FluidError> {
    let counts = lattice_counts(min, max, spacing)?;
    let mut points = Vec::with_capacity(counts[0] * counts[1] * counts[2]);
    for z in 0..counts[2] {
        for y in 0..counts[1] {
            for x in 0..counts[0] {
                points.push(min + (Vec3::new(x as f32, y as f32, z as f32) + 0.5) * spacing);
            }
        }
    }
    Ok(points)
}

fn lattice_counts(min: Vec3, max: Vec3, spacing: f32) -> Result<[usize; 3], FluidError> {
    check_positive("spacing", spacing)?;
    let extent = max - min;
    if !(extent.is_finite() && extent.min_element() >= 0.0) {
        return Err(FluidError::InvalidParameter {
            name: "box",
            value: f64::from(extent.min_element()),
            rule: "max must be finite and >= min on every axis",
        });
    }
    let count = |e: f32| (e / spacing + 1e-4).floor() as usize;
    let counts = [count(extent.x), count(extent.y), count(extent.z)];
    let total = counts.iter().try_fold(1usize, |a, &c| a.checked_mul(c));
    match total {
        Some(t) if t <= u32::MAX as usize => Ok(counts),
        _ => Err(FluidError::InvalidParameter {
            name: "spacing",
            value: f64::from(spacing),
            rule: "too small for the box: more than 2^32 particles",
        }),
    }
}

/// Wall particles around the box `[min, max]`: `layers` layers of spacing `d` outside each face
/// (the wall's surface is the box's face, the first layer's centres are `d/2` beyond it). Along
/// each axis the particles inside the span sit at cell centres of a spacing adjusted to fit the
/// span exactly. With `open_top` the +y face has no wall.
pub fn box_tank(
    min: Vec3,
    max: Vec3,
    spacing: f32,
    layers: u32,
    open_top: bool,
) -> Result<Vec<Vec3>, FluidError> {
    if layers == 0 {
        return Err(FluidError::InvalidParameter {
            name: "layers",
            value: 0.0,
            rule: "must be at least 1",
        });
    }
    lattice_counts(min, max, spacing)?;
    // Per axis: (coordinate, is it a wall layer).
    let axis = |lo: f32, hi: f32, with_high_wall: bool| {
        let span = hi - lo;
        let n = ((span / spacing).round() as usize).max(1);
        let step = span / n as f32;
        let mut coords: Vec<(f32, bool)> = (0..layers)
            .rev()
            .map(|k| (lo - (k as f32 + 0.5) * spacing, true))
            .collect();
        coords.extend((0..n).map(|i| (lo + (i as f32 + 0.5) * step, false)));
        if with_high_wall {
            coords.extend((0..layers).map(|k| (hi + (k as f32 + 0.5) * spacing, true)));
        }
        coords
    };
    let xs = axis(min.x, max.x, true);
    let ys = axis(min.y, max.y, !open_top);
    let zs = axis(min.z, max.z, true);
    let mut points = Vec::new();
    for &(z, wz) in &zs {
        for &(y, wy) in &ys {
            for &(x, wx) in &xs {
                if wx || wy || wz {
                    points.push(Vec3::new(x, y, z));
                }
            }
        }
    }
    Ok(points)
}

/// Wall particles filling the solid box `[min, max]` (an obstacle inside a tank).
pub fn box_obstacle(min: Vec3, max: Vec3, spacing: f32) -> Result<Vec<Vec3>, FluidError> {
    block(min, max, spacing)
}

/// Particle mass that makes the SPH density of a particle inside a lattice of the params'
/// spacing equal the rest density: `m = ρ0 / Σ_j W(x_0 − x_j)` over the lattice, self
/// included. (Plain `ρ0 d³` would start the fluid a few per cent off its rest density.)
pub fn lattice_mass(params: &FluidParams) -> Result<f32, FluidError> {
    params.validate()?;
    let d = params.particle_spacing;
    let poly6 = Poly6::new(params.support_radius)?;
    let reach = (params.support_radius / d).ceil() as i32;
    let mut sum = 0.0f64;
    for z in -reach..=reach {
        for y in -reach..=reach {
            for x in -reach..=reach {
                let r = Vec3::new(x as f32, y as f32, z as f32) * d;
                sum += f64::from(poly6.value(r));
            }
        }
    }
    Ok((f64::from(params.rest_density) / sum) as f32)
}

/// Compresses a column of fluid particles resting on a floor at `floor_y` with its free surface
/// at `surface_y` (m) to the hydrostatic density profile of the state equation,
/// `ρ(y) ≈ ρ0 (1 + g (H − y)/c²)` with `g = |gravity|` along −y: each height is lowered by
/// `g (H y − y²/2)/c²` (heights from the floor, first order in `gH/c²`). Starting from this
/// state instead of the uniform lattice avoids the column's undamped acoustic bounce.
pub fn compress_hydrostatically(
    positions: &mut [Vec3],
    params: &FluidParams,
    floor_y: f32,
    surface_y: f32,
) -> Result<(), FluidError> {
    params.validate()?;
    let g = f64::from(params.gravity_vector().length());
    let c2 = f64::from(params.sound_speed).powi(2);
    let depth = f64::from(surface_y - floor_y);
    for p in positions.iter_mut() {
        let y = (f64::from(p.y - floor_y)).clamp(0.0, depth);
        p.y -= (g * (depth * y - 0.5 * y * y) / c2) as f32;
    }
    Ok(())
}
