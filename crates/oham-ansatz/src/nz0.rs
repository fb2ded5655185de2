//! `N(z0)`, derived mechanically from the operator (35) and the initial approximation (37).
//!
//! With `z0 = cos ωt − (ω/λ) sin ωt` (37) one has `z0' − λ z0 = −((ω²+λ²)/λ) cos ωt`, so for
//! `λ > 0` the switch of (35) is `sgn(z0' − λ z0) = −sgn(cos ωt)`, replaced by the truncated
//! series `−(4/π) Σ_{k<n} (−1)^k cos((2k+1)ωt)/(2k+1)` ([`oham_model::SgnSeries`]). Every other
//! piece of (35) is exact term algebra:
//!
//! ```text
//! N(z0) = −2λ z0' + (λ² + 2μc + 1 − ω²) z0 − 2cμ² ∫0^t e^{(λ−μ)(t−τ)} z0(τ) dτ
//!         + α A² e^{−2λt} z0³ + (β/|A|) e^{λt} sgn(z0' − λz0) + (f0/A) e^{λt} − 2cμ e^{(λ−μ)t}   (35)
//! ```
//!
//! [`printed_eq38`] transcribes the paper's (38) as printed, so the two can be compared term by
//! term ([`compare_with_eq38`]).

use crate::complex::C64;
use crate::eq40::check_positive;
use crate::error::AnsatzError;
use crate::terms::{Term, TermSum};
use oham_model::{Case, SgnSeries};
use std::f64::consts::PI;

/// Eq. (37): `z0(t) = cos ωt − (ω/λ) sin ωt = Re[(1 + iω/λ) e^{iωt}]`.
pub fn z0_terms(lambda: f64, omega: f64) -> TermSum {
    TermSum::from_terms(vec![Term::new(
        C64::new(1.0, omega / lambda),
        0,
        C64::new(0.0, omega),
    )])
}

fn check(case: &Case, lambda: f64, omega: f64) -> Result<(), AnsatzError> {
    check_positive("lambda", lambda)?;
    check_positive("omega", omega)?;
    if case.a() == 0.0 {
        return Err(AnsatzError::OutOfDomain {
            field: "A".into(),
            value: case.a(),
            domain: "A != 0 (eq. (31) divides by A)",
        });
    }
    Ok(())
}

/// `N(z0)` of eq. (35) at `z0` of (37) as an exact, canonical term sum, with the sgn replaced by
/// `series` (n terms). The result is the real part of the sum (see [`TermSum`]).
///
/// # Errors
/// [`AnsatzError::OutOfDomain`] / [`AnsatzError::NotFinite`] for `λ ≤ 0`, `ω ≤ 0` (the
/// identity `sgn(z0' − λz0) = −sgn(cos ωt)` needs `λ > 0`) or `A = 0`.
pub fn n_of_z0(
    case: &Case,
    lambda: f64,
    omega: f64,
    series: SgnSeries,
) -> Result<TermSum, AnsatzError> {
    check(case, lambda, omega)?;
    let p = case.params();
    let (l, w, a) = (lambda, omega, case.a());
    let (c, mu) = (p.c(), p.mu());
    let z0 = z0_terms(l, w);
    let dz0 = z0.derivative();
    let kernel = z0.convolve(l - mu);
    let cube = z0.mul(&z0).mul(&z0).mul_exp(-2.0 * l);
    // sgn(z0' − λ z0) = −sgn(cos ωt) ≈ −Σ b_k cos((2k+1)ωt)
    let sgn = TermSum::from_terms(
        series
            .terms()
            .map(|(h, b)| Term::cos(-b, 0, l, h as f64 * w))
            .collect(),
    );
    let forcing = TermSum::from_terms(vec![
        Term::cos(p.f0() / a, 0, l, 0.0),
        Term::cos(-2.0 * c * mu, 0, l - mu, 0.0),
    ]);
    let n = dz0
        .scale(-2.0 * l)
        .add(&z0.scale(l * l + 2.0 * mu * c + 1.0 - w * w))
        .add(&kernel.scale(-2.0 * c * mu * mu))
        .add(&cube.scale(p.alpha() * a * a))
        .add(&sgn.scale(p.beta() / a.abs()))
        .add(&forcing);
    Ok(n.canonical())
}

/// Eq. (38) **as printed** in the paper (including its misprints), as a canonical term sum with
/// the sgn series truncated after `series.len()` terms. Only for comparison with [`n_of_z0`].
///
/// # Errors
/// As [`n_of_z0`].
pub fn printed_eq38(
    case: &Case,
    lambda: f64,
    omega: f64,
    series: SgnSeries,
) -> Result<TermSum, AnsatzError> {
    check(case, lambda, omega)?;
    let p = case.params();
    let (l, w, a) = (lambda, omega, case.a());
    let (c, mu, al, be, f0) = (p.c(), p.mu(), p.alpha(), p.beta(), p.f0());
    let den = l * (w * w + (mu - l) * (mu - l));
    let cos1 = (l * (1.0 + l * l + w * w + 2.0 * mu * c)
        - 2.0 * mu * mu * c * (w * w - l * l + l * mu))
        / den;
    let sin1 = (w * (l * l + w * w - 2.0 * mu * c - 1.0) * (l * l + w * w + l * l - 2.0 * mu * l)
        + 2.0 * mu * mu * c * w * (mu - 2.0 * l))
        / den;
    let emu = (2.0 * mu * mu * c * (w * w - l * l)
        - 2.0 * mu * c * l * (w * w + l * l - 2.0 * l * mu))
        / den;
    let k = al * a * a / 4.0;
    let mut t = vec![
        Term::cos(cos1, 0, 0.0, w),
        Term::sin(sin1, 0, 0.0, w),
        Term::cos(emu, 0, l - mu, 0.0),
        Term::cos(f0 / a, 0, l, 0.0),
        Term::cos(k * 3.0 * (w * w + l * l) / (l * l), 0, -2.0 * l, w),
        Term::sin(k * 3.0 * w * (w * w + l * l) / (l * l * l), 0, -2.0 * l, w),
        Term::cos(k * (l * l - 3.0 * w * w) / (l * l), 0, -2.0 * l, 3.0 * w),
        Term::sin(
            k * w * (w * w - 3.0 * l * l) / (l * l * l),
            0,
            -2.0 * l,
            3.0 * w,
        ),
    ];
    for (h, _) in series.terms() {
        let kk = (h - 1) / 2;
        let sign = if kk % 2 == 0 { 1.0 } else { -1.0 };
        t.push(Term::cos(
            -4.0 * be / (l * a) * sign / h as f64,
            0,
            l,
            h as f64 * w,
        ));
    }
    Ok(TermSum::from_terms(t).canonical())
}

/// One shape of a term sum: `t^power e^{rate·t}` times `cos`/`sin` of `frequency·t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TermShape {
    /// Power of `t`.
    pub power: u32,
    /// Exponential rate `Re s`.
    pub rate: f64,
    /// Angular frequency `Im s ≥ 0`.
    pub frequency: f64,
}

/// The distinct shapes of a canonical term sum (one per term).
pub fn shapes(sum: &TermSum) -> Vec<TermShape> {
    sum.canonical()
        .terms()
        .iter()
        .map(|t| TermShape {
            power: t.power,
            rate: t.exponent.re,
            frequency: t.exponent.im,
        })
        .collect()
}

/// A coefficient of `cos` or `sin` of one shape, as derived and as printed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disagreement {
    /// The shape.
    pub shape: TermShape,
    /// `true` for the `sin` coefficient, `false` for `cos` (or the pure exponential).
    pub sine: bool,
    /// Derived coefficient (from [`n_of_z0`]).
    pub derived: f64,
    /// Printed coefficient (from [`printed_eq38`]).
    pub printed: f64,
}

/// The real coefficients (cos, sin) of `Re(c t^n e^{(a+ib)t})`: `(Re c, −Im c)`.
fn cos_sin(c: C64) -> (f64, f64) {
    (c.re, -c.im)
}

/// Every `cos`/`sin` coefficient on which [`n_of_z0`] and [`printed_eq38`] differ by more than
/// `rel` (relative to the larger magnitude), shape by shape.
///
/// # Errors
/// As [`n_of_z0`].
pub fn compare_with_eq38(
    case: &Case,
    lambda: f64,
    omega: f64,
    series: SgnSeries,
    rel: f64,
) -> Result<Vec<Disagreement>, AnsatzError> {
    let d = n_of_z0(case, lambda, omega, series)?;
    let p = printed_eq38(case, lambda, omega, series)?;
    let find = |s: &TermSum, t: &Term| {
        s.terms()
            .iter()
            .find(|u| {
                u.power == t.power
                    && (u.exponent - t.exponent).abs() <= 1e-12 * t.exponent.abs().max(1.0)
            })
            .map_or(C64::ZERO, |u| u.coef)
    };
    let mut keys: Vec<Term> = d.terms().to_vec();
    for t in p.terms() {
        if find(&d, t) == C64::ZERO {
            keys.push(*t);
        }
    }
    let mut out = Vec::new();
    for t in &keys {
        let (dc, ds) = cos_sin(find(&d, t));
        let (pc, ps) = cos_sin(find(&p, t));
        let shape = TermShape {
            power: t.power,
            rate: t.exponent.re,
            frequency: t.exponent.im,
        };
        for (sine, a, b) in [(false, dc, pc), (true, ds, ps)] {
            if (a - b).abs() > rel * a.abs().max(b.abs()) {
                out.push(Disagreement {
                    shape,
                    sine,
                    derived: a,
                    printed: b,
                });
            }
        }
    }
    Ok(out)
}

/// `4/π`, the sgn-series prefactor that (38) prints as `4/λ`.
pub const FOUR_OVER_PI: f64 = 4.0 / PI;
