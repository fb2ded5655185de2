//! # Free decay (issue 20 §4): eq. (29) from a displacement record
//!
//! A mass on a spring with the damper, released (or kicked) and left to oscillate, recorded
//! as `x(t̄)` in seconds with no force sensor. The record is the solution of the dimensional
//! eq. (10) with (11), i.e. in the corrected time `t = ω_n (t̄ − t̄_0)` (eq. (28) as corrected
//! in `oham_model::Scaling`; `t̄_0` the first sample) the solution of
//!
//! ```text
//! x'' + 2c ∫0^t μ e^{−μ(t−τ)} x'(τ) dτ + x + α x³ + β sgn(x') + f0 = 0,   x(0) = A, x'(0) = v0   (29)–(30)
//! ```
//!
//! with `x` in the record's length unit (the scaling (28) leaves `x` dimensional: `α` is per
//! length², `β`, `f0`, `A` and `v0 = ẋ(t̄_0)/ω_n` are lengths, `c` and `μ` are numbers).
//! The memory starts with the record (`y(0) = 0`, as in (29)): a record must begin where the
//! motion begins. [`fit_decay`] identifies `θ = (c, μ, α, β, f0, A, v0, ω_n)` — or the first
//! seven with `ω_n = √(k/m)` from a given mass and stiffness ([`TimeScale::Given`]) — by
//! **trajectory least squares**:
//!
//! ```text
//! min_θ Σ_i (x_i − X(ω_n (t̄_i − t̄_0); θ))²
//! ```
//!
//! where `X` is the reference solution of (29) by [`oham_reference::Dop853`] with its exact
//! Filippov stick–slip handling (event location at every velocity zero, stick in closed form,
//! slip when the holding force `|x + αx³ + f0 + 2cy|` reaches `β`), evaluated on its dense
//! output at the samples. A record that sticks — comes to rest inside the friction band, for
//! good or until the decaying memory releases it — is fitted as such: the model sticks where
//! the mass does; the report's notes list the fitted motion's events.
//!
//! **Method.** The project's Levenberg–Marquardt ([`oham_optim::least_squares`]) on the
//! residual `r_i = (x_i − X_i)/L`, `L = max|x_i|`, in internal variables scaled so that the
//! reference runs at unit size (`x̂ = x/L`: `α̂ = αL²`, `β̂ = β/L`, `f̂0 = f0/L`, `Â = A/L`,
//! `v̂0 = v0/L`; (29) is invariant under this scaling) and in `ln` of the positive
//! parameters `c, μ, β, ω_n` (a floor `10⁻¹²` times the first start stands for the bound 0;
//! a parameter on it is reported in `at_bound`, without a standard error).
//!
//! **Sensitivities** by central finite differences of the reference, step
//! [`DecaySettings::fd_step`] `= h` in the internal variables (relative for the `ln`
//! parameters), on solutions at tolerance [`DecaySettings::rtol`] `= ε` (`rtol = atol`, unit
//! scale): the truncation error is `O(h²)` and the error from the solver's tolerance
//! `O(ε/h)`; the defaults `h = 10⁻⁵`, `ε = 10⁻¹²` bound both near `10⁻⁷` of the sensitivity's
//! scale (the test `finite_differences_match_the_exact_time_scale_sensitivity` checks it). The
//! time scale's sensitivity is exact: `∂X(ω_n τ)/∂ln ω_n = t·X'(t)`, `t = ω_n τ`, from the same
//! solution's dense output.
//!
//! **Starts** (deterministic): a half-cycle analysis of the record — the crossings of its
//! rest level with a hysteresis band of 5 % of the amplitude, the peak of each half cycle —
//! gives the frequency against the squared amplitude (`ω(a) ≈ ω_d (1 + 3αa²/8)`: `ω_n` and `α`),
//! the peak decrement against the amplitude (`Δa ≈ 2β + πζ a` per half cycle: Coulomb `β`
//! and the equivalent damping `ζ`, split as `c = ζ(μ² + 1)/μ²` for a harmonic motion at unit
//! frequency), the centre (`f0 = −(x_e + αx_e³)`), `A = x_0` and `v0` from a Savitzky–Golay
//! derivative at the first sample ([`crate::data::local_derivatives`]). The starts are these
//! with `μ ∈ {0.5, 2, 10}` and `α` from the regression or 0: six starts, each
//! [`DecaySettings::screen_iters`] iterations, the best by cost (ties to the first) continued
//! to convergence or [`DecaySettings::lm`]'s limit.
//!
//! **Standard errors** `cov = s² (JᵀJ)⁻¹`, `s² = SSR/(N − k)`, with the Jacobian of the model
//! at the optimum (column-scaled SVD; none when it is rank deficient, e.g. `μ` when `c` is at
//! its bound). They assume independent, equal-variance errors in `x` and a correct model; the
//! lag-1 autocorrelation of the residual is reported beside them.
//!
//! **The score** (the same keys as the rig report): NRMSE = RMSE / max|x|, R², AIC, BIC, lag-1
//! autocorrelation, the converged label (the best start's own LM criterion), `at_bound`.
//!
//! The config is a `[free_decay]` table ([`DecayConfig`]); `oham identify CONFIG` runs it.

use crate::data::{
    Column, Unit, Units, estimate_frequency, expand_glob, local_derivatives, parse_table,
    unit_value,
};
use crate::error::{IdentifyError, line_column};
use crate::fit::{Estimate, FitSettings, estimable_errors};
use crate::laws::Dims;
use crate::report::{FileReport, FitReport, ParamReport, Report, data_factor, unit_string};
use argmin::core::{Error as ArgminError, Jacobian, Operator};
use nalgebra::{DMatrix, DVector};
use oham_model::{Case, EventKind, Params};
use oham_optim::{LocalSettings, least_squares};
use oham_reference::{Dop853, Problem, ReferenceError, Solution};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use toml::Spanned;

/// The law label of a free-decay fit in the report.
pub const LAW: &str = "free-decay";

/// What a free-decay report says about its standard errors.
pub const ASSUMPTION: &str = "free decay, eq. (29): trajectory least squares against the DOP853 reference with exact \
stick–slip; standard errors from the Jacobian at the optimum and the residual variance (cov = s² (JᵀJ)⁻¹, \
s² = SSR/(N − k)): they assume independent, equal-variance errors in x only and a correct model; \
a large lag-1 autocorrelation of the residual means the model misses structure and the errors are too small";

/// The parameter names, in the order of the internal vector: eq. (29)'s, the initial state
/// (30) and the time scale.
pub const NAMES: [&str; 8] = ["c", "mu", "alpha", "beta", "f0", "A", "v0", "omega_n"];
const IS_LOG: [bool; 8] = [true, true, false, true, false, false, false, true];
/// Length exponent of each parameter (`x` is a length in (29)).
const LENGTH: [f64; 8] = [0.0, 0.0, -2.0, 1.0, 1.0, 1.0, 1.0, 0.0];
const OMEGA: usize = 7;

/// Where the time scale `ω_n` of (28) comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeScale {
    /// Fitted with the other parameters.
    Fitted,
    /// `ω_n = √(k/m)` from the mass (kg) and the linear stiffness (N/m).
    Given {
        /// Mass `m`.
        mass: f64,
        /// Stiffness `k`.
        stiffness: f64,
    },
}

impl TimeScale {
    fn omega(&self) -> Option<f64> {
        match *self {
            TimeScale::Fitted => None,
            TimeScale::Given { mass, stiffness } => Some((stiffness / mass).sqrt()),
        }
    }
}

/// Settings of a free-decay fit. Defaults in brackets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecaySettings {
    /// Levenberg–Marquardt settings of the final run (those of the rig fits, [`FitSettings`]).
    pub lm: LocalSettings,
    /// Iterations every start runs before the best continues (8).
    pub screen_iters: u64,
    /// The reference's `rtol = atol` at unit scale (1e-12).
    pub rtol: f64,
    /// Central-difference step in the internal variables (1e-5).
    pub fd_step: f64,
    /// The reference's step budget per solve (20 000); a trial point that exceeds it (a stiff
    /// `μ`, a diverging softening spring) has a non-finite residual and is rejected.
    pub max_steps: usize,
}

impl Default for DecaySettings {
    fn default() -> Self {
        DecaySettings {
            lm: FitSettings::default().lm,
            screen_iters: 8,
            rtol: 1e-12,
            fd_step: 1e-5,
            max_steps: 20_000,
        }
    }
}

/// A free-decay record in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct DecayRecord {
    /// The file.
    pub path: PathBuf,
    /// Time (s).
    pub t: Vec<f64>,
    /// Displacement (m).
    pub x: Vec<f64>,
    /// The data's units (`t`, `x`; `v` and `F` unused).
    pub units: Units,
    /// The steps taken on the data, in words.
    pub notes: Vec<String>,
}

/// Eq. (29)'s case (SI lengths: `α` in 1/m², `β`, `f0`, `A`, `v0` in m) and the time scale
/// `ω_n` (1/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecayParams {
    /// The dimensionless case of (29)–(30), lengths in m.
    pub case: Case,
    /// `ω_n` (1/s).
    pub omega_n: f64,
}

impl DecayParams {
    /// The eight values in [`NAMES`] order (SI).
    pub fn values(&self) -> [f64; 8] {
        let p = self.case.params();
        [
            p.c(),
            p.mu(),
            p.alpha(),
            p.beta(),
            p.f0(),
            self.case.a(),
            self.case.v0(),
            self.omega_n,
        ]
    }
}

/// A free-decay fit.
#[derive(Debug, Clone, PartialEq)]
pub struct DecayFit {
    /// The identified parameters (SI).
    pub params: DecayParams,
    /// Every fitted parameter, in [`NAMES`] order (without `omega_n` when it was given).
    pub estimates: Vec<Estimate>,
    /// RMSE / max|x|.
    pub nrmse: f64,
    /// Coefficient of determination.
    pub r2: f64,
    /// `N ln(SSR/N) + 2k`.
    pub aic: f64,
    /// `N ln(SSR/N) + k ln N`.
    pub bic: f64,
    /// Lag-1 autocorrelation of the residual.
    pub lag1: f64,
    /// Whether the best start met the solver's own criterion.
    pub converged: bool,
    /// Trial steps of the best start (screening and continuation).
    pub iterations: u64,
    /// Reference solves over all starts (residuals and sensitivities).
    pub evaluations: u64,
    /// Starts run.
    pub starts: usize,
    /// The model displacement at the samples (m).
    pub model: Vec<f64>,
    /// The fitted motion's events: `(time in s, kind, x in m)`.
    pub events: Vec<(f64, EventKind, f64)>,
}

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
        let raw: RawFile = toml::from_str(text).map_err(|e| {
            let (line, column) = line_column(text, e.span().map_or(0, |s| s.start));
            IdentifyError::ConfigSyntax {
                path: path.to_path_buf(),
                line,
                column,
                message: e.message().to_string(),
            }
        })?;
        let err = |span: std::ops::Range<usize>,
                   field: &str,
                   value: &dyn std::fmt::Display,
                   rule: &'static str| {
            let (line, column) = line_column(text, span.start);
            IdentifyError::ConfigValue {
                path: path.to_path_buf(),
                line,
                column,
                field: field.to_string(),
                value: value.to_string(),
                rule,
            }
        };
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
    let mut t: Vec<f64> = Vec::with_capacity(rows.len());
    let mut x = Vec::with_capacity(rows.len());
    for (k, (line, r)) in rows.iter().enumerate() {
        let tk = r[it] * units.t.si;
        if k > 0 && tk <= t[k - 1] {
            return Err(IdentifyError::TimeNotIncreasing {
                path: path.to_path_buf(),
                line: *line,
                column: it + 1,
                previous: rows[k - 1].1[it],
                value: r[it],
            });
        }
        t.push(tk);
        x.push(r[ix] * units.x.si);
    }
    Ok(DecayRecord {
        path: path.to_path_buf(),
        t,
        x,
        units: units.clone(),
        notes: Vec::new(),
    })
}

/// The reference solution of `params` (SI) over the record's times `t` (s, from `t[0]`):
/// the solution of the scaled problem (dimensionless time, `x̂ = x/L`), the length `L` (m)
/// and the displacement at every sample (m).
///
/// # Errors
/// [`ReferenceError`] from the problem or the solver.
pub fn trajectory(
    params: &DecayParams,
    t: &[f64],
    settings: &DecaySettings,
) -> Result<(Solution, f64, Vec<f64>), ReferenceError> {
    let p = params.case.params();
    let len = params
        .case
        .a()
        .abs()
        .max(p.beta().abs() + p.f0().abs())
        .max(f64::MIN_POSITIVE);
    let scaled = Scaled { len };
    let hat = scaled
        .internal_case(&params.case)
        .map_err(|_| ReferenceError::NotFinite {
            field: "params",
            value: f64::NAN,
        })?;
    let (sol, xs) = solve_hat(&hat, params.omega_n, t, settings)?;
    Ok((sol, len, xs.into_iter().map(|v| v * len).collect()))
}

/// The length unit of the internal variables.
#[derive(Debug, Clone, Copy)]
struct Scaled {
    len: f64,
}

impl Scaled {
    /// `x̂ = x/L`: `α̂ = αL²`, `β̂ = β/L`, `f̂0 = f0/L`, `Â = A/L`, `v̂0 = v0/L`.
    fn internal_case(self, c: &Case) -> Result<Case, oham_model::ModelError> {
        let p = c.params();
        let l = self.len;
        Case::new(
            Params::new(p.c(), p.mu(), p.alpha() * l * l, p.beta() / l, p.f0() / l)?,
            c.a() / l,
            c.v0() / l,
        )
    }
}

/// Solve the internal case over `[0, ω_n (t_last − t_0)]` and evaluate `x̂` at the samples.
fn solve_hat(
    hat: &Case,
    omega: f64,
    t: &[f64],
    settings: &DecaySettings,
) -> Result<(Solution, Vec<f64>), ReferenceError> {
    let t0 = t[0];
    let t_end = omega * (t[t.len() - 1] - t0);
    let problem = Problem::new(*hat, 0.0, t_end)?;
    let sol = Dop853::new(settings.rtol, settings.rtol)?
        .max_steps(settings.max_steps)
        .solve(&problem)?;
    let mut xs = Vec::with_capacity(t.len());
    for &ti in t {
        xs.push(sol.state_at((omega * (ti - t0)).min(t_end))?.x);
    }
    Ok((sol, xs))
}

/// The least-squares problem on one record, in the internal variables `u`.
#[derive(Clone, Copy)]
struct DecayProblem<'a> {
    t: &'a [f64],
    x_hat: &'a [f64],
    /// Indices into [`NAMES`] of the fitted parameters.
    fitted: &'a [usize],
    /// `ln` floors of the `ln` parameters (by index into [`NAMES`]).
    floors: &'a [f64; 8],
    /// `ω_n` when given.
    omega_given: Option<f64>,
    settings: &'a DecaySettings,
    evals: &'a AtomicU64,
}

impl DecayProblem<'_> {
    /// The internal values of all eight parameters.
    fn values(&self, u: &[f64]) -> [f64; 8] {
        let mut v = [0.0; 8];
        v[OMEGA] = self.omega_given.unwrap_or(1.0);
        for (&j, &uj) in self.fitted.iter().zip(u) {
            v[j] = if IS_LOG[j] {
                uj.max(self.floors[j]).exp()
            } else {
                uj
            };
        }
        v
    }

    fn case(v: &[f64; 8]) -> Option<Case> {
        let p = Params::new(v[0], v[1], v[2], v[3], v[4]).ok()?;
        Case::new(p, v[5], v[6]).ok()
    }

    /// The solution and `x̂` at the samples; `None` where the reference fails (the trial
    /// point is then rejected through a non-finite residual).
    fn solve(&self, v: &[f64; 8]) -> Option<(Solution, Vec<f64>)> {
        self.evals.fetch_add(1, Ordering::Relaxed);
        let case = Self::case(v)?;
        solve_hat(&case, v[OMEGA], self.t, self.settings).ok()
    }

    fn residual(&self, u: &[f64]) -> Vec<f64> {
        match self.solve(&self.values(u)) {
            Some((_, xs)) => self.x_hat.iter().zip(&xs).map(|(d, m)| d - m).collect(),
            None => vec![f64::NAN; self.t.len()],
        }
    }

    /// `∂r/∂u`: central differences, and the exact `ω_n` column `−t·x̂'(t)`.
    fn jacobian_at(&self, u: &[f64]) -> DMatrix<f64> {
        let n = self.t.len();
        let mut jac = DMatrix::from_element(n, u.len(), f64::NAN);
        let h = self.settings.fd_step;
        let v = self.values(u);
        for (c, &j) in self.fitted.iter().enumerate() {
            if j == OMEGA {
                let Some((sol, _)) = self.solve(&v) else {
                    continue;
                };
                let t_end = sol.t_end();
                for (i, &ti) in self.t.iter().enumerate() {
                    let tt = (v[OMEGA] * (ti - self.t[0])).min(t_end);
                    if let Ok(s) = sol.state_at(tt) {
                        jac[(i, c)] = -tt * s.v;
                    }
                }
                continue;
            }
            let mut up = u.to_vec();
            let mut dn = u.to_vec();
            up[c] += h;
            dn[c] -= h;
            let (rp, rm) = (self.residual(&up), self.residual(&dn));
            for i in 0..n {
                jac[(i, c)] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        jac
    }
}

impl Operator for DecayProblem<'_> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, u: &DVector<f64>) -> Result<DVector<f64>, ArgminError> {
        Ok(DVector::from_vec(self.residual(u.as_slice())))
    }
}

impl Jacobian for DecayProblem<'_> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, u: &DVector<f64>) -> Result<DMatrix<f64>, ArgminError> {
        Ok(self.jacobian_at(u.as_slice()))
    }
}

/// What the half-cycle analysis of a record gives (internal units, time in s).
#[derive(Debug, Clone)]
struct Analysis {
    /// Centre of the oscillation.
    centre: f64,
    /// Damped angular frequency at zero amplitude (rad/s), if two crossings were found.
    omega: Option<f64>,
    /// Cubic coefficient from the frequency–amplitude regression (0 without one).
    alpha: f64,
    /// Coulomb level from the decrement regression.
    beta: f64,
    /// Equivalent damping ratio.
    zeta: f64,
    /// The level crossings (s).
    crossings: Vec<f64>,
}

/// Least-squares line `y = a + b x`; `None` with fewer than 3 points or no spread.
fn line(xs: &[f64], ys: &[f64]) -> Option<(f64, f64)> {
    let n = xs.len() as f64;
    if xs.len() < 3 {
        return None;
    }
    let mx = xs.iter().sum::<f64>() / n;
    let my = ys.iter().sum::<f64>() / n;
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let b = sxy / sxx;
    Some((my - b * mx, b))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The half-cycle analysis of the module docs, on `x̂`.
fn analyse(t: &[f64], x: &[f64]) -> Analysis {
    let n = x.len();
    let level = median(x[n - n / 10 - 1..].to_vec());
    let amp = x.iter().fold(0.0f64, |a, v| a.max((v - level).abs()));
    let band = 0.05 * amp;
    // Crossings of `level` (interpolated) after being beyond the band on the other side, and
    // the signed peak of `x − level` in each stretch between them.
    let mut crossings = Vec::new();
    let mut peaks = vec![0.0f64];
    let mut side = 0i8;
    for k in 0..n {
        let d = x[k] - level;
        let last = peaks.len() - 1;
        if d.abs() > peaks[last].abs() {
            peaks[last] = d;
        }
        if k > 0 && side != 0 {
            let a = x[k - 1] - level;
            let crossed = if side > 0 {
                a > 0.0 && d <= 0.0
            } else {
                a < 0.0 && d >= 0.0
            };
            if crossed {
                crossings.push(t[k - 1] + a / (a - d) * (t[k] - t[k - 1]));
                side = 0;
                peaks.push(d);
            }
        }
        if d > band {
            side = 1;
        } else if d < -band {
            side = -1;
        }
    }
    // (p_{k−1} + 2p_k + p_{k+1})/4 cancels a decrement that is linear in k.
    let centre = if peaks.len() >= 3 {
        level
            + median(
                peaks
                    .windows(3)
                    .map(|w| 0.25 * (w[0] + 2.0 * w[1] + w[2]))
                    .collect(),
            )
    } else {
        level
    };
    let amps: Vec<f64> = peaks.iter().map(|p| (p + level - centre).abs()).collect();
    // Frequency against squared amplitude: half cycle k spans crossings k−1..k, peak k.
    let (mut a2, mut w) = (Vec::new(), Vec::new());
    for k in 1..crossings.len() {
        a2.push(amps[k].powi(2));
        w.push(std::f64::consts::PI / (crossings[k] - crossings[k - 1]));
    }
    let (omega, alpha) = match line(&a2, &w) {
        Some((w0, w1)) if w0 > 0.0 => (Some(w0), (8.0 * w1 / (3.0 * w0)).clamp(-0.2, 2.0)),
        _ => (
            estimate_frequency(t, x).map(|f| 2.0 * std::f64::consts::PI * f),
            0.0,
        ),
    };
    // Decrement against amplitude.
    let (mut ak, mut dk) = (Vec::new(), Vec::new());
    for k in 0..amps.len().saturating_sub(1) {
        ak.push(amps[k]);
        dk.push(amps[k] - amps[k + 1]);
    }
    let (beta, zeta) = match line(&ak, &dk) {
        Some((d0, d1)) => (
            (0.5 * d0).max(0.002 * amp),
            (d1 / std::f64::consts::PI).max(1e-3),
        ),
        None => (0.01 * amp, 0.02),
    };
    Analysis {
        centre,
        omega,
        alpha,
        beta,
        zeta,
        crossings,
    }
}

/// Fit eq. (29) to a record (see the module docs).
///
/// # Errors
/// [`IdentifyError::TooFewSamples`] below 20 samples per fitted parameter,
/// [`IdentifyError::NoMotion`] for a record that does not move,
/// [`IdentifyError::NoFrequency`] when `ω_n` is fitted and the record has no full cycle,
/// [`IdentifyError::Optim`] if the solver rejects its settings,
/// [`IdentifyError::NonFinite`] if no start gives a finite cost,
/// [`IdentifyError::Reference`] if the reference fails at the optimum.
pub fn fit_decay(
    rec: &DecayRecord,
    time_scale: TimeScale,
    settings: &DecaySettings,
) -> Result<DecayFit, IdentifyError> {
    let omega_given = time_scale.omega();
    let fitted: Vec<usize> = (0..8)
        .filter(|&j| j != OMEGA || omega_given.is_none())
        .collect();
    let k = fitted.len();
    let n = rec.t.len();
    if n < 20 * k {
        return Err(IdentifyError::TooFewSamples {
            path: rec.path.clone(),
            law: LAW.into(),
            samples: n,
            parameters: k,
            needed: 20 * k,
        });
    }
    let len = rec.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let (lo, hi) = rec
        .x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !(hi > lo && len > 0.0) {
        return Err(IdentifyError::NoMotion {
            path: rec.path.clone(),
        });
    }
    let x_hat: Vec<f64> = rec.x.iter().map(|v| v / len).collect();
    let an = analyse(&rec.t, &x_hat);
    let omega_d = match (omega_given, an.omega) {
        (Some(w), _) => w,
        (None, Some(w)) => w,
        (None, None) => {
            return Err(IdentifyError::NoFrequency {
                path: rec.path.clone(),
            });
        }
    };
    // v0 from a Savitzky–Golay derivative at the first sample (h from the samples per cycle).
    let per_cycle =
        2.0 * std::f64::consts::PI / omega_d * (n - 1) as f64 / (rec.t[n - 1] - rec.t[0]);
    let h = ((per_cycle / 40.0).floor() as usize).max(2);
    let xdot0 = local_derivatives(&rec.t, &x_hat, h).0[0];
    let a0 = x_hat[0];
    let mut starts: Vec<[f64; 8]> = Vec::new();
    for alpha in [an.alpha, 0.0] {
        for mu in [0.5, 2.0, 10.0] {
            let stiff = 2.0 * mu / (mu * mu + 1.0); // memory's share of the stiffness (at unit frequency)
            let c = (an.zeta * (mu * mu + 1.0) / (mu * mu)).max(1e-3);
            let omega = omega_given.unwrap_or(omega_d / (1.0 + c * stiff).sqrt());
            let xe = an.centre;
            starts.push([
                c,
                mu,
                alpha,
                an.beta,
                -(xe + alpha * xe.powi(3)),
                a0,
                xdot0 / omega,
                omega,
            ]);
        }
        if an.alpha == 0.0 {
            break;
        }
    }
    let mut floors = [f64::NEG_INFINITY; 8];
    for j in 0..8 {
        if IS_LOG[j] {
            floors[j] = (1e-12 * starts[0][j]).max(f64::MIN_POSITIVE).ln();
        }
    }
    let evals = AtomicU64::new(0);
    // Continuation in the record's length: every start is fitted to the first third and the
    // first two thirds of the oscillation (by level crossings) before the whole record, so
    // that a start with a slightly wrong frequency or decay is not caught by the local minima
    // of a long oscillating record (a phase off by a cycle, a stick one half cycle early).
    let mut windows: Vec<usize> = Vec::new();
    let nc = an.crossings.len();
    if nc >= 6 {
        for q in [nc / 3, 2 * nc / 3] {
            let m = rec.t.partition_point(|&t| t <= an.crossings[q]);
            if m >= 20 * k && m < n {
                windows.push(m);
            }
        }
    }
    windows.push(n);
    let problem_on = |m: usize| DecayProblem {
        t: &rec.t[..m],
        x_hat: &x_hat[..m],
        fitted: &fitted,
        floors: &floors,
        omega_given,
        settings,
        evals: &evals,
    };
    let problem = problem_on(n);
    let to_u = |v: &[f64; 8]| -> Vec<f64> {
        fitted
            .iter()
            .map(|&j| if IS_LOG[j] { v[j].ln() } else { v[j] })
            .collect()
    };
    let run = |m: usize, u0: &[f64], max_iters: u64| {
        let lm = LocalSettings {
            max_iters,
            ..settings.lm
        };
        least_squares(problem_on(m), u0, &lm).map_err(|source| IdentifyError::Optim {
            law: LAW.into(),
            source,
        })
    };
    let mut screened: Option<(f64, Vec<f64>, bool, u64)> = None;
    for s in &starts {
        let mut u0 = to_u(s);
        let mut its = 0;
        let mut last = None;
        for &m in &windows {
            let fit = run(m, &u0, settings.screen_iters.max(1))?;
            its += fit.stats.iterations;
            u0.clone_from(&fit.u);
            last = Some(fit);
        }
        let Some(fit) = last else { continue };
        if fit.cost.is_finite() && screened.as_ref().is_none_or(|b| fit.cost < b.0) {
            screened = Some((fit.cost, fit.u, fit.termination.converged(), its));
        }
    }
    let Some((_, u, converged, iterations)) = screened
        .map(|(cost, u, conv, its)| {
            if conv {
                Ok((cost, u, conv, its))
            } else {
                run(n, &u, settings.lm.max_iters).map(|fit| {
                    (
                        fit.cost,
                        fit.u,
                        fit.termination.converged(),
                        its + fit.stats.iterations,
                    )
                })
            }
        })
        .transpose()?
    else {
        return Err(IdentifyError::NonFinite {
            path: rec.path.clone(),
            law: LAW.into(),
            stage: "every start",
        });
    };
    let v = problem.values(&u);
    let reference = |source| IdentifyError::Reference {
        path: rec.path.clone(),
        stage: "the solution at the optimum",
        source,
    };
    let case_hat = DecayProblem::case(&v).ok_or_else(|| IdentifyError::NonFinite {
        path: rec.path.clone(),
        law: LAW.into(),
        stage: "parameters at the optimum",
    })?;
    let (sol, xs_hat) = solve_hat(&case_hat, v[OMEGA], &rec.t, settings).map_err(reference)?;
    let evaluations = evals.load(Ordering::Relaxed);
    let resid: Vec<f64> = x_hat.iter().zip(&xs_hat).map(|(d, m)| d - m).collect();
    let ssr_hat: f64 = resid.iter().map(|e| e * e).sum();
    let nn = n as f64;
    let mean = x_hat.iter().sum::<f64>() / nn;
    let sst_hat: f64 = x_hat.iter().map(|x| (x - mean).powi(2)).sum();
    let ssr = ssr_hat * len * len;
    let lnm = (ssr / nn).max(f64::MIN_POSITIVE).ln();
    let lag1 = if ssr_hat > 0.0 {
        resid.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / ssr_hat
    } else {
        0.0
    };
    let at_bound: Vec<bool> = fitted
        .iter()
        .zip(&u)
        .map(|(&j, &uj)| IS_LOG[j] && uj <= floors[j] + 1e-9)
        .collect();
    // Standard errors in the internal variables, then to SI.
    let free: Vec<usize> = (0..k).filter(|&c| !at_bound[c]).collect();
    let mut se_u = vec![None; k];
    if !free.is_empty() && n > k {
        let jac = problem.jacobian_at(&u);
        let rows = jac.nrows();
        let cols: Vec<&[f64]> = free
            .iter()
            .map(|&j| &jac.as_slice()[j * rows..(j + 1) * rows])
            .collect();
        for (c, s) in free
            .iter()
            .zip(estimable_errors(&cols, ssr_hat / (n - k) as f64))
        {
            se_u[*c] = s;
        }
    }
    // Internal to SI: a parameter of length exponent e is its internal value times L^e.
    let si = |j: usize, val: f64| val * len.powf(LENGTH[j]);
    let mut nat = [0.0; 8];
    for j in 0..8 {
        nat[j] = si(j, v[j]);
    }
    let estimates: Vec<Estimate> = fitted
        .iter()
        .enumerate()
        .map(|(c, &j)| Estimate {
            name: NAMES[j],
            value: nat[j],
            std_error: se_u[c].map(|s| {
                let d_internal = if IS_LOG[j] { s * v[j] } else { s };
                si(j, d_internal).abs()
            }),
            at_bound: at_bound[c],
        })
        .collect();
    let params = DecayParams {
        case: Case::new(
            Params::new(nat[0], nat[1], nat[2], nat[3], nat[4]).map_err(|source| {
                IdentifyError::Model {
                    law: LAW.into(),
                    source,
                }
            })?,
            nat[5],
            nat[6],
        )
        .map_err(|source| IdentifyError::Model {
            law: LAW.into(),
            source,
        })?,
        omega_n: nat[OMEGA],
    };
    let t0 = rec.t[0];
    let events = sol
        .events()
        .iter()
        .map(|e| (t0 + e.t / v[OMEGA], e.kind, e.state.x * len))
        .collect();
    let kf = k as f64;
    Ok(DecayFit {
        params,
        estimates,
        nrmse: (ssr_hat / nn).sqrt(),
        r2: if sst_hat > 0.0 {
            1.0 - ssr_hat / sst_hat
        } else {
            f64::NAN
        },
        aic: nn * lnm + 2.0 * kf,
        bic: nn * lnm + kf * nn.ln(),
        lag1,
        converged,
        iterations,
        evaluations,
        starts: starts.len(),
        model: xs_hat.iter().map(|m| m * len).collect(),
        events,
    })
}

/// The dimension of parameter `j` of [`NAMES`].
fn dims(j: usize) -> Dims {
    Dims {
        f: 0.0,
        l: LENGTH[j],
        t: if j == OMEGA { -1.0 } else { 0.0 },
    }
}

/// A record's report entry: the same keys as a rig file's, one fit labelled [`LAW`].
pub fn decay_report(rec: &DecayRecord, fit: &DecayFit, time_scale: TimeScale) -> FileReport {
    let u = &rec.units;
    let mut parameters = BTreeMap::new();
    let mut at_bound = Vec::new();
    for e in &fit.estimates {
        let Some(j) = NAMES.iter().position(|n| *n == e.name) else {
            continue;
        };
        let d = dims(j);
        let k = data_factor(&d, u);
        parameters.insert(
            e.name.to_string(),
            ParamReport {
                value: e.value / k,
                std_error: e.std_error.map(|s| s / k),
                unit: unit_string(&d, &u.f.name, &u.x.name, &u.t.name),
                value_si: e.value,
                std_error_si: e.std_error,
                unit_si: unit_string(&d, "N", "m", "s"),
            },
        );
        if e.at_bound {
            at_bound.push(e.name.to_string());
        }
    }
    let mut notes = rec.notes.clone();
    notes.push(format!(
        "free decay: eq. (29) fitted in t = ω_n (t̄ − {} {}), memory from rest at the first sample",
        rec.t[0] / u.t.si,
        u.t.name
    ));
    let mut conditions = BTreeMap::new();
    if let TimeScale::Given { mass, stiffness } = time_scale {
        conditions.insert("mass".to_string(), mass);
        conditions.insert("stiffness".to_string(), stiffness);
        let p = fit.params.case.params();
        notes.push(format!(
            "ω_n = √(k/m) = {:.6} 1/s given; dimensional (10): c̄ = 2c√(km) = {:.6e} N s/m, μ̄ = μ ω_n = {:.6e} 1/s, \
             friction k β = {:.6e} N, offset k f0 = {:.6e} N, cubic α k = {:.6e} N/m³",
            fit.params.omega_n,
            2.0 * p.c() * (stiffness * mass).sqrt(),
            p.mu() * fit.params.omega_n,
            stiffness * p.beta(),
            stiffness * p.f0(),
            stiffness * p.alpha()
        ));
    }
    let count = |kind: EventKind| fit.events.iter().filter(|e| e.1 == kind).count();
    let mut motion = format!(
        "fitted motion: {} reversals, {} sticks, {} slips",
        count(EventKind::Reversal),
        count(EventKind::Stick),
        count(EventKind::Slip)
    );
    if let Some(&(ts, _, xs)) = fit.events.iter().rev().find(|e| e.1 == EventKind::Stick) {
        motion.push_str(&format!(
            "; last stick at t = {:.6} {} (x = {:.6} {})",
            ts / u.t.si,
            u.t.name,
            xs / u.x.si,
            u.x.name
        ));
    }
    notes.push(motion);
    FileReport {
        file: rec.path.display().to_string(),
        conditions,
        samples: rec.t.len(),
        scored_from: 0,
        notes,
        fits: vec![FitReport {
            law: LAW.into(),
            parameters,
            nrmse: fit.nrmse,
            r2: fit.r2,
            aic: fit.aic,
            bic: fit.bic,
            lag1_autocorrelation: fit.lag1,
            converged: fit.converged,
            iterations: fit.iterations,
            starts: fit.starts,
            evaluations: fit.evaluations,
            at_bound,
            simulable: true,
        }],
        best: LAW.into(),
    }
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

/// A synthetic record: the reference solution of `params` (SI) at `n` samples `dt` apart
/// from `t = 0`, plus independent Gaussian noise of standard deviation `sigma` (m) from a
/// seeded stream ([`crate::synth::Gaussian`]). For the committed example, the tests and the
/// benches.
///
/// # Errors
/// [`IdentifyError::Reference`] if the reference fails.
pub fn synthetic_record(
    params: &DecayParams,
    dt: f64,
    n: usize,
    sigma: f64,
    seed: u64,
) -> Result<DecayRecord, IdentifyError> {
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let settings = DecaySettings::default();
    let (_, _, mut x) =
        trajectory(params, &t, &settings).map_err(|source| IdentifyError::Reference {
            path: PathBuf::from("synthetic"),
            stage: "synthesis",
            source,
        })?;
    let mut g = crate::synth::Gaussian::new(seed);
    for xi in &mut x {
        *xi += sigma * g.draw();
    }
    Ok(DecayRecord {
        path: PathBuf::from("synthetic"),
        t,
        x,
        units: Units::default(),
        notes: Vec::new(),
    })
}
