//! Target 2 on NIST's problems: the project's trust-region and Levenberg–Marquardt solvers
//! against the `levenberg-marquardt` crate (MINPACK's `lmder` port) from NIST's starts, on the
//! same residuals and analytic Jacobian (`oham_testkit::nist`, the problems the solver tests
//! check to the certified values).

use super::*;
use argmin::core::{Jacobian as _, Operator as _};
use oham_optim::least_squares;
use oham_testkit::nist::{ALL, Regression};

/// A NIST regression as the `levenberg-marquardt` crate sees it ([`Minpack`]): the very
/// residual and Jacobian our solvers call.
impl ForMinpack for Regression<'static> {
    fn residuals_at(&self, u: &DVector<f64>) -> Option<DVector<f64>> {
        self.apply(u).ok()
    }
    fn jacobian_at(&self, u: &DVector<f64>) -> Option<DMatrix<f64>> {
        self.jacobian(u).ok()
    }
}

/// Median seconds of `reps` runs of `f`, and its last result.
fn timed<T>(reps: usize, mut f: impl FnMut() -> T) -> Result<(f64, T), String> {
    let mut times = Vec::with_capacity(reps);
    let mut last = None;
    for _ in 0..reps {
        let t = Instant::now();
        last = Some(black_box(f()));
        times.push(t.elapsed().as_secs_f64());
    }
    Ok((median(times), last.ok_or("no repetition")?))
}

/// One row per problem, start and solver: time per solve (median of `reps`), relative error
/// of the final sum of squares against the certified one, the solver's own verdict, work.
pub(crate) fn nist_rows(reps: usize) -> Result<Vec<Value>, String> {
    let mut rows = Vec::new();
    for c in ALL {
        for (k, start) in c.starts.iter().enumerate() {
            for method in [Method::TrustRegion, Method::LevenbergMarquardt] {
                let settings = LocalSettings {
                    method,
                    max_iters: 1000,
                    ..LocalSettings::default()
                };
                let (s, fit) = timed(reps, || least_squares(c.problem, start, &settings))?;
                let fit = fit.map_err(|e| e.to_string())?;
                rows.push(json!({
                    "problem": c.name, "start": k + 1, "solver": method.name(),
                    "seconds": s, "sse_rel_error": ((fit.cost - c.sse) / c.sse).abs(),
                    "converged": fit.termination.converged(),
                    "iterations": fit.stats.iterations,
                    "residual_evals": fit.stats.residual_evals,
                    "jacobian_evals": fit.stats.jacobian_evals,
                }));
            }
            let (s, (p, report)) = timed(reps, || {
                RustCvLm::new().minimize(Minpack {
                    inner: c.problem,
                    u: DVector::from_column_slice(start),
                })
            })?;
            let sse = p.residuals().map_or(f64::INFINITY, |r| r.norm_squared());
            rows.push(json!({
                "problem": c.name, "start": k + 1, "solver": "levenberg-marquardt crate 0.15",
                "seconds": s, "sse_rel_error": ((sse - c.sse) / c.sse).abs(),
                "converged": report.termination.was_successful(),
                "residual_evals": report.number_of_evaluations,
            }));
        }
    }
    Ok(rows)
}
