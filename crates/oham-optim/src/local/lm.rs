//! A Levenberg–Marquardt (damped Gauss–Newton) solver for argmin. The method and its reasoning: [`LevenbergMarquardt`].

use super::common::{
    LeastSquaresProblem, LocalSettings, LocalState, Outcome, Progress, SolverOutcome, Termination,
    converged_after_step, scale, scaled_norm, termination_status, update_scaling,
};
use super::qr::ColPivLstsq;
use crate::error::OptimError;
use argmin::core::{Error as ArgminError, KV, Problem, Solver, State, TerminationStatus};
use faer::Mat;
use nalgebra::DVector;

/// The Levenberg–Marquardt solver.
///
/// # The step
/// At the current point `u` with residual `r` and Jacobian `J` (`m × n`), the step `δ` is the
/// least-squares solution of the damped system
///
/// ```text
/// [   J   ] δ ≈ [ −r ]
/// [ √η·D  ]     [  0 ]
/// ```
///
/// computed by faer's column-pivoted Householder QR (sequential, `Par::Seq`) — the normal
/// matrix `JᵀJ` is never formed, so the conditioning is that of `J`, not its square. `D` is
/// Moré's column scaling: `D_j = max(D_j, ‖J_{:,j}‖)` over all Jacobians seen so far (a column
/// that is zero everywhere gets `D_j = 1`), which makes the method invariant to rescaling of
/// the parameters.
///
/// # Geodesic acceleration (default on)
/// The solution `v` above is the *velocity*; with [`LocalSettings::geodesic`] the trial step is
/// `δ = v + a/2`, where the *acceleration* `a` solves the same damped system with right-hand
/// side `[−r_vv; 0]` and `r_vv ≈ (2/h)((r(u + h v) − r(u))/h − J v)` is the second
/// directional derivative of the residual along `v` (one extra residual evaluation, same
/// matrix). The trial is refused like a cost increase when `2‖D a‖ > α‖D v‖` (the path is too
/// curved for its quadratic model). This is Transtrum & Sethna's correction for narrow curved
/// valleys, where plain LM steps are short and the damping never falls: on the paper's step 1
/// from a generic start (all C's 0, λ = 0.3, ω = 2), plain LM with `η0 = 1e-3` was still
/// creeping at `J = 225.3` after 300 trial steps; with the correction it reaches `J = 129.7` in
/// about 100.
///
/// # Acceptance and damping
/// The trial point is accepted **only if its cost `‖r‖²` is finite and strictly lower** than
/// the last accepted cost (kept by the solver itself: argmin's `IterState` shifts `cost` into
/// `prev_cost` on every iteration, including rejected ones). With the gain ratio
/// `ρ = (actual decrease)/(decrease predicted by the linear model for v)`, an accepted step
/// updates `η ← η·max(1/3, 1 − (2ρ − 1)³)`, `ν ← 2` (Nielsen's rule); a rejected one
/// `η ← η·ν`, `ν ← 2ν`. One argmin iteration is one trial step (accepted or not).
///
/// A descent method stays in the basin of its start: from the paper's printed parameters it
/// ends at a stationary point with `J = 156.4` (scaled gradient ~1e-8), while undamped
/// Gauss–Newton, which accepts cost increases (up to `J ≈ 8e10` on the way), happens to land
/// at `J = 135.3`. The multistart, not the local solver, is the globalisation.
///
/// # Termination ([`Termination`])
/// After an accepted step: cost converged if the relative decrease is `≤ ftol`; step converged
/// if `‖D δ‖ ≤ xtol (‖D u‖ + xtol)` and the damping of that step was `η ≤ 1` (a tiny step
/// forced by heavy damping is reported as stalled instead: the cost is then typically
/// discontinuous there, e.g. where `sgn(x̄')` flips at a quadrature node); gradient converged
/// if the scaled gradient `max_j |J_{:,j}·r| / (‖J_{:,j}‖ ‖r‖) ≤ gtol` (MINPACK's measure; also
/// when `r = 0`). Stalled: `max_rejections` rejections in a row or `η > 1e20`. Non-finite: the
/// start has a non-finite residual. Max iterations: argmin's iteration limit.
///
/// # Requirements on the problem
/// A residual map `u ↦ r(u) ∈ ℝ^m` and its Jacobian ([`crate::SegmentProblem`] supplies both);
/// any `m ≥ 1` (square systems — collocation, Galerkin — are solved the same way).
///
/// # References
/// J. J. Moré, *The Levenberg–Marquardt algorithm: implementation and theory*, LNM 630 (1978);
/// H. B. Nielsen, *Damping parameter in Marquardt's method*, IMM-REP-1999-05;
/// M. K. Transtrum, J. P. Sethna, *Improvements to the Levenberg–Marquardt algorithm for
/// nonlinear least-squares minimization*, arXiv:1201.5885 (2012).
#[derive(Debug, Clone)]
pub struct LevenbergMarquardt {
    settings: LocalSettings,
    damping: f64,
    nu: f64,
    rejections: u32,
    /// The last accepted point, its cost (our own record, see above), why it stopped, the work.
    progress: Progress,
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
            damping: settings.damping0,
            nu: 2.0,
            rejections: 0,
            progress: Progress::default(),
        })
    }

    fn update_scaling(&mut self) {
        update_scaling(&mut self.progress.d, &self.progress.jac);
    }

    fn scale(&self, j: usize) -> f64 {
        scale(&self.progress.d, j)
    }

    /// `‖D x‖`.
    fn scaled_norm(&self, x: &DVector<f64>) -> f64 {
        scaled_norm(&self.progress.d, x)
    }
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
        self.progress
            .start(problem, state, "Levenberg-Marquardt", &self.settings)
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
            .ok_or_else(|| ArgminError::msg("Levenberg-Marquardt: parameter not set"))?;
        let (m, n) = (self.progress.jac.nrows(), self.progress.jac.ncols());
        // Augmented system [J; √η D] δ = [−r; 0].
        let sq = self.damping.sqrt();
        let a = Mat::<f64>::from_fn(m + n, n, |i, j| {
            if i < m {
                self.progress.jac[(i, j)]
            } else if i - m == j {
                sq * self.scale(j)
            } else {
                0.0
            }
        });
        let mut b = vec![0.0; m + n];
        for (bi, ri) in b.iter_mut().zip(self.progress.r.iter()) {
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
            self.progress.stats.residual_evals += 1;
            if rh.iter().all(|x| x.is_finite()) {
                let rvv = ((&rh - &self.progress.r) / h - &self.progress.jac * &v) * (2.0 / h);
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
            self.progress.stats.residual_evals += 1;
            problem.apply(&u_new)?
        } else {
            DVector::from_element(m, f64::NAN)
        };
        let cost_new = r_new.norm_squared();
        // The linear model's decrease for the velocity (the part the gain ratio judges).
        let lin = &self.progress.r + &self.progress.jac * &v;
        let predicted = self.progress.accepted_cost - lin.norm_squared();
        let actual = self.progress.accepted_cost - cost_new;
        if trusted
            && cost_new.is_finite()
            && cost_new < self.progress.accepted_cost
            && delta.iter().all(|v| v.is_finite())
        {
            let rho = if predicted > 0.0 {
                actual / predicted
            } else {
                0.0
            };
            self.damping *= (1.0 / 3.0f64).max(1.0 - (2.0 * rho - 1.0).powi(3));
            self.nu = 2.0;
            self.rejections = 0;
            self.progress.stats.accepted += 1;
            let dnorm = self.scaled_norm(&delta);
            let unorm = self.scaled_norm(&u_new);
            let damping_used = self.damping;
            let old = self.progress.accepted_cost;
            self.progress.accepted_cost = cost_new;
            self.progress.r = r_new;
            let jac = problem.jacobian(&u_new)?;
            self.progress.stats.jacobian_evals += 1;
            if jac.iter().all(|v| v.is_finite()) {
                self.progress.jac = jac;
                self.update_scaling();
            } else {
                // Keep the old Jacobian: the point is accepted, the model is stale.
                self.progress.reason = Some(Termination::Stalled);
            }
            if self.progress.reason.is_none() {
                self.progress.reason = converged_after_step(
                    &self.settings,
                    old,
                    cost_new,
                    dnorm,
                    unorm,
                    &self.progress.jac,
                    &self.progress.r,
                )
                // A tiny step under heavy damping is not convergence: the model has no
                // usable descent left (e.g. the cost jumps where a node's sgn(x') flips).
                .map(|t| match t {
                    Termination::StepConverged if damping_used > 1.0 => Termination::Stalled,
                    t => t,
                });
            }
            if self.progress.reason.is_none() {
                self.progress.reason = self.progress.stalled_after(cost_new, &self.settings);
            }
            Ok((state.param(u_new).cost(cost_new), None))
        } else {
            self.damping *= self.nu;
            self.nu *= 2.0;
            self.rejections += 1;
            if self.rejections >= self.settings.max_rejections || self.damping > 1e20 {
                self.progress.reason = Some(Termination::Stalled);
            }
            let c = self.progress.accepted_cost;
            Ok((state.cost(c), None))
        }
    }

    fn terminate(&mut self, _state: &LocalState) -> TerminationStatus {
        termination_status(self.progress.reason)
    }
}

impl Outcome for LevenbergMarquardt {
    fn outcome(&self) -> SolverOutcome {
        self.progress.outcome()
    }
}
