//! The machine-readable result, `fig5.json`: one struct tree, serialised with serde_json.
//! The report, the stdout tables and the check all read from this one value.

use crate::published::ParamsJson;
use serde::Serialize;
use std::collections::BTreeMap;

/// The whole reproduction.
#[derive(Debug, Clone, Serialize)]
pub struct Fig5 {
    /// The §4 parameters used (from `data/published.json`, checked against `Case::PAPER`).
    pub parameters: ParamsJson,
    /// The Fig. 5 table grid t = 0, 0.25, …, 10.
    pub grid: Vec<f64>,
    /// The fine grid on which every max/RMS error is measured.
    pub fine_grid: FineGrid,
    /// DOP853 reference.
    pub reference: ReferenceOut,
    /// The paper's RK4 beside it.
    pub rk4: Rk4Out,
    /// The printed (41)–(43).
    pub published: PublishedOut,
    /// Our own fits.
    pub fits: Vec<FitOut>,
    /// Step 1: our C1..C7, λ, ω beside the paper's.
    pub step1_comparison: Vec<Step1Row>,
    /// Evidence for the errata.
    pub errata_evidence: super::errata::Evidence,
    /// Wall-clock seconds per stage (excluded from `--check`).
    pub timing_s: BTreeMap<String, f64>,
}

/// Description of the fine grid.
#[derive(Debug, Clone, Serialize)]
pub struct FineGrid {
    /// First point.
    pub t0: f64,
    /// Last point.
    pub t1: f64,
    /// Number of equally spaced points.
    pub n: usize,
}

/// DOP853 results.
#[derive(Debug, Clone, Serialize)]
pub struct ReferenceOut {
    /// Method name.
    pub method: String,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// x on [`Fig5::grid`].
    pub x: Vec<f64>,
    /// x' on [`Fig5::grid`].
    pub v: Vec<f64>,
    /// Located events in order.
    pub events: Vec<EventOut>,
    /// Solver statistics.
    pub stats: BTreeMap<String, u64>,
}

/// A located event.
#[derive(Debug, Clone, Serialize)]
pub struct EventOut {
    /// Event time.
    pub t: f64,
    /// "reversal" | "stick" | "slip".
    pub kind: String,
    /// x at the event.
    pub x: f64,
}

/// RK4 results.
#[derive(Debug, Clone, Serialize)]
pub struct Rk4Out {
    /// Step.
    pub h: f64,
    /// x on [`Fig5::grid`].
    pub x: Vec<f64>,
    /// max |x_RK4 − x_ref| on the fine grid.
    pub max_abs_diff_vs_reference: f64,
    /// Which RK4: "plain" (sgn v in every stage, as the paper).
    pub variant: String,
    /// The same for the switch-aware RK4 (steps end at the zeros of v).
    pub switch_aware_max_abs_diff_vs_reference: f64,
}

/// A breakpoint jump of the printed piecewise formula.
#[derive(Debug, Clone, Serialize)]
pub struct JumpOut {
    /// Breakpoint.
    pub t: f64,
    /// Left formula's x̄(t).
    pub x_left: f64,
    /// Right formula's x̄(t).
    pub x_right: f64,
    /// Left formula's x̄'(t).
    pub dx_left: f64,
    /// Right formula's x̄'(t).
    pub dx_right: f64,
    /// The reference's x(t), for scale.
    pub x_reference: f64,
    /// The reference's x'(t).
    pub dx_reference: f64,
}

/// One printed step.
#[derive(Debug, Clone, Serialize)]
pub struct PublishedStepOut {
    /// The paper's equation number.
    pub equation: u32,
    /// `[t_k, t_{k+1}]`.
    pub interval: [f64; 2],
    /// max |x̄ − x_ref| on the fine-grid points of the step.
    pub max_abs_error: f64,
    /// RMS of x̄ − x_ref on the same points.
    pub rms_error: f64,
    /// J = ∫ R² over the step by the optimiser's functional (memory from the printed formulas).
    #[serde(rename = "J")]
    pub j: f64,
    /// The same J with a fine quadrature (400 panels × 10 nodes): the quadrature's share of J.
    #[serde(rename = "J_fine_quadrature")]
    pub j_fine_quadrature: f64,
}

/// The printed formulas.
#[derive(Debug, Clone, Serialize)]
pub struct PublishedOut {
    /// Where the coefficients come from.
    pub source: String,
    /// x̄ on [`Fig5::grid`] (each t evaluated by the step that owns it, `[t_k, t_{k+1})`).
    pub x: Vec<f64>,
    /// x̄'(0) of (41); the initial condition (30) asks for v0.
    pub x_dot_at_0: f64,
    /// x̄(0) of (41); (30) asks for A.
    pub x_at_0: f64,
    /// Jumps at the breakpoints.
    pub jumps: Vec<JumpOut>,
    /// Per step.
    pub steps: Vec<PublishedStepOut>,
    /// max |x̄ − x_ref| over the fine grid.
    pub max_abs_error: f64,
    /// How J is computed.
    pub functional: String,
}

/// One fitted segment.
#[derive(Debug, Clone, Serialize)]
pub struct SegmentOut {
    /// `[a, b]`.
    pub interval: [f64; 2],
    /// J = ∫_a^b R².
    #[serde(rename = "J")]
    pub j: f64,
    /// J of the fitted piecewise solution on this segment with the exact sgn (the functional
    /// the printed formulas are scored by; equals `J` except for the Fourier-sgn fit).
    #[serde(rename = "J_exact_sgn")]
    pub j_exact_sgn: f64,
    /// max |x̄ − x_ref| on the fine-grid points of the segment.
    pub max_abs_error: f64,
    /// The criterion's own residual `‖r‖²`: `J` for least squares, the squared residual of the
    /// collocation or Galerkin equations for those criteria.
    pub criterion_cost: f64,
    /// Whether the criterion was solved: least squares, the winning local fit converged;
    /// collocation and Galerkin, their equations reached a root. An unsolved system's numbers
    /// are those of a local minimiser of its residual, not of the criterion's solution.
    pub solved: bool,
    /// The fitted parameters by name.
    pub params: BTreeMap<String, f64>,
    /// How the local solver stopped on the winning start, and its work on the segment.
    pub solver: String,
}

/// One of our fits.
#[derive(Debug, Clone, Serialize)]
pub struct FitOut {
    /// "paper-segments" | "paper-segments-omega-fixed" | "refined" | "collocation" | "galerkin".
    pub name: String,
    /// What it is, in words.
    pub description: String,
    /// `"least-squares"`, `"collocation"` or `"galerkin"`.
    pub criterion: String,
    /// x̄ on [`Fig5::grid`].
    pub x: Vec<f64>,
    /// max |x̄ − x_ref| on the fine grid.
    pub max_abs_error: f64,
    /// RMS error on the fine grid.
    pub rms_error: f64,
    /// Σ J over segments.
    #[serde(rename = "J_total")]
    pub j_total: f64,
    /// Per segment.
    pub segments: Vec<SegmentOut>,
}

/// One row of the step-1 parameter comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Step1Row {
    /// "C1".."C7", "lambda", "omega", "J".
    pub name: String,
    /// The paper's value.
    pub paper: Option<f64>,
    /// Ours, per fit (fit name → value).
    pub ours: BTreeMap<String, f64>,
}
