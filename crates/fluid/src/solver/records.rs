//! Packed copies of what the pair passes read of each fluid neighbour, rebuilt once per pass.
//! The state stays structure-of-arrays; these copies put one neighbour's data in one aligned
//! record, so a pass loads each neighbour once instead of once from each of several arrays,
//! and four records transpose into the passes' four lanes. The values are copies, so the sums
//! are bit for bit those read from the arrays.

use glam::{Mat4, Vec3, Vec4};
use rayon::prelude::*;

/// What the WCSPH force pass reads of a fluid neighbour `j`, in two 16-byte halves of one
/// 32-byte aligned record (half a cache line).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(32))]
pub(crate) struct ForceRecord {
    /// `(x_j, y_j, z_j, q_j)` with `q_j = p_j/ρ_j²` (symmetric pressure force) or `p_j`
    /// (Müller's).
    pub(crate) position_and_pressure: Vec4,
    /// `(v_j, m_j/ρ_j)`.
    pub(crate) velocity_and_volume: Vec4,
}

/// `(x, y, z, weight)` of every particle into `out` (resized), in parallel: what a weighted
/// kernel sum reads of a neighbour.
pub(crate) fn pack_with_weights(positions: &[Vec3], weights: &[f32], out: &mut Vec<Vec4>) {
    out.resize(positions.len(), Vec4::ZERO);
    out.par_iter_mut()
        .zip(positions.par_iter().zip(weights.par_iter()))
        .for_each(|(packed, (&x, &w))| *packed = x.extend(w));
}

/// Four packed records as lanes: `[x, y, z, w]`, each a `Vec4` of the four records' values.
#[inline(always)]
pub(crate) fn lanes4(records: [Vec4; 4]) -> [Vec4; 4] {
    let t = Mat4::from_cols(records[0], records[1], records[2], records[3]).transpose();
    [t.x_axis, t.y_axis, t.z_axis, t.w_axis]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_records_become_four_lanes_of_their_components() {
        let records = [
            Vec4::new(1.0, 2.0, 3.0, 4.0),
            Vec4::new(5.0, 6.0, 7.0, 8.0),
            Vec4::new(9.0, 10.0, 11.0, 12.0),
            Vec4::new(13.0, 14.0, 15.0, 16.0),
        ];
        let [x, y, z, w] = lanes4(records);
        assert_eq!(x, Vec4::new(1.0, 5.0, 9.0, 13.0));
        assert_eq!(y, Vec4::new(2.0, 6.0, 10.0, 14.0));
        assert_eq!(z, Vec4::new(3.0, 7.0, 11.0, 15.0));
        assert_eq!(w, Vec4::new(4.0, 8.0, 12.0, 16.0));
    }

    #[test]
    fn packing_copies_positions_and_weights() {
        let positions = [Vec3::new(0.5, -1.0, 2.0), Vec3::new(3.0, 4.0, -5.0)];
        let mut out = vec![Vec4::ONE; 5];
        pack_with_weights(&positions, &[7.0, 8.0], &mut out);
        assert_eq!(
            out,
            [
                Vec4::new(0.5, -1.0, 2.0, 7.0),
                Vec4::new(3.0, 4.0, -5.0, 8.0)
            ]
        );
    }

    #[test]
    fn a_force_record_is_half_a_cache_line_and_aligned_to_it() {
        assert_eq!(std::mem::size_of::<ForceRecord>(), 32);
        assert_eq!(std::mem::align_of::<ForceRecord>(), 32);
    }
}
