//! The error of bad kernel input.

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
