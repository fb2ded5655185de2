//! Refined mode on a conservative law: one period fitted, the period from the closed form,
//! the solution repeated — against the DOP853 reference over hundreds of periods.

use oham_ansatz::{Ansatz, AnsatzBuilder};
use oham_model::system::{PeriodMethod, complete_elliptic_k};
use oham_model::{Candidate, Case, EventKind, Params, State};
use oham_optim::{RefineSettings, refine_from};
use oham_reference::{Dop853, Problem, uniform_grid};
use std::sync::Arc;

/// The tool's default family (`oham::config::AnsatzChoice::recommended`): `s^n e^{−λs}
/// {cos, sin}(hωs)`, `n ≤ 2`, `h = 1, 2, 3`.
fn grid(mu: f64) -> Arc<dyn Ansatz> {
    Arc::new(
        AnsatzBuilder::new(mu)
            .grid(2, &[1.0], &[1, 2, 3])
            .build()
            .unwrap(),
    )
}

/// The free Duffing oscillator `x'' + x + x³ = 0` from `x = 5`, `v = v0`, on `[0, 500]`.
fn duffing_on_500(v0: f64) {
    let p = Params::new(0.0, 1.0, 1.0, 0.0, 0.0).unwrap();
    let case = Case::new(p, 5.0, v0).unwrap();
    let t1 = 500.0;
    let settings = RefineSettings {
        // The tool's default tolerance (`oham::config::DEFAULT_TOL`).
        tol_per_length: 1e-11,
        ..RefineSettings::default()
    };
    let sol = refine_from(
        &p,
        0.0,
        State::new(5.0, v0, 0.0),
        t1,
        grid(p.mu()),
        &settings,
    )
    .unwrap();
    let per = *sol.period().expect("a conservative motion is periodic");
    assert_eq!(per.method, PeriodMethod::ClosedForm);
    assert_eq!(sol.interval(), (0.0, t1));
    let (a, b) = sol.fitted_interval();
    assert_eq!(a, 0.0);
    assert!((b - per.period).abs() <= 1e-12 * per.period);
    if v0 == 0.0 {
        // From rest at A = 5: a = 5, m = 25/52, T = 4K(m)/√26.
        let closed = 4.0 * complete_elliptic_k(25.0 / 52.0).unwrap() / 26.0_f64.sqrt();
        assert!((per.period - closed).abs() <= 4.0 * f64::EPSILON * closed);
    }
    // Evaluation repeats the one period.
    for t in [0.3, 0.9, 1.2] {
        let (j0, j) = (sol.jet(t), sol.jet(t + 100.0 * per.period));
        assert!((j0.x - j.x).abs() <= 1e-9 && (j0.dx - j.dx).abs() <= 1e-8);
    }
    // Against the reference at a tolerance tight enough for 350 periods (at the tool's 1e-12
    // the reference itself drifts by about 3e-7 over [0, 500]), on a grid far finer than a
    // period (140 points each).
    let r = Dop853::new(1e-14, 1e-14)
        .unwrap()
        .solve(&Problem::new(case, 0.0, t1).unwrap())
        .unwrap();
    let mut worst = 0.0f64;
    for t in uniform_grid(0.0, t1, 50_000) {
        worst = worst.max((sol.jet(t).x - r.state_at(t).unwrap().x).abs());
    }
    assert!(worst <= 1e-6, "v0 = {v0}: max error {worst:e} on [0, 500]");
    // The reversals repeat every T: as many as the reference has on [0, 500].
    let rev = |ev: &[oham_model::Event]| {
        ev.iter()
            .filter(|e| e.kind == EventKind::Reversal && e.t > 0.0)
            .count()
    };
    let (n_fit, n_ref) = (rev(sol.events()), rev(r.events()));
    assert!(n_fit.abs_diff(n_ref) <= 1, "{n_fit} vs {n_ref} reversals");
}

#[test]
fn duffing_from_rest_over_500() {
    duffing_on_500(0.0);
}

#[test]
fn duffing_paper_velocity_over_500() {
    duffing_on_500(0.1);
}

#[test]
fn periodic_off_and_dissipative_laws_refine_the_whole_interval() {
    let p = Params::new(0.0, 1.0, 1.0, 0.0, 0.0).unwrap();
    let settings = RefineSettings {
        tol_per_length: 1e-9,
        periodic: false,
        ..RefineSettings::default()
    };
    let sol = refine_from(
        &p,
        0.0,
        State::new(1.0, 0.0, 0.0),
        3.0,
        grid(1.0),
        &settings,
    )
    .unwrap();
    assert!(sol.period().is_none());
    assert_eq!(sol.fitted_interval(), (0.0, 3.0));
    // The paper's damped law is not periodic; a short interval (under one period) neither.
    let paper = Case::PAPER;
    let s = refine_from(
        paper.params(),
        0.0,
        State::new(paper.a(), paper.v0(), 0.0),
        0.5,
        grid(paper.params().mu()),
        &RefineSettings::default(),
    )
    .unwrap();
    assert!(s.period().is_none());
    let short = refine_from(
        &p,
        0.0,
        State::new(1.0, 0.0, 0.0),
        1.0,
        grid(1.0),
        &RefineSettings::default(),
    )
    .unwrap();
    assert!(short.period().is_none());
}
