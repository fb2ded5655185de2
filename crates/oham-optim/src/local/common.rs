//! What the local solvers share: the settings ([`LocalSettings`], [`Method`]), the problem
//! ([`LeastSquaresProblem`], [`LocalProblem`], [`LocalState`]), the outcome ([`Termination`],
//! [`FitStats`]) and the convergence tests both solvers apply after an accepted step.

use crate::error::OptimError;
use crate::functional::SegmentProblem;
use crate::names::from_name;
use argmin::core::{
    Error as ArgminError, IterState, Jacobian, KV, Operator, Problem, State, TerminationReason,
    TerminationStatus,
};
use nalgebra::{DMatrix, DVector};
use oham_model::{DamperLaw, Params};

/// Why a fit stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Termination {
    /// The relative decrease of the cost fell below `ftol`.
    CostConverged,
    /// The scaled step fell below `xtol` with light damping (`η ≤ 1`).
    StepConverged,
    /// The scaled gradient fell below `gtol` (a stationary point of `‖r‖²`).
    GradientConverged,
    /// The iteration limit was reached.
    MaxIterations,
    /// No decrease could be found (too many rejections in a row, the damping blew up, or the
    /// step became negligible only because of heavy damping `η > 1`), or the decrease over
    /// [`LocalSettings::stall_window`] accepted steps was below [`LocalSettings::stall_rtol`].
    Stalled,
    /// The start itself has a non-finite residual.
    NonFinite,
    /// A square system (collocation, Galerkin) whose residual stopped decreasing at a value that
    /// is not zero: the solver found a local minimum of `‖r‖²`, not a root — the system is
    /// **not solved** (set by the multistart, see [`Multistart`](crate::Multistart), from a
    /// cost, step or gradient convergence of the local solver).
    Unsolved,
    /// The accepted cost fell to [`LocalSettings::target_cost`] or below: the fit is good
    /// enough for its caller (refined mode: `J/L` below the tolerance with a margin), so the
    /// solver stopped there. Not a convergence to a minimum ([`Termination::converged`] is
    /// false), but the caller's acceptance test holds ([`Termination::target_reached`]).
    TargetReached,
    /// A screened multistart ([`Screen`](crate::Screen)) stopped this start after its
    /// screening iterations because its cost did not rank among the best it keeps: not a
    /// minimum ([`Termination::converged`] is false), only where the start had got to.
    Pruned,
}

impl Termination {
    /// Whether this counts as convergence (cost, step or gradient).
    pub fn converged(self) -> bool {
        matches!(
            self,
            Termination::CostConverged
                | Termination::StepConverged
                | Termination::GradientConverged
        )
    }

    /// Whether the fit stopped because its cost reached [`LocalSettings::target_cost`].
    pub fn target_reached(self) -> bool {
        self == Termination::TargetReached
    }
}

/// Work counters of one fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FitStats {
    /// argmin iterations (trial steps, accepted or rejected).
    pub iterations: u64,
    /// Accepted steps.
    pub accepted: u64,
    /// Residual-vector evaluations.
    pub residual_evals: u64,
    /// Jacobian evaluations.
    pub jacobian_evals: u64,
}

impl std::ops::AddAssign for FitStats {
    fn add_assign(&mut self, o: Self) {
        self.iterations += o.iterations;
        self.accepted += o.accepted;
        self.residual_evals += o.residual_evals;
        self.jacobian_evals += o.jacobian_evals;
    }
}

/// Settings of the Levenberg–Marquardt solver. Defaults in brackets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalSettings {
    /// Iteration (trial-step) limit (default: 300).
    pub max_iters: u64,
    /// Relative cost-decrease tolerance (default: 1e-13).
    pub ftol: f64,
    /// Relative step tolerance (default: 1e-12).
    pub xtol: f64,
    /// Scaled-gradient tolerance (default: 1e-12).
    pub gtol: f64,
    /// Initial damping `η0` relative to `D²` (default: 1e-3).
    pub damping0: f64,
    /// Rejections in a row before giving up (default: 40).
    pub max_rejections: u32,
    /// Add Transtrum–Sethna geodesic acceleration to every trial step (default: `true`).
    /// Costs one extra residual evaluation per trial step.
    pub geodesic: bool,
    /// Largest accepted ratio `2‖D a‖ / ‖D v‖` of the acceleration correction to the velocity
    /// (default: 0.75).
    pub geodesic_alpha: f64,
    /// Finite-difference step `h` (in units of the velocity `v`) of the directional second
    /// derivative `r_vv ≈ (2/h)((r(u + h v) − r(u))/h − J v)` (default: 0.1).
    pub geodesic_h: f64,
    /// The local method (default: [`Method::LevenbergMarquardt`]).
    pub method: Method,
    /// Gauss–Newton only: trial lengths `1, 1/2, 1/4, …` the backtracking line search tries
    /// before the fit ends as [`Termination::Stalled`] (default: 30).
    pub line_search_steps: u32,
    /// Trust-region LM only: the initial trust radius is `step_bound · ‖D u0‖` (or
    /// `step_bound` when that is zero), MINPACK's `factor` (default: 100).
    pub step_bound: f64,
    /// Stop as soon as an accepted cost `‖r‖²` is `≤ target_cost`, with
    /// [`Termination::TargetReached`]; `0` never stops early (default: 0). Every method
    /// applies it. Refined mode sets it from its `J/L` tolerance
    /// ([`RefineSettings::target_margin`](crate::RefineSettings::target_margin)).
    pub target_cost: f64,
    /// Stop with [`Termination::Stalled`] when the accepted cost fell by at most
    /// [`LocalSettings::stall_rtol`] (relative) over the last `stall_window` accepted steps —
    /// a crawl along a valley whose minimum is not there (a degenerate limit, a cost made
    /// piecewise by its discretisation), which the per-step tests may never see end; `0` never
    /// (default: 0). Every method applies it.
    pub stall_window: u64,
    /// The relative decrease over [`LocalSettings::stall_window`] accepted steps at or below
    /// which the fit has stalled (default: 0).
    pub stall_rtol: f64,
}

/// Which local solver [`fit_local`](crate::fit_local) and [`least_squares`](crate::least_squares) run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// [`LevenbergMarquardt`](crate::LevenbergMarquardt): damped steps, geodesic acceleration per
    /// [`LocalSettings::geodesic`]. **Default.**
    #[default]
    LevenbergMarquardt,
    /// [`crate::GaussNewtonQr`]: the undamped Gauss–Newton step by column-pivoted QR and a
    /// backtracking line search that accepts only decreasing steps (the design's method).
    GaussNewton,
    /// [`crate::TrustRegionLm`]: Moré's trust-region Levenberg–Marquardt (MINPACK's `lmder`),
    /// one QR per Jacobian and every damped trial step from its triangular factor.
    TrustRegion,
}

impl Method {
    /// Every method, in the order of their names in messages.
    pub const ALL: [Method; 3] = [
        Method::LevenbergMarquardt,
        Method::GaussNewton,
        Method::TrustRegion,
    ];

    /// The method's name, as the configuration spells it: `"levenberg-marquardt"`,
    /// `"gauss-newton"`, `"trust-region"` (what [`Display`](std::fmt::Display) writes and
    /// [`FromStr`](std::str::FromStr) reads).
    pub fn name(self) -> &'static str {
        match self {
            Method::LevenbergMarquardt => "levenberg-marquardt",
            Method::GaussNewton => "gauss-newton",
            Method::TrustRegion => "trust-region",
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Method {
    type Err = OptimError;

    /// The method named `s` ([`Method::name`]).
    ///
    /// # Errors
    /// [`OptimError::UnknownName`] for any other string.
    fn from_str(s: &str) -> Result<Self, OptimError> {
        from_name(
            &Method::ALL,
            Method::name,
            s,
            "method",
            "\"levenberg-marquardt\", \"gauss-newton\" or \"trust-region\"",
        )
    }
}

impl Default for LocalSettings {
    fn default() -> Self {
        Self {
            max_iters: 300,
            ftol: 1e-13,
            xtol: 1e-12,
            gtol: 1e-12,
            damping0: 1e-3,
            max_rejections: 40,
            geodesic: true,
            geodesic_alpha: 0.75,
            geodesic_h: 0.1,
            method: Method::LevenbergMarquardt,
            line_search_steps: 30,
            step_bound: 100.0,
            target_cost: 0.0,
            stall_window: 0,
            stall_rtol: 0.0,
        }
    }
}

impl LocalSettings {
    /// Check every field.
    ///
    /// # Errors
    /// [`OptimError::ZeroCount`] for `max_iters` or `max_rejections` zero;
    /// [`OptimError::InvalidSetting`] for a tolerance or `damping0` not finite and `≥ 0` (`damping0 > 0`),
    /// or `geodesic_alpha`, `geodesic_h` not finite and `> 0` (checked also when `geodesic`
    /// is off).
    pub fn validate(&self) -> Result<(), OptimError> {
        if self.max_iters == 0 {
            return Err(OptimError::ZeroCount { field: "max_iters" });
        }
        if self.max_rejections == 0 {
            return Err(OptimError::ZeroCount {
                field: "max_rejections",
            });
        }
        if self.line_search_steps == 0 {
            return Err(OptimError::ZeroCount {
                field: "line_search_steps",
            });
        }
        for (field, v) in [
            ("ftol", self.ftol),
            ("xtol", self.xtol),
            ("gtol", self.gtol),
            ("target_cost", self.target_cost),
            ("stall_rtol", self.stall_rtol),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(OptimError::InvalidSetting {
                    field,
                    value: v,
                    reason: "must be finite and >= 0",
                });
            }
        }
        for (field, v) in [
            ("damping0", self.damping0),
            ("geodesic_alpha", self.geodesic_alpha),
            ("geodesic_h", self.geodesic_h),
            ("step_bound", self.step_bound),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(OptimError::InvalidSetting {
                    field,
                    value: v,
                    reason: "must be finite and > 0",
                });
            }
        }
        Ok(())
    }
}

/// The argmin problem wrapper around a [`SegmentProblem`]: residuals and Jacobian in the
/// internal coordinates (`ln λ`, `ln ω` for rates and frequencies).
///
/// [`fit_local`](crate::fit_local) drives it for you; build one yourself to run [`LevenbergMarquardt`](crate::LevenbergMarquardt) through
/// your own argmin `Executor`, with your own observers and limits.
pub struct LocalProblem<'p, 'a, L = Params> {
    inner: &'p SegmentProblem<'a, L>,
}

impl<'p, 'a, L: DamperLaw> LocalProblem<'p, 'a, L> {
    /// Wrap a segment problem for argmin.
    pub fn new(inner: &'p SegmentProblem<'a, L>) -> Self {
        Self { inner }
    }
}

impl<L: DamperLaw> Operator for LocalProblem<'_, '_, L> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, u: &DVector<f64>) -> Result<DVector<f64>, ArgminError> {
        let mut r = DVector::zeros(self.inner.n_residuals());
        // A refused evaluation fills NaN: the solver rejects it like any non-finite residual.
        self.inner.residuals(u.as_slice(), r.as_mut_slice());
        Ok(r)
    }
}

impl<L: DamperLaw> Jacobian for LocalProblem<'_, '_, L> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, u: &DVector<f64>) -> Result<DMatrix<f64>, ArgminError> {
        let (m, n) = (self.inner.n_residuals(), self.inner.n_params());
        let mut j = DMatrix::zeros(m, n);
        if !self.inner.jacobian(u.as_slice(), j.as_mut_slice()) {
            j.fill(f64::NAN);
        }
        Ok(j)
    }
}

/// The convergence tests after an accepted step from cost `old` to `new` (module docs,
/// "Termination"), in order: cost (`new = 0` or relative decrease `≤ ftol`), step
/// (`‖D δ‖ = dnorm ≤ xtol (‖D u‖ + xtol)`), gradient (at the new `J`, `r`) — and before them
/// the caller's target ([`LocalSettings::target_cost`]). `None`: go on.
pub(crate) fn converged_after_step(
    s: &LocalSettings,
    old: f64,
    new: f64,
    dnorm: f64,
    unorm: f64,
    jac: &DMatrix<f64>,
    r: &DVector<f64>,
) -> Option<Termination> {
    if s.target_cost > 0.0 && new <= s.target_cost {
        Some(Termination::TargetReached)
    } else if new == 0.0 || old - new <= s.ftol * old {
        Some(Termination::CostConverged)
    } else if dnorm <= s.xtol * (unorm + s.xtol) {
        Some(Termination::StepConverged)
    } else if gradient_converged(jac, r, s.gtol) {
        Some(Termination::GradientConverged)
    } else {
        None
    }
}

/// Moré's scaling: `D_j = max(D_j, ‖J_{:,j}‖)` over every Jacobian seen.
pub(crate) fn update_scaling(d: &mut Vec<f64>, jac: &DMatrix<f64>) {
    let n = jac.ncols();
    if d.len() != n {
        *d = vec![0.0; n];
    }
    for (j, d) in d.iter_mut().enumerate() {
        let c = jac.column(j).norm();
        if c.is_finite() && c > *d {
            *d = c;
        }
    }
}

/// `D_j`, or 1 for a column that has been zero everywhere.
pub(crate) fn scale(d: &[f64], j: usize) -> f64 {
    if d[j] > 0.0 { d[j] } else { 1.0 }
}

/// `‖D x‖`.
pub(crate) fn scaled_norm(d: &[f64], x: &DVector<f64>) -> f64 {
    (0..x.len())
        .map(|j| (scale(d, j) * x[j]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// MINPACK's scaled gradient test `max_j |J_{:,j}·r| / (‖J_{:,j}‖ ‖r‖) ≤ gtol` (true for `r = 0`).
pub(crate) fn gradient_converged(jac: &DMatrix<f64>, r: &DVector<f64>, gtol: f64) -> bool {
    let rn = r.norm();
    if rn == 0.0 {
        return true;
    }
    let mut g: f64 = 0.0;
    for j in 0..jac.ncols() {
        let col = jac.column(j);
        let cn = col.norm();
        if cn > 0.0 {
            g = g.max((col.dot(r) / (cn * rn)).abs());
        }
    }
    g <= gtol
}

/// The argmin state the solver runs on (parameters and residual as nalgebra vectors).
pub type LocalState = IterState<DVector<f64>, (), (), (), (), f64>;

/// The problems the solvers of this crate run on: any argmin residual map `u ↦ r(u)` with its
/// Jacobian, on nalgebra vectors and matrices (`m × n`, `m ≥ 1`). [`LocalProblem`] is the OHAM
/// segment's; the tests run the same solvers on NIST's certified regression problems.
pub trait LeastSquaresProblem:
    Operator<Param = DVector<f64>, Output = DVector<f64>>
    + Jacobian<Param = DVector<f64>, Jacobian = DMatrix<f64>>
{
}

impl<T> LeastSquaresProblem for T where
    T: Operator<Param = DVector<f64>, Output = DVector<f64>>
        + Jacobian<Param = DVector<f64>, Jacobian = DMatrix<f64>>
{
}

/// argmin's status for a solver's own [`Termination`] (`None`: keep iterating).
pub(crate) fn termination_status(reason: Option<Termination>) -> TerminationStatus {
    match reason {
        None => TerminationStatus::NotTerminated,
        Some(t) if t.converged() => {
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        }
        Some(_) => TerminationStatus::Terminated(TerminationReason::SolverExit(
            "stopped without convergence".into(),
        )),
    }
}

/// The residual and Jacobian at a solver's start, and whether the start is usable.
pub(crate) struct StartEval {
    pub(crate) r: DVector<f64>,
    pub(crate) jac: DMatrix<f64>,
    /// `‖r‖²` (may be non-finite).
    pub(crate) cost: f64,
    /// The cost to put into argmin's state.
    pub(crate) state_cost: f64,
    /// `Some(NonFinite)` if the residual or the Jacobian is not finite.
    pub(crate) reason: Option<Termination>,
}

/// Evaluate `r` and (if `r` is finite) `J` at the state's parameter.
pub(crate) fn evaluate_start<O: LeastSquaresProblem>(
    problem: &mut Problem<O>,
    state: &LocalState,
    name: &str,
    stats: &mut FitStats,
) -> Result<StartEval, ArgminError> {
    let u = state
        .get_param()
        .cloned()
        .ok_or_else(|| ArgminError::msg(format!("{name}: no initial parameter vector")))?;
    let r = problem.apply(&u)?;
    stats.residual_evals += 1;
    let cost = r.norm_squared();
    if !cost.is_finite() {
        return Ok(StartEval {
            r,
            jac: DMatrix::zeros(0, 0),
            cost,
            state_cost: f64::INFINITY,
            reason: Some(Termination::NonFinite),
        });
    }
    let jac = problem.jacobian(&u)?;
    stats.jacobian_evals += 1;
    let reason = (!jac.iter().all(|v| v.is_finite())).then_some(Termination::NonFinite);
    Ok(StartEval {
        r,
        jac,
        cost,
        state_cost: cost,
        reason,
    })
}

/// What both local solvers keep between iterations: the last accepted point's residual and
/// Jacobian, Moré's scaling `D`, the accepted and the start cost, why the solver stopped and its
/// work.
#[derive(Debug, Clone)]
pub(crate) struct Progress {
    pub(crate) d: Vec<f64>,
    pub(crate) r: DVector<f64>,
    pub(crate) jac: DMatrix<f64>,
    /// Cost of the last accepted point (argmin's `IterState` also shifts rejected costs).
    pub(crate) accepted_cost: f64,
    pub(crate) start_cost: f64,
    pub(crate) reason: Option<Termination>,
    pub(crate) stats: FitStats,
    /// The accepted costs, start first, as far back as [`LocalSettings::stall_window`] needs.
    pub(crate) history: std::collections::VecDeque<f64>,
}

impl Default for Progress {
    fn default() -> Self {
        Self {
            d: Vec::new(),
            r: DVector::zeros(0),
            jac: DMatrix::zeros(0, 0),
            accepted_cost: f64::INFINITY,
            start_cost: f64::INFINITY,
            reason: None,
            stats: FitStats::default(),
            history: std::collections::VecDeque::new(),
        }
    }
}

impl Progress {
    /// The solvers' common `init`: `r`, `J` at the start ([`Termination::NonFinite`] if either
    /// is not finite), the scaling, and the target and gradient tests at the start.
    pub(crate) fn start<O: LeastSquaresProblem>(
        &mut self,
        problem: &mut Problem<O>,
        state: LocalState,
        name: &str,
        settings: &LocalSettings,
    ) -> Result<(LocalState, Option<KV>), ArgminError> {
        let start = evaluate_start(problem, &state, name, &mut self.stats)?;
        self.start_cost = start.cost;
        self.r = start.r;
        self.jac = start.jac;
        if start.reason.is_some() {
            self.reason = start.reason;
            return Ok((state.cost(start.state_cost), None));
        }
        self.accepted_cost = start.cost;
        self.history.clear();
        self.history.push_back(start.cost);
        update_scaling(&mut self.d, &self.jac);
        if settings.target_cost > 0.0 && start.cost <= settings.target_cost {
            self.reason = Some(Termination::TargetReached);
        } else if gradient_converged(&self.jac, &self.r, settings.gtol) {
            self.reason = Some(Termination::GradientConverged);
        }
        Ok((state.cost(start.cost), None))
    }

    /// Record an accepted cost and apply [`LocalSettings::stall_window`]: `Some(Stalled)` when
    /// the cost `stall_window` accepted steps ago was at most `(1 + stall_rtol)` times this one.
    pub(crate) fn stalled_after(
        &mut self,
        cost: f64,
        settings: &LocalSettings,
    ) -> Option<Termination> {
        let w = usize::try_from(settings.stall_window).unwrap_or(usize::MAX);
        if w == 0 {
            return None;
        }
        self.history.push_back(cost);
        while self.history.len() > w + 1 {
            self.history.pop_front();
        }
        match self.history.front() {
            Some(&old)
                if self.history.len() == w + 1 && old - cost <= settings.stall_rtol * old =>
            {
                Some(Termination::Stalled)
            }
            _ => None,
        }
    }

    /// `(last accepted cost, start cost, termination, work)`.
    pub(crate) fn outcome(&self) -> SolverOutcome {
        (self.accepted_cost, self.start_cost, self.reason, self.stats)
    }
}

/// What a local solver leaves behind: its last accepted cost, its start cost, why it stopped
/// and its work (read by [`least_squares`](crate::least_squares)).
pub(crate) trait Outcome {
    fn outcome(&self) -> SolverOutcome;
}

/// `(last accepted cost, start cost, termination, work)` of a local solver.
pub(crate) type SolverOutcome = (f64, f64, Option<Termination>, FitStats);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_settings_are_named() {
        let s = LocalSettings {
            max_iters: 0,
            ..LocalSettings::default()
        };
        assert_eq!(
            s.validate(),
            Err(OptimError::ZeroCount { field: "max_iters" })
        );
        let s = LocalSettings {
            ftol: -1.0,
            ..LocalSettings::default()
        };
        assert!(matches!(
            s.validate(),
            Err(OptimError::InvalidSetting { field: "ftol", .. })
        ));
        for (alpha, h) in [
            (0.0, 0.1),
            (f64::NAN, 0.1),
            (0.75, -1.0),
            (0.75, f64::INFINITY),
        ] {
            let s = LocalSettings {
                geodesic_alpha: alpha,
                geodesic_h: h,
                ..LocalSettings::default()
            };
            let field = if alpha.is_finite() && alpha > 0.0 {
                "geodesic_h"
            } else {
                "geodesic_alpha"
            };
            assert!(
                matches!(s.validate(), Err(OptimError::InvalidSetting { field: f, .. }) if f == field),
                "alpha {alpha}, h {h}: {:?}",
                s.validate()
            );
        }
        assert_eq!(LocalSettings::default().validate(), Ok(()));
    }
}
