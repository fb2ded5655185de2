//! An error estimate that needs no reference: the approximation's own defect `R` propagated by (the method and its reasoning: [`defect_error_estimate`]).

use crate::error::OptimError;
use crate::piecewise::{Piece, PiecewiseSolution};
use oham_model::{DamperLaw, Jet, residual_with_sign, sgn};

/// The estimate on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorEstimate {
    /// Grid times (uniform on each piece, the breakpoints included).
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
///
/// the equation linearised along it.
///
/// With `x = x̄ + e` and `y = ȳ + e_y`, eq. (29) minus its defect `R(x̄)` gives, to first order
/// in `e` and away from velocity zeros (where `sgn(x') = sgn(x̄')`),
///
/// ```text
/// e'' + 2c·e_y + (1 + 3α x̄²)·e = −R(t),    e_y' = μ (e' − e_y),    e(t0) = e'(t0) = e_y(t0) = 0
/// ```
///
/// Under forcing ([`PiecewiseSolution::forcing`]) `R` is the residual of the forced
/// eq. (29) + F, `R − F(t)`; the forcing does not depend on `x`, so the linearisation is the
/// same.
///
/// integrated here by classical RK4, piece by piece (at least `steps_per_unit` steps per unit
/// time, uniform on each piece, so that no step straddles a breakpoint where `x̄''` and `R`
/// jump; `R` and `x̄` sampled from the piece at the stages). On a stuck piece the true motion
/// is stuck too (friction absorbs the load), so `e` is held and `e'` set to 0 there while `e_y`
/// relaxes with rate `μ`. What the estimate leaves out: the `sgn` mismatch near reversals
/// (an impulse of `2β` times the offset of the reversal times, second order when the offset is
/// small), stick times that move (`δt = δv/|x''|`, see `docs/method.md` §4a), and the
/// quadratic terms, which matter only once `e` is no longer small.
pub fn defect_error_estimate<L: DamperLaw + ?Sized>(
    sol: &PiecewiseSolution,
    p: &L,
    steps_per_unit: usize,
) -> Result<ErrorEstimate, OptimError> {
    if steps_per_unit == 0 {
        return Err(OptimError::InvalidSetting {
            field: "steps_per_unit",
            value: 0.0,
            reason: "must be >= 1",
        });
    }
    let (t0, _) = sol.interval();
    let mu = p.mu();
    let forcing = sol.forcing();
    let forced = !forcing.is_zero();
    let mut s = [0.0; 3];
    let mut out = ErrorEstimate {
        t: vec![t0],
        e: vec![0.0],
    };
    // Piece by piece, so that no step straddles a breakpoint, where x̄'' and R jump.
    for piece in sol.pieces() {
        let (a, b) = piece.interval();
        let m = ((b - a) * steps_per_unit as f64).ceil().max(1.0) as usize;
        let h = (b - a) / m as f64;
        match piece {
            Piece::Stuck(_) => {
                // The true motion is stuck too: the error is held, its velocity is 0, the
                // memory error relaxes.
                s[1] = 0.0;
                for i in 1..=m {
                    out.t.push(a + i as f64 * h);
                    out.e.push(s[0]);
                }
                s[2] *= (-mu * (b - a)).exp();
            }
            Piece::Ansatz(seg) => {
                // sgn(x̄') at the piece's ends is its one-sided limit from inside: a piece
                // snapped to a reversal ends (or starts) at x̄' = 0, where the sign of a
                // rounding-sized x̄' would put a spurious ±β into R.
                let delta = 1e-9 * (b - a);
                let inside_sign =
                    |t: f64| -> Result<f64, OptimError> { Ok(sgn(seg.jet_abs(t)?.dx)) };
                let (sgn_a, sgn_b) = (inside_sign(a + delta)?, inside_sign(b - delta)?);
                let f = |t: f64, s: [f64; 3]| -> Result<[f64; 3], OptimError> {
                    let j = seg.jet_abs(t)?;
                    let sv = if t <= a {
                        sgn_a
                    } else if t >= b {
                        sgn_b
                    } else {
                        sgn(j.dx)
                    };
                    let r = residual_with_sign(p, &j, sv);
                    // Under forcing the defect is that of the forced eq. (29) + F.
                    let r = if forced { r - forcing.eval(t) } else { r };
                    let k = p.restoring_slope(j.x);
                    let kv = p.residual_velocity_slope(j.dx);
                    // m_e e'' = −R − 2c e_y − g'(x̄) e − (c0 + φ'(|x̄'|)) e'
                    let e = Jet {
                        x: s[0],
                        dx: s[1],
                        ddx: 0.0,
                        memory: s[2],
                    };
                    let acc = p.variation_acceleration(r, k, kv, &e);
                    Ok([s[1], acc, mu * (s[1] - s[2])])
                };
                let add = |x: [f64; 3], d: [f64; 3], w: f64| {
                    [x[0] + w * d[0], x[1] + w * d[1], x[2] + w * d[2]]
                };
                for i in 0..m {
                    let t = a + i as f64 * h;
                    let k1 = f(t, s)?;
                    let k2 = f(t + 0.5 * h, add(s, k1, 0.5 * h))?;
                    let k3 = f(t + 0.5 * h, add(s, k2, 0.5 * h))?;
                    let k4 = f(t + h, add(s, k3, h))?;
                    for q in 0..3 {
                        s[q] += h / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q]);
                    }
                    out.t.push(if i + 1 == m {
                        b
                    } else {
                        a + (i + 1) as f64 * h
                    });
                    out.e.push(s[0]);
                }
            }
        }
    }
    Ok(out)
}
