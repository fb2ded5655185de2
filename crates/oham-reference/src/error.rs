//! The crate's one error type.

use thiserror::Error;

/// Everything that can go wrong when setting up or running a reference solve.
///
/// Every variant names the offending field (or situation) and carries the offending value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ReferenceError {
    /// An input value was NaN or infinite.
    #[error("reference: `{field}` must be finite, got {value}")]
    NotFinite {
        /// The input's name.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The time interval is empty or reversed.
    #[error("reference: t_end must be > t0, got t0 = {t0}, t_end = {t_end}")]
    EmptyInterval {
        /// Start of the interval.
        t0: f64,
        /// End of the interval.
        t_end: f64,
    },
    /// A tolerance (`rtol` or `atol`) was not strictly positive.
    #[error("reference: tolerance `{field}` must be > 0, got {value}")]
    NonPositiveTolerance {
        /// `"rtol"` or `"atol"`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A step size (`h` of RK4, or the initial step `h0` of DOP853) was not strictly positive.
    #[error("reference: step size `{field}` must be > 0, got {value}")]
    NonPositiveStep {
        /// `"h"` or `"h0"`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The step budget was used up before `t_end` was reached.
    #[error("reference: maximum number of steps ({steps}) exceeded at t = {t_reached}")]
    MaxStepsExceeded {
        /// The number of steps attempted (accepted + rejected, plus one per stick phase).
        steps: usize,
        /// The time the solution had reached.
        t_reached: f64,
    },
    /// The adaptive step size fell below the resolution of `t` (Hairer's `0.1|h| <= |t| u`
    /// test): the problem is singular or the tolerances are too tight for `f64`.
    #[error("reference: step size {h} too small at t = {t}")]
    StepSizeTooSmall {
        /// The time reached.
        t: f64,
        /// The step size that was too small.
        h: f64,
    },
    /// The solution (or a state) became non-finite: the motion blew up.
    #[error("reference: the solution became non-finite at t = {t}")]
    Diverged {
        /// The time at which a non-finite value appeared.
        t: f64,
    },
    /// A method that does not handle forcing was given a forced problem.
    #[error("reference: {method} does not handle {what}; use Dop853")]
    Unsupported {
        /// The method's name.
        method: &'static str,
        /// What it does not handle.
        what: &'static str,
    },
    /// The break-away search of a stick phase under forcing used up its work bound.
    #[error(
        "reference: break-away search of the stick phase from t = {t_stick} stopped at t = {t_reached}"
    )]
    BreakAway {
        /// Start of the stick phase.
        t_stick: f64,
        /// How far the search got.
        t_reached: f64,
    },
    /// A dense-output query outside the solved interval.
    #[error("reference: t = {t} is outside the solved interval [{t0}, {t_end}]")]
    OutOfRange {
        /// The time asked for.
        t: f64,
        /// Start of the solved interval.
        t0: f64,
        /// End of the solved interval.
        t_end: f64,
    },
}

pub(crate) fn finite(field: &'static str, value: f64) -> Result<f64, ReferenceError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ReferenceError::NotFinite { field, value })
    }
}
