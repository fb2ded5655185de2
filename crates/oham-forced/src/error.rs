//! The crate's one error type.

use oham_model::ModelError;
use oham_reference::ReferenceError;
use thiserror::Error;

/// Everything that can go wrong computing a forced steady state or a response curve.
///
/// Every variant names the offending field, stage or frequency and carries the value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ForcedError {
    /// A setting was out of range.
    #[error("forced: setting `{field}` {rule}, got {value}")]
    InvalidSetting {
        /// The setting's name.
        field: &'static str,
        /// The rule it breaks.
        rule: &'static str,
        /// The value given.
        value: f64,
    },
    /// The forcing has no period (none, a record, incommensurate harmonics).
    #[error("forced: a steady state needs a periodic (harmonic) forcing")]
    NotPeriodicForcing,
    /// Building the forcing failed.
    #[error("forced: {0}")]
    Model(#[from] ModelError),
    /// A reference solve failed.
    #[error("forced: the reference failed at Ω = {omega} ({stage}): {source}")]
    Reference {
        /// What was being computed.
        stage: &'static str,
        /// The forcing frequency.
        omega: f64,
        /// The reference's error.
        source: ReferenceError,
    },
    /// Newton's method did not converge within its iteration budget.
    #[error(
        "forced: {stage} did not converge at Ω = {omega}: residual {residual} after {iterations} iterations"
    )]
    NotConverged {
        /// `"shooting"` or `"continuation"`.
        stage: &'static str,
        /// The forcing frequency.
        omega: f64,
        /// Newton iterations spent.
        iterations: usize,
        /// The last residual (max norm).
        residual: f64,
    },
    /// The variational monodromy matrix is not defined along this period (system (29) with
    /// saltation matrices, [`crate::variational_monodromy`]): the period map is not
    /// differentiable there, or its variational equation has an unbounded coefficient.
    /// [`crate::shoot`] and [`crate::continue_response`] then fall back to the
    /// finite-difference matrix and record this error.
    #[error(
        "forced: no variational monodromy at Ω = {omega}, t = {t}: {reason} (`{field}` = {value})"
    )]
    NotDifferentiable {
        /// The forcing frequency.
        omega: f64,
        /// The time along the period where it failed (0 for a property of the law).
        t: f64,
        /// What is not differentiable or not bounded.
        reason: &'static str,
        /// The offending quantity: `"flow_index"`, `"acceleration"`, `"friction_slope"`,
        /// `"monodromy"`.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The Newton matrix was singular.
    #[error("forced: singular Newton matrix in {stage} at Ω = {omega}")]
    Singular {
        /// `"shooting"` or `"continuation"`.
        stage: &'static str,
        /// The forcing frequency.
        omega: f64,
    },
}
