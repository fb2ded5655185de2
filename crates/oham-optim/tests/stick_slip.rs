//! OHAM through stick and slip: the refined driver on dampers that stop, hold and break away,
//! measured against exact solutions and the DOP853 reference.

use oham_ansatz::{Ansatz, Eq40};
use oham_model::{Case, EventKind, Params, State};
use oham_optim::*;
use oham_reference::{Dop853, Problem};
use proptest::prelude::*;
use std::ops::ControlFlow;
use std::sync::Arc;

mod common;

fn case(c: f64, mu: f64, alpha: f64, beta: f64, f0: f64, a: f64, v0: f64) -> Case {
    Case::new(Params::new(c, mu, alpha, beta, f0).unwrap(), a, v0).unwrap()
}

fn eq40(case: &Case) -> Arc<dyn Ansatz> {
    Arc::new(Eq40::new(case.params().mu()).unwrap())
}

fn reference(case: &Case, t1: f64) -> oham_reference::Solution {
    Dop853::new(1e-12, 1e-12)
        .unwrap()
        .solve(&Problem::new(*case, 0.0, t1).unwrap())
        .unwrap()
}

/// `refine_observed` on `[0, t1]` from the case's initial conditions (memory 0).
fn refine_case(
    case: &Case,
    t1: f64,
    settings: &RefineSettings,
    observer: &mut dyn FnMut(&RefineProgress) -> ControlFlow<()>,
) -> RefineOutcome {
    let state = State::new(case.a(), case.v0(), 0.0);
    refine_observed(
        case.params(),
        0.0,
        state,
        t1,
        eq40(case),
        settings,
        observer,
    )
}

/// max |x̄ − x| on `n + 1` points of [a, b].
fn max_error(sol: &PiecewiseSolution, exact: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    oham_reference::Score::of_pairs(
        oham_reference::uniform_grid(a, b, n)
            .into_iter()
            .map(|t| (sol.eval(t).unwrap().x, exact(t))),
    )
    .max_abs
}

/// The Coulomb oscillator x'' + x + 0.3 sgn(x') = 0, x(0) = 1, x'(0) = 0, exactly: slides
/// left on x = 0.3 + 0.7 cos t to x(π) = −0.4, right on x = −0.3 + 0.1 cos t to x(2π) = −0.2,
/// where |x| ≤ 0.3: it sticks for good.
fn coulomb_exact(t: f64) -> f64 {
    use std::f64::consts::PI;
    if t <= PI {
        0.3 + 0.7 * t.cos()
    } else if t <= 2.0 * PI {
        -0.3 + 0.1 * t.cos()
    } else {
        -0.2
    }
}

#[test]
fn coulomb_oscillator_reverses_at_pi_and_sticks_at_two_pi() {
    use std::f64::consts::PI;
    let case = case(0.0, 1.0, 0.0, 0.3, 0.0, 1.0, 0.0);
    let sol = refine(&case, 0.0, 10.0, eq40(&case), &RefineSettings::default()).unwrap();
    let ev = sol.events();
    let kinds: Vec<EventKind> = ev.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [EventKind::Reversal, EventKind::Stick], "{ev:?}");
    assert!((ev[0].t - PI).abs() <= 1e-4, "reversal at {}", ev[0].t);
    assert!((ev[1].t - 2.0 * PI).abs() <= 1e-4, "stick at {}", ev[1].t);
    assert!(
        (ev[1].state.x + 0.2).abs() <= 1e-4,
        "rest at {}",
        ev[1].state.x
    );
    let err = max_error(&sol, coulomb_exact, 0.0, 10.0, 4000);
    assert!(err <= 1e-4, "max error {err}");
    // the stuck piece is exact: x constant, J = 0
    let last = *sol.pieces().last().unwrap();
    assert!(matches!(last, Piece::Stuck(_)));
    assert_eq!(last.cost(), 0.0);
    assert_eq!(sol.eval(9.0).unwrap().x, sol.eval(10.0).unwrap().x);
}

#[test]
fn coulomb_error_shrinks_with_the_tolerance() {
    let case = case(0.0, 1.0, 0.0, 0.3, 0.0, 1.0, 0.0);
    let mut errs = Vec::new();
    for tol in [1e-4, 1e-7] {
        let s = RefineSettings {
            tol_per_length: tol,
            ..RefineSettings::default()
        };
        let sol = refine(&case, 0.0, 10.0, eq40(&case), &s).unwrap();
        errs.push(max_error(&sol, coulomb_exact, 0.0, 10.0, 4000));
    }
    // Non-increasing (on this case both tolerances already give fits at the rounding level of
    // the ansatz, so the trend is flat).
    assert!(errs[1] <= errs[0] && errs[1] <= 1e-4, "{errs:?}");
}

/// The issue-9 case with four stick–slip cycles. At the default tolerance (1e-5) the stick
/// times drift (the deceleration into a stick is slow, `|β − F| ≈ 0.01`, so a velocity error
/// δv moves the stop by δv/0.01); at 1e-8 they follow the reference. Known defect, left open:
/// after a slip the velocity stays below the fits' resolution for a while and the driver
/// makes many tiny segments, so on [0, 20] the 400-piece budget runs out near t = 19; the test
/// covers three cycles.
/// The holding force `x + αx³ + f0 + 2cy` of the model.
fn holding(p: &Params, x: f64, y: f64) -> f64 {
    x + p.alpha() * x * x * x + p.f0() + 2.0 * p.c() * y
}

/// The stick–slip case on [0, 20]: two reversals, then four stick–slip cycles whose
/// sticks come ever closer to the edge of the yield band (`|F| − β` = −1.3e-2, −2.6e-3,
/// −5.4e-4, −1.1e-4 in the reference), so the mass stops with an ever smaller deceleration.
///
/// A stop's time is conditioned by that deceleration: to first order the approximation stops
/// `δt ≈ δv / |x''(t⁻)|` away, `δv` its velocity error on the approach. So reversals and sticks
/// must agree within 1e-4 or within twice that first-order estimate (the factor 2 covers the
/// second-order term while `δt·|x'''|` is small against `|x''|`), with `δv` measured on the half
/// unit of time before the reference's event. A slip follows from its stick by the closed form
/// `slip_time`, so its error is the stick state's error carried through that formula: within
/// 1e-3, or within twice `|δt_stick| + |∂t_slip/∂x_s||δx_s| + |∂t_slip/∂y_s||δy_s|` (partials by
/// central differences of the same formula at the reference's stick).
#[test]
fn stick_slip_case_follows_the_reference_through_its_stick_slip_cycles() {
    let case = case(0.95, 1.05, 0.25, 0.23, 0.0, 1.66, 0.0);
    let p = *case.params();
    let t1 = 20.0;
    let r = reference(&case, t1);
    let s = RefineSettings {
        tol_per_length: 1e-9,
        ..RefineSettings::default()
    };
    let sol = refine(&case, 0.0, t1, eq40(&case), &s).unwrap();
    let after_start = |ev: &[oham_model::Event]| -> Vec<oham_model::Event> {
        ev.iter().filter(|e| e.t > 0.0).copied().collect()
    };
    let (ae, re) = (after_start(sol.events()), after_start(r.events()));
    assert_eq!(
        ae.iter().map(|e| e.kind).collect::<Vec<_>>(),
        re.iter().map(|e| e.kind).collect::<Vec<_>>(),
        "approximation {ae:?}\nreference {re:?}"
    );
    let mut last_stick: Option<(f64, &oham_model::Event, &oham_model::Event)> = None;
    for (a, b) in ae.iter().zip(&re) {
        let dt = (a.t - b.t).abs();
        match a.kind {
            EventKind::Reversal | EventKind::Stick => {
                let sb = r.state_at(b.t - 1e-6).unwrap();
                let decel = (holding(&p, sb.x, sb.y) + p.beta() * sb.v.signum()).abs();
                let dv = (0..=200)
                    .map(|i| {
                        let t = (b.t - 0.5 + 0.0025 * f64::from(i)).max(0.0);
                        (sol.eval(t).unwrap().dx - r.state_at(t).unwrap().v).abs()
                    })
                    .fold(0.0, f64::max);
                let bound = 1e-4_f64.max(2.0 * dv / decel);
                assert!(
                    dt <= bound,
                    "{:?} at {} vs reference {}: |δt| = {dt:.2e} > {bound:.2e} (δv {dv:.2e}, |x''| {decel:.2e})",
                    a.kind,
                    a.t,
                    b.t
                );
                if a.kind == EventKind::Stick {
                    last_stick = Some((dt, a, b));
                }
            }
            EventKind::Slip => {
                let (dt_stick, sa, sb) = last_stick.take().expect("a slip follows a stick");
                let ts = |x: f64, y: f64| slip_time_of(&p, sb.t, x, y);
                let (x, y) = (sb.state.x, sb.state.y);
                let (hx, hy) = (1e-7 * x.abs().max(1.0), 1e-7 * y.abs().max(1e-3));
                let dtdx = (ts(x + hx, y) - ts(x - hx, y)) / (2.0 * hx);
                let dtdy = (ts(x, y + hy) - ts(x, y - hy)) / (2.0 * hy);
                let carried = dt_stick
                    + dtdx.abs() * (sa.state.x - x).abs()
                    + dtdy.abs() * (sa.state.y - y).abs();
                let bound = 1e-3_f64.max(2.0 * carried);
                assert!(
                    dt <= bound,
                    "slip at {} vs reference {}: |δt| = {dt:.2e} > {bound:.2e}",
                    a.t,
                    b.t
                );
            }
        }
    }
    let err = max_error(&sol, |t| r.state_at(t).unwrap().x, 0.0, t1, 4000);
    assert!(err <= 1e-4, "max error {err}");
}

/// The slip time of a stick at `(x_s, y_s)` that starts at `t_s` (the model's closed form).
fn slip_time_of(p: &Params, t_s: f64, x: f64, y: f64) -> f64 {
    oham_model::system::slip_time(p, t_s, x, y, 0.0).map_or(f64::INFINITY, |(t, _)| t)
}

#[test]
fn start_at_rest_inside_the_yield_band_stays_stuck() {
    // F = 0.05 + 0.05³ + 0.02 = 0.070125 ≤ β = 0.1
    let case = case(0.1, 20.0, 1.0, 0.1, 0.02, 0.05, 0.0);
    let sol = refine(&case, 0.0, 10.0, eq40(&case), &RefineSettings::default()).unwrap();
    assert_eq!(sol.pieces().len(), 1);
    assert_eq!(sol.total_cost(), 0.0);
    assert_eq!(sol.segments().len(), 0);
    assert_eq!(sol.events().len(), 1);
    assert_eq!(sol.events()[0].kind, EventKind::Stick);
    for t in [0.0, 3.0, 10.0] {
        let j = sol.eval(t).unwrap();
        assert_eq!((j.x, j.dx), (0.05, 0.0));
    }
}

#[test]
fn start_at_rest_outside_the_yield_band_slides_towards_the_force() {
    let case = case(0.1, 20.0, 1.0, 0.1, 0.1, 2.0, 0.0);
    let r = reference(&case, 10.0);
    let sol = refine(&case, 0.0, 10.0, eq40(&case), &RefineSettings::default()).unwrap();
    assert!(sol.eval(0.1).unwrap().dx < 0.0);
    let err = max_error(&sol, |t| r.state_at(t).unwrap().x, 0.0, 10.0, 4000);
    assert!(err <= 1e-3, "max error {err}");
}

#[test]
fn negative_amplitude_follows_the_reference() {
    let case = case(0.1, 20.0, 1.0, 0.1, 0.1, -5.0, 0.1);
    let r = reference(&case, 10.0);
    let sol = refine(&case, 0.0, 10.0, eq40(&case), &RefineSettings::default()).unwrap();
    let err = max_error(&sol, |t| r.state_at(t).unwrap().x, 0.0, 10.0, 4000);
    assert!(err <= 1e-3, "max error {err}");
}

#[test]
fn refine_from_a_state_continues_with_its_memory() {
    let case = case(0.1, 20.0, 1.0, 0.1, 0.1, 5.0, 0.1);
    let r = reference(&case, 6.0);
    let s = r.state_at(3.0).unwrap();
    let state = State::new(s.x, s.v, s.y);
    let sol = refine_from(
        case.params(),
        3.0,
        state,
        6.0,
        eq40(&case),
        &RefineSettings::default(),
    )
    .unwrap();
    assert_eq!(sol.interval(), (3.0, 6.0));
    let err = max_error(&sol, |t| r.state_at(t).unwrap().x, 3.0, 6.0, 2000);
    assert!(err <= 1e-3, "max error {err}");
}

#[test]
fn an_unreachable_tolerance_fails_fast_with_the_interval_and_keeps_the_partial_solution() {
    let case = Case::PAPER;
    let s = RefineSettings {
        tol_per_length: 1e-300,
        min_length: 0.1,
        ..RefineSettings::default()
    };
    let out = refine_case(&case, 10.0, &s, &mut |_| ControlFlow::Continue(()));
    match out.error {
        Some(OptimError::ToleranceNotMet {
            t_a,
            t_b,
            cost_per_length,
            tol,
        }) => {
            assert_eq!(t_a, 0.0);
            assert!(t_b > t_a && cost_per_length > tol);
        }
        other => panic!("{other:?}"),
    }
    assert!(out.solution.is_none());
}

#[test]
fn the_observer_sees_progress_and_can_stop() {
    let case = Case::PAPER;
    let mut seen = Vec::new();
    let out = refine_case(&case, 10.0, &RefineSettings::default(), &mut |p| {
        seen.push(p.t);
        if p.pieces >= 3 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    assert_eq!(seen.len(), 3);
    assert!(seen.windows(2).all(|w| w[0] < w[1]));
    assert!(matches!(out.error, Some(OptimError::Cancelled { t_reached }) if t_reached == seen[2]));
    let sol = out.solution.unwrap();
    assert_eq!(sol.pieces().len(), 3);
    assert_eq!(sol.interval().1, seen[2]);
}

#[test]
fn a_plan_across_a_stick_is_cut_at_the_approximations_stick() {
    let case = case(0.0, 1.0, 0.0, 0.3, 0.0, 1.0, 0.0);
    let bps: Vec<f64> = (0..=20).map(|i| 0.5 * i as f64).collect();
    let sol = fit_breakpoints(&case, &bps, eq40(&case), &FitSettings::default()).unwrap();
    let stick: Vec<_> = sol
        .events()
        .iter()
        .filter(|e| e.kind == EventKind::Stick)
        .collect();
    assert_eq!(stick.len(), 1, "{:?}", sol.events());
    // Fixed breakpoints straddle the reversal at π, so the fits (and the stop) are coarser
    // than in refined mode; the structure is what this test checks.
    assert!(
        (stick[0].t - 2.0 * std::f64::consts::PI).abs() <= 0.2,
        "{:?}",
        stick[0]
    );
    assert!(matches!(sol.pieces().last().unwrap(), Piece::Stuck(_)));
    // every given breakpoint before the stick is still a breakpoint
    let b = sol.breakpoints();
    for t in bps.iter().filter(|&&t| t < stick[0].t) {
        assert!(b.contains(t), "{t} missing from {b:?}");
    }
}

/// Documented ranges of the robustness sweep, with T = 5 (the gate keeps this cheap).
fn random_case() -> impl Strategy<Value = Case> {
    (
        0.0..2.0f64,
        0.5..50.0f64,
        0.0..5.0f64,
        0.0..0.5f64,
        -0.2..0.2f64,
        0.5..5.0f64,
        prop::bool::ANY,
        -2.0..2.0f64,
    )
        .prop_map(|(c, mu, al, b, f0, a, neg, v0)| {
            case(c, mu, al, b, f0, if neg { -a } else { a }, v0)
        })
}

proptest! {
    #![proptest_config(oham_testkit::config(3, 100))]

    /// refine either meets its tolerance on every segment or returns a typed error, within its
    /// budgets, and never panics.
    #[test]
    fn refine_meets_its_tolerance_or_says_why(case in random_case()) {
        let s = RefineSettings { max_fits: 300, ..RefineSettings::default() };
        let out = refine_case(&case, 5.0, &s, &mut |_| ControlFlow::Continue(()));
        if let Some(sol) = &out.solution {
            prop_assert!(sol.fits() <= s.max_fits);
            prop_assert!(sol.pieces().len() <= s.max_segments);
            for seg in sol.segments() {
                let (a, b) = seg.interval();
                prop_assert!(seg.cost() / (b - a) <= s.tol_per_length, "{seg:?}");
            }
        }
        match out.error {
            None => prop_assert_eq!(out.solution.unwrap().interval(), (0.0, 5.0)),
            Some(OptimError::ToleranceNotMet { .. } | OptimError::BudgetExhausted { .. }) => {}
            Some(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }
}

/// An overdamped creep along the edge of the yield band (case 7 of the robustness sweep, seed
/// 1): the net force nearly balances friction, the velocity decays towards 0 without reaching
/// it on [0, 20], and the reference has no event. A fit whose `x̄'` dips through 0 there (where
/// the net force pushes on, so not a reversal) used to hand the next segment a wrong-way
/// velocity no fit could follow (`ToleranceNotMet` at t = 18.56); the driver now ends such a fit
/// at the touch and slides on from rest.
#[test]
fn a_creep_at_the_edge_of_the_yield_band_touches_rest_without_events() {
    let case = case(
        1.8439393909139963,
        8.7797535983313,
        3.399226949069669,
        0.16757315508196485,
        -0.10929225724364047,
        -1.021925517151032,
        0.2621933104791623,
    );
    let t1 = 20.0;
    let r = reference(&case, t1);
    assert!(r.events().iter().all(|e| e.t == 0.0), "{:?}", r.events());
    let sol = refine(&case, 0.0, t1, eq40(&case), &RefineSettings::default()).unwrap();
    assert!(sol.events().is_empty(), "{:?}", sol.events());
    let err = max_error(&sol, |t| r.state_at(t).unwrap().x, 0.0, t1, 4000);
    assert!(err <= 1e-3, "max error {err}");
}

/// A law of the test's own type (`common::Saturating`, not `Params`) through the refined
/// driver, against DOP853 with the same law: the driver's stick test, slip time, residual and
/// Jacobian all come from the trait.
#[test]
fn a_users_own_law_is_followed_through_stick_and_slip() {
    let law = common::Saturating::EXAMPLE;
    let (t1, state) = (12.0, State::new(1.5, 0.0, 0.0));
    let settings = RefineSettings {
        tol_per_length: 1e-10,
        ..RefineSettings::default()
    };
    let ansatz: Arc<dyn Ansatz> = Arc::new(
        oham_ansatz::AnsatzBuilder::new(law.mu)
            .grid(2, &[1.0], &[1, 2, 3])
            .build()
            .unwrap(),
    );
    let sol = refine_from(&law, 0.0, state, t1, Arc::clone(&ansatz), &settings).unwrap();
    // The reference's own problem only carries the initial state and the interval.
    let problem = Problem::new(
        Case::new(*Case::PAPER.params(), state.x, state.v).unwrap(),
        0.0,
        t1,
    )
    .unwrap();
    let reference = Dop853::new(1e-12, 1e-12)
        .unwrap()
        .solve_with_law(&problem, &law)
        .unwrap();
    let kinds = |ev: &[oham_model::Event]| ev.iter().map(|e| e.kind).collect::<Vec<_>>();
    assert_eq!(kinds(sol.events()), kinds(reference.events()));
    assert!(kinds(sol.events()).contains(&EventKind::Stick));
    let err = max_error(&sol, |t| reference.state_at(t).unwrap().x, 0.0, t1, 4000);
    let est = defect_error_estimate(&sol, &law, 400).unwrap();
    let est_max = est.e.iter().fold(0.0f64, |a, e| a.max(e.abs()));
    // The defect estimate is the linearised error; over the convergence study's runs it was
    // never below 0.86 × the true error (`docs/convergence.md`), so twice it bounds the error.
    assert!(
        err <= 2.0 * est_max && err <= 1e-4,
        "max error {err:e}, estimate {est_max:e}"
    );
    for (a, b) in sol.events().iter().zip(reference.events()) {
        assert!((a.t - b.t).abs() <= 1e-4, "{a:?} vs {b:?}");
    }
    // The same law behind `&dyn DamperLaw` and `Arc<dyn DamperLaw>` is the same computation.
    let dynamic: &dyn oham_model::DamperLaw = &law;
    let via_dyn = refine_from(&dynamic, 0.0, state, t1, Arc::clone(&ansatz), &settings).unwrap();
    let shared: Arc<dyn oham_model::DamperLaw> = Arc::new(law);
    let via_arc = refine_from(&shared, 0.0, state, t1, ansatz, &settings).unwrap();
    for other in [&via_dyn, &via_arc] {
        assert_eq!(other.pieces().len(), sol.pieces().len());
        for i in 0..=200 {
            let t = t1 * i as f64 / 200.0;
            assert_eq!(other.eval(t).unwrap(), sol.eval(t).unwrap());
        }
    }
}
