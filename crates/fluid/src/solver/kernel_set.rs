//! The kernels a step uses, built once for the support radius.

use super::lanes::LaneValue;
use crate::error::FluidError;
use glam::{Vec3, Vec4};
use springsph_kernels::{CubicSpline, KernelGradient, Poly6, SmoothingKernel, Spiky, Viscosity};

/// The kernels a WCSPH step uses, built once for the support radius.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Kernels {
    pub(crate) poly6: Poly6,
    pub(crate) spiky: Spiky,
    pub(crate) viscosity: Viscosity,
    /// The incompressible solver's kernel: density and every gradient from one kernel, so the
    /// predicted density change is the derivative of the density sum.
    pub(crate) cubic: ScaledCubic,
}

/// The cubic spline scaled so that an interior particle of a lattice of spacing `d` sums to
/// the same density as with poly6 (the kernel the particle masses are calibrated for):
/// `W = scale · W_cubic`, `∇W = scale · ∇W_cubic`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ScaledCubic {
    pub(crate) kernel: CubicSpline,
    pub(crate) scale: f32,
}

impl ScaledCubic {
    pub(crate) fn matching(
        poly6: &springsph_kernels::Poly6,
        support_radius: f32,
        spacing: f32,
    ) -> Result<Self, FluidError> {
        let kernel = CubicSpline::new(support_radius)?;
        let reach = (support_radius / spacing).ceil() as i32;
        let (mut sum_cubic, mut sum_poly6) = (0.0f64, 0.0f64);
        for i in -reach..=reach {
            for j in -reach..=reach {
                for k in -reach..=reach {
                    let r = Vec3::new(i as f32, j as f32, k as f32) * spacing;
                    sum_cubic += f64::from(kernel.value(r));
                    sum_poly6 += f64::from(poly6.value(r));
                }
            }
        }
        Ok(Self {
            kernel,
            scale: (sum_poly6 / sum_cubic) as f32,
        })
    }

    #[inline(always)]
    pub(crate) fn value(&self, r: Vec3) -> f32 {
        self.scale * self.kernel.value(r)
    }

    #[inline(always)]
    pub(crate) fn gradient(&self, r: Vec3) -> Vec3 {
        self.kernel.gradient(r) * self.scale
    }
}

impl LaneValue for ScaledCubic {
    #[inline(always)]
    fn values4(&self, r2: Vec4) -> Vec4 {
        Vec4::splat(self.scale) * self.kernel.value_r2_x4(r2)
    }

    #[inline(always)]
    fn value1(&self, r: Vec3) -> f32 {
        self.value(r)
    }
}
