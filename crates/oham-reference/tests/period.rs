//! The period of the free conservative motion (`oham_model::system::period`: the cubic
//! spring's closed form, or the quadrature) against the reference's own velocity zeros.
//!
//! With `c = β = f0 = 0` every velocity zero of the DOP853 solution is a reversal event
//! located on the dense output (to rounding), and the turning points repeat every period:
//! `t_{k+2} − t_k = T`. The event times carry the solver's global error, a phase drift that
//! grows with the number of steps, each step's local error controlled to `rtol` relative to
//! the state: the time error it produces is at most `rtol·|x|/|v|` per step at worst, below
//! `rtol` per step where the motion is fast; at a turning point the velocity vanishes but the
//! event time is a zero of `v`, whose rate `|x''|` is largest there. So the difference of two
//! event times two reversals apart is within `steps × rtol × (1 + T)` of `T`, the bound
//! tested (with the solver's own step count between them).

use oham_model::system::{PeriodMethod, period, period_quadrature};
use oham_model::{Case, EventKind, Params};
use oham_reference::{Dop853, Problem};

fn check(alpha: f64, a: f64, v0: f64) {
    let p = Params::new(0.0, 1.0, alpha, 0.0, 0.0).unwrap();
    let t = period(&p, a, v0).unwrap();
    assert_eq!(t.method, PeriodMethod::ClosedForm);
    let q = period_quadrature(&p, a, v0).unwrap();
    assert!((q.period - t.period).abs() <= 1e-12 * t.period);
    let rtol = 1e-12;
    let periods = 20.0;
    let problem = Problem::new(Case::new(p, a, v0).unwrap(), 0.0, periods * t.period).unwrap();
    let sol = Dop853::new(rtol, rtol).unwrap().solve(&problem).unwrap();
    let rev: Vec<f64> = sol
        .events()
        .iter()
        .filter(|e| e.kind == EventKind::Reversal)
        .map(|e| e.t)
        .collect();
    assert!(
        rev.len() >= 2 * periods as usize - 1,
        "{} reversals",
        rev.len()
    );
    let steps_per_period = sol.stats().accepted as f64 / periods;
    let bound = steps_per_period * rtol * (1.0 + t.period);
    let mut worst = 0.0f64;
    for w in rev.windows(3) {
        worst = worst.max((w[2] - w[0] - t.period).abs());
    }
    assert!(
        worst <= bound,
        "alpha {alpha}, A {a}, v0 {v0}: period {} off by {worst:e} > {bound:e}",
        t.period
    );
    // The reversals sit at the turning points.
    let (lo, hi) = t.turning_points;
    for e in sol.events() {
        let x = e.state.x;
        assert!(
            (x - lo).abs().min((x - hi).abs()) <= 1e-9 * hi.abs(),
            "{x} not at {lo} or {hi}"
        );
    }
}

#[test]
fn period_matches_the_reference_reversals() {
    check(1.0, 5.0, 0.0);
    check(1.0, 5.0, 0.1);
    check(0.3, 2.0, -1.0);
    check(0.0, 1.0, 0.5);
    check(-0.5, 0.8, 0.2);
}
