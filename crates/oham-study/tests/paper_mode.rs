//! Paper mode (moved here from the optimiser's tests with `paper_mode` itself): the three steps
//! of §4 from the published data, and the optimiser from the printed step-1 start.

use oham_ansatz::Eq40;
use oham_model::Case;
use oham_optim::{
    FitSettings, LocalSettings, PiecewiseSolution, Quadrature, SegmentProblem, SegmentSetup,
    SgnRule, cost_of_candidate, fit_local,
};
use oham_study::paper::{PaperVariant, paper_mode, step1_setup};
use oham_study::published::Published;

fn paper() -> Published {
    Published::paper().unwrap()
}

fn printed_step1() -> Vec<f64> {
    paper().printed_step1(true).unwrap()
}

/// The paper's step-1 least-squares problem on `[0, 3.5]` with eq. (40), ω free.
fn step1(quadrature: Quadrature) -> (Eq40, SegmentSetup) {
    step1_setup(&Case::PAPER, &paper(), quadrature).unwrap()
}

/// `x` and `x'` are continuous at every breakpoint (each segment starts from the previous
/// one's end state).
#[track_caller]
fn assert_continuous(sol: &PiecewiseSolution) {
    for w in sol.segments().windows(2) {
        let (a, t) = w[0].interval();
        let end = w[0]
            .ansatz()
            .eval(&w[0].initial_state(), w[0].params(), t - a);
        let (end, next) = (end.unwrap(), sol.eval(t).unwrap());
        for (u, v, rel) in [(end.x, next.x, 1e-12), (end.dx, next.dx, 1e-11)] {
            assert!(
                (u - v).abs() <= rel * u.abs().max(1.0),
                "jump at {t}: {u} vs {v}"
            );
        }
    }
}

#[test]
fn paper_mode_with_the_fourier_rule_runs_for_both_variants() {
    let case = Case::PAPER;
    let mut s = FitSettings::default();
    s.multistart.count = 2;
    s.local.max_iters = 30;
    s.sgn = SgnRule::Fourier(5);
    for v in [PaperVariant::OmegaFree, PaperVariant::OmegaFixedFirst(1.17)] {
        let sol = paper_mode(&case, &paper(), v, &s).unwrap();
        assert!(sol.segments().iter().all(|g| g.cost().is_finite()), "{v:?}");
    }
}

#[test]
fn paper_mode_both_variants_finite_and_no_worse_than_the_printed_start() {
    let case = Case::PAPER;
    let published = paper();
    let mut s = FitSettings::default();
    s.multistart.count = 3;
    s.local.max_iters = 60;
    let free = paper_mode(&case, &published, PaperVariant::OmegaFree, &s).unwrap();
    let fixed = paper_mode(&case, &published, PaperVariant::OmegaFixedFirst(1.17), &s).unwrap();
    for sol in [&free, &fixed] {
        assert_eq!(sol.breakpoints(), published.breakpoints());
        for seg in sol.segments() {
            assert!(seg.cost().is_finite() && seg.cost() >= 0.0);
        }
        assert_continuous(sol);
        // J of the sum equals cost_of_candidate over the whole piecewise solution.
        let q = s.quadrature.clone();
        let total: f64 = sol
            .segments()
            .iter()
            .map(|g| {
                let (a, b) = g.interval();
                cost_of_candidate(case.params(), sol, a, b, &q, SgnRule::Exact)
            })
            .sum();
        assert!((total - sol.total_cost()).abs() <= 1e-9 * total.max(1.0));
    }
    assert_eq!(fixed.segments()[0].params().len(), 8);
    assert_eq!(fixed.segments()[1].params().len(), 9);
    // The printed step-1 parameters are start #0 of the first segment: never worse than them.
    let (a, su) = step1(s.quadrature.clone());
    let j_printed = SegmentProblem::new(su, &a)
        .unwrap()
        .cost_at_params(&printed_step1());
    assert!(
        free.segments()[0].cost() <= j_printed,
        "{} > {j_printed}",
        free.segments()[0].cost()
    );
    // Names come from the ansatz.
    assert_eq!(free.segments()[0].param_names()[7], "lambda");
    // Determinism of the whole driver: 1 vs 2 threads.
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| paper_mode(&case, &published, PaperVariant::OmegaFree, &s).unwrap())
    };
    let (a1, a2) = (run(1), run(2));
    for (x, y) in a1.segments().iter().zip(a2.segments()) {
        assert_eq!(x.cost().to_bits(), y.cost().to_bits());
        assert_eq!(
            x.params().iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            y.params().iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
}

#[test]
fn from_the_printed_start_lm_ends_at_a_stationary_point() {
    // A descent method cannot follow Gauss–Newton's excursion (J up to ~8e10) into the
    // J = 135.3 basin; it must end at a genuine stationary point of its own basin.
    let (ansatz, setup) = step1(Quadrature::default());
    let problem = SegmentProblem::new(setup, &ansatz).expect("valid setup");
    let f = fit_local(&problem, &printed_step1(), &LocalSettings::default()).expect("valid start");
    assert!(f.termination.converged(), "{:?}", f.termination);
    assert!(f.criterion_cost < f.start_cost);
    let u = problem.to_internal(&f.params);
    let (m, n) = (problem.n_residuals(), problem.n_params());
    let (mut r, mut jac) = (vec![0.0; m], vec![0.0; m * n]);
    assert!(problem.residuals(&u, &mut r) && problem.jacobian(&u, &mut jac));
    let rn = r.iter().map(|v| v * v).sum::<f64>().sqrt();
    for k in 0..n {
        let col = &jac[k * m..(k + 1) * m];
        let cn = col.iter().map(|v| v * v).sum::<f64>().sqrt();
        let g = col.iter().zip(&r).map(|(a, b)| a * b).sum::<f64>() / (cn * rn);
        assert!(g.abs() < 1e-6, "scaled gradient {k}: {g}");
    }
}

#[test]
fn the_embedded_published_data_is_the_paper_s() {
    let p = paper();
    assert_eq!(p.breakpoints(), [0.0, 3.5, 7.0, 10.0]);
    // [C1..C7, λ, ω] of step 1, in that order.
    let (p9, step) = (printed_step1(), &p.steps[0]);
    let c = step.c_list.as_ref().unwrap();
    assert_eq!(
        p9[..7],
        (1..=7).map(|i| c[&format!("C{i}")]).collect::<Vec<_>>()[..]
    );
    assert_eq!((p9[7], p9[8]), (step.lambda, step.omega));
    assert_eq!(p.printed_step1(false).unwrap().len(), 8);
    assert_eq!(p.parameters.to_case("parameters").unwrap(), Case::PAPER);
    // A step that does not start where the previous one ends is named.
    let bad = oham_study::published::PUBLISHED_JSON.replacen("[3.5, 7.0]", "[3.6, 7.0]", 1);
    let e = Published::parse(&bad, "x").unwrap_err();
    assert!(e.to_string().contains("steps[1].interval"), "{e}");
}
