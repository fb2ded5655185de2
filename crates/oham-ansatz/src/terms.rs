//! The term algebra: finite sums of `c · t^n · e^{s t}` with complex `c` and `s`.
//!
//! A [`TermSum`] `Σ_j c_j t^{n_j} e^{s_j t}` stands for the **real part** of the sum, so
//! `c t^n e^{(a+ib)t}` is `t^n e^{at} (Re c · cos bt − Im c · sin bt)`. This is the natural
//! home of every function in the paper: `z0` (37), `N(z0)` (38), `z1` (39) and `x̄` (40) are all
//! such sums. The algebra is exact: derivative, product (for `x³`), multiplication by `e^{kt}`,
//! re-expansion about a new origin, and the convolutions with an exponential kernel.
//!
//! The exact convolution ([`TermSum::convolve`]) is a new term sum whose coefficients carry
//! `1/(s − a)^{k+1}`; it is exact but cancels badly when `s ≈ a`. The **numerical** memory value
//! [`TermSum::memory`] never forms those coefficients: it uses the kernel functions
//! `t^{n+1} e^{st} φ_n((s+μ)t)` of the `phi` module and is stable for every `s`.

use crate::complex::C64;
use crate::phi::conv_monomials;

/// One term `c · t^n · e^{s t}` (its real part is the function).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Term {
    /// Complex coefficient `c`.
    pub coef: C64,
    /// Power `n` of `t`.
    pub power: u32,
    /// Complex exponent `s = a + ib`: decay/growth rate `a`, angular frequency `b`.
    pub exponent: C64,
}

impl Term {
    /// `c · t^n · e^{s t}`.
    pub const fn new(coef: C64, power: u32, exponent: C64) -> Self {
        Self {
            coef,
            power,
            exponent,
        }
    }

    /// The real term `k · t^n · e^{a t} cos(b t)`.
    pub const fn cos(k: f64, power: u32, a: f64, b: f64) -> Self {
        Self::new(C64::new(k, 0.0), power, C64::new(a, b))
    }

    /// The real term `k · t^n · e^{a t} sin(b t)` (coefficient `−ik`).
    pub const fn sin(k: f64, power: u32, a: f64, b: f64) -> Self {
        Self::new(C64::new(0.0, -k), power, C64::new(a, b))
    }

    /// `∂/∂a` of `c t^n e^{(a+ib)t}` (its rate): `c t^{n+1} e^{st}`.
    pub fn d_rate(&self) -> Term {
        Term::new(self.coef, self.power + 1, self.exponent)
    }

    /// `∂/∂b` of `c t^n e^{(a+ib)t}` (its frequency): `i c t^{n+1} e^{st}`.
    pub fn d_frequency(&self) -> Term {
        Term::new(self.coef.mul_i(), self.power + 1, self.exponent)
    }

    /// `(f, f', f'')` of the real part at `t`.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let e = self.exponent.scale(t).exp() * self.coef;
        let n = self.power;
        let nf = f64::from(n);
        let s = self.exponent;
        let p = |k: i64| -> f64 { if k < 0 { 0.0 } else { t.powi(k as i32) } };
        let n = i64::from(n);
        let v = e.scale(p(n));
        let d = e.scale(nf * p(n - 1)) + (e * s).scale(p(n));
        let dd = e.scale(nf * (nf - 1.0) * p(n - 2))
            + (e * s).scale(2.0 * nf * p(n - 1))
            + (e * s * s).scale(p(n));
        (v.re, d.re, dd.re)
    }
}

/// A finite sum of [`Term`]s; the function is the real part of the sum.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TermSum {
    terms: Vec<Term>,
}

/// Binomial coefficient as `f64` (small arguments).
fn binom(n: u32, k: u32) -> f64 {
    let mut r = 1.0;
    for j in 0..k {
        r = r * f64::from(n - j) / f64::from(j + 1);
    }
    r
}

impl TermSum {
    /// The empty sum (the zero function).
    pub const fn new() -> Self {
        Self { terms: Vec::new() }
    }

    /// A sum of the given terms (kept as given; see [`TermSum::canonical`]).
    pub fn from_terms(terms: Vec<Term>) -> Self {
        Self { terms }
    }

    /// The terms.
    pub fn terms(&self) -> &[Term] {
        &self.terms
    }

    /// Appends a term.
    pub fn push(&mut self, t: Term) {
        self.terms.push(t);
    }

    /// Number of terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether there are no terms.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// `(f, f', f'')` at `t`.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        self.terms.iter().fold((0.0, 0.0, 0.0), |acc, term| {
            let (a, b, c) = term.eval(t);
            (acc.0 + a, acc.1 + b, acc.2 + c)
        })
    }

    /// The exact derivative: `d/dt (c t^n e^{st}) = c n t^{n−1} e^{st} + c s t^n e^{st}`.
    pub fn derivative(&self) -> TermSum {
        let mut out = Vec::with_capacity(2 * self.terms.len());
        for t in &self.terms {
            if t.power > 0 {
                out.push(Term::new(
                    t.coef.scale(f64::from(t.power)),
                    t.power - 1,
                    t.exponent,
                ));
            }
            out.push(Term::new(t.coef * t.exponent, t.power, t.exponent));
        }
        TermSum { terms: out }
    }

    /// The sum `self + other`.
    pub fn add(&self, other: &TermSum) -> TermSum {
        let mut terms = self.terms.clone();
        terms.extend_from_slice(&other.terms);
        TermSum { terms }
    }

    /// `k · self` for real `k`.
    pub fn scale(&self, k: f64) -> TermSum {
        TermSum {
            terms: self
                .terms
                .iter()
                .map(|t| Term::new(t.coef.scale(k), t.power, t.exponent))
                .collect(),
        }
    }

    /// `e^{kt} · self` for real `k` (shifts every exponent by `k`).
    pub fn mul_exp(&self, k: f64) -> TermSum {
        TermSum {
            terms: self
                .terms
                .iter()
                .map(|t| Term::new(t.coef, t.power, t.exponent + C64::real(k)))
                .collect(),
        }
    }

    /// The exact product of the two real functions:
    /// `Re A · Re B = Re[(A B + A B̄)/2]`, term by term, then [`TermSum::canonical`].
    pub fn mul(&self, other: &TermSum) -> TermSum {
        let mut out = Vec::with_capacity(2 * self.terms.len() * other.terms.len());
        for a in &self.terms {
            for b in &other.terms {
                let n = a.power + b.power;
                out.push(Term::new(
                    (a.coef * b.coef).scale(0.5),
                    n,
                    a.exponent + b.exponent,
                ));
                out.push(Term::new(
                    (a.coef * b.coef.conj()).scale(0.5),
                    n,
                    a.exponent + b.exponent.conj(),
                ));
            }
        }
        TermSum { terms: out }.canonical()
    }

    /// The same function written with unique terms: every exponent with `Im s < 0` is replaced
    /// by its conjugate (with the conjugate coefficient — the real part is unchanged), purely real
    /// exponents get real coefficients, terms with equal power and exponent (to a relative
    /// `1e-13`) are merged, exact zeros dropped, and the result sorted by (rate descending,
    /// frequency, power).
    pub fn canonical(&self) -> TermSum {
        let mut v: Vec<Term> = self
            .terms
            .iter()
            .map(|t| {
                let mut t = *t;
                if t.exponent.im < 0.0 {
                    t.exponent = t.exponent.conj();
                    t.coef = t.coef.conj();
                }
                if t.exponent.im == 0.0 {
                    t.coef.im = 0.0;
                }
                t
            })
            .collect();
        v.sort_by(|a, b| {
            b.exponent
                .re
                .total_cmp(&a.exponent.re)
                .then(a.exponent.im.total_cmp(&b.exponent.im))
                .then(a.power.cmp(&b.power))
        });
        let mut out: Vec<Term> = Vec::with_capacity(v.len());
        for t in v {
            let same = out.iter_mut().find(|u| {
                u.power == t.power
                    && (u.exponent - t.exponent).abs() <= 1e-13 * u.exponent.abs().max(1.0)
            });
            match same {
                Some(u) => u.coef += t.coef,
                None => out.push(t),
            }
        }
        out.retain(|t| t.coef != C64::ZERO);
        TermSum { terms: out }
    }

    /// Exact re-expansion about `t0`: `g(s) = f(t0 + s)`, using
    /// `(t0+s)^n e^{σ(t0+s)} = e^{σ t0} Σ_k C(n,k) t0^{n−k} s^k e^{σ s}`.
    pub fn shifted(&self, t0: f64) -> TermSum {
        let mut out = Vec::new();
        for t in &self.terms {
            let c = t.coef * t.exponent.scale(t0).exp();
            for k in 0..=t.power {
                let w = binom(t.power, k) * t0.powi((t.power - k) as i32);
                out.push(Term::new(c.scale(w), k, t.exponent));
            }
        }
        TermSum { terms: out }
    }

    /// The exact convolution `∫0^t e^{a(t−τ)} f(τ) dτ` as a term sum (real `a`). With
    /// `d = s − a ≠ 0`,
    ///
    /// ```text
    /// ∫0^t e^{a(t−τ)} τ^n e^{sτ} dτ = e^{st} Σ_{k=0}^{n} (−1)^k n!/(n−k)! t^{n−k} / d^{k+1}
    ///                                − (−1)^n n! / d^{n+1} · e^{at},
    /// ```
    ///
    /// and `t^{n+1} e^{at}/(n+1)` when `d = 0` exactly. Near `d = 0` the coefficients are large
    /// and cancel; for numbers use [`TermSum::memory`] or [`TermSum::convolve_value`].
    pub fn convolve(&self, a: f64) -> TermSum {
        let mut out = Vec::new();
        for t in &self.terms {
            let d = t.exponent - C64::real(a);
            let n = t.power;
            if d == C64::ZERO {
                out.push(Term::new(
                    t.coef.scale(1.0 / f64::from(n + 1)),
                    n + 1,
                    C64::real(a),
                ));
                continue;
            }
            let di = d.recip();
            let mut fall = 1.0; // n!/(n−k)!
            let mut dk = di; // 1/d^{k+1}
            for k in 0..=n {
                let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                out.push(Term::new(
                    (t.coef * dk).scale(sign * fall),
                    n - k,
                    t.exponent,
                ));
                if k == n {
                    // −(−1)^n n!/d^{n+1} e^{at}
                    out.push(Term::new(
                        (t.coef * dk).scale(-sign * fall),
                        0,
                        C64::real(a),
                    ));
                } else {
                    fall *= f64::from(n - k);
                    dk *= di;
                }
            }
        }
        TermSum { terms: out }
    }

    /// The exact memory `μ ∫0^t e^{−μ(t−τ)} f'(τ) dτ` as a term sum (see the caveat on
    /// [`TermSum::convolve`]).
    pub fn memory_terms(&self, mu: f64) -> TermSum {
        self.derivative().convolve(-mu).scale(mu)
    }

    /// The value of `∫_{t_a}^t e^{a(t−τ)} f(τ) dτ`, evaluated stably (kernel functions `φ_n`,
    /// no cancelling coefficients) for every exponent, including `s ≈ a`.
    pub fn convolve_value(&self, a: f64, t_a: f64, t: f64) -> f64 {
        let h = t - t_a;
        let mut total = 0.0;
        let mut j = Vec::new();
        for term in &self.terms {
            let s = term.exponent;
            let n = term.power;
            j.clear();
            j.resize(n as usize + 1, C64::ZERO);
            conv_monomials(s, a, h, s.scale(h).exp(), &mut j);
            // f(t_a + u) = c e^{s t_a} Σ_k C(n,k) t_a^{n−k} u^k e^{su}
            let c = term.coef * s.scale(t_a).exp();
            for k in 0..=n {
                let w = binom(n, k) * t_a.powi((n - k) as i32);
                total += crate::mono::re_mul(c.scale(w), j[k as usize]);
            }
        }
        total
    }

    /// The memory `∫_{t_a}^t μ e^{−μ(t−τ)} f'(τ) dτ`, exact and evaluated stably: the value of
    /// [`TermSum::convolve_value`] of `μ f'` with `a = −μ`. Stable when `s + μ ≈ 0`, for large
    /// `t` and for fast decay (no term overflows while the integral is finite).
    pub fn memory(&self, mu: f64, t_a: f64, t: f64) -> f64 {
        mu * self.derivative().convolve_value(-mu, t_a, t)
    }

    /// `Σ_j w_j · c_j t^{n_j+1} e^{s_j t}`: the derivative of the sum with respect to a parameter
    /// `θ` on which the exponents depend, with `w_j = ∂s_j/∂θ` supplied per term (for
    /// `s = −rλ + ihω`, `∂s/∂λ = −r` and `∂s/∂ω = ih`). Coefficients are held fixed.
    pub fn d_exponent(&self, ds: impl Fn(&Term) -> C64) -> TermSum {
        TermSum {
            terms: self
                .terms
                .iter()
                .map(|t| Term::new(t.coef * ds(t), t.power + 1, t.exponent))
                .collect(),
        }
    }
}
