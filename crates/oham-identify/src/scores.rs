//! How well a fit matches its record, and how its search went: the numbers every law fit
//! ([`crate::fit`]) and every free-decay fit ([`crate::decay`]) report, computed in one place.

use crate::linear::{dot, sum_map};
use serde::Serialize;

/// The goodness of fit over the scored samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Scores {
    /// RMSE over the record's scale (a law fit: `max|F|`; a decay fit: `max|x|`).
    pub nrmse: f64,
    /// Coefficient of determination `1 − SSR/SST` (NaN for a constant record).
    pub r2: f64,
    /// Akaike's criterion `N ln(SSR/N) + 2k` (SSR in SI).
    pub aic: f64,
    /// Schwarz's criterion `N ln(SSR/N) + k ln N` (SSR in SI).
    pub bic: f64,
    /// Lag-1 autocorrelation of the residual, `Σ eᵢ eᵢ₊₁ / Σ eᵢ²` (0 for a zero residual).
    #[serde(rename = "lag1_autocorrelation")]
    pub lag1: f64,
}

impl Scores {
    /// The scores of the residual `resid = data − model` of a fit with `k` parameters. Both are
    /// in a working unit whose SI value is `unit` (the criteria take SSR in SI:
    /// `SSR · unit · unit`); the NRMSE is `√(SSR/N) / scale`.
    pub fn of(resid: &[f64], data: &[f64], scale: f64, unit: f64, k: usize) -> Self {
        Self::with_ssr(resid, data, scale, unit, k).0
    }

    /// [`Scores::of`] and the residual sum of squares `SSR` (working unit) beside it (the
    /// sums with eight partial sums, [`crate::linear::dot`]; `SST` about the mean, two-pass
    /// for accuracy).
    pub(crate) fn with_ssr(
        resid: &[f64],
        data: &[f64],
        scale: f64,
        unit: f64,
        k: usize,
    ) -> (Self, f64) {
        let nn = resid.len() as f64;
        let ssr = dot(resid, resid);
        let lag = match resid.len() {
            0 => 0.0,
            n => dot(&resid[..n - 1], &resid[1..]),
        };
        let mean = sum_map(data, |d| d) / nn;
        let sst = sum_map(data, |d| (d - mean) * (d - mean));
        let lnm = (ssr * unit * unit / nn).max(f64::MIN_POSITIVE).ln();
        let lag1 = if ssr > 0.0 { lag / ssr } else { 0.0 };
        let kf = k as f64;
        let scores = Self {
            nrmse: (ssr / nn).sqrt() / scale,
            r2: if sst > 0.0 { 1.0 - ssr / sst } else { f64::NAN },
            aic: nn * lnm + 2.0 * kf,
            bic: nn * lnm + kf * nn.ln(),
            lag1,
        };
        (scores, ssr)
    }
}

/// How a fit's multistart search went.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Search {
    /// Whether the best start met the solver's own criterion (a law fit: and the inner
    /// bounded least squares its Kuhn–Tucker test).
    pub converged: bool,
    /// Trial steps of the best start (screening and continuation).
    pub iterations: u64,
    /// Starts run.
    pub starts: usize,
    /// Residual evaluations (a decay fit: reference solves) over all starts.
    pub evaluations: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_of_a_small_residual() {
        let data = [1.0, 2.0, 3.0, 4.0];
        let resid = [0.1, -0.1, 0.1, -0.1];
        let s = Scores::of(&resid, &data, 4.0, 1.0, 2);
        // SSR = 0.04, SST = 5, N = 4.
        assert!((s.nrmse - 0.1 / 4.0).abs() < 1e-15);
        assert!((s.r2 - (1.0 - 0.04 / 5.0)).abs() < 1e-15);
        assert!((s.lag1 + 0.75).abs() < 1e-15);
        let lnm = (0.01f64).ln();
        assert!((s.aic - (4.0 * lnm + 4.0)).abs() < 1e-12);
        assert!((s.bic - (4.0 * lnm + 2.0 * 4f64.ln())).abs() < 1e-12);
        // SSR in SI: a working unit of 1e-3 moves the criteria by N ln(1e-6), nothing else.
        let t = Scores::of(&resid, &data, 4.0, 1e-3, 2);
        assert_eq!((t.nrmse, t.r2, t.lag1), (s.nrmse, s.r2, s.lag1));
        assert!((t.aic - s.aic - 4.0 * 1e-6f64.ln()).abs() < 1e-9);
        // A constant record has no R²; a zero residual no autocorrelation.
        let c = Scores::of(&[0.0; 3], &[2.0; 3], 2.0, 1.0, 1);
        assert!(c.r2.is_nan() && c.lag1 == 0.0 && c.nrmse == 0.0);
    }
}
