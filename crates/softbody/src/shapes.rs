//! Particle layouts for bodies, and masses from a specific gravity.

use crate::error::check_positive;
use crate::error::BodyError;
use glam::Vec3;

/// Density of water (kg/m³) that specific gravities refer to.
pub const WATER_DENSITY: f32 = 1000.0;

/// Mass of a body particle of spacing `l0` (m) and specific gravity `s`:
/// `m = s · ρ_water · l0³` (the particle stands for a cube of side `l0`).
pub fn particle_mass(specific_gravity: f32, spacing: f32) -> Result<f32, BodyError> {
    check_positive("specific_gravity", specific_gravity)?;
    check_positive("spacing", spacing)?;
    Ok(specific_gravity * WATER_DENSITY * spacing * spacing * spacing)
}

fn check_counts(counts: &[usize]) -> Result<usize, BodyError> {
    let total = counts.iter().try_fold(1usize, |a, &c| a.checked_mul(c));
    match total {
        Some(t) if t > 0 && t <= u32::MAX as usize => Ok(t),
        _ => Err(BodyError::InvalidParameter {
            name: "particle counts",
            value: counts.iter().map(|&c| c as f64).product(),
            rule: "each count must be >= 1 and the product at most 2^32",
        }),
    }
}

/// A box lattice of `nx × ny × nz` particles of spacing `l0` from corner `min` (x fastest).
pub fn box_lattice(
    min: Vec3,
    nx: usize,
    ny: usize,
    nz: usize,
    spacing: f32,
) -> Result<Vec<Vec3>, BodyError> {
    check_positive("spacing", spacing)?;
    let total = check_counts(&[nx, ny, nz])?;
    let mut points = Vec::with_capacity(total);
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                points.push(min + Vec3::new(x as f32, y as f32, z as f32) * spacing);
            }
        }
    }
    Ok(points)
}

/// A horizontal sheet (membrane) of `nx × nz` particles in the x–z plane and `layers` layers
/// along +y, spacing `l0`, from corner `min`. Index = `x + nx · (z + nz · layer)`.
pub fn sheet(
    min: Vec3,
    nx: usize,
    nz: usize,
    layers: usize,
    spacing: f32,
) -> Result<Vec<Vec3>, BodyError> {
    check_positive("spacing", spacing)?;
    let total = check_counts(&[nx, nz, layers])?;
    let mut points = Vec::with_capacity(total);
    for layer in 0..layers {
        for z in 0..nz {
            for x in 0..nx {
                points.push(min + Vec3::new(x as f32, layer as f32, z as f32) * spacing);
            }
        }
    }
    Ok(points)
}

/// A hemispherical shell (a jellyfish bell) of radius `radius` around `centre`, dome up (+y),
/// rim at the centre's height: rings of constant polar angle `θ_k = k l0/R` from the apex
/// down to the equator, each with `round(2π R sin θ_k / l0)` particles (one at the apex), so
/// neighbours are about `l0` apart along and across rings.
pub fn hemisphere(centre: Vec3, radius: f32, spacing: f32) -> Result<Vec<Vec3>, BodyError> {
    check_positive("radius", radius)?;
    check_positive("spacing", spacing)?;
    if spacing > radius {
        return Err(BodyError::InvalidParameter {
            name: "spacing",
            value: f64::from(spacing),
            rule: "must not exceed the radius",
        });
    }
    let r = f64::from(radius);
    let l0 = f64::from(spacing);
    let rings = ((std::f64::consts::FRAC_PI_2 * r / l0).round() as usize).max(1);
    let dtheta = std::f64::consts::FRAC_PI_2 / rings as f64;
    let mut points = vec![centre + Vec3::new(0.0, radius, 0.0)];
    for k in 1..=rings {
        let theta = k as f64 * dtheta;
        let ring_radius = r * theta.sin();
        let count = ((std::f64::consts::TAU * ring_radius / l0).round() as usize).max(3);
        // Alternate rings are rotated by half a step, like a close packing.
        let phase = if k % 2 == 0 { 0.5 } else { 0.0 };
        for m in 0..count {
            let phi = std::f64::consts::TAU * (m as f64 + phase) / count as f64;
            let offset = Vec3::new(
                (ring_radius * phi.cos()) as f32,
                (r * theta.cos()) as f32,
                (ring_radius * phi.sin()) as f32,
            );
            points.push(centre + offset);
        }
    }
    Ok(points)
}
