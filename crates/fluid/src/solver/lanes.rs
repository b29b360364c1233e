//! Four-lane helpers: neighbour lists taken four at a time, gathered into `Vec4` lanes and
//! summed in one of two orders. In list order ([`add_lanes`], `BY_LANES = false`) every
//! result is bit for bit that of the one-pair loop, at the price of a chain of dependent
//! adds per quad. By lanes ([`sum_lanes`], `BY_LANES = true`) each lane keeps its own
//! running sum and the four are added once per row: the adds of one quad no longer wait for
//! the previous quad's, and the result is the same sum in another (fixed) order, so it still
//! depends on nothing but the row.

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

/// `sum + Σ_j weights_j W(x − positions_j)` over `neighbors`, four pairs at a time: added in
/// list order, bit-for-bit the one-pair loop, or with `BY_LANES` by lanes (see the module
/// documentation), then the row's last pairs one by one.
#[inline(always)]
pub(crate) fn add_kernel_terms<const BY_LANES: bool>(
    mut sum: f32,
    kernel: &impl LaneValue,
    x: Vec3,
    neighbors: &[u32],
    positions: &[Vec3],
    weights: &[f32],
) -> f32 {
    let (whole, rest) = quads(neighbors);
    let mut lanes = Vec4::ZERO;
    for j in whole {
        let [rx, ry, rz] = separations4(x, positions, j);
        let terms = gather4(j, |j| weights[j]) * kernel.values4(rx * rx + ry * ry + rz * rz);
        add_terms::<BY_LANES>(&mut sum, &mut lanes, terms);
    }
    if BY_LANES {
        sum += lanes.element_sum();
    }
    for &j in rest {
        let j = j as usize;
        sum += weights[j] * kernel.value1(x - positions[j]);
    }
    sum
}

/// [`add_kernel_terms`] with each neighbour's position and weight read from one packed
/// record `(x, y, z, weight)` (`records::pack_with_weights`): bit for bit the same sum in
/// the same order.
#[inline(always)]
pub(crate) fn add_packed_kernel_terms<const BY_LANES: bool>(
    mut sum: f32,
    kernel: &impl LaneValue,
    x: Vec3,
    neighbors: &[u32],
    packed: &[Vec4],
) -> f32 {
    let (whole, rest) = quads(neighbors);
    let (px, py, pz) = (Vec4::splat(x.x), Vec4::splat(x.y), Vec4::splat(x.z));
    let mut lanes = Vec4::ZERO;
    for j in whole {
        let [qx, qy, qz, weights] =
            lanes4([packed[j[0]], packed[j[1]], packed[j[2]], packed[j[3]]]);
        let (rx, ry, rz) = (px - qx, py - qy, pz - qz);
        let terms = weights * kernel.values4(rx * rx + ry * ry + rz * rz);
        add_terms::<BY_LANES>(&mut sum, &mut lanes, terms);
    }
    if BY_LANES {
        sum += lanes.element_sum();
    }
    for &j in rest {
        let record = packed[j as usize];
        sum += record.w * kernel.value1(x - record.truncate());
    }
    sum
}

/// Four pairs' scalar terms: into `lanes` with `BY_LANES`, else onto `sum`, lane 0 first.
#[inline(always)]
fn add_terms<const BY_LANES: bool>(sum: &mut f32, lanes: &mut Vec4, terms: Vec4) {
    if BY_LANES {
        *lanes += terms;
    } else {
        for term in terms.to_array() {
            *sum += term;
        }
    }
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

/// The `Vec3` of three lane accumulators `[x, y, z]`, each reduced lane 0 first: how the
/// by-lanes loops (see the module documentation) end a row.
#[inline(always)]
pub(crate) fn sum_lanes(lanes: [Vec4; 3]) -> Vec3 {
    Vec3::new(
        lanes[0].element_sum(),
        lanes[1].element_sum(),
        lanes[2].element_sum(),
    )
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
        /// A sum by lanes is the list-order sum in another order: the two differ by no more
        /// than the rounding of two recursive sums of the same positive terms, each within
        /// `(n − 1) u Σ|t|` of the exact one (Higham, *Accuracy and Stability of Numerical
        /// Algorithms*, §4.2), `u = 2⁻²⁴`, plus the extra add of the four lane totals.
        #[test]
        fn a_sum_by_lanes_is_the_list_order_sum_to_rounding(
            points in prop::collection::vec((prop::array::uniform3(-0.1f32..0.1), 0.5f32..2.0), 1..60),
            start in 0.0f32..3.0,
        ) {
            let positions: Vec<Vec3> = points.iter().map(|(x, _)| Vec3::from_array(*x)).collect();
            let weights: Vec<f32> = points.iter().map(|&(_, w)| w).collect();
            let kernel = Poly6::new(0.1).unwrap();
            let row: Vec<u32> = (0..positions.len() as u32).collect();
            let x = positions[0];
            let in_order = add_kernel_terms::<false>(start, &kernel, x, &row, &positions, &weights);
            let by_lanes = add_kernel_terms::<true>(start, &kernel, x, &row, &positions, &weights);
            let n = row.len() as f32 + 4.0;
            let bound = 2.0 * n * f32::EPSILON * 0.5 * in_order.max(by_lanes);
            prop_assert!((in_order - by_lanes).abs() <= bound, "{in_order} vs {by_lanes}");
            // A term lost or counted twice would be off by a whole kernel value, far beyond the
            // bound: the first, at distance 0, is the largest a term can be.
            let one_term = weights[0] * kernel.value1(x - positions[0]);
            prop_assert!(bound < 0.5 * one_term);
        }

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
                let from_arrays =
                    add_kernel_terms::<false>(1.5, &kernel, x, &row, &positions, &weights);
                let from_records = add_packed_kernel_terms::<false>(1.5, &kernel, x, &row, &packed);
                prop_assert_eq!(from_arrays.to_bits(), from_records.to_bits());
                let from_arrays =
                    add_kernel_terms::<true>(1.5, &kernel, x, &row, &positions, &weights);
                let from_records = add_packed_kernel_terms::<true>(1.5, &kernel, x, &row, &packed);
                prop_assert_eq!(from_arrays.to_bits(), from_records.to_bits());
            }
        }
    }
}
