//! Event location and the Filippov stick–slip logic, shared by the switch-aware methods.
//!
//! The driver advances the smooth vector field of the current slip mode with a one-step
//! method ([`Stepper`]). After every accepted step it looks for a zero of `s·v` (`s = ±1` the
//! slip direction) on the step's dense output (16 samples, then Brent's method), and *retakes*
//! the step so that it ends exactly at the zero: the step length `h` is found as the zero of
//! the retaken step's own end velocity `φ(h) = s·v(t + h)` by Newton's method safeguarded by
//! bisection, to machine precision. The interpolant's bracket is only a hint: it agrees with
//! the retaken (shorter) steps to the error level, which in a slow creep (`|v| ~ 1e-6`,
//! `|v'| ~ 1e-6`) is a shift of the zero by far more than the bracket's width. So if the
//! retaken step is already past `v = 0` at the bracket's left end, the search restarts from
//! the step's start; if the step values never reach `φ ≤ 0` (the interpolant dipped through
//! zero where `|v|` is below the error level) there is no event. Zeros closer
//! together than a sixteenth of a step may be missed; the step-size control keeps steps short
//! where `v` varies fast. At the event `v` is set to `0` and the new mode is chosen by
//! [`oham_model::system::mode_at_rest`]: stick if `|x + αx³ + f0 + 2cy| ≤ β`, otherwise slip
//! in the direction `−sgn F` of the net force.
//!
//! A law without friction (`φ ≡ 0`: its field is the same in both slip modes) has no switch at
//! `v = 0`: in this (unforced) driver its steps are not retaken there, a reversal is located on the step's interpolant
//! (to the interpolant's accuracy, not to machine precision) and recorded, and the mode
//! follows the sign of `v` from the next step on.
//!
//! In stick the motion is known in closed form, `x = x_s`, `v = 0`, `y = y_s e^{−μ(t−t_s)}`,
//! so the holding force `F(t) = G + 2c y_s e^{−μ(t−t_s)}` (`G = x_s + αx_s³ + f0`) moves
//! monotonically from `F(t_s)` to `G`. If `|G| ≤ β` the mass never slips again; otherwise
//! `|F|` reaches `β` at
//!
//! ```text
//! t_slip = t_s + (1/μ) ln( 2c y_s / (β sgn G − G) )
//! ```
//!
//! and the mass slips in the direction `−sgn G`. No steps are taken in stick, so there is no
//! chattering and the step count does not depend on how long the mass is stuck.

use oham_model::system::{brent, mode_at_rest, rhs, slip_time};
use oham_model::{DamperLaw, Mode, State};

use crate::dop853::{Factors, Verdict};
use crate::error::ReferenceError;
use crate::problem::Problem;
use crate::solution::{Dense, Event, EventKind, Segment, Solution, Stats};

/// The result of one raw step of a one-step method.
#[derive(Clone, Copy)]
pub(crate) struct StepOut {
    /// State at the end of the step.
    pub(crate) y: [f64; 3],
    /// Right-hand side at the end of the step (same mode).
    pub(crate) f: [f64; 3],
    /// Interpolant on the step (`None` until [`Stepper::dense`] fills it in).
    pub(crate) dense: Option<Dense>,
    /// The stage derivatives (DOP853: `k0..k12`; unused by RK4).
    pub(crate) k: [[f64; 3]; 13],
    /// Scaled error estimate (`≤ 1` accepts); `0` for fixed-step methods.
    pub(crate) err: f64,
}

/// A one-step method for the smooth field of one slip mode.
pub(crate) trait Stepper {
    /// One step of size `h` from `y` (with `f = rhs(y)`), in `mode`.
    fn step<L: DamperLaw + ?Sized>(
        &self,
        p: &L,
        mode: Mode,
        y: &[f64; 3],
        f: &[f64; 3],
        h: f64,
        stats: &mut Stats,
    ) -> StepOut;

    /// The interpolant of an accepted step (may cost extra right-hand-side evaluations).
    fn dense<L: DamperLaw + ?Sized>(
        &self,
        p: &L,
        mode: Mode,
        y: &[f64; 3],
        out: &StepOut,
        h: f64,
        stats: &mut Stats,
    ) -> Dense;
}

/// Step-size policy of the driver.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Control {
    /// Fixed step `h`: steps end on the grid `t0 + k h` and at events.
    Fixed { h: f64 },
    /// Hairer's error-per-step controller (see [`crate::Dop853`]).
    Adaptive(Adaptive),
}

/// The settings of Hairer's error-per-step controller, for DOP853 (order 8).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Adaptive {
    /// Initial step (`None`: Hairer's `HINIT`, [`Adaptive::initial_step`]).
    pub(crate) h0: Option<f64>,
    /// Largest step.
    pub(crate) h_max: f64,
    /// The controller's safety factor and step ratios.
    pub(crate) factors: Factors,
    /// Relative tolerance.
    pub(crate) rtol: f64,
    /// Absolute tolerance.
    pub(crate) atol: f64,
    /// Form the method's own interpolant on every step (`true`), or only on steps that may
    /// hold a zero of `v` (a stage or the end with `s·v ≤ 0`), the others keeping the cubic
    /// Hermite interpolant of their end values and slopes, which costs nothing.
    pub(crate) dense_output: bool,
}

impl Adaptive {
    /// Hairer's `HINIT`: the initial step from an explicit Euler step and the order 8.
    pub(crate) fn initial_step<L: DamperLaw + ?Sized>(
        &self,
        p: &L,
        mode: Mode,
        y: &[f64; 3],
        f: &[f64; 3],
        stats: &mut Stats,
    ) -> f64 {
        let (h_max, rtol, atol) = (self.h_max, self.rtol, self.atol);
        let mut dnf = 0.0;
        let mut dny = 0.0;
        let sk: [f64; 3] = std::array::from_fn(|i| atol + rtol * y[i].abs());
        for i in 0..3 {
            dnf += (f[i] / sk[i]).powi(2);
            dny += (y[i] / sk[i]).powi(2);
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            (dny / dnf).sqrt() * 0.01
        };
        h = h.min(h_max);
        let y1: [f64; 3] = std::array::from_fn(|i| y[i] + h * f[i]);
        let f1 = f_of(p, mode, &y1);
        stats.rhs_evals += 1;
        let mut der2 = 0.0;
        for i in 0..3 {
            der2 += ((f1[i] - f[i]) / sk[i]).powi(2);
        }
        let der2 = der2.sqrt() / h;
        let der12 = der2.abs().max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(1.0 / 8.0)
        };
        (100.0 * h).min(h1).min(h_max)
    }
}

/// The local system of eq. (29) in one mode, on arrays `[x, v, y]`.
pub(crate) fn f_of<L: DamperLaw + ?Sized>(p: &L, mode: Mode, y: &[f64; 3]) -> [f64; 3] {
    rhs(p, mode, &State::from_array(*y)).to_array()
}

/// The pieces and events a driver records, and the stick–slip bookkeeping the unforced and
/// the forced driver ([`crate::forced`]) share.
pub(crate) struct Trace {
    segments: Vec<Segment>,
    events: Vec<Event>,
}

impl Trace {
    pub(crate) const fn new() -> Self {
        Self {
            segments: Vec::new(),
            events: Vec::new(),
        }
    }

    /// A smooth piece.
    pub(crate) fn piece(&mut self, seg: Segment) {
        self.segments.push(seg);
    }

    /// An event at `t` in state `y`.
    pub(crate) fn event(&mut self, t: f64, kind: EventKind, y: &[f64; 3]) {
        self.events.push(Event {
            t,
            kind,
            state: State::from_array(*y),
        });
    }

    /// A stick from `t` in state `y` (`v = 0`) to its break-away `slip` (time and mode), or
    /// to `t_end`: its closed-form piece (one of zero length only if `keep_empty` or it is
    /// the first piece) and, if the mass breaks away before `t_end`, the slip event. The
    /// time, state and mode at the break-away, or `None` when stuck to `t_end`.
    pub(crate) fn stick<L: DamperLaw + ?Sized>(
        &mut self,
        p: &L,
        t: f64,
        y: &[f64; 3],
        slip: Option<(f64, Mode)>,
        t_end: f64,
        keep_empty: bool,
    ) -> Option<(f64, [f64; 3], Mode)> {
        let tb = slip.map_or(t_end, |(ts, _)| ts.min(t_end));
        if tb > t || keep_empty || self.segments.is_empty() {
            self.segments.push(Segment {
                ta: t,
                tb,
                mode: Mode::Stick,
                dense: Dense::Stick {
                    x: y[0],
                    y: y[2],
                    mu: p.mu(),
                },
            });
        }
        match slip {
            Some((ts, new_mode)) if ts < t_end => {
                let y_slip = [y[0], 0.0, y[2] * (-p.mu() * (ts - t)).exp()];
                self.event(ts, EventKind::Slip, &y_slip);
                Some((ts, y_slip, new_mode))
            }
            _ => None,
        }
    }

    /// The mass held at `t` in state `y` because `v` turned against the slip direction at
    /// once (see the drivers): a zero-length slip recorded at `t` is undone, otherwise the
    /// stick is recorded.
    pub(crate) fn hold(&mut self, t: f64, y: &[f64; 3]) {
        let popped = match self.events.last() {
            Some(e) if e.t == t => self.events.pop().map(|e| e.kind),
            _ => None,
        };
        if popped != Some(EventKind::Slip) {
            self.event(t, EventKind::Stick, y);
        }
    }

    /// The event of arriving at `v = 0` at `t` in `mode` and leaving in `new_mode`: a stick,
    /// a reversal, or nothing (a tangential touch, `new_mode == mode`).
    pub(crate) fn at_rest(&mut self, t: f64, y: &[f64; 3], mode: Mode, new_mode: Mode) {
        let kind = match new_mode {
            Mode::Stick => Some(EventKind::Stick),
            m if m != mode => Some(EventKind::Reversal),
            _ => None,
        };
        if let Some(kind) = kind {
            self.event(t, kind, y);
        }
    }

    /// The solution on `[t0, t_end]`.
    pub(crate) fn finish(self, t0: f64, t_end: f64, stats: Stats) -> Solution {
        Solution::new(t0, t_end, self.segments, self.events, stats)
    }
}

/// The driver: integrate `problem` with `stepper` under `control`.
pub(crate) fn integrate<L: DamperLaw + ?Sized>(
    problem: &Problem,
    law: &L,
    stepper: &impl Stepper,
    control: Control,
    max_steps: usize,
) -> Result<Solution, ReferenceError> {
    let p = law;
    let (t0, t_end) = (problem.t0(), problem.t_end());
    let mut stats = Stats::default();
    let mut trace = Trace::new();

    let mut t = t0;
    let mut y = problem.initial().to_array();
    let mut mode = if y[1] > 0.0 {
        Mode::SlipPositive
    } else if y[1] < 0.0 {
        Mode::SlipNegative
    } else {
        mode_at_rest(p, y[0], y[2])
    };
    if mode == Mode::Stick {
        trace.event(t, EventKind::Stick, &y);
    }
    let mut f = f_of(p, mode, &y);
    stats.rhs_evals += 1;

    // Fixed-step grid index of the next grid point; adaptive step proposal.
    let mut grid_next: u64 = 1;
    let mut h = match control {
        Control::Fixed { h } => h,
        Control::Adaptive(a) => match a.h0 {
            Some(h0) => h0.min(a.h_max),
            None if mode == Mode::Stick => (t_end - t0).min(a.h_max) * 1e-3,
            None => a.initial_step(p, mode, &y, &f, &mut stats),
        },
    };
    let mut last_rejected = false;
    let mut iterations = 0usize;
    // Extra force beyond β needed to end the next stick phase (see the degenerate case below).
    let mut stick_margin = 0.0;
    let dense_output = match control {
        Control::Fixed { .. } => true,
        Control::Adaptive(a) => a.dense_output,
    };
    let mode_free = p.is_frictionless();

    while t < t_end {
        iterations += 1;
        if iterations > max_steps {
            return Err(ReferenceError::MaxStepsExceeded {
                steps: iterations - 1,
                t_reached: t,
            });
        }

        if mode == Mode::Stick {
            let slip = slip_time(p, t, y[0], y[2], stick_margin);
            stick_margin = 0.0;
            match trace.stick(p, t, &y, slip, t_end, true) {
                Some((ts, y_slip, new_mode)) => {
                    (t, y, mode) = (ts, y_slip, new_mode);
                    f = f_of(p, mode, &y);
                    stats.rhs_evals += 1;
                    if let Control::Fixed { h } = control {
                        grid_next = next_grid_index(t0, h, t);
                    }
                    continue;
                }
                // Stuck until t_end.
                None => break,
            }
        }

        // Where this attempt ends (grid points and t_end are hit exactly, not by summation).
        let t_target = match control {
            Control::Fixed { h } => (t0 + grid_next as f64 * h).min(t_end),
            Control::Adaptive(_) => {
                if t + 1.01 * h >= t_end {
                    t_end
                } else {
                    t + h
                }
            }
        };
        let h_try = t_target - t;
        if h_try.is_nan() || h_try <= 0.0 || 0.1 * h_try <= t.abs() * f64::EPSILON {
            return Err(ReferenceError::StepSizeTooSmall { t, h: h_try });
        }

        let mut out = stepper.step(p, mode, &y, &f, h_try, &mut stats);
        let mut h_next = h;
        if let Control::Adaptive(Adaptive { h_max, factors, .. }) = control {
            match factors.verdict(out.err, h_try, h_max, last_rejected) {
                Verdict::Reject(h_retry) => {
                    stats.rejected += 1;
                    h = h_retry;
                    last_rejected = true;
                    continue;
                }
                Verdict::Accept(h_after) => h_next = h_after,
            }
            last_rejected = false;
        }
        if !out.y.iter().all(|c| c.is_finite()) {
            return Err(ReferenceError::Diverged { t: t + h_try });
        }
        stats.accepted += 1;
        let s = mode.sign();
        // Without dense output only the steps that may hold a zero of v are searched.
        let searched = dense_output || may_hold_zero(s, out.y[1], &out.k);
        let dense = match out.dense.take() {
            Some(d) => d,
            None if searched => stepper.dense(p, mode, &y, &out, h_try, &mut stats),
            None => Dense::Hermite {
                y0: y,
                f0: f,
                y1: out.y,
                f1: out.f,
            },
        };

        let seg = Segment {
            ta: t,
            tb: t_target,
            mode,
            dense,
        };
        // What the step found: nothing, a zero of v (possibly at its very start), or a zero of
        // the interpolant that the step solution itself does not reach.
        let zero = if mode_free && out.y[1] != 0.0 {
            // The field does not depend on the slip direction (no friction): a zero of v is
            // no switch, so the step is not retaken (it is accepted as it is); a reversal is
            // located on the interpolant and recorded, and the mode follows the sign of v.
            let new_mode = if out.y[1] > 0.0 {
                Mode::SlipPositive
            } else {
                Mode::SlipNegative
            };
            if new_mode != mode
                && let Some((theta, _, _)) = find_zero(&seg, s, y[1], out.y[1])
            {
                let t_ev = (t + theta * h_try).clamp(t, t_target);
                let mut y_ev = seg.eval(t_ev);
                y_ev[1] = 0.0;
                trace.event(t_ev, EventKind::Reversal, &y_ev);
            }
            mode = new_mode;
            Zero::None
        } else if !searched {
            Zero::None
        } else {
            match find_zero(&seg, s, y[1], out.y[1]) {
                None => Zero::None,
                Some((theta, _, _)) if theta <= 0.0 || t + theta * h_try <= t => Zero::AtStart,
                Some((theta, _, _)) if theta >= 1.0 => Zero::At(h_try, out.y, dense),
                Some((theta, th_lo, th_hi)) => {
                    let (lo, hi) = (th_lo * h_try, th_hi * h_try);
                    let retake_in =
                        |lo: f64, hi: f64, h_start: f64, lo_positive: bool, st: &mut Stats| {
                            StepStart {
                                stepper,
                                p,
                                mode,
                                y: &y,
                                f: &f,
                                t,
                            }
                            .retake(lo, hi, h_start, lo_positive, st)
                        };
                    let mut r = retake_in(lo, hi, theta * h_try, false, &mut stats);
                    if matches!(r, Retake::Beyond) && s * out.y[1] <= 0.0 {
                        // The step's zero lies beyond the interpolant's bracket.
                        r = retake_in(hi, h_try, hi, false, &mut stats);
                    }
                    if matches!(r, Retake::Before) {
                        // The retaken step is already past v = 0 where the interpolant (of the
                        // longer step, accurate only to the error level) still had s·v > 0: the
                        // step's own zero lies before the bracket. Search from the step's start.
                        r = retake_in(0.0, lo, 0.5 * lo, s * y[1] > 0.0, &mut stats);
                    }
                    match r {
                        Retake::Found(h_ev, mut o) => {
                            let d = o.dense.take().unwrap_or_else(|| {
                                stepper.dense(p, mode, &y, &o, h_ev, &mut stats)
                            });
                            Zero::At(h_ev, o.y, d)
                        }
                        // The interpolant dips through v = 0 but the (more accurate) step values
                        // never do: |v| is below the error level there. No event.
                        Retake::Beyond => Zero::None,
                        // Every step from the start (at v = 0, just after an event) already ends
                        // past v = 0: v leaves zero the wrong way at once.
                        Retake::Before => Zero::AtStart,
                    }
                }
            }
        };

        match zero {
            Zero::None => {
                trace.piece(seg);
                t = t_target;
                y = out.y;
                f = out.f;
                if matches!(control, Control::Fixed { .. }) {
                    grid_next += 1;
                }
            }
            Zero::AtStart => {
                // Just after an event, v turned against the slip direction within 2^-60 of
                // a step: neither slip field leaves v = 0. That is Filippov's sliding (stick)
                // case blurred by rounding — typically the mass creeping towards the edge
                // |F| = β of the stick band, where a slip starts with v' = 0 and the sign of
                // v' is rounding noise. Hold the mass, and let it break loose only once |F|
                // exceeds β by a margin above the rounding level of F, so that the next slip
                // starts with a resolvable v'. (A zero-length slip just before is undone.)
                stats.accepted -= 1;
                y[1] = 0.0;
                mode = Mode::Stick;
                stick_margin = 64.0
                    * f64::EPSILON
                    * (p.restoring_magnitude(y[0]) + (2.0 * p.c() * y[2]).abs() + p.yield_force());
                trace.hold(t, &y);
            }
            Zero::At(h_ev, y_ev, dense_ev) => {
                let t_ev = if h_ev >= h_try {
                    t_target
                } else {
                    (t + h_ev).min(t_target)
                };
                trace.piece(Segment {
                    ta: t,
                    tb: t_ev,
                    mode,
                    dense: dense_ev,
                });
                if let Control::Fixed { h } = control {
                    if t_ev >= t0 + grid_next as f64 * h {
                        grid_next += 1;
                    }
                }
                t = t_ev;
                y = [y_ev[0], 0.0, y_ev[2]];
                // Stick, reversal, or (new_mode == mode) a tangential touch of v = 0.
                let new_mode = mode_at_rest(p, y[0], y[2]);
                trace.at_rest(t, &y, mode, new_mode);
                mode = new_mode;
                if mode != Mode::Stick {
                    f = f_of(p, mode, &y);
                    stats.rhs_evals += 1;
                }
            }
        }
        h = h_next;
    }

    let sol = trace.finish(t0, t_end, stats);
    Ok(if mode_free {
        sol.with_mode_by_sign()
    } else {
        sol
    })
}

/// Whether a step in the slip direction `s` may hold a zero of `v`: its end velocity or a
/// stage velocity with `s·v ≤ 0` (the stages' `x`-slopes are the velocities at the stages,
/// `x' = v`). Without dense output a step where all keep `s·v > 0` is taken to hold none.
pub(crate) fn may_hold_zero<const N: usize>(s: f64, v_end: f64, k: &[[f64; N]; 13]) -> bool {
    s * v_end <= 0.0 || k[1..12].iter().any(|kj| s * kj[0] <= 0.0)
}

/// Outcome of the zero search on an accepted step.
#[allow(
    clippy::large_enum_variant,
    reason = "one short-lived value per step, on the stack"
)]
enum Zero {
    /// No zero of `v`: accept the step as it is.
    None,
    /// `v` leaves zero the wrong way at once (degenerate; see the driver).
    AtStart,
    /// A zero at `t + h`, with the end state of the (retaken) step that ends there and its
    /// interpolant.
    At(f64, [f64; 3], Dense),
}

/// What [`retake`] found in its bracket `[lo, hi]`.
#[allow(
    clippy::large_enum_variant,
    reason = "one short-lived value per event, on the stack"
)]
enum Retake {
    /// A zero of `φ` at step length `h`, with the retaken step that ends there.
    Found(f64, StepOut),
    /// `φ > 0` everywhere it was evaluated: the step does not reach `v = 0` in the bracket.
    Beyond,
    /// `φ ≤ 0` everywhere it was evaluated, down to `lo`: the step is past `v = 0` already at
    /// the bracket's left end, so its zero (if any) lies before `lo`.
    Before,
}

/// The start of a step: the method, the law, the slip mode and the state `(t, y)`, with
/// `f = rhs(y)`.
struct StepStart<'a, S, L: ?Sized> {
    stepper: &'a S,
    p: &'a L,
    mode: Mode,
    y: &'a [f64; 3],
    f: &'a [f64; 3],
    t: f64,
}

impl<S: Stepper, L: DamperLaw + ?Sized> StepStart<'_, S, L> {
    /// Retake the step from `(t, y)` so that it ends at a zero of its own end velocity
    /// `φ(h) = s·v(t + h)`: Newton's method on `φ`, safeguarded by bisection inside `[lo, hi]`
    /// (kept up to date with the sign of `φ`), starting from `h_start`, to machine precision.
    ///
    /// The bracket comes from the interpolant of a longer step, which agrees with the retaken
    /// steps only to the error level; so neither end's sign is assumed (except `φ(lo) > 0` when
    /// the caller knows it, `lo_positive`). A collapsed bracket is a zero only if both signs were
    /// seen; otherwise the answer says on which side of the bracket the step's zero lies.
    fn retake(
        &self,
        mut lo: f64,
        mut hi: f64,
        h_start: f64,
        lo_positive: bool,
        stats: &mut Stats,
    ) -> Retake {
        let Self {
            stepper,
            p,
            mode,
            y,
            f,
            t,
        } = *self;
        let s = mode.sign();
        let mut h = h_start;
        let mut o = stepper.step(p, mode, y, f, h, stats);
        stats.event_restarts += 1;
        let (mut crossed, mut positive) = (false, lo_positive);
        for _ in 0..200 {
            if s * o.y[1] > 0.0 {
                lo = h;
                positive = true;
            } else {
                hi = h;
                crossed = true;
            }
            let newton = h - o.y[1] / o.f[1];
            let use_newton = newton > lo && newton < hi;
            let h_new = if use_newton { newton } else { 0.5 * (lo + hi) };
            if o.y[1] == 0.0
                || (use_newton && (h_new - h).abs() <= 2.0 * f64::EPSILON * (t.abs() + h))
            {
                // A Newton step that no longer moves is a zero of φ (Newton may approach it
                // from one side only).
                return Retake::Found(h, o);
            }
            if hi - lo <= 2.0 * f64::EPSILON * (t.abs() + hi) {
                // The bracket collapsed: a zero only if φ changes sign across it.
                break;
            }
            h = h_new;
            o = stepper.step(p, mode, y, f, h, stats);
            stats.event_restarts += 1;
        }
        match (crossed, positive) {
            (true, true) => Retake::Found(h, o),
            (false, _) => Retake::Beyond,
            (true, false) => Retake::Before,
        }
    }
}

/// Index of the first grid point `t0 + k h` strictly after `t`.
fn next_grid_index(t0: f64, h: f64, t: f64) -> u64 {
    let k = ((t - t0) / h).floor().max(0.0) as u64;
    if t0 + k as f64 * h > t { k } else { k + 1 }
}

/// The first zero of `g = s·v` on the step, as a fraction `θ ∈ (0, 1]` of the step, with the
/// bracket `[θ_lo, θ_hi]` it was found in (`θ = 0`: `g` turns negative immediately after a
/// zero at the start).
///
/// `g` is sampled at 16 equally spaced points of the dense output (the end point from the
/// step itself); the first sample with `g ≤ 0` closes a bracket whose left end has `g > 0`.
/// If the step starts at `g = 0` (just after an event) and the first sample is already
/// `≤ 0`, the bracket's left end is searched by halving towards the start.
pub(crate) fn find_zero(
    seg: &Segment,
    s: f64,
    v_start: f64,
    v_end: f64,
) -> Option<(f64, f64, f64)> {
    const N: usize = 16;
    // A cheap certificate that no sample can reach g ≤ 0: in Hairer's nested form every factor
    // θ, 1 − θ lies in [0, 1], so |v(θ) − v0| ≤ Σ_j |F_j[1]| on the whole step, and the nested
    // evaluation rounds that sum by at most ~14ε relative (the margin is 1e-12). When both ends
    // have s·v > 0 and s·v0 exceeds the bound, every sample the loop below would take is > 0 and
    // it would return `None`: skip it (most steps away from a reversal; bit-identical results).
    if let Dense::Dop853 { y0, f } = &seg.dense {
        let bound: f64 = f.iter().map(|fj| fj[1].abs()).sum();
        if s * v_end > 0.0 && s * y0[1] > bound * (1.0 + 1e-12) && y0[1] == v_start {
            return None;
        }
    }
    let h = seg.tb - seg.ta;
    let g = |th: f64| s * seg.eval(seg.ta + th * h)[1];
    let mut left = 0.0;
    let mut g_left = s * v_start;
    for k in 1..=N {
        let th = k as f64 / N as f64;
        let gk = if k == N { s * v_end } else { g(th) };
        if gk <= 0.0 {
            if gk == 0.0 && k == N {
                return Some((1.0, left, 1.0));
            }
            if g_left <= 0.0 {
                // Just after an event: find a point with g > 0 between the start and `th`.
                let mut right = th;
                let mut found = false;
                for _ in 0..60 {
                    let mid = 0.5 * right;
                    let gm = g(mid);
                    if gm > 0.0 {
                        left = mid;
                        g_left = gm;
                        found = true;
                        break;
                    }
                    right = mid;
                }
                if !found {
                    // v leaves zero against the slip direction at once: a zero at the very
                    // start of the step (see the caller).
                    return Some((0.0, 0.0, 0.0));
                }
                let gr = g(right);
                return Some((brent(g, left, right, g_left, gr), left, right));
            }
            return Some((brent(g, left, th, g_left, gk), left, th));
        }
        left = th;
        g_left = gk;
    }
    None
}
