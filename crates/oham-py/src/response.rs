//! `response`: the frequency response of a harmonically forced damper (`oham response`), and
//! `Harmonic`, the forcing `F cos(Ωt + φ)` it sweeps.

use crate::*;
use numpy::{Complex64, PyArray2};
use oham::model::{Forcing, ModelError};
use oham::response::{ResponseReport, response as run_response};

/// The harmonic forcing ``F cos(Ω t + φ)`` on the mass: the right-hand side of the forced
/// eq. (29),
///
/// .. math::
///
///    x'' + 2c\,y + x + \alpha x^3 + \beta\,\mathrm{sgn}(x') + f_0 = F\cos(\Omega t + \varphi),
///    \qquad y' = \mu\,(x' - y),
///
/// in (29)'s scaling (time ``t = ω_n t̄``, force over ``k``); for a model made by
/// :meth:`Model.from_dimensional` the values are physical, as in the CLI's ``[forcing]``
/// table: ``amplitude`` in newtons (``F = F̄/k``), ``frequency`` in hertz
/// (``Ω = 2π f / ω_n``).
///
/// Rules (``oham_model::Forcing::harmonic``): ``amplitude`` and ``phase`` finite,
/// ``frequency > 0``; a value that breaks one raises :class:`InputError` naming it.
#[pyclass(frozen, module = "oham")]
pub struct Harmonic {
    /// Amplitude ``F``.
    #[pyo3(get)]
    amplitude: f64,
    /// Angular frequency ``Ω`` (hertz for a dimensional model).
    #[pyo3(get)]
    frequency: f64,
    /// Phase ``φ`` in radians.
    #[pyo3(get)]
    phase: f64,
}

impl Harmonic {
    /// The `[forcing]` table of the CLI's configuration.
    fn table(&self) -> toml::Table {
        let mut t = toml::Table::new();
        t.insert("kind".into(), toml::Value::String("harmonic".into()));
        t.insert("amplitude".into(), toml::Value::Float(self.amplitude));
        t.insert("frequency".into(), toml::Value::Float(self.frequency));
        t.insert("phase".into(), toml::Value::Float(self.phase));
        t
    }
}

fn model_input_error(py: Python<'_>, e: ModelError) -> PyErr {
    let (field, value, rule) = match &e {
        ModelError::NotFinite { field, value } => (*field, *value, "must be finite"),
        ModelError::NotPositive { field, value } => (*field, *value, "must be finite and > 0"),
        ModelError::Negative { field, value } => (*field, *value, "must be >= 0"),
        _ => return input_error(py, e.to_string(), None, None, e.to_string()),
    };
    let shown = py_float(value);
    invalid_setting(py, field, &shown, shown.clone(), rule)
}

#[pymethods]
impl Harmonic {
    #[new]
    #[pyo3(signature = (amplitude, frequency, phase = 0.0))]
    fn new(py: Python<'_>, amplitude: f64, frequency: f64, phase: f64) -> PyResult<Self> {
        Forcing::harmonic(amplitude, frequency, phase).map_err(|e| model_input_error(py, e))?;
        Ok(Harmonic {
            amplitude,
            frequency,
            phase,
        })
    }
    /// The forcing as the CLI's ``[forcing]`` table (``kind``, ``amplitude``, ``frequency``,
    /// ``phase``).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("kind", "harmonic")?;
        d.set_item("amplitude", self.amplitude)?;
        d.set_item("frequency", self.frequency)?;
        d.set_item("phase", self.phase)?;
        Ok(d)
    }
    fn __repr__(&self) -> String {
        format!(
            "Harmonic(amplitude={}, frequency={}, phase={})",
            py_float(self.amplitude),
            py_float(self.frequency),
            py_float(self.phase)
        )
    }
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<Harmonic>().is_ok_and(|o| {
            let o = o.get();
            (o.amplitude, o.frequency, o.phase) == (self.amplitude, self.frequency, self.phase)
        })
    }
}

/// The frequency response: what :func:`response` returns, one entry per point of the curve in
/// arclength order (a fold makes ``omega`` turn back).
///
/// NumPy arrays over the points: ``omega`` (the forcing frequency ``Ω``), ``amplitude`` (half
/// the peak-to-peak displacement over one steady period), ``phase`` (of the first harmonic of
/// ``x`` behind the forcing, in ``[0, 2π)``), ``stuck_fraction`` (of each period),
/// ``peak_force`` (the damper force's peak), ``periodic`` and ``stable`` (bool: a period-``T``
/// state found; every Floquet multiplier inside the unit circle), ``branch`` (int: the piece of
/// the curve between turning points), ``turning_point`` (bool: a fold between this point and
/// the next), ``multipliers`` (complex, shape ``(n, 3)``: the Floquet multipliers by modulus
/// descending, NaN where no periodic state was found); ``oham_error``,
/// ``oham_error_estimate``, ``oham_periodicity`` (refined OHAM over one steady period from the
/// shooting state: its max error against the shooting solution, the reference-free estimate,
/// how far its end misses its start; NaN where it was not fitted — a curve without
/// ``oham=True``); ``notes`` (a list: what the transient settled into where no period-``T``
/// state was found, or why a point's OHAM fit failed, else None); ``monodromy`` (a list: how
/// each point's multipliers were computed, ``"variational"`` or ``"finite-difference"``, None
/// where no periodic state was found); ``complete``.
/// ``to_dict()`` is the CLI's JSON (``oham response CONFIG --omega FROM:TO:N --out``) key for
/// key and bit for bit.
#[pyclass(frozen, module = "oham")]
pub struct Response {
    /// Forcing frequency ``Ω`` of each point.
    #[pyo3(get)]
    omega: Py<PyArray1<f64>>,
    /// Half the peak-to-peak displacement.
    #[pyo3(get)]
    amplitude: Py<PyArray1<f64>>,
    /// Phase of the first harmonic behind the forcing.
    #[pyo3(get)]
    phase: Py<PyArray1<f64>>,
    /// Fraction of each period spent stuck.
    #[pyo3(get)]
    stuck_fraction: Py<PyArray1<f64>>,
    /// Peak damper force over the period.
    #[pyo3(get)]
    peak_force: Py<PyArray1<f64>>,
    /// Whether a period-``T`` steady state was found.
    #[pyo3(get)]
    periodic: Py<PyArray1<bool>>,
    /// Whether every Floquet multiplier lies inside the unit circle.
    #[pyo3(get)]
    stable: Py<PyArray1<bool>>,
    /// The piece of the curve between turning points.
    #[pyo3(get)]
    branch: Py<PyArray1<i64>>,
    /// A fold lies between this point and the next.
    #[pyo3(get)]
    turning_point: Py<PyArray1<bool>>,
    /// The Floquet multipliers, shape ``(n, 3)``.
    #[pyo3(get)]
    multipliers: Py<PyArray2<Complex64>>,
    /// OHAM over one steady period: ``max |x̄ − x_shoot|`` (NaN where not fitted).
    #[pyo3(get)]
    oham_error: Py<PyArray1<f64>>,
    /// Its reference-free estimate (NaN where not fitted).
    #[pyo3(get)]
    oham_error_estimate: Py<PyArray1<f64>>,
    /// How far the fit's end misses its start (NaN where not fitted).
    #[pyo3(get)]
    oham_periodicity: Py<PyArray1<f64>>,
    report: ResponseReport,
}

impl Response {
    fn new(py: Python<'_>, report: ResponseReport) -> PyResult<Self> {
        let p = &report.points;
        let f = |g: fn(&oham::response::ResponsePoint) -> f64| {
            array(py, &p.iter().map(g).collect::<Vec<_>>())
        };
        let b = |g: fn(&oham::response::ResponsePoint) -> bool| {
            PyArray1::from_vec(py, p.iter().map(g).collect()).unbind()
        };
        let nan = Complex64::new(f64::NAN, f64::NAN);
        let rows: Vec<Vec<Complex64>> = p
            .iter()
            .map(|q| {
                let mut row: Vec<Complex64> = q
                    .multipliers
                    .iter()
                    .map(|m| Complex64::new(m[0], m[1]))
                    .collect();
                row.resize(3, nan);
                row
            })
            .collect();
        let multipliers = if rows.is_empty() {
            PyArray2::zeros(py, [0, 3], false).unbind()
        } else {
            PyArray2::from_vec2(py, &rows)
                .map_err(|e| computation_error(py, format!("multipliers: {e}"), None, None))?
                .unbind()
        };
        Ok(Response {
            omega: f(|q| q.omega),
            amplitude: f(|q| q.amplitude),
            phase: f(|q| q.phase),
            stuck_fraction: f(|q| q.stuck_fraction),
            peak_force: f(|q| q.peak_force),
            periodic: b(|q| q.periodic),
            stable: b(|q| q.stable),
            branch: PyArray1::from_vec(py, p.iter().map(|q| q.branch as i64).collect()).unbind(),
            turning_point: b(|q| q.turning_point),
            multipliers,
            oham_error: f(|q| q.oham_error.unwrap_or(f64::NAN)),
            oham_error_estimate: f(|q| q.oham_error_estimate.unwrap_or(f64::NAN)),
            oham_periodicity: f(|q| q.oham_periodicity.unwrap_or(f64::NAN)),
            report,
        })
    }
}

#[pymethods]
impl Response {
    /// Whether the curve reached the end of the frequency range.
    #[getter]
    fn complete(&self) -> bool {
        self.report.complete
    }
    /// Per point: what the transient settled into where no period-``T`` state was found
    /// (``"subharmonic-2"``, ``"not-periodic"``), else None.
    #[getter]
    fn notes(&self) -> Vec<Option<String>> {
        self.report.points.iter().map(|p| p.note.clone()).collect()
    }
    /// Per point: how the multipliers' monodromy matrix was computed (``"variational"``:
    /// variational equations with saltation matrices; ``"finite-difference"`` where those are
    /// not defined), None where no period-``T`` state was found.
    #[getter]
    fn monodromy(&self) -> Vec<Option<&'static str>> {
        self.report.points.iter().map(|p| p.monodromy).collect()
    }
    /// The curve as the CLI's JSON (``points``, ``complete``).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python_json(py, &self.report)
    }
    fn __len__(&self) -> usize {
        self.report.points.len()
    }
    fn __repr__(&self) -> String {
        let p = &self.report.points;
        let (lo, hi) = p
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
                (a.min(q.omega), b.max(q.omega))
            });
        format!(
            "Response(omega=array(<{} point{} on [{}, {}]>), amplitude=…, phase=…, \
             stuck_fraction=…, peak_force=…, periodic=…, stable=…, branch=…, \
             turning_point=…, multipliers=…, turning_points={}, complete={})",
            p.len(),
            if p.len() == 1 { "" } else { "s" },
            py_float(lo),
            py_float(hi),
            p.iter().filter(|q| q.turning_point).count(),
            if self.report.complete {
                "True"
            } else {
                "False"
            }
        )
    }
}

/// response(model, forcing=None, *, omega=None, oham=False)
///
/// The frequency response of the harmonically forced damper
/// ``x'' + 2c y + x + αx³ + β sgn(x') + f0 = F cos(Ωt + φ)``, ``y' = μ(x' − y)`` (eq. (29)
/// with a right-hand side): the periodic steady state against the forcing frequency ``Ω``,
/// from ``omega = (from, to, n)`` (density ``n``: about ``n`` points across the range) by
/// pseudo-arclength continuation in ``(Ω, s)``, ``s = (x, x', y)`` the state at the start
/// of a period, through folds (turning points and branches marked). Each point is a root of
/// ``P(s) − s`` (``P`` the period map over ``T = 2π/Ω`` by the DOP853 reference at rtol
/// 1e-10, exact stick–slip) by Newton shooting to ``‖P(s) − s‖∞ ≤ 1e-9``; its stability
/// from the Floquet multipliers, the eigenvalues of the monodromy ``∂P/∂s``. The first
/// state is the steady state after the transient from ``(A, v0, 0)``.
///
/// ``forcing``: a :class:`Harmonic` (its ``frequency`` is swept; its amplitude and phase
/// stay), or None for the model file's ``[forcing]`` table (:meth:`Model.from_toml`).
/// ``omega``: ``(from, to, n)``, both frequencies finite and ``> 0``, ``n ≥ 1``, in (29)'s
/// time as the CLI's ``--omega``; ``(W, W, 1)`` is the steady state at one frequency; None:
/// that at the forcing's own frequency. ``oham``: along a curve, also fit refined OHAM over
/// one steady period at every point (0.4–2 s per point); a single frequency always has it.
///
/// Returns a :class:`Response`. Raises :class:`InputError` for a missing or non-harmonic
/// forcing (``field`` ``"forcing"``, ``"forcing.kind"``) or a bad ``omega``;
/// :class:`ComputationError` if the steady state or the curve fails. The GIL is released
/// while it runs.
#[pyfunction]
#[pyo3(signature = (model, forcing = None, *, omega = None, oham = false))]
pub(crate) fn response(
    py: Python<'_>,
    model: &Model,
    forcing: Option<PyRef<'_, Harmonic>>,
    omega: Option<(f64, f64, i64)>,
    oham: bool,
) -> PyResult<Response> {
    let cfg = model.forced_config(py, forcing.map(|h| h.table()))?;
    let (from, to, n) = match omega {
        Some((from, to, n)) if n >= 1 => (from, to, n as usize),
        Some((from, to, n)) => {
            let value = format!("({}, {}, {n})", py_float(from), py_float(to));
            return Err(input_error(
                py,
                format!("omega = {value}: needs n >= 1"),
                Some("omega".into()),
                Some(value),
                "needs n >= 1".into(),
            ));
        }
        None => {
            let w = cfg
                .forcing
                .as_ref()
                .and_then(|f| f.forcing.harmonic_terms().first())
                .map_or(f64::NAN, |h| h.frequency);
            (w, w, 1)
        }
    };
    let report = compute(py, || run_response(&cfg, from, to, n, oham, &mut |_, _| {}))?.map_err(
        |e| match e {
            // The range is the keyword `omega` whatever the model came from.
            oham::Error::Invalid { field, value, rule } if field == "--omega" => to_py_err(
                py,
                oham::Error::Invalid { field, value, rule },
                Naming::Keywords,
            ),
            e => to_py_err(py, e, model.naming()),
        },
    )?;
    Response::new(py, report)
}
