//! The linear viscoelastic case (α = β = f0 = 0): the local system is linear,
//! `z' = M z` with `z = (x, v, y)` and
//!
//! ```text
//!     ⎡ 0   1    0  ⎤
//! M = ⎢ −1  0   −2c ⎥ ,   z(t) = e^{M t} z(0).
//!     ⎣ 0   μ   −μ  ⎦
//! ```
//!
//! The matrix exponential (nalgebra's Padé scaling-and-squaring) gives the exact answer.

use nalgebra::{Matrix3, Vector3};
use oham_model::{Case, Params};
use oham_reference::{Dop853, EventKind, Problem};

#[track_caller]
fn check(c: f64, mu: f64, a: f64, v0: f64, t_end: f64) {
    // x and v to 1e-10 everywhere. The memory y relaxes at rate μ; where the steps approach
    // the explicit stability limit (h μ ≈ 3) the 7th-order interpolant's error in y between
    // step ends (it is not error-controlled, as in Hairer's code) reaches ~2e-10 for μ = 20,
    // while at step ends y is as accurate as x and v. Hence the looser bound on y.
    let (tol, tol_y) = (1e-10, 1e-9);
    let params = Params::new(c, mu, 0.0, 0.0, 0.0).unwrap();
    let problem = Problem::new(Case::new(params, a, v0).unwrap(), 0.0, t_end).unwrap();
    let sol = Dop853::new(1e-12, 1e-12).unwrap().solve(&problem).unwrap();
    let m = Matrix3::new(0.0, 1.0, 0.0, -1.0, 0.0, -2.0 * c, 0.0, mu, -mu);
    let z0 = Vector3::new(a, v0, 0.0);
    let exact = |t: f64| (m * t).exp() * z0;
    let mut worst = [0.0f64; 3];
    for k in 0..=1000 {
        let t = t_end * f64::from(k) / 1000.0;
        let s = sol.state_at(t).unwrap();
        let z = exact(t);
        for (w, d) in worst.iter_mut().zip([s.x - z[0], s.v - z[1], s.y - z[2]]) {
            *w = w.max(d.abs());
        }
    }
    assert!(
        worst[0] <= tol && worst[1] <= tol && worst[2] <= tol_y,
        "max errors (x, v, y) = {worst:?}"
    );
    // β = 0: every zero of v is a reversal, and it is a true zero of the exact velocity.
    for e in sol.events() {
        assert_eq!(e.kind, EventKind::Reversal);
        let z = exact(e.t);
        assert!(
            z[1].abs() <= tol,
            "exact v at event t = {}: {:e}",
            e.t,
            z[1]
        );
    }
}

#[test]
fn linear_weak_memory() {
    check(0.1, 20.0, 5.0, 0.1, 10.0);
}

#[test]
fn linear_strong_slow_memory() {
    check(0.6, 0.7, -1.5, 0.8, 10.0);
}

#[test]
fn linear_overdamped_memory() {
    check(2.0, 5.0, 1.0, 0.0, 10.0);
}
