//! The Coulomb oscillator (c = 0, α = 0, f0 = 0): `x'' + x + β sgn x' = 0` has an exact
//! piecewise solution. In each slip phase with direction `s` the motion is a cosine about
//! the centre `−βs`; every half period (π) the velocity vanishes, the amplitude about the
//! origin falls by `2β`, and the mass sticks for good at the first rest point with `|x| ≤ β`.

use std::f64::consts::PI;

use oham_model::{Case, Params};
use oham_reference::{Dop853, EventKind, Problem};

/// The exact solution: event times and kinds, the rest position, and a closure for x(t).
struct Exact {
    events: Vec<(f64, EventKind, f64)>,
    rest: f64,
    /// Phases `(t_start, centre, amplitude part (x − centre) at t_start, v at t_start)`.
    phases: Vec<(f64, f64, f64, f64)>,
}

impl Exact {
    fn new(beta: f64, a: f64, v0: f64) -> Self {
        let mut events = Vec::new();
        let mut phases = Vec::new();
        // Direction of the first phase: sgn v0, or −sgn(F) = −sgn(A) from rest.
        let s0 = if v0 != 0.0 {
            v0.signum()
        } else if a.abs() <= beta {
            events.push((0.0, EventKind::Stick, a));
            return Self {
                events,
                rest: a,
                phases,
            };
        } else {
            -a.signum()
        };
        let c0 = -beta * s0;
        // x − c0 = (A − c0) cos t + v0 sin t = R cos(t − φ); v = 0 first at t = φ (mod π) > 0.
        let r = (a - c0).hypot(v0);
        let phi = v0.atan2(a - c0);
        let mut t = if phi > 0.0 { phi } else { phi + PI };
        phases.push((0.0, c0, a - c0, v0));
        let mut x = c0 + (a - c0) * t.cos() + v0 * t.sin();
        debug_assert!((x.abs() - (c0 + r).abs()).abs() < 1e-12 || (x - (c0 - r)).abs() < 1e-12);
        loop {
            if x.abs() <= beta {
                events.push((t, EventKind::Stick, x));
                return Self {
                    events,
                    rest: x,
                    phases,
                };
            }
            events.push((t, EventKind::Reversal, x));
            let c = beta * x.signum();
            phases.push((t, c, x - c, 0.0));
            x = 2.0 * c - x;
            t += PI;
        }
    }

    fn x_at(&self, t: f64) -> f64 {
        let stick_t = self.events.last().map_or(0.0, |e| e.0);
        if t >= stick_t {
            return self.rest;
        }
        let (ts, c, d, v) = *self
            .phases
            .iter()
            .rev()
            .find(|p| p.0 <= t)
            .expect("a phase starts at 0");
        c + d * (t - ts).cos() + v * (t - ts).sin()
    }
}

#[track_caller]
fn check(beta: f64, a: f64, v0: f64, t_end: f64) {
    let params = Params::new(0.0, 1.0, 0.0, beta, 0.0).unwrap();
    let problem = Problem::new(Case::new(params, a, v0).unwrap(), 0.0, t_end).unwrap();
    let sol = Dop853::new(1e-12, 1e-12).unwrap().solve(&problem).unwrap();
    let exact = Exact::new(beta, a, v0);
    assert!(
        exact.events.last().unwrap().0 < t_end,
        "test case must stick before t_end"
    );

    let got = sol.events();
    assert_eq!(
        got.len(),
        exact.events.len(),
        "events: got {got:?}, expected {:?}",
        exact.events
    );
    for (g, (t, kind, x)) in got.iter().zip(&exact.events) {
        assert_eq!(g.kind, *kind);
        assert!((g.t - t).abs() <= 1e-10, "event time {} vs exact {t}", g.t);
        assert!(
            (g.state.x - x).abs() <= 1e-10,
            "event x {} vs {x}",
            g.state.x
        );
        assert_eq!(g.state.v, 0.0);
    }
    let end = sol.final_state();
    assert!(
        (end.x - exact.rest).abs() <= 1e-10,
        "rest {} vs exact {}",
        end.x,
        exact.rest
    );
    assert_eq!(end.v, 0.0, "the mass must rest exactly (no chattering)");
    // The whole trajectory, on a fine grid.
    let mut worst = 0.0f64;
    for k in 0..=2000 {
        let t = t_end * f64::from(k) / 2000.0;
        worst = worst.max((sol.state_at(t).unwrap().x - exact.x_at(t)).abs());
    }
    assert!(worst <= 1e-10, "max |x − exact| = {worst:e}");
    // In stick nothing is stepped.
    let stick_t = exact.events.last().unwrap().0;
    assert_eq!(sol.state_at(0.5 * (stick_t + t_end)).unwrap().x, end.x);
}

#[test]
fn coulomb_from_rest() {
    check(0.25, -3.1, 0.0, 30.0);
}

#[test]
fn coulomb_moving_start_positive() {
    check(0.3, 2.35, 0.7, 30.0);
}

#[test]
fn coulomb_moving_start_negative() {
    check(0.4, 1.0, -1.5, 30.0);
}

#[test]
fn coulomb_large_amplitude_many_half_periods() {
    check(0.05, 4.0, 0.0, 140.0);
}

#[test]
fn coulomb_starts_stuck() {
    check(0.3, 0.1, 0.0, 5.0);
}

/// Plain RK4 (sgn v in every stage) chatters where the mass should rest: the velocity jitters
/// from step to step at the level `βh` and the mass creeps; the switch-aware variant rests
/// exactly.
#[test]
fn plain_rk4_chatters_switch_aware_rests() {
    let (beta, a) = (0.25, -3.1);
    let params = Params::new(0.0, 1.0, 0.0, beta, 0.0).unwrap();
    let problem = Problem::new(Case::new(params, a, 0.0).unwrap(), 0.0, 30.0).unwrap();
    let exact = Exact::new(beta, a, 0.0);
    let t_stick = exact.events.last().unwrap().0;
    let h = 0.01;
    let plain = oham_reference::Rk4::new(h)
        .unwrap()
        .solve(&problem)
        .unwrap();
    let aware = oham_reference::Rk4::new(h)
        .unwrap()
        .switch_aware(true)
        .solve(&problem)
        .unwrap();
    // Step ends from one time unit after the exact stick time to t = 29.
    let k0 = ((t_stick + 1.0) / h).ceil() as i32;
    let ts: Vec<f64> = (k0..=2900).map(|k| f64::from(k) * h).collect();
    let vp: Vec<f64> = ts.iter().map(|&t| plain.state_at(t).unwrap().v).collect();
    let v_plain = vp.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let jitter = vp
        .windows(3)
        .filter(|w| (w[1] - w[0]) * (w[2] - w[1]) < 0.0)
        .count();
    let x_plain = |t: f64| plain.state_at(t).unwrap().x;
    let creep = (x_plain(ts[ts.len() - 1]) - x_plain(ts[0])).abs();
    assert!(
        v_plain > 1e-4 && jitter > 100 && creep > 1e-3,
        "plain RK4 should chatter: max |v| = {v_plain:e}, {jitter} jitters, creep {creep:e}"
    );
    let rest = aware.final_state();
    for &t in &ts {
        let s = aware.state_at(t).unwrap();
        assert_eq!(
            (s.x, s.v),
            (rest.x, 0.0),
            "switch-aware RK4 must rest at t = {t}"
        );
    }
    assert!((rest.x - exact.rest).abs() <= 1e-9 && rest.v == 0.0);
    assert_eq!(aware.events().last().unwrap().kind, EventKind::Stick);
}
