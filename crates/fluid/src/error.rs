//! The fluid crate's error type and the checks of its inputs.

use rayon::prelude::*;
use springsph_kernels::KernelError;
use springsph_neighbors::SearchError;

/// Errors of the fluid crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FluidError {
    /// A parameter outside its valid range.
    #[error("invalid parameter `{name}` = {value}: {rule}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// SoA arrays of different lengths.
    #[error("array `{name}` has {found} entries, expected {expected}")]
    LengthMismatch {
        /// Which array.
        name: &'static str,
        /// The expected length.
        expected: usize,
        /// The length found.
        found: usize,
    },
    /// A non-finite value appeared: the simulation blew up.
    #[error(
        "non-finite {quantity} of fluid particle {index} (id {id}) at step {step}, t = {time} s"
    )]
    Diverged {
        /// Which quantity.
        quantity: &'static str,
        /// Index of the particle.
        index: usize,
        /// Its stable id.
        id: u32,
        /// The step number.
        step: u64,
        /// Simulated time (s).
        time: f64,
    },
    /// From the neighbour search.
    #[error(transparent)]
    Search(#[from] SearchError),
    /// From the kernels.
    #[error(transparent)]
    Kernel(#[from] KernelError),
}

/// Sum of `f(i)` for `i` in `0..n` in `f64`, over fixed chunks in parallel and then in chunk
/// order: the same result for any thread count.
pub fn deterministic_sum<F>(n: usize, f: F) -> f64
where
    F: Fn(usize) -> f64 + Sync,
{
    const CHUNK: usize = 4096;
    let partial: Vec<f64> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum())
        .collect();
    partial.into_iter().sum()
}

pub(crate) fn check_positive(name: &'static str, value: f32) -> Result<(), FluidError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(FluidError::InvalidParameter {
            name,
            value: f64::from(value),
            rule: "must be finite and > 0",
        })
    }
}

pub(crate) fn check_non_negative(name: &'static str, value: f32) -> Result<(), FluidError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(FluidError::InvalidParameter {
            name,
            value: f64::from(value),
            rule: "must be finite and >= 0",
        })
    }
}
