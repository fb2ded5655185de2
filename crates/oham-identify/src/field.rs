//! Field dependence across files, eq. (4):
//!
//! ```text
//! Y(B) = Y∞ + (Y0 − Y∞)(2e^{−Bα} − e^{−2Bα})                       (4)
//! ```
//!
//! for a parameter `Y` of one law identified on several files at different coil currents or
//! fields. With `g(B) = 2e^{−Bα} − e^{−2Bα}` the law is linear in `Y0` (`zero`) and `Y∞`
//! (`saturated`), so they are eliminated by weighted linear least squares and the rate `α`
//! (`rate`, the names of the simulation config's `[field]` table) is found by the project's
//! Levenberg–Marquardt on `ln α` from three starts. Each file's value is weighted by the
//! inverse of its standard error — the robust one where the file has it
//! ([`crate::fit::Estimate::robust_std_error`]), else the plain one ([`FieldFit::errors`]
//! says which). Where the files give no field `B` (condition `field`), the
//! coil current `I` (condition `current`) stands in for it and `rate` is per ampere (the
//! report says which). At least four distinct currents are needed (three parameters and one
//! degree of freedom). The standard errors are `s² (JᵀJ)⁻¹` of the weighted problem with
//! `s² = max(1, χ²/(n − 3))` (the Birge ratio: the files' standard errors as given, inflated
//! when the scatter about eq. (4) shows them too small, never deflated on a few degrees of
//! freedom).

use crate::error::IdentifyError;
use crate::linear::bounded_ls;
use argmin::core::{Error as ArgminError, Jacobian, Operator};
use nalgebra::{DMatrix, DVector};
use oham_model::field_dependent;
use oham_optim::least_squares;
use serde::Serialize;

/// One point of a field-dependence fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FieldPoint {
    /// Current or field.
    pub b: f64,
    /// The parameter's value.
    pub value: f64,
    /// Its standard error: the file's robust one where it has one ([`Self::robust`]), else
    /// the plain one.
    pub std_error: f64,
    /// Whether `std_error` is the robust one (autocorrelation-consistent: the honest weight
    /// where the force noise is coloured, docs/identify.md).
    pub robust: bool,
}

/// The eq. (4) fit of one parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FieldFit {
    /// The law whose parameter it is.
    pub law: String,
    /// The parameter.
    pub parameter: String,
    /// `Y0`, value at zero field.
    pub zero: f64,
    /// Its standard error.
    pub zero_std_error: Option<f64>,
    /// `Y∞`, value at saturation.
    pub saturated: f64,
    /// Its standard error.
    pub saturated_std_error: Option<f64>,
    /// `α` (per unit of `variable`).
    pub rate: f64,
    /// Its standard error.
    pub rate_std_error: Option<f64>,
    /// `"field"` (B given) or `"current"` (I stands in for B).
    pub variable: String,
    /// The parameter's unit (as in the file reports).
    pub unit: String,
    /// Which errors weigh the points: `"robust"` (every file's robust error), `"plain"`
    /// (no file had one), or `"mixed"` (robust where a file has one, else plain).
    pub errors: String,
    /// The points fitted.
    pub points: Vec<FieldPoint>,
    /// Whether the rate's fit met the solver's criterion.
    pub converged: bool,
}

fn g(b: f64, rate: f64) -> f64 {
    // Y(B) with Y0 = 1, Y∞ = 0: the weight of Y0 in eq. (4).
    field_dependent(b, rate, 1.0, 0.0)
}

#[derive(Clone, Copy)]
struct RateProblem<'a> {
    pts: &'a [FieldPoint],
}

impl RateProblem<'_> {
    fn linear(&self, rate: f64) -> (f64, f64) {
        let w: Vec<f64> = self.pts.iter().map(|p| 1.0 / p.std_error).collect();
        let c0: Vec<f64> = self
            .pts
            .iter()
            .zip(&w)
            .map(|(p, w)| g(p.b, rate) * w)
            .collect();
        let c1: Vec<f64> = self
            .pts
            .iter()
            .zip(&w)
            .map(|(p, w)| (1.0 - g(p.b, rate)) * w)
            .collect();
        let b: Vec<f64> = self.pts.iter().zip(&w).map(|(p, w)| p.value * w).collect();
        let s = bounded_ls(&[&c0, &c1], &b, 0..b.len(), &[false, false]);
        (s.p[0], s.p[1])
    }
    fn residual(&self, u: f64) -> Vec<f64> {
        let rate = u.exp();
        let (y0, yi) = self.linear(rate);
        self.pts
            .iter()
            .map(|p| (p.value - field_dependent(p.b, rate, y0, yi)) / p.std_error)
            .collect()
    }
}

impl Operator for RateProblem<'_> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, u: &DVector<f64>) -> Result<DVector<f64>, ArgminError> {
        Ok(DVector::from_vec(self.residual(u[0])))
    }
}

impl Jacobian for RateProblem<'_> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, u: &DVector<f64>) -> Result<DMatrix<f64>, ArgminError> {
        let h = 1e-6;
        let (a, b) = (self.residual(u[0] + h), self.residual(u[0] - h));
        Ok(DMatrix::from_fn(a.len(), 1, |i, _| {
            (a[i] - b[i]) / (2.0 * h)
        }))
    }
}

/// Fit eq. (4) to `points` (see the module docs).
///
/// # Errors
/// [`IdentifyError::TooFewCurrents`] below four distinct values of `b`;
/// [`IdentifyError::Optim`] from the solver; [`IdentifyError::NonFinite`] if no start is
/// finite.
pub fn fit_field(
    law: &str,
    parameter: &str,
    variable: &str,
    unit: &str,
    points: &[FieldPoint],
) -> Result<FieldFit, IdentifyError> {
    let mut distinct: Vec<f64> = points.iter().map(|p| p.b).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    if distinct.len() < 4 {
        return Err(IdentifyError::TooFewCurrents {
            parameter: parameter.to_string(),
            distinct: distinct.len(),
            needed: 4,
        });
    }
    // A zero or missing standard error would weigh a point infinitely: such points take the
    // smallest positive one of the others.
    let floor = points
        .iter()
        .map(|p| p.std_error)
        .filter(|s| s.is_finite() && *s > 0.0)
        .fold(f64::INFINITY, f64::min);
    let floor = if floor.is_finite() { floor } else { 1.0 };
    let pts: Vec<FieldPoint> = points
        .iter()
        .map(|p| FieldPoint {
            std_error: if p.std_error.is_finite() && p.std_error > 0.0 {
                p.std_error
            } else {
                floor
            },
            ..*p
        })
        .collect();
    let problem = RateProblem { pts: &pts };
    let median = distinct[distinct.len() / 2].abs().max(f64::MIN_POSITIVE);
    let settings = crate::fit::FitSettings::default().lm;
    let mut best: Option<(f64, f64, bool)> = None;
    for f in [0.3, 1.0, 3.0] {
        let fit = least_squares(problem, &[(f / median).ln()], &settings).map_err(|source| {
            IdentifyError::Optim {
                law: law.to_string(),
                source,
            }
        })?;
        if fit.cost.is_finite() && best.is_none_or(|b| fit.cost < b.0) {
            best = Some((fit.cost, fit.u[0], fit.termination.converged()));
        }
    }
    let Some((chi2, u, converged)) = best else {
        return Err(IdentifyError::NonFinite {
            path: std::path::PathBuf::new(),
            law: law.to_string(),
            stage: "field dependence",
        });
    };
    let rate = u.exp();
    let (y0, yi) = problem.linear(rate);
    // Jacobian of the weighted residual in (rate, Y0, Y∞).
    let n = pts.len();
    let jac = DMatrix::from_fn(n, 3, |i, j| {
        let p = &pts[i];
        let e = (-p.b * rate).exp();
        let gi = 2.0 * e - e * e;
        let d = match j {
            0 => -2.0 * p.b * (y0 - yi) * e * (1.0 - e),
            1 => gi,
            _ => 1.0 - gi,
        };
        d / p.std_error
    });
    // Birge ratio: the files' standard errors as given, inflated where the scatter about
    // eq. (4) says they are too small (never deflated on a few degrees of freedom).
    let s2 = (chi2 / (n - 3).max(1) as f64).max(1.0);
    let mut se = [None; 3];
    if let Some(inv) = (jac.transpose() * &jac).try_inverse() {
        for (j, s) in se.iter_mut().enumerate() {
            let v = inv[(j, j)] * s2;
            if v.is_finite() && v >= 0.0 {
                *s = Some(v.sqrt());
            }
        }
    }
    Ok(FieldFit {
        law: law.to_string(),
        parameter: parameter.to_string(),
        zero: y0,
        zero_std_error: se[1],
        saturated: yi,
        saturated_std_error: se[2],
        rate,
        rate_std_error: se[0],
        variable: variable.to_string(),
        unit: unit.to_string(),
        errors: match pts.iter().filter(|p| p.robust).count() {
            0 => "plain",
            r if r == pts.len() => "robust",
            _ => "mixed",
        }
        .to_string(),
        points: pts,
        converged,
    })
}
