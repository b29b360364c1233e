//! What the scenes with a body measure of it, and the bell's pulse.
//!
//! Each scene kind says what "penetrated" means for its body (see the crate docs):
//! below the membrane, inside the box, through the bell.

use crate::PulseSettings;
use glam::Vec3;
use std::collections::{BTreeSet, HashMap};

/// A hash grid over a few thousand points for nearest-point queries.
pub(crate) struct PointGrid<'a> {
    points: &'a [Vec3],
    cell: f32,
    bins: HashMap<(i32, i32, i32), Vec<u32>>,
}

impl<'a> PointGrid<'a> {
    /// Bins `points` in cubes of side `cell`, the largest distance `nearest` looks.
    pub(crate) fn new(points: &'a [Vec3], cell: f32) -> Self {
        let mut bins: HashMap<(i32, i32, i32), Vec<u32>> = HashMap::new();
        for (k, p) in points.iter().enumerate() {
            bins.entry(Self::key(*p, cell)).or_default().push(k as u32);
        }
        Self { points, cell, bins }
    }

    fn key(p: Vec3, cell: f32) -> (i32, i32, i32) {
        let c = (p / cell).floor();
        (c.x as i32, c.y as i32, c.z as i32)
    }

    /// The nearest point within `cell` of `p` (ties: the lower index), with its distance.
    pub(crate) fn nearest(&self, p: Vec3) -> Option<(usize, f32)> {
        let (cx, cy, cz) = Self::key(p, self.cell);
        let mut best: Option<(usize, f32)> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(bin) = self.bins.get(&(cx + dx, cy + dy, cz + dz)) else {
                        continue;
                    };
                    for &k in bin {
                        let k = k as usize;
                        let r2 = (self.points[k] - p).length_squared();
                        let better = match best {
                            None => true,
                            Some((b, d2)) => r2 < d2 || (r2 == d2 && k < b),
                        };
                        if r2 <= self.cell * self.cell && better {
                            best = Some((k, r2));
                        }
                    }
                }
            }
        }
        best.map(|(k, r2)| (k, r2.sqrt()))
    }
}

/// Removes the fluid particles closer than `clearance` to a body particle (the water a body
/// placed in it displaces).
pub(crate) fn carve(fluid: &mut Vec<Vec3>, body: &[Vec3], clearance: f32) {
    let grid = PointGrid::new(body, clearance);
    fluid.retain(|p| grid.nearest(*p).is_none());
}

/// Fluid particles below the membrane: below the lowest body particle within a horizontal
/// distance of `3 l0` (or, with none that close, below the lowest body particle of all) by
/// more than half a body spacing.
pub(crate) fn below_membrane(fluid: &[Vec3], body: &[Vec3], l0: f32) -> usize {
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

/// Which particles of a `counts` box lattice (x fastest) are interior (on no face).
pub(crate) fn box_interior(counts: [usize; 3]) -> Vec<bool> {
    let [nx, ny, nz] = counts;
    let mut interior = Vec::with_capacity(nx * ny * nz);
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let inner = |i: usize, n: usize| i > 0 && i + 1 < n;
                interior.push(inner(x, nx) && inner(y, ny) && inner(z, nz));
            }
        }
    }
    interior
}

/// Fluid particles inside a solid lattice body: those whose nearest body particle (within
/// `2 l0`) is an interior one, i.e. that have passed the surface layer, however the box has
/// deformed.
pub(crate) fn inside_solid(fluid: &[Vec3], body: &[Vec3], interior: &[bool], l0: f32) -> usize {
    let grid = PointGrid::new(body, 2.0 * l0);
    fluid
        .iter()
        .filter(|p| grid.nearest(**p).is_some_and(|(k, _)| interior[k]))
        .count()
}

/// Height (m) of the free surface away from the body, by mass: the depth that the fluid
/// particles whose centres lie farther than `margin` (horizontally) from the body's bounding
/// box and from the tank's side walls would fill at rest density (`particle_volume` = m/ρ0
/// each) over that region's area, above the tank floor.
///
/// Why not the top particles: SPH particles at a free surface lack neighbours above, read a
/// low density, and settle into the layer below until they read the rest density, so the top
/// layer sits up to half a spacing lower than the water's mass reaches, while the pressure
/// below — what buoys a body — follows the mass above it.
pub(crate) fn free_surface_height(
    fluid: &[Vec3],
    body: &[Vec3],
    (tank_min, tank_max): (Vec3, Vec3),
    particle_volume: f32,
    margin: f32,
) -> Option<f32> {
    let (lo, hi) = body.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    // The region: inside the tank by `margin`, outside the body's box grown by `margin`.
    let (region_lo, region_hi) = (tank_min + margin, tank_max - margin);
    let (hole_lo, hole_hi) = ((lo - margin).max(region_lo), (hi + margin).min(region_hi));
    let extent = |a: f32, b: f32| (b - a).max(0.0);
    let area = extent(region_lo.x, region_hi.x) * extent(region_lo.z, region_hi.z)
        - extent(hole_lo.x, hole_hi.x) * extent(hole_lo.z, hole_hi.z);
    if area <= 0.0 || body.is_empty() {
        return None;
    }
    let inside = |p: &Vec3, a: Vec3, b: Vec3| p.x > a.x && p.x < b.x && p.z > a.z && p.z < b.z;
    let count = fluid
        .iter()
        .filter(|p| inside(p, region_lo, region_hi) && !inside(p, hole_lo, hole_hi))
        .count();
    Some(tank_min.y + count as f32 * particle_volume / area)
}

/// Share of the body's volume below height `surface`: each particle stands for a cube of side
/// `l0` centred on it, so tilting and deformation are followed.
pub(crate) fn submerged_fraction(body: &[Vec3], surface: f32, l0: f32) -> f64 {
    if body.is_empty() {
        return 0.0;
    }
    let below: f64 = body
        .iter()
        .map(|p| f64::from(((surface - (p.y - 0.5 * l0)) / l0).clamp(0.0, 1.0)))
        .sum();
    below / body.len() as f64
}

/// The earliest sample time after which `values` stay within `band` of their last value, or
/// `None` when even the second-to-last sample is outside it (not settled).
pub(crate) fn settle_time(samples: &[(f64, f64)], band: f64) -> Option<f64> {
    let &(_, last) = samples.last()?;
    let mut settled = samples.last()?.0;
    for &(t, v) in samples.iter().rev() {
        if (v - last).abs() > band {
            break;
        }
        settled = t;
    }
    let second_last = samples.len().checked_sub(2).map(|k| samples[k].0);
    match second_last {
        Some(t) if settled <= t => Some(settled),
        _ => None,
    }
}

/// Mean of `points`, in f64.
pub(crate) fn centroid(points: &[Vec3]) -> glam::DVec3 {
    let sum = points
        .iter()
        .fold(glam::DVec3::ZERO, |a, p| a + p.as_dvec3());
    sum / points.len().max(1) as f64
}

/// The bell's ring muscles: which springs shorten, and by how much, over a pulse.
#[derive(Debug, Clone)]
pub(crate) struct Pulse {
    settings: PulseSettings,
    base_rest_lengths: Vec<f32>,
    /// `a² ρ/R` per spring: circumferential alignment squared, times the midpoint's distance
    /// from the axis over the radius (the margin contracts most, the apex not at all).
    weights: Vec<f32>,
}

impl Pulse {
    /// For springs `(first, second)` over rest positions of a bell about `centre`
    /// (axis +y) of radius `radius`.
    pub(crate) fn new(
        settings: PulseSettings,
        positions: &[Vec3],
        first: &[u32],
        second: &[u32],
        rest_lengths: &[f32],
        centre: Vec3,
        radius: f32,
    ) -> Self {
        let weights = first
            .iter()
            .zip(second)
            .map(|(&i, &j)| {
                let (a, b) = (positions[i as usize], positions[j as usize]);
                let mid = 0.5 * (a + b) - centre;
                let around = Vec3::new(mid.z, 0.0, -mid.x);
                let along = (b - a).normalize_or_zero();
                let horizontal = around.length();
                if horizontal <= f32::EPSILON * radius {
                    return 0.0;
                }
                let cosine = along.dot(around / horizontal);
                cosine * cosine * (horizontal / radius).min(1.0)
            })
            .collect();
        Self {
            settings,
            base_rest_lengths: rest_lengths.to_vec(),
            weights,
        }
    }

    /// The activation `w(t)` in [0, 1].
    pub(crate) fn activation(&self, time: f64) -> f64 {
        let s = &self.settings;
        let phase = (time / s.period).rem_euclid(1.0);
        let f = s.contract_fraction;
        if phase < f {
            0.5 * (1.0 - (std::f64::consts::PI * phase / f).cos())
        } else {
            0.5 * (1.0 + (std::f64::consts::PI * (phase - f) / (1.0 - f)).cos())
        }
    }

    /// Writes the rest lengths of time `time` into `rest_lengths`.
    pub(crate) fn apply(&self, time: f64, rest_lengths: &mut [f32]) {
        let w = self.activation(time) as f32 * self.settings.contraction;
        for ((r, &base), &weight) in rest_lengths
            .iter_mut()
            .zip(&self.base_rest_lengths)
            .zip(&self.weights)
        {
            *r = base * (1.0 - w * weight);
        }
    }

    /// Completed pulses by time `time`.
    pub(crate) fn completed(&self, time: f64) -> u64 {
        (time / self.settings.period + 1e-9).floor() as u64
    }

    /// The period (s).
    pub(crate) fn period(&self) -> f64 {
        self.settings.period
    }
}

/// Counts fluid particles that cross the bell's membrane (not around its rim).
///
/// A fluid particle near the bell (within `near` of a body particle) has a side: the sign of
/// its offset from the nearest body particle along that particle's outward normal (from the
/// bell's centre, which moves with the body). A crossing is a change of side between two
/// consecutive checks at which the particle was near the bell both times and its nearest body
/// particle was not on the rim (the lowest `2 l0` of the bell at rest, where water flows
/// round the edge legitimately). Particles that leave the bell's neighbourhood forget their
/// side.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct BellCrossings {
    near: f32,
    rim: Vec<bool>,
    /// Offset from the body's centroid to the bell's centre.
    centre_offset: Vec3,
    /// Side per fluid id: −1 inside, +1 outside, 0 unknown.
    side: Vec<i8>,
    crossed: BTreeSet<u32>,
}

impl BellCrossings {
    pub(crate) fn new(
        body_rest: &[Vec3],
        centre: Vec3,
        l0: f32,
        near: f32,
        fluid_count: usize,
    ) -> Self {
        let rim = body_rest
            .iter()
            .map(|p| p.y - centre.y < 2.0 * l0)
            .collect();
        let offset = centre - centroid(body_rest).as_vec3();
        Self {
            near,
            rim,
            centre_offset: offset,
            side: vec![0; fluid_count],
            crossed: BTreeSet::new(),
        }
    }

    /// Checks the fluid (`positions` with particle `ids`) against the body now.
    pub(crate) fn update(&mut self, positions: &[Vec3], ids: &[u32], body: &[Vec3]) {
        let centre = centroid(body).as_vec3() + self.centre_offset;
        let grid = PointGrid::new(body, self.near);
        for (p, &id) in positions.iter().zip(ids) {
            let Some(slot) = self.side.get_mut(id as usize) else {
                continue;
            };
            let side = match grid.nearest(*p) {
                Some((k, _)) if !self.rim[k] => {
                    let normal = (body[k] - centre).normalize_or_zero();
                    if (*p - body[k]).dot(normal) >= 0.0 {
                        1
                    } else {
                        -1
                    }
                }
                _ => 0,
            };
            if side != 0 && *slot != 0 && side != *slot {
                self.crossed.insert(id);
            }
            *slot = side;
        }
    }

    /// Distinct fluid particles that have crossed so far.
    pub(crate) fn crossed(&self) -> usize {
        self.crossed.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settle_time_finds_the_last_entry_into_the_band() {
        let s: Vec<(f64, f64)> = [5.0, 3.0, 1.2, 0.9, 1.05, 1.0, 1.0]
            .iter()
            .enumerate()
            .map(|(k, &v)| (k as f64, v))
            .collect();
        assert_eq!(settle_time(&s, 0.25), Some(2.0));
        assert_eq!(settle_time(&s, 0.01), Some(5.0));
        assert_eq!(settle_time(&[(0.0, 1.0), (1.0, 2.0)], 0.1), None);
    }

    #[test]
    fn submerged_fraction_of_a_column_of_cubes() {
        let l0 = 0.01;
        let body: Vec<Vec3> = (0..10)
            .map(|k| Vec3::new(0.0, (k as f32 + 0.5) * l0, 0.0))
            .collect();
        assert!((submerged_fraction(&body, 0.07, l0) - 0.7).abs() < 1e-6);
        assert_eq!(submerged_fraction(&body, 1.0, l0), 1.0);
        assert_eq!(submerged_fraction(&body, -1.0, l0), 0.0);
    }

    #[test]
    fn fluid_inside_a_box_is_found_and_outside_is_not() {
        let l0 = 0.01;
        let counts = [4, 4, 4];
        let body = springsph_softbody::shapes::box_lattice(Vec3::ZERO, 4, 4, 4, l0).unwrap();
        let interior = box_interior(counts);
        assert_eq!(interior.iter().filter(|&&i| i).count(), 8);
        let fluid = [
            Vec3::splat(1.5 * l0),                   // the middle
            Vec3::new(1.5 * l0, 1.5 * l0, -l0),      // outside a face
            Vec3::new(1.5 * l0, 1.5 * l0, 0.2 * l0), // within the surface layer
        ];
        assert_eq!(inside_solid(&fluid, &body, &interior, l0), 1);
    }

    #[test]
    fn pulse_contracts_quickly_and_relaxes_slowly() {
        let settings = PulseSettings {
            period: 1.0,
            contraction: 0.2,
            contract_fraction: 0.25,
        };
        let points = [Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0)];
        let pulse = Pulse::new(
            settings,
            &points,
            &[0],
            &[1],
            &[2f32.sqrt()],
            Vec3::ZERO,
            1.0,
        );
        assert_eq!(pulse.activation(0.0), 0.0);
        assert!((pulse.activation(0.25) - 1.0).abs() < 1e-12);
        assert!((pulse.activation(0.625) - 0.5).abs() < 1e-12);
        let mut rest = [0.0f32];
        pulse.apply(0.25, &mut rest);
        // The chord from (1,0,0) to (0,0,1) is circumferential (a = 1) at ρ/R = 1/√2.
        let expected = 2f32.sqrt() * (1.0 - 0.2 * std::f32::consts::FRAC_1_SQRT_2);
        assert!((rest[0] - expected).abs() < 1e-6, "{}", rest[0]);
        assert_eq!(pulse.completed(2.5), 2);
    }

    #[test]
    fn a_particle_pushed_through_the_bell_is_counted_once() {
        let l0 = 0.005;
        let body = springsph_softbody::shapes::hemisphere(Vec3::ZERO, 0.04, l0).unwrap();
        let mut crossings = BellCrossings::new(&body, Vec3::ZERO, l0, 0.02, 2);
        let ids = [0u32, 1];
        // Particle 0 goes from inside to outside through the dome; 1 stays inside.
        for r in [0.035f32, 0.038, 0.042, 0.045] {
            let fluid = [Vec3::new(0.0, r, 0.0), Vec3::new(0.0, 0.02, 0.0)];
            crossings.update(&fluid, &ids, &body);
        }
        assert_eq!(crossings.crossed(), 1);
    }
}
