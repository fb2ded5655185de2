//! The boundary: errors to exceptions, computations with the GIL released and panics caught, values both ways.

use crate::*;

/// How a configuration document was made: field names of errors are shown as the keyword
/// arguments (`mu`) for documents built from keywords, as dotted keys (`model.mu`) for files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Naming {
    Keywords,
    File,
}

/// The keyword argument an error's dotted key or CLI flag stands for (`model.mu` → `mu`,
/// `fit.ansatz.degree` → `ansatz.degree`, `--dt` → `dt`).
/// A list of keys (`fit.refine, fit.breakpoints`) maps key by key.
pub(crate) fn keyword_name(field: &str) -> String {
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

/// The `InputError` of a setting `field` whose `value` breaks `rule`, with the message
/// `"{field} = {shown}: {rule}"` (`shown`: the value as the message prints it).
pub(crate) fn invalid_setting(
    py: Python<'_>,
    field: &str,
    shown: &str,
    value: String,
    rule: &str,
) -> PyErr {
    input_error(
        py,
        format!("{field} = {shown}: {rule}"),
        Some(field.to_string()),
        Some(value),
        rule.to_string(),
    )
}

pub(crate) fn input_error(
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
    // The sample of an array, where one is at fault (set by the caller).
    let _ = v.setattr("index", None::<usize>);
    err
}

pub(crate) fn computation_error(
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
pub(crate) fn t_reached_of(e: &oham::Error) -> Option<f64> {
    use oham::optim::OptimError as O;
    match e {
        oham::Error::Optim(O::BudgetExhausted { t_reached, .. })
        | oham::Error::Optim(O::Cancelled { t_reached }) => Some(*t_reached),
        oham::Error::Optim(O::ToleranceNotMet { t_a, .. }) => Some(*t_a),
        _ => None,
    }
}

pub(crate) fn to_py_err(py: Python<'_>, e: oham::Error, naming: Naming) -> PyErr {
    let name = |f: &str| match naming {
        Naming::Keywords => keyword_name(f),
        Naming::File => f.to_string(),
    };
    match e {
        oham::Error::Invalid { field, value, rule } => {
            invalid_setting(py, &name(&field), &value, value.clone(), &rule)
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
pub(crate) fn compute<T: Send>(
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
pub(crate) fn to_python_json<T: serde::Serialize>(
    py: Python<'_>,
    value: &T,
) -> PyResult<Py<PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| computation_error(py, format!("serialising: {e}"), None, None))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

pub(crate) fn array(py: Python<'_>, v: &[f64]) -> Py<PyArray1<f64>> {
    PyArray1::from_slice(py, v).unbind()
}

/// A `repr` of a float as Python writes it (`0.1`, `1e-09`, `inf`).
pub(crate) fn py_float(x: f64) -> String {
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

pub(crate) fn toml_value(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    key: &str,
) -> PyResult<toml::Value> {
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
