//! `identify`: `oham identify` as a function — a rig config (`[data]`, `[identify]`) or a
//! free-decay config (`[free_decay]`), from a file or a TOML string with a base directory;
//! the report as an object whose `to_dict()` is the CLI's JSON.

use crate::*;
use oham::identify::IdentifyError;
use oham::identify::report::Report;
use oham::identify::run::{IdentifyOptions, identify as run_identify, identify_text};
use std::path::PathBuf;

/// The report of :func:`identify`: per file the fits of every law (or the free-decay fit of
/// eq. (29)) with parameters, standard errors and scores, the best law by BIC, eq. (4)
/// across currents; ``to_dict()`` gives the CLI's JSON (``oham identify CONFIG --out``) key
/// for key and bit for bit.
#[pyclass(frozen, module = "oham")]
pub struct IdentifyReport {
    report: Report,
    /// The report as Markdown (what the CLI writes beside the JSON).
    #[pyo3(get)]
    markdown: String,
}

#[pymethods]
impl IdentifyReport {
    /// The files' entries (dicts with ``file``, ``conditions``, ``samples``, ``scored_from``,
    /// ``notes``, ``fits``, ``best``).
    #[getter]
    fn files(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python_json(py, &self.report.files)
    }
    /// The eq. (4) fits across currents (a list of dicts; empty if none was asked).
    #[getter]
    fn field(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python_json(py, &self.report.field)
    }
    /// What the standard errors assume.
    #[getter]
    fn assumption(&self) -> &str {
        &self.report.assumption
    }
    /// The best law by BIC of each file, in file order.
    #[getter]
    fn best(&self) -> Vec<String> {
        self.report.files.iter().map(|f| f.best.clone()).collect()
    }
    /// The whole report as the CLI's JSON (``json.loads`` of the same serialisation).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python_json(py, &self.report)
    }
    fn __repr__(&self) -> String {
        let files: Vec<String> = self
            .report
            .files
            .iter()
            .map(|f| format!("'{}': '{}'", f.file, f.best))
            .collect();
        format!("IdentifyReport(best={{{}}})", files.join(", "))
    }
}

fn identify_error(py: Python<'_>, e: IdentifyError) -> PyErr {
    let message = e.to_string();
    match e {
        IdentifyError::ConfigValue {
            field, value, rule, ..
        } => input_error(py, message, Some(field), Some(value), rule.to_string()),
        IdentifyError::ConfigSyntax { message: m, .. } => input_error(py, message, None, None, m),
        IdentifyError::NotForDecay { option } => input_error(
            py,
            message,
            Some(option.trim_start_matches('-').to_string()),
            None,
            "does not apply to a [free_decay] config".to_string(),
        ),
        e if e.is_input() => input_error(py, message, None, None, e.to_string()),
        _ => computation_error(py, message, None, None),
    }
}

/// Identify damper laws from measurements: ``oham identify`` as a function.
///
/// ``identify(path)`` reads the config file at ``path`` (globs relative to its directory);
/// ``identify(toml=TEXT, base_dir=DIR)`` takes the config as a TOML string whose globs are
/// relative to ``DIR`` (default: the current directory). The config is a rig config
/// (``[data]``, ``[identify]``: laws along the measured motion by variable projection) or a
/// free-decay config (``[free_decay]``: eq. (29)
/// ``x'' + 2c ∫0^t μ e^{−μ(t−τ)} x'(τ) dτ + x + α x³ + β sgn(x') + f0 = 0`` and
/// ``ω_n = √(k/m)`` fitted to a record ``x(t)``); see ``docs/identify.md``. ``laws`` replaces
/// the config's laws (as ``--law``: ``"bingham+memory"``, ``"all"``).
///
/// Returns an :class:`IdentifyReport`. Raises :class:`InputError` for bad input (a config
/// value — ``field`` is its dotted key — a data file's bad field, too few samples),
/// :class:`ComputationError` for a failed fit. The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (path=None, *, toml=None, base_dir=None, laws=None))]
pub fn identify(
    py: Python<'_>,
    path: Option<PathBuf>,
    toml: Option<String>,
    base_dir: Option<PathBuf>,
    laws: Option<String>,
) -> PyResult<IdentifyReport> {
    let bad = |m: &str, field: &str| {
        input_error(
            py,
            format!("{field}: {m}"),
            Some(field.to_string()),
            None,
            m.to_string(),
        )
    };
    let opts = IdentifyOptions {
        laws: match laws.as_deref() {
            Some(l) => Some(
                oham::identify::config::parse_law_option(l).map_err(|e| identify_error(py, e))?,
            ),
            None => None,
        },
        ..Default::default()
    };
    let job = match (path, toml) {
        (Some(p), None) => {
            if base_dir.is_some() {
                return Err(bad("base_dir goes with toml=, not with a path", "base_dir"));
            }
            Ok(p)
        }
        (None, Some(text)) => Err((
            base_dir
                .unwrap_or_else(|| PathBuf::from("."))
                .join("<toml>"),
            text,
        )),
        _ => return Err(bad("give a config path or toml=, exactly one", "path")),
    };
    let out = py.detach(|| {
        catch_unwind(AssertUnwindSafe(|| match &job {
            Ok(p) => run_identify(p, &opts),
            Err((p, text)) => identify_text(p, text, &opts),
        }))
    });
    match out {
        Ok(Ok(o)) => Ok(IdentifyReport {
            report: o.report,
            markdown: o.markdown,
        }),
        Ok(Err(e)) => Err(identify_error(py, e)),
        Err(_) => Err(computation_error(
            py,
            "internal error (a panic, please report it) in identify".to_string(),
            None,
            None,
        )),
    }
}
