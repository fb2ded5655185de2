//! The result of a solve: dense output, events and statistics.

use oham_model::{Mode, State};

use crate::error::ReferenceError;

pub use oham_model::{Event, EventKind};

/// Work counters of a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Accepted steps (including the steps retaken to end exactly at an event).
    pub accepted: usize,
    /// Rejected steps (always 0 for RK4).
    pub rejected: usize,
    /// Right-hand-side evaluations, all included: stages, the 3 extra stages of DOP853's dense
    /// output per accepted step, Hairer's initial-step estimate, the retaken event steps.
    pub rhs_evals: usize,
    /// Steps retaken so that they end exactly at a located event (counted in `accepted`).
    pub event_restarts: usize,
}

/// The interpolant on one piece `[ta, tb]` of the solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Dense {
    /// DOP853's 7th-order continuous extension: `y(ta + θh) = y0 + θ(F0 + (1−θ)(F1 + θ(F2 +
    /// (1−θ)(F3 + …))))` in Hairer's nested form.
    Dop853 { y0: [f64; 3], f: [[f64; 3]; 7] },
    /// Cubic Hermite interpolation from the end values and slopes.
    Hermite {
        y0: [f64; 3],
        f0: [f64; 3],
        y1: [f64; 3],
        f1: [f64; 3],
    },
    /// Stick in closed form: `x` fixed, `v = 0`, `y = y_s e^{−μ(t − ta)}`.
    Stick { x: f64, y: f64, mu: f64 },
}

/// One piece of the dense solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Segment {
    pub(crate) ta: f64,
    pub(crate) tb: f64,
    pub(crate) mode: Mode,
    pub(crate) dense: Dense,
}

impl Segment {
    pub(crate) fn eval(&self, t: f64) -> [f64; 3] {
        let h = self.tb - self.ta;
        match &self.dense {
            Dense::Stick { x, y, mu } => [*x, 0.0, y * (-mu * (t - self.ta)).exp()],
            Dense::Dop853 { y0, f } => {
                let th = if h > 0.0 { (t - self.ta) / h } else { 0.0 };
                let th1 = 1.0 - th;
                let mut out = [0.0; 3];
                for (i, oi) in out.iter_mut().enumerate() {
                    let mut acc = 0.0;
                    for (j, fj) in f.iter().enumerate().rev() {
                        acc += fj[i];
                        acc *= if j % 2 == 0 { th } else { th1 };
                    }
                    *oi = y0[i] + acc;
                }
                out
            }
            Dense::Hermite { y0, f0, y1, f1 } => {
                let th = if h > 0.0 { (t - self.ta) / h } else { 0.0 };
                let th2 = th * th;
                let th3 = th2 * th;
                let h00 = 2.0 * th3 - 3.0 * th2 + 1.0;
                let h10 = th3 - 2.0 * th2 + th;
                let h01 = -2.0 * th3 + 3.0 * th2;
                let h11 = th3 - th2;
                let mut out = [0.0; 3];
                for i in 0..3 {
                    out[i] = h00 * y0[i] + h * h10 * f0[i] + h01 * y1[i] + h * h11 * f1[i];
                }
                out
            }
        }
    }
}

/// A dense solution on `[t0, t_end]`, its events and its work statistics.
///
/// The solution is a chain of pieces (one per step, one per stick interval); [`Solution::state_at`]
/// evaluates the piece containing `t`. At an event time both neighbouring pieces give the same
/// state (`v = 0`).
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    t0: f64,
    t_end: f64,
    segments: Vec<Segment>,
    events: Vec<Event>,
    stats: Stats,
    /// The slip mode is the sign of `v` (a law without friction: its steps are not split at
    /// the zeros of `v`, so a piece's own mode is that of its start).
    mode_by_sign: bool,
}

impl Solution {
    pub(crate) fn new(
        t0: f64,
        t_end: f64,
        segments: Vec<Segment>,
        events: Vec<Event>,
        stats: Stats,
    ) -> Self {
        Self {
            t0,
            t_end,
            segments,
            events,
            stats,
            mode_by_sign: false,
        }
    }

    /// The same solution, its slip mode read from the sign of `v` ([`Solution::mode_at`]).
    pub(crate) const fn with_mode_by_sign(mut self) -> Self {
        self.mode_by_sign = true;
        self
    }

    /// Start of the solved interval.
    pub const fn t0(&self) -> f64 {
        self.t0
    }
    /// End of the solved interval.
    pub const fn t_end(&self) -> f64 {
        self.t_end
    }

    /// The state `(x, v, y)` at any `t` in `[t0, t_end]`, from the dense output.
    ///
    /// DOP853: Hairer's 7th-order continuous extension of each step; RK4: cubic Hermite
    /// interpolation (4th order); stick: the exact motion. The interpolant is not
    /// error-controlled: between step ends its error is typically a few times the step error
    /// (`tests/linear.rs` measures it: on the paper's parameters without friction, at 1e-12,
    /// 8e-12 in `x` and, for the fast memory variable `y` where `h μ ≈ 3`, 2e-10).
    ///
    /// # Errors
    /// [`ReferenceError::OutOfRange`] if `t` is outside `[t0, t_end]` (or NaN).
    pub fn state_at(&self, t: f64) -> Result<State, ReferenceError> {
        Ok(State::from_array(self.segment_at(t)?.eval(t)))
    }

    /// The mode (slip direction or stick) governing the motion at `t` (at an event time, the
    /// mode before the event). For a law without friction, whose steps do not end at the
    /// zeros of `v` (see [`crate::Dop853`]), a slip's direction is the sign of `v(t)` (the
    /// piece's own at `v(t) = 0`).
    ///
    /// # Errors
    /// [`ReferenceError::OutOfRange`] if `t` is outside `[t0, t_end]` (or NaN).
    pub fn mode_at(&self, t: f64) -> Result<Mode, ReferenceError> {
        let seg = self.segment_at(t)?;
        if self.mode_by_sign && seg.mode != Mode::Stick {
            let v = seg.eval(t)[1];
            if v > 0.0 {
                return Ok(Mode::SlipPositive);
            }
            if v < 0.0 {
                return Ok(Mode::SlipNegative);
            }
        }
        Ok(seg.mode)
    }

    /// The state at `t_end`.
    pub fn final_state(&self) -> State {
        self.segments
            .last()
            .map_or(State::default(), |s| State::from_array(s.eval(s.tb)))
    }

    /// The located events, in time order.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Work counters.
    pub const fn stats(&self) -> &Stats {
        &self.stats
    }

    /// The times where one piece of the dense output ends and the next begins (step ends,
    /// events), including `t0` and `t_end`. Between two consecutive breakpoints the dense
    /// output is a polynomial (or the closed-form stick motion) — useful for quadrature.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut b = Vec::with_capacity(self.segments.len() + 1);
        b.push(self.t0);
        b.extend(self.segments.iter().map(|s| s.tb));
        b
    }

    fn segment_at(&self, t: f64) -> Result<&Segment, ReferenceError> {
        let out = ReferenceError::OutOfRange {
            t,
            t0: self.t0,
            t_end: self.t_end,
        };
        if !(t >= self.t0 && t <= self.t_end) {
            return Err(out);
        }
        let i = self.segments.partition_point(|s| s.tb < t);
        self.segments
            .get(i.min(self.segments.len().saturating_sub(1)))
            .ok_or(out)
    }
}
