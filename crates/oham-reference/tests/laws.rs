//! The reference solver per damper law (`oham_model::DamperLaw`): the special cases that must be the
//! paper's law or viscous Bingham bit for bit, the energy balance of every law, tolerance
//! proportionality, and a Herschel–Bulkley stick–slip case against an independent method.

use oham_model::system::{dissipation_rate, energy};
use oham_model::{Case, DamperLaw, EventKind, Params};
use oham_reference::{Dop853, Problem, Rk4, Solution};
use proptest::prelude::*;

/// The stick–slip case of `crates/oham/examples/stick_slip.toml`: it sticks and slips on
/// [0, 20] with the paper's law.
fn stick_slip_params() -> Params {
    Params::new(0.95, 1.05, 0.25, 0.23, 0.0).unwrap()
}

fn solve(p: Params, a: f64, v0: f64, t_end: f64, tol: f64) -> Solution {
    let problem = Problem::new(Case::new(p, a, v0).unwrap(), 0.0, t_end).unwrap();
    Dop853::new(tol, tol).unwrap().solve(&problem).unwrap()
}

/// Every event and the state on a fine grid, bit for bit.
#[track_caller]
fn assert_identical(a: &Solution, b: &Solution) {
    assert_eq!(a.events(), b.events());
    assert_eq!(a.stats(), b.stats());
    for k in 0..=2000 {
        let t = a.t0() + (a.t_end() - a.t0()) * f64::from(k) / 2000.0;
        assert_eq!(a.state_at(t).unwrap(), b.state_at(t).unwrap(), "t = {t}");
    }
}

#[test]
fn herschel_bulkley_with_zero_consistency_is_the_paper_law_bit_for_bit() {
    for (p, a, v0) in [
        (*Case::PAPER.params(), Case::PAPER.a(), Case::PAPER.v0()),
        (stick_slip_params(), 1.66, 0.0),
    ] {
        let hb = p.with_herschel_bulkley(0.0, 2.0).unwrap();
        assert!(hb.is_paper_law());
        assert_identical(
            &solve(p, a, v0, 20.0, 1e-10),
            &solve(hb, a, v0, 20.0, 1e-10),
        );
    }
}

#[test]
fn herschel_bulkley_with_index_one_is_viscous_bingham_bit_for_bit() {
    let p = stick_slip_params();
    let hb = p.with_herschel_bulkley(0.4, 1.0).unwrap();
    let bingham = p.with_viscous(0.4).unwrap();
    assert_eq!(hb.law_name(), "bingham");
    assert_identical(
        &solve(hb, 1.66, 0.0, 20.0, 1e-10),
        &solve(bingham, 1.66, 0.0, 20.0, 1e-10),
    );
    // And the viscous term is really there: not the paper's solution.
    let paper = solve(p, 1.66, 0.0, 20.0, 1e-10);
    let visc = solve(bingham, 1.66, 0.0, 20.0, 1e-10);
    assert!((paper.state_at(1.0).unwrap().x - visc.state_at(1.0).unwrap().x).abs() > 1e-3);
}

use oham_testkit::GL8;

/// `max_t |E(t) + ∫0^t D − E(0)|` with `D = φ(|v|)|v| + c0 v² + 2c y²`, GL8 on sub-intervals
/// of at most 0.02 between the solution's breakpoints (steps, events).
fn balance_defect(p: &dyn DamperLaw, sol: &Solution) -> f64 {
    let e0 = energy(p, &sol.state_at(sol.t0()).unwrap());
    let mut diss = 0.0;
    let mut worst = 0.0f64;
    for w in sol.breakpoints().windows(2) {
        let (a, b) = (w[0], w[1]);
        let n = ((b - a) / 0.02).ceil().max(1.0);
        let h = (b - a) / n;
        for k in 0..n as usize {
            let (lo, hi) = (a + k as f64 * h, a + (k + 1) as f64 * h);
            let (m, r) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            for (x, wt) in GL8 {
                let s = sol.state_at((m + r * x).clamp(lo, hi)).unwrap();
                diss += wt * r * dissipation_rate(p, &s);
            }
        }
        let e = energy(p, &sol.state_at(b).unwrap());
        worst = worst.max((e + diss - e0).abs());
    }
    worst
}

/// Random laws: a viscous term, a Herschel–Bulkley branch with exponent `1/m ∈ [1, 2]` (the
/// dissipation `k|v|^{1+1/m}` is then C² and GL8 integrates it like a polynomial of the step),
/// an added mass.
fn law() -> impl Strategy<Value = Params> {
    (
        (
            0.0..0.6f64,
            0.5..25.0f64,
            0.0..1.5f64,
            0.0..0.5f64,
            -0.3..0.3f64,
        ),
        (0.0..0.5f64, 0.0..0.5f64, 0.5..1.0f64, 0.0..1.0f64),
    )
        .prop_map(|((c, mu, alpha, beta, f0), (c0, k, m, ma))| {
            Params::new(c, mu, alpha, beta, f0)
                .and_then(|p| p.with_viscous(c0))
                .and_then(|p| p.with_herschel_bulkley(k, m))
                .and_then(|p| p.with_added_mass(ma))
                .unwrap()
        })
}

proptest! {
    #![proptest_config(oham_testkit::config(16, 2_000))]

    /// `dE/dt = −D` for every law: at rtol = atol = 1e-12 the balance holds to 1e-9 (the same
    /// bound as the paper's law in `energy.rs`: the solution's error, ~1e-10 in x and v, times
    /// forces of order one, plus the GL8 rule's error on polynomial-like integrands).
    #[test]
    fn energy_balance_holds_for_every_law(p in law(), a in -3.0..3.0f64, v0 in -2.0..2.0f64) {
        let sol = solve(p, a, v0, 10.0, 1e-12);
        let d = balance_defect(&p, &sol);
        prop_assert!(d <= 1e-9, "energy balance off by {d:e} for {p:?}, A = {a}, v0 = {v0}");
    }
}

/// Tolerance proportionality per law: the 1e-8 run differs from the 1e-12 run by a modest
/// multiple of 1e-8 (the global error of an adaptive method is proportional to its tolerance),
/// and both see the same events. An event time inherits the state error `d` divided by the rate
/// at which its switching function crosses zero (`docs/method.md` §4a): `|v'|` for a reversal
/// or stick, `|dF/dt| = 2cμ|y|` for a slip; near the edge of the yield band that rate is small
/// and the time ill-conditioned, so the bound is `1e-6 + 10 d / rate`.
#[test]
fn tolerance_proportionality_per_law() {
    let base = stick_slip_params();
    for p in [
        base.with_viscous(0.3).unwrap(),
        base.with_herschel_bulkley(0.3, 0.5).unwrap(),
        base.with_herschel_bulkley(0.3, 2.0).unwrap(),
        base.with_added_mass(0.5).unwrap(),
    ] {
        let (coarse, fine) = (
            solve(p, 1.66, 0.0, 20.0, 1e-8),
            solve(p, 1.66, 0.0, 20.0, 1e-12),
        );
        let d = (0..=4000)
            .map(|k| {
                let t = 20.0 * f64::from(k) / 4000.0;
                (coarse.state_at(t).unwrap().x - fine.state_at(t).unwrap().x).abs()
            })
            .fold(0.0, f64::max);
        assert!(d <= 1e-6, "{p:?}: max |x_1e-8 − x_1e-12| = {d:e}");
        assert_eq!(coarse.events().len(), fine.events().len(), "{p:?}");
        for (a, b) in coarse.events().iter().zip(fine.events()) {
            assert_eq!(a.kind, b.kind, "{p:?}");
            let st = b.state;
            let rate = match b.kind {
                EventKind::Slip => 2.0 * p.c() * p.mu() * st.y.abs(),
                _ => {
                    let before = fine.state_at(b.t - 1e-6).unwrap().v;
                    p.acceleration(st.x, 0.0, st.y, before.signum()).abs()
                }
            };
            let bound = 1e-6 + 10.0 * d / rate;
            assert!(
                (a.t - b.t).abs() <= bound,
                "{p:?}: {:?} at {} vs {} (bound {bound:e})",
                b.kind,
                a.t,
                b.t
            );
        }
    }
}

/// A Herschel–Bulkley damper that sticks and slips, against an independent method: switch-aware
/// RK4 (fixed steps, its own event locator, Hermite dense output) at h and h/2, Richardson
/// extrapolated. With `m = 1/2` the friction `β + k v²` is smooth on each slip piece, so RK4's
/// error is `C h⁴` there and `|x_R − x| ≲ |x_{h/2} − x_h| / 15`; DOP853 at 1e-12 must agree with
/// `x_R` within that estimate (×4 for the next term) plus 1e-9 for its own error.
#[test]
fn herschel_bulkley_stick_slip_matches_richardson_extrapolated_rk4() {
    let p = stick_slip_params().with_herschel_bulkley(0.3, 0.5).unwrap();
    let t_end = 12.0;
    let dop = solve(p, 1.66, 0.0, t_end, 1e-12);
    let sticks = dop
        .events()
        .iter()
        .filter(|e| e.kind == EventKind::Stick)
        .count();
    assert!(sticks >= 1, "the case must stick: {:?}", dop.events());
    let problem = Problem::new(Case::new(p, 1.66, 0.0).unwrap(), 0.0, t_end).unwrap();
    let rk = |h: f64| {
        Rk4::new(h)
            .unwrap()
            .switch_aware(true)
            .solve(&problem)
            .unwrap()
    };
    let (coarse, fine) = (rk(1e-3), rk(5e-4));
    let mut worst = 0.0f64;
    let mut estimate = 0.0f64;
    for k in 0..=(t_end / 1e-3) as usize {
        let t = (k as f64 * 1e-3).min(t_end);
        let (xh, xh2) = (coarse.state_at(t).unwrap().x, fine.state_at(t).unwrap().x);
        let xr = xh2 + (xh2 - xh) / 15.0;
        worst = worst.max((xr - dop.state_at(t).unwrap().x).abs());
        estimate = estimate.max((xh2 - xh).abs() / 15.0);
    }
    assert!(
        worst <= 4.0 * estimate + 1e-9,
        "max |x_R − x_DOP853| = {worst:e}, Richardson estimate {estimate:e}"
    );
    assert_eq!(coarse.events().len(), dop.events().len());
    for (a, b) in fine.events().iter().zip(dop.events()) {
        assert_eq!(a.kind, b.kind);
    }
}

/// A user's own law, written outside the workspace's crates: a softening spring
/// `g(x) = x − 0.05x³ + f0` and a Stribeck-like friction that falls from its yield value `β`
/// to `β/3` as the speed grows, `φ(|v|) = β(1 + |v|)/(1 + 3|v|)`.
struct Stribeck {
    beta: f64,
    f0: f64,
}

impl DamperLaw for Stribeck {
    fn c(&self) -> f64 {
        0.3
    }
    fn mu(&self) -> f64 {
        2.0
    }
    fn restoring(&self, x: f64) -> f64 {
        x - 0.05 * x * x * x + self.f0
    }
    fn restoring_slope(&self, x: f64) -> f64 {
        1.0 - 0.15 * x * x
    }
    fn potential(&self, x: f64) -> f64 {
        0.5 * x * x - 0.0125 * x * x * x * x + self.f0 * x
    }
    fn friction(&self, speed: f64) -> f64 {
        self.beta * (1.0 + speed) / (1.0 + 3.0 * speed)
    }
    fn friction_slope(&self, speed: f64) -> f64 {
        -2.0 * self.beta / ((1.0 + 3.0 * speed) * (1.0 + 3.0 * speed))
    }
}

#[test]
fn a_users_own_law_runs_through_the_reference_with_its_energy_balance() {
    let law = Stribeck {
        beta: 0.2,
        f0: 0.05,
    };
    // The problem's own parameters only supply the initial state and the interval.
    let problem =
        Problem::new(Case::new(stick_slip_params(), 1.5, 0.0).unwrap(), 0.0, 15.0).unwrap();
    let sol = Dop853::new(1e-12, 1e-12)
        .unwrap()
        .solve_with_law(&problem, &law)
        .unwrap();
    let stuck = sol.events().iter().any(|e| e.kind == EventKind::Stick);
    assert!(stuck, "the case should stick: {:?}", sol.events());
    // dE/dt = −D with E and D derived by the trait from the user's g, G and φ: the same
    // 1e-9 bound as for the built-in laws.
    let worst = balance_defect(&law, &sol);
    assert!(
        worst <= 1e-9,
        "energy balance of the user's law off by {worst:e}"
    );
    // The built-in law through the same entry point is the plain solve, bit for bit.
    let p = stick_slip_params();
    let plain = Dop853::new(1e-10, 1e-10).unwrap().solve(&problem).unwrap();
    let via = Dop853::new(1e-10, 1e-10)
        .unwrap()
        .solve_with_law(&problem, &p)
        .unwrap();
    assert_identical(&plain, &via);
}
