//! Reading rig measurements: text columns, units, the scored window, derived velocity and
//! acceleration, per-file conditions.
//!
//! A data file is text: one sample per line, fields separated by semicolons (if the line has
//! one: the European CSV; a decimal comma is then not a number, an error, never read as a
//! separator), else by commas (if it has one), else by white space, `#` starts a comment, blank lines are ignored. The first non-comment line
//! is a header (and skipped) when none of its fields is a number. Every other rule is strict:
//! a field that is not a number, NaN or an infinity, a row with another column count than the
//! first data row, time that does not increase — each is an [`IdentifyError`] naming the file,
//! the line and the column (field number, 1-based). Nothing is dropped or repaired.
//!
//! Values are converted to SI on reading (s, m, m/s, N); [`Units`] keeps the data's own units
//! for the report.

use crate::error::IdentifyError;
use oham_model::sgn;
use regex::Regex;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

mod derivative;
mod glob;
mod sign;
pub(crate) use derivative::{half_width_rule, state_path_of};
pub use derivative::{local_derivatives, local_values, sg_gain, sg_noise_gain, sg_value_gain};
pub use glob::expand_glob;
pub use sign::{SignRule, expected_sign, expected_sign_errors, noise_level};

/// What a column of a data file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Column {
    /// Time.
    T,
    /// Piston displacement.
    X,
    /// Piston velocity.
    V,
    /// Damper force.
    F,
    /// Ignored (`"_"`).
    Skip,
}

/// A unit: its name as written and its value in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    /// The name, e.g. `"mm"`.
    pub name: String,
    /// SI value of one unit, e.g. `1e-3`.
    pub si: f64,
}

/// The data's units. Velocity must be given in a unit of its own (`m/s` or `mm/s`); the
/// parameters' data units are built from the force, displacement and time units.
#[derive(Debug, Clone, PartialEq)]
pub struct Units {
    /// Time (`s`, `ms`).
    pub t: Unit,
    /// Displacement (`m`, `mm`).
    pub x: Unit,
    /// Velocity (`m/s`, `mm/s`).
    pub v: Unit,
    /// Force (`N`, `kN`).
    pub f: Unit,
}

impl Default for Units {
    fn default() -> Self {
        let u = |n: &str, si: f64| Unit {
            name: n.to_string(),
            si,
        };
        Units {
            t: u("s", 1.0),
            x: u("m", 1.0),
            v: u("m/s", 1.0),
            f: u("N", 1.0),
        }
    }
}

/// The known units of a quantity (`t`, `x`, `v`, `F`, and an acceleration `a`): `Some(SI
/// value)` or `None`. `g` is the standard gravity 9.806 65 m/s² (CGPM 1901).
pub fn unit_value(quantity: &str, name: &str) -> Option<f64> {
    match (quantity, name) {
        ("t", "s") | ("x", "m") | ("v", "m/s") | ("F", "N") | ("a", "m/s^2") => Some(1.0),
        ("t", "ms") | ("x", "mm") | ("v", "mm/s") | ("a", "mm/s^2") => Some(1e-3),
        ("F", "kN") => Some(1e3),
        ("a", "g") => Some(9.806_65),
        _ => None,
    }
}

/// How much of the record's start is left out of the score (the states are integrated
/// through it all the same).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Skip {
    /// This many excitation cycles.
    Cycles(f64),
    /// This many seconds.
    Seconds(f64),
}

impl Skip {
    /// Skip this many excitation cycles (the rule of `[data] skip_cycles`: finite and ≥ 0).
    ///
    /// # Errors
    /// The rule, for a negative or non-finite count.
    pub fn cycles(c: f64) -> Result<Self, &'static str> {
        non_negative(c).map(Skip::Cycles)
    }

    /// Skip this many seconds (the rule of `[data] skip`: finite and ≥ 0).
    ///
    /// # Errors
    /// The rule, for a negative or non-finite duration.
    pub fn seconds(s: f64) -> Result<Self, &'static str> {
        non_negative(s).map(Skip::Seconds)
    }
}

fn non_negative(v: f64) -> Result<f64, &'static str> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err("must be finite and >= 0")
    }
}

/// The local-polynomial (Savitzky–Golay) derivative: a least-squares polynomial of degree 2
/// through the `2h + 1` samples around each one (shifted inwards at the ends of the record,
/// on the actual sample times, so uneven sampling is handled), differentiated at the sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Differentiator {
    /// Half-width `h` in samples; `None`: `max(2, ⌊samples per cycle / 40⌋)`.
    pub half_width: Option<usize>,
}

impl Differentiator {
    /// A fixed half-width `h` (the rule of `[data] derivative.half_width`: `1..=10000`).
    ///
    /// # Errors
    /// The rule, for `h` outside it.
    pub fn with_half_width(h: i64) -> Result<Self, &'static str> {
        if (1..=10_000).contains(&h) {
            Ok(Differentiator {
                half_width: Some(h as usize),
            })
        } else {
            Err("must be in 1..=10000")
        }
    }
}

/// Everything the `[data]` table says about reading one file.
#[derive(Debug, Clone, PartialEq)]
pub struct DataSpec {
    /// Column meanings in order.
    pub columns: Vec<Column>,
    /// Units.
    pub units: Units,
    /// The start-up part left out of the score.
    pub skip: Skip,
    /// The derivative used where `v` (or the acceleration) is not measured.
    pub differentiator: Differentiator,
    /// The value of `sgn v` the laws regress on.
    pub sign: SignRule,
    /// Whether the internal states are integrated along `x` smoothed where its noise is
    /// resolved (`[data] smooth_x`, default true; [`Measurement::state_path`]).
    pub smooth_x: bool,
    /// Conditions from the file name.
    pub from_name: Option<NamePattern>,
    /// Conditions from the configuration, by file name (they win over the name pattern).
    pub table: BTreeMap<String, BTreeMap<String, f64>>,
}

impl DataSpec {
    /// The layout of `data/mr-rig` and the SciPy peer: columns `t` (s), `x` (mm), `v` (mm/s),
    /// `F` (N), the whole record scored, no conditions.
    pub fn rig_mm() -> Self {
        let u = |n: &str, si: f64| Unit { name: n.into(), si };
        DataSpec {
            columns: vec![Column::T, Column::X, Column::V, Column::F],
            units: Units {
                t: u("s", 1.0),
                x: u("mm", 1e-3),
                v: u("mm/s", 1e-3),
                f: u("N", 1.0),
            },
            skip: Skip::Cycles(0.0),
            differentiator: Differentiator::default(),
            sign: SignRule::default(),
            smooth_x: true,
            from_name: None,
            table: BTreeMap::new(),
        }
    }
}

/// Conditions from a file name: a regex with named groups and the character that stands for
/// the decimal point.
#[derive(Debug, Clone)]
pub struct NamePattern {
    /// The pattern (searched in the file name without its directory).
    pub regex: Regex,
    /// The decimal-point stand-in (e.g. `'x'` in `0x25Hz`), if any.
    pub decimal: Option<char>,
}

impl PartialEq for NamePattern {
    fn eq(&self, o: &Self) -> bool {
        self.regex.as_str() == o.regex.as_str() && self.decimal == o.decimal
    }
}

/// One file's measurement in SI, with what was done to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// The file.
    pub path: PathBuf,
    /// Time (s).
    pub t: Vec<f64>,
    /// Displacement (m).
    pub x: Vec<f64>,
    /// Velocity (m/s), measured or derived.
    pub v: Vec<f64>,
    /// Acceleration (m/s²), derived (when a law needs it), else empty.
    pub a: Vec<f64>,
    /// Force (N).
    pub f: Vec<f64>,
    /// The standard deviation `σ_v` of the velocity's noise (m/s) where known and the laws'
    /// `sgn v` is its expectation given the noisy `v` ([`Measurement::signs`]): estimated
    /// ([`noise_level`]) under [`SignRule::Expected`], or the noise a synthesis added.
    pub velocity_noise: Option<f64>,
    /// The first scored sample.
    pub scored_from: usize,
    /// `x` smoothed for the path-dependent internal states ([`Measurement::state_path`]),
    /// formed once where the record is prepared; `None`: they follow `x` as it stands.
    pub state_x: Option<Vec<f64>>,
    /// The excitation frequency (Hz) used for cycles and starts.
    pub frequency: f64,
    /// Conditions (`current`, `field`, `amplitude`, `frequency`, …) as given.
    pub conditions: BTreeMap<String, f64>,
    /// The steps taken on the data, in words (for the report).
    pub notes: Vec<String>,
    /// The data's units.
    pub units: Units,
}

impl Measurement {
    /// A measurement from arrays in SI (for synthesis and tests): `v` given, `a` derived
    /// from it by [`local_derivatives`] with half-width 2, the first `scored_from` samples
    /// not scored, units SI.
    pub fn from_si(
        path: &Path,
        t: Vec<f64>,
        x: Vec<f64>,
        v: Vec<f64>,
        f: Vec<f64>,
        frequency: f64,
        scored_from: usize,
    ) -> Self {
        let a = local_derivatives(&t, &v, 2).0;
        Measurement {
            path: path.to_path_buf(),
            t,
            x,
            v,
            a,
            f,
            velocity_noise: None,
            scored_from,
            state_x: None,
            frequency,
            conditions: BTreeMap::new(),
            notes: Vec::new(),
            units: Units::default(),
        }
    }

    /// The value of `sgn v` the laws use at each sample (eqs. (2), (3), (8)): `sgn v`, or where
    /// the velocity's noise `σ_v` is known, `E[sgn v_true | v] = erf(v/(√2σ_v))`
    /// ([`expected_sign`]), which is `sgn v` to the last bit beyond `9σ_v`. Regressing the
    /// force on it rather than on `sgn v` leaves no bias from the samples next to a reversal
    /// whose sign the noise flipped (regression calibration: the force's error is then
    /// uncorrelated with the regressor).
    pub fn signs(&self) -> Vec<f64> {
        match self.velocity_noise.filter(|s| s.is_finite() && *s > 0.0) {
            Some(sv) => self.v.iter().map(move |&v| expected_sign(v, sv)).collect(),
            None => self.v.iter().map(|&v| sgn(v)).collect(),
        }
    }

    /// The displacement along which the path-dependent internal states — the Bingham body's,
    /// Gamota–Filisko's, Bouc–Wen's — are integrated: [`Measurement::state_x`] where the
    /// record has it — `x` smoothed by the local quadratic least-squares fit over the
    /// derivative's `2h + 1` samples ([`local_values`]), the deviation from the mean divided by
    /// the smoothing's gain at the excitation frequency ([`sg_value_gain`]) so that the drive's
    /// fundamental keeps its amplitude —, else `x` itself. Those states follow every
    /// back-and-forth of their path: noise on `x` near a reversal, where the true steps are
    /// smaller than the noise, gives them spurious reversals, a hysteresis of the noise
    /// (docs/identify.md, errors in variables).
    pub fn state_path(&self) -> &[f64] {
        self.state_x.as_deref().unwrap_or(&self.x)
    }

    /// Samples in the scored window.
    pub fn scored(&self) -> usize {
        self.t.len() - self.scored_from
    }
}

fn parse_fields(line: &str) -> Vec<&str> {
    if line.contains(';') {
        line.split(';').map(str::trim).collect()
    } else if line.contains(',') {
        line.split(',').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

/// The numeric table of a data file: `(line number, fields)` per data row, header skipped.
///
/// # Errors
/// [`IdentifyError::NotANumber`], [`IdentifyError::NotFinite`],
/// [`IdentifyError::ColumnCount`] naming file, line and column.
pub fn parse_table(path: &Path, text: &str) -> Result<Vec<(usize, Vec<f64>)>, IdentifyError> {
    let mut rows: Vec<(usize, Vec<f64>)> = Vec::new();
    let mut seen_first = false;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let fields = parse_fields(line);
        if !seen_first {
            seen_first = true;
            if fields.iter().all(|f| f.parse::<f64>().is_err()) {
                continue; // header line
            }
        }
        if let Some((_, first)) = rows.first()
            && first.len() != fields.len()
        {
            return Err(IdentifyError::ColumnCount {
                path: path.to_path_buf(),
                line: line_no,
                column: first.len().min(fields.len()) + 1,
                expected: first.len(),
                found: fields.len(),
            });
        }
        let mut values = Vec::with_capacity(fields.len());
        for (j, f) in fields.iter().enumerate() {
            let value: f64 = f.parse().map_err(|_| IdentifyError::NotANumber {
                path: path.to_path_buf(),
                line: line_no,
                column: j + 1,
                text: (*f).to_string(),
            })?;
            if !value.is_finite() {
                return Err(IdentifyError::NotFinite {
                    path: path.to_path_buf(),
                    line: line_no,
                    column: j + 1,
                    value,
                });
            }
            values.push(value);
        }
        rows.push((line_no, values));
    }
    Ok(rows)
}

/// The columns of a table in SI units, with time strictly increasing: `time` and each of
/// `others` is `(column index, SI factor)`; the result is the time, then the others in order.
/// The check is on the scaled times (what the fit uses); the error quotes the file's values.
///
/// # Errors
/// [`IdentifyError::TimeNotIncreasing`] naming the file, the line and the column.
pub fn si_columns(
    path: &Path,
    rows: &[(usize, Vec<f64>)],
    time: (usize, f64),
    others: &[(usize, f64)],
) -> Result<(Vec<f64>, Vec<Vec<f64>>), IdentifyError> {
    let (it, ts) = time;
    let mut t: Vec<f64> = Vec::with_capacity(rows.len());
    let mut cols: Vec<Vec<f64>> = others
        .iter()
        .map(|_| Vec::with_capacity(rows.len()))
        .collect();
    for (k, (line, r)) in rows.iter().enumerate() {
        let tk = r[it] * ts;
        if let Some(&prev) = t.last()
            && tk <= prev
        {
            return Err(IdentifyError::TimeNotIncreasing {
                path: path.to_path_buf(),
                line: *line,
                column: it + 1,
                previous: rows[k - 1].1[it],
                value: r[it],
            });
        }
        t.push(tk);
        for (col, &(j, factor)) in cols.iter_mut().zip(others) {
            col.push(r[j] * factor);
        }
    }
    Ok((t, cols))
}

/// Read and check one file (see the module docs); `need_acceleration` derives `a` from `v`.
///
/// # Errors
/// Every bad-data rule of the module docs, plus [`IdentifyError::TooFewCycles`] and
/// [`IdentifyError::NoFrequency`].
pub fn read_measurement(
    path: &Path,
    spec: &DataSpec,
    need_acceleration: bool,
) -> Result<Measurement, IdentifyError> {
    let text = std::fs::read_to_string(path).map_err(|source| IdentifyError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    measurement_from_text(path, &text, spec, need_acceleration)
}

/// [`read_measurement`] on a text already read.
///
/// # Errors
/// As [`read_measurement`].
pub fn measurement_from_text(
    path: &Path,
    text: &str,
    spec: &DataSpec,
    need_acceleration: bool,
) -> Result<Measurement, IdentifyError> {
    let rows = parse_table(path, text)?;
    let first_line = rows.first().map_or(1, |r| r.0);
    let ncols = rows.first().map_or(0, |r| r.1.len());
    if ncols != spec.columns.len() {
        return Err(IdentifyError::ColumnsConfig {
            path: path.to_path_buf(),
            line: first_line,
            expected: spec.columns.len(),
            found: ncols,
        });
    }
    let idx = |c: Column| spec.columns.iter().position(|&k| k == c);
    let (it, ix, iv, i_f) = (
        idx(Column::T),
        idx(Column::X),
        idx(Column::V),
        idx(Column::F),
    );
    let (Some(it), Some(ix), Some(i_f)) = (it, ix, i_f) else {
        // The configuration's check guarantees t, x and F; keep the library total anyway.
        return Err(IdentifyError::ColumnsConfig {
            path: path.to_path_buf(),
            line: first_line,
            expected: spec.columns.len(),
            found: ncols,
        });
    };
    let u = &spec.units;
    let mut picks = vec![(ix, u.x.si), (i_f, u.f.si)];
    if let Some(iv) = iv {
        picks.push((iv, u.v.si));
    }
    let (t, cols) = si_columns(path, &rows, (it, u.t.si), &picks)?;
    let mut cols = cols.into_iter();
    let (x, f, v) = (
        cols.next().unwrap_or_default(),
        cols.next().unwrap_or_default(),
        cols.next(),
    );
    let conditions = conditions_for(path, spec)?;
    let samples = Samples { t, x, v, f };
    let reading = Reading {
        units: &spec.units,
        skip: spec.skip,
        differentiator: spec.differentiator,
        sign: spec.sign,
        smooth_x: spec.smooth_x,
    };
    prepare(path, samples, conditions, &reading, need_acceleration)
}

/// A record's samples in SI, checked (finite, time strictly increasing, equal lengths), before
/// anything is derived from them; `v: None` when the velocity is not measured.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Samples {
    pub(crate) t: Vec<f64>,
    pub(crate) x: Vec<f64>,
    pub(crate) v: Option<Vec<f64>>,
    pub(crate) f: Vec<f64>,
}

/// How a record is read, whatever it came from (a data file's `[data]` table, arrays).
pub(crate) struct Reading<'a> {
    pub(crate) units: &'a Units,
    pub(crate) skip: Skip,
    pub(crate) differentiator: Differentiator,
    pub(crate) sign: SignRule,
    pub(crate) smooth_x: bool,
}

/// A record's sampling against its drive at `frequency` (Hz): samples per cycle, the mean
/// spacing `dt` (s) and the drive's phase per sample `θ = ω dt` — the derivative's gain, the
/// noise estimate's bound and the state path's gain are taken at it (zeros for fewer than two
/// samples).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sampling {
    pub(crate) per_cycle: f64,
    pub(crate) dt_mean: f64,
    pub(crate) theta: f64,
}

impl Sampling {
    pub(crate) fn of(t: &[f64], frequency: f64) -> Self {
        let n = t.len();
        if n < 2 {
            return Sampling {
                per_cycle: 0.0,
                dt_mean: 0.0,
                theta: 0.0,
            };
        }
        let dt_mean = (t[n - 1] - t[0]) / (n - 1) as f64;
        Sampling {
            per_cycle: (n - 1) as f64 / ((t[n - 1] - t[0]) * frequency),
            dt_mean,
            theta: 2.0 * std::f64::consts::PI * frequency * dt_mean,
        }
    }
}

/// The steps every record takes once its samples are checked, whether read from a file or
/// given as arrays (one home): the excitation frequency (given as a condition, else
/// [`estimate_frequency`]), the velocity derived where not measured and the acceleration
/// where a law needs it ([`local_derivatives`]), the scored window after the skipped part,
/// and the rule that at least one cycle is scored.
///
/// # Errors
/// [`IdentifyError::NoFrequency`], [`IdentifyError::TooFewCycles`], naming `path`.
pub(crate) fn prepare(
    path: &Path,
    samples: Samples,
    mut conditions: BTreeMap<String, f64>,
    reading: &Reading<'_>,
    need_acceleration: bool,
) -> Result<Measurement, IdentifyError> {
    let Samples { t, x, v, f } = samples;
    let mut notes = Vec::new();
    let (frequency, how) = match conditions.get("frequency") {
        Some(&fr) if fr > 0.0 && fr.is_finite() => (fr, "given"),
        _ => (
            estimate_frequency(&t, &x).ok_or_else(|| IdentifyError::NoFrequency {
                path: path.to_path_buf(),
            })?,
            "estimated from the mean-level crossings of x",
        ),
    };
    notes.push(format!("excitation frequency {frequency:.6} Hz ({how})"));
    let n = t.len();
    let Sampling {
        per_cycle,
        dt_mean,
        theta,
    } = Sampling::of(&t, frequency);
    let h = half_width_rule(reading.differentiator.half_width, per_cycle);
    // The derivative of A sin ωt comes out as Aω cos ωt · gain(ω dt, h) (`sg_gain`): divided by
    // that gain at the excitation frequency, the drive's fundamental is differentiated without
    // bias (about −0.25 % at the default window, more than a quiet record's standard errors).
    // A window so wide that the gain falls below ½ is left uncorrected (and says so).
    let gain = sg_gain(theta, h);
    let (scale, gain_note) = if gain.is_finite() && gain > 0.5 && gain <= 1.0 {
        (
            1.0 / gain,
            format!("divided by its gain {gain:.6} at the excitation frequency"),
        )
    } else {
        (
            1.0,
            format!(
                "not corrected for its gain {gain:.6} at the excitation frequency (the window spans too much of a cycle)"
            ),
        )
    };
    let derive = |y: &[f64]| -> Vec<f64> {
        local_derivatives(&t, y, h)
            .0
            .into_iter()
            .map(|d| d * scale)
            .collect()
    };
    let derived = v.is_none();
    let v = match v {
        Some(v) => v,
        None => {
            notes.push(format!(
                "velocity derived from x: local quadratic least squares (Savitzky–Golay) over {} samples, {gain_note}",
                2 * h + 1
            ));
            derive(&x)
        }
    };
    // The velocity's own noise: measured, from its fourth differences; derived, that of x
    // through the derivative's noise gain (the derived v is smoothed: its differences would
    // understate it).
    let sigma_v = if derived {
        noise_level(&x, theta).map(|sx| sg_noise_gain(h) * sx / dt_mean * scale)
    } else {
        noise_level(&v, theta)
    };
    let a = if need_acceleration {
        notes.push(format!(
            "acceleration derived from v: local quadratic least squares (Savitzky–Golay) over {} samples, {gain_note}",
            2 * h + 1
        ));
        derive(&v)
    } else {
        Vec::new()
    };
    let state_x = if reading.smooth_x {
        state_path_of(&t, &x, theta, h).map(|(path, sx)| {
            notes.push(format!(
                "x smoothed for the internal states (Bingham body, Gamota–Filisko, Bouc–Wen): local quadratic least squares over {} samples, divided by its gain {:.6} at the excitation frequency; x's noise σ_x = {sx:.3e} m (from its fourth differences) would give their path spurious reversals ([data] smooth_x = false for x as measured; docs/identify.md, errors in variables)",
                2 * h + 1,
                sg_value_gain(theta, h)
            ));
            if let Some(rms) = derivative::smoothing_excess(&x, &path, h, sx) {
                notes.push(format!(
                    "the smoothing took out more than x's noise: {rms:.3e} m RMS against {:.3e} m for the noise alone — the drive has corners or harmonics the window rounds (a triangle wave?), which biases the internal states too: compare with [data] smooth_x = false, or set a smaller derivative.half_width",
                    derivative::noise_removed_by_smoothing(sx, h)
                ));
            }
            path
        })
    } else {
        None
    };
    let skip_s = match reading.skip {
        Skip::Cycles(c) => c / frequency,
        Skip::Seconds(s) => s,
    };
    let t_skip = t.first().copied().unwrap_or(0.0) + skip_s;
    let scored_from = t.partition_point(|&tk| tk < t_skip);
    let cycles = if scored_from < n {
        (t[n - 1] - t[scored_from] + dt_mean) * frequency
    } else {
        0.0
    };
    if cycles < 1.0 - 1e-9 {
        return Err(IdentifyError::TooFewCycles {
            path: path.to_path_buf(),
            cycles,
        });
    }
    if scored_from > 0 {
        notes.push(format!(
            "samples before t = {:.6} s ({} samples) integrated but not scored",
            t[scored_from], scored_from
        ));
    }
    let sigma_v = sigma_v.filter(|s| s.is_finite() && *s > 0.0);
    if let Some(sv) = sigma_v {
        let wrong = expected_sign_errors(&v[scored_from..], sv);
        let how = if derived {
            "that of x from its fourth differences, through the derivative"
        } else {
            "from its fourth differences"
        };
        let scored = n - scored_from;
        notes.push(match reading.sign {
            SignRule::Expected => format!(
                "sgn v taken as its expectation erf(v/(√2σ_v)) given the velocity's noise σ_v = {sv:.3e} m/s ({how}): about {wrong:.1} of the {scored} scored samples would otherwise have the wrong sign, each a residual of about 2 fc ([data] sign = \"sgn\" for sgn v itself; docs/identify.md, sign flips)"
            ),
            SignRule::Plain => format!(
                "sgn v near the reversals: velocity noise {sv:.3e} m/s ({how}), so about {wrong:.1} of the {scored} scored samples are expected to have the wrong sgn v, each a residual of about 2 fc (docs/identify.md, sign flips)"
            ),
        });
    }
    conditions.entry("frequency".into()).or_insert(frequency);
    Ok(Measurement {
        path: path.to_path_buf(),
        t,
        x,
        v,
        a,
        f,
        velocity_noise: sigma_v.filter(|_| reading.sign == SignRule::Expected),
        scored_from,
        state_x,
        frequency,
        conditions,
        notes,
        units: reading.units.clone(),
    })
}

/// The conditions of a file: the name pattern's groups, overridden by the config's table.
///
/// # Errors
/// [`IdentifyError::BadCondition`] for a captured text that is no number.
pub fn conditions_for(
    path: &Path,
    spec: &DataSpec,
) -> Result<BTreeMap<String, f64>, IdentifyError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut out = BTreeMap::new();
    if let Some(p) = &spec.from_name
        && let Some(caps) = p.regex.captures(&name)
    {
        for g in p.regex.capture_names().flatten() {
            if let Some(m) = caps.name(g) {
                let text = match p.decimal {
                    Some(d) => m.as_str().replace(d, "."),
                    None => m.as_str().to_string(),
                };
                let value: f64 = text.parse().map_err(|_| IdentifyError::BadCondition {
                    path: path.to_path_buf(),
                    name: g.to_string(),
                    text: m.as_str().to_string(),
                })?;
                out.insert(g.to_string(), value);
            }
        }
    }
    if let Some(table) = spec.table.get(&name) {
        for (k, v) in table {
            out.insert(k.clone(), *v);
        }
    }
    Ok(out)
}

/// The excitation frequency from the crossings of `x`'s mid level (linear interpolation
/// between samples; a crossing counts only after `x` has been beyond a band of 10 % of its
/// range on the other side, so noise adds none): half a period between consecutive
/// crossings, `f = (crossings − 1) / (2 (last − first))`; `None` with fewer than two.
pub fn estimate_frequency(t: &[f64], x: &[f64]) -> Option<f64> {
    if x.len() < 3 {
        return None;
    }
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let mid = 0.5 * (lo + hi);
    let band = 0.1 * (hi - lo);
    // side: +1 after being above mid + band, −1 after being below mid − band.
    let mut side = 0i8;
    let mut crossings = Vec::new();
    for k in 0..x.len() {
        if k > 0 && side != 0 {
            let (a, b) = (x[k - 1] - mid, x[k] - mid);
            let crossed = if side > 0 {
                a > 0.0 && b <= 0.0
            } else {
                a < 0.0 && b >= 0.0
            };
            if crossed {
                let s = a / (a - b);
                crossings.push(t[k - 1] + s * (t[k] - t[k - 1]));
                side = 0;
            }
        }
        if x[k] > mid + band {
            side = 1;
        } else if x[k] < mid - band {
            side = -1;
        }
    }
    if crossings.len() < 2 {
        return None;
    }
    let span = crossings[crossings.len() - 1] - crossings[0];
    (span > 0.0).then(|| (crossings.len() - 1) as f64 / (2.0 * span))
}
