//! The one error type of slag-core.
//!
//! Every fallible function in the crate returns [`Result`]. Variants name what
//! was wrong (which argument, which setting, which model) so that a user can
//! fix it without reading the source. A failure of a user's own model is
//! carried as [`Error::Model`] with the user's error as its source, so a
//! binding can hand the original error back to its caller unchanged.

use std::error::Error as StdError;

/// The result type of slag-core.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in slag-core.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An array or vector had the wrong length or shape.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// What was being checked (an argument, a model output).
        what: String,
        /// The length the callee needed.
        expected: usize,
        /// The length it was given.
        got: usize,
    },
    /// A setting or argument was out of its valid range.
    #[error("invalid value for `{field}`: {reason}")]
    InvalidArgument {
        /// The name of the field or argument.
        field: String,
        /// Why the value is not acceptable.
        reason: String,
    },
    /// A model or computation produced NaN or an infinity.
    #[error("non-finite value (NaN or infinity) in {what}")]
    NonFinite {
        /// Where the value came from.
        what: String,
    },
    /// A matrix that must be symmetric positive definite is not.
    #[error("{what} is not symmetric positive definite")]
    NotPositiveDefinite {
        /// Which matrix.
        what: String,
    },
    /// A belief has no probability mass left, or cannot supply what was asked of it.
    #[error("degenerate belief: {reason}")]
    DegenerateBelief {
        /// What is degenerate about it.
        reason: String,
    },
    /// The quadratic-programming subproblem solver failed in a way the SQP
    /// cannot recover from (as opposed to a subproblem that is merely
    /// infeasible, which the SQP reports in its status).
    #[error("QP subproblem solver failed: {reason}")]
    QpSolver {
        /// The solver's status, or why it could not be set up.
        reason: String,
    },
    /// A planning solve did not produce a usable plan.
    #[error("planning failed: {reason}")]
    PlanningFailed {
        /// Why (the SQP's stop reason, a violated constraint).
        reason: String,
    },
    /// A user model (dynamics, observation, likelihood, world) returned an error.
    #[error("{model} model failed: {source}")]
    Model {
        /// Which model: `"dynamics"`, `"observation"`, `"world"`, ...
        model: &'static str,
        /// The user's error, unchanged.
        #[source]
        source: Box<dyn StdError + Send + Sync + 'static>,
    },
}

impl Error {
    /// A [`Error::DimensionMismatch`].
    pub fn dimension(what: impl Into<String>, expected: usize, got: usize) -> Self {
        Error::DimensionMismatch {
            what: what.into(),
            expected,
            got,
        }
    }

    /// An [`Error::InvalidArgument`].
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidArgument {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// A [`Error::NonFinite`].
    pub fn non_finite(what: impl Into<String>) -> Self {
        Error::NonFinite { what: what.into() }
    }

    /// Wraps a user model's error as [`Error::Model`].
    pub fn model(
        model: &'static str,
        source: impl Into<Box<dyn StdError + Send + Sync + 'static>>,
    ) -> Self {
        Error::Model {
            model,
            source: source.into(),
        }
    }
}

/// Checks that `len == expected`, naming `what` otherwise (for model
/// implementations: a [`Error::DimensionMismatch`]).
pub fn check_len(what: &str, expected: usize, len: usize) -> Result<()> {
    if expected == len {
        Ok(())
    } else {
        Err(Error::dimension(what, expected, len))
    }
}

/// Checks that every value is finite, naming `what` otherwise (a
/// [`Error::NonFinite`]).
pub fn check_finite(what: &str, values: &[f64]) -> Result<()> {
    finite_or(values, || what.to_string())
}

/// [`check_finite`] of a model's output, naming also its values and where
/// it was evaluated (`at()`, e.g. `x = [0.1, 0.2]`; formatted only on
/// failure).
pub(crate) fn check_finite_at(
    what: &str,
    values: &[f64],
    at: impl FnOnce() -> String,
) -> Result<()> {
    finite_or(values, || {
        format!("{what} = {} at {}", show_vector(values), at())
    })
}

/// [`check_finite`] of a matrix a model returned, naming where it was
/// evaluated (`at()`, formatted only on failure) but not its entries.
pub(crate) fn check_finite_where(
    what: &str,
    values: &[f64],
    at: impl FnOnce() -> String,
) -> Result<()> {
    finite_or(values, || format!("{what} at {}", at()))
}

/// `Ok` if every value is finite, else an [`Error::NonFinite`] of
/// `message()`.
fn finite_or(values: &[f64], message: impl FnOnce() -> String) -> Result<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::non_finite(message()))
    }
}

/// A vector for a message: its entries, the first eight of a longer one.
pub(crate) fn show_vector(v: &[f64]) -> String {
    const SHOWN: usize = 8;
    let head: Vec<String> = v.iter().take(SHOWN).map(|x| format!("{x:?}")).collect();
    if v.len() > SHOWN {
        format!("[{}, … ({} entries)]", head.join(", "), v.len())
    } else {
        format!("[{}]", head.join(", "))
    }
}
