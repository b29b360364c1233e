//! SPH smoothing kernels for springsph.
//!
//! The kernels of Müller, Charypar & Gross 2003 ([`Poly6`], [`Spiky`], [`Viscosity`]) that the
//! paper (`shared/paper.md`, eqs. 3 and 5 and the viscosity term) builds on, plus the
//! [`CubicSpline`] and [`WendlandC2`] kernels so that solvers can be compared on speed against
//! error. All are three-dimensional with compact support radius `h`: every value, gradient and
//! Laplacian is exactly zero for `r ≥ h`.
//!
//! A kernel is a small [`Copy`] value built once for a support radius, with its normalisation
//! constants precomputed. The traits [`SmoothingKernel`], [`KernelGradient`] and
//! [`KernelLaplacian`] are used generically (monomorphised), never through function pointers, so
//! the evaluation inlines into the caller's neighbour loop. Each evaluation exists in three forms:
//! from a squared distance (`*_r2`), from a pair vector `r_ij = r_i − r_j`, and over slices of
//! squared distances (structure-of-arrays input) in loops the compiler vectorises (see the
//! `kernels` criterion bench).
//!
//! # Precision
//! Particle data in springsph is stored in `f32`: positions of a domain of a few metres resolved
//! to sub-millimetre spacing need ~7 significant digits, which `f32` has, while halving memory
//! traffic, the bottleneck of neighbour loops, and doubling SIMD width. The normalisation
//! constants (e.g. `315/(64 π h⁹)`) are computed in `f64` and rounded once to `f32`, so that
//! `h⁹` neither under- nor overflows for `h` in `[1e-3, 10]` m. Reductions over many particles
//! (energy, momentum) are the callers' business and are done in `f64` there.
//!
//! # Gradient convention
//! Gradients are computed as `∇W(r) = g(|r|²) · r` where `g = (1/r) dW/dr` is the *gradient
//! factor*. Because `|−r|² == |r|²` bit for bit and IEEE negation is exact, `∇W(−r) == −∇W(r)`
//! bit for bit, which makes pairwise forces `F_ij = −F_ji` exactly and conserves momentum. Where
//! `dW/dr` does not vanish at `r = 0` (spiky, viscosity) the direction is undefined there and the
//! gradient is defined as zero: coincident particles exert no gradient force on each other.
//!
//! # Example
//! ```
//! use springsph_kernels::{KernelGradient, Poly6, SmoothingKernel, Spiky};
//! use glam::Vec3;
//!
//! let h = 0.02; // support radius in metres
//! let poly6 = Poly6::new(h)?;
//! let spiky = Spiky::new(h)?;
//! let r_ij = Vec3::new(0.005, 0.0, 0.0);
//! assert!(poly6.value(r_ij) > 0.0);
//! // The spiky gradient points from j towards i times a negative factor (W decreases with r).
//! assert!(spiky.gradient(r_ij).x < 0.0);
//! assert_eq!(spiky.gradient(-r_ij), -spiky.gradient(r_ij));
//! // Outside the support everything vanishes.
//! assert_eq!(poly6.value_r2(h * h), 0.0);
//!
//! // Slice form over squared distances (structure of arrays).
//! let r2 = [0.0, 1e-4, 4e-4];
//! let mut w = [0.0; 3];
//! poly6.values_r2(&r2, &mut w)?;
//! assert_eq!(w[2], 0.0);
//! # Ok::<(), springsph_kernels::KernelError>(())
//! ```

use glam::Vec3;

mod cubic;
mod muller;
mod wendland;

pub use cubic::CubicSpline;
pub use muller::{Poly6, Spiky, Viscosity};
pub use wendland::WendlandC2;

/// Lane-wise correctly rounded square root, each lane exactly `f32::sqrt` (the optimiser turns
/// it into one `sqrtps` on x86-64): the root the kernels' four-lane forms use, for callers
/// whose own four-lane terms must round like their one-pair forms.
#[inline(always)]
pub fn sqrt_x4(x: glam::Vec4) -> glam::Vec4 {
    glam::Vec4::from_array(x.to_array().map(f32::sqrt))
}

/// Errors from building or evaluating kernels.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KernelError {
    /// The support radius must be finite and strictly positive (metres).
    #[error("kernel support radius must be finite and > 0 m, got {0}")]
    InvalidSupportRadius(f32),
    /// A slice evaluation got input and output slices of different lengths.
    #[error("slice lengths differ: {input} inputs but {output} outputs")]
    LengthMismatch {
        /// Length of the input slice.
        input: usize,
        /// Length of the output slice.
        output: usize,
    },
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
fn check_lengths(input: usize, output: usize) -> Result<(), KernelError> {
    if input == output {
        Ok(())
    } else {
        Err(KernelError::LengthMismatch { input, output })
    }
}

/// Validates a support radius and returns it in `f64` for computing constants.
#[inline]
fn checked_support(h: f32) -> Result<f64, KernelError> {
    if h.is_finite() && h > 0.0 {
        Ok(f64::from(h))
    } else {
        Err(KernelError::InvalidSupportRadius(h))
    }
}

#[cfg(test)]
mod tests;
