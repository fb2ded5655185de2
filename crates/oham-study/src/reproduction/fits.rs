//! Stage 3: our own OHAM fits by the optimiser crate, all on the same case and functional:
//!
//! - `paper-segments`: the paper's breakpoints 0, 3.5, 7, 10, eq. (40) with ω free;
//! - `paper-segments-omega-fixed`: the same with ω fixed at the paper's 1.17 on the first step;
//! - `refined`: `oham_optim::refine` with its default settings (automatic segmentation);
//! - `collocation`, `galerkin`: the paper's breakpoints, the other two criteria of §2.
//!
//! The paper's printed step-1 parameters are given to the step-1 multistart as one extra
//! *start* (the optimiser still has to minimise J from there and from its generated starts):
//! every fit on the paper's steps is [`crate::paper::paper_mode`].

use crate::StudyError;
use crate::paper::{PaperVariant, paper_mode};
use crate::published::Published;
use oham_ansatz::{Ansatz, Eq40};
use oham_model::Case;
use oham_optim::{Criterion, FitSettings, PiecewiseSolution, RefineSettings, SgnRule, refine};
use std::sync::Arc;

/// Terms of the sgn series in the `paper-segments-fourier` fit (the paper prints "…").
pub const FOURIER_TERMS: usize = 5;

/// A fitted segment, as the reproduction reports it.
pub struct FitSegment {
    /// `[a, b]`.
    pub interval: [f64; 2],
    /// J = ∫_a^b R².
    pub j: f64,
    /// The criterion's own residual `‖r‖²` (equals `j` for least squares).
    pub criterion_cost: f64,
    /// Whether the criterion was solved (`oham_optim::FittedSegment::solved`).
    pub solved: bool,
    /// Parameters by name, in the ansatz's order.
    pub params: Vec<(String, f64)>,
    /// Local-solver work on this segment (iterations, residual evaluations) and termination.
    pub work: String,
}

/// One fit: its name, how to evaluate it and its segments.
pub struct FitRun {
    /// Machine name (the `name` key of `fig5.json`).
    pub name: &'static str,
    /// In words.
    pub description: String,
    /// `"least-squares"`, `"collocation"` or `"galerkin"` (the criterion's name).
    pub criterion: String,
    /// The piecewise solution.
    pub solution: PiecewiseSolution,
    /// Segments in order.
    pub segments: Vec<FitSegment>,
    /// Wall-clock seconds of this fit.
    pub seconds: f64,
}

impl FitRun {
    /// x̄(t) (NaN outside the fitted interval).
    pub fn x(&self, t: f64) -> f64 {
        self.solution.eval(t).map(|j| j.x).unwrap_or(f64::NAN)
    }
}

fn describe(
    name: &'static str,
    description: String,
    criterion: Criterion,
    sol: PiecewiseSolution,
    seconds: f64,
) -> FitRun {
    let segments = sol
        .segments()
        .iter()
        .map(|s| {
            let (a, b) = s.interval();
            let st = s.stats();
            FitSegment {
                interval: [a, b],
                j: s.cost(),
                criterion_cost: s.criterion_cost(),
                solved: s.solved(),
                params: s.named_params(),
                work: format!(
                    "best start (#{}) ended {:?}; all starts together: {} iterations, {} residual evaluations",
                    s.best_start(),
                    s.termination(),
                    st.iterations,
                    st.residual_evals
                ),
            }
        })
        .collect();
    FitRun {
        name,
        description,
        criterion: criterion.to_string(),
        solution: sol,
        segments,
        seconds,
    }
}

/// Run every fit on `case`, with the published steps giving the breakpoints.
pub fn run(case: &Case, published: &Published) -> Result<Vec<FitRun>, StudyError> {
    let mu = case.params().mu();
    let bps = published.breakpoints();
    let t0 = bps[0];
    let t1 = bps[bps.len() - 1];
    let bp_text = bps
        .iter()
        .map(|b| b.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let free: Arc<dyn Ansatz> = Arc::new(Eq40::new(mu).map_err(StudyError::ansatz("Eq40"))?);
    let omega1 = published.steps[0].omega;
    let fixed = PaperVariant::OmegaFixedFirst(omega1);
    let paper = |variant, settings: &FitSettings| paper_mode(case, published, variant, settings);
    let mut out = Vec::new();
    let settings = FitSettings::default();

    let t = std::time::Instant::now();
    let sol = paper(PaperVariant::OmegaFree, &settings)?;
    out.push(describe(
        "paper-segments",
        format!("eq. (40), least squares, breakpoints {bp_text}, ω free"),
        Criterion::LeastSquares,
        sol,
        t.elapsed().as_secs_f64(),
    ));

    let t = std::time::Instant::now();
    let sol = paper(fixed, &settings)?;
    out.push(describe(
        "paper-segments-omega-fixed",
        format!(
            "eq. (40), least squares, breakpoints {bp_text}, ω = {omega1} fixed on the first step"
        ),
        Criterion::LeastSquares,
        sol,
        t.elapsed().as_secs_f64(),
    ));

    let t = std::time::Instant::now();
    let rs = RefineSettings::default();
    let sol = refine(case, t0, t1, Arc::clone(&free), &rs).map_err(StudyError::fit("refined"))?;
    out.push(describe(
        "refined",
        format!(
            "eq. (40), least squares, automatic segmentation (J/L ≤ {:e}, L ≤ {}, breakpoints at reversals)",
            rs.tol_per_length, rs.max_length
        ),
        Criterion::LeastSquares,
        sol,
        t.elapsed().as_secs_f64(),
    ));

    // The paper's route for sgn (eq. (38)): sgn(x̄') replaced by the n-term Fourier series of
    // the zeroth-order phase, ω fixed on step 1 as printed.
    let t = std::time::Instant::now();
    let s = FitSettings {
        sgn: SgnRule::Fourier(FOURIER_TERMS),
        ..FitSettings::default()
    };
    let sol = paper(fixed, &s)?;
    out.push(describe(
        "paper-segments-fourier",
        format!(
            "eq. (40), least squares with sgn(x̄') replaced by its {FOURIER_TERMS}-term Fourier series (the paper's route, (38)), breakpoints {bp_text}, ω = {omega1} fixed on the first step"
        ),
        Criterion::LeastSquares,
        sol,
        t.elapsed().as_secs_f64(),
    ));

    for (name, criterion, words) in [
        (
            "collocation",
            Criterion::Collocation,
            "collocation at Chebyshev points",
        ),
        ("galerkin", Criterion::Galerkin, "Galerkin ∫R·∂x̄/∂p = 0"),
    ] {
        let t = std::time::Instant::now();
        let s = FitSettings {
            criterion,
            ..FitSettings::default()
        };
        let sol = paper(PaperVariant::OmegaFree, &s)?;
        out.push(describe(
            name,
            format!("eq. (40), {words}, breakpoints {bp_text}, ω free"),
            criterion,
            sol,
            t.elapsed().as_secs_f64(),
        ));
    }
    Ok(out)
}
