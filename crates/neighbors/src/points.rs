//! Point helpers shared by the grid search and the brute-force oracle.

use glam::Vec3;
use rayon::prelude::*;

/// Squared distance, written out so that the grid search and the brute-force oracle round alike.
#[inline(always)]
pub(crate) fn distance2(a: Vec3, b: Vec3) -> f32 {
    let dx = a.x - b.x;
    let dy = a.y - b.y;
    let dz = a.z - b.z;
    dx * dx + dy * dy + dz * dz
}

/// The candidates `row` strictly closer than `√radius2` to `p`, copied into `out` from
/// `write` on, in order, one at a time; returns the new end (the search's `keep_within`
/// where the eight-lane form does not run, and that form's last few). Local slices, so the
/// loop keeps its bounds and pointers in registers (the candidates are checked against `out`
/// once, up front).
#[inline(always)]
pub(crate) fn keep_within_one_by_one(
    p: Vec3,
    row: &[u32],
    target: &[Vec3],
    radius2: f32,
    out: &mut [u32],
    write: usize,
) -> usize {
    let out = &mut out[write..write + row.len()];
    let mut kept = 0;
    for &j in row {
        out[kept] = j;
        kept += usize::from(distance2(p, target[j as usize]) < radius2);
    }
    write + kept
}

/// Positions per block of a whole-set parallel test ([`first_non_finite`],
/// `BucketTable::holds`): each block is one plain loop without branches.
pub(crate) const TEST_BLOCK: usize = 4096;

/// Index of the first non-finite position, found deterministically in parallel: each block
/// is tested whole without branches (a loop the compiler vectorises; a per-position parallel
/// search cost several times as much), then the first bad block is searched.
pub(crate) fn first_non_finite(positions: &[Vec3]) -> Option<usize> {
    let block = positions.par_chunks(TEST_BLOCK).position_first(|block| {
        !block.iter().fold(true, |finite, p| {
            finite
                & (p.x.abs() < f32::INFINITY)
                & (p.y.abs() < f32::INFINITY)
                & (p.z.abs() < f32::INFINITY)
        })
    })?;
    let start = block * TEST_BLOCK;
    positions[start..]
        .iter()
        .position(|p| !p.is_finite())
        .map(|k| start + k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_non_finite_position_is_found_across_blocks() {
        let n = 3 * TEST_BLOCK + 5;
        let mut positions = vec![Vec3::new(1.0, -2.0, f32::MAX); n];
        assert_eq!(first_non_finite(&positions), None);
        assert_eq!(first_non_finite(&[]), None);
        positions[n - 1].z = f32::NEG_INFINITY;
        assert_eq!(first_non_finite(&positions), Some(n - 1));
        positions[2 * TEST_BLOCK + 7].x = f32::NAN;
        assert_eq!(first_non_finite(&positions), Some(2 * TEST_BLOCK + 7));
        // Two in one block, and one in an earlier block: the earliest wins.
        positions[TEST_BLOCK + 9].y = f32::INFINITY;
        positions[TEST_BLOCK + 3].x = -f32::NAN;
        assert_eq!(first_non_finite(&positions), Some(TEST_BLOCK + 3));
        positions[TEST_BLOCK - 1].y = f32::NAN;
        assert_eq!(first_non_finite(&positions), Some(TEST_BLOCK - 1));
    }
}
