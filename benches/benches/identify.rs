//! `oham identify`: one law fitted to one measured file (`data/mr-rig/5mm3Hz1A.txt`, whole
//! record scored), per law. The side-by-side comparison with the SciPy peer is the example
//! `oham-identify/examples/peer_compare.rs` (docs/performance/identify.md).
use criterion::{Criterion, criterion_group, criterion_main};
use oham::identify::data::{Column, DataSpec, Differentiator, Skip, Unit, Units, read_measurement};
use oham::identify::fit::{FitSettings, fit_law};
use oham::identify::laws::{LawKind, LawSpec};
use std::collections::BTreeMap;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/mr-rig/5mm3Hz1A.txt");
    let u = |n: &str, si: f64| Unit { name: n.into(), si };
    let spec = DataSpec {
        columns: vec![Column::T, Column::X, Column::V, Column::F],
        units: Units {
            t: u("s", 1.0),
            x: u("mm", 1e-3),
            v: u("mm/s", 1e-3),
            f: u("N", 1.0),
        },
        skip: Skip::Cycles(0.0),
        differentiator: Differentiator::default(),
        from_name: None,
        table: BTreeMap::new(),
    };
    let Ok(m) = read_measurement(&file, &spec, false) else {
        return;
    };
    let mut g = c.benchmark_group("identify");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    for kind in LawKind::ALL {
        let law = LawSpec::new(kind);
        g.bench_function(kind.name(), |b| {
            b.iter(|| fit_law(black_box(&m), &law, &FitSettings::default()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
