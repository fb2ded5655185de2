//! The segment driver: fits segments in order and assembles a [`PiecewiseSolution`].
//!
//! Segment `k` covers `[t_k, t_{k+1}]` and is fitted in local time `s = t − t_k`. It starts
//! from the state of the **previous segment's approximation** at its end —
//! `x_k = x̄_{k−1}(L_{k−1})`, `v_k = x̄'_{k−1}(L_{k−1})`, `y_k = y_{k−1}(L_{k−1})` — never from a
//! numerical solution. The ansatz satisfies `x̄(0) = x_k`, `x̄'(0) = v_k` exactly, so `x` and
//! `x'` are continuous at every breakpoint by construction, and the memory is carried as
//! `y(s) = y_k e^{−μ s} + m(s)`.
//!
//! ## Stick and slip
//! A Bingham damper stops and holds: once the approximation's own velocity reaches zero at a
//! state `(x_s, y_s)` where friction can hold it — the Filippov test
//! `|x_s + αx_s³ + f0 + 2c·y_s| ≤ β` of [`oham_model::system::can_hold`], applied to the
//! approximation, never to a numerical solution — the next piece is the exact stuck motion
//! ([`StuckPiece`]): `x = x_s`, `x' = 0`, `y = y_s e^{−μ(t−t_s)}`, up to the closed-form slip
//! time of [`oham_model::system::slip_time`] (the formula the reference solver uses) or the end
//! of the interval. On a stuck piece the residual of (29) is zero in Filippov's sense: at
//! `x' = 0` the sign is set-valued, `sgn(0) ∈ [−1, 1]`, and the value `−F/β` makes `R = 0`; so
//! `J` counts the piece as 0. After a slip, and at every reversal, the next segment starts
//! from rest; a start at rest slips in the direction `−sgn F` of the net force (the
//! reference's rule, [`oham_model::system::mode_at_rest`]), and only starts whose motion leaves
//! rest in that direction are tried (all of them if none does). Where a fitted segment from rest
//! first creeps the other way (right after a slip, where `x''(0) = 0`, by amounts at the fit's
//! resolution), that creep is not a reversal: neither the driver's snapping nor
//! [`PiecewiseSolution::events`] counts it.
//!
//! ## Default starting point
//! The base of the generated starts ([`mod@crate::multistart`]) is: coefficients 0; rate
//! `λ = FitSettings::rate_guess` (default 0.3); frequency from first-order harmonic balance of
//! the undamped Duffing oscillator at the segment's energy amplitude `a`:
//! `ω = √(1 + ¾ α a²)`, `a` solving `a²/2 + α a⁴/4 = v_k²/2 + x_k²/2 + α x_k⁴/4` (for `α ≤ 0`
//! or a non-positive radicand, `ω = 1`). A warm start — the previous segment's parameters,
//! when its ansatz has the same parameter kinds — is added as an extra start.
//!
//! ## Where things are
//! - `settings.rs`: [`FitSettings`] (one segment fit) and [`RefineSettings`] (the refined driver).
//! - `solution.rs`: what a driver returns — [`FittedSegment`], [`StuckPiece`], [`Piece`],
//!   [`PiecewiseSolution`] — and the assembly that builds it (pieces, events, the stuck motion).
//! - `segment.rs`: fitting one segment by multistart ([`base_point`] for its starts).
//! - `scan.rs`: the one scan of a fitted velocity `x̄'` (400 samples, then bisection) that finds
//!   reversals, the last sign change and the direction a segment leaves rest in.
//! - `plan.rs`: the plan driver ([`fit_plan`], [`fit_plan_from`], [`fit_breakpoints`]).
//! - `refine.rs`: the refined driver ([`refine`], [`refine_from`], [`refine_observed`]).

mod plan;
mod refine;
mod scan;
mod segment;
mod settings;
mod solution;

pub use plan::{SegmentPlan, fit_breakpoints, fit_plan, fit_plan_from, validate_breakpoints};
pub use refine::{
    REST_EXTRAPOLATION, RefineOutcome, RefineProgress, SNAP_EXTRAPOLATION, refine, refine_from,
    refine_observed,
};
pub use scan::SNAP_MIN;
pub use segment::base_point;
pub use settings::{FitSettings, RefineSettings};
pub use solution::{FittedSegment, Piece, PiecewiseSolution, StuckPiece};
