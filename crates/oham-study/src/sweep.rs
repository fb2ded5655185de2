//! The robustness sweep of the refined OHAM driver over random dampers (`cargo xtask sweep`).
//!
//! Case `i` of seed `S` is drawn from its own generator (`oham_optim::SplitMix64` seeded by `S` and `i`), so a
//! case depends only on `(S, i)`: `--part K/N` runs the cases `i ≡ K − 1 (mod N)` and writes
//! their JSON lines; the lines of all parts concatenate (in any order) into the input of
//! `--from`, which writes the page. Each case is refined by OHAM (Eq. (40) ansatz, the
//! `RefineSettings` defaults unless `--tol` is given) on `[0, T]` from its initial conditions and
//! compared with the reference (DOP853 at rtol = atol = 1e-12) on 4001 points.

use crate::StudyError;
use crate::args::{self, SWEEP_OUT, or_default};
use crate::error::{create_dir, write_file};
use oham::config::AnsatzChoice;
use oham::score::{Score, uniform_grid};
use oham_model::{Case, EventKind, Params, State};
use oham_optim::{Piece, RefineSettings, SplitMix64, refine_observed};
use oham_reference::{Dop853, Problem};
use plotters::prelude::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Options of the sweep: the flags of `oham sweep` and `cargo xtask sweep`.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct SweepOpts {
    /// Number of cases.
    #[arg(long, default_value_t = 200, value_parser = args::at_least_one)]
    pub n: usize,
    /// Seed of the case generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory for sweep.jsonl, robustness.md and robustness.svg [default:
    /// target/sweep; `--out docs` remakes the committed page].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only share K of N (1-based): the cases i = K-1 (mod N); write sweep-K-of-N.jsonl
    /// and stop.
    #[arg(long, value_name = "K/N", value_parser = args::part)]
    pub part: Option<(usize, usize)>,
    /// `tol_per_length` (J/L) of the refined driver [default: RefineSettings's].
    #[arg(long, value_parser = args::positive)]
    pub tol: Option<f64>,
    /// `max_fits` budget per case of the refined driver [default: RefineSettings's].
    #[arg(long, value_parser = args::at_least_one)]
    pub max_fits: Option<usize>,
    /// No cases: write the page from these JSON-lines files (e.g. the parts, concatenated);
    /// repeatable.
    #[arg(long, value_name = "FILE")]
    pub from: Vec<PathBuf>,
    /// The damper law of every case.
    #[arg(long, value_enum, default_value_t)]
    pub law: SweepLaw,
    /// The ansatz of every fit: eq40, law:DEGREE:TERMS (the law's own shapes) or
    /// grid:DEGREE:RATES:HARMONICS with comma-separated lists (grid:2:1:1,2,3).
    #[arg(long, default_value = "eq40", value_parser = args::ansatz)]
    pub ansatz: AnsatzChoice,
}

impl SweepOpts {
    /// The same options with an unset `out` at its default under `root` (`cargo xtask` passes
    /// the workspace root).
    pub fn with_root(self, root: &Path) -> Self {
        Self {
            out: Some(or_default(&self.out, root, SWEEP_OUT)),
            ..self
        }
    }

    /// The output directory.
    pub fn out_dir(&self) -> PathBuf {
        or_default(&self.out, Path::new(""), SWEEP_OUT)
    }
}

/// The law a sweep draws its dampers from. The paper's parameters of case `(S, i)` are the
/// same under every law; the law's own parameters are drawn after them from the same stream
/// ([`LAW_RANGES`]), so `--law paper` draws exactly the cases it always did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum SweepLaw {
    /// Eq. (29).
    #[default]
    Paper,
    /// Bingham with viscosity `c0` (eq. (2)).
    Bingham,
    /// Herschel–Bulkley `β + k|v|^{1/m}` with a viscous term (eq. (3)).
    HerschelBulkley,
}

impl SweepLaw {
    /// As written in configs and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SweepLaw::Paper => "paper",
            SweepLaw::Bingham => "bingham",
            SweepLaw::HerschelBulkley => "herschel-bulkley",
        }
    }
}

/// Points of `[0, T]` on which a case's error is measured.
pub const ERROR_POINTS: usize = 4001;

/// The ranges of the laws' own parameters: `(name, low, high, how drawn)`.
pub const LAW_RANGES: [(&str, f64, f64, &str); 3] = [
    (
        "c0",
        0.0,
        1.0,
        "uniform (bingham; 0 to 0.5 for herschel-bulkley)",
    ),
    ("consistency k", 0.0, 1.0, "uniform (herschel-bulkley)"),
    ("flow index m", 0.5, 2.0, "log-uniform (herschel-bulkley)"),
];

/// The documented ranges: `(name, low, high, how drawn)`.
pub const RANGES: [(&str, f64, f64, &str); 8] = [
    ("c", 0.0, 2.0, "uniform"),
    ("mu", 0.5, 50.0, "log-uniform"),
    ("alpha", 0.0, 5.0, "uniform"),
    ("beta", 0.0, 0.5, "uniform"),
    ("f0", -0.2, 0.2, "uniform"),
    ("|A|", 0.5, 5.0, "uniform, sign ± with equal odds"),
    ("v0", -2.0, 2.0, "uniform"),
    ("T", 20.0, 20.0, "fixed"),
];

/// Max error above which a successful case still counts as failing the target.
pub const TARGET_MAX: f64 = 1e-3;
/// The target for the median of the max errors.
pub const TARGET_MEDIAN: f64 = 1e-4;

/// Event counts by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Counts {
    /// Velocity reversals.
    pub reversals: usize,
    /// Sticks (including a start at rest inside the yield band).
    pub sticks: usize,
    /// Slips.
    pub slips: usize,
}

impl Counts {
    fn of(events: &[oham_model::Event]) -> Self {
        let mut c = Self::default();
        for e in events {
            match e.kind {
                EventKind::Reversal => c.reversals += 1,
                EventKind::Stick => c.sticks += 1,
                EventKind::Slip => c.slips += 1,
            }
        }
        c
    }
}

/// One case of the sweep: its parameters and what refine did with it (one JSON line).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// Generator seed.
    pub seed: u64,
    /// Case index.
    pub index: usize,
    /// Parameters, eq. (29)–(30).
    pub c: f64,
    /// Memory rate μ.
    pub mu: f64,
    /// Cubic stiffness α.
    pub alpha: f64,
    /// Yield force β.
    pub beta: f64,
    /// Offset force f0.
    pub f0: f64,
    /// Initial displacement A.
    pub a: f64,
    /// Initial velocity v0.
    pub v0: f64,
    /// End of the interval.
    pub t_end: f64,
    /// The law (`"paper"` if absent: files written before laws existed).
    #[serde(default = "paper_name")]
    pub law: String,
    /// Viscous coefficient `c0` (0 for the paper's law).
    #[serde(default)]
    pub c0: f64,
    /// Herschel–Bulkley consistency `k` (0 unless Herschel–Bulkley).
    #[serde(default)]
    pub consistency: f64,
    /// Herschel–Bulkley flow index `m` (1 unless Herschel–Bulkley).
    #[serde(default = "one")]
    pub flow_index: f64,
    /// The ansatz (`"eq40"` if absent: files written before the choice existed).
    #[serde(default = "eq40_name")]
    pub ansatz: String,
    /// `tol_per_length` used.
    pub tol: f64,
    /// `max_fits` budget used.
    pub max_fits: usize,
    /// Did refine cover `[0, T]`?
    pub ok: bool,
    /// The error that stopped it (one line), if any.
    pub error: Option<String>,
    /// How far the (partial) solution reaches.
    pub t_reached: f64,
    /// Max |x̄ − x_ref| on the grid points up to `t_reached` (NaN if there is no solution).
    pub max_error: f64,
    /// Ansatz segments.
    pub segments: usize,
    /// Stuck pieces.
    pub stuck: usize,
    /// Multistart fits run.
    pub fits: usize,
    /// Events of the approximation after t = 0.
    pub oham_events: Counts,
    /// Events of the reference after t = 0.
    pub reference_events: Counts,
    /// Wall time of refine (s), measured while other cases ran on the other cores.
    pub seconds: f64,
}

fn eq40_name() -> String {
    "eq40".to_string()
}

fn paper_name() -> String {
    "paper".to_string()
}

fn one() -> f64 {
    1.0
}

impl CaseResult {
    /// Meets the per-case target: covered `[0, T]` with max error ≤ [`TARGET_MAX`].
    pub fn meets_target(&self) -> bool {
        self.ok && self.max_error <= TARGET_MAX
    }
}

/// Uniform on `[lo, hi)` from the optimiser's SplitMix64 stream.
fn uniform(g: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * g.next_f64()
}

/// The case `index` of `seed`: `(params, A, v0, T)` drawn from [`RANGES`].
///
/// # Errors
/// [`StudyError::Model`] if the drawn values are not a valid case (they are, by the ranges).
pub fn draw(seed: u64, index: usize) -> Result<(Case, f64), StudyError> {
    draw_law(seed, index, SweepLaw::Paper)
}

/// As [`draw`], under `law`: the paper's parameters first, then the law's ([`LAW_RANGES`]).
///
/// # Errors
/// As [`draw`].
pub fn draw_law(seed: u64, index: usize, law: SweepLaw) -> Result<(Case, f64), StudyError> {
    let context = || format!("case {index} of seed {seed}");
    let mut g = SplitMix64::new(seed ^ (index as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    // Warm up so that neighbouring indices decorrelate.
    g.next_u64();
    let c = uniform(&mut g, 0.0, 2.0);
    let mu = (uniform(&mut g, 0.5f64.ln(), 50f64.ln())).exp();
    let alpha = uniform(&mut g, 0.0, 5.0);
    let beta = uniform(&mut g, 0.0, 0.5);
    let f0 = uniform(&mut g, -0.2, 0.2);
    let a_abs = uniform(&mut g, 0.5, 5.0);
    let a = if g.next_f64() < 0.5 { -a_abs } else { a_abs };
    let v0 = uniform(&mut g, -2.0, 2.0);
    let p = Params::new(c, mu, alpha, beta, f0).map_err(StudyError::model(context()))?;
    let p = match law {
        SweepLaw::Paper => Ok(p),
        SweepLaw::Bingham => p.with_viscous(uniform(&mut g, 0.0, 1.0)),
        SweepLaw::HerschelBulkley => {
            let c0 = uniform(&mut g, 0.0, 0.5);
            let k = uniform(&mut g, 0.0, 1.0);
            let m = uniform(&mut g, 0.5f64.ln(), 2f64.ln()).exp();
            p.with_viscous(c0)
                .and_then(|p| p.with_herschel_bulkley(k, m))
        }
    }
    .map_err(StudyError::model(context()))?;
    let case = Case::new(p, a, v0).map_err(StudyError::model(context()))?;
    Ok((case, 20.0))
}

/// The distinct values, sorted.
fn distinct<'a>(values: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut v: Vec<&str> = values.collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Run one case.
pub fn run_case(
    seed: u64,
    index: usize,
    tol: Option<f64>,
    max_fits: Option<usize>,
    law: SweepLaw,
    ansatz: &AnsatzChoice,
) -> Result<CaseResult, StudyError> {
    let (case, t_end) = draw_law(seed, index, law)?;
    let p = *case.params();
    let state = State::new(case.a(), case.v0(), 0.0);
    let reference = Dop853::new(1e-12, 1e-12)
        .and_then(|d| d.solve(&Problem::new(case, 0.0, t_end)?))
        .map_err(StudyError::reference(format!("case {index}: reference")))?;
    let mut settings = RefineSettings::default();
    if let Some(tol) = tol {
        settings.tol_per_length = tol;
    }
    if let Some(m) = max_fits {
        settings.max_fits = m;
    }
    let family = ansatz.to_string();
    let ansatz = ansatz
        .build(&p)
        .map_err(StudyError::oham(format!("case {index}")))?;
    let clock = Instant::now();
    let outcome = refine_observed(&p, 0.0, state, t_end, ansatz, &settings, &mut |_| {
        ControlFlow::Continue(())
    });
    let seconds = clock.elapsed().as_secs_f64();
    let (mut segments, mut stuck, mut fits) = (0, 0, 0);
    let (mut t_reached, mut max_error) = (0.0, f64::NAN);
    let mut oham_events = Counts::default();
    if let Some(sol) = &outcome.solution {
        for piece in sol.pieces() {
            match piece {
                Piece::Ansatz(_) => segments += 1,
                Piece::Stuck(_) => stuck += 1,
            }
        }
        fits = sol.fits();
        t_reached = sol.interval().1;
        let after: Vec<_> = sol.events().iter().filter(|e| e.t > 0.0).copied().collect();
        oham_events = Counts::of(&after);
        let points = uniform_grid(0.0, t_end, ERROR_POINTS - 1);
        max_error = Score::against(
            |t| sol.eval(t).map(|j| j.x),
            &reference,
            points.into_iter().take_while(|&t| t <= t_reached),
        )
        .map_err(StudyError::oham(format!("case {index}")))?
        .max_abs;
    }
    let after: Vec<_> = reference
        .events()
        .iter()
        .filter(|e| e.t > 0.0)
        .copied()
        .collect();
    Ok(CaseResult {
        seed,
        index,
        c: p.c(),
        mu: p.mu(),
        alpha: p.alpha(),
        beta: p.beta(),
        f0: p.f0(),
        a: case.a(),
        v0: case.v0(),
        t_end,
        law: law.name().to_string(),
        ansatz: family,
        c0: p.c0(),
        consistency: p.consistency(),
        flow_index: p.flow_index(),
        tol: settings.tol_per_length,
        max_fits: settings.max_fits,
        ok: outcome.error.is_none(),
        error: outcome.error.map(|e| e.to_string()),
        t_reached,
        max_error,
        segments,
        stuck,
        fits,
        oham_events,
        reference_events: Counts::of(&after),
        seconds,
    })
}

/// Run the sweep as `opts` says; reports progress through `progress(done, total, failed)`.
///
/// # Errors
/// A [`StudyError`] naming what failed (a case whose reference cannot be computed, an
/// unreadable `--from` file, an unwritable output).
pub fn run(
    opts: &SweepOpts,
    progress: &(dyn Fn(usize, usize, usize) + Sync),
) -> Result<(), StudyError> {
    let out = opts.out_dir();
    create_dir(&out)?;
    let results = if opts.from.is_empty() {
        let indices: Vec<usize> = match opts.part {
            Some((k, n)) => (0..opts.n).filter(|i| i % n == k - 1).collect(),
            None => (0..opts.n).collect(),
        };
        let (done, failed) = (AtomicUsize::new(0), AtomicUsize::new(0));
        let total = indices.len();
        let results: Vec<CaseResult> = indices
            .par_iter()
            .map(|&i| {
                let r = run_case(
                    opts.seed,
                    i,
                    opts.tol,
                    opts.max_fits,
                    opts.law,
                    &opts.ansatz,
                );
                if !r.as_ref().is_ok_and(CaseResult::meets_target) {
                    failed.fetch_add(1, Ordering::Relaxed);
                }
                progress(
                    done.fetch_add(1, Ordering::Relaxed) + 1,
                    total,
                    failed.load(Ordering::Relaxed),
                );
                r
            })
            .collect::<Result<_, _>>()?;
        let name = match opts.part {
            Some((k, n)) => format!("sweep-{k}-of-{n}.jsonl"),
            None => "sweep.jsonl".to_string(),
        };
        write_lines(&out.join(name), &results)?;
        if opts.part.is_some() {
            return Ok(());
        }
        results
    } else {
        read_lines(&opts.from)?
    };
    write_file(&out.join("robustness.md"), &report(&results))?;
    plot(&out.join("robustness.svg"), &results)
}

fn write_lines(path: &Path, results: &[CaseResult]) -> Result<(), StudyError> {
    write_file(path, &crate::json_lines(results, path)?)
}

fn read_lines(paths: &[PathBuf]) -> Result<Vec<CaseResult>, StudyError> {
    let mut out = Vec::new();
    for p in paths {
        let text = std::fs::read_to_string(p).map_err(StudyError::read(p))?;
        for (n, line) in text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
        {
            out.push(serde_json::from_str::<CaseResult>(line).map_err(|source| {
                StudyError::Json {
                    origin: format!("{}:{}", p.display(), n + 1),
                    source,
                }
            })?);
        }
    }
    out.sort_by_key(|r| (r.seed, r.index));
    out.dedup_by_key(|r| (r.seed, r.index));
    if out.is_empty() {
        return Err(StudyError::Invalid {
            origin: "--from".to_string(),
            field: "cases".to_string(),
            value: format!("{paths:?}"),
            rule: "the files must hold at least one case",
        });
    }
    Ok(out)
}

/// Nearest-rank quantile of sorted values.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[k - 1]
}

/// `median / 95th percentile / max` of sorted values, each formatted by `f`.
fn spread(sorted: &[f64], f: impl Fn(f64) -> String) -> String {
    format!(
        "{} / {} / {}",
        f(quantile(sorted, 0.5)),
        f(quantile(sorted, 0.95)),
        f(quantile(sorted, 1.0))
    )
}

fn sorted(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = v.collect();
    v.sort_by(f64::total_cmp);
    v
}

fn report(results: &[CaseResult]) -> String {
    let n = results.len();
    let ok: Vec<&CaseResult> = results.iter().filter(|r| r.ok).collect();
    let errs = sorted(ok.iter().map(|r| r.max_error));
    let segs = sorted(results.iter().map(|r| r.segments as f64));
    let secs = sorted(results.iter().map(|r| r.seconds));
    let failing: Vec<&CaseResult> = results.iter().filter(|r| !r.meets_target()).collect();
    let events_differ = results
        .iter()
        .filter(|r| r.ok && r.oham_events != r.reference_events)
        .count();
    let with_sticks = results
        .iter()
        .filter(|r| r.reference_events.sticks > 0)
        .count();
    let sum = |f: &dyn Fn(&CaseResult) -> usize| results.iter().map(f).sum::<usize>();
    let seeds: Vec<u64> = {
        let mut s: Vec<u64> = results.iter().map(|r| r.seed).collect();
        s.dedup();
        s
    };
    let tols = sorted(results.iter().map(|r| r.tol));
    let budgets = sorted(results.iter().map(|r| r.max_fits as f64));
    let median = quantile(&errs, 0.5);
    let mut s = String::new();
    let laws = distinct(results.iter().map(|r| r.law.as_str()));
    let _ = writeln!(s, "# Robustness sweep of the refined OHAM driver\n");
    if laws != ["paper"] {
        let _ = writeln!(
            s,
            "Damper law: **{}** (the law's own parameters drawn after the paper's, see the ranges).\n",
            laws.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "Generated by `cargo xtask sweep` (seed {seeds:?}, {n} cases, `tol_per_length` = {:e}, \
         `max_fits` = {}); \
         every number below is computed by that run. Each case is refined by OHAM (ansatz {}, \
         `RefineSettings` defaults otherwise) on [0, T] from the case's initial \
         conditions with zero memory and compared with DOP853 at rtol = atol = 1e-12 on 4001 points. The raw \
         results are the JSON lines next to this page; `cargo xtask sweep --from FILE…` remakes \
         the page from them, `--part K/N` runs one share of the cases.\n",
        tols.first().copied().unwrap_or(f64::NAN),
        budgets.first().copied().unwrap_or(f64::NAN),
        distinct(results.iter().map(|r| r.ansatz.as_str())).join(", ")
    );
    let _ = writeln!(
        s,
        "## Case ranges\n\n| parameter | range | drawn |\n|---|---|---|"
    );
    let law_rows = if laws == ["paper"] {
        &LAW_RANGES[..0]
    } else {
        &LAW_RANGES[..]
    };
    for (name, lo, hi, how) in RANGES.iter().chain(law_rows) {
        let _ = writeln!(s, "| {name} | [{lo}, {hi}] | {how} |");
    }
    let _ = writeln!(s, "\n## Summary\n");
    let _ = writeln!(s, "| quantity | value |\n|---|---|");
    let _ = writeln!(
        s,
        "| covered [0, T] | {} of {n} ({:.1} %) |",
        ok.len(),
        100.0 * ok.len() as f64 / n.max(1) as f64
    );
    let _ = writeln!(
        s,
        "| max error ≤ {TARGET_MAX:e} (and covered) | {} of {n} |",
        n - failing.len()
    );
    let _ = writeln!(
        s,
        "| max error over covered cases: median / 95th percentile / worst | {} |",
        spread(&errs, |v| format!("{v:.2e}"))
    );
    let _ = writeln!(
        s,
        "| ansatz segments per case: median / 95th / max | {} |",
        spread(&segs, |v| format!("{v}"))
    );
    let _ = writeln!(
        s,
        "| cases whose reference sticks | {with_sticks} |\n| sticks / slips / reversals, reference | {} / {} / {} |\n| sticks / slips / reversals, OHAM | {} / {} / {} |",
        sum(&|r| r.reference_events.sticks),
        sum(&|r| r.reference_events.slips),
        sum(&|r| r.reference_events.reversals),
        sum(&|r| r.oham_events.sticks),
        sum(&|r| r.oham_events.slips),
        sum(&|r| r.oham_events.reversals),
    );
    let _ = writeln!(
        s,
        "| covered cases whose event counts differ from the reference's | {events_differ} |"
    );
    let _ = writeln!(
        s,
        "| wall time of refine per case (s): median / 95th / max | {} |",
        spread(&secs, |v| format!("{v:.2}"))
    );
    let _ = writeln!(
        s,
        "\nTimes are wall-clock on the machine that ran the sweep, with cases running in \
         parallel on all its cores; compare them only within one run.\n"
    );
    let _ = writeln!(s, "## Targets\n");
    let _ = writeln!(
        s,
        "- every case covered with max error ≤ {TARGET_MAX:e}: **{}** ({} failing)",
        if failing.is_empty() { "met" } else { "not met" },
        failing.len()
    );
    let _ = writeln!(
        s,
        "- median max error ≤ {TARGET_MEDIAN:e}: **{}** ({median:.2e})\n",
        if median <= TARGET_MEDIAN {
            "met"
        } else {
            "not met"
        }
    );
    let _ = writeln!(
        s,
        "![max error against each case parameter](robustness.svg)\n\n## Failing cases\n"
    );
    if failing.is_empty() {
        let _ = writeln!(s, "None.");
    } else {
        let _ = writeln!(
            s,
            "Every case that did not cover [0, T] or whose max error exceeds {TARGET_MAX:e}, \
             with its parameters (full precision in the JSON lines).\n"
        );
        let with_law = laws != ["paper"];
        let _ = writeln!(
            s,
            "| # | c | μ | α | β | f0 |{} A | v0 | reached | max error | segments | events ref (R/St/Sl) | events OHAM | error |\n|---|---|---|---|---|---|{}---|---|---|---|---|---|---|---|",
            if with_law { " c0 | k | m |" } else { "" },
            if with_law { "---|---|---|" } else { "" }
        );
        for r in &failing {
            let law_cols = if with_law {
                format!(
                    " {:.4} | {:.4} | {:.4} |",
                    r.c0, r.consistency, r.flow_index
                )
            } else {
                String::new()
            };
            let _ = writeln!(
                s,
                "| {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |{law_cols} {:.4} | {:.4} | {:.3} | {:.2e} | {} | {}/{}/{} | {}/{}/{} | {} |",
                r.index,
                r.c,
                r.mu,
                r.alpha,
                r.beta,
                r.f0,
                r.a,
                r.v0,
                r.t_reached,
                r.max_error,
                r.segments,
                r.reference_events.reversals,
                r.reference_events.sticks,
                r.reference_events.slips,
                r.oham_events.reversals,
                r.oham_events.sticks,
                r.oham_events.slips,
                r.error.as_deref().unwrap_or("—").replace('|', "/")
            );
        }
    }
    let differ: Vec<&CaseResult> = results
        .iter()
        .filter(|r| r.ok && r.oham_events != r.reference_events)
        .collect();
    let _ = writeln!(s, "\n## Cases whose events differ from the reference's\n");
    if differ.is_empty() {
        let _ = writeln!(s, "None.");
    } else {
        let _ = writeln!(
            s,
            "Covered cases whose approximation has other event counts than the reference \
             (reversals / sticks / slips after t = 0).\n\n| # | c | μ | α | β | f0 | A | v0 | max error | reference | OHAM |\n|---|---|---|---|---|---|---|---|---|---|---|"
        );
        for r in differ {
            let _ = writeln!(
                s,
                "| {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.2e} | {}/{}/{} | {}/{}/{} |",
                r.index,
                r.c,
                r.mu,
                r.alpha,
                r.beta,
                r.f0,
                r.a,
                r.v0,
                r.max_error,
                r.reference_events.reversals,
                r.reference_events.sticks,
                r.reference_events.slips,
                r.oham_events.reversals,
                r.oham_events.sticks,
                r.oham_events.slips
            );
        }
    }
    s
}

/// Scatter of max error against each drawn parameter (failures in red, at their error over
/// the part they covered).
fn plot(path: &Path, results: &[CaseResult]) -> Result<(), StudyError> {
    let e = |e: &dyn std::fmt::Display| StudyError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let root = SVGBackend::new(path, (1200, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let panels = root.split_evenly((2, 4));
    type Get = fn(&CaseResult) -> f64;
    let params: [(&str, Get, f64, f64); 7] = [
        ("c", |r| r.c, 0.0, 2.0),
        ("log10 μ", |r| r.mu.log10(), 0.5f64.log10(), 50f64.log10()),
        ("α", |r| r.alpha, 0.0, 5.0),
        ("β", |r| r.beta, 0.0, 0.5),
        ("f0", |r| r.f0, -0.2, 0.2),
        ("A", |r| r.a, -5.0, 5.0),
        ("v0", |r| r.v0, -2.0, 2.0),
    ];
    let finite = || {
        results
            .iter()
            .map(|r| r.max_error)
            .filter(|v| v.is_finite() && *v > 0.0)
    };
    let emax = finite().fold(TARGET_MAX, f64::max);
    let emin = finite().fold(emax, f64::min).max(1e-15);
    // A decade of headroom above the target line, the smallest error at the bottom.
    let top = 10f64.powf(emax.log10().ceil() + 1.0);
    let floor = 10f64.powf(emin.log10().floor());
    let red = RGBColor(200, 30, 30);
    let blue = RGBColor(20, 70, 200);
    for (panel, (name, get, lo, hi)) in panels.iter().zip(params) {
        let mut chart = ChartBuilder::on(panel)
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(48)
            .build_cartesian_2d(lo..hi, (floor..top).log_scale())
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(name)
            .y_desc("max |x̄ − x|")
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|x| e(&x))?;
        chart
            .draw_series(LineSeries::new(
                [(lo, TARGET_MAX), (hi, TARGET_MAX)],
                RGBColor(150, 150, 150).stroke_width(1),
            ))
            .map_err(|x| e(&x))?;
        chart
            .draw_series(results.iter().map(|r| {
                let y = if r.max_error.is_finite() {
                    r.max_error.max(floor)
                } else {
                    top
                };
                let style = if r.meets_target() {
                    blue.mix(0.7).filled()
                } else {
                    red.filled()
                };
                Circle::new((get(r), y), 3, style)
            }))
            .map_err(|x| e(&x))?;
    }
    let last = &panels[7];
    last.draw(&Text::new(
        "blue: meets the target; red: failing",
        (10, 40),
        ("sans-serif", 15),
    ))
    .map_err(|x| e(&x))?;
    last.draw(&Text::new(
        format!("grey line: max error {TARGET_MAX:e}"),
        (10, 62),
        ("sans-serif", 15),
    ))
    .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cases_depend_only_on_seed_and_index_and_stay_in_range() {
        for i in 0..500 {
            let (a, t) = draw(7, i).unwrap();
            let (b, _) = draw(7, i).unwrap();
            assert_eq!(a, b);
            assert_eq!(t, 20.0);
            let p = a.params();
            assert!((0.0..=2.0).contains(&p.c()));
            assert!((0.5..=50.0).contains(&p.mu()));
            assert!((0.0..=5.0).contains(&p.alpha()));
            assert!((0.0..=0.5).contains(&p.beta()));
            assert!((-0.2..=0.2).contains(&p.f0()));
            assert!((0.5..=5.0).contains(&a.a().abs()));
            assert!((-2.0..=2.0).contains(&a.v0()));
        }
        assert_ne!(draw(7, 0).unwrap().0, draw(7, 1).unwrap().0);
        assert_ne!(draw(7, 0).unwrap().0, draw(8, 0).unwrap().0);
        // Case 7 of seed 1 is the creep test of oham-optim's stick_slip.rs.
        let (c7, _) = draw(1, 7).unwrap();
        assert_eq!(c7.params().c(), 1.8439393909139963);
        assert_eq!(c7.v0(), 0.2621933104791623);
    }

    #[test]
    fn quantiles_are_nearest_rank() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.5), 2.0);
        assert_eq!(quantile(&v, 0.95), 4.0);
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert!(quantile(&[], 0.5).is_nan());
    }
}
