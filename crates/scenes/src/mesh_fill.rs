//! Bodies from meshes: a closed mesh filled with the body's cubic lattice, or any mesh's
//! surface sampled into a sheet of particles about one spacing apart; and the lookup of the
//! meshes obstacles and bodies name in the scene.

use crate::error::SceneError;
use crate::mesh::TriangleMesh;
use crate::model::Scene;
use crate::points::PointGrid;
use glam::Vec3;
use rayon::prelude::*;

/// A solid body's particles: the points of a cubic lattice of spacing `l0` centred in the
/// mesh's bounding box that lie inside the surface (the generalised winding number above
/// one half, [`TriangleMesh::contains`]), each standing for the cube of side `l0` around it,
/// so their count times `l0³` approximates the mesh's volume. Returned with which of them are
/// interior (all six lattice neighbours inside too), x fastest, then y, then z.
pub(crate) fn solid_lattice(mesh: &TriangleMesh, l0: f32) -> (Vec<Vec3>, Vec<bool>) {
    let (lo, hi) = mesh.bounds();
    let size = hi - lo;
    let count = |extent: f32| ((extent / l0).round() as usize).max(1);
    let [nx, ny, nz] = [count(size.x), count(size.y), count(size.z)];
    // The lattice's span, (n − 1) l0, centred on the box's centre along each axis.
    let span = Vec3::new((nx - 1) as f32, (ny - 1) as f32, (nz - 1) as f32) * l0;
    let start = 0.5 * (lo + hi) - 0.5 * span;
    let at = |x: usize, y: usize, z: usize| start + Vec3::new(x as f32, y as f32, z as f32) * l0;
    let inside: Vec<bool> = (0..nx * ny * nz)
        .into_par_iter()
        .map(|k| mesh.contains(at(k % nx, (k / nx) % ny, k / (nx * ny))))
        .collect();
    let filled = |x: isize, y: isize, z: isize| {
        let within = |i: isize, n: usize| i >= 0 && (i as usize) < n;
        within(x, nx)
            && within(y, ny)
            && within(z, nz)
            && inside[x as usize + nx * (y as usize + ny * z as usize)]
    };
    let (mut points, mut interior) = (Vec::new(), Vec::new());
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                if !inside[x + nx * (y + ny * z)] {
                    continue;
                }
                let (i, j, k) = (x as isize, y as isize, z as isize);
                let neighbours = [
                    (i - 1, j, k),
                    (i + 1, j, k),
                    (i, j - 1, k),
                    (i, j + 1, k),
                    (i, j, k - 1),
                    (i, j, k + 1),
                ];
                points.push(at(x, y, z));
                interior.push(neighbours.iter().all(|&(a, b, c)| filled(a, b, c)));
            }
        }
    }
    (points, interior)
}

/// A shell body's particles: the mesh's surface sampled so that no two particles are closer
/// than `l0` and every point of the surface is within about `l0` of one (a maximal Poisson-disk
/// sampling). Candidates are laid on each triangle on a barycentric grid of about `l0/4` and
/// accepted greedily in the mesh's triangle order, so the same mesh gives the same particles.
pub(crate) fn surface_samples(mesh: &TriangleMesh, l0: f32) -> Vec<Vec3> {
    let vertices = mesh.vertices();
    let step = 0.25 * l0;
    let mut accepted = PointGrid::empty(l0);
    let mut try_accept = |p: Vec3| match accepted.nearest(p) {
        Some((_, distance)) if distance < l0 => {}
        _ => accepted.push(p),
    };
    // The vertices first, so corners and edges are sampled where they are.
    for t in mesh.triangles() {
        for &i in t {
            try_accept(vertices[i as usize]);
        }
    }
    for t in mesh.triangles() {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        let longest = (b - a).length().max((c - b).length()).max((a - c).length());
        let n = ((longest / step).ceil() as usize).max(1);
        for i in 0..=n {
            for j in 0..=n - i {
                let (u, v) = (i as f32 / n as f32, j as f32 / n as f32);
                try_accept(a + (b - a) * u + (c - a) * v);
            }
        }
    }
    accepted.into_points()
}

/// The mesh `path` of scene key `key` from [`Scene::meshes`], closed where `closed` asks.
pub(crate) fn loaded_mesh<'a>(
    scene: &'a Scene,
    path: &str,
    key: &str,
    closed: bool,
) -> Result<&'a TriangleMesh, SceneError> {
    let Some(mesh) = scene.meshes.get(path) else {
        return Err(SceneError::InvalidValue {
            key: key.into(),
            value: format!("{path:?}"),
            rule: "was not loaded: read it with springsph_io::load_meshes (or put it in Scene::meshes)".into(),
        });
    };
    let open = if closed { mesh.open_edges() } else { 0 };
    if open > 0 {
        return Err(SceneError::InvalidValue {
            key: key.into(),
            value: format!("{path:?}"),
            rule: format!(
                "is not a closed surface: {open} edges are not shared by exactly two triangles"
            ),
        });
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::unit_cube;

    #[test]
    fn a_filled_cube_has_its_lattice_and_its_interior() {
        let cube = unit_cube().transformed(0.1, Vec3::ZERO);
        let (points, interior) = solid_lattice(&cube, 0.01);
        // 10 cells a side, the particles at the cells' centres.
        assert_eq!(points.len(), 1000);
        assert_eq!(interior.iter().filter(|&&i| i).count(), 512);
        let lowest = points.iter().map(|p| p.x).fold(f32::INFINITY, f32::min);
        assert!((lowest - 0.005).abs() < 1e-6, "{lowest}");
    }

    #[test]
    fn a_sampled_cube_surface_is_about_one_spacing_apart_and_on_the_surface() {
        let cube = unit_cube().transformed(0.1, Vec3::ZERO);
        let l0 = 0.01;
        let samples = surface_samples(&cube, l0);
        for (k, p) in samples.iter().enumerate() {
            assert!(cube.distance(*p) < 1e-6, "{p}");
            let nearest = samples
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != k)
                .map(|(_, q)| q.distance(*p))
                .fold(f32::INFINITY, f32::min);
            // Maximal Poisson-disk sampling: neighbours at least l0 apart, and (with the
            // candidates l0/4 apart) never more than 2 l0 + l0/4 from the nearest one.
            assert!((l0 * 0.999..2.25 * l0).contains(&nearest), "{nearest}");
        }
        // The 0.06 m² surface holds between one particle per (2 l0)² and one per l0².
        let area = 6.0 * 0.1 * 0.1;
        let count = samples.len() as f32;
        assert!(
            count > area / (4.0 * l0 * l0) && count < area / (l0 * l0),
            "{count}"
        );
        assert_eq!(samples, surface_samples(&cube, l0));
    }
}
