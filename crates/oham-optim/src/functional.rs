//! The functional of eqs. (25)–(27) on one segment, its residual vector and Jacobian, and the (the method and its reasoning: [`SegmentProblem`]).

use crate::error::OptimError;
use crate::names::from_name;
use crate::quadrature::Quadrature;
use oham_ansatz::{Ansatz, InitialState, ParamKind};
use oham_model::{Candidate, DamperLaw, Forcing, Jet, Params, SgnSeries};

/// How `sgn(x̄')` enters the residual.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SgnRule {
    /// The exact `sgn(x̄')` (with `sgn(0) = 0`). Its derivative with respect to the parameters
    /// is zero away from the (measure-zero) switching times, so it contributes nothing to the
    /// Jacobian. **Default.**
    #[default]
    Exact,
    /// The paper's route (eq. (38)): `sgn(x̄')` is replaced by the phase of the zeroth-order
    /// solution and the `n`-term series of `sgn(cos θ)`:
    ///
    /// ```text
    /// sgn(x̄'(s)) ≈ −sgn(x_k) · (4/π) Σ_{j<n} (−1)^j cos((2j+1) ω s)/(2j+1)
    /// ```
    ///
    /// Rationale: the zeroth-order solution of (37), `x0 = x_k e^{−λs}(cos ωs − (ω/λ) sin ωs)`,
    /// has `x0' = −x_k ((ω²+λ²)/λ) e^{−λs} cos ωs`, so `sgn(x0') = −sgn(x_k) sgn(cos ωs)` for
    /// `λ > 0` (on the first segment `x_k = A > 0` and this is the paper's `−sgn(cos ωt)`).
    /// `ω` is the ansatz's `Frequency` parameter (its derivative enters the Jacobian) or, for an
    /// ansatz with `ω` fixed, the `fourier_omega` of [`SegmentSetup`]. `s` is local time.
    Fourier(usize),
}

/// Which equations choose the parameters (§2 of the paper names all three).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Criterion {
    /// Least squares, eq. (25): minimise `J = ∫ R²` (residual vector `r_i = √w_i R(s_i)` on the
    /// quadrature nodes, so `‖r‖² = J`). **Default.**
    #[default]
    LeastSquares,
    /// Collocation: `R(s_i) = 0` at as many Chebyshev points (first kind, on the segment) as
    /// there are free parameters: `s_i = (L/2)(1 − cos((2i−1)π/(2n)))`, `i = 1..n`. Solved as a
    /// square nonlinear system by the same LM solver; the multistart ranks its roots by `∫R²`
    /// (see [`Multistart`](crate::Multistart)).
    Collocation,
    /// Galerkin: `∫ R · ∂x̄/∂u_j = 0` for every free parameter `u_j` (internal coordinates, see
    /// [`to_internal`]; for a rate or frequency this is `p_j ∂x̄/∂p_j`, which has the same zeros).
    Galerkin,
}

impl Criterion {
    /// Every criterion, in the order of their names in messages.
    pub const ALL: [Criterion; 3] = [
        Criterion::LeastSquares,
        Criterion::Collocation,
        Criterion::Galerkin,
    ];

    /// The criterion's name, as the configuration spells it: `"least-squares"`,
    /// `"collocation"`, `"galerkin"` (what [`Display`](std::fmt::Display) writes and
    /// [`FromStr`](std::str::FromStr) reads).
    pub fn name(self) -> &'static str {
        match self {
            Criterion::LeastSquares => "least-squares",
            Criterion::Collocation => "collocation",
            Criterion::Galerkin => "galerkin",
        }
    }
}

impl std::fmt::Display for Criterion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Criterion {
    type Err = OptimError;

    /// The criterion named `s` ([`Criterion::name`]).
    ///
    /// # Errors
    /// [`OptimError::UnknownName`] for any other string.
    fn from_str(s: &str) -> Result<Self, OptimError> {
        from_name(
            &Criterion::ALL,
            Criterion::name,
            s,
            "criterion",
            "\"least-squares\", \"collocation\" or \"galerkin\"",
        )
    }
}

/// Relative size of the residual of a square criterion at which it counts as solved (see
/// [`SegmentProblem::is_root`](crate::SegmentProblem::is_root)): `1e-10`, a million times the rounding level `ε ≈ 1.1e-16`.
pub const ROOT_REL: f64 = 1e-10;

/// Resolution factor `κ` of the upper bound on rates and frequencies (see
/// [`SegmentProblem::upper`]).
pub const RESOLUTION_FACTOR: f64 = 0.25;

/// The internal (optimisation) coordinates of a parameter vector: `u_j = ln p_j` for a
/// [`ParamKind::Rate`] (`λ`) or [`ParamKind::Frequency`] (`ω`), `u_j = p_j` for a coefficient.
/// This keeps `λ > 0`, `ω > 0` by construction — any real `u` maps into the domain.
pub fn to_internal(kinds: &[ParamKind], p: &[f64]) -> Vec<f64> {
    kinds
        .iter()
        .zip(p)
        .map(|(k, &v)| if is_log(*k) { v.ln() } else { v })
        .collect()
}

/// Inverse of [`to_internal`].
pub fn to_params(kinds: &[ParamKind], u: &[f64]) -> Vec<f64> {
    kinds
        .iter()
        .zip(u)
        .map(|(k, &v)| if is_log(*k) { v.exp() } else { v })
        .collect()
}

fn is_log(k: ParamKind) -> bool {
    matches!(k, ParamKind::Rate | ParamKind::Frequency)
}

/// Everything that defines one segment's fitting problem except the ansatz and the parameters.
///
/// `L` is the damper law: [`Params`] (the built-in laws, the default) or any type implementing
/// [`DamperLaw`] (a reference `&dyn DamperLaw` too).
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentSetup<L = Params> {
    /// The damper law (for [`Params`]: eq. (29) and the built-in laws).
    pub params: L,
    /// `(x_k, v_k)` at the segment start.
    pub start: InitialState,
    /// Memory `y_k` carried in from earlier segments (0 on the first).
    pub y0: f64,
    /// Segment length `L > 0`.
    pub length: f64,
    /// Quadrature for `J` (and for Galerkin's integrals).
    pub quadrature: Quadrature,
    /// How `sgn(x̄')` enters `R`.
    pub sgn: SgnRule,
    /// Which equations choose the parameters.
    pub criterion: Criterion,
    /// Phase frequency for [`SgnRule::Fourier`](crate::SgnRule::Fourier) when the ansatz has no `Frequency` parameter
    /// (e.g. `ω` fixed at 1.17). Ignored otherwise. Default `None`.
    pub fourier_omega: Option<f64>,
    /// The external force `F(t)` of the forced eq. (29) + F, in absolute time
    /// ([`Forcing::none`] for the paper's free vibration: the residual is then today's, bit
    /// for bit).
    pub forcing: Forcing,
    /// Absolute time `t_k` of the segment's start: the forcing is evaluated at `t_k + s`
    /// (not used without forcing).
    pub t_start: f64,
}

/// One segment's problem: residual vector and Jacobian as functions of the internal coordinates
/// `u` (see [`to_internal`]). Implements argmin's `Operator` and `Jacobian` (through [`crate::LocalProblem`]).
///
/// collocation and Galerkin criteria.
///
/// On a segment `[t_k, t_k + L]`, in local time `s = t − t_k`, the ansatz supplies `x̄(s; p)`
/// with `x̄(0) = x_k`, `x̄'(0) = v_k` and the in-segment memory `m(s) = ∫0^s μ e^{−μ(s−σ)} x̄'`.
/// The memory of the whole piecewise approximation is `y(s) = y_k e^{−μ s} + m(s)`, and the
/// residual of the original equation (29) is
///
/// ```text
/// R(s) = x̄'' + 2c·y + x̄ + α x̄³ + β·σ(s) + f0 − F(t_k + s)                     (26), (29) + F
/// ```
///
/// with `σ = sgn(x̄')` ([`SgnRule::Exact`]) or its Fourier replacement ([`SgnRule::Fourier`](crate::SgnRule::Fourier)),
/// and `F` the external force of [`SegmentSetup::forcing`] at absolute time (`docs/forced.md`,
/// "OHAM under forcing"). `F` does not depend on the parameters, so the Jacobian `∂R/∂p` is
/// the unforced one; without forcing the term is not formed at all (bit for bit today's `R`).
pub struct SegmentProblem<'a, L = Params> {
    pub(crate) setup: SegmentSetup<L>,
    pub(crate) ansatz: &'a dyn Ansatz,
    pub(crate) kinds: Vec<ParamKind>,
    upper: Vec<f64>,
    freq_index: Option<usize>,
    /// `(s_i, w_i)` for ∫ (least squares, Galerkin) — always the quadrature.
    quad: Vec<(f64, f64)>,
    /// Collocation points (criterion `Collocation` only).
    colloc: Vec<f64>,
    sgn_series: Option<SgnSeries>,
    sigma_k: f64,
    /// Whether the forcing term is formed (`!forcing.is_zero()`).
    forced: bool,
}

impl<L: std::fmt::Debug> std::fmt::Debug for SegmentProblem<'_, L> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SegmentProblem")
            .field("setup", &self.setup)
            .field("kinds", &self.kinds)
            .finish_non_exhaustive()
    }
}

impl<'a, L: DamperLaw> SegmentProblem<'a, L> {
    /// Validate the setup and precompute nodes.
    ///
    /// # Errors
    /// [`OptimError::ZeroLengthSegment`] for `length` not finite and positive;
    /// [`OptimError::NotFinite`] for a non-finite start or `y0`;
    /// [`OptimError::ZeroCount`] for `Fourier(0)`;
    /// [`OptimError::FourierWithoutFrequency`] if the Fourier rule has no frequency to use.
    pub fn new(setup: SegmentSetup<L>, ansatz: &'a dyn Ansatz) -> Result<Self, OptimError> {
        let l = setup.length;
        if !(l.is_finite() && l > 0.0) {
            return Err(OptimError::ZeroLengthSegment { value: l });
        }
        let forced = !setup.forcing.is_zero();
        for (field, value) in [
            ("start.x0", setup.start.x0),
            ("start.v0", setup.start.v0),
            ("y0", setup.y0),
            ("t_start", if forced { setup.t_start } else { 0.0 }),
        ] {
            if !value.is_finite() {
                return Err(OptimError::NotFinite { field, value });
            }
        }
        let n = ansatz.n_params();
        let kinds: Vec<ParamKind> = (0..n).map(|i| ansatz.param_kind(i)).collect();
        let freq_index = kinds.iter().position(|k| *k == ParamKind::Frequency);
        let sgn_series = match setup.sgn {
            SgnRule::Exact => None,
            SgnRule::Fourier(terms) => {
                let series = SgnSeries::new(terms).map_err(|_| OptimError::ZeroCount {
                    field: "sgn.Fourier",
                })?;
                if freq_index.is_none() {
                    match setup.fourier_omega {
                        Some(w) if w.is_finite() && w > 0.0 => {}
                        Some(w) => {
                            return Err(OptimError::InvalidSetting {
                                field: "fourier_omega",
                                value: w,
                                reason: "must be finite and > 0",
                            });
                        }
                        None => return Err(OptimError::FourierWithoutFrequency),
                    }
                }
                Some(series)
            }
        };
        let quad = setup.quadrature.nodes_on(0.0, l);
        let colloc = (1..=n)
            .map(|i| {
                let th = (2 * i - 1) as f64 * std::f64::consts::PI / (2 * n) as f64;
                0.5 * l * (1.0 - th.cos())
            })
            .collect();
        let sigma_k = oham_model::sgn(setup.start.x0);
        let pmax = RESOLUTION_FACTOR * setup.quadrature.len() as f64 / l;
        let upper = kinds
            .iter()
            .map(|k| if is_log(*k) { pmax } else { f64::INFINITY })
            .collect();
        Ok(Self {
            setup,
            ansatz,
            upper,
            kinds,
            freq_index,
            quad,
            colloc,
            sgn_series,
            sigma_k,
            forced,
        })
    }

    /// Number of free parameters.
    pub fn n_params(&self) -> usize {
        self.kinds.len()
    }

    /// Length of the criterion's residual vector: quadrature nodes (least squares), free
    /// parameters (collocation, Galerkin).
    pub fn n_residuals(&self) -> usize {
        match self.setup.criterion {
            Criterion::LeastSquares => self.quad.len(),
            Criterion::Collocation | Criterion::Galerkin => self.n_params(),
        }
    }

    /// The setup.
    pub fn setup(&self) -> &SegmentSetup<L> {
        &self.setup
    }

    /// Parameter kinds.
    pub fn kinds(&self) -> &[ParamKind] {
        &self.kinds
    }

    /// Upper bound of every parameter: `∞` for a coefficient, `p_max = κ N / L` for a rate or
    /// frequency (`κ =` [`RESOLUTION_FACTOR`] `= 0.25`, `N` quadrature nodes on the segment of
    /// length `L`, so `p_max` times the mean node spacing is `κ`). A parameter vector at or
    /// above the bound is refused like a non-finite residual (the solver rejects the step).
    ///
    /// Why: without it the least-squares fit exploits what the rule cannot see. A decay
    /// `e^{−λs}` with `λ ≫ N/L` is a boundary layer that falls between the nodes; in trials on
    /// the paper's case the multistart found `λ ≈ 5e36`, `ω → 0` — a constant after an
    /// invisible jump — with a quadrature `J ≈ 1e-21` and an error of 3 against the true
    /// solution.
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// Whether `p` is below the resolution bounds.
    fn in_bounds(&self, p: &[f64]) -> bool {
        p.iter().zip(&self.upper).all(|(v, hi)| v < hi)
    }

    /// Internal coordinates of ansatz parameters (see [`to_internal`]).
    pub fn to_internal(&self, p: &[f64]) -> Vec<f64> {
        to_internal(&self.kinds, p)
    }

    /// Ansatz parameters of internal coordinates (see [`to_params`]).
    pub fn to_params(&self, u: &[f64]) -> Vec<f64> {
        to_params(&self.kinds, u)
    }

    /// `σ(s)` and, for the Fourier rule with a free frequency, `∂σ/∂ω`.
    fn sign_term(&self, p: &[f64], s: f64, dx: f64) -> (f64, f64) {
        match &self.sgn_series {
            None => (oham_model::sgn(dx), 0.0),
            Some(series) => {
                let w = match self.freq_index {
                    Some(i) => p[i],
                    None => self.setup.fourier_omega.unwrap_or(1.0),
                };
                let mut val = 0.0;
                let mut dval = 0.0;
                for (h, b) in series.terms() {
                    let h = h as f64;
                    val += b * (h * w * s).cos();
                    dval -= b * h * s * (h * w * s).sin();
                }
                (-self.sigma_k * val, -self.sigma_k * dval)
            }
        }
    }

    /// Residual `R(s)` of (29) for a jet with in-segment memory, with `σ(s)` and `∂σ/∂ω`.
    fn r_of(&self, p: &[f64], s: f64, j: &Jet) -> (f64, f64, f64) {
        let pm = &self.setup.params;
        let y = self.setup.y0 * (-pm.mu() * s).exp() + j.memory;
        let (sig, dsig) = self.sign_term(p, s, j.dx);
        let full = Jet { memory: y, ..*j };
        let r = pm.residual_with_sign(&full, sig);
        // The forced eq. (29) + F: R = (29)'s residual − F(t_k + s).
        let r = if self.forced {
            r - self.setup.forcing.eval(self.setup.t_start + s)
        } else {
            r
        };
        (r, sig, dsig)
    }

    /// The full jet at local time `s` (history memory added) for ansatz parameters `p`.
    ///
    /// # Errors
    /// Whatever the ansatz reports.
    pub fn jet(&self, p: &[f64], s: f64) -> Result<Jet, OptimError> {
        let mut j = self.ansatz.eval(&self.setup.start, p, s)?;
        j.memory += self.setup.y0 * (-self.setup.params.mu() * s).exp();
        Ok(j)
    }

    /// `J = ∫0^L R² ds` at ansatz parameters `p` (the least-squares functional (25), whatever
    /// the criterion). `NaN` if the ansatz refuses `p`.
    pub fn cost_at_params(&self, p: &[f64]) -> f64 {
        let Some(jets) = self.jets(p, &self.quad) else {
            return f64::NAN;
        };
        let mut sum = 0.0;
        for (&(s, w), j) in self.quad.iter().zip(&jets) {
            let (r, _, _) = self.r_of(p, s, j);
            sum += w * r * r;
        }
        sum
    }

    /// The criterion's residual vector at internal coordinates `u`, written into `out`
    /// (`out.len() == n_residuals()`). Returns `false` (and fills `NaN`) if the ansatz refuses
    /// the parameters — the solver treats that as a non-finite residual.
    ///
    /// Slices of the wrong length (`u.len() != n_params()` or `out.len() != n_residuals()`) are
    /// refused the same way, never indexed out of bounds.
    pub fn residuals(&self, u: &[f64], out: &mut [f64]) -> bool {
        if u.len() != self.n_params() || out.len() != self.n_residuals() {
            out.iter_mut().for_each(|v| *v = f64::NAN);
            return false;
        }
        let p = to_params(&self.kinds, u);
        if !self.in_bounds(&p) {
            out.iter_mut().for_each(|v| *v = f64::NAN);
            return false;
        }
        let ok = match self.setup.criterion {
            Criterion::LeastSquares => self.fill(&p, &self.quad, true, out, None),
            Criterion::Collocation => {
                let pts: Vec<(f64, f64)> = self.colloc.iter().map(|&s| (s, 1.0)).collect();
                self.fill(&p, &pts, false, out, None)
            }
            Criterion::Galerkin => self.galerkin(&p, out),
        };
        if !ok {
            out.iter_mut().for_each(|v| *v = f64::NAN);
        }
        ok
    }

    /// The ansatz's jets at the points (one batch evaluation); `None` if it refuses `p`.
    fn jets(&self, p: &[f64], pts: &[(f64, f64)]) -> Option<Vec<Jet>> {
        let s: Vec<f64> = pts.iter().map(|&(s, _)| s).collect();
        let mut jets = vec![Jet::default(); s.len()];
        self.ansatz
            .eval_many(&self.setup.start, p, &s, &mut jets)
            .ok()
            .map(|()| jets)
    }

    /// The ansatz's jets and gradients at the points (one batch evaluation; `grads` row-major,
    /// `n` per point); `None` if it refuses `p`.
    fn jets_grads(&self, p: &[f64], pts: &[(f64, f64)]) -> Option<(Vec<Jet>, Vec<Jet>)> {
        let s: Vec<f64> = pts.iter().map(|&(s, _)| s).collect();
        let mut jets = vec![Jet::default(); s.len()];
        let mut grads = vec![Jet::default(); s.len() * self.n_params()];
        self.ansatz
            .eval_grad_many(&self.setup.start, p, &s, &mut jets, &mut grads)
            .ok()
            .map(|()| (jets, grads))
    }

    /// Residuals `√w R` (or `R`) at points, and optionally the Jacobian rows (column-major
    /// `jac`, leading dimension `out.len()`).
    fn fill(
        &self,
        p: &[f64],
        pts: &[(f64, f64)],
        sqrt_w: bool,
        out: &mut [f64],
        jac: Option<&mut [f64]>,
    ) -> bool {
        let batch = if jac.is_some() {
            self.jets_grads(p, pts)
        } else {
            self.jets(p, pts).map(|j| (j, Vec::new()))
        };
        let Some((jets, grads)) = batch else {
            return false;
        };
        self.fill_from(p, pts, sqrt_w, (&jets, &grads), out, jac);
        true
    }

    /// [`Self::fill`] from the ansatz's `(jets, gradients)` at the points, as
    /// [`Self::jets_grads`] returns them (the gradients are read only with `jac`).
    fn fill_from(
        &self,
        p: &[f64],
        pts: &[(f64, f64)],
        sqrt_w: bool,
        (jets, grads): (&[Jet], &[Jet]),
        out: &mut [f64],
        mut jac: Option<&mut [f64]>,
    ) {
        let n = self.n_params();
        let m = pts.len();
        let pm = &self.setup.params;
        for (i, (&(s, w), &j)) in pts.iter().zip(jets).enumerate() {
            let sw = if sqrt_w { w.sqrt() } else { 1.0 };
            let (r, sig, dsig) = self.r_of(p, s, &j);
            out[i] = sw * r;
            if let Some(jac) = jac.as_deref_mut() {
                let grad = &grads[i * n..(i + 1) * n];
                // ∂R/∂p = m_e ∂x̄'' + 2c ∂m + g'(x̄) ∂x̄ + (c0 + φ'(|x̄'|)) ∂x̄', the law's
                // first variation of (29) (DamperLaw::residual_variation).
                let dx_coef = pm.restoring_slope(j.x);
                // With the exact sgn, ∂(φ(|x̄'|)σ)/∂x̄' = φ'; with a Fourier σ that does not
                // follow x̄', it is φ'(|x̄'|) sgn(x̄') σ.
                let v_coef = if self.sgn_series.is_some() && j.dx != 0.0 {
                    pm.viscous() + pm.friction_slope(j.dx.abs()) * oham_model::sgn(j.dx) * sig
                } else {
                    pm.residual_velocity_slope(j.dx)
                };
                for (k, g) in grad.iter().enumerate() {
                    let mut d = pm.residual_variation(dx_coef, v_coef, g);
                    if Some(k) == self.freq_index {
                        d += pm.friction(j.dx.abs()) * dsig;
                    }
                    let chain = if is_log(self.kinds[k]) { p[k] } else { 1.0 };
                    jac[k * m + i] = sw * d * chain;
                }
            }
        }
    }

    /// Galerkin residuals `g_j = ∫ R ∂x̄/∂u_j`.
    fn galerkin(&self, p: &[f64], out: &mut [f64]) -> bool {
        let n = self.n_params();
        out.iter_mut().for_each(|v| *v = 0.0);
        let Some((jets, grads)) = self.jets_grads(p, &self.quad) else {
            return false;
        };
        for (i, (&(s, w), j)) in self.quad.iter().zip(&jets).enumerate() {
            let grad = &grads[i * n..(i + 1) * n];
            let (r, _, _) = self.r_of(p, s, j);
            for (k, g) in grad.iter().enumerate() {
                let chain = if is_log(self.kinds[k]) { p[k] } else { 1.0 };
                out[k] += w * r * g.x * chain;
            }
        }
        true
    }

    /// The magnitude `T(s) = m_e|x̄''| + 2c|y| + c0|x̄'| + (|x̄| + |α||x̄|³ + |f0|) + φ(|x̄'|)|σ|`
    /// (`+ |F(t_k + s)|` under forcing) of the terms of `R(s)` at local time `s`: the scale
    /// against which a residual is small.
    fn term_scale(&self, p: &[f64], s: f64, j: &Jet) -> f64 {
        let pm = &self.setup.params;
        let y = self.setup.y0 * (-pm.mu() * s).exp() + j.memory;
        let (sig, _) = self.sign_term(p, s, j.dx);
        let scale = pm.mass() * j.ddx.abs()
            + 2.0 * pm.c() * y.abs()
            + pm.viscous() * j.dx.abs()
            + pm.restoring_magnitude(j.x)
            + pm.friction(j.dx.abs()) * sig.abs();
        if self.forced {
            scale + self.setup.forcing.eval(self.setup.t_start + s).abs()
        } else {
            scale
        }
    }

    /// Whether ansatz parameters `p` with criterion cost `criterion_cost = ‖r‖²` solve a square
    /// criterion (collocation, Galerkin): `‖r‖ ≤ ROOT_REL · S`, with `S` the same norm taken of
    /// the magnitudes of the terms instead of their sum — `S² = Σ_i T(s_i)²` over the collocation
    /// points; `S² = Σ_j (Σ_i w_i T(s_i) |∂x̄/∂u_j(s_i)|)²` for Galerkin. A root computed in
    /// floating point sits at `‖r‖ ≈ ε·S`; a local minimum of `‖r‖²` that is not a root sits
    /// orders of magnitude above `ROOT_REL · S` (measured on the paper's steps: `‖r‖/S` between
    /// 1e-4 and 1e-2). For least squares, `false` (the criterion has no root to reach; see
    /// [`crate::FittedSegment::solved`]).
    pub fn is_root(&self, p: &[f64], criterion_cost: f64) -> bool {
        if !criterion_cost.is_finite() {
            return false;
        }
        let n = self.n_params();
        let scale2 = match self.setup.criterion {
            Criterion::LeastSquares => return false,
            Criterion::Collocation => {
                let mut sum = 0.0;
                for &s in &self.colloc {
                    let Ok(j) = self.ansatz.eval(&self.setup.start, p, s) else {
                        return false;
                    };
                    sum += self.term_scale(p, s, &j).powi(2);
                }
                sum
            }
            Criterion::Galerkin => {
                let mut grad = vec![Jet::default(); n];
                let mut col = vec![0.0; n];
                for &(s, w) in &self.quad {
                    let Ok(j) = self.ansatz.eval_grad(&self.setup.start, p, s, &mut grad) else {
                        return false;
                    };
                    let t = self.term_scale(p, s, &j);
                    for (k, g) in grad.iter().enumerate() {
                        let chain = if is_log(self.kinds[k]) { p[k] } else { 1.0 };
                        col[k] += w * t * (g.x * chain).abs();
                    }
                }
                col.iter().map(|c| c * c).sum()
            }
        };
        criterion_cost.sqrt() <= ROOT_REL * scale2.sqrt()
    }

    /// The criterion's Jacobian `∂r/∂u` at `u`, column-major into `jac` (`n_residuals × n`).
    ///
    /// Least squares and collocation: analytic, from the ansatz's `∂Jet/∂p` —
    /// `∂R/∂p = m_e ∂x̄'' + 2c ∂m + g'(x̄) ∂x̄ + (c0 + φ'(|x̄'|)) ∂x̄' (+ φ ∂σ/∂ω for the
    /// Fourier rule)`, times `p_j` for a log-parameter. Galerkin: analytic except the second
    /// derivatives of `x̄` along the log-parameters, which are central differences of the
    /// analytic `∂x̄/∂u` (the trait supplies no second derivatives; those between two
    /// coefficients are 0): 5 gradient passes over the nodes for `λ, ω` (one at `u`, which
    /// also gives `∂R/∂u`, and two per log-parameter), where central differences of the whole
    /// Galerkin residual took `2n`.
    /// Returns `false` if the ansatz refuses the parameters.
    ///
    /// Slices of the wrong length (`u.len() != n_params()` or
    /// `jac.len() != n_residuals() × n_params()`) are refused, never indexed out of bounds.
    pub fn jacobian(&self, u: &[f64], jac: &mut [f64]) -> bool {
        if u.len() != self.n_params() || jac.len() != self.n_residuals() * self.n_params() {
            jac.iter_mut().for_each(|v| *v = f64::NAN);
            return false;
        }
        let p = to_params(&self.kinds, u);
        if !self.in_bounds(&p) {
            jac.iter_mut().for_each(|v| *v = f64::NAN);
            return false;
        }
        let m = self.n_residuals();
        let mut out = vec![0.0; m];
        match self.setup.criterion {
            Criterion::LeastSquares => self.fill(&p, &self.quad, true, &mut out, Some(jac)),
            Criterion::Collocation => {
                let pts: Vec<(f64, f64)> = self.colloc.iter().map(|&s| (s, 1.0)).collect();
                self.fill(&p, &pts, false, &mut out, Some(jac))
            }
            Criterion::Galerkin => self.galerkin_jacobian(u, &p, jac),
        }
    }

    /// `G_{ij} = ∂x̄/∂u_j (s_i)` at the quadrature nodes (row-major, `nodes × n`), chain rule
    /// for log-parameters included.
    fn x_gradients(&self, p: &[f64], out: &mut [f64]) -> bool {
        let Some((_, grads)) = self.jets_grads(p, &self.quad) else {
            return false;
        };
        self.x_gradients_from(p, &grads, out);
        true
    }

    /// [`Self::x_gradients`] from the ansatz's gradients at the quadrature nodes.
    fn x_gradients_from(&self, p: &[f64], grads: &[Jet], out: &mut [f64]) {
        let n = self.n_params();
        for i in 0..self.quad.len() {
            let grad = &grads[i * n..(i + 1) * n];
            for (k, g) in grad.iter().enumerate() {
                let chain = if is_log(self.kinds[k]) { p[k] } else { 1.0 };
                out[i * n + k] = g.x * chain;
            }
        }
    }

    /// The Galerkin Jacobian `∂g_j/∂u_k = Σ_i w_i (∂R_i/∂u_k G_{ij} + R_i ∂²x̄/∂u_j∂u_k (s_i))`.
    ///
    /// `∂R/∂u` is the analytic least-squares Jacobian. `x̄` is linear in its coefficients (the
    /// [`ParamKind::Coefficient`] contract), so the second derivatives between two coefficients
    /// vanish exactly; the others are central differences of the analytic `G` along the
    /// log-parameters only (step `1e-6·max(1, |u_q|)`), by symmetry of mixed partials.
    fn galerkin_jacobian(&self, u: &[f64], p: &[f64], jac: &mut [f64]) -> bool {
        let n = self.n_params();
        let nq = self.quad.len();
        // one batch evaluation at `p` serves both ∂R/∂u and G
        let Some((jets, grads)) = self.jets_grads(p, &self.quad) else {
            return false;
        };
        let mut r = vec![0.0; nq];
        let mut dr = vec![0.0; nq * n];
        self.fill_from(p, &self.quad, false, (&jets, &grads), &mut r, Some(&mut dr));
        let mut g0 = vec![0.0; nq * n];
        self.x_gradients_from(p, &grads, &mut g0);
        // hess[q]: ∂G_{ij}/∂u_q for every log-parameter q (row-major, nodes × n).
        let mut hess: Vec<Option<Vec<f64>>> = vec![None; n];
        let (mut gp, mut gm) = (vec![0.0; nq * n], vec![0.0; nq * n]);
        let mut up = u.to_vec();
        for q in (0..n).filter(|&q| is_log(self.kinds[q])) {
            let h = 1e-6 * u[q].abs().max(1.0);
            up[q] = u[q] + h;
            let ok1 = self.x_gradients(&to_params(&self.kinds, &up), &mut gp);
            up[q] = u[q] - h;
            let ok2 = self.x_gradients(&to_params(&self.kinds, &up), &mut gm);
            up[q] = u[q];
            if !(ok1 && ok2) {
                return false;
            }
            hess[q] = Some(
                gp.iter()
                    .zip(&gm)
                    .map(|(a, b)| (a - b) / (2.0 * h))
                    .collect(),
            );
        }
        for k in 0..n {
            for j in 0..n {
                let second = hess[k]
                    .as_ref()
                    .map(|hq| (hq, j))
                    .or_else(|| hess[j].as_ref().map(|hq| (hq, k)));
                let mut sum = 0.0;
                for (i, &(_, w)) in self.quad.iter().enumerate() {
                    let mut d = dr[k * nq + i] * g0[i * n + j];
                    if let Some((hq, col)) = second {
                        d += r[i] * hq[i * n + col];
                    }
                    sum += w * d;
                }
                jac[k * n + j] = sum;
            }
        }
        true
    }
}

/// `J = ∫_a^b R² dt` (eq. (25)) of any candidate whose [`Jet`] carries its full memory (history
/// included), by the composite rule `quad`, with `sgn(x')` per `sgn`.
///
/// Used to score the paper's printed formulas (41)–(43) with the same functional as our fits.
/// With [`SgnRule::Fourier`](crate::SgnRule::Fourier) the phase `ω (t − a)` and sign `sgn(x(a))` of the rule need a
/// frequency a bare candidate cannot supply: this function then returns `NaN`; use
/// [`cost_of_candidate_fourier`]. For `b < a` the integral is oriented (negative weights).
pub fn cost_of_candidate<L: DamperLaw + ?Sized>(
    params: &L,
    cand: &impl Candidate,
    a: f64,
    b: f64,
    quad: &Quadrature,
    sgn: SgnRule,
) -> f64 {
    match sgn {
        SgnRule::Exact => quad.integrate(a, b, |t| {
            let r = oham_model::residual(params, &cand.jet(t));
            r * r
        }),
        SgnRule::Fourier(_) => f64::NAN,
    }
}

/// As [`cost_of_candidate`] with the Fourier rule: `sgn(x')` replaced by
/// `−sgn(x(a)) · S_n(ω (t − a))`, `S_n` the `n`-term series of `sgn(cos θ)` (see
/// [`SgnRule::Fourier`](crate::SgnRule::Fourier)). `NaN` for `n = 0`.
pub fn cost_of_candidate_fourier<L: DamperLaw + ?Sized>(
    params: &L,
    cand: &impl Candidate,
    a: f64,
    b: f64,
    quad: &Quadrature,
    n: usize,
    omega: f64,
) -> f64 {
    let Ok(series) = SgnSeries::new(n) else {
        return f64::NAN;
    };
    let sigma = oham_model::sgn(cand.jet(a).x);
    quad.integrate(a, b, |t| {
        let s = -sigma * series.eval(omega * (t - a));
        let r = oham_model::residual_with_sign(params, &cand.jet(t), s);
        r * r
    })
}
