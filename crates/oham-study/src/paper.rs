//! Paper mode: the three steps of §4 with the eq. (40) ansatz, the breakpoints and the printed
//! step-1 start taken from the published data ([`Published`]), handed to the optimiser's plan
//! driver ([`oham_optim::fit_plan`]) as data.

use crate::StudyError;
use crate::published::Published;
use oham_ansatz::{Ansatz, Eq40, InitialState};
use oham_model::Case;
use oham_optim::{
    Criterion, FitSettings, PiecewiseSolution, Quadrature, SegmentPlan, SegmentSetup, SgnRule,
    fit_plan,
};
use std::sync::Arc;

/// Which paper-mode variant to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PaperVariant {
    /// `ω` free on every segment (9 parameters each).
    OmegaFree,
    /// `ω` fixed at the given value on the first segment (the paper printed `ω = 1.17`
    /// exactly, which suggests it was fixed), free afterwards. The fixed `ω` is also the
    /// frequency of the Fourier rule for `sgn` on that segment (`SgnRule::Fourier`, eq. (38)).
    OmegaFixedFirst(f64),
}

/// Fit the eq. (40) ansatz on the published steps' intervals, from `case`'s initial
/// conditions. The first segment's multistart also starts from the printed step-1 parameters
/// ([`Published::printed_step1`]; without `ω` for [`PaperVariant::OmegaFixedFirst`]) — a
/// start, never a result; later segments get a warm start from the previous one when the
/// parameter kinds agree.
///
/// # Errors
/// [`StudyError::Ansatz`] for a bad fixed `ω` or `μ`; [`StudyError::Fit`] as [`fit_plan`].
pub fn paper_mode(
    case: &Case,
    published: &Published,
    variant: PaperVariant,
    settings: &FitSettings,
) -> Result<PiecewiseSolution, StudyError> {
    let mu = case.params().mu();
    let free: Arc<dyn Ansatz> = Arc::new(Eq40::new(mu).map_err(StudyError::ansatz("Eq40"))?);
    let (first, fourier_omega): (Arc<dyn Ansatz>, _) = match variant {
        PaperVariant::OmegaFree => (Arc::clone(&free), None),
        PaperVariant::OmegaFixedFirst(w) => (
            Arc::new(Eq40::with_fixed_omega(mu, w).map_err(StudyError::ansatz("Eq40"))?),
            Some(w),
        ),
    };
    let printed = published.printed_step1(variant == PaperVariant::OmegaFree);
    let breakpoints = published.breakpoints();
    let plan: Vec<SegmentPlan> = breakpoints[1..]
        .iter()
        .enumerate()
        .map(|(k, &t_end)| SegmentPlan {
            t_end,
            ansatz: Arc::clone(if k == 0 { &first } else { &free }),
            extra_starts: if k == 0 {
                printed.clone().into_iter().collect()
            } else {
                Vec::new()
            },
            fourier_omega: if k == 0 { fourier_omega } else { None },
        })
        .collect();
    fit_plan(case, breakpoints[0], &plan, settings)
        .map_err(StudyError::fit(format!("paper mode, {variant:?}")))
}

/// The least-squares problem of the paper's first step (eq. (40), `ω` free, on the first
/// published step's interval from `case`'s initial conditions, zero memory, exact `sgn`,
/// `quadrature`): what the benchmarks time and the solver comparisons start from (the printed
/// start is [`Published::printed_step1`]).
///
/// # Errors
/// [`StudyError::Ansatz`] for a bad `μ`.
pub fn step1_setup(
    case: &Case,
    published: &Published,
    quadrature: Quadrature,
) -> Result<(Eq40, SegmentSetup), StudyError> {
    let ansatz = Eq40::new(case.params().mu()).map_err(StudyError::ansatz("Eq40"))?;
    let [a, b] = published.steps[0].interval;
    let setup = SegmentSetup {
        params: *case.params(),
        start: InitialState {
            x0: case.a(),
            v0: case.v0(),
        },
        y0: 0.0,
        length: b - a,
        quadrature,
        sgn: SgnRule::Exact,
        criterion: Criterion::LeastSquares,
        fourier_omega: None,
        forcing: oham_model::Forcing::none(),
        t_start: 0.0,
    };
    Ok((ansatz, setup))
}
