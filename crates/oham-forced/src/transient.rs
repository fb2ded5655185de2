//! The periodic steady state reached after the transient, by the reference.

use oham_model::State;

use crate::error::ForcedError;
use crate::system::ForcedSystem;

/// What the motion settles into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Response {
    /// Period `T` of the forcing.
    Periodic,
    /// Period `order · T` (a subharmonic response), `order ∈ 2..=4`.
    Subharmonic {
        /// The period's multiple of `T`.
        order: usize,
    },
    /// Neither within the budget: quasi-periodic, chaotic, or a slow transient.
    NotPeriodic,
}

/// The result of [`settle`].
#[derive(Debug, Clone, PartialEq)]
pub struct Transient {
    /// The state at the start of the last period solved (`t = periods · T`).
    pub state: State,
    /// Periods solved.
    pub periods: usize,
    /// The last period-to-period change `‖s_{k+m} − s_k‖∞ / (1 + ‖s_k‖∞)` of the reported
    /// `m` (1 when not periodic).
    pub change: f64,
    /// What the motion settled into.
    pub response: Response,
}

/// Iterate the period map from `initial` until the **period-to-period test**
/// `‖s_{k+1} − s_k‖∞ ≤ tol (1 + ‖s_k‖∞)` holds (periodic), or `‖s_{k+1} − s_{k+1−m}‖∞ ≤
/// tol (1 + ‖s_k‖∞)` for `m ∈ 2..=4` while the period-1 change is still above `1e3 · tol`
/// (a subharmonic of order `m`), or `max_periods` periods are spent (not periodic).
///
/// # Errors
/// [`ForcedError::InvalidSetting`] for `tol` not in `(0, 1)` or `max_periods = 0`; reference
/// failures.
pub fn settle(
    sys: &ForcedSystem,
    omega: f64,
    initial: State,
    max_periods: usize,
    tol: f64,
) -> Result<Transient, ForcedError> {
    if !(tol > 0.0 && tol < 1.0) {
        return Err(ForcedError::InvalidSetting {
            field: "tol",
            rule: "must be in (0, 1)",
            value: tol,
        });
    }
    if max_periods == 0 {
        return Err(ForcedError::InvalidSetting {
            field: "max_periods",
            rule: "must be >= 1",
            value: 0.0,
        });
    }
    let norm = |a: [f64; 3]| a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let diff = |a: State, b: State| norm([a.x - b.x, a.v - b.v, a.y - b.y]);
    let mut history = vec![initial];
    let mut change = f64::INFINITY;
    for k in 0..max_periods {
        let s = history[k];
        let next = sys.period_map(omega, s)?;
        let scale = 1.0 + norm(s.to_array());
        change = diff(next, s) / scale;
        history.push(next);
        if change <= tol {
            return Ok(Transient {
                state: next,
                periods: k + 1,
                change,
                response: Response::Periodic,
            });
        }
        if change > 1e3 * tol {
            for m in 2..=4 {
                if k + 1 >= m {
                    let c = diff(next, history[k + 1 - m]) / scale;
                    if c <= tol {
                        return Ok(Transient {
                            state: next,
                            periods: k + 1,
                            change: c,
                            response: Response::Subharmonic { order: m },
                        });
                    }
                }
            }
        }
    }
    Ok(Transient {
        state: *history.last().unwrap_or(&initial),
        periods: max_periods,
        change,
        response: Response::NotPeriodic,
    })
}
