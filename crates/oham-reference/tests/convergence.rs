//! Accuracy of the adaptive solution on the paper's case, and the observed orders of RK4.

use oham_model::{Case, Params};
use oham_reference::{Dop853, Problem, Rk4, Solution};

fn paper() -> Problem {
    Problem::new(Case::PAPER, 0.0, 10.0).unwrap()
}

fn dop(problem: &Problem, tol: f64) -> Solution {
    Dop853::new(tol, tol).unwrap().solve(problem).unwrap()
}

/// max_t |x_a(t) − x_b(t)| on the grid `t = k·dt` of [t0, t_end].
fn max_diff_x(a: &Solution, b: &Solution, dt: f64) -> f64 {
    let n = ((a.t_end() - a.t0()) / dt).round() as usize;
    (0..=n)
        .map(|k| {
            let t = (a.t0() + k as f64 * dt).min(a.t_end());
            (a.state_at(t).unwrap().x - b.state_at(t).unwrap().x).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn self_convergence_rtol_1e8_vs_1e12() {
    let p = paper();
    let (coarse, fine) = (dop(&p, 1e-8), dop(&p, 1e-12));
    let d = max_diff_x(&coarse, &fine, 1e-3);
    // Tolerance proportionality: the global error of the 1e-8 run is a modest multiple of 1e-8.
    assert!(d <= 1e-6, "max |x_1e-8 − x_1e-12| = {d:e}");
    assert!(d > 1e-12, "the coarse run must differ visibly: {d:e}");
    assert_eq!(coarse.events().len(), fine.events().len());
    for (a, b) in coarse.events().iter().zip(fine.events()) {
        assert_eq!(a.kind, b.kind);
        assert!((a.t - b.t).abs() <= 1e-7, "{} vs {}", a.t, b.t);
    }
}

/// The claim: at rtol = atol = 1e-12, x(t) of the paper's case is accurate to 1e-9 on [0, 10].
///
/// Argument. Let e(τ) be the true global error of DOP853 at tolerance τ.
/// 1. Tolerance proportionality (checked above between 1e-8 and 1e-12): e(1e-14) ≈ e(1e-12)/100,
///    so |x_1e-12 − x_1e-14| ≥ e(1e-12) − e(1e-14) ≈ 0.99 e(1e-12): the measured difference
///    bounds e(1e-12) up to ~1 %.
/// 2. That argument cannot see an error both runs share (a wrong right-hand side, wrong event
///    logic). So compare with an *independent* method: switch-aware RK4 with fixed steps
///    h = 1e-3 and 5e-4 (different formula, step sequence and event locator, cubic Hermite
///    dense output). Richardson's extrapolation x_R = x_{h/2} + (x_{h/2} − x_h)/15 removes
///    RK4's h⁴ term; x_R agreeing with DOP853 to 1e-10 leaves no room for a shared error
///    above that level. The model's right-hand side itself is checked against exact solutions
///    in `coulomb.rs` and `linear.rs`.
///
/// The comparison uses the RK4 grid points t = k·1e-3 (step ends of both RK4 runs).
#[test]
fn paper_case_is_accurate_to_1e9_everywhere() {
    let p = paper();
    let (x12, x14) = (dop(&p, 1e-12), dop(&p, 1e-14));
    let d_tol = max_diff_x(&x12, &x14, 1e-3);
    assert!(d_tol <= 1e-10, "max |x_1e-12 − x_1e-14| = {d_tol:e}");

    let r1 = Rk4::new(1e-3)
        .unwrap()
        .switch_aware(true)
        .solve(&p)
        .unwrap();
    let r2 = Rk4::new(5e-4)
        .unwrap()
        .switch_aware(true)
        .solve(&p)
        .unwrap();
    let mut worst_r = 0.0f64;
    let mut worst_plain = 0.0f64;
    for k in 0..=10_000 {
        let t = f64::from(k) * 1e-3;
        let (a, b) = (r1.state_at(t).unwrap().x, r2.state_at(t).unwrap().x);
        let rich = b + (b - a) / 15.0;
        let x = x12.state_at(t).unwrap().x;
        worst_r = worst_r.max((rich - x).abs());
        worst_plain = worst_plain.max((a - x).abs());
    }
    assert!(worst_r <= 1e-10, "Richardson RK4 vs DOP853: {worst_r:e}");
    // RK4 alone at h = 1e-3 is already within 1e-9 (h⁴ ≈ 1e-12 times the error constant).
    assert!(
        worst_plain <= 1e-9,
        "RK4(h = 1e-3) vs DOP853: {worst_plain:e}"
    );

    // Events agree between the two independent solvers.
    assert_eq!(x12.events().len(), r2.events().len());
    for (a, b) in x12.events().iter().zip(r2.events()) {
        assert_eq!(a.kind, b.kind);
        assert!((a.t - b.t).abs() <= 1e-10, "event {} vs RK4 {}", a.t, b.t);
    }
    // Event times at 1e-12 vs 1e-14: located to ≈1e-13.
    for (a, b) in x12.events().iter().zip(x14.events()) {
        assert!((a.t - b.t).abs() <= 5e-13, "event {} vs {}", a.t, b.t);
    }
}

/// Errors of RK4 with steps h, h/2, h/4 at the common grid points, against a DOP853 solution
/// at 1e-13; returns the two observed orders log2(e_h / e_{h/2}).
fn observed_orders(problem: &Problem, h: f64, switch_aware: bool) -> [f64; 2] {
    let reference = dop(problem, 1e-13);
    let err = |h: f64| {
        let sol = Rk4::new(h)
            .unwrap()
            .switch_aware(switch_aware)
            .solve(problem)
            .unwrap();
        let n = ((problem.t_end() - problem.t0()) / 0.1).round() as i32;
        (0..=n)
            .map(|k| {
                let t = problem.t0() + f64::from(k) * 0.1;
                (sol.state_at(t).unwrap().x - reference.state_at(t).unwrap().x).abs()
            })
            .fold(0.0, f64::max)
    };
    let e = [err(h), err(h / 2.0), err(h / 4.0)];
    [(e[0] / e[1]).log2(), (e[1] / e[2]).log2()]
}

#[test]
fn rk4_order_four_on_a_smooth_case() {
    // β = 0: the right-hand side is smooth, plain RK4 needs no event handling.
    let p = Params::new(0.1, 20.0, 1.0, 0.0, 0.1).unwrap();
    let problem = Problem::new(Case::new(p, 5.0, 0.1).unwrap(), 0.0, 10.0).unwrap();
    for q in observed_orders(&problem, 0.005, false) {
        assert!((3.8..=4.2).contains(&q), "observed order {q}");
    }
}

#[test]
fn rk4_switch_aware_order_four_on_the_paper_case() {
    for q in observed_orders(&paper(), 0.005, true) {
        assert!((3.8..=4.2).contains(&q), "observed order {q}");
    }
}

#[test]
fn plain_rk4_loses_its_order_at_the_switches() {
    // Steps that straddle a zero of v integrate a discontinuous field: O(h²) local error per
    // reversal, so the global order is at most about 2.
    for q in observed_orders(&paper(), 0.01, false) {
        assert!(q < 3.0, "observed order {q}");
    }
}
