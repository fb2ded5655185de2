//! The ansatz builder: richer first-order approximations than (40), with the initial conditions
//! always imposed exactly.
//!
//! A [`BuiltAnsatz`] is
//!
//! ```text
//! x̄(s) = [A e^{−λs} (cos ωs − (ω/λ) sin ωs)]  +  Σ_j c_j φ_j(s),
//! φ_j(s) = s^{n_j} e^{−(r_j λ + f_j) s} {cos | sin}(h_j ω s),
//! ```
//!
//! the bracket being `x0 = A e^{−λt} z0` of (31), (37) (optional, on by default). Two of the
//! coefficients are **eliminated**: with `u_j = (φ_j(0), φ_j'(0))` the two conditions
//! `x̄(0) = A`, `x̄'(0) = v` are the 2×2 linear system
//!
//! ```text
//! M (c_e1, c_e2)ᵀ = (A − x0(0), v − x0'(0))ᵀ − Σ_{j ∉ e} c_j u_j,    M = [u_e1 u_e2],
//! ```
//!
//! solved exactly at every evaluation (and differentiated exactly for the gradient). Eq. (40) is
//! [`AnsatzBuilder::eq40`]: shapes `s²e^{−λs}cos ωs (C1)`, `s²e^{−λs}sin ωs (C2)`,
//! `s e^{−λs} sin ωs (C3)`, `s² e^{−3λs} cos 3ωs (C4)`, `s² e^{−3λs} sin 3ωs (C5)`,
//! `s e^{−3λs} sin 3ωs (C6)`, `e^{−3λs} (C7)`, with `cos ωs` and `s e^{−3λs} cos 3ωs` eliminated.

use crate::ansatz::{Ansatz, InitialState, ParamKind, batch};
use crate::complex::C64;
use crate::eq40::{check_mu, check_positive, check_start};
use crate::error::AnsatzError;
use crate::mono::{CJet, add_re, mono_jets};
use crate::phi::{GroupExp, MAX_JETS};
use crate::terms::{Term, TermSum};
use oham_model::{Jet, LawStructure};

/// Largest number of shapes a builder accepts.
pub const MAX_SHAPES: usize = 64;
/// Largest number of distinct exponents `(r, f, h)` (x0's included).
pub const MAX_GROUPS: usize = 64;
/// Largest polynomial degree of a shape.
pub const MAX_POWER: u32 = 8;

/// `cos` or `sin`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Trig {
    /// `cos(h ω s)`.
    Cos,
    /// `sin(h ω s)`.
    Sin,
}

/// One basis function `s^power · e^{−(rate_lambda·λ + rate_fixed)·s} · trig(harmonic·ω·s)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// Power of `s`.
    pub power: u32,
    /// Decay rate as a multiple of `λ` (the paper uses 1 and 3; 0 for undamped terms).
    pub rate_lambda: f64,
    /// Fixed extra decay rate (e.g. `μ` for the `e^{−μt}` shape of `N(z0)`); default 0.
    pub rate_fixed: f64,
    /// Harmonic: multiple of `ω` (0 for a pure exponential, which must be `Cos`).
    pub harmonic: u32,
    /// `cos` or `sin`.
    pub trig: Trig,
}

impl Shape {
    /// `s^power e^{−rate_lambda·λ s} trig(harmonic·ω s)`.
    pub const fn new(power: u32, rate_lambda: f64, harmonic: u32, trig: Trig) -> Self {
        Self {
            power,
            rate_lambda,
            rate_fixed: 0.0,
            harmonic,
            trig,
        }
    }

    /// The same shape with an extra fixed decay rate.
    pub const fn with_fixed_rate(mut self, rate: f64) -> Self {
        self.rate_fixed = rate;
        self
    }

    /// `(φ(0), φ'(0))` for the given `λ`, `ω`.
    fn ic(&self, l: f64, w: f64) -> (f64, f64) {
        match (self.power, self.trig) {
            (0, Trig::Cos) => (1.0, -(self.rate_lambda * l + self.rate_fixed)),
            (0, Trig::Sin) => (0.0, f64::from(self.harmonic) * w),
            (1, Trig::Cos) => (0.0, 1.0),
            _ => (0.0, 0.0),
        }
    }

    /// `(∂φ'(0)/∂λ, ∂φ'(0)/∂ω)` (`φ(0)` never depends on λ, ω).
    fn dic(&self) -> (f64, f64) {
        match (self.power, self.trig) {
            (0, Trig::Cos) => (-self.rate_lambda, 0.0),
            (0, Trig::Sin) => (0.0, f64::from(self.harmonic)),
            _ => (0.0, 0.0),
        }
    }

    fn same_exponent(&self, o: &Shape) -> bool {
        self.rate_lambda == o.rate_lambda
            && self.rate_fixed == o.rate_fixed
            && self.harmonic == o.harmonic
    }
}

/// Whether a parameter is optimised or held at a value.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Slot {
    Free,
    Fixed(f64),
}

#[derive(Debug, Clone, PartialEq)]
struct Entry {
    shape: Shape,
    name: Option<String>,
    slot: Slot,
}

/// Configures a [`BuiltAnsatz`]. Defaults: no shapes, `x0` included, `λ` and `ω` free,
/// eliminated pair chosen automatically (the first `s⁰ cos` shape, then the first `s¹ cos` or
/// else `s⁰ sin` shape).
#[derive(Debug, Clone, PartialEq)]
pub struct AnsatzBuilder {
    mu: f64,
    entries: Vec<Entry>,
    eliminate: Option<(Shape, Shape)>,
    lambda: Slot,
    omega: Slot,
    include_x0: bool,
}

impl AnsatzBuilder {
    /// An empty builder for memory rate `mu` (validated in [`AnsatzBuilder::build`]).
    pub fn new(mu: f64) -> Self {
        Self {
            mu,
            entries: Vec::new(),
            eliminate: None,
            lambda: Slot::Free,
            omega: Slot::Free,
            include_x0: true,
        }
    }

    /// Eq. (40) as a configuration: parameters `[C1..C7, λ, ω]` exactly as [`crate::Eq40`].
    pub fn eq40(mu: f64) -> Self {
        let mut b = Self::new(mu);
        let names = ["C1", "C2", "C3", "C4", "C5", "C6", "C7"];
        let shapes = [
            Shape::new(2, 1.0, 1, Trig::Cos),
            Shape::new(2, 1.0, 1, Trig::Sin),
            Shape::new(1, 1.0, 1, Trig::Sin),
            Shape::new(2, 3.0, 3, Trig::Cos),
            Shape::new(2, 3.0, 3, Trig::Sin),
            Shape::new(1, 3.0, 3, Trig::Sin),
            Shape::new(0, 3.0, 0, Trig::Cos),
        ];
        for (s, n) in shapes.into_iter().zip(names) {
            b = b.named_shape(s, n);
        }
        let e1 = Shape::new(0, 0.0, 1, Trig::Cos);
        let e2 = Shape::new(1, 3.0, 3, Trig::Cos);
        b.shape(e1).shape(e2).eliminate(e1, e2)
    }

    /// Adds a basis function (its coefficient is free unless fixed later).
    pub fn shape(mut self, shape: Shape) -> Self {
        self.entries.push(Entry {
            shape,
            name: None,
            slot: Slot::Free,
        });
        self
    }

    /// Adds a basis function with a parameter name.
    pub fn named_shape(mut self, shape: Shape, name: &str) -> Self {
        self.entries.push(Entry {
            shape,
            name: Some(name.to_string()),
            slot: Slot::Free,
        });
        self
    }

    /// Adds every `s^n e^{−rλs} {cos, sin}(hωs)` for `n ≤ degree`, `r` in `rate_multiples`, `h`
    /// in `harmonics` (only `cos` for `h = 0`).
    pub fn grid(mut self, degree: u32, rate_multiples: &[f64], harmonics: &[u32]) -> Self {
        for &r in rate_multiples {
            for &h in harmonics {
                for n in 0..=degree {
                    self = self.shape(Shape::new(n, r, h, Trig::Cos));
                    if h > 0 {
                        self = self.shape(Shape::new(n, r, h, Trig::Sin));
                    }
                }
            }
        }
        self
    }

    /// Adds the shapes of `N(z0)` (see [`crate::nz0`]) carried over to `x = A e^{−λt} z`: rates
    /// `λ` (harmonic 1), `3λ` (harmonics 1, 3), `0` (constant and harmonics 1, 3, …, `2n−1` of
    /// the sgn series) and `μ` (constant), each times `s^k` for `k ≤ degree`, `cos` and `sin`.
    /// The paper's law; [`AnsatzBuilder::law_shapes`] of [`LawStructure::paper`].
    pub fn n_z0_shapes(self, n_sgn: usize, degree: u32) -> Self {
        self.law_shapes(&LawStructure::paper(), n_sgn, degree)
    }

    /// Adds the shapes of a law's first-order forcing `N(z0)` on `x ≈ A e^{−λs} cos ωs` (see
    /// [`LawStructure`]), each times `s^k` for `k ≤ degree`, `cos` and `sin`, in this order
    /// and without repeats:
    ///
    /// - rate `λ`, harmonic 1 (`z0` itself: the linear spring, the viscous term, the memory's
    ///   convolution);
    /// - for every spring power `q ≥ 2`: rate `qλ`, harmonics `q mod 2, …, q − 2, q`;
    /// - the constant (the offset, and the friction force on a half cycle);
    /// - for every friction power `p`: rate `pλ`, the odd harmonics `1, 3, …, 2n − 1` of
    ///   `|cos θ|^p sgn(cos θ)` (for `p = 0` the sgn series);
    /// - with memory: the fixed rate `μ`, constant.
    ///
    /// For the paper's law this is exactly [`AnsatzBuilder::n_z0_shapes`].
    pub fn law_shapes(mut self, law: &LawStructure, n_sgn: usize, degree: u32) -> Self {
        let mut list: Vec<(f64, f64, u32)> = vec![(1.0, 0.0, 1)];
        for &q in law.spring_powers.iter().filter(|&&q| q >= 2) {
            for h in (q % 2..=q).step_by(2) {
                list.push((f64::from(q), 0.0, h));
            }
        }
        list.push((0.0, 0.0, 0));
        for &p in &law.friction_powers {
            for k in 0..n_sgn {
                list.push((p, 0.0, 2 * k as u32 + 1));
            }
        }
        if law.memory {
            list.push((0.0, self.mu, 0));
        }
        let mut seen: Vec<(f64, f64, u32)> = Vec::with_capacity(list.len());
        list.retain(|e| {
            let new = !seen.contains(e);
            seen.push(*e);
            new
        });
        for (r, f, h) in list {
            for n in 0..=degree {
                self = self.shape(Shape::new(n, r, h, Trig::Cos).with_fixed_rate(f));
                if h > 0 {
                    self = self.shape(Shape::new(n, r, h, Trig::Sin).with_fixed_rate(f));
                }
            }
        }
        self
    }

    /// Removes a shape (all entries equal to it).
    pub fn without(mut self, shape: Shape) -> Self {
        self.entries.retain(|e| e.shape != shape);
        self
    }

    /// Holds the coefficient of `shape` at `value` (not a parameter any more).
    pub fn fix_coefficient(mut self, shape: Shape, value: f64) -> Self {
        for e in &mut self.entries {
            if e.shape == shape {
                e.slot = Slot::Fixed(value);
            }
        }
        self
    }

    /// Chooses the two shapes whose coefficients the initial conditions determine.
    pub fn eliminate(mut self, value_shape: Shape, slope_shape: Shape) -> Self {
        self.eliminate = Some((value_shape, slope_shape));
        self
    }

    /// Holds `λ` fixed.
    pub fn fix_lambda(mut self, lambda: f64) -> Self {
        self.lambda = Slot::Fixed(lambda);
        self
    }

    /// Holds `ω` fixed (the paper's first step: `ω = 1.17`).
    pub fn fix_omega(mut self, omega: f64) -> Self {
        self.omega = Slot::Fixed(omega);
        self
    }

    /// Whether the `x0 = A e^{−λs} z0(s)` part is included (default `true`).
    pub fn include_x0(mut self, yes: bool) -> Self {
        self.include_x0 = yes;
        self
    }

    /// Validates the configuration and builds the ansatz.
    ///
    /// # Errors
    /// [`AnsatzError::InvalidConfig`] for duplicate or malformed shapes, too many shapes or
    /// exponents, a missing or fixed eliminated shape; [`AnsatzError::NotFinite`] /
    /// [`AnsatzError::OutOfDomain`] for bad `μ`, fixed `λ`, `ω` or fixed coefficients.
    pub fn build(self) -> Result<BuiltAnsatz, AnsatzError> {
        let mu = check_mu(self.mu)?;
        let bad = |reason: String| AnsatzError::InvalidConfig { reason };
        if self.entries.len() < 2 {
            return Err(bad("need at least two shapes (two are eliminated)".into()));
        }
        if self.entries.len() > MAX_SHAPES {
            return Err(bad(format!(
                "{} shapes, at most {MAX_SHAPES}",
                self.entries.len()
            )));
        }
        for (i, e) in self.entries.iter().enumerate() {
            let s = e.shape;
            if s.power > MAX_POWER {
                return Err(bad(format!("shape {i}: power {} > {MAX_POWER}", s.power)));
            }
            if s.harmonic == 0 && s.trig == Trig::Sin {
                return Err(bad(format!("shape {i}: sin with harmonic 0 is zero")));
            }
            for (f, v) in [("rate_lambda", s.rate_lambda), ("rate_fixed", s.rate_fixed)] {
                if !v.is_finite() {
                    return Err(AnsatzError::NotFinite {
                        field: format!("shape {i} {f}"),
                        value: v,
                    });
                }
            }
            if let Slot::Fixed(v) = e.slot
                && !v.is_finite()
            {
                return Err(AnsatzError::NotFinite {
                    field: format!("shape {i} coefficient"),
                    value: v,
                });
            }
            if self.entries[..i].iter().any(|o| o.shape == s) {
                return Err(bad(format!("shape {i} {s:?} is listed twice")));
            }
        }
        let lambda = match self.lambda {
            Slot::Fixed(v) => Slot::Fixed(check_positive("lambda", v)?),
            f => f,
        };
        let omega = match self.omega {
            Slot::Fixed(v) => Slot::Fixed(check_positive("omega", v)?),
            f => f,
        };
        let find = |s: &Shape| self.entries.iter().position(|e| e.shape == *s);
        let (e1, e2) = match self.eliminate {
            Some((a, b)) => {
                let ia = find(&a).ok_or_else(|| bad(format!("eliminated {a:?} not a shape")))?;
                let ib = find(&b).ok_or_else(|| bad(format!("eliminated {b:?} not a shape")))?;
                if ia == ib {
                    return Err(bad("the two eliminated shapes must differ".into()));
                }
                (ia, ib)
            }
            None => {
                let is = |e: &Entry, p: u32, t: Trig| e.shape.power == p && e.shape.trig == t;
                let ia = self
                    .entries
                    .iter()
                    .position(|e| is(e, 0, Trig::Cos))
                    .ok_or_else(|| bad("no s^0 cos shape to satisfy x(0) = A".into()))?;
                let ib = self
                    .entries
                    .iter()
                    .position(|e| is(e, 1, Trig::Cos))
                    .or_else(|| self.entries.iter().position(|e| is(e, 0, Trig::Sin)))
                    .ok_or_else(|| bad("no s^1 cos or s^0 sin shape for x'(0) = v".into()))?;
                (ia, ib)
            }
        };
        for i in [e1, e2] {
            if self.entries[i].slot != Slot::Free {
                return Err(bad(format!("eliminated shape {i} cannot be fixed")));
            }
        }
        // exponent groups
        let mut groups: Vec<Shape> = Vec::new();
        let group_of = |s: &Shape, groups: &mut Vec<Shape>| -> usize {
            if let Some(g) = groups.iter().position(|g| g.same_exponent(s)) {
                groups[g].power = groups[g].power.max(s.power);
                g
            } else {
                groups.push(*s);
                groups.len() - 1
            }
        };
        let x0_group = if self.include_x0 {
            Some(group_of(&Shape::new(0, 1.0, 1, Trig::Cos), &mut groups))
        } else {
            None
        };
        let mut slots = Vec::new();
        for e in &self.entries {
            slots.push(group_of(&e.shape, &mut groups));
        }
        if groups.len() > MAX_GROUPS {
            return Err(bad(format!(
                "{} distinct exponents, at most {MAX_GROUPS}",
                groups.len()
            )));
        }
        let mut params = Vec::new();
        let mut names = Vec::new();
        let mut k = 0;
        for (i, e) in self.entries.iter().enumerate() {
            if i == e1 || i == e2 || e.slot != Slot::Free {
                continue;
            }
            k += 1;
            params.push(Param::Coef(i));
            names.push(e.name.clone().unwrap_or_else(|| format!("C{k}")));
        }
        if lambda == Slot::Free {
            params.push(Param::Lambda);
            names.push("lambda".into());
        }
        if omega == Slot::Free {
            params.push(Param::Omega);
            names.push("omega".into());
        }
        let mut built = BuiltAnsatz {
            mu,
            shapes: self
                .entries
                .iter()
                .zip(&slots)
                .map(|(e, &g)| Basis {
                    shape: e.shape,
                    group: g,
                    b: match e.shape.trig {
                        Trig::Cos => C64::ONE,
                        Trig::Sin => C64::new(0.0, -1.0),
                    },
                    fixed: match e.slot {
                        Slot::Fixed(v) => Some(v),
                        Slot::Free => None,
                    },
                })
                .collect(),
            groups: groups
                .iter()
                .map(|g| Group {
                    r: g.rate_lambda,
                    f: g.rate_fixed,
                    h: f64::from(g.harmonic),
                    top: g.power as usize + 2,
                    members: Vec::new(),
                })
                .collect(),
            x0_group,
            elim: [e1, e2],
            params,
            names,
            lambda,
            omega,
            param_of: Vec::new(),
        };
        for (j, &g) in slots.iter().enumerate() {
            built.groups[g].members.push(j);
        }
        built.param_of = (0..built.shapes.len())
            .map(|j| built.params.iter().position(|q| *q == Param::Coef(j)))
            .collect();
        Ok(built)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Param {
    Coef(usize),
    Lambda,
    Omega,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Basis {
    shape: Shape,
    group: usize,
    b: C64,
    fixed: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
struct Group {
    r: f64,
    f: f64,
    h: f64,
    /// Number of monomial jets needed: max power + 2 (one more for ∂/∂σ).
    top: usize,
    /// Indices of the shapes in this group.
    members: Vec<usize>,
}

/// An ansatz configured by [`AnsatzBuilder`]; implements [`Ansatz`] (allocation-free
/// evaluation, exact initial conditions, closed-form memory, analytic gradient).
#[derive(Debug, Clone, PartialEq)]
pub struct BuiltAnsatz {
    mu: f64,
    shapes: Vec<Basis>,
    groups: Vec<Group>,
    x0_group: Option<usize>,
    elim: [usize; 2],
    params: Vec<Param>,
    names: Vec<String>,
    lambda: Slot,
    omega: Slot,
    /// Parameter index of each shape's coefficient (None: eliminated or fixed).
    param_of: Vec<Option<usize>>,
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
        if let Slot::Fixed(v) = self.lambda {
            l = v;
        }
        if let Slot::Fixed(v) = self.omega {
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
            let sigma = C64::new(
                -(s.rate_lambda * r.l + s.rate_fixed),
                f64::from(s.harmonic) * r.w,
            );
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
            let unit = u1.powi(gr.h as u32);
            let ge = GroupExp::new(gr.r * l + gr.f, gr.h * w, unit, -self.mu, s);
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
