//! The fluid pairs of one step in groups of four, with `m_j ∇W_ij` stored lane by lane, for
//! the passes that read them many times (IISPH's set-up and every iteration of its solve).
//!
//! Each row of a neighbour list is cut into groups of four pairs; the last group of a row is
//! filled up with the row's own particle and a zero gradient, whose terms vanish. A group
//! stores its four neighbour indices and the x, y and z components of its four gradients as
//! three `Vec4`s, so a pass loads a group's gradients as three lanes instead of gathering and
//! transposing twelve floats, and does its arithmetic four pairs at a time.

use super::kernel_set::ScaledCubic;
use super::lanes::LaneGradient;
use super::records::lanes4;
use glam::{Vec3, Vec4};
use springsph_neighbors::NeighborList;

/// Four pairs of one row: the neighbours' indices and `m_j ∇W_ij` by component (kg/m⁴).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(16))]
pub(crate) struct PairGroup {
    /// `m_j ∂W_ij/∂x`, `∂y`, `∂z` of the four pairs, one pair per lane.
    pub(crate) mass_gradient: [Vec4; 3],
    /// The four neighbours; a padding lane holds the row's own particle.
    pub(crate) neighbors: [u32; 4],
}

impl PairGroup {
    /// The four neighbours as `usize`.
    #[inline(always)]
    pub(crate) fn neighbors(&self) -> [usize; 4] {
        self.neighbors.map(|j| j as usize)
    }
}

/// A neighbour list's pairs in groups of four per row (see the module's doc).
#[derive(Debug, Default)]
pub(crate) struct PairGroups {
    /// Row `i`'s groups are `groups[starts[i]..starts[i + 1]]`.
    starts: Vec<usize>,
    groups: Vec<PairGroup>,
}

impl PairGroups {
    /// Rebuilds the groups of `list` with `m_j ∇W_ij` from the packed `(x, m)` records,
    /// reusing the buffers: each lane's gradient is bit for bit `kernel.gradient(x_i − x_j)
    /// * m_j`.
    pub(crate) fn rebuild(&mut self, list: &NeighborList, kernel: &ScaledCubic, records: &[Vec4]) {
        let rows = list.len();
        let offsets = list.offsets();
        self.starts.resize(rows + 1, 0);
        self.starts[0] = 0;
        for i in 0..rows {
            self.starts[i + 1] = self.starts[i] + (offsets[i + 1] - offsets[i]).div_ceil(4);
        }
        self.groups.resize(self.starts[rows], PairGroup::default());
        fill(
            kernel,
            records,
            list,
            &self.starts,
            0..rows,
            &mut self.groups,
        );
    }

    /// The groups of row `i`.
    #[inline(always)]
    pub(crate) fn row(&self, i: usize) -> &[PairGroup] {
        &self.groups[self.starts[i]..self.starts[i + 1]]
    }
}

/// Fills the groups of rows `rows` (`out` being their part of the groups), splitting the
/// work with `rayon::join`, without allocating.
fn fill(
    kernel: &ScaledCubic,
    records: &[Vec4],
    list: &NeighborList,
    starts: &[usize],
    rows: std::ops::Range<usize>,
    out: &mut [PairGroup],
) {
    const SEQUENTIAL: usize = 512;
    if rows.len() <= SEQUENTIAL {
        let base = starts[rows.start];
        for i in rows {
            let x = records[i].truncate();
            let (px, py, pz) = (Vec4::splat(x.x), Vec4::splat(x.y), Vec4::splat(x.z));
            let neighbors = list.neighbors(i);
            let groups = &mut out[starts[i] - base..starts[i + 1] - base];
            for (group, quad) in groups.iter_mut().zip(neighbors.chunks(4)) {
                let mut j = [i as u32; 4];
                j[..quad.len()].copy_from_slice(quad);
                let [qx, qy, qz, m] = lanes4(j.map(|j| records[j as usize]));
                let [gx, gy, gz] = kernel.gradients4(px - qx, py - qy, pz - qz);
                // Padding lanes (the row's own particle) get a zero gradient.
                let real = glam::BVec4A::from_array([
                    true,
                    quad.len() > 1,
                    quad.len() > 2,
                    quad.len() > 3,
                ]);
                let lane = |g: Vec4| Vec4::select(real, g * m, Vec4::ZERO);
                *group = PairGroup {
                    mass_gradient: [lane(gx), lane(gy), lane(gz)],
                    neighbors: j,
                };
            }
        }
        return;
    }
    let mid = rows.start + rows.len() / 2;
    let (left, right) = out.split_at_mut(starts[mid] - starts[rows.start]);
    rayon::join(
        || fill(kernel, records, list, starts, rows.start..mid, left),
        || fill(kernel, records, list, starts, mid..rows.end, right),
    );
}

/// The sum of a `Vec4`'s lanes in a fixed order, `(l0 + l1) + (l2 + l3)`.
#[inline(always)]
pub(crate) fn lane_sum(v: Vec4) -> f32 {
    (v.x + v.y) + (v.z + v.w)
}

/// `(Σ x, Σ y, Σ z)` of three lane vectors, each by [`lane_sum`].
#[inline(always)]
pub(crate) fn lane_sum3(x: Vec4, y: Vec4, z: Vec4) -> Vec3 {
    Vec3::new(lane_sum(x), lane_sum(y), lane_sum(z))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::records::pack_with_weights;
    use springsph_kernels::{Poly6, SmoothingKernel};
    use springsph_neighbors::NeighborSearch;

    #[test]
    fn groups_hold_each_pair_once_with_its_mass_gradient_and_zero_padding() {
        let h = 0.05;
        // A jittered cloud whose rows have every remainder modulo four.
        let points: Vec<Vec3> = (0..600)
            .map(|k| {
                let t = k as f32;
                Vec3::new(
                    (t * 0.618).fract(),
                    (t * 0.414).fract(),
                    (t * 0.732).fract(),
                ) * 0.25
            })
            .collect();
        let masses: Vec<f32> = (0..points.len()).map(|k| 1.0 + (k % 5) as f32).collect();
        let mut search = NeighborSearch::new(h).unwrap();
        let set = search.add_set();
        search.enable_search(set, &[set]).unwrap();
        search.update(&[&points]).unwrap();
        let list = search.neighbors(set, set).unwrap();
        let mut records = Vec::new();
        pack_with_weights(&points, &masses, &mut records);
        let poly6 = Poly6::new(h).unwrap();
        let kernel = ScaledCubic::matching(&poly6, h, h / 2.0).unwrap();
        let mut groups = PairGroups::default();
        groups.rebuild(list, &kernel, &records);
        let mut remainders = [false; 4];
        for i in 0..points.len() {
            let row = list.neighbors(i);
            remainders[row.len() % 4] = true;
            let lanes: Vec<(u32, Vec3)> = groups
                .row(i)
                .iter()
                .flat_map(|g| {
                    let [gx, gy, gz] = g.mass_gradient.map(|v| v.to_array());
                    (0..4).map(move |k| (g.neighbors[k], Vec3::new(gx[k], gy[k], gz[k])))
                })
                .collect();
            assert_eq!(lanes.len(), row.len().div_ceil(4) * 4);
            for (k, &(j, g)) in lanes.iter().enumerate() {
                if k < row.len() {
                    assert_eq!(j, row[k]);
                    let j = j as usize;
                    let expected = kernel.gradient(points[i] - points[j]) * masses[j];
                    assert_eq!(g.to_array(), expected.to_array(), "pair ({i}, {j})");
                } else {
                    assert_eq!((j as usize, g), (i, Vec3::ZERO));
                }
            }
        }
        assert_eq!(
            remainders, [true; 4],
            "rows of every remainder were checked"
        );
    }

    #[test]
    fn lane_sums_add_in_a_fixed_order() {
        let v = Vec4::new(1.0, 1e-8, -1.0, 1e-8);
        assert_eq!(lane_sum(v), (1.0 + 1e-8) + (-1.0 + 1e-8));
        assert_eq!(
            lane_sum3(v, Vec4::ONE, Vec4::splat(2.0)),
            Vec3::new(lane_sum(v), 4.0, 8.0)
        );
    }
}
