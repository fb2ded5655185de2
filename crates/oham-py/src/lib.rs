//! `import oham`: the OHAM damper library from Python.
//!
//! The compiled part of the Python package `oham` (`oham._oham`; `python/oham/__init__.py`
//! re-exports it). Everything here is a thin boundary over the `oham` crate's library API:
//!
//! - a [`Model`] is a validated case of eq. (29)–(30) together with the configuration document
//!   it came from (keyword arguments, a dimensional damper of eq. (10)–(11), or a TOML file);
//! - [`simulate`] and [`fit`] build the crate's `Config` from that document through
//!   `oham::config::Config::from_toml` (the crate's one validation), call `oham::run::simulate`
//!   and `oham::run::fit_with_solution` with the GIL released, and hand back NumPy arrays;
//! - `to_dict()` serialises the crate's own result types (`oham::run::Simulation`,
//!   `oham::run::FitReport`) to JSON and `json.loads` it: the same keys as the CLI's JSON;
//! - `Fit.to_latex()` / `to_mathematica()` go through `oham::export::export` on that JSON.
//!
//! Errors: `oham::Error::is_input` ones become `oham.InputError` (a `ValueError`, with
//! `field`, `value`, `rule`), the others `oham.ComputationError` (a `RuntimeError`, with
//! `t_reached` and `partial`). A panic inside a computation is caught at the boundary and
//! becomes a `ComputationError`; none crosses into Python.

use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use oham::config::{CaseValues, Config};
use oham::model::Case;
use oham::optim::PiecewiseSolution;
use oham::run::{self, FitReport, Method};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use std::ops::ControlFlow;
use std::panic::{AssertUnwindSafe, catch_unwind};

create_exception!(
    oham,
    InputError,
    PyValueError,
    "Bad input: a value that breaks its rule, an unknown key, an unreadable file.\n\n\
     Attributes: ``field`` (the keyword argument, or the dotted key of a TOML file, e.g. \
     ``\"mu\"`` or ``\"model.mu\"``), ``value`` (as written back, a string, or None) and \
     ``rule`` (the rule it breaks)."
);
create_exception!(
    oham,
    ComputationError,
    PyRuntimeError,
    "A computation that failed (a fit that missed its tolerance or used up its budget, a \
     reference solver that failed).\n\n\
     Attributes: ``t_reached`` (how far the computation got, or None if unknown) and \
     ``partial`` (the :class:`Fit` up to ``t_reached`` when a fit stopped early with at least \
     one piece, otherwise None)."
);

// ---------------------------------------------------------------------------------------------
// Errors and the computation boundary.

/// How a configuration document was made: field names of errors are shown as the keyword
/// arguments (`mu`) for documents built from keywords, as dotted keys (`model.mu`) for files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Naming {
    Keywords,
    File,
}

/// The keyword argument an error's dotted key or CLI flag stands for (`model.mu` → `mu`,
/// `fit.ansatz.degree` → `ansatz.degree`, `--dt` → `dt`).
/// A list of keys (`fit.refine, fit.breakpoints`) maps key by key.
fn keyword_name(field: &str) -> String {
    field
        .split(", ")
        .map(|f| {
            ["model.", "dimensional.", "time.", "fit.", "--"]
                .iter()
                .find_map(|p| f.strip_prefix(p))
                .unwrap_or(f)
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn input_error(
    py: Python<'_>,
    message: String,
    field: Option<String>,
    value: Option<String>,
    rule: String,
) -> PyErr {
    let err = InputError::new_err(message);
    let v = err.value(py);
    // Setting attributes on a fresh exception instance cannot fail.
    let _ = v.setattr("field", field);
    let _ = v.setattr("value", value);
    let _ = v.setattr("rule", rule);
    err
}

fn computation_error(
    py: Python<'_>,
    message: String,
    t_reached: Option<f64>,
    partial: Option<Py<PyAny>>,
) -> PyErr {
    let err = ComputationError::new_err(message);
    let v = err.value(py);
    let _ = v.setattr("t_reached", t_reached);
    let _ = v.setattr("partial", partial);
    err
}

/// How far a failed optimisation got, where its error says.
fn t_reached_of(e: &oham::Error) -> Option<f64> {
    use oham::optim::OptimError as O;
    match e {
        oham::Error::Optim(O::BudgetExhausted { t_reached, .. })
        | oham::Error::Optim(O::Cancelled { t_reached }) => Some(*t_reached),
        oham::Error::Optim(O::ToleranceNotMet { t_a, .. }) => Some(*t_a),
        _ => None,
    }
}

fn to_py_err(py: Python<'_>, e: oham::Error, naming: Naming) -> PyErr {
    let name = |f: &str| match naming {
        Naming::Keywords => keyword_name(f),
        Naming::File => f.to_string(),
    };
    match e {
        oham::Error::Invalid { field, value, rule } => {
            let field = name(&field);
            input_error(
                py,
                format!("{field} = {value}: {rule}"),
                Some(field),
                Some(value),
                rule,
            )
        }
        oham::Error::Parse { path, message } => {
            let field = name(&path);
            input_error(
                py,
                format!("{field}: {message}"),
                Some(field),
                None,
                message,
            )
        }
        oham::Error::Read { path, message } => input_error(
            py,
            format!("{path}: cannot read: {message}"),
            Some(path),
            None,
            message,
        ),
        other => {
            let t = t_reached_of(&other);
            computation_error(py, other.to_string(), t, None)
        }
    }
}

/// Run `f` with the GIL released; a panic becomes a `ComputationError` (none crosses into
/// Python).
fn compute<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, oham::Error> + Send,
) -> PyResult<Result<T, oham::Error>> {
    match py.detach(|| catch_unwind(AssertUnwindSafe(f))) {
        Ok(r) => Ok(r),
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(computation_error(
                py,
                format!("internal error (a panic, please report it): {what}"),
                None,
                None,
            ))
        }
    }
}

/// `json.loads(serde_json::to_string(value))`: the CLI's JSON as Python objects.
fn to_python_json<T: serde::Serialize>(py: Python<'_>, value: &T) -> PyResult<Py<PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| computation_error(py, format!("serialising: {e}"), None, None))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

fn array(py: Python<'_>, v: &[f64]) -> Py<PyArray1<f64>> {
    PyArray1::from_slice(py, v).unbind()
}

/// A `repr` of a float as Python writes it (`0.1`, `1e-09`, `inf`).
fn py_float(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        let s = format!("{x:?}");
        // Rust writes 1e-9, Python 1e-09.
        match s.split_once('e') {
            Some((m, e)) => {
                let (sign, digits) = e.strip_prefix('-').map_or(("+", e), |d| ("-", d));
                format!("{m}e{sign}{digits:0>2}")
            }
            None => s,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Python values to TOML values (fit settings).

fn toml_value(py: Python<'_>, obj: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    use pyo3::types::{PyBool, PyFloat, PyInt, PyString};
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        // `rates` are reals: 1 means 1.0.
        return Ok(if key == "rates" {
            toml::Value::Float(obj.extract()?)
        } else {
            toml::Value::Integer(obj.extract()?)
        });
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(obj.extract()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let k: String = k.extract()?;
            let v = toml_value(py, &v, &k)?;
            t.insert(k, v);
        }
        return Ok(toml::Value::Table(t));
    }
    if obj.hasattr("tolist")? && !obj.is_instance_of::<PyString>() {
        // NumPy arrays and scalars.
        return toml_value(py, &obj.call_method0("tolist")?, key);
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for item in obj.try_iter()? {
            a.push(toml_value(py, &item?, key)?);
        }
        return Ok(toml::Value::Array(a));
    }
    let shown = obj.repr()?.to_string();
    Err(input_error(
        py,
        format!("{key} = {shown}: must be a number, a string, a list or a dict"),
        Some(key.to_string()),
        Some(shown),
        "must be a number, a string, a list or a dict".to_string(),
    ))
}

// ---------------------------------------------------------------------------------------------
// Model.

/// A damper: a validated case of eq. (29)–(30),
///
/// .. math::
///
///    x'' + 2c\int_0^t \mu e^{-\mu(t-\tau)} x'(\tau)\,d\tau + x + \alpha x^3
///    + \beta\,\mathrm{sgn}(x') + f_0 = 0, \qquad x(0) = A,\; x'(0) = v_0,
///
/// with ``law="paper"`` (the default). ``law="bingham"`` adds a viscous term ``c0 x'``
/// (eq. (2), ``c0`` required); ``law="herschel-bulkley"`` uses the friction
/// ``φ(x') = β + k|x'|^{1/m}`` (eq. (3), ``consistency`` = k and ``flow_index`` = m required,
/// ``c0`` optional); ``added_mass`` (Li's fluid mass ``m_a ≥ 0``, eq. (7)) goes with any law.
///
/// Rules: every parameter finite; ``mu > 0``, ``c ≥ 0``, ``beta ≥ 0``, ``c0 ≥ 0``,
/// ``consistency ≥ 0``, ``flow_index > 0``, ``added_mass ≥ 0``; a law's own keys only with that
/// law. A value that breaks a rule raises :class:`InputError` naming the keyword.
///
/// Also :meth:`Model.from_toml` (the CLI's configuration file) and
/// :meth:`Model.from_dimensional` (eq. (10)–(11), scaled by the corrected eq. (28)).
#[pyclass(frozen, module = "oham")]
pub struct Model {
    /// The validated case.
    case: Case,
    /// The configuration document the case came from, without `[fit]` and `[time]` unless a
    /// file gave them.
    doc: toml::Table,
    /// Where the document came from (`<keywords>`, `<dimensional>`, a path).
    origin: String,
    naming: Naming,
}

impl Model {
    /// The crate's `Config` for this model, `[time].t_end` and `[fit]` replaced where given.
    fn config(
        &self,
        py: Python<'_>,
        t_end: Option<f64>,
        fit: Option<toml::Table>,
    ) -> PyResult<Config> {
        let mut doc = self.doc.clone();
        match t_end {
            Some(t) => {
                let mut time = toml::Table::new();
                time.insert("t_end".into(), toml::Value::Float(t));
                doc.insert("time".into(), toml::Value::Table(time));
            }
            None if !doc.contains_key("time") => {
                return Err(input_error(
                    py,
                    "t_end = None: is required (the model has no [time] table)".into(),
                    Some("t_end".into()),
                    None,
                    "is required (the model has no [time] table)".into(),
                ));
            }
            None => {}
        }
        if let Some(f) = fit {
            doc.insert("fit".into(), toml::Value::Table(f));
        }
        let text = toml::to_string(&doc)
            .map_err(|e| computation_error(py, format!("configuration: {e}"), None, None))?;
        Config::from_toml(&text, &self.origin).map_err(|e| to_py_err(py, e, self.naming))
    }

    fn values(&self) -> CaseValues {
        CaseValues::from(&self.case)
    }

    fn from_doc(py: Python<'_>, doc: toml::Table, origin: &str, naming: Naming) -> PyResult<Self> {
        // Validate through the crate's one entry point (with a placeholder interval when the
        // document has none; the model keeps no `[time]` then).
        let mut probe = doc.clone();
        if !probe.contains_key("time") {
            let mut time = toml::Table::new();
            time.insert("t_end".into(), toml::Value::Float(1.0));
            probe.insert("time".into(), toml::Value::Table(time));
        }
        let text = toml::to_string(&probe)
            .map_err(|e| computation_error(py, format!("configuration: {e}"), None, None))?;
        let cfg = Config::from_toml(&text, origin).map_err(|e| to_py_err(py, e, naming))?;
        Ok(Model {
            case: cfg.case,
            doc,
            origin: origin.to_string(),
            naming,
        })
    }
}

#[pymethods]
impl Model {
    #[new]
    #[pyo3(signature = (*, c, mu, alpha, beta, f0, A, v0, law = "paper", c0 = None,
        consistency = None, flow_index = None, added_mass = None))]
    #[allow(non_snake_case)]
    fn new(
        py: Python<'_>,
        c: f64,
        mu: f64,
        alpha: f64,
        beta: f64,
        f0: f64,
        A: f64,
        v0: f64,
        law: &str,
        c0: Option<f64>,
        consistency: Option<f64>,
        flow_index: Option<f64>,
        added_mass: Option<f64>,
    ) -> PyResult<Self> {
        let values = CaseValues {
            c,
            mu,
            alpha,
            beta,
            f0,
            a: A,
            v0,
            law: Some(law.to_string()),
            c0,
            consistency,
            flow_index,
            added_mass,
        };
        let case = values
            .to_case("model")
            .map_err(|e| to_py_err(py, e, Naming::Keywords))?;
        let mut doc = toml::Table::new();
        let table = toml::Value::try_from(&values)
            .map_err(|e| computation_error(py, format!("configuration: {e}"), None, None))?;
        doc.insert("model".into(), table);
        Ok(Model {
            case,
            doc,
            origin: "<keywords>".into(),
            naming: Naming::Keywords,
        })
    }

    /// Model.from_toml(path)
    ///
    /// The model of a TOML configuration file (the CLI's: ``[model]`` or ``[dimensional]``,
    /// optionally ``[field]``, ``[time]`` and ``[fit]``). Its ``t_end`` and ``[fit]`` table are
    /// the defaults of :func:`simulate` and :func:`fit`. Errors name the dotted key
    /// (``model.mu``).
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let origin = path.display().to_string();
        let cfg = Config::load(&path).map_err(|e| to_py_err(py, e, Naming::File))?;
        let text = std::fs::read_to_string(&path).map_err(|e| {
            to_py_err(
                py,
                oham::Error::Read {
                    path: origin.clone(),
                    message: e.to_string(),
                },
                Naming::File,
            )
        })?;
        let doc: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            to_py_err(
                py,
                oham::Error::Parse {
                    path: origin.clone(),
                    message: e.to_string(),
                },
                Naming::File,
            )
        })?;
        Ok(Model {
            case: cfg.case,
            doc,
            origin,
            naming: Naming::File,
        })
    }

    /// Model.from_dimensional(*, m, c_bar, mu_bar, k, alpha, beta, f0, A, v0_bar)
    ///
    /// The dimensional damper of eq. (10)–(11),
    ///
    /// .. math::
    ///
    ///    m\ddot x + \bar c\int_0^{\bar t}\bar\mu e^{-\bar\mu(\bar t-\bar\tau)}\dot x\,d\bar\tau
    ///    + kx + \alpha k x^3 + k\beta\,\mathrm{sgn}(\dot x) + kf_0 = 0,
    ///    \quad x(0) = A,\; \dot x(0) = \bar v_0,
    ///
    /// scaled by the corrected eq. (28): ``t = t̄ √(k/m)``, ``c = c̄/(2√(km))``,
    /// ``μ = μ̄ √(m/k)``, ``v0 = v̄0 / √(k/m)``. Rules: ``m, k, mu_bar > 0``, ``c_bar ≥ 0``,
    /// ``beta ≥ 0``, every value finite.
    #[staticmethod]
    #[pyo3(signature = (*, m, c_bar, mu_bar, k, alpha, beta, f0, A, v0_bar))]
    #[allow(non_snake_case)]
    fn from_dimensional(
        py: Python<'_>,
        m: f64,
        c_bar: f64,
        mu_bar: f64,
        k: f64,
        alpha: f64,
        beta: f64,
        f0: f64,
        A: f64,
        v0_bar: f64,
    ) -> PyResult<Self> {
        let mut t = toml::Table::new();
        for (key, v) in [
            ("m", m),
            ("c_bar", c_bar),
            ("mu_bar", mu_bar),
            ("k", k),
            ("alpha", alpha),
            ("beta", beta),
            ("f0", f0),
            ("A", A),
            ("v0_bar", v0_bar),
        ] {
            t.insert(key.into(), toml::Value::Float(v));
        }
        let mut doc = toml::Table::new();
        doc.insert("dimensional".into(), toml::Value::Table(t));
        Model::from_doc(py, doc, "<dimensional>", Naming::Keywords)
    }

    /// Memory coupling ``c``.
    #[getter]
    fn c(&self) -> f64 {
        self.case.params().c()
    }
    /// Memory rate ``μ``.
    #[getter]
    fn mu(&self) -> f64 {
        self.case.params().mu()
    }
    /// Cubic stiffness ``α``.
    #[getter]
    fn alpha(&self) -> f64 {
        self.case.params().alpha()
    }
    /// Yield force ``β``.
    #[getter]
    fn beta(&self) -> f64 {
        self.case.params().beta()
    }
    /// Offset ``f0``.
    #[getter]
    fn f0(&self) -> f64 {
        self.case.params().f0()
    }
    /// Initial displacement ``A``.
    #[getter]
    #[allow(non_snake_case)]
    fn A(&self) -> f64 {
        self.case.a()
    }
    /// Initial velocity ``v0``.
    #[getter]
    fn v0(&self) -> f64 {
        self.case.v0()
    }
    /// The damper law: ``"paper"``, ``"bingham"`` or ``"herschel-bulkley"``.
    #[getter]
    fn law(&self) -> String {
        self.values().law.unwrap_or_else(|| "paper".into())
    }
    /// Viscous coefficient ``c0`` (None if the law has none).
    #[getter]
    fn c0(&self) -> Option<f64> {
        self.values().c0
    }
    /// Herschel–Bulkley consistency ``k`` (None if the law has none).
    #[getter]
    fn consistency(&self) -> Option<f64> {
        self.values().consistency
    }
    /// Herschel–Bulkley flow index ``m`` (None if the law has none).
    #[getter]
    fn flow_index(&self) -> Option<f64> {
        self.values().flow_index
    }
    /// Li's added fluid mass ``m_a`` (None if none).
    #[getter]
    fn added_mass(&self) -> Option<f64> {
        self.values().added_mass
    }
    /// The ``t_end`` of the model's file (None for a model made from keywords).
    #[getter]
    fn t_end(&self) -> Option<f64> {
        self.doc
            .get("time")
            .and_then(|t| t.get("t_end"))
            .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
    }

    /// The dimensionless case as a dict, with the keys of the CLI's JSON (a fit report's
    /// ``model`` without ``t_end``).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python_json(py, &self.values())
    }

    fn __repr__(&self) -> String {
        let v = self.values();
        let mut s = format!(
            "Model(c={}, mu={}, alpha={}, beta={}, f0={}, A={}, v0={}, law='{}'",
            py_float(v.c),
            py_float(v.mu),
            py_float(v.alpha),
            py_float(v.beta),
            py_float(v.f0),
            py_float(v.a),
            py_float(v.v0),
            v.law.as_deref().unwrap_or("paper"),
        );
        for (k, x) in [
            ("c0", v.c0),
            ("consistency", v.consistency),
            ("flow_index", v.flow_index),
            ("added_mass", v.added_mass),
        ] {
            if let Some(x) = x {
                s += &format!(", {k}={}", py_float(x));
            }
        }
        s + ")"
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<Model>()
            .is_ok_and(|o| o.get().case == self.case)
    }
}

// ---------------------------------------------------------------------------------------------
// Events.

/// An event of the motion: a velocity reversal, the start of sticking, the start of slipping.
#[pyclass(frozen, module = "oham")]
pub struct Event {
    /// Time.
    #[pyo3(get)]
    t: f64,
    /// ``"reversal"``, ``"stick"`` or ``"slip"``.
    #[pyo3(get)]
    kind: &'static str,
    /// Displacement there.
    #[pyo3(get)]
    x: f64,
}

#[pymethods]
impl Event {
    fn __repr__(&self) -> String {
        format!(
            "Event(t={}, kind='{}', x={})",
            py_float(self.t),
            self.kind,
            py_float(self.x)
        )
    }
    /// The event as a dict (the CLI's JSON keys).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("t", self.t)?;
        d.set_item("kind", self.kind)?;
        d.set_item("x", self.x)?;
        Ok(d)
    }
}

fn events(py: Python<'_>, list: &[run::EventOut]) -> PyResult<Py<PyList>> {
    let items = list
        .iter()
        .map(|e| {
            Py::new(
                py,
                Event {
                    t: e.t,
                    kind: e.kind,
                    x: e.x,
                },
            )
        })
        .collect::<PyResult<Vec<_>>>()?;
    Ok(PyList::new(py, items)?.unbind())
}

// ---------------------------------------------------------------------------------------------
// simulate.

/// The numerical reference solution sampled on a grid: what :func:`simulate` returns.
///
/// ``t`` (``0, dt, 2dt, …`` and ``t_end``), ``x``, ``v`` and the memory
/// ``y = ∫0^t μ e^{−μ(t−τ)} x'(τ) dτ`` of eq. (29) are NumPy arrays; ``events`` the reversals,
/// sticks and slips after the start; ``stats`` the solver's work.
#[pyclass(frozen, module = "oham")]
pub struct Simulation {
    /// Sample times.
    #[pyo3(get)]
    t: Py<PyArray1<f64>>,
    /// Displacement.
    #[pyo3(get)]
    x: Py<PyArray1<f64>>,
    /// Velocity.
    #[pyo3(get)]
    v: Py<PyArray1<f64>>,
    /// Memory ``y``.
    #[pyo3(get)]
    y: Py<PyArray1<f64>>,
    /// Events after the start.
    #[pyo3(get)]
    events: Py<PyList>,
    inner: run::Simulation,
}

#[pymethods]
impl Simulation {
    /// Solver work: ``method``, ``tolerance_or_step``, ``accepted_steps``, ``rejected_steps``,
    /// ``rhs_evals``.
    #[getter]
    fn stats(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python_json(py, &self.inner.stats)
    }
    /// The result as a dict with the keys of ``oham simulate --format json``.
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python_json(py, &self.inner)
    }
    /// The samples as CSV with header ``t,x,v,y`` (``oham simulate``'s default output).
    fn to_csv(&self) -> String {
        self.inner.to_csv()
    }
    fn __repr__(&self) -> String {
        let n = self.inner.t.len();
        format!(
            "Simulation(t=array(<{n} points on [0, {}]>), x=…, v=…, y=…, events=<{} events>, \
             method='{}')",
            py_float(self.inner.t[n - 1]),
            self.inner.events.len(),
            self.inner.stats.method
        )
    }
}

/// simulate(model, t_end=None, *, dt=0.25, method="dop853", rtol=1e-10, h=1e-3)
///
/// The numerical reference solution of eq. (29)–(30) on ``[0, t_end]``, sampled every ``dt``
/// (``t_end`` included), with exact Filippov stick–slip: while ``x' = 0`` and
/// ``|x + αx³ + f0 + 2c y| ≤ β`` the damper sticks, and slips when the force leaves the band.
///
/// ``method="dop853"``: adaptive Dormand–Prince 8(5,3) with ``rtol = atol = rtol`` and event
/// location on the dense output; ``method="rk4"``: switch-aware classical RK4 with step ``h``.
/// ``t_end`` defaults to the model file's ``[time] t_end``. The GIL is released while it runs.
///
/// Returns a :class:`Simulation`. Raises :class:`InputError` for a bad ``t_end``, ``dt``,
/// ``method``, ``rtol`` or ``h``; :class:`ComputationError` if the solver fails.
#[pyfunction]
#[pyo3(signature = (model, t_end = None, *, dt = 0.25, method = "dop853", rtol = 1e-10, h = 1e-3))]
fn simulate(
    py: Python<'_>,
    model: &Model,
    t_end: Option<f64>,
    dt: f64,
    method: &str,
    rtol: f64,
    h: f64,
) -> PyResult<Simulation> {
    let m = match method {
        "dop853" => Method::Dop853 { rtol },
        "rk4" => Method::Rk4 { h },
        other => {
            return Err(input_error(
                py,
                format!("method = {other:?}: must be \"dop853\" or \"rk4\""),
                Some("method".into()),
                Some(format!("{other:?}")),
                "must be \"dop853\" or \"rk4\"".into(),
            ));
        }
    };
    let cfg = model.config(py, t_end, None)?;
    let sim: run::Simulation = compute(py, || run::simulate(&cfg, m, dt))?
        .map_err(|e| to_py_err(py, e, Naming::Keywords))?;
    Ok(Simulation {
        t: array(py, &sim.t),
        x: array(py, &sim.x),
        v: array(py, &sim.v),
        y: array(py, &sim.y),
        events: events(py, &sim.events)?,
        inner: sim,
    })
}

// ---------------------------------------------------------------------------------------------
// fit.

/// One piece of a fit: an ansatz segment (closed form with fitted convergence-control
/// parameters) or a stuck piece (``x = x_s`` while the damper sticks).
#[pyclass(frozen, module = "oham")]
pub struct Piece {
    inner: run::SegmentOut,
}

#[pymethods]
impl Piece {
    /// ``(t_a, t_b)``.
    #[getter]
    fn interval(&self) -> (f64, f64) {
        self.inner.interval
    }
    /// ``"ansatz"`` or ``"stuck"``.
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind
    }
    /// The fitted parameters by name, in the ansatz's order (a stuck piece: ``x_s``).
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in &self.inner.params {
            d.set_item(k, v)?;
        }
        Ok(d)
    }
    /// ``J = ∫ R² dt`` on the piece, ``R`` the residual of eq. (29) (0 on a stuck piece).
    #[getter]
    #[allow(non_snake_case)]
    fn J(&self) -> f64 {
        self.inner.j
    }
    /// Whether the criterion was solved (least squares: the local fit converged); a stuck
    /// piece is exact: True.
    #[getter]
    fn solved(&self) -> bool {
        self.inner.solved
    }
    /// Max ``|x̄ − x_ref|`` on 21 equally spaced points of the piece.
    #[getter]
    fn max_error(&self) -> f64 {
        self.inner.max_abs_error
    }
    /// The piece's initial state ``(x, x')``.
    #[getter]
    fn start(&self) -> (f64, f64) {
        (self.inner.start[0], self.inner.start[1])
    }
    /// The winning start's termination (None for a stuck piece).
    #[getter]
    fn termination(&self) -> Option<String> {
        self.inner.termination.clone()
    }
    /// The criterion's own residual ``‖r‖²`` (None for a stuck piece).
    #[getter]
    fn criterion_cost(&self) -> Option<f64> {
        self.inner.criterion_cost
    }
    /// The piece as a dict (the keys of a fit report's ``segments[i]``).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python_json(py, &self.inner)
    }
    fn __repr__(&self) -> String {
        let (a, b) = self.inner.interval;
        format!(
            "Piece(interval=({}, {}), kind='{}', J={}, solved={}, max_error={}, parameters=<{}>)",
            py_float(a),
            py_float(b),
            self.inner.kind,
            py_float(self.inner.j),
            if self.inner.solved { "True" } else { "False" },
            py_float(self.inner.max_abs_error),
            self.inner.params.len()
        )
    }
}

/// The OHAM approximation ``x̄(t)`` of eq. (29)–(30), piece by piece through stick and slip,
/// compared with the reference: what :func:`fit` returns.
///
/// On each ansatz piece ``[t_a, t_b]`` the convergence-control parameters minimise
/// ``J = ∫_{t_a}^{t_b} R(t)² dt``, ``R`` the residual of the original equation (29); the
/// reference (DOP853 at ``rtol = atol = 1e-12``) only *measures* the error.
///
/// Attributes (NumPy arrays where marked): ``t`` (array, 2001 equally spaced points of
/// ``[0, t_reached]``), ``x`` (array, ``x̄`` there), ``reference`` (array, the reference there),
/// ``max_error`` (``max |x̄ − x_ref|`` on ``t``), ``estimate`` (the reference-free estimate of
/// that maximum: the defect propagated by the linearised equation), ``J`` (total),
/// ``pieces``, ``events``, ``reference_events``, ``complete``, ``error``, ``t_reached``,
/// ``fits``, ``settings``, ``model``. :meth:`to_dict` gives the CLI's JSON keys (``grid``,
/// ``reference_x``, ``max_abs_error``, ``estimated_max_abs_error``, ``segments``, …).
#[pyclass(frozen, module = "oham")]
pub struct Fit {
    report: FitReport,
    solution: PiecewiseSolution,
    /// The model fitted.
    #[pyo3(get)]
    model: Py<Model>,
    /// 2001 equally spaced points of ``[0, t_reached]``.
    #[pyo3(get)]
    t: Py<PyArray1<f64>>,
    /// ``x̄`` on ``t``.
    #[pyo3(get)]
    x: Py<PyArray1<f64>>,
    /// The reference on ``t``.
    #[pyo3(get)]
    reference: Py<PyArray1<f64>>,
    /// The pieces in order.
    #[pyo3(get)]
    pieces: Py<PyList>,
    /// The approximation's events after the start.
    #[pyo3(get)]
    events: Py<PyList>,
    /// The reference's events after the start, up to ``t_reached``.
    #[pyo3(get)]
    reference_events: Py<PyList>,
}

#[pymethods]
impl Fit {
    /// Did the fit cover ``[0, t_end]``? (A :class:`Fit` that did not is only ever seen as a
    /// :class:`ComputationError`'s ``partial``.)
    #[getter]
    fn complete(&self) -> bool {
        self.report.complete
    }
    /// Why the fit stopped early (None if complete).
    #[getter]
    fn error(&self) -> Option<String> {
        self.report.error.clone()
    }
    /// How far the approximation reaches.
    #[getter]
    fn t_reached(&self) -> f64 {
        self.report.t_reached
    }
    /// ``max |x̄ − x_ref|`` on ``t``.
    #[getter]
    fn max_error(&self) -> f64 {
        self.report.max_abs_error
    }
    /// The reference-free estimate of ``max_error`` (the defect ``R`` propagated by the
    /// equation linearised along ``x̄``; it overstates the error through stick and slip).
    #[getter]
    fn estimate(&self) -> f64 {
        self.report.estimated_max_abs_error
    }
    /// Total ``J = ∫ R²`` over the pieces.
    #[getter]
    #[allow(non_snake_case)]
    fn J(&self) -> f64 {
        self.report.j
    }
    /// Multistart fits run.
    #[getter]
    fn fits(&self) -> usize {
        self.report.fits
    }
    /// The settings the fit ran with (the report's ``settings``).
    #[getter]
    fn settings(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python_json(py, &self.report.settings)
    }

    /// eval(t)
    ///
    /// ``x̄`` at the times ``t`` (a number or an array of any shape, inside
    /// ``[0, t_reached]``), as a NumPy array of the same shape: the same function, bit for
    /// bit, that ``x`` samples. The GIL is released while it evaluates.
    fn eval<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let np = py.import("numpy")?;
        // A C-contiguous float64 copy of any array-like (a 0-d array for a number).
        let kwargs = PyDict::new(py);
        kwargs.set_item("dtype", "float64")?;
        kwargs.set_item("order", "C")?;
        let arr = np.call_method("array", (t,), Some(&kwargs))?;
        let arr = arr.cast_into::<PyArrayDyn<f64>>()?;
        let shape = arr.shape().to_vec();
        let times: Vec<f64> = arr.readonly().as_slice()?.to_vec();
        let sol = &self.solution;
        let out = compute(py, || {
            times
                .iter()
                .map(|&t| sol.eval(t).map(|j| j.x))
                .collect::<Result<Vec<f64>, _>>()
                .map_err(oham::Error::from)
        })?;
        let out = match out {
            Ok(v) => v,
            Err(oham::Error::Optim(oham::optim::OptimError::OutOfRange { t, t0, t1 })) => {
                return Err(input_error(
                    py,
                    format!(
                        "t = {}: must lie in [{}, {}]",
                        py_float(t),
                        py_float(t0),
                        py_float(t1)
                    ),
                    Some("t".into()),
                    Some(py_float(t)),
                    format!("must lie in [{}, {}]", py_float(t0), py_float(t1)),
                ));
            }
            Err(e) => return Err(to_py_err(py, e, Naming::Keywords)),
        };
        if shape.is_empty() {
            // A number in, a number out.
            return Ok(out[0].into_pyobject(py)?.into_any());
        }
        let flat = PyArray1::from_vec(py, out);
        let shaped = flat.reshape(shape)?;
        Ok(shaped.into_any())
    }

    /// to_latex(digits=10)
    ///
    /// The closed form of every piece as one LaTeX ``cases`` environment, in the layout of the
    /// paper's eq. (41) (``oham export --format latex``).
    #[pyo3(signature = (digits = 10))]
    fn to_latex(&self, py: Python<'_>, digits: usize) -> PyResult<String> {
        self.export(py, oham::export::Language::Latex, digits)
    }
    /// to_mathematica(digits=10)
    ///
    /// One Wolfram Language definition ``x[t_] := Piecewise[{…}]`` (``oham export --format
    /// mathematica``).
    #[pyo3(signature = (digits = 10))]
    fn to_mathematica(&self, py: Python<'_>, digits: usize) -> PyResult<String> {
        self.export(py, oham::export::Language::Mathematica, digits)
    }
    /// to_text(digits=10)
    ///
    /// Plain text, one ``x(t) = …`` per piece with its interval.
    #[pyo3(signature = (digits = 10))]
    fn to_text(&self, py: Python<'_>, digits: usize) -> PyResult<String> {
        self.export(py, oham::export::Language::Text, digits)
    }
    /// to_python(digits=10)
    ///
    /// A Python function ``x(t)`` on NumPy arrays (``np.piecewise``), as source text.
    #[pyo3(signature = (digits = 10))]
    fn to_python(&self, py: Python<'_>, digits: usize) -> PyResult<String> {
        self.export(py, oham::export::Language::Python, digits)
    }

    /// The report as a dict with the keys of ``oham fit``'s JSON.
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python_json(py, &self.report)
    }

    fn __repr__(&self) -> String {
        format!(
            "Fit(complete={}, t_reached={}, pieces=<{}>, max_error={}, estimate={}, J={}, fits={})",
            if self.report.complete {
                "True"
            } else {
                "False"
            },
            py_float(self.report.t_reached),
            self.report.segments.len(),
            py_float(self.report.max_abs_error),
            py_float(self.report.estimated_max_abs_error),
            py_float(self.report.j),
            self.report.fits
        )
    }
}

impl Fit {
    fn export(
        &self,
        py: Python<'_>,
        language: oham::export::Language,
        digits: usize,
    ) -> PyResult<String> {
        let json = serde_json::to_string(&self.report)
            .map_err(|e| computation_error(py, format!("serialising: {e}"), None, None))?;
        oham::export::export(&json, "<fit>", language, digits)
            .map_err(|e| to_py_err(py, e, Naming::Keywords))
    }
}

/// fit(model, t_end=None, *, refine=None, breakpoints=None, starts=None, criterion=None,
/// method=None, ansatz=None, warm_accept=None, max_pieces=None)
///
/// The OHAM approximation of eq. (29)–(30) on ``[0, t_end]``, through stick and slip, compared
/// with the reference. Each ansatz piece minimises ``J = ∫ R² dt`` over its
/// convergence-control parameters (Levenberg–Marquardt from several starts), where
///
/// .. math::
///
///    R = \bar x'' + 2c\int_0^t \mu e^{-\mu(t-\tau)}\bar x'(\tau)\,d\tau + \bar x
///        + \alpha\bar x^3 + \beta\,\mathrm{sgn}(\bar x') + f_0 .
///
/// The keyword arguments are the ``[fit]`` table of the CLI's configuration:
///
/// - ``refine``: refined mode, segments halved until ``J/L ≤ refine`` (default ``1e-11``);
///   or ``breakpoints``: the given ``0 = b_0 < … < b_n = t_end``;
/// - ``starts``: generated multistart starts per segment (``1..=4096``);
/// - ``criterion``: ``"least-squares"`` (default), ``"collocation"`` or ``"galerkin"``;
/// - ``method``: ``"levenberg-marquardt"`` (default) or ``"gauss-newton"``;
/// - ``ansatz``: ``"eq40"`` (the paper's eq. (40)), ``"law"``, a grid
///   ``{"degree": 2, "rates": [1.0], "harmonics": [1, 2, 3]}`` (the default: every
///   ``sⁿ e^{−rλs} {cos, sin}(hωs)``) or ``{"law": {"degree": d, "terms": n}}``;
/// - ``warm_accept``: refined mode's warm-start acceptance (default 0, off).
///
/// If none is given, a model from a file uses the file's ``[fit]`` table; any given replaces it.
/// ``max_pieces`` stops refined mode after that many accepted pieces (a work bound; the fit
/// then raises :class:`ComputationError` with the partial :class:`Fit`). The GIL is released
/// while it runs: fits in a ``ThreadPoolExecutor`` run in parallel, with the same results as in
/// sequence.
///
/// Returns a complete :class:`Fit`. Raises :class:`InputError` for bad settings;
/// :class:`ComputationError` for a fit that stopped early (tolerance not met, budget used up,
/// ``max_pieces``), with ``t_reached`` and ``partial`` (the :class:`Fit` up to there, or None
/// if not one piece was accepted).
#[pyfunction]
#[pyo3(signature = (model, t_end = None, *, refine = None, breakpoints = None, starts = None,
    criterion = None, method = None, ansatz = None, warm_accept = None, max_pieces = None))]
fn fit(
    py: Python<'_>,
    model: Bound<'_, Model>,
    t_end: Option<f64>,
    refine: Option<f64>,
    breakpoints: Option<Bound<'_, PyAny>>,
    starts: Option<i64>,
    criterion: Option<String>,
    method: Option<String>,
    ansatz: Option<Bound<'_, PyAny>>,
    warm_accept: Option<f64>,
    max_pieces: Option<usize>,
) -> PyResult<Fit> {
    let mut table = toml::Table::new();
    if let Some(r) = refine {
        table.insert("refine".into(), toml::Value::Float(r));
    }
    if let Some(b) = &breakpoints {
        let v = toml_value(py, b, "breakpoints")?;
        // Breakpoints are reals: 0 means 0.0.
        let v = match v {
            toml::Value::Array(a) => toml::Value::Array(
                a.into_iter()
                    .map(|x| match x {
                        toml::Value::Integer(i) => toml::Value::Float(i as f64),
                        other => other,
                    })
                    .collect(),
            ),
            other => other,
        };
        table.insert("breakpoints".into(), v);
    }
    if let Some(s) = starts {
        table.insert("starts".into(), toml::Value::Integer(s));
    }
    if let Some(c) = criterion {
        table.insert("criterion".into(), toml::Value::String(c));
    }
    if let Some(m) = method {
        table.insert("method".into(), toml::Value::String(m));
    }
    if let Some(a) = &ansatz {
        table.insert("ansatz".into(), toml_value(py, a, "ansatz")?);
    }
    if let Some(w) = warm_accept {
        table.insert("warm_accept".into(), toml::Value::Float(w));
    }
    if max_pieces == Some(0) {
        return Err(input_error(
            py,
            "max_pieces = 0: must be >= 1".into(),
            Some("max_pieces".into()),
            Some("0".into()),
            "must be >= 1".into(),
        ));
    }
    let m = model.get();
    let fit_table = (!table.is_empty()).then_some(table);
    let cfg = m.config(py, t_end, fit_table)?;
    let outcome = compute(py, || {
        let mut observer = |p: &oham::optim::RefineProgress| match max_pieces {
            Some(n) if p.pieces >= n => ControlFlow::Break(()),
            _ => ControlFlow::Continue(()),
        };
        run::fit_with_solution(&cfg, &mut observer)
    })?;
    let (report, solution) = outcome.map_err(|e| to_py_err(py, e, Naming::Keywords))?;
    let pieces = report
        .segments
        .iter()
        .map(|s| Py::new(py, Piece { inner: s.clone() }))
        .collect::<PyResult<Vec<_>>>()?;
    let result = Fit {
        t: array(py, &report.grid),
        x: array(py, &report.x),
        reference: array(py, &report.reference_x),
        pieces: PyList::new(py, pieces)?.unbind(),
        events: events(py, &report.events)?,
        reference_events: events(py, &report.reference_events)?,
        model: model.clone().unbind(),
        solution,
        report,
    };
    if result.report.complete {
        return Ok(result);
    }
    let t_reached = result.report.t_reached;
    let why = result.report.error.clone().unwrap_or_default();
    let message = match max_pieces {
        Some(n) if result.report.segments.len() >= n => format!(
            "fit stopped at max_pieces = {n}: t_reached = {} < t_end = {} ({why})",
            py_float(t_reached),
            py_float(cfg.t_end)
        ),
        _ => format!(
            "fit stopped early: t_reached = {} < t_end = {}: {why}",
            py_float(t_reached),
            py_float(cfg.t_end)
        ),
    };
    let partial = Py::new(py, result)?.into_any();
    Err(computation_error(
        py,
        message,
        Some(t_reached),
        Some(partial),
    ))
}

// ---------------------------------------------------------------------------------------------
// The module.

/// The compiled part of ``oham`` (import ``oham``, not this).
#[pymodule]
fn _oham(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("ComputationError", py.get_type::<ComputationError>())?;
    m.add_class::<Model>()?;
    m.add_class::<Event>()?;
    m.add_class::<Simulation>()?;
    m.add_class::<Piece>()?;
    m.add_class::<Fit>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    Ok(())
}
