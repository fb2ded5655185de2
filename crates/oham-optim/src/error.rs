//! The crate's one error type.

use oham_ansatz::AnsatzError;
use thiserror::Error;

/// Everything that can go wrong when setting up or running a fit.
///
/// Every variant names the offending field and carries the offending value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OptimError {
    /// A count that must be at least one was zero (quadrature `panels`/`nodes`, multistart
    /// `count`, …).
    #[error("optim: `{field}` must be >= 1, got 0")]
    ZeroCount {
        /// The field's name.
        field: &'static str,
    },
    /// A count above the supported maximum.
    #[error("optim: `{field}` = {value} exceeds the maximum {max}")]
    TooLarge {
        /// The field's name.
        field: &'static str,
        /// The value given.
        value: usize,
        /// The largest value supported.
        max: usize,
    },
    /// A real setting outside its allowed range (tolerances, damping factors, …).
    #[error("optim: `{field}` = {value} is invalid: {reason}")]
    InvalidSetting {
        /// The field's name.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What was expected.
        reason: &'static str,
    },
    /// No breakpoints were given, or fewer than two.
    #[error("optim: `breakpoints` needs at least two points, got {len}")]
    TooFewBreakpoints {
        /// Number of breakpoints given.
        len: usize,
    },
    /// Breakpoints not strictly increasing, or not finite.
    #[error(
        "optim: `breakpoints[{index}]` = {value} does not exceed the previous point {previous}"
    )]
    UnorderedBreakpoints {
        /// Index of the offending breakpoint.
        index: usize,
        /// Its value.
        value: f64,
        /// The preceding breakpoint.
        previous: f64,
    },
    /// A segment of zero (or negative, or non-finite) length.
    #[error("optim: segment `length` must be finite and > 0, got {value}")]
    ZeroLengthSegment {
        /// The length given.
        value: f64,
    },
    /// A non-finite value where a finite one is needed (a segment's starting state, …).
    #[error("optim: `{field}` must be finite, got {value}")]
    NotFinite {
        /// The field's name.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A starting point the ansatz rejects (wrong length, `λ ≤ 0`, `ω ≤ 0`, non-finite).
    #[error("optim: start #{start} is invalid: {source}")]
    InvalidStart {
        /// Index of the start in the multistart list.
        start: usize,
        /// What the ansatz said.
        source: AnsatzError,
    },
    /// A start whose rate or frequency is at or above the quadrature's resolution bound
    /// (see `SegmentProblem::upper`).
    #[error("optim: start #{start}: `{field}` = {value} is not below the resolution bound {max}")]
    StartAboveResolution {
        /// Index of the start.
        start: usize,
        /// Parameter name.
        field: String,
        /// The value given.
        value: f64,
        /// The bound `κ N / L`.
        max: f64,
    },
    /// An ansatz evaluation failed outside a fit (e.g. when evaluating a finished solution).
    #[error("optim: ansatz evaluation failed: {0}")]
    Ansatz(#[from] AnsatzError),
    /// `SgnRule::Fourier` needs a frequency for the phase `ω s`: the ansatz has no `Frequency`
    /// parameter and no fixed frequency was supplied.
    #[error(
        "optim: SgnRule::Fourier needs a frequency: the ansatz has no Frequency parameter and `fourier_omega` is unset"
    )]
    FourierWithoutFrequency,
    /// The time asked for lies outside the solution's interval.
    #[error("optim: `t` = {t} lies outside [{t0}, {t1}]")]
    OutOfRange {
        /// The time asked for.
        t: f64,
        /// Start of the interval.
        t0: f64,
        /// End of the interval.
        t1: f64,
    },
    /// Every start of a multistart failed to produce a finite cost.
    #[error("optim: no start of segment [{t0}, {t1}] produced a finite cost")]
    NoFiniteStart {
        /// Segment start.
        t0: f64,
        /// Segment end.
        t1: f64,
    },
    /// Refined mode could not meet its tolerance: a segment at the minimum length still has
    /// `J/L` above it. The solution up to `t_a` is kept (see `RefineOutcome`).
    #[error(
        "optim: tolerance not met on [{t_a}, {t_b}]: J/L = {cost_per_length:e} > tol_per_length = {tol:e} at the minimum segment length"
    )]
    ToleranceNotMet {
        /// Start of the failing segment.
        t_a: f64,
        /// End of the failing segment.
        t_b: f64,
        /// `J/L` reached there.
        cost_per_length: f64,
        /// The tolerance asked for.
        tol: f64,
    },
    /// A work budget of refined mode ran out before the end of the interval.
    #[error("optim: `{field}` = {limit} used up at t = {t_reached} before t1 = {t1}")]
    BudgetExhausted {
        /// The budget's field (`max_segments`, `max_fits`).
        field: &'static str,
        /// Its value.
        limit: usize,
        /// How far the solution got.
        t_reached: f64,
        /// The end asked for.
        t1: f64,
    },
    /// The caller's observer asked to stop.
    #[error("optim: cancelled by the observer at t = {t_reached}")]
    Cancelled {
        /// How far the solution got.
        t_reached: f64,
    },
    /// argmin's executor stopped a local solver with an error: the problem's own `Err` from
    /// `apply` or `jacobian` (a `LeastSquaresProblem` of the caller's; the crate's
    /// own problems never return one), whose text is kept.
    #[error("optim: the {method} local solver failed: {message}")]
    LocalSolver {
        /// The solver that was running (its `Method` name, e.g. `levenberg-marquardt`).
        method: &'static str,
        /// argmin's report of the problem's error.
        message: String,
    },
    /// A name that names nothing (a criterion's or a method's, read by `FromStr`).
    #[error("optim: `{field}` = \"{value}\" is unknown: must be {expected}")]
    UnknownName {
        /// What was being named (`criterion`, `method`).
        field: &'static str,
        /// The name given.
        value: String,
        /// The names that exist.
        expected: &'static str,
    },
    /// A driver ended without producing a single piece (no solution and no error to report).
    #[error("optim: the driver produced no piece")]
    NoPiece,
    /// The model refused: under forcing, the break-away search of a stuck piece
    /// ([`oham_model::system::break_away`]) ran out of its work bound.
    #[error("optim: {0}")]
    Model(#[from] oham_model::ModelError),
}
