//! The crate's one error type.

use thiserror::Error;

/// Everything that can go wrong when building or using the damper model.
///
/// Every variant names the offending field and carries the offending value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A parameter was NaN or infinite.
    #[error("model: parameter `{field}` must be finite, got {value}")]
    NotFinite {
        /// The parameter's name.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter that must be strictly positive was not.
    #[error("model: parameter `{field}` must be > 0, got {value}")]
    NotPositive {
        /// The parameter's name.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter that must be non-negative was negative.
    #[error("model: parameter `{field}` must be >= 0, got {value}")]
    Negative {
        /// The parameter's name.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The z-form (31) divides by the amplitude A, which was zero.
    #[error("model: the transformation x = A e^(-lambda t) z (eq. 31) needs A != 0, got {value}")]
    ZeroAmplitude {
        /// The value of A given.
        value: f64,
    },
    /// A Fourier series of sgn was asked for with no terms.
    #[error("model: the sgn Fourier series needs at least one term, got n = {n}")]
    EmptySeries {
        /// The number of terms asked for.
        n: usize,
    },
}

pub(crate) fn finite(field: &'static str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::NotFinite { field, value })
    }
}

pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, ModelError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(ModelError::NotPositive { field, value })
    }
}

pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<f64, ModelError> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(ModelError::Negative { field, value })
    }
}
