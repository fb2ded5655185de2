//! N(z0): the derived term sum against direct evaluation of (35), and against (38) as printed.

mod common;

use oham_ansatz::nz0::{compare_with_eq38, n_of_z0, printed_eq38, shapes, z0_terms};
use oham_model::{Case, Params, SgnSeries, ZForm, ZJet};
use proptest::prelude::*;
use std::f64::consts::PI;

fn case() -> impl Strategy<Value = Case> {
    (
        0.0..0.5f64,
        0.5..30.0f64,
        -1.0..2.0f64,
        0.0..0.5f64,
        -0.5..0.5f64,
        0.5..6.0f64,
        prop::bool::ANY,
    )
        .prop_map(|(c, mu, al, be, f0, a, neg)| {
            Case::new(
                Params::new(c, mu, al, be, f0).unwrap(),
                if neg { -a } else { a },
                0.1,
            )
            .unwrap()
        })
}

proptest! {
    #![proptest_config(oham_testkit::config(200, 100_000))]

    /// The derived sum equals (35) evaluated directly at z0 (sgn by the same n-term series,
    /// kernel by a resolved quadrature) to 1e-10.
    #[test]
    fn derived_equals_direct_evaluation(cs in case(), l in 0.1..3.0f64, w in 0.2..4.0f64, t in 0.0..5.0f64, n in 1usize..9) {
        let series = SgnSeries::new(n).unwrap();
        let sum = n_of_z0(&cs, l, w, series).unwrap();
        let got = sum.eval(t).0;
        let mu = cs.params().mu();
        let z = |x: f64| (w * x).cos() - w / l * (w * x).sin();
        let (kernel, kl1) = common::integrate_resolved(|x| ((l - mu) * (t - x)).exp() * z(x), 0.0, t, (l - mu).abs() + w);
        let jet = ZJet {
            z: z(t),
            dz: -w * (w * t).sin() - w * w / l * (w * t).cos(),
            ddz: -w * w * (w * t).cos() + w * w * w / l * (w * t).sin(),
            kernel,
        };
        let zf = ZForm::new(cs, l, w).unwrap();
        let direct = zf.nonlinear_with_sign(t, &jet, -series.eval(w * t));
        let p = cs.params();
        // scale: the size of the largest pieces of (35)
        let r = 1.0 + w / l;
        let scale = 1.0 + 2.0 * l * w * r + (l * l + 2.0 * mu * p.c() + 1.0 + w * w) * r
            + 2.0 * p.c() * mu * mu * kl1 + p.alpha().abs() * cs.a().powi(2) * r.powi(3)
            + (p.beta() * 2.0 / cs.a().abs() + p.f0().abs() / cs.a().abs()) * (l * t).exp() * n as f64
            + 2.0 * p.c() * mu;
        prop_assert!((got - direct).abs() <= 1e-10 * scale, "derived {got} vs direct {direct} (scale {scale})");
    }

    /// (38) as printed differs from the derived N(z0) in exactly these coefficients, for every
    /// λ, ω: cos ωt and sin ωt (rate 0), sin ωt in the e^{−2λt} bracket, and every harmonic of the
    /// sgn series (factor 4/λ instead of 4/π). The e^{(λ−μ)t}, f0, cos ωt·e^{−2λt} and 3ω
    /// coefficients agree.
    #[test]
    fn printed_eq38_disagreements_are_pinned(cs in case(), l in 0.1..3.0f64, w in 0.2..4.0f64, n in 1usize..6) {
        prop_assume!((l - PI).abs() > 1e-3);
        let series = SgnSeries::new(n).unwrap();
        let d = compare_with_eq38(&cs, l, w, series, 1e-9).unwrap();
        let p = cs.params();
        let mut expected = 0;
        for x in &d {
            let s = x.shape;
            prop_assert_eq!(s.power, 0);
            if s.rate == 0.0 && (s.frequency - w).abs() < 1e-12 {
                expected += 1; // cos and sin of the linear part
            } else if (s.rate + 2.0 * l).abs() < 1e-12 && (s.frequency - w).abs() < 1e-12 {
                prop_assert!(x.sine, "only the sin ωt coefficient of the cubic bracket differs");
                prop_assert!((x.printed + x.derived).abs() <= 1e-9 * x.derived.abs(), "it has the wrong sign");
                expected += 1;
            } else if (s.rate - l).abs() < 1e-12 && s.frequency > 0.0 {
                prop_assert!(!x.sine);
                // printed/derived = (4β/(λA)) / (4β/(π|A|)) = π/λ · sgn(A)
                let ratio = x.printed / x.derived;
                prop_assert!((ratio - PI / l * cs.a().signum()).abs() <= 1e-9 * (PI / l));
                expected += 1;
            } else {
                prop_assert!(false, "unexpected disagreement {:?}", x);
            }
        }
        // generic parameters (α ≠ 0, β ≠ 0): cos + sin at rate 0, the cubic sin, n sgn harmonics
        prop_assume!(p.alpha() != 0.0 && p.beta() != 0.0);
        prop_assert_eq!(expected, d.len());
        prop_assert_eq!(d.len(), 3 + n, "{:?}", d);
    }

    /// The corrected rate-0 coefficients of (38): with D = ω² + (μ−λ)²,
    /// cos: (1 + λ² + ω² + 2μc) − 2μ²c(ω² − λ² + λμ)/(λD)   [(38) lacks the factor D on the first product]
    /// sin: [ω(λ²+ω²−2μc−1)·D + 2μ²cω(μ−2λ)]/(λD)          [(38) prints λ²+ω²+λ²−2μλ for D]
    #[test]
    fn corrected_rate_zero_coefficients(cs in case(), l in 0.1..3.0f64, w in 0.2..4.0f64) {
        let series = SgnSeries::new(1).unwrap();
        let sum = n_of_z0(&cs, l, w, series).unwrap();
        let p = cs.params();
        let (c, mu) = (p.c(), p.mu());
        let dd = w * w + (mu - l) * (mu - l);
        let cos1 = (1.0 + l * l + w * w + 2.0 * mu * c) - 2.0 * mu * mu * c * (w * w - l * l + l * mu) / (l * dd);
        let sin1 = (w * (l * l + w * w - 2.0 * mu * c - 1.0) * dd + 2.0 * mu * mu * c * w * (mu - 2.0 * l)) / (l * dd);
        let t = sum.terms().iter().find(|t| t.exponent.re == 0.0 && t.power == 0).unwrap();
        prop_assert!((t.coef.re - cos1).abs() <= 1e-11 * (1.0 + cos1.abs()));
        prop_assert!((-t.coef.im - sin1).abs() <= 1e-11 * (1.0 + sin1.abs()));
    }
}

/// The shapes of N(z0): all of polynomial degree 0; rates 0, λ−μ, λ, −2λ; frequencies as listed.
#[test]
fn shapes_of_n_z0() {
    let (l, w) = (0.4221369200, 1.17);
    let n = 4;
    let sum = n_of_z0(&Case::PAPER, l, w, SgnSeries::new(n).unwrap()).unwrap();
    let sh = shapes(&sum);
    let mut got: Vec<(u32, f64, f64)> = sh
        .iter()
        .map(|s| (s.power, s.rate, s.frequency / w))
        .collect();
    got.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.2.total_cmp(&b.2)));
    let mu = Case::PAPER.params().mu();
    let expect = [
        (0, l - mu, 0.0),
        (0, -2.0 * l, 1.0),
        (0, -2.0 * l, 3.0),
        (0, 0.0, 1.0),
        (0, l, 0.0),
        (0, l, 1.0),
        (0, l, 3.0),
        (0, l, 5.0),
        (0, l, 7.0),
    ];
    assert_eq!(got.len(), expect.len(), "{got:?}");
    for (g, e) in got.iter().zip(expect.iter()) {
        assert_eq!(g.0, e.0);
        assert!(
            (g.1 - e.1).abs() < 1e-12 && (g.2 - e.2).abs() < 1e-12,
            "{g:?} vs {e:?}"
        );
    }
    // the printed (38) has the same shapes
    let printed = printed_eq38(&Case::PAPER, l, w, SgnSeries::new(n).unwrap()).unwrap();
    assert_eq!(shapes(&printed).len(), expect.len());
    assert_eq!(z0_terms(l, w).eval(0.0).0, 1.0);
}

#[test]
fn domain_errors() {
    let s = SgnSeries::new(3).unwrap();
    assert!(n_of_z0(&Case::PAPER, 0.0, 1.0, s).is_err());
    assert!(n_of_z0(&Case::PAPER, 0.5, -1.0, s).is_err());
    assert!(n_of_z0(&Case::PAPER, f64::NAN, 1.0, s).is_err());
    let zero_a = Case::new(*Case::PAPER.params(), 0.0, 0.1).unwrap();
    assert!(n_of_z0(&zero_a, 0.5, 1.0, s).is_err());
}
