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
use oham::reference::{Score, uniform_grid};
use oham_model::{Case, EventKind, Params, State};
use oham_optim::{Piece, RefineSettings, SplitMix64, refine_observed};
use oham_reference::{Dop853, Problem};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

mod page;
use page::{plot, report};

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
            |t| Ok::<_, oham::Error>(sol.eval(t)?.x),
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

/// The progress line of a running sweep for a terminal (what the binaries show; see
/// [`args::progress_text`]).
pub fn progress_line(
    done: usize,
    total: usize,
    failed: usize,
    elapsed: std::time::Duration,
) -> String {
    let secs = elapsed.as_secs_f64();
    args::progress_text(
        format_args!("sweep: {done}/{total} cases, {failed} failing the target, {secs:.0} s"),
        done,
        total,
    )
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
}
