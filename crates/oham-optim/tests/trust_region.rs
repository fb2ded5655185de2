//! The trust-region Levenberg–Marquardt solver ([`Method::TrustRegion`], Moré / MINPACK
//! `lmder`) on the speed target's job: the 64-start least-squares fit of the paper's step 1
//! (`crates/oham/examples/step1_64.toml`: `[0, 3.5]`, eq. (40), `J = ∫R²`, the default
//! quadrature and the 64 starts `oham fit` generates). The NIST problems are in `nist.rs`.
//!
//! The yardstick is the issue's: the best `J` scored by `cost_of_candidate` at the
//! reproduction's quadrature (the optimiser's default, 16 × 8 Gauss–Legendre) must be
//! `≤ 129.70` — the lowest minimum any solver finds from these starts is `J = 129.6914`
//! (docs/performance/perf.md), and the SciPy peer's best is 129.7005; the bound is their
//! shared basin, not a value that passed once.

use oham_model::Case;
use oham_optim::*;
use std::sync::Arc;

fn step1_64(method: Method) -> PiecewiseSolution {
    let case = Case::PAPER;
    let ansatz = Arc::new(oham_ansatz::Eq40::new(case.params().mu()).unwrap());
    let plan = [SegmentPlan {
        t_end: 3.5,
        ansatz,
        extra_starts: vec![],
        fourier_omega: None,
    }];
    let mut settings = FitSettings::default();
    settings.multistart.count = 64;
    settings.local.method = method;
    fit_plan(&case, 0.0, &plan, &settings).unwrap()
}

#[test]
fn trust_region_finds_the_step1_minimum_from_the_64_starts() {
    let sol = step1_64(Method::TrustRegion);
    let q = FitSettings::default().quadrature;
    let j = cost_of_candidate(Case::PAPER.params(), &sol, 0.0, 3.5, &q, SgnRule::Exact);
    assert!(j <= 129.70, "best J = {j}");
    let seg = &sol.segments()[0];
    // The reported J is the yardstick's J at the reported parameters (same rule, same nodes;
    // the history-free first segment has no other contribution), to rounding.
    assert!((seg.cost() - j).abs() <= 1e-10 * j, "{} vs {j}", seg.cost());
}

#[test]
fn the_target_cost_stops_every_method_and_says_so() {
    // From the 64 starts of step 1 with a target just above the minimum (J ≤ 130): the fit
    // stops at the first accepted point below it, with the label that says so, and never above.
    for method in Method::ALL {
        let case = Case::PAPER;
        let ansatz = Arc::new(oham_ansatz::Eq40::new(case.params().mu()).unwrap());
        let plan = [SegmentPlan {
            t_end: 3.5,
            ansatz,
            extra_starts: vec![],
            fourier_omega: None,
        }];
        let mut settings = FitSettings::default();
        settings.multistart.count = 16;
        settings.local.method = method;
        settings.local.target_cost = 130.0;
        let sol = fit_plan(&case, 0.0, &plan, &settings).unwrap();
        let seg = &sol.segments()[0];
        // A start that gets below the target stops there, labelled so; one that does not
        // never claims it.
        assert_eq!(
            seg.termination() == Termination::TargetReached,
            seg.cost() <= 130.0,
            "{method}: {:?} at J = {}",
            seg.termination(),
            seg.cost()
        );
        assert!(!seg.termination().converged() || seg.cost() > 130.0);
    }
}

/// Refined mode on the paper's case, `[0, 2]`, with the early stop at half the tolerance.
fn refined_with_margin(threads: usize, margin: f64) -> PiecewiseSolution {
    let case = Case::PAPER;
    let mut s = RefineSettings {
        target_margin: margin,
        ..RefineSettings::default()
    };
    s.fit.multistart.count = 2;
    s.fit.local.max_iters = 25;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let a: Arc<dyn oham_ansatz::Ansatz> =
        Arc::new(oham_ansatz::Eq40::new(case.params().mu()).unwrap());
    pool.install(|| refine(&case, 0.0, 2.0, a, &s).unwrap())
}

#[test]
fn refined_mode_stops_at_the_target_labels_it_and_is_thread_independent() {
    let (a1, a2) = (refined_with_margin(1, 0.5), refined_with_margin(2, 0.5));
    let bits = |s: &PiecewiseSolution| -> Vec<u64> {
        s.breakpoints().iter().map(|v| v.to_bits()).collect()
    };
    assert_eq!(bits(&a1), bits(&a2));
    assert_eq!(a1.total_cost().to_bits(), a2.total_cost().to_bits());
    let tol = RefineSettings::default().tol_per_length;
    let mut stopped = 0;
    for seg in a1.segments() {
        let (t0, t1) = seg.interval();
        let l = t1 - t0;
        // Every piece meets the tolerance; a piece labelled as stopped at the target is below
        // its target at the length it was fitted on, so within tol on any length it kept.
        assert!(
            seg.cost() / l <= tol,
            "J/L = {} on [{}, {}]",
            seg.cost() / l,
            t0,
            t1
        );
        if seg.termination() == Termination::TargetReached {
            stopped += 1;
        }
    }
    assert!(stopped > 0, "no segment stopped at its target");
    // The margin is checked: outside [0, 1] is an error naming the field.
    let bad = RefineSettings {
        target_margin: 1.5,
        ..RefineSettings::default()
    };
    let a: Arc<dyn oham_ansatz::Ansatz> =
        Arc::new(oham_ansatz::Eq40::new(Case::PAPER.params().mu()).unwrap());
    assert!(matches!(
        refine(&Case::PAPER, 0.0, 1.0, a, &bad).unwrap_err(),
        OptimError::InvalidSetting {
            field: "target_margin",
            ..
        }
    ));
}
