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
//! This crate is the equation and nothing else: its parameters, its forces, the residual of a
//! candidate solution and the local system a solver integrates. The numerical reference
//! (`oham-reference`), the ansatz families (`oham-ansatz`) and the optimiser (`oham-optim`) all
//! build on it.
//!
//! ## Public API
//! - **Parameters**: [`Params`] (validated `c, μ, α, β, f0`, plus the other built-in laws),
//!   [`Case`] (parameters and initial conditions, [`Case::PAPER`]), [`Dimensional`] /
//!   [`DimensionalSpec`] and [`Scaling`] (eqs. (10)–(11), the corrected time scale (28)).
//! - **The law**: [`DamperLaw`] — `m_e x'' + 2c y + c0 x' + g(x) + φ(|x'|) sgn x' = 0`, the one
//!   place where the forces are written (its docs list the built-in laws); [`LawStructure`]
//!   (its powers), [`field_dependent`] (eq. (4)), [`general`] (the general forms of its
//!   provided methods).
//! - **Candidates and operators**: [`Jet`] (value, derivatives, memory at one time),
//!   [`Candidate`]; [`residual`] / [`residual_with_sign`] of (29), [`sgn`]; the z-form
//!   `x = A e^{−λt} z` (31) with [`linear_operator`] `L(z) = z'' + ω²z` (34), [`ZForm`],
//!   [`ZJet`] (the nonlinear operator (35)); [`SgnSeries`], the Fourier series of `sgn(cos θ)`
//!   used for (38).
//! - **Motion**: [`State`] `(x, v, y)`, [`Mode`], [`Event`] / [`EventKind`]; the module
//!   [`system`] holds the memory-free local system `x' = v`, `v' = −2cy − x − αx³ − β sgn v −
//!   f0`, `y' = μ(v − y)` ([`system::rhs`]), the stick test ([`system::can_hold`],
//!   [`system::mode_at_rest`]), the closed-form slip time ([`system::slip_time`]), the energy
//!   `E = v²/2 + x²/2 + αx⁴/4 + f0 x + (c/μ) y²` and its dissipation rate `β|v| + 2cy²`.
//! - **Forcing**: [`Forcing`] (none, [`Harmonic`] sums `Σ F_k cos(Ω_k t + φ_k)`, a sampled
//!   force record, a ground acceleration entering as `−m a_g(t)`), with the stick test under
//!   forcing [`system::mode_at_rest_forced`] and the one break-away root finder
//!   [`system::break_away`] (the closed-form [`system::slip_time`] when there is no forcing).
//! - Errors: [`ModelError`].
//!
//! Every item has one path: the crate root, or [`system`] for the local system's functions.
//!
//! ## Example
//! ```
//! use oham_model::{Case, DamperLaw, Jet, Mode, residual, system};
//!
//! let case = Case::PAPER;
//! let p = case.params();
//! // The residual of (29) of a jet: x'' + 2c y + x + αx³ + β sgn(x') + f0.
//! let j = Jet { x: 1.0, dx: 0.5, ddx: -2.0, memory: 0.1 };
//! let r = residual(p, &j);
//! let by_hand = -2.0 + 2.0 * p.c() * 0.1 + 1.0 + p.alpha() + p.beta() + p.f0();
//! assert!((r - by_hand).abs() <= 1e-15);
//! // At rest at x = A the spring beats friction: the mass slips back towards 0.
//! assert_eq!(system::mode_at_rest(p, case.a(), 0.0), Mode::SlipNegative);
//! ```
//!
//! This crate knows nothing of solvers, ansatz functions or optimisers; it never prints and
//! never touches files. Every constructor validates and returns a [`ModelError`].
#![warn(missing_docs)]

mod error;
mod forcing;
mod jet;
mod law;
mod motion;
mod operators;
mod params;
mod sgn;
pub mod system;

pub use error::ModelError;
pub use forcing::{Forcing, Harmonic};
pub use jet::{Candidate, Jet};
pub use law::{DamperLaw, LawStructure, field_dependent, general};
pub use motion::{Event, EventKind, Mode, State};
pub use operators::{ZForm, ZJet, linear_operator, residual, residual_with_sign, sgn};
pub use params::{Case, Dimensional, DimensionalSpec, Params, Scaling};
pub use sgn::SgnSeries;
