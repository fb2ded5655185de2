//! # oham-ansatz — OHAM auxiliary functions (work in progress)
//!
//! See [`Ansatz`] for the contract the optimiser relies on.
#![warn(missing_docs)]

mod builder;
mod complex;
mod contract;
mod eq40;
mod error;
mod mono;
pub mod nz0;
pub mod phi;
pub mod print;
mod terms;

pub use builder::{AnsatzBuilder, BuiltAnsatz, MAX_GROUPS, MAX_POWER, MAX_SHAPES, Shape, Trig};
pub use complex::C64;
pub use contract::{Ansatz, ParamKind, Start};
pub use eq40::Eq40;
pub use error::AnsatzError;
pub use terms::{Term, TermSum};
