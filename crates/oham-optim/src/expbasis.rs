//! A small closed-form ansatz with exact memory, for tests and demonstrations. The method and its reasoning: [`ExpBasis`].

use oham_ansatz::{Ansatz, AnsatzError, InitialState, ParamKind};
use oham_model::Jet;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Cx {
    re: f64,
    im: f64,
}

impl Cx {
    const fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }
    fn mul(self, o: Self) -> Self {
        Self::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.im + o.im)
    }
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.im - o.im)
    }
    fn scale(self, k: f64) -> Self {
        Self::new(self.re * k, self.im * k)
    }
    fn div(self, o: Self) -> Self {
        let d = o.re * o.re + o.im * o.im;
        Self::new(
            (self.re * o.re + self.im * o.im) / d,
            (self.im * o.re - self.re * o.im) / d,
        )
    }
    fn exp(self) -> Self {
        let e = self.re.exp();
        Self::new(e * self.im.cos(), e * self.im.sin())
    }
}

/// `(φ, φ', φ'', M)` and their derivatives with respect to `a`, all complex.
fn phi(a: Cx, s: f64, mu: f64) -> ([Cx; 4], [Cx; 4]) {
    let one = Cx::new(1.0, 0.0);
    let e = a.scale(s).exp();
    let em = Cx::new((-mu * s).exp(), 0.0);
    let amu = a.add(Cx::new(mu, 0.0));
    let f = e.sub(one).sub(a.scale(s));
    let df = a.mul(e).sub(a);
    let ddf = a.mul(a).mul(e);
    // memory of φ' = a e^{as} − a: μa(e^{as} − e^{−μs})/(a+μ) − a(1 − e^{−μs})
    let q = e.sub(em);
    let mem = a.scale(mu).mul(q).div(amu).sub(a.mul(one.sub(em)));
    // d/da
    let de = e.scale(s);
    let f_a = de.sub(Cx::new(s, 0.0));
    let df_a = e.add(a.mul(de)).sub(one);
    let ddf_a = a.scale(2.0).mul(e).add(a.mul(a).mul(de));
    let mem_a = q
        .add(a.mul(de))
        .scale(mu)
        .div(amu)
        .sub(a.scale(mu).mul(q).div(amu.mul(amu)))
        .sub(one.sub(em));
    ([f, df, ddf, mem], [f_a, df_a, ddf_a, mem_a])
}

/// The exponential-basis ansatz with `K` complex modes.
///
/// ```text
/// x̄(s) = x_k + v_k s + Σ_{j=1}^{K} [ C_j Re φ(s; a_j) + D_j Im φ(s; a_j) ],
/// φ(s; a) = e^{a s} − 1 − a s,   a_j = j(−λ + iω)
/// ```
///
/// `φ(0) = φ'(0) = 0`, so the initial conditions hold for every parameter vector. The
/// in-segment memory is exact: for `g(s) = e^{as}`,
/// `∫0^s μ e^{−μ(s−σ)} g'(σ) dσ = μa(e^{as} − e^{−μs})/(a + μ)`.
/// Parameters: `[C_1..C_K, D_1..D_K, λ, ω]` (`λ`: [`ParamKind::Rate`], `ω`:
/// [`ParamKind::Frequency`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpBasis {
    k: usize,
    mu: f64,
}

impl ExpBasis {
    /// `K ≥ 1` modes for memory rate `μ > 0`.
    ///
    /// # Errors
    /// [`AnsatzError::OutOfDomain`] for `K = 0` or `μ` not finite and positive.
    pub fn new(k: usize, mu: f64) -> Result<Self, AnsatzError> {
        if k == 0 {
            return Err(AnsatzError::OutOfDomain {
                field: "K".into(),
                value: 0.0,
                domain: ">= 1",
            });
        }
        if !(mu.is_finite() && mu > 0.0) {
            return Err(AnsatzError::OutOfDomain {
                field: "mu".into(),
                value: mu,
                domain: "finite and > 0",
            });
        }
        Ok(Self { k, mu })
    }
}

impl Ansatz for ExpBasis {
    fn n_params(&self) -> usize {
        2 * self.k + 2
    }

    fn param_name(&self, i: usize) -> String {
        let k = self.k;
        if i < k {
            format!("C{}", i + 1)
        } else if i < 2 * k {
            format!("D{}", i - k + 1)
        } else if i == 2 * k {
            "lambda".into()
        } else {
            "omega".into()
        }
    }

    fn param_kind(&self, i: usize) -> ParamKind {
        if i < 2 * self.k {
            ParamKind::Coefficient
        } else if i == 2 * self.k {
            ParamKind::Rate
        } else {
            ParamKind::Frequency
        }
    }

    fn validate(&self, p: &[f64]) -> Result<(), AnsatzError> {
        if p.len() != self.n_params() {
            return Err(AnsatzError::WrongLength {
                expected: self.n_params(),
                got: p.len(),
            });
        }
        for (i, &v) in p.iter().enumerate() {
            if !v.is_finite() {
                return Err(AnsatzError::NotFinite {
                    field: self.param_name(i),
                    value: v,
                });
            }
        }
        for i in [2 * self.k, 2 * self.k + 1] {
            if p[i] <= 0.0 {
                return Err(AnsatzError::OutOfDomain {
                    field: self.param_name(i),
                    value: p[i],
                    domain: "> 0",
                });
            }
        }
        Ok(())
    }

    fn eval(&self, start: &InitialState, p: &[f64], s: f64) -> Result<Jet, AnsatzError> {
        self.validate(p)?;
        Ok(self.jet(start, p, s, None))
    }

    fn eval_grad(
        &self,
        start: &InitialState,
        p: &[f64],
        s: f64,
        grad: &mut [Jet],
    ) -> Result<Jet, AnsatzError> {
        self.validate(p)?;
        if grad.len() != self.n_params() {
            return Err(AnsatzError::WrongLength {
                expected: self.n_params(),
                got: grad.len(),
            });
        }
        Ok(self.jet(start, p, s, Some(grad)))
    }
}

impl ExpBasis {
    fn jet(&self, start: &InitialState, p: &[f64], s: f64, mut grad: Option<&mut [Jet]>) -> Jet {
        let k = self.k;
        let (lambda, omega) = (p[2 * k], p[2 * k + 1]);
        let mut j = Jet {
            x: start.x0 + start.v0 * s,
            dx: start.v0,
            ddx: 0.0,
            memory: start.v0 * (1.0 - (-self.mu * s).exp()),
        };
        if let Some(g) = grad.as_deref_mut() {
            g.iter_mut().for_each(|v| *v = Jet::default());
        }
        for m in 0..k {
            let jm = (m + 1) as f64;
            let a = Cx::new(-jm * lambda, jm * omega);
            let (v, va) = phi(a, s, self.mu);
            let (c, d) = (p[m], p[k + m]);
            let comb = |z: Cx| c * z.re + d * z.im;
            j.x += comb(v[0]);
            j.dx += comb(v[1]);
            j.ddx += comb(v[2]);
            j.memory += comb(v[3]);
            if let Some(g) = grad.as_deref_mut() {
                g[m] = Jet {
                    x: v[0].re,
                    dx: v[1].re,
                    ddx: v[2].re,
                    memory: v[3].re,
                };
                g[k + m] = Jet {
                    x: v[0].im,
                    dx: v[1].im,
                    ddx: v[2].im,
                    memory: v[3].im,
                };
                // da/dλ = −j, da/dω = i j
                let dl = |z: Cx| comb(z.scale(-jm));
                let dw = |z: Cx| comb(z.mul(Cx::new(0.0, jm)));
                let gl = &mut g[2 * k];
                gl.x += dl(va[0]);
                gl.dx += dl(va[1]);
                gl.ddx += dl(va[2]);
                gl.memory += dl(va[3]);
                let gw = &mut g[2 * k + 1];
                gw.x += dw(va[0]);
                gw.dx += dw(va[1]);
                gw.ddx += dw(va[2]);
                gw.memory += dw(va[3]);
            }
        }
        j
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn initial_conditions_and_memory_are_exact() {
        let a = ExpBasis::new(2, 20.0).unwrap();
        let st = InitialState { x0: 1.3, v0: -0.7 };
        let p = [0.3, -0.2, 0.5, 0.1, 0.4, 2.0];
        let j0 = a.eval(&st, &p, 0.0).unwrap();
        assert!(
            (j0.x - 1.3).abs() < 1e-15 && (j0.dx + 0.7).abs() < 1e-14 && j0.memory.abs() < 1e-15
        );
        // memory by brute-force quadrature of μ e^{−μ(s−σ)} x̄'(σ)
        let s = 1.7;
        let q = crate::Quadrature::new(400, 8).unwrap();
        let m = q.integrate(0.0, s, |t| {
            20.0 * (-20.0 * (s - t)).exp() * a.eval(&st, &p, t).unwrap().dx
        });
        let got = a.eval(&st, &p, s).unwrap().memory;
        assert!((m - got).abs() < 1e-12, "{m} vs {got}");
        // x'' consistent with x' by central difference
        let h = 1e-5;
        let fd =
            (a.eval(&st, &p, s + h).unwrap().dx - a.eval(&st, &p, s - h).unwrap().dx) / (2.0 * h);
        assert!((fd - a.eval(&st, &p, s).unwrap().ddx).abs() < 1e-7);
    }

    #[test]
    fn parameter_gradient_matches_central_differences() {
        let a = ExpBasis::new(2, 20.0).unwrap();
        let st = InitialState { x0: 1.3, v0: -0.7 };
        let p = [0.3, -0.2, 0.5, 0.1, 0.4, 2.0];
        let mut g = vec![Jet::default(); 6];
        a.eval_grad(&st, &p, 1.1, &mut g).unwrap();
        for i in 0..6 {
            let h = 1e-6;
            let mut pp = p;
            pp[i] += h;
            let jp = a.eval(&st, &pp, 1.1).unwrap();
            pp[i] -= 2.0 * h;
            let jm = a.eval(&st, &pp, 1.1).unwrap();
            for (f, an) in [
                ((jp.x - jm.x) / (2.0 * h), g[i].x),
                ((jp.dx - jm.dx) / (2.0 * h), g[i].dx),
                ((jp.ddx - jm.ddx) / (2.0 * h), g[i].ddx),
                ((jp.memory - jm.memory) / (2.0 * h), g[i].memory),
            ] {
                assert!(
                    (f - an).abs() < 1e-6 * (1.0 + an.abs()),
                    "param {i}: fd {f} vs {an}"
                );
            }
        }
    }
}
