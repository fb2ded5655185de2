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
//! - **Bouc–Wen** by the Dormand–Prince 5(4) pair in the displacement,
//!   `dz/dx = 1 − (β + γ sgn(ẋ z))|z|^n` (`A = 1`), each sample interval halved while a step's
//!   estimated local error exceeds [`BOUC_WEN_RTOL`] of the saturation level `(β + γ)^{−1/n}`
//!   ([`bouc_wen_state`]; this resolves the cusp of `|z|^n` at `z = 0` for `n < 1`).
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
use oham_model::{DamperLaw, Params};

mod states;
pub use states::{
    BOUC_WEN_MAX_STEPS, BOUC_WEN_MEAN_STEPS, BOUC_WEN_RTOL, bingham_body_force, bouc_wen_state,
    expm3, gamota_filisko_force, memory_state,
};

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
                fixed = bingham_body_force(&m.t, m.state_path(), theta[0], theta[1], theta[2]);
                vec![data(&pre.one)]
            }
            LawKind::GamotaFilisko => {
                fixed = gamota_filisko_force(
                    &m.t,
                    m.state_path(),
                    theta[0],
                    theta[1],
                    theta[2],
                    theta[3],
                    theta[4],
                );
                vec![data(&pre.one)]
            }
            LawKind::BoucWen => {
                let z = bouc_wen_state(m.state_path(), theta[0], theta[1], theta[2]);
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
        let cols: Vec<&[f64]> = b.cols.iter().map(Vec::as_slice).collect();
        self.force_of(m, theta, lin, (&b.fixed, &cols, &b.memory), None)
    }

    /// The one evaluation behind [`LawSpec::force_with`] and [`Columns::force`], on borrowed
    /// columns `(fixed, cols, memory)`, with `m`'s [`Measurement::signs`] (or those already
    /// formed: `signs`).
    fn force_of(
        &self,
        m: &Measurement,
        theta: &[f64],
        lin: &[f64],
        (fixed, cols, memory): (&[f64], &[&[f64]], &[f64]),
        signs: Option<&[f64]>,
    ) -> Result<Vec<f64>, IdentifyError> {
        if let Some(params) = self.params(theta, lin)? {
            let n = m.t.len();
            let a = (self.inertia && m.a.len() == n).then_some(&m.a[..]);
            let y = (self.memory && memory.len() == n).then_some(memory);
            let formed;
            let s = match signs.filter(|s| s.len() == n) {
                Some(s) => s,
                None => {
                    formed = m.signs();
                    &formed[..]
                }
            };
            return Ok(damper_force_along(&params, &m.v, s, a, y));
        }
        Ok(combine_slices(fixed, cols, lin))
    }
}

/// [`DamperLaw::damper_force`] at every sample of `v` with its value `s` of `sgn v`
/// ([`Measurement::signs`]), with the acceleration `a` and the memory `y` where given (0 where
/// not): the values of the per-sample call, bit for bit.
fn damper_force_along(
    law: &Params,
    v: &[f64],
    s: &[f64],
    a: Option<&[f64]>,
    y: Option<&[f64]>,
) -> Vec<f64> {
    let zeros = || std::iter::repeat(0.0);
    match (a, y) {
        (None, None) => along(law, v, s, zeros(), zeros()),
        (Some(a), None) => along(law, v, s, a.iter().copied(), zeros()),
        (None, Some(y)) => along(law, v, s, zeros(), y.iter().copied()),
        (Some(a), Some(y)) => along(law, v, s, a.iter().copied(), y.iter().copied()),
    }
}

/// The one loop of [`damper_force_along`], a straight pass into a buffer of its own, so that
/// the law's fields are read once (through a closure's captured reference they were read
/// again at every sample: 47 instructions per sample against 18 here).
fn along(
    law: &Params,
    v: &[f64],
    s: &[f64],
    a: impl Iterator<Item = f64>,
    y: impl Iterator<Item = f64>,
) -> Vec<f64> {
    let mut out = vec![0.0; v.len()];
    for ((((o, &v), &s), a), y) in out.iter_mut().zip(v).zip(s).zip(a).zip(y) {
        *o = law.damper_force(a, v, y, s);
    }
    out
}

/// `fixed + Σ p_j cols[j]`.
pub fn combine(b: &Basis, lin: &[f64]) -> Vec<f64> {
    let cols: Vec<&[f64]> = b.cols.iter().map(Vec::as_slice).collect();
    combine_slices(&b.fixed, &cols, lin)
}

/// [`combine`] on borrowed columns.
fn combine_slices(fixed: &[f64], cols: &[&[f64]], lin: &[f64]) -> Vec<f64> {
    let n = cols.first().map_or(fixed.len(), |c| c.len());
    let mut out = if fixed.is_empty() {
        vec![0.0; n]
    } else {
        fixed.to_vec()
    };
    for (c, &p) in cols.iter().zip(lin) {
        for (o, a) in out.iter_mut().zip(c.iter()) {
            *o += p * a;
        }
    }
    out
}

/// What the columns read from a record and never change: `sgn v`, ones, `ln|v|` (0 where
/// `v = 0`), the acceleration (zeros where none was derived; empty without inertia).
#[derive(Debug, Clone)]
pub(crate) struct Pre {
    pub(crate) sg: Vec<f64>,
    pub(crate) one: Vec<f64>,
    pub(crate) lnv: Vec<f64>,
    pub(crate) a: Vec<f64>,
}

impl Pre {
    /// What `spec`'s columns need of `m` (`ln|v|` only for Herschel–Bulkley, the
    /// acceleration only with inertia).
    pub(crate) fn new(m: &Measurement, spec: &LawSpec) -> Self {
        let n = m.t.len();
        Pre {
            sg: m.signs(),
            one: vec![1.0; n],
            lnv: if spec.kind == LawKind::HerschelBulkley {
                m.v.iter()
                    .map(|&v| if v == 0.0 { 0.0 } else { v.abs().ln() })
                    .collect()
            } else {
                Vec::new()
            },
            a: if !spec.inertia {
                Vec::new()
            } else if m.a.len() == n {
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
    /// The model force along the whole record at these columns ([`LawSpec::force_with`]
    /// without the copies of a [`Basis`]), with the signs `pre` holds (`m`'s).
    ///
    /// # Errors
    /// As [`LawSpec::params`].
    pub(crate) fn force(
        &self,
        m: &Measurement,
        spec: &LawSpec,
        theta: &[f64],
        lin: &[f64],
        pre: &Pre,
    ) -> Result<Vec<f64>, IdentifyError> {
        let cols: Vec<&[f64]> = self.cols.iter().map(Col::values).collect();
        let memory = self.memory.map_or(&[][..], |j| self.cols[j].values());
        spec.force_of(m, theta, lin, (&self.fixed, &cols, memory), Some(&pre.sg))
    }

    /// `fixed + Σ lin_j cols_j` along the whole record: the variable projection's model at
    /// any linear values, signs unchecked (equal to [`Columns::force`] where those are
    /// admissible: `tests/roundtrip.rs`, `damper_force_is_the_fitted_combination`).
    pub(crate) fn combination(&self, lin: &[f64]) -> Vec<f64> {
        let cols: Vec<&[f64]> = self.cols.iter().map(Col::values).collect();
        combine_slices(&self.fixed, &cols, lin)
    }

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
