//! # oham-ansatz — OHAM auxiliary functions (work in progress)
//!
//! See [`Ansatz`] for the contract the optimiser relies on.
#![warn(missing_docs)]

mod contract;
mod error;

pub use contract::{Ansatz, ParamKind, Start};
pub use error::AnsatzError;
