//! Eight pairs at a time with AVX, for x86-64 callers compiled for it (at run time, through
//! `#[target_feature]` or the `multiversion` crate; the default build stays portable). Each
//! lane is bit for bit the four-lane form of the same `r²`: the same IEEE operations in the
//! same order, eight wide (`vsqrtps` and `vdivps` round like `sqrtps` and `divps`, and no
//! multiply-add is fused), so a loop may take its pairs eight at a time without changing its
//! results.
//!
//! # Safety
//! The functions are `#[target_feature(enable = "avx")]`: code compiled with AVX (a
//! `#[target_feature]` function with it, or a `multiversion` clone for it) calls them safely.
//! Elsewhere a call needs `unsafe`, and the caller must know that the processor has AVX.

use crate::cubic::CubicSpline;
use crate::muller::Viscosity;
use std::arch::x86_64::{
    __m256, _mm256_blendv_ps, _mm256_cmp_ps, _mm256_div_ps, _mm256_max_ps, _mm256_mul_ps,
    _mm256_set1_ps, _mm256_setzero_ps, _mm256_sqrt_ps, _mm256_sub_ps, _CMP_LE_OQ, _CMP_LT_OQ,
};

/// `√max(r², 0)` of eight squared distances, as [`sqrt_x4`](crate::sqrt_x4) takes it.
#[target_feature(enable = "avx")]
#[inline]
fn distance_x8(r2: __m256) -> __m256 {
    _mm256_sqrt_ps(_mm256_max_ps(r2, _mm256_setzero_ps()))
}

/// `value` where `r2 < h2`, else zero: the support test of every form.
#[target_feature(enable = "avx")]
#[inline]
fn inside_support(r2: __m256, h2: f32, value: __m256) -> __m256 {
    let inside = _mm256_cmp_ps::<_CMP_LT_OQ>(r2, _mm256_set1_ps(h2));
    _mm256_blendv_ps(_mm256_setzero_ps(), value, inside)
}

impl CubicSpline {
    /// [`value_r2_x4`](Self::value_r2_x4) of eight squared distances.
    ///
    /// # Safety
    /// See the module's doc: the processor must have AVX.
    #[target_feature(enable = "avx")]
    #[inline]
    pub fn value_r2_x8(&self, r2: __m256) -> __m256 {
        let (inv_h, h2, sigma, _) = self.coefficients();
        let one = _mm256_set1_ps(1.0);
        let q = _mm256_mul_ps(distance_x8(r2), _mm256_set1_ps(inv_h));
        let one_minus_q = _mm256_sub_ps(one, q);
        let six_q_q = _mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(6.0), q), q);
        let inner = _mm256_sub_ps(one, _mm256_mul_ps(six_q_q, one_minus_q));
        let two_a = _mm256_mul_ps(_mm256_set1_ps(2.0), one_minus_q);
        let outer = _mm256_mul_ps(_mm256_mul_ps(two_a, one_minus_q), one_minus_q);
        let near = _mm256_cmp_ps::<_CMP_LE_OQ>(q, _mm256_set1_ps(0.5));
        let w = _mm256_blendv_ps(outer, inner, near);
        inside_support(r2, h2, _mm256_mul_ps(_mm256_set1_ps(sigma), w))
    }

    /// [`gradient_factor_r2_x4`](Self::gradient_factor_r2_x4) of eight squared distances.
    ///
    /// # Safety
    /// See the module's doc: the processor must have AVX.
    #[target_feature(enable = "avx")]
    #[inline]
    pub fn gradient_factor_r2_x8(&self, r2: __m256) -> __m256 {
        let (inv_h, h2, _, sigma_inv_h2) = self.coefficients();
        let q = _mm256_mul_ps(distance_x8(r2), _mm256_set1_ps(inv_h));
        let one_minus_q = _mm256_sub_ps(_mm256_set1_ps(1.0), q);
        let inner = _mm256_sub_ps(_mm256_mul_ps(_mm256_set1_ps(18.0), q), _mm256_set1_ps(12.0));
        let six_a = _mm256_mul_ps(_mm256_set1_ps(-6.0), one_minus_q);
        let outer = _mm256_div_ps(_mm256_mul_ps(six_a, one_minus_q), q);
        let near = _mm256_cmp_ps::<_CMP_LE_OQ>(q, _mm256_set1_ps(0.5));
        let g = _mm256_blendv_ps(outer, inner, near);
        inside_support(r2, h2, _mm256_mul_ps(_mm256_set1_ps(sigma_inv_h2), g))
    }
}

impl Viscosity {
    /// [`laplacian_r2_x4`](Self::laplacian_r2_x4) of eight squared distances.
    ///
    /// # Safety
    /// See the module's doc: the processor must have AVX.
    #[target_feature(enable = "avx")]
    #[inline]
    pub fn laplacian_r2_x8(&self, r2: __m256) -> __m256 {
        let (h, h2, laplacian_coeff) = self.laplacian_coefficients();
        let x = _mm256_max_ps(
            _mm256_sub_ps(_mm256_set1_ps(h), distance_x8(r2)),
            _mm256_setzero_ps(),
        );
        inside_support(r2, h2, _mm256_mul_ps(_mm256_set1_ps(laplacian_coeff), x))
    }
}
