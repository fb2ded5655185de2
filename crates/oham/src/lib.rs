//! **oham** — the Optimal Homotopy Asymptotic Method for Bingham (magnetorheological) damper
//! models, as one dependency: the layers re-exported, and the product layer a user works with.
//!
//! | item | what it is for |
//! |---|---|
//! | [`config::Config`] | a validated TOML configuration (`Config::load`, `Config::from_toml`): the case, the interval, the `[fit]` settings ([`config::FitConfig`], [`config::AnsatzChoice`]) |
//! | [`run::simulate`], [`run::Simulation`] | the reference solution on a grid |
//! | [`run::fit`], [`run::FitReport`] | the OHAM approximation through stick and slip, compared with the reference |
//! | [`reference::Score`], [`reference::uniform_grid`] | the one scoring rule: max and RMS error against the reference on a grid |
//! | [`plot`] | the figures of a simulation or a fit (SVG) |
//! | [`export::export`] | a fit report's closed forms in text, LaTeX, Python or Mathematica |
//! | [`Error`] | the crate's one error type ([`Error::is_input`]: bad input or a failed computation) |
//!
//! The layers, arrows pointing one way: [`model`] (equation (29), parameters, operators) ←
//! [`reference`](mod@reference) (DOP853 and RK4 with exact Filippov stick–slip) and [`ansatz`] (closed-form
//! families with exact memory, eq. (40)) ← [`optim`] (`J = ∫R²`, Levenberg–Marquardt,
//! multistart, the segment driver through stick and slip) ← this crate. The studies (the
//! paper's reproduction, the robustness sweep, the convergence study) are the `oham-study`
//! crate; the `oham` command-line tool is `oham-cli`.
//!
//! ```
//! let cfg = oham::config::Config::from_toml(
//!     "[model]\nc = 0.1\nmu = 20.0\nalpha = 1.0\nbeta = 0.1\nf0 = 0.1\nA = 5.0\nv0 = 0.1\n\
//!      [time]\nt_end = 2.0\n",
//!     "example",
//! )?;
//! let sim = oham::run::simulate(&cfg, oham::run::Method::Dop853 { rtol: 1e-10 }, 0.5)?;
//! assert_eq!(sim.t, [0.0, 0.5, 1.0, 1.5, 2.0]);
//! assert_eq!(sim.x[0], 5.0);
//! # Ok::<(), oham::Error>(())
//! ```
//!
//! **Your own damper law.** Any type implementing [`model::DamperLaw`] (a restoring force, a
//! friction law, optionally a viscous term, a mass and the memory) goes through the reference
//! and the OHAM driver alike; here a friction that grows with the speed as `β + k tanh(|v|/v_s)`:
//!
//! ```
//! use oham::model::{Case, DamperLaw, State};
//! use oham::optim::{RefineSettings, refine_from};
//! use oham::reference::{Dop853, Problem};
//! use std::sync::Arc;
//!
//! #[derive(Clone)]
//! struct Tanh { beta: f64, k: f64, v_s: f64 }
//!
//! impl DamperLaw for Tanh {
//!     fn c(&self) -> f64 { 0.2 }
//!     fn mu(&self) -> f64 { 4.0 }
//!     fn restoring(&self, x: f64) -> f64 { x + 0.5 * x * x * x }
//!     fn restoring_slope(&self, x: f64) -> f64 { 1.0 + 1.5 * x * x }
//!     fn potential(&self, x: f64) -> f64 { 0.5 * x * x + 0.125 * x.powi(4) }
//!     fn friction(&self, s: f64) -> f64 { self.beta + self.k * (s / self.v_s).tanh() }
//!     fn friction_slope(&self, s: f64) -> f64 {
//!         self.k / self.v_s / (s / self.v_s).cosh().powi(2)
//!     }
//! }
//!
//! let law = Tanh { beta: 0.15, k: 0.1, v_s: 0.5 };
//! let ansatz = Arc::new(oham::ansatz::AnsatzBuilder::new(law.mu()).grid(2, &[1.0], &[1, 2, 3]).build()?);
//! let settings = RefineSettings { tol_per_length: 1e-9, ..RefineSettings::default() };
//! let start = State::new(2.0, 0.0, 0.0);
//! let oham = refine_from(&law, 0.0, start, 5.0, ansatz, &settings)?;
//! // The reference with the same law (the problem supplies the initial state and interval).
//! let problem = Problem::new(Case::new(*Case::PAPER.params(), 2.0, 0.0)?, 0.0, 5.0)?;
//! let reference = Dop853::new(1e-12, 1e-12)?.solve_with_law(&problem, &law)?;
//! let score = oham::reference::Score::against(
//!     |t| Ok::<_, Box<dyn std::error::Error>>(oham.eval(t)?.x),
//!     &reference,
//!     oham::reference::uniform_grid(0.0, 5.0, 100),
//! )?;
//! assert!(score.max_abs < 1e-4, "{}", score.max_abs);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Library code never prints; the binary does.

pub use oham_ansatz as ansatz;
pub use oham_forced as forced;
pub use oham_identify as identify;
pub use oham_model as model;
pub use oham_optim as optim;
pub use oham_reference as reference;

pub mod config;
mod error;
pub mod export;
pub mod plot;
pub mod response;
pub mod run;

pub use error::Error;
