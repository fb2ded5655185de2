//! # oham-optim (in progress)
#![warn(missing_docs)]

mod error;
pub mod expbasis;
pub mod functional;
pub mod lm;
pub mod multistart;
pub mod paper;
pub mod piecewise;
pub mod quadrature;

pub use error::OptimError;
pub use expbasis::ExpBasis;
pub use functional::{
    Criterion, SegmentProblem, SegmentSetup, SgnRule, cost_of_candidate, cost_of_candidate_fourier,
};
pub use lm::{FitStats, LevenbergMarquardt, LmSettings, LocalFit, Termination, fit_local};
pub use multistart::{MultiFit, Multistart, SplitMix64, multistart};
pub use paper::{PAPER_BREAKPOINTS, PRINTED_STEP1, PaperVariant, paper_mode};
pub use piecewise::{
    FitSettings, FittedSegment, PiecewiseSolution, RefineSettings, SegmentPlan, fit_breakpoints,
    fit_plan, refine, validate_breakpoints,
};
pub use quadrature::Quadrature;
