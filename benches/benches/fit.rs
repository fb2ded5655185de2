//! One segment fit (the paper's step 1, from the paper's printed parameters and from a generic
//! start): the project's Levenberg–Marquardt solver against argmin's built-in `GaussNewton`;
//! the 64-start fit of step 1 with each local method (the speed target, `docs/performance.md`);
//! and the step-1 multistart (16 generated starts) on 1 and on 2 rayon threads.
//!
//! Before timing, the outcome of both local solvers from the same start is printed once to
//! stderr (final J, iterations, why it stopped): a faster solver that stops at a worse J is not
//! faster.
#![allow(clippy::print_stderr)] // A bench binary reports the solvers' outcomes once.
use argmin::core::Executor;
use argmin::solver::gaussnewton::GaussNewton;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DVector;
use oham_benches::{ArgminBaseline, paper_step1, paper_step1_params};
use oham_optim::to_internal;
use oham_optim::{LocalSettings, Multistart, SegmentProblem, fit_local, multistart};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let (ansatz, setup) = paper_step1();
    let problem = match SegmentProblem::new(setup, &ansatz) {
        Ok(p) => p,
        Err(e) => unreachable!("the paper's step-1 problem is valid: {e}"),
    };
    let lm = LocalSettings::default();
    let max_iters = lm.max_iters;
    let kinds: Vec<_> = (0..9)
        .map(|i| oham_ansatz::Ansatz::param_kind(&ansatz, i))
        .collect();
    // Two starts: the paper's printed parameters (close to a minimum), and a generic one —
    // all C's zero, λ = 0.3, ω = 2 (the kind of base point a multistart begins from).
    let generic = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 2.0];
    let mut g = c.benchmark_group("segment_fit");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_millis(500));
    for (label, p0) in [
        ("paper_start", paper_step1_params()),
        ("generic_start", generic),
    ] {
        let u0 = DVector::from_vec(to_internal(&kinds, &p0));
        match fit_local(&problem, &p0, &lm) {
            Ok(f) => eprintln!(
                "{label}: project LM: J {:.6e} -> {:.6e}, {} iterations, {:?}",
                f.start_cost, f.criterion_cost, f.stats.iterations, f.termination
            ),
            Err(e) => eprintln!("{label}: project LM failed: {e}"),
        }
        let gn = Executor::new(
            ArgminBaseline { inner: &problem },
            GaussNewton::<f64>::new(),
        )
        .configure(|s| s.param(u0.clone()).max_iters(max_iters))
        .run();
        match gn {
            // argmin's GaussNewton reports the residual norm ‖r‖ as its cost; J = ‖r‖².
            Ok(r) => eprintln!(
                "{label}: argmin GaussNewton: J -> {:.6e} (best), {} iterations, {}",
                r.state.best_cost * r.state.best_cost,
                r.state.iter,
                r.state.termination_status
            ),
            Err(e) => eprintln!("{label}: argmin GaussNewton failed: {e}"),
        }
        g.bench_function(format!("project_lm/{label}"), |b| {
            b.iter(|| fit_local(black_box(&problem), black_box(&p0), &lm))
        });
        g.bench_function(format!("argmin_gauss_newton/{label}"), |b| {
            b.iter(|| {
                let solver = GaussNewton::<f64>::new();
                // Plain Gauss–Newton may fail (singular JᵀJ) or diverge: timed either way.
                let res = Executor::new(ArgminBaseline { inner: &problem }, solver)
                    .configure(|s| s.param(u0.clone()).max_iters(max_iters))
                    .run();
                black_box(res.map(|r| r.state.best_cost).ok())
            })
        });
    }
    g.finish();

    // The speed target's job: the 64-start fit of step 1 as `oham fit` runs it
    // (`crates/oham/examples/step1_64.toml`), with each local method.
    let case = oham_model::Case::PAPER;
    let eq40: std::sync::Arc<dyn oham_ansatz::Ansatz> = std::sync::Arc::new(ansatz);
    let mut g = c.benchmark_group("fit64");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_millis(500));
    for (label, method) in [
        ("lm", oham_optim::Method::LevenbergMarquardt),
        ("gauss_newton", oham_optim::Method::GaussNewton),
    ] {
        let mut fs = oham_optim::FitSettings::default();
        fs.multistart.count = 64;
        fs.local.method = method;
        g.bench_function(label, |b| {
            b.iter(|| {
                oham_optim::fit_breakpoints(
                    black_box(&case),
                    &[0.0, 3.5],
                    std::sync::Arc::clone(&eq40),
                    &fs,
                )
            })
        });
    }
    g.finish();

    let starts = Multistart::default().starts(&kinds, &paper_step1_params(), 5.0);
    let mut g = c.benchmark_group("multistart_16");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(6))
        .warm_up_time(Duration::from_millis(500));
    for threads in [1, 2] {
        let Ok(pool) = rayon::ThreadPoolBuilder::new().num_threads(threads).build() else {
            continue;
        };
        g.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| pool.install(|| multistart(black_box(&problem), black_box(&starts), &lm)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
