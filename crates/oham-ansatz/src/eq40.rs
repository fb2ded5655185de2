//! The paper's first-order approximation, eq. (40), in the local time of a segment.

use crate::ansatz::{Ansatz, InitialState, ParamKind, batch};
use crate::complex::C64;
use crate::error::AnsatzError;
use crate::mono::{CJet, add_re, mono_jets};
use crate::phi::GroupExp;
use crate::terms::{Term, TermSum};
use oham_model::Jet;

const NAMES: [&str; 9] = ["C1", "C2", "C3", "C4", "C5", "C6", "C7", "lambda", "omega"];

/// Eq. (40) in local time `s = t − t_k` of a segment that starts in the state `(A, v) =
/// (x_k, v_k)`:
///
/// ```text
/// x̄(s) = [(C1 s² + A) cos ωs + (C2 s² + C3 s − (ω/λ)A) sin ωs] e^{−λs}
///       + {[C4 s² + K s] cos 3ωs + (C5 s² + C6 s) sin 3ωs + C7} e^{−3λs} − C7 cos ωs,
/// K = v + ((ω² + λ²)/λ) A + 3λ C7,                                                    (40)
/// ```
///
/// so that `x̄(0) = A` and `x̄'(0) = v` for **every** parameter vector. (The paper's printed
/// bracket reads `(v0 + (ω²+λ²)/λ) A`; only the form above gives `x̄'(0) = v0`, and the paper's
/// own numbers (41) use `v = 0`; see `docs/errata.md`.)
///
/// Parameters, in order: `[C1, …, C7, λ, ω]` (kinds: seven [`ParamKind::Coefficient`],
/// [`ParamKind::Rate`], [`ParamKind::Frequency`]), or `[C1, …, C7, λ]` for
/// [`Eq40::with_fixed_omega`]. Domain: every value finite, `λ > 0` (the form divides by `λ`),
/// `ω > 0`. The memory in the returned [`Jet`] is the in-segment part
/// `m(s) = ∫0^s μ e^{−μ(s−σ)} x̄'(σ) dσ`, in closed form (module `phi`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eq40 {
    mu: f64,
    omega: Option<f64>,
}

pub(crate) fn check_mu(mu: f64) -> Result<f64, AnsatzError> {
    if !mu.is_finite() {
        return Err(AnsatzError::NotFinite {
            field: "mu".into(),
            value: mu,
        });
    }
    if mu <= 0.0 {
        return Err(AnsatzError::OutOfDomain {
            field: "mu".into(),
            value: mu,
            domain: "mu > 0",
        });
    }
    Ok(mu)
}

pub(crate) fn check_positive(field: &str, v: f64) -> Result<f64, AnsatzError> {
    if !v.is_finite() {
        return Err(AnsatzError::NotFinite {
            field: field.into(),
            value: v,
        });
    }
    if v <= 0.0 {
        return Err(AnsatzError::OutOfDomain {
            field: field.into(),
            value: v,
            domain: "must be > 0",
        });
    }
    Ok(v)
}

pub(crate) fn check_start(start: &InitialState, s: f64) -> Result<(), AnsatzError> {
    for (f, v) in [("x0", start.x0), ("v0", start.v0), ("s", s)] {
        if !v.is_finite() {
            return Err(AnsatzError::NotFinite {
                field: f.into(),
                value: v,
            });
        }
    }
    Ok(())
}

/// The split parameter vector.
struct P {
    c: [f64; 7],
    lambda: f64,
    omega: f64,
}

impl Eq40 {
    /// Eq. (40) with all nine parameters free; `mu` is the memory rate `μ > 0` of (29).
    ///
    /// # Errors
    /// [`AnsatzError::NotFinite`] / [`AnsatzError::OutOfDomain`] for a bad `mu`.
    pub fn new(mu: f64) -> Result<Self, AnsatzError> {
        Ok(Self {
            mu: check_mu(mu)?,
            omega: None,
        })
    }

    /// Eq. (40) with `ω` held fixed (8 parameters `[C1..C7, λ]`); the paper's first step used
    /// `ω = 1.17`.
    ///
    /// # Errors
    /// As [`Eq40::new`], and for a non-finite or non-positive `omega`.
    pub fn with_fixed_omega(mu: f64, omega: f64) -> Result<Self, AnsatzError> {
        Ok(Self {
            mu: check_mu(mu)?,
            omega: Some(check_positive("omega", omega)?),
        })
    }

    /// The memory rate `μ`.
    pub const fn mu(&self) -> f64 {
        self.mu
    }

    /// The fixed `ω`, if any.
    pub const fn fixed_omega(&self) -> Option<f64> {
        self.omega
    }

    fn split(&self, p: &[f64]) -> Result<P, AnsatzError> {
        self.validate(p)?;
        let mut c = [0.0; 7];
        c.copy_from_slice(&p[..7]);
        Ok(P {
            c,
            lambda: p[7],
            omega: self.omega.unwrap_or_else(|| p[8]),
        })
    }

    /// `K = v + ((ω²+λ²)/λ) A + 3λ C7`: the `s cos 3ωs` coefficient that makes `x̄'(0) = v`.
    pub fn k_coefficient(start: &InitialState, c7: f64, lambda: f64, omega: f64) -> f64 {
        start.v0 + (omega * omega + lambda * lambda) / lambda * start.x0 + 3.0 * lambda * c7
    }

    /// The approximation as an exact [`TermSum`] in the local time `s`.
    ///
    /// # Errors
    /// As [`Ansatz::validate`], and [`AnsatzError::NotFinite`] for a non-finite start.
    pub fn closed_form(&self, start: &InitialState, p: &[f64]) -> Result<TermSum, AnsatzError> {
        check_start(start, 0.0)?;
        let P { c, lambda, omega } = self.split(p)?;
        let a = start.x0;
        let k = Self::k_coefficient(start, c[6], lambda, omega);
        let s1 = C64::new(-lambda, omega);
        let s3 = C64::new(-3.0 * lambda, 3.0 * omega);
        let terms = vec![
            Term::cos(a, 0, -lambda, omega),
            Term::sin(-omega / lambda * a, 0, -lambda, omega),
            Term::new(C64::new(c[0], -c[1]), 2, s1),
            Term::new(C64::new(0.0, -c[2]), 1, s1),
            Term::new(C64::new(c[3], -c[4]), 2, s3),
            Term::new(C64::new(k, -c[5]), 1, s3),
            Term::cos(c[6], 0, -3.0 * lambda, 0.0),
            Term::cos(-c[6], 0, 0.0, omega),
        ];
        Ok(TermSum::from_terms(terms))
    }

    /// The batch evaluations: the parameters resolved once, the errors those of the
    /// pointwise `eval` (the first point's, the parameters', each later point's).
    fn eval_grad_batch(
        &self,
        start: &InitialState,
        p: &[f64],
        s: &[f64],
        out: &mut [Jet],
        grads: Option<(&mut [Jet], usize)>,
    ) -> Result<(), AnsatzError> {
        batch(
            s,
            out,
            grads,
            || {
                if let Some(&s0) = s.first() {
                    check_start(start, s0)?;
                }
                self.split(p)
            },
            |r, si, g| {
                check_start(start, si)?;
                Ok(self.compute(start, r, si, g))
            },
        )
    }

    /// Shared kernel of `eval` / `eval_grad`. With `grad = None` only the value jet is formed.
    fn compute(&self, start: &InitialState, q: &P, s: f64, grad: Option<&mut [Jet]>) -> Jet {
        let (l, w, mu) = (q.lambda, q.omega, self.mu);
        let c = &q.c;
        let a = start.x0;
        let kk = Self::k_coefficient(start, c[6], l, w);
        // Same table sizes for eval and eval_grad, so both return bit-identical values.
        let top = 4;
        let mut y1 = [CJet::default(); 4];
        let mut y3 = [CJet::default(); 4];
        let mut yr = [CJet::default(); 2];
        let mut y0 = [CJet::default(); 2];
        // one sin_cos for all four exponents: e^{iωs}, and e^{3iωs} as its cube
        let (sn, cs) = (w * s).sin_cos();
        let u1 = C64::new(cs, sn);
        let u3 = u1 * u1 * u1;
        let g1 = GroupExp::new(l, w, u1, -mu, s);
        let g3 = GroupExp::new(3.0 * l, 3.0 * w, u3, -mu, s);
        let gr = GroupExp::new(3.0 * l, 0.0, C64::ONE, -mu, s);
        let g0 = GroupExp::new(0.0, w, u1, -mu, s);
        // the value needs the jets of s^0..s^2 (s^0 for the rate-only and undamped groups),
        // the gradient one power more; the kernels always span the full tables
        let (n13, n0) = if grad.is_some() { (top, 2) } else { (3, 1) };
        mono_jets(&g1, mu, s, top, &mut y1[..n13]);
        mono_jets(&g3, mu, s, top, &mut y3[..n13]);
        mono_jets(&gr, mu, s, top - 2, &mut yr[..n0]);
        mono_jets(&g0, mu, s, top - 2, &mut y0[..n0]);
        // complex polynomial coefficients per exponent group
        let a1 = [
            C64::new(a, a * w / l),
            C64::new(0.0, -c[2]),
            C64::new(c[0], -c[1]),
        ];
        let a3 = [C64::ZERO, C64::new(kk, -c[5]), C64::new(c[3], -c[4])];
        let mut out = Jet::default();
        for m in 0..3 {
            add_re(&mut out, a1[m], &y1[m]);
            add_re(&mut out, a3[m], &y3[m]);
        }
        add_re(&mut out, C64::real(c[6]), &yr[0]);
        add_re(&mut out, C64::real(-c[6]), &y0[0]);
        let Some(g) = grad else {
            return out;
        };
        let minus_i = C64::new(0.0, -1.0);
        g[0] = y1[2].re_times(C64::ONE);
        g[1] = y1[2].re_times(minus_i);
        g[2] = y1[1].re_times(minus_i);
        g[3] = y3[2].re_times(C64::ONE);
        g[4] = y3[2].re_times(minus_i);
        g[5] = y3[1].re_times(minus_i);
        // C7: through e^{−3λs}, −cos ωs and K (∂K/∂C7 = 3λ)
        let mut g7 = yr[0].re_times(C64::ONE);
        add_re(&mut g7, C64::real(-1.0), &y0[0]);
        add_re(&mut g7, C64::real(3.0 * l), &y3[1]);
        g[6] = g7;
        // λ: ∂σ1/∂λ = −1, ∂σ3/∂λ = −3, ∂σr/∂λ = −3; coefficient terms a·ω/λ and K.
        let mut gl = Jet::default();
        for m in 0..3 {
            add_re(&mut gl, -a1[m], &y1[m + 1]);
            add_re(&mut gl, a3[m].scale(-3.0), &y3[m + 1]);
        }
        add_re(&mut gl, C64::real(-3.0 * c[6]), &yr[1]);
        add_re(&mut gl, C64::new(0.0, -a * w / (l * l)), &y1[0]);
        let dk_dl = a * (1.0 - w * w / (l * l)) + 3.0 * c[6];
        add_re(&mut gl, C64::real(dk_dl), &y3[1]);
        g[7] = gl;
        if self.omega.is_none() {
            // ω: ∂σ1/∂ω = i, ∂σ3/∂ω = 3i, ∂σ0/∂ω = i.
            let mut gw = Jet::default();
            for m in 0..3 {
                add_re(&mut gw, a1[m].mul_i(), &y1[m + 1]);
                add_re(&mut gw, a3[m].mul_i().scale(3.0), &y3[m + 1]);
            }
            add_re(&mut gw, C64::new(0.0, -c[6]), &y0[1]);
            add_re(&mut gw, C64::new(0.0, a / l), &y1[0]);
            add_re(&mut gw, C64::real(2.0 * w * a / l), &y3[1]);
            g[8] = gw;
        }
        out
    }
}

impl Ansatz for Eq40 {
    fn n_params(&self) -> usize {
        if self.omega.is_some() { 8 } else { 9 }
    }

    fn param_name(&self, i: usize) -> String {
        NAMES.get(i).copied().unwrap_or("?").to_string()
    }

    fn param_kind(&self, i: usize) -> ParamKind {
        match i {
            7 => ParamKind::Rate,
            8 => ParamKind::Frequency,
            _ => ParamKind::Coefficient,
        }
    }

    fn validate(&self, p: &[f64]) -> Result<(), AnsatzError> {
        let n = self.n_params();
        if p.len() != n {
            return Err(AnsatzError::WrongLength {
                expected: n,
                got: p.len(),
            });
        }
        for (i, &v) in p.iter().enumerate() {
            if !v.is_finite() {
                return Err(AnsatzError::NotFinite {
                    field: NAMES[i].into(),
                    value: v,
                });
            }
        }
        for i in 7..n {
            if p[i] <= 0.0 {
                return Err(AnsatzError::OutOfDomain {
                    field: NAMES[i].into(),
                    value: p[i],
                    domain: "must be > 0",
                });
            }
        }
        Ok(())
    }

    fn eval(&self, start: &InitialState, p: &[f64], s: f64) -> Result<Jet, AnsatzError> {
        check_start(start, s)?;
        let q = self.split(p)?;
        Ok(self.compute(start, &q, s, None))
    }

    fn eval_grad(
        &self,
        start: &InitialState,
        p: &[f64],
        s: f64,
        grad: &mut [Jet],
    ) -> Result<Jet, AnsatzError> {
        check_start(start, s)?;
        let q = self.split(p)?;
        if grad.len() != self.n_params() {
            return Err(AnsatzError::WrongLength {
                expected: self.n_params(),
                got: grad.len(),
            });
        }
        Ok(self.compute(start, &q, s, Some(grad)))
    }

    fn eval_many(
        &self,
        start: &InitialState,
        p: &[f64],
        s: &[f64],
        out: &mut [Jet],
    ) -> Result<(), AnsatzError> {
        self.eval_grad_batch(start, p, s, out, None)
    }

    fn eval_grad_many(
        &self,
        start: &InitialState,
        p: &[f64],
        s: &[f64],
        out: &mut [Jet],
        grads: &mut [Jet],
    ) -> Result<(), AnsatzError> {
        self.eval_grad_batch(start, p, s, out, Some((grads, self.n_params())))
    }
}
