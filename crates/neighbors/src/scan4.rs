//! The portable distance test of a candidate range, four candidates at a time in `Vec4`
//! lanes (SSE2 on baseline x86-64): the range scan every processor runs, and the tail of the
//! eight- and sixteen-lane ones in `scan8.rs` and `scan16.rs`.

use crate::grid::RangeQuery;
use crate::points::distance2;
use glam::{Vec3, Vec4};

/// The portable range scan: [`scan_range`] of each range, four candidates at a time.
#[inline(always)]
pub(crate) fn four_lane_range_scan(
    query: &RangeQuery<'_>,
    ranges: &[(usize, usize)],
    room: &mut [u32],
) -> usize {
    let [xs, ys, zs] = query.xyz;
    let mut write = 0;
    for &(start, end) in ranges {
        write = scan_range(
            query.p,
            query.radius2,
            query.skip,
            [&xs[start..end], &ys[start..end], &zs[start..end]],
            &query.ids[start..end],
            room,
            write,
        );
    }
    write
}

/// Appends the `ids` of the candidates at `xyz` strictly closer than `√radius2` to `p` (and
/// not `skip`) to `room` from `write` on, in order; returns the new end. Four candidates at a
/// time: their squared distances in `Vec4` lanes, each lane rounded exactly as
/// [`distance2`] rounds one pair (the same operations in the same order), then kept or not
/// lane by lane; the rest one by one.
#[inline(always)]
pub(crate) fn scan_range(
    p: Vec3,
    radius2: f32,
    skip: u32,
    xyz: [&[f32]; 3],
    ids: &[u32],
    room: &mut [u32],
    mut write: usize,
) -> usize {
    let [xs, ys, zs] = xyz;
    let n = ids.len();
    let (xs, ys, zs) = (&xs[..n], &ys[..n], &zs[..n]);
    let whole = n & !3;
    let (px, py, pz) = (Vec4::splat(p.x), Vec4::splat(p.y), Vec4::splat(p.z));
    let r2 = Vec4::splat(radius2);
    for k in (0..whole).step_by(4) {
        let dx = px - Vec4::from_slice(&xs[k..k + 4]);
        let dy = py - Vec4::from_slice(&ys[k..k + 4]);
        let dz = pz - Vec4::from_slice(&zs[k..k + 4]);
        let inside = (dx * dx + dy * dy + dz * dz).cmplt(r2).bitmask();
        for lane in 0..4 {
            let j = ids[k + lane];
            room[write] = j;
            write += ((inside >> lane) & 1) as usize & usize::from(j != skip);
        }
    }
    for k in whole..n {
        let j = ids[k];
        room[write] = j;
        let q = Vec3::new(xs[k], ys[k], zs[k]);
        write += usize::from((distance2(p, q) < radius2) & (j != skip));
    }
    write
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Candidates on the sphere of `radius` around `p`, one per direction, each radius scaled by
    /// a factor the given number of ulps from 1: the distance test's `<` is decided by the
    /// last bit of the rounding.
    pub(crate) fn sphere_candidates(p: Vec3, radius: f32, dirs: &[([f32; 3], i32)]) -> Vec<Vec3> {
        dirs.iter()
            .map(|&(d, ulps)| {
                let d = Vec3::from_array(d).normalize_or(Vec3::X);
                let scale = f32::from_bits((1.0f32.to_bits() as i32 + ulps) as u32);
                p + d * (radius * scale)
            })
            .collect()
    }

    /// The points' coordinates as one array per axis, as a table stores them.
    pub(crate) fn by_axis(points: &[Vec3]) -> [Vec<f32>; 3] {
        [
            points.iter().map(|q| q.x).collect(),
            points.iter().map(|q| q.y).collect(),
            points.iter().map(|q| q.z).collect(),
        ]
    }

    /// A wide range scan's test case: candidates on the sphere of `radius` around `p` (as
    /// [`sphere_candidates`]), split into ranges at the sorted `cuts` (some empty, the last
    /// reaching the arrays' end), with ids `3 k mod id_modulus` (repeats, `skip` among them
    /// or not), and what the one-pair test keeps of them.
    pub(crate) struct RangeCase {
        pub(crate) p: Vec3,
        pub(crate) radius2: f32,
        pub(crate) skip: u32,
        pub(crate) ranges: Vec<(usize, usize)>,
        pub(crate) ids: Vec<u32>,
        pub(crate) xyz: [Vec<f32>; 3],
        pub(crate) expected: Vec<u32>,
    }

    impl RangeCase {
        pub(crate) fn new(
            p: Vec3,
            radius: f32,
            dirs: &[([f32; 3], i32)],
            cuts: Vec<usize>,
            skip: u32,
            id_modulus: u32,
        ) -> Self {
            let points = sphere_candidates(p, radius, dirs);
            let n = points.len();
            let mut cuts: Vec<usize> = cuts.into_iter().map(|c| c.min(n)).collect();
            cuts.push(0);
            cuts.push(n);
            cuts.sort_unstable();
            let ranges: Vec<(usize, usize)> = cuts.windows(2).map(|w| (w[0], w[1])).collect();
            let ids: Vec<u32> = (0..n as u32).map(|k| k * 3 % id_modulus).collect();
            let radius2 = radius * radius;
            let expected = ranges
                .iter()
                .flat_map(|&(s, e)| s..e)
                .filter(|&k| distance2(p, points[k]) < radius2 && ids[k] != skip)
                .map(|k| ids[k])
                .collect();
            Self {
                p,
                radius2,
                skip,
                ranges,
                ids,
                xyz: by_axis(&points),
                expected,
            }
        }

        /// The scan's query over the case's arrays.
        pub(crate) fn query(&self) -> RangeQuery<'_> {
            RangeQuery {
                p: self.p,
                radius2: self.radius2,
                skip: self.skip,
                xyz: [&self.xyz[0], &self.xyz[1], &self.xyz[2]],
                ids: &self.ids,
            }
        }
    }

    /// The one-pair form `scan_range` must equal, candidate for candidate.
    fn scan_one_by_one(p: Vec3, radius2: f32, skip: u32, points: &[Vec3], ids: &[u32]) -> Vec<u32> {
        points
            .iter()
            .zip(ids)
            .filter(|&(&q, &j)| distance2(p, q) < radius2 && j != skip)
            .map(|(_, &j)| j)
            .collect()
    }

    proptest! {
        /// Candidates on a sphere of the radius, scaled by factors within a few ulps of 1, so
        /// that the `<` test is decided by the last bit of the rounding: the four-lane scan
        /// keeps exactly the candidates the one-pair test keeps, for every remainder length.
        #[test]
        fn four_lane_scan_keeps_what_the_one_pair_test_keeps(
            centre in prop::array::uniform3(-10.0f32..10.0),
            radius in 0.01f32..1.0,
            dirs in prop::collection::vec((prop::array::uniform3(-1.0f32..1.0), -4i32..=4), 0..23),
            skip in 0u32..24,
        ) {
            let p = Vec3::from_array(centre);
            let points = sphere_candidates(p, radius, &dirs);
            let ids: Vec<u32> = (0..points.len() as u32).collect();
            let xyz = by_axis(&points);
            let radius2 = radius * radius;
            let mut room = vec![u32::MAX; points.len() + 1];
            room[0] = 7;
            let end = scan_range(p, radius2, skip, [&xyz[0], &xyz[1], &xyz[2]], &ids, &mut room[1..], 0);
            let expected = scan_one_by_one(p, radius2, skip, &points, &ids);
            prop_assert_eq!(&room[1..1 + end], &expected[..]);
            prop_assert_eq!(room[0], 7);
        }
    }
}
