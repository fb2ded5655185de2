//! `fit` and what it returns: the OHAM approximation piece by piece, against the reference.

use crate::*;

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
    pub(crate) fn export(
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
/// method=None, ansatz=None, warm_accept=None, screen=None, max_pieces=None)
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
/// - ``warm_accept``: refined mode's warm-start acceptance (default 0, off);
/// - ``screen``: ``{"iterations": 10, "keep": 8}`` runs every start 10 trial steps and only the
///   8 lowest in cost on from there (the others are pruned; default off).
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
    criterion = None, method = None, ansatz = None, warm_accept = None, screen = None,
    max_pieces = None))]
pub(crate) fn fit(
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
    screen: Option<Bound<'_, PyAny>>,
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
    if let Some(sc) = &screen {
        table.insert("screen".into(), toml_value(py, sc, "screen")?);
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
