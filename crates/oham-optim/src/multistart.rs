//! Deterministic multistart, run in parallel with rayon. The method and its reasoning: [`Multistart`].

use crate::error::OptimError;
use crate::functional::{Criterion, SegmentProblem};
use crate::local::{FitStats, LocalFit, LocalSettings, fit_local};
use oham_ansatz::ParamKind;
use oham_model::DamperLaw;
use rayon::prelude::*;

/// Multistart settings. Defaults in brackets.
///
/// # The set of starts
/// The list is `extra starts` (caller-supplied: the paper's printed values, a warm start from
/// the neighbouring segment, …) followed by `count` generated starts. Generated start `i`
/// (`i = 0..count`) is built from a *base* point `b` (coefficients 0, rate and frequency
/// guesses — see [`base_point`](crate::base_point)) and a SplitMix64 stream seeded by `seed` and `i` only:
///
/// - `i = 0`: the base itself;
/// - a rate or frequency `p_j = b_j · exp(log_spread · (2U − 1))` (log-uniform in
///   `[b_j e^{−log_spread}, b_j e^{log_spread}]`);
/// - a coefficient: `b_j` for odd `i`; `b_j + coef_scale · (2U − 1)` for even `i ≥ 2`;
///
/// with `U ∈ [0, 1)` the next number of the stream. No global RNG: the starts depend on the
/// settings and the index only.
///
/// # Selection
/// - Least squares: the lowest `J`, ties to the **lowest index**.
/// - Collocation and Galerkin (square systems): every root has criterion cost ≈ 0, so the
///   criterion cost cannot rank them — and their roots differ wildly in quality (measured on
///   the paper's case: collocation roots with `∫R² ≈ 1e10`, Galerkin roots with `∫R² ≈ 30`
///   where least squares reaches `1e-6`). A start counts as **solved** if its residual is
///   small against the magnitudes of the terms it is made of
///   ([`SegmentProblem::is_root`](crate::SegmentProblem::is_root): `‖r‖ ≤ 1e-10 · S`);
///   among solved starts the lowest `J = ∫R²` wins, ties to the lowest index. If no start is
///   solved, the lowest criterion cost wins, and the result says so: [`MultiFit::solved`] is
///   false and a winner whose local solver reported convergence (to a local minimum of
///   `‖r‖²`, not a root) is relabelled [`crate::Termination::Unsolved`]. (An earlier rule,
///   "the cost fell to `1e-12` of its start", called minima of `‖r‖² ≈ 1e-2` solved when the
///   start was at `1e20`.)
///
/// # Determinism
/// Every start is an independent sequential fit (faer at `Par::Seq`); rayon's ordered `collect`
/// keeps results in start order and the selection is a sequential scan in start order. The
/// result is therefore bit-identical for any number of threads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Multistart {
    /// Number of generated starts (`≥ 1`) (default: 16).
    pub count: usize,
    /// Seed of the start generator (default: 0x0A4A_2014).
    pub seed: u64,
    /// Half-width of the log-uniform spread of rates and frequencies (default: ln 4).
    pub log_spread: f64,
    /// Half-width of the spread of coefficients, in units of the segment's scale
    /// `max(|x_k|, |v_k|, 1e-3)` (default: 0.5).
    pub coef_spread: f64,
}

impl Default for Multistart {
    fn default() -> Self {
        Self {
            count: 16,
            seed: 0x0A4A_2014,
            log_spread: 4f64.ln(),
            coef_spread: 0.5,
        }
    }
}

impl Multistart {
    /// Check the settings.
    ///
    /// # Errors
    /// [`OptimError::ZeroCount`] for `count = 0`; [`OptimError::InvalidSetting`] for a spread
    /// not finite and `≥ 0`.
    pub fn validate(&self) -> Result<(), OptimError> {
        if self.count == 0 {
            return Err(OptimError::ZeroCount {
                field: "multistart.count",
            });
        }
        for (field, v) in [
            ("multistart.log_spread", self.log_spread),
            ("multistart.coef_spread", self.coef_spread),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(OptimError::InvalidSetting {
                    field,
                    value: v,
                    reason: "must be finite and >= 0",
                });
            }
        }
        Ok(())
    }

    /// The generated starts for a base point (see the module docs).
    pub fn starts(&self, kinds: &[ParamKind], base: &[f64], coef_scale: f64) -> Vec<Vec<f64>> {
        let upper = vec![f64::INFINITY; kinds.len()];
        self.starts_bounded(kinds, base, &upper, coef_scale)
    }

    /// As [`Multistart::starts`], with rates and frequencies clamped to at most `0.9 × upper`
    /// (the resolution bounds of [`SegmentProblem::upper`]).
    pub fn starts_bounded(
        &self,
        kinds: &[ParamKind],
        base: &[f64],
        upper: &[f64],
        coef_scale: f64,
    ) -> Vec<Vec<f64>> {
        (0..self.count)
            .map(|i| {
                let mut rng =
                    SplitMix64::new(self.seed ^ (i as u64).wrapping_mul(0xA076_1D64_78BD_642F));
                kinds
                    .iter()
                    .zip(base)
                    .zip(upper)
                    .map(|((k, &b), &hi)| {
                        let u = 2.0 * rng.next_f64() - 1.0;
                        let b = if b < 0.9 * hi { b } else { 0.9 * hi };
                        if i == 0 {
                            return b;
                        }
                        match k {
                            ParamKind::Rate | ParamKind::Frequency => {
                                (b * (self.log_spread * u).exp()).min(0.9 * hi)
                            }
                            ParamKind::Coefficient if i % 2 == 0 => {
                                b + coef_scale * self.coef_spread * u
                            }
                            ParamKind::Coefficient => b,
                        }
                    })
                    .collect()
            })
            .collect()
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, well-mixed 64-bit generator.
#[derive(Debug, Clone, Copy)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator with the given state.
    pub const fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)` (53 random bits).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The termination a square system (collocation, Galerkin) reports: a local solver's
/// convergence is relabelled [`crate::Termination::Unsolved`] unless the system was solved
/// (see the module docs); any other termination stands.
pub(crate) fn label_square(t: crate::Termination, solved: bool) -> crate::Termination {
    if !solved && t.converged() {
        crate::Termination::Unsolved
    } else {
        t
    }
}

/// Screening for a multistart (off unless set): every start first runs `iterations` trial
/// steps; a start that has not stopped by then goes on only if its criterion cost ranks among
/// the `keep` lowest of all the starts' costs at that point (ties to the lower index), and is
/// otherwise ended as [`Termination::Pruned`](crate::Termination::Pruned). A start that goes
/// on is fitted again from where it got to, with the iteration budget that is left and the
/// solver's state (damping, trust radius) set afresh — so its result is not bit for bit that
/// of an unscreened run, but the whole multistart is still deterministic and independent of
/// the thread count (the ranking is a sequential scan of the costs in start order).
///
/// A rule, not a guarantee: a start whose cost is high after `iterations` steps and that would
/// have won is lost. docs/performance/perf.md §1 measures, on the paper's step 1 (eq. (40) on
/// `[0, 3.5]`, 64 starts, seven seeds), how highly the starts that reach the lowest `J` rank
/// after 5 and 10 steps, and times `keep = 16` and `keep = 8` there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Screen {
    /// Trial steps every start runs before the ranking (`≥ 1`).
    pub iterations: u64,
    /// Starts that go on after it (`≥ 1`).
    pub keep: usize,
}

impl Screen {
    /// Check the settings.
    ///
    /// # Errors
    /// [`OptimError::InvalidSetting`] for `iterations = 0` or `keep = 0`.
    pub fn validate(&self) -> Result<(), OptimError> {
        if self.iterations == 0 {
            return Err(OptimError::InvalidSetting {
                field: "screen.iterations",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        if self.keep == 0 {
            return Err(OptimError::InvalidSetting {
                field: "screen.keep",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        Ok(())
    }

    /// The screen's ranking of `costs` (one per start, in start order): the start indices from
    /// the lowest cost up, non-finite costs last, ties to the lower index (a stable sort). A
    /// start goes on when it is among the first `keep`.
    pub fn ranking(costs: &[f64]) -> Vec<usize> {
        let key = |c: f64| if c.is_finite() { c } else { f64::INFINITY };
        let mut order: Vec<usize> = (0..costs.len()).collect();
        order.sort_by(|&a, &b| key(costs[a]).total_cmp(&key(costs[b])));
        order
    }
}

/// The outcome of a multistart.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiFit {
    /// The best local fit.
    pub best: LocalFit,
    /// Its index in the full start list (extras first).
    pub best_index: usize,
    /// Final criterion cost of every start that ran, in start order (all of them, except
    /// when [`multistart_lazy`] stopped after its first round).
    pub costs: Vec<f64>,
    /// Final `J = ∫R²` of every start that ran, in start order (equal to `costs` for least
    /// squares).
    pub ls_costs: Vec<f64>,
    /// Work counters summed over the starts that ran.
    pub stats: FitStats,
    /// Whether the best start solved its criterion: for least squares, its local solver
    /// converged (a stationary point of `J`); for collocation and Galerkin, its residual fell to
    /// a root (see the module docs). An unsolved square system's best start is labelled
    /// [`crate::Termination::Unsolved`] if its solver reported convergence.
    pub solved: bool,
    /// How many starts a [`Screen`] ended as [`crate::Termination::Pruned`] (0 without one).
    pub pruned: usize,
}

/// Fit from every start in parallel and keep the best (see the module docs for the ranking). Starts the ansatz rejects are errors (named by index) before any fitting.
///
/// # Errors
/// [`OptimError::ZeroCount`] if `starts` is empty; [`OptimError::InvalidStart`] naming the
/// first invalid start; [`OptimError::NoFiniteStart`] if no start has a finite cost.
pub fn multistart<L: DamperLaw>(
    problem: &SegmentProblem<'_, L>,
    starts: &[Vec<f64>],
    settings: &LocalSettings,
) -> Result<MultiFit, OptimError> {
    multistart_lazy(problem, starts, 0, None, settings)
}

/// As [`multistart_lazy`], each round screened by `screen` where one is given (see
/// [`Screen`]); with `None` it is [`multistart_lazy`] bit for bit.
///
/// # Errors
/// As [`multistart`]; [`OptimError::InvalidSetting`] for an invalid `screen`.
pub fn multistart_screened<L: DamperLaw>(
    problem: &SegmentProblem<'_, L>,
    starts: &[Vec<f64>],
    n_first: usize,
    good_enough: Option<f64>,
    screen: Option<&Screen>,
    settings: &LocalSettings,
) -> Result<MultiFit, OptimError> {
    if let Some(sc) = screen {
        sc.validate()?;
    }
    if starts.is_empty() {
        return Err(OptimError::ZeroCount { field: "starts" });
    }
    settings.validate()?;
    for (i, s) in starts.iter().enumerate() {
        problem
            .ansatz
            .validate(s)
            .map_err(|source| OptimError::InvalidStart { start: i, source })?;
        crate::local::check_bounds(problem, s, i)?;
    }
    let run = |s: &[Vec<f64>]| -> Vec<Result<LocalFit, OptimError>> {
        match screen {
            None => s
                .par_iter()
                .map(|s| fit_local(problem, s, settings))
                .collect(),
            Some(sc) => screened(problem, s, sc, settings),
        }
    };
    let split = n_first.min(starts.len());
    let mut fits = Vec::with_capacity(starts.len());
    if let (Some(target), true) = (good_enough, split > 0 && split < starts.len()) {
        fits = run(&starts[..split]);
        let mf = select(problem, &fits)?;
        if mf.ls_costs[mf.best_index] <= target {
            return Ok(mf);
        }
    }
    let done = fits.len();
    fits.extend(run(&starts[done..]));
    select(problem, &fits)
}

/// As [`multistart`], in two rounds: the first `n_first` starts (a caller's warm starts), and
/// only if their winner's `J` is above `good_enough` (or `good_enough` is `None`) the rest.
/// Each start is an independent fit and the selection scans in start order, so when the
/// second round runs the result is bit-identical to [`multistart`] on all starts; when it
/// does not, it is [`multistart`] on the first `n_first` (the rest are validated all the
/// same).
///
/// # Errors
/// As [`multistart`].
pub fn multistart_lazy<L: DamperLaw>(
    problem: &SegmentProblem<'_, L>,
    starts: &[Vec<f64>],
    n_first: usize,
    good_enough: Option<f64>,
    settings: &LocalSettings,
) -> Result<MultiFit, OptimError> {
    multistart_screened(problem, starts, n_first, good_enough, None, settings)
}

/// One round of starts under `screen` (see [`Screen`]).
fn screened<L: DamperLaw>(
    problem: &SegmentProblem<'_, L>,
    starts: &[Vec<f64>],
    screen: &Screen,
    settings: &LocalSettings,
) -> Vec<Result<LocalFit, OptimError>> {
    let first = LocalSettings {
        max_iters: screen.iterations.min(settings.max_iters),
        ..*settings
    };
    let mut fits: Vec<Result<LocalFit, OptimError>> = starts
        .par_iter()
        .map(|s| fit_local(problem, s, &first))
        .collect();
    if first.max_iters >= settings.max_iters {
        return fits;
    }
    // The `keep` lowest costs go on (a failed start counts as an infinite cost).
    let costs: Vec<f64> = fits
        .iter()
        .map(|f| f.as_ref().map_or(f64::INFINITY, |f| f.criterion_cost))
        .collect();
    let mut kept = vec![false; fits.len()];
    for i in Screen::ranking(&costs).into_iter().take(screen.keep) {
        kept[i] = true;
    }
    let rest = LocalSettings {
        max_iters: settings.max_iters - first.max_iters,
        ..*settings
    };
    // The starts the screen stopped (not those that ended on their own).
    let stopped: Vec<usize> = (0..fits.len())
        .filter(
            |&i| matches!(&fits[i], Ok(f) if f.termination == crate::Termination::MaxIterations),
        )
        .collect();
    let resumed: Vec<(usize, Result<LocalFit, OptimError>)> = stopped
        .par_iter()
        .filter(|&&i| kept[i])
        .filter_map(|&i| {
            let screened = fits[i].as_ref().ok()?;
            let fit = crate::local::resume_local(problem, &screened.params, &rest).map(|mut f| {
                f.stats += screened.stats;
                f.start_cost = screened.start_cost;
                f
            });
            Some((i, fit))
        })
        .collect();
    for &i in stopped.iter().filter(|&&i| !kept[i]) {
        if let Ok(f) = &mut fits[i] {
            f.termination = crate::Termination::Pruned;
        }
    }
    for (i, r) in resumed {
        fits[i] = r;
    }
    fits
}

/// The winner among independent local fits, in start order (module docs, "Selection").
fn select<L: DamperLaw>(
    problem: &SegmentProblem<'_, L>,
    fits: &[Result<LocalFit, OptimError>],
) -> Result<MultiFit, OptimError> {
    let square = problem.setup.criterion != Criterion::LeastSquares;
    let mut costs = Vec::with_capacity(fits.len());
    let mut ls_costs = Vec::with_capacity(fits.len());
    let mut solved = Vec::with_capacity(fits.len());
    let mut stats = FitStats::default();
    let mut done = Vec::with_capacity(fits.len());
    for f in fits {
        let f = f.as_ref().map_err(Clone::clone)?;
        stats += f.stats;
        costs.push(f.criterion_cost);
        ls_costs.push(if square {
            problem.cost_at_params(&f.params)
        } else {
            f.criterion_cost
        });
        solved.push(square && problem.is_root(&f.params, f.criterion_cost));
        done.push(f);
    }
    // Ranking key: J among solved roots for square systems (if any is solved), else the
    // criterion cost.
    let by_j = square && solved.iter().any(|&s| s);
    let mut best: Option<(usize, f64)> = None;
    for i in 0..done.len() {
        let key = if by_j {
            if !solved[i] {
                continue;
            }
            ls_costs[i]
        } else {
            costs[i]
        };
        if !key.is_finite() {
            continue;
        }
        if best.is_none_or(|(_, k)| key < k) {
            best = Some((i, key));
        }
    }
    let best = best.map(|(i, _)| (i, done[i].clone()));
    let (best_index, mut best) = best.ok_or(OptimError::NoFiniteStart {
        t0: 0.0,
        t1: problem.setup.length,
    })?;
    let solved = if square {
        solved[best_index]
    } else {
        best.termination.converged()
    };
    if square {
        best.termination = label_square(best.termination, solved);
    }
    let pruned = done
        .iter()
        .filter(|f| f.termination == crate::Termination::Pruned)
        .count();
    Ok(MultiFit {
        best,
        best_index,
        costs,
        ls_costs,
        stats,
        solved,
        pruned,
    })
}
