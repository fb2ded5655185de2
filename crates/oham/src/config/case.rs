//! The damper case: the `[model]`, `[field]` and `[dimensional]` tables and the seven numbers
//! of a dimensionless case as files write them ([`CaseValues`]).

use crate::error::Error;
use oham_model::{Case, ModelError, Params};
use serde::{Deserialize, Serialize};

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
pub(super) struct RawField {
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
pub(super) struct RawModel {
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
    pub(super) fn resolve(self, field: Option<RawField>) -> Result<CaseValues, Error> {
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
pub(super) struct RawDimensional {
    pub(super) m: f64,
    pub(super) c_bar: f64,
    pub(super) mu_bar: f64,
    pub(super) k: f64,
    pub(super) alpha: f64,
    pub(super) beta: f64,
    pub(super) f0: f64,
    #[serde(rename = "A")]
    pub(super) a: f64,
    pub(super) v0_bar: f64,
}

/// `model.mu` etc. for a model error, with the rule in words.
pub(super) fn model_error(table: &str, e: &ModelError) -> Error {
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
