//! Integration tests of the optimiser: Jacobian, solver, multistart determinism, drivers on
//! the paper's case (measured against the DOP853 reference), and bad input.

use oham_ansatz::{Ansatz, AnsatzError, Eq40, InitialState};
use oham_model::{Candidate, Case, DamperLaw, Jet, Params};

mod common;
use oham_optim::*;
use proptest::prelude::*;
use std::sync::Arc;

/// The paper's printed step-1 parameters `[C1..C7, λ, ω]`, read from the project's one copy of
/// them (the study crate's `data/published.json`).
fn printed_step1() -> Vec<f64> {
    let v: serde_json::Value =
        serde_json::from_str(include_str!("../../oham-study/data/published.json")).unwrap();
    let s = &v["steps"][0];
    let mut p: Vec<f64> = (1..=7)
        .map(|i| s["C"][format!("C{i}")].as_f64().unwrap())
        .collect();
    p.extend([s["lambda"].as_f64().unwrap(), s["omega"].as_f64().unwrap()]);
    p
}

fn setup<L>(
    params: L,
    start: InitialState,
    y0: f64,
    length: f64,
    sgn: SgnRule,
    crit: Criterion,
) -> SegmentSetup<L> {
    SegmentSetup {
        params,
        start,
        y0,
        length,
        quadrature: Quadrature::new(4, 6).unwrap(),
        sgn,
        criterion: crit,
        fourier_omega: None,
        forcing: oham_model::Forcing::none(),
        t_start: 0.0,
    }
}

/// Central-difference check of the analytic Jacobian, skipping rows whose `sgn(x̄')` differs
/// between `u ± h` (a switch between the perturbed points). The tolerance is the difference
/// quotient's own error: truncation, estimated by comparing steps h and 2h, and rounding.
#[track_caller]
fn check_jacobian<L: DamperLaw>(problem: &SegmentProblem<'_, L>, ansatz: &dyn Ansatz, p: &[f64]) {
    let u = problem.to_internal(p);
    let (m, n) = (problem.n_residuals(), problem.n_params());
    let mut jac = vec![0.0; m * n];
    assert!(problem.jacobian(&u, &mut jac));
    let nodes: Vec<f64> = match problem.setup().criterion {
        Criterion::LeastSquares => problem
            .setup()
            .quadrature
            .nodes_on(0.0, problem.setup().length)
            .into_iter()
            .map(|(s, _)| s)
            .collect(),
        _ => Vec::new(),
    };
    for k in 0..n {
        let h = 1e-6 * u[k].abs().max(1.0);
        let (mut up, mut um) = (u.clone(), u.clone());
        up[k] += h;
        um[k] -= h;
        let (mut rp, mut rm) = (vec![0.0; m], vec![0.0; m]);
        assert!(problem.residuals(&up, &mut rp) && problem.residuals(&um, &mut rm));
        let col = &jac[k * m..(k + 1) * m];
        let scale = col.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        for i in 0..m {
            if let Some(&s) = nodes.get(i) {
                let st = problem.setup().start;
                let dp = ansatz.eval(&st, &problem.to_params(&up), s).unwrap().dx;
                let dm = ansatz.eval(&st, &problem.to_params(&um), s).unwrap().dx;
                if dp.signum() != dm.signum() {
                    continue;
                }
                // A shear-thinning friction β + k|x̄'|^{1/m} (m > 1) has an unbounded slope
                // at x̄' = 0: the difference quotient is meaningless within a few steps of it.
                let law = &problem.setup().params;
                if law.friction_slope(1e-8).abs() > 1e3 && dp.abs().min(dm.abs()) < 1e-2 {
                    continue;
                }
            }
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            let (mut up2, mut um2) = (u.clone(), u.clone());
            up2[k] += 2.0 * h;
            um2[k] -= 2.0 * h;
            let (mut rp2, mut rm2) = (vec![0.0; m], vec![0.0; m]);
            assert!(problem.residuals(&up2, &mut rp2) && problem.residuals(&um2, &mut rm2));
            let fd2 = (rp2[i] - rm2[i]) / (4.0 * h);
            let node = nodes.get(i).copied().unwrap_or(f64::NAN);
            // The central difference's own error: truncation and rounding.
            let r_max = [rp[i], rm[i], rp2[i], rm2[i]]
                .iter()
                .fold(0.0f64, |a, v| a.max(v.abs()));
            let tol = 1e-6 * scale + oham_testkit::central_difference_error(fd, fd2, r_max, h);
            assert!(
                (fd - col[i]).abs() <= tol,
                "param {k}, row {i} (s = {node}): analytic {} vs central difference {fd} (2h: {fd2}), r = {}",
                col[i],
                rp[i]
            );
        }
    }
}

/// [`check_jacobian`] for eq. (40) with coefficients `c`, `λ`, `ω` on the given segment.
#[track_caller]
fn check_eq40<L: DamperLaw>(setup: SegmentSetup<L>, c: &[f64], lambda: f64, omega: f64) {
    let a = Eq40::new(setup.params.mu()).unwrap();
    let problem = SegmentProblem::new(setup, &a).unwrap();
    let mut p = c.to_vec();
    p.push(lambda);
    p.push(omega);
    check_jacobian(&problem, &a, &p);
}

proptest! {
    #![proptest_config(oham_testkit::config(24, 20_000))]

    #[test]
    fn eq40_jacobian_matches_central_differences(
        c in prop::collection::vec(-3.0f64..3.0, 7),
        lambda in 0.2f64..1.5,
        omega in 0.5f64..4.0,
        x0 in -5.0f64..5.0,
        v0 in -3.0f64..3.0,
        y0 in -2.0f64..2.0,
        length in 0.2f64..1.5,
        fourier in 0usize..2,
        colloc in any::<bool>(),
    ) {
        let sgn = if fourier == 0 { SgnRule::Exact } else { SgnRule::Fourier(5) };
        let crit = if colloc { Criterion::Collocation } else { Criterion::LeastSquares };
        check_eq40(setup(*Case::PAPER.params(), InitialState { x0, v0 }, y0, length, sgn, crit), &c, lambda, omega);
    }

    /// The Jacobian with the ∂R/∂x̄' term of a velocity-dependent law (viscous `c0`,
    /// Herschel–Bulkley `k|v|^{1/m}`) and an added mass, for random laws.
    #[test]
    fn jacobian_matches_central_differences_for_every_law(
        c in prop::collection::vec(-3.0f64..3.0, 7),
        lambda in 0.2f64..1.5,
        omega in 0.5f64..4.0,
        x0 in -5.0f64..5.0,
        v0 in -3.0f64..3.0,
        y0 in -2.0f64..2.0,
        length in 0.2f64..1.5,
        c0 in 0.0f64..1.0,
        k in 0.0f64..1.0,
        m in 0.5f64..3.0,
        ma in 0.0f64..1.0,
        colloc in any::<bool>(),
        fourier in any::<bool>(),
    ) {
        let law = Case::PAPER.params()
            .with_viscous(c0)
            .and_then(|p| p.with_herschel_bulkley(k, m))
            .and_then(|p| p.with_added_mass(ma))
            .unwrap();
        let crit = if colloc { Criterion::Collocation } else { Criterion::LeastSquares };
        let sgn = if fourier { SgnRule::Fourier(3) } else { SgnRule::Exact };
        check_eq40(setup(law, InitialState { x0, v0 }, y0, length, sgn, crit), &c, lambda, omega);
    }

    /// The Galerkin criterion's Jacobian (analytic, with central differences of `∂x̄/∂u`
    /// along `λ, ω` only) against central differences of the Galerkin residual itself, under
    /// the Fourier sgn (smooth in the parameters; the exact sgn makes the integrals jump
    /// where a zero of `x̄'` crosses a node), for random laws.
    #[test]
    fn galerkin_jacobian_matches_central_differences(
        c in prop::collection::vec(-3.0f64..3.0, 7),
        lambda in 0.2f64..1.5,
        omega in 0.5f64..4.0,
        x0 in -5.0f64..5.0,
        v0 in -3.0f64..3.0,
        y0 in -2.0f64..2.0,
        length in 0.2f64..1.5,
        c0 in 0.0f64..1.0,
        k in 0.0f64..1.0,
        m in 0.5f64..1.0,
    ) {
        let law = Case::PAPER.params()
            .with_viscous(c0)
            .and_then(|p| p.with_herschel_bulkley(k, m))
            .unwrap();
        check_eq40(setup(law, InitialState { x0, v0 }, y0, length, SgnRule::Fourier(3), Criterion::Galerkin), &c, lambda, omega);
    }

    /// A law of the user's own type (not `Params`): its friction slope and mass enter the
    /// Jacobian through the trait alone.
    #[test]
    fn jacobian_matches_central_differences_for_a_users_law(
        c in prop::collection::vec(-3.0f64..3.0, 7),
        lambda in 0.2f64..1.5,
        omega in 0.5f64..4.0,
        x0 in -3.0f64..3.0,
        v0 in -3.0f64..3.0,
        y0 in -2.0f64..2.0,
        length in 0.2f64..1.5,
        colloc in any::<bool>(),
        fourier in any::<bool>(),
    ) {
        let law = common::Saturating::EXAMPLE;
        let crit = if colloc { Criterion::Collocation } else { Criterion::LeastSquares };
        let sgn = if fourier { SgnRule::Fourier(3) } else { SgnRule::Exact };
        check_eq40(setup(law, InitialState { x0, v0 }, y0, length, sgn, crit), &c, lambda, omega);
    }

    #[test]
    fn expbasis_jacobian_matches_central_differences(
        c in prop::collection::vec(-2.0f64..2.0, 4),
        lambda in 0.1f64..2.0,
        omega in 0.5f64..4.0,
        x0 in -3.0f64..3.0,
        v0 in -3.0f64..3.0,
    ) {
        let case = Case::PAPER;
        let a = ExpBasis::new(2, case.params().mu()).unwrap();
        let problem = SegmentProblem::new(
            setup(*case.params(), InitialState { x0, v0 }, 0.3, 1.0, SgnRule::Fourier(3), Criterion::LeastSquares), &a).unwrap();
        let mut p = c.clone();
        p.push(lambda);
        p.push(omega);
        check_jacobian(&problem, &a, &p);
    }
}

proptest! {
    #![proptest_config(oham_testkit::config(12, 1_000))]

    /// Whatever the start, a fit never ends above its starting cost, and a converged fit has a
    /// finite cost.
    #[test]
    fn a_fit_never_ends_above_its_start(
        c in prop::collection::vec(-5.0f64..5.0, 7),
        lambda in 0.1f64..2.0,
        omega in 0.5f64..6.0,
        fourier in any::<bool>(),
    ) {
        let case = Case::PAPER;
        let a = Eq40::new(case.params().mu()).unwrap();
        let sgn = if fourier { SgnRule::Fourier(4) } else { SgnRule::Exact };
        let problem = SegmentProblem::new(
            setup(*case.params(), InitialState { x0: 3.0, v0: -1.0 }, 0.5, 0.8, sgn, Criterion::LeastSquares), &a).unwrap();
        let mut p = c.clone();
        p.push(lambda);
        p.push(omega);
        let f = fit_local(&problem, &p, &LocalSettings { max_iters: 20, ..LocalSettings::default() }).unwrap();
        prop_assert!(f.criterion_cost <= f.start_cost);
        if f.termination.converged() {
            prop_assert!(f.criterion_cost.is_finite());
        }
        if f.criterion_cost.is_finite() {
            let j = problem.cost_at_params(&f.params);
            prop_assert!((j - f.criterion_cost).abs() <= 1e-9 * f.criterion_cost.max(1e-300));
        }
    }
}

#[test]
fn residual_vector_norm_is_j_and_matches_cost_of_candidate() {
    let case = Case::PAPER;
    let a = Eq40::new(case.params().mu()).unwrap();
    let st = InitialState {
        x0: case.a(),
        v0: case.v0(),
    };
    let q = Quadrature::new(16, 8).unwrap();
    let su = SegmentSetup {
        quadrature: q.clone(),
        ..setup(
            *case.params(),
            st,
            0.0,
            3.5,
            SgnRule::Exact,
            Criterion::LeastSquares,
        )
    };
    let problem = SegmentProblem::new(su, &a).unwrap();
    let p = printed_step1();
    let u = problem.to_internal(&p);
    let mut r = vec![0.0; problem.n_residuals()];
    assert!(problem.residuals(&u, &mut r));
    let j: f64 = r.iter().map(|v| v * v).sum();
    struct C(Eq40, InitialState, Vec<f64>);
    impl Candidate for C {
        fn jet(&self, t: f64) -> Jet {
            self.0.eval(&self.1, &self.2, t).unwrap()
        }
    }
    let c = || C(a, st, p.clone());
    let jc = cost_of_candidate(case.params(), &c(), 0.0, 3.5, &q, SgnRule::Exact);
    assert!((j - jc).abs() <= 1e-10 * jc, "{j} vs {jc}");
    assert!((j - problem.cost_at_params(&p)).abs() <= 1e-10 * j);
    // A bare candidate has no phase for the Fourier rule.
    assert!(cost_of_candidate(case.params(), &c(), 0.0, 3.5, &q, SgnRule::Fourier(3)).is_nan());
    assert!(cost_of_candidate_fourier(case.params(), &c(), 0.0, 3.5, &q, 7, 1.17).is_finite());
}

/// x'' + x = 0 (c = α = β = f0 = 0): x = x0 cos s + v0 sin s lies in the closure of the
/// one-mode exponential basis (λ → 0, ω = 1, C = x0, D = v0), so LM must drive J towards 0.
#[test]
fn lm_drives_j_to_zero_on_a_representable_solution_and_never_increases_it() {
    let params = Params::new(0.0, 20.0, 0.0, 0.0, 0.0).unwrap();
    let a = ExpBasis::new(1, 20.0).unwrap();
    let st = InitialState { x0: 1.0, v0: 0.5 };
    let problem = SegmentProblem::new(
        setup(
            params,
            st,
            0.0,
            2.0,
            SgnRule::Exact,
            Criterion::LeastSquares,
        ),
        &a,
    )
    .unwrap();
    let p0 = [0.3, 0.1, 0.5, 0.8];
    let fit = fit_local(&problem, &p0, &LocalSettings::default()).unwrap();
    assert!(fit.criterion_cost <= fit.start_cost);
    assert!(
        fit.criterion_cost < 1e-10,
        "J = {:e}, {:?}",
        fit.criterion_cost,
        fit.termination
    );
    assert!(
        (fit.params[3] - 1.0).abs() < 1e-3,
        "omega = {}",
        fit.params[3]
    );
    assert!(
        (fit.params[0] - 1.0).abs() < 1e-3 && (fit.params[1] - 0.5).abs() < 1e-3,
        "{:?}",
        fit.params
    );
    assert!(fit.stats.residual_evals >= fit.stats.jacobian_evals && fit.stats.jacobian_evals >= 1);
    // Collocation on the same problem: a square system whose root is the solution.
    let pr = SegmentProblem::new(
        setup(params, st, 0.0, 2.0, SgnRule::Exact, Criterion::Collocation),
        &a,
    )
    .unwrap();
    let f = fit_local(&pr, &p0, &LocalSettings::default()).unwrap();
    assert!(f.criterion_cost <= f.start_cost);
    assert!(
        pr.cost_at_params(&f.params) < 1e-6,
        "collocation: J = {:e}",
        pr.cost_at_params(&f.params)
    );
    // Galerkin: the solver must solve ∫ R ∂x̄/∂u_j = 0; check the root independently.
    // (Here the root it finds is spurious: every test function ∂x̄/∂u_j vanishes as λ, ω → 0,
    // since φ(s; a) = O(a²), while the true solution needs λ = 0 exactly — a known weakness of
    // Galerkin with the parameter derivatives as test functions.)
    let pr = SegmentProblem::new(
        setup(params, st, 0.0, 2.0, SgnRule::Exact, Criterion::Galerkin),
        &a,
    )
    .unwrap();
    let f = fit_local(&pr, &p0, &LocalSettings::default()).unwrap();
    assert!(f.criterion_cost <= f.start_cost && f.criterion_cost < 1e-20);
    let q = Quadrature::new(4, 6).unwrap();
    let mut g = vec![Jet::default(); 4];
    let mut gal = [0.0f64; 4];
    for (s, w) in q.nodes_on(0.0, 2.0) {
        let j = a.eval_grad(&st, &f.params, s, &mut g).unwrap();
        let r = oham_model::residual(&params, &j);
        for k in 0..4 {
            let chain = if k >= 2 { f.params[k] } else { 1.0 };
            gal[k] += w * r * g[k].x * chain;
        }
    }
    assert!(gal.iter().all(|v| v.abs() < 1e-10), "{gal:?}");
}

#[test]
fn non_finite_start_is_reported_not_hidden() {
    // A huge coefficient makes x̄³ overflow: the start has a non-finite residual.
    let case = Case::PAPER;
    let a = ExpBasis::new(1, case.params().mu()).unwrap();
    let problem = SegmentProblem::new(
        setup(
            *case.params(),
            InitialState { x0: 1.0, v0: 0.0 },
            0.0,
            1.0,
            SgnRule::Exact,
            Criterion::LeastSquares,
        ),
        &a,
    )
    .unwrap();
    let fit = fit_local(&problem, &[1e300, 0.0, 0.5, 1.0], &LocalSettings::default()).unwrap();
    assert_eq!(fit.termination, Termination::NonFinite);
    assert!(!fit.termination.converged());
    assert_eq!(fit.params, vec![1e300, 0.0, 0.5, 1.0]);
}

/// Eq. (40) on the paper's case over `[0, length]` (least squares), and `count` generated
/// starts about `base` (coefficient spread 5).
fn paper_starts<'a>(
    a: &'a Eq40,
    length: f64,
    count: usize,
    base: &[f64],
) -> (SegmentProblem<'a>, Vec<Vec<f64>>) {
    let case = Case::PAPER;
    let st = InitialState {
        x0: case.a(),
        v0: case.v0(),
    };
    let problem = SegmentProblem::new(
        setup(
            *case.params(),
            st,
            0.0,
            length,
            SgnRule::Exact,
            Criterion::LeastSquares,
        ),
        a,
    )
    .unwrap();
    let kinds: Vec<_> = (0..a.n_params()).map(|i| a.param_kind(i)).collect();
    let ms = Multistart {
        count,
        ..Multistart::default()
    };
    let starts = ms.starts_bounded(&kinds, base, problem.upper(), 5.0);
    (problem, starts)
}

#[test]
fn multistart_is_bit_identical_on_one_and_two_threads() {
    let a = Eq40::new(Case::PAPER.params().mu()).unwrap();
    let (problem, starts) =
        paper_starts(&a, 1.0, 6, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 4.0]);
    let lm = LocalSettings {
        max_iters: 40,
        ..LocalSettings::default()
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| multistart(&problem, &starts, &lm).unwrap())
    };
    let (r1, r2) = (run(1), run(2));
    assert_eq!(r1.best_index, r2.best_index);
    assert_eq!(r1.stats, r2.stats);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&r1.best.params), bits(&r2.best.params));
    assert_eq!(bits(&r1.costs), bits(&r2.costs));
    // The winner is the lowest cost, ties to the lowest index.
    let min = r1.costs.iter().cloned().fold(f64::INFINITY, f64::min);
    assert_eq!(r1.best.criterion_cost, min);
    assert_eq!(
        r1.best_index,
        r1.costs.iter().position(|&c| c == min).unwrap()
    );
    // Two rounds: when the first two starts are not good enough, the full multistart bit for
    // bit; when they are, the multistart of those two alone.
    let bits_of = |m: &MultiFit| (m.best_index, bits(&m.best.params), bits(&m.costs), m.stats);
    let full = bits_of(&r1);
    let never = multistart_lazy(&problem, &starts, 2, Some(-1.0), &lm).unwrap();
    assert_eq!(bits_of(&never), full);
    let off = multistart_lazy(&problem, &starts, 2, None, &lm).unwrap();
    assert_eq!(bits_of(&off), full);
    let first_two = multistart(&problem, &starts[..2], &lm).unwrap();
    let always = multistart_lazy(&problem, &starts, 2, Some(f64::INFINITY), &lm).unwrap();
    assert_eq!(bits_of(&always), bits_of(&first_two));
    assert_eq!(always.costs.len(), 2);
    // Just at the first round's J it stops; just below it runs everything.
    let j2 = first_two.ls_costs[first_two.best_index];
    let at = multistart_lazy(&problem, &starts, 2, Some(j2), &lm).unwrap();
    assert_eq!(bits_of(&at), bits_of(&first_two));
    let below = multistart_lazy(&problem, &starts, 2, Some(j2 * (1.0 - 1e-12)), &lm).unwrap();
    assert_eq!(bits_of(&below), full);
}

/// A screened multistart: the same on one and two threads; the starts that had not stopped
/// by the screen and ranked below its `keep` lowest costs are the ones labelled `Pruned`
/// (their cost the screen's), the kept ones went on from there (cost no higher); the winner
/// is never a pruned start; `keep` at least the count prunes nothing; zeros are refused.
#[test]
fn a_screened_multistart_prunes_the_starts_it_ranks_out() {
    let a = Eq40::new(Case::PAPER.params().mu()).unwrap();
    let (problem, starts) =
        paper_starts(&a, 3.5, 12, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 2.0]);
    let lm = LocalSettings {
        max_iters: 80,
        ..LocalSettings::default()
    };
    let screen = Screen {
        iterations: 5,
        keep: 3,
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| multistart_screened(&problem, &starts, 0, None, Some(&screen), &lm))
            .unwrap()
    };
    let (r1, r2) = (run(1), run(2));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        (
            r1.best_index,
            bits(&r1.best.params),
            bits(&r1.costs),
            r1.stats,
            r1.pruned
        ),
        (
            r2.best_index,
            bits(&r2.best.params),
            bits(&r2.costs),
            r2.stats,
            r2.pruned
        )
    );
    // The screen on its own: every start for 5 steps.
    let five = LocalSettings { max_iters: 5, ..lm };
    let early: Vec<LocalFit> = starts
        .iter()
        .map(|s| fit_local(&problem, s, &five).unwrap())
        .collect();
    let mut order: Vec<usize> = (0..starts.len()).collect();
    order.sort_by(|&i, &j| early[i].criterion_cost.total_cmp(&early[j].criterion_cost));
    let kept: Vec<usize> = order[..screen.keep].to_vec();
    let running: Vec<usize> = (0..starts.len())
        .filter(|&i| early[i].termination == Termination::MaxIterations)
        .collect();
    let want_pruned = running.iter().filter(|i| !kept.contains(i)).count();
    assert!(want_pruned > 0, "the case must prune something");
    assert_eq!(r1.pruned, want_pruned);
    for (i, e) in early.iter().enumerate() {
        if running.contains(&i) && !kept.contains(&i) {
            assert_eq!(
                r1.costs[i].to_bits(),
                e.criterion_cost.to_bits(),
                "start {i}"
            );
        } else {
            assert!(r1.costs[i] <= e.criterion_cost, "start {i}");
        }
    }
    assert!(!running.contains(&r1.best_index) || kept.contains(&r1.best_index));
    assert_ne!(r1.best.termination, Termination::Pruned);
    assert!(!Termination::Pruned.converged());
    // Keeping them all prunes none.
    let all = Screen {
        keep: starts.len(),
        ..screen
    };
    let m = multistart_screened(&problem, &starts, 0, None, Some(&all), &lm).unwrap();
    assert_eq!(m.pruned, 0);
    // Without a screen: `multistart` bit for bit.
    let plain = multistart(&problem, &starts, &lm).unwrap();
    let none = multistart_screened(&problem, &starts, 0, None, None, &lm).unwrap();
    assert_eq!(
        (
            plain.best_index,
            bits(&plain.costs),
            plain.stats,
            plain.pruned
        ),
        (none.best_index, bits(&none.costs), none.stats, 0)
    );
    for bad in [
        Screen {
            iterations: 0,
            keep: 3,
        },
        Screen {
            iterations: 5,
            keep: 0,
        },
    ] {
        assert!(matches!(
            multistart_screened(&problem, &starts, 0, None, Some(&bad), &lm),
            Err(OptimError::InvalidSetting { .. })
        ));
    }
}

fn reference() -> oham_reference::Solution {
    let prob = oham_reference::Problem::new(Case::PAPER, 0.0, 10.0).unwrap();
    oham_reference::Dop853::new(1e-12, 1e-14)
        .unwrap()
        .solve(&prob)
        .unwrap()
}

/// max |x̄ − x| on 2001 points of [a, b], by the project's one scoring rule.
fn max_error(sol: &PiecewiseSolution, r: &oham_reference::Solution, a: f64, b: f64) -> f64 {
    oham_reference::Score::against(
        |t| Ok::<_, Box<dyn std::error::Error>>(sol.eval(t)?.x),
        r,
        oham_reference::uniform_grid(a, b, 2000),
    )
    .unwrap()
    .max_abs
}

#[track_caller]
fn check_continuity(sol: &PiecewiseSolution) {
    for w in sol.segments().windows(2) {
        let (_, t) = w[0].interval();
        let left = w[0]
            .ansatz()
            .eval(&w[0].initial_state(), w[0].params(), t - w[0].interval().0)
            .unwrap();
        let right = sol.eval(t).unwrap();
        assert!(
            (left.x - right.x).abs() <= 1e-12 * left.x.abs().max(1.0),
            "x jumps at {t}"
        );
        assert!(
            (left.dx - right.dx).abs() <= 1e-11 * left.dx.abs().max(1.0),
            "x' jumps at {t}"
        );
    }
}

#[test]
fn refined_mode_meets_1e_minus_3_against_the_reference_with_default_settings() {
    let case = Case::PAPER;
    let r = reference();
    let a: Arc<dyn Ansatz> = Arc::new(Eq40::new(case.params().mu()).unwrap());
    let sol = refine(&case, 0.0, 10.0, a, &RefineSettings::default()).unwrap();
    let err = max_error(&sol, &r, 0.0, 10.0);
    assert!(
        err <= 1e-3,
        "max |x̄ − x_ref| = {err:e} over {} segments",
        sol.segments().len()
    );
    for seg in sol.segments() {
        assert!(seg.cost().is_finite());
    }
    check_continuity(&sol);
    assert_eq!(sol.interval(), (0.0, 10.0));
    // Candidate view agrees with eval and is NaN outside.
    assert_eq!(sol.jet(2.0).x, sol.eval(2.0).unwrap().x);
    assert!(sol.jet(10.5).x.is_nan());
    assert!(matches!(sol.eval(-1.0), Err(OptimError::OutOfRange { .. })));
}

#[test]
fn refined_mode_is_bit_identical_on_one_and_two_threads() {
    let case = Case::PAPER;
    let mut s = RefineSettings::default();
    s.fit.multistart.count = 2;
    s.fit.local.max_iters = 25;
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let a: Arc<dyn Ansatz> = Arc::new(Eq40::new(case.params().mu()).unwrap());
        pool.install(|| refine(&case, 0.0, 2.0, a, &s).unwrap())
    };
    let (a1, a2) = (run(1), run(2));
    assert_eq!(
        a1.breakpoints()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>(),
        a2.breakpoints()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    );
    assert_eq!(a1.total_cost().to_bits(), a2.total_cost().to_bits());
}

#[test]
fn collocation_and_galerkin_drivers_run_on_the_paper_breakpoints() {
    let case = Case::PAPER;
    let a: Arc<dyn Ansatz> = Arc::new(Eq40::new(case.params().mu()).unwrap());
    for crit in [Criterion::Collocation, Criterion::Galerkin] {
        let mut s = FitSettings::default();
        s.multistart.count = 2;
        s.local.max_iters = 40;
        s.criterion = crit;
        let sol = fit_breakpoints(&case, &[0.0, 0.5, 1.0], Arc::clone(&a), &s).unwrap();
        for seg in sol.segments() {
            assert!(
                seg.cost().is_finite() && seg.criterion_cost().is_finite(),
                "{crit:?}"
            );
            check_label(&case, &sol, seg, crit);
        }
        check_continuity(&sol);
    }
}

/// An unsolved square system is never labelled converged; a solved collocation segment's
/// residual, recomputed independently from the piecewise solution (`oham_model::residual` on
/// its jet, history memory included) at the Chebyshev points, is at the root level
/// `‖R‖ ≤ ROOT_REL·S` (plus the difference of the two evaluation routes, a few ε·S).
#[track_caller]
fn check_label(case: &Case, sol: &PiecewiseSolution, seg: &FittedSegment, crit: Criterion) {
    if !seg.solved() {
        assert!(
            !seg.termination().converged(),
            "{crit:?}: unsolved but labelled {:?}",
            seg.termination()
        );
        return;
    }
    if crit != Criterion::Collocation {
        return;
    }
    let (t0, t1) = seg.interval();
    let n = seg.params().len();
    let p = case.params();
    let (mut r2, mut s2) = (0.0, 0.0);
    for i in 1..=n {
        let th = (2 * i - 1) as f64 * std::f64::consts::PI / (2 * n) as f64;
        let t = t0 + 0.5 * (t1 - t0) * (1.0 - th.cos());
        let j = sol.jet(t);
        let r = oham_model::residual(p, &j);
        let terms = j.ddx.abs()
            + 2.0 * p.c() * j.memory.abs()
            + j.x.abs()
            + p.alpha().abs() * j.x.abs().powi(3)
            + p.beta()
            + p.f0().abs();
        r2 += r * r;
        s2 += terms * terms;
    }
    assert!(
        r2.sqrt() <= (oham_optim::ROOT_REL + 1e-14) * s2.sqrt(),
        "collocation labelled solved with ‖R‖ = {:e} against S = {:e}",
        r2.sqrt(),
        s2.sqrt()
    );
}

#[test]
fn the_paper_steps_square_systems_are_labelled_by_what_was_solved() {
    // The paper's step 1 with few starts: Galerkin ends at a local minimum of ‖g‖² that is not
    // a root (the exact sgn makes g discontinuous where x̄' vanishes on a node), so it is
    // unsolved and must not be labelled converged; collocation's labels obey the same rule.
    let case = Case::PAPER;
    let a: Arc<dyn Ansatz> = Arc::new(Eq40::new(case.params().mu()).unwrap());
    let mut unsolved = 0;
    for crit in [Criterion::Collocation, Criterion::Galerkin] {
        let mut s = FitSettings::default();
        s.multistart.count = 3;
        s.local.max_iters = 60;
        s.criterion = crit;
        let sol = fit_breakpoints(&case, &[0.0, 3.5], Arc::clone(&a), &s).unwrap();
        for seg in sol.segments() {
            check_label(&case, &sol, seg, crit);
            unsolved += usize::from(!seg.solved());
        }
    }
    assert!(
        unsolved > 0,
        "every square system on [0, 3.5] solved in 60 iterations"
    );
}

#[test]
fn square_criteria_seeded_from_least_squares_find_the_good_root() {
    let case = Case::PAPER;
    let a: Arc<dyn Ansatz> = Arc::new(Eq40::new(case.params().mu()).unwrap());
    let mut s = FitSettings::default();
    s.multistart.count = 3;
    s.local.max_iters = 60;
    let bps = [0.0, 0.00077, 0.2];
    let ls = fit_breakpoints(&case, &bps, Arc::clone(&a), &s).unwrap();
    for crit in [Criterion::Collocation, Criterion::Galerkin] {
        let sq = FitSettings {
            criterion: crit,
            seed_from_least_squares: true,
            ..s.clone()
        };
        let sol = fit_breakpoints(&case, &bps, Arc::clone(&a), &sq).unwrap();
        for (x, y) in sol.segments().iter().zip(ls.segments()) {
            // The root next to the least-squares fit has a J of the same order.
            assert!(
                x.cost() <= 10.0 * y.cost() + 1e-12,
                "{crit:?}: J {} vs LS {}",
                x.cost(),
                y.cost()
            );
            assert!(x.stats().iterations > y.stats().iterations);
        }
    }
}

// ---------------------------------------------------------------- bad input

#[test]
fn bad_breakpoints_are_named_errors() {
    let case = Case::PAPER;
    let a: Arc<dyn Ansatz> = Arc::new(Eq40::new(20.0).unwrap());
    let s = FitSettings::default();
    assert_eq!(
        fit_breakpoints(&case, &[], Arc::clone(&a), &s).unwrap_err(),
        OptimError::TooFewBreakpoints { len: 0 }
    );
    assert_eq!(
        fit_breakpoints(&case, &[1.0], Arc::clone(&a), &s).unwrap_err(),
        OptimError::TooFewBreakpoints { len: 1 }
    );
    assert_eq!(
        fit_breakpoints(&case, &[0.0, 2.0, 1.0], Arc::clone(&a), &s).unwrap_err(),
        OptimError::UnorderedBreakpoints {
            index: 2,
            value: 1.0,
            previous: 2.0
        }
    );
    assert_eq!(
        fit_breakpoints(&case, &[0.0, 1.0, 1.0], Arc::clone(&a), &s).unwrap_err(),
        OptimError::ZeroLengthSegment { value: 0.0 }
    );
    assert!(matches!(
        fit_breakpoints(&case, &[0.0, f64::NAN], Arc::clone(&a), &s).unwrap_err(),
        OptimError::NotFinite {
            field: "breakpoints",
            ..
        }
    ));
    assert_eq!(
        refine(&case, 1.0, 1.0, a, &RefineSettings::default()).unwrap_err(),
        OptimError::ZeroLengthSegment { value: 0.0 }
    );
}

#[test]
fn zero_length_segment_and_non_finite_state_are_named_errors() {
    let a = Eq40::new(20.0).unwrap();
    let p = *Case::PAPER.params();
    let st = InitialState { x0: 1.0, v0: 0.0 };
    let e = SegmentProblem::new(
        setup(p, st, 0.0, 0.0, SgnRule::Exact, Criterion::LeastSquares),
        &a,
    )
    .unwrap_err();
    assert_eq!(e, OptimError::ZeroLengthSegment { value: 0.0 });
    let e = SegmentProblem::new(
        setup(
            p,
            InitialState {
                x0: f64::NAN,
                v0: 0.0,
            },
            0.0,
            1.0,
            SgnRule::Exact,
            Criterion::LeastSquares,
        ),
        &a,
    )
    .unwrap_err();
    assert!(matches!(
        e,
        OptimError::NotFinite {
            field: "start.x0",
            ..
        }
    ));
    let e = SegmentProblem::new(
        setup(
            p,
            st,
            0.0,
            1.0,
            SgnRule::Fourier(0),
            Criterion::LeastSquares,
        ),
        &a,
    )
    .unwrap_err();
    assert_eq!(
        e,
        OptimError::ZeroCount {
            field: "sgn.Fourier"
        }
    );
    let fixed = Eq40::with_fixed_omega(20.0, 1.17).unwrap();
    let e = SegmentProblem::new(
        setup(
            p,
            st,
            0.0,
            1.0,
            SgnRule::Fourier(3),
            Criterion::LeastSquares,
        ),
        &fixed,
    )
    .unwrap_err();
    assert_eq!(e, OptimError::FourierWithoutFrequency);
}

#[test]
fn starts_outside_the_domain_are_named_errors() {
    let a = Eq40::new(20.0).unwrap();
    let p = *Case::PAPER.params();
    let problem = SegmentProblem::new(
        setup(
            p,
            InitialState { x0: 1.0, v0: 0.0 },
            0.0,
            1.0,
            SgnRule::Exact,
            Criterion::LeastSquares,
        ),
        &a,
    )
    .unwrap();
    let mut bad = printed_step1();
    bad[7] = -0.4; // λ < 0
    match fit_local(&problem, &bad, &LocalSettings::default()).unwrap_err() {
        OptimError::InvalidStart {
            start: 0,
            source: AnsatzError::OutOfDomain { field, .. },
        } => assert_eq!(field, "lambda"),
        other => panic!("unexpected {other:?}"),
    }
    let good = printed_step1();
    let e = multistart(
        &problem,
        &[good.clone(), good[..8].to_vec()],
        &LocalSettings::default(),
    )
    .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidStart {
            start: 1,
            source: AnsatzError::WrongLength {
                expected: 9,
                got: 8
            }
        }
    ));
    let mut fast = good.clone();
    fast[8] = 1e4; // ω above the quadrature's resolution bound
    let e = multistart(&problem, &[fast], &LocalSettings::default()).unwrap_err();
    assert!(
        matches!(e, OptimError::StartAboveResolution { start: 0, ref field, .. } if field == "omega")
    );
    // A plan's extra start is checked too.
    let plan = vec![SegmentPlan {
        t_end: 1.0,
        ansatz: Arc::new(a),
        extra_starts: vec![bad],
        fourier_omega: None,
    }];
    assert!(matches!(
        fit_plan(&Case::PAPER, 0.0, &plan, &FitSettings::default()).unwrap_err(),
        OptimError::InvalidStart { start: 0, .. }
    ));
    assert_eq!(
        multistart(&problem, &[], &LocalSettings::default()).unwrap_err(),
        OptimError::ZeroCount { field: "starts" }
    );
}

#[test]
fn bad_settings_are_named_errors() {
    assert_eq!(
        Quadrature::new(0, 8).unwrap_err(),
        OptimError::ZeroCount { field: "panels" }
    );
    assert_eq!(
        Quadrature::new(8, 0).unwrap_err(),
        OptimError::ZeroCount { field: "nodes" }
    );
    let case = Case::PAPER;
    let a: Arc<dyn Ansatz> = Arc::new(Eq40::new(20.0).unwrap());
    let mut s = FitSettings::default();
    s.multistart.count = 0;
    assert_eq!(
        fit_breakpoints(&case, &[0.0, 1.0], Arc::clone(&a), &s).unwrap_err(),
        OptimError::ZeroCount {
            field: "multistart.count"
        }
    );
    let mut s = FitSettings::default();
    s.local.gtol = f64::NAN;
    assert!(matches!(
        fit_breakpoints(&case, &[0.0, 1.0], Arc::clone(&a), &s).unwrap_err(),
        OptimError::InvalidSetting { field: "gtol", .. }
    ));
    let r = RefineSettings {
        tol_per_length: 0.0,
        ..RefineSettings::default()
    };
    assert!(matches!(
        refine(&case, 0.0, 1.0, Arc::clone(&a), &r).unwrap_err(),
        OptimError::InvalidSetting {
            field: "tol_per_length",
            ..
        }
    ));
    let r = RefineSettings {
        warm_accept: -1.0,
        ..RefineSettings::default()
    };
    assert!(matches!(
        refine(&case, 0.0, 1.0, Arc::clone(&a), &r).unwrap_err(),
        OptimError::InvalidSetting {
            field: "warm_accept",
            ..
        }
    ));
    let s = FitSettings {
        good_enough: Some(f64::NAN),
        ..FitSettings::default()
    };
    assert!(matches!(
        fit_breakpoints(&case, &[0.0, 1.0], Arc::clone(&a), &s).unwrap_err(),
        OptimError::InvalidSetting {
            field: "good_enough",
            ..
        }
    ));
    let r = RefineSettings {
        max_segments: 0,
        ..RefineSettings::default()
    };
    assert_eq!(
        refine(&case, 0.0, 1.0, a, &r).unwrap_err(),
        OptimError::ZeroCount {
            field: "max_segments"
        }
    );
}

/// Slices of the wrong length are refused (`false`, filled with NaN), never indexed out of bounds.
#[test]
fn wrong_slice_lengths_are_refused() {
    let case = Case::PAPER;
    let a = Eq40::new(case.params().mu()).unwrap();
    let s = setup(
        *case.params(),
        InitialState { x0: 1.0, v0: 0.0 },
        0.0,
        1.0,
        SgnRule::Exact,
        Criterion::LeastSquares,
    );
    let problem = SegmentProblem::new(s, &a).unwrap();
    let (n, m) = (problem.n_params(), problem.n_residuals());
    let u = vec![0.1; n];
    let mut short = vec![0.0; m - 1];
    assert!(!problem.residuals(&u, &mut short));
    assert!(short.iter().all(|v| v.is_nan()));
    let mut out = vec![0.0; m];
    assert!(!problem.residuals(&u[..n - 1], &mut out));
    let mut jac = vec![0.0; m * n - 1];
    assert!(!problem.jacobian(&u, &mut jac));
    let mut jac = vec![0.0; m * n];
    assert!(problem.jacobian(&u, &mut jac));
    assert!(problem.residuals(&u, &mut out));
}

/// The solver runs through a user's own argmin `Executor`, with the user's observer: the observer
/// sees every iteration, and the best cost it sees never increases.
#[test]
fn solver_runs_in_a_user_executor_with_an_observer() {
    use argmin::core::observers::{Observe, ObserverMode};
    use argmin::core::{Error, Executor, KV, State};
    use std::sync::Mutex;

    struct Recorder(Arc<Mutex<Vec<(u64, f64)>>>);
    impl Observe<LocalState> for Recorder {
        fn observe_iter(&mut self, state: &LocalState, _kv: &KV) -> Result<(), Error> {
            if let Ok(mut v) = self.0.lock() {
                v.push((state.get_iter(), state.get_best_cost()));
            }
            Ok(())
        }
    }

    let case = Case::PAPER;
    let a = Eq40::new(case.params().mu()).unwrap();
    let s = setup(
        *case.params(),
        InitialState { x0: 5.0, v0: 0.1 },
        0.0,
        0.5,
        SgnRule::Exact,
        Criterion::LeastSquares,
    );
    let problem = SegmentProblem::new(s, &a).unwrap();
    let p0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 3.0];
    let u0 = nalgebra::DVector::from_vec(problem.to_internal(&p0));
    let log = Arc::new(Mutex::new(Vec::new()));
    let res = Executor::new(
        LocalProblem::new(&problem),
        LevenbergMarquardt::new(LocalSettings::default()).unwrap(),
    )
    .configure(|st| st.param(u0).max_iters(25))
    .add_observer(Recorder(Arc::clone(&log)), ObserverMode::Always)
    .run()
    .unwrap();
    let log = log.lock().unwrap();
    assert!(!log.is_empty());
    // One observation per iteration (argmin counts the iteration after observing it).
    assert_eq!(log.len() as u64, res.state.get_iter());
    assert!(log.windows(2).all(|w| w[1].1 <= w[0].1), "{log:?}");
    let start = problem.cost_at_params(&p0);
    assert!(
        res.state.get_best_cost() < start,
        "{} vs {start}",
        res.state.get_best_cost()
    );
}

#[test]
fn criterion_and_method_names_round_trip_and_unknown_names_are_typed() {
    for (c, name) in [
        (Criterion::LeastSquares, "least-squares"),
        (Criterion::Collocation, "collocation"),
        (Criterion::Galerkin, "galerkin"),
    ] {
        assert_eq!(c.to_string(), name);
        assert_eq!(name.parse::<Criterion>(), Ok(c));
    }
    for (m, name) in [
        (Method::LevenbergMarquardt, "levenberg-marquardt"),
        (Method::GaussNewton, "gauss-newton"),
        (Method::TrustRegion, "trust-region"),
    ] {
        assert_eq!(m.to_string(), name);
        assert_eq!(name.parse::<Method>(), Ok(m));
    }
    assert!(matches!(
        "least squares".parse::<Criterion>(),
        Err(OptimError::UnknownName { field: "criterion", ref value, .. }) if value == "least squares"
    ));
    assert!(matches!(
        "lm".parse::<Method>(),
        Err(OptimError::UnknownName { field: "method", ref value, .. }) if value == "lm"
    ));
}
