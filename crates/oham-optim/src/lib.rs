//! # oham-optim — OHAM's convergence-control parameters, by minimising the residual
//!
//! OHAM writes the approximation `x̄(t; p)` in closed form with free parameters `p`
//! (`C1..C7, λ, ω` for eq. (40)) and chooses them by minimising the squared residual of the
//! **original** equation (29) — eqs. (25)–(27). This crate does that, segment by segment, for
//! any ansatz ([`oham_ansatz::Ansatz`]) and any damper law ([`oham_model::DamperLaw`]), and never
//! looks at a numerical solution while fitting.
//!
//! ## Public API
//! - **Drivers** (a whole interval): [`refine`] / [`refine_from`] / [`refine_observed`]
//!   (breakpoints found automatically, [`RefineSettings`], [`RefineOutcome`],
//!   [`RefineProgress`]; for a conservative law one period, repeated: [`PERIOD_REL_ERROR`],
//!   [`MAX_PERIODS`]); [`fit_breakpoints`] / [`fit_plan`] / [`fit_plan_from`] (given
//!   breakpoints, [`SegmentPlan`], [`validate_breakpoints`]; the paper's three steps are
//!   `oham_study::paper`).
//!   Per-segment settings: [`FitSettings`] (with [`FitSettings::forcing`] an external force
//!   `F(t)`: the forced eq. (29) + F, stuck pieces ending at the reference's break-away times;
//!   [`PiecewiseSolution`], "Under forcing").
//! - **The result**: [`PiecewiseSolution`] (evaluate anywhere; implements
//!   [`oham_model::Candidate`]) made of [`Piece`]s — [`FittedSegment`], [`StuckPiece`] — with
//!   events, [`Termination`] and [`FitStats`].
//! - **One segment**: [`SegmentSetup`] → [`SegmentProblem`] (the criterion [`Criterion`], the
//!   sign rule [`SgnRule`], the [`Quadrature`]); [`cost_of_candidate`],
//!   [`cost_of_candidate_fourier`] score any candidate with the same `J`.
//! - **Local solvers**: [`fit_local`] on a segment problem, [`least_squares`] on any
//!   [`LeastSquaresProblem`]; settings [`LocalSettings`], [`Method`]; the argmin solvers
//!   [`LevenbergMarquardt`] and [`GaussNewtonQr`] on [`LocalProblem`] / [`LocalState`];
//!   outcomes [`LocalFit`], [`LeastSquaresFit`].
//! - **Multistart**: [`multistart`], [`multistart_lazy`] ([`Multistart`], [`SplitMix64`],
//!   [`MultiFit`]); [`base_point`] of the generated starts.
//! - **After the fit**: [`defect_error_estimate`] ([`ErrorEstimate`]). Errors: [`OptimError`].
//! - Also: [`ExpBasis`] (a small exact-memory ansatz for tests), [`to_internal`] / [`to_params`]
//!   (the log coordinates of rates and frequencies) and the constants [`ROOT_REL`],
//!   [`RESOLUTION_FACTOR`], [`SNAP_MIN`], [`SNAP_EXTRAPOLATION`], [`REST_EXTRAPOLATION`],
//!   [`MAX_NODES`], [`MAX_PANELS`].
//!
//! Every item has one path: the crate root.
//!
//! ## Example
//! Refined mode on the paper's case: segments are fitted left to right, each accepted once
//! `J/L` meets the tolerance, so the whole solution meets it too.
//!
//! ```
//! use oham_ansatz::{Ansatz, Eq40};
//! use oham_model::{Candidate, Case};
//! use oham_optim::{RefineSettings, refine};
//! use std::sync::Arc;
//!
//! let case = Case::PAPER;
//! let ansatz: Arc<dyn Ansatz> = Arc::new(Eq40::new(case.params().mu())?);
//! let settings = RefineSettings::default();
//! let solution = refine(&case, 0.0, 0.5, ansatz, &settings)?;
//! assert_eq!(solution.interval(), (0.0, 0.5));
//! // Σ J_k ≤ tol · Σ L_k (each segment met J_k ≤ tol · L_k; rounding of the sum aside).
//! assert!(solution.total_cost() <= settings.tol_per_length * 0.5 * (1.0 + 1e-9));
//! // The initial conditions hold by construction (eq. (40) eliminates them).
//! let start = solution.jet(0.0);
//! assert!((start.x - case.a()).abs() <= 1e-12 && (start.dx - case.v0()).abs() <= 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## How it works
//! - **The functional** (`functional.rs`): on a segment `[t_k, t_k + L]` (local time `s`),
//!   `R(s) = x̄'' + 2c·y + x̄ + αx̄³ + β·sgn(x̄') + f0` (any law: its
//!   [`DamperLaw::residual_with_sign`](oham_model::DamperLaw::residual_with_sign)),
//!   `y(s) = y_k e^{−μs} + m(s)` with `m` the ansatz's exact in-segment memory (26).
//!   `J = ∫0^L R² ds` (25) by composite Gauss–Legendre; residual vector `r_i = √w_i R(s_i)`, so
//!   `‖r‖² = J`. The sign is exact ([`SgnRule::Exact`], default) or the paper's Fourier route
//!   ([`SgnRule::Fourier`]). The Jacobian is analytic. Collocation and Galerkin
//!   ([`Criterion`]) are square systems built from the same pieces. `λ, ω > 0` by optimising
//!   `ln λ`, `ln ω` ([`to_internal`]), both kept below the quadrature's resolution bound
//!   ([`SegmentProblem::upper`]).
//! - **Local solvers** (`local/`): Levenberg–Marquardt (default) and Gauss–Newton, one file
//!   each, both argmin [`Solver`](argmin::core::Solver)s taking their step by faer's
//!   column-pivoted QR (never `JᵀJ`) and accepting only decreasing steps.
//! - **Multistart** (`multistart.rs`): deterministic starts (SplitMix64 seeded by the start
//!   index), run with rayon, best by cost with ties to the lowest index: bit-identical on any
//!   thread count.
//! - **Drivers** (`piecewise/`): segment `k` starts from the previous approximation's
//!   `(x, x', y)` at its end, so `x`, `x'` are continuous by construction; where the
//!   approximation comes to rest and friction holds it, the exact stuck motion follows.
//!
//! What the fits show on the paper's case, and why the error grows along `[0, 10]`, is in
//! `docs/method.md` ("Notes on the fits"); the numbers are generated
//! (`docs/reproduction/report.md`, `docs/performance/perf.md`).
//!
//! ## Invariants
//! This crate never prints, never touches files, never uses a global RNG, and knows nothing of
//! the reference solver (a dev-dependency used only to *measure* in tests).
#![warn(missing_docs)]

mod error;
mod estimate;
mod expbasis;
mod functional;
mod local;
mod multistart;
mod names;
mod piecewise;
mod quadrature;

pub use error::OptimError;
pub use estimate::{ErrorEstimate, defect_error_estimate};
pub use expbasis::ExpBasis;
pub use functional::{
    Criterion, RESOLUTION_FACTOR, ROOT_REL, SegmentProblem, SegmentSetup, SgnRule,
    cost_of_candidate, cost_of_candidate_fourier, to_internal, to_params,
};
pub use local::{
    FitStats, GaussNewtonQr, LeastSquaresFit, LeastSquaresProblem, LevenbergMarquardt, LocalFit,
    LocalProblem, LocalSettings, LocalState, Method, Termination, TrustRegionLm, fit_local,
    least_squares,
};
pub use multistart::{
    MultiFit, Multistart, Screen, SplitMix64, multistart, multistart_lazy, multistart_screened,
};
pub use piecewise::{
    FitSettings, FittedSegment, MAX_PERIODS, PERIOD_REL_ERROR, Piece, PiecewiseSolution,
    REST_EXTRAPOLATION, RefineOutcome, RefineProgress, RefineSettings, SNAP_EXTRAPOLATION,
    SNAP_MIN, SegmentPlan, StuckPiece, base_point, fit_breakpoints, fit_plan, fit_plan_from,
    refine, refine_from, refine_observed, validate_breakpoints,
};
pub use quadrature::{MAX_NODES, MAX_PANELS, Quadrature};
