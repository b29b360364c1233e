//! `[[obstacles]]`: static solids, boxes or closed meshes, sampled into wall particles like
//! the tank, and the water they take the place of.

use crate::error::SceneError;
use crate::mesh::TriangleMesh;
use crate::mesh_fill::loaded_mesh;
use crate::model::Scene;
use crate::points::PointGrid;
use glam::Vec3;
use rayon::prelude::*;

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

/// An obstacle's solid: a box, or a closed mesh placed in the scene.
pub(crate) enum Solid {
    /// `[min, max]` (m).
    Box(Vec3, Vec3),
    /// The mesh, scaled and moved.
    Mesh(TriangleMesh),
}

/// Each obstacle's solid; a mesh must have been loaded into [`Scene::meshes`] and be closed.
pub(crate) fn solids(scene: &Scene) -> Result<Vec<Solid>, SceneError> {
    let mut all = Vec::with_capacity(scene.obstacles.len());
    for (k, o) in scene.obstacles.iter().enumerate() {
        let solid = match (&o.bounds, &o.mesh) {
            (Some(b), None) => Solid::Box(Vec3::from_array(b.min), Vec3::from_array(b.max)),
            (None, Some(path)) => {
                let mesh = loaded_mesh(scene, path, &format!("obstacles.{k}.mesh"), true)?;
                Solid::Mesh(mesh.transformed(o.scale, Vec3::from_array(o.translation)))
            }
            _ => {
                return Err(SceneError::InvalidValue {
                    key: format!("obstacles.{k}"),
                    value: format!("{:?}", o.name),
                    rule: "needs exactly one of box = { min, max } and mesh = \"FILE\"".into(),
                })
            }
        };
        all.push(solid);
    }
    Ok(all)
}

/// A mesh's particles: a lattice of spacing `d` from the corner of its bounding box, the
/// points inside the surface within `layers` spacings of it.
fn mesh_shell(mesh: &TriangleMesh, d: f32, layers: usize) -> Vec<Vec3> {
    let (lo, hi) = mesh.bounds();
    let counts = ((hi - lo) / d).ceil().max(Vec3::ONE);
    let [nx, ny, nz] = [counts.x as usize, counts.y as usize, counts.z as usize];
    let thickness = layers as f32 * d;
    let points: Vec<Vec3> = (0..nx * ny * nz)
        .map(|k| {
            let (x, y, z) = (k % nx, (k / nx) % ny, k / (nx * ny));
            lo + (Vec3::new(x as f32, y as f32, z as f32) + 0.5) * d
        })
        .collect();
    points
        .into_par_iter()
        .filter(|p| mesh.contains(*p) && mesh.distance(*p) <= thickness)
        .collect()
}

/// Every obstacle's wall particles, cut to the inside of the tank (the tank's own walls stand
/// beyond it) and without the particles of a later obstacle that fall within half a spacing of
/// an earlier one's (where two obstacles overlap).
pub(crate) fn obstacle_walls(
    scene: &Scene,
    solids: &[Solid],
) -> Result<Vec<ObstacleWalls>, SceneError> {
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
    let mut all = Vec::with_capacity(solids.len());
    for (k, (obstacle, solid)) in scene.obstacles.iter().zip(solids).enumerate() {
        let shell = match solid {
            Solid::Box(min, max) => box_shell(*min, *max, d, layers),
            Solid::Mesh(mesh) => mesh_shell(mesh, d, layers),
        };
        let earlier = PointGrid::new(&placed, 0.5 * d);
        let positions: Vec<Vec3> = shell
            .into_iter()
            .filter(|p| in_tank(p) && earlier.nearest(*p).is_none())
            .collect();
        if positions.is_empty() {
            let key = if obstacle.mesh.is_some() {
                "mesh"
            } else {
                "box"
            };
            return Err(SceneError::InvalidValue {
                key: format!("obstacles.{k}.{key}"),
                value: format!("{:?}", obstacle.name),
                rule: "leaves no wall particle inside the tank (it lies outside it or inside another obstacle, or is thinner than the fluid's spacing)".into(),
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
pub(crate) fn in_obstacle(solids: &[Solid], d: f32, p: Vec3) -> bool {
    let reach = 0.49 * d;
    solids.iter().any(|solid| match solid {
        Solid::Box(min, max) => {
            p.cmpgt(*min - Vec3::splat(reach)).all() && p.cmplt(*max + Vec3::splat(reach)).all()
        }
        Solid::Mesh(mesh) => {
            let (lo, hi) = mesh.bounds();
            let near =
                p.cmpgt(lo - Vec3::splat(reach)).all() && p.cmplt(hi + Vec3::splat(reach)).all();
            near && (mesh.contains(p) || mesh.distance(p) < reach)
        }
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
