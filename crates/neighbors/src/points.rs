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

/// Index of the first non-finite position, found deterministically in parallel.
pub(crate) fn first_non_finite(positions: &[Vec3]) -> Option<usize> {
    positions.par_iter().position_first(|p| !p.is_finite())
}
