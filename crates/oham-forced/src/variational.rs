//! The monodromy matrix of the period map from the variational equations of system (29),
//! with saltation matrices at the stick–slip events.
//!
//! System (29) under the forcing, in its local form (`oham_model::system::rhs_forced`):
//!
//! ```text
//! slip (s = ±1):  x' = v,  m_e v' = F(t) − 2c y − c0 v − g(x) − φ(|v|) s,  y' = μ (v − y)
//! stick:          x' = 0,  v = 0,                                         y' = −μ y
//! ```
//!
//! with `F(t) = F cos(Ωt + φ)`. The derivative `M = ∂P_Ω/∂s` of the period map is the
//! product, in time order, of the pieces' transition matrices and the saltation matrices at
//! the mode changes of the reference [`Solution`] (the derivation is in `docs/forced.md`,
//! "The monodromy matrix by variational equations"):
//!
//! - **slip** piece: `Φ' = J(t) Φ`,
//!   `J = [[0, 1, 0], [−g'(x)/m_e, −(c0 + φ'(|v|))/m_e, −2c/m_e], [0, μ, −μ]]` along the
//!   reference, integrated by 4-stage Gauss–Legendre collocation (order 8);
//! - **stick** piece of length `Δ`: `Φ = diag(1, 0, e^{−μΔ})` (the break-away time depends on
//!   `(x, y)`, but the field does not jump there, so no term arises);
//! - **saltation** `S = I + (f⁺ − f⁻) nᵀ / (nᵀ f⁻ + ∂h/∂t)`: slip → stick at `v = 0`:
//!   `S = I − e_v e_vᵀ`; stick → slip (break-away): `S = I`; reversal slip `s` → slip `−s`:
//!   `S = diag(1, a⁺/a⁻, 1)` with `a^∓` the accelerations `v'` of the two modes at the event.
//!
//! The frequency derivative `∂P_Ω/∂Ω` is the same computation with a fourth column
//! `w = ∂z/∂Ω` driven by `∂F/∂Ω = −F t sin(Ωt + φ)` (`w' = J w + e_v ∂F/∂Ω / m_e`, `w(0) = 0`,
//! the same saltations: the events `v = 0` do not depend on `Ω`, and at the break-away the
//! field does not jump), plus the end-time term `f(T, z(T)) dT/dΩ`, `dT/dΩ = −T/Ω`.
//!
//! **Accuracy.** The state along the pieces is the reference's dense output (DOP853's
//! 7th-order extension, accurate to the reference tolerance; `J` depends on the state only
//! through `g'(x)` and `φ'(|v|)`, so a state error `δx` moves `J` by `g''(x) δx`). On each
//! dense-output piece — one step of the reference, whose length its error controller chose
//! for the tolerance on the same time scales — the linear equation is integrated with
//! `n = ⌈L h / θ⌉` equal Gauss–Legendre steps, `L` a bound of `‖J‖∞` on the piece (ends
//! and middle), `θ = 1`: one step per reference step unless `‖hJ‖∞ > 1`. Gauss–Legendre
//! with 4 stages has order 8 like DOP853 and the error constant of the (4, 4) Padé
//! approximant of `e^z`, `(4!)²/(8! 9!) ≈ 4·10⁻⁸`, so on the reference's steps it is
//! accurate to about the reference's tolerance; the unit test compares with 20 times finer
//! steps (`θ = 0.05`) through stick and slip: within `1e-11 (1 + |M|)`, below what `J`
//! inherits from the dense output (measured `≤ 4·10⁻¹³` at `tol = 1e-12`).

use std::f64::consts::PI;

use oham_model::{DamperLaw, Forcing, Mode, Params, State, system::rhs_forced};
use oham_reference::Solution;

use crate::error::ForcedError;
use crate::linalg::solve_columns;
use crate::system::ForcedSystem;

/// The monodromy matrix `M = ∂P_Ω/∂s` and the frequency derivative `∂P_Ω/∂Ω` of the period map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Monodromy {
    /// `M[i][j] = ∂P_i/∂s_j` over `s = (x, v, y)`.
    pub matrix: [[f64; 3]; 3],
    /// `∂P_Ω/∂Ω` (the period `T = 2π/Ω` moving with `Ω` included).
    pub d_omega: [f64; 3],
    /// `P_Ω(s)`, the state at `T`.
    pub end: State,
}

/// How the monodromy matrix of [`crate::shoot`] and [`crate::continue_response`] is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MonodromyMethod {
    /// Variational equations with saltation matrices along one period solve
    /// ([`variational_monodromy`]); where they are not defined
    /// ([`ForcedError::NotDifferentiable`]) the finite-difference matrix is used and the
    /// reason recorded. The default.
    #[default]
    Variational,
    /// Central differences of the period map ([`crate::monodromy`]: 6 more period solves,
    /// 8 with `∂P/∂Ω`).
    FiniteDifference,
}

impl MonodromyMethod {
    /// The name reports use: `"variational"`, `"finite-difference"`.
    pub const fn name(self) -> &'static str {
        match self {
            MonodromyMethod::Variational => "variational",
            MonodromyMethod::FiniteDifference => "finite-difference",
        }
    }
}

/// Stage count of the Gauss–Legendre collocation.
const STAGES: usize = 4;
/// `L h` per Gauss–Legendre step at most (`L ≥ ‖J‖∞`): one step per reference step unless
/// `‖hJ‖∞ > 1` (module docs).
pub(crate) const THETA: f64 = 1.0;

/// The variational monodromy matrix at `s`: one reference solve over `[0, T]`, then
/// [`Monodromy`] along it (module docs).
///
/// # Errors
/// [`ForcedError::NotDifferentiable`] where the period map is not differentiable along the
/// solution (a velocity zero reached tangentially) or the variational equation has an
/// unbounded coefficient (a Herschel–Bulkley law with index `m > 1`, `φ' ∝ |v|^{1/m − 1}`);
/// a reference failure as [`ForcedSystem::period_map`].
pub fn variational_monodromy(
    sys: &ForcedSystem,
    omega: f64,
    s: State,
) -> Result<Monodromy, ForcedError> {
    check_law(sys.params(), omega)?;
    let sol = sys.solve_periods(omega, s, 1)?;
    along(sys, omega, &sol, THETA)
}

/// A law whose friction slope `φ'(|v|)` is unbounded at `v → 0` has no bounded variational
/// equation at the velocity zeros.
fn check_law(p: &Params, omega: f64) -> Result<(), ForcedError> {
    if p.consistency() > 0.0 && p.flow_index() > 1.0 {
        return Err(ForcedError::NotDifferentiable {
            omega,
            t: 0.0,
            reason: "the friction slope φ'(|v|) = (k/m)|v|^{1/m − 1} is unbounded at v → 0 \
                     (Herschel–Bulkley index m > 1)",
            field: "flow_index",
            value: p.flow_index(),
        });
    }
    Ok(())
}

/// `[Φ | w]`: the transition matrix and the frequency sensitivity, row by row.
type Columns = [[f64; 4]; 3];

/// [`Monodromy`] along a reference solution over one period `[0, T]` from `s` (`θ` the
/// Gauss–Legendre step bound `L h ≤ θ`).
pub(crate) fn along(
    sys: &ForcedSystem,
    omega: f64,
    sol: &Solution,
    theta: f64,
) -> Result<Monodromy, ForcedError> {
    let p = sys.params();
    check_law(p, omega)?;
    let forcing = sys.forcing(omega)?;
    let (nodes, weights) = gauss4();
    let ctx = Ctx {
        p,
        forcing: &forcing,
        amplitude: sys.amplitude(),
        phase: sys.phase(),
        omega,
        sol,
        rule: Rule {
            a: collocation(&nodes, &weights),
            c: nodes,
            b: weights,
        },
    };
    let mut x: Columns =
        std::array::from_fn(|i| std::array::from_fn(|j| f64::from(u8::from(i == j))));
    let mut prev: Option<Mode> = None;
    let bp = sol.breakpoints();
    for w in bp.windows(2) {
        let (ta, tb) = (w[0], w[1]);
        if tb <= ta {
            continue;
        }
        let mode = ctx.mode(0.5 * (ta + tb))?;
        if let Some(before) = prev.filter(|&m| m != mode) {
            ctx.saltation(before, mode, ta, &mut x)?;
        }
        match mode {
            Mode::Stick => {
                let e = (-p.mu() * (tb - ta)).exp();
                x[1] = [0.0; 4];
                x[2] = x[2].map(|v| v * e);
            }
            Mode::SlipPositive | Mode::SlipNegative => ctx.slip(ta, tb, theta, &mut x)?,
        }
        prev = Some(mode);
    }
    let t_end = sol.t_end();
    let end = sol.final_state();
    let f_end = rhs_forced(p, &forcing, prev.unwrap_or(Mode::Stick), t_end, &end).to_array();
    // dT/dΩ = −T/Ω for T = 2π/Ω.
    let dt_domega = -2.0 * PI / (omega * omega);
    let matrix: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| x[i][j]));
    let d_omega: [f64; 3] = std::array::from_fn(|i| x[i][3] + f_end[i] * dt_domega);
    if let Some(&bad) = matrix
        .iter()
        .flatten()
        .chain(&d_omega)
        .find(|v| !v.is_finite())
    {
        return Err(ForcedError::NotDifferentiable {
            omega,
            t: t_end,
            reason: "a non-finite entry",
            field: "monodromy",
            value: bad,
        });
    }
    Ok(Monodromy {
        matrix,
        d_omega,
        end,
    })
}

struct Ctx<'a> {
    p: &'a Params,
    forcing: &'a Forcing,
    amplitude: f64,
    phase: f64,
    omega: f64,
    sol: &'a Solution,
    rule: Rule,
}

/// The Gauss–Legendre collocation method: nodes `c`, weights `b`, matrix `a`.
struct Rule {
    c: [f64; STAGES],
    b: [f64; STAGES],
    a: [[f64; STAGES]; STAGES],
}

/// The Gauss–Legendre nodes on `[0, 1]` (4 stages) and their weights.
fn gauss4() -> ([f64; STAGES], [f64; STAGES]) {
    let r = (6.0_f64 / 5.0).sqrt();
    let outer = (3.0 / 7.0 + 2.0 / 7.0 * r).sqrt();
    let inner = (3.0 / 7.0 - 2.0 / 7.0 * r).sqrt();
    let s30 = 30.0_f64.sqrt();
    let (w_out, w_in) = ((18.0 - s30) / 72.0, (18.0 + s30) / 72.0);
    (
        [
            0.5 * (1.0 - outer),
            0.5 * (1.0 - inner),
            0.5 * (1.0 + inner),
            0.5 * (1.0 + outer),
        ],
        [w_out, w_in, w_in, w_out],
    )
}

/// The collocation matrix `a_ij = ∫0^{c_i} ℓ_j(τ) dτ` (`ℓ_j` the Lagrange basis on the
/// nodes), by the same Gauss rule on `[0, c_i]` (exact: `ℓ_j` has degree 3).
fn collocation(c: &[f64; STAGES], w: &[f64; STAGES]) -> [[f64; STAGES]; STAGES] {
    let ell = |j: usize, t: f64| {
        (0..STAGES)
            .filter(|&k| k != j)
            .fold(1.0, |acc, k| acc * (t - c[k]) / (c[j] - c[k]))
    };
    std::array::from_fn(|i| {
        std::array::from_fn(|j| c[i] * (0..STAGES).map(|k| w[k] * ell(j, c[i] * c[k])).sum::<f64>())
    })
}

impl Ctx<'_> {
    fn reference(&self, source: oham_reference::ReferenceError) -> ForcedError {
        ForcedError::Reference {
            stage: "variational",
            omega: self.omega,
            source,
        }
    }

    fn mode(&self, t: f64) -> Result<Mode, ForcedError> {
        self.sol.mode_at(t).map_err(|e| self.reference(e))
    }

    fn state(&self, t: f64) -> Result<State, ForcedError> {
        self.sol.state_at(t).map_err(|e| self.reference(e))
    }

    /// The accelerations `v'` of `mode` at rest at the event time `t`.
    fn acceleration_at_rest(&self, mode: Mode, t: f64) -> Result<f64, ForcedError> {
        let z = self.state(t)?;
        let rest = State::new(z.x, 0.0, z.y);
        Ok(rhs_forced(self.p, self.forcing, mode, t, &rest).v)
    }

    /// Apply the saltation matrix of the event at `t` from `before` to `after` to `x`.
    fn saltation(
        &self,
        before: Mode,
        after: Mode,
        t: f64,
        x: &mut Columns,
    ) -> Result<(), ForcedError> {
        if before == Mode::Stick {
            // Break-away: f⁺ = f⁻ at |F_net| = φ(0), S = I.
            return Ok(());
        }
        // Slip with sign s reaches v = 0: transversally only if s·a⁻ < 0.
        let s = before.sign();
        let a_minus = self.acceleration_at_rest(before, t)?;
        let transversal = s * a_minus < 0.0;
        if !transversal {
            return Err(ForcedError::NotDifferentiable {
                omega: self.omega,
                t,
                reason: "the velocity reaches zero tangentially (v' = 0 or against the slip)",
                field: "acceleration",
                value: a_minus,
            });
        }
        if after == Mode::Stick {
            // S = I − e_v e_vᵀ (the stick piece's Φ has a zero v row too: the two agree that a
            // stuck mass forgets δv; each alone gives the same product).
            x[1] = [0.0; 4];
        } else {
            // Reversal: S = diag(1, a⁺/a⁻, 1).
            let a_plus = self.acceleration_at_rest(after, t)?;
            let ratio = a_plus / a_minus;
            x[1] = x[1].map(|v| v * ratio);
        }
        Ok(())
    }

    /// `J(t)` of the slip mode and the forcing term `∂F/∂Ω / m_e` at `t`.
    fn jacobian(&self, t: f64) -> Result<([[f64; 3]; 3], f64), ForcedError> {
        let z = self.state(t)?;
        let p = self.p;
        let m = p.mass();
        let slope = p.friction_slope(z.v.abs());
        if !slope.is_finite() {
            return Err(ForcedError::NotDifferentiable {
                omega: self.omega,
                t,
                reason: "the friction slope φ'(|v|) is not finite",
                field: "friction_slope",
                value: slope,
            });
        }
        let j = [
            [0.0, 1.0, 0.0],
            [
                -p.restoring_slope(z.x) / m,
                -(p.viscous() + slope) / m,
                -2.0 * p.c() / m,
            ],
            [0.0, p.mu(), -p.mu()],
        ];
        let df = -self.amplitude * t * (self.omega * t + self.phase).sin() / m;
        Ok((j, df))
    }

    /// Integrate `X' = J(t) X + B(t)` over the slip piece `[ta, tb]` (4-stage Gauss–Legendre,
    /// `n` equal steps with `L h ≤ θ`).
    fn slip(&self, ta: f64, tb: f64, theta: f64, x: &mut Columns) -> Result<(), ForcedError> {
        let norm = |j: &[[f64; 3]; 3]| {
            j.iter()
                .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
                .fold(1.0_f64, f64::max)
        };
        let mut bound = 0.0_f64;
        for t in [ta, 0.5 * (ta + tb), tb] {
            bound = bound.max(norm(&self.jacobian(t)?.0));
        }
        let steps = ((tb - ta) * bound / theta).ceil().max(1.0);
        if !(steps.is_finite() && steps <= 1e7) {
            return Err(ForcedError::NotDifferentiable {
                omega: self.omega,
                t: ta,
                reason: "the variational equation's coefficients are not bounded on the piece",
                field: "jacobian_norm",
                value: bound,
            });
        }
        let n = steps as usize;
        let h = (tb - ta) / n as f64;
        for k in 0..n {
            self.gauss_step(ta + h * k as f64, h, x)?;
        }
        Ok(())
    }

    fn gauss_step(&self, t0: f64, h: f64, x: &mut Columns) -> Result<(), ForcedError> {
        const N: usize = 3 * STAGES;
        let Rule { c, b: w, a } = &self.rule;
        let mut js = [[[0.0; 3]; 3]; STAGES];
        let mut bs = [0.0; STAGES];
        for i in 0..STAGES {
            (js[i], bs[i]) = self.jacobian(t0 + c[i] * h)?;
        }
        // K_i − h J_i Σ_j a_ij K_j = J_i X + B_i.
        let mut mat = [[0.0; N]; N];
        let mut rhs = [[0.0; 4]; N];
        for (i, (ji, bi)) in js.iter().zip(bs).enumerate() {
            for (r, jr) in ji.iter().enumerate() {
                let row = 3 * i + r;
                for (j, aij) in a[i].iter().enumerate() {
                    for (q, jrq) in jr.iter().enumerate() {
                        let delta = f64::from(u8::from(i == j && r == q));
                        mat[row][3 * j + q] = delta - h * aij * jrq;
                    }
                }
                for (col, out) in rhs[row].iter_mut().enumerate() {
                    *out = jr.iter().zip(x.iter()).map(|(jrq, xq)| jrq * xq[col]).sum();
                }
                if r == 1 {
                    rhs[row][3] += bi;
                }
            }
        }
        let k = solve_columns(mat, rhs).ok_or(ForcedError::Singular {
            stage: "variational",
            omega: self.omega,
        })?;
        for r in 0..3 {
            for col in 0..4 {
                x[r][col] += h * (0..STAGES).map(|j| w[j] * k[3 * j + r][col]).sum::<f64>();
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_rule_integrates_degree_seven_and_the_collocation_is_exact() {
        let (c, w) = gauss4();
        // ∫0^1 t^k = 1/(k + 1) for k ≤ 7.
        for k in 0..8 {
            let q: f64 = (0..STAGES).map(|i| w[i] * c[i].powi(k)).sum();
            assert!((q - 1.0 / f64::from(k + 1)).abs() < 1e-15, "k = {k}: {q}");
        }
        // Σ_j a_ij c_j^k = c_i^{k+1}/(k + 1) for k ≤ 3 (the stage order).
        let a = collocation(&c, &w);
        for i in 0..STAGES {
            for k in 0..4 {
                let q: f64 = (0..STAGES).map(|j| a[i][j] * c[j].powi(k)).sum();
                let want = c[i].powi(k + 1) / f64::from(k + 1);
                assert!((q - want).abs() < 1e-15, "i = {i}, k = {k}");
            }
        }
    }

    #[test]
    fn the_reference_steps_resolve_the_variational_equation_through_stick_and_slip() {
        // The stick–slip orbit's neighbourhood (the shooting test's case): events of every
        // kind. One Gauss–Legendre step per reference step against 20 per `‖hJ‖∞ = 1`: within
        // 1e-11 (1 + |M|), below the error J inherits from the dense output (module docs).
        let params = Params::new(0.2, 0.5, 0.0, 0.5, 0.0).unwrap();
        let sys = ForcedSystem::new(params, 0.8, 0.0, 1e-12).unwrap();
        let omega = 0.5;
        let sol = sys
            .solve_periods(omega, State::new(0.3, 0.2, 0.1), 1)
            .unwrap();
        let m1 = along(&sys, omega, &sol, THETA).unwrap();
        let m2 = along(&sys, omega, &sol, 0.05 * THETA).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let d = (m1.matrix[i][j] - m2.matrix[i][j]).abs();
                assert!(
                    d <= 1e-12 * (1.0 + m1.matrix[i][j].abs()),
                    "M[{i}][{j}]: {d}"
                );
            }
            let d = (m1.d_omega[i] - m2.d_omega[i]).abs();
            assert!(d <= 1e-11 * (1.0 + m1.d_omega[i].abs()), "dP/dΩ[{i}]: {d}");
        }
    }

    #[test]
    fn unbounded_friction_slope_is_a_typed_error() {
        let params = Params::new(0.2, 0.5, 0.0, 0.3, 0.0)
            .unwrap()
            .with_herschel_bulkley(0.2, 2.0)
            .unwrap();
        let sys = ForcedSystem::new(params, 0.8, 0.0, 1e-10).unwrap();
        let err = variational_monodromy(&sys, 0.5, State::default()).unwrap_err();
        assert!(
            matches!(err, ForcedError::NotDifferentiable { field: "flow_index", value, .. } if value == 2.0),
            "{err:?}"
        );
    }
}
