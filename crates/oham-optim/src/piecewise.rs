//! The segment driver: fits segments in order and assembles a [`PiecewiseSolution`].
//!
//! Segment `k` covers `[t_k, t_{k+1}]` and is fitted in local time `s = t − t_k`. It starts
//! from the state of the **previous segment's approximation** at its end —
//! `x_k = x̄_{k−1}(L_{k−1})`, `v_k = x̄'_{k−1}(L_{k−1})`, `y_k = y_{k−1}(L_{k−1})` — never from a
//! numerical solution. The ansatz satisfies `x̄(0) = x_k`, `x̄'(0) = v_k` exactly, so `x` and
//! `x'` are continuous at every breakpoint by construction, and the memory is carried as
//! `y(s) = y_k e^{−μ s} + m(s)`.
//!
//! ## Stick and slip
//! A Bingham damper stops and holds: once the approximation's own velocity reaches zero at a
//! state `(x_s, y_s)` where friction can hold it — the Filippov test
//! `|x_s + αx_s³ + f0 + 2c·y_s| ≤ β` of [`oham_model::system::can_hold`], applied to the
//! approximation, never to a numerical solution — the next piece is the exact stuck motion
//! ([`StuckPiece`]): `x = x_s`, `x' = 0`, `y = y_s e^{−μ(t−t_s)}`, up to the closed-form slip
//! time of [`oham_model::system::slip_time`] (the formula the reference solver uses) or the end
//! of the interval. On a stuck piece the residual of (29) is zero in Filippov's sense: at
//! `x' = 0` the sign is set-valued, `sgn(0) ∈ [−1, 1]`, and the value `−F/β` makes `R = 0`; so
//! `J` counts the piece as 0. After a slip, and at every reversal, the next segment starts
//! from rest; a start at rest slips in the direction `−sgn F` of the net force (the
//! reference's rule, [`oham_model::system::mode_at_rest`]), and only starts whose motion leaves
//! rest in that direction are tried (all of them if none does). Where a fitted segment from rest
//! first creeps the other way (right after a slip, where `x''(0) = 0`, by amounts at the fit's
//! resolution), that creep is not a reversal: neither the driver's snapping nor
//! [`PiecewiseSolution::events`] counts it.
//!
//! ## Default starting point
//! The base of the generated starts ([`mod@crate::multistart`]) is: coefficients 0; rate
//! `λ = FitSettings::rate_guess` (default 0.3); frequency from first-order harmonic balance of
//! the undamped Duffing oscillator at the segment's energy amplitude `a`:
//! `ω = √(1 + ¾ α a²)`, `a` solving `a²/2 + α a⁴/4 = v_k²/2 + x_k²/2 + α x_k⁴/4` (for `α ≤ 0`
//! or a non-positive radicand, `ω = 1`). A warm start — the previous segment's parameters,
//! when its ansatz has the same parameter kinds — is added as an extra start.

use crate::error::OptimError;
use crate::functional::{Criterion, SegmentProblem, SegmentSetup, SgnRule};
use crate::local::{FitStats, LocalSettings, Termination};
use crate::multistart::{Multistart, multistart_lazy};
use crate::quadrature::Quadrature;
use oham_ansatz::{Ansatz, InitialState, ParamKind};
use oham_model::system::{can_hold, mode_at_rest, slip_time};
use oham_model::{Candidate, Case, DamperLaw, Event, EventKind, Jet, Mode, State, sgn};
use std::ops::ControlFlow;
use std::sync::Arc;

/// Settings of one segment fit. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct FitSettings {
    /// Quadrature for `J` (default: 16 panels × 8 nodes).
    pub quadrature: Quadrature,
    /// `sgn` rule (default: [`SgnRule::Exact`]).
    pub sgn: SgnRule,
    /// Criterion (default: [`Criterion::LeastSquares`]).
    pub criterion: Criterion,
    /// Local solver settings (default: [`LocalSettings::default`]).
    pub local: LocalSettings,
    /// Multistart settings (default: [`Multistart::default`]).
    pub multistart: Multistart,
    /// Base rate guess `λ` for the generated starts (default: 0.3).
    pub rate_guess: f64,
    /// For collocation and Galerkin only: first fit the segment by least squares (same starts)
    /// and add that solution as an extra start of the square system (default: false). From
    /// generic starts most roots of the square systems are spurious (see
    /// [`mod@crate::multistart`]); this option asks for the root next to the least-squares
    /// fit instead. The segment's stats then include the least-squares work.
    pub seed_from_least_squares: bool,
    /// Run the generated starts only if the caller's extra starts and the warm starts do not
    /// already reach `J ≤ good_enough` ([`crate::multistart_lazy`]; default: `None`, every
    /// start always runs). The refined driver sets it per trial segment
    /// ([`RefineSettings::warm_accept`]).
    pub good_enough: Option<f64>,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            quadrature: Quadrature::default(),
            sgn: SgnRule::Exact,
            criterion: Criterion::LeastSquares,
            local: LocalSettings::default(),
            multistart: Multistart::default(),
            rate_guess: 0.3,
            seed_from_least_squares: false,
            good_enough: None,
        }
    }
}

impl FitSettings {
    /// Check every field.
    ///
    /// # Errors
    /// As [`LocalSettings::validate`], [`Multistart::validate`]; [`OptimError::InvalidSetting`]
    /// for `rate_guess` not finite and positive, or a NaN `good_enough`.
    pub fn validate(&self) -> Result<(), OptimError> {
        self.local.validate()?;
        self.multistart.validate()?;
        if !(self.rate_guess.is_finite() && self.rate_guess > 0.0) {
            return Err(OptimError::InvalidSetting {
                field: "rate_guess",
                value: self.rate_guess,
                reason: "must be finite and > 0",
            });
        }
        if let Some(g) = self.good_enough.filter(|g| g.is_nan()) {
            return Err(OptimError::InvalidSetting {
                field: "good_enough",
                value: g,
                reason: "must not be NaN",
            });
        }
        Ok(())
    }
}

/// One segment of a plan: where it ends, its ansatz, and extra starts for its multistart.
#[derive(Clone)]
pub struct SegmentPlan {
    /// End of the segment (absolute time).
    pub t_end: f64,
    /// The ansatz used on it.
    pub ansatz: Arc<dyn Ansatz>,
    /// Extra starts, tried before the generated ones (ansatz parameters).
    pub extra_starts: Vec<Vec<f64>>,
    /// Phase frequency for [`SgnRule::Fourier`] when the ansatz has no `Frequency` parameter.
    pub fourier_omega: Option<f64>,
}

impl std::fmt::Debug for SegmentPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SegmentPlan")
            .field("t_end", &self.t_end)
            .field("n_params", &self.ansatz.n_params())
            .field("extra_starts", &self.extra_starts)
            .finish()
    }
}

/// One fitted segment.
#[derive(Clone)]
pub struct FittedSegment {
    t0: f64,
    t1: f64,
    start: InitialState,
    y0: f64,
    params: Vec<f64>,
    names: Vec<String>,
    cost: f64,
    criterion_cost: f64,
    solved: bool,
    termination: Termination,
    best_start: usize,
    stats: FitStats,
    ansatz: Arc<dyn Ansatz>,
    mu: f64,
    /// For a segment from rest, the direction `±1` the driver let it leave rest in; 0 otherwise.
    direction: f64,
}

impl std::fmt::Debug for FittedSegment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FittedSegment")
            .field("interval", &(self.t0, self.t1))
            .field("params", &self.named_params())
            .field("cost", &self.cost)
            .field("termination", &self.termination)
            .field("stats", &self.stats)
            .finish()
    }
}

impl FittedSegment {
    /// `[t_k, t_{k+1}]` in absolute time.
    pub fn interval(&self) -> (f64, f64) {
        (self.t0, self.t1)
    }
    /// The segment's starting state `(x_k, v_k)` (local time 0).
    pub fn start(&self) -> InitialState {
        self.start
    }
    /// Memory carried in, `y_k`.
    pub fn y0(&self) -> f64 {
        self.y0
    }
    /// The fitted ansatz parameters.
    pub fn params(&self) -> &[f64] {
        &self.params
    }
    /// Parameter names, as the ansatz reports them.
    pub fn param_names(&self) -> &[String] {
        &self.names
    }
    /// `(name, value)` pairs.
    pub fn named_params(&self) -> Vec<(String, f64)> {
        self.names
            .iter()
            .cloned()
            .zip(self.params.iter().copied())
            .collect()
    }
    /// `J = ∫ R²` over the segment (the least-squares functional, whatever the criterion).
    pub fn cost(&self) -> f64 {
        self.cost
    }
    /// The criterion's own cost `‖r‖²` (equals [`FittedSegment::cost`] for least squares).
    pub fn criterion_cost(&self) -> f64 {
        self.criterion_cost
    }
    /// Whether the criterion was solved: least squares, the winning local fit converged (a
    /// stationary point of `J`); collocation and Galerkin, its residual reached a root
    /// ([`MultiFit::solved`](crate::MultiFit::solved)). A piece cut short at a reversal or stick
    /// keeps its fit's parameters; for a square system it counts as solved only if its
    /// residual on the shortened segment is still a root
    /// ([`SegmentProblem::is_root`]), for least squares it keeps its fit's verdict.
    pub fn solved(&self) -> bool {
        self.solved
    }
    /// Why the best start's local fit stopped.
    pub fn termination(&self) -> Termination {
        self.termination
    }
    /// Index of the winning start (extras first).
    pub fn best_start(&self) -> usize {
        self.best_start
    }
    /// Work counters summed over all starts (and, in refined mode, all trial fits).
    pub fn stats(&self) -> FitStats {
        self.stats
    }
    /// The ansatz.
    pub fn ansatz(&self) -> &Arc<dyn Ansatz> {
        &self.ansatz
    }
    /// The jet at absolute time `t` (not range-checked), memory including history.
    /// `x̄'` at local time `s` (NaN where the ansatz cannot be evaluated).
    fn velocity(&self, s: f64) -> f64 {
        self.ansatz
            .eval(&self.start, &self.params, s)
            .map_or(f64::NAN, |j| j.dx)
    }

    pub(crate) fn jet_abs(&self, t: f64) -> Result<Jet, OptimError> {
        let s = t - self.t0;
        let mut j = self.ansatz.eval(&self.start, &self.params, s)?;
        j.memory += self.y0 * (-self.mu * s).exp();
        Ok(j)
    }
}

/// A piece of exact stuck motion: `x = x_s`, `x' = 0`, `y = y_s e^{−μ(t−t_s)}` on
/// `[t_s, t_e]` (see the module docs). Its residual is zero in Filippov's sense, its `J` is 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StuckPiece {
    t0: f64,
    t1: f64,
    x: f64,
    y0: f64,
    mu: f64,
}

impl StuckPiece {
    /// `[t_s, t_e]` in absolute time.
    pub fn interval(&self) -> (f64, f64) {
        (self.t0, self.t1)
    }
    /// The rest position `x_s`.
    pub fn x(&self) -> f64 {
        self.x
    }
    /// The memory at the start of the stick, `y_s`.
    pub fn y0(&self) -> f64 {
        self.y0
    }
    fn jet_abs(&self, t: f64) -> Jet {
        Jet {
            x: self.x,
            dx: 0.0,
            ddx: 0.0,
            memory: self.y0 * (-self.mu * (t - self.t0)).exp(),
        }
    }
}

/// One piece of a [`PiecewiseSolution`], in time order.
#[derive(Debug, Clone, Copy)]
pub enum Piece<'a> {
    /// A fitted ansatz segment.
    Ansatz(&'a FittedSegment),
    /// Exact stuck motion.
    Stuck(&'a StuckPiece),
}

impl Piece<'_> {
    /// The piece's interval.
    pub fn interval(&self) -> (f64, f64) {
        match self {
            Piece::Ansatz(s) => s.interval(),
            Piece::Stuck(s) => s.interval(),
        }
    }
    /// `J = ∫R²` over the piece (0 for a stuck piece).
    pub fn cost(&self) -> f64 {
        match self {
            Piece::Ansatz(s) => s.cost(),
            Piece::Stuck(_) => 0.0,
        }
    }
}

#[derive(Debug, Clone)]
enum Slot {
    Ansatz(usize),
    Stuck(StuckPiece),
}

impl Slot {
    fn t0(&self, segs: &[FittedSegment]) -> f64 {
        match self {
            Slot::Ansatz(i) => segs[*i].t0,
            Slot::Stuck(p) => p.t0,
        }
    }
    fn t1(&self, segs: &[FittedSegment]) -> f64 {
        match self {
            Slot::Ansatz(i) => segs[*i].t1,
            Slot::Stuck(p) => p.t1,
        }
    }
}

/// A piecewise closed-form approximation on `[t_0, t_n]`: fitted ansatz segments and, where
/// the approximation sticks, exact stuck pieces.
#[derive(Clone, Debug)]
pub struct PiecewiseSolution {
    segments: Vec<FittedSegment>,
    slots: Vec<Slot>,
    events: Vec<Event>,
    fits: usize,
}

impl PiecewiseSolution {
    /// The fitted ansatz segments, in time order (stuck pieces are in [`Self::pieces`]).
    pub fn segments(&self) -> &[FittedSegment] {
        &self.segments
    }
    /// Every piece, ansatz and stuck, in time order.
    pub fn pieces(&self) -> Vec<Piece<'_>> {
        self.slots
            .iter()
            .map(|s| match s {
                Slot::Ansatz(i) => Piece::Ansatz(&self.segments[*i]),
                Slot::Stuck(p) => Piece::Stuck(p),
            })
            .collect()
    }
    /// The switching events of the approximation itself, in time order: a `Reversal` where its
    /// velocity changes sign and friction cannot hold it, `Stick` where a stuck piece begins
    /// (at the start too, for a start at rest that friction holds), `Slip` where one ends
    /// before the end of the interval. Each carries the approximation's state there.
    pub fn events(&self) -> &[Event] {
        &self.events
    }
    /// `[t_0, t_n]`.
    pub fn interval(&self) -> (f64, f64) {
        let segs = &self.segments;
        (
            self.slots[0].t0(segs),
            self.slots[self.slots.len() - 1].t1(segs),
        )
    }
    /// Breakpoints `t_0 < t_1 < … < t_n` (the ends of every piece).
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut b: Vec<f64> = self.slots.iter().map(|s| s.t0(&self.segments)).collect();
        b.push(self.interval().1);
        b
    }
    /// `Σ_k J_k = ∫ R²` over the whole interval (stuck pieces count 0, see the module docs).
    pub fn total_cost(&self) -> f64 {
        self.segments.iter().map(|s| s.cost).sum()
    }
    /// Work counters summed over all segments.
    pub fn stats(&self) -> FitStats {
        let mut s = FitStats::default();
        for seg in &self.segments {
            s += seg.stats;
        }
        s
    }
    /// Number of multistart fits run to build this solution (refined mode tries several
    /// lengths per segment).
    pub fn fits(&self) -> usize {
        self.fits
    }

    /// `x̄, x̄', x̄''` and the full memory `y` at absolute time `t`. At a breakpoint the later
    /// segment is used (the earlier one agrees in `x`, `x'`, `y`); times within `1e-12·max(1,|t|)`
    /// outside the interval are clamped.
    ///
    /// # Errors
    /// [`OptimError::OutOfRange`] outside the interval; ansatz errors (none for a fitted
    /// solution).
    pub fn eval(&self, t: f64) -> Result<Jet, OptimError> {
        let (a, b) = self.interval();
        let tol = 1e-12 * t.abs().max(1.0);
        if !(t >= a - tol && t <= b + tol) {
            return Err(OptimError::OutOfRange { t0: a, t1: b, t });
        }
        let t = t.clamp(a, b);
        let k = self
            .slots
            .partition_point(|s| s.t0(&self.segments) <= t)
            .saturating_sub(1);
        match &self.slots[k] {
            Slot::Ansatz(i) => self.segments[*i].jet_abs(t),
            Slot::Stuck(p) => Ok(p.jet_abs(t)),
        }
    }

    /// The state `(x, x', y)` at the end of the interval.
    ///
    /// # Errors
    /// As [`PiecewiseSolution::eval`].
    pub fn end_state(&self) -> Result<State, OptimError> {
        let j = self.eval(self.interval().1)?;
        Ok(State::new(j.x, j.dx, j.memory))
    }
}

impl Candidate for PiecewiseSolution {
    /// As [`PiecewiseSolution::eval`]; a jet of `NaN`s outside the interval.
    fn jet(&self, t: f64) -> Jet {
        self.eval(t).unwrap_or(Jet {
            x: f64::NAN,
            dx: f64::NAN,
            ddx: f64::NAN,
            memory: f64::NAN,
        })
    }
}

/// Base point of the generated starts (see the module docs): coefficients 0, every rate
/// `rate`, every frequency the undamped Duffing frequency at the start's energy amplitude.
/// With [`Multistart::starts_bounded`] and the scale `max(|x_k|, |v_k|, 1e-3)` this gives the
/// very starts a segment fit generates (benchmarks use it to run other solvers from them).
pub fn base_point<L: DamperLaw + ?Sized>(
    kinds: &[ParamKind],
    p: &L,
    start: &InitialState,
    rate: f64,
) -> Vec<f64> {
    let omega = p.frequency_guess(start.x0, start.v0);
    kinds
        .iter()
        .map(|k| match k {
            ParamKind::Coefficient => 0.0,
            ParamKind::Rate => rate,
            ParamKind::Frequency => omega,
        })
        .collect()
}

/// Fit one segment by multistart. `extra` (caller's starts, validated strictly) are tried
/// first, then `warm` (the driver's own warm starts, rates and frequencies clamped to
/// `0.9 ×` the resolution bound), then the generated starts.
pub(crate) fn fit_segment<L: DamperLaw + Clone>(
    params: &L,
    t0: f64,
    t1: f64,
    start: InitialState,
    y0: f64,
    ansatz: &Arc<dyn Ansatz>,
    extra: &[Vec<f64>],
    warm: &[Vec<f64>],
    fourier_omega: Option<f64>,
    direction: f64,
    settings: &FitSettings,
) -> Result<FittedSegment, OptimError> {
    let mut seeded: Vec<Vec<f64>> = warm.to_vec();
    let mut ls_stats = FitStats::default();
    if settings.seed_from_least_squares && settings.criterion != Criterion::LeastSquares {
        let ls_settings = FitSettings {
            criterion: Criterion::LeastSquares,
            seed_from_least_squares: false,
            ..settings.clone()
        };
        let ls = fit_segment(
            params,
            t0,
            t1,
            start,
            y0,
            ansatz,
            extra,
            warm,
            fourier_omega,
            direction,
            &ls_settings,
        )?;
        ls_stats = ls.stats;
        seeded.insert(0, ls.params);
    }
    let warm = &seeded[..];
    let setup = segment_setup(params, start, y0, t1 - t0, fourier_omega, settings);
    let problem = SegmentProblem::new(setup, ansatz.as_ref())?;
    let kinds = problem.kinds().to_vec();
    let base = base_point(&kinds, params, &start, settings.rate_guess);
    let scale = start.x0.abs().max(start.v0.abs()).max(1e-3);
    let mut starts: Vec<Vec<f64>> = extra.to_vec();
    // The caller's and the warm starts come first; `multistart_lazy` may stop after them.
    let mut n_first = extra.len() + warm.len();
    for w in warm {
        let mut w = w.clone();
        for (v, &hi) in w.iter_mut().zip(problem.upper()) {
            if *v >= 0.9 * hi {
                *v = 0.9 * hi;
            }
        }
        starts.push(w);
    }
    let generated = settings
        .multistart
        .starts_bounded(&kinds, &base, problem.upper(), scale);
    if start.v0 == 0.0 && direction != 0.0 {
        // From rest: only starts that leave rest the way the net force pushes (all of them if
        // none does; the caller's own extra starts are always kept).
        let n_extra = starts.len() - warm.len();
        let keep = |p: &Vec<f64>| moves_towards(ansatz.as_ref(), &start, p, direction, t1 - t0);
        let mut moving: Vec<Vec<f64>> = starts.drain(n_extra..).filter(keep).collect();
        let n_warm = moving.len();
        moving.extend(generated.iter().filter(|p| keep(p)).cloned());
        if moving.is_empty() {
            moving.extend(warm.iter().cloned());
            moving.extend(generated);
            n_first = n_extra + warm.len();
        } else {
            n_first = n_extra + n_warm;
        }
        starts.extend(moving);
    } else {
        starts.extend(generated);
    }
    let mf = multistart_lazy(
        &problem,
        &starts,
        n_first,
        settings.good_enough,
        &settings.local,
    )
    .map_err(|e| match e {
        OptimError::NoFiniteStart { .. } => OptimError::NoFiniteStart { t0, t1 },
        other => other,
    })?;
    let cost = problem.cost_at_params(&mf.best.params);
    let n = ansatz.n_params();
    Ok(FittedSegment {
        t0,
        t1,
        start,
        y0,
        names: (0..n).map(|i| ansatz.param_name(i)).collect(),
        params: mf.best.params.clone(),
        cost,
        criterion_cost: mf.best.criterion_cost,
        solved: mf.solved,
        termination: mf.best.termination,
        best_start: mf.best_index,
        stats: {
            let mut st = mf.stats;
            st += ls_stats;
            st
        },
        ansatz: Arc::clone(ansatz),
        mu: params.mu(),
        direction: if start.v0 == 0.0 { direction } else { 0.0 },
    })
}

/// The fitting problem of one segment under `settings`.
fn segment_setup<L: Clone>(
    params: &L,
    start: InitialState,
    y0: f64,
    length: f64,
    fourier_omega: Option<f64>,
    settings: &FitSettings,
) -> SegmentSetup<L> {
    SegmentSetup {
        params: params.clone(),
        start,
        y0,
        length,
        quadrature: settings.quadrature.clone(),
        sgn: settings.sgn,
        criterion: settings.criterion,
        fourier_omega,
    }
}

/// Does the ansatz at `p`, started from rest, first move in direction `d` (`x̄'` at 1%, 2%, 5%
/// of the segment, the first nonzero value decides)?
fn moves_towards(a: &dyn Ansatz, start: &InitialState, p: &[f64], d: f64, length: f64) -> bool {
    for f in [0.01, 0.02, 0.05] {
        match a.eval(start, p, f * length) {
            Ok(j) if j.dx != 0.0 => return j.dx.signum() == d.signum(),
            Ok(_) => {}
            Err(_) => return false,
        }
    }
    false
}

/// The same fitted parameters on `[t0, t0 + length]`: `J` and the criterion cost recomputed.
fn with_length<L: DamperLaw + Clone>(
    seg: &FittedSegment,
    params: &L,
    length: f64,
    fourier_omega: Option<f64>,
    settings: &FitSettings,
) -> Result<FittedSegment, OptimError> {
    let setup = segment_setup(params, seg.start, seg.y0, length, fourier_omega, settings);
    let problem = SegmentProblem::new(setup, seg.ansatz.as_ref())?;
    let u = problem.to_internal(&seg.params);
    let mut r = vec![0.0; problem.n_residuals()];
    let criterion_cost = if problem.residuals(&u, &mut r) {
        r.iter().map(|v| v * v).sum()
    } else {
        f64::NAN
    };
    let mut out = seg.clone();
    out.t1 = seg.t0 + length;
    out.cost = problem.cost_at_params(&seg.params);
    out.criterion_cost = criterion_cost;
    if settings.criterion != Criterion::LeastSquares {
        out.solved = problem.is_root(&seg.params, criterion_cost);
        out.termination = crate::multistart::label_square(out.termination, out.solved);
    }
    Ok(out)
}

/// The state `(x, x', y)` of a fitted segment's approximation at its end.
fn end_state(seg: &FittedSegment) -> Result<State, OptimError> {
    let j = seg.jet_abs(seg.t1)?;
    let state = State::new(j.x, j.dx, j.memory);
    check_finite(
        &state,
        ["x at segment end", "x' at segment end", "y at segment end"],
    )?;
    Ok(state)
}

/// [`OptimError::NotFinite`] naming the first non-finite component of `state` (`names` for
/// `x`, `v`, `y`).
fn check_finite(state: &State, names: [&'static str; 3]) -> Result<(), OptimError> {
    for (field, value) in names.into_iter().zip(state.to_array()) {
        if !value.is_finite() {
            return Err(OptimError::NotFinite { field, value });
        }
    }
    Ok(())
}

fn same_kinds(a: &dyn Ansatz, b: &dyn Ansatz) -> bool {
    a.n_params() == b.n_params() && (0..a.n_params()).all(|i| a.param_kind(i) == b.param_kind(i))
}

/// Validate breakpoints: at least two, finite, strictly increasing.
///
/// # Errors
/// [`OptimError::TooFewBreakpoints`], [`OptimError::NotFinite`],
/// [`OptimError::UnorderedBreakpoints`].
pub fn validate_breakpoints(b: &[f64]) -> Result<(), OptimError> {
    if b.len() < 2 {
        return Err(OptimError::TooFewBreakpoints { len: b.len() });
    }
    for (i, &t) in b.iter().enumerate() {
        if !t.is_finite() {
            return Err(OptimError::NotFinite {
                field: "breakpoints",
                value: t,
            });
        }
        if i > 0 && t <= b[i - 1] {
            if t == b[i - 1] {
                return Err(OptimError::ZeroLengthSegment { value: 0.0 });
            }
            return Err(OptimError::UnorderedBreakpoints {
                index: i,
                value: t,
                previous: b[i - 1],
            });
        }
    }
    Ok(())
}

/// The pieces, events and counters a driver accumulates.
struct Assembly<L> {
    params: L,
    segments: Vec<FittedSegment>,
    slots: Vec<Slot>,
    events: Vec<Event>,
    fits: usize,
}

impl<L: DamperLaw> Assembly<L> {
    fn new(params: L) -> Self {
        Self {
            params,
            segments: Vec::new(),
            slots: Vec::new(),
            events: Vec::new(),
            fits: 0,
        }
    }

    fn push_segment(&mut self, seg: FittedSegment) {
        self.slots.push(Slot::Ansatz(self.segments.len()));
        self.segments.push(seg);
    }

    fn event(&mut self, t: f64, kind: EventKind, state: State) {
        self.events.push(Event { t, kind, state });
    }

    /// The motion is at rest at `t` in `state` (`v = 0`). If friction holds it, push the stuck
    /// piece up to the slip time or `t_end` and move `t`, `state` there. Returns the direction of
    /// the motion that follows, or `None` if the mass stays stuck up to `t_end`. `from`: the
    /// direction of the motion that came to rest (0 for none); a `Reversal` event is recorded
    /// when the mass slips on at once the other way.
    fn at_rest(&mut self, t: &mut f64, state: &mut State, t_end: f64, from: f64) -> Option<f64> {
        state.v = 0.0;
        match mode_at_rest(&self.params, state.x, state.y) {
            Mode::Stick => {}
            mode => {
                if from != 0.0 && mode.sign() != from {
                    self.event(*t, EventKind::Reversal, *state);
                }
                return Some(mode.sign());
            }
        }
        let slip = slip_time(&self.params, *t, state.x, state.y, 0.0);
        if let Some((ts, mode)) = slip {
            if ts <= *t {
                // |F| = β exactly: slips at once, no stick of positive length.
                return Some(mode.sign());
            }
        }
        self.event(*t, EventKind::Stick, *state);
        let end = slip.map_or(t_end, |(ts, _)| ts.min(t_end));
        let piece = StuckPiece {
            t0: *t,
            t1: end,
            x: state.x,
            y0: state.y,
            mu: self.params.mu(),
        };
        self.slots.push(Slot::Stuck(piece));
        state.y = piece.jet_abs(end).memory;
        *t = end;
        match slip {
            Some((ts, mode)) if ts < t_end => {
                self.event(ts, EventKind::Slip, *state);
                Some(mode.sign())
            }
            _ => None,
        }
    }

    /// Reversals strictly inside the fitted segments (the driver records those at piece ends).
    fn finish(mut self) -> Option<PiecewiseSolution> {
        if self.slots.is_empty() {
            return None;
        }
        for seg in &self.segments {
            let len = seg.t1 - seg.t0;
            let mut a = SNAP_MIN;
            // A segment from rest moves the way the net force pushes (the driver's rule); a
            // first creep of its approximation the other way is not a reversal of the motion.
            let mut d = seg.direction;
            // horizon = len: first_reversal never returns the end itself
            while let Some(r) = first_reversal(seg, &self.params, len, d, a) {
                d = 0.0;
                if let Ok(j) = seg.jet_abs(seg.t0 + r) {
                    self.events.push(Event {
                        t: seg.t0 + r,
                        kind: EventKind::Reversal,
                        state: State::new(j.x, 0.0, j.memory),
                    });
                }
                a = r + SNAP_MIN.max(1e-9 * len);
            }
        }
        self.events.sort_by(|a, b| a.t.total_cmp(&b.t));
        Some(PiecewiseSolution {
            segments: self.segments,
            slots: self.slots,
            events: self.events,
            fits: self.fits,
        })
    }
}

/// Fit a plan of segments in order, from `case`'s initial conditions at `t0` (memory 0).
///
/// # Errors
/// As [`fit_plan_from`].
pub fn fit_plan(
    case: &Case,
    t0: f64,
    plan: &[SegmentPlan],
    settings: &FitSettings,
) -> Result<PiecewiseSolution, OptimError> {
    fit_plan_from(
        case.params(),
        t0,
        State::new(case.a(), case.v0(), 0.0),
        plan,
        settings,
    )
}

/// Fit a plan of segments in order, from the state `(x, x', y)` at `t0`.
///
/// The given breakpoints are kept, with one exception that the physics forces: where the
/// approximation of a planned segment reverses its velocity at a state friction can hold
/// (the stick test on the approximation's own state, see the module docs), the segment is cut
/// there and the stuck piece follows, up to the slip time; the rest of that planned segment
/// (if the mass slips before its end) is fitted from rest with the same ansatz and generated
/// starts. A planned segment that starts at rest inside the yield band is stuck for as long
/// as friction holds. Breakpoints therefore remain breakpoints, and stick–slip adds pieces
/// between them.
///
/// # Errors
/// Breakpoint errors as [`validate_breakpoints`] (the breakpoints are `t0` and every
/// `t_end`); settings errors; [`OptimError::NotFinite`] for a non-finite state;
/// start errors; [`OptimError::NoFiniteStart`].
pub fn fit_plan_from<L: DamperLaw + Clone>(
    params: &L,
    t0: f64,
    state: State,
    plan: &[SegmentPlan],
    settings: &FitSettings,
) -> Result<PiecewiseSolution, OptimError> {
    settings.validate()?;
    check_state(&state)?;
    let mut bps = vec![t0];
    bps.extend(plan.iter().map(|p| p.t_end));
    validate_breakpoints(&bps)?;
    let mut asm = Assembly::new(params.clone());
    let mut st = state;
    let mut t = t0;
    let mut dir = sgn(st.v);
    let t_last = bps[bps.len() - 1];
    if st.v == 0.0 {
        match asm.at_rest(&mut t, &mut st, t_last, 0.0) {
            Some(d) => dir = d,
            None => return asm.finish().ok_or(OptimError::NoFiniteStart { t0, t1: t }),
        }
    }
    for (k, item) in plan.iter().enumerate() {
        let b = bps[k + 1];
        let mut first = true;
        let tol = 1e-12 * b.abs().max(1.0);
        while b - t > tol {
            let mut warm = Vec::new();
            if let Some(prev) = asm.segments.last() {
                if same_kinds(prev.ansatz.as_ref(), item.ansatz.as_ref()) {
                    warm.push(prev.params.clone());
                }
            }
            let extra: &[Vec<f64>] = if first { &item.extra_starts } else { &[] };
            first = false;
            asm.fits += 1;
            let start = InitialState { x0: st.x, v0: st.v };
            let seg = fit_segment(
                params,
                t,
                b,
                start,
                st.y,
                &item.ansatz,
                extra,
                &warm,
                item.fourier_omega,
                dir,
                settings,
            )?;
            // A stick inside the planned segment: cut there.
            let len = b - t;
            let cut = first_reversal(&seg, params, len, dir, SNAP_MIN).and_then(|r| {
                let j = seg.jet_abs(t + r).ok()?;
                can_hold(params, j.x, j.memory).then_some(r)
            });
            let seg = match cut {
                Some(r) => with_length(&seg, params, r, item.fourier_omega, settings)?,
                None => seg,
            };
            st = end_state(&seg)?;
            t = seg.t1;
            asm.push_segment(seg);
            if cut.is_some() {
                // Stuck up to the slip (planned segments it covers are skipped) or the end.
                match asm.at_rest(&mut t, &mut st, t_last, 0.0) {
                    Some(d) => dir = d,
                    None => break,
                }
            } else {
                dir = sgn(st.v);
            }
        }
    }
    asm.finish()
        .ok_or(OptimError::NoFiniteStart { t0, t1: t_last })
}

fn check_state(state: &State) -> Result<(), OptimError> {
    check_finite(state, ["state.x", "state.v", "state.y"])
}

/// Fit one ansatz on every segment between `breakpoints`.
///
/// # Errors
/// As [`fit_plan`].
pub fn fit_breakpoints(
    case: &Case,
    breakpoints: &[f64],
    ansatz: Arc<dyn Ansatz>,
    settings: &FitSettings,
) -> Result<PiecewiseSolution, OptimError> {
    validate_breakpoints(breakpoints)?;
    let plan: Vec<SegmentPlan> = breakpoints[1..]
        .iter()
        .map(|&t_end| SegmentPlan {
            t_end,
            ansatz: Arc::clone(&ansatz),
            extra_starts: Vec::new(),
            fourier_omega: None,
        })
        .collect();
    fit_plan(case, breakpoints[0], &plan, settings)
}

/// Settings of the refined driver. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct RefineSettings {
    /// Settings of every segment fit (default: [`FitSettings::default`] except 4 generated
    /// starts, 60 iterations per local fit, quadrature 8 panels × 8 nodes).
    pub fit: FitSettings,
    /// Accept a segment when `J / L ≤ tol_per_length` (default: 1e-7; chosen from the
    /// robustness sweep, `docs/robustness.md`: at 1e-5 some of its stiff many-cycle dampers end above
    /// 1e-3 and slow creeps between sticks go unresolved, see `docs/method.md` §4a).
    pub tol_per_length: f64,
    /// Longest segment tried (default: 2.0).
    pub max_length: f64,
    /// A trial segment is at most `growth ×` the previous accepted segment's length, but never
    /// shorter than `max_length / 4` (default: 1.5).
    pub growth: f64,
    /// Segments are not split below this length (default: 1e-4).
    pub min_length: f64,
    /// Give up after this many pieces, ansatz and stuck (default: 400).
    pub max_segments: usize,
    /// Give up after this many multistart fits in all, trial lengths included (default: 5000;
    /// the sweep's stiffest many-cycle cases need up to about 1700 at the default tolerance).
    /// With the segment cap this bounds the work of one call; the typed error says where it
    /// stopped.
    pub max_fits: usize,
    /// End segments at velocity reversals of the approximation (default: true).
    pub snap_to_reversals: bool,
    /// Refits per segment while snapping to a reversal (default: 3).
    pub snap_passes: usize,
    /// A trial fit of length `L` runs its generated starts only if its warm starts (the
    /// previous segment's fit, the fit it replaces) do not already reach
    /// `J ≤ warm_accept · tol_per_length · L` ([`FitSettings::good_enough`]; default 0, off:
    /// every start always runs). In refined mode the warm start wins most segments, so `1`
    /// saves most generated starts; the results differ (a segment keeps its warm fit where a
    /// generated start would have found a lower `J`). Measured in
    /// `docs/performance/perf.md` §5 (`cargo run --release -p oham-benches --bin perf`).
    pub warm_accept: f64,
}

impl Default for RefineSettings {
    fn default() -> Self {
        let mut fit = FitSettings::default();
        fit.multistart.count = 4;
        fit.local.max_iters = 60;
        fit.quadrature = Quadrature::new(8, 8).unwrap_or_else(|_| unreachable!("8 x 8 is valid"));
        Self {
            fit,
            tol_per_length: 1e-7,
            max_length: 2.0,
            growth: 1.5,
            min_length: 1e-4,
            max_segments: 400,
            max_fits: 5000,
            snap_to_reversals: true,
            snap_passes: 3,
            warm_accept: 0.0,
        }
    }
}

/// Smallest reversal time (local) the refined driver snaps to: below it a sign change of `x̄'`
/// is rounding noise of a segment that starts at a reversal.
pub const SNAP_MIN: f64 = 1e-6;

/// How far past its end a fitted segment is extrapolated to look for the reversal it is about
/// to reach (fraction of its length).
pub const SNAP_EXTRAPOLATION: f64 = 0.1;

/// How far an accepted segment's closed form is extrapolated (as a multiple of its length) to
/// find the reversal it is heading for; the segment is extended (or cut) to end exactly there
/// when `J/L` over the new length still meets the tolerance. Without it a segment that halves
/// short of a reversal leaves an ever shorter remainder before it (Zeno's approach to the
/// stop of a Coulomb oscillator).
pub const REST_EXTRAPOLATION: f64 = 2.0;

/// First reversal of a fitted segment's velocity in `(from, horizon)` (`horizon` may exceed
/// the segment's length: the closed form is extrapolated), by a scan of 400 steps and
/// bisection: the first zero where `x̄'` passes from the sign `d` of the motion to the other
/// sign (`d = 0`: the sign of the first nonzero sample). Samples of the other sign before the
/// motion has taken sign `d` (a start from rest that first creeps the wrong way) are not a
/// reversal. `None` if there is none or the zero is the segment's end itself.
fn first_reversal<L: DamperLaw + ?Sized>(
    seg: &FittedSegment,
    p: &L,
    horizon: f64,
    d: f64,
    from: f64,
) -> Option<f64> {
    let len = seg.t1 - seg.t0;
    reversal_in(seg, p, horizon, d, from).filter(|s| (s - len).abs() > 1e-9 * len)
}

/// Can the motion in direction `d` come to rest at local time `r` of `seg`, in the
/// approximation's own state there? At `v = 0` the true acceleration in direction `d` is
/// `d·x'' = −d·F − β` (`F` the holding force `x + αx³ + f0 + 2cy`), so a motion can only stop
/// where `d·F > −β`: friction holds it (`|F| ≤ β`) or the net force pushes it back. Where the
/// net force pushes on in direction `d` ([`mode_at_rest`] slips in direction `d`) a sign change
/// of `x̄'` is not a reversal but the approximation's velocity error — typically just after a
/// slip from rest, where the true velocity grows from 0 as `t²` and any trial fit of useful
/// length is wrong about its sign for a while.
fn can_reverse<L: DamperLaw + ?Sized>(seg: &FittedSegment, p: &L, r: f64, d: f64) -> bool {
    match seg.jet_abs(seg.t0 + r) {
        Ok(j) => mode_at_rest(p, j.x, j.memory).sign() != d,
        Err(_) => true,
    }
}

/// As [`first_reversal`], but a zero at the segment's end counts.
fn reversal_in<L: DamperLaw + ?Sized>(
    seg: &FittedSegment,
    p: &L,
    horizon: f64,
    d: f64,
    from: f64,
) -> Option<f64> {
    let l = horizon;
    let dx = |s: f64| seg.velocity(s);
    let n = 400;
    let mut dir = d;
    let mut a = from;
    let mut fa = dx(a);
    let mut moving = dir != 0.0 && fa * dir > 0.0;
    if dir == 0.0 && fa != 0.0 && fa.is_finite() {
        dir = fa.signum();
        moving = true;
    }
    for i in 1..=n {
        let b = (l * i as f64 / n as f64).max(from);
        if b <= a {
            continue;
        }
        let fb = dx(b);
        if !moving {
            if fb.is_finite() && fb != 0.0 && (dir == 0.0 || fb * dir > 0.0) {
                dir = fb.signum();
                moving = true;
            }
            a = b;
            fa = fb;
            continue;
        }
        if fb * dir < 0.0 && fa * dir > 0.0 {
            let (mut lo, mut hi) = (a, b);
            let mut zero = None;
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                let fm = dx(mid);
                if fm == 0.0 {
                    zero = Some(mid);
                    break;
                }
                if fm * dir > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let r = zero.unwrap_or(0.5 * (lo + hi));
            if can_reverse(seg, p, r, dir) {
                return Some(r);
            }
            // Not a reversal of the motion: wait for x̄' to take the sign of the motion again.
            moving = false;
            a = b;
            fa = fb;
            continue;
        }
        if fb * dir > 0.0 {
            a = b;
            fa = fb;
        }
    }
    None
}

/// The last zero of a fitted segment's `x̄'` where it passes from the sign `d` of the motion to
/// the other sign, scanning back from the segment's end (400 steps, then bisection); `None`
/// if `x̄'` never has sign `d` after [`SNAP_MIN`].
fn last_sign_change(seg: &FittedSegment, d: f64) -> Option<f64> {
    let len = seg.t1 - seg.t0;
    let dx = |s: f64| seg.velocity(s);
    let n = 400;
    let mut b = len;
    for i in (0..n).rev() {
        let a = (len * i as f64 / n as f64).max(SNAP_MIN);
        if dx(a) * d > 0.0 {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                if dx(mid) * d > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Some(0.5 * (lo + hi));
        }
        if a <= SNAP_MIN {
            break;
        }
        b = a;
    }
    None
}

/// Progress of [`refine_observed`], reported after every accepted piece.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineProgress {
    /// Start of the interval.
    pub t0: f64,
    /// End of the interval.
    pub t1: f64,
    /// Time reached.
    pub t: f64,
    /// Pieces accepted so far (ansatz and stuck).
    pub pieces: usize,
    /// Multistart fits run so far.
    pub fits: usize,
}

/// What [`refine_observed`] returns: the solution as far as it got and, if it stopped early,
/// why. On success `error` is `None` and `solution` covers `[t0, t1]`.
#[derive(Debug, Clone)]
pub struct RefineOutcome {
    /// Every piece accepted, from `t0` to where the driver stopped; `None` if it stopped before
    /// accepting one.
    pub solution: Option<PiecewiseSolution>,
    /// Why it stopped before `t1` (`None` on success).
    pub error: Option<OptimError>,
}

impl RefineOutcome {
    /// The solution on success, else the error (dropping the partial solution).
    ///
    /// # Errors
    /// The error that stopped the driver.
    pub fn into_result(self) -> Result<PiecewiseSolution, OptimError> {
        match (self.error, self.solution) {
            (None, Some(s)) => Ok(s),
            (Some(e), _) => Err(e),
            (None, None) => Err(OptimError::NoPiece),
        }
    }
}

/// Refined mode from `case`'s initial conditions at `t0` (memory 0); see [`refine_observed`].
///
/// # Errors
/// As [`refine_observed`].
pub fn refine(
    case: &Case,
    t0: f64,
    t1: f64,
    ansatz: Arc<dyn Ansatz>,
    settings: &RefineSettings,
) -> Result<PiecewiseSolution, OptimError> {
    refine_from(
        case.params(),
        t0,
        State::new(case.a(), case.v0(), 0.0),
        t1,
        ansatz,
        settings,
    )
}

/// Refined mode from the state `(x, x', y)` at `t0`; see [`refine_observed`].
///
/// # Errors
/// As [`refine_observed`].
pub fn refine_from<L: DamperLaw + Clone>(
    params: &L,
    t0: f64,
    state: State,
    t1: f64,
    ansatz: Arc<dyn Ansatz>,
    settings: &RefineSettings,
) -> Result<PiecewiseSolution, OptimError> {
    refine_observed(params, t0, state, t1, ansatz, settings, &mut |_| {
        ControlFlow::Continue(())
    })
    .into_result()
}

/// Refined mode: automatic segmentation of `[t0, t1]` for one ansatz, through stick and slip,
/// from the state `(x, x', y)` at `t0`, reporting progress to `observer` after every accepted
/// piece (return `ControlFlow::Break(())` to stop: the outcome then carries
/// [`OptimError::Cancelled`]).
///
/// Segments are built left to right. A trial segment of length
/// `L = min(max_length, max(growth × previous length, max_length/4), t1 − t)` is fitted
/// (multistart, warm start from the previous segment). With `snap_to_reversals`, if the
/// approximation's velocity reverses inside — or within [`SNAP_EXTRAPOLATION`] of the
/// length past the end, the closed form extrapolated — the segment's end is moved to that
/// reversal and the segment refitted (up to `snap_passes` times), so that breakpoints sit at
/// velocity reversals, where the true `x''` jumps by `2β` and a smooth ansatz cannot follow.
/// Then, while `J/L > tol_per_length` (or the fit could not produce a finite `J`) and
/// `L/2 ≥ min_length`, the segment is halved and refitted. `J` is always the least-squares
/// functional, whatever the criterion. An accepted segment whose own velocity reverses within
/// its extrapolated horizon is ended exactly there (if `J/L` still meets the tolerance), and
/// the motion is then at rest: the stick test on the approximation's state decides between a
/// stuck piece and slipping on (module docs, "Stick and slip").
///
/// # Errors
/// In the outcome's `error`, with the solution up to there in `solution`:
/// [`OptimError::ToleranceNotMet`] naming the interval and the `J/L` reached when a segment at
/// `min_length` still misses the tolerance; [`OptimError::BudgetExhausted`] when `max_segments`
/// or `max_fits` runs out; [`OptimError::Cancelled`]; fit errors. Immediately, with no
/// solution: [`OptimError::UnorderedBreakpoints`] / [`OptimError::ZeroLengthSegment`] for
/// `t1 ≤ t0`; [`OptimError::InvalidSetting`] for non-positive lengths or tolerance;
/// [`OptimError::ZeroCount`] for a zero budget; [`OptimError::NotFinite`] for the state.
pub fn refine_observed<L: DamperLaw + Clone>(
    params: &L,
    t0: f64,
    state: State,
    t1: f64,
    ansatz: Arc<dyn Ansatz>,
    settings: &RefineSettings,
    observer: &mut dyn FnMut(&RefineProgress) -> ControlFlow<()>,
) -> RefineOutcome {
    let fail = |e: OptimError| RefineOutcome {
        solution: None,
        error: Some(e),
    };
    if let Err(e) = check_refine(settings, t0, t1, &state) {
        return fail(e);
    }
    let mut asm = Assembly::new(params.clone());
    let error = refine_into(&mut asm, t0, state, t1, &ansatz, settings, observer).err();
    RefineOutcome {
        solution: asm.finish(),
        error,
    }
}

fn check_refine(
    settings: &RefineSettings,
    t0: f64,
    t1: f64,
    state: &State,
) -> Result<(), OptimError> {
    settings.fit.validate()?;
    validate_breakpoints(&[t0, t1])?;
    check_state(state)?;
    for (field, v) in [
        ("tol_per_length", settings.tol_per_length),
        ("max_length", settings.max_length),
        ("growth", settings.growth),
        ("min_length", settings.min_length),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(OptimError::InvalidSetting {
                field,
                value: v,
                reason: "must be finite and > 0",
            });
        }
    }
    if !(settings.warm_accept.is_finite() && settings.warm_accept >= 0.0) {
        return Err(OptimError::InvalidSetting {
            field: "warm_accept",
            value: settings.warm_accept,
            reason: "must be finite and >= 0",
        });
    }
    for (field, v) in [
        ("max_segments", settings.max_segments),
        ("max_fits", settings.max_fits),
    ] {
        if v == 0 {
            return Err(OptimError::ZeroCount { field });
        }
    }
    Ok(())
}

fn refine_into<L: DamperLaw + Clone>(
    asm: &mut Assembly<L>,
    t0: f64,
    state: State,
    t1: f64,
    ansatz: &Arc<dyn Ansatz>,
    settings: &RefineSettings,
    observer: &mut dyn FnMut(&RefineProgress) -> ControlFlow<()>,
) -> Result<(), OptimError> {
    let p = asm.params.clone();
    let mut st = state;
    let mut t = t0;
    let end_tol = 1e-12 * t1.abs().max(1.0);
    let mut dir = sgn(st.v);
    let mut report = |asm: &Assembly<L>, t: f64| -> Result<(), OptimError> {
        let progress = RefineProgress {
            t0,
            t1,
            t,
            pieces: asm.slots.len(),
            fits: asm.fits,
        };
        match observer(&progress) {
            ControlFlow::Continue(()) => Ok(()),
            ControlFlow::Break(()) => Err(OptimError::Cancelled { t_reached: t }),
        }
    };
    if st.v == 0.0 {
        match asm.at_rest(&mut t, &mut st, t1, 0.0) {
            Some(d) => dir = d,
            None => return report(asm, t),
        }
        if t > t0 {
            report(asm, t)?;
        }
    }
    let mut prev_len: Option<f64> = None;
    while t1 - t > end_tol {
        if asm.slots.len() >= settings.max_segments {
            return Err(OptimError::BudgetExhausted {
                field: "max_segments",
                limit: settings.max_segments,
                t_reached: t,
                t1,
            });
        }
        let mut warm: Vec<Vec<f64>> = Vec::new();
        if let Some(prev) = asm.segments.last() {
            warm.push(prev.params.clone());
        }
        let mut l = settings.max_length.min(t1 - t);
        if let Some(prev) = prev_len {
            l = l.min((settings.growth * prev).max(0.25 * settings.max_length));
        }
        // Do not leave a sliver shorter than min_length at the end.
        if t1 - (t + l) < settings.min_length {
            l = t1 - t;
        }
        let mut stats = FitStats::default();
        let start = InitialState { x0: st.x, v0: st.v };
        let y0 = st.y;
        let max_fits = settings.max_fits;
        let fit = |l: f64, extra: &[Vec<f64>], fits: &mut usize| {
            if *fits >= max_fits {
                return Err(OptimError::BudgetExhausted {
                    field: "max_fits",
                    limit: max_fits,
                    t_reached: t,
                    t1,
                });
            }
            *fits += 1;
            let te = if (t + l - t1).abs() <= end_tol {
                t1
            } else {
                t + l
            };
            let lazy;
            let fs = if settings.warm_accept > 0.0 {
                lazy = FitSettings {
                    good_enough: Some(settings.warm_accept * settings.tol_per_length * (te - t)),
                    ..settings.fit.clone()
                };
                &lazy
            } else {
                &settings.fit
            };
            fit_segment(&p, t, te, start, y0, ansatz, &[], extra, None, dir, fs)
        };
        // A refit starts from the fit it replaces, then the warm starts.
        let refit_starts = |seg: &FittedSegment| {
            let mut extra = vec![seg.params.clone()];
            extra.extend(warm.iter().cloned());
            extra
        };
        let mut seg = fit(l, &warm, &mut asm.fits)?;
        stats += seg.stats;
        loop {
            if settings.snap_to_reversals {
                for _ in 0..settings.snap_passes {
                    let horizon = ((1.0 + SNAP_EXTRAPOLATION) * l).min(t1 - t);
                    match first_reversal(&seg, &p, horizon, dir, SNAP_MIN) {
                        Some(s) => {
                            l = s;
                            seg = fit(l, &refit_starts(&seg), &mut asm.fits)?;
                            stats += seg.stats;
                        }
                        None => break,
                    }
                }
            }
            // Split while J/L is above tolerance, or while the fit produced no finite J.
            let reduced = seg.termination != Termination::NonFinite && seg.cost.is_finite();
            let ok = reduced && seg.cost / l <= settings.tol_per_length;
            if ok {
                break;
            }
            if 0.5 * l < settings.min_length {
                return Err(OptimError::ToleranceNotMet {
                    t_a: seg.t0,
                    t_b: seg.t1,
                    cost_per_length: seg.cost / l,
                    tol: settings.tol_per_length,
                });
            }
            l *= 0.5;
            seg = fit(l, &refit_starts(&seg), &mut asm.fits)?;
            stats += seg.stats;
        }
        // End exactly at the approximation's own reversal, if it reaches one: the motion is
        // then at rest there and the stick test decides what follows.
        let mut at_rest = false;
        if settings.snap_to_reversals {
            // Refit up to the reversal the accepted fit is heading for, while that keeps J/L
            // within the tolerance; then end exactly at the final fit's own reversal.
            for _ in 0..settings.snap_passes {
                let horizon = (REST_EXTRAPOLATION * l)
                    .min(settings.max_length)
                    .min(t1 - t);
                let Some(r) = first_reversal(&seg, &p, horizon, dir, SNAP_MIN) else {
                    break;
                };
                if (r - l).abs() <= 1e-6 * l {
                    break;
                }
                let cand = fit(r, &refit_starts(&seg), &mut asm.fits)?;
                stats += cand.stats;
                if !(cand.cost.is_finite() && cand.cost / r <= settings.tol_per_length) {
                    break;
                }
                seg = cand;
                l = r;
            }
            let horizon = ((1.0 + SNAP_EXTRAPOLATION) * l).min(t1 - t);
            if let Some(r) = reversal_in(&seg, &p, horizon, dir, SNAP_MIN) {
                if r == l {
                    at_rest = true;
                } else {
                    let exact = with_length(&seg, &p, r, None, &settings.fit)?;
                    if exact.cost.is_finite() && exact.cost / r <= settings.tol_per_length {
                        seg = exact;
                        at_rest = true;
                    }
                }
            }
        }
        // An accepted fit that ends moving against the motion passed through x̄' = 0 where
        // the net force pushes on (no reversal, see `can_reverse`): within its tolerance it
        // touched rest there. End it at that touch, so that the next piece starts from rest
        // and the stick test decides (it slides on the same way, with no event), instead of
        // from a wrong-way velocity that no fit can follow.
        if !at_rest && dir != 0.0 && end_state(&seg)?.v * dir < 0.0 {
            if let Some(r) = last_sign_change(&seg, dir) {
                let cut = with_length(&seg, &p, r, None, &settings.fit)?;
                if cut.cost.is_finite() && cut.cost / r <= settings.tol_per_length {
                    seg = cut;
                    at_rest = true;
                }
            }
        }
        seg.stats = stats;
        st = end_state(&seg)?;
        t = seg.t1;
        prev_len = Some(seg.t1 - seg.t0);
        asm.push_segment(seg);
        if at_rest || st.v == 0.0 {
            match asm.at_rest(&mut t, &mut st, t1, dir) {
                Some(d) => dir = d,
                None => return report(asm, t),
            }
        } else {
            dir = sgn(st.v);
        }
        report(asm, t)?;
    }
    Ok(())
}
