//! Variable projection (Golub–Pereyra): the linear parameters are eliminated by bounded
//! linear least squares ([`crate::linear`]), the nonlinear ones minimise the projected
//! residual with the project's Levenberg–Marquardt ([`oham_optim::least_squares`]) from
//! several deterministic starts.
//!
//! **The projected functional.** For nonlinear parameters `θ`, `p*(θ)` solves
//! `min_{p ≥ bounds} ‖F − F_fixed(θ) − A(θ) p‖` over the scored samples; the residual is
//! `r(θ) = (F − F_fixed(θ) − A(θ) p*(θ)) / max|F|`. Nonlinear parameters are positive and
//! optimised as `ln θ`; a floor `θ ≥ 10⁻¹² θ_start` stands for the bound 0 (a parameter on
//! the floor is reported at its bound). The Jacobian of `r` is by central differences in
//! `ln θ` (step `10⁻⁶`), since `p*` is only piecewise smooth where a sign bound switches.
//! **Starts:** every start runs [`FitSettings::screen_iters`] iterations; the best of them
//! (lowest cost, ties to the first) continues to convergence or the iteration limit.
//!
//! **Standard errors** are those of the full nonlinear least-squares problem at the optimum:
//! `cov = s² (JᵀJ)⁻¹`, `s² = SSR/(N − k)`, with `J` the Jacobian of the model force with
//! respect to all `k` parameters in natural units (columns `A_j` for the linear ones,
//! central differences for the nonlinear ones) over the `N` scored samples, parameters at a
//! bound left out (they get no standard error). This assumes independent, equal-variance
//! errors in `F` only: the lag-1 autocorrelation of the residual is reported because a
//! law that misses structure leaves correlated residuals, and then the errors are too small.

use crate::data::Measurement;
use crate::error::IdentifyError;
use crate::laws::{Basis, LawKind, LawSpec, ParamInfo, combine};
use crate::linear::{BoundedLs, bounded_ls};
use argmin::core::{Error as ArgminError, Jacobian, Operator};
use nalgebra::{DMatrix, DVector};
use oham_optim::{LocalSettings, least_squares};
use std::sync::atomic::{AtomicU64, Ordering};

/// One estimated parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Name.
    pub name: &'static str,
    /// Value in SI.
    pub value: f64,
    /// Standard error in SI (`None` at a bound or where the Jacobian is rank deficient).
    pub std_error: Option<f64>,
    /// Whether the value sits on its bound.
    pub at_bound: bool,
}

/// The fit of one law to one measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct LawFit {
    /// The law.
    pub spec: LawSpec,
    /// Nonlinear values (SI).
    pub theta: Vec<f64>,
    /// Linear values (SI).
    pub lin: Vec<f64>,
    /// Every parameter: nonlinear first, then linear.
    pub estimates: Vec<Estimate>,
    /// RMSE / max|F| over the scored window.
    pub nrmse: f64,
    /// Coefficient of determination over the scored window.
    pub r2: f64,
    /// `N ln(SSR/N) + 2k`.
    pub aic: f64,
    /// `N ln(SSR/N) + k ln N`.
    pub bic: f64,
    /// Lag-1 autocorrelation of the scored residual.
    pub lag1: f64,
    /// Whether the best start met the solver's own criterion (and the inner bounded least
    /// squares its Kuhn–Tucker test).
    pub converged: bool,
    /// Trial steps of the best start (screening and continuation).
    pub iterations: u64,
    /// Residual evaluations over all starts.
    pub evaluations: u64,
    /// Starts run.
    pub starts: usize,
    /// The model force along the whole record (N).
    pub model: Vec<f64>,
}

/// Settings of a law fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitSettings {
    /// Levenberg–Marquardt settings of the final run (`max_iters` its limit).
    pub lm: LocalSettings,
    /// Iterations every start runs before the best one continues (default 12).
    pub screen_iters: u64,
}

impl Default for FitSettings {
    fn default() -> Self {
        let lm = LocalSettings {
            max_iters: 200,
            ftol: 1e-12,
            xtol: 1e-10,
            gtol: 1e-10,
            geodesic: false,
            ..LocalSettings::default()
        };
        FitSettings {
            lm,
            screen_iters: 12,
        }
    }
}

/// The projected problem on one measurement.
#[derive(Clone, Copy)]
struct Projected<'a> {
    m: &'a Measurement,
    spec: LawSpec,
    floors: &'a [f64],
    nonneg: &'a [bool],
    scale: f64,
    evals: &'a AtomicU64,
}

impl Projected<'_> {
    fn theta(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(self.floors)
            .map(|(&v, &fl)| v.max(fl).exp())
            .collect()
    }

    fn solve(&self, theta: &[f64]) -> (Basis, BoundedLs) {
        self.evals.fetch_add(1, Ordering::Relaxed);
        let b = self.spec.basis(self.m, theta);
        let rows = self.m.scored_from..self.m.t.len();
        let target: Vec<f64> = if b.fixed.is_empty() {
            self.m.f.clone()
        } else {
            self.m.f.iter().zip(&b.fixed).map(|(f, u)| f - u).collect()
        };
        let cols: Vec<&[f64]> = b.cols.iter().map(Vec::as_slice).collect();
        let s = bounded_ls(&cols, &target, rows, self.nonneg);
        (b, s)
    }

    fn residual(&self, u: &[f64]) -> Vec<f64> {
        let theta = self.theta(u);
        let (b, s) = self.solve(&theta);
        let model = combine(&b, &s.p);
        (self.m.scored_from..self.m.t.len())
            .map(|i| (self.m.f[i] - model[i]) / self.scale)
            .collect()
    }
}

impl Operator for Projected<'_> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, u: &DVector<f64>) -> Result<DVector<f64>, ArgminError> {
        Ok(DVector::from_vec(self.residual(u.as_slice())))
    }
}

impl Jacobian for Projected<'_> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, u: &DVector<f64>) -> Result<DMatrix<f64>, ArgminError> {
        // Central differences, step 1e-6 in ln θ (forward ones stall LM near the optimum of
        // the piecewise-smooth projected residual).
        let n = u.len();
        let rows = self.m.scored();
        let mut jac = DMatrix::zeros(rows, n);
        let h = 1e-6;
        for j in 0..n {
            let mut up = u.as_slice().to_vec();
            let mut dn = up.clone();
            up[j] += h;
            dn[j] -= h;
            let (rp, rm) = (self.residual(&up), self.residual(&dn));
            for i in 0..rows {
                jac[(i, j)] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        Ok(jac)
    }
}

/// Scales of a record's scored window: `(max|F|, half the x range, max|v|, ω = 2πf)`.
fn scales(m: &Measurement) -> (f64, f64, f64, f64) {
    let r = m.scored_from..m.t.len();
    let fmax = m.f[r.clone()].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let (lo, hi) = m.x[r.clone()]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let vmax = m.v[r].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    (
        fmax.max(f64::MIN_POSITIVE),
        (0.5 * (hi - lo)).max(f64::MIN_POSITIVE),
        vmax.max(f64::MIN_POSITIVE),
        2.0 * std::f64::consts::PI * m.frequency,
    )
}

/// The deterministic starts of a law's nonlinear parameters (natural units), from the
/// record's scales.
pub fn starts(spec: &LawSpec, m: &Measurement) -> Vec<Vec<f64>> {
    let (fmax, xa, vmax, omega) = scales(m);
    let base: Vec<Vec<f64>> = match spec.kind {
        LawKind::Bingham | LawKind::Paper => vec![vec![]],
        LawKind::HerschelBulkley => vec![vec![0.7], vec![2.0], vec![6.0]],
        LawKind::BinghamBody => {
            let mut v = Vec::new();
            for k in [3.0, 30.0, 300.0] {
                for c0 in [0.05, 0.3] {
                    for fc in [0.3, 0.8] {
                        v.push(vec![k * fmax / xa, fc * fmax, c0 * fmax / vmax]);
                    }
                }
            }
            v
        }
        LawKind::GamotaFilisko => {
            let mut v = Vec::new();
            for k in [3.0, 30.0] {
                for c0 in [0.05, 0.3] {
                    let kk = k * fmax / xa;
                    v.push(vec![
                        kk,
                        kk,
                        0.1 * fmax / vmax,
                        c0 * fmax / vmax,
                        0.6 * fmax,
                    ]);
                }
            }
            v
        }
        LawKind::BoucWen => {
            let mut v = Vec::new();
            for n in [0.5, 1.0, 2.0] {
                for zs in [0.05, 0.3] {
                    let b = 0.5 / (zs * xa).powf(n);
                    v.push(vec![b, b, n]);
                }
            }
            v
        }
    };
    if spec.memory && spec.has_options() {
        let mut out = Vec::new();
        for b in &base {
            for f in [0.5, 3.0, 20.0] {
                let mut s = b.clone();
                s.push(f * omega);
                out.push(s);
            }
        }
        out
    } else {
        base
    }
}

/// Fit one law to one measurement (see the module docs).
///
/// # Errors
/// [`IdentifyError::TooFewSamples`] below 20 scored samples per parameter;
/// [`IdentifyError::Optim`] if the solver rejects its settings;
/// [`IdentifyError::NonFinite`] if no start gives a finite cost.
pub fn fit_law(
    m: &Measurement,
    spec: &LawSpec,
    settings: &FitSettings,
) -> Result<LawFit, IdentifyError> {
    let nl: Vec<ParamInfo> = spec.nonlinear();
    let li: Vec<ParamInfo> = spec.linear();
    let k = nl.len() + li.len();
    if m.scored() < 20 * k {
        return Err(IdentifyError::TooFewSamples {
            path: m.path.clone(),
            law: spec.label(),
            samples: m.scored(),
            parameters: k,
            needed: 20 * k,
        });
    }
    let (fmax, ..) = scales(m);
    let all_starts = starts(spec, m);
    let floors: Vec<f64> = all_starts[0]
        .iter()
        .map(|&v| (1e-12 * v).max(f64::MIN_POSITIVE).ln())
        .collect();
    let nonneg: Vec<bool> = li.iter().map(|p| p.nonneg).collect();
    let evals = AtomicU64::new(0);
    let problem = Projected {
        m,
        spec: *spec,
        floors: &floors,
        nonneg: &nonneg,
        scale: fmax,
        evals: &evals,
    };
    let mut best: Option<(f64, Vec<f64>, bool, u64)> = None;
    if nl.is_empty() {
        best = Some((0.0, vec![], true, 0));
    } else {
        let run = |u0: &[f64], max_iters: u64| {
            let lm = LocalSettings {
                max_iters,
                ..settings.lm
            };
            least_squares(problem, u0, &lm).map_err(|source| IdentifyError::Optim {
                law: spec.label(),
                source,
            })
        };
        let mut screened: Option<(f64, Vec<f64>, bool, u64)> = None;
        for s in &all_starts {
            let u0: Vec<f64> = s.iter().map(|v| v.ln()).collect();
            let fit = run(&u0, settings.screen_iters.max(1))?;
            if fit.cost.is_finite() && screened.as_ref().is_none_or(|b| fit.cost < b.0) {
                screened = Some((
                    fit.cost,
                    fit.u,
                    fit.termination.converged(),
                    fit.stats.iterations,
                ));
            }
        }
        if let Some((cost, u, conv, its)) = screened {
            best = if conv {
                Some((cost, u, conv, its))
            } else {
                let fit = run(&u, settings.lm.max_iters)?;
                Some((
                    fit.cost,
                    fit.u,
                    fit.termination.converged(),
                    its + fit.stats.iterations,
                ))
            };
        }
    }
    let Some((_, u, lm_converged, iterations)) = best else {
        return Err(IdentifyError::NonFinite {
            path: m.path.clone(),
            law: spec.label(),
            stage: "every start",
        });
    };
    let theta = problem.theta(&u);
    let (basis, inner) = problem.solve(&theta);
    let evaluations = evals.load(Ordering::Relaxed);
    let lin = inner.p.clone();
    let model = spec.force_with(m, &theta, &lin, &basis)?;
    if model.iter().any(|v| !v.is_finite()) {
        return Err(IdentifyError::NonFinite {
            path: m.path.clone(),
            law: spec.label(),
            stage: "model force at the optimum",
        });
    }
    let rows = m.scored_from..m.t.len();
    let nn = rows.len() as f64;
    let resid: Vec<f64> = rows.clone().map(|i| m.f[i] - model[i]).collect();
    let ssr: f64 = resid.iter().map(|e| e * e).sum();
    let mean = m.f[rows.clone()].iter().sum::<f64>() / nn;
    let sst: f64 = m.f[rows.clone()].iter().map(|f| (f - mean).powi(2)).sum();
    let rmse = (ssr / nn).sqrt();
    let lnm = (ssr / nn).max(f64::MIN_POSITIVE).ln();
    let lag1 = if ssr > 0.0 {
        resid.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / ssr
    } else {
        0.0
    };
    // At-bound flags: nonlinear on the floor, linear from the inner solver.
    let mut at_bound: Vec<bool> = u
        .iter()
        .zip(problem.floors)
        .map(|(v, fl)| *v <= fl + 1e-9)
        .collect();
    at_bound.extend(inner.at_bound.iter().copied());
    let optimum = Optimum {
        theta: &theta,
        lin: &lin,
        basis: &basis,
        at_bound: &at_bound,
        ssr,
    };
    let std_errors = standard_errors(m, spec, &optimum, k);
    let estimates = nl
        .iter()
        .chain(li.iter())
        .enumerate()
        .map(|(j, p)| Estimate {
            name: p.name,
            value: if j < theta.len() {
                theta[j]
            } else {
                lin[j - theta.len()]
            },
            std_error: std_errors[j],
            at_bound: at_bound[j],
        })
        .collect();
    let kf = k as f64;
    Ok(LawFit {
        spec: *spec,
        theta,
        lin,
        estimates,
        nrmse: rmse / fmax,
        r2: if sst > 0.0 { 1.0 - ssr / sst } else { f64::NAN },
        aic: nn * lnm + 2.0 * kf,
        bic: nn * lnm + kf * nn.ln(),
        lag1,
        converged: lm_converged && inner.converged,
        iterations,
        evaluations,
        starts: if nl.is_empty() { 1 } else { all_starts.len() },
        model,
    })
}

/// What the standard errors need of a fit's optimum.
struct Optimum<'a> {
    /// The nonlinear parameters.
    theta: &'a [f64],
    /// The linear coefficients.
    lin: &'a [f64],
    /// The basis at `theta`.
    basis: &'a Basis,
    /// Which of the `k` parameters sit at a bound.
    at_bound: &'a [bool],
    /// The residual sum of squares over the scored window.
    ssr: f64,
}

/// `sqrt(diag(s² (JᵀJ)⁻¹))` over the parameters not at a bound (module docs).
fn standard_errors(m: &Measurement, spec: &LawSpec, o: &Optimum<'_>, k: usize) -> Vec<Option<f64>> {
    let Optimum {
        theta,
        lin,
        basis,
        at_bound,
        ssr,
    } = *o;
    let rows = m.scored_from..m.t.len();
    let nr = rows.len();
    let free: Vec<usize> = (0..k).filter(|&j| !at_bound[j]).collect();
    let mut out = vec![None; k];
    if free.is_empty() || nr <= k {
        return out;
    }
    let mut jac = DMatrix::<f64>::zeros(nr, free.len());
    for (c, &j) in free.iter().enumerate() {
        if j < theta.len() {
            let h = 1e-6 * theta[j];
            let mut tp = theta.to_vec();
            let mut tm = theta.to_vec();
            tp[j] += h;
            tm[j] -= h;
            let fp = combine(&spec.basis(m, &tp), lin);
            let fm = combine(&spec.basis(m, &tm), lin);
            for (r, i) in rows.clone().enumerate() {
                jac[(r, c)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        } else {
            let col = &basis.cols[j - theta.len()];
            for (r, i) in rows.clone().enumerate() {
                jac[(r, c)] = col[i];
            }
        }
    }
    // Column scaling keeps the SVD's rank decision relative.
    let mut sc = vec![1.0; free.len()];
    for (c, s) in sc.iter_mut().enumerate() {
        let nrm = jac.column(c).norm();
        if nrm > 0.0 {
            *s = 1.0 / nrm;
            jac.column_mut(c).scale_mut(*s);
        }
    }
    let s2 = ssr / (nr - k) as f64;
    let svd = jac.svd(false, true);
    let Some(vt) = svd.v_t else {
        return out;
    };
    let smax = svd.singular_values.max();
    if svd.singular_values.iter().any(|&s| s <= 1e-12 * smax) {
        return out;
    }
    for (c, &j) in free.iter().enumerate() {
        let var: f64 = (0..svd.singular_values.len())
            .map(|q| (vt[(q, c)] / svd.singular_values[q]).powi(2))
            .sum();
        out[j] = Some((s2 * var).sqrt() * sc[c]);
    }
    out
}

/// `sqrt(diag(s² (JᵀJ)⁻¹))` of a Jacobian `jac` (rows: samples, columns: free parameters)
/// by a column-scaled SVD (the scaling keeps the rank decision relative); `None` when a
/// singular value is below `10⁻¹²` of the largest (rank deficient). Used by the free-decay
/// fit ([`crate::decay`]); the same computation as [`standard_errors`]' last step.
pub(crate) fn std_errors_from_jacobian(mut jac: DMatrix<f64>, s2: f64) -> Option<Vec<f64>> {
    let mut sc = vec![1.0; jac.ncols()];
    for (c, s) in sc.iter_mut().enumerate() {
        let nrm = jac.column(c).norm();
        if nrm > 0.0 {
            *s = 1.0 / nrm;
            jac.column_mut(c).scale_mut(*s);
        }
    }
    let svd = jac.svd(false, true);
    let vt = svd.v_t?;
    let smax = svd.singular_values.max();
    if svd
        .singular_values
        .iter()
        .any(|&s| s.is_nan() || s <= 1e-12 * smax)
    {
        return None;
    }
    Some(
        sc.iter()
            .enumerate()
            .map(|(c, scale)| {
                let var: f64 = (0..svd.singular_values.len())
                    .map(|q| (vt[(q, c)] / svd.singular_values[q]).powi(2))
                    .sum();
                (s2 * var).sqrt() * scale
            })
            .collect(),
    )
}
