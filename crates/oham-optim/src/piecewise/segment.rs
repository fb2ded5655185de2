//! Fitting one segment by multistart.

use super::scan::VelocityScan;
use super::settings::FitSettings;
use super::solution::FittedSegment;
use crate::error::OptimError;
use crate::functional::{Criterion, SegmentProblem, SegmentSetup};
use crate::local::FitStats;
use crate::multistart::multistart_screened;
use oham_ansatz::{Ansatz, InitialState, ParamKind};
use oham_model::DamperLaw;
use std::sync::Arc;

/// Base point of the generated starts (see the module docs): coefficients 0, every rate
/// `rate`, every frequency the undamped Duffing frequency at the start's energy amplitude.
/// With [`Multistart::starts_bounded`](crate::Multistart::starts_bounded) and the scale `max(|x_k|, |v_k|, 1e-3)` this gives the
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

/// One segment to fit by multistart: where, from which state, with which ansatz and starts.
pub(crate) struct SegmentFit<'a, L> {
    /// The damper law.
    pub(crate) law: &'a L,
    /// Start of the segment (absolute time).
    pub(crate) t0: f64,
    /// End of the segment (absolute time).
    pub(crate) t1: f64,
    /// The state `(x_k, v_k)` the ansatz starts from.
    pub(crate) start: InitialState,
    /// The memory carried in, `y_k`.
    pub(crate) y0: f64,
    /// The ansatz.
    pub(crate) ansatz: &'a Arc<dyn Ansatz>,
    /// The caller's starts, validated strictly, tried first.
    pub(crate) extra: &'a [Vec<f64>],
    /// The driver's own warm starts, rates and frequencies clamped to `0.9 ×` the resolution
    /// bound, tried next.
    pub(crate) warm: &'a [Vec<f64>],
    /// Phase frequency for [`crate::SgnRule::Fourier`] when the ansatz has no `Frequency`.
    pub(crate) fourier_omega: Option<f64>,
    /// For a start from rest, the direction `±1` the net force pushes it; 0 otherwise.
    pub(crate) direction: f64,
}

impl<L: DamperLaw + Clone> SegmentFit<'_, L> {
    /// Fit the segment by multistart: the `extra` starts first, then the `warm` ones, then the
    /// generated starts (from rest, only those that leave rest in `direction`, see the module
    /// docs of [`crate::piecewise`](super)).
    pub(crate) fn run(&self, settings: &FitSettings) -> Result<FittedSegment, OptimError> {
        let Self {
            law: params,
            t0,
            t1,
            start,
            y0,
            ansatz,
            extra,
            warm,
            fourier_omega,
            direction,
        } = *self;
        let mut seeded: Vec<Vec<f64>> = warm.to_vec();
        let mut ls_stats = FitStats::default();
        if settings.seed_from_least_squares && settings.criterion != Criterion::LeastSquares {
            let ls_settings = FitSettings {
                criterion: Criterion::LeastSquares,
                seed_from_least_squares: false,
                ..settings.clone()
            };
            let ls = self.run(&ls_settings)?;
            ls_stats = ls.stats;
            seeded.insert(0, ls.params);
        }
        let warm = &seeded[..];
        let setup = segment_setup(params, (t0, start, y0), t1 - t0, fourier_omega, settings);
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
            let keep = |p: &Vec<f64>| {
                VelocityScan::new(ansatz.as_ref(), &start, p)
                    .leaves_rest_towards(direction, t1 - t0)
            };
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
        let mf = multistart_screened(
            &problem,
            &starts,
            n_first,
            settings.good_enough,
            settings.screen.as_ref(),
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
            pruned: mf.pruned,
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
}

/// The fitting problem of one segment under `settings`.
/// `(t0, start, y0)`: the segment's absolute start time (where the forcing is evaluated
/// from), its initial state and the memory carried in.
fn segment_setup<L: Clone>(
    params: &L,
    (t0, start, y0): (f64, InitialState, f64),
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
        forcing: settings.forcing.clone(),
        t_start: t0,
    }
}

/// The same fitted parameters on `[t0, t0 + length]`: `J` and the criterion cost recomputed.
pub(crate) fn with_length<L: DamperLaw + Clone>(
    seg: &FittedSegment,
    params: &L,
    length: f64,
    fourier_omega: Option<f64>,
    settings: &FitSettings,
) -> Result<FittedSegment, OptimError> {
    let setup = segment_setup(
        params,
        (seg.t0, seg.start, seg.y0),
        length,
        fourier_omega,
        settings,
    );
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

pub(crate) fn same_kinds(a: &dyn Ansatz, b: &dyn Ansatz) -> bool {
    a.n_params() == b.n_params() && (0..a.n_params()).all(|i| a.param_kind(i) == b.param_kind(i))
}
