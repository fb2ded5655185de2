//! `identify`: `oham identify` as a function — a rig config (`[data]`, `[identify]`) or a
//! free-decay config (`[free_decay]`), from a file or a TOML string with a base directory, or
//! rig records held in memory (`Measurement`s: `oham::identify::run::identify_arrays`); the
//! report as an object whose `to_dict()` is the CLI's JSON.

use crate::*;
use oham::identify::IdentifyError;
use oham::identify::config::{FieldSpec, parse_law_option};
use oham::identify::report::Report;
use oham::identify::run::{
    IdentifyOptions, identify as run_identify, identify_arrays, identify_text,
};
use oham::identify::{Arrays, LawSpec};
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

pub(crate) fn identify_error(py: Python<'_>, e: IdentifyError) -> PyErr {
    let message = e.to_string();
    let sample = |field: &str, value: f64, rule: &str, index: Option<usize>| {
        let err = input_error(
            py,
            message.clone(),
            Some(field.to_string()),
            Some(py_float(value)),
            rule.to_string(),
        );
        let _ = err.value(py).setattr("index", index);
        err
    };
    match e {
        IdentifyError::ConfigValue {
            field, value, rule, ..
        } => input_error(py, message, Some(field), Some(value), rule.to_string()),
        IdentifyError::ConfigSyntax { message: m, .. } => input_error(py, message, None, None, m),
        IdentifyError::NotForDecay { option } => input_error(
            py,
            message,
            // `--law` is the keyword `laws`.
            Some(match option {
                "--law" => "laws".to_string(),
                o => o.trim_start_matches('-').to_string(),
            }),
            None,
            "does not apply to a [free_decay] config".to_string(),
        ),
        IdentifyError::UnknownLaw { name } => input_error(
            py,
            message,
            Some("laws".into()),
            Some(name),
            "not a known law".into(),
        ),
        IdentifyError::ArrayNotFinite {
            array,
            index,
            value,
            ..
        } => sample(array, value, "must be finite", Some(index)),
        IdentifyError::ArrayTimeNotIncreasing { index, value, .. } => {
            sample("t", value, "must increase strictly", Some(index))
        }
        IdentifyError::ArrayLength { array, len, .. } => {
            sample(array, len as f64, "must have as many samples as t", None)
        }
        IdentifyError::ArraySetting {
            field, value, rule, ..
        } => sample(&field, value, rule, None),
        IdentifyError::TooFewCycles { cycles, .. } => sample(
            "t",
            cycles,
            "at least one excitation cycle must be scored",
            None,
        ),
        IdentifyError::TooFewSamples { samples, .. } => sample(
            "t",
            samples as f64,
            "at least 20 scored samples per fitted parameter",
            None,
        ),
        IdentifyError::NoFrequency { .. } => input_error(
            py,
            message,
            Some("frequency".into()),
            None,
            "give the excitation frequency: x has no full cycle to estimate it from".into(),
        ),
        e if e.is_input() => input_error(py, message, None, None, e.to_string()),
        _ => computation_error(py, message, None, None),
    }
}

/// `laws=`: a name as `--law` takes it (`"bingham+memory"`, `"all"`) or a list of them.
fn law_list(py: Python<'_>, laws: &Bound<'_, PyAny>) -> PyResult<Vec<LawSpec>> {
    let names: Vec<String> = match laws.extract::<String>() {
        Ok(one) => vec![one],
        Err(_) => laws.extract()?,
    };
    let mut out = Vec::new();
    for n in &names {
        let specs = parse_law_option(n).map_err(|e| identify_error(py, e))?;
        out.extend(specs);
    }
    if out.is_empty() {
        return Err(input_error(
            py,
            "laws = []: name at least one law".into(),
            Some("laws".into()),
            Some("[]".into()),
            "name at least one law".into(),
        ));
    }
    Ok(out)
}

/// `field=`: `{"law": NAME, "parameters": [...]}`, as the config's `[identify] field`.
fn field_spec(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<FieldSpec> {
    let bad = |field: &str, value: String, rule: &str| {
        invalid_setting(py, field, &value.clone(), value, rule)
    };
    for k in d.keys() {
        let k: String = k.extract()?;
        if k != "law" && k != "parameters" {
            return Err(bad("field", k, "unknown key (law, parameters)"));
        }
    }
    let law: String = match d.get_item("law")? {
        Some(l) => l.extract()?,
        None => return Err(bad("field.law", "None".into(), "is required")),
    };
    let parameters: Vec<String> = match d.get_item("parameters")? {
        Some(p) => p.extract()?,
        None => return Err(bad("field.parameters", "None".into(), "is required")),
    };
    let spec = match parse_law_option(&law).as_deref() {
        Ok([one]) => *one,
        Ok(_) => return Err(bad("field.law", law, "one law, not \"all\"")),
        Err(_) => return Err(bad("field.law", law, "not a known law")),
    };
    FieldSpec::new(spec, parameters).map_err(|e| match e {
        IdentifyError::UnknownParameter { name, .. } => {
            bad("field.parameters", name, FieldSpec::UNKNOWN_PARAMETER)
        }
        other => bad("field.parameters", other.to_string(), "is not valid"),
    })
}

/// identify(path=None, *, toml=None, base_dir=None, laws=None, measurements=None, field=None)
///
/// Identify damper laws from measurements: ``oham identify`` as a function.
///
/// ``identify(path)`` reads the config file at ``path`` (globs relative to its directory);
/// ``identify(toml=TEXT, base_dir=DIR)`` takes the config as a TOML string whose globs are
/// relative to ``DIR`` (default: the current directory). The config is a rig config
/// (``[data]``, ``[identify]``: laws along the measured motion by variable projection) or a
/// free-decay config (``[free_decay]``: eq. (29)
/// ``x'' + 2c ∫0^t μ e^{−μ(t−τ)} x'(τ) dτ + x + α x³ + β sgn(x') + f0 = 0`` and
/// ``ω_n = √(k/m)`` fitted to a record ``x(t)``); see ``docs/identify.md``. ``laws`` replaces
/// the config's laws (a name as ``--law`` takes it, ``"bingham+memory"``, ``"all"``, or a
/// list of names).
///
/// ``identify(measurements=[Measurement(t, x, F, ...), ...], laws=..., field=...)`` does the
/// same on records held in memory (:class:`Measurement`): each law's force ``F(t)`` along the
/// measured motion ``x(t), v(t)`` is fitted to the measured force by variable projection
/// (the linear parameters by bounded least squares for given nonlinear ones), the best law by
/// BIC ``= N ln(SSR/N) + k ln N``; ``laws`` defaults to every law; ``field={"law": NAME,
/// "parameters": [...]}`` fits eq. (4),
/// ``Y(B) = Y∞ + (Y0 − Y∞)(2e^{−Bα} − e^{−2Bα})``, across the records' currents (or fields).
/// Arrays holding a file's columns give that file's report numbers bit for bit.
///
/// Returns an :class:`IdentifyReport`. Raises :class:`InputError` for bad input (a config
/// value — ``field`` is its dotted key — a data file's bad field, a bad array — ``field`` the
/// array, ``index`` the sample —, too few samples), :class:`ComputationError` for a failed
/// fit. The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (path=None, *, toml=None, base_dir=None, laws=None, measurements=None, field=None))]
pub fn identify(
    py: Python<'_>,
    path: Option<PathBuf>,
    toml: Option<String>,
    base_dir: Option<PathBuf>,
    laws: Option<&Bound<'_, PyAny>>,
    measurements: Option<Vec<PyRef<'_, Measurement>>>,
    field: Option<&Bound<'_, PyDict>>,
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
    let laws = laws.map(|l| law_list(py, l)).transpose()?;
    enum Job {
        File(PathBuf),
        Text(PathBuf, String),
        Arrays(Vec<Arrays>, Option<FieldSpec>),
    }
    let job = match (path, toml, measurements) {
        (Some(p), None, None) => {
            if base_dir.is_some() {
                return Err(bad("base_dir goes with toml=, not with a path", "base_dir"));
            }
            Job::File(p)
        }
        (None, Some(text), None) => Job::Text(
            base_dir
                .unwrap_or_else(|| PathBuf::from("."))
                .join("<toml>"),
            text,
        ),
        (None, None, Some(ms)) => {
            if base_dir.is_some() {
                return Err(bad("base_dir goes with toml=", "base_dir"));
            }
            if ms.is_empty() {
                return Err(bad("give at least one Measurement", "measurements"));
            }
            let arrays = ms
                .iter()
                .enumerate()
                .map(|(i, m)| m.named(format!("measurement {}", i + 1)))
                .collect();
            Job::Arrays(arrays, field.map(|f| field_spec(py, f)).transpose()?)
        }
        _ => {
            return Err(bad(
                "give a config path, toml= or measurements=, exactly one",
                "path",
            ));
        }
    };
    if field.is_some() && !matches!(job, Job::Arrays(..)) {
        return Err(bad(
            "goes with measurements= (a config has its own [identify] field)",
            "field",
        ));
    }
    let opts = IdentifyOptions {
        laws,
        ..Default::default()
    };
    let out = py.detach(|| {
        catch_unwind(AssertUnwindSafe(|| match &job {
            Job::File(p) => run_identify(p, &opts),
            Job::Text(p, text) => identify_text(p, text, &opts),
            Job::Arrays(arrays, field) => identify_arrays(
                arrays,
                opts.laws.as_deref().unwrap_or_default(),
                field.as_ref(),
                &opts,
            ),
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
