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
    Criterion, FitSettings, LocalSettings, Method, Multistart, RefineSettings, SegmentProblem,
    base_point, fit_local, refine_from,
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

/// The paper's step-1 problem wrapped for the `levenberg-marquardt` crate.
struct RustCv<'p, 'a> {
    inner: &'p SegmentProblem<'a>,
    u: DVector<f64>,
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for RustCv<'_, '_> {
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
        let mut r = DVector::zeros(self.inner.n_residuals());
        self.inner
            .residuals(self.u.as_slice(), r.as_mut_slice())
            .then_some(r)
    }
    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let (m, n) = (self.inner.n_residuals(), self.inner.n_params());
        let mut j = DMatrix::zeros(m, n);
        self.inner
            .jacobian(self.u.as_slice(), j.as_mut_slice())
            .then_some(j)
    }
}

/// `J` at internal coordinates `u` (∞ where the problem refuses them).
fn cost(problem: &SegmentProblem<'_>, u: &[f64]) -> f64 {
    let mut r = vec![0.0; problem.n_residuals()];
    if problem.residuals(u, &mut r) {
        r.iter().map(|v| v * v).sum()
    } else {
        f64::INFINITY
    }
}

fn time_it<T: Send>(f: impl Fn(usize) -> T + Sync + Send) -> (f64, Vec<T>) {
    let t = Instant::now();
    let out: Vec<T> = (0..STARTS).into_par_iter().map(f).collect();
    (t.elapsed().as_secs_f64(), out)
}

fn best(costs: impl Iterator<Item = f64>) -> f64 {
    costs
        .filter(|c| c.is_finite())
        .fold(f64::INFINITY, f64::min)
}

/// Where the default LM's time goes on the 64-start job: the same fits run one after another
/// on one thread (no contention between threads), with the time spent inside each residual
/// and Jacobian pass clocked where it happens.
struct Breakdown {
    seconds: f64,
    residual_evals: u64,
    jacobian_evals: u64,
    residual_s: f64,
    jacobian_s: f64,
    nodes: usize,
}

fn breakdown_json(b: &Breakdown) -> Value {
    json!({
        "lm_sequential_seconds": b.seconds, "residual_evals": b.residual_evals,
        "jacobian_evals": b.jacobian_evals, "residual_seconds": b.residual_s,
        "jacobian_seconds": b.jacobian_s, "nodes": b.nodes,
    })
}

/// The segment problem as an argmin operator that clocks its own passes.
struct Clocked<'p, 'a, 'c> {
    inner: ArgminBaseline<'p, 'a>,
    residual: &'c std::cell::Cell<(u64, f64)>,
    jacobian: &'c std::cell::Cell<(u64, f64)>,
}

impl argmin::core::Operator for Clocked<'_, '_, '_> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, u: &DVector<f64>) -> Result<DVector<f64>, argmin::core::Error> {
        let t = Instant::now();
        // A refused point is a NaN residual, as `oham_optim::LocalProblem` makes it.
        let r = self
            .inner
            .apply(u)
            .unwrap_or_else(|_| DVector::from_element(self.inner.inner.n_residuals(), f64::NAN));
        let (n, s) = self.residual.get();
        self.residual.set((n + 1, s + t.elapsed().as_secs_f64()));
        Ok(r)
    }
}

impl argmin::core::Jacobian for Clocked<'_, '_, '_> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, u: &DVector<f64>) -> Result<DMatrix<f64>, argmin::core::Error> {
        let t = Instant::now();
        let p = self.inner.inner;
        let j = self
            .inner
            .jacobian(u)
            .unwrap_or_else(|_| DMatrix::from_element(p.n_residuals(), p.n_params(), f64::NAN));
        let (n, s) = self.jacobian.get();
        self.jacobian.set((n + 1, s + t.elapsed().as_secs_f64()));
        Ok(j)
    }
}

/// Runs the default LM from every start, one after another, through the generic solver entry
/// on a [`Clocked`] problem; the iterations are those of `fit_local` (same residuals, same
/// Jacobian, same solver), which the caller checks.
fn sequential_breakdown(
    problem: &SegmentProblem<'_>,
    starts: &[Vec<f64>],
    lm: &LocalSettings,
) -> Result<(Breakdown, u64), String> {
    use argmin::core::{Jacobian as _, Operator as _};
    let (res, jac) = (
        std::cell::Cell::new((0, 0.0)),
        std::cell::Cell::new((0, 0.0)),
    );
    // warm the caches once, outside the clock
    let warm = ArgminBaseline { inner: problem };
    let _ = warm.apply(&DVector::from_column_slice(&starts[0]));
    let _ = warm.jacobian(&DVector::from_column_slice(&starts[0]));
    let mut iterations = 0;
    let t = Instant::now();
    for u0 in starts {
        let clocked = Clocked {
            inner: ArgminBaseline { inner: problem },
            residual: &res,
            jacobian: &jac,
        };
        let fit = oham_optim::least_squares(clocked, u0, lm).map_err(|e| e.to_string())?;
        iterations += fit.stats.iterations;
    }
    let seconds = t.elapsed().as_secs_f64();
    let ((nr, sr), (nj, sj)) = (res.get(), jac.get());
    Ok((
        Breakdown {
            seconds,
            residual_evals: nr,
            jacobian_evals: nj,
            residual_s: sr,
            jacobian_s: sj,
            nodes: problem.n_residuals(),
        },
        iterations,
    ))
}

type FitRows = (Vec<Row>, f64, f64, Vec<(&'static str, Breakdown)>);

fn fit_rows(case: &Case) -> Result<FitRows, String> {
    let (ansatz, setup) = paper_step1();
    let problem = SegmentProblem::new(setup, &ansatz).map_err(|e| e.to_string())?;
    let kinds: Vec<_> = (0..ansatz.n_params())
        .map(|i| ansatz.param_kind(i))
        .collect();
    let start = InitialState {
        x0: case.a(),
        v0: case.v0(),
    };
    let fs = FitSettings::default();
    let base = base_point(&kinds, case.params(), &start, fs.rate_guess);
    let ms = Multistart {
        count: STARTS,
        ..Multistart::default()
    };
    let scale = start.x0.abs().max(start.v0.abs()).max(1e-3);
    let starts = ms.starts_bounded(&kinds, &base, problem.upper(), scale);
    let internal: Vec<Vec<f64>> = starts.iter().map(|p| to_internal(&kinds, p)).collect();
    let lm = LocalSettings::default();
    let mut rows = Vec::new();

    // The job as a user runs it: `oham fit crates/oham/examples/step1_64.toml`, through the
    // library function the command calls (the reference solve and the error estimate
    // included; only writing the files is left out).
    let cfg = Config::load(&step1_config()).map_err(|e| e.to_string())?;
    if cfg.fit.mode != FitMode::Breakpoints(vec![0.0, 3.5])
        || cfg.fit.starts != STARTS
        || cfg.fit.ansatz != AnsatzChoice::Eq40
        || cfg.fit.criterion != Criterion::LeastSquares
        || cfg.case.params() != case.params()
    {
        return Err(format!(
            "{} is no longer the {STARTS}-start eq. (40) least-squares fit of [0, 3.5] on the paper's case",
            step1_config().display()
        ));
    }
    let t = Instant::now();
    let report =
        oham::run::fit(&cfg, &mut |_| ControlFlow::Continue(())).map_err(|e| e.to_string())?;
    let driver_s = t.elapsed().as_secs_f64();
    let driver_j = report.j;

    let mut breakdowns = Vec::new();
    for (name, s, note) in [
        (
            "oham LM (default)",
            lm,
            "faer QR of the damped system per trial, geodesic acceleration",
        ),
        (
            "oham LM, geodesic off",
            LocalSettings {
                geodesic: false,
                ..lm
            },
            "faer QR of the damped system per trial",
        ),
        (
            "oham trust-region (Moré)",
            LocalSettings {
                method: Method::TrustRegion,
                ..lm
            },
            "one pivoted QR per Jacobian, damped trials by Givens rotations on R",
        ),
        (
            "oham Gauss-Newton",
            LocalSettings {
                method: Method::GaussNewton,
                ..lm
            },
            "faer QR steps, backtracking",
        ),
    ] {
        let (sec, fits) = time_it(|i| fit_local(&problem, &starts[i], &s));
        let fits: Vec<_> = fits.into_iter().filter_map(Result::ok).collect();
        if s.method != Method::GaussNewton && s.geodesic == lm.geodesic {
            let (b, iterations) = sequential_breakdown(&problem, &internal, &s)?;
            let want: u64 = fits.iter().map(|f| f.stats.iterations).sum();
            if iterations != want {
                return Err(format!(
                    "the clocked sequential run made {iterations} iterations, the fits {want}"
                ));
            }
            breakdowns.push((s.method.name(), b));
        }
        rows.push(Row {
            solver: name,
            seconds: sec,
            best_j: best(fits.iter().map(|f| f.criterion_cost)),
            converged: fits.iter().filter(|f| f.termination.converged()).count(),
            note: format!(
                "{} iterations, {} residual and {} Jacobian passes in all; {note}; only decreasing steps",
                fits.iter().map(|f| f.stats.iterations).sum::<u64>(),
                fits.iter().map(|f| f.stats.residual_evals).sum::<u64>(),
                fits.iter().map(|f| f.stats.jacobian_evals).sum::<u64>(),
            ),
        });
    }
    let max_iters = lm.max_iters;
    // J of argmin's best point and its termination status.
    let outcome = |best: Option<&DVector<f64>>, status: &argmin::core::TerminationStatus| {
        let j = best.map_or(f64::INFINITY, |u| cost(&problem, u.as_slice()));
        (j, status.to_string())
    };
    let (sec, out) = time_it(|i| {
        Executor::new(
            ArgminBaseline { inner: &problem },
            GaussNewton::<f64>::new(),
        )
        .configure(|s| {
            s.param(DVector::from_vec(internal[i].clone()))
                .max_iters(max_iters)
        })
        .run()
        .map(|r| outcome(r.state.get_best_param(), &r.state.termination_status))
    });
    rows.push(argmin_row(
        "argmin GaussNewton",
        sec,
        out,
        "normal equations, (JᵀJ)⁻¹, every step accepted",
    ));
    let (sec, out) = time_it(|i| {
        let ls = ArmijoCondition::new(1e-4).map(BacktrackingLineSearch::new)?;
        Executor::new(ArgminBaseline { inner: &problem }, GaussNewtonLS::new(ls))
            .configure(|s| {
                s.param(DVector::from_vec(internal[i].clone()))
                    .max_iters(max_iters)
            })
            .run()
            .map(|r| outcome(r.state.get_best_param(), &r.state.termination_status))
    });
    rows.push(argmin_row(
        "argmin GaussNewtonLS",
        sec,
        out,
        "normal equations, backtracking (Armijo 1e-4)",
    ));
    let (sec, out) = time_it(|i| {
        let p = RustCv {
            inner: &problem,
            u: DVector::from_vec(internal[i].clone()),
        };
        let (p, report) = RustCvLm::new().minimize(p);
        (cost(&problem, p.u.as_slice()), report.termination)
    });
    rows.push(Row {
        solver: "levenberg-marquardt crate 0.15",
        seconds: sec,
        best_j: best(out.iter().map(|o| o.0)),
        converged: out.iter().filter(|o| o.1.was_successful()).count(),
        note: "MINPACK's lmder port, default tolerances".into(),
    });
    Ok((rows, driver_s, driver_j, breakdowns))
}

fn argmin_row(
    name: &'static str,
    sec: f64,
    out: Vec<Result<(f64, String), argmin::core::Error>>,
    note: &str,
) -> Row {
    let failed = out.iter().filter(|o| o.is_err()).count();
    let ok: Vec<(f64, String)> = out.into_iter().filter_map(Result::ok).collect();
    Row {
        solver: name,
        seconds: sec,
        best_j: best(ok.iter().map(|o| o.0)),
        converged: ok.iter().filter(|o| o.1.contains("converged")).count(),
        note: format!("{note}; {failed} starts ended in an error"),
    }
}

/// The SciPy peer: `(seconds, best J)` parsed from its one summary line.
fn scipy(python: &str, processes: usize) -> Result<(f64, f64), String> {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/peer/scipy_fit_baseline.py");
    let out = std::process::Command::new(python)
        .args([script, "513", &STARTS.to_string(), &processes.to_string()])
        .output()
        .map_err(|e| format!("{python}: {e}"))?;
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr)
            .lines()
            .last()
            .unwrap_or("failed")
            .to_string());
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let num_after = |key: &str| -> Option<f64> {
        let i = text.find(key)? + key.len();
        text[i..].split_whitespace().next()?.parse().ok()
    };
    match (num_after("total"), num_after("best J")) {
        (Some(t), Some(j)) => Ok((t, j)),
        _ => Err(format!("unexpected output: {text}")),
    }
}

/// One `oham fit` job timed as a user times it: the whole process of the release `oham`
/// binary (found beside this one), median of three runs.
struct ProcessRow {
    job: &'static str,
    method: &'static str,
    threads: usize,
    seconds: f64,
    j: f64,
    max_error: f64,
}

/// `config` with `method = "<method>"` in its `[fit]` table (added if absent).
fn with_method(config: &str, method: Method) -> String {
    let line = format!("method = \"{}\"", method.name());
    match config.find("[fit]") {
        Some(i) => format!("{}[fit]\n{line}{}", &config[..i], &config[i + 5..]),
        None => format!("{config}\n[fit]\n{line}\n"),
    }
}

fn process_rows(scratch: &std::path::Path, threads: usize) -> Result<Vec<ProcessRow>, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let oham = exe.with_file_name(format!("oham{}", std::env::consts::EXE_SUFFIX));
    if !oham.exists() {
        return Err(format!(
            "{} not found (cargo build --release -p oham-cli)",
            oham.display()
        ));
    }
    std::fs::create_dir_all(scratch).map_err(|e| e.to_string())?;
    let examples = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../crates/oham/examples");
    let mut rows = Vec::new();
    for (job, file) in [
        ("step1_64.toml", "step1_64.toml"),
        ("paper.toml", "paper.toml"),
    ] {
        let text =
            std::fs::read_to_string(examples.join(file)).map_err(|e| format!("{file}: {e}"))?;
        for method in [Method::LevenbergMarquardt, Method::TrustRegion] {
            let cfg = scratch.join(format!("{}-{file}", method.name()));
            std::fs::write(&cfg, with_method(&text, method)).map_err(|e| e.to_string())?;
            let report = scratch.join("report.json");
            let mut counts = vec![1];
            if threads > 1 {
                counts.push(threads);
            }
            for n in counts {
                let mut times = Vec::new();
                for _ in 0..3 {
                    let t = Instant::now();
                    let st = std::process::Command::new(&oham)
                        .arg("fit")
                        .arg(&cfg)
                        .arg("--quiet")
                        .arg("--out")
                        .arg(&report)
                        .env("RAYON_NUM_THREADS", n.to_string())
                        .status()
                        .map_err(|e| format!("{}: {e}", oham.display()))?;
                    times.push(t.elapsed().as_secs_f64());
                    if !st.success() {
                        return Err(format!("oham fit {file} ({method}): {st}"));
                    }
                }
                let r: Value = std::fs::read_to_string(&report)
                    .map_err(|e| e.to_string())
                    .and_then(|s| serde_json::from_str(&s).map_err(|e| e.to_string()))?;
                rows.push(ProcessRow {
                    job,
                    method: method.name(),
                    threads: n,
                    seconds: median(times),
                    j: r["J"].as_f64().unwrap_or(f64::NAN),
                    max_error: r["max_abs_error"].as_f64().unwrap_or(f64::NAN),
                });
            }
        }
    }
    Ok(rows)
}

/// `ode_solvers`' view of the system (x, v, y), sgn inline.
struct Peer(Params);

impl ode_solvers::System<f64, ode_solvers::Vector3<f64>> for Peer {
    fn system(&self, _t: f64, y: &ode_solvers::Vector3<f64>, dy: &mut ode_solvers::Vector3<f64>) {
        let p = &self.0;
        let (x, v, m) = (y[0], y[1], y[2]);
        dy[0] = v;
        dy[1] =
            -2.0 * p.c() * m - x - p.alpha() * x * x * x - p.beta() * oham_model::sgn(v) - p.f0();
        dy[2] = p.mu() * (v - m);
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn reference_rows(reps: usize) -> Result<Vec<Value>, String> {
    let paper = Case::PAPER;
    let p = *paper.params();
    let smooth = Case::new(
        Params::new(p.c(), p.mu(), p.alpha(), 0.0, p.f0()).map_err(|e| e.to_string())?,
        paper.a(),
        paper.v0(),
    )
    .map_err(|e| e.to_string())?;
    let t_end = 10.0;
    let mut rows = Vec::new();
    for (label, case) in [("paper's case", paper), ("smooth, β = 0", smooth)] {
        let problem = Problem::new(case, 0.0, t_end).map_err(|e| e.to_string())?;
        let truth = Dop853::new(1e-14, 1e-14)
            .and_then(|d| d.solve(&problem))
            .map_err(|e| e.to_string())?
            .final_state()
            .x;
        for tol in [1e-6, 1e-9, 1e-12] {
            let ours = Dop853::new(tol, tol).map_err(|e| e.to_string())?;
            let mut t_ours = Vec::new();
            let mut x_ours = f64::NAN;
            let mut st_ours = None;
            for _ in 0..reps {
                let t = Instant::now();
                let s = ours.solve(black_box(&problem)).map_err(|e| e.to_string())?;
                t_ours.push(t.elapsed().as_secs_f64());
                x_ours = s.final_state().x;
                st_ours = Some(*s.stats());
            }
            let st_ours = st_ours.ok_or("no repetition")?;
            let mut t_peer = Vec::new();
            let mut x_peer = f64::NAN;
            let mut steps_peer = 0;
            let (mut rejected_peer, mut rhs_peer) = (0, 0);
            for _ in 0..reps {
                let y0 = ode_solvers::Vector3::new(case.a(), case.v0(), 0.0);
                let mut s = ode_solvers::Dop853::from_param(
                    Peer(*case.params()),
                    0.0,
                    t_end,
                    t_end,
                    y0,
                    tol,
                    tol,
                    0.9,
                    0.0,
                    0.333,
                    6.0,
                    t_end,
                    0.0,
                    100_000,
                    1000,
                    ode_solvers::OutputType::Sparse,
                );
                let t = Instant::now();
                let st = s.integrate().map_err(|e| e.to_string())?;
                t_peer.push(t.elapsed().as_secs_f64());
                steps_peer = st.accepted_steps;
                rejected_peer = st.rejected_steps;
                rhs_peer = st.num_eval;
                x_peer = s.y_out().last().map_or(f64::NAN, |y| y[0]);
            }
            let (a, b) = (median(t_ours), median(t_peer));
            rows.push(json!({
                "case": label, "tol": tol,
                "ours_ms": a * 1e3, "ours_err": (x_ours - truth).abs(),
                "peer_ms": b * 1e3, "peer_err": (x_peer - truth).abs(),
                "peer_steps": steps_peer, "peer_rejected": rejected_peer, "peer_rhs": rhs_peer,
                "ours_steps": st_ours.accepted, "ours_rejected": st_ours.rejected,
                "ours_rhs": st_ours.rhs_evals, "ours_restarts": st_ours.event_restarts,
                "speed_ratio": b / a,
            }));
        }
    }
    Ok(rows)
}

fn ansatz_ns() -> Result<(f64, f64), String> {
    let (a, _) = paper_step1();
    let st = InitialState { x0: 5.0, v0: 0.1 };
    let p = oham_benches::paper_step1_params();
    let n = 200_000;
    let mut g = vec![oham_model::Jet::default(); a.n_params()];
    let mut acc = 0.0;
    let mut out = [0.0; 2];
    for (k, grad) in [false, true].into_iter().enumerate() {
        let t = Instant::now();
        for i in 0..n {
            let s = 3.5 * (i % 1000) as f64 / 1000.0;
            let j = if grad {
                a.eval_grad(&st, black_box(&p), black_box(s), &mut g)
            } else {
                a.eval(&st, black_box(&p), black_box(s))
            }
            .map_err(|e| e.to_string())?;
            acc += j.memory;
        }
        out[k] = t.elapsed().as_secs_f64() * 1e9 / f64::from(n);
    }
    black_box(acc);
    Ok((out[0], out[1]))
}

fn refine_rows() -> Result<Vec<Value>, String> {
    let case = Case::PAPER;
    let t1 = 10.0;
    let reference = Dop853::new(1e-12, 1e-12)
        .and_then(|d| d.solve(&Problem::new(case, 0.0, t1)?))
        .map_err(|e| e.to_string())?;
    let mu = case.params().mu();
    let eq40: Arc<dyn Ansatz> = Arc::new(Eq40::new(mu).map_err(|e| e.to_string())?);
    let grid: Arc<dyn Ansatz> = Arc::new(
        oham_ansatz::AnsatzBuilder::new(mu)
            .grid(2, &[1.0], &[1, 2, 3])
            .build()
            .map_err(|e| e.to_string())?,
    );
    let mut rows = Vec::new();
    for (label, ansatz, tol) in [
        ("eq. (40), J/L ≤ 1e-7 (the reproduction's)", eq40, 1e-7),
        (
            "grid d2 h1,2,3, J/L ≤ 1e-11 (the tool's defaults)",
            grid,
            1e-11,
        ),
    ] {
        for (warm, margin, method) in [
            (0.0, 0.0, Method::LevenbergMarquardt),
            (1.0, 0.0, Method::LevenbergMarquardt),
            (0.0, 0.5, Method::LevenbergMarquardt),
            (0.0, 0.0, Method::TrustRegion),
            (0.0, 0.5, Method::TrustRegion),
        ] {
            let mut s = RefineSettings {
                tol_per_length: tol,
                warm_accept: warm,
                target_margin: margin,
                ..RefineSettings::default()
            };
            s.fit.local.method = method;
            let t = Instant::now();
            let state = oham_model::State::new(case.a(), case.v0(), 0.0);
            let sol = refine_from(case.params(), 0.0, state, t1, Arc::clone(&ansatz), &s)
                .map_err(|e| e.to_string())?;
            let secs = t.elapsed().as_secs_f64();
            let err = oham::reference::Score::against(
                |t| Ok::<_, oham::Error>(sol.eval(t)?.x),
                &reference,
                oham::reference::uniform_grid(0.0, t1, 4000),
            )
            .map_err(|e| e.to_string())?
            .max_abs;
            rows.push(json!({
                "setting": label, "warm_accept": warm, "target_margin": margin,
                "method": method.name(), "seconds": secs,
                "pieces": sol.pieces().len(), "fits": sol.fits(), "max_error": err,
            }));
        }
    }
    Ok(rows)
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
                }))
                .collect::<Vec<_>>()
        ),
        Err(e) => json!({"error": e}),
    };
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
        },
        "reproduce": {"seconds": repro_s, "timing_s": timing},
        "reference": refs,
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
