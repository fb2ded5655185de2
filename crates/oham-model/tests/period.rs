//! The period of the free conservative motion: the closed form of the cubic spring against
//! the quadrature that works for any law, limits, and the typed errors.

use oham_model::system::{
    PeriodMethod, complete_elliptic_k, duffing_period, period, period_quadrature, turning_points,
};
use oham_model::{Case, DamperLaw, LawStructure, ModelError, Params};
use proptest::prelude::*;
use std::f64::consts::PI;

/// A conservative law `m x'' + x + αx³ + f0 = 0` that does not announce its cubic spring, so
/// `period` takes the quadrature.
struct Spring {
    alpha: f64,
    f0: f64,
    mass: f64,
}

impl DamperLaw for Spring {
    fn c(&self) -> f64 {
        0.0
    }
    fn mu(&self) -> f64 {
        1.0
    }
    fn mass(&self) -> f64 {
        self.mass
    }
    fn restoring(&self, x: f64) -> f64 {
        x + self.alpha * x * x * x + self.f0
    }
    fn restoring_slope(&self, x: f64) -> f64 {
        1.0 + 3.0 * self.alpha * x * x
    }
    fn potential(&self, x: f64) -> f64 {
        0.5 * x * x + 0.25 * self.alpha * x.powi(4) + self.f0 * x
    }
    fn friction(&self, _: f64) -> f64 {
        0.0
    }
    fn friction_slope(&self, _: f64) -> f64 {
        0.0
    }
    fn structure(&self) -> Option<LawStructure> {
        Some(LawStructure {
            spring_powers: vec![1, 3],
            friction_powers: vec![],
            memory: false,
        })
    }
}

fn duffing(alpha: f64) -> Params {
    Params::new(0.0, 1.0, alpha, 0.0, 0.0).unwrap()
}

/// The relative agreement the quadrature reaches against the closed form: its own stopping
/// rule (`64 ε T` between successive sums) and the rounding of `E − G` at the nodes next to
/// the turning points (`≲ n ε E / P`, `n ≤ 4096` nodes), both far below this.
const REL: f64 = 1e-12;

#[test]
fn elliptic_k_known_values() {
    // K(0) = π/2; K(1/2) = Γ(1/4)² / (4√π) (the lemniscatic case).
    assert_eq!(complete_elliptic_k(0.0).unwrap(), PI / 2.0);
    let gamma_quarter = 3.625_609_908_221_908_f64;
    let k_half = gamma_quarter * gamma_quarter / (4.0 * PI.sqrt());
    assert!((complete_elliptic_k(0.5).unwrap() - k_half).abs() <= 4.0 * f64::EPSILON * k_half);
    assert!(matches!(
        complete_elliptic_k(1.0),
        Err(ModelError::OutOfRange { field: "m", .. })
    ));
    assert!(complete_elliptic_k(f64::NAN).is_err());
}

#[test]
fn linear_limit_is_two_pi() {
    let p = duffing(0.0);
    for (x0, v0) in [(1.0, 0.0), (0.0, 3.0), (-2.0, 0.5)] {
        let closed = period(&p, x0, v0).unwrap();
        assert_eq!(closed.method, PeriodMethod::ClosedForm);
        assert!((closed.period - 2.0 * PI).abs() <= 4.0 * f64::EPSILON * 2.0 * PI);
        let q = period_quadrature(&p, x0, v0).unwrap();
        assert!(
            (q.period - 2.0 * PI).abs() <= REL * 2.0 * PI,
            "{}",
            q.period
        );
        assert!((q.frequency() - 1.0).abs() <= REL);
    }
    // An offset moves the centre, not the period; a mass scales it by √m.
    let spring = Spring {
        alpha: 0.0,
        f0: 0.3,
        mass: 2.0,
    };
    let q = period(&spring, 1.0, 0.2).unwrap();
    assert_eq!(q.method, PeriodMethod::Quadrature);
    let want = 2.0 * PI * 2.0_f64.sqrt();
    assert!((q.period - want).abs() <= REL * want, "{}", q.period);
    assert!((0.5 * (q.turning_points.0 + q.turning_points.1) + 0.3).abs() <= 1e-12);
}

#[test]
fn the_paper_spring_at_a_5() {
    // x'' + x + x³ = 0 from x = 5 at rest: a² = 25, m = 25/52, T = 4K(m)/√26.
    let p = duffing(1.0);
    let t = period(&p, 5.0, 0.0).unwrap();
    let want = 4.0 * complete_elliptic_k(25.0 / 52.0).unwrap() / 26.0_f64.sqrt();
    assert!((t.period - want).abs() <= 4.0 * f64::EPSILON * want);
    assert_eq!(t.turning_points, (-5.0, 5.0));
    let q = period_quadrature(&p, 5.0, 0.0).unwrap();
    assert!((q.period - want).abs() <= REL * want);
    assert!(q.error_estimate <= REL * want);
}

proptest! {
    #![proptest_config(oham_testkit::config(200, 100_000))]

    /// The quadrature (any law) against the closed form (the cubic spring), hardening and
    /// softening, from any state below the barrier, with a mass.
    #[test]
    fn quadrature_is_the_closed_form(
        alpha in -2.0..6.0f64,
        x0 in -4.0..4.0f64,
        v0 in -4.0..4.0f64,
        mass in 1.0..3.0f64,
    ) {
        let p = duffing(alpha).with_added_mass(mass - 1.0).unwrap();
        let closed = period(&p, x0, v0);
        let spring = Spring { alpha, f0: 0.0, mass: p.mass() };
        let quad = period(&spring, x0, v0);
        match (closed, quad) {
            (Ok(c), Ok(q)) => {
                prop_assert_eq!(c.method, PeriodMethod::ClosedForm);
                prop_assert_eq!(q.method, PeriodMethod::Quadrature);
                // Well inside the barrier (the separatrix's infinite period aside).
                let (lo, hi) = q.turning_points;
                prop_assume!(alpha >= 0.0 || hi * hi < 0.9 / -alpha);
                prop_assert!((q.period - c.period).abs() <= REL * c.period,
                    "alpha {} x0 {} v0 {}: {} vs {}", alpha, x0, v0, q.period, c.period);
                prop_assert!((lo + c.turning_points.1).abs() <= 1e-12 * hi.max(1.0));
                prop_assert!((hi - c.turning_points.1).abs() <= 1e-12 * hi.max(1.0));
            }
            (Err(ModelError::UnboundedMotion { energy, barrier, .. }),
             Err(ModelError::UnboundedMotion { barrier: b2, .. })) => {
                prop_assert!(alpha < 0.0);
                prop_assert!((barrier + 0.25 / alpha).abs() <= 1e-12 * barrier);
                // From inside the barrier the scan passes its top; from beyond it, the
                // highest potential on the way out is the start's own.
                let inside = x0 * x0 < -1.0 / alpha;
                prop_assert!(!inside || energy >= barrier);
                prop_assert!(b2 <= energy);
                prop_assert!(!inside || (b2 - barrier).abs() <= 1e-9 * barrier,
                    "{} vs {}", b2, barrier);
            }
            (Err(ModelError::Equilibrium { .. }), Err(ModelError::Equilibrium { .. })) => {}
            (a, b) => prop_assert!(false, "closed form {:?} vs quadrature {:?}", a, b),
        }
    }

    /// `duffing_period` is `4K(m)/ω` with `ω² = (k1 + k3 a²)/m_e`: scaling the spring by `s`
    /// scales the period by `1/√s`.
    #[test]
    fn closed_form_scales(k3 in -0.5..3.0f64, a in 0.1..1.2f64, s in 0.2..5.0f64) {
        let t = duffing_period(1.0, k3, 1.0, a).unwrap();
        let ts = duffing_period(s, s * k3, 1.0, a).unwrap();
        prop_assert!((ts * s.sqrt() - t).abs() <= 8.0 * f64::EPSILON * t);
    }
}

#[test]
fn unbounded_motion_names_energy_and_barrier() {
    // α = −1: barrier G = 1/4 at x = ±1; E = 1/2 from (0, 1) escapes to the right.
    let p = duffing(-1.0);
    let err = period(&p, 0.0, 1.0).unwrap_err();
    assert_eq!(
        err,
        ModelError::UnboundedMotion {
            energy: 0.5,
            barrier: 0.25,
            at: 1.0
        }
    );
    assert!(err.to_string().contains("E = 0.5") && err.to_string().contains("V = 0.25"));
    // Beyond the barrier, even at low energy.
    assert!(matches!(
        period(&p, -2.0, 0.0),
        Err(ModelError::UnboundedMotion { at, .. }) if at == -1.0
    ));
    // The quadrature's scan locates the same barrier.
    let spring = Spring {
        alpha: -1.0,
        f0: 0.0,
        mass: 1.0,
    };
    match period(&spring, 0.0, -1.0) {
        Err(ModelError::UnboundedMotion {
            energy,
            barrier,
            at,
        }) => {
            assert_eq!(energy, 0.5);
            assert!((barrier - 0.25).abs() <= 1e-15, "{barrier}");
            assert!((at + 1.0).abs() <= 1e-8, "{at}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn rest_equilibrium_and_dissipative_laws_are_errors() {
    let p = duffing(1.0);
    assert_eq!(
        period(&p, 0.0, 0.0),
        Err(ModelError::Equilibrium { x: 0.0 })
    );
    let spring = Spring {
        alpha: 1.0,
        f0: 0.0,
        mass: 1.0,
    };
    assert_eq!(
        turning_points(&spring, 0.0, 0.0),
        Err(ModelError::Equilibrium { x: 0.0 })
    );
    assert!(matches!(
        period(Case::PAPER.params(), 5.0, 0.1),
        Err(ModelError::NotConservative { .. })
    ));
    assert!(!Case::PAPER.params().is_conservative());
    assert!(p.is_conservative() && spring.is_conservative());
    assert!(matches!(
        period(&p, f64::NAN, 0.0),
        Err(ModelError::NotFinite { field: "x0", .. })
    ));
    // At rest off the equilibrium, the start is a turning point.
    let (lo, hi) = turning_points(&spring, 2.0, 0.0).unwrap();
    assert_eq!(hi, 2.0);
    assert!((lo + 2.0).abs() <= 1e-14);
}
