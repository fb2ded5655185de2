//! The check of the standard errors against the cost itself (the module docs of
//! [`super`]: κ), for the rig laws' fits and the free-decay fit.

use super::errors::{Errors, Optimum};
use crate::data::Measurement;
use crate::laws::{LawSpec, Pre};

/// The curvature ratio κ ([`crate::fit::Estimate::curvature`], the module docs of
/// [`crate::fit`]) below which a standard error is withdrawn: the cost one standard error
/// away rises by less than a hundredth of what the linearisation says, so the error is more
/// than ten times too small (or the point is no minimum along that direction: κ ≤ 0).
pub const CURVATURE_FLOOR: f64 = 1e-2;

/// The ratio above which the report marks an error as resting on a cost that is not
/// quadratic over it: the cost rises more than a hundred times faster along the straight
/// line than the linearisation says (a curved valley); the error stands — it errs on the
/// large side along that line — and κ is printed beside it.
pub const CURVATURE_CEILING: f64 = 1e2;

/// The largest move, in `ln θ`, of a nonlinear parameter along the curvature check's line
/// for which the check is made ([`curvature_ratios`]): a factor `e⁵ ≈ 148`.
const MAX_LOG_STEP: f64 = 5.0;

/// Whether a curvature ratio lets a standard error stand (`κ ≥` [`CURVATURE_FLOOR`]; NaN
/// does not).
pub fn curvature_holds(kappa: f64) -> bool {
    kappa >= CURVATURE_FLOOR
}

/// The check of each plain standard error against the cost itself. In the linearised
/// model, moving every parameter by `δ = C e_j / σ_j` (`C = s² (JᵀJ)⁺`, `σ_j` the error of
/// parameter `j`: the direction along which the others follow `j` best) raises the sum of
/// squares by exactly `s²`. The ratio `κ_j = (ΔSSR(+δ) + ΔSSR(−δ)) / (2 s²)`, from the model
/// evaluated at both points, is 1 where the cost is quadratic over one standard error. The
/// line is straight in the fit's own coordinates — `ln θ` for the nonlinear parameters
/// (`θ_i e^{±δ_i/θ_i}`: positive, and the valleys of rate-like parameters, e.g. Bouc–Wen's
/// `(γ, β, n)`, are far straighter there: κ ≈ 5·10³ along the natural line on its own
/// data), the values themselves for the linear ones. Where that would move a nonlinear
/// parameter by more than a factor `e^MAX_LOG_STEP` (its error many times its value: a
/// near-rigid spring of Gamota–Filisko, `k2 ≈ 3e14 ± 4e23` on a trial's data, which every
/// other parameter's line then drags along) the check is not made: `None`, and the error
/// stands unchecked (a shorter line was tried: at `k2 · e⁵` the model's own rounding rose
/// above the quadratic term and gave κ of ±1e10–1e21 for every parameter). A model that is
/// not finite at either point gives `None` too. `ΔSSR = Σ d² − 2 Σ r d` with `d` the change of
/// the model force (the columns' combination, as the fit's cost has it) and `r` the
/// residual at the optimum (no cancellation of two large sums).
/// `None` also where a parameter has no error or the error is 0 (a noise-free record).
pub(super) fn curvature_ratios(
    m: &Measurement,
    spec: &LawSpec,
    pre: &Pre,
    o: &Optimum<'_>,
    model: &[f64],
    e: &Errors,
    s2: f64,
) -> Vec<Option<f64>> {
    let k = e.iid.len();
    let nt = o.theta.len();
    let rows = m.scored_from..m.t.len();
    // The lines in the fit's coordinates: ln θ (δ_i/θ_i to first order), then the values.
    let lines: Vec<Option<Vec<f64>>> = covariance_lines(e, s2)
        .into_iter()
        .map(|line| {
            let mut d = line?;
            for (di, t) in d.iter_mut().zip(o.theta) {
                *di /= t;
            }
            Some(d)
        })
        .collect();
    let logs: Vec<bool> = (0..k).map(|i| i < nt).collect();
    curvature_along(&lines, &logs, o.resid, s2, |step| {
        let theta: Vec<f64> = (0..nt).map(|i| o.theta[i] * step[i].exp()).collect();
        let lin: Vec<f64> = (0..k - nt).map(|i| o.lin[i] + step[nt + i]).collect();
        // (The projection's model, which the fit minimises: a sign-bounded linear value may
        // cross 0 here, where the law itself would refuse it.)
        let force = spec.columns(m, &theta, pre).combination(&lin);
        Some(rows.clone().map(|i| force[i] - model[i]).collect())
    })
}

/// The core of the curvature check, for any least-squares fit (the rig laws'
/// [`curvature_ratios`], the free decay's): `lines[j]` is parameter `j`'s line `δ_j` in the
/// fit's own coordinates (`None` where it has no error), `logs[i]` whether coordinate `i` is
/// a logarithm (the `e^MAX_LOG_STEP` rule applies to those), `r` the residual at the
/// optimum, `s2` its variance, and `model_change(step)` the change of the model over `r`'s
/// rows at the optimum's coordinates plus `step` (`None` where it cannot be evaluated).
/// `κ_j = (ΔSSR(+δ_j) + ΔSSR(−δ_j)) / (2 s²)`, `ΔSSR = Σ d² − 2 Σ r d`; `None` where the
/// check is not made.
pub(crate) fn curvature_along(
    lines: &[Option<Vec<f64>>],
    logs: &[bool],
    r: &[f64],
    s2: f64,
    model_change: impl Fn(&[f64]) -> Option<Vec<f64>>,
) -> Vec<Option<f64>> {
    lines
        .iter()
        .map(|line| {
            let delta = line.as_ref()?;
            if s2.is_nan() || s2 <= 0.0 {
                return None;
            }
            // Not where a logarithmic coordinate would move by more than MAX_LOG_STEP (a
            // parameter whose error is many times its value, e.g. a near-rigid spring): the
            // line leaves the region where the check means anything.
            let widest = delta
                .iter()
                .zip(logs)
                .filter(|&(_, &log)| log)
                .fold(0.0f64, |a, (d, _)| a.max(d.abs()));
            if widest.is_nan() || widest > MAX_LOG_STEP {
                return None;
            }
            let mut rise = 0.0;
            for sign in [1.0, -1.0] {
                let step: Vec<f64> = delta.iter().map(|d| sign * d).collect();
                let d = model_change(&step)?;
                let (mut dd, mut rd) = (0.0, 0.0);
                for (di, ri) in d.iter().zip(r) {
                    dd += di * di;
                    rd += ri * di;
                }
                rise += dd - 2.0 * rd;
            }
            // (A model that is not finite there cannot tell: the error stands unchecked.)
            let kappa = rise / (2.0 * s2);
            kappa.is_finite().then_some(kappa)
        })
        .collect()
}

/// The line `δ_j = C e_j / σ_j` (`C = s² (JᵀJ)⁺`) of each parameter with a positive plain
/// error, in the natural units of `e`'s columns (0 on those without an error); `None` for
/// the others and where the SVD failed.
pub(crate) fn covariance_lines(e: &Errors, s2: f64) -> Vec<Option<Vec<f64>>> {
    let k = e.iid.len();
    (0..k)
        .map(|j| {
            let se = e.iid[j].filter(|&se| se > 0.0)?;
            let p = e.pinv.as_ref()?;
            Some((0..k).map(|i| s2 * p[(i, j)] / se).collect())
        })
        .collect()
}

/// Both errors withdrawn where the check found them more than ten times too small
/// ([`curvature_holds`] false).
pub(crate) fn withdraw(e: &mut Errors, kappa: &[Option<f64>]) {
    for (j, k) in kappa.iter().enumerate() {
        if k.is_some_and(|k| !curvature_holds(k)) {
            e.iid[j] = None;
            e.robust[j] = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// Two parameters with unit Jacobian columns on disjoint halves of 2N samples, s² = 1,
    /// (JᵀJ)⁺ = I/N: plain errors 1/√N. The model follows the linearisation along the first
    /// and is a hundred times less sensitive along the second (its cost rises 10⁻⁴ as fast):
    /// κ = 1 and 10⁻⁴, and only the second's errors are withdrawn.
    #[test]
    fn an_error_the_cost_does_not_bear_out_is_withdrawn() {
        let n = 200usize;
        let se = (1.0 / n as f64).sqrt();
        let mut e = Errors {
            iid: vec![Some(se), Some(se)],
            robust: vec![Some(se), Some(se)],
            pinv: Some(DMatrix::identity(2, 2) / n as f64),
        };
        // A residual orthogonal to both columns (alternating signs within each half).
        let r: Vec<f64> = (0..2 * n)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let lines = covariance_lines(&e, 1.0);
        let kappa = curvature_along(&lines, &[false, false], &r, 1.0, |step| {
            Some(
                (0..2 * n)
                    .map(|i| if i < n { step[0] } else { 1e-2 * step[1] })
                    .collect(),
            )
        });
        let (k0, k1) = (kappa[0].unwrap(), kappa[1].unwrap());
        assert!((k0 - 1.0).abs() < 1e-12, "κ0 = {k0}");
        assert!((k1 - 1e-4).abs() < 1e-15, "κ1 = {k1}");
        withdraw(&mut e, &kappa);
        assert_eq!(e.iid, [Some(se), None]);
        assert_eq!(e.robust, [Some(se), None]);
    }
}
