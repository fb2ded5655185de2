//! # oham-optim — convergence-control parameters by minimising the residual
//!
//! OHAM writes the approximation `x̄(t; p)` in closed form with free parameters `p`
//! (`C1..C7, λ, ω` for eq. (40)) and chooses them by minimising the squared residual of the
//! **original** equation (29) — eqs. (25)–(27). This crate does exactly that, segment by
//! segment, and never looks at a numerical solution while fitting.
//!
//! ## A short tour
//! - [`functional`]: on a segment `[t_k, t_k + L]` (local time `s`),
//!   `R(s) = x̄'' + 2c·y + x̄ + αx̄³ + β·sgn(x̄') + f0`, `y(s) = y_k e^{−μs} + m(s)` with `m` the
//!   ansatz's exact in-segment memory (26). `J = ∫0^L R² ds` (25) by composite Gauss–Legendre
//!   ([`Quadrature`], default 16 panels × 8 nodes); residual vector `r_i = √w_i R(s_i)`, so
//!   `‖r‖² = J`. [`SgnRule::Exact`] (default) or the paper's Fourier route [`SgnRule::Fourier`]
//!   (phase `−sgn(x_k)·S_n(ωs)`, documented there). Analytic Jacobian
//!   `∂R/∂p = ∂x̄'' + 2c ∂m + (1 + 3αx̄²) ∂x̄` (the exact sgn contributes nothing away from
//!   switches). The collocation and Galerkin criteria of §2 ([`Criterion`]) are square
//!   systems built from the same pieces. [`cost_of_candidate`] scores any
//!   [`oham_model::Candidate`] — e.g. the paper's printed (41)–(43) — with the same `J`.
//! - [`lm`], [`gn`]: two local solvers, both [`argmin::core::Solver`]s generic over any
//!   [`LeastSquaresProblem`] (argmin `Operator` + `Jacobian` on nalgebra; [`least_squares`]
//!   runs either, [`Method`] chooses; tested on NIST's certified Misra1a and Thurber): the
//!   default Levenberg–Marquardt, and Gauss–Newton with a QR step and a backtracking line
//!   search that accepts only decreasing steps. LM's step
//!   = least-squares solution of `[J; √μ D] δ = [−r; 0]` by faer's column-pivoted QR (`JᵀJ` is
//!   never formed), Moré scaling `D`, Nielsen damping, only decreasing steps accepted, typed
//!   [`Termination`], [`FitStats`]. `λ, ω > 0` by optimising `ln λ`, `ln ω`
//!   ([`functional::to_internal`]); both are also kept below the quadrature's resolution
//!   bound `κ N/L` ([`SegmentProblem::upper`]) — without it the fit hides boundary layers
//!   between the nodes.
//! - [`mod@multistart`]: deterministic starts (SplitMix64 seeded by the start index), run with
//!   rayon, best by cost with ties to the lowest index: bit-identical on any thread count.
//! - [`piecewise`]: the segment driver. Segment `k` starts from the previous approximation's
//!   `(x, x', y)` at its end, so `x`, `x'` are continuous by construction;
//!   [`PiecewiseSolution`] evaluates anywhere and implements `Candidate`. [`fit_plan`] /
//!   [`fit_breakpoints`] for given breakpoints, [`paper_mode`] for the paper's three steps,
//!   [`refine`] for automatic segmentation (breakpoints at the approximation's velocity
//!   reversals, halving while `J/L` is above tolerance, warm starts).
//! - [`ExpBasis`]: a small exponential-basis ansatz with exact memory, for tests.
//!
//! ## What the fits show on the paper's case
//! The numbers behind these statements are generated, not quoted here:
//! `docs/reproduction/report.md` (by `cargo xtask reproduce`, checked in CI by
//! `reproduce --check`) and `docs/performance/perf.md`; the `explore` example
//! (`cargo run --release -p oham-optim --example explore -- MODE`) reruns each experiment.
//! - On `[0, 3.5]` the eq. (40) family has many local minima of `J`. The paper's printed
//!   step-1 parameters are **not** a stationary point of `J`: LM started there descends a
//!   long way, and the multistart finds lower minima still — yet those fits are far from the
//!   true solution (max errors of order one) while the printed (41), with the larger `J`,
//!   stays closer. One segment of length 3.5 holds about 4.5 half-swings; nine parameters
//!   cannot make `R` small there, and a least-squares residual that is not small does not
//!   bound the error.
//! - Collocation and Galerkin from generic starts find many spurious roots (criterion ≈ 0,
//!   `∫R²` large); the multistart therefore ranks roots by `∫R²`. Whether a square system was
//!   solved at all is tested against the size of its terms
//!   ([`SegmentProblem::is_root`]) and reported ([`FittedSegment::solved`]); an unsolved one
//!   is never labelled converged ([`Termination::Unsolved`]). In refined mode, Galerkin from
//!   generic starts does not meet the tolerance: segments shrink until the driver stops with
//!   [`OptimError::ToleranceNotMet`] near the first velocity reversal; started from the
//!   least-squares fit ([`FitSettings::seed_from_least_squares`]) it proceeds (`explore
//!   galerkin`, with `SEED=1`).
//! - Refined mode with default settings puts breakpoints at velocity reversals — where the
//!   true `x''` jumps by `2β` and no smooth ansatz can follow — and stays well inside
//!   `max |x̄ − x_ref| ≤ 1e-3` on `[0, 10]`. Across tolerances, multistart counts and initial
//!   dampings the refined error moves by about an order of magnitude: most short fits end on
//!   the iteration cap in a flat valley with `J/L` far below tolerance, and which point of the
//!   valley they stop at moves the transported error (next section).
//!
//! ## How the error grows along `[0, 10]`, and why
//! In refined mode the maximum error on each unit interval `[k, k+1]` (printed by `TOL=…
//! explore refine 4`) grows along the interval at every tolerance, roughly linearly after
//! the first swings, and is not monotone at tight tolerances.
//!
//! The error **accumulates**: each segment starts from the previous approximation's end
//! state, so the state error it inherits is never corrected — the driver integrates the
//! equation piecewise, like a one-step method, and the global error is the sum of the local
//! defects, each transported by the dynamics to later times. The damper is weakly
//! dissipative (`c = 0.1`, Coulomb friction `β = 0.1`), so transported errors are not damped
//! away, and the cubic spring makes the frequency depend on the amplitude, so an amplitude
//! error turns into a phase error that grows in proportion to the elapsed time. Hence the
//! roughly linear growth, not exponential growth. The defects of different segments have
//! different signs, so at tight tolerances they partly cancel and the growth is not
//! monotone. In paper mode the same mechanism acts, but the first segment's error is already
//! of order one.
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
mod paper;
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
    LocalProblem, LocalSettings, LocalState, Method, Termination, fit_local, least_squares,
};
pub use multistart::{MultiFit, Multistart, SplitMix64, multistart, multistart_lazy};
pub use paper::{PAPER_BREAKPOINTS, PRINTED_STEP1, PaperVariant, paper_mode};
pub use piecewise::{
    FitSettings, FittedSegment, Piece, PiecewiseSolution, REST_EXTRAPOLATION, RefineOutcome,
    RefineProgress, RefineSettings, SNAP_EXTRAPOLATION, SNAP_MIN, SegmentPlan, StuckPiece,
    base_point, fit_breakpoints, fit_plan, fit_plan_from, refine, refine_from, refine_observed,
    validate_breakpoints,
};
pub use quadrature::{MAX_NODES, MAX_PANELS, Quadrature};
