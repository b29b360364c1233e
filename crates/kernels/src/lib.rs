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
//! `kernels` criterion bench). Four-lane forms (`*_x4`, `glam::Vec4`) serve the pair loops
//! that take four pairs at a time; on x86-64 the cubic spline and the viscosity Laplacian also
//! have eight-lane AVX forms (`*_x8`, for callers compiled for AVX). Every lane of them is bit
//! for bit the one-pair form.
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
#![warn(missing_docs)]

mod cubic;
mod error;
mod kernel;
#[cfg(target_arch = "x86_64")]
mod lanes8;
mod muller;
mod wendland;

pub use cubic::CubicSpline;
pub use error::KernelError;
pub use kernel::{sqrt_x4, KernelGradient, KernelLaplacian, SmoothingKernel};
pub use muller::{Poly6, Spiky, Viscosity};
pub use wendland::WendlandC2;

#[cfg(test)]
mod tests;
