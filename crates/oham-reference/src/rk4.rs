//! The classical fourth-order Runge–Kutta method with a fixed step, as the paper used (§4,
//! Fig. 5), in two variants.

use oham_model::{DamperLaw, Mode, sgn};

use crate::error::{ReferenceError, finite};
use crate::events::{Control, StepOut, Stepper, f_of, integrate};
use crate::problem::Problem;
use crate::solution::{Dense, Segment, Solution, Stats};

/// Classical RK4 with fixed step `h`; dense output by cubic Hermite interpolation.
///
/// - **Plain** (`switch_aware(false)`, the default): every stage evaluates the discontinuous
///   right-hand side with `sgn(v)` (`sgn 0 = 0`), exactly what a textbook RK4 applied to (29)
///   does. Steps straddle the zeros of `v`, so the order drops to one near a reversal, and
///   where the mass should stick the stages keep flipping `sgn v`: the numerical velocity
///   *chatters* (jitters from step to step at the level `βh`) and the mass creeps instead of
///   resting (`tests/coulomb.rs` shows both). No events are reported; [`Solution::mode_at`]
///   gives the sign of `v` at the start of each step.
/// - **Switch-aware** (`switch_aware(true)`): the smooth field of the current slip direction is
///   integrated; each zero of `v` is located on the Hermite interpolant and the step is
///   retaken to end exactly there (the step length Newton-polished on the retaken RK4 step);
///   stick and slip are handled as in [`crate::Dop853`] (closed-form stick, exact slip time).
///   Steps end on the grid `t0 + k h` and at events. The observed order is 4 on the paper's
///   case.
///
/// At most [`Rk4::DEFAULT_MAX_STEPS`] steps unless set with [`Rk4::max_steps`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk4 {
    h: f64,
    switch_aware: bool,
    max_steps: usize,
}

impl Rk4 {
    /// Default step budget: 10 000 000.
    pub const DEFAULT_MAX_STEPS: usize = 10_000_000;

    /// Plain RK4 with step `h`.
    ///
    /// # Errors
    /// [`ReferenceError::NotFinite`] / [`ReferenceError::NonPositiveStep`] unless `h` is
    /// finite and `> 0`.
    pub fn new(h: f64) -> Result<Self, ReferenceError> {
        finite("h", h)?;
        if h <= 0.0 {
            return Err(ReferenceError::NonPositiveStep {
                field: "h",
                value: h,
            });
        }
        Ok(Self {
            h,
            switch_aware: false,
            max_steps: Self::DEFAULT_MAX_STEPS,
        })
    }

    /// Choose the switch-aware variant (`true`) or the plain one (`false`, default).
    pub const fn switch_aware(mut self, on: bool) -> Self {
        self.switch_aware = on;
        self
    }

    /// Set the step budget (default [`Rk4::DEFAULT_MAX_STEPS`]).
    pub const fn max_steps(mut self, n: usize) -> Self {
        self.max_steps = n;
        self
    }

    /// The step size.
    pub const fn h(&self) -> f64 {
        self.h
    }

    /// Solve `problem` on `[t0, t_end]`.
    ///
    /// # Errors
    /// [`ReferenceError::MaxStepsExceeded`] if more than the step budget is needed,
    /// [`ReferenceError::Diverged`] if the solution becomes non-finite.
    pub fn solve(&self, problem: &Problem) -> Result<Solution, ReferenceError> {
        self.solve_with_law(problem, problem.params())
    }

    /// As [`Rk4::solve`], for any damper law instead of `problem.params()`.
    ///
    /// # Errors
    /// As [`Rk4::solve`].
    pub fn solve_with_law<L: DamperLaw + ?Sized>(
        &self,
        problem: &Problem,
        law: &L,
    ) -> Result<Solution, ReferenceError> {
        if !problem.forcing().is_zero() {
            return Err(ReferenceError::Unsupported {
                method: "rk4",
                what: "a non-zero forcing",
            });
        }
        if self.switch_aware {
            integrate(
                problem,
                law,
                &RawRk4,
                Control::Fixed { h: self.h },
                self.max_steps,
            )
        } else {
            self.solve_plain(problem, law)
        }
    }

    fn solve_plain<L: DamperLaw + ?Sized>(
        &self,
        problem: &Problem,
        law: &L,
    ) -> Result<Solution, ReferenceError> {
        let p = law;
        let (t0, t_end) = (problem.t0(), problem.t_end());
        let rhs = |s: &[f64; 3]| plain_rhs(p, s);
        let mut stats = Stats::default();
        let mut segments = Vec::new();
        let mut y = problem.initial().to_array();
        let mut f = rhs(&y);
        stats.rhs_evals += 1;
        let mut t = t0;
        let mut k: u64 = 0;
        while t < t_end {
            if stats.accepted >= self.max_steps {
                return Err(ReferenceError::MaxStepsExceeded {
                    steps: stats.accepted,
                    t_reached: t,
                });
            }
            k += 1;
            let t_next = (t0 + k as f64 * self.h).min(t_end);
            let h = t_next - t;
            let y_new = rk4_step(&rhs, &y, &f, h);
            stats.rhs_evals += 4;
            if !y_new.iter().all(|c| c.is_finite()) {
                return Err(ReferenceError::Diverged { t: t_next });
            }
            let f_new = rhs(&y_new);
            stats.accepted += 1;
            let mode = if y[1] == 0.0 {
                Mode::Stick
            } else {
                Mode::slip_for(y[1])
            };
            segments.push(Segment {
                ta: t,
                tb: t_next,
                mode,
                dense: Dense::Hermite {
                    y0: y,
                    f0: f,
                    y1: y_new,
                    f1: f_new,
                },
            });
            t = t_next;
            y = y_new;
            f = f_new;
        }
        Ok(Solution::new(t0, t_end, segments, Vec::new(), stats))
    }
}

/// The discontinuous right-hand side with `sgn(v)` evaluated as is (`sgn 0 = 0`).
fn plain_rhs<L: DamperLaw + ?Sized>(p: &L, s: &[f64; 3]) -> [f64; 3] {
    [
        s[1],
        p.acceleration(s[0], s[1], s[2], sgn(s[1])),
        p.mu() * (s[1] - s[2]),
    ]
}

/// One classical RK4 step; `f = rhs(y)` is passed in (it is the previous step's end slope).
/// The end slope is *not* evaluated here (3 + 1 = 4 new evaluations per step).
pub(crate) fn rk4_step<const N: usize>(
    rhs: &impl Fn(&[f64; N]) -> [f64; N],
    y: &[f64; N],
    f: &[f64; N],
    h: f64,
) -> [f64; N] {
    let k1 = *f;
    let y2: [f64; N] = std::array::from_fn(|i| y[i] + 0.5 * h * k1[i]);
    let k2 = rhs(&y2);
    let y3: [f64; N] = std::array::from_fn(|i| y[i] + 0.5 * h * k2[i]);
    let k3 = rhs(&y3);
    let y4: [f64; N] = std::array::from_fn(|i| y[i] + h * k3[i]);
    let k4 = rhs(&y4);
    std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// RK4 on the smooth field of one slip mode (for the event driver).
struct RawRk4;

impl Stepper for RawRk4 {
    fn step<L: DamperLaw + ?Sized>(
        &self,
        p: &L,
        mode: Mode,
        y: &[f64; 3],
        f: &[f64; 3],
        h: f64,
        stats: &mut Stats,
    ) -> StepOut {
        let rhs = |s: &[f64; 3]| f_of(p, mode, s);
        let y_new = rk4_step(&rhs, y, f, h);
        let f_new = rhs(&y_new);
        stats.rhs_evals += 4;
        StepOut {
            y: y_new,
            f: f_new,
            dense: Some(Dense::Hermite {
                y0: *y,
                f0: *f,
                y1: y_new,
                f1: f_new,
            }),
            k: [[0.0; 3]; 13],
            err: 0.0,
        }
    }

    fn dense<L: DamperLaw + ?Sized>(
        &self,
        p: &L,
        mode: Mode,
        y: &[f64; 3],
        out: &StepOut,
        _h: f64,
        stats: &mut Stats,
    ) -> Dense {
        if let Some(d) = &out.dense {
            return *d;
        }
        // Cubic Hermite needs the slope at the *start* of the step; `out.f` is the end slope.
        stats.rhs_evals += 1;
        Dense::Hermite {
            y0: *y,
            f0: f_of(p, mode, y),
            y1: out.y,
            f1: out.f,
        }
    }
}
