//! Energy balance `E(t) + ∫0^t (β|v| + 2c y²) dτ = E(0)` along the adaptive solution, for
//! random valid parameters.
//!
//! The dissipation integral is computed from the dense output with 8-point Gauss–Legendre
//! on sub-intervals of the solution's breakpoints (steps and events): between two
//! breakpoints the dense output is a polynomial of degree 7 in (x, v, y), `|v|` has no kink
//! (pieces end at the zeros of v) and `y²` has degree 14, so the rule is exact up to the
//! sub-division of the stick pieces (where `y` decays exponentially).

use oham_model::system::{dissipation_rate, energy};
use oham_model::{Case, Params};
use oham_reference::{Dop853, Problem, Solution};
use proptest::prelude::*;

use oham_testkit::GL8;

fn dissipated(params: &Params, sol: &Solution, a: f64, b: f64) -> f64 {
    // At most 0.02 per sub-interval so that exponential stick decays are resolved.
    let n = ((b - a) / 0.02).ceil().max(1.0);
    let h = (b - a) / n;
    let mut sum = 0.0;
    for k in 0..n as usize {
        let (lo, hi) = (a + k as f64 * h, a + (k + 1) as f64 * h);
        let (m, r) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        for (x, w) in GL8 {
            let s = sol.state_at((m + r * x).clamp(lo, hi)).unwrap();
            sum += w * r * dissipation_rate(params, &s);
        }
    }
    sum
}

fn check_balance(params: Params, a: f64, v0: f64) -> Result<(), TestCaseError> {
    let case = Case::new(params, a, v0).unwrap();
    let problem = Problem::new(case, 0.0, 10.0).unwrap();
    let sol = Dop853::new(1e-12, 1e-12).unwrap().solve(&problem).unwrap();
    let e0 = energy(&params, &sol.state_at(0.0).unwrap());
    let bp = sol.breakpoints();
    let mut diss = 0.0;
    let mut worst = 0.0f64;
    for w in bp.windows(2) {
        diss += dissipated(&params, &sol, w[0], w[1]);
        let e = energy(&params, &sol.state_at(w[1]).unwrap());
        worst = worst.max((e + diss - e0).abs());
    }
    prop_assert!(
        worst <= 1e-9,
        "energy balance off by {worst:e} (E0 = {e0}), params {params:?}, A = {a}, v0 = {v0}"
    );
    Ok(())
}

fn params() -> impl Strategy<Value = Params> {
    (
        0.0..0.6f64,
        0.5..25.0f64,
        0.0..1.5f64,
        0.0..0.5f64,
        -0.3..0.3f64,
    )
        .prop_map(|(c, mu, alpha, beta, f0)| Params::new(c, mu, alpha, beta, f0).unwrap())
}

/// Cases per property in the soak run (each solves an ODE to tight tolerance).
const SOAK_CASES: u32 = 20_000;

proptest! {
    #![proptest_config(oham_testkit::config(16, SOAK_CASES))]

    #[test]
    fn energy_balance_holds(params in params(), a in -3.0..3.0f64, v0 in -2.0..2.0f64) {
        check_balance(params, a, v0)?;
    }
}

#[test]
fn energy_balance_paper_case() {
    check_balance(*Case::PAPER.params(), Case::PAPER.a(), Case::PAPER.v0()).unwrap();
}

#[test]
fn gauss_legendre_rule_is_exact_to_degree_15() {
    for k in 0..16 {
        let q: f64 = GL8.iter().map(|(x, w)| w * x.powi(k)).sum();
        let exact = if k % 2 == 0 {
            2.0 / f64::from(k + 1)
        } else {
            0.0
        };
        assert!((q - exact).abs() <= 1e-15, "degree {k}: {q} vs {exact}");
    }
}
