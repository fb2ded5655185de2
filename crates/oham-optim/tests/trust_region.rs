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
