//! Stage 1: the numerical references — DOP853 (rtol = atol = 1e-12, event location, exact
//! stick–slip) and the paper's fixed-step RK4 (h = 1e-3) beside it.

use oham_model::Case;
use stub::{Dop853, Problem, Rk4, Solution};

/// DOP853 tolerances (relative and absolute).
pub const TOL: f64 = 1e-12;
/// The paper's RK4 step.
pub const RK4_H: f64 = 1e-3;

/// Both reference solutions.
pub struct References {
    /// DOP853 at [`TOL`].
    pub dop853: Solution,
    /// RK4 at [`RK4_H`] (switch-aware as the crate defines it: it stops at sign changes).
    pub rk4: Solution,
}

/// Solve the case on `[t0, t1]` with both methods.
pub fn solve(case: Case, t0: f64, t1: f64) -> Result<References, String> {
    let problem = Problem::new(case, t0, t1).map_err(|e| format!("reference problem: {e}"))?;
    let dop853 = Dop853::new(TOL, TOL)
        .map_err(|e| format!("DOP853: {e}"))?
        .solve(&problem)
        .map_err(|e| format!("DOP853: {e}"))?;
    let rk4 = Rk4::new(RK4_H)
        .map_err(|e| format!("RK4: {e}"))?
        .solve(&problem)
        .map_err(|e| format!("RK4: {e}"))?;
    Ok(References { dop853, rk4 })
}

/// `(x, v)` of a solution on a grid.
pub fn sample(sol: &Solution, grid: &[f64]) -> Result<(Vec<f64>, Vec<f64>), String> {
    let mut x = Vec::with_capacity(grid.len());
    let mut v = Vec::with_capacity(grid.len());
    for &t in grid {
        let s = sol
            .state_at(t)
            .map_err(|e| format!("reference at t = {t}: {e}"))?;
        x.push(s.x);
        v.push(s.v);
    }
    Ok((x, v))
}

/// TEMPORARY stand-in until oham-reference lands (fixed-step RK4, naive sgn, linear dense output).
mod stub {
    use oham_model::{Case, State};
    pub struct Problem {
        case: Case,
        t0: f64,
        t1: f64,
    }
    impl Problem {
        pub fn new(case: Case, t0: f64, t1: f64) -> Result<Self, String> {
            Ok(Self { case, t0, t1 })
        }
    }
    pub struct Dop853;
    impl Dop853 {
        pub fn new(_r: f64, _a: f64) -> Result<Self, String> {
            Ok(Self)
        }
        pub fn solve(&self, p: &Problem) -> Result<Solution, String> {
            Ok(integrate(p, 1e-4))
        }
    }
    pub struct Rk4(f64);
    impl Rk4 {
        pub fn new(h: f64) -> Result<Self, String> {
            Ok(Self(h))
        }
        pub fn solve(&self, p: &Problem) -> Result<Solution, String> {
            Ok(integrate(p, self.0))
        }
    }
    pub struct Stats {
        pub accepted: usize,
        pub rejected: usize,
        pub rhs_evals: usize,
    }
    pub struct Event {
        pub t: f64,
        pub kind: &'static str,
        pub state: State,
    }
    pub struct Solution {
        h: f64,
        t0: f64,
        xs: Vec<State>,
        stats: Stats,
        ev: Vec<Event>,
    }
    impl Solution {
        pub fn state_at(&self, t: f64) -> Result<State, String> {
            let u = (t - self.t0) / self.h;
            let i = (u.floor() as usize).min(self.xs.len() - 2);
            let f = u - i as f64;
            let (a, b) = (self.xs[i], self.xs[i + 1]);
            Ok(State::new(
                a.x + f * (b.x - a.x),
                a.v + f * (b.v - a.v),
                a.y + f * (b.y - a.y),
            ))
        }
        pub fn stats(&self) -> &Stats {
            &self.stats
        }
        pub fn events(&self) -> &[Event] {
            &self.ev
        }
    }
    fn f(c: &Case, s: [f64; 3]) -> [f64; 3] {
        let p = c.params();
        [
            s[1],
            -2.0 * p.c() * s[2]
                - s[0]
                - p.alpha() * s[0].powi(3)
                - p.beta() * oham_model::sgn(s[1])
                - p.f0(),
            p.mu() * (s[1] - s[2]),
        ]
    }
    fn integrate(p: &Problem, h: f64) -> Solution {
        let n = ((p.t1 - p.t0) / h).round() as usize;
        let mut s = [p.case.a(), p.case.v0(), 0.0];
        let mut xs = vec![State::from_array(s)];
        for _ in 0..n {
            let k1 = f(&p.case, s);
            let a = |k: [f64; 3], c: f64| [s[0] + c * k[0], s[1] + c * k[1], s[2] + c * k[2]];
            let k2 = f(&p.case, a(k1, h / 2.0));
            let k3 = f(&p.case, a(k2, h / 2.0));
            let k4 = f(&p.case, a(k3, h));
            for i in 0..3 {
                s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            xs.push(State::from_array(s));
        }
        Solution {
            h,
            t0: p.t0,
            xs,
            stats: Stats {
                accepted: n,
                rejected: 0,
                rhs_evals: 4 * n,
            },
            ev: vec![],
        }
    }
}
