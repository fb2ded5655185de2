//! The identification config (TOML):
//!
//! ```toml
//! [data]
//! files = ["rig/*.txt"]                 # globs, relative to the config file
//! columns = ["t", "x", "v", "F"]        # the columns in order; "_" skips one; v may be left out
//! units = { t = "s", x = "mm", v = "mm/s", F = "N" }
//! skip_cycles = 1                       # or skip = 0.5 (seconds); 0 scores the whole record
//! conditions = { from_name = "(?P<amplitude>[0-9x]+)mm(?P<frequency>[0-9x]+)Hz(?P<current>[0-9x]+)A", decimal = "x" }
//! # conditions may also hold a table by file name: files = { "a.txt" = { current = 0.5 } }
//! # derivative = { half_width = 5 }    # the Savitzky–Golay window where v (or a) is derived
//! # sign = "expected"                   # sgn v as its expectation given v's noise, or "sgn"
//! # smooth_x = true                     # the internal states' path: x smoothed where noisy
//!
//! [identify]
//! laws = ["bingham", "paper", "herschel-bulkley", "bingham-body", "gamota-filisko", "bouc-wen"]   # or "all"
//! # a law is a name (its defaults: memory only for "paper", no inertia) or a table:
//! #   { law = "bingham", memory = true, inertia = false }
//! field = { law = "bingham", parameters = ["fc", "c0"] }   # eq. (4) across currents
//! ```
//!
//! Unknown keys are errors; every error names the file, line and column.

use crate::data::{
    Column, DataSpec, Differentiator, NamePattern, SignRule, Skip, Unit, Units, unit_value,
};
use crate::error::{IdentifyError, line_column};
use crate::laws::{LawKind, LawSpec};
use regex::Regex;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The field-dependence request: which law's parameters follow eq. (4).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSpec {
    /// The law whose fits are used.
    pub law: LawSpec,
    /// The parameter names.
    pub parameters: Vec<String>,
}

impl FieldSpec {
    /// The rule a parameter name breaks when the law has no such parameter.
    pub const UNKNOWN_PARAMETER: &'static str = "not a parameter of that law";

    /// Eq. (4) for these parameters of `law`.
    ///
    /// # Errors
    /// [`IdentifyError::UnknownParameter`] for the first name that is not a parameter of `law`
    /// (the rule it breaks: [`FieldSpec::UNKNOWN_PARAMETER`]).
    pub fn new(law: LawSpec, parameters: Vec<String>) -> Result<Self, IdentifyError> {
        let names = law.names();
        if let Some(p) = parameters.iter().find(|p| !names.contains(&p.as_str())) {
            return Err(IdentifyError::UnknownParameter {
                law: law.label(),
                name: p.clone(),
            });
        }
        Ok(FieldSpec { law, parameters })
    }
}

/// A validated identification config.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// The config file.
    pub path: PathBuf,
    /// The data files, in glob order.
    pub files: Vec<PathBuf>,
    /// How to read them.
    pub data: DataSpec,
    /// The laws to fit.
    pub laws: Vec<LawSpec>,
    /// Eq. (4) across files, if asked.
    pub field: Option<FieldSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConfig {
    data: RawData,
    identify: Option<RawIdentify>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawData {
    files: Spanned<Vec<String>>,
    columns: Spanned<Vec<Spanned<String>>>,
    units: Option<BTreeMap<String, Spanned<String>>>,
    skip_cycles: Option<Spanned<f64>>,
    skip: Option<Spanned<f64>>,
    conditions: Option<RawConditions>,
    derivative: Option<RawDerivative>,
    sign: Option<Spanned<String>>,
    smooth_x: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConditions {
    from_name: Option<Spanned<String>>,
    decimal: Option<Spanned<String>>,
    files: Option<BTreeMap<String, BTreeMap<String, f64>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDerivative {
    half_width: Spanned<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawIdentify {
    laws: Option<Spanned<toml::Value>>,
    field: Option<RawField>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawField {
    law: Spanned<toml::Value>,
    parameters: Spanned<Vec<String>>,
}

/// A config text and its file: the one place its errors get their line and column (the
/// rig config's and the free-decay config's).
pub(crate) struct Ctx<'a> {
    pub(crate) path: &'a Path,
    pub(crate) text: &'a str,
}

impl Ctx<'_> {
    /// The text as TOML into `T`; a syntax or shape error as [`IdentifyError::ConfigSyntax`]
    /// at its line and column.
    pub(crate) fn parse<T: serde::de::DeserializeOwned>(&self) -> Result<T, IdentifyError> {
        toml::from_str(self.text).map_err(|e| {
            let (line, column) = line_column(self.text, e.span().map_or(0, |s| s.start));
            IdentifyError::ConfigSyntax {
                path: self.path.to_path_buf(),
                line,
                column,
                message: e.message().to_string(),
            }
        })
    }

    /// A bad value at `span`: [`IdentifyError::ConfigValue`] naming the field, value and rule.
    pub(crate) fn err(
        &self,
        span: std::ops::Range<usize>,
        field: &str,
        value: impl std::fmt::Display,
        rule: &'static str,
    ) -> IdentifyError {
        let (line, column) = line_column(self.text, span.start);
        IdentifyError::ConfigValue {
            path: self.path.to_path_buf(),
            line,
            column,
            field: field.to_string(),
            value: value.to_string(),
            rule,
        }
    }

    fn law(&self, v: &Spanned<toml::Value>, field: &str) -> Result<LawSpec, IdentifyError> {
        law_value(self, v.get_ref(), v.span(), field)
    }
}

fn law_value(
    ctx: &Ctx<'_>,
    v: &toml::Value,
    span: std::ops::Range<usize>,
    field: &str,
) -> Result<LawSpec, IdentifyError> {
    match v {
        toml::Value::String(s) => parse_label(s).map_err(|_| {
            ctx.err(
                span,
                field,
                s,
                "not a known law (bingham, paper, herschel-bulkley, bingham-body, gamota-filisko, \
                 bouc-wen; a report's label such as bingham+memory or paper-memory names the \
                 same law)",
            )
        }),
        toml::Value::Table(t) => {
            let Some(toml::Value::String(name)) = t.get("law") else {
                return Err(ctx.err(span, field, v, "a law table needs law = \"NAME\""));
            };
            let kind = LawKind::from_name(name)
                .map_err(|_| ctx.err(span.clone(), field, name, "not a known law"))?;
            let mut spec = LawSpec::new(kind);
            for (k, val) in t {
                match (k.as_str(), val) {
                    ("law", _) => {}
                    ("memory", toml::Value::Boolean(b)) => spec.memory = *b,
                    ("inertia", toml::Value::Boolean(b)) => spec.inertia = *b,
                    ("memory" | "inertia", other) => {
                        return Err(ctx.err(
                            span,
                            &format!("{field}.{k}"),
                            other,
                            "must be true or false",
                        ));
                    }
                    (other, _) => {
                        return Err(ctx.err(
                            span,
                            &format!("{field}.{other}"),
                            other,
                            "unknown key (law, memory, inertia)",
                        ));
                    }
                }
            }
            if (spec.memory || spec.inertia) && !spec.has_options() {
                return Err(ctx.err(
                    span,
                    field,
                    name,
                    "memory and inertia apply only to paper, bingham and herschel-bulkley",
                ));
            }
            Ok(spec)
        }
        other => Err(ctx.err(span, field, other, "a law is a name or a table")),
    }
}

impl Config {
    /// Read and validate a config file; globs are expanded relative to its directory.
    ///
    /// # Errors
    /// [`IdentifyError::Io`], [`IdentifyError::ConfigSyntax`], [`IdentifyError::ConfigValue`],
    /// [`IdentifyError::NoFiles`].
    pub fn from_file(path: &Path) -> Result<Self, IdentifyError> {
        let text = std::fs::read_to_string(path).map_err(|source| IdentifyError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml(path, &text)
    }

    /// Parse and validate a config text that lives at `path` (for relative globs and
    /// messages).
    ///
    /// # Errors
    /// As [`Config::from_file`].
    pub fn from_toml(path: &Path, text: &str) -> Result<Self, IdentifyError> {
        let ctx = Ctx { path, text };
        let raw: RawConfig = ctx.parse()?;
        let d = raw.data;
        // Columns.
        let mut columns = Vec::new();
        for c in d.columns.get_ref() {
            columns.push(match c.get_ref().as_str() {
                "t" => Column::T,
                "x" => Column::X,
                "v" => Column::V,
                "F" => Column::F,
                "_" => Column::Skip,
                other => {
                    return Err(ctx.err(
                        c.span(),
                        "data.columns",
                        other,
                        "a column is t, x, v, F or _",
                    ));
                }
            });
        }
        for (need, name) in [(Column::T, "t"), (Column::X, "x"), (Column::F, "F")] {
            let count = columns.iter().filter(|&&c| c == need).count();
            if count != 1 {
                return Err(ctx.err(
                    d.columns.span(),
                    "data.columns",
                    name,
                    "t, x and F must each appear exactly once (v at most once)",
                ));
            }
        }
        if columns.iter().filter(|&&c| c == Column::V).count() > 1 {
            return Err(ctx.err(
                d.columns.span(),
                "data.columns",
                "v",
                "v may appear at most once",
            ));
        }
        // Units.
        let mut units = Units::default();
        for (q, name) in d.units.iter().flatten() {
            let rig_quantity = matches!(q.as_str(), "t" | "x" | "v" | "F");
            let si = unit_value(q, name.get_ref())
                .filter(|_| rig_quantity)
                .ok_or_else(|| {
                    ctx.err(
                        name.span(),
                        &format!("data.units.{q}"),
                        name.get_ref(),
                        "unknown unit (t: s, ms; x: m, mm; v: m/s, mm/s; F: N, kN)",
                    )
                })?;
            let u = Unit {
                name: name.get_ref().clone(),
                si,
            };
            match q.as_str() {
                "t" => units.t = u,
                "x" => units.x = u,
                "v" => units.v = u,
                "F" => units.f = u,
                _ => unreachable!("rig_quantity admits only t, x, v, F"),
            }
        }
        // Skip.
        let skip = match (&d.skip_cycles, &d.skip) {
            (Some(c), None) => Skip::cycles(*c.get_ref())
                .map_err(|rule| ctx.err(c.span(), "data.skip_cycles", c.get_ref(), rule))?,
            (None, Some(s)) => Skip::seconds(*s.get_ref())
                .map_err(|rule| ctx.err(s.span(), "data.skip", s.get_ref(), rule))?,
            (None, None) => Skip::Cycles(0.0),
            (Some(c), Some(_)) => {
                return Err(ctx.err(
                    c.span(),
                    "data.skip_cycles",
                    c.get_ref(),
                    "give skip_cycles or skip, not both",
                ));
            }
        };
        // Conditions.
        let mut from_name = None;
        let mut table = BTreeMap::new();
        if let Some(c) = d.conditions {
            let decimal = match &c.decimal {
                Some(s) => {
                    let mut ch = s.get_ref().chars();
                    match (ch.next(), ch.next()) {
                        (Some(x), None) => Some(x),
                        _ => {
                            return Err(ctx.err(
                                s.span(),
                                "data.conditions.decimal",
                                s.get_ref(),
                                "must be one character",
                            ));
                        }
                    }
                }
                None => None,
            };
            if let Some(p) = &c.from_name {
                let regex = Regex::new(p.get_ref()).map_err(|_| {
                    ctx.err(
                        p.span(),
                        "data.conditions.from_name",
                        p.get_ref(),
                        "not a valid regular expression",
                    )
                })?;
                from_name = Some(NamePattern { regex, decimal });
            }
            table = c.files.unwrap_or_default();
        }
        let differentiator = match d.derivative {
            Some(RawDerivative { half_width }) => {
                Differentiator::with_half_width(*half_width.get_ref()).map_err(|rule| {
                    ctx.err(
                        half_width.span(),
                        "data.derivative.half_width",
                        half_width.get_ref(),
                        rule,
                    )
                })?
            }
            None => Differentiator::default(),
        };
        let sign = match &d.sign {
            Some(name) => SignRule::from_name(name.get_ref()).ok_or_else(|| {
                ctx.err(
                    name.span(),
                    "data.sign",
                    name.get_ref(),
                    "must be \"expected\" or \"sgn\"",
                )
            })?,
            None => SignRule::default(),
        };
        let base = path.parent().unwrap_or(Path::new("."));
        let mut files = Vec::new();
        for g in d.files.get_ref() {
            files.extend(crate::data::expand_glob(base, g)?);
        }
        if d.files.get_ref().is_empty() {
            return Err(ctx.err(
                d.files.span(),
                "data.files",
                "[]",
                "name at least one file or glob",
            ));
        }
        files.dedup();
        // Laws.
        let mut laws = Vec::new();
        let mut field = None;
        if let Some(id) = raw.identify {
            if let Some(l) = &id.laws {
                match l.get_ref() {
                    toml::Value::String(s) if s == "all" => {
                        laws = default_laws();
                    }
                    toml::Value::Array(items) => {
                        for it in items {
                            laws.push(law_value(&ctx, it, l.span(), "identify.laws")?);
                        }
                    }
                    other => {
                        laws.push(law_value(&ctx, other, l.span(), "identify.laws")?);
                    }
                }
            }
            if let Some(f) = id.field {
                let law = ctx.law(&f.law, "identify.field.law")?;
                let span = f.parameters.span();
                field = Some(FieldSpec::new(law, f.parameters.into_inner()).map_err(|e| {
                    let name = match e {
                        IdentifyError::UnknownParameter { name, .. } => name,
                        other => other.to_string(),
                    };
                    ctx.err(
                        span,
                        "identify.field.parameters",
                        name,
                        FieldSpec::UNKNOWN_PARAMETER,
                    )
                })?);
            }
        }
        if laws.is_empty() {
            laws = default_laws();
        }
        if let Some(f) = &field
            && !laws.contains(&f.law)
        {
            laws.push(f.law);
        }
        Ok(Config {
            path: path.to_path_buf(),
            files,
            data: DataSpec {
                columns,
                units,
                skip,
                differentiator,
                sign,
                smooth_x: d.smooth_x.unwrap_or(true),
                from_name,
                table,
            },
            laws,
            field,
        })
    }

    /// Whether some law needs the acceleration.
    pub fn needs_acceleration(&self) -> bool {
        self.laws.iter().any(|l| l.inertia)
    }
}

/// Every law with its defaults (`"all"`).
pub fn default_laws() -> Vec<LawSpec> {
    LawKind::ALL.into_iter().map(LawSpec::new).collect()
}

/// Parse a `--law` option: a law's label ([`parse_label`]) or `all`.
///
/// # Errors
/// [`IdentifyError::UnknownLaw`].
pub fn parse_law_option(s: &str) -> Result<Vec<LawSpec>, IdentifyError> {
    if s == "all" {
        return Ok(default_laws());
    }
    parse_label(s).map(|spec| vec![spec])
}

/// A law from its label, as the reports print it ([`LawSpec::label`]) and `--law` and the
/// config's law names take it: a name, `name+memory`, `name-memory`, `name+inertia`
/// (combined freely).
///
/// # Errors
/// [`IdentifyError::UnknownLaw`].
pub fn parse_label(s: &str) -> Result<LawSpec, IdentifyError> {
    let unknown = || IdentifyError::UnknownLaw {
        name: s.to_string(),
    };
    let mut rest = s;
    let mut opts = Vec::new();
    while let Some(i) = rest
        .rfind(['+', '-'])
        .filter(|&i| matches!(&rest[i + 1..], "memory" | "inertia"))
    {
        opts.push((&rest[i..i + 1] == "+", rest[i + 1..].to_string()));
        rest = &rest[..i];
    }
    let mut spec = LawSpec::new(LawKind::from_name(rest).map_err(|_| unknown())?);
    for (on, what) in opts {
        match what.as_str() {
            "memory" => spec.memory = on,
            _ if on => spec.inertia = true,
            _ => return Err(unknown()),
        }
    }
    if (spec.memory || spec.inertia) && !spec.has_options() {
        return Err(unknown());
    }
    Ok(spec)
}
