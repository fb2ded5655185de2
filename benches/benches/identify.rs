//! `oham identify`: one law fitted to one measured file (`data/mr-rig/5mm3Hz1A.txt`, whole
//! record scored), per law. The side-by-side comparison with the SciPy peer is the example
//! `oham-identify/examples/peer_compare.rs` (docs/performance/identify.md).
use criterion::{Criterion, criterion_group, criterion_main};
use oham::identify::data::{DataSpec, read_measurement};
use oham::identify::fit::{FitSettings, fit_law};
use oham::identify::laws::{LawKind, LawSpec};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/mr-rig/5mm3Hz1A.txt");
    let spec = DataSpec::rig_mm();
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
