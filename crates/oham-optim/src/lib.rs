//! # oham-optim — convergence-control parameters (work in progress)
#![warn(missing_docs)]
