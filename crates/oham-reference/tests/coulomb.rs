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
