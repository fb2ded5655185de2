//! The segment driver: fits segments in order and assembles a [`PiecewiseSolution`].
//!
//! How the drivers work — continuity, stick and slip, the default starts — is in the docs
//! of [`PiecewiseSolution`].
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
    MAX_PERIODS, PERIOD_REL_ERROR, REST_EXTRAPOLATION, RefineOutcome, RefineProgress,
    SNAP_EXTRAPOLATION, refine, refine_from, refine_observed,
};
pub use scan::SNAP_MIN;
pub use segment::base_point;
pub use settings::{FitSettings, RefineSettings};
pub use solution::{FittedSegment, Piece, PiecewiseSolution, StuckPiece};
