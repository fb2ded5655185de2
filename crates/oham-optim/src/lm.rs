//! A Levenberg–Marquardt (damped Gauss–Newton) solver for argmin.
//!
//! ## The step
//! At the current point `u` with residual `r` and Jacobian `J` (`m × n`), the step `δ` is the
//! least-squares solution of the damped system
//!
//! ```text
//! [   J   ] δ ≈ [ −r ]
//! [ √μ·D  ]     [  0 ]
//! ```
//!
//! computed by faer's column-pivoted Householder QR (sequential, `Par::Seq`) — the normal
//! matrix `JᵀJ` is never formed, so the conditioning is that of `J`, not its square. `D` is
//! Moré's column scaling: `D_j = max(D_j, ‖J_{:,j}‖)` over all Jacobians seen so far (a column
//! that is zero everywhere gets `D_j = 1`), which makes the method invariant to rescaling of
//! the parameters.
//!
//! ## Geodesic acceleration (default on)
//! The solution `v` above is the *velocity*; with [`LocalSettings::geodesic`] the trial step is
//! `δ = v + a/2`, where the *acceleration* `a` solves the same damped system with right-hand
//! side `[−r_vv; 0]` and `r_vv ≈ (2/h)((r(u + h v) − r(u))/h − J v)` is the second
//! directional derivative of the residual along `v` (one extra residual evaluation, same
//! matrix). The trial is refused like a cost increase when `2‖D a‖ > α‖D v‖` (the path is too
//! curved for its quadratic model). This is Transtrum & Sethna's correction for narrow curved
//! valleys, where plain LM steps are short and the damping never falls: on the paper's step 1
//! from a generic start (all C's 0, λ = 0.3, ω = 2), plain LM with `μ0 = 1e-3` was still
//! creeping at `J = 225.3` after 300 trial steps; with the correction it reaches `J = 129.7` in
//! about 100.
//!
//! ## Acceptance and damping
//! The trial point is accepted **only if its cost `‖r‖²` is finite and strictly lower** than
//! the last accepted cost (kept by the solver itself: argmin's `IterState` shifts `cost` into
//! `prev_cost` on every iteration, including rejected ones). With the gain ratio
//! `ρ = (actual decrease)/(decrease predicted by the linear model for v)`, an accepted step
//! updates `μ ← μ·max(1/3, 1 − (2ρ − 1)³)`, `ν ← 2` (Nielsen's rule); a rejected one
//! `μ ← μ·ν`, `ν ← 2ν`. One argmin iteration is one trial step (accepted or not).
//!
//! A descent method stays in the basin of its start: from the paper's printed parameters it
//! ends at a stationary point with `J = 156.4` (scaled gradient ~1e-8), while undamped
//! Gauss–Newton, which accepts cost increases (up to `J ≈ 8e10` on the way), happens to land
//! at `J = 135.3`. The multistart, not the local solver, is the globalisation.
//!
//! ## Termination ([`Termination`])
//! After an accepted step: cost converged if the relative decrease is `≤ ftol`; step converged
//! if `‖D δ‖ ≤ xtol (‖D u‖ + xtol)` and the damping of that step was `μ ≤ 1` (a tiny step
//! forced by heavy damping is reported as stalled instead: the cost is then typically
//! discontinuous there, e.g. where `sgn(x̄')` flips at a quadrature node); gradient converged
//! if the scaled gradient `max_j |J_{:,j}·r| / (‖J_{:,j}‖ ‖r‖) ≤ gtol` (MINPACK's measure; also
//! when `r = 0`). Stalled: `max_rejections` rejections in a row or `μ > 1e20`. Non-finite: the
//! start has a non-finite residual. Max iterations: argmin's iteration limit.
//!
//! ## Requirements on the problem
//! A residual map `u ↦ r(u) ∈ ℝ^m` and its Jacobian ([`crate::SegmentProblem`] supplies both);
//! any `m ≥ 1` (square systems — collocation, Galerkin — are solved the same way).
//!
//! ## References
//! J. J. Moré, *The Levenberg–Marquardt algorithm: implementation and theory*, LNM 630 (1978);
//! H. B. Nielsen, *Damping parameter in Marquardt's method*, IMM-REP-1999-05;
//! M. K. Transtrum, J. P. Sethna, *Improvements to the Levenberg–Marquardt algorithm for
//! nonlinear least-squares minimization*, arXiv:1201.5885 (2012).

use crate::error::OptimError;
use crate::functional::SegmentProblem;
use argmin::core::{
    Error as ArgminError, Executor, IterState, Jacobian, KV, Operator, Problem, Solver, State,
    TerminationReason, TerminationStatus,
};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::qr::col_pivoting;
use faer::{Conj, Mat, MatRef, Par};
use nalgebra::{DMatrix, DVector};
use oham_model::{DamperLaw, Params};

/// Why a fit stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Termination {
    /// The relative decrease of the cost fell below `ftol`.
    CostConverged,
    /// The scaled step fell below `xtol` with light damping (`μ ≤ 1`).
    StepConverged,
    /// The scaled gradient fell below `gtol` (a stationary point of `‖r‖²`).
    GradientConverged,
    /// The iteration limit was reached.
    MaxIterations,
    /// No decrease could be found (too many rejections in a row, the damping blew up, or the
    /// step became negligible only because of heavy damping `μ > 1`).
    Stalled,
    /// The start itself has a non-finite residual.
    NonFinite,
    /// A square system (collocation, Galerkin) whose residual stopped decreasing at a value that
    /// is not zero: the solver found a local minimum of `‖r‖²`, not a root — the system is
    /// **not solved** (set by the multistart, see [`mod@crate::multistart`], from a
    /// cost, step or gradient convergence of the local solver).
    Unsolved,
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
    /// Initial damping `μ0` relative to `D²` (default: 1e-3).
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
}

/// Which local solver [`fit_local`] and [`least_squares`] run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// [`LevenbergMarquardt`]: damped steps, geodesic acceleration per
    /// [`LocalSettings::geodesic`]. **Default.**
    #[default]
    LevenbergMarquardt,
    /// [`crate::GaussNewtonQr`]: the undamped Gauss–Newton step by column-pivoted QR and a
    /// backtracking line search that accepts only decreasing steps (the design's method).
    GaussNewton,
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
/// [`fit_local`] drives it for you; build one yourself to run [`LevenbergMarquardt`] through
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

/// The Levenberg–Marquardt solver (see the module docs).
#[derive(Debug, Clone)]
pub struct LevenbergMarquardt {
    settings: LocalSettings,
    mu: f64,
    nu: f64,
    d: Vec<f64>,
    r: DVector<f64>,
    jac: DMatrix<f64>,
    /// Cost of the last accepted point (our own record; see module docs).
    accepted_cost: f64,
    start_cost: f64,
    rejections: u32,
    reason: Option<Termination>,
    stats: FitStats,
}

impl LevenbergMarquardt {
    /// A solver with the given settings.
    ///
    /// # Errors
    /// As [`LocalSettings::validate`].
    pub fn new(settings: LocalSettings) -> Result<Self, OptimError> {
        settings.validate()?;
        Ok(Self {
            settings,
            mu: settings.damping0,
            nu: 2.0,
            d: Vec::new(),
            r: DVector::zeros(0),
            jac: DMatrix::zeros(0, 0),
            accepted_cost: f64::INFINITY,
            start_cost: f64::INFINITY,
            rejections: 0,
            reason: None,
            stats: FitStats::default(),
        })
    }

    fn update_scaling(&mut self) {
        update_scaling(&mut self.d, &self.jac);
    }

    fn scale(&self, j: usize) -> f64 {
        scale(&self.d, j)
    }

    /// `‖D x‖`.
    fn scaled_norm(&self, x: &DVector<f64>) -> f64 {
        scaled_norm(&self.d, x)
    }

    fn gradient_converged(&self) -> bool {
        gradient_converged(&self.jac, &self.r, self.settings.gtol)
    }
}

/// The convergence tests after an accepted step from cost `old` to `new` (module docs,
/// "Termination"), in order: cost (`new = 0` or relative decrease `≤ ftol`), step
/// (`‖D δ‖ = dnorm ≤ xtol (‖D u‖ + xtol)`), gradient (at the new `J`, `r`). `None`: go on.
pub(crate) fn converged_after_step(
    s: &LocalSettings,
    old: f64,
    new: f64,
    dnorm: f64,
    unorm: f64,
    jac: &DMatrix<f64>,
    r: &DVector<f64>,
) -> Option<Termination> {
    if new == 0.0 || old - new <= s.ftol * old {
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

/// Least-squares solution of `A x ≈ b` by faer's column-pivoted QR, sequential.
#[cfg(test)]
pub(crate) fn lstsq_col_piv(a: MatRef<'_, f64>, b: &[f64]) -> Vec<f64> {
    ColPivLstsq::new(a).solve(b)
}

/// A column-pivoted Householder QR of `A` (`m × n`, sequential), kept for several
/// least-squares solves with the same matrix (the LM velocity and acceleration).
pub(crate) struct ColPivLstsq {
    basis: Mat<f64>,
    q_coeff: Mat<f64>,
    rr: Mat<f64>,
    perm_fwd: Vec<usize>,
    perm_bwd: Vec<usize>,
    buf: MemBuffer,
}

impl ColPivLstsq {
    pub(crate) fn new(a: MatRef<'_, f64>) -> Self {
        let (m, n) = (a.nrows(), a.ncols());
        let mut qr = a.to_owned();
        let size = m.min(n);
        let bs = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(m, n);
        let mut q_coeff = Mat::<f64>::zeros(bs, size);
        let mut perm_fwd = vec![0usize; n];
        let mut perm_bwd = vec![0usize; n];
        let par = Par::Seq;
        let mut buf = MemBuffer::new(
            col_pivoting::factor::qr_in_place_scratch::<usize, f64>(
                m,
                n,
                bs,
                par,
                Default::default(),
            )
            .or(col_pivoting::solve::solve_lstsq_in_place_scratch::<
                usize,
                f64,
            >(m, n, bs, 1, par)),
        );
        let stack = MemStack::new(&mut buf);
        col_pivoting::factor::qr_in_place(
            qr.as_mut(),
            q_coeff.as_mut(),
            &mut perm_fwd,
            &mut perm_bwd,
            par,
            stack,
            Default::default(),
        );
        // Split the packed factor into the Householder basis (unit diagonal) and R.
        let mut basis = qr.clone();
        let mut rr = Mat::<f64>::zeros(size, n);
        for j in 0..n {
            for i in 0..m {
                if i < j {
                    basis[(i, j)] = 0.0;
                }
                if i <= j && i < size {
                    rr[(i, j)] = qr[(i, j)];
                }
            }
            if j < m {
                basis[(j, j)] = 1.0;
            }
        }
        Self {
            basis,
            q_coeff,
            rr,
            perm_fwd,
            perm_bwd,
            buf,
        }
    }

    /// The least-squares solution `x` (length `n`) for the right-hand side `b` (length `m`).
    pub(crate) fn solve(&mut self, b: &[f64]) -> Vec<f64> {
        let (m, n) = (self.basis.nrows(), self.basis.ncols());
        let mut rhs = Mat::<f64>::from_fn(m, 1, |i, _| b[i]);
        // The permutation comes from the factorisation: valid and mutually inverse.
        let perm = faer::perm::PermRef::new_checked(&self.perm_fwd, &self.perm_bwd, n);
        let stack = MemStack::new(&mut self.buf);
        col_pivoting::solve::solve_lstsq_in_place_with_conj(
            self.basis.as_ref(),
            self.q_coeff.as_ref(),
            self.rr.as_ref(),
            perm,
            Conj::No,
            rhs.as_mut(),
            Par::Seq,
            stack,
        );
        (0..n).map(|i| rhs[(i, 0)]).collect()
    }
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

impl<O: LeastSquaresProblem> Solver<O, LocalState> for LevenbergMarquardt {
    fn name(&self) -> &str {
        "Levenberg-Marquardt (faer column-pivoted QR)"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        state: LocalState,
    ) -> Result<(LocalState, Option<KV>), ArgminError> {
        let start = evaluate_start(problem, &state, "Levenberg-Marquardt", &mut self.stats)?;
        self.start_cost = start.cost;
        self.r = start.r;
        self.jac = start.jac;
        if start.reason.is_some() {
            self.reason = start.reason;
            return Ok((state.cost(start.state_cost), None));
        }
        self.accepted_cost = start.cost;
        self.update_scaling();
        if self.gradient_converged() {
            self.reason = Some(Termination::GradientConverged);
        }
        Ok((state.cost(start.cost), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        state: LocalState,
    ) -> Result<(LocalState, Option<KV>), ArgminError> {
        self.stats.iterations += 1;
        let u = state
            .get_param()
            .cloned()
            .ok_or_else(|| ArgminError::msg("Levenberg-Marquardt: parameter not set"))?;
        let (m, n) = (self.jac.nrows(), self.jac.ncols());
        // Augmented system [J; √μ D] δ = [−r; 0].
        let sq = self.mu.sqrt();
        let a = Mat::<f64>::from_fn(m + n, n, |i, j| {
            if i < m {
                self.jac[(i, j)]
            } else if i - m == j {
                sq * self.scale(j)
            } else {
                0.0
            }
        });
        let mut b = vec![0.0; m + n];
        for (bi, ri) in b.iter_mut().zip(self.r.iter()) {
            *bi = -ri;
        }
        // The Gauss–Newton-like velocity v of the damped linear model.
        let mut qr = ColPivLstsq::new(a.as_ref());
        let v = DVector::from_vec(qr.solve(&b));
        // Geodesic acceleration (Transtrum–Sethna): the second-order correction a/2 of the
        // step, from the directional second derivative r_vv along v. The trial is refused
        // (counted as a rejection) when the correction is large against v: the quadratic
        // model of the path is then not trusted.
        let mut delta = v.clone();
        let mut trusted = v.iter().all(|x| x.is_finite());
        if self.settings.geodesic && trusted {
            let h = self.settings.geodesic_h;
            let rh = problem.apply(&(&u + &v * h))?;
            self.stats.residual_evals += 1;
            if rh.iter().all(|x| x.is_finite()) {
                let rvv = ((&rh - &self.r) / h - &self.jac * &v) * (2.0 / h);
                let mut b2 = vec![0.0; m + n];
                for (bi, ri) in b2.iter_mut().zip(rvv.iter()) {
                    *bi = -ri;
                }
                let acc = DVector::from_vec(qr.solve(&b2));
                if acc.iter().all(|x| x.is_finite())
                    && 2.0 * self.scaled_norm(&acc)
                        <= self.settings.geodesic_alpha * self.scaled_norm(&v)
                {
                    delta += &acc * 0.5;
                } else {
                    trusted = false;
                }
            }
            // A non-finite probe: fall back to the plain step v.
        }
        let u_new = &u + &delta;
        let r_new = if trusted {
            self.stats.residual_evals += 1;
            problem.apply(&u_new)?
        } else {
            DVector::from_element(m, f64::NAN)
        };
        let cost_new = r_new.norm_squared();
        // The linear model's decrease for the velocity (the part the gain ratio judges).
        let lin = &self.r + &self.jac * &v;
        let predicted = self.accepted_cost - lin.norm_squared();
        let actual = self.accepted_cost - cost_new;
        if trusted
            && cost_new.is_finite()
            && cost_new < self.accepted_cost
            && delta.iter().all(|v| v.is_finite())
        {
            let rho = if predicted > 0.0 {
                actual / predicted
            } else {
                0.0
            };
            self.mu *= (1.0 / 3.0f64).max(1.0 - (2.0 * rho - 1.0).powi(3));
            self.nu = 2.0;
            self.rejections = 0;
            self.stats.accepted += 1;
            let dnorm = self.scaled_norm(&delta);
            let unorm = self.scaled_norm(&u_new);
            let mu_used = self.mu;
            let old = self.accepted_cost;
            self.accepted_cost = cost_new;
            self.r = r_new;
            let jac = problem.jacobian(&u_new)?;
            self.stats.jacobian_evals += 1;
            if jac.iter().all(|v| v.is_finite()) {
                self.jac = jac;
                self.update_scaling();
            } else {
                // Keep the old Jacobian: the point is accepted, the model is stale.
                self.reason = Some(Termination::Stalled);
            }
            if self.reason.is_none() {
                self.reason = converged_after_step(
                    &self.settings,
                    old,
                    cost_new,
                    dnorm,
                    unorm,
                    &self.jac,
                    &self.r,
                )
                // A tiny step under heavy damping is not convergence: the model has no
                // usable descent left (e.g. the cost jumps where a node's sgn(x') flips).
                .map(|t| match t {
                    Termination::StepConverged if mu_used > 1.0 => Termination::Stalled,
                    t => t,
                });
            }
            Ok((state.param(u_new).cost(cost_new), None))
        } else {
            self.mu *= self.nu;
            self.nu *= 2.0;
            self.rejections += 1;
            if self.rejections >= self.settings.max_rejections || self.mu > 1e20 {
                self.reason = Some(Termination::Stalled);
            }
            let c = self.accepted_cost;
            Ok((state.cost(c), None))
        }
    }

    fn terminate(&mut self, _state: &LocalState) -> TerminationStatus {
        termination_status(self.reason)
    }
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

/// What a local solver leaves behind: its last accepted cost, its start cost, why it stopped
/// and its work (read by [`least_squares`]).
pub(crate) trait Outcome {
    fn outcome(&self) -> SolverOutcome;
}

/// `(last accepted cost, start cost, termination, work)` of a local solver.
pub(crate) type SolverOutcome = (f64, f64, Option<Termination>, FitStats);

impl Outcome for LevenbergMarquardt {
    fn outcome(&self) -> SolverOutcome {
        (self.accepted_cost, self.start_cost, self.reason, self.stats)
    }
}

/// Run `solver` from `u0` through argmin's [`Executor`].
fn run_solver<O, S>(
    problem: O,
    solver: S,
    u0: &DVector<f64>,
    max_iters: u64,
) -> Result<(Option<DVector<f64>>, SolverOutcome), OptimError>
where
    O: LeastSquaresProblem,
    S: Solver<O, LocalState> + Outcome,
{
    let res = Executor::new(problem, solver)
        .configure(|s| s.param(u0.clone()).max_iters(max_iters))
        .run()
        .map_err(|e| OptimError::Executor(e.to_string()))?;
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
/// As [`LocalSettings::validate`]; [`OptimError::Executor`] if argmin reports an error (the
/// problem's own `Err` from `apply` or `jacobian`).
pub fn least_squares<O: LeastSquaresProblem>(
    problem: O,
    u0: &[f64],
    settings: &LocalSettings,
) -> Result<LeastSquaresFit, OptimError> {
    let u0 = DVector::from_column_slice(u0);
    let max_iters = settings.max_iters;
    let (u, (accepted, start_cost, reason, stats)) = match settings.method {
        Method::LevenbergMarquardt => {
            run_solver(problem, LevenbergMarquardt::new(*settings)?, &u0, max_iters)?
        }
        Method::GaussNewton => run_solver(
            problem,
            crate::gn::GaussNewtonQr::new(*settings)?,
            &u0,
            max_iters,
        )?,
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
    let u0 = problem.to_internal(p0);
    let fit = least_squares(LocalProblem { inner: problem }, &u0, settings)?;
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

    #[test]
    fn lstsq_matches_normal_equations_on_a_well_conditioned_system() {
        let (m, n) = (7, 3);
        let a = Mat::<f64>::from_fn(m, n, |i, j| {
            ((i * 3 + j * 5) % 7) as f64 + if i == j { 4.0 } else { 0.5 }
        });
        let b: Vec<f64> = (0..m).map(|i| (i as f64).sin()).collect();
        let x = lstsq_col_piv(a.as_ref(), &b);
        // Normal equations residual: Aᵀ(Ax − b) = 0.
        for j in 0..n {
            let mut g = 0.0;
            for i in 0..m {
                let ax: f64 = (0..n).map(|k| a[(i, k)] * x[k]).sum();
                g += a[(i, j)] * (ax - b[i]);
            }
            assert!(g.abs() < 1e-12, "gradient component {j}: {g}");
        }
    }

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
        };
        (ansatz, setup)
    }

    #[test]
    fn geodesic_lm_leaves_the_curved_valley_of_a_generic_start() {
        // Plain LM (μ0 = 1e-3) creeps along a curved valley towards λ, ω → 0 and is still at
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

    #[test]
    fn from_the_printed_start_lm_ends_at_a_stationary_point() {
        // A descent method cannot follow Gauss–Newton's excursion (J up to ~8e10) into the
        // J = 135.3 basin; it must end at a genuine stationary point of its own basin.
        let (ansatz, setup) = step1();
        let problem = SegmentProblem::new(setup, &ansatz).expect("valid setup");
        let f = fit_local(&problem, &crate::PRINTED_STEP1, &LocalSettings::default())
            .expect("valid start");
        assert!(f.termination.converged(), "{:?}", f.termination);
        assert!(f.criterion_cost < f.start_cost);
        let u = problem.to_internal(&f.params);
        let (m, n) = (problem.n_residuals(), problem.n_params());
        let (mut r, mut jac) = (vec![0.0; m], vec![0.0; m * n]);
        assert!(problem.residuals(&u, &mut r) && problem.jacobian(&u, &mut jac));
        let rn = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        for k in 0..n {
            let col = &jac[k * m..(k + 1) * m];
            let cn = col.iter().map(|v| v * v).sum::<f64>().sqrt();
            let g = col.iter().zip(&r).map(|(a, b)| a * b).sum::<f64>() / (cn * rn);
            assert!(g.abs() < 1e-6, "scaled gradient {k}: {g}");
        }
    }
}
