//! The three kernels of Müller, Charypar & Gross 2003 (paper.md, "Kernels in 3D").

use crate::error::KernelError;
use crate::kernel::checked_support;
use crate::kernel::KernelGradient;
use crate::kernel::KernelLaplacian;
use crate::kernel::SmoothingKernel;
use glam::Vec4;
use std::f64::consts::PI;

/// `W_poly6(r) = 315/(64 π h⁹) (h² − r²)³`: density summation (paper eq. 3).
///
/// Has a value, gradient and Laplacian; needs no square root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poly6 {
    h: f32,
    h2: f32,
    /// `315/(64 π h⁹)`
    value_coeff: f32,
    /// `−6 · 315/(64 π h⁹) = −945/(32 π h⁹)`, shared by the gradient and the Laplacian.
    gradient_coeff: f32,
}

impl SmoothingKernel for Poly6 {
    const NAME: &'static str = "poly6";

    fn new(support_radius: f32) -> Result<Self, KernelError> {
        let h = checked_support(support_radius)?;
        let c = 315.0 / (64.0 * PI * h.powi(9));
        Ok(Self {
            h: support_radius,
            h2: support_radius * support_radius,
            value_coeff: c as f32,
            gradient_coeff: (-6.0 * c) as f32,
        })
    }

    #[inline(always)]
    fn support_radius(&self) -> f32 {
        self.h
    }

    #[inline(always)]
    fn value_r2(&self, r2: f32) -> f32 {
        let x = self.h2 - r2;
        if r2 < self.h2 {
            self.value_coeff * (x * x * x)
        } else {
            0.0
        }
    }
}

impl KernelGradient for Poly6 {
    #[inline(always)]
    fn gradient_factor_r2(&self, r2: f32) -> f32 {
        let x = self.h2 - r2;
        if r2 < self.h2 {
            self.gradient_coeff * (x * x)
        } else {
            0.0
        }
    }
}

impl KernelLaplacian for Poly6 {
    /// `∇²W = −945/(32 π h⁹) (h² − r²)(3h² − 7r²)`.
    #[inline(always)]
    fn laplacian_r2(&self, r2: f32) -> f32 {
        let x = self.h2 - r2;
        if r2 < self.h2 {
            self.gradient_coeff * x * (3.0 * self.h2 - 7.0 * r2)
        } else {
            0.0
        }
    }
}

/// `W_spiky(r) = 15/(π h⁶) (h − r)³`, gradient `−45/(π h⁶) (h − r)² r̂`: pressure (paper eq. 5).
///
/// Its gradient does not vanish at `r → 0`, which keeps close particles apart; at `r = 0`
/// exactly the gradient is defined as zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spiky {
    h: f32,
    h2: f32,
    /// `15/(π h⁶)`
    value_coeff: f32,
    /// `−45/(π h⁶)`
    gradient_coeff: f32,
}

impl SmoothingKernel for Spiky {
    const NAME: &'static str = "spiky";

    fn new(support_radius: f32) -> Result<Self, KernelError> {
        let h = checked_support(support_radius)?;
        let c = 15.0 / (PI * h.powi(6));
        Ok(Self {
            h: support_radius,
            h2: support_radius * support_radius,
            value_coeff: c as f32,
            gradient_coeff: (-3.0 * c) as f32,
        })
    }

    #[inline(always)]
    fn support_radius(&self) -> f32 {
        self.h
    }

    #[inline(always)]
    fn value_r2(&self, r2: f32) -> f32 {
        let x = (self.h - r2.max(0.0).sqrt()).max(0.0);
        let w = self.value_coeff * (x * x * x);
        if r2 < self.h2 {
            w
        } else {
            0.0
        }
    }
}

impl KernelGradient for Spiky {
    #[inline(always)]
    fn gradient_factor_r2(&self, r2: f32) -> f32 {
        let r = r2.max(0.0).sqrt();
        let x = self.h - r;
        if r2 < self.h2 && r2 > 0.0 {
            self.gradient_coeff * (x * x) / r
        } else {
            0.0
        }
    }
}

/// `W_visc(r) = 15/(2π h³) (−r³/(2h³) + r²/h² + h/(2r) − 1)`, Laplacian `45/(π h⁶) (h − r)`:
/// the viscosity force of the paper.
///
/// The value is singular at `r = 0` (it returns `+∞` there); only the Laplacian is meant for
/// force computation. The gradient is provided for completeness and is zero at `r = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Viscosity {
    h: f32,
    h2: f32,
    /// `15/(2π h³)`
    value_coeff: f32,
    inv_h2: f32,
    inv_h3: f32,
    /// `45/(π h⁶)`
    laplacian_coeff: f32,
}

impl SmoothingKernel for Viscosity {
    const NAME: &'static str = "viscosity";

    fn new(support_radius: f32) -> Result<Self, KernelError> {
        let h = checked_support(support_radius)?;
        Ok(Self {
            h: support_radius,
            h2: support_radius * support_radius,
            value_coeff: (15.0 / (2.0 * PI * h.powi(3))) as f32,
            inv_h2: (1.0 / (h * h)) as f32,
            inv_h3: (1.0 / h.powi(3)) as f32,
            laplacian_coeff: (45.0 / (PI * h.powi(6))) as f32,
        })
    }

    #[inline(always)]
    fn support_radius(&self) -> f32 {
        self.h
    }

    #[inline(always)]
    fn value_r2(&self, r2: f32) -> f32 {
        let r2 = r2.max(0.0);
        let r = r2.sqrt();
        let poly = -0.5 * r2 * r * self.inv_h3 + r2 * self.inv_h2 + 0.5 * self.h / r - 1.0;
        if r2 < self.h2 {
            // Rounding near r = h can make the bracket a few ulp negative.
            self.value_coeff * poly.max(0.0)
        } else {
            0.0
        }
    }
}

impl KernelGradient for Viscosity {
    /// `g = 15/(2π h³) (−3r/(2h³) + 2/h² − h/(2r³))`.
    #[inline(always)]
    fn gradient_factor_r2(&self, r2: f32) -> f32 {
        let r = r2.max(0.0).sqrt();
        let g = -1.5 * r * self.inv_h3 + 2.0 * self.inv_h2 - 0.5 * self.h / (r2 * r);
        if r2 < self.h2 && r2 > 0.0 {
            self.value_coeff * g.min(0.0)
        } else {
            0.0
        }
    }
}

impl Viscosity {
    /// `(h, h², 45/(π h⁶))`, for the eight-lane Laplacian.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) fn laplacian_coefficients(&self) -> (f32, f32, f32) {
        (self.h, self.h2, self.laplacian_coeff)
    }
}

impl KernelLaplacian for Viscosity {
    #[inline(always)]
    fn laplacian_r2(&self, r2: f32) -> f32 {
        let x = (self.h - r2.max(0.0).sqrt()).max(0.0);
        let l = self.laplacian_coeff * x;
        if r2 < self.h2 {
            l
        } else {
            0.0
        }
    }
}

/// Four pairs at a time, for the neighbour loops: each lane is bit-for-bit the scalar
/// function of the same `r²` (the same operations in the same order; SSE2 `sqrtps`/`divps` round
/// like their scalar forms), so a loop may batch its pairs without changing its results.
impl Poly6 {
    /// [`SmoothingKernel::value_r2`] of four squared distances.
    #[inline(always)]
    pub fn value_r2_x4(&self, r2: Vec4) -> Vec4 {
        let x = Vec4::splat(self.h2) - r2;
        let w = Vec4::splat(self.value_coeff) * (x * x * x);
        Vec4::select(r2.cmplt(Vec4::splat(self.h2)), w, Vec4::ZERO)
    }
}

impl Spiky {
    /// [`KernelGradient::gradient_factor_r2`] of four squared distances.
    #[inline(always)]
    pub fn gradient_factor_r2_x4(&self, r2: Vec4) -> Vec4 {
        let r = crate::kernel::sqrt_x4(r2.max(Vec4::ZERO));
        let x = Vec4::splat(self.h) - r;
        let g = Vec4::splat(self.gradient_coeff) * (x * x) / r;
        let inside = r2.cmplt(Vec4::splat(self.h2)) & r2.cmpgt(Vec4::ZERO);
        Vec4::select(inside, g, Vec4::ZERO)
    }
}

impl Viscosity {
    /// [`KernelLaplacian::laplacian_r2`] of four squared distances.
    #[inline(always)]
    pub fn laplacian_r2_x4(&self, r2: Vec4) -> Vec4 {
        let x = (Vec4::splat(self.h) - crate::kernel::sqrt_x4(r2.max(Vec4::ZERO))).max(Vec4::ZERO);
        let l = Vec4::splat(self.laplacian_coeff) * x;
        Vec4::select(r2.cmplt(Vec4::splat(self.h2)), l, Vec4::ZERO)
    }
}
