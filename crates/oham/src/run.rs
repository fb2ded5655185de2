//! What the commands compute, as serialisable results: the reference on a grid
//! ([`simulate`]) and the OHAM approximation compared with it ([`fit`]).

use crate::config::{AnsatzChoice, CaseValues, Config, FitMode};
use crate::error::Error;
use oham_ansatz::Ansatz;
use oham_model::{DamperLaw, Event, EventKind, State};
use oham_optim::{
    FitSettings, OptimError, Piece, PiecewiseSolution, RefineProgress, RefineSettings,
    fit_plan_from, refine_observed,
};
use oham_reference::{Dop853, Problem, Rk4, Score, Solution, uniform_grid};
use serde::Serialize;
use std::ops::ControlFlow;
use std::sync::Arc;

/// The reference method of `simulate`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Adaptive DOP853 with event location, `rtol = atol`.
    Dop853 {
        /// The tolerance.
        rtol: f64,
    },
    /// Switch-aware classical RK4 with fixed step `h`.
    Rk4 {
        /// The step.
        h: f64,
    },
}

/// Tolerance of the reference a fit is compared with.
pub const REFERENCE_TOL: f64 = 1e-12;

/// Tolerance of the reference a fit of a conservative law is compared with: its phase error
/// accumulates over the periods (at [`REFERENCE_TOL`] about `3·10⁻⁷` over the 350 periods of
/// `examples/duffing.toml`, ten times the periodic fit's own error), so it is solved tighter.
pub const CONSERVATIVE_REFERENCE_TOL: f64 = 1e-14;

/// An event as written out.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EventOut {
    /// Time.
    pub t: f64,
    /// `"reversal"`, `"stick"` or `"slip"`.
    pub kind: &'static str,
    /// Displacement there.
    pub x: f64,
}

fn event_out(e: &Event) -> EventOut {
    EventOut {
        t: e.t,
        kind: match e.kind {
            EventKind::Reversal => "reversal",
            EventKind::Stick => "stick",
            EventKind::Slip => "slip",
        },
        x: e.state.x,
    }
}

/// Events after the start (a start at rest inside the yield band is not an event).
fn events_after(events: &[Event], t0: f64) -> Vec<EventOut> {
    events.iter().filter(|e| e.t > t0).map(event_out).collect()
}

/// Work of the reference solver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SimStats {
    /// Method name.
    pub method: &'static str,
    /// `rtol = atol` (DOP853) or the step (RK4).
    pub tolerance_or_step: f64,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
}

/// The reference solution sampled on a grid (`oham simulate`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Simulation {
    /// Sample times: `0, dt, 2dt, …` and `t_end`.
    pub t: Vec<f64>,
    /// Displacement.
    pub x: Vec<f64>,
    /// Velocity.
    pub v: Vec<f64>,
    /// Memory `y` of eq. (29).
    pub y: Vec<f64>,
    /// Events after the start.
    pub events: Vec<EventOut>,
    /// Solver work.
    pub stats: SimStats,
}

impl Simulation {
    /// The samples as CSV with header `t,x,v,y`.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("t,x,v,y\n");
        for i in 0..self.t.len() {
            s += &format!(
                "{:?},{:?},{:?},{:?}\n",
                self.t[i], self.x[i], self.v[i], self.y[i]
            );
        }
        s
    }
}

/// `0, dt, 2dt, …` below `t_end` (by multiplication, not summation), then `t_end`.
///
/// # Errors
/// [`Error::Invalid`] unless `dt` is finite and `> 0`, or if the grid would exceed 10⁷ points.
pub fn sample_grid(t_end: f64, dt: f64) -> Result<Vec<f64>, Error> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::invalid("--dt", dt, "must be finite and > 0"));
    }
    let n = (t_end / dt).floor();
    if n > 1e7 {
        return Err(Error::invalid(
            "--dt",
            dt,
            "gives more than 10^7 samples of [0, t_end]",
        ));
    }
    let mut t: Vec<f64> = (0..=n as usize)
        .map(|k| k as f64 * dt)
        .filter(|&t| t < t_end)
        .collect();
    t.push(t_end);
    Ok(t)
}

fn reference_solution(cfg: &Config, method: Method) -> Result<(Solution, SimStats), Error> {
    let mut problem = Problem::new(cfg.case, 0.0, cfg.t_end)?;
    if let Some(f) = &cfg.forcing {
        problem = problem.with_forcing(f.forcing.clone());
    }
    let (sol, name, tol) = match method {
        Method::Dop853 { rtol } => {
            if !(rtol.is_finite() && rtol > 0.0) {
                return Err(Error::invalid("--rtol", rtol, "must be finite and > 0"));
            }
            (Dop853::new(rtol, rtol)?.solve(&problem)?, "dop853", rtol)
        }
        Method::Rk4 { h } => {
            if !(h.is_finite() && h > 0.0) {
                return Err(Error::invalid("--h", h, "must be finite and > 0"));
            }
            (Rk4::new(h)?.switch_aware(true).solve(&problem)?, "rk4", h)
        }
    };
    let st = *sol.stats();
    let stats = SimStats {
        method: name,
        tolerance_or_step: tol,
        accepted_steps: st.accepted,
        rejected_steps: st.rejected,
        rhs_evals: st.rhs_evals,
    };
    Ok((sol, stats))
}

/// The reference on `[0, t_end]` sampled every `dt`.
///
/// # Errors
/// Invalid `dt` or method settings; the reference solver's errors.
pub fn simulate(cfg: &Config, method: Method, dt: f64) -> Result<Simulation, Error> {
    let grid = sample_grid(cfg.t_end, dt)?;
    let (sol, stats) = reference_solution(cfg, method)?;
    let mut out = Simulation {
        t: Vec::with_capacity(grid.len()),
        x: Vec::with_capacity(grid.len()),
        v: Vec::with_capacity(grid.len()),
        y: Vec::with_capacity(grid.len()),
        events: events_after(sol.events(), 0.0),
        stats,
    };
    for t in grid {
        let s = sol.state_at(t)?;
        out.t.push(t);
        out.x.push(s.x);
        out.v.push(s.v);
        out.y.push(s.y);
    }
    Ok(out)
}

/// One piece of a fit as written out.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentOut {
    /// `[t_a, t_b]`.
    pub interval: (f64, f64),
    /// `"ansatz"` or `"stuck"`.
    pub kind: &'static str,
    /// `J = ∫R²` on the piece (0 on a stuck piece: Filippov's residual vanishes there).
    #[serde(rename = "J")]
    pub j: f64,
    /// Max `|x̄ − x_ref|` on 21 equally spaced points of the piece.
    pub max_abs_error: f64,
    /// Fitted parameters by name (a stuck piece: `x_s`, its constant displacement).
    pub params: Vec<(String, f64)>,
    /// The piece's initial state `[x, x']` (the ansatz's constraints depend on it).
    pub start: [f64; 2],
    /// The winning start's termination (`null` for a stuck piece).
    pub termination: Option<String>,
    /// The criterion's own residual `‖r‖²` (`J` for least squares; `null` for a stuck piece).
    pub criterion_cost: Option<f64>,
    /// Whether the criterion was solved (least squares: the local fit converged; collocation,
    /// Galerkin: their equations reached a root). A stuck piece is exact: `true`.
    pub solved: bool,
    /// Starts of this piece's fit that the `[fit]` table's screen pruned — ended after its
    /// `iterations` because their cost ranked below its `keep` best (absent when none was).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pruned: Option<usize>,
}

/// A builder grid as written out (see [`crate::config::AnsatzChoice::Grid`]).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct GridOut {
    /// Highest power of `s`.
    pub degree: u32,
    /// Decay rates as multiples of `λ`.
    pub rates: Vec<f64>,
    /// Harmonics of `ω`.
    pub harmonics: Vec<u32>,
}

/// One shape `s^power e^{−(rate_lambda·λ + rate_fixed) s} trig(harmonic·ω s)` of a law
/// family (see [`crate::config::AnsatzChoice::Law`]).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ShapeOut {
    /// Power of `s`.
    pub power: u32,
    /// Decay rate as a multiple of `λ`.
    pub rate_lambda: f64,
    /// Fixed decay rate.
    pub rate_fixed: f64,
    /// Multiple of `ω`.
    pub harmonic: u32,
    /// Fixed angular frequency added to `harmonic·ω` (a forcing's `kΩ`; absent when 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub frequency_fixed: f64,
    /// `"cos"` or `"sin"`.
    pub trig: String,
}

impl ShapeOut {
    /// The record of a shape.
    pub fn from_shape(s: &oham_ansatz::Shape) -> Self {
        ShapeOut {
            power: s.power,
            rate_lambda: s.rate_lambda,
            rate_fixed: s.rate_fixed,
            harmonic: s.harmonic,
            frequency_fixed: s.frequency_fixed,
            trig: match s.trig {
                oham_ansatz::Trig::Cos => "cos",
                oham_ansatz::Trig::Sin => "sin",
            }
            .to_string(),
        }
    }

    /// The shape a record names; `None` for a `trig` other than `"cos"` or `"sin"`.
    pub fn to_shape(&self) -> Option<oham_ansatz::Shape> {
        let trig = match self.trig.as_str() {
            "cos" => oham_ansatz::Trig::Cos,
            "sin" => oham_ansatz::Trig::Sin,
            _ => return None,
        };
        Some(
            oham_ansatz::Shape::new(self.power, self.rate_lambda, self.harmonic, trig)
                .with_fixed_rate(self.rate_fixed)
                .with_fixed_frequency(self.frequency_fixed),
        )
    }
}

/// Settings a fit ran with.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitSettingsOut {
    /// `"refine"` or `"breakpoints"`.
    pub mode: &'static str,
    /// Refined mode's tolerance on `J/L`.
    pub tol_per_length: Option<f64>,
    /// Refined mode's `warm_accept` (0: every start runs).
    pub warm_accept: Option<f64>,
    /// The given breakpoints.
    pub breakpoints: Option<Vec<f64>>,
    /// Generated starts per segment.
    pub starts: usize,
    /// `"least-squares"`, `"collocation"` or `"galerkin"` (`oham_optim::Criterion`'s name).
    pub criterion: String,
    /// The local solver: `"levenberg-marquardt"` or `"gauss-newton"` (`oham_optim::Method`'s
    /// name).
    pub method: String,
    /// The ansatz family: `"eq40"`, `"grid"` or `"law"`.
    pub ansatz: &'static str,
    /// The grid, for `"grid"`.
    pub grid: Option<GridOut>,
    /// The shapes in order, for `"law"`.
    pub shapes: Option<Vec<ShapeOut>>,
    /// Under a harmonic forcing, the shapes `{cos, sin}(kΩs)` appended after the family's
    /// (`oham::config::AnsatzChoice::forcing_shapes`); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub forcing_shapes: Option<Vec<ShapeOut>>,
    /// The reference's `rtol = atol`.
    pub reference_tol: f64,
    /// The start screening, where the `[fit]` table asks for one (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub screen: Option<ScreenOut>,
}

/// A start screening as written out (`oham_optim::Screen`): after `iterations` trial steps
/// only the `keep` best starts of a segment go on, the others are pruned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ScreenOut {
    /// Trial steps before the ranking.
    pub iterations: u64,
    /// Starts that go on.
    pub keep: usize,
}

/// The dimensionless case a report is about.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelOut {
    /// The case.
    #[serde(flatten)]
    pub case: CaseValues,
    /// End of the interval.
    pub t_end: f64,
}

/// The OHAM approximation compared with the reference (`oham fit`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport {
    /// The case.
    pub model: ModelOut,
    /// Did the fit cover `[0, t_end]`?
    pub complete: bool,
    /// Why not, if it did not (one line).
    pub error: Option<String>,
    /// How far the (possibly partial) approximation reaches.
    pub t_reached: f64,
    /// 401 or more equally spaced points of `[0, t_reached]`.
    pub grid: Vec<f64>,
    /// The approximation on the grid.
    pub x: Vec<f64>,
    /// The reference on the grid.
    pub reference_x: Vec<f64>,
    /// Max `|x̄ − x_ref|` on the grid.
    pub max_abs_error: f64,
    /// The reference-free estimate of that maximum: the defect `R` propagated by the equation
    /// linearised along the approximation (`oham_optim::defect_error_estimate`; it overstates
    /// the error through stick and slip, see `docs/convergence.md`). For a periodic fit: over
    /// the one period, plus the phase drift `max|x̄'| · (t_end/T) · δT` of the period's error
    /// estimate `δT`.
    pub estimated_max_abs_error: f64,
    /// The period, for a periodic fit (`segments` then cover `[0, T]` and the approximation
    /// repeats); `null` otherwise.
    pub period: Option<PeriodOut>,
    /// Total `J` over the pieces.
    #[serde(rename = "J")]
    pub j: f64,
    /// The approximation's events after the start.
    pub events: Vec<EventOut>,
    /// The reference's events after the start, up to `t_reached`.
    pub reference_events: Vec<EventOut>,
    /// The pieces in order.
    pub segments: Vec<SegmentOut>,
    /// Multistart fits run.
    pub fits: usize,
    /// The settings used.
    pub settings: FitSettingsOut,
}

/// The period of a periodic fit: for a conservative law (`c = β = 0`, no viscous term, no
/// forcing) refined mode fits one period `[0, T]` and the approximation repeats,
/// `x̄(t) = x̄(t mod T)` (`oham_optim::PiecewiseSolution::period`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeriodOut {
    /// The period `T`.
    pub period: f64,
    /// The angular frequency `2π/T`.
    pub frequency: f64,
    /// Where `T` came from: `"closed-form"` (the cubic spring's `4K(m)/√(1 + αa²)`) or
    /// `"quadrature"` (`oham_model::system::PeriodMethod`'s name). `T` is never fitted.
    pub source: &'static str,
    /// The estimate of `|T − T_exact|`.
    pub error_estimate: f64,
    /// The turning points `[a−, a+]` of the motion.
    pub turning_points: (f64, f64),
}

impl PeriodOut {
    /// The record of a period.
    pub fn from_period(p: &oham_model::system::Period) -> Self {
        PeriodOut {
            period: p.period,
            frequency: p.frequency(),
            source: p.method.name(),
            error_estimate: p.error_estimate,
            turning_points: p.turning_points,
        }
    }
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// Points of the fit's grid (`grid` has this many, at least 401).
pub const GRID_POINTS: usize = 2001;

/// Refined mode's settings of the configuration's `[fit]` table at tolerance `tol`, under
/// `forcing`.
pub(crate) fn refine_settings(
    cfg: &Config,
    tol: f64,
    forcing: &oham_model::Forcing,
) -> RefineSettings {
    let mut rs = RefineSettings {
        tol_per_length: tol,
        warm_accept: cfg.fit.warm_accept,
        ..RefineSettings::default()
    };
    rs.fit.criterion = cfg.fit.criterion;
    rs.fit.local.method = cfg.fit.method;
    rs.fit.multistart.count = cfg.fit.starts;
    rs.fit.screen = cfg.fit.screen;
    rs.fit.forcing = forcing.clone();
    rs
}

/// Fit the configuration's case per its `[fit]` table, through stick and slip, and compare
/// with the reference (DOP853 at [`REFERENCE_TOL`]; [`CONSERVATIVE_REFERENCE_TOL`] for a
/// conservative law, whose fit is periodic). `progress` sees refined mode's progress
/// (time reached, pieces, fits); return `Break` to cancel.
///
/// A fit that stops early (tolerance not met, budget used up) still returns its report, with
/// `complete = false`, the error, and everything up to where it got; only a fit with no piece
/// at all is an `Err`.
///
/// # Errors
/// Settings and ansatz errors; the reference's errors; a fit that produced no piece.
pub fn fit(
    cfg: &Config,
    progress: &mut dyn FnMut(&RefineProgress) -> ControlFlow<()>,
) -> Result<FitReport, Error> {
    fit_with_solution(cfg, progress).map(|(report, _)| report)
}

/// [`fit`], also handing back the approximation itself (complete or, with
/// `report.complete == false`, as far as it got): what a caller that evaluates `x̄` at its own
/// times needs (the Python package's `Fit.eval`), bit for bit the function the report sampled.
///
/// # Errors
/// As [`fit`].
pub fn fit_with_solution(
    cfg: &Config,
    progress: &mut dyn FnMut(&RefineProgress) -> ControlFlow<()>,
) -> Result<(FitReport, PiecewiseSolution), Error> {
    let forcing = cfg
        .forcing
        .as_ref()
        .map_or_else(oham_model::Forcing::none, |f| f.forcing.clone());
    let p = *cfg.case.params();
    // A conservative law's fit is periodic (and its reference tighter) only without forcing.
    let reference_tol = if p.is_conservative() && forcing.is_zero() {
        CONSERVATIVE_REFERENCE_TOL
    } else {
        REFERENCE_TOL
    };
    let (reference, _) = reference_solution(
        cfg,
        Method::Dop853 {
            rtol: reference_tol,
        },
    )?;
    // Under a harmonic forcing the family's shapes and the harmonics kΩ (the forced (29) + F).
    let ansatz: Arc<dyn Ansatz> = cfg.fit.ansatz.build_forced(&p, &forcing)?;
    let forcing_shapes: Vec<ShapeOut> = cfg
        .fit
        .ansatz
        .forcing_shapes(&forcing)
        .iter()
        .map(ShapeOut::from_shape)
        .collect();
    let shapes = cfg
        .fit
        .ansatz
        .law_shapes(&p)?
        .map(|list| list.iter().map(ShapeOut::from_shape).collect::<Vec<_>>());
    let (ansatz_name, grid) = match &cfg.fit.ansatz {
        AnsatzChoice::Eq40 => ("eq40", None),
        AnsatzChoice::Law { .. } => ("law", None),
        AnsatzChoice::Grid {
            degree,
            rates,
            harmonics,
        } => (
            "grid",
            Some(GridOut {
                degree: *degree,
                rates: rates.clone(),
                harmonics: harmonics.clone(),
            }),
        ),
    };
    let state = State::new(cfg.case.a(), cfg.case.v0(), 0.0);
    let mut fs = FitSettings {
        criterion: cfg.fit.criterion,
        forcing: forcing.clone(),
        ..FitSettings::default()
    };
    fs.local.method = cfg.fit.method;
    fs.screen = cfg.fit.screen;
    let refine_tol = match &cfg.fit.mode {
        FitMode::Refine { tol } => Some(*tol),
        FitMode::Breakpoints(_) => None,
    };
    let settings = FitSettingsOut {
        mode: if refine_tol.is_some() {
            "refine"
        } else {
            "breakpoints"
        },
        tol_per_length: refine_tol,
        warm_accept: refine_tol.map(|_| cfg.fit.warm_accept),
        breakpoints: match &cfg.fit.mode {
            FitMode::Breakpoints(b) => Some(b.clone()),
            FitMode::Refine { .. } => None,
        },
        starts: cfg.fit.starts,
        criterion: cfg.fit.criterion.to_string(),
        method: cfg.fit.method.to_string(),
        ansatz: ansatz_name,
        grid,
        shapes,
        forcing_shapes: (!forcing_shapes.is_empty()).then_some(forcing_shapes),
        reference_tol,
        screen: cfg.fit.screen.map(|s| ScreenOut {
            iterations: s.iterations,
            keep: s.keep,
        }),
    };
    let outcome: Result<PiecewiseSolution, (Option<PiecewiseSolution>, OptimError)> =
        match &cfg.fit.mode {
            FitMode::Refine { tol } => {
                let rs = refine_settings(cfg, *tol, &forcing);
                let out = refine_observed(&p, 0.0, state, cfg.t_end, ansatz, &rs, progress);
                match (out.error, out.solution) {
                    (None, Some(s)) => Ok(s),
                    (Some(e), s) => Err((s, e)),
                    (None, None) => Err((None, OptimError::NoPiece)),
                }
            }
            FitMode::Breakpoints(b) => {
                fs.multistart.count = cfg.fit.starts;
                let plan: Vec<oham_optim::SegmentPlan> = b[1..]
                    .iter()
                    .map(|&t_end| oham_optim::SegmentPlan {
                        t_end,
                        ansatz: Arc::clone(&ansatz),
                        extra_starts: Vec::new(),
                        fourier_omega: None,
                    })
                    .collect();
                fit_plan_from(&p, 0.0, state, &plan, &fs).map_err(|e| (None, e))
            }
        };
    let (sol, error) = match outcome {
        Ok(s) => (s, None),
        Err((Some(s), e)) => (s, Some(e)),
        Err((None, e)) => return Err(e.into()),
    };
    let t_reached = sol.interval().1;
    let grid = uniform_grid(0.0, t_reached, GRID_POINTS - 1);
    let mut x = Vec::with_capacity(grid.len());
    let mut reference_x = Vec::with_capacity(grid.len());
    let mut v_max = 0.0f64;
    for &t in &grid {
        let j = sol.eval(t)?;
        x.push(j.x);
        v_max = v_max.max(j.dx.abs());
        reference_x.push(reference.state_at(t)?.x);
    }
    let max_abs_error = Score::of_pairs(x.iter().copied().zip(reference_x.iter().copied())).max_abs;
    let mut estimated_max_abs_error = oham_optim::defect_error_estimate(&sol, &p, 1000)?.max_abs();
    if let Some(per) = sol.period() {
        estimated_max_abs_error += v_max * (t_reached / per.period) * per.error_estimate;
    }
    let mut segments = Vec::new();
    for piece in sol.pieces() {
        let (a, b) = piece.interval();
        let err = Score::against(
            |t| Ok::<_, Error>(sol.eval(t)?.x),
            &reference,
            uniform_grid(a, b, 20),
        )?
        .max_abs;
        segments.push(match piece {
            Piece::Ansatz(s) => SegmentOut {
                interval: (a, b),
                kind: "ansatz",
                j: s.cost(),
                max_abs_error: err,
                params: s.named_params(),
                start: [s.initial_state().x0, s.initial_state().v0],
                termination: Some(format!("{:?}", s.termination())),
                criterion_cost: Some(s.criterion_cost()),
                solved: s.solved(),
                pruned: (s.pruned() > 0).then_some(s.pruned()),
            },
            Piece::Stuck(s) => SegmentOut {
                interval: (a, b),
                kind: "stuck",
                j: 0.0,
                max_abs_error: err,
                params: vec![("x_s".to_string(), s.x())],
                start: [s.x(), 0.0],
                termination: None,
                criterion_cost: None,
                solved: true,
                pruned: None,
            },
        });
    }
    let reference_events = events_after(reference.events(), 0.0)
        .into_iter()
        .filter(|e| e.t <= t_reached)
        .collect();
    let report = FitReport {
        model: ModelOut {
            case: CaseValues::from(&cfg.case),
            t_end: cfg.t_end,
        },
        complete: error.is_none(),
        error: error.map(|e| e.to_string()),
        t_reached,
        grid,
        x,
        reference_x,
        max_abs_error,
        estimated_max_abs_error,
        period: sol.period().map(PeriodOut::from_period),
        j: sol.total_cost(),
        events: events_after(sol.events(), 0.0),
        reference_events,
        segments,
        fits: sol.fits(),
        settings,
    };
    Ok((report, sol))
}
