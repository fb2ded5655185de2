//! Target 1: the 64-start fit of step 1 by every local solver, and the same job as a user
//! times it (the `oham fit` process against the SciPy peer).

use super::*;

/// The paper's step-1 problem as the `levenberg-marquardt` crate sees it ([`Minpack`]).
impl ForMinpack for &SegmentProblem<'_> {
    fn residuals_at(&self, u: &DVector<f64>) -> Option<DVector<f64>> {
        let mut r = DVector::zeros(self.n_residuals());
        self.residuals(u.as_slice(), r.as_mut_slice()).then_some(r)
    }
    fn jacobian_at(&self, u: &DVector<f64>) -> Option<DMatrix<f64>> {
        let mut j = DMatrix::zeros(self.n_residuals(), self.n_params());
        self.jacobian(u.as_slice(), j.as_mut_slice()).then_some(j)
    }
}

/// `J` at internal coordinates `u` (∞ where the problem refuses them).
pub(crate) fn cost(problem: &SegmentProblem<'_>, u: &[f64]) -> f64 {
    let mut r = vec![0.0; problem.n_residuals()];
    if problem.residuals(u, &mut r) {
        r.iter().map(|v| v * v).sum()
    } else {
        f64::INFINITY
    }
}

pub(crate) fn time_it<T: Send>(f: impl Fn(usize) -> T + Sync + Send) -> (f64, Vec<T>) {
    let t = Instant::now();
    let out: Vec<T> = (0..STARTS).into_par_iter().map(f).collect();
    (t.elapsed().as_secs_f64(), out)
}

pub(crate) fn best(costs: impl Iterator<Item = f64>) -> f64 {
    costs
        .filter(|c| c.is_finite())
        .fold(f64::INFINITY, f64::min)
}

/// Where the default LM's time goes on the 64-start job: the same fits run one after another
/// on one thread (no contention between threads), with the time spent inside each residual
/// and Jacobian pass clocked where it happens.
pub(crate) struct Breakdown {
    seconds: f64,
    residual_evals: u64,
    jacobian_evals: u64,
    residual_s: f64,
    jacobian_s: f64,
    nodes: usize,
}

pub(crate) fn breakdown_json(b: &Breakdown) -> Value {
    json!({
        "lm_sequential_seconds": b.seconds, "residual_evals": b.residual_evals,
        "jacobian_evals": b.jacobian_evals, "residual_seconds": b.residual_s,
        "jacobian_seconds": b.jacobian_s, "nodes": b.nodes,
    })
}

/// The segment problem as an argmin operator that clocks its own passes.
pub(crate) struct Clocked<'p, 'a, 'c> {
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
pub(crate) fn sequential_breakdown(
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

pub(crate) type FitRows = (Vec<Row>, f64, f64, Vec<(&'static str, Breakdown)>);

/// The step-1 job's `STARTS` generated starts from seed `seed` (the tool's own rule: base
/// point, rate guess, scale), and the ansatz's parameter kinds.
fn step1_starts(
    problem: &SegmentProblem<'_>,
    ansatz: &Eq40,
    case: &Case,
    seed: u64,
) -> (Vec<oham_ansatz::ParamKind>, Vec<Vec<f64>>) {
    let kinds: Vec<_> = (0..ansatz.n_params())
        .map(|i| ansatz.param_kind(i))
        .collect();
    let start = InitialState {
        x0: case.a(),
        v0: case.v0(),
    };
    let base = base_point(
        &kinds,
        case.params(),
        &start,
        FitSettings::default().rate_guess,
    );
    let ms = Multistart {
        count: STARTS,
        seed,
        ..Multistart::default()
    };
    let scale = start.x0.abs().max(start.v0.abs()).max(1e-3);
    let starts = ms.starts_bounded(&kinds, &base, problem.upper(), scale);
    (kinds, starts)
}

pub(crate) fn fit_rows(case: &Case) -> Result<FitRows, String> {
    let (ansatz, setup) = paper_step1();
    let problem = SegmentProblem::new(setup, &ansatz).map_err(|e| e.to_string())?;
    let (kinds, starts) = step1_starts(&problem, &ansatz, case, Multistart::default().seed);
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
            "faer QR of the damped system per trial (9 columns: above the unblocked QR's 8), geodesic acceleration",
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
            "oham trust-region, MINPACK's tolerances",
            LocalSettings {
                method: Method::TrustRegion,
                ftol: MINPACK_TOL,
                xtol: MINPACK_TOL,
                gtol: 0.0,
                max_iters: 1000,
                ..lm
            },
            "as the row above, with the `levenberg-marquardt` crate's defaults: ftol = xtol = 1.49012e-8, gtol = 0, and 1000 trial steps (its patience: 100 (n + 1) evaluations)",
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
        if s.method != Method::GaussNewton && s.geodesic == lm.geodesic && s.ftol == lm.ftol {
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
        let p = Minpack {
            inner: &problem,
            u: DVector::from_vec(internal[i].clone()),
        };
        let (p, report) = RustCvLm::new().minimize(p);
        (
            cost(&problem, p.u.as_slice()),
            report.termination,
            report.number_of_evaluations,
        )
    });
    rows.push(Row {
        solver: "levenberg-marquardt crate 0.15",
        seconds: sec,
        best_j: best(out.iter().map(|o| o.0)),
        converged: out.iter().filter(|o| o.1.was_successful()).count(),
        note: format!(
            "MINPACK's lmder port, default tolerances; {} residual evaluations in all",
            out.iter().map(|o| o.2).sum::<usize>()
        ),
    });
    Ok((rows, driver_s, driver_j, breakdowns))
}

pub(crate) fn argmin_row(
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
pub(crate) fn scipy(python: &str, processes: usize) -> Result<(f64, f64), String> {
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
pub(crate) struct ProcessRow {
    pub(crate) job: &'static str,
    pub(crate) method: &'static str,
    pub(crate) threads: usize,
    pub(crate) seconds: f64,
    pub(crate) j: f64,
    pub(crate) max_error: f64,
    /// The `[fit]` table's `screen = { iterations, keep }`, if one was put in.
    pub(crate) screen: Option<(u64, usize)>,
    /// The starts it pruned (summed over the pieces).
    pub(crate) pruned: u64,
}

/// `config` with `screen = { iterations = …, keep = … }` in its `[fit]` table (which
/// [`with_method`] has made).
fn with_screen(config: &str, (iterations, keep): (u64, usize)) -> String {
    config.replacen(
        "[fit]\n",
        &format!("[fit]\nscreen = {{ iterations = {iterations}, keep = {keep} }}\n"),
        1,
    )
}

/// `config` with `method = "<method>"` in its `[fit]` table (added if absent).
pub(crate) fn with_method(config: &str, method: Method) -> String {
    let line = format!("method = \"{}\"", method.name());
    match config.find("[fit]") {
        Some(i) => format!("{}[fit]\n{line}{}", &config[..i], &config[i + 5..]),
        None => format!("{config}\n[fit]\n{line}\n"),
    }
}

pub(crate) fn process_rows(
    scratch: &std::path::Path,
    threads: usize,
) -> Result<Vec<ProcessRow>, String> {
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
        // The step-1 job also with its starts screened (`oham_optim::Screen`: only the best
        // `keep` after 10 trial steps go on).
        let mut variants = vec![
            (Method::LevenbergMarquardt, None),
            (Method::TrustRegion, None),
        ];
        if job.starts_with("step1") {
            variants.push((Method::LevenbergMarquardt, Some((10, 16))));
            variants.push((Method::LevenbergMarquardt, Some((10, 8))));
            variants.push((Method::TrustRegion, Some((10, 8))));
        }
        for (method, screen) in variants {
            let cfg = scratch.join(format!(
                "{}-{}-{file}",
                method.name(),
                screen.map_or(0, |s| s.1)
            ));
            let mut text = with_method(&text, method);
            if let Some(sc) = screen {
                text = with_screen(&text, sc);
            }
            std::fs::write(&cfg, text).map_err(|e| e.to_string())?;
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
                    screen,
                    pruned: r["segments"]
                        .as_array()
                        .map_or(0, |a| a.iter().filter_map(|s| s["pruned"].as_u64()).sum()),
                });
            }
        }
    }
    Ok(rows)
}

/// The `levenberg-marquardt` crate's default `ftol` and `xtol` (MINPACK's `sqrt(ε)`, rounded).
const MINPACK_TOL: f64 = 1.49012e-8;

/// The screening rule's evidence (`oham_optim::Screen`) on the 64-start step-1 job: for each
/// start seed, which starts reach the lowest `J` when every start runs to its end (within
/// 1e-9 relative), and the best rank among them in the screen's own ranking
/// ([`Screen::ranking`]) after 5 and after 10 trial steps. A screen with `keep` > that rank keeps a winner.
pub(crate) fn screen_rank_rows(seeds: &[u64]) -> Result<Vec<Value>, String> {
    let case = Case::PAPER;
    let (ansatz, setup) = paper_step1();
    let problem = SegmentProblem::new(setup, &ansatz).map_err(|e| e.to_string())?;
    let lm = LocalSettings::default();
    let mut rows = Vec::new();
    for &seed in seeds {
        let (_, starts) = step1_starts(&problem, &ansatz, &case, seed);
        let cost_after = |max_iters: u64| -> Result<Vec<f64>, String> {
            let s = LocalSettings { max_iters, ..lm };
            starts
                .par_iter()
                .map(|p| {
                    fit_local(&problem, p, &s)
                        .map(|f| f.criterion_cost)
                        .map_err(|e| e.to_string())
                })
                .collect()
        };
        let full = cost_after(lm.max_iters)?;
        let best = full.iter().copied().fold(f64::INFINITY, f64::min);
        let winners: Vec<usize> = (0..STARTS)
            .filter(|&i| full[i] <= best * (1.0 + 1e-9))
            .collect();
        let mut ranks = Vec::new();
        for k in [5u64, 10] {
            let order = Screen::ranking(&cost_after(k)?);
            let rank = winners
                .iter()
                .filter_map(|w| order.iter().position(|o| o == w))
                .min();
            ranks.push(rank);
        }
        rows.push(json!({
            "seed": seed, "best_J": best, "winners": winners.len(),
            "best_rank_after_5": ranks[0], "best_rank_after_10": ranks[1],
        }));
    }
    Ok(rows)
}
