//! The term algebra: exact operations and the stable memory convolution.

mod common;

use oham_ansatz::phi::{MAX_PHI, chi, kernel_error_bound, phi};
use oham_ansatz::{C64, Term, TermSum};
use proptest::prelude::*;

fn term() -> impl Strategy<Value = Term> {
    (
        -3.0..3.0f64,
        -3.0..3.0f64,
        0u32..=4,
        -60.0..2.0f64,
        0.0..30.0f64,
    )
        .prop_map(|(cr, ci, n, a, b)| Term::new(C64::new(cr, ci), n, C64::new(a, b)))
}

fn sum() -> impl Strategy<Value = TermSum> {
    prop::collection::vec(term(), 1..4).prop_map(TermSum::from_terms)
}

/// A forward error bound for `f.eval(t).0`: every term's magnitude `|c| tⁿ e^{Re(a) t}` times
/// `(n + 8 + |a t| + N)·ε`, `N` the number of terms (see `algebra_is_exact`).
fn forward_bound(f: &TermSum, t: f64) -> f64 {
    let n = f.terms().len() as f64;
    f.terms()
        .iter()
        .map(|x| {
            let mag = x.coef.abs() * t.powi(x.power as i32) * (x.exponent.re * t).exp();
            mag * (f64::from(x.power) + 8.0 + x.exponent.abs() * t + n)
        })
        .sum::<f64>()
        * f64::EPSILON
}

/// |value − reference| ≤ rel · ∫|integrand| (the condition-aware measure: the integral itself
/// may cancel to nearly zero); the reference is the resolved Gauss–Legendre rule.
#[track_caller]
fn check_memory(f: &TermSum, mu: f64, ta: f64, t: f64, rel: f64) {
    let got = f.memory(mu, ta, t);
    let df = f.derivative();
    let rate = mu
        + df.terms()
            .iter()
            .map(|x| x.exponent.abs())
            .fold(0.0, f64::max);
    let (q, l1) = common::integrate_resolved(
        |tau| mu * (-mu * (t - tau)).exp() * df.eval(tau).0,
        ta,
        t,
        rate,
    );
    assert!(
        (got - q).abs() <= rel * l1 + 1e-300,
        "memory {got} vs quadrature {q}, L1 {l1}, f = {f:?}, mu = {mu}, [{ta}, {t}]"
    );
}

/// `phi`, `chi` against [`common::kernel_reference`] on every index (see `phi_chi_match_quadrature`).
fn check_kernels(z: C64) -> Result<(), TestCaseError> {
    let mut p = [C64::ZERO; MAX_PHI];
    let mut c = [C64::ZERO; MAX_PHI];
    phi(z, &mut p);
    chi(z, &mut c);
    let eps = f64::EPSILON / 2.0;
    for (name, got, tail) in [("phi", &p, true), ("chi", &c, false)] {
        let reference = common::kernel_reference((z.re, z.im), MAX_PHI, tail);
        for (n, (&g, &((qr, qi), l1))) in got.iter().zip(&reference).enumerate() {
            let tol = (kernel_error_bound(n) + n as f64 + 10.0) * eps * l1;
            let err = (g.re - qr).hypot(g.im - qi);
            prop_assert!(
                err <= tol,
                "{name}_{n}({z:?}) = {g:?} vs reference {qr} + {qi}i: error {err:e} > {tol:e} (L1 {l1:e})"
            );
        }
    }
    Ok(())
}

/// The case that once failed against an adaptive Gauss–Kronrod reference (whose error
/// estimate the oscillation fooled, 60× over its own tolerance): z = 85.396 + 191.943i.
/// Our χ_6 there, −8.363045525856588e-15 − 3.8979256830268514e-14i, agrees with a 50-digit
/// evaluation to every printed digit.
#[test]
fn kernels_at_the_former_failure() {
    let z = C64::new(85.39586963334138, 191.94302051935173);
    check_kernels(z).unwrap();
    let mut c = [C64::ZERO; 7];
    chi(z, &mut c);
    let (re, im) = (-8.363_045_525_856_587e-15, -3.897_925_683_026_853e-14);
    assert!((c[6].re - re).hypot(c[6].im - im) <= 4.0 * f64::EPSILON * re.hypot(im));
}

/// The reference quadrature itself on closed forms: ∫u^k = 1/(k+1) (z = 0) and
/// χ_0(w) = (1 − e^{−w})/w at a large w.
#[test]
fn kernel_reference_is_exact_on_closed_forms() {
    for (k, ((re, im), l1)) in common::kernel_reference((0.0, 0.0), MAX_PHI, true)
        .into_iter()
        .enumerate()
    {
        let exact = 1.0 / (k as f64 + 1.0);
        let tol = (k as f64 + 10.0) * f64::EPSILON / 2.0 * exact;
        assert!(
            (re - exact).abs() <= tol && im == 0.0 && (l1 - exact).abs() <= tol,
            "k = {k}: {re}, {l1} vs {exact}"
        );
    }
    let w = C64::new(3.0, 700.0);
    let exact = (C64::ONE - (-w).exp()) * w.recip();
    let ((re, im), _) = common::kernel_reference((w.re, w.im), 1, false)[0];
    assert!((re - exact.re).hypot(im - exact.im) <= 1e-15 * exact.norm_sqr().sqrt());
}

proptest! {
    #![proptest_config(oham_testkit::config(300, 100_000))]

    /// The memory of random terms equals adaptive quadrature to 1e-11 (relative to ∫|integrand|),
    /// for t up to 10 and decay rates up to 60.
    #[test]
    fn memory_matches_quadrature(f in sum(), mu in 0.1..60.0f64, t in 0.0..10.0f64) {
        check_memory(&f, mu, 0.0, t, 1e-11);
    }

    /// Near-resonant exponents s = −μ + δ, |δ| from 1e-14 to 1e-2: no cancellation.
    #[test]
    fn memory_stable_when_s_plus_mu_near_zero(
        c in -3.0..3.0f64, n in 0u32..=4, mu in 0.5..60.0f64, e in -14.0..-2.0f64,
        dir in 0.0..std::f64::consts::TAU, t in 0.0..10.0f64,
    ) {
        let d = 10f64.powf(e);
        let f = TermSum::from_terms(vec![Term::new(C64::new(c, 0.5), n, C64::new(-mu + d * dir.cos(), d * dir.sin().abs()))]);
        check_memory(&f, mu, 0.0, t, 1e-11);
    }

    /// On a sub-interval [t_a, t].
    #[test]
    fn memory_on_subinterval(f in sum(), mu in 0.1..60.0f64, ta in 0.0..5.0f64, h in 0.0..5.0f64) {
        check_memory(&f, mu, ta, ta + h, 1e-11);
    }

    /// φ_k and χ_k, every index k < MAX_PHI, at random complex arguments with Re z ≥ 0 and
    /// |z| from ~1e-4 to ~900, agree with an independent compensated quadrature within the
    /// documented bound (phi.rs) plus the reference's own bound, both relative to ε·L1_k.
    #[test]
    fn phi_chi_match_quadrature(re in 0.0..200.0f64, im in -200.0..200.0f64, scale in -4.0..0.5f64) {
        let k = 10f64.powf(scale);
        check_kernels(C64::new(re * k, im * k))?;
    }

    /// derivative() is the derivative reported by eval().
    #[test]
    fn derivative_is_exact(f in sum(), t in 0.0..3.0f64) {
        let (_, d, dd) = f.eval(t);
        let g = f.derivative();
        let (gd, gdd, _) = g.eval(t);
        prop_assert!((gd - d).abs() <= 1e-12 * (1.0 + d.abs()));
        prop_assert!((gdd - dd).abs() <= 1e-12 * (1.0 + dd.abs()));
    }

    /// Product, canonical form, e^{kt} scaling and shifting are exact: the term sums they build
    /// evaluate to the same function, up to the rounding of evaluating term sums. That
    /// rounding is bounded by the terms' sizes, not by the value (which may cancel to nearly
    /// zero): a term `c tⁿ e^{a t}` is computed to `(n + 8)·ε` of its magnitude `|c| tⁿ e^{Re(a) t}`
    /// plus `ε·|a t|` from the rounding of the exponent `a t` (its real part scales the size, its
    /// imaginary part is the phase), and a sum of `N` terms adds `N·ε` of
    /// the magnitudes ([`forward_bound`]). Each side is held to the sum of both sides' bounds.
    #[test]
    fn algebra_is_exact(f in sum(), g in sum(), k in -2.0..2.0f64, t0 in 0.0..2.0f64, s in 0.0..2.0f64) {
        let (fv, gv) = (f.eval(s).0, g.eval(s).0);
        let (bf, bg) = (forward_bound(&f, s), forward_bound(&g, s));
        let p = f.mul(&g);
        // |fg − f̂ĝ| ≤ |f̂| bg + |ĝ| bf + bf bg
        let tol = forward_bound(&p, s) + fv.abs() * bg + gv.abs() * bf + bf * bg;
        prop_assert!((p.eval(s).0 - fv * gv).abs() <= tol, "product: {} vs {} (bound {tol:e})", p.eval(s).0, fv * gv);
        let c = f.canonical();
        prop_assert!((c.eval(s).0 - fv).abs() <= forward_bound(&c, s) + bf);
        let m = f.mul_exp(k);
        let e = (k * s).exp();
        prop_assert!((m.eval(s).0 - fv * e).abs() <= forward_bound(&m, s) + bf * e + 2.0 * f64::EPSILON * (fv * e).abs());
        let sh = f.shifted(t0);
        let fs = f.eval(t0 + s).0;
        // The shift expands (t0 + s)ⁿ binomially and folds e^{a t0} into the coefficients;
        // every expanded term is bounded by the unshifted term's magnitude at t0 + s.
        let n_max = f.terms().iter().map(|x| x.power).max().unwrap_or(0);
        let tol = forward_bound(&sh, s) + forward_bound(&f, t0 + s) * f64::from(n_max + 2);
        prop_assert!((sh.eval(s).0 - fs).abs() <= tol, "shift: {} vs {fs} (bound {tol:e})", sh.eval(s).0);
        let cube = f.mul(&f).mul(&f);
        // |f³ − f̂³| ≤ 3 f̂² bf + 3 |f̂| bf² + bf³
        let tol = forward_bound(&cube, s) + 3.0 * fv * fv * bf + 3.0 * fv.abs() * bf * bf + bf.powi(3);
        prop_assert!((cube.eval(s).0 - fv.powi(3)).abs() <= tol, "cube: {} vs {} (bound {tol:e})", cube.eval(s).0, fv.powi(3));
    }

    /// The exact convolution term sum agrees with the stable value away from resonance.
    #[test]
    fn convolve_terms_agree_with_value(f in sum(), a in -5.0..5.0f64, t in 0.0..3.0f64) {
        let exact = f.convolve(a).eval(t).0;
        let v = f.convolve_value(a, 0.0, t);
        let (_, l1) = common::integrate_rel(|x| (a * (t - x)).exp() * f.eval(x).0, 0.0, t, 1e-8);
        prop_assert!((exact - v).abs() <= 1e-9 * (l1 + 1.0));
    }

    /// ∂/∂s of a term sum (d_exponent) matches a finite difference in the rate and the frequency.
    #[test]
    fn exponent_derivative(f in sum(), t in 0.0..3.0f64) {
        let h = 1e-6;
        let bump = |d: C64| TermSum::from_terms(f.terms().iter().map(|x| Term::new(x.coef, x.power, x.exponent + d)).collect());
        let dre = (bump(C64::real(h)).eval(t).0 - bump(C64::real(-h)).eval(t).0) / (2.0 * h);
        let dim = (bump(C64::new(0.0, h)).eval(t).0 - bump(C64::new(0.0, -h)).eval(t).0) / (2.0 * h);
        let are = f.d_exponent(|_| C64::ONE).eval(t).0;
        let aim = f.d_exponent(|_| C64::I).eval(t).0;
        let per_term: f64 = f.terms().iter().map(|x| x.d_rate().eval(t).0).sum();
        let per_term_im: f64 = f.terms().iter().map(|x| x.d_frequency().eval(t).0).sum();
        prop_assert!((per_term - are).abs() <= 1e-12 * (1.0 + are.abs()));
        prop_assert!((per_term_im - aim).abs() <= 1e-12 * (1.0 + aim.abs()));
        let scale: f64 = 1.0 + f.terms().iter().map(|x| x.coef.abs() * t.powi(x.power as i32 + 1) * (x.exponent.re * t).exp()).sum::<f64>();
        prop_assert!((dre - are).abs() <= 1e-7 * scale);
        prop_assert!((dim - aim).abs() <= 1e-7 * scale);
    }
}

/// Fixed values: φ_0(z) = (1 − e^{−z})/z and the exact memory of e^{−μt} (resonant case):
/// f = e^{−μt}, f' = −μ e^{−μt}, memory = −μ² t e^{−μt}.
#[test]
fn fixed_values() {
    let mut p = [C64::ZERO; 3];
    phi(C64::real(2.0), &mut p);
    assert!((p[0].re - (1.0 - (-2.0f64).exp()) / 2.0).abs() < 1e-16);
    assert!((p[1].re - (1.0 - p[0].re) / 2.0).abs() < 1e-16);
    phi(C64::ZERO, &mut p);
    assert_eq!(p.map(|x| x.re), [1.0, 0.5, 1.0 / 3.0]);
    let mu = 20.0;
    let f = TermSum::from_terms(vec![Term::cos(1.0, 0, -mu, 0.0)]);
    for t in [0.0, 0.01, 0.5, 3.0, 10.0] {
        let expect = -mu * mu * t * (-mu * t).exp();
        let got = f.memory(mu, 0.0, t);
        assert!(
            (got - expect).abs() <= 1e-15 * expect.abs().max(1e-300),
            "{got} vs {expect}"
        );
    }
}
