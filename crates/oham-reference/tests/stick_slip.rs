//! Stick followed by slip again: with a strong, slowly relaxing memory (large c, μ ≈ 1) the
//! mass is held while `2c y` helps friction, and breaks loose when `y` has relaxed enough for
//! `|x + αx³ + f0 + 2c y|` to reach β.
//!
//! The events are checked against an independent computation written here from scratch:
//! a fixed-step RK4 on each smooth slip field with the zero of v located by bisecting the
//! length of the last step, and the end of each stick phase located by bisection on the
//! exact stick motion `y = y_s e^{−μ(t − t_s)}` (not by the solver's log formula).

use oham_model::{Case, Params};
use oham_reference::{Dop853, EventKind, Problem, Rk4, Solution};

#[derive(Debug, Clone, Copy)]
struct P {
    c: f64,
    mu: f64,
    alpha: f64,
    beta: f64,
    f0: f64,
}

impl P {
    fn force(&self, x: f64, y: f64) -> f64 {
        x + self.alpha * x * x * x + self.f0 + 2.0 * self.c * y
    }
    fn field(&self, s: f64, z: [f64; 3]) -> [f64; 3] {
        [
            z[1],
            -self.force(z[0], z[2]) - self.beta * s,
            self.mu * (z[1] - z[2]),
        ]
    }
    fn rk4(&self, s: f64, z: [f64; 3], h: f64) -> [f64; 3] {
        let add =
            |a: [f64; 3], k: [f64; 3], w: f64| [a[0] + w * k[0], a[1] + w * k[1], a[2] + w * k[2]];
        let k1 = self.field(s, z);
        let k2 = self.field(s, add(z, k1, 0.5 * h));
        let k3 = self.field(s, add(z, k2, 0.5 * h));
        let k4 = self.field(s, add(z, k3, h));
        std::array::from_fn(|i| z[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }

    /// Independent event sequence from rest at (a, 0, 0), up to t_end.
    fn events(&self, a: f64, t_end: f64) -> Vec<(f64, EventKind, [f64; 3])> {
        let h = 2e-4;
        let mut out = Vec::new();
        let mut t = 0.0;
        let mut z = [a, 0.0, 0.0];
        let mut s = -self.force(a, 0.0).signum();
        assert!(self.force(a, 0.0).abs() > self.beta, "test starts in slip");
        while t < t_end {
            if s == 0.0 {
                // Stick: |G + 2c y_s e^{−μτ}| − β is monotone in τ; bisect for its zero.
                let g = self.force(z[0], 0.0);
                if g.abs() <= self.beta {
                    break;
                }
                let phi =
                    |tau: f64| self.force(z[0], z[2] * (-self.mu * tau).exp()).abs() - self.beta;
                let (mut lo, mut hi) = (0.0, 1.0);
                while phi(hi) < 0.0 {
                    hi *= 2.0;
                }
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if phi(mid) < 0.0 { lo = mid } else { hi = mid }
                }
                t += hi;
                z = [z[0], 0.0, z[2] * (-self.mu * hi).exp()];
                s = -g.signum();
                out.push((t, EventKind::Slip, z));
                continue;
            }
            let zn = self.rk4(s, z, h);
            if s * zn[1] > 0.0 {
                z = zn;
                t += h;
                continue;
            }
            // Bisect the step length for v = 0 (v(0) = 0 after an event: keep lo > 0 side).
            let (mut lo, mut hi) = (0.0, h);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if s * self.rk4(s, z, mid)[1] > 0.0 {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            z = self.rk4(s, z, hi);
            z[1] = 0.0;
            t += hi;
            let f = self.force(z[0], z[2]);
            if f.abs() <= self.beta {
                s = 0.0;
                out.push((t, EventKind::Stick, z));
            } else {
                s = -f.signum();
                out.push((t, EventKind::Reversal, z));
            }
        }
        out.retain(|e| e.0 < t_end);
        out
    }
}

#[track_caller]
fn check(p: P, a: f64, t_end: f64) -> Solution {
    let params = Params::new(p.c, p.mu, p.alpha, p.beta, p.f0).unwrap();
    let problem = Problem::new(Case::new(params, a, 0.0).unwrap(), 0.0, t_end).unwrap();
    let sol = Dop853::new(1e-12, 1e-12).unwrap().solve(&problem).unwrap();
    let expected = p.events(a, t_end);
    let got = sol.events();
    let kinds: Vec<_> = got.iter().map(|e| e.kind).collect();
    assert!(
        kinds
            .windows(2)
            .any(|w| w == [EventKind::Stick, EventKind::Slip]),
        "the case must stick and slip again: {kinds:?}"
    );
    assert_eq!(
        got.len(),
        expected.len(),
        "got {got:?}\nexpected {expected:?}"
    );
    for (g, (t, kind, z)) in got.iter().zip(&expected) {
        assert_eq!(g.kind, *kind);
        assert!(
            (g.t - t).abs() <= 1e-9,
            "{kind} at {} vs independent {t}",
            g.t
        );
        assert!((g.state.x - z[0]).abs() <= 1e-9 && (g.state.y - z[2]).abs() <= 1e-9);
    }
    // Physics at the events and inside the stick phases.
    for w in got.windows(2) {
        if w[0].kind == EventKind::Stick {
            assert_eq!(w[1].kind, EventKind::Slip);
            let f_slip = p.force(w[1].state.x, w[1].state.y);
            assert!(
                (f_slip.abs() - p.beta).abs() <= 1e-12,
                "|F| at slip = {f_slip}"
            );
            for k in 1..10 {
                let t = w[0].t + (w[1].t - w[0].t) * f64::from(k) / 10.0;
                let s = sol.state_at(t).unwrap();
                assert_eq!((s.x, s.v), (w[0].state.x, 0.0), "held at t = {t}");
                assert!(p.force(s.x, s.y).abs() < p.beta);
            }
        }
    }
    // Switch-aware RK4 sees the same events.
    let rk = Rk4::new(1e-3)
        .unwrap()
        .switch_aware(true)
        .solve(&problem)
        .unwrap();
    assert_eq!(rk.events().len(), got.len());
    for (r, g) in rk.events().iter().zip(got) {
        assert_eq!(r.kind, g.kind);
        assert!((r.t - g.t).abs() <= 1e-9, "RK4 {} vs DOP853 {}", r.t, g.t);
    }
    sol
}

#[test]
fn creeping_stick_slip_cycles() {
    let p = P {
        c: 1.0,
        mu: 1.0,
        alpha: 0.0,
        beta: 0.5,
        f0: 0.0,
    };
    let sol = check(p, 2.0, 12.0);
    // Three stick–slip cycles in [0, 12]; no steps are spent while stuck.
    assert_eq!(sol.events().len(), 6);
}

#[test]
fn reversal_then_stick_then_slip_with_cubic_spring_and_offset() {
    let p = P {
        c: 1.5,
        mu: 0.8,
        alpha: 0.2,
        beta: 0.4,
        f0: 0.05,
    };
    check(p, 2.5, 10.0);
}
