//! Gauss–Newton with a QR step and a backtracking line search, for argmin. The method and its reasoning: [`GaussNewtonQr`].

use super::common::{
    LeastSquaresProblem, LocalSettings, LocalState, Outcome, Progress, SolverOutcome, Termination,
    converged_after_step, scaled_norm, termination_status, update_scaling,
};
use super::qr::ColPivLstsq;
use crate::error::OptimError;
use argmin::core::{Error as ArgminError, KV, Problem, Solver, State, TerminationStatus};
use faer::MatRef;
use nalgebra::DVector;

/// Armijo's sufficient-decrease constant.
const ARMIJO_C1: f64 = 1e-4;

/// The Gauss–Newton solver. Runs on any [`LeastSquaresProblem`].
///
/// # The step
/// At `u` with residual `r` and Jacobian `J` (`m × n`), the Gauss–Newton direction `δ` is the
/// least-squares solution of `J δ ≈ −r`, by faer's column-pivoted Householder QR (sequential):
/// `JᵀJ` is never formed, so the conditioning is that of `J`. (argmin's own `GaussNewton`
/// inverts `JᵀJ`, squaring the condition number, and accepts every step.)
///
/// # The line search
/// Along `δ` the cost `f(t) = ‖r(u + tδ)‖²` has slope `f'(0) = 2 rᵀJδ`, which for the
/// least-squares `δ` is `−2‖Jδ‖² ≤ 0`. The trial lengths are `t = 1, 1/2, 1/4, …`
/// ([`LocalSettings::line_search_steps`] of them); the first with a finite cost satisfying
/// Armijo's condition `f(t) ≤ f(0) − 2c₁ t ‖Jδ‖²` (`c₁ = 1e-4`) **and** `f(t) < f(0)` is
/// accepted. If none is, the iteration ends the fit as [`Termination::Stalled`]: an undamped
/// method has nothing else to try (the multistart is the globalisation, as for
/// Levenberg–Marquardt).
///
/// # Termination
/// The tests shared with [`LevenbergMarquardt`](crate::LevenbergMarquardt) after every accepted step: cost converged (relative decrease
/// `≤ ftol`), step converged (`‖D tδ‖ ≤ xtol (‖D u‖ + xtol)`, Moré's scaling `D`), gradient
/// converged (MINPACK's scaled gradient `≤ gtol`). A start with a non-finite residual or
/// Jacobian: [`Termination::NonFinite`].
///
/// Near-singular `J` (the OHAM bases: the published coefficients cancel at 70:1) is where the
/// undamped step is long and the line search does the work; Levenberg–Marquardt stays the
/// default ([`crate::Method`]), and the benchmarks compare both.
#[derive(Debug, Clone)]
pub struct GaussNewtonQr {
    settings: LocalSettings,
    /// The last accepted point, its cost, why it stopped, the work.
    progress: Progress,
}

impl GaussNewtonQr {
    /// A solver with the given settings (`ftol`, `xtol`, `gtol`, `line_search_steps` are used).
    ///
    /// # Errors
    /// As [`LocalSettings::validate`].
    pub fn new(settings: LocalSettings) -> Result<Self, OptimError> {
        settings.validate()?;
        Ok(Self {
            settings,
            progress: Progress::default(),
        })
    }
}

impl<O: LeastSquaresProblem> Solver<O, LocalState> for GaussNewtonQr {
    fn name(&self) -> &str {
        "Gauss-Newton (faer column-pivoted QR, backtracking line search)"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        state: LocalState,
    ) -> Result<(LocalState, Option<KV>), ArgminError> {
        self.progress
            .start(problem, state, "Gauss-Newton", &self.settings)
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        state: LocalState,
    ) -> Result<(LocalState, Option<KV>), ArgminError> {
        self.progress.stats.iterations += 1;
        let u = state
            .get_param()
            .cloned()
            .ok_or_else(|| ArgminError::msg("Gauss-Newton: parameter not set"))?;
        let (m, n) = (self.progress.jac.nrows(), self.progress.jac.ncols());
        let a = MatRef::from_column_major_slice(self.progress.jac.as_slice(), m, n);
        let b: Vec<f64> = self.progress.r.iter().map(|v| -v).collect();
        let delta = DVector::from_vec(ColPivLstsq::new(a).solve(&b));
        if !delta.iter().all(|v| v.is_finite()) {
            self.progress.reason = Some(Termination::Stalled);
            let c = self.progress.accepted_cost;
            return Ok((state.cost(c), None));
        }
        let slope = (&self.progress.jac * &delta).norm_squared();
        let f0 = self.progress.accepted_cost;
        let mut t = 1.0;
        let mut found = None;
        for _ in 0..self.settings.line_search_steps {
            let u_t = &u + &delta * t;
            let r_t = problem.apply(&u_t)?;
            self.progress.stats.residual_evals += 1;
            let c = r_t.norm_squared();
            if c.is_finite() && c < f0 && c <= f0 - 2.0 * ARMIJO_C1 * t * slope {
                found = Some((u_t, r_t, c));
                break;
            }
            t *= 0.5;
        }
        let Some((u_new, r_new, cost_new)) = found else {
            self.progress.reason = Some(Termination::Stalled);
            return Ok((state.cost(f0), None));
        };
        self.progress.stats.accepted += 1;
        let dnorm = t * scaled_norm(&self.progress.d, &delta);
        let unorm = scaled_norm(&self.progress.d, &u_new);
        self.progress.accepted_cost = cost_new;
        self.progress.r = r_new;
        let jac = problem.jacobian(&u_new)?;
        self.progress.stats.jacobian_evals += 1;
        if jac.iter().all(|v| v.is_finite()) {
            self.progress.jac = jac;
            update_scaling(&mut self.progress.d, &self.progress.jac);
        } else {
            self.progress.reason = Some(Termination::Stalled);
        }
        if self.progress.reason.is_none() {
            self.progress.reason = converged_after_step(
                &self.settings,
                f0,
                cost_new,
                dnorm,
                unorm,
                &self.progress.jac,
                &self.progress.r,
            );
        }
        if self.progress.reason.is_none() {
            self.progress.reason = self.progress.stalled_after(cost_new, &self.settings);
        }
        Ok((state.param(u_new).cost(cost_new), None))
    }

    fn terminate(&mut self, _state: &LocalState) -> TerminationStatus {
        termination_status(self.progress.reason)
    }
}

impl Outcome for GaussNewtonQr {
    fn outcome(&self) -> SolverOutcome {
        self.progress.outcome()
    }
}
