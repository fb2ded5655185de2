//! `oham identify`: one law fitted to one measured file (`data/mr-rig/5mm3Hz1A.txt`, whole
//! record scored), per law; and the free-decay fit of eq. (29) (§4) to the committed example
//! record (`crates/oham-identify/examples/decay/`: 1601 samples, sticking). The side-by-side
//! comparison with the SciPy peer is the example `oham-identify/examples/peer_compare.rs`
//! (docs/performance/identify.md; the peer has no free-decay fit).
use criterion::{Criterion, criterion_group, criterion_main};
use oham::identify::data::{DataSpec, read_measurement};
use oham::identify::decay::{DecayConfig, fit_decay, record_from_text};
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

fn bench_decay(c: &mut Criterion) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../crates/oham-identify/examples");
    let cfg_path = dir.join("decay.toml");
    let Ok(text) = std::fs::read_to_string(&cfg_path) else {
        return;
    };
    let Ok(cfg) = DecayConfig::from_toml(&cfg_path, &text) else {
        return;
    };
    let Some(path) = cfg.files.first() else {
        return;
    };
    let Ok(rec) = std::fs::read_to_string(path)
        .map_err(|_| ())
        .and_then(|t| record_from_text(path, &t, &cfg.columns, &cfg.units).map_err(|_| ()))
    else {
        return;
    };
    let mut g = c.benchmark_group("identify");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_millis(500));
    g.bench_function("free-decay", |b| {
        b.iter(|| fit_decay(black_box(&rec), cfg.time_scale, &cfg.settings))
    });
    g.finish();
}

criterion_group!(benches, bench, bench_decay);
criterion_main!(benches);
