//! The bodies' error type and the checks of their inputs.

use springsph_neighbors::SearchError;

/// Errors of the softbody crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BodyError {
    /// A parameter outside its valid range.
    #[error("invalid parameter `{name}` = {value}: {rule}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The rule broken.
        rule: &'static str,
    },
    /// Arrays of different lengths, or an index out of range.
    #[error("`{name}`: expected {expected}, found {found}")]
    SizeMismatch {
        /// What.
        name: &'static str,
        /// Expected size (or bound).
        expected: usize,
        /// Found.
        found: usize,
    },
    /// The explicit integrator would need more sub-steps than allowed.
    #[error("explicit integration needs {needed} sub-steps for dt = {dt} s (limit {limit}); use the implicit integrator or a smaller dt")]
    TooManySubsteps {
        /// Sub-steps needed.
        needed: u64,
        /// Allowed.
        limit: u32,
        /// The step asked for (s).
        dt: f32,
    },
    /// The implicit system could not be factorised.
    #[error("implicit solve failed: {0}")]
    Solver(String),
    /// A non-finite value appeared.
    #[error("non-finite {quantity} of body particle {index} (id {id})")]
    Diverged {
        /// Which quantity.
        quantity: &'static str,
        /// The particle index.
        index: usize,
        /// Its stable id.
        id: u32,
    },
    /// From the neighbour search.
    #[error(transparent)]
    Search(#[from] SearchError),
}

pub(crate) fn check_positive(name: &'static str, value: f32) -> Result<(), BodyError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(BodyError::InvalidParameter {
            name,
            value: f64::from(value),
            rule: "must be finite and > 0",
        })
    }
}

pub(crate) fn check_non_negative(name: &'static str, value: f32) -> Result<(), BodyError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(BodyError::InvalidParameter {
            name,
            value: f64::from(value),
            rule: "must be finite and >= 0",
        })
    }
}
