//! # oham-identify — a damper's law and parameters from test-rig measurements
//!
//! A damper engineer has force tests, not parameters: a rig drives the piston sinusoidally and
//! records time, displacement, (velocity) and force. This crate reads such files
//! ([`data`]), evaluates the damper laws of the paper's §1 along the measured motion
//! ([`laws`]: the tool's own `paper`, `bingham`, `herschel-bulkley` with optional memory and
//! fluid mass, the Bingham body (5), Gamota–Filisko (6) and Bouc–Wen), identifies their
//! parameters by variable projection ([`fit`], [`linear`]), scores the fits ([`scores`]),
//! reports standard errors and scores ([`report`]), fits the field dependence of eq. (4) across currents ([`field`]), draws the
//! figures ([`plot`]) and writes a simulation config for the identified damper ([`emit`]).
//! A second entry, [`decay`], identifies eq. (29) itself from a free-decay record `x(t)` (no
//! force sensor) by fitting the reference solution (`oham_reference::Dop853`, exact
//! stick–slip) to it.
//! [`run::identify`] is what `oham identify` calls; [`run::identify_arrays`] does the same on
//! records held in memory ([`arrays`]: the same checks, errors naming array and index). The method is in `docs/identify.md`.
//!
//! Library code never prints; it reads and writes only the files its caller names.
#![warn(missing_docs)]

pub mod arrays;
pub mod config;
pub mod data;
pub mod decay;
pub mod dual;
pub mod emit;
mod error;
pub mod field;
pub mod fit;
pub mod laws;
pub mod linear;
pub mod plot;
pub mod report;
pub mod run;
pub mod scores;
pub mod synth;

pub use arrays::Arrays;
pub use decay::{DecayConfig, DecayFit, DecayParams, DecaySettings, TimeScale, fit_decay};
pub use error::IdentifyError;
pub use fit::{Estimate, FitSettings, LawFit, fit_law};
pub use laws::{LawKind, LawSpec};
pub use run::{IdentifyOptions, Outcome, Progress, identify, identify_arrays};
pub use scores::{Scores, Search};
