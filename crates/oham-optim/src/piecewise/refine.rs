//! The refined driver: automatic segmentation, breakpoints at the approximation's reversals.

use super::plan::validate_breakpoints;
use super::scan::SNAP_MIN;
use super::segment::{SegmentFit, with_length};
use super::settings::RefineSettings;
use super::solution::{Assembly, FittedSegment, PiecewiseSolution, check_state, end_state};
use crate::error::OptimError;
use crate::local::{FitStats, Termination};
use oham_ansatz::{Ansatz, InitialState};
use oham_model::system::{Period, mode_at_rest_forced, period};
use oham_model::{Case, DamperLaw, Forcing, Mode, State, sgn};
use std::ops::ControlFlow;
use std::sync::Arc;

/// How far past its end a fitted segment is extrapolated to look for the reversal it is about
/// to reach (fraction of its length).
pub const SNAP_EXTRAPOLATION: f64 = 0.1;

/// How far an accepted segment's closed form is extrapolated (as a multiple of its length) to
/// find the reversal it is heading for; the segment is extended (or cut) to end exactly there
/// when `J/L` over the new length still meets the tolerance. Without it a segment that halves
/// short of a reversal leaves an ever shorter remainder before it (Zeno's approach to the
/// stop of a Coulomb oscillator).
pub const REST_EXTRAPOLATION: f64 = 2.0;

/// A periodic solution's period must be known to this relative error (its error estimate,
/// [`Period::error_estimate`]): over `n` periods the phase then drifts by `n · 1e-12 · T`,
/// an error of at most `|v|_max · n · 1e-12 · T` in `x`.
pub const PERIOD_REL_ERROR: f64 = 1e-12;

/// Most periods a periodic solution repeats ([`RefineSettings::periodic`]); a longer interval
/// is refined segment by segment.
pub const MAX_PERIODS: f64 = 1e5;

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
/// **Forcing.** Under [`FitSettings::forcing`](crate::FitSettings::forcing) (in
/// `settings.fit`) segments fit the forced eq. (29) + F and stuck pieces end at the
/// break-away time of [`oham_model::system::break_away`] ([`PiecewiseSolution`], "Under
/// forcing"); the periodic shortcut below is off.
///
/// **Periodic motion.** With [`RefineSettings::periodic`], without forcing, for a conservative law
/// ([`DamperLaw::is_conservative`]: eq. (29) with `c = β = 0`, no viscous term — the free
/// Duffing oscillator) whose motion from `state` is bounded, the period `T` comes from
/// [`oham_model::system::period`] (the cubic spring's closed form `4K(m)/√(1 + αa²)`, or the
/// quadrature for any spring) and only `[t0, t0 + T]` is refined as above; the solution is
/// then periodic on `[t0, t1]` ([`PiecewiseSolution::period`]). This applies when `T` is
/// known to [`PERIOD_REL_ERROR`] and `t1 − t0` spans more than one and at most
/// [`MAX_PERIODS`] periods; otherwise (unbounded motion, an equilibrium, a separatrix) the
/// whole interval is refined. The period is not fitted: over `n` periods an error `δT`
/// shifts the phase by `n δT`, so `T` must be far more accurate than a fit can make it.
/// The observer sees the one period's progress, then `t = t1`.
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
    let mut asm = Assembly::new(params.clone(), settings.fit.forcing.clone());
    // A forced motion is not the free conservative one: no free period.
    let per = if settings.periodic && settings.fit.forcing.is_zero() {
        periodic_period(params, &state, t1 - t0)
    } else {
        None
    };
    let end = per.map_or(t1, |p| t0 + p.period);
    let error = refine_into(&mut asm, t0, state, end, &ansatz, settings, observer).err();
    let mut solution = asm.finish();
    let mut error = error;
    if let (Some(p), None) = (per, &error) {
        solution = solution.map(|s| s.into_periodic(p, t1));
        if let Some(s) = &solution {
            let progress = RefineProgress {
                t0,
                t1,
                t: t1,
                pieces: s.pieces().len(),
                fits: s.fits(),
            };
            if observer(&progress).is_break() {
                error = Some(OptimError::Cancelled { t_reached: t1 });
            }
        }
    }
    RefineOutcome { solution, error }
}

/// The period of a conservative law's bounded motion from `state`, if the driver repeats it
/// over `span` ([`refine_observed`], "Periodic motion").
fn periodic_period<L: DamperLaw>(law: &L, state: &State, span: f64) -> Option<Period> {
    if !law.is_conservative() {
        return None;
    }
    let p = period(law, state.x, state.v).ok()?;
    let usable = p.error_estimate <= PERIOD_REL_ERROR * p.period
        && p.period < span
        && span <= MAX_PERIODS * p.period;
    usable.then_some(p)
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
    if !(settings.target_margin.is_finite() && (0.0..=1.0).contains(&settings.target_margin)) {
        return Err(OptimError::InvalidSetting {
            field: "target_margin",
            value: settings.target_margin,
            reason: "must be in [0, 1]",
        });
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

/// Would ending `seg` at its local time `r` leave only a sliver `< min_length` before `t1`
/// that the motion slides on into (no stick: the approximation's state there slips)? Then
/// the segment runs to `t1` instead (the rule that keeps trial segments from leaving such
/// slivers): a sliver's fit is all rounding, with coefficients of order `1/length`.
fn slides_into_sliver<L: DamperLaw>(
    (p, forcing): (&L, &Forcing),
    seg: &FittedSegment,
    r: f64,
    t1: f64,
    min_length: f64,
) -> bool {
    let rest = t1 - (seg.t0 + r);
    let at = seg.t0 + r;
    rest > 0.0
        && rest < min_length
        && seg
            .jet_abs(at)
            .is_ok_and(|j| mode_at_rest_forced(p, forcing, at, j.x, j.memory) != Mode::Stick)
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
    let forcing = settings.fit.forcing.clone();
    let law = (&p, &forcing);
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
        match asm.at_rest(&mut t, &mut st, t1, 0.0)? {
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
            let own;
            let target = settings.target_cost(te - t);
            let fs = if settings.warm_accept > 0.0 || target > 0.0 {
                let mut fs = settings.fit.clone();
                if settings.warm_accept > 0.0 {
                    fs.good_enough =
                        Some(settings.warm_accept * settings.tol_per_length * (te - t));
                }
                fs.local.target_cost = target;
                own = fs;
                &own
            } else {
                &settings.fit
            };
            SegmentFit {
                law: &p,
                t0: t,
                t1: te,
                start,
                y0,
                ansatz,
                extra: &[],
                warm: extra,
                fourier_omega: None,
                direction: dir,
            }
            .run(fs)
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
                    match seg
                        .first_reversal(law, horizon, dir, SNAP_MIN)
                        .filter(|&r| !slides_into_sliver(law, &seg, r, t1, settings.min_length))
                    {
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
                let Some(r) = seg
                    .first_reversal(law, horizon, dir, SNAP_MIN)
                    .filter(|&r| !slides_into_sliver(law, &seg, r, t1, settings.min_length))
                else {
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
            if let Some(r) = seg
                .reversal_in(law, horizon, dir, SNAP_MIN)
                .filter(|&r| !slides_into_sliver(law, &seg, r, t1, settings.min_length))
            {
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
            if let Some(r) = seg
                .last_sign_change(dir)
                .filter(|&r| !slides_into_sliver(law, &seg, r, t1, settings.min_length))
            {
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
            match asm.at_rest(&mut t, &mut st, t1, dir)? {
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
