//! The cells of a dense table from which no query reaches any of its particles, so that a
//! scan skips their gathers (a fluid particle far from every wall).

use super::{BucketTable, GridGeometry, Mode, QueryPoint, CELLS_PER_RADIUS};
use crate::points::TEST_BLOCK;
use rayon::prelude::*;

impl BucketTable {
    /// Marks, for a dense table just rebuilt in `g`, the cells from which a query reaches
    /// none of its particles ([`nothing_near`](Self::nothing_near)): each cell's occupancy
    /// widened by [`CELLS_PER_RADIUS`] cells along x, then y, then z (a separable maximum, in
    /// parallel over cells). Nothing in hashed mode. Worth it for a set that other sets search
    /// (walls a fluid searches), not for one that only searches itself.
    pub(crate) fn mark_near(&mut self, g: &GridGeometry) {
        self.near.clear();
        if self.mode != Mode::Dense {
            return;
        }
        let [nx, ny, nz] = g.dims.map(|d| d as usize);
        let mut near: Vec<bool> = self.starts.windows(2).map(|w| w[1] > w[0]).collect();
        debug_assert_eq!(near.len(), nx * ny * nz);
        let r = CELLS_PER_RADIUS as usize;
        let mut widened = vec![false; near.len()];
        // One axis at a time: `stride` between neighbours along it, `len` cells along it.
        for (stride, len) in [(1, nx), (nx, ny), (nx * ny, nz)] {
            let source = &near;
            widened
                .par_chunks_mut(TEST_BLOCK)
                .enumerate()
                .for_each(|(block, out)| {
                    for (k, out) in out.iter_mut().enumerate() {
                        let c = block * TEST_BLOCK + k;
                        let along = (c / stride) % len;
                        let (lo, hi) = (along.saturating_sub(r), (along + r).min(len - 1));
                        let base = c - along * stride;
                        *out = (lo..=hi).any(|a| source[base + a * stride]);
                    }
                });
            std::mem::swap(&mut near, &mut widened);
        }
        self.near = near;
    }

    /// Whether [`mark_near`](Self::mark_near) has marked this binning.
    pub(crate) fn marks_near(&self) -> bool {
        !self.near.is_empty()
    }

    /// Whether a dense table holds no particle within reach of a query from `query`'s cell
    /// (its gather would find nothing): false when unknown (hashed mode, or not marked).
    #[inline]
    pub(crate) fn nothing_near(&self, query: &QueryPoint) -> bool {
        self.near.get(query.linear_cell) == Some(&false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// A dense table marks exactly the cells from which a query reaches none of its particles
    /// (none within one cell along every axis), so that the grid scan may skip their gathers:
    /// checked against the cells themselves for queries all over a box whose set is a floor and
    /// one far point, and, for the skipped queries, against the brute-force distances.
    #[test]
    fn a_table_knows_the_cells_from_which_no_query_reaches_it() {
        let radius = 0.1;
        let mut set: Vec<Vec3> = (0..400)
            .map(|k| Vec3::new((k % 20) as f32 * 0.05, 0.0, (k / 20) as f32 * 0.05))
            .collect();
        set.push(Vec3::new(0.9, 0.8, 0.05));
        let queries: Vec<Vec3> = (0..27 * 27 * 27)
            .map(|k| Vec3::new((k % 27) as f32, ((k / 27) % 27) as f32, (k / 729) as f32) * 0.037)
            .collect();
        let g = GridGeometry::enclosing(&[&set, &queries], radius).unwrap();
        let mut table = BucketTable::default();
        table.rebuild(&g, &set);
        let mut point = QueryPoint::default();
        // The far corner of the queries reaches nothing, but only marked cells say so.
        g.query_point(*queries.last().unwrap(), &mut point);
        assert!(!table.nothing_near(&point), "unmarked cells skip nothing");
        table.mark_near(&g);
        assert!(table.nothing_near(&point));
        let (mut skipped, mut reached) = (0, 0);
        for &p in &queries {
            g.query_point(p, &mut point);
            let c = g.cell_of(p);
            let reachable = set.iter().any(|&s| {
                let d = g.cell_of(s);
                (0..3).all(|k| (d[k] - c[k]).abs() <= 1)
            });
            assert_eq!(table.nothing_near(&point), !reachable, "query at {p}");
            if reachable {
                reached += 1;
            } else {
                skipped += 1;
                assert!(set.iter().all(|&s| s.distance(p) >= radius), "query at {p}");
            }
        }
        assert!(
            skipped > 1000 && reached > 1000,
            "{skipped} skipped, {reached} reached"
        );
    }
}
