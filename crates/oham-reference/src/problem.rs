//! The initial-value problem: what is solved, independent of how.

use oham_model::{Case, Forcing, Params, State};

use crate::error::{ReferenceError, finite};

/// The initial-value problem for the local system of eq. (29) on `[t0, t_end]`.
///
/// ```text
/// x' = v,   v' = −2c y − x − α x³ − β sgn(v) − f0,   y' = μ (v − y)
/// x(t0) = A,   v(t0) = v0,   y(t0) = 0                                       (29)–(30)
/// ```
///
/// `y(t0) = 0` because the memory integral of (29) starts at the initial time. The system is
/// autonomous, so a problem on `[t0, t_end]` is the paper's problem shifted by `t0`.
/// [`Problem::from_state`] starts from any state instead (e.g. to continue a solution with
/// its memory).
///
/// A start at rest (`v0 = 0`) is decided by `oham_model::system::mode_at_rest`: if friction
/// can hold the mass the solution begins in stick (a [`crate::EventKind::Stick`] event at `t0`),
/// otherwise it slips in the direction of the net force (no event).
///
/// **Forcing.** [`Problem::with_forcing`] adds an external force `F(t)` on the right-hand side
/// (`oham_model::Forcing`): `v' = (F(t) − 2c y − g(x) − …)/m_e`, and the stick test and
/// break-away take the time (`oham_model::system::{mode_at_rest_forced, break_away}`). The
/// system is then non-autonomous: a problem on `[t0, t_end]` sees `F` at the absolute times
/// `t ∈ [t0, t_end]`. Without forcing (the default) every method runs its unforced code, bit
/// for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    params: Params,
    initial: State,
    t0: f64,
    t_end: f64,
    forcing: Forcing,
}

impl Problem {
    /// The problem of a [`Case`]: parameters of (29), initial conditions (30) at `t0`, `y(t0) = 0`.
    ///
    /// # Errors
    /// [`ReferenceError::NotFinite`] if `t0` or `t_end` is not finite,
    /// [`ReferenceError::EmptyInterval`] if `t_end <= t0`.
    pub fn new(case: Case, t0: f64, t_end: f64) -> Result<Self, ReferenceError> {
        Self::from_state(
            *case.params(),
            State::new(case.a(), case.v0(), 0.0),
            t0,
            t_end,
        )
    }

    /// A problem starting from an arbitrary state `(x, v, y)` at `t0`.
    ///
    /// # Errors
    /// [`ReferenceError::NotFinite`] if a time or a component of `initial` is not finite,
    /// [`ReferenceError::EmptyInterval`] if `t_end <= t0`.
    pub fn from_state(
        params: Params,
        initial: State,
        t0: f64,
        t_end: f64,
    ) -> Result<Self, ReferenceError> {
        finite("t0", t0)?;
        finite("t_end", t_end)?;
        finite("x0", initial.x)?;
        finite("v0", initial.v)?;
        finite("y0", initial.y)?;
        if t_end <= t0 {
            return Err(ReferenceError::EmptyInterval { t0, t_end });
        }
        Ok(Self {
            params,
            initial,
            t0,
            t_end,
            forcing: Forcing::none(),
        })
    }

    /// The same problem under an external force `F(t)` (replacing any forcing set before).
    #[must_use]
    pub fn with_forcing(mut self, forcing: Forcing) -> Self {
        self.forcing = forcing;
        self
    }

    /// The external force (`Forcing::none()` unless set by [`Problem::with_forcing`]).
    pub const fn forcing(&self) -> &Forcing {
        &self.forcing
    }

    /// The damper parameters.
    pub const fn params(&self) -> &Params {
        &self.params
    }
    /// The state at `t0`.
    pub const fn initial(&self) -> State {
        self.initial
    }
    /// Start of the interval.
    pub const fn t0(&self) -> f64 {
        self.t0
    }
    /// End of the interval.
    pub const fn t_end(&self) -> f64 {
        self.t_end
    }
}
