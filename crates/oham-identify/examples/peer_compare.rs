//! The speed and score of `oham identify` side by side with the SciPy peer
//! (`peer/scipy_identify_baseline.py`), on the same files, one thread each, in one run:
//!
//! ```sh
//! python3 -m venv target/peer-venv && target/peer-venv/bin/pip install numpy scipy
//! cargo run --release -p oham-identify --example peer_compare -- \
//!     --python target/peer-venv/bin/python --out docs/performance data/mr-rig/*.txt
//! ```
//!
//! Both score the whole record (the peer has no skipped window), NRMSE = RMSE/max|F|. Both
//! sides are timed by repetition, in CPU time of their one thread: one fit of a law to a file
//! calibrates, then a block of `max(3, ⌈--min-seconds / that⌉)` fits (default 0.3 s) is timed
//! as a whole and the time per fit is the block's over the count — so that a fit of
//! microseconds is timed as precisely as one of seconds (the calibration by the wall clock).
//! Each side times `--blocks` such blocks (default 3) and reports the fastest: the machines
//! these runs share change speed by a third from one second to the next, and the minimum is
//! the figure least disturbed by that, for both sides alike.
//!
//! **The same estimator.** The project's fits regress on `sgn v` itself, as the peer does
//! (`[data] sign = "sgn"`): the tool's default, `E[sgn v | noisy v]`, is a different
//! (less biased) estimator, whose NRMSE differs in the fifth digit and is no yardstick of
//! the speed of the same fit (docs/identify.md, the sign rule). Likewise the internal states
//! are integrated along `x` as measured, as the peer's are (`[data] smooth_x = false`; the
//! tool's default smooths it where its noise is resolved).
//!
//! **The Bingham body's models differ.** The peer integrates it by operator splitting (two
//! sub-steps per sample: an elastic step, then the plastic relaxation), the project exactly
//! for `x` linear between samples. So the table also gives the project's exact model at the
//! peer's optimum (its `k, fc, c0`, with the free scale and offset the peer fits beside them,
//! re-fitted): where that NRMSE is above the project's own, the peer's lower NRMSE is its
//! discretisation's, not a minimum the project missed.
//! `--law NAME` runs one law only. The project's clock is the thread's
//! `/proc/thread-self/schedstat` run time (nanoseconds; wall clock where unreadable), the
//! peer's `time.process_time` (its one NumPy thread: `OPENBLAS_NUM_THREADS=1`,
//! `OMP_NUM_THREADS=1`), the peer run by a driver that imports its script unchanged and
//! repeats its `LAWS[law]` calls. Writes `identify.md` and `identify.json` to `--out`.
#![allow(clippy::print_stdout, clippy::print_stderr)]

use oham_identify::data::Measurement;
use oham_identify::data::{DataSpec, SignRule, read_measurement};
use oham_identify::fit::{FitSettings, fit_law};
use oham_identify::laws::{LawKind, LawSpec, bingham_body_force};
use oham_identify::linear::bounded_ls;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

const LAWS: [(&str, LawKind, bool); 5] = [
    ("bingham", LawKind::Bingham, false),
    ("paper", LawKind::Paper, true),
    ("herschel-bulkley", LawKind::HerschelBulkley, false),
    ("bingham-body", LawKind::BinghamBody, true),
    ("bouc-wen", LawKind::BoucWen, true),
];

/// The peer's driver: imports the peer script unchanged and times each law on each file by
/// repetition (process CPU time), the fastest of `blocks` blocks:
/// `file \t law \t nrmse X \t T s \t reps \t parameters (JSON)`.
const PEER_DRIVER: &str = r#"
import sys, time, json, importlib.util
spec = importlib.util.spec_from_file_location("peer", sys.argv[1])
peer = importlib.util.module_from_spec(spec); spec.loader.exec_module(peer)
min_s = float(sys.argv[2]); blocks = int(sys.argv[3])
for path in sys.argv[4:]:
    t, x, v, F = peer.load(path)[:4]
    for law in peer.LAWS:
        c0 = time.process_time(); e, p = peer.LAWS[law](t, x, v, F)
        once = max(time.process_time() - c0, 1e-9)
        reps = max(3, int(-(-min_s // once)))
        best = float("inf")
        for _ in range(blocks):
            c0 = time.process_time()
            for _ in range(reps):
                e, p = peer.LAWS[law](t, x, v, F)
            best = min(best, time.process_time() - c0)
        par = json.dumps({k: float(val) for k, val in p.items()})
        print(f"{path}\t{law}\tnrmse {e:.8f}\t{best / reps:.9f} s\t{reps}\t{par}", flush=True)
"#;

/// The NRMSE of the project's exact Bingham body ([`bingham_body_force`]) at `(k, fc, c0)`
/// (SI) with a free scale `≥ 0` and offset re-fitted, as the peer fits them: the model
/// `p·u(k, fc, c0) + f0` is the Bingham body at `(pk, p·fc, p·c0)` (`u` scales with its three
/// parameters), so this is the project's model at the peer's optimum.
fn body_at(m: &Measurement, k: f64, fc: f64, c0: f64) -> f64 {
    let u = bingham_body_force(&m.t, &m.x, k, fc, c0);
    let one = vec![1.0; u.len()];
    let s = bounded_ls(&[&u, &one], &m.f, 0..u.len(), &[true, false]);
    let fmax = m.f.iter().fold(0.0f64, |a, f| a.max(f.abs()));
    (s.ssr / u.len() as f64).sqrt() / fmax
}

/// CPU time of this thread (s): the scheduler's run time, else the wall clock.
fn cpu_seconds(origin: Instant) -> (f64, &'static str) {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .filter(|&ns| ns > 0)
        .map_or_else(
            || (origin.elapsed().as_secs_f64(), "wall clock"),
            |ns| (ns as f64 * 1e-9, "thread CPU time"),
        )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (mut python, mut out, mut min_seconds, mut files) =
        (None, PathBuf::from("."), 0.3f64, Vec::new());
    let mut blocks = 3u32;
    let mut only: Option<String> = None;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--python" => python = args.next(),
            "--out" => out = PathBuf::from(args.next().ok_or("--out DIR")?),
            "--min-seconds" => min_seconds = args.next().ok_or("--min-seconds S")?.parse()?,
            "--law" => only = args.next(),
            "--blocks" => blocks = args.next().ok_or("--blocks K")?.parse::<u32>()?.max(1),
            _ => files.push(PathBuf::from(a)),
        }
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let peer = root.join("benches/peer/scipy_identify_baseline.py");
    // The peer's estimator: sgn v itself, the states along x as measured (the module docs).
    let spec = DataSpec {
        sign: SignRule::Plain,
        smooth_x: false,
        ..DataSpec::rig_mm()
    };
    // The peer's lines: file \t law \t nrmse X \t T s \t reps.
    let mut peer_rows: BTreeMap<(String, String), (f64, f64, u64)> = BTreeMap::new();
    let mut peer_params: BTreeMap<(String, String), serde_json::Value> = BTreeMap::new();
    if let Some(py) = &python {
        let o = Command::new(py)
            .arg("-c")
            .arg(PEER_DRIVER)
            .arg(&peer)
            .arg(min_seconds.to_string())
            .arg(blocks.to_string())
            .args(&files)
            .env("OPENBLAS_NUM_THREADS", "1")
            .env("OMP_NUM_THREADS", "1")
            .env("MKL_NUM_THREADS", "1")
            .output()?;
        if !o.status.success() {
            return Err(format!("peer failed: {}", String::from_utf8_lossy(&o.stderr)).into());
        }
        for line in String::from_utf8_lossy(&o.stdout).lines() {
            let f: Vec<&str> = line.split('\t').collect();
            if f.len() >= 5 {
                let nrmse: f64 = f[2].trim_start_matches("nrmse ").parse()?;
                let secs: f64 = f[3].trim_end_matches(" s").parse()?;
                let reps: u64 = f[4].parse()?;
                let key = (f[0].to_string(), f[1].to_string());
                if let Some(p) = f.get(5) {
                    peer_params.insert(key.clone(), serde_json::from_str(p)?);
                }
                peer_rows.insert(key, (nrmse, secs, reps));
            }
        }
    }
    let origin = Instant::now();
    let clock = cpu_seconds(origin).1;
    let mut md = format!(
        "# `oham identify` against the SciPy peer\n\nGenerated by `cargo run --release -p oham-identify --example peer_compare` (see its docs);\n\
         one thread each, the same files, the whole record scored (NRMSE = RMSE/max|F|).\n\
         Times per fit by repetition: each side times {blocks} blocks of max(3, ⌈{min_seconds} s / one fit⌉) fits of a law to a file,\n\
         each block as a whole, and reports the fastest block (the project's clock: {clock}; the peer's: `time.process_time`).\n\
         Targets: ≥ 10× the peer for the laws without memory or internal state (`bingham` and\n\
         `herschel-bulkley`: issue 20's \"linear laws\", read as the memory-free, state-free ones —\n\
         Herschel–Bulkley's flow index is the one nonlinear parameter of a memoryless law), ≥ 100× for\n\
         the laws with memory (`paper`) or an internal state (`bingham-body`, `bouc-wen`), NRMSE no\n\
         worse than the peer's (to 1e-6 relative: both print it rounded). Both regress on `sgn v` itself\n\
         (`[data] sign = \"sgn\"`, the peer's estimator; the tool's default is its expectation given the noise)\n\
         and integrate the internal states along x as measured (`[data] smooth_x = false`, as the peer).\n\
         *Project's model at the peer's optimum*: the Bingham body only (its two discretisations differ,\n\
         see the example's docs) — the project's exact model at the peer's `k, fc, c0` with the peer's\n\
         free scale and offset re-fitted; above the project's NRMSE, the peer's lower one is its\n\
         splitting's, not a minimum the project missed.\n\n\
         | file | law | project NRMSE | peer NRMSE | project's model at the peer's optimum | project time [ms] | fits | peer time [ms] | fits | speed-up | target | met |\n\
         |:--|:--|--:|--:|--:|--:|--:|--:|--:|--:|--:|:--|\n",
    );
    let mut json = Vec::new();
    for file in &files {
        let m = read_measurement(file, &spec, false)?;
        for (name, kind, stateful) in LAWS {
            if only.as_deref().is_some_and(|o| o != name) {
                continue;
            }
            let law = LawSpec::new(kind);
            // One fit to calibrate, then one timed block of enough fits (the clock is read
            // twice per block, not per fit).
            // (The calibration by the wall clock: the scheduler's run time of a running
            // thread advances at its ticks only, fine over a block, not over one fit.)
            let t0 = Instant::now();
            let mut fit = fit_law(&m, &law, &FitSettings::default())?;
            let once = t0.elapsed().as_secs_f64().max(1e-7);
            let reps = ((min_seconds / once).ceil() as u64).max(3);
            let mut t = f64::INFINITY;
            for _ in 0..blocks {
                let t0 = cpu_seconds(origin).0;
                for _ in 0..reps {
                    fit = fit_law(&m, &law, &FitSettings::default())?;
                }
                t = t.min((cpu_seconds(origin).0 - t0) / reps as f64);
            }
            let key = (file.display().to_string(), name.to_string());
            let target = if stateful { 100.0 } else { 10.0 };
            let (pn, pt, preps) = peer_rows
                .get(&key)
                .copied()
                .unwrap_or((f64::NAN, f64::NAN, 0));
            let at_peer = match (name, peer_params.get(&key)) {
                ("bingham-body", Some(p)) => {
                    let g = |k: &str| p.get(k).and_then(serde_json::Value::as_f64);
                    match (g("k"), g("fc"), g("c0")) {
                        // The peer's k in N/mm and c0 in N·s/mm (it reads x in mm, v in mm/s).
                        (Some(k), Some(fc), Some(c0)) => Some(body_at(&m, 1e3 * k, fc, 1e3 * c0)),
                        _ => None,
                    }
                }
                _ => None,
            };
            let speedup = pt / t;
            let met = speedup >= target && fit.scores.nrmse <= pn * (1.0 + 1e-6);
            writeln!(
                md,
                "| {} | {name} | {:.5} | {:.5} | {} | {:.4} | {reps} | {:.3} | {preps} | {:.1}× | {target:.0}× | {} |",
                file.file_name()
                    .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
                fit.scores.nrmse,
                pn,
                at_peer.map_or_else(|| "—".to_string(), |v| format!("{v:.5}")),
                t * 1e3,
                pt * 1e3,
                speedup,
                if pn.is_nan() {
                    "no peer run"
                } else if met {
                    "yes"
                } else {
                    "no"
                }
            )?;
            json.push(serde_json::json!({
                "file": key.0, "law": name, "nrmse": fit.scores.nrmse, "peer_nrmse": pn,
                "nrmse_at_peer_optimum": at_peer,
                "seconds": t, "fits": reps, "peer_seconds": pt, "peer_fits": preps,
                "speedup": speedup, "target": target, "clock": clock,
                "converged": fit.search.converged, "iterations": fit.search.iterations,
                "evaluations": fit.search.evaluations, "met": met,
            }));
            eprintln!(
                "{} {name}: {:.5} vs {:.5}, {:.4} ms vs {:.3} ms ({:.1}x)",
                key.0,
                fit.scores.nrmse,
                pn,
                t * 1e3,
                pt * 1e3,
                speedup
            );
        }
    }
    std::fs::create_dir_all(&out)?;
    std::fs::write(out.join("identify.md"), md)?;
    std::fs::write(
        out.join("identify.json"),
        serde_json::to_string_pretty(&json)? + "\n",
    )?;
    println!("wrote {}", out.join("identify.md").display());
    Ok(())
}
