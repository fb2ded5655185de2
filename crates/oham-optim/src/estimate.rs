//! An error estimate that needs no reference: the approximation's own defect `R` propagated by
//! the equation linearised along it.
//!
//! With `x = x̄ + e` and `y = ȳ + e_y`, eq. (29) minus its defect `R(x̄)` gives, to first order
//! in `e` and away from velocity zeros (where `sgn(x') = sgn(x̄')`),
//!
//! ```text
//! e'' + 2c·e_y + (1 + 3α x̄²)·e = −R(t),    e_y' = μ (e' − e_y),    e(t0) = e'(t0) = e_y(t0) = 0
//! ```
//!
//! integrated here by classical RK4 on a uniform grid (`steps_per_unit` steps per unit time,
//! `R` and `x̄` sampled from the approximation at the stages). On a stuck piece the true motion
//! is stuck too (friction absorbs the load), so `e` is held and `e'` set to 0 there while `e_y`
//! relaxes with rate `μ`. What the estimate leaves out: the `sgn` mismatch near reversals
//! (an impulse of `2β` times the offset of the reversal times, second order when the offset is
//! small), stick times that move (`δt = δv/|x''|`, see `docs/method.md` §4a), and the
//! quadratic terms, which matter only once `e` is no longer small.

use crate::error::OptimError;
use crate::piecewise::{Piece, PiecewiseSolution};
use oham_model::{Params, residual};

/// The estimate on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorEstimate {
    /// Grid times.
    pub t: Vec<f64>,
    /// Estimated `x − x̄` there.
    pub e: Vec<f64>,
}

impl ErrorEstimate {
    /// `max |e|` over the grid.
    pub fn max_abs(&self) -> f64 {
        self.e.iter().fold(0.0, |m, v| m.max(v.abs()))
    }
}

/// Propagate the approximation's defect through the linearised equation (module docs).
///
/// # Errors
/// [`OptimError::InvalidSetting`] for `steps_per_unit = 0`; evaluation errors of the solution.
pub fn defect_error_estimate(
    sol: &PiecewiseSolution,
    p: &Params,
    steps_per_unit: usize,
) -> Result<ErrorEstimate, OptimError> {
    if steps_per_unit == 0 {
        return Err(OptimError::InvalidSetting {
            field: "steps_per_unit",
            value: 0.0,
            reason: "must be >= 1",
        });
    }
    let (t0, t1) = sol.interval();
    let n = ((t1 - t0) * steps_per_unit as f64).ceil().max(1.0) as usize;
    let h = (t1 - t0) / n as f64;
    let stuck: Vec<(f64, f64)> = sol
        .pieces()
        .iter()
        .filter_map(|pc| match pc {
            Piece::Stuck(s) => Some(s.interval()),
            Piece::Ansatz(_) => None,
        })
        .collect();
    let is_stuck = |t: f64| stuck.iter().any(|&(a, b)| t > a && t < b);
    let (c, mu, alpha) = (p.c(), p.mu(), p.alpha());
    // State [e, e', e_y]; the forcing and stiffness from the approximation at time t.
    let f = |t: f64, s: [f64; 3]| -> Result<[f64; 3], OptimError> {
        if is_stuck(t) {
            return Ok([0.0, 0.0, -mu * s[2]]);
        }
        let j = sol.eval(t.clamp(t0, t1))?;
        let r = residual(p, &j);
        let k = 1.0 + 3.0 * alpha * j.x * j.x;
        Ok([s[1], -r - 2.0 * c * s[2] - k * s[0], mu * (s[1] - s[2])])
    };
    let mut s = [0.0; 3];
    let mut out = ErrorEstimate {
        t: Vec::with_capacity(n + 1),
        e: Vec::with_capacity(n + 1),
    };
    out.t.push(t0);
    out.e.push(0.0);
    for i in 0..n {
        let t = t0 + i as f64 * h;
        let add =
            |a: [f64; 3], b: [f64; 3], w: f64| [a[0] + w * b[0], a[1] + w * b[1], a[2] + w * b[2]];
        let k1 = f(t, s)?;
        let k2 = f(t + 0.5 * h, add(s, k1, 0.5 * h))?;
        let k3 = f(t + 0.5 * h, add(s, k2, 0.5 * h))?;
        let k4 = f(t + h, add(s, k3, h))?;
        for q in 0..3 {
            s[q] += h / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q]);
        }
        let tn = t0 + (i + 1) as f64 * h;
        if is_stuck(tn) {
            s[1] = 0.0;
        }
        out.t.push(tn);
        out.e.push(s[0]);
    }
    Ok(out)
}
