//! The ansatz family of a fit: one parser for both ways of writing it — the TOML value of
//! `fit.ansatz` (`"eq40"`, `"law"`, a `{ degree, rates, harmonics }` or
//! `{ law = { degree, terms } }` table) and the compact string of the command line
//! (`eq40`, `law`, `law:DEGREE:TERMS`, `grid:DEGREE:RATES:HARMONICS`), both checked by the
//! same rules ([`AnsatzChoice::grid`], [`AnsatzChoice::law`]).

use super::one_line;
use crate::error::Error;
use oham_model::{Case, DamperLaw, Forcing};

/// Odd multiples `Ω, 3Ω, …` of each forcing frequency whose `cos` and `sin` the ansatz of a
/// harmonically forced fit carries ([`AnsatzChoice::build_forced`]): `Ω` for the linear
/// response, `3Ω` for the cubic spring's and the friction's first odd harmonic.
pub const FORCING_ODD_HARMONICS: usize = 2;
use serde::Deserialize;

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

impl AnsatzChoice {
    /// The tool's default ansatz: the builder's grid of `sⁿ e^{−λs} {cos, sin}(hωs)`, `n ≤ 2`,
    /// `h = 1, 2, 3` (18 parameters per segment; see [`DEFAULT_TOL`](super::DEFAULT_TOL)).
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

    /// The ansatz for `law` under `forcing` (the forced eq. (29) + F): the family's own shapes
    /// (its eliminated pair unchanged) followed by [`AnsatzChoice::forcing_shapes`] — the
    /// harmonics `kΩ` of a harmonic forcing. Without forcing, for a record, and for eq. (40)
    /// (a fixed formula) this is [`AnsatzChoice::build`]: on refined mode's short segments the
    /// free basis follows a record's forcing (its residual carries `−F(t)` all the same).
    ///
    /// # Errors
    /// As [`AnsatzChoice::build`].
    pub fn build_forced<L: DamperLaw + ?Sized>(
        &self,
        law: &L,
        forcing: &Forcing,
    ) -> Result<std::sync::Arc<dyn oham_ansatz::Ansatz>, Error> {
        let extra = self.forcing_shapes(forcing);
        if extra.is_empty() {
            return self.build(law);
        }
        let base = match self {
            AnsatzChoice::Eq40 => return self.build(law),
            AnsatzChoice::Grid {
                degree,
                rates,
                harmonics,
            } => oham_ansatz::AnsatzBuilder::new(law.mu()).grid(*degree, rates, harmonics),
            AnsatzChoice::Law { .. } => {
                let mut b = oham_ansatz::AnsatzBuilder::new(law.mu());
                for s in self.law_ansatz(law)?.shapes() {
                    b = b.shape(s);
                }
                b
            }
        };
        let mut b = base;
        for s in extra {
            b = b.shape(s);
        }
        Ok(std::sync::Arc::new(b.build()?))
    }

    /// The shapes [`AnsatzChoice::build_forced`] adds under `forcing`: for a harmonic forcing
    /// (a sum of harmonics too) `{cos, sin}(kΩs)` for `k = 1, 3, …` ([`FORCING_ODD_HARMONICS`]
    /// odd multiples of every `Ω`; `oham_ansatz::forcing_shapes`), degree 0; none without
    /// forcing, for a record, or for eq. (40).
    pub fn forcing_shapes(&self, forcing: &Forcing) -> Vec<oham_ansatz::Shape> {
        if forcing.is_zero() || *self == AnsatzChoice::Eq40 {
            return Vec::new();
        }
        let freqs: Vec<f64> = forcing
            .harmonic_terms()
            .iter()
            .filter(|h| h.amplitude != 0.0)
            .map(|h| h.frequency)
            .collect();
        oham_ansatz::forcing_shapes(&freqs, FORCING_ODD_HARMONICS, 0, 0)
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

/// The checks both syntaxes share.
impl AnsatzChoice {
    /// The builder's grid, validated: `degree` in `0..=MAX_POWER`, `rates` finite and `≥ 0`,
    /// `harmonics` in `0..=16`, both lists non-empty, and a shape count the builder accepts.
    /// `field` names the input in errors (`fit.ansatz`, `--ansatz`).
    ///
    /// # Errors
    /// [`Error::Invalid`] naming `{field}.degree`, `{field}.rates`, `{field}.harmonics` or
    /// `field` (the builder's verdict).
    pub fn grid(
        degree: i64,
        rates: Vec<f64>,
        harmonics: &[i64],
        field: &str,
    ) -> Result<Self, Error> {
        let degree = power(degree, &format!("{field}.degree"))?;
        if rates.is_empty() || rates.iter().any(|r| !(r.is_finite() && *r >= 0.0)) {
            return Err(Error::invalid(
                format!("{field}.rates"),
                format!("{rates:?}"),
                "must be a non-empty list of finite numbers >= 0",
            ));
        }
        let harmonics = harmonics
            .iter()
            .map(|&h| u32::try_from(h).ok().filter(|h| *h <= 16))
            .collect::<Option<Vec<u32>>>()
            .filter(|h| !h.is_empty())
            .ok_or_else(|| {
                Error::invalid(
                    format!("{field}.harmonics"),
                    format!("{harmonics:?}"),
                    "must be a non-empty list of integers in 0..=16",
                )
            })?;
        let choice = AnsatzChoice::Grid {
            degree,
            rates,
            harmonics,
        };
        // Let the builder check what it can (shape count, duplicates) now, not mid-run.
        choice.build(Case::PAPER.params()).map_err(|e| {
            Error::invalid(field, "the grid", &format!("the builder rejects it: {e}"))
        })?;
        Ok(choice)
    }

    /// The law's own shapes, validated: `degree` in `0..=MAX_POWER`, `terms` in `1..=8`.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming `{field}.law.degree` or `{field}.law.terms`.
    pub fn law(degree: i64, terms: i64, field: &str) -> Result<Self, Error> {
        let degree = power(degree, &format!("{field}.law.degree"))?;
        let terms = usize::try_from(terms)
            .ok()
            .filter(|n| (1..=8).contains(n))
            .ok_or_else(|| {
                Error::invalid(format!("{field}.law.terms"), terms, "must be in 1..=8")
            })?;
        Ok(AnsatzChoice::Law { degree, terms })
    }

    /// The compact form: `eq40`, `law` (degree 1, 2 terms), `law:DEGREE:TERMS` or
    /// `grid:DEGREE:RATES:HARMONICS` with comma-separated lists (`grid:2:1:1,2,3`); `field`
    /// names the input in errors.
    ///
    /// # Errors
    /// [`Error::Invalid`] for a string of neither form or a value that breaks the rules of
    /// [`AnsatzChoice::grid`] / [`AnsatzChoice::law`].
    pub fn parse(s: &str, field: &str) -> Result<Self, Error> {
        let bad = || {
            Error::invalid(
                field,
                format!("{s:?}"),
                "must be \"eq40\", \"law\", \"law:DEGREE:TERMS\" or \"grid:DEGREE:RATES:HARMONICS\" \
                 (e.g. grid:2:1:1,2,3), or in TOML a table { degree, rates, harmonics } or \
                 { law = { degree, terms } }",
            )
        };
        fn list<T: std::str::FromStr>(v: &str) -> Option<Vec<T>> {
            v.split(',').map(|x| x.trim().parse().ok()).collect()
        }
        match s {
            "eq40" => return Ok(AnsatzChoice::Eq40),
            "law" => {
                return Ok(AnsatzChoice::Law {
                    degree: 1,
                    terms: 2,
                });
            }
            _ => {}
        }
        if let Some(rest) = s.strip_prefix("law:") {
            let (d, n) = rest.split_once(':').ok_or_else(bad)?;
            let (d, n) = d.parse().ok().zip(n.parse().ok()).ok_or_else(bad)?;
            return Self::law(d, n, field);
        }
        let parts: Vec<&str> = s
            .strip_prefix("grid:")
            .ok_or_else(bad)?
            .split(':')
            .collect();
        let [d, rates, harmonics] = parts[..] else {
            return Err(bad());
        };
        let degree = d.parse().map_err(|_| bad())?;
        let rates = list(rates).ok_or_else(bad)?;
        let harmonics: Vec<i64> = list(harmonics).ok_or_else(bad)?;
        Self::grid(degree, rates, &harmonics, field)
    }

    /// The TOML value of `fit.ansatz`: a string in the compact form of
    /// [`AnsatzChoice::parse`], or a `{ degree, rates, harmonics }` or
    /// `{ law = { degree, terms } }` table.
    ///
    /// # Errors
    /// [`Error::Parse`] for a table with unknown or missing keys; otherwise as
    /// [`AnsatzChoice::parse`].
    pub(crate) fn from_toml(v: toml::Value, field: &str) -> Result<Self, Error> {
        let parse_error = |e: toml::de::Error| Error::Parse {
            path: field.to_string(),
            message: one_line(&e.to_string()),
        };
        match v {
            toml::Value::String(s) => Self::parse(&s, field),
            toml::Value::Table(t) if t.contains_key("law") => {
                let raw = RawLawShapes::deserialize(toml::Value::Table(t)).map_err(parse_error)?;
                Self::law(raw.law.degree, raw.law.terms, field)
            }
            toml::Value::Table(t) => {
                let raw = RawGrid::deserialize(toml::Value::Table(t)).map_err(parse_error)?;
                Self::grid(raw.degree, raw.rates, &raw.harmonics, field)
            }
            other => Self::parse(&other.to_string(), field),
        }
    }
}

/// A highest power of `s` in `0..=MAX_POWER`; `field` names it in the error.
fn power(degree: i64, field: &str) -> Result<u32, Error> {
    let max = oham_ansatz::MAX_POWER;
    u32::try_from(degree)
        .ok()
        .filter(|d| *d <= max)
        .ok_or_else(|| Error::invalid(field, degree, &format!("must be in 0..={max}")))
}

/// The compact form, as [`AnsatzChoice::parse`] with the field named `ansatz`. (`Display`
/// writes the name reports use, e.g. `grid d2 r1 h1,2,3`, not this form.)
impl std::str::FromStr for AnsatzChoice {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        Self::parse(s, "ansatz")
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
struct RawLawShapes {
    law: RawLawShapesInner,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLawShapesInner {
    degree: i64,
    terms: i64,
}
