//! The reference solvers on the paper's case over [0, 10]: DOP853 at rtol = atol = 1e-12 and
//! the paper's RK4 at h = 1e-3 (plain and switch-aware).
use criterion::{Criterion, criterion_group, criterion_main};
use oham_model::Case;
use oham_reference::{Dop853, Problem, Rk4};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let problem = match Problem::new(Case::PAPER, 0.0, 10.0) {
        Ok(p) => p,
        Err(e) => unreachable!("the paper's problem is valid: {e}"),
    };
    let mut g = c.benchmark_group("reference");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    if let Ok(dop) = Dop853::new(1e-12, 1e-12) {
        g.bench_function("dop853_1e-12", |b| {
            b.iter(|| dop.solve(black_box(&problem)))
        });
    }
    if let Ok(rk4) = Rk4::new(1e-3) {
        g.bench_function("rk4_h1e-3_plain", |b| {
            b.iter(|| rk4.solve(black_box(&problem)))
        });
        let aware = rk4.switch_aware(true);
        g.bench_function("rk4_h1e-3_switch_aware", |b| {
            b.iter(|| aware.solve(black_box(&problem)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
