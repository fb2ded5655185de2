//! What `oham identify` does, as a library call: read the config and the files, fit every
//! law to every file, the field dependence across files, the figures and the emitted config;
//! return it all for the caller to write.

use crate::arrays::Arrays;
use crate::config::{Config, FieldSpec, default_laws};
use crate::data::{Measurement, read_measurement};
use crate::decay::{DecayConfig, DecayResult, identify_decay, is_decay_config};
use crate::emit::{EmitOptions, emit_config, emit_decay, refuse_for_decay};
use crate::error::IdentifyError;
use crate::field::{FieldFit, FieldPoint, fit_field};
use crate::fit::{FitSettings, LawFit, fit_law};
use crate::laws::LawSpec;
use crate::report::{
    ASSUMPTION, FileReport, Report, data_factor, file_report, markdown, unit_string,
};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// `--emit-config`'s request.
#[derive(Debug, Clone, PartialEq)]
pub struct EmitRequest {
    /// The user's mass, spring and initial state.
    pub options: EmitOptions,
    /// The coil current to emit at: the file with the nearest current is used, and the
    /// field-dependent parameters (if `[identify] field` names this law) are evaluated by
    /// eq. (4) at it. `None`: the first file.
    pub current: Option<f64>,
    /// The law's label; `None`: the best simulable law by BIC on that file.
    pub law: Option<String>,
}

/// Options of a run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IdentifyOptions {
    /// Replace the config's laws (`--law`).
    pub laws: Option<Vec<LawSpec>>,
    /// Draw the figures (`--plot`).
    pub plot: bool,
    /// Emit a simulation config (`--emit-config`).
    pub emit: Option<EmitRequest>,
    /// Fit settings.
    pub settings: FitSettings,
    /// Called after each (file, law) fit (`oham identify`'s progress bar).
    pub progress: Progress,
}

/// A callback after each fit of a run with `(fits done, fits in all)`, called from the worker
/// threads in the order the fits finish (the results do not depend on it; a decay config has
/// one fit and no calls). The default calls nothing. Two are equal when they are the same
/// callback.
#[derive(Clone, Default)]
pub struct Progress(Option<Arc<dyn Fn(usize, usize) + Send + Sync>>);

impl Progress {
    /// A progress callback.
    pub fn new(f: impl Fn(usize, usize) + Send + Sync + 'static) -> Self {
        Progress(Some(Arc::new(f)))
    }

    fn tick(&self, done: usize, total: usize) {
        if let Some(f) = &self.0 {
            f(done, total);
        }
    }
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "Progress(callback)"
        } else {
            "Progress(none)"
        })
    }
}

impl PartialEq for Progress {
    fn eq(&self, o: &Self) -> bool {
        match (&self.0, &o.0) {
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            (None, None) => true,
            _ => false,
        }
    }
}

/// Everything a run produced, for the caller to write.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The report (JSON via serde).
    pub report: Report,
    /// The same as Markdown.
    pub markdown: String,
    /// `(file name, SVG)` of every figure (empty without `plot`).
    pub figures: Vec<(String, String)>,
    /// The emitted TOML, if asked.
    pub emitted: Option<String>,
    /// The measurements as read (SI).
    pub measurements: Vec<Measurement>,
    /// The fits, per file, in law order.
    pub fits: Vec<Vec<LawFit>>,
    /// A `[free_decay]` config's records and fits (then `measurements` and `fits` are empty).
    pub decay: Vec<DecayResult>,
}

/// Run the identification of the config at `config_path` (see the module docs): a rig config
/// (`[data]`, `[identify]`) or a free-decay config (`[free_decay]`, [`crate::decay`]).
///
/// # Errors
/// Any [`IdentifyError`]: input errors name file, line and column.
pub fn identify(config_path: &Path, opts: &IdentifyOptions) -> Result<Outcome, IdentifyError> {
    let text = std::fs::read_to_string(config_path).map_err(|source| IdentifyError::Io {
        path: config_path.to_path_buf(),
        source,
    })?;
    identify_text(config_path, &text, opts)
}

/// [`identify`] on a config text that lives at `config_path` (for relative globs and
/// messages).
///
/// # Errors
/// As [`identify`].
pub fn identify_text(
    config_path: &Path,
    text: &str,
    opts: &IdentifyOptions,
) -> Result<Outcome, IdentifyError> {
    if is_decay_config(text) {
        return identify_decay_config(&DecayConfig::from_toml(config_path, text)?, opts);
    }
    let mut config = Config::from_toml(config_path, text)?;
    if let Some(l) = &opts.laws {
        config.laws = l.clone();
        if let Some(f) = &config.field
            && !config.laws.contains(&f.law)
        {
            config.field = None;
        }
    }
    identify_config(&config, opts)
}

/// [`identify`] on a parsed config: read its files, then [`identify_measurements`].
///
/// # Errors
/// As [`identify`].
pub fn identify_config(config: &Config, opts: &IdentifyOptions) -> Result<Outcome, IdentifyError> {
    let need_a = config.needs_acceleration();
    let mut measurements = Vec::new();
    for f in &config.files {
        measurements.push(read_measurement(f, &config.data, need_a)?);
    }
    identify_measurements(measurements, &config.laws, config.field.as_ref(), opts)
}

/// [`identify`] on records held in memory ([`Arrays`]: NumPy arrays from Python, a caller's
/// own reader): each is checked and prepared as a data file is ([`Arrays::measurement`]),
/// then [`identify_measurements`]. `laws` empty means every law with its defaults (as a
/// config without `[identify] laws`); `field`'s law is added to `laws` if missing.
///
/// # Errors
/// As [`Arrays::measurement`], then as [`identify`].
pub fn identify_arrays(
    arrays: &[Arrays],
    laws: &[LawSpec],
    field: Option<&FieldSpec>,
    opts: &IdentifyOptions,
) -> Result<Outcome, IdentifyError> {
    let mut laws = if laws.is_empty() {
        default_laws()
    } else {
        laws.to_vec()
    };
    if let Some(f) = field
        && !laws.contains(&f.law)
    {
        laws.push(f.law);
    }
    let need_a = laws.iter().any(|l| l.inertia);
    let measurements = arrays
        .iter()
        .map(|a| a.measurement(need_a))
        .collect::<Result<Vec<_>, _>>()?;
    identify_measurements(measurements, &laws, field, opts)
}

/// Fit every law to every prepared measurement (with its acceleration if a law has inertia),
/// eq. (4) across them if `field` asks, the figures and the emitted config (`opts.plot`,
/// `opts.emit`; `opts.laws` is not used here: the caller chose `laws`).
///
/// # Errors
/// As [`identify`]: [`IdentifyError::TooFewSamples`] and the fits' errors per measurement,
/// the field fits' errors.
pub fn identify_measurements(
    measurements: Vec<Measurement>,
    laws: &[LawSpec],
    field: Option<&FieldSpec>,
    opts: &IdentifyOptions,
) -> Result<Outcome, IdentifyError> {
    // Every (file, law) fit on its own, in parallel (rayon's pool: `RAYON_NUM_THREADS`); each
    // fit is deterministic, so the results are those of the sequential loop whatever the
    // thread count, and the error reported is the first in (file, law) order.
    let pairs: Vec<(usize, usize)> = (0..measurements.len())
        .flat_map(|i| (0..laws.len()).map(move |j| (i, j)))
        .collect();
    let finished = AtomicUsize::new(0);
    let mut done = pairs
        .par_iter()
        .map(|&(i, j)| {
            let fit = fit_law(&measurements[i], &laws[j], &opts.settings);
            let k = finished.fetch_add(1, Ordering::Relaxed) + 1;
            opts.progress.tick(k, pairs.len());
            fit
        })
        .collect::<Vec<_>>()
        .into_iter();
    let mut fits = Vec::new();
    let mut files: Vec<FileReport> = Vec::new();
    for m in &measurements {
        let per = done
            .by_ref()
            .take(laws.len())
            .collect::<Result<Vec<_>, _>>()?;
        files.push(file_report(m, &per));
        fits.push(per);
    }
    let field_reports = match field {
        Some(spec) => field_fits(spec, &measurements, &fits)?,
        None => Vec::new(),
    };
    let report = Report {
        files,
        field: field_reports,
        assumption: ASSUMPTION.to_string(),
    };
    let mut figures = Vec::new();
    if opts.plot {
        for (i, (m, per)) in measurements.iter().zip(&fits).enumerate() {
            let best = &report.files[i].best;
            if let Some(fit) = per.iter().find(|f| &f.spec.label() == best) {
                let stem = m
                    .path
                    .file_stem()
                    .map_or_else(|| format!("file{i}"), |s| s.to_string_lossy().into_owned());
                let name = format!("{stem}.svg");
                let svg = crate::plot::file_figure(m, fit, Path::new(&name))?;
                figures.push((name, svg));
            }
        }
        let name = "nrmse.svg".to_string();
        figures.push((
            name.clone(),
            crate::plot::summary_figure(&report.files, Path::new(&name))?,
        ));
        for f in &report.field {
            let name = format!("field-{}-{}.svg", f.law, f.parameter);
            figures.push((
                name.clone(),
                crate::plot::field_figure(f, Path::new(&name))?,
            ));
        }
    }
    let emitted = match &opts.emit {
        Some(req) => Some(emit(req, field, &measurements, &fits, &report)?),
        None => None,
    };
    Ok(Outcome {
        markdown: markdown(&report),
        report,
        figures,
        emitted,
        measurements,
        fits,
        decay: Vec::new(),
    })
}

/// [`identify`] on a parsed free-decay config: `opts.settings.lm` replaces the config's
/// Levenberg–Marquardt settings; `--law` does not apply; `--emit-config` writes the first
/// record's identified case ([`emit_decay`]; `--current` and `--emit-law` do not apply).
///
/// # Errors
/// [`IdentifyError::NotForDecay`] for those options, else as [`identify_decay`] and
/// [`emit_decay`].
pub fn identify_decay_config(
    config: &DecayConfig,
    opts: &IdentifyOptions,
) -> Result<Outcome, IdentifyError> {
    if opts.laws.is_some() {
        return Err(IdentifyError::NotForDecay { option: "--law" });
    }
    if let Some(req) = &opts.emit {
        if req.current.is_some() {
            return Err(IdentifyError::NotForDecay {
                option: "--current",
            });
        }
        if req.law.is_some() {
            return Err(IdentifyError::NotForDecay {
                option: "--emit-law",
            });
        }
        refuse_for_decay(&req.options)?;
    }
    let mut config = config.clone();
    config.settings.lm = opts.settings.lm;
    let (report, decay) = identify_decay(&config)?;
    let mut figures = Vec::new();
    if opts.plot {
        for (i, r) in decay.iter().enumerate() {
            let stem = r
                .record
                .path
                .file_stem()
                .map_or_else(|| format!("file{i}"), |s| s.to_string_lossy().into_owned());
            let name = format!("{stem}.svg");
            let svg = crate::plot::decay_figure(&r.record, &r.fit, Path::new(&name))?;
            figures.push((name, svg));
        }
    }
    // The first record's case, as for a rig config without `--current`.
    let emitted = match (&opts.emit, decay.first()) {
        (Some(req), Some(first)) => Some(emit_decay(first, &req.options)?),
        _ => None,
    };
    Ok(Outcome {
        markdown: markdown(&report),
        report,
        figures,
        emitted,
        measurements: Vec::new(),
        fits: Vec::new(),
        decay,
    })
}

/// Eq. (4) for each named parameter across the files.
fn field_fits(
    spec: &FieldSpec,
    ms: &[Measurement],
    fits: &[Vec<LawFit>],
) -> Result<Vec<FieldFit>, IdentifyError> {
    let use_field = ms.iter().all(|m| m.conditions.contains_key("field"));
    let variable = if use_field { "field" } else { "current" };
    let mut out = Vec::new();
    for name in &spec.parameters {
        let mut pts = Vec::new();
        let mut unit = String::new();
        for (m, per) in ms.iter().zip(fits) {
            let b = *m
                .conditions
                .get(variable)
                .ok_or_else(|| IdentifyError::NoCurrent {
                    path: m.path.clone(),
                })?;
            let Some(fit) = per.iter().find(|f| f.spec == spec.law) else {
                continue;
            };
            let Some(e) = fit.estimates.iter().find(|e| e.name == name) else {
                return Err(IdentifyError::UnknownParameter {
                    law: spec.law.label(),
                    name: name.clone(),
                });
            };
            let d = fit.spec.dims(name, &fit.theta);
            let k = data_factor(&d, &m.units);
            unit = unit_string(&d, &m.units.f.name, &m.units.x.name, &m.units.t.name);
            // The robust error where there is one: under coloured force noise the plain
            // ones are too small (docs/identify.md, robust standard errors).
            let (se, robust) = match (e.robust_std_error, e.std_error) {
                (Some(r), _) => (r, true),
                (None, Some(s)) => (s, false),
                (None, None) => (f64::NAN, false),
            };
            pts.push(FieldPoint {
                b,
                value: e.value / k,
                std_error: se / k,
                robust,
            });
        }
        out.push(fit_field(&spec.law.label(), name, variable, &unit, &pts)?);
    }
    Ok(out)
}

fn emit(
    req: &EmitRequest,
    field: Option<&FieldSpec>,
    ms: &[Measurement],
    fits: &[Vec<LawFit>],
    report: &Report,
) -> Result<String, IdentifyError> {
    let i = match req.current {
        Some(c) => ms
            .iter()
            .enumerate()
            .filter_map(|(i, m)| m.conditions.get("current").map(|&x| (i, (x - c).abs())))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
            .map_or(0, |(i, _)| i),
        None => 0,
    };
    let per = &fits[i];
    let fit = match &req.law {
        Some(l) => per
            .iter()
            .find(|f| &f.spec.label() == l)
            .ok_or_else(|| IdentifyError::UnknownLaw { name: l.clone() })?,
        None => per
            .iter()
            .filter(|f| !f.spec.kind.has_internal_state())
            .min_by(|a, b| a.scores.bic.total_cmp(&b.scores.bic))
            .ok_or_else(|| IdentifyError::NotSimulable {
                law: report.files[i].best.clone(),
                reason: "is the only kind fitted, and no fitted law can be simulated (paper, bingham, herschel-bulkley)",
            })?,
    };
    let mut fit = fit.clone();
    let mut source = ms[i].path.display().to_string();
    if let (Some(c), Some(spec)) = (req.current, field)
        && spec.law == fit.spec
    {
        // Field-dependent parameters at the chosen current, eq. (4), back in SI.
        for ff in &report.field {
            let nl = fit.theta.len();
            if let Some(j) = fit.estimates.iter().position(|e| e.name == ff.parameter) {
                let d = fit.spec.dims(&ff.parameter, &fit.theta);
                let k = data_factor(&d, &ms[i].units);
                let v = oham_model::field_dependent(c, ff.rate, ff.zero, ff.saturated) * k;
                if j < nl {
                    fit.theta[j] = v;
                } else {
                    let nonneg = fit.spec.linear()[j - nl].nonneg;
                    fit.lin[j - nl] = if nonneg { v.max(0.0) } else { v };
                }
            }
        }
        source = format!("eq. (4) at current {c} A ({} files)", ms.len());
    }
    emit_config(&fit, &req.options, &source)
}

/// The figures' directory paths: `dir/name`.
pub fn figure_paths(dir: &Path, figures: &[(String, String)]) -> Vec<PathBuf> {
    figures.iter().map(|(n, _)| dir.join(n)).collect()
}
