//! One segment fit (the paper's step 1, from the paper's printed parameters): the project's
//! Levenberg–Marquardt solver against argmin's built-in `GaussNewton`; and the step-1
//! multistart (16 generated starts) on 1 and on 2 rayon threads.
//!
//! Before timing, the outcome of both local solvers from the same start is printed once to
//! stderr (final J, iterations, why it stopped): a faster solver that stops at a worse J is not
//! faster.
#![allow(clippy::print_stderr)] // A bench binary reports the solvers' outcomes once.
use argmin::core::Executor;
use argmin::solver::gaussnewton::GaussNewton;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DVector;
use oham_benches::{ArgminBaseline, PAPER_STEP1, internal_start, paper_step1};
use oham_optim::{LmSettings, Multistart, SegmentProblem, fit_local, multistart};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let (ansatz, setup) = paper_step1();
    let problem = match SegmentProblem::new(setup, &ansatz) {
        Ok(p) => p,
        Err(e) => unreachable!("the paper's step-1 problem is valid: {e}"),
    };
    let lm = LmSettings::default();
    let u0 = DVector::from_vec(internal_start(&ansatz));
    let max_iters = lm.max_iters;
    match fit_local(&problem, &PAPER_STEP1, &lm) {
        Ok(f) => eprintln!(
            "project LM: J {:.6e} -> {:.6e}, {} iterations, {:?}",
            f.start_cost, f.criterion_cost, f.stats.iterations, f.termination
        ),
        Err(e) => eprintln!("project LM failed: {e}"),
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
            "argmin GaussNewton: J -> {:.6e} (best), {} iterations, {}",
            r.state.best_cost * r.state.best_cost,
            r.state.iter,
            r.state.termination_status
        ),
        Err(e) => eprintln!("argmin GaussNewton failed: {e}"),
    }
    let mut g = c.benchmark_group("segment_fit");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_millis(500));
    g.bench_function("project_lm", |b| {
        b.iter(|| fit_local(black_box(&problem), black_box(&PAPER_STEP1), &lm))
    });
    g.bench_function("argmin_gauss_newton", |b| {
        b.iter(|| {
            let solver = GaussNewton::<f64>::new();
            // Plain Gauss–Newton may fail (singular JᵀJ) or diverge: the run is timed either way.
            let res = Executor::new(ArgminBaseline { inner: &problem }, solver)
                .configure(|s| s.param(u0.clone()).max_iters(max_iters))
                .run();
            black_box(res.map(|r| r.state.best_cost).ok())
        })
    });
    g.finish();

    let kinds: Vec<_> = (0..9)
        .map(|i| oham_ansatz::Ansatz::param_kind(&ansatz, i))
        .collect();
    let starts = Multistart::default().starts(&kinds, &PAPER_STEP1, 5.0);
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
