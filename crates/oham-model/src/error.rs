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
    /// A sum of harmonics was given no terms.
    #[error("model: the forcing `{what}` needs at least one term")]
    EmptyForcing {
        /// The forcing kind.
        what: &'static str,
    },
    /// A sampled record's times and values differ in length, or it has fewer than 2 samples.
    #[error(
        "model: a forcing record needs >= 2 samples and as many values as times, got {times} times and {values} values"
    )]
    RecordLength {
        /// Number of sample times.
        times: usize,
        /// Number of values.
        values: usize,
    },
    /// A sampled record's times are not strictly increasing.
    #[error("model: forcing record time {index} must be > the previous one, got {value}")]
    NotIncreasing {
        /// The index of the offending sample.
        index: usize,
        /// Its time.
        value: f64,
    },
    /// The break-away search of a stick phase used up its work bound.
    #[error(
        "model: break-away search from t = {t_stick} stopped at t = {t_reached} after {evaluations} evaluations"
    )]
    BreakAwayUnbounded {
        /// Start of the stick phase.
        t_stick: f64,
        /// How far the search got.
        t_reached: f64,
        /// Evaluations of the net force spent.
        evaluations: usize,
    },
    /// A value outside the range a function is defined on.
    #[error("model: `{field}` {rule}, got {value}")]
    OutOfRange {
        /// The argument's name.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The rule it broke.
        rule: &'static str,
    },
    /// A period was asked of a law that is not conservative.
    #[error(
        "model: the period needs a conservative law (c = 0, no viscous term, no friction), got c = {c}, c0 = {viscous}, yield force {yield_force}"
    )]
    NotConservative {
        /// The memory coefficient `c`.
        c: f64,
        /// The viscous coefficient `c0`.
        viscous: f64,
        /// The yield force `φ(0)`.
        yield_force: f64,
    },
    /// A conservative motion whose energy passes the potential's barrier escapes to infinity:
    /// it has no period.
    #[error(
        "model: the motion is unbounded (no period): its energy E = {energy} reaches the potential's barrier V = {barrier} at x = {at}"
    )]
    UnboundedMotion {
        /// The motion's energy `E = m_e v²/2 + G(x)`.
        energy: f64,
        /// The largest potential on the way out (the barrier's top).
        barrier: f64,
        /// Where the barrier's top is.
        at: f64,
    },
    /// A state at rest where the restoring force vanishes stays there: it has no period.
    #[error(
        "model: the state x = {x}, v = 0 is an equilibrium (g(x) = 0): the motion has no period"
    )]
    Equilibrium {
        /// The displacement.
        x: f64,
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
