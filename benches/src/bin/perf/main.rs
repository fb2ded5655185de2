//! `cargo run --release -p oham-benches --bin perf -- [--out DIR] [--python PY] [--reps N]`
//!
//! One sitting, one machine, every number of `docs/performance.md`'s targets measured side by
//! side, so that the ratios carry over to other machines (absolute times do not):
//!
//! 1. **The 64-start fit of the paper's step 1** `[0, 3.5]` (eq. (40), `J = ∫R²`, the
//!    optimiser's default quadrature), from the very starts `oham fit` generates: the project's
//!    Levenberg–Marquardt (the default, and without geodesic acceleration), the project's
//!    trust-region LM (Moré, `Method::TrustRegion`), the project's Gauss–Newton, argmin's `GaussNewton` and
//!    `GaussNewtonLS` (backtracking, Armijo), and the `levenberg-marquardt` crate (MINPACK's
//!    algorithm), each on the same residual vector and analytic Jacobian, starts in parallel with
//!    rayon. Reported: wall time, best `J`, share of starts whose solver reports convergence
//!    by its own criterion. Beside them the SciPy peer (`benches/peer/scipy_fit_baseline.py`,
//!    513 Simpson points, `least_squares(method="lm")`), run with `--python` (a Python with
//!    NumPy and SciPy; without it the row says "not run").
//!    Then the same job **as a user times it**: the whole release `oham fit FILE --quiet` process
//!    (the `oham` binary beside this one; `cargo build --release -p oham-cli` first) for
//!    `step1_64.toml` and `paper.toml`, each with the default and the trust-region method, on
//!    one thread (`RAYON_NUM_THREADS=1`) and on all, against the SciPy peer in one process and
//!    in a `multiprocessing.Pool` of as many workers (the peer's third argument).
//! 2. **`cargo xtask reproduce`**: the reproduction run in-process into a scratch directory,
//!    its per-stage timing.
//! 3. **The reference against `ode_solvers`' `Dop853`** (sparse output, `sgn` inline, same
//!    `rtol = atol`): error of `x(10)` against our DOP853 at `1e-14`, median time of `--reps`
//!    runs, on the paper's case and on its smooth `β = 0` variant.
//! 4. **The ansatz**: ns per `eval` / `eval_grad` of eq. (40).
//! 5. **Refined mode with and without `warm_accept`, `target_margin = 0.5`, and the trust-region method** (the generated starts only where the warm
//!    starts miss the tolerance): the reproduction's refined run (eq. (40), `J/L ≤ 1e-7`) and
//!    the `oham` tool's defaults (the builder's grid, `J/L ≤ 1e-11`) on the paper's case: time,
//!    pieces, fits and max error against DOP853 at 1e-12.
//! 6. **NIST StRD** (Misra1a, Thurber, NIST's starts): our trust-region and LM against the
//!    `levenberg-marquardt` crate on the same residuals and Jacobian, median time of `--reps`.
//!
//! Writes `DIR/perf.json` and `DIR/perf.md` (default `DIR = target/perf`); the committed copy is
//! `docs/performance/`. Takes about a minute on 2 cores (the SciPy peer alone ~10–25 s).
#![allow(clippy::print_stdout, clippy::print_stderr)] // A binary: it reports to the terminal.

use argmin::core::{Executor, State};
use argmin::solver::gaussnewton::{GaussNewton, GaussNewtonLS};
use argmin::solver::linesearch::BacktrackingLineSearch;
use argmin::solver::linesearch::condition::ArmijoCondition;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt as RustCvLm};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use oham::config::{AnsatzChoice, Config, FitMode};
use oham_ansatz::{Ansatz, Eq40, InitialState};
use oham_benches::{ArgminBaseline, paper_step1};
use oham_model::{Case, Params};
use oham_optim::to_internal;
use oham_optim::{
    Criterion, FitSettings, LocalSettings, Method, Multistart, RefineSettings, Screen,
    SegmentProblem, base_point, fit_local, refine_from,
};
use oham_reference::{Dop853, Problem};
use rayon::prelude::*;
use serde_json::{Value, json};
use std::hint::black_box;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

mod fits;
mod nist;
mod reference;
use fits::*;
use nist::*;
use reference::*;

/// A problem's residuals and Jacobian at `u`, for the `levenberg-marquardt` crate.
pub(crate) trait ForMinpack {
    /// The residual vector (`None` where the problem refuses `u`).
    fn residuals_at(&self, u: &DVector<f64>) -> Option<DVector<f64>>;
    /// The Jacobian (`None` where the problem refuses `u`).
    fn jacobian_at(&self, u: &DVector<f64>) -> Option<DMatrix<f64>>;
}

/// A [`ForMinpack`] problem at the point `u`, as the `levenberg-marquardt` crate's
/// `LeastSquaresProblem` (the same residual and Jacobian our solvers are given).
pub(crate) struct Minpack<P> {
    pub(crate) inner: P,
    pub(crate) u: DVector<f64>,
}

impl<P: ForMinpack> LeastSquaresProblem<f64, Dyn, Dyn> for Minpack<P> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;
    fn set_params(&mut self, x: &DVector<f64>) {
        self.u.copy_from(x);
    }
    fn params(&self) -> DVector<f64> {
        self.u.clone()
    }
    fn residuals(&self) -> Option<DVector<f64>> {
        self.inner.residuals_at(&self.u)
    }
    fn jacobian(&self) -> Option<DMatrix<f64>> {
        self.inner.jacobian_at(&self.u)
    }
}

/// The config of the speed target's job, `crates/oham/examples/step1_64.toml`.
fn step1_config() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../crates/oham/examples/step1_64.toml")
}

/// Starts of the fit benchmark (the job: `starts = 64`).
const STARTS: usize = 64;

struct Args {
    out: PathBuf,
    python: Option<String>,
    reps: usize,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        out: PathBuf::from("target/perf"),
        python: None,
        reps: 21,
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let mut val = || it.next().ok_or(format!("{k} needs a value"));
        match k.as_str() {
            "--out" => a.out = PathBuf::from(val()?),
            "--python" => a.python = Some(val()?),
            "--reps" => {
                let v = val()?;
                a.reps = v
                    .parse()
                    .ok()
                    .filter(|n| *n >= 1)
                    .ok_or(format!("--reps {v}: must be an integer >= 1"))?;
            }
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    Ok(a)
}

/// One solver's outcome over all starts.
struct Row {
    solver: &'static str,
    seconds: f64,
    best_j: f64,
    converged: usize,
    note: String,
}

fn row_json(r: &Row) -> Value {
    json!({
        "solver": r.solver, "seconds": r.seconds, "best_J": r.best_j,
        "starts": STARTS, "converged": r.converged, "note": r.note,
    })
}

fn run(args: &Args) -> Result<(), String> {
    let case = Case::PAPER;
    eprintln!("perf: the 64-start fit, five solvers …");
    let (rows, driver_s, driver_j, breakdowns) = fit_rows(&case)?;
    let threads = rayon::current_num_threads();
    let sc = match &args.python {
        Some(py) => {
            eprintln!("perf: the SciPy peer ({py}), one process …");
            Some(scipy(py, 1))
        }
        None => None,
    };
    let sc_pool = match &args.python {
        Some(py) if threads > 1 => {
            eprintln!("perf: the SciPy peer ({py}), a Pool of {threads} …");
            Some(scipy(py, threads))
        }
        _ => None,
    };
    eprintln!("perf: `oham fit` as a process …");
    let pscratch = std::env::temp_dir().join(format!("oham-perf-fit-{}", std::process::id()));
    let procs = process_rows(&pscratch, threads);
    let _ = std::fs::remove_dir_all(&pscratch);
    let procs_json = match &procs {
        Ok(rows) => json!(
            rows.iter()
                .map(|r| json!({
                    "job": r.job, "method": r.method, "threads": r.threads,
                    "seconds": r.seconds, "J": r.j, "max_error": r.max_error,
                    "screen": r.screen.map(|(i, k)| json!({"iterations": i, "keep": k})),
                    "pruned": r.pruned,
                }))
                .collect::<Vec<_>>()
        ),
        Err(e) => json!({"error": e}),
    };
    eprintln!("perf: the screening rule's ranks …");
    let seeds: Vec<u64> = std::iter::once(Multistart::default().seed)
        .chain(1..=6)
        .collect();
    let screen_ranks = screen_rank_rows(&seeds)?;
    eprintln!("perf: the reproduction …");
    let scratch = std::env::temp_dir().join(format!("oham-perf-{}", std::process::id()));
    let opts = oham_study::reproduction::ReproduceOpts {
        out: Some(scratch.clone()),
        ..Default::default()
    };
    let t = Instant::now();
    oham_study::reproduction::run(&opts, &mut |_| {}).map_err(|e| e.to_string())?;
    let repro_s = t.elapsed().as_secs_f64();
    let fig5: Value = std::fs::read_to_string(scratch.join("fig5.json"))
        .map_err(|e| e.to_string())
        .and_then(|s| serde_json::from_str(&s).map_err(|e| e.to_string()))?;
    let _ = std::fs::remove_dir_all(&scratch);
    let timing = fig5.get("timing_s").cloned().unwrap_or(Value::Null);
    eprintln!(
        "perf: the reference against ode_solvers ({} repetitions) …",
        args.reps
    );
    let refs = reference_rows(args.reps)?;
    eprintln!("perf: the local solvers on NIST's problems …");
    let nist = nist_rows(args.reps)?;
    let (eval_ns, grad_ns) = ansatz_ns()?;
    eprintln!("perf: refined mode with and without warm_accept …");
    let refine = refine_rows()?;

    let peer_json = |sc: &Option<Result<(f64, f64), String>>, processes: usize| match sc {
        None => json!({"run": false, "processes": processes}),
        Some(Ok((t, j))) => {
            json!({"run": true, "seconds": t, "best_J": j, "processes": processes})
        }
        Some(Err(e)) => json!({"run": false, "error": e, "processes": processes}),
    };
    let scipy_json = peer_json(&sc, 1);
    let scipy_pool_json = peer_json(&sc_pool, threads);
    let report = json!({
        "threads": threads,
        "fit64": {
            "driver_seconds": driver_s, "driver_J": driver_j,
            "solvers": rows.iter().map(row_json).collect::<Vec<_>>(),
            "lm_breakdown": breakdowns.iter().find(|b| b.0 == Method::LevenbergMarquardt.name())
                .map_or(Value::Null, |b| breakdown_json(&b.1)),
            "breakdowns": breakdowns.iter().map(|(m, b)| {
                let mut v = breakdown_json(b);
                v["method"] = json!(m);
                v
            }).collect::<Vec<_>>(),
            "scipy": scipy_json,
            "scipy_pool": scipy_pool_json,
            "process": procs_json,
            "screen_ranks": screen_ranks,
        },
        "reproduce": {"seconds": repro_s, "timing_s": timing},
        "reference": refs,
        "nist": nist,
        "ansatz_ns": {"eval": eval_ns, "eval_grad": grad_ns},
        "refine_warm_accept": refine,
    });
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let jpath = args.out.join("perf.json");
    let text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())? + "\n";
    std::fs::write(&jpath, text).map_err(|e| format!("{}: {e}", jpath.display()))?;
    let md = oham_study::perf::markdown(&report);
    let mpath = args.out.join("perf.md");
    std::fs::write(&mpath, &md).map_err(|e| format!("{}: {e}", mpath.display()))?;
    print!("{md}");
    eprintln!("perf: wrote {} and {}", jpath.display(), mpath.display());
    Ok(())
}

fn main() -> ExitCode {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("perf: {e}");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("perf: {e}");
            ExitCode::FAILURE
        }
    }
}
