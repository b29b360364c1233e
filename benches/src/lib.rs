//! Shared set-up for the springsph criterion benchmarks (`cargo bench -p springsph-benches`).
//!
//! The benches live in `benches/benches/`:
//! - `kernels`: per evaluation, scalar and slice forms;
//! - `neighbors`: grid build + query at 10k, 100k and 1M particles, with and without the
//!   spring-aware pair filter;
//! - `softbody`: the spring + damper force pass and one linearly implicit body step;
//! - `coupling`: the coupling layer's overhead on a fluid-only scene, and a coupled step;
//! - `step`: one whole coupled step at 10k, 100k and 500k fluid particles;
//! - `fluid_passes`: WCSPH's density and force passes over stored lists against passes
//!   straight from cell ranges.
//!
//! Results are recorded in `docs/performance.md`.

use glam::Vec3;

/// A jittered cubic lattice of `side³` points with spacing `spacing` (m), jitter ±10 % of the
/// spacing from a fixed-seed generator, so every run benchmarks the same cloud.
pub fn jittered_lattice(side: usize, spacing: f32) -> Vec<Vec3> {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut jitter = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        ((state >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 0.2 * spacing
    };
    let mut points = Vec::with_capacity(side * side * side);
    for z in 0..side {
        for y in 0..side {
            for x in 0..side {
                let base = Vec3::new(x as f32, y as f32, z as f32) * spacing;
                points.push(base + Vec3::new(jitter(), jitter(), jitter()));
            }
        }
    }
    points
}

/// Lattice pairs closer than `connection_radius` (m) at rest: the springs a mass-spring body
/// of this lattice would have, as `(i, j)` with `i < j`.
pub fn lattice_springs(
    points: &[Vec3],
    side: usize,
    spacing: f32,
    connection_radius: f32,
) -> Vec<(u32, u32)> {
    let reach = (connection_radius / spacing).ceil() as i64;
    let r2 = connection_radius * connection_radius;
    let side = side as i64;
    let index = |x: i64, y: i64, z: i64| (x + side * (y + side * z)) as usize;
    let mut pairs = Vec::new();
    for z in 0..side {
        for y in 0..side {
            for x in 0..side {
                let i = index(x, y, z);
                for dz in -reach..=reach {
                    for dy in -reach..=reach {
                        for dx in -reach..=reach {
                            let (u, v, w) = (x + dx, y + dy, z + dz);
                            if u < 0 || v < 0 || w < 0 || u >= side || v >= side || w >= side {
                                continue;
                            }
                            let j = index(u, v, w);
                            if j > i && (points[i] - points[j]).length_squared() < r2 {
                                pairs.push((i as u32, j as u32));
                            }
                        }
                    }
                }
            }
        }
    }
    pairs
}
