//! Four-lane helpers: neighbour lists taken four at a time, gathered into `Vec4` lanes and
//! summed back in list order, so every result is bit for bit that of the one-pair loop.

use super::records::lanes4;
use glam::{Vec3, Vec4};
use springsph_kernels::{KernelGradient, Poly6, SmoothingKernel, Spiky};

/// A kernel value as the weighted sums see it: four lanes at once and one pair, the lanes
/// bit-for-bit the one-pair form.
pub(crate) trait LaneValue {
    /// `W` of four squared distances.
    fn values4(&self, r2: Vec4) -> Vec4;
    /// `W(r)` of one separation.
    fn value1(&self, r: Vec3) -> f32;
}

impl LaneValue for Poly6 {
    #[inline(always)]
    fn values4(&self, r2: Vec4) -> Vec4 {
        self.value_r2_x4(r2)
    }

    #[inline(always)]
    fn value1(&self, r: Vec3) -> f32 {
        self.value(r)
    }
}

/// A kernel gradient as the pair loops see it, in two forms, each with four lanes bit for bit
/// its one-pair form: a factor `g` with `∇W(r) = g r` that the loops fold into their pair
/// weight before multiplying by `r`, and the vector `∇W(r)` itself.
pub(crate) trait LaneGradient: Copy + Send + Sync {
    /// The factor `g(r²)` of one pair.
    fn factor1(&self, r2: f32) -> f32;
    /// The factors of four squared distances.
    fn factors4(&self, r2: Vec4) -> Vec4;
    /// `∇W(r)` of one separation, antisymmetric bit for bit.
    fn gradient1(&self, r: Vec3) -> Vec3;
    /// `∇W` of four separations, given by components.
    fn gradients4(&self, rx: Vec4, ry: Vec4, rz: Vec4) -> [Vec4; 3];
}

impl LaneGradient for Spiky {
    #[inline(always)]
    fn factor1(&self, r2: f32) -> f32 {
        self.gradient_factor_r2(r2)
    }

    #[inline(always)]
    fn factors4(&self, r2: Vec4) -> Vec4 {
        self.gradient_factor_r2_x4(r2)
    }

    #[inline(always)]
    fn gradient1(&self, r: Vec3) -> Vec3 {
        self.gradient(r)
    }

    #[inline(always)]
    fn gradients4(&self, rx: Vec4, ry: Vec4, rz: Vec4) -> [Vec4; 3] {
        let g = self.gradient_factor_r2_x4(rx * rx + ry * ry + rz * rz);
        [rx * g, ry * g, rz * g]
    }
}

/// `sum + Σ_j weights_j W(x − positions_j)` over `neighbors`, added in list order; four pairs
/// at a time, bit-for-bit the one-pair loop.
#[inline(always)]
pub(crate) fn add_kernel_terms(
    mut sum: f32,
    kernel: &impl LaneValue,
    x: Vec3,
    neighbors: &[u32],
    positions: &[Vec3],
    weights: &[f32],
) -> f32 {
    let (whole, rest) = quads(neighbors);
    for j in whole {
        let [rx, ry, rz] = separations4(x, positions, j);
        let terms = gather4(j, |j| weights[j]) * kernel.values4(rx * rx + ry * ry + rz * rz);
        for term in terms.to_array() {
            sum += term;
        }
    }
    for &j in rest {
        let j = j as usize;
        sum += weights[j] * kernel.value1(x - positions[j]);
    }
    sum
}

/// [`add_kernel_terms`] with each neighbour's position and weight read from one packed
/// record `(x, y, z, weight)` (`records::pack_with_weights`): bit for bit the same sum.
#[inline(always)]
pub(crate) fn add_packed_kernel_terms(
    mut sum: f32,
    kernel: &impl LaneValue,
    x: Vec3,
    neighbors: &[u32],
    packed: &[Vec4],
) -> f32 {
    let (whole, rest) = quads(neighbors);
    let (px, py, pz) = (Vec4::splat(x.x), Vec4::splat(x.y), Vec4::splat(x.z));
    for j in whole {
        let [qx, qy, qz, weights] =
            lanes4([packed[j[0]], packed[j[1]], packed[j[2]], packed[j[3]]]);
        let (rx, ry, rz) = (px - qx, py - qy, pz - qz);
        let terms = weights * kernel.values4(rx * rx + ry * ry + rz * rz);
        for term in terms.to_array() {
            sum += term;
        }
    }
    for &j in rest {
        let record = packed[j as usize];
        sum += record.w * kernel.value1(x - record.truncate());
    }
    sum
}

/// A neighbour row as whole quads of indices, for the four-lane loops, and the rest.
#[inline(always)]
pub(crate) fn quads(row: &[u32]) -> (impl Iterator<Item = [usize; 4]> + '_, &[u32]) {
    let (quads, rest) = row.split_at(row.len() & !3);
    let quads = quads
        .chunks_exact(4)
        .map(|q| [q[0] as usize, q[1] as usize, q[2] as usize, q[3] as usize]);
    (quads, rest)
}

/// `f` of four neighbours, one per lane.
#[inline(always)]
pub(crate) fn gather4(j: [usize; 4], f: impl Fn(usize) -> f32) -> Vec4 {
    Vec4::new(f(j[0]), f(j[1]), f(j[2]), f(j[3]))
}

/// `x − positions[j]` of four neighbours, by component (x, y, z), one pair per lane.
#[inline(always)]
pub(crate) fn separations4(x: Vec3, positions: &[Vec3], j: [usize; 4]) -> [Vec4; 3] {
    [
        Vec4::splat(x.x) - gather4(j, |j| positions[j].x),
        Vec4::splat(x.y) - gather4(j, |j| positions[j].y),
        Vec4::splat(x.z) - gather4(j, |j| positions[j].z),
    ]
}

/// Adds four pairs' terms, lane 0 first, to `sum`: the order a one-pair loop adds them in.
#[inline(always)]
pub(crate) fn add_lanes(sum: &mut Vec3, x: Vec4, y: Vec4, z: Vec4) {
    let (x, y, z) = (x.to_array(), y.to_array(), z.to_array());
    for k in 0..4 {
        *sum += Vec3::new(x[k], y[k], z[k]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::records::pack_with_weights;
    use proptest::prelude::*;

    proptest! {
        /// Reading positions and weights from packed records changes no bit of a kernel sum,
        /// for every remainder length of the row.
        #[test]
        fn packed_kernel_sums_equal_the_arrays_sums(
            points in prop::collection::vec((prop::array::uniform3(-0.1f32..0.1), 0.5f32..2.0), 1..40),
            rows in prop::collection::vec(prop::collection::vec(0usize..1000, 0..23), 1..6),
        ) {
            let positions: Vec<Vec3> = points.iter().map(|(x, _)| Vec3::from_array(*x)).collect();
            let weights: Vec<f32> = points.iter().map(|&(_, w)| w).collect();
            let mut packed = Vec::new();
            pack_with_weights(&positions, &weights, &mut packed);
            let kernel = Poly6::new(0.1).unwrap();
            for row in &rows {
                let row: Vec<u32> = row.iter().map(|&j| (j % positions.len()) as u32).collect();
                let x = positions[row.len() % positions.len()];
                let from_arrays = add_kernel_terms(1.5, &kernel, x, &row, &positions, &weights);
                let from_records = add_packed_kernel_terms(1.5, &kernel, x, &row, &packed);
                prop_assert_eq!(from_arrays.to_bits(), from_records.to_bits());
            }
        }
    }
}
