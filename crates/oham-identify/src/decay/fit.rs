//! The multistart trajectory least-squares fit of eq. (29).

use crate::data::local_derivatives;
use crate::error::IdentifyError;
use crate::fit::{
    Estimate, Residual, covariance_lines, curvature_along, estimable_errors, withdraw,
};
use crate::scores::{Scores, Search};
use oham_model::{Case, Params};
use oham_optim::{LocalSettings, least_squares};
use std::sync::atomic::{AtomicU64, Ordering};

use super::problem::{DecayProblem, solve_hat};
use super::starts::analyse;
use super::{
    DecayFit, DecayParams, DecayRecord, DecaySettings, IS_LOG, LAW, LENGTH, NAMES, OMEGA, TimeScale,
};

/// Fit eq. (29) to a record (see the module docs).
///
/// # Errors
/// [`IdentifyError::TooFewSamples`] below 20 samples per fitted parameter,
/// [`IdentifyError::NoMotion`] for a record that does not move,
/// [`IdentifyError::NoFrequency`] when `ω_n` is fitted and the record has no full cycle,
/// [`IdentifyError::Optim`] if the solver rejects its settings,
/// [`IdentifyError::NonFinite`] if no start gives a finite cost,
/// [`IdentifyError::Reference`] if the reference fails at the optimum.
pub fn fit_decay(
    rec: &DecayRecord,
    time_scale: TimeScale,
    settings: &DecaySettings,
) -> Result<DecayFit, IdentifyError> {
    let omega_given = time_scale.omega();
    let fitted: Vec<usize> = (0..8)
        .filter(|&j| j != OMEGA || omega_given.is_none())
        .collect();
    let k = fitted.len();
    let n = rec.t.len();
    if n < 20 * k {
        return Err(IdentifyError::TooFewSamples {
            path: rec.path.clone(),
            law: LAW.into(),
            samples: n,
            parameters: k,
            needed: 20 * k,
        });
    }
    let len = rec.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let (lo, hi) = rec
        .x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !(hi > lo && len > 0.0) {
        return Err(IdentifyError::NoMotion {
            path: rec.path.clone(),
        });
    }
    let x_hat: Vec<f64> = rec.x.iter().map(|v| v / len).collect();
    let an = analyse(&rec.t, &x_hat);
    let omega_d = match (omega_given, an.omega) {
        (Some(w), _) => w,
        (None, Some(w)) => w,
        (None, None) => {
            return Err(IdentifyError::NoFrequency {
                path: rec.path.clone(),
            });
        }
    };
    // v0 from a Savitzky–Golay derivative at the first sample (h from the samples per cycle).
    let per_cycle =
        2.0 * std::f64::consts::PI / omega_d * (n - 1) as f64 / (rec.t[n - 1] - rec.t[0]);
    let h = ((per_cycle / 40.0).floor() as usize).max(2);
    let xdot0 = local_derivatives(&rec.t, &x_hat, h).0[0];
    let a0 = x_hat[0];
    let mut starts: Vec<[f64; 8]> = Vec::new();
    for alpha in [an.alpha, 0.0] {
        for mu in [0.5, 2.0, 10.0] {
            let stiff = 2.0 * mu / (mu * mu + 1.0); // memory's share of the stiffness (at unit frequency)
            let c = (an.zeta * (mu * mu + 1.0) / (mu * mu)).max(1e-3);
            let omega = omega_given.unwrap_or(omega_d / (1.0 + c * stiff).sqrt());
            let xe = an.centre;
            starts.push([
                c,
                mu,
                alpha,
                an.beta,
                -(xe + alpha * xe.powi(3)),
                a0,
                xdot0 / omega,
                omega,
            ]);
        }
        if an.alpha == 0.0 {
            break;
        }
    }
    let mut floors = [f64::NEG_INFINITY; 8];
    for j in 0..8 {
        if IS_LOG[j] {
            floors[j] = (1e-12 * starts[0][j]).max(f64::MIN_POSITIVE).ln();
        }
    }
    let evals = AtomicU64::new(0);
    // Continuation in the record's length: every start is fitted to the first third and the
    // first two thirds of the oscillation (by level crossings) before the whole record, so
    // that a start with a slightly wrong frequency or decay is not caught by the local minima
    // of a long oscillating record (a phase off by a cycle, a stick one half cycle early).
    let mut windows: Vec<usize> = Vec::new();
    let nc = an.crossings.len();
    if nc >= 6 {
        for q in [nc / 3, 2 * nc / 3] {
            let m = rec.t.partition_point(|&t| t <= an.crossings[q]);
            if m >= 20 * k && m < n {
                windows.push(m);
            }
        }
    }
    windows.push(n);
    let problem_on = |m: usize| DecayProblem {
        t: &rec.t[..m],
        x_hat: &x_hat[..m],
        fitted: &fitted,
        floors: &floors,
        omega_given,
        settings,
        evals: &evals,
    };
    let problem = problem_on(n);
    let to_u = |v: &[f64; 8]| -> Vec<f64> {
        fitted
            .iter()
            .map(|&j| if IS_LOG[j] { v[j].ln() } else { v[j] })
            .collect()
    };
    let run = |m: usize, u0: &[f64], max_iters: u64| {
        let lm = LocalSettings {
            max_iters,
            ..settings.lm
        };
        least_squares(problem_on(m), u0, &lm).map_err(|source| IdentifyError::Optim {
            law: LAW.into(),
            source,
        })
    };
    let mut screened: Option<(f64, Vec<f64>, bool, u64)> = None;
    for s in &starts {
        let mut u0 = to_u(s);
        let mut its = 0;
        let mut last = None;
        for &m in &windows {
            let fit = run(m, &u0, settings.screen_iters.max(1))?;
            its += fit.stats.iterations;
            u0.clone_from(&fit.u);
            last = Some(fit);
        }
        let Some(fit) = last else { continue };
        if fit.cost.is_finite() && screened.as_ref().is_none_or(|b| fit.cost < b.0) {
            screened = Some((fit.cost, fit.u, fit.termination.converged(), its));
        }
    }
    let Some((_, u, converged, iterations)) = screened
        .map(|(cost, u, conv, its)| {
            if conv {
                Ok((cost, u, conv, its))
            } else {
                run(n, &u, settings.lm.max_iters).map(|fit| {
                    (
                        fit.cost,
                        fit.u,
                        fit.termination.converged(),
                        its + fit.stats.iterations,
                    )
                })
            }
        })
        .transpose()?
    else {
        return Err(IdentifyError::NonFinite {
            path: rec.path.clone(),
            law: LAW.into(),
            stage: "every start",
        });
    };
    let v = problem.values(&u);
    let reference = |source| IdentifyError::Reference {
        path: rec.path.clone(),
        stage: "the solution at the optimum",
        source,
    };
    let case_hat = DecayProblem::case(&v).ok_or_else(|| IdentifyError::NonFinite {
        path: rec.path.clone(),
        law: LAW.into(),
        stage: "parameters at the optimum",
    })?;
    let (sol, xs_hat) = solve_hat(&case_hat, v[OMEGA], &rec.t, settings).map_err(reference)?;
    let evaluations = evals.load(Ordering::Relaxed);
    let resid: Vec<f64> = x_hat.iter().zip(&xs_hat).map(|(d, m)| d - m).collect();
    let ssr_hat: f64 = resid.iter().map(|e| e * e).sum();
    // In units of max|x| (the fit's own), the criteria with SSR in m².
    let scores = Scores::of(&resid, &x_hat, 1.0, len, k);
    let at_bound: Vec<bool> = fitted
        .iter()
        .zip(&u)
        .map(|(&j, &uj)| IS_LOG[j] && uj <= floors[j] + 1e-9)
        .collect();
    // Standard errors in the internal variables, then to SI.
    let free: Vec<usize> = (0..k).filter(|&c| !at_bound[c]).collect();
    let mut se_u = vec![None; k];
    let mut robust_u = vec![None; k];
    let mut curvature = vec![None; k];
    if !free.is_empty() && n > k {
        let jac = problem.jacobian_at(&u);
        let rows = jac.nrows();
        let cols: Vec<&[f64]> = free
            .iter()
            .map(|&j| &jac.as_slice()[j * rows..(j + 1) * rows])
            .collect();
        let fit = Residual {
            r: &resid,
            dof: n - k,
        };
        let s2 = ssr_hat / (n - k) as f64;
        let mut e = estimable_errors(&cols, s2, &fit);
        // The errors checked against the cost (fit::curvature): each line in the internal
        // variables over all fitted ones, 0 on those at a bound.
        let lines: Vec<Option<Vec<f64>>> = covariance_lines(&e, s2)
            .into_iter()
            .map(|line| {
                let line = line?;
                let mut full = vec![0.0; k];
                for (&c, d) in free.iter().zip(line) {
                    full[c] = d;
                }
                Some(full)
            })
            .collect();
        let logs: Vec<bool> = fitted.iter().map(|&j| IS_LOG[j]).collect();
        let kappa = curvature_along(&lines, &logs, &resid, s2, |step| {
            let w: Vec<f64> = u.iter().zip(step).map(|(a, b)| a + b).collect();
            let r = problem.residual(&w);
            // The model's change is the residual's, negated.
            let d: Vec<f64> = resid.iter().zip(&r).map(|(r0, r1)| r0 - r1).collect();
            d.iter().all(|v| v.is_finite()).then_some(d)
        });
        withdraw(&mut e, &kappa);
        for (j, &c) in free.iter().enumerate() {
            se_u[c] = e.iid[j];
            robust_u[c] = e.robust[j];
            curvature[c] = kappa[j];
        }
    }
    // Internal to SI: a parameter of length exponent e is its internal value times L^e.
    let si = |j: usize, val: f64| val * len.powf(LENGTH[j]);
    let mut nat = [0.0; 8];
    for j in 0..8 {
        nat[j] = si(j, v[j]);
    }
    // An error in the internal variable (ln of the value where IS_LOG) to SI.
    let err_si = |j: usize, s: f64| {
        let d_internal = if IS_LOG[j] { s * v[j] } else { s };
        si(j, d_internal).abs()
    };
    let estimates: Vec<Estimate> = fitted
        .iter()
        .enumerate()
        .map(|(c, &j)| Estimate {
            name: NAMES[j],
            value: nat[j],
            std_error: se_u[c].map(|s| err_si(j, s)),
            robust_std_error: robust_u[c].map(|s| err_si(j, s)),
            curvature: curvature[c],
            at_bound: at_bound[c],
        })
        .collect();
    let params = DecayParams {
        case: Case::new(
            Params::new(nat[0], nat[1], nat[2], nat[3], nat[4]).map_err(|source| {
                IdentifyError::Model {
                    law: LAW.into(),
                    source,
                }
            })?,
            nat[5],
            nat[6],
        )
        .map_err(|source| IdentifyError::Model {
            law: LAW.into(),
            source,
        })?,
        omega_n: nat[OMEGA],
    };
    let t0 = rec.t[0];
    let events = sol
        .events()
        .iter()
        .map(|e| (t0 + e.t / v[OMEGA], e.kind, e.state.x * len))
        .collect();
    Ok(DecayFit {
        params,
        estimates,
        scores,
        search: Search {
            converged,
            iterations,
            starts: starts.len(),
            evaluations,
        },
        model: xs_hat.iter().map(|m| m * len).collect(),
        events,
    })
}
