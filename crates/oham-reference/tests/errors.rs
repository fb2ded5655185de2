//! Every bad input is an `Err` naming the culprit, never a panic.

use oham_model::{Case, Params, State};
use oham_reference::{Dop853, Problem, ReferenceError, Rk4};

fn problem() -> Problem {
    Problem::new(Case::PAPER, 0.0, 10.0).unwrap()
}

#[test]
fn empty_or_reversed_interval() {
    for (t0, t_end) in [(1.0, 1.0), (2.0, 1.0)] {
        assert_eq!(
            Problem::new(Case::PAPER, t0, t_end),
            Err(ReferenceError::EmptyInterval { t0, t_end })
        );
    }
}

#[test]
fn non_finite_times_and_states() {
    assert!(matches!(
        Problem::new(Case::PAPER, f64::NAN, 1.0),
        Err(ReferenceError::NotFinite { field: "t0", .. })
    ));
    assert_eq!(
        Problem::new(Case::PAPER, 0.0, f64::INFINITY),
        Err(ReferenceError::NotFinite {
            field: "t_end",
            value: f64::INFINITY
        })
    );
    let p = *Case::PAPER.params();
    assert!(matches!(
        Problem::from_state(p, State::new(0.0, 0.0, f64::NAN), 0.0, 1.0),
        Err(ReferenceError::NotFinite { field: "y0", .. })
    ));
    assert!(matches!(
        Problem::from_state(p, State::new(0.0, f64::NEG_INFINITY, 0.0), 0.0, 1.0),
        Err(ReferenceError::NotFinite { field: "v0", .. })
    ));
}

#[test]
fn bad_tolerances() {
    for (rtol, atol, field, value) in [
        (0.0, 1e-6, "rtol", 0.0),
        (-1e-6, 1e-6, "rtol", -1e-6),
        (1e-6, 0.0, "atol", 0.0),
        (1e-6, -3.0, "atol", -3.0),
    ] {
        assert_eq!(
            Dop853::new(rtol, atol),
            Err(ReferenceError::NonPositiveTolerance { field, value })
        );
    }
    assert!(matches!(
        Dop853::new(f64::NAN, 1e-6),
        Err(ReferenceError::NotFinite { field: "rtol", .. })
    ));
}

#[test]
fn bad_step_sizes() {
    for h in [0.0, -0.1] {
        assert_eq!(
            Rk4::new(h),
            Err(ReferenceError::NonPositiveStep {
                field: "h",
                value: h
            })
        );
        assert_eq!(
            Dop853::new(1e-6, 1e-6).unwrap().h0(h),
            Err(ReferenceError::NonPositiveStep {
                field: "h0",
                value: h
            })
        );
    }
    assert!(matches!(
        Rk4::new(f64::INFINITY),
        Err(ReferenceError::NotFinite { field: "h", .. })
    ));
}

#[test]
fn max_steps_exceeded_reports_progress() {
    let err = Dop853::new(1e-12, 1e-12)
        .unwrap()
        .max_steps(50)
        .solve(&problem())
        .unwrap_err();
    match err {
        ReferenceError::MaxStepsExceeded { steps, t_reached } => {
            assert!(steps <= 50);
            assert!(
                t_reached > 0.0 && t_reached < 10.0,
                "t_reached = {t_reached}"
            );
        }
        other => panic!("expected MaxStepsExceeded, got {other:?}"),
    }
    for aware in [false, true] {
        let err = Rk4::new(1e-3)
            .unwrap()
            .switch_aware(aware)
            .max_steps(100)
            .solve(&problem())
            .unwrap_err();
        assert!(
            matches!(err, ReferenceError::MaxStepsExceeded { t_reached, .. } if t_reached < 0.2),
            "{err:?}"
        );
    }
}

#[test]
fn state_at_out_of_range() {
    let sol = Dop853::new(1e-8, 1e-8).unwrap().solve(&problem()).unwrap();
    for t in [-1e-9, 10.000001, f64::NAN] {
        assert!(matches!(
            sol.state_at(t),
            Err(ReferenceError::OutOfRange { t0, t_end, .. }) if t0 == 0.0 && t_end == 10.0
        ));
    }
    assert!(sol.state_at(0.0).is_ok() && sol.state_at(10.0).is_ok());
}

#[test]
fn blow_up_is_an_error() {
    // A softening spring (α < 0) from a large amplitude escapes to infinity in finite time.
    let params = Params::new(0.0, 1.0, -1.0, 0.0, 0.0).unwrap();
    let problem = Problem::new(Case::new(params, 3.0, 0.0).unwrap(), 0.0, 10.0).unwrap();
    let err = Dop853::new(1e-10, 1e-10)
        .unwrap()
        .solve(&problem)
        .unwrap_err();
    assert!(
        matches!(
            err,
            ReferenceError::StepSizeTooSmall { .. }
                | ReferenceError::Diverged { .. }
                | ReferenceError::MaxStepsExceeded { .. }
        ),
        "{err:?}"
    );
    assert!(Rk4::new(0.01).unwrap().solve(&problem).is_err());
}

#[test]
fn errors_display_the_values() {
    let msg = Dop853::new(-2.0, 1.0).unwrap_err().to_string();
    assert!(msg.contains("rtol") && msg.contains("-2"), "{msg}");
}

#[test]
fn event_kinds_display_as_documented() {
    use oham_reference::EventKind;
    let shown: Vec<String> = [EventKind::Reversal, EventKind::Stick, EventKind::Slip]
        .iter()
        .map(ToString::to_string)
        .collect();
    assert_eq!(shown, ["reversal", "stick", "slip"]);
}
