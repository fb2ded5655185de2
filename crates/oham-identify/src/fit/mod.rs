//! Variable projection (Golub–Pereyra): the linear parameters are eliminated by bounded
//! linear least squares ([`crate::linear`]), the nonlinear ones minimise the projected
//! residual with the project's Levenberg–Marquardt ([`oham_optim::least_squares`]) from
//! several deterministic starts.
//!
//! **The projected functional.** For nonlinear parameters `θ`, `p*(θ)` solves
//! `min_{p ≥ bounds} ‖F − F_fixed(θ) − A(θ) p‖` over the scored samples; the residual is
//! `r(θ) = (F − F_fixed(θ) − A(θ) p*(θ)) / max|F|`. Nonlinear parameters are positive and
//! optimised as `ln θ`; a floor `θ ≥ 10⁻¹² θ_start` stands for the bound 0 (a parameter on
//! the floor is reported at its bound). The Jacobian of `r` is Golub–Pereyra's, from the
//! states' exact sensitivities (duals), by central differences in `ln θ` (step `10⁻⁶`) only
//! where the columns are nearly dependent.
//! **Starts:** every start runs [`FitSettings::screen_iters`] iterations
//! ([`FitSettings::screen_iters_one`] for one nonlinear parameter — by default none: the starts
//! are ranked by their cost —, [`FitSettings::screen_iters_wide`] for more than three); the best
//! of them (lowest cost, ties to the first) continues to convergence or the iteration limit.
//!
//! **Standard errors** are those of the full nonlinear least-squares problem at the optimum:
//! `cov = s² (JᵀJ)⁻¹`, `s² = SSR/(N − k)`, with `J` the Jacobian of the model force with
//! respect to all `k` parameters in natural units (columns `A_j` for the linear ones, the
//! states' exact sensitivities for the nonlinear ones) over the `N` scored samples,
//! parameters at a bound left out (they get no standard error). This assumes independent,
//! equal-variance errors in `F` only: the lag-1 autocorrelation of the residual is reported
//! because a law that misses structure leaves correlated residuals, and then the errors are
//! too small. Beside them, **robust standard errors** (`Estimate::robust_std_error`): the
//! sandwich `(JᵀJ)⁺ Ω (JᵀJ)⁺` with `Ω` the long-run covariance of the scores `J_tᵀ r_t` by
//! overlapping batch means with Andrews' bandwidth (`errors::hac_sum_variance`), consistent
//! under autocorrelated and heteroscedastic errors in `F`. Both rest on the linearisation,
//! which is **checked against the cost** for laws with nonlinear parameters: moving all
//! parameters one standard error of `j` along `C e_j` must raise the sum of squares by `s²`;
//! the ratio of the actual rise to that is `Estimate::curvature` (κ). Below
//! [`CURVATURE_FLOOR`] parameter `j` loses both errors: they are more than ten times too small
//! (e.g. Bouc–Wen with `n < 1`, whose discrete sensitivities through `|z|^{n−1}` reach 1e72
//! where `z` crosses zero and claim errors of 1e-71), or the fit is no minimum along that
//! direction (κ ≤ 0). Above [`CURVATURE_CEILING`] the cost is a curved valley; the error
//! stands (it errs on the large side along the line) and the report prints κ beside it.

use crate::data::Measurement;
use crate::dual::{Dual, Real};
use crate::error::IdentifyError;
use crate::laws::{Col, Columns, LawKind, LawSpec, ParamInfo, Pre};
use crate::linear::{BoundedLs, Known, Triangular, bounded_ls_qr, bounded_ls_r, dot};
use crate::scores::{Scores, Search};

mod curvature;
mod errors;
use argmin::core::{Error as ArgminError, Jacobian, Operator};
use curvature::curvature_ratios;
pub use curvature::{CURVATURE_CEILING, CURVATURE_FLOOR, curvature_holds};
pub(crate) use curvature::{covariance_lines, curvature_along, withdraw};
pub use errors::{NULL_WEIGHT, RANK_TOL};
use errors::{Optimum, standard_errors};
pub(crate) use errors::{Residual, estimable_errors};
use nalgebra::{DMatrix, DVector};
use oham_optim::{LocalSettings, Method, least_squares};
use std::borrow::Cow;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

/// One estimated parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Name.
    pub name: &'static str,
    /// Value in SI.
    pub value: f64,
    /// Standard error in SI (`None` at a bound or where the Jacobian is rank deficient):
    /// independent, equal-variance errors in `F`.
    pub std_error: Option<f64>,
    /// The autocorrelation- and heteroscedasticity-robust standard error in SI (the module
    /// docs; `None` where `std_error` is, and where the residual is correlated over more
    /// than a quarter of the record: too short a record for any estimate).
    pub robust_std_error: Option<f64>,
    /// Whether the value sits on its bound.
    pub at_bound: bool,
    /// The curvature ratio `κ` of the check of the standard error against the cost (the
    /// module docs): 1 where the cost is quadratic over one standard error; below
    /// [`CURVATURE_FLOOR`] the errors are withdrawn (`None`) and `κ` says why. `None` where
    /// not computed: a law linear in all its parameters (there `κ = 1` exactly), a parameter
    /// without an error, a noise-free record, a model that is not finite one error away.
    pub curvature: Option<f64>,
}

impl Estimate {
    /// Whether the data do not determine this parameter: no standard error although it is
    /// not at a bound and its error was not withdrawn by the curvature check (the rule of
    /// the module docs, *Standard errors*).
    pub fn unidentifiable(&self) -> bool {
        self.std_error.is_none() && !self.at_bound && !self.linearisation_fails()
    }

    /// Whether the standard error was withdrawn because the cost rises far less over it
    /// than the linearisation says (`curvature` below [`CURVATURE_FLOOR`]).
    pub fn linearisation_fails(&self) -> bool {
        self.curvature.is_some_and(|k| !curvature_holds(k))
    }
}

/// The fit of one law to one measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct LawFit {
    /// The law.
    pub spec: LawSpec,
    /// Nonlinear values (SI).
    pub theta: Vec<f64>,
    /// Linear values (SI).
    pub lin: Vec<f64>,
    /// Every parameter: nonlinear first, then linear.
    pub estimates: Vec<Estimate>,
    /// The scores over the scored window (NRMSE: RMSE / max|F|).
    pub scores: Scores,
    /// How the search went.
    pub search: Search,
    /// The model force along the whole record (N).
    pub model: Vec<f64>,
}

/// Settings of a law fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitSettings {
    /// The local solver's settings (`max_iters` the limit of the final run; default the
    /// trust-region method with Moré's scaling, `Method::TrustRegion`: on `data/mr-rig` it
    /// reaches Gamota–Filisko's lower minimum and converges Bouc–Wen where the
    /// Levenberg–Marquardt default ran to the cap, docs/identify.md). Its stall window is on:
    /// a fit whose sum of squares fell by at most `10⁻⁷` of itself over the last 20 accepted
    /// steps stops as not converged (`Termination::Stalled`) — for records of thousands of
    /// samples a change of `χ² = SSR/s²` of a few ten-thousandths, far inside any parameter's
    /// one-standard-error region (`Δχ² = 1`); the fits that converge end before it.
    pub lm: LocalSettings,
    /// Iterations every start runs before the best one continues (default 2), for laws with
    /// two or three nonlinear parameters; 0 ranks the starts by their cost alone.
    pub screen_iters: u64,
    /// The same for laws with one nonlinear parameter (default 0: the starts are ranked by
    /// their cost; on `data/mr-rig` and the example rig this reaches the optima of two
    /// screening iterations with 40 % fewer evaluations, docs/identify.md).
    pub screen_iters_one: u64,
    /// The same for laws with more (default 30: Gamota–Filisko's five are weakly determined;
    /// two iterations pick a worse start on `data/mr-rig`, and twelve, on synthetic
    /// Gamota–Filisko records, continued a start into a second basin — `k1 ≈ k2`, `c1` twice
    /// the truth, a sum of squares 3–8 % above the truth's — in half of 16 noise draws; thirty
    /// reach the truth's basin in all 16, test `gamota_filisko_round_trip`).
    pub screen_iters_wide: u64,
}

impl Default for FitSettings {
    fn default() -> Self {
        let lm = LocalSettings {
            max_iters: 200,
            ftol: 1e-12,
            xtol: 1e-10,
            gtol: 1e-10,
            geodesic: false,
            method: Method::TrustRegion,
            stall_window: 20,
            stall_rtol: 1e-7,
            ..LocalSettings::default()
        };
        FitSettings {
            lm,
            screen_iters: 2,
            screen_iters_one: 0,
            screen_iters_wide: 30,
        }
    }
}

/// The projected problem on one measurement.
#[derive(Clone, Copy)]
struct Projected<'a> {
    m: &'a Measurement,
    spec: LawSpec,
    floors: &'a [f64],
    nonneg: &'a [bool],
    scale: f64,
    evals: &'a AtomicU64,
    pre: &'a Pre,
    /// The products of the columns that do not depend on θ (and with `F` where nothing is
    /// fixed), formed at the first evaluation.
    known: &'a OnceLock<Known>,
}

/// One evaluation's linear solve: the solution, the passive columns and their factor (`R`
/// alone, or the thin QR where the Jacobian needs `Q`).
type Solve<F> = (BoundedLs, Vec<usize>, Option<F>);

/// A bounded linear solver of [`crate::linear`]: [`bounded_ls_r`] or [`bounded_ls_qr`], with
/// the products known beforehand.
type InnerSolver<F> = fn(&[&[f64]], &[f64], &[bool], &Known) -> Solve<F>;

impl<'a> Projected<'a> {
    fn theta(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(self.floors)
            .map(|(&v, &fl)| v.max(fl).exp())
            .collect()
    }

    /// The scored rows.
    fn rows(&self) -> std::ops::Range<usize> {
        self.m.scored_from..self.m.t.len()
    }

    /// `F − F_fixed` over the scored rows (borrowed from the record where nothing is fixed).
    fn target<T: Real>(&self, c: &Columns<'_, T>) -> Cow<'a, [f64]> {
        let rows = self.rows();
        if c.fixed.is_empty() {
            Cow::Borrowed(&self.m.f[rows])
        } else {
            Cow::Owned(rows.map(|i| self.m.f[i] - c.fixed[i].val()).collect())
        }
    }

    /// The bounded linear solve by `inner` on the scored rows of `c`'s values; with
    /// `residual`, the residual `F − F_fixed − A p` (unscaled) beside it (else empty).
    fn project<T: Real, F>(
        &self,
        c: &Columns<'_, T>,
        inner: InnerSolver<F>,
        residual: bool,
    ) -> (Solve<F>, Vec<f64>) {
        let rows = self.rows();
        let owned: Vec<Option<Vec<f64>>> = c
            .cols
            .iter()
            .map(|col| match col {
                Col::Param(p) if T::as_values(p).is_none() => {
                    Some(p[rows.clone()].iter().map(|d| d.val()).collect())
                }
                _ => None,
            })
            .collect();
        let cols: Vec<&[f64]> = c
            .cols
            .iter()
            .zip(&owned)
            .map(|(col, o)| match (col, o) {
                (_, Some(v)) => v.as_slice(),
                (Col::Data(d), None) => &d[rows.clone()],
                (Col::Param(p), None) => T::as_values(p).map_or(&[][..], |v| &v[rows.clone()]),
            })
            .collect();
        let target = self.target(c);
        let known = self.known.get_or_init(|| {
            let fixed: Vec<bool> = c.cols.iter().map(|c| matches!(c, Col::Data(_))).collect();
            Known::of(&cols, &fixed, c.fixed.is_empty().then_some(&target[..]))
        });
        let solve = inner(&cols, &target, self.nonneg, known);
        if !residual {
            return (solve, Vec::new());
        }
        let mut r = target.into_owned();
        for (col, &p) in cols.iter().zip(&solve.0.p) {
            if p != 0.0 {
                for (ri, a) in r.iter_mut().zip(col.iter()) {
                    *ri -= p * a;
                }
            }
        }
        (solve, r)
    }

    /// The columns at `theta`, the linear solution, and the triangular factor of its free
    /// (passive) columns on the scored rows (`None` where they are nearly dependent).
    fn solve(&self, theta: &[f64]) -> (Columns<'a, f64>, BoundedLs, Option<Triangular>) {
        self.evals.fetch_add(1, Ordering::Relaxed);
        let c = self.spec.columns(self.m, theta, self.pre);
        let ((s, _, tri), _) = self.project(&c, bounded_ls_r, false);
        (c, s, tri)
    }

    fn residual(&self, u: &[f64]) -> Vec<f64> {
        self.evals.fetch_add(1, Ordering::Relaxed);
        let theta = self.theta(u);
        let c = self.spec.columns(self.m, &theta, self.pre);
        let (_, mut r) = self.project(&c, bounded_ls_r, true);
        let inv = 1.0 / self.scale;
        for v in &mut r {
            *v *= inv;
        }
        r
    }

    /// The Jacobian of the projected residual in `u = ln θ` from the states' exact
    /// sensitivities (duals, [`crate::dual`]) and the derivative of the projection
    /// (Golub–Pereyra): with `b = F − F_fixed`, `p = A⁺ b`, `r = b − A p`,
    ///
    /// ```text
    /// ∂r/∂u_k = −P⊥ (∂F_fixed/∂u_k + ∂A/∂u_k p) − (A⁺)ᵀ (∂A/∂u_k)ᵀ r,
    /// ```
    ///
    /// `P⊥ = I − QQᵀ` and `(A⁺)ᵀ = Q R⁻ᵀ` from the thin QR of the passive columns (the
    /// columns at a bound are fixed at 0: the derivative of the locally active problem).
    /// Kaufman's approximation drops the second term; it is kept here, at the cost of one
    /// triangular solve. `None` where the columns are nearly dependent (then the caller
    /// differentiates numerically).
    fn jacobian_exact<const N: usize>(&self, u: &[f64]) -> Option<DMatrix<f64>> {
        self.evals.fetch_add(1, Ordering::Relaxed);
        let theta: Vec<Dual<N>> = u
            .iter()
            .zip(self.floors)
            .enumerate()
            .map(|(k, (&v, &fl))| {
                let th = v.max(fl).exp();
                Dual::var(th, k, if v >= fl { th } else { 0.0 })
            })
            .collect();
        let c = self.spec.columns(self.m, &theta, self.pre);
        let ((s, passive, qr), r) = self.project(&c, bounded_ls_qr, true);
        let qr = qr?;
        let rows = self.rows();
        let nr = rows.len();
        let mut jac = DMatrix::zeros(nr, N);
        let mut g = vec![0.0; nr];
        // The passive columns that depend on θ: (position among the passive, column, values
        // on the scored rows).
        let params: Vec<(usize, usize, &[Dual<N>])> = passive
            .iter()
            .enumerate()
            .filter_map(|(pos, &j)| match &c.cols[j] {
                Col::Param(p) => Some((pos, j, &p[rows.clone()])),
                Col::Data(_) => None,
            })
            .collect();
        let fixed = (!c.fixed.is_empty()).then(|| &c.fixed[rows.clone()]);
        let mut dk = vec![0.0; nr];
        let mut cv = vec![0.0; passive.len()];
        let inv = -1.0 / self.scale;
        for k in 0..N {
            // g = ∂F_fixed/∂u_k + Σ_j p_j ∂A_j/∂u_k (passive order), cv_j = s_j (∂A_j/∂u_k)ᵀ r.
            match fixed {
                Some(f) => g.iter_mut().zip(f).for_each(|(gi, fi)| *gi = fi.d[k]),
                None => g.fill(0.0),
            }
            for &(pos, j, p) in &params {
                dk.iter_mut().zip(p).for_each(|(d, pi)| *d = pi.d[k]);
                let pj = s.p[j];
                g.iter_mut().zip(&dk).for_each(|(gi, d)| *gi += pj * d);
                cv[pos] = qr.tri.scale[pos] * dot(&dk, &r);
            }
            qr.project_out(&mut g);
            if !params.is_empty() {
                let w = qr.tri.solve_rt(&cv);
                qr.add_q_times(&w, &mut g);
            }
            for (o, gi) in jac.column_mut(k).iter_mut().zip(&g) {
                *o = gi * inv;
            }
        }
        Some(jac)
    }

    /// Central differences, step 1e-6 in ln θ (forward ones stall LM near the optimum of
    /// the piecewise-smooth projected residual): the fallback where the columns are nearly
    /// dependent.
    fn jacobian_fd(&self, u: &[f64]) -> DMatrix<f64> {
        let n = u.len();
        let rows = self.m.scored();
        let mut jac = DMatrix::zeros(rows, n);
        for j in 0..n {
            central_difference_column(|w| self.residual(w), u, j, 1e-6, &mut jac);
        }
        jac
    }
}

/// Column `c` of the central-difference Jacobian of `residual` at `u` with step `h`:
/// `(r(u + h e_c) − r(u − h e_c)) / 2h`, into `jac` (the residual has `jac`'s rows).
pub(crate) fn central_difference_column(
    residual: impl Fn(&[f64]) -> Vec<f64>,
    u: &[f64],
    c: usize,
    h: f64,
    jac: &mut DMatrix<f64>,
) {
    let mut up = u.to_vec();
    let mut dn = u.to_vec();
    up[c] += h;
    dn[c] -= h;
    let (rp, rm) = (residual(&up), residual(&dn));
    for (i, (a, b)) in rp.iter().zip(&rm).enumerate() {
        jac[(i, c)] = (a - b) / (2.0 * h);
    }
}

impl Operator for Projected<'_> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, u: &DVector<f64>) -> Result<DVector<f64>, ArgminError> {
        Ok(DVector::from_vec(self.residual(u.as_slice())))
    }
}

impl Jacobian for Projected<'_> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, u: &DVector<f64>) -> Result<DMatrix<f64>, ArgminError> {
        let u = u.as_slice();
        let exact = match u.len() {
            1 => self.jacobian_exact::<1>(u),
            2 => self.jacobian_exact::<2>(u),
            3 => self.jacobian_exact::<3>(u),
            4 => self.jacobian_exact::<4>(u),
            5 => self.jacobian_exact::<5>(u),
            6 => self.jacobian_exact::<6>(u),
            _ => None,
        };
        Ok(exact.unwrap_or_else(|| self.jacobian_fd(u)))
    }
}

/// Scales of a record's scored window: `(max|F|, half the x range, max|v|, ω = 2πf)`.
fn scales(m: &Measurement) -> (f64, f64, f64, f64) {
    let r = m.scored_from..m.t.len();
    let (lo, hi) = extremes(&m.x[r.clone()], |v| v);
    let (_, vmax) = extremes(&m.v[r], f64::abs);
    (
        force_scale(m),
        (0.5 * (hi - lo)).max(f64::MIN_POSITIVE),
        vmax.max(f64::MIN_POSITIVE),
        2.0 * std::f64::consts::PI * m.frequency,
    )
}

/// `max|F|` over the scored window (the NRMSE's scale; the smallest positive number for a
/// zero record).
fn force_scale(m: &Measurement) -> f64 {
    let (_, fmax) = extremes(&m.f[m.scored_from..m.t.len()], f64::abs);
    fmax.max(f64::MIN_POSITIVE)
}

/// `(min, max)` of `g(x_i)` (the samples are finite: the reader's rule), with four
/// independent running extremes so that the loop has no chain of dependent comparisons.
fn extremes(x: &[f64], g: impl Fn(f64) -> f64) -> (f64, f64) {
    let mut lo = [f64::INFINITY; 4];
    let mut hi = [f64::NEG_INFINITY; 4];
    let chunks = x.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..4 {
            let v = g(c[k]);
            lo[k] = if v < lo[k] { v } else { lo[k] };
            hi[k] = if v > hi[k] { v } else { hi[k] };
        }
    }
    for &v in rest {
        let v = g(v);
        lo[0] = if v < lo[0] { v } else { lo[0] };
        hi[0] = if v > hi[0] { v } else { hi[0] };
    }
    (
        lo[0].min(lo[1]).min(lo[2].min(lo[3])),
        hi[0].max(hi[1]).max(hi[2].max(hi[3])),
    )
}

/// The deterministic starts of a law's nonlinear parameters (natural units), from the
/// record's scales.
pub fn starts(spec: &LawSpec, m: &Measurement) -> Vec<Vec<f64>> {
    starts_at(spec, scales(m))
}

/// [`starts`] from the record's [`scales`].
fn starts_at(spec: &LawSpec, (fmax, xa, vmax, omega): (f64, f64, f64, f64)) -> Vec<Vec<f64>> {
    let base: Vec<Vec<f64>> = match spec.kind {
        LawKind::Bingham | LawKind::Paper => vec![vec![]],
        LawKind::HerschelBulkley => vec![vec![0.7], vec![2.0], vec![6.0]],
        LawKind::BinghamBody => {
            let mut v = Vec::new();
            for k in [3.0, 30.0, 300.0] {
                for c0 in [0.05, 0.3] {
                    for fc in [0.3, 0.8] {
                        v.push(vec![k * fmax / xa, fc * fmax, c0 * fmax / vmax]);
                    }
                }
            }
            v
        }
        LawKind::GamotaFilisko => {
            let mut v = Vec::new();
            for k in [3.0, 30.0] {
                for c0 in [0.05, 0.3] {
                    let kk = k * fmax / xa;
                    v.push(vec![
                        kk,
                        kk,
                        0.1 * fmax / vmax,
                        c0 * fmax / vmax,
                        0.6 * fmax,
                    ]);
                }
            }
            v
        }
        LawKind::BoucWen => {
            let mut v = Vec::new();
            for n in [0.5, 1.0, 2.0] {
                for zs in [0.05, 0.3] {
                    let b = 0.5 / (zs * xa).powf(n);
                    v.push(vec![b, b, n]);
                }
            }
            v
        }
    };
    if spec.memory && spec.has_options() {
        let mut out = Vec::new();
        for b in &base {
            for f in [0.5, 3.0, 20.0] {
                let mut s = b.clone();
                s.push(f * omega);
                out.push(s);
            }
        }
        out
    } else {
        base
    }
}

/// Fit one law to one measurement (see the module docs).
///
/// # Errors
/// [`IdentifyError::TooFewSamples`] below 20 scored samples per parameter;
/// [`IdentifyError::Optim`] if the solver rejects its settings;
/// [`IdentifyError::NonFinite`] if no start gives a finite cost.
pub fn fit_law(
    m: &Measurement,
    spec: &LawSpec,
    settings: &FitSettings,
) -> Result<LawFit, IdentifyError> {
    let nl: Vec<ParamInfo> = spec.nonlinear();
    let li: Vec<ParamInfo> = spec.linear();
    let k = nl.len() + li.len();
    if m.scored() < 20 * k {
        return Err(IdentifyError::TooFewSamples {
            path: m.path.clone(),
            law: spec.label(),
            samples: m.scored(),
            parameters: k,
            needed: 20 * k,
        });
    }
    // (A law without nonlinear parameters has the one empty start: only `max|F|` needed.)
    let (fmax, all_starts) = if nl.is_empty() {
        (force_scale(m), vec![Vec::new()])
    } else {
        let sc = scales(m);
        (sc.0, starts_at(spec, sc))
    };
    let floors: Vec<f64> = all_starts[0]
        .iter()
        .map(|&v| (1e-12 * v).max(f64::MIN_POSITIVE).ln())
        .collect();
    let nonneg: Vec<bool> = li.iter().map(|p| p.nonneg).collect();
    let evals = AtomicU64::new(0);
    let pre = Pre::new(m, spec);
    let problem = Projected {
        m,
        spec: *spec,
        floors: &floors,
        nonneg: &nonneg,
        scale: fmax,
        evals: &evals,
        pre: &pre,
        known: &OnceLock::new(),
    };
    let mut best: Option<(f64, Vec<f64>, bool, u64)> = None;
    if nl.is_empty() {
        best = Some((0.0, vec![], true, 0));
    } else {
        let run = |u0: &[f64], max_iters: u64| {
            let lm = LocalSettings {
                max_iters,
                ..settings.lm
            };
            least_squares(problem, u0, &lm).map_err(|source| IdentifyError::Optim {
                law: spec.label(),
                source,
            })
        };
        let mut screened: Option<(f64, Vec<f64>, bool, u64)> = None;
        for s in &all_starts {
            let u0: Vec<f64> = s.iter().map(|v| v.ln()).collect();
            let screen = match nl.len() {
                1 => settings.screen_iters_one,
                2 | 3 => settings.screen_iters,
                _ => settings.screen_iters_wide,
            };
            if screen == 0 {
                // Ranked by the cost at the start alone (‖r‖², the solver's cost).
                let r = problem.residual(&u0);
                let cost = dot(&r, &r);
                if cost.is_finite() && screened.as_ref().is_none_or(|b| cost < b.0) {
                    screened = Some((cost, u0, false, 0));
                }
                continue;
            }
            let fit = run(&u0, screen)?;
            if fit.cost.is_finite() && screened.as_ref().is_none_or(|b| fit.cost < b.0) {
                screened = Some((
                    fit.cost,
                    fit.u,
                    fit.termination.converged(),
                    fit.stats.iterations,
                ));
            }
        }
        if let Some((cost, u, conv, its)) = screened {
            best = if conv {
                Some((cost, u, conv, its))
            } else {
                let fit = run(&u, settings.lm.max_iters)?;
                Some((
                    fit.cost,
                    fit.u,
                    fit.termination.converged(),
                    its + fit.stats.iterations,
                ))
            };
        }
    }
    let Some((_, u, lm_converged, iterations)) = best else {
        return Err(IdentifyError::NonFinite {
            path: m.path.clone(),
            law: spec.label(),
            stage: "every start",
        });
    };
    let theta = problem.theta(&u);
    let (columns, inner, inner_qr) = problem.solve(&theta);
    let evaluations = evals.load(Ordering::Relaxed);
    let lin = inner.p.clone();
    let model = columns.force(m, spec, &theta, &lin, &pre)?;
    if model.iter().any(|v| !v.is_finite()) {
        return Err(IdentifyError::NonFinite {
            path: m.path.clone(),
            law: spec.label(),
            stage: "model force at the optimum",
        });
    }
    let rows = m.scored_from..m.t.len();
    let resid: Vec<f64> = m.f[rows.clone()]
        .iter()
        .zip(&model[rows.clone()])
        .map(|(f, g)| f - g)
        .collect();
    let (scores, ssr) = Scores::with_ssr(&resid, &m.f[rows], fmax, 1.0, k);
    // At-bound flags: nonlinear on the floor, linear from the inner solver.
    let mut at_bound: Vec<bool> = u
        .iter()
        .zip(problem.floors)
        .map(|(v, fl)| *v <= fl + 1e-9)
        .collect();
    at_bound.extend(inner.at_bound.iter().copied());
    let optimum = Optimum {
        theta: &theta,
        lin: &lin,
        columns: &columns,
        at_bound: &at_bound,
        ssr,
        resid: &resid,
        inner_qr: inner_qr.as_ref(),
    };
    let mut std_errors = standard_errors(m, spec, &pre, &optimum, k);
    // (Linear in every parameter, the cost is quadratic: κ = 1 exactly.)
    let curvature = if theta.is_empty() {
        vec![None; k]
    } else {
        let s2 = ssr / (m.scored() - k) as f64;
        curvature_ratios(m, spec, &pre, &optimum, &model, &std_errors, s2)
    };
    withdraw(&mut std_errors, &curvature);
    let estimates = nl
        .iter()
        .chain(li.iter())
        .enumerate()
        .map(|(j, p)| Estimate {
            name: p.name,
            value: if j < theta.len() {
                theta[j]
            } else {
                lin[j - theta.len()]
            },
            std_error: std_errors.iid[j],
            robust_std_error: std_errors.robust[j],
            at_bound: at_bound[j],
            curvature: curvature[j],
        })
        .collect();
    Ok(LawFit {
        spec: *spec,
        theta,
        lin,
        estimates,
        scores,
        search: Search {
            converged: lm_converged && inner.converged,
            iterations,
            starts: if nl.is_empty() { 1 } else { all_starts.len() },
            evaluations,
        },
        model,
    })
}
