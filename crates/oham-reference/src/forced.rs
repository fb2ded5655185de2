//! The forced (non-autonomous) driver: DOP853 with events under an external force `F(t)`.
//!
//! The system `x' = v`, `m_e v' = F(t) − 2c y − c0 v − g(x) − φ(|v|) s`, `y' = μ (v − y)` is
//! made autonomous by carrying the time as a fourth component `t' = 1`, so the very DOP853
//! step, error estimate (on `(x, v, y)` only, as in the unforced driver) and 7th-order dense
//! output of [`crate::Dop853`] apply unchanged; `t` is integrated exactly up to rounding.
//!
//! - **Steps land on a record's sample times** (`Forcing::breaks`): `F'` jumps there, so a
//!   step never straddles one (the method keeps its order on each smooth piece).
//! - **Zeros of `v`** are found on the dense output as in the unforced driver
//!   (`find_zero`: 16 samples, then Brent) and the step is *retaken* so that it ends at the
//!   zero of its own end velocity (Brent's method on the step length, to machine precision):
//!   the event state has `v = 0` exactly.
//! - **Stick and slip.** At `v = 0` the mass sticks while `|g(x) + 2c y − F(t)| ≤ φ(0)`
//!   (`oham_model::system::mode_at_rest_forced`), else it reverses or continues in the
//!   direction `−sgn F_net`. In stick, `x` is fixed and `y` relaxes in closed form; the stick
//!   ends at the break-away time of `oham_model::system::break_away` (the one root finder the
//!   OHAM driver shares), with no steps taken.
//! - **Grazing.** A stick of zero length (the mass touches `v = 0` with `|F_net| = φ(0)` and
//!   breaks away at once) is reported as a stick and a slip event at the same time. If right
//!   after a break-away `v` turns against the slip direction at once (`|F_net| − φ(0)` is at
//!   the rounding level), the mass is held until `|F_net|` exceeds the yield force by 64 ulps
//!   of the forces' scale, as in the unforced driver.

use oham_model::system::{break_away, brent, mode_at_rest_forced, rhs_forced};
use oham_model::{DamperLaw, Forcing, Mode, State};

use crate::dop853::{Factors, Verdict, dop853_dense, dop853_error, dop853_step};
use crate::error::ReferenceError;
use crate::events::{Trace, find_zero, may_hold_zero};
use crate::problem::Problem;
use crate::solution::{Dense, EventKind, Segment, Solution, Stats};

/// The tolerances and budget of the [`Dop853`] that called.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Settings {
    pub(crate) rtol: f64,
    pub(crate) atol: f64,
    pub(crate) max_steps: usize,
    pub(crate) h0: Option<f64>,
    pub(crate) dense_output: bool,
}

/// The augmented field `(x', v', y', t') = (rhs_forced, 1)` in one mode.
fn f4<L: DamperLaw + ?Sized>(p: &L, forcing: &Forcing, mode: Mode, z: &[f64; 4]) -> [f64; 4] {
    let r = rhs_forced(p, forcing, mode, z[3], &State::new(z[0], z[1], z[2]));
    [r.x, r.v, r.y, 1.0]
}

fn head<const M: usize>(z: &[f64; 4]) -> [f64; M] {
    std::array::from_fn(|i| z[i])
}

/// One DOP853 step from `(t, y)` in `mode`: the end state, its derivative and the stages.
struct Step {
    z: [f64; 4],
    k: [[f64; 4]; 13],
}

struct Ctx<'a, L: ?Sized> {
    p: &'a L,
    forcing: &'a Forcing,
}

impl<L: DamperLaw + ?Sized> Ctx<'_, L> {
    fn step(&self, mode: Mode, z: &[f64; 4], f: &[f64; 4], h: f64, stats: &mut Stats) -> Step {
        let mut rhs = |s: &[f64; 4]| f4(self.p, self.forcing, mode, s);
        let (mut z_new, k) = dop853_step(&mut rhs, z, f, h);
        z_new[3] = z[3] + h;
        stats.rhs_evals += 12;
        Step { z: z_new, k }
    }

    fn dense(&self, mode: Mode, z: &[f64; 4], st: &Step, h: f64, stats: &mut Stats) -> Dense {
        let mut rhs = |s: &[f64; 4]| f4(self.p, self.forcing, mode, s);
        let fo = dop853_dense(&mut rhs, z, &st.z, &st.k, h);
        stats.rhs_evals += 3;
        Dense::Dop853 {
            y0: head(z),
            f: std::array::from_fn(|j| head(&fo[j])),
        }
    }
}

/// Integrate a forced `problem` with DOP853 and events.
pub(crate) fn integrate<L: DamperLaw + ?Sized>(
    problem: &Problem,
    law: &L,
    set: Settings,
) -> Result<Solution, ReferenceError> {
    let p = law;
    let forcing = problem.forcing();
    let cx = Ctx { p, forcing };
    let (t0, t_end) = (problem.t0(), problem.t_end());
    let h_max = t_end - t0;
    let mut stats = Stats::default();
    let mut trace = Trace::new();

    let s0 = problem.initial();
    let mut t = t0;
    let mut y = s0.to_array();
    let mut mode = if y[1] > 0.0 {
        Mode::SlipPositive
    } else if y[1] < 0.0 {
        Mode::SlipNegative
    } else {
        mode_at_rest_forced(p, forcing, t, y[0], y[2])
    };
    if mode == Mode::Stick {
        trace.event(t, EventKind::Stick, &y);
    }
    // Hairer's HINIT needs an autonomous field; a small first step grows by up to 6× a step.
    let mut h = set.h0.unwrap_or(1e-3 * h_max).min(h_max);
    let mut last_rejected = false;
    let mut iterations = 0usize;
    let mut stick_margin = 0.0;
    let z_of = |t: f64, y: &[f64; 3]| [y[0], y[1], y[2], t];

    while t < t_end {
        iterations += 1;
        if iterations > set.max_steps {
            return Err(ReferenceError::MaxStepsExceeded {
                steps: iterations - 1,
                t_reached: t,
            });
        }
        if mode == Mode::Stick {
            let slip =
                break_away(p, forcing, t, y[0], y[2], t_end, stick_margin).map_err(
                    |e| match e {
                        oham_model::ModelError::BreakAwayUnbounded { t_reached, .. } => {
                            ReferenceError::BreakAway {
                                t_stick: t,
                                t_reached,
                            }
                        }
                        _ => ReferenceError::BreakAway {
                            t_stick: t,
                            t_reached: t,
                        },
                    },
                )?;
            stick_margin = 0.0;
            match trace.stick(p, t, &y, slip, t_end, false) {
                Some((ts, y_slip, new_mode)) => {
                    (t, y, mode) = (ts, y_slip, new_mode);
                    continue;
                }
                None => break,
            }
        }

        let mut t_target = if t + 1.01 * h >= t_end { t_end } else { t + h };
        if let Some(b) = forcing.next_break_after(t) {
            t_target = t_target.min(b);
        }
        let h_try = t_target - t;
        if h_try.is_nan() || h_try <= 0.0 || 0.1 * h_try <= t.abs() * f64::EPSILON {
            return Err(ReferenceError::StepSizeTooSmall { t, h: h_try });
        }
        let z = z_of(t, &y);
        let f = f4(p, forcing, mode, &z);
        stats.rhs_evals += 1;
        let st = cx.step(mode, &z, &f, h_try, &mut stats);
        let k3: [[f64; 3]; 13] = std::array::from_fn(|j| head(&st.k[j]));
        let err = dop853_error(&y, &head(&st.z), &k3, h_try, set.rtol, set.atol);
        let h_next = match Factors::HAIRER.verdict(err, h_try, h_max, last_rejected) {
            Verdict::Reject(h_retry) => {
                stats.rejected += 1;
                h = h_retry;
                last_rejected = true;
                continue;
            }
            Verdict::Accept(h_after) => h_after,
        };
        last_rejected = false;
        if !st.z.iter().all(|c| c.is_finite()) {
            return Err(ReferenceError::Diverged { t: t + h_try });
        }
        stats.accepted += 1;
        let s = mode.sign();
        // As in the unforced driver: without dense output only the steps that may hold a zero
        // of v form the interpolant and are searched.
        let searched = set.dense_output || may_hold_zero(s, st.z[1], &st.k);
        let dense = if searched {
            cx.dense(mode, &z, &st, h_try, &mut stats)
        } else {
            Dense::Hermite {
                y0: y,
                f0: head(&f),
                y1: head(&st.z),
                f1: head(&st.k[12]),
            }
        };
        let seg = Segment {
            ta: t,
            tb: t_target,
            mode,
            dense,
        };
        let zero = if searched {
            find_zero(&seg, s, y[1], st.z[1])
        } else {
            None
        };
        let located = match zero {
            None => None,
            Some((theta, th_lo, th_hi)) => {
                let evals = std::cell::Cell::new(0usize);
                let phi = |hh: f64| {
                    if hh == 0.0 {
                        return (s * y[1], None);
                    }
                    let mut scratch = Stats::default();
                    let o = cx.step(mode, &z, &f, hh, &mut scratch);
                    evals.set(evals.get() + 1);
                    (s * o.z[1], Some(o))
                };
                let found = if theta <= 0.0 {
                    Some(Err(()))
                } else {
                    // The bracket [a, b] on the step length with φ(a) > 0 ≥ φ(b).
                    let mut b = th_hi * h_try;
                    let mut fb = phi(b).0;
                    if fb > 0.0 {
                        b = h_try;
                        fb = s * st.z[1];
                    }
                    let mut a = th_lo * h_try;
                    let mut fa = phi(a).0;
                    let mut halvings = 0;
                    while fa <= 0.0 && halvings < 60 && a > 0.0 {
                        b = a;
                        fb = fa;
                        a *= 0.5;
                        fa = phi(a).0;
                        halvings += 1;
                    }
                    if fb > 0.0 {
                        // The interpolant dips through v = 0, the step values never do.
                        None
                    } else if fa <= 0.0 {
                        Some(Err(()))
                    } else {
                        let hh = brent(|hh| phi(hh).0, a, b, fa, fb);
                        let o = phi(hh).1.unwrap_or(Step { z: st.z, k: st.k });
                        let d = cx.dense(mode, &z, &o, hh, &mut stats);
                        Some(Ok((hh, o.z, d)))
                    }
                };
                stats.rhs_evals += 12 * evals.get();
                stats.event_restarts += evals.get();
                found
            }
        };
        match located {
            None => {
                trace.piece(seg);
                t = t_target;
                y = head(&st.z);
            }
            Some(Err(())) => {
                // v turns against the slip direction at once: hold (see the module docs).
                stats.accepted -= 1;
                y[1] = 0.0;
                mode = Mode::Stick;
                stick_margin = 64.0
                    * f64::EPSILON
                    * (p.restoring_magnitude(y[0])
                        + (2.0 * p.c() * y[2]).abs()
                        + forcing.magnitude_bound()
                        + p.yield_force());
                trace.hold(t, &y);
            }
            Some(Ok((hh, z_ev, d))) => {
                let t_ev = if hh >= h_try {
                    t_target
                } else {
                    (t + hh).min(t_target)
                };
                trace.piece(Segment {
                    ta: t,
                    tb: t_ev,
                    mode,
                    dense: d,
                });
                t = t_ev;
                y = [z_ev[0], 0.0, z_ev[2]];
                let new_mode = mode_at_rest_forced(p, forcing, t, y[0], y[2]);
                trace.at_rest(t, &y, mode, new_mode);
                mode = new_mode;
            }
        }
        h = h_next;
    }
    Ok(trace.finish(t0, t_end, stats))
}
