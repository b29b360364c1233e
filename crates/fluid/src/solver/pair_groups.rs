//! The fluid pairs of one step in groups of four, with `m_j ∇W_ij` stored lane by lane, for
//! the passes that read them many times (IISPH's set-up and every iteration of its solve).
//!
//! Each row of a neighbour list is cut into groups of four pairs; the last group of a row is
//! filled up with the row's own particle and a zero gradient, whose terms vanish. A group
//! stores its four neighbour indices and the x, y and z components of its four gradients as
//! three `Vec4`s, so a pass loads a group's gradients as three lanes instead of gathering and
//! transposing twelve floats, and does its arithmetic four pairs at a time.

use super::kernel_set::ScaledCubic;
use super::lanes::{LaneGradient, LaneValue};
use super::records::lanes4;
use glam::{Vec3, Vec4};
use springsph_kernels::Viscosity;
use springsph_neighbors::NeighborList;

pub(crate) use super::pair_group::PairGroup;
use super::pair_group::{FillIn, FillOut};

/// A neighbour list's pairs in groups of four per row (see the module's doc), with what the
/// pass that builds them computes on the way: each row's density sum and, when asked, the
/// viscosity kernel's Laplacian of each pair.
#[derive(Debug, Default)]
pub(crate) struct PairGroups {
    /// Row `i`'s groups are `groups[starts[i]..starts[i + 1]]`.
    starts: Vec<usize>,
    groups: Vec<PairGroup>,
    /// `∇²W_visc(r_ij)` of each group's pairs (1/m⁵), zero in the padding lanes; empty when
    /// no viscosity kernel was given.
    laplacians: Vec<Vec4>,
    /// Row `i`'s `m_i W(0) + Σ_j m_j W_ij` (kg/m³), added in the row's order.
    kernel_sums: Vec<f32>,
}

impl PairGroups {
    /// Rebuilds the groups of `list` with `m_j ∇W_ij` from the packed `(x, m)` records,
    /// reusing the buffers: each lane's gradient is bit for bit `kernel.gradient(x_i − x_j)
    /// * m_j`. Each row's kernel sum `m_i W(0) + Σ_j m_j W_ij` is added one pair at a time in
    /// the row's order, bit for bit `lanes::add_packed_kernel_terms::<false>` from `m_i W(0)`; with
    /// `viscosity`, each pair's `∇²W_visc` is kept too.
    pub(crate) fn rebuild(
        &mut self,
        list: &NeighborList,
        kernel: &ScaledCubic,
        viscosity: Option<&Viscosity>,
        records: &[Vec4],
    ) {
        let rows = list.len();
        let offsets = list.offsets();
        self.starts.resize(rows + 1, 0);
        self.starts[0] = 0;
        for i in 0..rows {
            self.starts[i + 1] = self.starts[i] + (offsets[i + 1] - offsets[i]).div_ceil(4);
        }
        let n_groups = self.starts[rows];
        self.groups.resize(n_groups, PairGroup::default());
        self.laplacians
            .resize(if viscosity.is_some() { n_groups } else { 0 }, Vec4::ZERO);
        self.kernel_sums.resize(rows, 0.0);
        let input = FillIn {
            cubic: kernel,
            self_value: kernel.value(Vec3::ZERO),
            viscosity,
            records,
            list,
            starts: &self.starts,
        };
        let out = FillOut {
            groups: &mut self.groups,
            laplacians: &mut self.laplacians,
            kernel_sums: &mut self.kernel_sums,
        };
        fill(input, 0..rows, out);
    }

    /// The groups of row `i`.
    #[inline(always)]
    pub(crate) fn row(&self, i: usize) -> &[PairGroup] {
        &self.groups[self.starts[i]..self.starts[i + 1]]
    }

    /// The Laplacians of row `i`'s groups, one `Vec4` per group (empty if the last rebuild
    /// had no viscosity kernel).
    #[inline(always)]
    pub(crate) fn laplacian_row(&self, i: usize) -> &[Vec4] {
        self.laplacians
            .get(self.starts[i]..self.starts[i + 1])
            .unwrap_or(&[])
    }

    /// Row `i`'s `m_i W(0) + Σ_j m_j W_ij` (kg/m³).
    #[inline(always)]
    pub(crate) fn kernel_sum(&self, i: usize) -> f32 {
        self.kernel_sums[i]
    }
}

/// Fills the groups, Laplacians and kernel sums of rows `rows` (`out` being their part of
/// them), splitting the work with `rayon::join`, without allocating.
fn fill(input: FillIn<'_>, rows: std::ops::Range<usize>, out: FillOut<'_>) {
    const SEQUENTIAL: usize = 512;
    if rows.len() <= SEQUENTIAL {
        fill_rows(input, rows, out);
        return;
    }
    let mid = rows.start + rows.len() / 2;
    let starts = input.starts;
    let (left, right) = out.split_at(mid - rows.start, starts[mid] - starts[rows.start]);
    rayon::join(
        || fill(input, rows.start..mid, left),
        || fill(input, mid..rows.end, right),
    );
}

/// [`fill`] of a range of rows, on this thread: eight pairs at a time where the processor has
/// AVX2 (picked once, at run time), else four; the same groups and sums either way.
#[multiversion::multiversion(targets("x86_64+avx+avx2"))]
fn fill_rows(input: FillIn<'_>, rows: std::ops::Range<usize>, out: FillOut<'_>) {
    multiversion::target::match_target! {
        "x86_64+avx+avx2" => {
            // SAFETY: this arm is compiled only where AVX and AVX2 are enabled: into the clone
            // that multiversion calls where the processor has them, or into the one function
            // of a build that enables them everywhere (`-C target-cpu=native`), which needs no
            // `unsafe` in the clone but does there.
            #[allow(unused_unsafe)]
            unsafe {
                super::fill8::fill_rows8(input, rows, out)
            }
        }
        _ => fill_rows4(input, rows, out),
    }
}

/// [`fill_rows`] four pairs (one group) at a time.
// Not called in a build that enables AVX2 everywhere (`-C target-cpu=native`).
#[cfg_attr(
    all(
        target_arch = "x86_64",
        target_feature = "avx",
        target_feature = "avx2"
    ),
    allow(dead_code)
)]
#[inline(always)]
fn fill_rows4(input: FillIn<'_>, rows: std::ops::Range<usize>, out: FillOut<'_>) {
    let FillIn {
        records,
        list,
        starts,
        ..
    } = input;
    let (base, first_row) = (starts[rows.start], rows.start);
    for i in rows {
        let record = records[i];
        let x = record.truncate();
        let (px, py, pz) = (Vec4::splat(x.x), Vec4::splat(x.y), Vec4::splat(x.z));
        let group_range = starts[i] - base..starts[i + 1] - base;
        let mut sum = record.w * input.self_value;
        for (k, quad) in list.neighbors(i).chunks(4).enumerate() {
            let mut j = [i as u32; 4];
            j[..quad.len()].copy_from_slice(quad);
            let [qx, qy, qz, m] = lanes4(j.map(|j| records[j as usize]));
            let (rx, ry, rz) = (px - qx, py - qy, pz - qz);
            let r2 = rx * rx + ry * ry + rz * rz;
            let [gx, gy, gz] = input.cubic.gradients4(rx, ry, rz);
            // Padding lanes (the row's own particle) get a zero gradient and Laplacian, and
            // add nothing to the sum.
            let real =
                glam::BVec4A::from_array([true, quad.len() > 1, quad.len() > 2, quad.len() > 3]);
            let lane = |g: Vec4| Vec4::select(real, g * m, Vec4::ZERO);
            let group = group_range.start + k;
            out.groups[group] = PairGroup {
                mass_gradient: [lane(gx), lane(gy), lane(gz)],
                neighbors: j,
            };
            if let Some(viscosity) = input.viscosity {
                out.laplacians[group] =
                    Vec4::select(real, viscosity.laplacian_r2_x4(r2), Vec4::ZERO);
            }
            let terms = (m * input.cubic.values4(r2)).to_array();
            for term in &terms[..quad.len()] {
                sum += term;
            }
        }
        out.kernel_sums[i - first_row] = sum;
    }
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
    use crate::solver::lanes::add_packed_kernel_terms;
    use crate::solver::records::pack_with_weights;
    use springsph_kernels::{KernelLaplacian, Poly6, SmoothingKernel};
    use springsph_neighbors::NeighborSearch;

    #[test]
    fn groups_hold_each_pair_once_with_its_mass_gradient_laplacian_and_zero_padding() {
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
        let viscosity = Viscosity::new(h).unwrap();
        let mut groups = PairGroups::default();
        groups.rebuild(list, &kernel, Some(&viscosity), &records);
        let mut remainders = [false; 4];
        for i in 0..points.len() {
            let row = list.neighbors(i);
            remainders[row.len() % 4] = true;
            let lanes: Vec<(u32, Vec3, f32)> = groups
                .row(i)
                .iter()
                .zip(groups.laplacian_row(i))
                .flat_map(|(g, l)| {
                    let [gx, gy, gz] = g.mass_gradient.map(|v| v.to_array());
                    let l = l.to_array();
                    (0..4).map(move |k| (g.neighbors[k], Vec3::new(gx[k], gy[k], gz[k]), l[k]))
                })
                .collect();
            assert_eq!(lanes.len(), row.len().div_ceil(4) * 4);
            for (k, &(j, g, l)) in lanes.iter().enumerate() {
                if k < row.len() {
                    assert_eq!(j, row[k]);
                    let j = j as usize;
                    let r = points[i] - points[j];
                    let expected = kernel.gradient(r) * masses[j];
                    assert_eq!(g.to_array(), expected.to_array(), "pair ({i}, {j})");
                    assert_eq!(
                        l.to_bits(),
                        viscosity.laplacian(r).to_bits(),
                        "pair ({i}, {j})"
                    );
                } else {
                    assert_eq!((j as usize, g, l), (i, Vec3::ZERO, 0.0));
                }
            }
            // The kernel sum is the one-pair-at-a-time sum from the self term, bit for bit.
            let expected = add_packed_kernel_terms::<false>(
                masses[i] * kernel.value(Vec3::ZERO),
                &kernel,
                points[i],
                row,
                &records,
            );
            assert_eq!(
                groups.kernel_sum(i).to_bits(),
                expected.to_bits(),
                "row {i}"
            );
        }
        assert_eq!(
            remainders, [true; 4],
            "rows of every remainder were checked"
        );
        // Without a viscosity kernel no Laplacians are kept; the rest is the same.
        let sums: Vec<f32> = (0..points.len()).map(|i| groups.kernel_sum(i)).collect();
        groups.rebuild(list, &kernel, None, &records);
        assert!((0..points.len()).all(|i| groups.laplacian_row(i).is_empty()));
        assert!((0..points.len()).all(|i| groups.kernel_sum(i).to_bits() == sums[i].to_bits()));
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
