//! `falling-box`: an elastic box (the scene's first body) that falls into water and floats: how much of it is under
//! the free surface (Archimedes), where that surface is, and when the box came to rest; and
//! fluid that got inside a solid body.

use super::metric::{FrameRow, Metric, MetricsTable};
use crate::points::PointGrid;
use crate::simulation::Simulation;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A settled body stays within this many body spacings of its final centroid height.
const SETTLE_BAND: f32 = 0.2;

/// Flotation of the body (its state is the run's metrics table).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FallingBoxMetrics;

/// Where the body floats (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FallingBoxReport {
    /// Share of the body's volume below the free surface (each body particle a cube of side
    /// l0); `None` when the free surface cannot be measured.
    pub submerged_fraction: Option<f64>,
    /// Height of the free surface by mass, see [`free_surface_height`] (m).
    pub free_surface_height_m: Option<f32>,
    /// Lowest body particle minus l0/2 above the floor (m).
    pub floor_gap_m: f32,
    /// The first output time after which the body's centroid height stays within 0.2 l0 of
    /// its final value; `None` if it never does (s).
    pub settle_time_s: Option<f64>,
    /// The body's centroid height at the last output frame (m).
    pub body_centroid_y_m: Option<f64>,
}

impl Metric for FallingBoxMetrics {
    type Report = FallingBoxReport;

    fn at_frame(&mut self, _sim: &Simulation, _time: f64, _row: &mut FrameRow) {}

    fn report(&self, sim: &Simulation, table: &MetricsTable) -> FallingBoxReport {
        let s = sim.setup();
        let positions = sim
            .bodies()
            .first()
            .map_or(&[][..], |b| b.state().positions());
        let surface = free_surface_of(sim);
        let lowest = positions.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
        let heights: Vec<(f64, f64)> =
            match (table.column("time_s"), table.column("body_centroid_y_m")) {
                (Some(t), Some(y)) => t.into_iter().zip(y).collect(),
                _ => Vec::new(),
            };
        FallingBoxReport {
            submerged_fraction: surface
                .map(|h| submerged_fraction(positions, h, s.body_spacings[0])),
            free_surface_height_m: surface,
            floor_gap_m: lowest - 0.5 * s.body_spacings[0] - s.tank_min.y,
            settle_time_s: settle_time(&heights, f64::from(SETTLE_BAND * s.body_spacings[0])),
            body_centroid_y_m: heights.last().map(|(_, y)| *y),
        }
    }
}

/// The free surface away from the body now, see [`free_surface_height`].
pub fn free_surface_of(sim: &Simulation) -> Option<f32> {
    let s = sim.setup();
    free_surface_height(
        sim.fluid().state().positions(),
        sim.bodies()
            .first()
            .map_or(&[][..], |b| b.state().positions()),
        (s.tank_min, s.tank_max),
        s.fluid_particle_volume,
        s.support_radius,
    )
}

/// Fluid particles inside a solid lattice body: those whose nearest body particle (within
/// `2 l0`) is an interior one, i.e. that have passed the surface layer, however the box has
/// deformed.
pub fn inside_solid(fluid: &[Vec3], body: &[Vec3], interior: &[bool], l0: f32) -> usize {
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
pub fn free_surface_height(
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
pub fn submerged_fraction(body: &[Vec3], surface: f32, l0: f32) -> f64 {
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
pub fn settle_time(samples: &[(f64, f64)], band: f64) -> Option<f64> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::build::box_interior;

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
}
