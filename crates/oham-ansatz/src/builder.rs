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
use crate::built::{Basis, BuiltAnsatz, Freedom, Group, Param};
use crate::complex::C64;
use crate::eq40::{check_mu, check_positive};
use crate::error::AnsatzError;
use crate::shape::{MAX_GROUPS, MAX_POWER, MAX_SHAPES, Shape, Trig};
use oham_model::LawStructure;

#[derive(Debug, Clone, PartialEq)]
struct Entry {
    shape: Shape,
    name: Option<String>,
    slot: Freedom,
}

/// Configures a [`BuiltAnsatz`]. Defaults: no shapes, `x0` included, `λ` and `ω` free,
/// eliminated pair chosen automatically (the first `s⁰ cos` shape, then the first `s¹ cos` or
/// else `s⁰ sin` shape).
#[derive(Debug, Clone, PartialEq)]
pub struct AnsatzBuilder {
    mu: f64,
    entries: Vec<Entry>,
    eliminate: Option<(Shape, Shape)>,
    lambda: Freedom,
    omega: Freedom,
    include_x0: bool,
}

impl AnsatzBuilder {
    /// An empty builder for memory rate `mu` (validated in [`AnsatzBuilder::build`]).
    pub fn new(mu: f64) -> Self {
        Self {
            mu,
            entries: Vec::new(),
            eliminate: None,
            lambda: Freedom::Free,
            omega: Freedom::Free,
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
            slot: Freedom::Free,
        });
        self
    }

    /// Adds a basis function with a parameter name.
    pub fn named_shape(mut self, shape: Shape, name: &str) -> Self {
        self.entries.push(Entry {
            shape,
            name: Some(name.to_string()),
            slot: Freedom::Free,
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

    /// Adds the harmonics of a forcing's frequencies `Ω` (the forced eq. (29) + F), the
    /// shapes of [`forcing_shapes`] in its order.
    pub fn forcing_shapes(
        mut self,
        frequencies: &[f64],
        odd: usize,
        even: usize,
        degree: u32,
    ) -> Self {
        for shape in forcing_shapes(frequencies, odd, even, degree) {
            self = self.shape(shape);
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
                e.slot = Freedom::Fixed(value);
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
        self.lambda = Freedom::Fixed(lambda);
        self
    }

    /// Holds `ω` fixed (the paper's first step: `ω = 1.17`).
    pub fn fix_omega(mut self, omega: f64) -> Self {
        self.omega = Freedom::Fixed(omega);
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
            if s.harmonic == 0 && s.frequency_fixed == 0.0 && s.trig == Trig::Sin {
                return Err(bad(format!("shape {i}: sin with harmonic 0 is zero")));
            }
            for (f, v) in [
                ("rate_lambda", s.rate_lambda),
                ("rate_fixed", s.rate_fixed),
                ("frequency_fixed", s.frequency_fixed),
            ] {
                if !v.is_finite() {
                    return Err(AnsatzError::NotFinite {
                        field: format!("shape {i} {f}"),
                        value: v,
                    });
                }
            }
            if s.frequency_fixed < 0.0 {
                return Err(AnsatzError::OutOfDomain {
                    field: format!("shape {i} frequency_fixed"),
                    value: s.frequency_fixed,
                    domain: "must be >= 0",
                });
            }
            if let Freedom::Fixed(v) = e.slot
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
            Freedom::Fixed(v) => Freedom::Fixed(check_positive("lambda", v)?),
            f => f,
        };
        let omega = match self.omega {
            Freedom::Fixed(v) => Freedom::Fixed(check_positive("omega", v)?),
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
            if self.entries[i].slot != Freedom::Free {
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
            if i == e1 || i == e2 || e.slot != Freedom::Free {
                continue;
            }
            k += 1;
            params.push(Param::Coef(i));
            names.push(e.name.clone().unwrap_or_else(|| format!("C{k}")));
        }
        if lambda == Freedom::Free {
            params.push(Param::Lambda);
            names.push("lambda".into());
        }
        if omega == Freedom::Free {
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
                        Freedom::Fixed(v) => Some(v),
                        Freedom::Free => None,
                    },
                })
                .collect(),
            groups: groups
                .iter()
                .map(|g| Group {
                    r: g.rate_lambda,
                    f: g.rate_fixed,
                    h: f64::from(g.harmonic),
                    g: g.frequency_fixed,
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

/// The harmonics of a forcing's frequencies `Ω` (the forced eq. (29) + F): for each `Ω` in
/// `frequencies` and each `k` of `1, 3, 5, …` (the first `odd` odd multiples), then
/// `2, 4, …` (the first `even` even ones), the undamped `s^n {cos, sin}(kΩ s)`, `n ≤ degree`,
/// with `kΩ` fixed (not a parameter; [`Shape::with_fixed_frequency`]). On a segment
/// `[t_k, t_k + L]` in local time `s`, `cos(kΩ(t_k + s) + φ)` is a combination of `cos kΩs`
/// and `sin kΩs`, so these shapes carry the forced response's harmonics from any segment
/// start; the odd ones come first because an odd restoring law (the cubic spring, the
/// friction's `sgn`) makes odd harmonics of a harmonic excitation. A `kΩ` met twice (or not
/// finite and positive) is skipped.
pub fn forcing_shapes(frequencies: &[f64], odd: usize, even: usize, degree: u32) -> Vec<Shape> {
    let mut seen: Vec<f64> = Vec::new();
    let mut out = Vec::new();
    let ks: Vec<usize> = (0..odd)
        .map(|j| 2 * j + 1)
        .chain((1..=even).map(|j| 2 * j))
        .collect();
    for &w in frequencies {
        for &k in &ks {
            let f = k as f64 * w;
            if !(f.is_finite() && f > 0.0) || seen.contains(&f) {
                continue;
            }
            seen.push(f);
            for n in 0..=degree {
                for trig in [Trig::Cos, Trig::Sin] {
                    out.push(Shape::new(n, 0.0, 0, trig).with_fixed_frequency(f));
                }
            }
        }
    }
    out
}
