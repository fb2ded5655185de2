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
//! are computed **upwards** from `φ_0 = −expm1(−z)/z` (no cancellation when `z → 0` or when
//! `σ + μ ≈ 0`), and indices `k > |z|` **downwards** from the top index, which is summed by its
//! power series
//!
//! ```text
//! φ_n(z) = Σ_j (−z)^j n!/(n+j+1)!,      χ_n(w) = e^{−w} Σ_j w^j n!/(n+j+1)!,
//! ```
//!
//! whose term ratio `|z|/(n+j+2)` is below one there. Every step of either sweep is then
//! non-amplifying. For `|z| < 1` everything comes from the series and the downward sweep.

use crate::complex::C64;

/// Largest number of entries the kernel routines fill (indices `0..MAX_PHI`).
pub const MAX_PHI: usize = 24;

/// Power series `Σ_j (sign·z)^j n!/(n+j+1)!` (sign = −1 gives `φ_n(z)`, +1 the bracket of
/// `χ_n`). Only called with `|z| < n + 1`, where the terms decrease geometrically.
fn series(z: C64, n: usize, sign: f64) -> C64 {
    let x = z.scale(sign);
    let mut term = C64::real(1.0 / (n as f64 + 1.0));
    let mut sum = term;
    for j in 1..400 {
        term = term * x / (n + j + 1) as f64;
        sum += term;
        if term.abs() <= 1e-17 * sum.abs() {
            break;
        }
    }
    sum
}

/// `out[k] = φ_k(z) = ∫0^1 u^k e^{−z(1−u)} du` for `k = 0..out.len()`; intended for `Re z ≥ 0`.
pub fn phi(z: C64, out: &mut [C64]) {
    let Some(n) = out.len().checked_sub(1) else {
        return;
    };
    let r = z.abs();
    let mut start = 0;
    if r >= 1.0 {
        let kf = (r.floor() as usize).min(n);
        out[0] = -(-z).exp_m1() / z;
        let zi = z.recip();
        for k in 1..=kf {
            out[k] = (C64::ONE - out[k - 1].scale(k as f64)) * zi;
        }
        start = kf + 1;
    }
    if start <= n {
        out[n] = series(z, n, -1.0);
        for k in (start..n).rev() {
            out[k] = (C64::ONE - z * out[k + 1]) / (k + 1) as f64;
        }
    }
}

/// `out[k] = χ_k(w) = ∫0^1 u^k e^{−wu} du` for `k = 0..out.len()`; intended for `Re w ≥ 0`.
pub fn chi(w: C64, out: &mut [C64]) {
    let Some(n) = out.len().checked_sub(1) else {
        return;
    };
    let r = w.abs();
    let ew = (-w).exp();
    let mut start = 0;
    if r >= 1.0 {
        let kf = (r.floor() as usize).min(n);
        out[0] = -(-w).exp_m1() / w;
        let wi = w.recip();
        for k in 1..=kf {
            out[k] = (out[k - 1].scale(k as f64) - ew) * wi;
        }
        start = kf + 1;
    }
    if start <= n {
        out[n] = ew * series(w, n, 1.0);
        for k in (start..n).rev() {
            out[k] = (w * out[k + 1] + ew) / (k + 1) as f64;
        }
    }
}

/// `out[k] = J_k(h) = ∫0^h e^{a(h−τ)} τ^k e^{στ} dτ` for `k = 0..out.len()` (at most
/// [`MAX_PHI`]), given `e_sigma_h = e^{σh}`. Exact closed form, stable for every `σ`, `a`, `h`
/// (see the module docs).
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
