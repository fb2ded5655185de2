//! Moré's trust-region Levenberg–Marquardt (MINPACK's `lmder`) for argmin. The method and its
//! reasoning: [`TrustRegionLm`].

use super::common::{
    LeastSquaresProblem, LocalSettings, LocalState, Outcome, Progress, SolverOutcome, Termination,
    termination_status,
};
use super::lmpar::PivotedQr;
use crate::error::OptimError;
use argmin::core::{Error as ArgminError, KV, Problem, Solver, State, TerminationStatus};
use nalgebra::DVector;

/// The trust-region Levenberg–Marquardt solver of Moré (1978), as MINPACK's `lmder` runs it.
///
/// # The step
/// At `u` with residual `r` and Jacobian `J` (`m × n`), `J` is factored **once**,
/// `J P = Q R` (column-pivoted Householder QR). A trial step `p` solves the damped problem
/// `min ‖[J; √par D] p + [r; 0]‖` for the damping `par` at which the scaled step fills the
/// trust region, `‖D p‖ ≈ Δ` (`par = 0` when the Gauss–Newton step is inside it): the
/// diagonal rows are rotated into `R` by Givens rotations (`O(n²)`), and `par` comes from
/// Moré's safeguarded Newton iteration on `‖D p(par)‖ − Δ` (`lmpar`, at most 10 such solves).
/// A rejected trial shrinks `Δ` and is solved again **from the same factor** — no residual
/// pass beyond the trial's own and no new factorisation. `D` is Moré's scaling:
/// `D_j = ‖J_{:,j}‖` at the start (`1` for a zero column), then `D_j = max(D_j, ‖J_{:,j}‖)`.
///
/// # The trust region
/// With `ρ` the ratio of the actual to the predicted relative reduction of `‖r‖`, MINPACK's
/// rules: `ρ ≤ 1/4` shrinks `Δ` (by a factor in `[1/10, 1/2]`, from a quadratic fit along
/// the step); `ρ ≥ 3/4` (or `par = 0`) sets `Δ = 2‖D p‖`. The trial is accepted if
/// `ρ ≥ 10⁻⁴` **and** its cost is strictly lower than the last accepted one (so, like every
/// solver of this crate, the cost never increases), and the Jacobian is then evaluated and
/// factored at the new point. The initial radius is [`LocalSettings::step_bound`] `· ‖D u0‖`
/// (MINPACK's `factor`, 100), and it is capped by the first step's length.
///
/// # Termination ([`Termination`])
/// After every trial (accepted or not), MINPACK's tests: cost converged when both the actual
/// and the predicted relative reductions of `‖r‖²` are `≤ ftol` (and `ρ ≤ 2`); step converged
/// when `Δ ≤ xtol ‖D u‖` — and, as in [`crate::LevenbergMarquardt`], only with light damping
/// `par ≤ 1` (a region shrunk to nothing under heavy damping is [`Termination::Stalled`]: the
/// cost is then typically discontinuous, e.g. where `sgn(x̄')` flips at a node); gradient
/// converged when MINPACK's scaled gradient `max_j |J_{:,j}·r| / (‖J_{:,j}‖ ‖r‖) ≤ gtol`
/// (also for `r = 0`). Stalled: `max_rejections` rejections in a row, or MINPACK's "no further
/// reduction possible" (the tests above with machine epsilon). With a
/// [`LocalSettings::target_cost`] `> 0`, an accepted cost at or below it ends the fit as
/// [`Termination::TargetReached`]. One argmin iteration is one trial step.
///
/// # Requirements on the problem
/// A residual map and its Jacobian, any `m ≥ 1` (a system with `m < n` is padded with zero
/// rows, as MINPACK requires `m ≥ n`).
///
/// # References
/// J. J. Moré, *The Levenberg–Marquardt algorithm: implementation and theory*, LNM 630 (1978);
/// J. J. Moré, B. S. Garbow, K. E. Hillstrom, *User guide for MINPACK-1*, ANL-80-74 (1980).
#[derive(Debug, Clone)]
pub struct TrustRegionLm {
    settings: LocalSettings,
    qr: PivotedQr,
    /// Moré's scaling `D`.
    diag: Vec<f64>,
    /// The trust radius `Δ` (in `‖D ·‖`).
    delta: f64,
    /// The Levenberg–Marquardt parameter of the last trial (the damping, relative to `D²`).
    par: f64,
    /// `‖r‖` and `‖D u‖` at the last accepted point.
    fnorm: f64,
    xnorm: f64,
    /// No step accepted yet (the first trial caps `Δ`).
    first: bool,
    rejections: u32,
    /// The trial solution `x` (the step is `−x`).
    x: Vec<f64>,
    progress: Progress,
}

impl TrustRegionLm {
    /// A solver with the given settings (`max_iters`, `ftol`, `xtol`, `gtol`,
    /// `max_rejections`, `step_bound`, `target_cost` and the stall window are used).
    ///
    /// # Errors
    /// As [`LocalSettings::validate`].
    pub fn new(settings: LocalSettings) -> Result<Self, OptimError> {
        settings.validate()?;
        Ok(Self {
            settings,
            qr: PivotedQr::default(),
            diag: Vec::new(),
            delta: 0.0,
            par: 0.0,
            fnorm: 0.0,
            xnorm: 0.0,
            first: true,
            rejections: 0,
            x: Vec::new(),
            progress: Progress::default(),
        })
    }

    /// Factor the accepted point's Jacobian, update `D`, test the gradient.
    fn factor(&mut self) {
        self.qr
            .factor(&self.progress.jac, self.progress.r.as_slice());
        let n = self.qr.acnorm.len();
        if self.diag.len() != n {
            self.diag = self
                .qr
                .acnorm
                .iter()
                .map(|&c| if c == 0.0 { 1.0 } else { c })
                .collect();
        } else {
            for (d, &c) in self.diag.iter_mut().zip(&self.qr.acnorm) {
                *d = d.max(c);
            }
        }
        let g = if self.fnorm == 0.0 {
            0.0
        } else {
            self.qr.scaled_gradient(self.fnorm)
        };
        if g <= self.settings.gtol {
            self.progress.reason = Some(Termination::GradientConverged);
        } else if g <= f64::EPSILON {
            self.progress.reason = Some(Termination::Stalled);
        }
    }

    fn scaled_norm(&self, v: &[f64]) -> f64 {
        v.iter()
            .zip(&self.diag)
            .map(|(v, d)| (v * d).powi(2))
            .sum::<f64>()
            .sqrt()
    }
}

impl<O: LeastSquaresProblem> Solver<O, LocalState> for TrustRegionLm {
    fn name(&self) -> &str {
        "trust-region Levenberg-Marquardt (Moré, MINPACK lmder)"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        state: LocalState,
    ) -> Result<(LocalState, Option<KV>), ArgminError> {
        let (state, kv) = self
            .progress
            .start(problem, state, "trust-region LM", &self.settings)?;
        if self.progress.reason.is_some() {
            return Ok((state, kv));
        }
        self.fnorm = self.progress.accepted_cost.sqrt();
        self.factor();
        let u = state
            .get_param()
            .ok_or_else(|| ArgminError::msg("trust-region LM: parameter not set"))?;
        self.xnorm = self.scaled_norm(u.as_slice());
        self.delta = if self.xnorm == 0.0 {
            self.settings.step_bound
        } else {
            self.settings.step_bound * self.xnorm
        };
        self.x = vec![0.0; u.len()];
        Ok((state, kv))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        state: LocalState,
    ) -> Result<(LocalState, Option<KV>), ArgminError> {
        const P1: f64 = 0.1;
        const P25: f64 = 0.25;
        const P75: f64 = 0.75;
        const P0001: f64 = 1e-4;
        let eps = f64::EPSILON;
        self.progress.stats.iterations += 1;
        let u = state
            .get_param()
            .cloned()
            .ok_or_else(|| ArgminError::msg("trust-region LM: parameter not set"))?;
        let (par, _) = self.qr.lmpar(&self.diag, self.delta, self.par, &mut self.x);
        self.par = par;
        // The step p = −x.
        for v in self.x.iter_mut() {
            *v = -*v;
        }
        let pnorm = self.scaled_norm(&self.x);
        if !(pnorm.is_finite() && self.x.iter().all(|v| v.is_finite())) {
            self.progress.reason = Some(Termination::Stalled);
            return Ok((state.cost(self.progress.accepted_cost), None));
        }
        if self.first {
            self.delta = self.delta.min(pnorm);
        }
        let u_new = &u + DVector::from_column_slice(&self.x);
        let r_new = problem.apply(&u_new)?;
        self.progress.stats.residual_evals += 1;
        let cost_new = r_new.norm_squared();
        let fnorm1 = if cost_new.is_finite() {
            cost_new.sqrt()
        } else {
            f64::INFINITY
        };
        let fnorm = self.fnorm;
        let actred = if P1 * fnorm1 < fnorm {
            1.0 - (fnorm1 / fnorm).powi(2)
        } else {
            -1.0
        };
        // The predicted reduction and the directional derivative, from R.
        let temp1 = self.qr.r_times(&self.x) / fnorm;
        let temp2 = par.sqrt() * pnorm / fnorm;
        let prered = temp1 * temp1 + temp2 * temp2 / 0.5;
        let dirder = -(temp1 * temp1 + temp2 * temp2);
        let ratio = if prered != 0.0 { actred / prered } else { 0.0 };
        if ratio <= P25 {
            let mut temp = if actred >= 0.0 {
                0.5
            } else {
                0.5 * dirder / (dirder + 0.5 * actred)
            };
            if P1 * fnorm1 >= fnorm || temp < P1 {
                temp = P1;
            }
            self.delta = temp * self.delta.min(pnorm / P1);
            self.par /= temp;
        } else if self.par == 0.0 || ratio >= P75 {
            self.delta = pnorm / 0.5;
            self.par *= 0.5;
        }
        let accepted =
            ratio >= P0001 && cost_new.is_finite() && cost_new < self.progress.accepted_cost;
        let state = if accepted {
            self.first = false;
            self.rejections = 0;
            self.progress.stats.accepted += 1;
            self.progress.accepted_cost = cost_new;
            self.progress.r = r_new;
            self.fnorm = fnorm1;
            self.xnorm = self.scaled_norm(u_new.as_slice());
            let jac = problem.jacobian(&u_new)?;
            self.progress.stats.jacobian_evals += 1;
            if jac.iter().all(|v| v.is_finite()) {
                self.progress.jac = jac;
                self.factor();
            } else {
                // The point is accepted; its model is not usable.
                self.progress.reason = Some(Termination::Stalled);
            }
            if self.settings.target_cost > 0.0 && cost_new <= self.settings.target_cost {
                self.progress.reason = Some(Termination::TargetReached);
            }
            if self.progress.reason.is_none() {
                self.progress.reason = self.progress.stalled_after(cost_new, &self.settings);
            }
            state.param(u_new).cost(cost_new)
        } else {
            self.rejections += 1;
            if self.rejections >= self.settings.max_rejections {
                self.progress.reason.get_or_insert(Termination::Stalled);
            }
            state.cost(self.progress.accepted_cost)
        };
        if self.progress.reason.is_none() {
            let ftol = self.settings.ftol;
            self.progress.reason = if actred.abs() <= ftol && prered <= ftol && 0.5 * ratio <= 1.0 {
                Some(Termination::CostConverged)
            } else if self.delta <= self.settings.xtol * self.xnorm {
                Some(if self.par <= 1.0 {
                    Termination::StepConverged
                } else {
                    Termination::Stalled
                })
            } else if (actred.abs() <= eps && prered <= eps && 0.5 * ratio <= 1.0)
                || self.delta <= eps * self.xnorm
            {
                Some(Termination::Stalled)
            } else {
                None
            };
        }
        Ok((state, None))
    }

    fn terminate(&mut self, _state: &LocalState) -> TerminationStatus {
        termination_status(self.progress.reason)
    }
}

impl Outcome for TrustRegionLm {
    fn outcome(&self) -> SolverOutcome {
        self.progress.outcome()
    }
}
