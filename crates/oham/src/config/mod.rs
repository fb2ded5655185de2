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
//! #                # adds Li's fluid mass to any law (see oham_model::DamperLaw)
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
//! screen = { iterations = 10, keep = 8 }   # only the 8 best starts after 10 steps go on (default: off)
//! [forcing]          # optional: an external force F(t) (see ForcingConfig)
//! kind = "harmonic"  # or "harmonics", "force-record", "ground-acceleration"
//! amplitude = 0.5    # F ([dimensional] configs: newtons)
//! frequency = 1.3    # Ω ([dimensional] configs: hertz)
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

mod ansatz;
mod case;
mod fit;
mod forcing;

pub use ansatz::{AnsatzChoice, FORCING_ODD_HARMONICS};
pub use case::CaseValues;
pub use fit::{DEFAULT_TOL, FitConfig, FitMode, MAX_STARTS};
pub use forcing::ForcingConfig;

use crate::error::Error;
use case::{RawDimensional, RawField, RawModel, model_error};
use fit::{RawFit, fit_config};
use forcing::{RawForcing, forcing_config};
use oham_model::{Case, Dimensional};
use serde::Deserialize;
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
    /// The `[forcing]` table, if given (`None`: the free vibration of (29)).
    pub forcing: Option<ForcingConfig>,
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
    forcing: Option<RawForcing>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTime {
    t_end: f64,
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
        let base = path.parent().unwrap_or(Path::new(""));
        Self::from_toml_in(&text, &path.display().to_string(), base)
    }

    /// Parse and validate a configuration whose files (a forcing record's `file`) are
    /// relative to the current directory; `origin` names it in messages.
    ///
    /// # Errors
    /// As [`Config::from_toml_in`].
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, Error> {
        Self::from_toml_in(text, origin, Path::new(""))
    }

    /// Parse and validate a configuration whose files are relative to `base`; `origin` names
    /// it in messages.
    ///
    /// # Errors
    /// [`Error::Parse`] for invalid TOML, unknown keys, missing keys or wrong types, and a
    /// record file's bad field (file, line, column); [`Error::Read`] for a record file that
    /// cannot be read; [`Error::Invalid`] naming the field, the value and the rule for a value
    /// out of range.
    pub fn from_toml_in(text: &str, origin: &str, base: &Path) -> Result<Self, Error> {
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
        let forcing = raw
            .forcing
            .map(|f| forcing_config(f, dimensional.as_ref(), base))
            .transpose()?;
        if let Some(f) = forcing.as_ref().filter(|f| !f.forcing.is_zero()) {
            // A harmonic forcing adds its kΩ shapes: let the builder check the count here.
            fit.ansatz
                .build_forced(case.params(), &f.forcing)
                .map_err(|e| {
                    Error::invalid(
                        "fit.ansatz",
                        fit.ansatz.to_string(),
                        &format!("the builder rejects it with the forcing's harmonics kΩ: {e}"),
                    )
                })?;
        }
        Ok(Self {
            case,
            dimensional,
            t_end,
            fit,
            forcing,
        })
    }
}

/// A multi-line parser message on one line.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}
