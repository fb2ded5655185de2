//! # Free decay (issue 20 §4): eq. (29) from a displacement record
//!
//! A mass on a spring with the damper, released (or kicked) and left to oscillate, recorded
//! as `x(t̄)` in seconds with no force sensor. The record is the solution of the dimensional
//! eq. (10) with (11), i.e. in the corrected time `t = ω_n (t̄ − t̄_0)` (eq. (28) as corrected
//! in `oham_model::Scaling`; `t̄_0` the first sample) the solution of
//!
//! ```text
//! x'' + 2c ∫0^t μ e^{−μ(t−τ)} x'(τ) dτ + x + α x³ + β sgn(x') + f0 = 0,   x(0) = A, x'(0) = v0   (29)–(30)
//! ```
//!
//! with `x` in the record's length unit (the scaling (28) leaves `x` dimensional: `α` is per
//! length², `β`, `f0`, `A` and `v0 = ẋ(t̄_0)/ω_n` are lengths, `c` and `μ` are numbers).
//! The memory starts with the record (`y(0) = 0`, as in (29)): a record must begin where the
//! motion begins. [`fit_decay`] identifies `θ = (c, μ, α, β, f0, A, v0, ω_n)` — or the first
//! seven with `ω_n = √(k/m)` from a given mass and stiffness ([`TimeScale::Given`]) — by
//! **trajectory least squares**:
//!
//! ```text
//! min_θ Σ_i (x_i − X(ω_n (t̄_i − t̄_0); θ))²
//! ```
//!
//! where `X` is the reference solution of (29) by [`oham_reference::Dop853`] with its exact
//! Filippov stick–slip handling (event location at every velocity zero, stick in closed form,
//! slip when the holding force `|x + αx³ + f0 + 2cy|` reaches `β`), evaluated on its dense
//! output at the samples. A record that sticks — comes to rest inside the friction band, for
//! good or until the decaying memory releases it — is fitted as such: the model sticks where
//! the mass does; the report's notes list the fitted motion's events.
//!
//! **Method.** The project's Levenberg–Marquardt ([`oham_optim::least_squares`]) on the
//! residual `r_i = (x_i − X_i)/L`, `L = max|x_i|`, in internal variables scaled so that the
//! reference runs at unit size (`x̂ = x/L`: `α̂ = αL²`, `β̂ = β/L`, `f̂0 = f0/L`, `Â = A/L`,
//! `v̂0 = v0/L`; (29) is invariant under this scaling) and in `ln` of the positive
//! parameters `c, μ, β, ω_n` (a floor `10⁻¹²` times the first start stands for the bound 0;
//! a parameter on it is reported in `at_bound`, without a standard error).
//!
//! **Sensitivities** by central finite differences of the reference, step
//! [`DecaySettings::fd_step`] `= h` in the internal variables (relative for the `ln`
//! parameters), on solutions at tolerance [`DecaySettings::rtol`] `= ε` (`rtol = atol`, unit
//! scale): the truncation error is `O(h²)` and the error from the solver's tolerance
//! `O(ε/h)`; the defaults `h = 10⁻⁵`, `ε = 10⁻¹²` bound both near `10⁻⁷` of the sensitivity's
//! scale (the test `finite_differences_match_the_exact_time_scale_sensitivity` checks it). The
//! time scale's sensitivity is exact: `∂X(ω_n τ)/∂ln ω_n = t·X'(t)`, `t = ω_n τ`, from the same
//! solution's dense output.
//!
//! **Starts** (deterministic): a half-cycle analysis of the record — the crossings of its
//! rest level with a hysteresis band of 5 % of the amplitude, the peak of each half cycle —
//! gives the frequency against the squared amplitude (`ω(a) ≈ ω_d (1 + 3αa²/8)`: `ω_n` and `α`),
//! the peak decrement against the amplitude (`Δa ≈ 2β + πζ a` per half cycle: Coulomb `β`
//! and the equivalent damping `ζ`, split as `c = ζ(μ² + 1)/μ²` for a harmonic motion at unit
//! frequency), the centre (`f0 = −(x_e + αx_e³)`), `A = x_0` and `v0` from a Savitzky–Golay
//! derivative at the first sample ([`crate::data::local_derivatives`]). The starts are these
//! with `μ ∈ {0.5, 2, 10}` and `α` from the regression or 0: six starts, each
//! [`DecaySettings::screen_iters`] iterations, the best by cost (ties to the first) continued
//! to convergence or [`DecaySettings::lm`]'s limit.
//!
//! **Standard errors** `cov = s² (JᵀJ)⁻¹`, `s² = SSR/(N − k)`, with the Jacobian of the model
//! at the optimum (column-scaled SVD; none when it is rank deficient, e.g. `μ` when `c` is at
//! its bound). They assume independent, equal-variance errors in `x` and a correct model; the
//! lag-1 autocorrelation of the residual is reported beside them.
//!
//! **The score** (the same keys as the rig report): NRMSE = RMSE / max|x|, R², AIC, BIC, lag-1
//! autocorrelation, the converged label (the best start's own LM criterion), `at_bound`.
//!
//! The config is a `[free_decay]` table ([`DecayConfig`]); `oham identify CONFIG` runs it.
//!
//! Files: `config` reads the `[free_decay]` table and the records; `problem` is the scaled
//! reference and its residual and Jacobian; `starts` the half-cycle analysis; `fit` the
//! multistart fit; `report` the report entry.

mod config;
mod fit;
mod problem;
mod report;
mod starts;

pub use config::{DecayConfig, DecayResult, identify_decay, is_decay_config, record_from_text};
pub use fit::fit_decay;
pub use problem::{synthetic_record, trajectory};
pub use report::decay_report;

use crate::data::Units;
use crate::fit::{Estimate, FitSettings};
use crate::scores::{Scores, Search};
use oham_model::{Case, EventKind};
use oham_optim::LocalSettings;
use std::path::PathBuf;

/// The law label of a free-decay fit in the report.
pub const LAW: &str = "free-decay";

/// What a free-decay report says about its standard errors.
pub const ASSUMPTION: &str = "free decay, eq. (29): trajectory least squares against the DOP853 reference with exact \
stick–slip; standard errors from the Jacobian at the optimum and the residual variance (cov = s² (JᵀJ)⁻¹, \
s² = SSR/(N − k)): they assume independent, equal-variance errors in x only and a correct model; \
a large lag-1 autocorrelation of the residual means the model misses structure and the errors are too small";

/// The parameter names, in the order of the internal vector: eq. (29)'s, the initial state
/// (30) and the time scale.
pub const NAMES: [&str; 8] = ["c", "mu", "alpha", "beta", "f0", "A", "v0", "omega_n"];
const IS_LOG: [bool; 8] = [true, true, false, true, false, false, false, true];
/// Length exponent of each parameter (`x` is a length in (29)).
const LENGTH: [f64; 8] = [0.0, 0.0, -2.0, 1.0, 1.0, 1.0, 1.0, 0.0];
const OMEGA: usize = 7;

/// Where the time scale `ω_n` of (28) comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeScale {
    /// Fitted with the other parameters.
    Fitted,
    /// `ω_n = √(k/m)` from the mass (kg) and the linear stiffness (N/m).
    Given {
        /// Mass `m`.
        mass: f64,
        /// Stiffness `k`.
        stiffness: f64,
    },
}

impl TimeScale {
    fn omega(&self) -> Option<f64> {
        match *self {
            TimeScale::Fitted => None,
            TimeScale::Given { mass, stiffness } => Some((stiffness / mass).sqrt()),
        }
    }
}

/// Settings of a free-decay fit. Defaults in brackets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecaySettings {
    /// Levenberg–Marquardt settings of the final run (those of the rig fits, [`FitSettings`]).
    pub lm: LocalSettings,
    /// Iterations every start runs before the best continues (8).
    pub screen_iters: u64,
    /// The reference's `rtol = atol` at unit scale (1e-12).
    pub rtol: f64,
    /// Central-difference step in the internal variables (1e-5).
    pub fd_step: f64,
    /// The reference's step budget per solve (20 000); a trial point that exceeds it (a stiff
    /// `μ`, a diverging softening spring) has a non-finite residual and is rejected.
    pub max_steps: usize,
}

impl Default for DecaySettings {
    fn default() -> Self {
        DecaySettings {
            lm: FitSettings::default().lm,
            screen_iters: 8,
            rtol: 1e-12,
            fd_step: 1e-5,
            max_steps: 20_000,
        }
    }
}

/// A free-decay record in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct DecayRecord {
    /// The file.
    pub path: PathBuf,
    /// Time (s).
    pub t: Vec<f64>,
    /// Displacement (m).
    pub x: Vec<f64>,
    /// The data's units (`t`, `x`; `v` and `F` unused).
    pub units: Units,
    /// The steps taken on the data, in words.
    pub notes: Vec<String>,
}

/// Eq. (29)'s case (SI lengths: `α` in 1/m², `β`, `f0`, `A`, `v0` in m) and the time scale
/// `ω_n` (1/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecayParams {
    /// The dimensionless case of (29)–(30), lengths in m.
    pub case: Case,
    /// `ω_n` (1/s).
    pub omega_n: f64,
}

impl DecayParams {
    /// The eight values in [`NAMES`] order (SI).
    pub fn values(&self) -> [f64; 8] {
        let p = self.case.params();
        [
            p.c(),
            p.mu(),
            p.alpha(),
            p.beta(),
            p.f0(),
            self.case.a(),
            self.case.v0(),
            self.omega_n,
        ]
    }
}

/// A free-decay fit.
#[derive(Debug, Clone, PartialEq)]
pub struct DecayFit {
    /// The identified parameters (SI).
    pub params: DecayParams,
    /// Every fitted parameter, in [`NAMES`] order (without `omega_n` when it was given).
    pub estimates: Vec<Estimate>,
    /// The scores (NRMSE: RMSE / max|x|).
    pub scores: Scores,
    /// How the search went (evaluations: reference solves, residuals and sensitivities).
    pub search: Search,
    /// The model displacement at the samples (m).
    pub model: Vec<f64>,
    /// The fitted motion's events: `(time in s, kind, x in m)`.
    pub events: Vec<(f64, EventKind, f64)>,
}
