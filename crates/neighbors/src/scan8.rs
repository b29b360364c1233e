//! The distance test of a candidate range eight candidates at a time with AVX2, for x86-64
//! processors that have it (the search picks it at run time; the default build stays
//! portable). Each lane's squared distance is rounded exactly as
//! [`distance2`](crate::points::distance2) rounds one pair (the same subtractions, products
//! and sums in the same order, no fused multiply-add), so the lists are bit for bit those of
//! the four-lane test, on any processor.
//!
//! The kept candidates are packed to the front of the eight lanes by a permutation looked up
//! from the lanes' hit mask ([`PACK`]) and stored eight at a time, the cursor advancing by the
//! number of hits: no per-candidate branch or store. [`keep_within_avx2`] applies the same
//! test to a row of candidate indices (the Verlet skin's filter), loading each candidate's
//! position by its index.

use crate::grid::{RangeQuery, SCAN_SLACK};
use crate::points::keep_within_one_by_one;
use crate::scan4::scan_range;
use glam::Vec3;
use std::arch::x86_64::{
    __m256, __m256i, _mm256_add_ps, _mm256_castps128_ps256, _mm256_castsi256_ps, _mm256_cmp_ps,
    _mm256_cmpeq_epi32, _mm256_insertf128_ps, _mm256_min_epu32, _mm256_movemask_epi8,
    _mm256_movemask_ps, _mm256_mul_ps, _mm256_permutevar8x32_epi32, _mm256_set1_epi32,
    _mm256_set1_ps, _mm256_setr_ps, _mm256_shuffle_ps, _mm256_sub_ps, _mm256_unpackhi_ps,
    _mm256_unpacklo_ps, _mm_loadu_ps, _CMP_LT_OQ,
};

/// Lanes of one step.
pub(crate) const LANES: usize = 8;

// A step stores all eight lanes at the cursor: the callers' slack must hold them.
const _: () = assert!(LANES <= SCAN_SLACK);

/// For each 8-bit hit mask, the lanes of its set bits in ascending order, then zeros: the
/// permutation that packs the hits to the front.
const PACK: [[u32; LANES]; 256] = {
    let mut table = [[0u32; LANES]; 256];
    let mut mask = 0;
    while mask < 256 {
        let (mut lane, mut slot) = (0, 0);
        while lane < LANES {
            if (mask >> lane) & 1 == 1 {
                table[mask][slot] = lane as u32;
                slot += 1;
            }
            lane += 1;
        }
        mask += 1;
    }
    table
};

/// Eight consecutive values from `values[k..]` as one register.
// A build with AVX-512 everywhere scans by sixteen lanes (`scan16.rs`) and never by eight.
#[cfg_attr(target_feature = "avx512f", allow(dead_code))]
#[inline(always)]
fn load8(values: &[f32], k: usize) -> __m256 {
    let lanes: [f32; LANES] = values[k..k + LANES].try_into().expect("eight values");
    bytemuck::cast(lanes)
}

/// Eight consecutive indices from `ids[k..]` as one register.
#[inline(always)]
fn load8_ids(ids: &[u32], k: usize) -> __m256i {
    let lanes: [u32; LANES] = ids[k..k + LANES].try_into().expect("eight indices");
    bytemuck::cast(lanes)
}

/// The range scan ([`RangeScan`](crate::grid::RangeScan)) of `query`'s candidate `ranges`,
/// eight candidates at a time: a step may read up to seven candidates past a range's end
/// (whose lanes it masks off) and writes [`LANES`] entries at the cursor, so `room` needs
/// [`SCAN_SLACK`] entries past the candidates. The last candidates of the arrays, where eight
/// cannot be loaded, go through the four-lane [`scan_range`].
#[cfg_attr(target_feature = "avx512f", allow(dead_code))]
#[target_feature(enable = "avx,avx2,popcnt")]
#[inline]
pub(crate) fn scan_ranges_avx2(
    query: &RangeQuery<'_>,
    ranges: &[(usize, usize)],
    room: &mut [u32],
) -> usize {
    let RangeQuery {
        p,
        radius2,
        skip,
        xyz: [xs, ys, zs],
        ids,
    } = *query;
    let len = ids.len().min(xs.len()).min(ys.len()).min(zs.len());
    let (px, py, pz) = (
        _mm256_set1_ps(p.x),
        _mm256_set1_ps(p.y),
        _mm256_set1_ps(p.z),
    );
    let (r2, skip8) = (_mm256_set1_ps(radius2), _mm256_set1_epi32(skip as i32));
    let mut write = 0;
    for &(start, end) in ranges {
        let mut k = start;
        while k < end {
            if k + LANES > len {
                // The last candidates of the arrays: no eight to load.
                write = scan_range(
                    p,
                    radius2,
                    skip,
                    [&xs[k..end], &ys[k..end], &zs[k..end]],
                    &ids[k..end],
                    room,
                    write,
                );
                break;
            }
            let dx = _mm256_sub_ps(px, load8(xs, k));
            let dy = _mm256_sub_ps(py, load8(ys, k));
            let dz = _mm256_sub_ps(pz, load8(zs, k));
            let d2 = _mm256_add_ps(
                _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
                _mm256_mul_ps(dz, dz),
            );
            let j = load8_ids(ids, k);
            let inside = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(d2, r2)) as u32;
            let skipped =
                _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(j, skip8))) as u32;
            let in_range = if end - k < LANES {
                (1u32 << (end - k)) - 1
            } else {
                0xff
            };
            let hits = inside & !skipped & in_range;
            let order: __m256i = bytemuck::cast(PACK[hits as usize]);
            let packed: [u32; LANES] = bytemuck::cast(_mm256_permutevar8x32_epi32(j, order));
            room[write..write + LANES].copy_from_slice(&packed);
            write += hits.count_ones() as usize;
            k += LANES;
        }
    }
    write
}

/// The candidates `row` strictly closer than `√radius2` to `p`, copied into `out` from
/// `write` on, in order, eight candidates at a time (their positions read from `target` by
/// index); returns the new end. The same lists as the one-pair filter
/// ([`keep_within_one_by_one`]), with each squared distance rounded as
/// `points::distance2` rounds it. `out` needs only `row.len()` entries from `write`: a step stores
/// eight lanes at the cursor, which never runs ahead of the candidates read, and the last
/// `row.len() % 8` go one by one.
#[target_feature(enable = "avx,avx2,popcnt")]
#[inline]
pub(crate) fn keep_within_avx2(
    p: Vec3,
    row: &[u32],
    target: &[Vec3],
    radius2: f32,
    out: &mut [u32],
    write: usize,
) -> usize {
    let out = &mut out[write..write + row.len()];
    let (px, py, pz) = (
        _mm256_set1_ps(p.x),
        _mm256_set1_ps(p.y),
        _mm256_set1_ps(p.z),
    );
    let r2 = _mm256_set1_ps(radius2);
    // A candidate with a particle after it has its `x, y, z` and that particle's `x` as 16
    // readable bytes: one vector load instead of three scalar ones and their inserts.
    let coordinates = target.as_ptr().cast::<f32>();
    let has_next = target.len() >= 2;
    let last_with_next = _mm256_set1_epi32(target.len().saturating_sub(2) as u32 as i32);
    let groups = row.chunks_exact(LANES);
    let rest = groups.remainder();
    let mut kept = 0;
    for ids in groups {
        let j = load8_ids(ids, 0);
        let ids: [u32; LANES] = ids.try_into().expect("eight indices");
        // All eight at most `len − 2` (unsigned), so each load below stays in `target`.
        let all_have_next = has_next
            && _mm256_movemask_epi8(_mm256_cmpeq_epi32(_mm256_min_epu32(j, last_with_next), j))
                == -1;
        let [x, y, z] = if all_have_next {
            // SAFETY: `Vec3` is three packed `f32` (asserted below), so particle `i`'s
            // coordinates start at `coordinates + 3 i`; every index is at most `len − 2`, so
            // the 16 bytes from there end within particle `i + 1`, inside `target`.
            unsafe { gather_xyz_by_vectors(coordinates, &ids) }
        } else {
            gather_xyz_by_values(target, &ids)
        };
        let dx = _mm256_sub_ps(px, x);
        let dy = _mm256_sub_ps(py, y);
        let dz = _mm256_sub_ps(pz, z);
        let d2 = _mm256_add_ps(
            _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
            _mm256_mul_ps(dz, dz),
        );
        let hits = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(d2, r2)) as u32;
        let order: __m256i = bytemuck::cast(PACK[hits as usize]);
        let packed: [u32; LANES] = bytemuck::cast(_mm256_permutevar8x32_epi32(j, order));
        // `kept` is at most the candidates read before this group, so the eight entries
        // stored here end within the group's own slots.
        out[kept..kept + LANES].copy_from_slice(&packed);
        kept += hits.count_ones() as usize;
    }
    keep_within_one_by_one(p, rest, target, radius2, out, kept) + write
}

// `gather_xyz_by_vectors` reads a `Vec3` slice as packed `f32` triples.
const _: () = assert!(
    std::mem::size_of::<Vec3>() == 12 && std::mem::align_of::<Vec3>() == 4,
    "Vec3 must be three packed f32"
);

/// The `x`, `y` and `z` of the eight particles `ids` as three registers, lane `k` from
/// `ids[k]`: each particle's coordinates (and the next one's `x`, unused) as one 16-byte load
/// from `coordinates` (`x, y, z` of every particle end to end), then a transpose. Bounds
/// checks on the eight loads cost most of what the loads save (measured in
/// docs/performance.md, seventh session), so the caller checks the eight indices at once.
///
/// # Safety
/// The processor has AVX, and for every index `i` in `ids` the 16 bytes from
/// `coordinates + 3 i` are readable `f32`s.
#[target_feature(enable = "avx,avx2")]
#[inline]
unsafe fn gather_xyz_by_vectors(coordinates: *const f32, ids: &[u32; LANES]) -> [__m256; 3] {
    // SAFETY: the caller's contract: 16 readable bytes from each particle's `x`.
    let load = |k: usize| unsafe { _mm_loadu_ps(coordinates.add(3 * ids[k] as usize)) };
    // Rows of two particles each, `k` in the low half and `k + 4` in the high one.
    let r0 = _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(load(0)), load(4));
    let r1 = _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(load(1)), load(5));
    let r2 = _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(load(2)), load(6));
    let r3 = _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(load(3)), load(7));
    let (t0, t1) = (_mm256_unpacklo_ps(r0, r1), _mm256_unpacklo_ps(r2, r3));
    let (t2, t3) = (_mm256_unpackhi_ps(r0, r1), _mm256_unpackhi_ps(r2, r3));
    [
        _mm256_shuffle_ps::<0x44>(t0, t1),
        _mm256_shuffle_ps::<0xee>(t0, t1),
        _mm256_shuffle_ps::<0x44>(t2, t3),
    ]
}

/// [`gather_xyz_by_vectors`] one coordinate at a time, for any indices into `target`.
#[target_feature(enable = "avx,avx2")]
#[inline]
fn gather_xyz_by_values(target: &[Vec3], ids: &[u32; LANES]) -> [__m256; 3] {
    let [a, b, c, d, e, f, g, h] = [
        target[ids[0] as usize],
        target[ids[1] as usize],
        target[ids[2] as usize],
        target[ids[3] as usize],
        target[ids[4] as usize],
        target[ids[5] as usize],
        target[ids[6] as usize],
        target[ids[7] as usize],
    ];
    [
        _mm256_setr_ps(a.x, b.x, c.x, d.x, e.x, f.x, g.x, h.x),
        _mm256_setr_ps(a.y, b.y, c.y, d.y, e.y, f.y, g.y, h.y),
        _mm256_setr_ps(a.z, b.z, c.z, d.z, e.z, f.z, g.z, h.z),
    ]
}

#[cfg(test)]
mod tests {
    use super::{keep_within_avx2, scan_ranges_avx2, PACK};
    use crate::grid::{RangeQuery, SCAN_SLACK};
    use crate::points::distance2;
    use crate::scan4::four_lane_range_scan;
    use crate::scan4::tests::{sphere_candidates, RangeCase};
    use glam::Vec3;
    use proptest::prelude::*;

    #[test]
    fn each_mask_packs_its_lanes_in_order() {
        for (mask, order) in PACK.iter().enumerate() {
            let lanes: Vec<u32> = (0..8).filter(|&l| (mask >> l) & 1 == 1).collect();
            assert_eq!(&order[..lanes.len()], &lanes[..], "mask {mask:08b}");
            assert!(order[lanes.len()..].iter().all(|&l| l == 0));
        }
    }

    /// The eight-lane scan where the processor has AVX2, else `None` (the test then checks
    /// only the four-lane scan against the one-pair test).
    #[multiversion::multiversion(targets("x86_64+avx+avx2+popcnt"))]
    fn eight_lane_scan(
        query: &RangeQuery<'_>,
        ranges: &[(usize, usize)],
        room: &mut [u32],
    ) -> Option<usize> {
        multiversion::target::match_target! {
            // SAFETY: as in `search::query_chunk`: compiled only where the features are on.
            "x86_64+avx+avx2+popcnt" => {
                #[allow(unused_unsafe)]
                let kept = unsafe { scan_ranges_avx2(query, ranges, room) };
                Some(kept)
            }
            _ => {
                let _ = (query, ranges, room);
                None
            }
        }
    }

    /// The eight-lane row filter where the processor has AVX2, else `None`.
    #[multiversion::multiversion(targets("x86_64+avx+avx2+popcnt"))]
    fn eight_lane_filter(
        p: Vec3,
        row: &[u32],
        target: &[Vec3],
        radius2: f32,
        out: &mut [u32],
        write: usize,
    ) -> Option<usize> {
        multiversion::target::match_target! {
            // SAFETY: as in `search::query_chunk`: compiled only where the features are on.
            "x86_64+avx+avx2+popcnt" => {
                #[allow(unused_unsafe)]
                let end = unsafe { keep_within_avx2(p, row, target, radius2, out, write) };
                Some(end)
            }
            _ => {
                let _ = (p, row, target, radius2, out, write);
                None
            }
        }
    }

    /// Sets of one, two and three particles, rows of every index over and over: the groups
    /// that hold the last particle (which has no 16 bytes after its `x`) go the long way, and
    /// every group keeps what the one-pair test keeps.
    #[test]
    fn the_last_particle_of_a_set_is_filtered_like_the_others() {
        let p = Vec3::new(0.1, -0.2, 0.3);
        let all = [
            Vec3::new(0.15, -0.2, 0.3),
            Vec3::new(0.1, 0.9, 0.3),
            Vec3::new(0.1, -0.2, 0.35),
        ];
        for n in 1..=all.len() {
            let target = &all[..n];
            for last_only in [false, true] {
                let row: Vec<u32> = (0..19u32)
                    .map(|k| {
                        if last_only {
                            n as u32 - 1
                        } else {
                            k % n as u32
                        }
                    })
                    .collect();
                let expected: Vec<u32> = row
                    .iter()
                    .copied()
                    .filter(|&j| distance2(p, target[j as usize]) < 0.01)
                    .collect();
                let mut out = vec![0u32; row.len()];
                if let Some(end) = eight_lane_filter(p, &row, target, 0.01, &mut out, 0) {
                    assert_eq!(&out[..end], &expected[..], "{n} particles");
                }
            }
        }
    }

    proptest! {
        /// Candidates on a sphere of the radius, scaled by factors within a few ulps of 1 (so
        /// the `<` test is decided by the last bit of the rounding), in ranges of every length
        /// modulo eight, some reaching the arrays' end and some empty, with the query's own
        /// index among them or not: the eight-lane scan keeps exactly what the four-lane scan
        /// and the one-pair test keep, in order, and writes nothing past its slack.
        #[test]
        fn eight_lane_scan_keeps_what_the_one_pair_test_keeps(
            centre in prop::array::uniform3(-10.0f32..10.0),
            radius in 0.01f32..1.0,
            dirs in prop::collection::vec((prop::array::uniform3(-1.0f32..1.0), -4i32..=4), 0..70),
            cuts in prop::collection::vec(0usize..70, 0..8),
            skip in 0u32..80,
        ) {
            let case = RangeCase::new(Vec3::from_array(centre), radius, &dirs, cuts, skip, 80);
            let (n, query, ranges, expected) = (case.ids.len(), case.query(), &case.ranges, &case.expected);
            let mut four = vec![u32::MAX; n + SCAN_SLACK];
            let kept = four_lane_range_scan(&query, ranges, &mut four);
            prop_assert_eq!(&four[..kept], &expected[..]);
            // A sentinel after the slack must survive.
            let mut eight = vec![u32::MAX; n + SCAN_SLACK + 1];
            let (room, sentinel) = eight.split_at_mut(n + SCAN_SLACK);
            if let Some(kept) = eight_lane_scan(&query, ranges, room) {
                prop_assert_eq!(&room[..kept], &expected[..]);
            }
            prop_assert_eq!(sentinel[0], u32::MAX);
        }

        /// A row of candidate indices (any length, repeats, any order) into points on a
        /// sphere of the radius, scaled within a few ulps of 1: the eight-lane filter keeps
        /// exactly the candidates the one-pair test keeps, in order, after what `out` already
        /// holds, and writes nothing past the row's length.
        #[test]
        fn eight_lane_filter_keeps_what_the_one_pair_test_keeps(
            centre in prop::array::uniform3(-10.0f32..10.0),
            radius in 0.01f32..1.0,
            dirs in prop::collection::vec((prop::array::uniform3(-1.0f32..1.0), -4i32..=4), 1..40),
            row in prop::collection::vec(0usize..1000, 0..70),
            write in 0usize..5,
        ) {
            let p = Vec3::from_array(centre);
            let points = sphere_candidates(p, radius, &dirs);
            let row: Vec<u32> = row.iter().map(|&j| (j % points.len()) as u32).collect();
            let expected: Vec<u32> = row
                .iter()
                .copied()
                .filter(|&j| distance2(p, points[j as usize]) < radius * radius)
                .collect();
            let mut out = vec![7u32; write + row.len() + 1];
            let (room, sentinel) = out.split_at_mut(write + row.len());
            if let Some(end) = eight_lane_filter(p, &row, &points, radius * radius, room, write) {
                prop_assert_eq!(&room[write..end], &expected[..]);
                prop_assert!(room[..write].iter().all(|&v| v == 7));
            }
            prop_assert_eq!(sentinel[0], 7);
        }
    }
}
