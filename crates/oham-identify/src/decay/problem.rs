//! The scaled reference of eq. (29) at the samples: its residual and Jacobian for the fit.

use crate::data::Units;
use crate::error::IdentifyError;
use crate::fit::central_difference_column;
use argmin::core::{Error as ArgminError, Jacobian, Operator};
use nalgebra::{DMatrix, DVector};
use oham_model::{Case, Params};
use oham_reference::{Dop853, Problem, ReferenceError, Solution};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use super::{DecayParams, DecayRecord, DecaySettings, IS_LOG, OMEGA};

/// The reference solution of `params` (SI) over the record's times `t` (s, from `t[0]`):
/// the solution of the scaled problem (dimensionless time, `x̂ = x/L`), the length `L` (m)
/// and the displacement at every sample (m).
///
/// # Errors
/// [`ReferenceError`] from the problem or the solver.
pub fn trajectory(
    params: &DecayParams,
    t: &[f64],
    settings: &DecaySettings,
) -> Result<(Solution, f64, Vec<f64>), ReferenceError> {
    let p = params.case.params();
    let len = params
        .case
        .a()
        .abs()
        .max(p.beta().abs() + p.f0().abs())
        .max(f64::MIN_POSITIVE);
    let scaled = Scaled { len };
    let hat = scaled
        .internal_case(&params.case)
        .map_err(|_| ReferenceError::NotFinite {
            field: "params",
            value: f64::NAN,
        })?;
    let (sol, xs) = solve_hat(&hat, params.omega_n, t, settings)?;
    Ok((sol, len, xs.into_iter().map(|v| v * len).collect()))
}

/// The length unit of the internal variables.
#[derive(Debug, Clone, Copy)]
pub(super) struct Scaled {
    pub(super) len: f64,
}

impl Scaled {
    /// `x̂ = x/L`: `α̂ = αL²`, `β̂ = β/L`, `f̂0 = f0/L`, `Â = A/L`, `v̂0 = v0/L`.
    pub(super) fn internal_case(self, c: &Case) -> Result<Case, oham_model::ModelError> {
        let p = c.params();
        let l = self.len;
        Case::new(
            Params::new(p.c(), p.mu(), p.alpha() * l * l, p.beta() / l, p.f0() / l)?,
            c.a() / l,
            c.v0() / l,
        )
    }
}

/// Solve the internal case over `[0, ω_n (t_last − t_0)]` and evaluate `x̂` at the samples.
pub(super) fn solve_hat(
    hat: &Case,
    omega: f64,
    t: &[f64],
    settings: &DecaySettings,
) -> Result<(Solution, Vec<f64>), ReferenceError> {
    let t0 = t[0];
    let t_end = omega * (t[t.len() - 1] - t0);
    let problem = Problem::new(*hat, 0.0, t_end)?;
    let sol = Dop853::new(settings.rtol, settings.rtol)?
        .max_steps(settings.max_steps)
        .solve(&problem)?;
    let mut xs = Vec::with_capacity(t.len());
    for &ti in t {
        xs.push(sol.state_at((omega * (ti - t0)).min(t_end))?.x);
    }
    Ok((sol, xs))
}

/// The least-squares problem on one record, in the internal variables `u`.
#[derive(Clone, Copy)]
pub(super) struct DecayProblem<'a> {
    pub(super) t: &'a [f64],
    pub(super) x_hat: &'a [f64],
    /// Indices into [`NAMES`] of the fitted parameters.
    pub(super) fitted: &'a [usize],
    /// `ln` floors of the `ln` parameters (by index into [`NAMES`]).
    pub(super) floors: &'a [f64; 8],
    /// `ω_n` when given.
    pub(super) omega_given: Option<f64>,
    pub(super) settings: &'a DecaySettings,
    pub(super) evals: &'a AtomicU64,
}

impl DecayProblem<'_> {
    /// The internal values of all eight parameters.
    pub(super) fn values(&self, u: &[f64]) -> [f64; 8] {
        let mut v = [0.0; 8];
        v[OMEGA] = self.omega_given.unwrap_or(1.0);
        for (&j, &uj) in self.fitted.iter().zip(u) {
            v[j] = if IS_LOG[j] {
                uj.max(self.floors[j]).exp()
            } else {
                uj
            };
        }
        v
    }

    pub(super) fn case(v: &[f64; 8]) -> Option<Case> {
        let p = Params::new(v[0], v[1], v[2], v[3], v[4]).ok()?;
        Case::new(p, v[5], v[6]).ok()
    }

    /// The solution and `x̂` at the samples; `None` where the reference fails (the trial
    /// point is then rejected through a non-finite residual).
    pub(super) fn solve(&self, v: &[f64; 8]) -> Option<(Solution, Vec<f64>)> {
        self.evals.fetch_add(1, Ordering::Relaxed);
        let case = Self::case(v)?;
        solve_hat(&case, v[OMEGA], self.t, self.settings).ok()
    }

    pub(super) fn residual(&self, u: &[f64]) -> Vec<f64> {
        match self.solve(&self.values(u)) {
            Some((_, xs)) => self.x_hat.iter().zip(&xs).map(|(d, m)| d - m).collect(),
            None => vec![f64::NAN; self.t.len()],
        }
    }

    /// `∂r/∂u`: central differences, and the exact `ω_n` column `−t·x̂'(t)`.
    pub(super) fn jacobian_at(&self, u: &[f64]) -> DMatrix<f64> {
        let n = self.t.len();
        let mut jac = DMatrix::from_element(n, u.len(), f64::NAN);
        let h = self.settings.fd_step;
        let v = self.values(u);
        for (c, &j) in self.fitted.iter().enumerate() {
            if j == OMEGA {
                let Some((sol, _)) = self.solve(&v) else {
                    continue;
                };
                let t_end = sol.t_end();
                for (i, &ti) in self.t.iter().enumerate() {
                    let tt = (v[OMEGA] * (ti - self.t[0])).min(t_end);
                    if let Ok(s) = sol.state_at(tt) {
                        jac[(i, c)] = -tt * s.v;
                    }
                }
                continue;
            }
            central_difference_column(|w| self.residual(w), u, c, h, &mut jac);
        }
        jac
    }
}

impl Operator for DecayProblem<'_> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, u: &DVector<f64>) -> Result<DVector<f64>, ArgminError> {
        Ok(DVector::from_vec(self.residual(u.as_slice())))
    }
}

impl Jacobian for DecayProblem<'_> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, u: &DVector<f64>) -> Result<DMatrix<f64>, ArgminError> {
        Ok(self.jacobian_at(u.as_slice()))
    }
}

/// A synthetic record: the reference solution of `params` (SI) at `n` samples `dt` apart
/// from `t = 0`, plus independent Gaussian noise of standard deviation `sigma` (m) from a
/// seeded stream ([`crate::synth::Gaussian`]). For the committed example, the tests and the
/// benches.
///
/// # Errors
/// [`IdentifyError::Reference`] if the reference fails.
pub fn synthetic_record(
    params: &DecayParams,
    dt: f64,
    n: usize,
    sigma: f64,
    seed: u64,
) -> Result<DecayRecord, IdentifyError> {
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let settings = DecaySettings::default();
    let (_, _, mut x) =
        trajectory(params, &t, &settings).map_err(|source| IdentifyError::Reference {
            path: PathBuf::from("synthetic"),
            stage: "synthesis",
            source,
        })?;
    let mut g = crate::synth::Gaussian::new(seed);
    for xi in &mut x {
        *xi += sigma * g.draw();
    }
    Ok(DecayRecord {
        path: PathBuf::from("synthetic"),
        t,
        x,
        units: Units::default(),
        notes: Vec::new(),
    })
}
