//! # oham-reference — numerical reference solutions of the Bingham damper
//! (crate docs: see below)
#![warn(missing_docs)]

mod dop853;
mod dop853_coefficients;
mod error;
mod events;
mod problem;
mod rk4;
mod solution;

pub use dop853::Dop853;
pub use error::ReferenceError;
pub use problem::Problem;
pub use rk4::Rk4;
pub use solution::{Event, EventKind, Solution, Stats};
