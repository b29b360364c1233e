//! The distance test of a candidate range sixteen candidates at a time with AVX-512, for
//! x86-64 processors that have it (the search picks it at run time; the default build stays
//! portable). Each lane's squared distance is rounded exactly as
//! [`distance2`](crate::points::distance2) rounds one pair (the same subtractions, products
//! and sums in the same order, no fused multiply-add), so the lists are bit for bit those of
//! the four- and eight-lane tests, on any processor.
//!
//! The kept candidates are packed to the front of the sixteen lanes by the processor's own
//! compress (`vpcompressd` into a register) and stored sixteen at a time, the cursor advancing
//! by the number of hits: no per-candidate branch or store, and no permutation table.

use crate::grid::{RangeQuery, SCAN_SLACK};
use crate::scan4::scan_range;
use std::arch::x86_64::{
    __m512, __m512i, __mmask16, _mm512_add_ps, _mm512_cmp_ps_mask, _mm512_cmpeq_epi32_mask,
    _mm512_maskz_compress_epi32, _mm512_mul_ps, _mm512_set1_epi32, _mm512_set1_ps, _mm512_sub_ps,
    _CMP_LT_OQ,
};

/// Lanes of one step.
pub(crate) const LANES: usize = 16;

// A step stores all sixteen lanes at the cursor: the callers' slack must hold them.
const _: () = assert!(LANES <= SCAN_SLACK);

/// Sixteen consecutive values from `values[k..]` as one register.
#[inline(always)]
fn load16(values: &[f32], k: usize) -> __m512 {
    let lanes: [f32; LANES] = values[k..k + LANES].try_into().expect("sixteen values");
    bytemuck::cast(lanes)
}

/// Sixteen consecutive indices from `ids[k..]` as one register.
#[inline(always)]
fn load16_ids(ids: &[u32], k: usize) -> __m512i {
    let lanes: [u32; LANES] = ids[k..k + LANES].try_into().expect("sixteen indices");
    bytemuck::cast(lanes)
}

/// The range scan ([`RangeScan`](crate::grid::RangeScan)) of `query`'s candidate `ranges`,
/// sixteen candidates at a time: a step may read up to fifteen candidates past a range's end
/// (whose lanes it masks off) and writes [`LANES`] entries at the cursor, so `room` needs
/// [`SCAN_SLACK`] entries past the candidates. The last candidates of the arrays, where
/// sixteen cannot be loaded, go through the four-lane [`scan_range`].
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn scan_ranges_avx512(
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
        _mm512_set1_ps(p.x),
        _mm512_set1_ps(p.y),
        _mm512_set1_ps(p.z),
    );
    let (r2, skip16) = (_mm512_set1_ps(radius2), _mm512_set1_epi32(skip as i32));
    let mut write = 0;
    for &(start, end) in ranges {
        let mut k = start;
        while k < end {
            if k + LANES > len {
                // The last candidates of the arrays: no sixteen to load.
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
            let dx = _mm512_sub_ps(px, load16(xs, k));
            let dy = _mm512_sub_ps(py, load16(ys, k));
            let dz = _mm512_sub_ps(pz, load16(zs, k));
            let d2 = _mm512_add_ps(
                _mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)),
                _mm512_mul_ps(dz, dz),
            );
            let j = load16_ids(ids, k);
            let inside: __mmask16 = _mm512_cmp_ps_mask::<_CMP_LT_OQ>(d2, r2);
            let skipped: __mmask16 = _mm512_cmpeq_epi32_mask(j, skip16);
            let in_range: __mmask16 = if end - k < LANES {
                ((1u32 << (end - k)) - 1) as u16
            } else {
                u16::MAX
            };
            let hits = inside & !skipped & in_range;
            let packed: [u32; LANES] = bytemuck::cast(_mm512_maskz_compress_epi32(hits, j));
            room[write..write + LANES].copy_from_slice(&packed);
            write += hits.count_ones() as usize;
            k += LANES;
        }
    }
    write
}

#[cfg(test)]
mod tests {
    use super::scan_ranges_avx512;
    use crate::grid::{RangeQuery, SCAN_SLACK};
    use crate::scan4::tests::RangeCase;
    use glam::Vec3;
    use proptest::prelude::*;

    /// The sixteen-lane scan where the processor has AVX-512, else `None` (the test then
    /// checks nothing: the four- and eight-lane scans have their own).
    #[multiversion::multiversion(targets("x86_64+avx512f"))]
    fn sixteen_lane_scan(
        query: &RangeQuery<'_>,
        ranges: &[(usize, usize)],
        room: &mut [u32],
    ) -> Option<usize> {
        multiversion::target::match_target! {
            // SAFETY: as in `search::query_chunk`: compiled only where the feature is on.
            "x86_64+avx512f" => {
                #[allow(unused_unsafe)]
                let kept = unsafe { scan_ranges_avx512(query, ranges, room) };
                Some(kept)
            }
            _ => {
                let _ = (query, ranges, room);
                None
            }
        }
    }

    proptest! {
        /// Candidates on a sphere of the radius, scaled by factors within a few ulps of 1 (so
        /// the `<` test is decided by the last bit of the rounding), in ranges of every length
        /// modulo sixteen, some reaching the arrays' end and some empty, with the query's own
        /// index among them or not: the sixteen-lane scan keeps exactly what the one-pair test
        /// keeps, in order, and writes nothing past its slack.
        #[test]
        fn sixteen_lane_scan_keeps_what_the_one_pair_test_keeps(
            centre in prop::array::uniform3(-10.0f32..10.0),
            radius in 0.01f32..1.0,
            dirs in prop::collection::vec((prop::array::uniform3(-1.0f32..1.0), -4i32..=4), 0..120),
            cuts in prop::collection::vec(0usize..120, 0..10),
            skip in 0u32..130,
        ) {
            let case = RangeCase::new(Vec3::from_array(centre), radius, &dirs, cuts, skip, 130);
            let n = case.ids.len();
            // A sentinel after the slack must survive.
            let mut sixteen = vec![u32::MAX; n + SCAN_SLACK + 1];
            let (room, sentinel) = sixteen.split_at_mut(n + SCAN_SLACK);
            if let Some(kept) = sixteen_lane_scan(&case.query(), &case.ranges, room) {
                prop_assert_eq!(&room[..kept], &case.expected[..]);
            }
            prop_assert_eq!(sentinel[0], u32::MAX);
        }
    }
}
