//! `simulate` and what it returns: the reference sampled on a grid, its events.

use crate::*;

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

pub(crate) fn events(py: Python<'_>, list: &[run::EventOut]) -> PyResult<Py<PyList>> {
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
pub(crate) fn simulate(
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
