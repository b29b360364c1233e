//! `membrane`: fluid that went through a sheet spanning the tank.

use glam::Vec3;
use std::collections::HashMap;

/// Fluid particles below the membrane: below the lowest body particle within a horizontal
/// distance of `3 l0` (or, with none that close, below the lowest body particle of all) by
/// more than half a body spacing.
pub fn below_membrane(fluid: &[Vec3], body: &[Vec3], l0: f32) -> usize {
    if body.is_empty() {
        return 0;
    }
    let cell = 3.0 * l0;
    let key = |p: &Vec3| ((p.x / cell).floor() as i64, (p.z / cell).floor() as i64);
    let mut bins: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (k, p) in body.iter().enumerate() {
        bins.entry(key(p)).or_default().push(k);
    }
    let lowest = body.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    fluid
        .iter()
        .filter(|p| {
            let (cx, cz) = key(p);
            let mut local = f32::INFINITY;
            for dx in -1..=1 {
                for dz in -1..=1 {
                    for &k in bins
                        .get(&(cx + dx, cz + dz))
                        .map_or(&[][..], |v| v.as_slice())
                    {
                        let q = body[k];
                        if (q.x - p.x).powi(2) + (q.z - p.z).powi(2) < cell * cell {
                            local = local.min(q.y);
                        }
                    }
                }
            }
            let surface = if local.is_finite() { local } else { lowest };
            p.y < surface - 0.5 * l0
        })
        .count()
}
