//! `[[obstacles]]`: static solids sampled into wall particles like the tank, and the water
//! they take the place of.

use crate::error::SceneError;
use crate::model::{ObstacleSettings, Scene};
use crate::points::PointGrid;
use glam::Vec3;

/// One obstacle's wall particles and their friction factor.
pub(crate) struct ObstacleWalls {
    /// Positions (m).
    pub positions: Vec<Vec3>,
    /// Multiplier of the boundary viscosity, one per particle.
    pub friction: Vec<f32>,
}

/// A box obstacle's particles: along each axis the span is split into whole cells of about the
/// fluid spacing `d` (as the tank's walls are), the particles at the cells' centres, and only
/// those within `layers` cells of a face are kept: a hollow shell whose outer particles sit
/// half a cell inside the faces, so the fluid's surface of contact is the box's own.
fn box_shell(min: Vec3, max: Vec3, d: f32, layers: usize) -> Vec<Vec3> {
    let axis = |lo: f32, hi: f32| {
        let n = (((hi - lo) / d).round() as usize).max(1);
        let step = (hi - lo) / n as f32;
        (n, step)
    };
    let [(nx, sx), (ny, sy), (nz, sz)] =
        [axis(min.x, max.x), axis(min.y, max.y), axis(min.z, max.z)];
    let near_face = |i: usize, n: usize| i < layers || i + layers >= n;
    let mut points = Vec::new();
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                if near_face(x, nx) || near_face(y, ny) || near_face(z, nz) {
                    points.push(Vec3::new(
                        min.x + (x as f32 + 0.5) * sx,
                        min.y + (y as f32 + 0.5) * sy,
                        min.z + (z as f32 + 0.5) * sz,
                    ));
                }
            }
        }
    }
    points
}

/// Every obstacle's wall particles, cut to the inside of the tank (the tank's own walls stand
/// beyond it) and without the particles of a later obstacle that fall within half a spacing of
/// an earlier one's (where two obstacles overlap).
pub(crate) fn obstacle_walls(scene: &Scene) -> Result<Vec<ObstacleWalls>, SceneError> {
    let d = scene.fluid.particle_spacing;
    let layers = scene.tank.wall_layers as usize;
    let (lo, hi) = (
        Vec3::from_array(scene.tank.min),
        Vec3::from_array(scene.tank.max),
    );
    let in_tank = |p: &Vec3| {
        p.x > lo.x
            && p.x < hi.x
            && p.z > lo.z
            && p.z < hi.z
            && p.y > lo.y
            && (scene.tank.open_top || p.y < hi.y)
    };
    let mut placed: Vec<Vec3> = Vec::new();
    let mut all = Vec::with_capacity(scene.obstacles.len());
    for (k, obstacle) in scene.obstacles.iter().enumerate() {
        let shell = box_shell(
            Vec3::from_array(obstacle.bounds.min),
            Vec3::from_array(obstacle.bounds.max),
            d,
            layers,
        );
        let earlier = PointGrid::new(&placed, 0.5 * d);
        let positions: Vec<Vec3> = shell
            .into_iter()
            .filter(|p| in_tank(p) && earlier.nearest(*p).is_none())
            .collect();
        if positions.is_empty() {
            return Err(SceneError::InvalidValue {
                key: format!("obstacles.{k}.box"),
                value: format!("{:?}..{:?}", obstacle.bounds.min, obstacle.bounds.max),
                rule: format!(
                    "`{}` leaves no wall particle inside the tank (it lies outside it or inside another obstacle)",
                    obstacle.name
                ),
            });
        }
        let friction = vec![obstacle.friction; positions.len()];
        placed.extend_from_slice(&positions);
        all.push(ObstacleWalls {
            positions,
            friction,
        });
    }
    Ok(all)
}

/// True where `p` is inside an obstacle or closer than half a fluid spacing `d` to its surface
/// (less a rounding margin: the water lattice touching a face keeps its particles there), the
/// room a fluid particle's own half spacing needs.
pub(crate) fn in_obstacle(obstacles: &[ObstacleSettings], d: f32, p: Vec3) -> bool {
    let reach = Vec3::splat(0.49 * d);
    obstacles.iter().any(|o| {
        let (min, max) = (
            Vec3::from_array(o.bounds.min) - reach,
            Vec3::from_array(o.bounds.max) + reach,
        );
        p.cmpgt(min).all() && p.cmplt(max).all()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_shell_fits_the_box_and_is_hollow() {
        let (min, max) = (Vec3::ZERO, Vec3::new(0.1, 0.1, 0.1));
        let shell = box_shell(min, max, 0.01, 2);
        // 10³ cells less the 6³ interior ones.
        assert_eq!(shell.len(), 1000 - 216);
        for p in &shell {
            assert!(p.cmpgt(min).all() && p.cmplt(max).all());
        }
        let lowest = shell.iter().map(|p| p.x).fold(f32::INFINITY, f32::min);
        assert!((lowest - 0.005).abs() < 1e-6);
        // A box thinner than its layers is filled.
        assert_eq!(
            box_shell(min, Vec3::new(0.1, 0.1, 0.03), 0.01, 2).len(),
            300
        );
    }
}
