//! The convergence study (`cargo xtask convergence`): refined OHAM over a grid of ansatz
//! families × tolerances on a few cases, measured against the reference.
//!
//! Every run is `refine` at the `RefineSettings` defaults except the tolerance, from the case's
//! initial conditions; the error is `max |x̄ − x_ref|` (and the RMS) on 4001 points of `[0, T]`
//! against DOP853 at 1e-12. Runs are independent and run in parallel; the page lists them in a
//! fixed order, so only the times vary between runs.

use crate::StudyError;
use crate::args::{CONVERGENCE_OUT, or_default};
use crate::error::{create_dir, write_file};
use oham::config::AnsatzChoice;
use oham::reference::{Score, uniform_grid};
use oham_model::{Case, Params, State};
use oham_optim::{RefineSettings, refine_observed};
use oham_reference::{Dop853, Problem, Solution};
use plotters::prelude::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of the study: the flags of `oham convergence` and `cargo xtask convergence`.
#[derive(Debug, Clone, PartialEq, Default, clap::Args)]
pub struct ConvergenceOpts {
    /// Output directory for convergence.md, the SVGs and convergence.jsonl [default:
    /// target/convergence; `--out docs` remakes the committed page].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Only the two loosest tolerances (a quick look; the committed page uses all four).
    #[arg(long)]
    pub quick: bool,
}

impl ConvergenceOpts {
    /// The same options with an unset `out` at its default under `root` (`cargo xtask` passes
    /// the workspace root).
    pub fn with_root(self, root: &Path) -> Self {
        Self {
            out: Some(or_default(&self.out, root, CONVERGENCE_OUT)),
            ..self
        }
    }

    /// The output directory.
    pub fn out_dir(&self) -> PathBuf {
        or_default(&self.out, Path::new(""), CONVERGENCE_OUT)
    }
}

/// An ansatz family of the study.
#[derive(Debug, Clone, PartialEq)]
pub struct Family {
    /// Short name on the page.
    pub name: &'static str,
    /// The family (`None`: the shapes of `N(z0)`, see [`oham_ansatz::AnsatzBuilder::n_z0_shapes`]).
    pub choice: Option<AnsatzChoice>,
}

/// The families: eq. (40), builder grids by degree and harmonics, the shapes of `N(z0)`.
pub fn families() -> Vec<Family> {
    let grid = |degree, harmonics: &[u32]| {
        Some(AnsatzChoice::Grid {
            degree,
            rates: vec![1.0],
            harmonics: harmonics.to_vec(),
        })
    };
    vec![
        Family {
            name: "eq40",
            choice: Some(AnsatzChoice::Eq40),
        },
        Family {
            name: "grid d2 h1,2,3",
            choice: grid(2, &[1, 2, 3]),
        },
        Family {
            name: "grid d3 h0,1,3",
            choice: grid(3, &[0, 1, 3]),
        },
        Family {
            name: "grid d3 h0,1,2,3",
            choice: grid(3, &[0, 1, 2, 3]),
        },
        Family {
            name: "grid d4 h0,1,3",
            choice: grid(4, &[0, 1, 3]),
        },
        Family {
            name: "N(z0) shapes d1",
            choice: None,
        },
    ]
}

/// The tolerances `J/L` of the study.
pub const TOLERANCES: [f64; 4] = [1e-5, 1e-7, 1e-9, 1e-11];

/// The study's cases: `(name, c, μ, α, β, f0, A, v0, T)`.
pub const CASES: [(&str, [f64; 7], f64); 4] = [
    ("paper §4", [0.1, 20.0, 1.0, 0.1, 0.1, 5.0, 0.1], 10.0),
    ("stiff cubic", [0.1, 20.0, 5.0, 0.1, 0.0, 3.0, 0.0], 10.0),
    ("stick-slip", [0.95, 1.05, 0.25, 0.23, 0.0, 1.66, 0.0], 20.0),
    ("negative A", [0.1, 20.0, 1.0, 0.1, 0.1, -5.0, 0.1], 10.0),
];

/// One run (one JSON line).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Run {
    /// Case name.
    pub case: String,
    /// Family name.
    pub family: String,
    /// `tol_per_length`.
    pub tol: f64,
    /// Covered `[0, T]`?
    pub ok: bool,
    /// Why not, if not.
    pub error: Option<String>,
    /// Max error on the grid points the solution covers.
    pub max_error: f64,
    /// RMS error on those points.
    pub rms_error: f64,
    /// `max |e|` of the reference-free estimate (`oham_optim::defect_error_estimate`).
    pub estimated_max_error: f64,
    /// Pieces (ansatz and stuck).
    pub pieces: usize,
    /// Parameters of one ansatz segment.
    pub params_per_segment: usize,
    /// Multistart fits.
    pub fits: usize,
    /// Wall time (s), with other runs on the other core.
    pub seconds: f64,
}

fn ansatz(f: &Family, p: &Params) -> Result<std::sync::Arc<dyn oham_ansatz::Ansatz>, StudyError> {
    let mu = p.mu();
    match &f.choice {
        Some(c) => c.build(p).map_err(StudyError::oham(f.name)),
        None => Ok(std::sync::Arc::new(
            oham_ansatz::AnsatzBuilder::new(mu)
                .n_z0_shapes(2, 1)
                .build()
                .map_err(StudyError::ansatz(f.name))?,
        )),
    }
}

/// Case `ci` and its reference (DOP853 at 1e-12 on `[0, T]`).
fn case_and_reference(ci: usize) -> Result<(Case, Solution), StudyError> {
    let (name, v, t_end) = CASES[ci];
    let p = Params::new(v[0], v[1], v[2], v[3], v[4]).map_err(StudyError::model(name))?;
    let case = Case::new(p, v[5], v[6]).map_err(StudyError::model(name))?;
    let reference = Dop853::new(1e-12, 1e-12)
        .and_then(|d| d.solve(&Problem::new(case, 0.0, t_end)?))
        .map_err(StudyError::reference(format!("{name}: reference")))?;
    Ok((case, reference))
}

fn run_one(
    ci: usize,
    case: &Case,
    reference: &Solution,
    f: &Family,
    tol: f64,
) -> Result<Run, StudyError> {
    let (name, _, t_end) = CASES[ci];
    let p = *case.params();
    let a = ansatz(f, &p)?;
    let n_params = a.n_params();
    let settings = RefineSettings {
        tol_per_length: tol,
        ..RefineSettings::default()
    };
    let clock = Instant::now();
    let out = refine_observed(
        &p,
        0.0,
        State::new(case.a(), case.v0(), 0.0),
        t_end,
        a,
        &settings,
        &mut |_| ControlFlow::Continue(()),
    );
    let seconds = clock.elapsed().as_secs_f64();
    let (mut pieces, mut fits) = (0, 0);
    let mut est = f64::NAN;
    let mut score = Score::of_pairs([]);
    let context = || format!("{name}, {}, tol {tol:e}", f.name);
    if let Some(sol) = &out.solution {
        let reach = sol.interval().1;
        score = Score::against(
            |t| Ok::<_, oham::Error>(sol.eval(t)?.x),
            reference,
            uniform_grid(0.0, t_end, crate::sweep::ERROR_POINTS - 1)
                .into_iter()
                .take_while(|&t| t <= reach),
        )
        .map_err(StudyError::oham(context()))?;
        pieces = sol.pieces().len();
        fits = sol.fits();
        est = oham_optim::defect_error_estimate(sol, &p, 1000)
            .map_err(StudyError::fit(context()))?
            .max_abs();
    }
    Ok(Run {
        case: name.to_string(),
        family: f.name.to_string(),
        tol,
        ok: out.error.is_none(),
        error: out.error.map(|e| e.to_string()),
        max_error: score.max_abs,
        rms_error: score.rms,
        estimated_max_error: est,
        pieces,
        params_per_segment: n_params,
        fits,
        seconds,
    })
}

/// One cell of the study, as a line of `convergence.jsonl`: case `case` of [`CASES`], family
/// `family` of [`families`], tolerance `tol` (`J/L`).
///
/// # Errors
/// [`StudyError::Invalid`] for an index out of range; otherwise as [`run`].
pub fn run_cell(case: usize, family: usize, tol: f64) -> Result<Run, StudyError> {
    let fams = families();
    let out_of_range = |field: &str, value: usize, rule| StudyError::Invalid {
        origin: "convergence cell".to_string(),
        field: field.to_string(),
        value: value.to_string(),
        rule,
    };
    if case >= CASES.len() {
        return Err(out_of_range("case", case, "must index CASES"));
    }
    let f = fams
        .get(family)
        .ok_or_else(|| out_of_range("family", family, "must index families()"))?;
    let (c, reference) = case_and_reference(case)?;
    run_one(case, &c, &reference, f, tol)
}

/// The progress line of a running study for a terminal (what the binaries show; see
/// [`crate::args::progress_text`]).
pub fn progress_line(done: usize, total: usize, elapsed: std::time::Duration) -> String {
    let secs = elapsed.as_secs_f64();
    crate::args::progress_text(
        format_args!("convergence: {done}/{total} runs, {secs:.0} s"),
        done,
        total,
    )
}

/// Run the study; `progress(done, total)` after each run.
///
/// # Errors
/// A [`StudyError`] naming what failed.
pub fn run(
    opts: &ConvergenceOpts,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(), StudyError> {
    let out_dir = opts.out_dir();
    create_dir(&out_dir)?;
    let fams = families();
    let tols: &[f64] = if opts.quick {
        &TOLERANCES[..2]
    } else {
        &TOLERANCES
    };
    let mut jobs = Vec::new();
    for ci in 0..CASES.len() {
        for fi in 0..fams.len() {
            for &tol in tols {
                jobs.push((ci, fi, tol));
            }
        }
    }
    // One reference per case, shared by all its runs.
    let refs: Vec<(Case, Solution)> = (0..CASES.len())
        .map(case_and_reference)
        .collect::<Result<_, _>>()?;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let runs: Vec<Run> = jobs
        .par_iter()
        .map(|&(ci, fi, tol)| {
            let (case, reference) = &refs[ci];
            let r = run_one(ci, case, reference, &fams[fi], tol);
            progress(
                done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
                jobs.len(),
            );
            r
        })
        .collect::<Result<_, _>>()?;
    let jsonl = out_dir.join("convergence.jsonl");
    write_file(&jsonl, &crate::json_lines(&runs, &jsonl)?)?;
    write_file(&out_dir.join("convergence.md"), &page(&runs, tols))?;
    type Axis = (&'static str, fn(&Run) -> f64);
    let axes: [(&str, Axis); 3] = [
        ("convergence-segments.svg", ("pieces", |r| r.pieces as f64)),
        (
            "convergence-params.svg",
            ("parameters per segment × pieces", |r| {
                (r.params_per_segment * r.pieces) as f64
            }),
        ),
        ("convergence-time.svg", ("wall time (s)", |r| r.seconds)),
    ];
    for (file, axis) in axes {
        plot(&out_dir.join(file), &runs, &fams, axis)?;
    }
    Ok(())
}

fn page(runs: &[Run], tols: &[f64]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Convergence of refined OHAM: ansatz families × tolerances\n"
    );
    let _ = writeln!(
        s,
        "Generated by `cargo xtask convergence`; every number is computed by that run. Each cell \
         is `refine` at `RefineSettings`'s defaults except the tolerance `J/L` (the column), \
         from the case's initial conditions, scored against DOP853 at 1e-12 on 4001 points: \
         **max error** (the reference-free estimate, `oham_optim::defect_error_estimate`, in \
         parentheses) · pieces · wall time. A cell marked ✗ did not cover `[0, T]` (its error \
         is over the part it covered; the reason is in `convergence.jsonl`). Times were taken with \
         the runs in parallel on all cores; compare them within this page only.\n"
    );
    let _ = writeln!(s, "Cases:\n");
    for (name, v, t) in CASES {
        let _ = writeln!(
            s,
            "- **{name}**: c = {}, μ = {}, α = {}, β = {}, f0 = {}, A = {}, v0 = {}, T = {t}",
            v[0], v[1], v[2], v[3], v[4], v[5], v[6]
        );
    }
    let _ = writeln!(
        s,
        "\nFamilies: `eq40` is the paper's (40); `grid dD hH` is the builder's grid of \
         `sⁿ e^{{−λs}} {{cos, sin}}(hωs)`, `n ≤ D`, `h ∈ H`; `N(z0) shapes d1` are the shapes of \
         the first-order operator `N(z0)` (rates λ, 3λ, 0, μ; harmonics 1, 3 and those of a \
         2-term sgn series), each times `1, s`.\n"
    );
    for (name, _, _) in CASES {
        let _ = writeln!(s, "## {name}\n");
        let mut head = "| family | parameters |".to_string();
        let mut rule = "|---|---|".to_string();
        for t in tols {
            let _ = write!(head, " J/L ≤ {t:e} |");
            rule += "---|";
        }
        let _ = writeln!(s, "{head}\n{rule}");
        for f in families() {
            let row: Vec<&Run> = runs
                .iter()
                .filter(|r| r.case == name && r.family == f.name)
                .collect();
            let params = row.first().map_or(0, |r| r.params_per_segment);
            let _ = write!(s, "| {} | {params} |", f.name);
            for t in tols {
                match row.iter().find(|r| r.tol == *t) {
                    Some(r) => {
                        let _ = write!(
                            s,
                            " {}**{:.1e}** ({:.1e}) · {} · {:.1} s |",
                            if r.ok { "" } else { "✗ " },
                            r.max_error,
                            r.estimated_max_error,
                            r.pieces,
                            r.seconds
                        );
                    }
                    None => s += " — |",
                }
            }
            s.push('\n');
        }
        let best = runs
            .iter()
            .filter(|r| r.case == name && r.ok)
            .min_by(|a, b| a.max_error.total_cmp(&b.max_error));
        if let Some(b) = best {
            let _ = writeln!(
                s,
                "\nSmallest error: **{:.2e}** ({}, J/L ≤ {:e}, {} pieces, {:.1} s).\n",
                b.max_error, b.family, b.tol, b.pieces, b.seconds
            );
        }
    }
    let ratios = |case: &str| -> (f64, f64) {
        runs.iter()
            .filter(|r| r.case == case && r.ok && r.max_error > 0.0)
            .map(|r| r.estimated_max_error / r.max_error)
            .fold((f64::INFINITY, 0.0f64), |(a, b), q| (a.min(q), b.max(q)))
    };
    let _ = writeln!(
        s,
        "## The reference-free estimate\n\nThe approximation's own defect `R` propagated by \
         the equation linearised along it (the docs of `oham_optim::defect_error_estimate`), against the \
         true max error, over every covered run of a case:\n\n| case | estimate / true: min | max |\n|---|---|---|"
    );
    for (name, _, _) in CASES {
        let (lo, hi) = ratios(name);
        let _ = writeln!(s, "| {name} | {lo:.2} | {hi:.2} |");
    }
    let _ = writeln!(
        s,
        "\nWhere it fails: through stick and slip the linearisation lets a perturbation ring \
         that friction absorbs in the true motion (a stuck mass forgets its velocity error, and \
         near the edge of the yield band the net force nearly vanishes), so the estimate \
         overstates the error there.\n"
    );
    let _ = writeln!(
        s,
        "## Figures\n\nError against pieces, against parameters (per segment × pieces), and \
         against time (work–precision); one panel per case, one line per family through its \
         tolerances.\n\n![error against pieces](convergence-segments.svg)\n\n\
         ![error against parameters](convergence-params.svg)\n\n\
         ![error against time](convergence-time.svg)"
    );
    s
}

fn plot(
    path: &Path,
    runs: &[Run],
    fams: &[Family],
    (label, get): (&str, fn(&Run) -> f64),
) -> Result<(), StudyError> {
    let e = |e: &dyn std::fmt::Display| StudyError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let root = SVGBackend::new(path, (1200, 820)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let panels = root.split_evenly((2, 2));
    let palette = [
        RGBColor(20, 70, 200),
        RGBColor(200, 30, 30),
        RGBColor(0, 140, 60),
        RGBColor(230, 140, 0),
        RGBColor(140, 60, 170),
        RGBColor(0, 150, 170),
    ];
    for (panel, (name, _, _)) in panels.iter().zip(CASES) {
        let mine: Vec<&Run> = runs.iter().filter(|r| r.case == name).collect();
        let fin = |v: f64| v.is_finite() && v > 0.0;
        let xs: Vec<f64> = mine.iter().map(|r| get(r)).filter(|v| fin(*v)).collect();
        let ys: Vec<f64> = mine
            .iter()
            .map(|r| r.max_error)
            .filter(|v| fin(*v))
            .collect();
        if xs.is_empty() || ys.is_empty() {
            continue;
        }
        let (x0, x1) = xs
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        let (y0, y1) = ys
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        let (x0, x1) = (x0 / 1.3, x1 * 1.3);
        let (y0, y1) = (
            10f64.powf(y0.log10().floor()),
            10f64.powf(y1.log10().ceil() + 1.0),
        );
        let mut chart = ChartBuilder::on(panel)
            .caption(name, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(label)
            .y_desc("max |x̄ − x_ref|")
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|x| e(&x))?;
        for (k, f) in fams.iter().enumerate() {
            let col = palette[k % palette.len()];
            let mut pts: Vec<(f64, f64, f64)> = mine
                .iter()
                .filter(|r| r.family == f.name && fin(get(r)) && fin(r.max_error))
                .map(|r| (r.tol, get(r), r.max_error))
                .collect();
            pts.sort_by(|a, b| b.0.total_cmp(&a.0));
            let line: Vec<(f64, f64)> = pts.iter().map(|p| (p.1, p.2)).collect();
            chart
                .draw_series(LineSeries::new(line.clone(), col.stroke_width(2)))
                .map_err(|x| e(&x))?
                .label(f.name)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], col.stroke_width(2)));
            chart
                .draw_series(line.into_iter().map(|p| Circle::new(p, 3, col.filled())))
                .map_err(|x| e(&x))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_family_builds_for_every_case() {
        for (_, v, _) in CASES {
            for f in families() {
                let p = Params::new(v[0], v[1], v[2], v[3], v[4]).unwrap();
                let a = ansatz(&f, &p).unwrap();
                assert!(a.n_params() > 0);
            }
        }
    }
}
