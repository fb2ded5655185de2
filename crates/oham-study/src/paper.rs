//! Paper mode: the three steps of §4 with the eq. (40) ansatz.

use crate::error::OptimError;
use crate::piecewise::{FitSettings, PiecewiseSolution, SegmentPlan, fit_plan};
use oham_ansatz::{Ansatz, Eq40};
use oham_model::Case;
use std::sync::Arc;

/// The paper's breakpoints: `[0, 7/2]`, `[7/2, 7]`, `[7, 10]` (§4).
pub const PAPER_BREAKPOINTS: [f64; 4] = [0.0, 3.5, 7.0, 10.0];

/// The paper's printed step-1 parameters `[C1, …, C7, λ, ω]` (§4, above eq. (41)). Used only
/// as an extra *start* of the first segment's multistart, never as a result.
pub const PRINTED_STEP1: [f64; 9] = [
    -8.3835528344,
    0.4059363155,
    9.8101433224,
    12.7300955924,
    -8.3640772984,
    -14.6926248464,
    -15.2775231617,
    0.4221369200,
    1.17,
];

/// Which paper-mode variant to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PaperVariant {
    /// `ω` free on every segment (9 parameters each).
    OmegaFree,
    /// `ω` fixed at the given value on the first segment (the paper printed `ω = 1.17`
    /// exactly, which suggests it was fixed), free afterwards.
    OmegaFixedFirst(f64),
}

/// Fit the eq. (40) ansatz on the paper's three segments, from `case`'s initial conditions.
/// The first segment's multistart also starts from [`PRINTED_STEP1`] (minus `ω` for
/// [`PaperVariant::OmegaFixedFirst`]); later segments get a warm start from the previous one
/// when the parameter kinds agree.
///
/// # Errors
/// As [`fit_plan`]; [`OptimError::Ansatz`] for a bad fixed `ω` or `μ`.
pub fn paper_mode(
    case: &Case,
    variant: PaperVariant,
    settings: &FitSettings,
) -> Result<PiecewiseSolution, OptimError> {
    let mu = case.params().mu();
    let free: Arc<dyn Ansatz> = Arc::new(Eq40::new(mu)?);
    let (first, printed): (Arc<dyn Ansatz>, Vec<f64>) = match variant {
        PaperVariant::OmegaFree => (Arc::clone(&free), PRINTED_STEP1.to_vec()),
        PaperVariant::OmegaFixedFirst(w) => (
            Arc::new(Eq40::with_fixed_omega(mu, w)?),
            PRINTED_STEP1[..8].to_vec(),
        ),
    };
    let fourier_omega = match variant {
        PaperVariant::OmegaFree => None,
        PaperVariant::OmegaFixedFirst(w) => Some(w),
    };
    let plan = vec![
        SegmentPlan {
            t_end: PAPER_BREAKPOINTS[1],
            ansatz: first,
            extra_starts: vec![printed],
            fourier_omega,
        },
        SegmentPlan {
            t_end: PAPER_BREAKPOINTS[2],
            ansatz: Arc::clone(&free),
            extra_starts: Vec::new(),
            fourier_omega: None,
        },
        SegmentPlan {
            t_end: PAPER_BREAKPOINTS[3],
            ansatz: free,
            extra_starts: Vec::new(),
            fourier_omega: None,
        },
    ];
    fit_plan(case, PAPER_BREAKPOINTS[0], &plan, settings)
}
