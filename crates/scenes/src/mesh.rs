//! Triangle meshes for obstacles: closedness, the inside test and the distance to the surface.
//! Reading OBJ and STL files is `springsph-io`'s (`load_meshes`); a scene holds the meshes
//! it names in [`crate::Scene::meshes`].

use glam::{DVec3, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// A triangle mesh: vertex positions (m, before the scene's `scale` and `translation`) and
/// triangles as vertex indices.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TriangleMesh {
    vertices: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// A mesh of `vertices` and `triangles`; `Err` with what is wrong if it has no triangle,
    /// an index out of range or a vertex that is not finite.
    pub fn new(vertices: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Result<Self, String> {
        if triangles.is_empty() {
            return Err("has no triangle".into());
        }
        if let Some(t) = triangles
            .iter()
            .find(|t| t.iter().any(|&i| i as usize >= vertices.len()))
        {
            return Err(format!(
                "a triangle {t:?} names a vertex beyond its {} vertices",
                vertices.len()
            ));
        }
        if vertices.iter().any(|v| !v.is_finite()) {
            return Err("has a vertex that is not a finite number".into());
        }
        Ok(Self {
            vertices,
            triangles,
        })
    }

    /// The vertices (m).
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices
    }

    /// The triangles.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The mesh scaled by `scale` about the origin, then moved by `translation` (m).
    pub fn transformed(&self, scale: f32, translation: Vec3) -> Self {
        Self {
            vertices: self
                .vertices
                .iter()
                .map(|v| *v * scale + translation)
                .collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// The smallest box holding every vertex.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.vertices
            .iter()
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(*v), hi.max(*v))
            })
    }

    /// Edges used by other than exactly two triangles, after vertices at the same position are
    /// merged (an STL file repeats each vertex per triangle): 0 for a closed surface.
    pub fn open_edges(&self) -> usize {
        let mut id: HashMap<[u32; 3], u32> = HashMap::new();
        let welded: Vec<u32> = self
            .vertices
            .iter()
            .map(|v| {
                let key = v.to_array().map(f32::to_bits);
                let next = id.len() as u32;
                *id.entry(key).or_insert(next)
            })
            .collect();
        let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (welded[t[k] as usize], welded[t[(k + 1) % 3] as usize]);
                if a != b {
                    *uses.entry((a.min(b), a.max(b))).or_insert(0) += 1;
                }
            }
        }
        uses.values().filter(|&&n| n != 2).count()
    }

    /// The generalised winding number of the surface about `p` (Jacobson et al. 2013): the
    /// sum of the triangles' signed solid angles over 4π, 1 inside a closed outward-oriented
    /// surface, 0 outside, and close to those near a small gap or a few flipped triangles,
    /// which is what makes `> 1/2` a robust inside test. The orientation is taken from the
    /// mesh: a surface whose triangles all face inward gives −1 inside, so the test uses the
    /// absolute value.
    pub fn winding_number(&self, p: Vec3) -> f64 {
        let p = p.as_dvec3();
        let mut total = 0.0;
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.vertices[i as usize].as_dvec3() - p);
            let (la, lb, lc) = (a.length(), b.length(), c.length());
            let numerator = a.dot(b.cross(c));
            let denominator = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
            total += 2.0 * numerator.atan2(denominator);
        }
        total / (4.0 * std::f64::consts::PI)
    }

    /// True where `p` is inside the surface (|winding number| > 1/2).
    pub fn contains(&self, p: Vec3) -> bool {
        self.winding_number(p).abs() > 0.5
    }

    /// The volume (m³) a closed surface encloses: the divergence theorem's sum of the signed
    /// tetrahedra from the origin to each triangle, made positive (either orientation).
    pub fn volume(&self) -> f64 {
        let signed: f64 = self
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize].as_dvec3());
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        signed.abs()
    }

    /// The distance (m) from `p` to the nearest point of the surface.
    pub fn distance(&self, p: Vec3) -> f32 {
        let p = p.as_dvec3();
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize].as_dvec3());
                (closest_on_triangle(p, a, b, c) - p).length_squared()
            })
            .fold(f64::INFINITY, f64::min)
            .sqrt() as f32
    }
}

/// The point of triangle `abc` closest to `p` (Ericson, Real-Time Collision Detection, 5.1.5).
fn closest_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denominator = va + vb + vc;
    if denominator.abs() < f64::MIN_POSITIVE {
        // A degenerate (zero-area) triangle: its nearest vertex.
        return [a, b, c]
            .into_iter()
            .min_by(|x, y| {
                (*x - p)
                    .length_squared()
                    .total_cmp(&(*y - p).length_squared())
            })
            .unwrap_or(a);
    }
    let (v, w) = (vb / denominator, vc / denominator);
    a + ab * v + ac * w
}

/// The unit cube `[0, 1]³` as 12 outward-facing triangles (for tests and examples).
pub fn unit_cube() -> TriangleMesh {
    let vertices: Vec<Vec3> = (0..8)
        .map(|k| Vec3::new((k & 1) as f32, ((k >> 1) & 1) as f32, ((k >> 2) & 1) as f32))
        .collect();
    let quads = [
        [0, 2, 3, 1], // z = 0, facing −z
        [4, 5, 7, 6], // z = 1
        [0, 1, 5, 4], // y = 0
        [2, 6, 7, 3], // y = 1
        [0, 4, 6, 2], // x = 0
        [1, 3, 7, 5], // x = 1
    ];
    let triangles = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    TriangleMesh {
        vertices,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cube_is_closed_and_tells_inside_from_outside() {
        let cube = unit_cube();
        assert_eq!(cube.open_edges(), 0);
        assert!((cube.winding_number(Vec3::splat(0.5)) - 1.0).abs() < 1e-9);
        assert!(cube.winding_number(Vec3::new(1.5, 0.5, 0.5)).abs() < 1e-9);
        assert!(cube.contains(Vec3::new(0.9, 0.1, 0.5)));
        assert!(!cube.contains(Vec3::new(1.1, 0.1, 0.5)));
        assert!((cube.distance(Vec3::new(0.5, 0.5, 0.2)) - 0.2).abs() < 1e-6);
        assert!((cube.distance(Vec3::new(2.0, 0.5, 0.5)) - 1.0).abs() < 1e-6);
        assert!((cube.distance(Vec3::new(2.0, 2.0, 0.5)) - 2f32.sqrt()).abs() < 1e-6);
        assert!((cube.volume() - 1.0).abs() < 1e-12);
        let moved = cube.transformed(2.0, Vec3::X);
        assert_eq!(moved.bounds(), (Vec3::X, Vec3::new(3.0, 2.0, 2.0)));
    }

    #[test]
    fn a_missing_face_opens_edges_but_barely_moves_the_inside_test() {
        let cube = unit_cube();
        let open = TriangleMesh::new(cube.vertices.clone(), cube.triangles[2..].to_vec()).unwrap();
        assert_eq!(open.open_edges(), 4);
        // Far from the hole the winding number is still near 1.
        assert!(open.contains(Vec3::new(0.5, 0.5, 0.8)));
        assert!(TriangleMesh::new(vec![Vec3::ZERO], vec![[0, 0, 1]]).is_err());
        assert!(TriangleMesh::new(vec![], vec![]).is_err());
    }
}
