//! `Measurement`: one rig record as NumPy arrays (`oham_identify::Arrays`), for
//! `identify(measurements=[...])`.

use crate::*;
use numpy::{AllowTypeChange, PyArrayLike1};
use oham::identify::Arrays;
use oham::identify::data::{Differentiator, SignRule, Skip, Unit, Units, unit_value};
use std::collections::BTreeMap;

/// One rig test as arrays: what a data file of ``oham identify`` holds, in memory.
///
/// ``t`` (time), ``x`` (piston displacement), ``F`` (damper force) and optionally ``v``
/// (piston velocity; else derived from ``x`` by the local quadratic least-squares
/// (Savitzky–Golay) derivative: a degree-2 polynomial through the ``2h + 1`` samples around
/// each sample, differentiated there, and divided by its gain at the excitation frequency
/// so that the drive's fundamental has no bias) are 1-D arrays of one length, in the ``units``
/// (a dict over ``"t"`` (s, ms), ``"x"`` (m, mm), ``"v"`` (m/s, mm/s), ``"F"`` (N, kN);
/// SI by default; the report gives parameters in these units and in SI). The conditions
/// ``current`` (A), ``field`` (T), ``amplitude`` and ``frequency`` (Hz: the excitation's,
/// else estimated from the mean-level crossings of ``x``) are what a file name would give;
/// ``skip_cycles`` or ``skip`` (seconds) leave the start out of the score, ``half_width``
/// fixes the derivative's ``h`` (default ``max(2, ⌊samples per cycle / 40⌋)``); ``sign`` is
/// the value of ``sgn v`` the laws regress on: ``"expected"`` (default: its expectation
/// ``erf(v/(√2σ_v))`` given the velocity's estimated noise ``σ_v``, which removes the bias of
/// samples whose sign the noise flipped next to a reversal) or ``"sgn"``; ``smooth_x``
/// (default ``True``) integrates the internal states of the Bingham body, Gamota–Filisko and
/// Bouc–Wen along ``x`` smoothed by the same local quadratic fit where its noise is resolved
/// (noise on ``x`` gives those states spurious reversals), ``False`` along ``x`` as given; ``name`` is the
/// report's ``file`` (default ``"measurement K"``, K its place in the list).
///
/// The rules are a data file's (``oham_identify::Arrays::measurement``): every sample finite,
/// ``t`` strictly increasing, the arrays of one length, at least one excitation cycle scored
/// after the skipped part, ``skip_cycles``/``skip`` finite and ``≥ 0``, ``half_width`` in
/// ``1..=10000``, ``sign`` one of the two names, conditions finite, ``frequency > 0``. A value that breaks one raises
/// :class:`InputError` with ``field`` the array or keyword (``"x"``, ``"t"``,
/// ``"units.x"``, ``"frequency"``) and, for a sample, ``index``; checked here, on
/// construction. Fewer than 20 scored samples per fitted parameter is an :class:`InputError`
/// of :func:`identify` (it depends on the law).
#[pyclass(frozen, module = "oham")]
pub struct Measurement {
    pub(crate) arrays: Arrays,
    /// The name given (None: :func:`identify` numbers it).
    #[pyo3(get)]
    name: Option<String>,
}

impl Measurement {
    /// The record as the library takes it, named `default` if no name was given.
    pub(crate) fn named(&self, default: String) -> Arrays {
        let mut a = self.arrays.clone();
        a.name = self.name.clone().unwrap_or(default);
        a
    }
}

fn vec_of(a: Option<PyArrayLike1<'_, f64, AllowTypeChange>>) -> Option<Vec<f64>> {
    a.map(|a| a.as_array().to_vec())
}

fn units_of(py: Python<'_>, units: Option<&Bound<'_, PyDict>>) -> PyResult<Units> {
    let mut out = Units::default();
    let Some(d) = units else {
        return Ok(out);
    };
    for (k, v) in d.iter() {
        let q: String = k.extract()?;
        let name: String = v.extract()?;
        let field = format!("units.{q}");
        let rule = "unknown unit (t: s, ms; x: m, mm; v: m/s, mm/s; F: N, kN)";
        let si = unit_value(&q, &name)
            .ok_or_else(|| invalid_setting(py, &field, &format!("{name:?}"), name.clone(), rule))?;
        let u = Unit { name, si };
        match q.as_str() {
            "t" => out.t = u,
            "x" => out.x = u,
            "v" => out.v = u,
            _ => out.f = u,
        }
    }
    Ok(out)
}

#[pymethods]
impl Measurement {
    #[new]
    #[pyo3(signature = (t, x, F, v = None, *, units = None, skip_cycles = None, skip = None,
        half_width = None, sign = None, smooth_x = true, current = None, field = None,
        amplitude = None, frequency = None, name = None))]
    #[allow(non_snake_case)]
    fn new(
        py: Python<'_>,
        t: PyArrayLike1<'_, f64, AllowTypeChange>,
        x: PyArrayLike1<'_, f64, AllowTypeChange>,
        F: PyArrayLike1<'_, f64, AllowTypeChange>,
        v: Option<PyArrayLike1<'_, f64, AllowTypeChange>>,
        units: Option<&Bound<'_, PyDict>>,
        skip_cycles: Option<f64>,
        skip: Option<f64>,
        half_width: Option<i64>,
        sign: Option<String>,
        smooth_x: bool,
        current: Option<f64>,
        field: Option<f64>,
        amplitude: Option<f64>,
        frequency: Option<f64>,
        name: Option<String>,
    ) -> PyResult<Self> {
        let bad = |field: &str, rule: &str| {
            input_error(
                py,
                format!("{field}: {rule}"),
                Some(field.into()),
                None,
                rule.into(),
            )
        };
        let skip = match (skip_cycles, skip) {
            (Some(c), None) => Skip::Cycles(c),
            (None, Some(s)) => Skip::Seconds(s),
            (None, None) => Skip::Cycles(0.0),
            (Some(_), Some(_)) => {
                return Err(bad("skip_cycles", "give skip_cycles or skip, not both"));
            }
        };
        let differentiator = match half_width {
            Some(h) => Differentiator::with_half_width(h).map_err(|rule| {
                invalid_setting(py, "half_width", &h.to_string(), h.to_string(), rule)
            })?,
            None => Differentiator::default(),
        };
        let sign = match sign {
            Some(name) => SignRule::from_name(&name).ok_or_else(|| {
                let rule = "must be \"expected\" or \"sgn\"";
                invalid_setting(py, "sign", &format!("{name:?}"), name.clone(), rule)
            })?,
            None => SignRule::default(),
        };
        let mut conditions = BTreeMap::new();
        for (k, c) in [
            ("current", current),
            ("field", field),
            ("amplitude", amplitude),
            ("frequency", frequency),
        ] {
            if let Some(c) = c {
                conditions.insert(k.to_string(), c);
            }
        }
        let arrays = Arrays {
            name: name.clone().unwrap_or_else(|| "measurement".into()),
            t: t.as_array().to_vec(),
            x: x.as_array().to_vec(),
            v: vec_of(v),
            f: F.as_array().to_vec(),
            units: units_of(py, units)?,
            skip,
            differentiator,
            sign,
            smooth_x,
            conditions,
        };
        // The rules, checked now (a law with inertia derives the acceleration later).
        arrays
            .measurement(false)
            .map_err(|e| crate::identify::identify_error(py, e))?;
        Ok(Measurement { arrays, name })
    }

    /// Time, in ``units["t"]``.
    #[getter]
    fn t(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        array(py, &self.arrays.t)
    }
    /// Displacement, in ``units["x"]``.
    #[getter]
    fn x(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        array(py, &self.arrays.x)
    }
    /// Velocity, in ``units["v"]`` (None if not measured).
    #[getter]
    fn v(&self, py: Python<'_>) -> Option<Py<PyArray1<f64>>> {
        self.arrays.v.as_ref().map(|v| array(py, v))
    }
    /// Force, in ``units["F"]``.
    #[getter]
    #[allow(non_snake_case)]
    fn F(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        array(py, &self.arrays.f)
    }
    /// The units by quantity (``{"t": "s", "x": "mm", …}``).
    #[getter]
    fn units(&self) -> BTreeMap<&'static str, String> {
        let u = &self.arrays.units;
        BTreeMap::from([
            ("t", u.t.name.clone()),
            ("x", u.x.name.clone()),
            ("v", u.v.name.clone()),
            ("F", u.f.name.clone()),
        ])
    }
    /// The conditions given (``current``, ``field``, ``amplitude``, ``frequency``).
    #[getter]
    fn conditions(&self) -> BTreeMap<String, f64> {
        self.arrays.conditions.clone()
    }
    fn __len__(&self) -> usize {
        self.arrays.t.len()
    }
    fn __repr__(&self) -> String {
        let n = self.arrays.t.len();
        let cond: Vec<String> = self
            .arrays
            .conditions
            .iter()
            .map(|(k, v)| format!("{k}={}", py_float(*v)))
            .collect();
        format!(
            "Measurement(<{n} samples of t, x, {}F>{}{})",
            if self.arrays.v.is_some() { "v, " } else { "" },
            if cond.is_empty() {
                String::new()
            } else {
                format!(", {}", cond.join(", "))
            },
            self.name
                .as_ref()
                .map_or(String::new(), |n| format!(", name={n:?}"))
        )
    }
}
