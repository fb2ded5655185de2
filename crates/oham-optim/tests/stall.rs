//! The stall window ([`LocalSettings::stall_window`]): a fit crawling toward an infimum it can
//! never reach stops as `Stalled` (not converged) once the accepted cost fell by at most
//! `stall_rtol` over the window; off by default, and a fit that converges is left as it was.

use argmin::core::{Error, Jacobian, Operator};
use nalgebra::{DMatrix, DVector};
use oham_optim::{LocalSettings, Method, OptimError, Termination, least_squares};
use oham_testkit::nist::MISRA1A;

/// `r(u) = 1 + e^{−u}`: the cost `(1 + e^{−u})²` decreases toward its infimum 1 as `u → ∞`, no
/// minimum anywhere, each step's relative decrease smaller than the last.
#[derive(Clone, Copy)]
struct Crawl;

impl Operator for Crawl {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, u: &DVector<f64>) -> Result<DVector<f64>, Error> {
        Ok(DVector::from_element(1, 1.0 + (-u[0]).exp()))
    }
}

impl Jacobian for Crawl {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, u: &DVector<f64>) -> Result<DMatrix<f64>, Error> {
        Ok(DMatrix::from_element(1, 1, -(-u[0]).exp()))
    }
}

/// (Gauss–Newton is not tested here: its undamped steps on this residual overshoot until
/// `e^{−u}` underflows and the gradient is exactly zero — no crawl.)
#[test]
fn a_crawl_stops_as_stalled_once_the_window_shows_no_progress() {
    for method in [Method::LevenbergMarquardt, Method::TrustRegion] {
        let base = LocalSettings {
            method,
            max_iters: 400,
            geodesic: false,
            ..LocalSettings::default()
        };
        let free = least_squares(Crawl, &[0.0], &base).unwrap();
        let windowed = LocalSettings {
            stall_window: 3,
            stall_rtol: 1e-6,
            ..base
        };
        let fit = least_squares(Crawl, &[0.0], &windowed).unwrap();
        assert_eq!(fit.termination, Termination::Stalled, "{method:?}");
        assert!(!fit.termination.converged());
        // It stopped where the cost is within the window's tolerance of its infimum's pace:
        // 2e^{−u} (the relative excess over 1) has fallen below a few times 1e-6...
        let excess = fit.cost - 1.0;
        assert!(excess > 0.0 && excess < 1e-4, "{method:?}: excess {excess}");
        // ...and earlier than the fit without the window (which runs on to a per-step test).
        assert!(
            fit.stats.accepted < free.stats.accepted,
            "{method:?}: {} accepted steps with the window, {} without",
            fit.stats.accepted,
            free.stats.accepted
        );
        assert!(fit.cost >= free.cost, "{method:?}");
        assert_ne!(free.termination, Termination::Stalled, "{method:?}");
    }
}

/// Misra1a from NIST's first start converges; a tight window leaves that fit bit for bit
/// as it was.
#[test]
fn a_converging_fit_is_left_as_it_was() {
    for method in [Method::TrustRegion, Method::LevenbergMarquardt] {
        let base = LocalSettings {
            method,
            max_iters: 1000,
            ..LocalSettings::default()
        };
        let start = MISRA1A.starts[0];
        let free = least_squares(MISRA1A.problem, start, &base).unwrap();
        let windowed = LocalSettings {
            stall_window: 10,
            stall_rtol: 1e-12,
            ..base
        };
        let fit = least_squares(MISRA1A.problem, start, &windowed).unwrap();
        assert!(free.termination.converged(), "{method:?}");
        assert_eq!(fit.termination, free.termination, "{method:?}");
        assert_eq!(fit.u, free.u, "{method:?}");
        assert_eq!(fit.stats, free.stats, "{method:?}");
    }
}

#[test]
fn a_negative_stall_tolerance_is_refused() {
    let s = LocalSettings {
        stall_window: 5,
        stall_rtol: -1.0,
        ..LocalSettings::default()
    };
    match least_squares(Crawl, &[0.0], &s) {
        Err(OptimError::InvalidSetting { field, .. }) => assert_eq!(field, "stall_rtol"),
        other => panic!("{other:?}"),
    }
}
