//! **oham** — the Optimal Homotopy Asymptotic Method for Bingham (magnetorheological) damper
//! models, as one dependency: the layers re-exported, and the product layer a user of the
//! command-line tool works with — TOML configuration ([`config`]), the computations behind the
//! commands with serialisable results ([`run`]), their figures ([`plot`]), the reproduction of
//! the paper's §4 and Fig. 5 with its drift check ([`reproduction`]), and the robustness sweep
//! over random dampers ([`sweep`]), and a fit's closed forms in text, LaTeX, Python or
//! Mathematica ([`export`]), and the convergence study over ansatz families and tolerances
//! ([`convergence`]).
//!
//! The layers, arrows pointing one way: [`model`] (equation (29), parameters, operators) ←
//! [`reference`](mod@reference) (DOP853 and RK4 with exact Filippov stick–slip) and [`ansatz`] (closed-form
//! families with exact memory, eq. (40)) ← [`optim`] (`J = ∫R²`, Levenberg–Marquardt,
//! multistart, the segment driver through stick and slip) ← this crate ← the `oham` binary.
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
//! Library code never prints; the binary does.

pub use oham_ansatz as ansatz;
pub use oham_model as model;
pub use oham_optim as optim;
pub use oham_reference as reference;

pub mod config;
pub mod convergence;
mod error;
pub mod export;
pub mod plot;
pub mod reproduction;
pub mod run;
pub mod sweep;

pub use error::Error;
