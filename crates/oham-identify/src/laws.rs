//! The identification laws: the damper force along a measured motion.
//!
//! Every law is written `F = F_fixed(θ) + Σ_j p_j A_j(θ)`: nonlinear parameters `θ` (rates,
//! flow index, internal stiffnesses, …) and linear ones `p` (yield forces, viscosities,
//! offsets, …) that variable projection eliminates ([`crate::fit`]). The states are
//! integrated along the samples, never by an ODE of a mass:
//!
//! - **memory** `y = ∫0^t μ e^{−μ(t−τ)} v dτ` (eqs. (8), (10)) exactly for `v` piecewise
//!   linear between samples ([`memory_state`]);
//! - the **Bingham body** (eq. (5)) exactly for `x` piecewise linear between samples
//!   ([`bingham_body_force`]: elastic and plastic phases in closed form, switch instants
//!   solved exactly);
//! - **Gamota–Filisko** (eq. (6)) by the exponential integrator of its affine phases
//!   (exact within a phase; the phase is fixed over each sample interval by the state at its
//!   start, so the switch instants are resolved to one sample: first order there) —
//!   stiff-stable at any rate ([`gamota_filisko_force`]);
//! - **Bouc–Wen** by classical RK4 in the displacement, `dz/dx = 1 − (β + γ sgn(ẋ z))|z|^n`
//!   (`A = 1`), with sub-steps no longer than a quarter of the saturation level
//!   `(β + γ)^{−1/n}` (fourth order in the sub-step; [`bouc_wen_state`]).
//!
//! Internal states start at 0 (a record from rest); the start-up part that the
//! configuration skips is integrated but not scored.
//!
//! For `paper`, `bingham` and `herschel-bulkley` the fitted force is evaluated through
//! [`oham_model::DamperLaw::damper_force`] of the law's [`Params`] ([`LawSpec::params`]),
//! the definition `simulate` and `fit` run.

use crate::data::Measurement;
use crate::dual::Real;
use crate::error::IdentifyError;
use oham_model::{DamperLaw, Params, sgn};

/// The laws `oham identify` fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LawKind {
    /// `c0 v + fc sgn v + f0` (Stanway's Bingham model, eq. (2)), `+ c y` with memory.
    Bingham,
    /// `c y + fc sgn v + f0`: BingMax with the offset, eqs. (8), (10).
    Paper,
    /// `(fc + k |v|^{1/m}) sgn v + f0` (eq. (3)), `+ c y` with memory.
    HerschelBulkley,
    /// Eq. (5): spring `k` in series with St. Venant `fc` and Newton `c0`, `F = u + f0`.
    BinghamBody,
    /// Eq. (6): Bingham (`fc`, `c0`) in series with Kelvin–Voigt (`k1`, `c1`) and spring `k2`.
    GamotaFilisko,
    /// Bouc–Wen (Spencer et al. 1997): `c0 v + k0 x + α z + f0`, `A = 1`.
    BoucWen,
}

impl LawKind {
    /// Every law, in the report's order.
    pub const ALL: [LawKind; 6] = [
        LawKind::Bingham,
        LawKind::Paper,
        LawKind::HerschelBulkley,
        LawKind::BinghamBody,
        LawKind::GamotaFilisko,
        LawKind::BoucWen,
    ];

    /// The configuration's name.
    pub fn name(self) -> &'static str {
        match self {
            LawKind::Bingham => "bingham",
            LawKind::Paper => "paper",
            LawKind::HerschelBulkley => "herschel-bulkley",
            LawKind::BinghamBody => "bingham-body",
            LawKind::GamotaFilisko => "gamota-filisko",
            LawKind::BoucWen => "bouc-wen",
        }
    }

    /// The law of a configuration name.
    ///
    /// # Errors
    /// [`IdentifyError::UnknownLaw`].
    pub fn from_name(name: &str) -> Result<Self, IdentifyError> {
        LawKind::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| IdentifyError::UnknownLaw {
                name: name.to_string(),
            })
    }

    /// Whether the law carries an internal state beyond the memory (and so cannot be
    /// simulated by `oham simulate` yet).
    pub fn has_internal_state(self) -> bool {
        matches!(
            self,
            LawKind::BinghamBody | LawKind::GamotaFilisko | LawKind::BoucWen
        )
    }
}

/// A law with its options.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LawSpec {
    /// Which law.
    pub kind: LawKind,
    /// Fit the memory term `c ∫ μ e^{−μ(t−τ)} v dτ` (only `bingham`, `paper`,
    /// `herschel-bulkley`; default only for `paper`).
    pub memory: bool,
    /// Fit Li's fluid mass `m_f a` (eq. (7)) from the derived acceleration (same laws).
    pub inertia: bool,
}

/// Physical dimension of a parameter: exponents of force, length and time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dims {
    /// Force exponent.
    pub f: f64,
    /// Length exponent.
    pub l: f64,
    /// Time exponent.
    pub t: f64,
}

const FORCE: Dims = Dims {
    f: 1.0,
    l: 0.0,
    t: 0.0,
};
const VISCOUS: Dims = Dims {
    f: 1.0,
    l: -1.0,
    t: 1.0,
};
const STIFFNESS: Dims = Dims {
    f: 1.0,
    l: -1.0,
    t: 0.0,
};
const RATE: Dims = Dims {
    f: 0.0,
    l: 0.0,
    t: -1.0,
};
const MASS: Dims = Dims {
    f: 1.0,
    l: -1.0,
    t: 2.0,
};
const NONE: Dims = Dims {
    f: 0.0,
    l: 0.0,
    t: 0.0,
};

/// A parameter of a law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamInfo {
    /// Report name.
    pub name: &'static str,
    /// Dimension (the Herschel–Bulkley consistency's and Bouc–Wen's depend on the exponent:
    /// see [`LawSpec::dims`]).
    pub dims: Dims,
    /// Whether the parameter is bounded below by 0 (all but offsets); no upper bounds.
    pub nonneg: bool,
}

const fn p(name: &'static str, dims: Dims, nonneg: bool) -> ParamInfo {
    ParamInfo { name, dims, nonneg }
}

/// The columns of one evaluation: `F = fixed + Σ p_j cols[j]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Basis {
    /// The part with no linear coefficient (the internal force `u` of the Bingham body and
    /// Gamota–Filisko), or empty.
    pub fixed: Vec<f64>,
    /// One column per linear parameter, full record length.
    pub cols: Vec<Vec<f64>>,
    /// The memory state, when the law has memory (for [`LawSpec::params`]' force).
    pub memory: Vec<f64>,
}

impl LawSpec {
    /// A law with its default options (memory only for `paper`, no inertia).
    pub fn new(kind: LawKind) -> Self {
        LawSpec {
            kind,
            memory: kind == LawKind::Paper,
            inertia: false,
        }
    }

    /// Whether the memory and inertia options apply to this law.
    pub fn has_options(&self) -> bool {
        matches!(
            self.kind,
            LawKind::Bingham | LawKind::Paper | LawKind::HerschelBulkley
        )
    }

    /// The report's name: the law's name plus the options that differ from its defaults
    /// (`"bingham+memory"`, `"paper-memory"`, `"+inertia"`).
    pub fn label(&self) -> String {
        let d = LawSpec::new(self.kind);
        let mut s = self.kind.name().to_string();
        if self.memory != d.memory {
            s.push_str(if self.memory { "+memory" } else { "-memory" });
        }
        if self.inertia != d.inertia {
            s.push_str("+inertia");
        }
        s
    }

    /// The nonlinear parameters, in order.
    pub fn nonlinear(&self) -> Vec<ParamInfo> {
        let mut v = match self.kind {
            LawKind::Bingham | LawKind::Paper => vec![],
            LawKind::HerschelBulkley => vec![p("m", NONE, true)],
            LawKind::BinghamBody => vec![
                p("k", STIFFNESS, true),
                p("fc", FORCE, true),
                p("c0", VISCOUS, true),
            ],
            LawKind::GamotaFilisko => vec![
                p("k1", STIFFNESS, true),
                p("k2", STIFFNESS, true),
                p("c1", VISCOUS, true),
                p("c0", VISCOUS, true),
                p("fc", FORCE, true),
            ],
            LawKind::BoucWen => vec![
                p("gamma", NONE, true),
                p("bw_beta", NONE, true),
                p("n", NONE, true),
            ],
        };
        if self.memory && self.has_options() {
            v.push(p("mu", RATE, true));
        }
        v
    }

    /// The linear parameters, in order.
    pub fn linear(&self) -> Vec<ParamInfo> {
        let mut v = match self.kind {
            LawKind::Bingham => vec![
                p("fc", FORCE, true),
                p("c0", VISCOUS, true),
                p("f0", FORCE, false),
            ],
            LawKind::Paper => vec![p("fc", FORCE, true), p("f0", FORCE, false)],
            LawKind::HerschelBulkley => vec![
                p("fc", FORCE, true),
                p("k", NONE, true),
                p("f0", FORCE, false),
            ],
            LawKind::BinghamBody | LawKind::GamotaFilisko => vec![p("f0", FORCE, false)],
            LawKind::BoucWen => vec![
                p("c0", VISCOUS, true),
                p("k0", STIFFNESS, true),
                p("bw_alpha", STIFFNESS, true),
                p("f0", FORCE, false),
            ],
        };
        if self.has_options() {
            if self.memory {
                v.push(p("c", VISCOUS, true));
            }
            if self.inertia {
                v.push(p("m_f", MASS, true));
            }
        }
        v
    }

    /// All parameter names: nonlinear, then linear.
    pub fn names(&self) -> Vec<&'static str> {
        self.nonlinear()
            .iter()
            .chain(self.linear().iter())
            .map(|p| p.name)
            .collect()
    }

    /// The dimension of parameter `name` given the nonlinear values `theta` (the
    /// Herschel–Bulkley consistency `k` is N·(s/m)^{1/m}; Bouc–Wen's `gamma`, `bw_beta` are
    /// m^{−n}).
    pub fn dims(&self, name: &str, theta: &[f64]) -> Dims {
        let nl = self.nonlinear();
        let val = |n: &str| {
            nl.iter()
                .position(|q| q.name == n)
                .map_or(1.0, |i| theta[i])
        };
        match (self.kind, name) {
            (LawKind::HerschelBulkley, "k") => {
                let e = 1.0 / val("m");
                Dims {
                    f: 1.0,
                    l: -e,
                    t: e,
                }
            }
            (LawKind::BoucWen, "gamma" | "bw_beta") => Dims {
                f: 0.0,
                l: -val("n"),
                t: 0.0,
            },
            _ => nl
                .iter()
                .chain(self.linear().iter())
                .find(|q| q.name == name)
                .map_or(NONE, |q| q.dims),
        }
    }

    /// The columns along the whole record for the nonlinear values `theta` (natural units,
    /// SI).
    pub fn basis(&self, m: &Measurement, theta: &[f64]) -> Basis {
        let pre = Pre::new(m, self);
        self.columns(m, theta, &pre).to_basis()
    }

    /// [`LawSpec::basis`] at any [`Real`] scalars (values, or duals carrying the
    /// sensitivities to `theta`): the columns that do not depend on `theta` are borrowed from
    /// the record or from `pre`.
    pub(crate) fn columns<'a, T: Real>(
        &self,
        m: &'a Measurement,
        theta: &[T],
        pre: &'a Pre,
    ) -> Columns<'a, T> {
        let memory = (self.memory && self.has_options())
            .then(|| memory_state(&m.t, &m.v, theta[theta.len() - 1]));
        let mut fixed = Vec::new();
        let data = Col::Data;
        let mut cols = match self.kind {
            LawKind::Bingham => vec![data(&pre.sg), data(&m.v), data(&pre.one)],
            LawKind::Paper => vec![data(&pre.sg), data(&pre.one)],
            LawKind::HerschelBulkley => {
                // sgn(v)|v|^{1/m} = sgn(v) e^{ln|v|/m}, ln|v| once per record.
                let e = T::cst(1.0) / theta[0];
                let hb = pre
                    .lnv
                    .iter()
                    .zip(&pre.sg)
                    .map(|(&l, &s)| {
                        if s == 0.0 {
                            T::cst(0.0)
                        } else {
                            (e * l).exp() * s
                        }
                    })
                    .collect();
                vec![data(&pre.sg), Col::Param(hb), data(&pre.one)]
            }
            LawKind::BinghamBody => {
                fixed = bingham_body_force(&m.t, &m.x, theta[0], theta[1], theta[2]);
                vec![data(&pre.one)]
            }
            LawKind::GamotaFilisko => {
                fixed = gamota_filisko_force(
                    &m.t, &m.x, theta[0], theta[1], theta[2], theta[3], theta[4],
                );
                vec![data(&pre.one)]
            }
            LawKind::BoucWen => {
                let z = bouc_wen_state(&m.x, theta[0], theta[1], theta[2]);
                vec![data(&m.v), data(&m.x), Col::Param(z), data(&pre.one)]
            }
        };
        let mut memory_col = None;
        if self.has_options() {
            if let Some(y) = memory {
                memory_col = Some(cols.len());
                cols.push(Col::Param(y));
            }
            if self.inertia {
                cols.push(data(&pre.a));
            }
        }
        Columns {
            fixed,
            cols,
            memory: memory_col,
        }
    }

    /// The [`Params`] of a law without internal state (`paper`, `bingham`,
    /// `herschel-bulkley`) in SI: memory `c̄` enters `Params` as `c = c̄/2` (its `2c·y`),
    /// `fc` as `β`, no spring (`α = 0`). `None` for the laws with an internal state.
    ///
    /// # Errors
    /// [`IdentifyError::Model`] if the model rejects a value.
    pub fn params(&self, theta: &[f64], lin: &[f64]) -> Result<Option<Params>, IdentifyError> {
        if self.kind.has_internal_state() {
            return Ok(None);
        }
        let get = |list: &[ParamInfo], vals: &[f64], name: &str| {
            list.iter()
                .position(|q| q.name == name)
                .map_or(0.0, |i| vals[i])
        };
        let (nl, li) = (self.nonlinear(), self.linear());
        let model = |e| IdentifyError::Model {
            law: self.label(),
            source: e,
        };
        let mu = if self.memory {
            get(&nl, theta, "mu")
        } else {
            1.0
        };
        let c = get(&li, lin, "c");
        let mut params = Params::new(0.5 * c, mu, 0.0, get(&li, lin, "fc"), get(&li, lin, "f0"))
            .map_err(model)?;
        let c0 = get(&li, lin, "c0");
        if c0 != 0.0 {
            params = params.with_viscous(c0).map_err(model)?;
        }
        if self.kind == LawKind::HerschelBulkley {
            params = params
                .with_herschel_bulkley(get(&li, lin, "k"), get(&nl, theta, "m"))
                .map_err(model)?;
        }
        let mf = get(&li, lin, "m_f");
        if mf != 0.0 {
            params = params.with_added_mass(mf).map_err(model)?;
        }
        Ok(Some(params))
    }

    /// The model force along the whole record for parameters `theta` (nonlinear) and `lin`
    /// (linear): through [`DamperLaw::damper_force`] for the laws without internal state,
    /// `fixed + Σ p_j A_j` for the others.
    ///
    /// # Errors
    /// As [`LawSpec::params`].
    pub fn force(
        &self,
        m: &Measurement,
        theta: &[f64],
        lin: &[f64],
    ) -> Result<Vec<f64>, IdentifyError> {
        self.force_with(m, theta, lin, &self.basis(m, theta))
    }

    /// [`LawSpec::force`] with the basis of `theta` already evaluated.
    ///
    /// # Errors
    /// As [`LawSpec::params`].
    pub fn force_with(
        &self,
        m: &Measurement,
        theta: &[f64],
        lin: &[f64],
        b: &Basis,
    ) -> Result<Vec<f64>, IdentifyError> {
        if let Some(params) = self.params(theta, lin)? {
            let n = m.t.len();
            return Ok((0..n)
                .map(|i| {
                    let a = if self.inertia {
                        m.a.get(i).copied().unwrap_or(0.0)
                    } else {
                        0.0
                    };
                    let y = if self.memory { b.memory[i] } else { 0.0 };
                    params.damper_force(a, m.v[i], y, sgn(m.v[i]))
                })
                .collect());
        }
        Ok(combine(b, lin))
    }
}

/// `fixed + Σ p_j cols[j]`.
pub fn combine(b: &Basis, lin: &[f64]) -> Vec<f64> {
    let n = b.cols.first().map_or(b.fixed.len(), Vec::len);
    (0..n)
        .map(|i| {
            let mut s = if b.fixed.is_empty() { 0.0 } else { b.fixed[i] };
            for (c, &p) in b.cols.iter().zip(lin) {
                s += p * c[i];
            }
            s
        })
        .collect()
}

/// What the columns read from a record and never change: `sgn v`, ones, `ln|v|` (0 where
/// `v = 0`), the acceleration (zeros where none was derived).
#[derive(Debug, Clone)]
pub(crate) struct Pre {
    pub(crate) sg: Vec<f64>,
    pub(crate) one: Vec<f64>,
    pub(crate) lnv: Vec<f64>,
    pub(crate) a: Vec<f64>,
}

impl Pre {
    /// What `spec`'s columns need of `m` (`ln|v|` only for Herschel–Bulkley).
    pub(crate) fn new(m: &Measurement, spec: &LawSpec) -> Self {
        let n = m.t.len();
        Pre {
            sg: m.v.iter().map(|&v| sgn(v)).collect(),
            one: vec![1.0; n],
            lnv: if spec.kind == LawKind::HerschelBulkley {
                m.v.iter()
                    .map(|&v| if v == 0.0 { 0.0 } else { v.abs().ln() })
                    .collect()
            } else {
                Vec::new()
            },
            a: if m.a.len() == n {
                m.a.clone()
            } else {
                vec![0.0; n]
            },
        }
    }
}

/// A column of [`Columns`]: data (no dependence on the nonlinear parameters) or a function
/// of them.
#[derive(Debug, Clone)]
pub(crate) enum Col<'a, T> {
    /// Independent of `theta`.
    Data(&'a [f64]),
    /// Depends on `theta` (memory, Herschel–Bulkley's power, Bouc–Wen's `z`).
    Param(Vec<T>),
}

impl Col<'_, f64> {
    /// The values.
    pub(crate) fn values(&self) -> &[f64] {
        match self {
            Col::Data(d) => d,
            Col::Param(p) => p,
        }
    }
}

impl Columns<'_, f64> {
    /// The owned [`Basis`].
    pub(crate) fn to_basis(&self) -> Basis {
        Basis {
            fixed: self.fixed.clone(),
            cols: self.cols.iter().map(|c| c.values().to_vec()).collect(),
            memory: self
                .memory
                .map_or_else(Vec::new, |j| self.cols[j].values().to_vec()),
        }
    }
}

/// The columns of one evaluation at scalars `T`: `F = fixed + Σ p_j cols[j]`.
#[derive(Debug, Clone)]
pub(crate) struct Columns<'a, T> {
    /// The part with no linear coefficient, or empty.
    pub(crate) fixed: Vec<T>,
    /// One column per linear parameter.
    pub(crate) cols: Vec<Col<'a, T>>,
    /// Which column is the memory state.
    pub(crate) memory: Option<usize>,
}

/// The memory state `y(t) = ∫0^t μ e^{−μ(t−τ)} v(τ) dτ` (eqs. (8), (10)), `y(t0) = 0`,
/// exactly for `v` linear between samples: with `h = t_i − t_{i−1}`, `e = e^{−μh}`, slope
/// `s = (v_i − v_{i−1})/h`,
///
/// ```text
/// y_i = e y_{i−1} + (1 − e) v_{i−1} + s (h − (1 − e)/μ).
/// ```
///
/// Generic over [`Real`]: on duals it carries `∂y/∂μ` by the derivative of the same
/// recursion (exact for the same piecewise-linear `v`).
pub fn memory_state<T: Real>(t: &[f64], v: &[f64], mu: T) -> Vec<T> {
    let mut y = vec![T::cst(0.0); t.len()];
    // (h, e, 1 − e, h − (1 − e)/μ) of the last interval: intervals read from text differ in
    // the last bits, and those equal to 1e-12 relative share the coefficients.
    let mut cache: Option<(f64, T, T, T)> = None;
    for i in 1..t.len() {
        let h = t[i] - t[i - 1];
        let (e, one_minus_e, tail) = match cache {
            Some((hc, e, o, tl)) if (hc - h).abs() <= 1e-12 * h => (e, o, tl),
            _ => {
                // 1 − e without cancellation for small μh.
                let q = mu * h;
                let one_minus_e = -((-q).exp_m1());
                let tail = if q.val() < 1e-3 {
                    // h − (1 − e)/μ = μh²/2 − μ²h³/6 + …
                    q * h * (T::cst(0.5) - q / 6.0 + q * q / 24.0)
                } else {
                    T::cst(h) - one_minus_e / mu
                };
                let e = T::cst(1.0) - one_minus_e;
                cache = Some((h, e, one_minus_e, tail));
                (e, one_minus_e, tail)
            }
        };
        let s = (v[i] - v[i - 1]) / h;
        y[i] = e * y[i - 1] + one_minus_e * v[i - 1] + tail * s;
    }
    y
}

/// The Bingham body's internal force `u = F − f0` (eq. (5)): a spring `k` in series with the
/// St. Venant element `fc` and the dashpot `c0` in parallel, so only the spring deforms while
/// `|u| ≤ fc` (the paper prints the threshold on `|F|`: with the offset it is `|F − f0|`),
///
/// ```text
/// u' = k v − (k/c0)·dz_fc(u),   dz_fc(u) = sgn(u) max(|u| − fc, 0),
/// ```
///
/// integrated exactly for `x` linear between samples (`v` constant on each interval): the
/// elastic phase is linear, the plastic phase relaxes exponentially towards `±fc + c0 v`, and
/// the instants of entering and leaving the yield surface are solved in closed form. `u(t0) = 0`.
///
/// Generic over [`Real`]: on duals it carries `∂u/∂(k, fc, c0)`, the derivative of the same
/// closed forms (switch instants included).
pub fn bingham_body_force<T: Real>(t: &[f64], x: &[f64], k: T, fc: T, c0: T) -> Vec<T> {
    let zero = T::cst(0.0);
    let mut out = vec![zero; t.len()];
    let mut u = zero;
    let r = k / c0;
    let fcv = fc.val();
    for i in 1..t.len() {
        let h = t[i] - t[i - 1];
        let vb = (x[i] - x[i - 1]) / h;
        let mut tau = T::cst(h);
        // At most: elastic → plastic → elastic → plastic within one interval.
        for _ in 0..4 {
            if tau.val() <= 0.0 {
                break;
            }
            let uv = u.val();
            let outward = uv * vb > 0.0;
            if uv.abs() < fcv
                || (uv.abs() == fcv && !outward)
                || (fcv == 0.0 && uv == 0.0 && vb == 0.0)
            {
                // Elastic.
                if vb == 0.0 {
                    break;
                }
                let target = fc * vb.signum();
                let ts = (target - u) / (k * vb);
                if ts.val() >= tau.val() {
                    u = u + k * vb * tau;
                    break;
                }
                u = target;
                tau = tau - ts.max0();
            } else {
                // Plastic on side s: w = u − s fc obeys w' = k v − (k/c0) w.
                let s = uv.signum();
                let w = u - fc * s;
                let ws = c0 * vb;
                if s * ws.val() >= 0.0 {
                    u = fc * s + ws + (w - ws) * (-(r * tau)).exp();
                    break;
                }
                // w decays towards ws of the other sign: it reaches 0 at ts.
                let ts = ((w - ws) / (-ws)).ln() / r;
                if ts.val() >= tau.val() {
                    u = fc * s + ws + (w - ws) * (-(r * tau)).exp();
                    break;
                }
                u = fc * s;
                tau = tau - ts.max0();
                // Now moving inward: the next pass is elastic (|u| = fc, not outward).
            }
        }
        out[i] = u;
    }
    out
}

/// Gamota–Filisko's internal force `u = F − f0` (eq. (6)): Bingham (`fc`, `c0`) in series with
/// a Kelvin–Voigt element (`k1`, `c1`) and a spring `k2`. With `w` the Kelvin–Voigt
/// extension, `u = k2 (x − x2)`, `u = k1 w + c1 w'`, and the Bingham element slipping at
/// `x1' = dz_fc(u)/c0` only while `|u| > fc` (the paper's pre-yield line prints `k` for `k1`,
/// and its threshold `|F|` is `|F − f0|` with the offset):
///
/// ```text
/// u' = k2 v − (k2/c1)(u − k1 w) − [plastic] (k2/c0)(u − sgn(u) fc),   w' = (u − k1 w)/c1.
/// ```
///
/// Each phase is affine in `(u, w)`; over a sample interval (constant `v`) it is integrated
/// exactly by the exponential of the augmented 3×3 matrix, with the phase chosen by the
/// state at the interval's start. `u(t0) = w(t0) = 0`. Generic over [`Real`] (on duals: the
/// sensitivities by the derivative of the same exponentials).
pub fn gamota_filisko_force<T: Real>(
    t: &[f64],
    x: &[f64],
    k1: T,
    k2: T,
    c1: T,
    c0: T,
    fc: T,
) -> Vec<T> {
    let zero = T::cst(0.0);
    let mut out = vec![zero; t.len()];
    let (mut u, mut w) = (zero, zero);
    type Phases<T> = (f64, [[T; 3]; 3], [[T; 3]; 3]);
    let mut cache: Option<Phases<T>> = None;
    let fcv = fc.val();
    let k2c0 = k2 / c0;
    for i in 1..t.len() {
        let h = t[i] - t[i - 1];
        let vb = (x[i] - x[i - 1]) / h;
        let (el, pl) = match cache {
            // Sample intervals read from text differ in the last bits; intervals equal to
            // 1e-12 relative share one exponential (an error far below the data's digits).
            Some((hc, e, p)) if (hc - h).abs() <= 1e-12 * hc => (e, p),
            _ => {
                // Augmented generator: exp([[M h, e1 h], [0, 0]]) holds e^{Mh} and, in its
                // third column, ∫0^h e^{Mτ} dτ e1 (the response to the forcing (b0, 0)).
                let ge = [
                    [-(k2 / c1) * h, k2 * k1 / c1 * h, T::cst(h)],
                    [T::cst(h) / c1, -(k1 / c1) * h, zero],
                    [zero, zero, zero],
                ];
                let mut gp = ge;
                gp[0][0] = gp[0][0] - k2c0 * h;
                let e = expm3(ge);
                let p = expm3(gp);
                cache = Some((h, e, p));
                (e, p)
            }
        };
        let uv = u.val();
        let plastic = uv.abs() > fcv || (uv.abs() == fcv && uv * vb > 0.0);
        let (e, b0) = if plastic {
            (pl, k2 * vb + k2c0 * fc * uv.signum())
        } else {
            (el, k2 * vb)
        };
        let un = e[0][0] * u + e[0][1] * w + e[0][2] * b0;
        let wn = e[1][0] * u + e[1][1] * w + e[1][2] * b0;
        u = un;
        w = wn;
        out[i] = u;
    }
    out
}

fn mat3_mul<T: Real>(a: &[[T; 3]; 3], b: &[[T; 3]; 3]) -> [[T; 3]; 3] {
    let mut c = [[T::cst(0.0); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

/// `e^G` of a 3×3 matrix by scaling and squaring with an 18-term Taylor series (the scaled
/// matrix has norm ≤ 1/2, so the series' truncation error is below 2^{−18}/18! relative).
/// Generic over [`Real`]: the number of squarings is chosen from the values.
pub fn expm3<T: Real>(g: [[T; 3]; 3]) -> [[T; 3]; 3] {
    let norm = g
        .iter()
        .map(|r| r.iter().map(|v| v.val().abs()).sum::<f64>())
        .fold(0.0f64, f64::max);
    if !norm.is_finite() {
        return [[T::cst(f64::NAN); 3]; 3];
    }
    let mut squarings = 0u32;
    let mut scale = 1.0;
    while norm * scale > 0.5 && squarings < 200 {
        scale *= 0.5;
        squarings += 1;
    }
    let a: [[T; 3]; 3] = g.map(|r| r.map(|v| v * scale));
    let (zero, one) = (T::cst(0.0), T::cst(1.0));
    let mut result = [[one, zero, zero], [zero, one, zero], [zero, zero, one]];
    let mut term = result;
    for k in 1..=18 {
        term = mat3_mul(&term, &a);
        let inv = 1.0 / k as f64;
        for row in &mut term {
            for v in row.iter_mut() {
                *v = *v * inv;
            }
        }
        for i in 0..3 {
            for j in 0..3 {
                result[i][j] = result[i][j] + term[i][j];
            }
        }
    }
    for _ in 0..squarings {
        result = mat3_mul(&result, &result);
    }
    result
}

/// Bouc–Wen's hysteretic state `z` (Spencer et al. 1997, `A = 1`), `z(t0) = 0`:
/// `z' = −γ |v| z |z|^{n−1} − β v |z|^n + v`, i.e. `dz/dx = 1 − (β + γ sgn(v z)) |z|^n` along
/// the displacement, by classical RK4 in `x` with `⌈4|Δx|/z_s⌉` sub-steps per sample
/// interval, `z_s = (β + γ)^{−1/n}` the saturation level (at most 64).
///
/// Generic over [`Real`]: on duals the stages carry `∂z/∂(γ, β, n)`, i.e. the sensitivity
/// equations integrated by the same RK4 steps (internal differentiation).
pub fn bouc_wen_state<T: Real>(x: &[f64], gamma: T, beta: T, n: T) -> Vec<T> {
    let mut out = vec![T::cst(0.0); x.len()];
    let zs = (beta.val() + gamma.val()).powf(-1.0 / n.val());
    let (plus, minus) = (beta + gamma, beta - gamma);
    let mut z = T::cst(0.0);
    for i in 1..x.len() {
        let dx = x[i] - x[i - 1];
        if dx == 0.0 {
            out[i] = z;
            continue;
        }
        let s = dx.signum();
        let f = |z: T| {
            let c = match sgn(s * z.val()) {
                q if q > 0.0 => plus,
                q if q < 0.0 => minus,
                _ => beta,
            };
            T::cst(1.0) - c * z.abs_pow(n)
        };
        let subs = if zs.is_finite() && zs > 0.0 {
            ((4.0 * dx.abs() / zs).ceil() as usize).clamp(1, 64)
        } else {
            1
        };
        let hh = dx / subs as f64;
        for _ in 0..subs {
            let k1 = f(z);
            let k2 = f(z + k1 * (0.5 * hh));
            let k3 = f(z + k2 * (0.5 * hh));
            let k4 = f(z + k3 * hh);
            z = z + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (hh / 6.0);
        }
        out[i] = z;
    }
    out
}
