//! The `[free_decay]` config, its records and the run over them.

use crate::config::Ctx;
use crate::data::{Column, Unit, Units, expand_glob, parse_table, si_columns, unit_value};
use crate::error::IdentifyError;
use crate::report::Report;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

use super::{ASSUMPTION, DecayFit, DecayRecord, DecaySettings, TimeScale, decay_report, fit_decay};

/// A validated `[free_decay]` config:
///
/// ```toml
/// [free_decay]
/// files = ["decay/*.csv"]            # globs, relative to the config file
/// columns = ["t", "x", "_"]          # t and x once each; "_" skips a column
/// units = { t = "s", x = "mm" }      # t: s, ms; x: m, mm
/// # mass = 2.0                       # kg, with stiffness (N/m): ω_n = √(k/m) is given,
/// # stiffness = 800.0                # not fitted (both or neither)
/// # rtol = 1e-12                     # the reference's tolerance (1e-14 ..= 1e-6)
/// ```
///
/// Unknown keys are errors; a `[free_decay]` config has no `[data]` or `[identify]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct DecayConfig {
    /// The config file.
    pub path: PathBuf,
    /// The records, in glob order.
    pub files: Vec<PathBuf>,
    /// Column meanings (only `T`, `X`, `Skip`).
    pub columns: Vec<Column>,
    /// Units of `t` and `x`.
    pub units: Units,
    /// Fitted or given time scale.
    pub time_scale: TimeScale,
    /// Fit settings (the config sets `rtol`).
    pub settings: DecaySettings,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    free_decay: RawDecay,
    data: Option<Spanned<toml::Value>>,
    identify: Option<Spanned<toml::Value>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDecay {
    files: Spanned<Vec<String>>,
    columns: Spanned<Vec<Spanned<String>>>,
    units: Option<BTreeMap<String, Spanned<String>>>,
    mass: Option<Spanned<f64>>,
    stiffness: Option<Spanned<f64>>,
    rtol: Option<Spanned<f64>>,
}

/// Whether a config text is a free-decay config (it has a `[free_decay]` table). A text that
/// is not TOML is not: the rig config's parser reports its syntax error.
pub fn is_decay_config(text: &str) -> bool {
    toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("free_decay"))
}

impl DecayConfig {
    /// Parse and validate a config text that lives at `path` (globs relative to its
    /// directory).
    ///
    /// # Errors
    /// [`IdentifyError::ConfigSyntax`], [`IdentifyError::ConfigValue`] naming file, line,
    /// column, field and value; [`IdentifyError::NoFiles`].
    pub fn from_toml(path: &Path, text: &str) -> Result<Self, IdentifyError> {
        let ctx = Ctx { path, text };
        let raw: RawFile = ctx.parse()?;
        let err = |span: std::ops::Range<usize>,
                   field: &str,
                   value: &dyn std::fmt::Display,
                   rule: &'static str| ctx.err(span, field, value, rule);
        for (name, table) in [("data", &raw.data), ("identify", &raw.identify)] {
            if let Some(v) = table {
                return Err(err(
                    v.span(),
                    name,
                    &"a table",
                    "a [free_decay] config has no [data] or [identify] table (one config, one kind of test)",
                ));
            }
        }
        let d = raw.free_decay;
        let mut columns = Vec::new();
        for c in d.columns.get_ref() {
            columns.push(match c.get_ref().as_str() {
                "t" => Column::T,
                "x" => Column::X,
                "_" => Column::Skip,
                other => {
                    return Err(err(
                        c.span(),
                        "free_decay.columns",
                        &other,
                        "a free-decay column is t, x or _ (no force or velocity is used)",
                    ));
                }
            });
        }
        for (need, name) in [(Column::T, "t"), (Column::X, "x")] {
            if columns.iter().filter(|&&c| c == need).count() != 1 {
                return Err(err(
                    d.columns.span(),
                    "free_decay.columns",
                    &name,
                    "t and x must each appear exactly once",
                ));
            }
        }
        let mut units = Units::default();
        for (q, name) in d.units.iter().flatten() {
            let field = format!("free_decay.units.{q}");
            if q != "t" && q != "x" {
                return Err(err(
                    name.span(),
                    &field,
                    name.get_ref(),
                    "a free-decay record has units for t and x only",
                ));
            }
            let si = unit_value(q, name.get_ref()).ok_or_else(|| {
                err(
                    name.span(),
                    &field,
                    name.get_ref(),
                    "unknown unit (t: s, ms; x: m, mm)",
                )
            })?;
            let u = Unit {
                name: name.get_ref().clone(),
                si,
            };
            if q == "t" {
                units.t = u;
            } else {
                units.x = u;
            }
        }
        let positive = |v: &Option<Spanned<f64>>, field: &str| -> Result<Option<f64>, _> {
            match v {
                Some(s) if !(s.get_ref().is_finite() && *s.get_ref() > 0.0) => {
                    Err(err(s.span(), field, s.get_ref(), "must be finite and > 0"))
                }
                Some(s) => Ok(Some(*s.get_ref())),
                None => Ok(None),
            }
        };
        let mass = positive(&d.mass, "free_decay.mass")?;
        let stiffness = positive(&d.stiffness, "free_decay.stiffness")?;
        let time_scale = match (mass, stiffness) {
            (Some(mass), Some(stiffness)) => TimeScale::Given { mass, stiffness },
            (None, None) => TimeScale::Fitted,
            (Some(_), None) | (None, Some(_)) => {
                let (s, field) = match (&d.mass, &d.stiffness) {
                    (Some(s), None) => (s, "free_decay.mass"),
                    (_, Some(s)) => (s, "free_decay.stiffness"),
                    (None, None) => unreachable!("one of them is set"),
                };
                return Err(err(
                    s.span(),
                    field,
                    s.get_ref(),
                    "give mass and stiffness together (ω_n = √(k/m)), or neither to fit ω_n",
                ));
            }
        };
        let mut settings = DecaySettings::default();
        if let Some(r) = &d.rtol {
            let v = *r.get_ref();
            if !(1e-14..=1e-6).contains(&v) {
                return Err(err(
                    r.span(),
                    "free_decay.rtol",
                    &v,
                    "must be in 1e-14..=1e-6",
                ));
            }
            settings.rtol = v;
        }
        if d.files.get_ref().is_empty() {
            return Err(err(
                d.files.span(),
                "free_decay.files",
                &"[]",
                "name at least one file or glob",
            ));
        }
        let base = path.parent().unwrap_or(Path::new("."));
        let mut files = Vec::new();
        for g in d.files.get_ref() {
            files.extend(expand_glob(base, g)?);
        }
        files.dedup();
        Ok(DecayConfig {
            path: path.to_path_buf(),
            files,
            columns,
            units,
            time_scale,
            settings,
        })
    }
}

/// Read a record from its text: the rig reader's table rules ([`parse_table`]: a header line,
/// `#` comments, every bad field an error naming file, line and column), time strictly
/// increasing, values to SI.
///
/// # Errors
/// [`IdentifyError::NotANumber`], [`IdentifyError::NotFinite`], [`IdentifyError::ColumnCount`],
/// [`IdentifyError::ColumnsConfig`], [`IdentifyError::TimeNotIncreasing`].
pub fn record_from_text(
    path: &Path,
    text: &str,
    columns: &[Column],
    units: &Units,
) -> Result<DecayRecord, IdentifyError> {
    let rows = parse_table(path, text)?;
    let first_line = rows.first().map_or(1, |r| r.0);
    let ncols = rows.first().map_or(0, |r| r.1.len());
    let bad_columns = || IdentifyError::ColumnsConfig {
        path: path.to_path_buf(),
        line: first_line,
        expected: columns.len(),
        found: ncols,
    };
    if ncols != columns.len() {
        return Err(bad_columns());
    }
    let idx = |c: Column| columns.iter().position(|&k| k == c);
    let (Some(it), Some(ix)) = (idx(Column::T), idx(Column::X)) else {
        return Err(bad_columns());
    };
    let (t, mut cols) = si_columns(path, &rows, (it, units.t.si), &[(ix, units.x.si)])?;
    let x = cols.pop().unwrap_or_default();
    Ok(DecayRecord {
        path: path.to_path_buf(),
        t,
        x,
        units: units.clone(),
        notes: Vec::new(),
    })
}

/// One record's result.
#[derive(Debug, Clone, PartialEq)]
pub struct DecayResult {
    /// The record as read (SI).
    pub record: DecayRecord,
    /// Its fit.
    pub fit: DecayFit,
}

/// Read every record of a config and fit it; the report and the results.
///
/// # Errors
/// [`IdentifyError::Io`] and every rule of [`record_from_text`] and [`fit_decay`].
pub fn identify_decay(config: &DecayConfig) -> Result<(Report, Vec<DecayResult>), IdentifyError> {
    let mut files = Vec::new();
    let mut results = Vec::new();
    for path in &config.files {
        let text = std::fs::read_to_string(path).map_err(|source| IdentifyError::Io {
            path: path.clone(),
            source,
        })?;
        let record = record_from_text(path, &text, &config.columns, &config.units)?;
        let fit = fit_decay(&record, config.time_scale, &config.settings)?;
        files.push(decay_report(&record, &fit, config.time_scale));
        results.push(DecayResult { record, fit });
    }
    Ok((
        Report {
            files,
            field: Vec::new(),
            assumption: ASSUMPTION.to_string(),
        },
        results,
    ))
}
