//! Eq. (40): one evaluation and one evaluation with the parameter gradient at one time.
use criterion::{Criterion, criterion_group, criterion_main};
use oham_ansatz::Ansatz;
use oham_benches::{paper_step1, paper_step1_params};
use oham_model::Jet;
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let (ansatz, setup) = paper_step1();
    let p = paper_step1_params();
    let mut g = c.benchmark_group("eq40");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500));
    g.bench_function("eval", |b| {
        b.iter(|| ansatz.eval(black_box(&setup.start), black_box(&p), black_box(1.7)))
    });
    let mut grad = vec![Jet::default(); ansatz.n_params()];
    g.bench_function("eval_grad", |b| {
        b.iter(|| {
            ansatz.eval_grad(
                black_box(&setup.start),
                black_box(&p),
                black_box(1.7),
                &mut grad,
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
