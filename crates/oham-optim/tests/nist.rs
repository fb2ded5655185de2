//! Every local solver on NIST StRD nonlinear regression problems with certified values
//! (<https://www.itl.nist.gov/div898/strd/nls/nls_main.shtml>): Misra1a (lower difficulty,
//! 2 parameters) and Thurber (higher difficulty, 7 parameters, a rational model), from both of
//! NIST's starting points. The solvers are the ones the OHAM fits use, run here through the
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

use argmin::core::{Error, Jacobian, Operator};
use nalgebra::{DMatrix, DVector};
use oham_optim::{LocalSettings, Method, Termination, least_squares};

/// A model `y ≈ f(x; b)` on data, as residuals `f(x_i; b) − y_i`.
#[derive(Clone, Copy)]
struct Regression<'d> {
    x: &'d [f64],
    y: &'d [f64],
    f: fn(f64, &[f64]) -> f64,
    df: fn(f64, &[f64], &mut [f64]),
}

impl Operator for Regression<'_> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, b: &DVector<f64>) -> Result<DVector<f64>, Error> {
        Ok(DVector::from_iterator(
            self.x.len(),
            self.x
                .iter()
                .zip(self.y)
                .map(|(&x, &y)| (self.f)(x, b.as_slice()) - y),
        ))
    }
}

impl Jacobian for Regression<'_> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, b: &DVector<f64>) -> Result<DMatrix<f64>, Error> {
        let n = b.len();
        let mut jac = DMatrix::zeros(self.x.len(), n);
        let mut row = vec![0.0; n];
        for (i, &x) in self.x.iter().enumerate() {
            (self.df)(x, b.as_slice(), &mut row);
            for (k, v) in row.iter().enumerate() {
                jac[(i, k)] = *v;
            }
        }
        Ok(jac)
    }
}

const MISRA1A_X: [f64; 14] = [
    77.6, 114.9, 141.1, 190.8, 239.9, 289.0, 332.8, 378.4, 434.8, 477.3, 536.8, 593.1, 689.1, 760.0,
];
const MISRA1A_Y: [f64; 14] = [
    10.07, 14.73, 17.94, 23.93, 29.61, 35.18, 40.02, 44.82, 50.76, 55.05, 61.01, 66.40, 75.47,
    81.78,
];
const MISRA1A_B: [f64; 2] = [2.3894212918e+02, 5.5015643181e-04];
const MISRA1A_SSE: f64 = 1.2455138894e-01;
const MISRA1A_STARTS: [[f64; 2]; 2] = [[500.0, 1e-4], [250.0, 5e-4]];

fn misra1a(x: f64, b: &[f64]) -> f64 {
    b[0] * (1.0 - (-b[1] * x).exp())
}

fn misra1a_grad(x: f64, b: &[f64], g: &mut [f64]) {
    let e = (-b[1] * x).exp();
    g[0] = 1.0 - e;
    g[1] = b[0] * x * e;
}

const THURBER_X: [f64; 37] = [
    -3.067, -2.981, -2.921, -2.912, -2.840, -2.797, -2.702, -2.699, -2.633, -2.481, -2.363, -2.322,
    -1.501, -1.460, -1.274, -1.212, -1.100, -1.046, -0.915, -0.714, -0.566, -0.545, -0.400, -0.309,
    -0.109, -0.103, 0.010, 0.119, 0.377, 0.790, 0.963, 1.006, 1.115, 1.572, 1.841, 2.047, 2.200,
];
const THURBER_Y: [f64; 37] = [
    80.574, 84.248, 87.264, 87.195, 89.076, 89.608, 89.868, 90.101, 92.405, 95.854, 100.696,
    101.060, 401.672, 390.724, 567.534, 635.316, 733.054, 759.087, 894.206, 990.785, 1090.109,
    1080.914, 1122.643, 1178.351, 1260.531, 1273.514, 1288.339, 1327.543, 1353.863, 1414.509,
    1425.208, 1421.384, 1442.962, 1464.350, 1468.705, 1447.894, 1457.628,
];
const THURBER_B: [f64; 7] = [
    1.2881396800e+03,
    1.4910792535e+03,
    5.8323836877e+02,
    7.5416644291e+01,
    9.6629502864e-01,
    3.9797285797e-01,
    4.9727297349e-02,
];
const THURBER_SSE: f64 = 5.6427082397e+03;
const THURBER_STARTS: [[f64; 7]; 2] = [
    [1000.0, 1000.0, 400.0, 40.0, 0.7, 0.3, 0.03],
    [1300.0, 1500.0, 500.0, 75.0, 1.0, 0.4, 0.05],
];

fn thurber(x: f64, b: &[f64]) -> f64 {
    let num = b[0] + x * (b[1] + x * (b[2] + x * b[3]));
    let den = 1.0 + x * (b[4] + x * (b[5] + x * b[6]));
    num / den
}

fn thurber_grad(x: f64, b: &[f64], g: &mut [f64]) {
    let num = b[0] + x * (b[1] + x * (b[2] + x * b[3]));
    let den = 1.0 + x * (b[4] + x * (b[5] + x * b[6]));
    let mut p = 1.0;
    for gk in g.iter_mut().take(4) {
        *gk = p / den;
        p *= x;
    }
    let q = -num / (den * den);
    g[4] = q * x;
    g[5] = q * x * x;
    g[6] = q * x * x * x;
}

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
        for start in &MISRA1A_STARTS {
            let p = Regression {
                x: &MISRA1A_X,
                y: &MISRA1A_Y,
                f: misra1a,
                df: misra1a_grad,
            };
            check("Misra1a", p, start, &MISRA1A_B, MISRA1A_SSE, method);
        }
    }
}

#[test]
fn thurber_is_solved_to_certified_values_by_every_method() {
    for method in Method::ALL {
        for start in &THURBER_STARTS {
            let p = Regression {
                x: &THURBER_X,
                y: &THURBER_Y,
                f: thurber,
                df: thurber_grad,
            };
            check("Thurber", p, start, &THURBER_B, THURBER_SSE, method);
        }
    }
}

#[test]
fn a_non_finite_start_is_reported_not_solved() {
    for method in Method::ALL {
        let p = Regression {
            x: &MISRA1A_X,
            y: &MISRA1A_Y,
            f: misra1a,
            df: misra1a_grad,
        };
        let fit = least_squares(
            p,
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
