//! The crate's one error type.

use thiserror::Error;

/// Everything that can go wrong when building or evaluating an ansatz.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnsatzError {
    /// A parameter vector of the wrong length.
    #[error("ansatz: expected {expected} parameters, got {got}")]
    WrongLength {
        /// The number of parameters the ansatz has.
        expected: usize,
        /// The number given.
        got: usize,
    },
    /// A parameter outside its domain (e.g. `lambda <= 0`).
    #[error("ansatz: parameter `{field}` = {value} is outside its domain ({domain})")]
    OutOfDomain {
        /// The parameter's name.
        field: String,
        /// The value given.
        value: f64,
        /// The domain, in words.
        domain: &'static str,
    },
    /// A non-finite value where a finite one is needed.
    #[error("ansatz: `{field}` must be finite, got {value}")]
    NotFinite {
        /// The field's name.
        field: String,
        /// The value given.
        value: f64,
    },
    /// A builder configuration that cannot define an ansatz.
    #[error("ansatz builder: {reason}")]
    InvalidConfig {
        /// What is wrong, naming the shape or setting.
        reason: String,
    },
    /// The 2×2 initial-condition system of the eliminated coefficients is singular at these
    /// `λ`, `ω` (possible only for an explicitly chosen pair such as two `s⁰ cos` shapes).
    #[error("ansatz: the initial-condition constraint is singular (det = {det})")]
    SingularConstraint {
        /// The determinant found.
        det: f64,
    },
}
