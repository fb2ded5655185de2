//! The plan driver: segments in order between given breakpoints, through stick and slip.

use super::scan::SNAP_MIN;
use super::segment::{SegmentFit, same_kinds, with_length};
use super::settings::FitSettings;
use super::solution::{Assembly, PiecewiseSolution, check_state, end_state};
use crate::error::OptimError;
use oham_ansatz::{Ansatz, InitialState};
use oham_model::system::mode_at_rest_forced;
use oham_model::{Case, DamperLaw, Mode, State, sgn};
use std::sync::Arc;

/// One segment of a plan: where it ends, its ansatz, and extra starts for its multistart.
#[derive(Clone)]
pub struct SegmentPlan {
    /// End of the segment (absolute time).
    pub t_end: f64,
    /// The ansatz used on it.
    pub ansatz: Arc<dyn Ansatz>,
    /// Extra starts, tried before the generated ones (ansatz parameters).
    pub extra_starts: Vec<Vec<f64>>,
    /// Phase frequency for [`SgnRule::Fourier`](crate::SgnRule::Fourier) when the ansatz has no `Frequency` parameter.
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
    let forcing = &settings.forcing;
    let mut asm = Assembly::new(params.clone(), forcing.clone());
    let mut st = state;
    let mut t = t0;
    let mut dir = sgn(st.v);
    let t_last = bps[bps.len() - 1];
    if st.v == 0.0 {
        match asm.at_rest(&mut t, &mut st, t_last, 0.0)? {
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
            let seg = SegmentFit {
                law: params,
                t0: t,
                t1: b,
                start,
                y0: st.y,
                ansatz: &item.ansatz,
                extra,
                warm: &warm,
                fourier_omega: item.fourier_omega,
                direction: dir,
            }
            .run(settings)?;
            // A stick inside the planned segment: cut there.
            let len = b - t;
            let cut = seg
                .first_reversal((params, forcing), len, dir, SNAP_MIN)
                .and_then(|r| {
                    let j = seg.jet_abs(t + r).ok()?;
                    let mode = mode_at_rest_forced(params, forcing, t + r, j.x, j.memory);
                    (mode == Mode::Stick).then_some(r)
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
                match asm.at_rest(&mut t, &mut st, t_last, 0.0)? {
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
