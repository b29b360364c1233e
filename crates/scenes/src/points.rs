//! Small geometric helpers over point sets: a hash grid for nearest-point queries, the
//! centroid, and carving a body's room out of the water.

use glam::Vec3;
use std::borrow::Cow;
use std::collections::HashMap;

/// A hash grid over a few thousand points for nearest-point queries, built over borrowed
/// points or grown one point at a time.
pub(crate) struct PointGrid<'a> {
    points: Cow<'a, [Vec3]>,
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
        Self {
            points: Cow::Borrowed(points),
            cell,
            bins,
        }
    }

    /// An empty grid of cubes of side `cell`, to [`push`](Self::push) points into.
    pub(crate) fn empty(cell: f32) -> Self {
        Self {
            points: Cow::Owned(Vec::new()),
            cell,
            bins: HashMap::new(),
        }
    }

    /// Adds `p` as the next point.
    pub(crate) fn push(&mut self, p: Vec3) {
        let k = self.points.len() as u32;
        self.points.to_mut().push(p);
        self.bins
            .entry(Self::key(p, self.cell))
            .or_default()
            .push(k);
    }

    /// The points, in the order given.
    pub(crate) fn into_points(self) -> Vec<Vec3> {
        self.points.into_owned()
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

/// Mean of `points`, in f64 (the origin for no points).
pub fn centroid(points: &[Vec3]) -> glam::DVec3 {
    let sum = points
        .iter()
        .fold(glam::DVec3::ZERO, |a, p| a + p.as_dvec3());
    sum / points.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearest_point_is_found_within_the_cell_and_none_beyond() {
        let points = [
            Vec3::ZERO,
            Vec3::new(0.3, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 1.0),
        ];
        let grid = PointGrid::new(&points, 0.5);
        assert_eq!(grid.nearest(Vec3::new(0.2, 0.0, 0.0)).map(|n| n.0), Some(1));
        assert_eq!(grid.nearest(Vec3::new(0.1, 0.0, 0.0)).map(|n| n.0), Some(0));
        assert!(grid.nearest(Vec3::new(-2.0, 0.0, 0.0)).is_none());
        let mut grown = PointGrid::empty(0.5);
        grown.push(Vec3::ZERO);
        grown.push(Vec3::new(0.3, 0.0, 0.0));
        assert_eq!(
            grown.nearest(Vec3::new(0.2, 0.0, 0.0)).map(|n| n.0),
            Some(1)
        );
        assert_eq!(grown.into_points().len(), 2);
        let mut fluid = vec![Vec3::new(0.05, 0.0, 0.0), Vec3::new(3.0, 0.0, 0.0)];
        carve(&mut fluid, &points, 0.1);
        assert_eq!(fluid, [Vec3::new(3.0, 0.0, 0.0)]);
        assert_eq!(
            centroid(&[Vec3::ZERO, Vec3::X]),
            glam::DVec3::new(0.5, 0.0, 0.0)
        );
    }
}
