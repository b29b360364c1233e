//! What every kernel is: the value, gradient and Laplacian traits, and the checks and
//! four-lane square root they share.

use crate::error::KernelError;
use glam::Vec3;

/// Lane-wise correctly rounded square root, each lane exactly `f32::sqrt` (the optimiser turns
/// it into one `sqrtps` on x86-64): the root the kernels' four-lane forms use, for callers
/// whose own four-lane terms must round like their one-pair forms.
#[inline(always)]
pub fn sqrt_x4(x: glam::Vec4) -> glam::Vec4 {
    glam::Vec4::from_array(x.to_array().map(f32::sqrt))
}

/// A radially symmetric 3D smoothing kernel `W(r, h)` with compact support `h`.
pub trait SmoothingKernel: Copy + Send + Sync + std::fmt::Debug {
    /// Short name of the kernel, e.g. `"poly6"`.
    const NAME: &'static str;

    /// Builds the kernel for support radius `h` (metres), precomputing its constants.
    fn new(support_radius: f32) -> Result<Self, KernelError>;

    /// The support radius `h` in metres.
    fn support_radius(&self) -> f32;

    /// `W` from the squared distance `r² = |r_ij|²` (m²); zero for `r² ≥ h²`.
    fn value_r2(&self, r2: f32) -> f32;

    /// `W(r_ij)` from the pair vector `r_ij = r_i − r_j`.
    #[inline(always)]
    fn value(&self, r_ij: Vec3) -> f32 {
        self.value_r2(r_ij.length_squared())
    }

    /// `out[k] = W(r2[k])` over a slice of squared distances.
    ///
    /// Returns [`KernelError::LengthMismatch`] if the slices differ in length.
    #[inline]
    fn values_r2(&self, r2: &[f32], out: &mut [f32]) -> Result<(), KernelError> {
        check_lengths(r2.len(), out.len())?;
        for (o, &x) in out.iter_mut().zip(r2) {
            *o = self.value_r2(x);
        }
        Ok(())
    }
}

/// A kernel with a gradient `∇W(r_ij) = g(|r_ij|²) · r_ij`.
pub trait KernelGradient: SmoothingKernel {
    /// The gradient factor `g = (1/r) dW/dr` (1/m⁵) from the squared distance; zero for
    /// `r² ≥ h²` and, where `dW/dr` does not vanish at the origin, for `r² = 0`.
    fn gradient_factor_r2(&self, r2: f32) -> f32;

    /// `∇W(r_ij)` (1/m⁴), antisymmetric bit for bit: `gradient(-r) == -gradient(r)`.
    #[inline(always)]
    fn gradient(&self, r_ij: Vec3) -> Vec3 {
        r_ij * self.gradient_factor_r2(r_ij.length_squared())
    }

    /// `out[k] = g(r2[k])` over a slice of squared distances.
    ///
    /// Returns [`KernelError::LengthMismatch`] if the slices differ in length.
    #[inline]
    fn gradient_factors_r2(&self, r2: &[f32], out: &mut [f32]) -> Result<(), KernelError> {
        check_lengths(r2.len(), out.len())?;
        for (o, &x) in out.iter_mut().zip(r2) {
            *o = self.gradient_factor_r2(x);
        }
        Ok(())
    }
}

/// A kernel with a Laplacian `∇²W`.
pub trait KernelLaplacian: SmoothingKernel {
    /// `∇²W` (1/m⁵) from the squared distance; zero for `r² ≥ h²`.
    fn laplacian_r2(&self, r2: f32) -> f32;

    /// `∇²W(r_ij)` from the pair vector.
    #[inline(always)]
    fn laplacian(&self, r_ij: Vec3) -> f32 {
        self.laplacian_r2(r_ij.length_squared())
    }

    /// `out[k] = ∇²W(r2[k])` over a slice of squared distances.
    ///
    /// Returns [`KernelError::LengthMismatch`] if the slices differ in length.
    #[inline]
    fn laplacians_r2(&self, r2: &[f32], out: &mut [f32]) -> Result<(), KernelError> {
        check_lengths(r2.len(), out.len())?;
        for (o, &x) in out.iter_mut().zip(r2) {
            *o = self.laplacian_r2(x);
        }
        Ok(())
    }
}

#[inline]
pub(crate) fn check_lengths(input: usize, output: usize) -> Result<(), KernelError> {
    if input == output {
        Ok(())
    } else {
        Err(KernelError::LengthMismatch { input, output })
    }
}

/// Validates a support radius and returns it in `f64` for computing constants.
#[inline]
pub(crate) fn checked_support(h: f32) -> Result<f64, KernelError> {
    if h.is_finite() && h > 0.0 {
        Ok(f64::from(h))
    } else {
        Err(KernelError::InvalidSupportRadius(h))
    }
}
