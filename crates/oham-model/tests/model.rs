//! Fixed-case and property tests of the model crate.

use oham_model::system::{can_hold, dissipation_rate, energy, holding_force, mode_at_rest, rhs};
use oham_model::*;
use proptest::prelude::*;

#[track_caller]
fn close(a: f64, b: f64, tol: f64) {
    assert!(
        (a - b).abs() <= tol * (1.0 + b.abs()),
        "{a} vs {b} (tol {tol})"
    );
}

#[test]
fn validation_names_field_and_value() {
    assert_eq!(
        Params::new(0.1, 0.0, 1.0, 0.1, 0.1),
        Err(ModelError::NotPositive {
            field: "mu",
            value: 0.0
        })
    );
    assert_eq!(
        Params::new(-0.1, 1.0, 1.0, 0.1, 0.1),
        Err(ModelError::Negative {
            field: "c",
            value: -0.1
        })
    );
    assert_eq!(
        Params::new(0.1, 1.0, 1.0, -1.0, 0.1),
        Err(ModelError::Negative {
            field: "beta",
            value: -1.0
        })
    );
    assert!(matches!(
        Params::new(0.1, 1.0, f64::NAN, 0.1, 0.1),
        Err(ModelError::NotFinite { field: "alpha", .. })
    ));
    assert!(matches!(
        Case::new(Case::PAPER.params().to_owned(), f64::INFINITY, 0.0),
        Err(ModelError::NotFinite { field: "A", .. })
    ));
    assert_eq!(
        Dimensional::new(DimensionalSpec {
            m: 0.0,
            c_bar: 1.0,
            mu_bar: 1.0,
            k: 1.0,
            alpha: 0.0,
            beta: 0.0,
            f0: 0.0,
            a: 1.0,
            x_dot0: 0.0
        }),
        Err(ModelError::NotPositive {
            field: "m",
            value: 0.0
        })
    );
    assert_eq!(
        Dimensional::new(DimensionalSpec {
            m: 1.0,
            c_bar: 1.0,
            mu_bar: 1.0,
            k: -2.0,
            alpha: 0.0,
            beta: 0.0,
            f0: 0.0,
            a: 1.0,
            x_dot0: 0.0
        }),
        Err(ModelError::NotPositive {
            field: "k",
            value: -2.0
        })
    );
    assert_eq!(SgnSeries::new(0), Err(ModelError::EmptySeries { n: 0 }));
    assert_eq!(
        Case::PAPER.to_dimensional(0.0, 1.0),
        Err(ModelError::NotPositive {
            field: "m",
            value: 0.0
        })
    );
    assert!(matches!(
        Case::PAPER.to_dimensional(1.0, f64::NAN),
        Err(ModelError::NotFinite { field: "k", .. })
    ));
    let msg = Params::new(0.1, -3.0, 1.0, 0.1, 0.1)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("mu") && msg.contains("-3"), "{msg}");
}

#[test]
fn paper_case_values() {
    let c = Case::PAPER;
    let p = c.params();
    assert_eq!(
        (p.c(), p.mu(), p.alpha(), p.beta(), p.f0()),
        (0.1, 20.0, 1.0, 0.1, 0.1)
    );
    assert_eq!((c.a(), c.v0()), (5.0, 0.1));
    // The constant obeys the same invariants as a validated value.
    assert_eq!(Params::new(0.1, 20.0, 1.0, 0.1, 0.1).as_ref(), Ok(p));
}

/// The dimensional damper of the scaling tests: `m = 4`, `k = 16` (so `ω_n = 2`).
fn example_dimensional() -> Dimensional {
    Dimensional::new(DimensionalSpec {
        m: 4.0,
        c_bar: 3.2,
        mu_bar: 10.0,
        k: 16.0,
        alpha: 0.5,
        beta: 0.02,
        f0: -0.01,
        a: 1.5,
        x_dot0: 0.4,
    })
    .unwrap()
}

#[test]
fn scaling_round_trip_and_corrected_28() {
    // m = 4, k = 16: ω_n = √(k/m) = 2, so one dimensional second is two dimensionless units.
    let d = example_dimensional();
    let s = d.scaling();
    assert_eq!(s.omega_n(), 2.0);
    assert_eq!(s.to_dimensionless_time(1.0), 2.0);
    assert_eq!(s.to_dimensional_time(2.0), 1.0);
    let case = d.to_dimensionless().unwrap();
    close(case.params().c(), 3.2 / (2.0 * 8.0), 1e-15);
    close(case.params().mu(), 10.0 * (4.0f64 / 16.0).sqrt(), 1e-15);
    close(case.v0(), 0.4 / 2.0, 1e-15);
    let back = case.to_dimensional(4.0, 16.0).unwrap();
    for (a, b) in [
        (back.c_bar(), d.c_bar()),
        (back.mu_bar(), d.mu_bar()),
        (back.x_dot0(), d.x_dot0()),
        (back.alpha(), d.alpha()),
        (back.beta(), d.beta()),
        (back.f0(), d.f0()),
        (back.a(), d.a()),
    ] {
        close(a, b, 1e-14);
    }
}

#[test]
fn dimensional_equation_scales_to_dimensionless() {
    // x(t̄) = cos(2 t̄) type candidate values: the dimensional residual (10) equals k times the
    // dimensionless residual (29) under the corrected scaling.
    let d = example_dimensional();
    let case = d.to_dimensionless().unwrap();
    let w = d.scaling().omega_n();
    let (x, v, acc, ybar) = (0.7, -0.3, 1.1, 0.25);
    // Dimensional derivatives: ẋ = ω_n x', ẍ = ω_n² x''; memory ȳ = ω_n y.
    let r_dim = d.residual(x, acc * w * w, ybar * w, sgn(v));
    let j = Jet {
        x,
        dx: v,
        ddx: acc,
        memory: ybar,
    };
    close(r_dim, d.k() * residual(case.params(), &j), 1e-14);
}

#[test]
fn sgn_series_coefficients_and_convergence() {
    let s = SgnSeries::new(4).unwrap();
    let t: Vec<_> = s.terms().collect();
    assert_eq!(t.iter().map(|x| x.0).collect::<Vec<_>>(), [1, 3, 5, 7]);
    close(t[1].1, -4.0 / (3.0 * std::f64::consts::PI), 1e-15);
    // Converges (slowly) to sgn(cos θ) away from the jumps.
    let many = SgnSeries::new(20000).unwrap();
    close(many.eval(0.3), 1.0, 1e-3);
    close(many.eval(2.5), -1.0, 1e-3);
    close(many.eval(std::f64::consts::FRAC_PI_2), 0.0, 1e-9);
}

#[test]
fn stick_test_and_mode_at_rest() {
    let p = Params::new(0.5, 1.0, 0.0, 0.3, 0.0).unwrap();
    assert!(can_hold(&p, 0.2, 0.0));
    assert!(!can_hold(&p, 0.2, 0.2)); // 0.2 + 2·0.5·0.2 = 0.4 > 0.3
    assert_eq!(mode_at_rest(&p, 0.2, 0.0), Mode::Stick);
    assert_eq!(mode_at_rest(&p, 1.0, 0.0), Mode::SlipNegative);
    assert_eq!(mode_at_rest(&p, -1.0, 0.0), Mode::SlipPositive);
    close(holding_force(&p, 0.2, 0.2), 0.4, 1e-15);
    assert_eq!(
        rhs(&p, Mode::Stick, &State::new(0.2, 0.0, 0.5)),
        State::new(0.0, 0.0, -0.5)
    );
}

/// `x = A e^{−λt} z`: the residual of (29) equals `A e^{−λt}(L z + N z)`, memory and kernel by
/// quadrature, for `z = cos(ωt) + 0.3 sin(2t)` (a non-trivial test function).
#[test]
fn z_form_matches_original_equation() {
    let case = Case::new(Params::new(0.15, 3.0, 0.7, 0.05, 0.02).unwrap(), 2.0, 0.0).unwrap();
    let (l, w) = (0.4, 1.3);
    let zf = ZForm::new(case, l, w).unwrap();
    let z = |t: f64| (w * t).cos() + 0.3 * (2.0 * t).sin();
    let dz = |t: f64| -w * (w * t).sin() + 0.6 * (2.0 * t).cos();
    let ddz = |t: f64| -w * w * (w * t).cos() - 1.2 * (2.0 * t).sin();
    let a = case.a();
    let x = |t: f64| a * (-l * t).exp() * z(t);
    let dx = |t: f64| a * (-l * t).exp() * (dz(t) - l * z(t));
    let ddx = |t: f64| a * (-l * t).exp() * (ddz(t) - 2.0 * l * dz(t) + l * l * z(t));
    let simpson = |f: &dyn Fn(f64) -> f64, t: f64| {
        let n = 4000;
        let h = t / n as f64;
        (0..=n)
            .map(|i| {
                let wgt = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                wgt * f(i as f64 * h)
            })
            .sum::<f64>()
            * h
            / 3.0
    };
    let mu = case.params().mu();
    for &t in &[0.3, 1.7, 4.2] {
        let memory = simpson(&|s| mu * (-mu * (t - s)).exp() * dx(s), t);
        let kernel = simpson(&|s| ((l - mu) * (t - s)).exp() * z(s), t);
        let r = residual(
            case.params(),
            &Jet {
                x: x(t),
                dx: dx(t),
                ddx: ddx(t),
                memory,
            },
        );
        let zj = ZJet {
            z: z(t),
            dz: dz(t),
            ddz: ddz(t),
            kernel,
        };
        close(r, a * (-l * t).exp() * zf.full(t, &zj), 1e-9);
    }
    assert!(matches!(
        ZForm::new(Case::new(*case.params(), 0.0, 1.0).unwrap(), l, w),
        Err(ModelError::ZeroAmplitude { .. })
    ));
}

fn params_strategy() -> impl Strategy<Value = Params> {
    (
        0.0..1.0f64,
        0.1..30.0f64,
        -1.0..2.0f64,
        0.0..0.5f64,
        -0.3..0.3f64,
    )
        .prop_map(|(c, mu, a, b, f)| Params::new(c, mu, a, b, f).unwrap())
}

proptest! {
    #![proptest_config(oham_testkit::config(256, 100_000))]
    /// dE/dt along the slip vector field equals −(β|v| + 2c y²), checked by the chain rule.
    #[test]
    fn energy_rate_is_minus_dissipation(p in params_strategy(),
                                        x in -3.0..3.0f64, v in -3.0..3.0f64, y in -3.0..3.0f64) {
        prop_assume!(v != 0.0);
        let s = State::new(x, v, y);
        let f = rhs(&p, Mode::slip_for(v), &s);
        let de = v * f.v + (x + p.alpha() * x.powi(3) + p.f0()) * f.x
            + 2.0 * p.c() / p.mu() * y * f.y;
        prop_assert!((de + dissipation_rate(&p, &s)).abs() <= 1e-12 * (1.0 + energy(&p, &s).abs()));
        prop_assert!(dissipation_rate(&p, &s) >= 0.0);
    }

    /// The general harmonic-balance frequency guess (what a user's law gets) agrees with the
    /// closed form `Params` uses for the Duffing spring: the midpoint rule is exact for the
    /// cubic, the bisection resolves the amplitude to rounding, so only rounding separates them.
    #[test]
    fn general_frequency_guess_is_the_duffing_closed_form(
        alpha in 0.0..5.0f64, f0 in -0.3..0.3f64, x in -5.0..5.0f64, v in -3.0..3.0f64,
    ) {
        prop_assume!(x != 0.0 || v != 0.0);
        let p = Params::new(0.1, 20.0, alpha, 0.1, f0).unwrap();
        let general = oham_model::general::frequency_guess(&p, x, v);
        let closed = p.frequency_guess(x, v);
        prop_assert!((general - closed).abs() <= 1e-12 * closed, "{general} vs {closed}");
    }

    /// No input makes a constructor panic; non-finite input is always an error.
    #[test]
    fn constructors_never_panic(c in proptest::num::f64::ANY, mu in proptest::num::f64::ANY,
                                a in proptest::num::f64::ANY) {
        let r = Params::new(c, mu, a, 0.1, 0.0);
        if !(c.is_finite() && mu.is_finite() && a.is_finite()) {
            prop_assert!(r.is_err());
        }
        let _ = Dimensional::new(DimensionalSpec { m: mu, c_bar: c, mu_bar: a, k: mu, alpha: a, beta: c, f0: a, a: c, x_dot0: mu });
    }
}

#[test]
fn sgn_is_one_minus_one_or_positive_zero() {
    for (v, want) in [
        (2.5, 1.0),
        (f64::MIN_POSITIVE, 1.0),
        (f64::INFINITY, 1.0),
        (-1e-300, -1.0),
        (f64::NEG_INFINITY, -1.0),
        (0.0, 0.0),
        (-0.0, 0.0),
        (f64::NAN, 0.0),
    ] {
        // Bit for bit: `sgn(-0.0)` is +0, never -0.
        assert_eq!(sgn(v).to_bits(), f64::to_bits(want), "sgn({v})");
    }
}
