//! DOP853 without dense output (`Dop853::dense_output(false)`) and a law without friction
//! (no retakes at the zeros of `v`).

use oham_model::{Case, Mode, Params};
use oham_reference::{Dop853, EventKind, Problem};
use std::f64::consts::PI;

fn cases() -> Vec<(&'static str, Case)> {
    let hb = Params::new(0.1, 2.0, 0.5, 0.2, 0.05)
        .unwrap()
        .with_herschel_bulkley(0.3, 2.0)
        .unwrap();
    vec![
        ("the paper's case", Case::PAPER),
        (
            "stick and slip",
            Case::new(Params::new(0.1, 2.0, 0.0, 0.3, 0.0).unwrap(), 2.0, 0.0).unwrap(),
        ),
        ("Herschel–Bulkley", Case::new(hb, 3.0, 0.5).unwrap()),
        (
            "no friction",
            Case::new(Params::new(0.2, 5.0, 1.0, 0.0, 0.1).unwrap(), 5.0, 0.1).unwrap(),
        ),
    ]
}

/// The stepping does not depend on the interpolant (each step starts from the last step's
/// end value), so without dense output the same steps are taken and the same events found;
/// only the 3 extra stages of the steps that cannot hold a zero of `v` are saved. The end
/// state agrees to the rounding of the 7th-order interpolant at θ = 1 (`y0 + (y1 − y0)`).
#[test]
fn without_dense_output_the_steps_and_events_are_the_same() {
    for (label, case) in cases() {
        for tol in [1e-6, 1e-9, 1e-12] {
            let problem = Problem::new(case, 0.0, 20.0).unwrap();
            let dense = Dop853::new(tol, tol).unwrap().solve(&problem).unwrap();
            let sparse = Dop853::new(tol, tol)
                .unwrap()
                .dense_output(false)
                .solve(&problem)
                .unwrap();
            let (a, b) = (dense.stats(), sparse.stats());
            assert_eq!(
                (a.accepted, a.rejected, a.event_restarts),
                (b.accepted, b.rejected, b.event_restarts),
                "{label} at {tol:e}"
            );
            assert!(
                b.rhs_evals < a.rhs_evals,
                "{label} at {tol:e}: {b:?} vs {a:?}"
            );
            assert_eq!(dense.events(), sparse.events(), "{label} at {tol:e}");
            assert_eq!(
                dense.breakpoints(),
                sparse.breakpoints(),
                "{label} at {tol:e}"
            );
            for t in dense.breakpoints() {
                let (p, q) = (dense.state_at(t).unwrap(), sparse.state_at(t).unwrap());
                for (u, w) in [(p.x, q.x), (p.v, q.v), (p.y, q.y)] {
                    assert!(
                        (u - w).abs() <= 4.0 * f64::EPSILON * u.abs().max(w.abs()).max(1.0),
                        "{label} at {tol:e}, t = {t}: {u} vs {w}"
                    );
                }
            }
        }
    }
}

/// Without friction the field is the same in both slip modes: no step is retaken, and the
/// reversals of `x = a cos t` (`c = 0`: the memory does not act) are located on the
/// interpolant at `t = kπ`, to its accuracy at rtol = atol = 1e-12 (the linear tests measure
/// `|δv| ≤ 1e-10` between step ends; `|v'| = a` at a reversal, so `|δt| ≤ 1e-10 / a`).
#[test]
fn a_law_without_friction_is_not_retaken_at_its_reversals() {
    let a = 2.0;
    let params = Params::new(0.0, 1.0, 0.0, 0.0, 0.0).unwrap();
    let t_end = 20.0;
    let problem = Problem::new(Case::new(params, a, 0.0).unwrap(), 0.0, t_end).unwrap();
    for dense in [true, false] {
        let sol = Dop853::new(1e-12, 1e-12)
            .unwrap()
            .dense_output(dense)
            .solve(&problem)
            .unwrap();
        assert_eq!(sol.stats().event_restarts, 0);
        let events = sol.events();
        assert_eq!(events.len(), (t_end / PI).floor() as usize, "{events:?}");
        for (k, e) in events.iter().enumerate() {
            assert_eq!(e.kind, EventKind::Reversal);
            assert!(
                (e.t - (k + 1) as f64 * PI).abs() <= 1e-10 / a,
                "reversal {k} at {}",
                e.t
            );
            assert_eq!(e.state.v, 0.0);
        }
        // The slip direction follows the sign of v = −a sin t.
        for k in 0..6 {
            let t = (k as f64 + 0.5) * PI;
            let want = if k % 2 == 0 {
                Mode::SlipNegative
            } else {
                Mode::SlipPositive
            };
            assert_eq!(sol.mode_at(t).unwrap(), want, "t = {t}");
        }
    }
}
