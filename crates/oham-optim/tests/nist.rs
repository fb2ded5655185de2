//! Every local solver on NIST StRD nonlinear regression problems with certified values
//! (<https://www.itl.nist.gov/div898/strd/nls/nls_main.shtml>): Misra1a (lower difficulty,
//! 2 parameters) and Thurber (higher difficulty, 7 parameters, a rational model), from both of
//! NIST's starting points (the data: `oham_testkit::nist`). The solvers are the ones the OHAM fits use, run here through the
//! generic [`least_squares`] on a plain argmin problem: nothing OHAM-specific.
//!
//! Tolerance, from the numerics. NIST certifies 11 significant digits (rounding: `5e-11`
//! relative). The sum of squares is stationary at the minimum, so its error is second order in
//! the parameters': checked to `1e-9` relative. The parameters are checked against an
//! a-posteriori bound: from the returned point `b`, the Gauss–Newton step `δ = −J⁺r` (computed
//! here independently, by nalgebra's SVD) is the first-order distance to the minimum, so
//! `|b_k − b*_k| ≤ 2|δ_k| + 1e-10 |b*_k|` (factor 2 for the neglected second-order term and the
//! certified values' rounding). Where the valley is flat (Thurber) `δ` is larger, and so is
//! the allowed error — as it should be: a solver that stopped early fails this test.

use argmin::core::{Jacobian, Operator};
use nalgebra::DVector;
use oham_optim::{LocalSettings, Method, Termination, least_squares};
use oham_testkit::nist::{MISRA1A, Regression, THURBER};

fn check(
    name: &str,
    problem: Regression<'_>,
    start: &[f64],
    certified: &[f64],
    sse: f64,
    method: Method,
) {
    let settings = LocalSettings {
        method,
        max_iters: 1000,
        ..LocalSettings::default()
    };
    let fit = least_squares(problem, start, &settings).unwrap();
    assert!(
        fit.termination.converged(),
        "{name} {method:?} from {start:?}: stopped {:?} at cost {}",
        fit.termination,
        fit.cost
    );
    assert!(
        ((fit.cost - sse) / sse).abs() <= 1e-9,
        "{name} {method:?} from {start:?}: SSE {} against certified {sse}",
        fit.cost
    );
    let u = DVector::from_column_slice(&fit.u);
    let r = problem.apply(&u).unwrap();
    let jac = problem.jacobian(&u).unwrap();
    let delta = jac.svd(true, true).solve(&(-r), 1e-14).unwrap();
    for (k, (b, c)) in fit.u.iter().zip(certified).enumerate() {
        let bound = 2.0 * delta[k].abs() + 1e-10 * c.abs();
        assert!(
            (b - c).abs() <= bound,
            "{name} {method:?} from {start:?}: b{} = {b} against certified {c} (bound {bound:e})",
            k + 1
        );
    }
    assert!(
        delta
            .iter()
            .zip(certified)
            .all(|(d, c)| d.abs() <= 1e-5 * c.abs()),
        "{name} {method:?}: the solver stopped far from a minimum (Gauss-Newton step {delta:?})"
    );
    assert!(fit.cost <= fit.start_cost);
}

#[test]
fn misra1a_is_solved_to_certified_values_by_every_method() {
    for method in Method::ALL {
        for start in MISRA1A.starts {
            let c = &MISRA1A;
            check(c.name, c.problem, start, c.certified, c.sse, method);
        }
    }
}

#[test]
fn thurber_is_solved_to_certified_values_by_every_method() {
    for method in Method::ALL {
        for start in THURBER.starts {
            let c = &THURBER;
            check(c.name, c.problem, start, c.certified, c.sse, method);
        }
    }
}

#[test]
fn a_non_finite_start_is_reported_not_solved() {
    for method in Method::ALL {
        let fit = least_squares(
            MISRA1A.problem,
            &[f64::NAN, 1e-4],
            &LocalSettings {
                method,
                ..LocalSettings::default()
            },
        )
        .unwrap();
        assert_eq!(fit.termination, Termination::NonFinite);
        assert!(!fit.termination.converged());
    }
}
