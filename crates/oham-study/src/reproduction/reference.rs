//! Stage 1: the numerical references — DOP853 (rtol = atol = 1e-12, event location, exact
//! stick–slip) and the paper's fixed-step RK4 (h = 1e-3) beside it.

use crate::StudyError;
use oham_model::Case;
use oham_reference::{Dop853, Problem, Rk4, Solution};

/// DOP853 tolerances (relative and absolute).
pub const TOL: f64 = 1e-12;
/// The paper's RK4 step.
pub const RK4_H: f64 = 1e-3;

/// Both reference solutions.
pub struct References {
    /// DOP853 at [`TOL`].
    pub dop853: Solution,
    /// Plain RK4 at [`RK4_H`], as the paper used it (`sgn v` evaluated in every stage).
    pub rk4: Solution,
    /// Switch-aware RK4 at [`RK4_H`] (steps end at the zeros of `v`, exact stick/slip).
    pub rk4_switch_aware: Solution,
}

/// Solve the case on `[t0, t1]` with both methods.
pub fn solve(case: Case, t0: f64, t1: f64) -> Result<References, StudyError> {
    let problem = Problem::new(case, t0, t1).map_err(StudyError::reference("reference problem"))?;
    let dop853 = Dop853::new(TOL, TOL)
        .and_then(|m| m.solve(&problem))
        .map_err(StudyError::reference("DOP853"))?;
    let rk4 = Rk4::new(RK4_H)
        .and_then(|m| m.solve(&problem))
        .map_err(StudyError::reference("RK4"))?;
    let rk4_switch_aware = Rk4::new(RK4_H)
        .and_then(|m| m.switch_aware(true).solve(&problem))
        .map_err(StudyError::reference("switch-aware RK4"))?;
    Ok(References {
        dop853,
        rk4,
        rk4_switch_aware,
    })
}

/// `(x, v)` of a solution on a grid.
pub fn sample(sol: &Solution, grid: &[f64]) -> Result<(Vec<f64>, Vec<f64>), StudyError> {
    let mut x = Vec::with_capacity(grid.len());
    let mut v = Vec::with_capacity(grid.len());
    for &t in grid {
        let s = sol
            .state_at(t)
            .map_err(StudyError::reference(format!("reference at t = {t}")))?;
        x.push(s.x);
        v.push(s.v);
    }
    Ok((x, v))
}
