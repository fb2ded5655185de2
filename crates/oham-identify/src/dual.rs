//! Forward-mode derivatives for the laws' states: the numbers the integrators of
//! [`crate::laws`] run on.
//!
//! A [`Dual<N>`] is `v + Σ_k d_k ε_k` with `ε_j ε_k = 0`: every operation applies the chain
//! rule to the `N` derivative components, so running an integrator on duals seeded with
//! `d_k = ∂θ_k/∂u_j` computes, beside the state, its exact sensitivities to the parameters
//! *of the discrete scheme itself* — for the exact integrators (memory, Bingham body) the
//! exact sensitivities of the state, switch instants included (they are closed-form functions
//! of the parameters and are differentiated as such); for Bouc–Wen's Dormand–Prince steps the sensitivity
//! ODE `∂z/∂θ` integrated by the same stages (internal differentiation, Bock 1981). Branches
//! (elastic or plastic, the sign of `z`) are taken on the values, so the derivative is that of
//! the branch taken: exact wherever the map is differentiable, one-sided at a switch.
//!
//! [`Real`] is what the integrators need; `f64` implements it with the plain operations, so
//! an integrator instantiated at `f64` is the value-only computation, operation for
//! operation.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The scalar operations the laws' integrators use.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant (zero derivatives).
    fn cst(v: f64) -> Self;
    /// The value.
    fn val(self) -> f64;
    /// `e^x`.
    fn exp(self) -> Self;
    /// `ln x`.
    fn ln(self) -> Self;
    /// `e^x − 1` without cancellation.
    fn exp_m1(self) -> Self;
    /// `|x|`, the derivative of the branch of the value's sign (`+` at 0).
    fn abs(self) -> Self {
        if self.val() < 0.0 { -self } else { self }
    }
    /// `|x|^e` for `x ≠ 0`, and 0 at `x = 0` (with zero derivatives: the limit for `e > 1`).
    fn abs_pow(self, e: Self) -> Self;
    /// The values of `v` as they stand where the scalars are plain values (no copy), else
    /// `None`.
    fn as_values(v: &[Self]) -> Option<&[f64]> {
        let _ = v;
        None
    }
    /// `x` for `x ≥ 0`, else the constant 0.
    fn max0(self) -> Self {
        if self.val() >= 0.0 {
            self
        } else {
            Self::cst(0.0)
        }
    }
}

impl Real for f64 {
    fn cst(v: f64) -> Self {
        v
    }
    fn as_values(v: &[Self]) -> Option<&[f64]> {
        Some(v)
    }
    fn val(self) -> f64 {
        self
    }
    fn exp(self) -> Self {
        f64::exp(self)
    }
    fn ln(self) -> Self {
        f64::ln(self)
    }
    fn exp_m1(self) -> Self {
        f64::exp_m1(self)
    }
    fn abs(self) -> Self {
        f64::abs(self)
    }
    fn abs_pow(self, e: Self) -> Self {
        if self == 0.0 {
            0.0
        } else {
            // e^{e ln|x|}: one logarithm and one exponential, cheaper than `powf`.
            (e * self.abs().ln()).exp()
        }
    }
    fn max0(self) -> Self {
        self.max(0.0)
    }
}

/// A value with `N` first derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual<const N: usize> {
    /// The value.
    pub v: f64,
    /// `∂v/∂u_k`.
    pub d: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// The variable `v` with derivative `seed` in component `k` (the others 0).
    pub fn var(v: f64, k: usize, seed: f64) -> Self {
        let mut d = [0.0; N];
        if k < N {
            d[k] = seed;
        }
        Dual { v, d }
    }

    /// `f(v)` with `f'(v) = df`: the chain rule.
    #[inline]
    fn chain(self, v: f64, df: f64) -> Self {
        Dual {
            v,
            d: self.d.map(|x| x * df),
        }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        let mut d = self.d;
        for (a, b) in d.iter_mut().zip(o.d) {
            *a += b;
        }
        Dual { v: self.v + o.v, d }
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        let mut d = self.d;
        for (a, b) in d.iter_mut().zip(o.d) {
            *a -= b;
        }
        Dual { v: self.v - o.v, d }
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        let mut d = self.d;
        for (a, b) in d.iter_mut().zip(o.d) {
            *a = *a * o.v + self.v * b;
        }
        Dual { v: self.v * o.v, d }
    }
}

impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let q = self.v / o.v;
        let inv = 1.0 / o.v;
        let mut d = self.d;
        for (a, b) in d.iter_mut().zip(o.d) {
            *a = (*a - q * b) * inv;
        }
        Dual { v: q, d }
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Dual {
            v: -self.v,
            d: self.d.map(|x| -x),
        }
    }
}

impl<const N: usize> Add<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn add(self, o: f64) -> Self {
        Dual {
            v: self.v + o,
            d: self.d,
        }
    }
}

impl<const N: usize> Sub<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn sub(self, o: f64) -> Self {
        Dual {
            v: self.v - o,
            d: self.d,
        }
    }
}

impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn mul(self, o: f64) -> Self {
        Dual {
            v: self.v * o,
            d: self.d.map(|x| x * o),
        }
    }
}

impl<const N: usize> Div<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn div(self, o: f64) -> Self {
        let inv = 1.0 / o;
        Dual {
            v: self.v / o,
            d: self.d.map(|x| x * inv),
        }
    }
}

impl<const N: usize> Real for Dual<N> {
    fn cst(v: f64) -> Self {
        Dual { v, d: [0.0; N] }
    }
    fn val(self) -> f64 {
        self.v
    }
    fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e)
    }
    fn ln(self) -> Self {
        self.chain(self.v.ln(), 1.0 / self.v)
    }
    fn exp_m1(self) -> Self {
        self.chain(self.v.exp_m1(), self.v.exp())
    }
    fn abs_pow(self, e: Self) -> Self {
        if self.v == 0.0 {
            return Self::cst(0.0);
        }
        let la = self.v.abs().ln();
        let p = (e.v * la).exp();
        // ∂|x|^e = e |x|^e / x · ∂x + |x|^e ln|x| · ∂e.
        let dx = e.v * p / self.v;
        let de = p * la;
        let mut d = self.d;
        for (s, t) in d.iter_mut().zip(e.d) {
            *s = dx * *s + de * t;
        }
        Dual { v: p, d }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every operation's derivative against a central difference of the `f64` operation
    /// (step 1e-6: truncation ~1e-12 relative, rounding ~1e-10).
    #[test]
    fn derivatives_match_central_differences() {
        let f = |x: Dual<2>, y: Dual<2>| {
            ((x * y + 3.0) / (y - 0.5)).exp_m1() + (x / 2.0).ln() * 0.3 - (-x).exp()
                + x.abs_pow(y)
                + (-y).abs_pow(x).max0()
        };
        let g = |x: f64, y: f64| {
            ((x * y + 3.0) / (y - 0.5)).exp_m1() + (x / 2.0).ln() * 0.3 - (-x).exp()
                + x.abs_pow(y)
                + (-y).abs_pow(x).max0()
        };
        let (x0, y0) = (0.7, 1.3);
        let r = f(Dual::var(x0, 0, 1.0), Dual::var(y0, 1, 1.0));
        assert_eq!(r.v, g(x0, y0));
        let h = 1e-6;
        let dx = (g(x0 + h, y0) - g(x0 - h, y0)) / (2.0 * h);
        let dy = (g(x0, y0 + h) - g(x0, y0 - h)) / (2.0 * h);
        assert!(
            (r.d[0] - dx).abs() < 1e-8 * (1.0 + dx.abs()),
            "{} {dx}",
            r.d[0]
        );
        assert!(
            (r.d[1] - dy).abs() < 1e-8 * (1.0 + dy.abs()),
            "{} {dy}",
            r.d[1]
        );
    }
}
