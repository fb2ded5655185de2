//! # oham-model — the nonlinear Bingham damper
//!
//! The damper of Marinca, Ene & Bereteu, *Application of optimal homotopy asymptotic method to
//! nonlinear Bingham fluid dampers*: a mass on a cubic spring, a Coulomb (Bingham) friction element
//! and a Biot/Maxwell memory damper with exponential kernel. In dimensionless form (29)–(30):
//!
//! ```text
//! x'' + 2c ∫0^t μ e^{−μ(t−τ)} x'(τ) dτ + x + α x³ + β sgn(x') + f0 = 0,   x(0) = A, x'(0) = v0
//! ```
//!
//! A short tour:
//! - [`law`]: the [`DamperLaw`] trait — `m_e x'' + 2c y + c0 x' + g(x) + φ(|x'|) sgn x' = 0` —,
//!   the one place where the forces are written; [`Params`] implements it for the paper's law
//!   and the other built-in laws of the paper's §1 (Bingham with viscosity, Herschel–Bulkley,
//!   added fluid mass), [`field_dependent`] is eq. (4). Everything below derives from it.
//! - [`Params`], [`Case`]: validated dimensionless parameters (29)–(30) and [`Case::PAPER`], the
//!   §4 set. [`Dimensional`] and [`Scaling`]: the dimensional equation (10)–(11) and the
//!   (corrected) time scale `t = t̄ √(k/m)` of (28).
//! - [`system`]: the memory-free local system `x' = v`, `v' = −2cy − x − αx³ − β sgn v − f0`,
//!   `y' = μ(v − y)`, the stick test `|x + αx³ + f0 + 2cy| ≤ β`, the energy
//!   `E = v²/2 + x²/2 + αx⁴/4 + f0 x + (c/μ) y²` and its dissipation rate `β|v| + 2cy²`.
//! - [`operators`]: the residual of (29) for any [`Candidate`], the linear operator
//!   `L(z) = z'' + ω²z` (34) and the nonlinear operator `N(z)` (35) of the z-form
//!   `x = A e^{−λt} z` (31).
//! - [`SgnSeries`]: `sgn(cos θ) = (4/π) Σ (−1)^k cos((2k+1)θ)/(2k+1)`, as used for (38).
//!
//! This crate knows nothing of solvers, ansatz functions or optimisers; it never prints and
//! never touches files. Every constructor validates and returns a [`ModelError`].
#![warn(missing_docs)]

mod error;
mod jet;
mod law;
mod motion;
mod operators;
mod params;
mod sgn;
pub mod system;

pub use error::ModelError;
pub use jet::{Candidate, Jet};
pub use law::{DamperLaw, LawStructure, field_dependent, general};
pub use motion::{Event, EventKind, Mode, State};
pub use operators::{ZForm, ZJet, linear_operator, residual, residual_with_sign, sgn};
pub use params::{Case, Dimensional, DimensionalSpec, Params, Scaling};
pub use sgn::SgnSeries;
