//! # oham-reference — numerical reference solutions of the Bingham damper
//!
//! Every OHAM approximation of the damper is judged against the solutions of this crate, so
//! they are computed with a method whose accuracy is *shown* (see `tests/`), not assumed.
//!
//! ## Public API
//! - [`Problem`]: the damper's local system with its initial state on `[t0, t_end]`
//!   ([`Problem::new`] from a `Case`), optionally under an external force
//!   ([`Problem::with_forcing`], an `oham_model::Forcing`: harmonics, a force record, a ground
//!   acceleration). [`Dop853`] solves forced problems (non-autonomous, with break-away events
//!   from `oham_model::system::break_away` and steps ending on a record's sample times);
//!   [`Rk4`] refuses them ([`ReferenceError::Unsupported`]).
//! - Methods: [`Dop853`] (adaptive, the reference) and [`Rk4`] (fixed step, as in the paper's
//!   §4); `solve` (the paper's law) or `solve_with_law` (any `oham_model::DamperLaw`).
//! - [`Solution`]: dense output (`state_at`, `mode_at`, `final_state`), the switching
//!   [`Event`]s of kind [`EventKind`], work counters [`Stats`].
//! - [`Score`], [`uniform_grid`]: the one scoring rule every command, study, benchmark and
//!   test uses — max and RMS error of an approximation against a solution on a grid.
//! - Errors: [`ReferenceError`]. A runnable example is at the end of this page.
//!
//! ## The equation as a local system
//! The dimensionless damper (29)–(30),
//!
//! ```text
//! x'' + 2c ∫0^t μ e^{−μ(t−τ)} x'(τ) dτ + x + α x³ + β sgn(x') + f0 = 0,   x(0) = A, x'(0) = v0,
//! ```
//!
//! becomes memory-free with `y(t) = ∫0^t μ e^{−μ(t−τ)} x'(τ) dτ` (so `y' = μ(x' − y)`, `y(0) = 0`):
//!
//! ```text
//! x' = v,   v' = −2c y − x − α x³ − β sgn(v) − f0,   y' = μ (v − y)          (oham_model::system)
//! ```
//!
//! A [`Problem`] is this system with its initial state on `[t0, t_end]`; a method
//! ([`Dop853`], [`Rk4`]) turns it into a [`Solution`]. Problem, method and solution are kept
//! apart. The dimensional equation (10)–(11) maps to this form through
//! `oham_model::Dimensional`.
//!
//! ## Friction: reversal, stick and slip (Filippov)
//! The right-hand side jumps by `2β` across `v = 0`. Away from it each slip direction
//! `s = sgn v = ±1` has a smooth (polynomial) field, which the methods integrate; the switching
//! surface is handled exactly:
//!
//! - **Event location.** After every step the solver looks for a zero of `s·v` on the step's
//!   dense output (16 samples, then Brent's method to machine precision) and *retakes* the
//!   step so that it ends there: the length is the zero of the retaken step's own end
//!   velocity, found by Newton's method safeguarded by bisection. The event state has `v = 0`
//!   exactly; the event time is located to machine precision on the discrete solution, so its
//!   accuracy is that of the solution (≈1e-13–1e-12 at rtol = 1e-12).
//! - **Stick or reverse.** With the holding force `F = x + αx³ + f0 + 2c y`: if `|F| ≤ β`
//!   (`oham_model::system::can_hold`) friction holds the mass — Filippov's sliding mode on
//!   `v = 0` — and the solver enters **stick**: `x' = 0, v = 0, y' = −μ y`. Otherwise the mass
//!   **reverses** and slips in the direction `−sgn F`. A start at `v0 = 0` is decided the same
//!   way (`oham_model::system::mode_at_rest`).
//! - **Stick is solved in closed form.** `x = x_s`, `y = y_s e^{−μ(t−t_s)}`, so
//!   `F(t) = G + 2c y_s e^{−μ(t−t_s)}` with `G = x_s + αx_s³ + f0`. If `|G| ≤ β` the mass
//!   stays for good; otherwise it **slips** at
//!   `t_slip = t_s + ln(2c y_s / (β sgn G − G)) / μ`, in the direction `−sgn G`.
//!   No steps are taken in stick: no chattering, and the step count does not grow with the
//!   length of a stick phase.
//! - **Creeping at the edge of the stick band.** When the mass creeps towards a rest point
//!   with `|G| → β`, a slip starts with `v' = 0` and the sign of `v'` is rounding noise. If `v`
//!   turns against the slip direction at once (neither field leaves `v = 0`, Filippov's
//!   sliding case up to rounding), the mass is held and released only once `|F|` exceeds `β`
//!   by a margin of 64 ulps of `F`'s terms, so that the next slip is resolvable. Event times in
//!   such creeping phases are ill-conditioned (the trajectory is not).
//!
//! Every event is reported ([`Event`]) with its time, [`EventKind`] (`reversal`, `stick`,
//! `slip`) and state.
//!
//! ## Methods
//! - [`Dop853`]: Hairer's Dormand–Prince 8(5,3) with his step-size control and 7th-order
//!   dense output. Error norm (Hairer's scaled RMS with the 5th/3rd-order estimators
//!   `err5`, `err3`), `sk_i = atol + rtol·max(|y_i|, |ŷ_i|)`:
//!   `err = |h| Σ(err5_i/sk_i)² / √(3 (Σ(err5_i/sk_i)² + 0.01 Σ(err3_i/sk_i)²))`, accept if
//!   `err ≤ 1`. Defaults: `safe = 0.9`, step ratio in `[0.333, 6]`, `h_max = t_end − t0`,
//!   initial step by Hairer's `HINIT`, at most 100 000 steps.
//! - [`Rk4`]: classical RK4 with a fixed step `h`, as in the paper's §4 (Fig. 5): *plain*
//!   (sgn evaluated in the stages; order ≤ 2 at reversals, chatters at rest) or
//!   *switch-aware* (the event logic above; order 4).
//!
//! ## What the tests show
//! On the paper's case (`Case::PAPER`, `[0, 10]`, rtol = atol = 1e-12) `x(t)` is accurate to
//! better than 1e-9 everywhere (`tests/convergence.rs`: tolerance proportionality against
//! 1e-14, and an independent Richardson-extrapolated switch-aware RK4). Exact solutions: the
//! Coulomb oscillator (event times and rest position to 1e-10), the linear viscoelastic
//! system (matrix exponential). The energy balance `E(t) + ∫0^t (β|v| + 2c y²) = E(0)` holds
//! to 1e-9 for random parameters; stick followed by slip is checked against an independent
//! integrator.
//!
//! ## Example
//! ```
//! use oham_model::Case;
//! use oham_reference::{Dop853, EventKind, Problem};
//!
//! let problem = Problem::new(Case::PAPER, 0.0, 10.0)?;
//! let solution = Dop853::new(1e-12, 1e-12)?.solve(&problem)?;
//! let x = solution.state_at(3.5)?.x;
//! assert!(x.is_finite());
//! // On [0, 10] the paper's case only reverses; it never sticks.
//! assert!(solution.events().iter().all(|e| e.kind == EventKind::Reversal));
//! # Ok::<(), oham_reference::ReferenceError>(())
//! ```
//!
//! This crate depends on `oham-model` only; it never prints and never touches files. Every
//! failure is a [`ReferenceError`].
#![warn(missing_docs)]

mod dop853;
mod dop853_coefficients;
mod error;
mod events;
mod forced;
mod problem;
mod rk4;
mod score;
mod solution;

pub use dop853::Dop853;
pub use error::ReferenceError;
pub use problem::Problem;
pub use rk4::Rk4;
pub use score::{Score, uniform_grid};
pub use solution::{Event, EventKind, Solution, Stats};
