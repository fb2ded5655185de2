//! `Model`: a validated case of eq. (29)–(30) and the configuration document it came from.

use crate::*;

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
    /// The directory its files (a forcing record's `file`) are relative to: the config
    /// file's for [`Model::from_toml`], else the current directory.
    base: std::path::PathBuf,
    naming: Naming,
}

impl Model {
    /// The crate's `Config` for this model, `[time].t_end` and `[fit]` replaced where given.
    pub(crate) fn config(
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
        self.validate(py, &doc)
    }

    /// The crate's `Config` for a forced run: `[forcing]` replaced where given, and a
    /// placeholder `[time]` where the model has none (the response does not use `t_end`).
    pub(crate) fn forced_config(
        &self,
        py: Python<'_>,
        forcing: Option<toml::Table>,
    ) -> PyResult<Config> {
        let mut doc = self.doc.clone();
        if !doc.contains_key("time") {
            let mut time = toml::Table::new();
            time.insert("t_end".into(), toml::Value::Float(1.0));
            doc.insert("time".into(), toml::Value::Table(time));
        }
        if let Some(f) = forcing {
            doc.insert("forcing".into(), toml::Value::Table(f));
        }
        self.validate(py, &doc)
    }

    /// How the model's errors name fields (keywords or a file's dotted keys).
    pub(crate) fn naming(&self) -> Naming {
        self.naming
    }

    /// A document through the crate's one validation, `Config::from_toml_in` (files relative
    /// to the model's base directory).
    fn validate(&self, py: Python<'_>, doc: &toml::Table) -> PyResult<Config> {
        let text = toml::to_string(doc)
            .map_err(|e| computation_error(py, format!("configuration: {e}"), None, None))?;
        Config::from_toml_in(&text, &self.origin, &self.base)
            .map_err(|e| to_py_err(py, e, self.naming))
    }

    pub(crate) fn values(&self) -> CaseValues {
        CaseValues::from(&self.case)
    }

    pub(crate) fn from_doc(
        py: Python<'_>,
        doc: toml::Table,
        origin: &str,
        naming: Naming,
    ) -> PyResult<Self> {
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
            base: std::path::PathBuf::new(),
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
            base: std::path::PathBuf::new(),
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
            base: path
                .parent()
                .map_or_else(std::path::PathBuf::new, std::path::Path::to_path_buf),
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
