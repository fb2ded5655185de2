//! The period of the free conservative motion (`c = 0`, no viscous term, no friction, no
//! forcing): eq. (29) is then `m_e x'' + g(x) = 0`, the energy `E = m_e v²/2 + G(x)` is
//! constant, and a bounded motion oscillates between the turning points `a− < a+` where
//! `G(a±) = E`, with the period
//!
//! ```text
//! T = 2 ∫_{a−}^{a+} dx / v(x),      v(x) = √(2 (E − G(x)) / m_e).
//! ```
//!
//! [`period`] takes the closed form of the cubic spring when the law has one
//! ([`DamperLaw::cubic_spring`], [`duffing_period`]) and the quadrature of
//! [`period_quadrature`] otherwise.

use super::brent;
use crate::error::ModelError;
use crate::law::DamperLaw;
use std::f64::consts::PI;

/// How a [`Period`] was computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeriodMethod {
    /// The closed form `4K(m)·√(m_e/(k1 + k3 a²))` of the cubic spring ([`duffing_period`]).
    ClosedForm,
    /// The trapezoidal quadrature of [`period_quadrature`].
    Quadrature,
}

impl PeriodMethod {
    /// `"closed-form"` or `"quadrature"`.
    pub fn name(self) -> &'static str {
        match self {
            PeriodMethod::ClosedForm => "closed-form",
            PeriodMethod::Quadrature => "quadrature",
        }
    }
}

impl std::fmt::Display for PeriodMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The period of a conservative motion and what it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Period {
    /// The period `T`.
    pub period: f64,
    /// The energy `E = m_e v0²/2 + G(x0)`.
    pub energy: f64,
    /// The turning points `(a−, a+)`, `G(a±) = E`.
    pub turning_points: (f64, f64),
    /// Closed form or quadrature.
    pub method: PeriodMethod,
    /// An estimate of `|T − T_exact|`: the last change of the quadrature on doubling its
    /// nodes, or the rounding level `64 ε T` of the closed form.
    pub error_estimate: f64,
}

impl Period {
    /// The angular frequency `2π / T`.
    pub fn frequency(&self) -> f64 {
        2.0 * PI / self.period
    }
}

/// The complete elliptic integral of the first kind in the parameter `m < 1`,
/// `K(m) = ∫0^{π/2} dφ / √(1 − m sin²φ)`, by the arithmetic–geometric mean:
/// `K(m) = π / (2 AGM(1, √(1 − m)))` (Abramowitz & Stegun 17.6; quadratic convergence, a
/// handful of iterations to machine precision; `m < 0` is allowed).
///
/// # Errors
/// [`ModelError::OutOfRange`] for `m ≥ 1` or NaN (`K(1) = ∞`).
pub fn complete_elliptic_k(m: f64) -> Result<f64, ModelError> {
    if m.is_nan() || m >= 1.0 {
        return Err(ModelError::OutOfRange {
            field: "m",
            value: m,
            rule: "must be < 1 (K(1) is infinite)",
        });
    }
    let (mut a, mut b) = (1.0_f64, (1.0 - m).sqrt());
    for _ in 0..64 {
        if (a - b).abs() <= 4.0 * f64::EPSILON * a {
            break;
        }
        let next = 0.5 * (a + b);
        b = (a * b).sqrt();
        a = next;
    }
    Ok(PI / (a + b))
}

/// The closed-form period of the cubic (Duffing) spring `m_e x'' + k1 x + k3 x³ = 0`
/// (`k1 > 0`) at amplitude `a` (the motion between `−a` and `a`):
///
/// ```text
/// T = 4 K(m) √(m_e / (k1 + k3 a²)),      m = k3 a² / (2 (k1 + k3 a²)),
/// ```
///
/// with [`complete_elliptic_k`]. For eq. (29) with `c = β = f0 = 0` (`k1 = 1`, `k3 = α`,
/// `m_e = 1`) that is `T = 4K(m)/√(1 + αa²)`, the classic result (Nayfeh & Mook, *Nonlinear
/// Oscillations*, Wiley 1979, §4.1.1; Kovacic & Brennan, *The Duffing Equation*, Wiley 2011,
/// §2.2: `x = a cn(ω t, m)`, `ω² = (k1 + k3 a²)/m_e`). Derivation: the energy gives
/// `m_e v² = (a² − x²)(k1 + k3 (a² + x²)/2)`, and with `x = a cos φ`
/// (`dx = −a sin φ dφ`, `a² − x² = a² sin²φ`), `T = 4 ∫0^a dx/v` becomes
///
/// ```text
/// T = 4 √m_e ∫0^{π/2} dφ / √(k1 + k3 a² (1 + cos²φ)/2)
///   = 4 √m_e ∫0^{π/2} dφ / √((k1 + k3 a²)(1 − m sin²φ)),
/// ```
///
/// since `k1 + k3a²(1 + cos²φ)/2 = k1 + k3a² − (k3a²/2) sin²φ`. It holds for a hardening
/// spring (`k3 > 0`, `0 ≤ m < 1/2`), the linear limit (`k3 = 0`: `T = 2π √(m_e/k1)`) and a
/// softening one (`k3 < 0`, `m < 0`) while the motion is bounded, `a² < −k1/k3`: below the
/// barrier `G = −k1²/(4k3)` at `x = √(−k1/k3)`.
///
/// # Errors
/// [`ModelError::NotPositive`] for `k1` or `m_e` not positive, [`ModelError::NotFinite`]
/// for a non-finite argument; [`ModelError::UnboundedMotion`] for a softening spring at or
/// above its barrier (`k1 + k3 a² ≤ 0`), naming the energy and the barrier.
pub fn duffing_period(k1: f64, k3: f64, mass: f64, a: f64) -> Result<f64, ModelError> {
    crate::error::positive("k1", k1)?;
    crate::error::positive("m_e", mass)?;
    crate::error::finite("k3", k3)?;
    crate::error::finite("a", a)?;
    let a2 = a * a;
    let stiff = k1 + k3 * a2;
    if stiff <= 0.0 {
        return Err(ModelError::UnboundedMotion {
            energy: 0.5 * k1 * a2 + 0.25 * k3 * a2 * a2,
            barrier: -0.25 * k1 * k1 / k3,
            at: (-k1 / k3).sqrt().copysign(a),
        });
    }
    let m = k3 * a2 / (2.0 * stiff);
    Ok(4.0 * complete_elliptic_k(m)? * (mass / stiff).sqrt())
}

/// The period of the free motion of a conservative law from `(x0, v0)`: the closed form
/// [`duffing_period`] when the law is a cubic spring with `k1 > 0`
/// ([`DamperLaw::cubic_spring`]; the amplitude `a² = 2E / (k1/2 + √(k1²/4 + k3 E))`, the root
/// of `k1 a²/2 + k3 a⁴/4 = E` written without cancellation), else [`period_quadrature`].
///
/// # Errors
/// [`ModelError::NotConservative`] unless [`DamperLaw::is_conservative`];
/// [`ModelError::NotFinite`] for a non-finite state; [`ModelError::UnboundedMotion`] where
/// the energy reaches the potential's barrier; [`ModelError::Equilibrium`] at rest where
/// `g(x0) = 0`; the quadrature's errors.
pub fn period<L: DamperLaw + ?Sized>(law: &L, x0: f64, v0: f64) -> Result<Period, ModelError> {
    let e = conservative_energy(law, x0, v0)?;
    if let Some((k1, k3)) = law.cubic_spring().filter(|&(k1, _)| k1 > 0.0) {
        let disc = 0.25 * k1 * k1 + k3 * e;
        // A softening spring lets the motion escape over its barrier G = −k1²/(4k3) at
        // x = ±√(−k1/k3): from beyond it, or with an energy that reaches it (first in the
        // direction of the velocity).
        if k3 < 0.0 && (x0 * x0 >= -k1 / k3 || disc <= 0.0) {
            let side = if v0 != 0.0 { v0 } else { x0 };
            return Err(ModelError::UnboundedMotion {
                energy: e,
                barrier: -0.25 * k1 * k1 / k3,
                at: (-k1 / k3).sqrt().copysign(side),
            });
        }
        if e <= 0.0 {
            return Err(ModelError::Equilibrium { x: x0 });
        }
        let a = (2.0 * e / (0.5 * k1 + disc.sqrt())).sqrt();
        let t = duffing_period(k1, k3, law.mass(), a)?;
        return Ok(Period {
            period: t,
            energy: e,
            turning_points: (-a, a),
            method: PeriodMethod::ClosedForm,
            error_estimate: 64.0 * f64::EPSILON * t,
        });
    }
    period_quadrature(law, x0, v0)
}

/// Most nodes [`period_quadrature`] doubles to.
pub const PERIOD_MAX_NODES: usize = 4096;

/// The period of a conservative motion by quadrature, for any law.
///
/// The turning points come from [`turning_points`]. With the midpoint `c` and half-width `h`
/// of `[a−, a+]`, the substitution `x = c + h sin θ` removes the inverse-square-root
/// singularities: `E − G(c + h sin θ) = cos²θ · P(sin θ)` with `P > 0` smooth at simple
/// turning points (`g(a±) ≠ 0`; at the ends `P(±1) = h|g(a±)|/2`), so the integrand
/// `h cos θ / v(x) = h / √(2P(sin θ)/m_e)` is smooth and depends on `θ` only through `sin θ`.
/// Over `θ ∈ [−π/2, π/2]` it covers the half period once, over `[π/2, 3π/2]` once more, so
///
/// ```text
/// T = ∫0^{2π} h / √(2 P(sin θ) / m_e) dθ,
/// ```
///
/// the integral of a smooth periodic function, for which the trapezoidal (here midpoint)
/// rule converges geometrically (Trefethen & Weideman, "The exponentially convergent
/// trapezoidal rule", SIAM Review 56, 2014). The node count doubles from 16 until two
/// successive sums agree to `64 ε T`, or until their difference, below `10⁻¹⁰ T`, stops
/// halving — the rounding floor, which grows with `n` like `ε E n / P(±1)` and matters
/// where `P(±1) = h|g(a±)|/2` is small, near a separatrix — (at most [`PERIOD_MAX_NODES`]);
/// the error estimate is the last difference. The midpoint nodes stay `≥ π/n` away from `θ = ±π/2`, where
/// `E − G` is a difference of nearly equal numbers; a node whose `E − G` rounds to `≤ 0`
/// takes the end value `P(±1)`. Near a separatrix (`g(a±) → 0`) `P` nearly vanishes, the
/// convergence slows and the estimate says so.
///
/// # Errors
/// As [`turning_points`]; [`ModelError::NotFinite`] (field `period`) if the sum is not finite.
pub fn period_quadrature<L: DamperLaw + ?Sized>(
    law: &L,
    x0: f64,
    v0: f64,
) -> Result<Period, ModelError> {
    let e = conservative_energy(law, x0, v0)?;
    let (lo, hi) = turning_points(law, x0, v0)?;
    let (c, h) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    let m = law.mass();
    let (p_lo, p_hi) = (
        0.5 * h * law.restoring(lo).abs(),
        0.5 * h * law.restoring(hi).abs(),
    );
    let f = |theta: f64| {
        let (s, cs) = theta.sin_cos();
        let d = e - law.potential(c + h * s);
        let p = if d > 0.0 {
            d / (cs * cs)
        } else if s > 0.0 {
            p_hi
        } else {
            p_lo
        };
        h / (2.0 * p / m).sqrt()
    };
    let midpoint = |n: usize| {
        let w = 2.0 * PI / n as f64;
        w * (0..n).map(|j| f(w * (j as f64 + 0.5))).sum::<f64>()
    };
    let mut n = 16;
    let mut t = midpoint(n);
    let mut err = f64::INFINITY;
    while n < PERIOD_MAX_NODES {
        n *= 2;
        let next = midpoint(n);
        let diff = (next - t).abs();
        if diff <= 64.0 * f64::EPSILON * next {
            (t, err) = (next, diff);
            break;
        }
        if diff <= 1e-10 * next && diff > 0.5 * err {
            // Converged to the rounding floor (the error of E − G at the nodes next to the
            // turning points grows with n): keep the coarser sum.
            err = diff;
            break;
        }
        (t, err) = (next, diff);
    }
    crate::error::finite("period", t)?;
    Ok(Period {
        period: t,
        energy: e,
        turning_points: (lo, hi),
        method: PeriodMethod::Quadrature,
        error_estimate: err,
    })
}

/// `E = m_e v0²/2 + G(x0)` of a conservative law at a finite state.
fn conservative_energy<L: DamperLaw + ?Sized>(
    law: &L,
    x0: f64,
    v0: f64,
) -> Result<f64, ModelError> {
    if !law.is_conservative() {
        return Err(ModelError::NotConservative {
            c: law.c(),
            viscous: law.viscous(),
            yield_force: law.yield_force(),
        });
    }
    crate::error::finite("x0", x0)?;
    crate::error::finite("v0", v0)?;
    crate::error::finite("energy", 0.5 * law.mass() * v0 * v0 + law.potential(x0))
}

/// Steps of the outward scan of [`turning_points`] before the motion counts as unbounded.
pub const TURNING_POINT_SCAN_STEPS: usize = 10_000;

/// The turning points `a− ≤ x0 ≤ a+` of the conservative motion from `(x0, v0)`: the nearest
/// zeros of `E − G(x)` on either side of `x0` (`E = m_e v0²/2 + G(x0)`). At rest (`v0 = 0`)
/// `x0` is itself the turning point on the side the force `−g(x0)` points away from.
///
/// Each zero is found by an outward scan from `x0` — first step `s/64` with the scale
/// `s = max(|x0|, √m_e |v0|, 10⁻⁶)`, each step 1.5 times the last, but where `E − G` falls
/// (`dir·g > 0`) at most 1.01 times the distance `(E − G)/|g|` at which its tangent reaches
/// zero (a Newton step, lengthened by 1% so that it crosses a zero it converges to from the
/// convex side) — to the first point where `E − G ≤ 0`, then Brent's method ([`brent`]) on
/// that bracket. The tangent rule keeps the scan from stepping over the zone where `G > E`
/// (a softening spring's hump, whose far side falls below `E` again): where `E − G` is
/// concave the tangent's zero lies beyond the true one and the step lands inside the zone,
/// where it is convex the tangent's zero comes first. Only a zone narrower than 1% of the
/// tangent's distance to it could be missed (an energy within about 10⁻⁴ of a hump's top).
///
/// # Errors
/// [`ModelError::UnboundedMotion`] if `E − G` stays positive for [`TURNING_POINT_SCAN_STEPS`] steps or
/// to `|x| > 10¹⁵⁰` on one side, naming the energy and the largest `G` the scan passed (the
/// barrier's top, located where `g` changes sign); [`ModelError::Equilibrium`] at rest
/// where `g(x0) = 0`; [`ModelError::NotConservative`], [`ModelError::NotFinite`] as
/// [`period`].
pub fn turning_points<L: DamperLaw + ?Sized>(
    law: &L,
    x0: f64,
    v0: f64,
) -> Result<(f64, f64), ModelError> {
    let e = conservative_energy(law, x0, v0)?;
    let scale = x0.abs().max(law.mass().sqrt() * v0.abs()).max(1e-6);
    let h0 = scale / 64.0;
    if v0 != 0.0 {
        let lo = scan(law, e, x0, -1.0, h0)?;
        let hi = scan(law, e, x0, 1.0, h0)?;
        return Ok((lo, hi));
    }
    let g = law.restoring(x0);
    if g == 0.0 {
        return Err(ModelError::Equilibrium { x: x0 });
    }
    // At rest: the force −g(x0) moves the mass away from x0, which is the turning point on
    // that side. Start the scan where E − G > 0.
    let dir = -g.signum();
    let mut h = h0;
    for _ in 0..1100 {
        let x = x0 + dir * h;
        if e - law.potential(x) > 0.0 {
            let other = scan(law, e, x, dir, h)?;
            return Ok(if dir > 0.0 { (x0, other) } else { (other, x0) });
        }
        h *= 0.5;
    }
    Err(ModelError::Equilibrium { x: x0 })
}

/// The first zero of `E − G` from `x_s` (where `E − G(x_s) > 0`) in direction `dir`.
fn scan<L: DamperLaw + ?Sized>(
    law: &L,
    e: f64,
    x_s: f64,
    dir: f64,
    h0: f64,
) -> Result<f64, ModelError> {
    let f = |x: f64| e - law.potential(x);
    // dir·g > 0: G rises on the way out.
    let rise = |x: f64| dir * law.restoring(x);
    let (mut x, mut fx, mut rx, mut h) = (x_s, f(x_s), rise(x_s), h0);
    // The highest potential passed (a hump's top where dir·g changes sign), and where.
    let (mut top, mut top_at) = (e - fx, x_s);
    for _ in 0..TURNING_POINT_SCAN_STEPS {
        // Where E − G falls (dir·g > 0), step at most 1.01 times its tangent's distance to
        // zero, so that no zone of E − G ≤ 0 is stepped over.
        if rx > 0.0 {
            h = h.min((1.01 * fx / rx).max(1e-12 * h0));
        }
        let xn = x + dir * h;
        let fxn = f(xn);
        if fxn.is_nan() {
            return Err(ModelError::NotFinite {
                field: "potential",
                value: fxn,
            });
        }
        if fxn == f64::NEG_INFINITY {
            // G overflowed within the step: the zero lies closer.
            h *= 0.5;
            continue;
        }
        if fxn <= 0.0 {
            return Ok(brent(f, x, xn, fx, fxn));
        }
        let rn = rise(xn);
        if rx > 0.0 && rn <= 0.0 {
            let xb = brent(rise, x, xn, rx, rn);
            if law.potential(xb) > top {
                (top, top_at) = (law.potential(xb), xb);
            }
        }
        if e - fxn > top {
            (top, top_at) = (e - fxn, xn);
        }
        (x, fx, rx) = (xn, fxn, rn);
        h *= 1.5;
        if x.abs() > 1e150 {
            break;
        }
    }
    Err(ModelError::UnboundedMotion {
        energy: e,
        barrier: top,
        at: top_at,
    })
}
