//! Shooting on the period map, with the Floquet multipliers of the periodic orbit.

use oham_model::State;
use oham_reference::Solution;

use crate::error::ForcedError;
use crate::linalg::{eig3, solve};
use crate::system::ForcedSystem;
use crate::variational::{Monodromy, MonodromyMethod, along};

/// Settings of Newton's method on `P_Ω(s) − s = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShootSettings {
    /// Converged when `‖P_Ω(s) − s‖∞ ≤ tol` (default 1e-10).
    pub tol: f64,
    /// Iteration budget (default 30).
    pub max_iter: usize,
    /// Relative finite-difference step of the monodromy matrix, `h_i = fd_step (1 + |s_i|)`
    /// (default 1e-6: central differences, truncation `O(h²)` ≈ 1e-12, the reference's
    /// tolerance-level noise amplified to ≈ `tol_ref / h` ≈ 1e-6 at 1e-12).
    pub fd_step: f64,
    /// How the monodromy matrix (Newton's matrix, the reported `monodromy` and multipliers)
    /// is computed (default [`MonodromyMethod::Variational`]: from the one period solve of
    /// the iterate, the finite differences only where the variational matrix is not defined,
    /// recorded in [`Shooting::fallback`]).
    pub method: MonodromyMethod,
}

impl Default for ShootSettings {
    fn default() -> Self {
        Self {
            tol: 1e-10,
            max_iter: 30,
            fd_step: 1e-6,
            method: MonodromyMethod::Variational,
        }
    }
}

/// A Floquet multiplier `re + i·im` (an eigenvalue of the monodromy matrix).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Multiplier {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Multiplier {
    /// `|λ|`.
    pub fn modulus(&self) -> f64 {
        self.re.hypot(self.im)
    }
}

/// A periodic steady state found by shooting.
#[derive(Debug, Clone, PartialEq)]
pub struct Shooting {
    /// The forcing frequency.
    pub omega: f64,
    /// The periodic state at `t = 0` (a fixed point of the period map).
    pub state: State,
    /// `‖P_Ω(s) − s‖∞` at the returned state.
    pub residual: f64,
    /// Newton iterations taken.
    pub iterations: usize,
    /// The monodromy matrix `∂P_Ω/∂s` at the returned state (by [`Shooting::method`]).
    pub monodromy: [[f64; 3]; 3],
    /// How `monodromy` was computed: [`MonodromyMethod::FiniteDifference`] if asked for or
    /// if the variational matrix is not defined at the returned state.
    pub method: MonodromyMethod,
    /// Why the variational matrix was not used at the returned state
    /// ([`ForcedError::NotDifferentiable`]), if it was asked for and not used.
    pub fallback: Option<ForcedError>,
    /// Its eigenvalues, the Floquet multipliers, by modulus descending.
    pub multipliers: [Multiplier; 3],
    /// Stable: every multiplier inside the unit circle.
    pub stable: bool,
}

/// The monodromy matrix `M = ∂P_Ω/∂s` at `s` by central differences (6 period solves), and
/// the derivative `∂P_Ω/∂Ω` if `with_omega` (2 more). [`crate::variational_monodromy`] is
/// the same from the variational equations along one solve (the default of [`shoot`]); this
/// is the check it is tested against and the fallback where it is not defined.
///
/// # Errors
/// As [`ForcedSystem::period_map`].
pub fn monodromy(
    sys: &ForcedSystem,
    omega: f64,
    s: State,
    fd_step: f64,
    with_omega: bool,
) -> Result<([[f64; 3]; 3], [f64; 3]), ForcedError> {
    let base = s.to_array();
    let mut m = [[0.0; 3]; 3];
    for j in 0..3 {
        let h = fd_step * (1.0 + base[j].abs());
        let (mut up, mut dn) = (base, base);
        up[j] += h;
        dn[j] -= h;
        let pu = sys.period_map(omega, State::from_array(up))?.to_array();
        let pd = sys.period_map(omega, State::from_array(dn))?.to_array();
        for i in 0..3 {
            m[i][j] = (pu[i] - pd[i]) / (up[j] - dn[j]);
        }
    }
    let mut dw = [0.0; 3];
    if with_omega {
        let h = fd_step * (1.0 + omega);
        let pu = sys.period_map(omega + h, s)?.to_array();
        let pd = sys.period_map(omega - h, s)?.to_array();
        for i in 0..3 {
            dw[i] = (pu[i] - pd[i]) / (2.0 * h);
        }
    }
    Ok((m, dw))
}

/// The multipliers of a monodromy matrix and whether they are all inside the unit circle.
pub fn floquet(m: &[[f64; 3]; 3]) -> ([Multiplier; 3], bool) {
    let e = eig3(m);
    let mult = e.map(|(re, im)| Multiplier { re, im });
    let stable = mult.iter().all(|l| l.modulus() < 1.0);
    (mult, stable)
}

fn max_norm(a: &[f64; 3]) -> f64 {
    a.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
}

/// The monodromy matrix (and `∂P/∂Ω`) at the start of the period `sol` solved from `s`:
/// by `method`, falling back to central differences where the variational matrix is not
/// defined (the reason returned beside).
pub(crate) fn jacobian_along(
    sys: &ForcedSystem,
    omega: f64,
    s: State,
    sol: &Solution,
    settings: &ShootSettings,
    with_omega: bool,
) -> Result<(Monodromy, MonodromyMethod, Option<ForcedError>), ForcedError> {
    let fd = |fallback| -> Result<_, ForcedError> {
        let (matrix, d_omega) = monodromy(sys, omega, s, settings.fd_step, with_omega)?;
        let end = sol.final_state();
        let m = Monodromy {
            matrix,
            d_omega,
            end,
        };
        Ok((m, MonodromyMethod::FiniteDifference, fallback))
    };
    match settings.method {
        MonodromyMethod::FiniteDifference => fd(None),
        MonodromyMethod::Variational => match along(sys, omega, sol, crate::variational::THETA) {
            Ok(m) => Ok((m, MonodromyMethod::Variational, None)),
            Err(e @ ForcedError::NotDifferentiable { .. }) => fd(Some(e)),
            Err(e) => Err(e),
        },
    }
}

/// Newton's method on `G(s) = P_Ω(s) − s` from `guess`: `(M − I) δ = −G(s)` with the
/// monodromy matrix `M` of [`ShootSettings::method`] (by default the variational one, from
/// the iterate's own period solve: one solve per iteration), halving `δ` (up to 10 times)
/// while `‖G‖∞` does not decrease. Stuck intervals are part of the period map, so they are
/// included as they are.
///
/// # Errors
/// [`ForcedError::NotConverged`] after `max_iter` iterations (with the residual reached),
/// [`ForcedError::Singular`] if `M − I` is singular, or a reference failure.
pub fn shoot(
    sys: &ForcedSystem,
    omega: f64,
    guess: State,
    settings: &ShootSettings,
) -> Result<Shooting, ForcedError> {
    let mut s = guess.to_array();
    let g = |s: &[f64; 3]| -> Result<([f64; 3], Solution), ForcedError> {
        let sol = sys.solve_periods(omega, State::from_array(*s), 1)?;
        let p = sol.final_state().to_array();
        Ok((std::array::from_fn(|i| p[i] - s[i]), sol))
    };
    let (mut r, mut sol) = g(&s)?;
    let mut res = max_norm(&r);
    for it in 0..=settings.max_iter {
        let (jac, method, fallback) =
            jacobian_along(sys, omega, State::from_array(s), &sol, settings, false)?;
        let m = jac.matrix;
        if res <= settings.tol {
            let (multipliers, stable) = floquet(&m);
            return Ok(Shooting {
                omega,
                state: State::from_array(s),
                residual: res,
                iterations: it,
                monodromy: m,
                method,
                fallback,
                multipliers,
                stable,
            });
        }
        if it == settings.max_iter {
            break;
        }
        let a: [[f64; 3]; 3] =
            std::array::from_fn(|i| std::array::from_fn(|j| m[i][j] - f64::from(u8::from(i == j))));
        let delta = solve(a, r.map(|v| -v)).ok_or(ForcedError::Singular {
            stage: "shooting",
            omega,
        })?;
        let mut lambda = 1.0;
        loop {
            let trial: [f64; 3] = std::array::from_fn(|i| s[i] + lambda * delta[i]);
            let (rt, sol_t) = g(&trial)?;
            let rn = max_norm(&rt);
            if rn < res || lambda < 1e-3 {
                s = trial;
                r = rt;
                res = rn;
                sol = sol_t;
                break;
            }
            lambda *= 0.5;
        }
    }
    Err(ForcedError::NotConverged {
        stage: "shooting",
        omega,
        iterations: settings.max_iter,
        residual: res,
    })
}
