//! A built ansatz: the evaluation of what [`crate::AnsatzBuilder`] configured — the two
//! eliminated coefficients solved at every point, the closed-form memory, the analytic
//! gradient — behind the [`Ansatz`] trait.

use crate::ansatz::{Ansatz, InitialState, ParamKind, batch};
use crate::complex::C64;
use crate::eq40::check_start;
use crate::error::AnsatzError;
use crate::mono::{CJet, add_re, mono_jets};
use crate::phi::{GroupExp, MAX_JETS};
use crate::shape::{MAX_SHAPES, Shape};
use crate::terms::{Term, TermSum};
use oham_model::Jet;

/// Whether a parameter is optimised or held at a value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Freedom {
    Free,
    Fixed(f64),
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Param {
    Coef(usize),
    Lambda,
    Omega,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Basis {
    pub(crate) shape: Shape,
    pub(crate) group: usize,
    pub(crate) b: C64,
    pub(crate) fixed: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Group {
    pub(crate) r: f64,
    pub(crate) f: f64,
    pub(crate) h: f64,
    /// Fixed extra frequency `Ω` of the group (0: `e^{ihωs}` only).
    pub(crate) g: f64,
    /// Number of monomial jets needed: max power + 2 (one more for ∂/∂σ).
    pub(crate) top: usize,
    /// Indices of the shapes in this group.
    pub(crate) members: Vec<usize>,
}

/// An ansatz configured by [`AnsatzBuilder`](crate::AnsatzBuilder); implements [`Ansatz`] (allocation-free
/// evaluation, exact initial conditions, closed-form memory, analytic gradient).
#[derive(Debug, Clone, PartialEq)]
pub struct BuiltAnsatz {
    pub(crate) mu: f64,
    pub(crate) shapes: Vec<Basis>,
    pub(crate) groups: Vec<Group>,
    pub(crate) x0_group: Option<usize>,
    pub(crate) elim: [usize; 2],
    pub(crate) params: Vec<Param>,
    pub(crate) names: Vec<String>,
    pub(crate) lambda: Freedom,
    pub(crate) omega: Freedom,
    /// Parameter index of each shape's coefficient (None: eliminated or fixed).
    pub(crate) param_of: Vec<Option<usize>>,
}

/// Everything that depends on `p` but not on `s`.
struct Resolved {
    c: [f64; MAX_SHAPES],
    l: f64,
    w: f64,
    /// M⁻¹ (row-major 2×2).
    minv: [[f64; 2]; 2],
}

impl BuiltAnsatz {
    /// The shapes, in the order given to the builder.
    pub fn shapes(&self) -> Vec<Shape> {
        self.shapes.iter().map(|b| b.shape).collect()
    }

    /// Indices (into [`BuiltAnsatz::shapes`]) of the two eliminated shapes.
    pub const fn eliminated(&self) -> [usize; 2] {
        self.elim
    }

    fn lambda_omega(&self, p: &[f64]) -> (f64, f64) {
        let mut l = 0.0;
        let mut w = 0.0;
        if let Freedom::Fixed(v) = self.lambda {
            l = v;
        }
        if let Freedom::Fixed(v) = self.omega {
            w = v;
        }
        for (k, q) in self.params.iter().enumerate() {
            match q {
                Param::Lambda => l = p[k],
                Param::Omega => w = p[k],
                Param::Coef(_) => {}
            }
        }
        (l, w)
    }

    fn resolve(&self, start: &InitialState, p: &[f64]) -> Result<Resolved, AnsatzError> {
        self.validate(p)?;
        let (l, w) = self.lambda_omega(p);
        let mut c = [0.0; MAX_SHAPES];
        for (j, b) in self.shapes.iter().enumerate() {
            if let Some(v) = b.fixed {
                c[j] = v;
            }
        }
        for (k, q) in self.params.iter().enumerate() {
            if let Param::Coef(j) = q {
                c[*j] = p[k];
            }
        }
        let [e1, e2] = self.elim;
        let u1 = self.shapes[e1].shape.ic(l, w);
        let u2 = self.shapes[e2].shape.ic(l, w);
        let det = u1.0 * u2.1 - u2.0 * u1.1;
        let norm = (u1.0.abs() + u1.1.abs()) * (u2.0.abs() + u2.1.abs());
        if det.abs() <= 1e-12 * norm || !det.is_finite() {
            return Err(AnsatzError::SingularConstraint { det });
        }
        let minv = [[u2.1 / det, -u2.0 / det], [-u1.1 / det, u1.0 / det]];
        let (mut r0, mut r1) = self.rhs(start, l, w);
        for (j, b) in self.shapes.iter().enumerate() {
            if j != e1 && j != e2 {
                let u = b.shape.ic(l, w);
                r0 -= c[j] * u.0;
                r1 -= c[j] * u.1;
            }
        }
        c[e1] = minv[0][0] * r0 + minv[0][1] * r1;
        c[e2] = minv[1][0] * r0 + minv[1][1] * r1;
        Ok(Resolved { c, l, w, minv })
    }

    /// `(A − x0(0), v − x0'(0))`.
    fn rhs(&self, start: &InitialState, l: f64, w: f64) -> (f64, f64) {
        if self.x0_group.is_some() {
            (0.0, start.v0 + (l + w * w / l) * start.x0)
        } else {
            (start.x0, start.v0)
        }
    }

    /// The approximation as an exact [`TermSum`] in local time `s`.
    ///
    /// # Errors
    /// As [`Ansatz::validate`], [`AnsatzError::SingularConstraint`], or a non-finite start.
    pub fn closed_form(&self, start: &InitialState, p: &[f64]) -> Result<TermSum, AnsatzError> {
        check_start(start, 0.0)?;
        let r = self.resolve(start, p)?;
        let mut t = Vec::new();
        if self.x0_group.is_some() {
            t.push(Term::new(
                C64::new(start.x0, start.x0 * r.w / r.l),
                0,
                C64::new(-r.l, r.w),
            ));
        }
        for (j, b) in self.shapes.iter().enumerate() {
            let s = b.shape;
            let sigma = C64::new(-(s.rate_lambda * r.l + s.rate_fixed), s.frequency(r.w));
            t.push(Term::new(b.b.scale(r.c[j]), s.power, sigma));
        }
        Ok(TermSum::from_terms(t))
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
                self.resolve(start, p)
            },
            |r, si, g| {
                check_start(start, si)?;
                Ok(self.compute(start, r, si, g))
            },
        )
    }

    fn compute(
        &self,
        start: &InitialState,
        r: &Resolved,
        s: f64,
        mut grad: Option<&mut [Jet]>,
    ) -> Jet {
        let (l, w) = (r.l, r.w);
        let x0c = C64::new(start.x0, start.x0 * w / l);
        let [e1, e2] = self.elim;
        let ip_l = self.params.iter().position(|q| *q == Param::Lambda);
        let ip_w = self.params.iter().position(|q| *q == Param::Omega);
        if let Some(g) = grad.as_deref_mut() {
            g.fill(Jet::default());
        }
        let mut jet_e = [Jet::default(); 2];
        let mut out = Jet::default();
        // one sin_cos: e^{ihωs} as the h-th power of e^{iωs}
        let (sn, cs) = (w * s).sin_cos();
        let u1 = C64::new(cs, sn);
        // group by group: the jets Y_m = s^m e^{σs} live only while their group is processed
        for (gi, gr) in self.groups.iter().enumerate() {
            let (freq, unit) = if gr.g == 0.0 {
                (gr.h * w, u1.powi(gr.h as u32))
            } else {
                // a fixed frequency (a forcing's): its own sin_cos
                let b = gr.h * w + gr.g;
                let (sn, cs) = (b * s).sin_cos();
                (b, C64::new(cs, sn))
            };
            let ge = GroupExp::new(gr.r * l + gr.f, freq, unit, -self.mu, s);
            let mut y = [CJet::default(); MAX_JETS];
            // the value needs powers below `top − 1`, the gradient one more; the kernels
            // always span the full table (same bits either way)
            let used = if grad.is_some() { gr.top } else { gr.top - 1 };
            mono_jets(&ge, self.mu, s, gr.top, &mut y[..used]);
            let mut a = [C64::ZERO; MAX_JETS];
            if self.x0_group == Some(gi) {
                a[0] += x0c;
            }
            for &j in &gr.members {
                let b = self.shapes[j];
                a[b.shape.power as usize] += b.b.scale(r.c[j]);
            }
            for m in 0..gr.top - 1 {
                add_re(&mut out, a[m], &y[m]);
            }
            let Some(g) = grad.as_deref_mut() else {
                continue;
            };
            for &j in &gr.members {
                let b = self.shapes[j];
                let yj = &y[b.shape.power as usize];
                if let Some(k) = self.param_of[j] {
                    add_re(&mut g[k], b.b, yj);
                }
                if j == e1 {
                    jet_e[0] = yj.re_times(b.b);
                }
                if j == e2 {
                    jet_e[1] = yj.re_times(b.b);
                }
            }
            // ∂σ/∂λ = −r, ∂σ/∂ω = ih; and x0's coefficient A(1 + iω/λ)
            for (ip, ds, dx0) in [
                (
                    ip_l,
                    C64::real(-gr.r),
                    C64::new(0.0, -start.x0 * w / (l * l)),
                ),
                (ip_w, C64::new(0.0, gr.h), C64::new(0.0, start.x0 / l)),
            ] {
                let Some(k) = ip else { continue };
                if ds != C64::ZERO {
                    for m in 0..gr.top - 1 {
                        add_re(&mut g[k], a[m] * ds, &y[m + 1]);
                    }
                }
                if self.x0_group == Some(gi) {
                    add_re(&mut g[k], dx0, &y[0]);
                }
            }
        }
        let Some(g) = grad else {
            return out;
        };
        // eliminated coefficients: dc_e = M⁻¹ d(rhs − Σ_{j∉e} c_j u_j − M c_e)
        let apply = |d0: f64, d1: f64| {
            [
                r.minv[0][0] * d0 + r.minv[0][1] * d1,
                r.minv[1][0] * d0 + r.minv[1][1] * d1,
            ]
        };
        let add_elim = |acc: &mut Jet, dc: [f64; 2]| {
            for (k, je) in jet_e.iter().enumerate() {
                acc.x += dc[k] * je.x;
                acc.dx += dc[k] * je.dx;
                acc.ddx += dc[k] * je.ddx;
                acc.memory += dc[k] * je.memory;
            }
        };
        for (k, q) in self.params.iter().enumerate() {
            match *q {
                Param::Coef(j) => {
                    let u = self.shapes[j].shape.ic(l, w);
                    add_elim(&mut g[k], apply(-u.0, -u.1));
                }
                Param::Lambda | Param::Omega => {
                    let is_l = *q == Param::Lambda;
                    let mut d1 = if self.x0_group.is_some() {
                        if is_l {
                            (1.0 - w * w / (l * l)) * start.x0
                        } else {
                            2.0 * w / l * start.x0
                        }
                    } else {
                        0.0
                    };
                    for (j, b) in self.shapes.iter().enumerate() {
                        let du = b.shape.dic();
                        d1 -= r.c[j] * if is_l { du.0 } else { du.1 }; // includes −(∂M/∂θ) c_e
                    }
                    add_elim(&mut g[k], apply(0.0, d1));
                }
            }
        }
        out
    }
}

impl Ansatz for BuiltAnsatz {
    fn n_params(&self) -> usize {
        self.params.len()
    }

    fn param_name(&self, i: usize) -> String {
        self.names.get(i).cloned().unwrap_or_else(|| "?".into())
    }

    fn param_kind(&self, i: usize) -> ParamKind {
        match self.params.get(i) {
            Some(Param::Lambda) => ParamKind::Rate,
            Some(Param::Omega) => ParamKind::Frequency,
            _ => ParamKind::Coefficient,
        }
    }

    fn validate(&self, p: &[f64]) -> Result<(), AnsatzError> {
        if p.len() != self.params.len() {
            return Err(AnsatzError::WrongLength {
                expected: self.params.len(),
                got: p.len(),
            });
        }
        for (k, &v) in p.iter().enumerate() {
            if !v.is_finite() {
                return Err(AnsatzError::NotFinite {
                    field: self.names[k].clone(),
                    value: v,
                });
            }
            if matches!(self.params[k], Param::Lambda | Param::Omega) && v <= 0.0 {
                return Err(AnsatzError::OutOfDomain {
                    field: self.names[k].clone(),
                    value: v,
                    domain: "must be > 0",
                });
            }
        }
        Ok(())
    }

    fn eval(&self, start: &InitialState, p: &[f64], s: f64) -> Result<Jet, AnsatzError> {
        check_start(start, s)?;
        let r = self.resolve(start, p)?;
        Ok(self.compute(start, &r, s, None))
    }

    fn eval_grad(
        &self,
        start: &InitialState,
        p: &[f64],
        s: f64,
        grad: &mut [Jet],
    ) -> Result<Jet, AnsatzError> {
        check_start(start, s)?;
        let r = self.resolve(start, p)?;
        if grad.len() != self.params.len() {
            return Err(AnsatzError::WrongLength {
                expected: self.params.len(),
                got: grad.len(),
            });
        }
        Ok(self.compute(start, &r, s, Some(grad)))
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
        self.eval_grad_batch(start, p, s, out, Some((grads, self.params.len())))
    }
}
