//! The reproduction of the paper's §4 and Fig. 5 (`oham reproduce`, `cargo xtask reproduce`).
//!
//! Library code: it writes the output files and returns the tables as text; the binaries print
//! them and the per-stage progress lines it reports through a callback.
//!
//! Stages, each timed:
//! 1. reference — DOP853 (rtol = atol = 1e-12, events) and RK4 (h = 1e-3) on [0, 10];
//! 2. published — (41)–(43) as printed: errors, J by the optimiser's functional, x̄'(0), jumps;
//! 3. fits — our OHAM fits by `oham-optim`;
//! 4. output — tables to stdout, `fig5.{svg,csv,json}` and `report.md` into the output directory;
//! 5. check (with `--check`) — compare with the committed `docs/reproduction/fig5.json`.

pub mod check;
mod errata;
mod fits;
mod functional;
mod output;
mod plot;
mod reference;
mod report;

use self::fits::FitRun;
use self::output::*;
use crate::StudyError;
use crate::args::{COMMITTED_FIG5, REPRODUCE_OUT, or_default};
use crate::error::{create_dir, write_file};
use crate::published::{PUBLISHED_ORIGIN, PrintedPiecewise, Published, StepCandidate};
use oham::reference::{Score, uniform_grid};
use oham_model::Params;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of the reproduction: the flags of `oham reproduce` and `cargo xtask reproduce`.
#[derive(Debug, Clone, PartialEq, Default, clap::Args)]
pub struct ReproduceOpts {
    /// Output directory for fig5.svg, fig5.csv, fig5.json and report.md [default:
    /// target/reproduce].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Compare with a committed fig5.json [default: docs/reproduction/fig5.json], read before
    /// anything is written, and fail, naming the field, if a value drifted (relative 1e-9 for
    /// the reference and the printed formulas, 1e-6 for the fits).
    #[arg(long, num_args = 0..=1)]
    pub check: Option<Option<PathBuf>>,
    /// The paper's published coefficients, a file of the form of data/published.json
    /// [default: the copy built into the program].
    #[arg(long)]
    pub published: Option<PathBuf>,
}

impl ReproduceOpts {
    /// The same options with the unset paths at their defaults under `root` (`cargo xtask`
    /// passes the workspace root).
    pub fn with_root(self, root: &Path) -> Self {
        Self {
            out: Some(or_default(&self.out, root, REPRODUCE_OUT)),
            check: self
                .check
                .map(|c| Some(c.unwrap_or_else(|| root.join(COMMITTED_FIG5)))),
            published: self.published,
        }
    }

    /// The output directory.
    pub fn out_dir(&self) -> PathBuf {
        or_default(&self.out, Path::new(""), REPRODUCE_OUT)
    }

    /// The committed file to compare with, if `--check` was given.
    pub fn check_file(&self) -> Option<PathBuf> {
        self.check
            .as_ref()
            .map(|c| c.clone().unwrap_or_else(|| PathBuf::from(COMMITTED_FIG5)))
    }
}

/// What a run produced besides its files.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The tables and summary lines (what `cargo xtask reproduce` prints on stdout).
    pub text: String,
}

/// Points of the fine error grid over [t0, t1].
pub const N_FINE: usize = 2001;
/// Spacing of the Fig. 5 table grid.
pub const GRID_STEP: f64 = 0.25;

/// Error statistics `(max, rms)` of `x` against `r` over the index range `idx`.
fn errors(x: &[f64], r: &[f64], idx: impl Iterator<Item = usize>) -> (f64, f64) {
    let s = Score::of_pairs(idx.map(|i| (x[i], r[i])));
    (s.max_abs, s.rms)
}

/// Indices of fine-grid points in `[a, b)` (`[a, b]` when `last`).
fn in_interval(t: &[f64], a: f64, b: f64, last: bool) -> impl Iterator<Item = usize> + '_ {
    (0..t.len()).filter(move |&i| t[i] >= a && (t[i] < b || (last && t[i] <= b)))
}

/// Run the reproduction; `progress` receives one line per finished stage and fit.
///
/// # Errors
/// A [`StudyError`] naming what failed: an unreadable or invalid input, a failed solver or
/// fit, an unwritable output, or (with `check`) a value that drifted from the committed file
/// ([`StudyError::Drift`]).
pub fn run(opts: &ReproduceOpts, progress: &mut dyn FnMut(&str)) -> Result<Outcome, StudyError> {
    let t_total = Instant::now();
    let mut timing = BTreeMap::new();
    // Read the committed result before anything is written: `--out docs/reproduction --check`
    // must compare with what was committed, not with this run's own file.
    let committed = match opts.check_file() {
        Some(path) => {
            let old = check::read_committed(&path)?;
            Some((path, old))
        }
        None => None,
    };
    let out_dir = opts.out_dir();
    create_dir(&out_dir)?;
    probe_writable(&out_dir)?;

    let (published, origin) = match &opts.published {
        Some(path) => (Published::load(path)?, path.display().to_string()),
        None => (Published::paper()?, PUBLISHED_ORIGIN.to_string()),
    };
    let pj = published.parameters.clone();
    let case = pj
        .to_case("parameters")
        .map_err(StudyError::oham(origin.clone()))?;
    let params = *case.params();
    let t0 = published.steps[0].interval[0];
    let t1 = published.steps[published.steps.len() - 1].interval[1];
    let fine = uniform_grid(t0, t1, N_FINE - 1);
    let n_grid = ((t1 - t0) / GRID_STEP).round() as usize + 1;
    let grid: Vec<f64> = (0..n_grid).map(|i| t0 + GRID_STEP * i as f64).collect();

    // ---- 1. reference
    let t = Instant::now();
    let refs = reference::solve(case, t0, t1)?;
    let (ref_x_fine, _) = reference::sample(&refs.dop853, &fine)?;
    let (ref_x, ref_v) = reference::sample(&refs.dop853, &grid)?;
    let (rk4_x_fine, _) = reference::sample(&refs.rk4, &fine)?;
    let (rk4_x, _) = reference::sample(&refs.rk4, &grid)?;
    let rk4_diff = errors(&rk4_x_fine, &ref_x_fine, 0..N_FINE).0;
    let (rk4s_x_fine, _) = reference::sample(&refs.rk4_switch_aware, &fine)?;
    let rk4s_diff = errors(&rk4s_x_fine, &ref_x_fine, 0..N_FINE).0;
    let st = refs.dop853.stats();
    let mut stats = BTreeMap::new();
    stats.insert("accepted".to_string(), st.accepted as u64);
    stats.insert("rejected".to_string(), st.rejected as u64);
    stats.insert("rhs_evals".to_string(), st.rhs_evals as u64);
    let reference_out = ReferenceOut {
        method: "DOP853 (Dormand-Prince 8(5,3)), event location, exact stick-slip".to_string(),
        rtol: reference::TOL,
        atol: reference::TOL,
        x: ref_x.clone(),
        v: ref_v,
        events: refs
            .dop853
            .events()
            .iter()
            .map(|e| EventOut {
                t: e.t,
                kind: e.kind.to_string(),
                x: e.state.x,
            })
            .collect(),
        stats,
    };
    let rk4_out = Rk4Out {
        h: reference::RK4_H,
        x: rk4_x,
        max_abs_diff_vs_reference: rk4_diff,
        variant: "plain (sgn v evaluated in every stage, as the paper)".to_string(),
        switch_aware_max_abs_diff_vs_reference: rk4s_diff,
    };
    timing.insert("reference".to_string(), t.elapsed().as_secs_f64());
    stage(progress, "reference", t);

    // ---- 2. published
    let t = Instant::now();
    let pw = PrintedPiecewise::new(&published.steps, pj.mu);
    let pub_fine: Vec<f64> = fine.iter().map(|&t| pw.x(t)).collect();
    let nsteps = pw.steps().len();
    let mut steps_out = Vec::new();
    for (k, s) in pw.steps().iter().enumerate() {
        let [a, b] = s.interval;
        let (max, rms) = errors(
            &pub_fine,
            &ref_x_fine,
            in_interval(&fine, a, b, k + 1 == nsteps),
        );
        let cand = StepCandidate { pw: &pw, k };
        let j = functional::cost(&params, &cand, a, b);
        let j_fine = functional::cost_fine(&params, &cand, a, b).unwrap_or(f64::NAN);
        steps_out.push(PublishedStepOut {
            equation: s.equation,
            interval: s.interval,
            max_abs_error: max,
            rms_error: rms,
            j,
            j_fine_quadrature: j_fine,
        });
    }
    let mut jumps = Vec::new();
    for k in 1..nsteps {
        let tb = pw.steps()[k].interval[0];
        let l = pw.steps()[k - 1].eval(tb);
        let r = pw.steps()[k].eval(tb);
        let sref = refs
            .dop853
            .state_at(tb)
            .map_err(StudyError::reference(format!("reference at t = {tb}")))?;
        jumps.push(JumpOut {
            t: tb,
            x_left: l[0],
            x_right: r[0],
            dx_left: l[1],
            dx_right: r[1],
            x_reference: sref.x,
            dx_reference: sref.v,
        });
    }
    let first = pw.steps()[0].eval(t0);
    let published_out = PublishedOut {
        source: format!("{origin} ({})", published.source),
        x: grid.iter().map(|&t| pw.x(t)).collect(),
        x_dot_at_0: first[1],
        x_at_0: first[0],
        jumps,
        steps: steps_out,
        max_abs_error: errors(&pub_fine, &ref_x_fine, 0..N_FINE).0,
        functional: functional::description(),
    };
    let evidence = errata::compute(&case, &refs.dop853, &pw, &fine, &ref_x_fine)?;
    timing.insert("published".to_string(), t.elapsed().as_secs_f64());
    stage(progress, "published", t);

    // ---- 3. fits
    let t = Instant::now();
    let runs = fits::run(&case, &published)?;
    timing.insert("fits".to_string(), t.elapsed().as_secs_f64());
    for r in &runs {
        timing.insert(format!("fit:{}", r.name), r.seconds);
        progress(&format!(
            "fit `{}` done in {:.3} s ({} segments)",
            r.name,
            r.seconds,
            r.solution.segments().len()
        ));
    }
    stage(progress, "fits", t);
    let fit_fine: Vec<Vec<f64>> = runs
        .iter()
        .map(|r| fine.iter().map(|&t| r.x(t)).collect())
        .collect();
    let fits_out: Vec<FitOut> = runs
        .iter()
        .zip(&fit_fine)
        .map(|(r, xf)| fit_out(r, xf, &fine, &grid, &ref_x_fine, &params))
        .collect();
    let step1 = step1_table(&published, &fits_out, published_out.steps[0].j);

    // ---- 4. output
    let t = Instant::now();
    let mut fig = Fig5 {
        parameters: pj,
        grid,
        fine_grid: FineGrid { t0, t1, n: N_FINE },
        reference: reference_out,
        rk4: rk4_out,
        published: published_out,
        fits: fits_out,
        step1_comparison: step1,
        errata_evidence: evidence,
        timing_s: BTreeMap::new(),
    };
    let out = &out_dir;
    write_file(
        &out.join("fig5.csv"),
        &report::csv(&fig, &fine, &ref_x_fine, &pub_fine, &fit_fine),
    )?;
    write_file(&out.join("report.md"), &report::markdown(&fig))?;
    let refined = fig
        .fits
        .iter()
        .position(|f| f.name == "refined")
        .map(|i| plot::Curve {
            label: "our OHAM, refined mode".to_string(),
            x: &fit_fine[i],
        });
    let others = fig
        .fits
        .iter()
        .zip(&fit_fine)
        .filter(|(f, _)| f.name == "paper-segments")
        .map(|(_, x)| plot::Curve {
            label: "our OHAM on the paper's steps (min J, ω free)".to_string(),
            x,
        })
        .collect();
    let breakpoints: Vec<f64> = pw.steps().iter().skip(1).map(|s| s.interval[0]).collect();
    plot::draw(
        &out.join("fig5.svg"),
        &plot::PlotData {
            t: &fine,
            reference: &ref_x_fine,
            published: &pub_fine,
            refined,
            others,
            breakpoints: &breakpoints,
            step_labels: pw
                .steps()
                .iter()
                .map(|s| format!("({})", s.equation))
                .collect(),
        },
    )?;
    timing.insert("output".to_string(), t.elapsed().as_secs_f64());
    stage(progress, "output", t);
    timing.insert("total".to_string(), t_total.elapsed().as_secs_f64());
    fig.timing_s = timing;
    let json = serde_json::to_string_pretty(&fig).map_err(|source| StudyError::Json {
        origin: "fig5.json (serialising)".to_string(),
        source,
    })?;
    write_file(&out.join("fig5.json"), &(json.clone() + "\n"))?;

    let mut text = report::stdout_text(&fig);
    let _ = writeln!(
        text,
        "files: {}/{{fig5.svg, fig5.csv, fig5.json, report.md}}",
        out.display()
    );
    if let Some((path, old)) = &committed {
        check::compare_files(path, old, &json)?;
        let _ = writeln!(
            text,
            "check: {} matches this run within tolerances",
            path.display()
        );
    }
    Ok(Outcome { text })
}

fn fit_out(
    r: &FitRun,
    x_fine: &[f64],
    fine: &[f64],
    grid: &[f64],
    ref_fine: &[f64],
    params: &Params,
) -> FitOut {
    let (max, rms) = errors(x_fine, ref_fine, 0..fine.len());
    let n = r.segments.len();
    FitOut {
        name: r.name.to_string(),
        description: r.description.clone(),
        criterion: r.criterion.to_string(),
        x: grid.iter().map(|&t| r.x(t)).collect(),
        max_abs_error: max,
        rms_error: rms,
        j_total: r.segments.iter().map(|s| s.j).sum(),
        segments: r
            .segments
            .iter()
            .enumerate()
            .map(|(k, s)| SegmentOut {
                interval: s.interval,
                j: s.j,
                j_exact_sgn: functional::cost(params, &r.solution, s.interval[0], s.interval[1]),
                max_abs_error: errors(
                    x_fine,
                    ref_fine,
                    in_interval(fine, s.interval[0], s.interval[1], k + 1 == n),
                )
                .0,
                criterion_cost: s.criterion_cost,
                solved: s.solved,
                params: s.params.iter().cloned().collect(),
                solver: s.work.clone(),
            })
            .collect(),
    }
}

fn step1_table(p: &Published, fits: &[FitOut], paper_j: f64) -> Vec<Step1Row> {
    let s = &p.steps[0];
    let paper_c = s.c_list.clone().unwrap_or_default();
    let mut names: Vec<String> = (1..=7).map(|i| format!("C{i}")).collect();
    names.extend(["lambda".to_string(), "omega".to_string()]);
    // The fits on the paper's steps, whose first segment is step 1.
    let on_paper_steps = || {
        fits.iter().filter(|f| {
            f.name.starts_with("paper-segments") || f.name == "collocation" || f.name == "galerkin"
        })
    };
    let mut rows: Vec<Step1Row> = names
        .iter()
        .map(|n| Step1Row {
            name: n.clone(),
            paper: match n.as_str() {
                "lambda" => Some(s.lambda),
                "omega" => Some(s.omega),
                c => paper_c.get(c).copied(),
            },
            ours: on_paper_steps()
                .filter_map(|f| {
                    f.segments
                        .first()
                        .and_then(|g| g.params.get(n))
                        .map(|v| (f.name.clone(), *v))
                })
                .collect(),
        })
        .collect();
    rows.push(Step1Row {
        name: "J".to_string(),
        paper: Some(paper_j),
        ours: on_paper_steps()
            .filter_map(|f| f.segments.first().map(|g| (f.name.clone(), g.j_exact_sgn)))
            .collect(),
    });
    rows
}

/// Fail early, with one line, if the output directory cannot be written.
fn probe_writable(dir: &Path) -> Result<(), StudyError> {
    let probe = dir.join(".oham-write-probe");
    std::fs::write(&probe, b"").map_err(StudyError::write(dir))?;
    std::fs::remove_file(&probe).map_err(StudyError::write(dir))
}

/// One progress line per finished stage.
fn stage(progress: &mut dyn FnMut(&str), name: &str, since: Instant) {
    progress(&format!(
        "stage `{name}` done in {:.3} s",
        since.elapsed().as_secs_f64()
    ));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_statistics() {
        let (max, rms) = errors(&[1.0, 2.0, 5.0], &[1.0, 1.0, 1.0], 0..3);
        assert_eq!(max, 4.0);
        assert!((rms - (17.0f64 / 3.0).sqrt()).abs() < 1e-15);
        let (max, _) = errors(&[f64::NAN, 0.0], &[0.0, 0.0], 0..2);
        assert!(max.is_nan(), "a NaN must not vanish in the max");
        assert!(errors(&[], &[], 0..0).1.is_nan());
    }

    #[test]
    fn interval_membership() {
        let t = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(
            in_interval(&t, 1.0, 3.0, false).collect::<Vec<_>>(),
            vec![1, 2]
        );
        assert_eq!(
            in_interval(&t, 1.0, 3.0, true).collect::<Vec<_>>(),
            vec![1, 2, 3]
        );
    }
}
