//! Pseudo-arclength continuation of the periodic steady state in `(Ω, s)`.

use oham_model::State;

use crate::error::ForcedError;
use crate::linalg::solve;
use crate::shooting::{Multiplier, ShootSettings, floquet, jacobian_along, shoot};
use crate::system::ForcedSystem;
use crate::variational::MonodromyMethod;

/// Settings of [`continue_response`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuationSettings {
    /// First frequency (the curve starts here).
    pub omega_from: f64,
    /// Last frequency (the curve ends when `Ω` leaves `[from, to]`).
    pub omega_to: f64,
    /// Density: the nominal arclength step is `|to − from| / points` in `(Ω, x, v, y)`.
    pub points: usize,
    /// Work bound: at most this many points (default `20 · points + 100` via
    /// [`ContinuationSettings::new`]).
    pub max_points: usize,
    /// Newton settings (tolerance, iterations, finite-difference step).
    pub shoot: ShootSettings,
}

impl ContinuationSettings {
    /// Settings for `points` points between `omega_from` and `omega_to`.
    ///
    /// # Errors
    /// [`ForcedError::InvalidSetting`] for a frequency not finite and `> 0`, equal ends, or
    /// `points = 0`.
    pub fn new(omega_from: f64, omega_to: f64, points: usize) -> Result<Self, ForcedError> {
        for (field, value) in [("omega_from", omega_from), ("omega_to", omega_to)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ForcedError::InvalidSetting {
                    field,
                    rule: "must be finite and > 0",
                    value,
                });
            }
        }
        if points == 0 {
            return Err(ForcedError::InvalidSetting {
                field: "points",
                rule: "must be >= 1",
                value: 0.0,
            });
        }
        if omega_from == omega_to {
            return Err(ForcedError::InvalidSetting {
                field: "omega_to",
                rule: "must differ from omega_from",
                value: omega_to,
            });
        }
        Ok(Self {
            omega_from,
            omega_to,
            points,
            max_points: 20 * points + 100,
            shoot: ShootSettings::default(),
        })
    }
}

/// One point of a response curve.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePoint {
    /// The forcing frequency.
    pub omega: f64,
    /// The periodic state at `t = 0`.
    pub state: State,
    /// Arclength from the first point in `(Ω, x, v, y)`.
    pub arclength: f64,
    /// `‖P_Ω(s) − s‖∞`.
    pub residual: f64,
    /// Floquet multipliers by modulus descending.
    pub multipliers: [Multiplier; 3],
    /// Every multiplier inside the unit circle.
    pub stable: bool,
    /// `dΩ/ds` changes sign between this point and the next: a fold (turning point).
    pub turning_point: bool,
    /// Index of the piece of the curve between turning points (0, 1, 2, …).
    pub branch: usize,
    /// How the point's monodromy matrix (and `∂P/∂Ω`) was computed.
    pub method: MonodromyMethod,
    /// Why the variational matrix was not used at this point, if it was asked for and not
    /// used ([`ForcedError::NotDifferentiable`]).
    pub fallback: Option<ForcedError>,
}

/// A response curve in arclength order.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseCurve {
    /// The points, in arclength order.
    pub points: Vec<CurvePoint>,
    /// Whether the curve reached the end of `[from, to]` (false: the work bound
    /// `max_points` ended it, or the step collapsed; `stopped_at` says where).
    pub complete: bool,
    /// The frequency where an incomplete curve stopped.
    pub stopped_at: Option<f64>,
}

fn norm4(a: &[f64; 4]) -> f64 {
    a.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// `G(u) = P_Ω(s) − s`, its Jacobian `[M − I | ∂P/∂Ω]` (3 × 4) and `M`, with how `M` was
/// computed.
struct Linearised {
    g: [f64; 3],
    j: [[f64; 4]; 3],
    m: [[f64; 3]; 3],
    method: MonodromyMethod,
    fallback: Option<ForcedError>,
}

/// [`Linearised`] at `u` with the monodromy matrix of `settings.method` (by default the
/// variational one along the same period solve).
fn residual_and_jacobian(
    sys: &ForcedSystem,
    u: &[f64; 4],
    settings: &ShootSettings,
) -> Result<Linearised, ForcedError> {
    let s = State::new(u[1], u[2], u[3]);
    let sol = sys.solve_periods(u[0], s, 1)?;
    let p = sol.final_state().to_array();
    let g: [f64; 3] = std::array::from_fn(|i| p[i] - u[1 + i]);
    let (jac, method, fallback) = jacobian_along(sys, u[0], s, &sol, settings, true)?;
    let (m, dw) = (jac.matrix, jac.d_omega);
    let j = std::array::from_fn(|i| {
        [
            dw[i],
            m[i][0] - f64::from(u8::from(i == 0)),
            m[i][1] - f64::from(u8::from(i == 1)),
            m[i][2] - f64::from(u8::from(i == 2)),
        ]
    });
    Ok(Linearised {
        g,
        j,
        m,
        method,
        fallback,
    })
}

/// The unit tangent of the curve: the null vector of the 3 × 4 Jacobian, oriented along
/// `prev` (the previous tangent).
fn tangent(j: &[[f64; 4]; 3], prev: &[f64; 4]) -> Option<[f64; 4]> {
    let a = [j[0], j[1], j[2], *prev];
    let t = solve(a, [0.0, 0.0, 0.0, 1.0])?;
    let n = norm4(&t);
    let t = t.map(|v| v / n);
    let dot: f64 = t.iter().zip(prev).map(|(a, b)| a * b).sum();
    Some(if dot < 0.0 { t.map(|v| -v) } else { t })
}

/// Pseudo-arclength continuation of the periodic steady state in `(Ω, x(0), v(0), y(0))`
/// from a start state at `omega_from` (polished by [`shoot`]).
///
/// Predictor `u_p = u_k + Δs t_k` along the unit tangent `t_k` (the null vector of
/// `[M − I | ∂P/∂Ω]`); corrector: Newton on `P_Ω(s) − s = 0`, `t_k · (u − u_p) = 0` with
/// the Jacobian of `settings.shoot.method` (by default variational, one period solve each), to `‖P_Ω(s) − s‖∞ ≤ tol`. `Δs` starts at the nominal
/// `|to − from| / points`, halves when the corrector fails (down to 1e-4 of nominal) and grows
/// back by 1.5× after easy steps, never beyond nominal. The curve passes folds: `Ω` turns
/// back where the tangent's `Ω` component changes sign (marked `turning_point`), the branch
/// index increments there. Stability from the Floquet multipliers of every point.
/// `progress(points_done, max_points)` is called after every point.
///
/// # Errors
/// The start's shooting failure, or a reference failure. A curve cut short by the work
/// bound is returned with `complete = false`.
pub fn continue_response(
    sys: &ForcedSystem,
    settings: &ContinuationSettings,
    start: State,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ResponseCurve, ForcedError> {
    let st = &settings.shoot;
    let (lo, hi) = if settings.omega_from < settings.omega_to {
        (settings.omega_from, settings.omega_to)
    } else {
        (settings.omega_to, settings.omega_from)
    };
    let first = shoot(sys, settings.omega_from, start, st)?;
    let nominal = (hi - lo) / settings.points as f64;
    let dir = (settings.omega_to - settings.omega_from).signum();
    let mut u = [first.omega, first.state.x, first.state.v, first.state.y];
    let j0 = residual_and_jacobian(sys, &u, st)?.j;
    let mut t = tangent(&j0, &[dir, 0.0, 0.0, 0.0]).ok_or(ForcedError::Singular {
        stage: "continuation",
        omega: u[0],
    })?;
    let mut points = vec![CurvePoint {
        omega: u[0],
        state: first.state,
        arclength: 0.0,
        residual: first.residual,
        multipliers: first.multipliers,
        stable: first.stable,
        turning_point: false,
        branch: 0,
        method: first.method,
        fallback: first.fallback,
    }];
    progress(1, settings.max_points);
    let mut tangents = vec![t];
    let mut ds = nominal;
    let mut arclength = 0.0;
    let mut branch = 0;
    while points.len() < settings.max_points {
        let pred: [f64; 4] = std::array::from_fn(|i| u[i] + ds * t[i]);
        let mut v = pred;
        let mut ok = None;
        for it in 0..8 {
            if v[0].is_nan() || v[0] <= 0.0 {
                break;
            }
            let lin = residual_and_jacobian(sys, &v, st)?;
            let (g, j) = (lin.g, lin.j);
            let res = g.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
            if res <= st.tol {
                ok = Some((v, lin, res, it));
                break;
            }
            let arc: f64 = (0..4).map(|i| t[i] * (v[i] - pred[i])).sum();
            let a = [j[0], j[1], j[2], t];
            let Some(d) = solve(a, [-g[0], -g[1], -g[2], -arc]) else {
                break;
            };
            v = std::array::from_fn(|i| v[i] + d[i]);
        }
        let Some((v, lin, res, its)) = ok else {
            ds *= 0.5;
            if ds < 1e-4 * nominal {
                return Ok(ResponseCurve {
                    points,
                    complete: false,
                    stopped_at: Some(u[0]),
                });
            }
            continue;
        };
        let Some(t_new) = tangent(&lin.j, &t) else {
            return Err(ForcedError::Singular {
                stage: "continuation",
                omega: v[0],
            });
        };
        if t_new[0] * t[0] < 0.0 {
            if let Some(last) = points.last_mut() {
                last.turning_point = true;
            }
            branch += 1;
        }
        let step: [f64; 4] = std::array::from_fn(|i| v[i] - u[i]);
        arclength += norm4(&step);
        u = v;
        t = t_new;
        tangents.push(t);
        if u[0] < lo || u[0] > hi {
            break;
        }
        let (multipliers, stable) = floquet(&lin.m);
        points.push(CurvePoint {
            omega: u[0],
            state: State::new(u[1], u[2], u[3]),
            arclength,
            residual: res,
            multipliers,
            stable,
            turning_point: false,
            branch,
            method: lin.method,
            fallback: lin.fallback,
        });
        progress(points.len(), settings.max_points);
        if its <= 2 {
            ds = (ds * 1.5).min(nominal);
        }
    }
    let complete = points.len() < settings.max_points;
    let stopped_at = (!complete).then_some(u[0]);
    Ok(ResponseCurve {
        points,
        complete,
        stopped_at,
    })
}
