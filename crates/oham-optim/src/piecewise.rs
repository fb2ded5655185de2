//! The segment driver: fits segments in order and assembles a [`PiecewiseSolution`].
//!
//! Segment `k` covers `[t_k, t_{k+1}]` and is fitted in local time `s = t − t_k`. It starts
//! from the state of the **previous segment's approximation** at its end —
//! `x_k = x̄_{k−1}(L_{k−1})`, `v_k = x̄'_{k−1}(L_{k−1})`, `y_k = y_{k−1}(L_{k−1})` — never from a
//! numerical solution. The ansatz satisfies `x̄(0) = x_k`, `x̄'(0) = v_k` exactly, so `x` and
//! `x'` are continuous at every breakpoint by construction, and the memory is carried as
//! `y(s) = y_k e^{−μ s} + m(s)`.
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
use crate::lm::{FitStats, LmSettings, Termination};
use crate::multistart::{Multistart, multistart};
use crate::quadrature::Quadrature;
use oham_ansatz::{Ansatz, ParamKind, Start};
use oham_model::{Candidate, Case, Jet, Params};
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
    /// Local solver settings (default: [`LmSettings::default`]).
    pub lm: LmSettings,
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
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            quadrature: Quadrature::default(),
            sgn: SgnRule::Exact,
            criterion: Criterion::LeastSquares,
            lm: LmSettings::default(),
            multistart: Multistart::default(),
            rate_guess: 0.3,
            seed_from_least_squares: false,
        }
    }
}

impl FitSettings {
    /// Check every field.
    ///
    /// # Errors
    /// As [`LmSettings::validate`], [`Multistart::validate`]; [`OptimError::InvalidSetting`]
    /// for `rate_guess` not finite and positive.
    pub fn validate(&self) -> Result<(), OptimError> {
        self.lm.validate()?;
        self.multistart.validate()?;
        if !(self.rate_guess.is_finite() && self.rate_guess > 0.0) {
            return Err(OptimError::InvalidSetting {
                field: "rate_guess",
                value: self.rate_guess,
                reason: "must be finite and > 0",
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
    start: Start,
    y0: f64,
    params: Vec<f64>,
    names: Vec<String>,
    cost: f64,
    criterion_cost: f64,
    termination: Termination,
    best_start: usize,
    stats: FitStats,
    ansatz: Arc<dyn Ansatz>,
    mu: f64,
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
    pub fn start(&self) -> Start {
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
    fn jet_abs(&self, t: f64) -> Result<Jet, OptimError> {
        let s = t - self.t0;
        let mut j = self.ansatz.eval(&self.start, &self.params, s)?;
        j.memory += self.y0 * (-self.mu * s).exp();
        Ok(j)
    }
}

/// A piecewise closed-form approximation on `[t_0, t_n]`.
#[derive(Clone, Debug)]
pub struct PiecewiseSolution {
    segments: Vec<FittedSegment>,
    fits: usize,
}

impl PiecewiseSolution {
    /// The segments, in time order.
    pub fn segments(&self) -> &[FittedSegment] {
        &self.segments
    }
    /// `[t_0, t_n]`.
    pub fn interval(&self) -> (f64, f64) {
        (
            self.segments[0].t0,
            self.segments[self.segments.len() - 1].t1,
        )
    }
    /// Breakpoints `t_0 < t_1 < … < t_n`.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut b: Vec<f64> = self.segments.iter().map(|s| s.t0).collect();
        b.push(self.interval().1);
        b
    }
    /// `Σ_k J_k = ∫ R²` over the whole interval.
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
            .segments
            .partition_point(|s| s.t0 <= t)
            .saturating_sub(1);
        self.segments[k].jet_abs(t)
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

/// Base point of the generated starts (see the module docs).
pub(crate) fn base_point(kinds: &[ParamKind], p: &Params, start: &Start, rate: f64) -> Vec<f64> {
    let (x, v, al) = (start.x0, start.v0, p.alpha());
    let e = 0.5 * v * v + 0.5 * x * x + 0.25 * al * x.powi(4);
    // a² solves (α/4) A² + A/2 − e = 0 for A = a².
    let a2 = if al > 0.0 {
        (-0.5 + (0.25 + al * e).sqrt()) / (0.5 * al)
    } else {
        2.0 * e
    };
    let w2 = 1.0 + 0.75 * al * a2;
    let omega = if w2.is_finite() && w2 > 0.0 {
        w2.sqrt()
    } else {
        1.0
    };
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
pub(crate) fn fit_segment(
    params: &Params,
    t0: f64,
    t1: f64,
    start: Start,
    y0: f64,
    ansatz: &Arc<dyn Ansatz>,
    extra: &[Vec<f64>],
    warm: &[Vec<f64>],
    fourier_omega: Option<f64>,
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
            &ls_settings,
        )?;
        ls_stats = ls.stats;
        seeded.insert(0, ls.params);
    }
    let warm = &seeded[..];
    let setup = SegmentSetup {
        params: *params,
        start,
        y0,
        length: t1 - t0,
        quadrature: settings.quadrature.clone(),
        sgn: settings.sgn,
        criterion: settings.criterion,
        fourier_omega,
    };
    let problem = SegmentProblem::new(setup, ansatz.as_ref())?;
    let kinds = problem.kinds().to_vec();
    let base = base_point(&kinds, params, &start, settings.rate_guess);
    let scale = start.x0.abs().max(start.v0.abs()).max(1e-3);
    let mut starts: Vec<Vec<f64>> = extra.to_vec();
    for w in warm {
        let mut w = w.clone();
        for (v, &hi) in w.iter_mut().zip(problem.upper()) {
            if *v >= 0.9 * hi {
                *v = 0.9 * hi;
            }
        }
        starts.push(w);
    }
    starts.extend(
        settings
            .multistart
            .starts_bounded(&kinds, &base, problem.upper(), scale),
    );
    let mf = multistart(&problem, &starts, &settings.lm).map_err(|e| match e {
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
        termination: mf.best.termination,
        best_start: mf.best_index,
        stats: {
            let mut st = mf.stats;
            st += ls_stats;
            st
        },
        ansatz: Arc::clone(ansatz),
        mu: params.mu(),
    })
}

/// The state `(Start, y)` of a fitted segment at its end.
fn end_state(seg: &FittedSegment) -> Result<(Start, f64), OptimError> {
    let j = seg.jet_abs(seg.t1)?;
    for (field, value) in [
        ("x at segment end", j.x),
        ("x' at segment end", j.dx),
        ("y at segment end", j.memory),
    ] {
        if !value.is_finite() {
            return Err(OptimError::NotFinite { field, value });
        }
    }
    Ok((Start { x0: j.x, v0: j.dx }, j.memory))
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

/// Fit a plan of segments in order, from `case`'s initial conditions at `t0` (memory 0).
///
/// # Errors
/// Breakpoint errors as [`validate_breakpoints`] (the breakpoints are `t0` and every
/// `t_end`); settings errors; start errors; [`OptimError::NoFiniteStart`].
pub fn fit_plan(
    case: &Case,
    t0: f64,
    plan: &[SegmentPlan],
    settings: &FitSettings,
) -> Result<PiecewiseSolution, OptimError> {
    settings.validate()?;
    let mut bps = vec![t0];
    bps.extend(plan.iter().map(|p| p.t_end));
    validate_breakpoints(&bps)?;
    let mut start = Start {
        x0: case.a(),
        v0: case.v0(),
    };
    let mut y0 = 0.0;
    let mut segments: Vec<FittedSegment> = Vec::with_capacity(plan.len());
    for (k, item) in plan.iter().enumerate() {
        let mut warm = Vec::new();
        if let Some(prev) = segments.last() {
            if same_kinds(prev.ansatz.as_ref(), item.ansatz.as_ref()) {
                warm.push(prev.params.clone());
            }
        }
        let seg = fit_segment(
            case.params(),
            bps[k],
            bps[k + 1],
            start,
            y0,
            &item.ansatz,
            &item.extra_starts,
            &warm,
            item.fourier_omega,
            settings,
        )?;
        (start, y0) = end_state(&seg)?;
        segments.push(seg);
    }
    let fits = segments.len();
    Ok(PiecewiseSolution { segments, fits })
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
    /// Accept a segment when `J / L ≤ tol_per_length` (default: 1e-5).
    pub tol_per_length: f64,
    /// Longest segment tried (default: 2.0).
    pub max_length: f64,
    /// A trial segment is at most `growth ×` the previous accepted segment's length, but never
    /// shorter than `max_length / 4` (default: 1.5).
    pub growth: f64,
    /// Segments are not split below this length (default: 1e-4).
    pub min_length: f64,
    /// Give up after this many segments (default: 400).
    pub max_segments: usize,
    /// End segments at velocity reversals of the approximation (default: true).
    pub snap_to_reversals: bool,
    /// Refits per segment while snapping to a reversal (default: 3).
    pub snap_passes: usize,
}

impl Default for RefineSettings {
    fn default() -> Self {
        let mut fit = FitSettings::default();
        fit.multistart.count = 4;
        fit.lm.max_iters = 60;
        fit.quadrature = Quadrature::new(8, 8).unwrap_or_else(|_| unreachable!("8 x 8 is valid"));
        Self {
            fit,
            tol_per_length: 1e-5,
            max_length: 2.0,
            growth: 1.5,
            min_length: 1e-4,
            max_segments: 400,
            snap_to_reversals: true,
            snap_passes: 3,
        }
    }
}

/// Smallest reversal time (local) the refined driver snaps to: below it a sign change of `x̄'`
/// is rounding noise of a segment that starts at a reversal.
pub const SNAP_MIN: f64 = 1e-6;

/// How far past its end a fitted segment is extrapolated to look for the reversal it is about
/// to reach (fraction of its length).
pub const SNAP_EXTRAPOLATION: f64 = 0.1;

/// First zero of `x̄'` of a fitted segment in `(SNAP_MIN, horizon)` (`horizon` may exceed the
/// segment's length: the closed form is extrapolated), by a scan of 400 steps and bisection;
/// `None` if `x̄'` keeps its sign or the zero is the segment's end itself.
fn first_reversal(seg: &FittedSegment, horizon: f64) -> Option<f64> {
    let len = seg.t1 - seg.t0;
    let l = horizon;
    let dx = |s: f64| {
        seg.ansatz
            .eval(&seg.start, &seg.params, s)
            .map(|j| j.dx)
            .unwrap_or(f64::NAN)
    };
    let n = 400;
    let mut a = SNAP_MIN;
    let mut fa = dx(a);
    for i in 1..=n {
        let b = (l * i as f64 / n as f64).max(SNAP_MIN);
        if b <= a {
            continue;
        }
        let fb = dx(b);
        if fa != 0.0 && fb != 0.0 && fa.signum() != fb.signum() {
            let (mut lo, mut hi, flo) = (a, b, fa);
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                let fm = dx(mid);
                if fm == 0.0 {
                    return Some(mid);
                }
                if fm.signum() == flo.signum() {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let s = 0.5 * (lo + hi);
            return ((s - len).abs() > 1e-9 * len).then_some(s);
        }
        a = b;
        fa = fb;
    }
    None
}

/// Refined mode: automatic segmentation of `[t0, t1]` for one ansatz.
///
/// Segments are built left to right. A trial segment of length
/// `L = min(max_length, max(growth × previous length, max_length/4), t1 − t)` is fitted
/// (multistart, warm start from the previous segment). With `snap_to_reversals`, if the
/// approximation's velocity changes sign inside — or within [`SNAP_EXTRAPOLATION`] of the
/// length past the end, the closed form extrapolated — the segment's end is moved to that
/// reversal and the segment refitted (up to `snap_passes` times), so that breakpoints sit at
/// velocity reversals, where the true `x''` jumps by `2β` and a smooth ansatz cannot follow.
/// Then, while `J/L > tol_per_length` (or the fit could not produce a finite `J`) and
/// `L/2 ≥ min_length`, the segment is halved and refitted. `J` is always the least-squares
/// functional, whatever the criterion: with [`Criterion::Collocation`] or
/// [`Criterion::Galerkin`] the tolerance judges their solutions by `∫R²` too. The accepted
/// segment's end state starts the next one.
///
/// A segment that cannot be halved further (`L/2 < min_length`) is kept with the best fit
/// found even if its `J/L` is still above the tolerance: no error is raised, so a caller that
/// needs the tolerance met everywhere checks `J/L` of each [`FittedSegment`] itself.
///
/// # Errors
/// [`OptimError::UnorderedBreakpoints`] / [`OptimError::ZeroLengthSegment`] for `t1 ≤ t0`;
/// [`OptimError::InvalidSetting`] for non-positive lengths or tolerance;
/// [`OptimError::TooLarge`] naming `max_segments` if more segments would be needed; fit errors.
pub fn refine(
    case: &Case,
    t0: f64,
    t1: f64,
    ansatz: Arc<dyn Ansatz>,
    settings: &RefineSettings,
) -> Result<PiecewiseSolution, OptimError> {
    settings.fit.validate()?;
    validate_breakpoints(&[t0, t1])?;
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
    if settings.max_segments == 0 {
        return Err(OptimError::ZeroCount {
            field: "max_segments",
        });
    }
    let p = case.params();
    let mut start = Start {
        x0: case.a(),
        v0: case.v0(),
    };
    let mut y0 = 0.0;
    let mut t = t0;
    let mut segments: Vec<FittedSegment> = Vec::new();
    let mut fits = 0usize;
    let end_tol = 1e-12 * t1.abs().max(1.0);
    while t1 - t > end_tol {
        if segments.len() >= settings.max_segments {
            return Err(OptimError::TooLarge {
                field: "max_segments",
                value: segments.len() + 1,
                max: settings.max_segments,
            });
        }
        let mut warm: Vec<Vec<f64>> = Vec::new();
        if let Some(prev) = segments.last() {
            warm.push(prev.params.clone());
        }
        let mut l = settings.max_length.min(t1 - t);
        if let Some(prev) = segments.last() {
            l = l.min((settings.growth * (prev.t1 - prev.t0)).max(0.25 * settings.max_length));
        }
        // Do not leave a sliver shorter than min_length at the end.
        if t1 - (t + l) < settings.min_length {
            l = t1 - t;
        }
        let mut stats = FitStats::default();
        let fit = |l: f64, extra: &[Vec<f64>], fits: &mut usize| {
            *fits += 1;
            let te = if (t + l - t1).abs() <= end_tol {
                t1
            } else {
                t + l
            };
            fit_segment(
                p,
                t,
                te,
                start,
                y0,
                &ansatz,
                &[],
                extra,
                None,
                &settings.fit,
            )
        };
        let mut seg = fit(l, &warm, &mut fits)?;
        stats += seg.stats;
        loop {
            if settings.snap_to_reversals {
                for _ in 0..settings.snap_passes {
                    let horizon = ((1.0 + SNAP_EXTRAPOLATION) * l).min(t1 - t);
                    match first_reversal(&seg, horizon) {
                        Some(s) => {
                            l = s;
                            let mut extra = vec![seg.params.clone()];
                            extra.extend(warm.iter().cloned());
                            seg = fit(l, &extra, &mut fits)?;
                            stats += seg.stats;
                        }
                        None => break,
                    }
                }
            }
            // Split while J/L is above tolerance, or while the fit produced no finite J.
            let reduced = seg.termination != Termination::NonFinite && seg.cost.is_finite();
            let ok = reduced && seg.cost / l <= settings.tol_per_length;
            if ok || 0.5 * l < settings.min_length {
                break;
            }
            l *= 0.5;
            let mut extra = vec![seg.params.clone()];
            extra.extend(warm.iter().cloned());
            seg = fit(l, &extra, &mut fits)?;
            stats += seg.stats;
        }
        seg.stats = stats;
        (start, y0) = end_state(&seg)?;
        t = seg.t1;
        segments.push(seg);
    }
    Ok(PiecewiseSolution { segments, fits })
}
