//! The Wendland C2 kernel (Wendland 1995; Dehnen & Aly 2012) in 3D with support radius `h`.

use crate::error::KernelError;
use crate::kernel::checked_support;
use crate::kernel::KernelGradient;
use crate::kernel::SmoothingKernel;
use std::f64::consts::PI;

/// Wendland C2: `W = 21/(2π h³) (1 − q)⁴ (1 + 4q)`, `q = r/h < 1`.
///
/// Positive Fourier transform, so no pairing instability at large neighbour counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WendlandC2 {
    h: f32,
    h2: f32,
    inv_h: f32,
    /// `21/(2π h³)`
    sigma: f32,
    /// `−20 σ/h²`
    gradient_coeff: f32,
}

impl SmoothingKernel for WendlandC2 {
    const NAME: &'static str = "wendland-c2";

    fn new(support_radius: f32) -> Result<Self, KernelError> {
        let h = checked_support(support_radius)?;
        let sigma = 21.0 / (2.0 * PI * h.powi(3));
        Ok(Self {
            h: support_radius,
            h2: support_radius * support_radius,
            inv_h: (1.0 / h) as f32,
            sigma: sigma as f32,
            gradient_coeff: (-20.0 * sigma / (h * h)) as f32,
        })
    }

    #[inline(always)]
    fn support_radius(&self) -> f32 {
        self.h
    }

    #[inline(always)]
    fn value_r2(&self, r2: f32) -> f32 {
        let q = r2.max(0.0).sqrt() * self.inv_h;
        let a = (1.0 - q).max(0.0);
        let a2 = a * a;
        if r2 < self.h2 {
            self.sigma * (a2 * a2) * (1.0 + 4.0 * q)
        } else {
            0.0
        }
    }
}

impl KernelGradient for WendlandC2 {
    /// `g = −20 σ/h² (1 − q)³`.
    #[inline(always)]
    fn gradient_factor_r2(&self, r2: f32) -> f32 {
        let q = r2.max(0.0).sqrt() * self.inv_h;
        let a = (1.0 - q).max(0.0);
        if r2 < self.h2 {
            self.gradient_coeff * (a * a * a)
        } else {
            0.0
        }
    }
}
