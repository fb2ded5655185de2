//! The kernel functions of the exact memory convolution.
//!
//! For a monomial-exponential `τ^n e^{στ}` and a real kernel rate `a` (the memory uses `a = −μ`),
//!
//! ```text
//! J_n(h) = ∫0^h e^{a(h−τ)} τ^n e^{στ} dτ = h^{n+1} e^{σh} φ_n(z),      z = (σ − a) h,
//! φ_n(z) = ∫0^1 u^n e^{−z(1−u)} du,
//! ```
//!
//! and, equivalently, `J_n(h) = h^{n+1} e^{ah} χ_n(−z)` with `χ_n(w) = ∫0^1 u^n e^{−wu} du`.
//! We evaluate `φ_n` when `Re z ≥ 0` and `χ_n(−z)` otherwise, so the exponential inside the
//! integral never grows and nothing overflows: with decay rate 60, `μ = 20` and `h = 10` the
//! naive `e^{−z}` would be `e^{400}`.
//!
//! Both families satisfy a two-term recurrence (integration by parts),
//!
//! ```text
//! φ_k = (1 − k φ_{k−1}) / z,          χ_k = (k χ_{k−1} − e^{−w}) / w,
//! ```
//!
//! which amplifies errors by `k/|z|` going up and by `|z|/k` going down. So indices `k ≤ |z|`
//! are computed **upwards** from `φ_0 = (1 − e^{−z})/z` (used only for `|z| ≥ 1`, so no
//! cancellation when `z → 0`, i.e. when `σ + μ ≈ 0` or `h → 0`), and indices `k > |z|`
//! **downwards** from the top index, which is summed by its power series
//!
//! ```text
//! φ_n(z) = Σ_j (−z)^j n!/(n+j+1)!,      χ_n(w) = e^{−w} Σ_j w^j n!/(n+j+1)!,
//! ```
//!
//! whose term ratio `|z|/(n+j+2)` is below one there. Every step of either sweep is then
//! non-amplifying. For `|z| < 1` everything comes from the series and the downward sweep.
//!
//! ## Accuracy
//! The natural measure is the L1 norm of the integrand, `L_k = ∫0^1 u^k |e^{−z(1−u)}| du =
//! ∫0^1 u^k e^{−x(1−u)} du` (`x = Re z ≥ 0`; for `χ_k`, `∫0^1 u^k e^{−xu} du`): the integral
//! itself may cancel to far below it, and no method that sees the integrand only through
//! rounded values can do better than a few `ε·L_k`. To first order in `ε = 2^{−53}`,
//!
//! ```text
//! |φ̂_k − φ_k| ≤ (40 k + 40)·ε·L_k,      |χ̂_k − χ_k| ≤ (40 k + 40)·ε·L_k,    k < MAX_PHI,
//! ```
//!
//! ([`kernel_error_bound`]), for every `z` with `Re z ≥ 0`, at any `|z|`. The argument:
//!
//! * **One step adds at most `14 ε L_k`.** A step rounds a real scaling, a complex
//!   subtraction, Smith's reciprocal (`≤ 3ε`, computed once) and a complex product (`≤ √5 ε`).
//!   The quantities it rounds are bounded by the L1 recurrences `k L_{k−1} = 1 − x L_k` (φ)
//!   and `k L_{k−1} = x L_k + e^{−x}` (χ), and the small-`|z|` end by the lower bounds
//!   `L_k ≥ 1/(x + k + 2)` (Jensen's inequality for the density `(k+1)u^k`) and
//!   `L_k ≥ e^{−x}/(k+1)`; with `k ≤ |z|` upwards these give the constant.
//! * **Carried errors are not amplified.** Upwards (`k ≤ |z|`) the recurrence multiplies the
//!   carried error by `k/|z| ≤ 1`; downwards (`k + 1 > |z|`) by `|z|/(k + 1) < 1`. Measured
//!   against `L_k` instead of absolutely, the factor is at most `1 + 1/|z|` per step, at most
//!   `e` over the `≤ |z|` upward steps. So the errors add: `e · 14 · (k + 1) < 40 (k + 1)`.
//! * **The starts.** `φ_0 = (1 − e^{−z})/z` and `χ_0` round like one step (`e^{−z}` is
//!   correctly reduced by the caller's `exp`/`sin_cos`, whatever `|Im z|`). The series start at
//!   the top index has terms of ratio `|z|/(n + j + 2) < 1`; its sum of moduli
//!   `∫ u^n e^{|z|(1−u)} du` exceeds `L_n` by at most a factor of about `√n` (at
//!   `|z| ≈ n + 1`), well inside the bound for `n < MAX_PHI`.
//!
//! The bound is a worst case: typical errors are a few `ε·L_k`. The property test
//! `phi_chi_match_quadrature` (oham-ansatz `tests/terms.rs`) checks it against an independent
//! compensated Gauss–Legendre reference at random `z` with `|z|` up to about 900, on every
//! index `k < MAX_PHI`.

use crate::complex::C64;

/// Largest number of entries the kernel routines fill (indices `0..MAX_PHI`).
pub const MAX_PHI: usize = 24;

/// The documented first-order error bound of [`phi`] and [`chi`] at index `k`, relative to
/// `ε·L_k` with `L_k` the L1 norm of the integrand (see the module docs): `40 (k + 1)`.
pub fn kernel_error_bound(k: usize) -> f64 {
    40.0 * (k as f64 + 1.0)
}

/// Largest number of monomial jets (`s^0 … s^{MAX_JETS−1}`) one exponent group evaluates.
pub(crate) const MAX_JETS: usize = 12;

/// `INV[k] = 1/k` (correctly rounded, exactly what `1.0 / k as f64` gives at run time; entry 0
/// unused): the kernels' recurrences and series divide by small integers on their critical
/// path, and a table lookup takes the division off it without changing a bit.
static INV: [f64; 512] = {
    let mut t = [0.0; 512];
    let mut k = 1;
    while k < 512 {
        t[k] = 1.0 / k as f64;
        k += 1;
    }
    t
};

/// `1/k` from [`INV`], or by division beyond it.
#[inline]
fn inv(k: usize) -> f64 {
    match INV.get(k) {
        Some(&v) => v,
        None => 1.0 / k as f64,
    }
}

/// Power series `Σ_j (sign·z)^j n!/(n+j+1)!` (sign = −1 gives `φ_n(z)`, +1 the bracket of
/// `χ_n`). Only called with `|z| < n + 1`, where the terms decrease geometrically.
fn series(z: C64, n: usize, sign: f64) -> C64 {
    let x = z.scale(sign);
    let mut term = C64::real(inv(n + 1));
    let mut sum = term;
    for j in 1..400 {
        term = (term * x).scale(inv(n + j + 1));
        sum += term;
        if term.norm_sqr() <= 1e-34 * sum.norm_sqr() {
            break;
        }
    }
    sum
}

/// `out[k] = φ_k(z) = ∫0^1 u^k e^{−z(1−u)} du` for `k = 0..out.len()`; intended for `Re z ≥ 0`.
pub fn phi(z: C64, out: &mut [C64]) {
    phi_with(z, (-z).exp(), out);
}

/// As [`phi`], with `e^{−z}` supplied by the caller (so shared exponentials are computed once).
/// For `|z| ≥ 1`, `φ_0 = (1 − e^{−z})/z` has no cancellation except near the zeros
/// `z = 2πik` of `1 − e^{−z}`, where its absolute error stays at rounding level; for `|z| < 1`
/// `φ_0` comes from the series and the downward sweep, never from `1 − e^{−z}`.
pub(crate) fn phi_with(z: C64, ez: C64, out: &mut [C64]) {
    let Some(n) = out.len().checked_sub(1) else {
        return;
    };
    // |z| without hypot (the cost matters here; an overflow to ∞ only selects the upward sweep)
    let r = z.norm_sqr().sqrt();
    let mut start = 0;
    if r >= 1.0 {
        let kf = (r.floor() as usize).min(n);
        let zi = z.recip();
        out[0] = (C64::ONE - ez) * zi;
        for k in 1..=kf {
            out[k] = (C64::ONE - out[k - 1].scale(k as f64)) * zi;
        }
        start = kf + 1;
    }
    if start <= n {
        out[n] = series(z, n, -1.0);
        for k in (start..n).rev() {
            out[k] = (C64::ONE - z * out[k + 1]).scale(inv(k + 1));
        }
    }
}

/// `out[k] = χ_k(w) = ∫0^1 u^k e^{−wu} du` for `k = 0..out.len()`; intended for `Re w ≥ 0`.
pub fn chi(w: C64, out: &mut [C64]) {
    chi_with(w, (-w).exp(), out);
}

/// As [`chi`], with `e^{−w}` supplied by the caller.
pub(crate) fn chi_with(w: C64, ew: C64, out: &mut [C64]) {
    let Some(n) = out.len().checked_sub(1) else {
        return;
    };
    let r = w.norm_sqr().sqrt();
    let mut start = 0;
    if r >= 1.0 {
        let kf = (r.floor() as usize).min(n);
        let wi = w.recip();
        out[0] = (C64::ONE - ew) * wi;
        for k in 1..=kf {
            out[k] = (out[k - 1].scale(k as f64) - ew) * wi;
        }
        start = kf + 1;
    }
    if start <= n {
        out[n] = ew * series(w, n, 1.0);
        for k in (start..n).rev() {
            out[k] = (w * out[k + 1] + ew).scale(inv(k + 1));
        }
    }
}

/// The exponentials one exponent group needs at one `s`: `e^{σs}`, and the branch data of
/// [`conv_monomials_pre`]. Built from `e^{−ρs}` and the unit phasor `e^{ibs}` of `σ = −ρ + ib`,
/// so groups sharing a frequency share one `sin_cos`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GroupExp {
    pub sigma: C64,
    /// `e^{σs}`.
    pub e: C64,
    z: C64,
    /// `e^{−z}` if `Re z ≥ 0`, else `e^{z}`.
    ez: C64,
    /// `e^{σs}` if `Re z ≥ 0`, else `e^{as}`.
    factor: C64,
}

impl GroupExp {
    /// For `σ = −ρ + ib` (with `unit = e^{ibs}`), kernel rate `a` (the memory: `a = −μ`), at `s`.
    pub fn new(rho: f64, b: f64, unit: C64, a: f64, s: f64) -> Self {
        let sigma = C64::new(-rho, b);
        let e = unit.scale((-rho * s).exp());
        let z = (sigma - C64::real(a)).scale(s);
        if z.re >= 0.0 {
            Self {
                sigma,
                e,
                z,
                ez: unit.conj().scale((-z.re).exp()),
                factor: e,
            }
        } else {
            Self {
                sigma,
                e,
                z,
                ez: unit.scale(z.re.exp()),
                factor: C64::real((a * s).exp()),
            }
        }
    }
}

/// `out[k] = J_k(s)` as [`conv_monomials`], from precomputed exponentials.
pub(crate) fn conv_monomials_pre(g: &GroupExp, s: f64, out: &mut [C64]) {
    if g.z.re >= 0.0 {
        phi_with(g.z, g.ez, out);
    } else {
        chi_with(-g.z, g.ez, out);
    }
    let mut hp = g.factor.scale(s);
    for o in out.iter_mut() {
        *o *= hp;
        hp = hp.scale(s);
    }
}

/// `out[k] = J_k(h) = ∫0^h e^{a(h−τ)} τ^k e^{στ} dτ` for `k = 0..out.len()`, given
/// `e_sigma_h = e^{σh}`. Exact closed form, stable for every `σ`, `a`, `h` (see the module docs).
pub fn conv_monomials(sigma: C64, a: f64, h: f64, e_sigma_h: C64, out: &mut [C64]) {
    let z = (sigma - C64::real(a)).scale(h);
    let factor = if z.re >= 0.0 {
        phi(z, out);
        e_sigma_h
    } else {
        chi(-z, out);
        C64::real((a * h).exp())
    };
    let mut hp = factor.scale(h);
    for o in out.iter_mut() {
        *o *= hp;
        hp = hp.scale(h);
    }
}
