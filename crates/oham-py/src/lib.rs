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
//! - `Fit.to_latex()` / `to_mathematica()` go through `oham::export::export` on that JSON;
//! - [`identify`](identify::identify) calls `oham::identify::run` on a config, or
//!   `identify_arrays` on [`Measurement`]s (NumPy arrays, checked by the library's rules);
//! - [`response`](response::response) puts a [`Harmonic`] into the model's document as its
//!   `[forcing]` table and calls `oham::response::response`.
//!
//! Errors: `oham::Error::is_input` ones become `oham.InputError` (a `ValueError`, with
//! `field`, `value`, `rule`), the others `oham.ComputationError` (a `RuntimeError`, with
//! `t_reached` and `partial`). A panic inside a computation is caught at the boundary and
//! becomes a `ComputationError`; none crosses into Python.

pub(crate) use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
pub(crate) use oham::config::{CaseValues, Config};
pub(crate) use oham::model::Case;
pub(crate) use oham::optim::PiecewiseSolution;
pub(crate) use oham::run::{self, FitReport, Method};
pub(crate) use pyo3::create_exception;
pub(crate) use pyo3::exceptions::{PyRuntimeError, PyValueError};
pub(crate) use pyo3::prelude::*;
pub(crate) use pyo3::types::{PyDict, PyList, PyTuple};
pub(crate) use std::ops::ControlFlow;
pub(crate) use std::panic::{AssertUnwindSafe, catch_unwind};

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

mod boundary;
mod fit;
mod identify;
mod measurement;
mod model;
mod response;
mod simulation;

pub(crate) use boundary::*;
pub use fit::{Fit, Piece};
pub use identify::IdentifyReport;
pub use measurement::Measurement;
pub use model::Model;
pub use response::{Harmonic, Response};
pub(crate) use simulation::events;
pub use simulation::{Event, Simulation};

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
    m.add_class::<IdentifyReport>()?;
    m.add_class::<Measurement>()?;
    m.add_class::<Harmonic>()?;
    m.add_class::<Response>()?;
    m.add_function(wrap_pyfunction!(simulation::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(fit::fit, m)?)?;
    m.add_function(wrap_pyfunction!(identify::identify, m)?)?;
    m.add_function(wrap_pyfunction!(response::response, m)?)?;
    Ok(())
}
