//! Eq. (40): initial conditions, derivatives, memory and gradient.

mod common;

use oham_ansatz::{Ansatz, AnsatzError, Eq40, InitialState, ParamKind};
use proptest::prelude::*;

const MU: f64 = 20.0;

fn params() -> impl Strategy<Value = Vec<f64>> {
    (
        prop::collection::vec(-20.0..20.0f64, 7),
        0.05..3.0f64,
        0.2..4.0f64,
    )
        .prop_map(|(mut c, l, w)| {
            c.push(l);
            c.push(w);
            c
        })
}

fn start() -> impl Strategy<Value = InitialState> {
    (-10.0..10.0f64, -5.0..5.0f64).prop_map(|(x0, v0)| InitialState { x0, v0 })
}

proptest! {
    #![proptest_config(oham_testkit::config(200, 100_000))]

    /// x̄(0) = x_k and x̄'(0) = v_k for every parameter vector, and the memory starts at 0.
    #[test]
    fn initial_conditions_hold_for_every_parameter(p in params(), st in start(), mu in 0.1..60.0f64) {
        let a = Eq40::new(mu).unwrap();
        let j = a.eval(&st, &p, 0.0).unwrap();
        let scale = 1.0 + p.iter().map(|v| v.abs()).sum::<f64>() + st.x0.abs() / p[7];
        prop_assert!((j.x - st.x0).abs() <= 1e-13 * scale, "x(0) = {} vs {}", j.x, st.x0);
        prop_assert!((j.dx - st.v0).abs() <= 1e-13 * scale * (1.0 + p[8] * p[8]), "x'(0) = {} vs {}", j.dx, st.v0);
        prop_assert_eq!(j.memory, 0.0);
    }

    /// dx and ddx are the derivatives of x (central differences).
    #[test]
    fn derivatives_match_differences(p in params(), st in start(), s in 0.1..6.0f64) {
        let a = Eq40::new(MU).unwrap();
        let h = 1e-4;
        let f = |t: f64| a.eval(&st, &p, t).unwrap();
        let j = f(s);
        let (jm, jp) = (f(s - h), f(s + h));
        let scale = 1.0 + j.x.abs() + j.dx.abs() + j.ddx.abs();
        prop_assert!(((jp.x - jm.x) / (2.0 * h) - j.dx).abs() <= 1e-6 * scale * 50.0);
        prop_assert!(((jp.dx - jm.dx) / (2.0 * h) - j.ddx).abs() <= 1e-6 * scale * 200.0);
    }

    /// The analytic gradient equals central differences of eval, for every component.
    #[test]
    fn gradient_matches_central_differences(p in params(), st in start(), s in 0.0..6.0f64, fixed in any::<bool>()) {
        let a = if fixed { Eq40::with_fixed_omega(MU, p[8]).unwrap() } else { Eq40::new(MU).unwrap() };
        let p: Vec<f64> = p[..a.n_params()].to_vec();
        let mut g = vec![oham_model::Jet::default(); a.n_params()];
        let j0 = a.eval_grad(&st, &p, s, &mut g).unwrap();
        prop_assert_eq!(j0, a.eval(&st, &p, s).unwrap());
        for i in 0..a.n_params() {
            let h = 1e-5 * (1.0 + p[i].abs());
            let (mut pp, mut pm) = (p.clone(), p.clone());
            pp[i] += h;
            pm[i] -= h;
            let (jp, jm) = (a.eval(&st, &pp, s).unwrap(), a.eval(&st, &pm, s).unwrap());
            let (mut pp2, mut pm2) = (p.clone(), p.clone());
            pp2[i] += 2.0 * h;
            pm2[i] -= 2.0 * h;
            let (jp2, jm2) = (a.eval(&st, &pp2, s).unwrap(), a.eval(&st, &pm2, s).unwrap());
            let comps = |j: &oham_model::Jet| [j.x, j.dx, j.ddx, j.memory];
            let (cp, cm, cp2, cm2) = (comps(&jp), comps(&jm), comps(&jp2), comps(&jm2));
            let fd: [f64; 4] = std::array::from_fn(|k| (cp[k] - cm[k]) / (2.0 * h));
            let fd2: [f64; 4] = std::array::from_fn(|k| (cp2[k] - cm2[k]) / (4.0 * h));
            let an = [g[i].x, g[i].dx, g[i].ddx, g[i].memory];
            for k in 0..4 {
                // the original allowance plus the difference quotient's own error
                let f_max = [cp[k], cm[k], cp2[k], cm2[k]].iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let tol = 1e-6 * (1.0 + an[k].abs() + fd[k].abs()) * (1.0 + s * s) * (1.0 + p[7].recip().powi(2))
                    + oham_testkit::central_difference_error(fd[k], fd2[k], f_max, h);
                prop_assert!((an[k] - fd[k]).abs() <= tol,
                    "param {} comp {}: analytic {} vs fd {}", a.param_name(i), k, an[k], fd[k]);
            }
        }
    }

    /// In-segment memory equals a resolved quadrature of μ e^{−μ(s−σ)} x̄'(σ).
    #[test]
    fn memory_matches_quadrature(p in params(), st in start(), s in 0.0..10.0f64, mu in 0.1..60.0f64) {
        let a = Eq40::new(mu).unwrap();
        let m = a.eval(&st, &p, s).unwrap().memory;
        // the fastest exponent of (40) is −3λ ± 3iω; the kernel's is μ
        let rate = mu + 3.0 * p[7].hypot(p[8]);
        let (q, l1) = common::integrate_resolved(
            |t| mu * (-mu * (s - t)).exp() * a.eval(&st, &p, t).unwrap().dx, 0.0, s, rate);
        prop_assert!((m - q).abs() <= 1e-11 * l1.max(1e-300) + 1e-300, "memory {m} vs quadrature {q} (L1 {l1})");
    }

    /// closed_form is the same function. Both evaluate the same exp-poly-trig terms, in
    /// different order and from differently rounded phases, so they agree to a few ε relative
    /// to the terms' condition: Σ |c| s^n e^{Re σ s} (1 + |σ| s) — the moduli (with a small λ
    /// the terms carry x0·ω/λ and cancel) times the rounding of the exponent σ s itself (an
    /// absolute error ε|σ s| in a phase of 3ω s ≈ 70 is a relative one in the value).
    #[test]
    fn closed_form_agrees(p in params(), st in start(), s in 0.0..8.0f64) {
        let a = Eq40::new(MU).unwrap();
        let j = a.eval(&st, &p, s).unwrap();
        let ts = a.closed_form(&st, &p).unwrap();
        let (f, d, dd) = ts.eval(s);
        let d1 = ts.derivative();
        let d2 = d1.derivative();
        // Σ |c| s^n e^{Re σ s}, and for the memory the largest such sum of x̄' on [0, s]
        // (every term of eq. (40) decays: Re σ ≤ 0).
        let moduli = |t: &oham_ansatz::TermSum, at: f64| -> f64 {
            t.terms().iter().map(|t| t.coef.abs() * at.powi(t.power as i32) * (t.exponent.re * at).exp()
                * (1.0 + t.exponent.abs() * at)).sum()
        };
        let mem_scale: f64 = d1.terms().iter().map(|t| t.coef.abs() * s.powi(t.power as i32)
            * (1.0 + t.exponent.abs() * s)).sum();
        let eps = f64::EPSILON;
        prop_assert!((f - j.x).abs() <= 64.0 * eps * (1.0 + moduli(&ts, s)), "x: {f} vs {}", j.x);
        prop_assert!((d - j.dx).abs() <= 64.0 * eps * (1.0 + moduli(&d1, s)), "x': {d} vs {}", j.dx);
        prop_assert!((dd - j.ddx).abs() <= 64.0 * eps * (1.0 + moduli(&d2, s)), "x'': {dd} vs {}", j.ddx);
        let m = ts.memory(MU, 0.0, s);
        prop_assert!((m - j.memory).abs() <= 1024.0 * eps * (1.0 + mem_scale), "memory: {m} vs {}", j.memory);
    }
}

#[test]
fn names_kinds_and_lengths() {
    let a = Eq40::new(MU).unwrap();
    assert_eq!(a.n_params(), 9);
    let names: Vec<String> = (0..9).map(|i| a.param_name(i)).collect();
    assert_eq!(
        names,
        ["C1", "C2", "C3", "C4", "C5", "C6", "C7", "lambda", "omega"]
    );
    assert_eq!(a.param_kind(0), ParamKind::Coefficient);
    assert_eq!(a.param_kind(7), ParamKind::Rate);
    assert_eq!(a.param_kind(8), ParamKind::Frequency);
    let b = Eq40::with_fixed_omega(MU, 1.17).unwrap();
    assert_eq!(b.n_params(), 8);
}

#[test]
fn domain_errors_are_typed() {
    let a = Eq40::new(MU).unwrap();
    let st = InitialState { x0: 5.0, v0: 0.1 };
    let mut p = vec![0.0; 9];
    p[7] = 0.4;
    p[8] = 1.17;
    assert!(a.eval(&st, &p, 1.0).is_ok());
    let mut q = p.clone();
    q[7] = 0.0;
    assert_eq!(
        a.eval(&st, &q, 1.0),
        Err(AnsatzError::OutOfDomain {
            field: "lambda".into(),
            value: 0.0,
            domain: "must be > 0"
        })
    );
    q[7] = -1.0;
    assert!(matches!(
        a.eval(&st, &q, 1.0),
        Err(AnsatzError::OutOfDomain { .. })
    ));
    let mut q = p.clone();
    q[8] = -0.5;
    assert!(
        matches!(a.eval(&st, &q, 1.0), Err(AnsatzError::OutOfDomain { field, .. }) if field == "omega")
    );
    let mut q = p.clone();
    q[2] = f64::NAN;
    assert!(
        matches!(a.eval(&st, &q, 1.0), Err(AnsatzError::NotFinite { field, .. }) if field == "C3")
    );
    assert_eq!(
        a.eval(&st, &p[..8], 1.0),
        Err(AnsatzError::WrongLength {
            expected: 9,
            got: 8
        })
    );
    let mut g = vec![oham_model::Jet::default(); 3];
    assert_eq!(
        a.eval_grad(&st, &p, 1.0, &mut g),
        Err(AnsatzError::WrongLength {
            expected: 9,
            got: 3
        })
    );
    assert!(matches!(
        a.eval(&st, &p, f64::INFINITY),
        Err(AnsatzError::NotFinite { .. })
    ));
    assert!(matches!(
        a.eval(
            &InitialState {
                x0: f64::NAN,
                v0: 0.0
            },
            &p,
            1.0
        ),
        Err(AnsatzError::NotFinite { .. })
    ));
    assert!(matches!(
        Eq40::new(0.0),
        Err(AnsatzError::OutOfDomain { .. })
    ));
    assert!(matches!(
        Eq40::new(f64::NAN),
        Err(AnsatzError::NotFinite { .. })
    ));
    assert!(matches!(
        Eq40::with_fixed_omega(20.0, 0.0),
        Err(AnsatzError::OutOfDomain { .. })
    ));
}

/// A fixed value: with all C = 0, x̄ = A e^{−λs}(cos ωs − (ω/λ) sin ωs) (i.e. x0 = A e^{−λt} z0)
/// plus the s·cos3ωs term with K = v + ((ω²+λ²)/λ)A.
#[test]
fn zero_coefficients_value() {
    let a = Eq40::new(MU).unwrap();
    let (l, w) = (0.5f64, 1.5f64);
    let st = InitialState { x0: 2.0, v0: 0.3 };
    let p = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, l, w];
    let s = 1.3f64;
    let k = 0.3 + (w * w + l * l) / l * 2.0;
    let expect = 2.0 * (-l * s).exp() * ((w * s).cos() - w / l * (w * s).sin())
        + k * s * (3.0 * w * s).cos() * (-3.0 * l * s).exp();
    let got = a.eval(&st, &p, s).unwrap().x;
    assert!((got - expect).abs() < 1e-14, "{got} vs {expect}");
}
