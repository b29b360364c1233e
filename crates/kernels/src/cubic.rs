//! The cubic B-spline kernel (Monaghan 1992), written with support radius `h` (`q = r/h`).

use crate::error::KernelError;
use crate::kernel::checked_support;
use crate::kernel::KernelGradient;
use crate::kernel::SmoothingKernel;
use glam::Vec4;
use std::f64::consts::PI;

/// Cubic spline: `W = σ (6q³ − 6q² + 1)` for `q ≤ ½`, `σ · 2(1 − q)³` for `½ < q < 1`,
/// `σ = 8/(π h³)`, `q = r/h`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubicSpline {
    h: f32,
    h2: f32,
    inv_h: f32,
    /// `8/(π h³)`
    sigma: f32,
    /// `σ/h²`, the gradient factor scale.
    sigma_inv_h2: f32,
}

impl SmoothingKernel for CubicSpline {
    const NAME: &'static str = "cubic-spline";

    fn new(support_radius: f32) -> Result<Self, KernelError> {
        let h = checked_support(support_radius)?;
        let sigma = 8.0 / (PI * h.powi(3));
        Ok(Self {
            h: support_radius,
            h2: support_radius * support_radius,
            inv_h: (1.0 / h) as f32,
            sigma: sigma as f32,
            sigma_inv_h2: (sigma / (h * h)) as f32,
        })
    }

    #[inline(always)]
    fn support_radius(&self) -> f32 {
        self.h
    }

    #[inline(always)]
    fn value_r2(&self, r2: f32) -> f32 {
        let q = r2.max(0.0).sqrt() * self.inv_h;
        let one_minus_q = 1.0 - q;
        let inner = 1.0 - 6.0 * q * q * one_minus_q;
        let outer = 2.0 * one_minus_q * one_minus_q * one_minus_q;
        let w = if q <= 0.5 { inner } else { outer };
        if r2 < self.h2 {
            self.sigma * w
        } else {
            0.0
        }
    }
}

impl KernelGradient for CubicSpline {
    /// `g = σ/h² (18q − 12)` for `q ≤ ½`, `−6 σ/h² (1 − q)²/q` for `½ < q < 1`.
    #[inline(always)]
    fn gradient_factor_r2(&self, r2: f32) -> f32 {
        let q = r2.max(0.0).sqrt() * self.inv_h;
        let one_minus_q = 1.0 - q;
        let inner = 18.0 * q - 12.0;
        let outer = -6.0 * one_minus_q * one_minus_q / q;
        let g = if q <= 0.5 { inner } else { outer };
        if r2 < self.h2 {
            self.sigma_inv_h2 * g
        } else {
            0.0
        }
    }
}

impl CubicSpline {
    /// `(1/h, h², σ, σ/h²)`, for the eight-lane forms.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) fn coefficients(&self) -> (f32, f32, f32, f32) {
        (self.inv_h, self.h2, self.sigma, self.sigma_inv_h2)
    }
}

/// Four pairs at a time, for the neighbour loops: each lane is bit-for-bit the scalar function
/// of the same `r²` (see the Müller kernels' four-lane forms).
impl CubicSpline {
    /// [`SmoothingKernel::value_r2`] of four squared distances.
    #[inline(always)]
    pub fn value_r2_x4(&self, r2: Vec4) -> Vec4 {
        let q = crate::kernel::sqrt_x4(r2.max(Vec4::ZERO)) * Vec4::splat(self.inv_h);
        let one_minus_q = Vec4::ONE - q;
        let inner = Vec4::ONE - Vec4::splat(6.0) * q * q * one_minus_q;
        let outer = Vec4::splat(2.0) * one_minus_q * one_minus_q * one_minus_q;
        let w = Vec4::select(q.cmple(Vec4::splat(0.5)), inner, outer);
        Vec4::select(
            r2.cmplt(Vec4::splat(self.h2)),
            Vec4::splat(self.sigma) * w,
            Vec4::ZERO,
        )
    }

    /// [`KernelGradient::gradient_factor_r2`] of four squared distances.
    #[inline(always)]
    pub fn gradient_factor_r2_x4(&self, r2: Vec4) -> Vec4 {
        let q = crate::kernel::sqrt_x4(r2.max(Vec4::ZERO)) * Vec4::splat(self.inv_h);
        let one_minus_q = Vec4::ONE - q;
        let inner = Vec4::splat(18.0) * q - Vec4::splat(12.0);
        let outer = Vec4::splat(-6.0) * one_minus_q * one_minus_q / q;
        let g = Vec4::select(q.cmple(Vec4::splat(0.5)), inner, outer);
        Vec4::select(
            r2.cmplt(Vec4::splat(self.h2)),
            Vec4::splat(self.sigma_inv_h2) * g,
            Vec4::ZERO,
        )
    }
}
