//! Local solvers: one least-squares minimisation from one start. The method and its reasoning: [`least_squares`].

mod common;
mod gn;
mod lm;
mod lmpar;
mod qr;
mod trust;

pub use common::{
    FitStats, LeastSquaresProblem, LocalProblem, LocalSettings, LocalState, Method, Termination,
};
pub use gn::GaussNewtonQr;
pub use lm::LevenbergMarquardt;
pub use trust::TrustRegionLm;

use crate::error::OptimError;
use crate::functional::SegmentProblem;
use argmin::core::{Executor, Solver};
use common::{Outcome, SolverOutcome};
use nalgebra::DVector;
use oham_model::DamperLaw;

/// Run `solver` from `u0` through argmin's [`Executor`].
fn run_solver<O, S>(
    problem: O,
    solver: S,
    u0: &DVector<f64>,
    settings: &LocalSettings,
) -> Result<(Option<DVector<f64>>, SolverOutcome), OptimError>
where
    O: LeastSquaresProblem,
    S: Solver<O, LocalState> + Outcome,
{
    let res = Executor::new(problem, solver)
        .configure(|s| s.param(u0.clone()).max_iters(settings.max_iters))
        .run()
        .map_err(|e| OptimError::LocalSolver {
            method: settings.method.name(),
            message: e.to_string(),
        })?;
    let out = res.solver.outcome();
    Ok((res.state.param, out))
}

/// Check a start against the resolution bounds of [`SegmentProblem::upper`].
pub(crate) fn check_bounds<L: DamperLaw>(
    problem: &SegmentProblem<'_, L>,
    p: &[f64],
    start: usize,
) -> Result<(), OptimError> {
    for (j, (&v, &hi)) in p.iter().zip(problem.upper()).enumerate() {
        if v >= hi {
            return Err(OptimError::StartAboveResolution {
                start,
                field: problem.ansatz.param_name(j),
                value: v,
                max: hi,
            });
        }
    }
    Ok(())
}

/// The outcome of [`least_squares`] on any problem.
#[derive(Debug, Clone, PartialEq)]
pub struct LeastSquaresFit {
    /// The last accepted point (the start if no step was accepted).
    pub u: Vec<f64>,
    /// `‖r(u)‖²`.
    pub cost: f64,
    /// `‖r(u0)‖²`.
    pub start_cost: f64,
    /// Why it stopped; [`Termination::converged`] only when the solver's own criterion held.
    pub termination: Termination,
    /// Work counters.
    pub stats: FitStats,
}

/// Minimise `‖r(u)‖²` for any [`LeastSquaresProblem`] from `u0` with the method of
/// `settings.method`, through argmin's [`Executor`] (at most `settings.max_iters` iterations).
///
/// Only decreasing steps are accepted by either method, so `cost ≤ start_cost`. A start with
/// a non-finite residual or Jacobian returns [`Termination::NonFinite`] with `u = u0`.
///
/// # Errors
/// As [`LocalSettings::validate`]; [`OptimError::LocalSolver`] if argmin reports an error (the
/// problem's own `Err` from `apply` or `jacobian`).
///
/// Three [`argmin::core::Solver`]s, one file each, all generic over any
/// [`LeastSquaresProblem`] (an argmin `Operator + Jacobian` on nalgebra), all taking their step
/// by a column-pivoted QR (never `JᵀJ`) and accepting only decreasing steps:
/// - [`LevenbergMarquardt`] (`lm.rs`, the default): damped steps with Moré scaling, Nielsen's
///   damping rule and Transtrum–Sethna geodesic acceleration;
/// - [`GaussNewtonQr`] (`gn.rs`): the undamped step with a backtracking line search;
/// - [`TrustRegionLm`] (`trust.rs`, with its linear algebra in `lmpar.rs`): Moré's
///   trust-region LM as MINPACK's `lmder` runs it — one QR per Jacobian, every damped trial
///   step from the triangular factor by Givens rotations.
///
/// What they share lives in `common.rs` (settings [`LocalSettings`] and [`Method`], the problem
/// [`LocalProblem`] / [`LocalState`], the outcome [`Termination`] / [`FitStats`], the convergence
/// tests) and `qr.rs` (the step). This file runs them: [`least_squares`] on any problem through
/// argmin's [`Executor`], [`fit_local`] on a [`SegmentProblem`] in ansatz parameters.
///
/// # Termination ([`Termination`])
/// Both solvers apply the same tests after an accepted step from cost `old` to `new`: cost
/// converged if `new = 0` or the relative decrease is `≤ ftol`; step converged if
/// `‖D δ‖ ≤ xtol (‖D u‖ + xtol)` (`D` Moré's column scaling); gradient converged if MINPACK's
/// scaled gradient `max_j |J_{:,j}·r| / (‖J_{:,j}‖ ‖r‖) ≤ gtol` (also when `r = 0`). A start with
/// a non-finite residual or Jacobian: [`Termination::NonFinite`]; argmin's iteration limit:
/// [`Termination::MaxIterations`]. The solvers' own reasons to stop early
/// ([`Termination::Stalled`]) are in their files.
pub fn least_squares<O: LeastSquaresProblem>(
    problem: O,
    u0: &[f64],
    settings: &LocalSettings,
) -> Result<LeastSquaresFit, OptimError> {
    let u0 = DVector::from_column_slice(u0);
    let (u, (accepted, start_cost, reason, stats)) = match settings.method {
        Method::LevenbergMarquardt => {
            run_solver(problem, LevenbergMarquardt::new(*settings)?, &u0, settings)?
        }
        Method::GaussNewton => run_solver(problem, GaussNewtonQr::new(*settings)?, &u0, settings)?,
        Method::TrustRegion => run_solver(problem, TrustRegionLm::new(*settings)?, &u0, settings)?,
    };
    let termination = reason.unwrap_or(Termination::MaxIterations);
    let (u, cost) = if accepted.is_finite() {
        (u.unwrap_or(u0), accepted)
    } else {
        (u0, start_cost)
    };
    Ok(LeastSquaresFit {
        u: u.as_slice().to_vec(),
        cost,
        start_cost,
        termination,
        stats,
    })
}

/// The outcome of one local fit.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalFit {
    /// Best ansatz parameters found (the start if no step was accepted).
    pub params: Vec<f64>,
    /// Criterion cost `‖r‖²` at `params` (for least squares this is `J`).
    pub criterion_cost: f64,
    /// Criterion cost at the start.
    pub start_cost: f64,
    /// Why it stopped.
    pub termination: Termination,
    /// Work counters.
    pub stats: FitStats,
}

/// Run the local solver of `settings.method` (Levenberg–Marquardt by default) through
/// argmin's [`Executor`] from ansatz parameters `p0` (validated by the ansatz first).
///
/// The result never has a larger criterion cost than the start: only decreasing steps are
/// accepted. A non-finite start returns [`Termination::NonFinite`] with the start unchanged.
///
/// # Errors
/// [`OptimError::InvalidStart`] (with `start = 0`) if the ansatz rejects `p0`; settings errors
/// as [`LocalSettings::validate`].
pub fn fit_local<L: DamperLaw>(
    problem: &SegmentProblem<'_, L>,
    p0: &[f64],
    settings: &LocalSettings,
) -> Result<LocalFit, OptimError> {
    problem
        .ansatz
        .validate(p0)
        .map_err(|source| OptimError::InvalidStart { start: 0, source })?;
    check_bounds(problem, p0, 0)?;
    resume_local(problem, p0, settings)
}

/// [`fit_local`] from parameters a fit of the same problem reached (already valid: not checked
/// again, since a fit may end on the resolution bound a start may not lie on).
///
/// # Errors
/// Settings errors as [`LocalSettings::validate`].
pub(crate) fn resume_local<L: DamperLaw>(
    problem: &SegmentProblem<'_, L>,
    p0: &[f64],
    settings: &LocalSettings,
) -> Result<LocalFit, OptimError> {
    let u0 = problem.to_internal(p0);
    let fit = least_squares(LocalProblem::new(problem), &u0, settings)?;
    let params = if fit.termination == Termination::NonFinite {
        p0.to_vec()
    } else {
        problem.to_params(&fit.u)
    };
    Ok(LocalFit {
        params,
        criterion_cost: fit.cost,
        start_cost: fit.start_cost,
        termination: fit.termination,
        stats: fit.stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's step-1 least-squares problem (`[0, 3.5]`, eq. (40), ω free, 16 × 8 nodes).
    fn step1() -> (oham_ansatz::Eq40, crate::SegmentSetup) {
        let case = oham_model::Case::PAPER;
        let ansatz = oham_ansatz::Eq40::new(case.params().mu()).expect("valid μ");
        let setup = crate::SegmentSetup {
            params: *case.params(),
            start: oham_ansatz::InitialState {
                x0: case.a(),
                v0: case.v0(),
            },
            y0: 0.0,
            length: 3.5,
            quadrature: crate::Quadrature::default(),
            sgn: crate::SgnRule::Exact,
            criterion: crate::Criterion::LeastSquares,
            fourier_omega: None,
            forcing: oham_model::Forcing::none(),
            t_start: 0.0,
        };
        (ansatz, setup)
    }

    #[test]
    fn geodesic_lm_leaves_the_curved_valley_of_a_generic_start() {
        // Plain LM (damping0 = 1e-3) creeps along a curved valley towards λ, ω → 0 and is still at
        // J ≈ 225 after 300 trial steps; undamped Gauss–Newton reaches J = 135.29. The
        // accelerated solver must do at least as well, well within the iteration limit.
        let (ansatz, setup) = step1();
        let problem = SegmentProblem::new(setup, &ansatz).expect("valid setup");
        let generic = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 2.0];
        let f = fit_local(&problem, &generic, &LocalSettings::default()).expect("valid start");
        assert!(f.termination.converged(), "{:?}", f.termination);
        assert!(f.stats.iterations < 200, "{:?}", f.stats);
        assert!(f.criterion_cost < 135.29, "J = {}", f.criterion_cost);
        // The reported cost is the cost at the reported parameters.
        let j = problem.cost_at_params(&f.params);
        assert!(
            (j - f.criterion_cost).abs() <= 1e-9 * j,
            "{j} vs {}",
            f.criterion_cost
        );
    }
}
