//! The fill of the pair groups eight pairs (two groups) at a time with AVX2, for x86-64
//! processors that have it (picked at run time; the default build stays portable). Every
//! lane is computed by the same IEEE operations in the same order as the four-lane fill
//! ([`springsph_kernels`]' eight-lane forms are its four-lane forms eight wide), and the
//! density sum adds its terms one at a time in the same order, so the groups and sums are
//! bit for bit those of the four-lane fill.

use super::pair_group::{FillIn, FillOut, PairGroup};
use glam::Vec4;
use std::arch::x86_64::{
    __m128, __m256, _mm256_add_ps, _mm256_blendv_ps, _mm256_castps256_ps128, _mm256_cmp_ps,
    _mm256_extractf128_ps, _mm256_mul_ps, _mm256_set1_ps, _mm256_set_m128, _mm256_setzero_ps,
    _mm256_shuffle_ps, _mm256_sub_ps, _mm256_unpackhi_ps, _mm256_unpacklo_ps, _CMP_LT_OQ,
};

/// Pairs of one step: two groups.
const LANES: usize = 8;

/// Each lane's index, compared with a step's pair count for the mask of its real lanes.
const LANE_INDEX: [f32; LANES] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];

/// Lanes 0–3 and 4–7 of `v`, as the two groups' `Vec4`s.
#[target_feature(enable = "avx")]
#[inline]
fn halves(v: __m256) -> [Vec4; 2] {
    let high: __m128 = _mm256_extractf128_ps::<1>(v);
    [Vec4::from(_mm256_castps256_ps128(v)), Vec4::from(high)]
}

/// The x, y, z and w components of eight records, lane `k` from `records[j[k]]`: records
/// `j[k]` and `j[k + 4]` share a register, and each 128-bit half is transposed as
/// [`lanes4`](crate::solver::records::lanes4) transposes four records (exact shuffles).
#[target_feature(enable = "avx")]
#[inline]
fn lanes8(records: &[Vec4], j: &[u32; LANES]) -> [__m256; 4] {
    let pair = |k: usize| {
        _mm256_set_m128(
            records[j[k + 4] as usize].into(),
            records[j[k] as usize].into(),
        )
    };
    let (r0, r1, r2, r3) = (pair(0), pair(1), pair(2), pair(3));
    let (xy01, xy23) = (_mm256_unpacklo_ps(r0, r1), _mm256_unpacklo_ps(r2, r3));
    let (zw01, zw23) = (_mm256_unpackhi_ps(r0, r1), _mm256_unpackhi_ps(r2, r3));
    [
        _mm256_shuffle_ps::<0x44>(xy01, xy23),
        _mm256_shuffle_ps::<0xEE>(xy01, xy23),
        _mm256_shuffle_ps::<0x44>(zw01, zw23),
        _mm256_shuffle_ps::<0xEE>(zw01, zw23),
    ]
}

/// `pair_groups::fill_rows` eight pairs at a time: each row's neighbours are taken
/// eight at a time, the last step padded with the row's own particle (zero gradient and
/// Laplacian, no density term), and a step of at most four pairs writes one group.
#[target_feature(enable = "avx,avx2")]
pub(super) fn fill_rows8(input: FillIn<'_>, rows: std::ops::Range<usize>, out: FillOut<'_>) {
    let FillIn {
        cubic,
        self_value,
        viscosity,
        records,
        list,
        starts,
    } = input;
    let (base, first_row) = (starts[rows.start], rows.start);
    let scale = _mm256_set1_ps(cubic.scale);
    let lane_index: __m256 = bytemuck::cast(LANE_INDEX);
    let zero = _mm256_setzero_ps();
    for i in rows {
        let record = records[i];
        let (px, py, pz) = (
            _mm256_set1_ps(record.x),
            _mm256_set1_ps(record.y),
            _mm256_set1_ps(record.z),
        );
        let mut group = starts[i] - base;
        let mut sum = record.w * self_value;
        for step in list.neighbors(i).chunks(LANES) {
            let j: [u32; LANES] = std::array::from_fn(|k| step.get(k).copied().unwrap_or(i as u32));
            let [qx, qy, qz, m] = lanes8(records, &j);
            let (rx, ry, rz) = (
                _mm256_sub_ps(px, qx),
                _mm256_sub_ps(py, qy),
                _mm256_sub_ps(pz, qz),
            );
            let r2 = _mm256_add_ps(
                _mm256_add_ps(_mm256_mul_ps(rx, rx), _mm256_mul_ps(ry, ry)),
                _mm256_mul_ps(rz, rz),
            );
            let factor = cubic.kernel.gradient_factor_r2_x8(r2);
            let real = _mm256_cmp_ps::<_CMP_LT_OQ>(lane_index, _mm256_set1_ps(step.len() as f32));
            // `((r g) scale) m` in the real lanes, as the four-lane fill's `lane(g)`.
            let lane = |r: __m256| {
                let g = _mm256_mul_ps(_mm256_mul_ps(r, factor), scale);
                halves(_mm256_blendv_ps(zero, _mm256_mul_ps(g, m), real))
            };
            let ([gx0, gx1], [gy0, gy1], [gz0, gz1]) = (lane(rx), lane(ry), lane(rz));
            let laplacians =
                viscosity.map(|v| halves(_mm256_blendv_ps(zero, v.laplacian_r2_x8(r2), real)));
            let neighbors = |h: usize| -> [u32; 4] { std::array::from_fn(|k| j[4 * h + k]) };
            out.groups[group] = PairGroup {
                mass_gradient: [gx0, gy0, gz0],
                neighbors: neighbors(0),
            };
            if let Some([l0, _]) = laplacians {
                out.laplacians[group] = l0;
            }
            if step.len() > 4 {
                out.groups[group + 1] = PairGroup {
                    mass_gradient: [gx1, gy1, gz1],
                    neighbors: neighbors(1),
                };
                if let Some([_, l1]) = laplacians {
                    out.laplacians[group + 1] = l1;
                }
            }
            group += step.len().div_ceil(4);
            let values = _mm256_mul_ps(scale, cubic.kernel.value_r2_x8(r2));
            let terms: [f32; LANES] = bytemuck::cast(_mm256_mul_ps(m, values));
            for term in &terms[..step.len()] {
                sum += term;
            }
        }
        out.kernel_sums[i - first_row] = sum;
    }
}
