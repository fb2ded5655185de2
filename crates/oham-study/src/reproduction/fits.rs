//! Stage 3: our own OHAM fits by the optimiser crate, all on the same case and functional:
//!
//! - `paper-segments`: the paper's breakpoints 0, 3.5, 7, 10, eq. (40) with ω free;
//! - `paper-segments-omega-fixed`: the same with ω fixed at the paper's 1.17 on the first step;
//! - `refined`: `oham_optim::refine` with its default settings (automatic segmentation);
//! - `collocation`, `galerkin`: the paper's breakpoints, the other two criteria of §2.
//!
//! The paper's printed step-1 parameters are given to the step-1 multistart as one extra
//! *start* (the optimiser still has to minimise J from there and from its generated starts).
//! The paper modes are assembled here from `fit_plan` (the optimiser crate offers the driver,
//! not a named "paper mode").

use super::published::PrintedStep;
use oham_ansatz::{Ansatz, Eq40};
use oham_model::Case;
use oham_optim::{
    Criterion, FitSettings, PiecewiseSolution, RefineSettings, SegmentPlan, SgnRule, fit_plan,
    refine,
};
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
    /// `"least-squares"`, `"collocation"` or `"galerkin"`.
    pub criterion: &'static str,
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

fn err(name: &str) -> impl Fn(oham_optim::OptimError) -> String + '_ {
    move |e| format!("fit `{name}`: {e}")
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
        criterion: match criterion {
            Criterion::LeastSquares => "least-squares",
            Criterion::Collocation => "collocation",
            Criterion::Galerkin => "galerkin",
        },
        solution: sol,
        segments,
        seconds,
    }
}

/// The printed step-1 parameters `[C1..C7, λ, ω]` (or without ω), if the file lists them.
fn paper_start(step1: &PrintedStep, with_omega: bool) -> Option<Vec<f64>> {
    let c = step1.c_list.as_ref()?;
    let mut p: Vec<f64> = (1..=7)
        .map(|i| c.get(&format!("C{i}")).copied())
        .collect::<Option<Vec<f64>>>()?;
    p.push(step1.lambda);
    if with_omega {
        p.push(step1.omega);
    }
    Some(p)
}

/// Run every fit on `case`, with the paper's `steps` giving the breakpoints.
pub fn run(case: &Case, steps: &[PrintedStep]) -> Result<Vec<FitRun>, String> {
    let mu = case.params().mu();
    let mut bps = vec![steps[0].interval[0]];
    bps.extend(steps.iter().map(|s| s.interval[1]));
    let t0 = bps[0];
    let t1 = bps[bps.len() - 1];
    let bp_text = bps
        .iter()
        .map(|b| b.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let free: Arc<dyn Ansatz> = Arc::new(Eq40::new(mu).map_err(|e| format!("Eq40: {e}"))?);
    let omega1 = steps[0].omega;
    let fixed: Arc<dyn Ansatz> =
        Arc::new(Eq40::with_fixed_omega(mu, omega1).map_err(|e| format!("Eq40: {e}"))?);
    let plan = |first: &Arc<dyn Ansatz>, with_omega: bool| -> Vec<SegmentPlan> {
        bps[1..]
            .iter()
            .enumerate()
            .map(|(k, &t_end)| SegmentPlan {
                t_end,
                ansatz: if k == 0 {
                    Arc::clone(first)
                } else {
                    Arc::clone(&free)
                },
                extra_starts: if k == 0 {
                    paper_start(&steps[0], with_omega).into_iter().collect()
                } else {
                    Vec::new()
                },
                fourier_omega: None,
            })
            .collect()
    };
    let mut out = Vec::new();
    let settings = FitSettings::default();

    let t = std::time::Instant::now();
    let sol = fit_plan(case, t0, &plan(&free, true), &settings).map_err(err("paper-segments"))?;
    out.push(describe(
        "paper-segments",
        format!("eq. (40), least squares, breakpoints {bp_text}, ω free"),
        Criterion::LeastSquares,
        sol,
        t.elapsed().as_secs_f64(),
    ));

    let t = std::time::Instant::now();
    let sol = fit_plan(case, t0, &plan(&fixed, false), &settings)
        .map_err(err("paper-segments-omega-fixed"))?;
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
    let sol = refine(case, t0, t1, Arc::clone(&free), &rs).map_err(err("refined"))?;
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
    let mut fplan = plan(&fixed, false);
    fplan[0].fourier_omega = Some(omega1);
    let sol = fit_plan(case, t0, &fplan, &s).map_err(err("paper-segments-fourier"))?;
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
        let sol = fit_plan(case, t0, &plan(&free, true), &s).map_err(err(name))?;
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
