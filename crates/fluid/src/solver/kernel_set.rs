//! The kernels a step uses, built once for the support radius.

use super::lanes::{LaneGradient, LaneValue};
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

impl LaneGradient for ScaledCubic {
    #[inline(always)]
    fn factor1(&self, r2: f32) -> f32 {
        self.kernel.gradient_factor_r2(r2) * self.scale
    }

    #[inline(always)]
    fn factors4(&self, r2: Vec4) -> Vec4 {
        self.kernel.gradient_factor_r2_x4(r2) * Vec4::splat(self.scale)
    }

    #[inline(always)]
    fn gradient1(&self, r: Vec3) -> Vec3 {
        self.gradient(r)
    }

    #[inline(always)]
    fn gradients4(&self, rx: Vec4, ry: Vec4, rz: Vec4) -> [Vec4; 3] {
        let g = self
            .kernel
            .gradient_factor_r2_x4(rx * rx + ry * ry + rz * rz);
        let scale = Vec4::splat(self.scale);
        [rx * g * scale, ry * g * scale, rz * g * scale]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Separations from the origin to past the support, on and off the axes.
    fn separations(h: f32) -> Vec<Vec3> {
        let mut out = vec![Vec3::ZERO];
        for k in 1..=60u8 {
            let t = f32::from(k) / 50.0 * h;
            out.push(Vec3::new(t, 0.3 * t, -0.7 * t));
            out.push(Vec3::new(0.0, -t, 0.0));
        }
        out
    }

    /// Each lane of both four-lane forms is bit for bit the one-pair form, and the one-pair
    /// gradient is antisymmetric bit for bit (so pair forces cancel exactly).
    fn check_lanes(gradient: &impl LaneGradient, h: f32) {
        let r = separations(h);
        for quad in r.chunks_exact(4) {
            let rx = Vec4::new(quad[0].x, quad[1].x, quad[2].x, quad[3].x);
            let ry = Vec4::new(quad[0].y, quad[1].y, quad[2].y, quad[3].y);
            let rz = Vec4::new(quad[0].z, quad[1].z, quad[2].z, quad[3].z);
            let factors = gradient.factors4(rx * rx + ry * ry + rz * rz).to_array();
            let [gx, gy, gz] = gradient.gradients4(rx, ry, rz);
            let (gx, gy, gz) = (gx.to_array(), gy.to_array(), gz.to_array());
            for (k, &r) in quad.iter().enumerate() {
                let one = gradient.gradient1(r);
                assert_eq!(
                    factors[k].to_bits(),
                    gradient.factor1(r.length_squared()).to_bits()
                );
                assert_eq!([gx[k], gy[k], gz[k]], one.to_array(), "at {r}");
                assert_eq!(gradient.gradient1(-r), -one);
            }
        }
    }

    #[test]
    fn gradient_lanes_are_the_one_pair_forms() {
        let (h, d) = (0.02, 0.01);
        let poly6 = Poly6::new(h).unwrap();
        check_lanes(&Spiky::new(h).unwrap(), h);
        check_lanes(&ScaledCubic::matching(&poly6, h, d).unwrap(), h);
    }
}
