//! The TOML configuration of a damper run.
//!
//! ```toml
//! [model]            # dimensionless, eq. (29)–(30) …
//! c = 0.1
//! mu = 20.0
//! alpha = 1.0
//! beta = 0.1
//! f0 = 0.1
//! A = 5.0
//! v0 = 0.1
//! # law = "paper"  # the default (eq. (29)); or "bingham" with c0 = …, or "herschel-bulkley"
//! #                # with consistency = …, flow_index = … (and optionally c0); added_mass = …
//! #                # adds Li's fluid mass to any law (see oham_model::law)
//! # … or instead a [dimensional] table: m, c_bar, mu_bar, k, alpha, beta, f0, A, v0_bar
//! # (eq. (10)–(11); scaled by the corrected eq. (28), t = t̄·√(k/m))
//! [time]
//! t_end = 10.0       # dimensionless
//! [fit]              # all optional
//! refine = 1e-11     # refined mode: J/L tolerance (DEFAULT_TOL); or breakpoints = [0.0, 3.5, 7.0, 10.0]
//! starts = 4         # generated multistart starts per segment
//! criterion = "least-squares"   # or "collocation", "galerkin"
//! method = "levenberg-marquardt" # the local solver; or "gauss-newton"
//! ansatz = { degree = 2, rates = [1.0], harmonics = [1, 2, 3] }   # the default; or "eq40" (the paper's), "law"
//! warm_accept = 1.0  # refined mode: skip generated starts where the warm start already meets tol (default 0: off)
//! [field]            # optional, eq. (4): parameters as functions of a field density B
//! B = 0.8            # >= 0
//! rate = 1.5         # α of eq. (4), > 0
//! beta = { zero = 0.05, saturated = 0.4 }   # Y(B) = Y∞ + (Y0 − Y∞)(2e^{−Bα} − e^{−2Bα})
//! ```
//!
//! A parameter given in `[field]` (any of `c, mu, alpha, beta, f0, c0, consistency`) is computed
//! from `B` and must not also be given in `[model]`.
//!
//! Rules: exactly one of `[model]` and `[dimensional]`; every parameter finite; `mu > 0`,
//! `c ≥ 0`, `beta ≥ 0` (and `m, k, mu_bar > 0`, `c_bar ≥ 0` for the dimensional form);
//! `t_end` finite and `> 0`; in `[fit]` at most one of `refine` (finite, `> 0`) and
//! `breakpoints` (strictly increasing, from `0` to `t_end`); `starts` in `1..=4096`. Without
//! `refine` or `breakpoints` the fit is refined mode at [`DEFAULT_TOL`]; without `ansatz`,
//! [`AnsatzChoice::recommended`]; `starts` defaults to 4 in refined mode and 16 with breakpoints (the optimiser's
//! defaults). Unknown keys are errors that name the key.

use crate::error::Error;
use oham_model::{Case, DamperLaw, Dimensional, ModelError, Params};
use oham_optim::{Criterion, Method, RefineSettings};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A validated configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// The dimensionless case (eq. (29)–(30)).
    pub case: Case,
    /// The dimensional damper it was scaled from, if given that way.
    pub dimensional: Option<Dimensional>,
    /// End of the interval `[0, t_end]` (dimensionless time).
    pub t_end: f64,
    /// How to fit.
    pub fit: FitConfig,
}

/// The `[fit]` table, validated, with defaults filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct FitConfig {
    /// Refined mode or given breakpoints.
    pub mode: FitMode,
    /// Generated starts per segment.
    pub starts: usize,
    /// The criterion of each segment fit.
    pub criterion: Criterion,
    /// The local solver of each start.
    pub method: Method,
    /// The ansatz family.
    pub ansatz: AnsatzChoice,
    /// Refined mode: run a trial segment's generated starts only where its warm starts miss
    /// `J ≤ warm_accept · tol · L` (`oham_optim::RefineSettings::warm_accept`; default 0, off).
    pub warm_accept: f64,
}

/// How the interval is divided.
#[derive(Debug, Clone, PartialEq)]
pub enum FitMode {
    /// Automatic segmentation, `J/L ≤ tol` (`refine = tol`).
    Refine {
        /// The tolerance on `J/L`.
        tol: f64,
    },
    /// The given breakpoints, `0 = b_0 < … < b_n = t_end`.
    Breakpoints(Vec<f64>),
}

/// The ansatz family of the fit.
#[derive(Debug, Clone, PartialEq)]
pub enum AnsatzChoice {
    /// The paper's eq. (40).
    Eq40,
    /// The builder's grid (`oham_ansatz::AnsatzBuilder::grid`): every `sⁿ e^{−rλs} {cos, sin}(hωs)`
    /// with `n ≤ degree`, `r` in `rates`, `h` in `harmonics` (only `cos` for `h = 0`).
    Grid {
        /// Highest power of `s`.
        degree: u32,
        /// Decay rates as multiples of `λ`.
        rates: Vec<f64>,
        /// Harmonics of `ω`.
        harmonics: Vec<u32>,
    },
    /// The shapes of the damper law's own first-order forcing `N(z0)`
    /// (`oham_ansatz::AnsatzBuilder::law_shapes` of the law's `oham_model::LawStructure`):
    /// for the paper's law those of eq. (35), for Herschel–Bulkley also the rate `λ/m` of
    /// `k|v|^{1/m}`.
    Law {
        /// Highest power of `s`.
        degree: u32,
        /// Odd harmonics `1, 3, …, 2·terms − 1` per friction power.
        terms: usize,
    },
}

/// `eq40`, or `grid d{degree} r{rates} h{harmonics}` with comma-separated lists (the name
/// sweep pages and `oham check` print).
impl std::fmt::Display for AnsatzChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AnsatzChoice::Eq40 => f.write_str("eq40"),
            AnsatzChoice::Grid {
                degree,
                rates,
                harmonics,
            } => {
                let list = |v: Vec<String>| v.join(",");
                write!(
                    f,
                    "grid d{degree} r{} h{}",
                    list(rates.iter().map(f64::to_string).collect()),
                    list(harmonics.iter().map(u32::to_string).collect())
                )
            }
            AnsatzChoice::Law { degree, terms } => write!(f, "law d{degree} n{terms}"),
        }
    }
}

/// The tool's default refined-mode tolerance on `J/L` (a `[fit]` table without `refine` or
/// `breakpoints`): `1e-11`, with [`AnsatzChoice::recommended`]. Chosen from the convergence
/// study (`docs/convergence.md`): the cheapest family and tolerance that bring the paper's case
/// below 1e-6 with margin (1.9e-7), and every study case below 3e-7; the robustness sweep at these
/// defaults is `docs/robustness-cli-default/`. (The library's `RefineSettings::default()` keeps
/// `1e-7`, which the paper's reproduction uses with eq. (40): a quicker, coarser setting.)
pub const DEFAULT_TOL: f64 = 1e-11;

impl AnsatzChoice {
    /// The tool's default ansatz: the builder's grid of `sⁿ e^{−λs} {cos, sin}(hωs)`, `n ≤ 2`,
    /// `h = 1, 2, 3` (18 parameters per segment; see [`DEFAULT_TOL`]).
    pub fn recommended() -> Self {
        AnsatzChoice::Grid {
            degree: 2,
            rates: vec![1.0],
            harmonics: vec![1, 2, 3],
        }
    }

    /// The ansatz itself, for the damper law `law` (its memory rate; for
    /// [`AnsatzChoice::Law`] its structure).
    ///
    /// # Errors
    /// The builder's or eq. (40)'s errors (e.g. too many shapes); for [`AnsatzChoice::Law`] a
    /// law without a structure.
    pub fn build<L: DamperLaw + ?Sized>(
        &self,
        law: &L,
    ) -> Result<std::sync::Arc<dyn oham_ansatz::Ansatz>, Error> {
        let mu = law.mu();
        Ok(match self {
            AnsatzChoice::Eq40 => std::sync::Arc::new(oham_ansatz::Eq40::new(mu)?),
            AnsatzChoice::Grid {
                degree,
                rates,
                harmonics,
            } => std::sync::Arc::new(
                oham_ansatz::AnsatzBuilder::new(mu)
                    .grid(*degree, rates, harmonics)
                    .build()?,
            ),
            AnsatzChoice::Law { .. } => std::sync::Arc::new(self.law_ansatz(law)?),
        })
    }

    /// The shapes of [`AnsatzChoice::Law`] for `law`, in the builder's order (`None` for the
    /// other families); what a report records so that `oham export` can rebuild the ansatz.
    ///
    /// # Errors
    /// As [`AnsatzChoice::build`].
    pub fn law_shapes<L: DamperLaw + ?Sized>(
        &self,
        law: &L,
    ) -> Result<Option<Vec<oham_ansatz::Shape>>, Error> {
        match self {
            AnsatzChoice::Law { .. } => Ok(Some(self.law_ansatz(law)?.shapes())),
            _ => Ok(None),
        }
    }

    fn law_ansatz<L: DamperLaw + ?Sized>(
        &self,
        law: &L,
    ) -> Result<oham_ansatz::BuiltAnsatz, Error> {
        let AnsatzChoice::Law { degree, terms } = self else {
            unreachable!("law_ansatz is called for AnsatzChoice::Law only")
        };
        let structure = law.structure().ok_or_else(|| {
            Error::invalid(
                "fit.ansatz",
                "law",
                "the damper law has no LawStructure: use a grid",
            )
        })?;
        Ok(oham_ansatz::AnsatzBuilder::new(law.mu())
            .law_shapes(&structure, *terms, *degree)
            .build()?)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrid {
    degree: i64,
    rates: Vec<f64>,
    harmonics: Vec<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    model: Option<RawModel>,
    field: Option<RawField>,
    dimensional: Option<RawDimensional>,
    time: RawTime,
    #[serde(default)]
    fit: RawFit,
}

/// The seven numbers of a dimensionless case (eq. (29)–(30)) as they are written in files: the
/// `[model]` table, the paper's `data/published.json`, a fit report's `model`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseValues {
    /// Memory coupling `c`.
    pub c: f64,
    /// Memory rate `μ`.
    pub mu: f64,
    /// Cubic stiffness `α`.
    pub alpha: f64,
    /// Yield force `β`.
    pub beta: f64,
    /// Offset `f0`.
    pub f0: f64,
    /// Initial displacement.
    #[serde(rename = "A")]
    pub a: f64,
    /// Initial velocity.
    pub v0: f64,
    /// The damper law: `"paper"` (eq. (29), the default), `"bingham"` (with a viscous term
    /// `c0 x'`, eq. (2)) or `"herschel-bulkley"` (`φ = β + k|x'|^{1/m}`, eq. (3)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub law: Option<String>,
    /// Viscous coefficient `c0 ≥ 0` (`"bingham"`: required; `"herschel-bulkley"`: optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c0: Option<f64>,
    /// Herschel–Bulkley consistency `k ≥ 0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub consistency: Option<f64>,
    /// Herschel–Bulkley flow index `m > 0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flow_index: Option<f64>,
    /// Li's added fluid mass `m_a ≥ 0` (eq. (7)), with any law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub added_mass: Option<f64>,
}

impl CaseValues {
    /// The validated case; errors name the field as `{table}.{field}`.
    ///
    /// # Errors
    /// [`Error::Invalid`] for a value out of its range, an unknown `law`, or law fields that do
    /// not belong to the law.
    pub fn to_case(&self, table: &str) -> Result<Case, Error> {
        let p = Params::new(self.c, self.mu, self.alpha, self.beta, self.f0)
            .map_err(|e| model_error(table, &e))?;
        let p = self.apply_law(p, table)?;
        Case::new(p, self.a, self.v0).map_err(|e| model_error(table, &e))
    }

    fn apply_law(&self, p: Params, table: &str) -> Result<Params, Error> {
        let law = self.law.as_deref().unwrap_or("paper");
        let field = |f: &str| format!("{table}.{f}");
        let forbid = |name: &str, v: Option<f64>| -> Result<(), Error> {
            match v {
                Some(v) => Err(Error::invalid(
                    field(name),
                    v,
                    &format!("does not belong to law = {law:?}"),
                )),
                None => Ok(()),
            }
        };
        let need = |name: &str, v: Option<f64>| -> Result<f64, Error> {
            v.ok_or_else(|| {
                Error::invalid(field(name), "missing", &format!("law = {law:?} needs it"))
            })
        };
        let p = match law {
            "paper" => {
                forbid("c0", self.c0)?;
                forbid("consistency", self.consistency)?;
                forbid("flow_index", self.flow_index)?;
                p
            }
            "bingham" => {
                forbid("consistency", self.consistency)?;
                forbid("flow_index", self.flow_index)?;
                p.with_viscous(need("c0", self.c0)?)
                    .map_err(|e| model_error(table, &e))?
            }
            "herschel-bulkley" => {
                let p = p
                    .with_viscous(self.c0.unwrap_or(0.0))
                    .map_err(|e| model_error(table, &e))?;
                p.with_herschel_bulkley(
                    need("consistency", self.consistency)?,
                    need("flow_index", self.flow_index)?,
                )
                .map_err(|e| model_error(table, &e))?
            }
            other => {
                return Err(Error::invalid(
                    field("law"),
                    format!("{other:?}"),
                    "must be \"paper\", \"bingham\" or \"herschel-bulkley\"",
                ));
            }
        };
        match self.added_mass {
            Some(m) => p.with_added_mass(m).map_err(|e| model_error(table, &e)),
            None => Ok(p),
        }
    }
}

impl From<&Case> for CaseValues {
    fn from(case: &Case) -> Self {
        let p = case.params();
        Self {
            c: p.c(),
            mu: p.mu(),
            alpha: p.alpha(),
            beta: p.beta(),
            f0: p.f0(),
            a: case.a(),
            v0: case.v0(),
            law: (!p.is_paper_law()).then(|| p.law_name().to_string()),
            c0: (p.c0() != 0.0).then(|| p.c0()),
            consistency: (p.consistency() != 0.0).then(|| p.consistency()),
            flow_index: (p.consistency() != 0.0).then(|| p.flow_index()),
            added_mass: (p.added_mass() != 0.0).then(|| p.added_mass()),
        }
    }
}

/// The `[field]` table (eq. (4)): a field density `B ≥ 0`, the rate `α > 0` (`rate`), and per
/// parameter its value at zero field and at saturation,
/// `Y(B) = Y∞ + (Y0 − Y∞)(2e^{−Bα} − e^{−2Bα})`. A parameter given here is computed from `B`
/// and must not also be given in `[model]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawField {
    #[serde(rename = "B")]
    b: f64,
    rate: f64,
    c: Option<FieldValue>,
    mu: Option<FieldValue>,
    alpha: Option<FieldValue>,
    beta: Option<FieldValue>,
    f0: Option<FieldValue>,
    c0: Option<FieldValue>,
    consistency: Option<FieldValue>,
}

/// A parameter's values at zero field (`zero`, `Y0`) and at saturation (`saturated`, `Y∞`).
#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct FieldValue {
    zero: f64,
    saturated: f64,
}

/// The `[model]` table as written: every parameter optional here, so that `[field]` may supply
/// it; [`RawModel::resolve`] requires each exactly once.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    c: Option<f64>,
    mu: Option<f64>,
    alpha: Option<f64>,
    beta: Option<f64>,
    f0: Option<f64>,
    #[serde(rename = "A")]
    a: f64,
    v0: f64,
    law: Option<String>,
    c0: Option<f64>,
    consistency: Option<f64>,
    flow_index: Option<f64>,
    added_mass: Option<f64>,
}

impl RawModel {
    fn resolve(self, field: Option<RawField>) -> Result<CaseValues, Error> {
        let (b, rate) = match &field {
            Some(f) => {
                if !(f.b.is_finite() && f.b >= 0.0) {
                    return Err(Error::invalid("field.B", f.b, "must be finite and >= 0"));
                }
                if !(f.rate.is_finite() && f.rate > 0.0) {
                    return Err(Error::invalid(
                        "field.rate",
                        f.rate,
                        "must be finite and > 0",
                    ));
                }
                (f.b, f.rate)
            }
            None => (0.0, 1.0),
        };
        let pick =
            |name: &str, m: Option<f64>, fv: Option<FieldValue>| -> Result<Option<f64>, Error> {
                match (m, fv) {
                    (Some(_), Some(_)) => Err(Error::invalid(
                        format!("model.{name}, field.{name}"),
                        "both",
                        "give it in [model] or in [field], not both",
                    )),
                    (Some(v), None) => Ok(Some(v)),
                    (None, Some(FieldValue { zero, saturated })) => {
                        for (k, v) in [("zero", zero), ("saturated", saturated)] {
                            if !v.is_finite() {
                                return Err(Error::invalid(
                                    format!("field.{name}.{k}"),
                                    v,
                                    "must be finite",
                                ));
                            }
                        }
                        Ok(Some(oham_model::field_dependent(b, rate, zero, saturated)))
                    }
                    (None, None) => Ok(None),
                }
            };
        let f = field.as_ref();
        let required = |name: &str, v: Option<f64>| -> Result<f64, Error> {
            v.ok_or_else(|| Error::invalid(format!("model.{name}"), "missing", "is required"))
        };
        Ok(CaseValues {
            c: required("c", pick("c", self.c, f.and_then(|f| f.c))?)?,
            mu: required("mu", pick("mu", self.mu, f.and_then(|f| f.mu))?)?,
            alpha: required("alpha", pick("alpha", self.alpha, f.and_then(|f| f.alpha))?)?,
            beta: required("beta", pick("beta", self.beta, f.and_then(|f| f.beta))?)?,
            f0: required("f0", pick("f0", self.f0, f.and_then(|f| f.f0))?)?,
            a: self.a,
            v0: self.v0,
            law: self.law,
            c0: pick("c0", self.c0, f.and_then(|f| f.c0))?,
            consistency: pick(
                "consistency",
                self.consistency,
                f.and_then(|f| f.consistency),
            )?,
            flow_index: self.flow_index,
            added_mass: self.added_mass,
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDimensional {
    m: f64,
    c_bar: f64,
    mu_bar: f64,
    k: f64,
    alpha: f64,
    beta: f64,
    f0: f64,
    #[serde(rename = "A")]
    a: f64,
    v0_bar: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTime {
    t_end: f64,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawFit {
    refine: Option<f64>,
    breakpoints: Option<Vec<f64>>,
    starts: Option<i64>,
    criterion: Option<String>,
    method: Option<String>,
    ansatz: Option<toml::Value>,
    warm_accept: Option<f64>,
}

/// Most generated starts a configuration may ask for.
pub const MAX_STARTS: usize = 4096;

/// `model.mu` etc. for a model error, with the rule in words.
fn model_error(table: &str, e: &ModelError) -> Error {
    let rename = |f: &str| match (table, f) {
        ("dimensional", "x_dot0") => "v0_bar".to_string(),
        _ => f.to_string(),
    };
    match e {
        ModelError::NotFinite { field, value } => Error::invalid(
            format!("{table}.{}", rename(field)),
            value,
            "must be finite",
        ),
        ModelError::NotPositive { field, value } => {
            Error::invalid(format!("{table}.{}", rename(field)), value, "must be > 0")
        }
        ModelError::Negative { field, value } => {
            Error::invalid(format!("{table}.{}", rename(field)), value, "must be >= 0")
        }
        other => Error::invalid(table, "…", &other.to_string()),
    }
}

impl Config {
    /// Read and validate a configuration file.
    ///
    /// # Errors
    /// [`Error::Read`] if the file cannot be read, otherwise as [`Config::from_toml`].
    pub fn load(path: &Path) -> Result<Self, Error> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Read {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Parse and validate a configuration; `origin` names it in messages.
    ///
    /// # Errors
    /// [`Error::Parse`] for invalid TOML, unknown keys, missing keys or wrong types;
    /// [`Error::Invalid`] naming the field, the value and the rule for a value out of range.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, Error> {
        let raw: Raw = toml::from_str(text).map_err(|e| Error::Parse {
            path: origin.to_string(),
            message: one_line(&e.to_string()),
        })?;
        if raw.field.is_some() && raw.model.is_none() {
            return Err(Error::invalid(
                "[field]",
                "with [dimensional]",
                "the field dependence maps into the dimensionless [model] table only",
            ));
        }
        let (case, dimensional) = match (raw.model, raw.dimensional) {
            (Some(_), Some(_)) => {
                return Err(Error::invalid(
                    "[model], [dimensional]",
                    "both",
                    "give exactly one of them",
                ));
            }
            (None, None) => {
                return Err(Error::invalid(
                    "[model], [dimensional]",
                    "neither",
                    "give exactly one of them",
                ));
            }
            (Some(m), None) => (m.resolve(raw.field)?.to_case("model")?, None),
            (None, Some(d)) => {
                let dim = Dimensional::new(oham_model::DimensionalSpec {
                    m: d.m,
                    c_bar: d.c_bar,
                    mu_bar: d.mu_bar,
                    k: d.k,
                    alpha: d.alpha,
                    beta: d.beta,
                    f0: d.f0,
                    a: d.a,
                    x_dot0: d.v0_bar,
                })
                .map_err(|e| model_error("dimensional", &e))?;
                let case = dim
                    .to_dimensionless()
                    .map_err(|e| model_error("dimensional", &e))?;
                (case, Some(dim))
            }
        };
        let t_end = raw.time.t_end;
        if !(t_end.is_finite() && t_end > 0.0) {
            return Err(Error::invalid(
                "time.t_end",
                t_end,
                "must be finite and > 0",
            ));
        }
        let fit = fit_config(raw.fit, t_end)?;
        if let AnsatzChoice::Law { .. } = fit.ansatz {
            // The law's shapes are known only now: let the builder check them (count) here.
            fit.ansatz.build(case.params()).map_err(|e| {
                Error::invalid(
                    "fit.ansatz",
                    fit.ansatz.to_string(),
                    &format!("the builder rejects the law's shapes: {e}"),
                )
            })?;
        }
        Ok(Self {
            case,
            dimensional,
            t_end,
            fit,
        })
    }
}

fn fit_config(f: RawFit, t_end: f64) -> Result<FitConfig, Error> {
    let mode = match (f.refine, f.breakpoints) {
        (Some(_), Some(_)) => {
            return Err(Error::invalid(
                "fit.refine, fit.breakpoints",
                "both",
                "give at most one of them",
            ));
        }
        (Some(tol), None) => {
            if !(tol.is_finite() && tol > 0.0) {
                return Err(Error::invalid("fit.refine", tol, "must be finite and > 0"));
            }
            FitMode::Refine { tol }
        }
        (None, Some(b)) => {
            let shown = format!("{b:?}");
            if b.len() < 2 {
                return Err(Error::invalid(
                    "fit.breakpoints",
                    shown,
                    "needs at least two points",
                ));
            }
            if b.iter().any(|v| !v.is_finite()) {
                return Err(Error::invalid("fit.breakpoints", shown, "must be finite"));
            }
            if b.windows(2).any(|w| w[1] <= w[0]) {
                return Err(Error::invalid(
                    "fit.breakpoints",
                    shown,
                    "must be strictly increasing",
                ));
            }
            if b[0] != 0.0 || b[b.len() - 1] != t_end {
                return Err(Error::invalid(
                    "fit.breakpoints",
                    shown,
                    &format!("must run from 0 to time.t_end = {t_end}"),
                ));
            }
            FitMode::Breakpoints(b)
        }
        (None, None) => FitMode::Refine { tol: DEFAULT_TOL },
    };
    let starts = match f.starts {
        None => match mode {
            FitMode::Refine { .. } => RefineSettings::default().fit.multistart.count,
            FitMode::Breakpoints(_) => oham_optim::Multistart::default().count,
        },
        Some(n) => usize::try_from(n)
            .ok()
            .filter(|n| (1..=MAX_STARTS).contains(n))
            .ok_or_else(|| {
                Error::invalid("fit.starts", n, &format!("must be in 1..={MAX_STARTS}"))
            })?,
    };
    let criterion = match f.criterion.as_deref() {
        None | Some("least-squares") => Criterion::LeastSquares,
        Some("collocation") => Criterion::Collocation,
        Some("galerkin") => Criterion::Galerkin,
        Some(other) => {
            return Err(Error::invalid(
                "fit.criterion",
                format!("{other:?}"),
                "must be \"least-squares\", \"collocation\" or \"galerkin\"",
            ));
        }
    };
    let method = match f.method.as_deref() {
        None | Some("levenberg-marquardt") => Method::LevenbergMarquardt,
        Some("gauss-newton") => Method::GaussNewton,
        Some(other) => {
            return Err(Error::invalid(
                "fit.method",
                format!("{other:?}"),
                "must be \"levenberg-marquardt\" or \"gauss-newton\"",
            ));
        }
    };
    let ansatz = match f.ansatz {
        None => AnsatzChoice::recommended(),
        Some(toml::Value::String(s)) if s == "eq40" => AnsatzChoice::Eq40,
        Some(toml::Value::String(s)) if s == "law" => AnsatzChoice::Law {
            degree: 1,
            terms: 2,
        },
        Some(toml::Value::Table(t)) if t.contains_key("law") => law_shapes(t)?,
        Some(toml::Value::Table(t)) => grid(t)?,
        Some(other) => {
            return Err(Error::invalid(
                "fit.ansatz",
                other.to_string(),
                "must be \"eq40\", \"law\", a table { degree, rates, harmonics } or \
                 { law = { degree, terms } }",
            ));
        }
    };
    let warm_accept = match (f.warm_accept, &mode) {
        (None, _) => 0.0,
        (Some(w), FitMode::Refine { .. }) if w.is_finite() && w >= 0.0 => w,
        (Some(w), FitMode::Refine { .. }) => {
            return Err(Error::invalid(
                "fit.warm_accept",
                w,
                "must be finite and >= 0",
            ));
        }
        (Some(w), FitMode::Breakpoints(_)) => {
            return Err(Error::invalid(
                "fit.warm_accept",
                w,
                "belongs to refined mode, not to breakpoints",
            ));
        }
    };
    Ok(FitConfig {
        mode,
        starts,
        criterion,
        method,
        ansatz,
        warm_accept,
    })
}

/// The `fit.ansatz` table, validated: `degree` in `0..=MAX_POWER`, `rates` finite and `≥ 0`,
/// `harmonics` in `0..=16`, both lists non-empty; the builder checks the shape count.
fn grid(t: toml::Table) -> Result<AnsatzChoice, Error> {
    let raw = RawGrid::deserialize(toml::Value::Table(t)).map_err(|e| Error::Parse {
        path: "fit.ansatz".to_string(),
        message: one_line(&e.to_string()),
    })?;
    let max = oham_ansatz::MAX_POWER;
    let degree = u32::try_from(raw.degree)
        .ok()
        .filter(|d| *d <= max)
        .ok_or_else(|| {
            Error::invalid(
                "fit.ansatz.degree",
                raw.degree,
                &format!("must be in 0..={max}"),
            )
        })?;
    if raw.rates.is_empty() || raw.rates.iter().any(|r| !(r.is_finite() && *r >= 0.0)) {
        return Err(Error::invalid(
            "fit.ansatz.rates",
            format!("{:?}", raw.rates),
            "must be a non-empty list of finite numbers >= 0",
        ));
    }
    let harmonics = raw
        .harmonics
        .iter()
        .map(|&h| u32::try_from(h).ok().filter(|h| *h <= 16))
        .collect::<Option<Vec<u32>>>()
        .filter(|h| !h.is_empty())
        .ok_or_else(|| {
            Error::invalid(
                "fit.ansatz.harmonics",
                format!("{:?}", raw.harmonics),
                "must be a non-empty list of integers in 0..=16",
            )
        })?;
    let choice = AnsatzChoice::Grid {
        degree,
        rates: raw.rates,
        harmonics,
    };
    // Let the builder check what it can (shape count, duplicates) now, not mid-run.
    choice.build(Case::PAPER.params()).map_err(|e| {
        Error::invalid(
            "fit.ansatz",
            "the grid",
            &format!("the builder rejects it: {e}"),
        )
    })?;
    Ok(choice)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLawShapes {
    law: RawLawShapesInner,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLawShapesInner {
    degree: i64,
    terms: i64,
}

/// The `fit.ansatz = { law = { degree, terms } }` table: `degree` in `0..=MAX_POWER`, `terms`
/// in `1..=8`.
fn law_shapes(t: toml::Table) -> Result<AnsatzChoice, Error> {
    let raw = RawLawShapes::deserialize(toml::Value::Table(t)).map_err(|e| Error::Parse {
        path: "fit.ansatz".to_string(),
        message: one_line(&e.to_string()),
    })?;
    let max = oham_ansatz::MAX_POWER;
    let degree = u32::try_from(raw.law.degree)
        .ok()
        .filter(|d| *d <= max)
        .ok_or_else(|| {
            Error::invalid(
                "fit.ansatz.law.degree",
                raw.law.degree,
                &format!("must be in 0..={max}"),
            )
        })?;
    let terms = usize::try_from(raw.law.terms)
        .ok()
        .filter(|n| (1..=8).contains(n))
        .ok_or_else(|| Error::invalid("fit.ansatz.law.terms", raw.law.terms, "must be in 1..=8"))?;
    Ok(AnsatzChoice::Law { degree, terms })
}

/// A multi-line parser message on one line.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}
