//! Structural properties of the adaptive solution for random valid parameters (wide ranges,
//! friction-dominated cases included): the solve succeeds, events are ordered and consistent,
//! energy never increases, and stick phases obey the friction law.

use oham_model::system::{can_hold, energy, holding_force};
use oham_model::{Case, Params};
use oham_reference::{Dop853, EventKind, Problem, Rk4};
use proptest::prelude::*;

fn case() -> impl Strategy<Value = Case> {
    (
        (
            0.0..3.0f64,
            0.2..40.0f64,
            0.0..2.0f64,
            0.0..2.0f64,
            -0.5..0.5f64,
        ),
        (-4.0..4.0f64, prop_oneof![Just(0.0), -3.0..3.0f64]),
    )
        .prop_map(|((c, mu, alpha, beta, f0), (a, v0))| {
            Case::new(Params::new(c, mu, alpha, beta, f0).unwrap(), a, v0).unwrap()
        })
}

/// Cases per property in the soak run (each solves an ODE to tight tolerance).
const SOAK_CASES: u32 = 20_000;

proptest! {
    #![proptest_config(oham_testkit::config(24, SOAK_CASES))]

    #[test]
    fn events_and_energy_are_consistent(case in case()) {
        let p = *case.params();
        let problem = Problem::new(case, 0.0, 15.0).unwrap();
        let sol = Dop853::new(1e-10, 1e-10).unwrap().solve(&problem).unwrap();
        let ev = sol.events();
        for w in ev.windows(2) {
            prop_assert!(w[0].t <= w[1].t, "event times out of order: {w:?}");
            // After a stick comes a slip, and a slip is always preceded by a stick.
            prop_assert_eq!(w[0].kind == EventKind::Stick, w[1].kind == EventKind::Slip);
        }
        if let Some(first) = ev.first() {
            prop_assert!(first.kind != EventKind::Slip);
        }
        let mut e_prev = energy(&p, &sol.state_at(0.0).unwrap());
        for e in ev {
            prop_assert_eq!(e.state.v, 0.0);
            let s = sol.state_at(e.t).unwrap();
            // The step into an event ends at v = 0 up to the tolerance (1e-10): in a creeping
            // regime (|v| ~ atol for a long time) the zero is only resolved that well.
            prop_assert!((s.x - e.state.x).abs() <= 1e-12 && s.v.abs() <= 1e-9, "{e:?} vs {s:?}");
            match e.kind {
                EventKind::Stick => prop_assert!(can_hold(&p, e.state.x, e.state.y)),
                EventKind::Reversal => prop_assert!(!can_hold(&p, e.state.x, e.state.y)),
                EventKind::Slip => {
                    let f = holding_force(&p, e.state.x, e.state.y);
                    prop_assert!((f.abs() - p.beta()).abs() <= 1e-9 * p.beta().max(1.0));
                }
            }
            // dE/dt = −β|v| − 2c y² ≤ 0.
            let en = energy(&p, &e.state);
            prop_assert!(en <= e_prev + 1e-8 * e_prev.abs().max(1.0), "energy rose: {e_prev} -> {en}");
            e_prev = en;
        }
        let end = sol.final_state();
        prop_assert!(end.x.is_finite() && end.v.is_finite() && end.y.is_finite());

        // Switch-aware RK4 (h = 2e-3) follows the same trajectory. (Event lists are not
        // compared: where the mass creeps at |v| ~ 1e-12 towards the edge of the stick band,
        // the zeros of v are below the tolerance and either solver may see a few more.)
        let rk = Rk4::new(2e-3).unwrap().switch_aware(true).solve(&problem).unwrap();
        for k in 0..=300 {
            let t = 0.05 * f64::from(k);
            let (a, b) = (rk.state_at(t).unwrap(), sol.state_at(t).unwrap());
            prop_assert!((a.x - b.x).abs() <= 1e-6, "t = {t}: RK4 x = {}, DOP853 x = {}", a.x, b.x);
        }
    }
}

/// The system is autonomous: the problem on [t0, t0 + 10] is the one on [0, 10] shifted.
/// Awkward end points (t0 = 0.1, h not dividing the interval) must still end exactly at t_end.
#[test]
fn shifted_intervals_and_ragged_last_steps() {
    let base = Problem::new(Case::PAPER, 0.0, 10.0).unwrap();
    let shifted = Problem::new(Case::PAPER, 0.1, 10.1).unwrap();
    let dop = Dop853::new(1e-12, 1e-12).unwrap();
    let (a, b) = (dop.solve(&base).unwrap(), dop.solve(&shifted).unwrap());
    assert_eq!(b.t0(), 0.1);
    assert_eq!(b.t_end(), 10.1);
    for k in 0..=100 {
        let s = 0.1 * f64::from(k);
        let (xa, xb) = (a.state_at(s).unwrap().x, b.state_at(0.1 + s).unwrap().x);
        assert!((xa - xb).abs() <= 1e-10, "s = {s}: {xa} vs {xb}");
    }
    assert!(b.state_at(10.1).is_ok());
    for (ea, eb) in a.events().iter().zip(b.events()) {
        assert!((ea.t + 0.1 - eb.t).abs() <= 1e-11);
    }
    // RK4 with a step that does not divide the interval: the last step is shorter.
    let ragged = Problem::new(Case::PAPER, 0.1, 0.7).unwrap();
    for aware in [false, true] {
        let sol = Rk4::new(0.007)
            .unwrap()
            .switch_aware(aware)
            .solve(&ragged)
            .unwrap();
        let bp = sol.breakpoints();
        assert_eq!(*bp.last().unwrap(), 0.7);
        assert!(bp.windows(2).all(|w| w[1] > w[0]));
    }
}
