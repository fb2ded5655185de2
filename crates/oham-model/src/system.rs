//! The equivalent local (memory-free) system of eq. (29), its friction law and its energy.
//!
//! Put `y(t) = ∫0^t μ e^{−μ(t−τ)} x'(τ) dτ`. Differentiating under the integral gives
//! `y' = μ (x' − y)`, `y(0) = 0`, so (29) is the three-dimensional autonomous system
//!
//! ```text
//! x' = v
//! v' = −2c y − x − α x³ − β sgn(v) − f0
//! y' = μ (v − y)
//! ```
//!
//! At `v = 0` the friction element can *hold* (stick): the mass stays at rest while the force the
//! spring, the offset and the memory put on it, `F = x + α x³ + f0 + 2c y`, stays within the
//! friction level, `|F| ≤ β` (Filippov's sliding mode on the surface `v = 0`). While stuck,
//! `x' = v' = 0` and `y' = −μ y`, so `y` relaxes and `F` changes; the mass slips again when `|F|`
//! reaches `β`, in the direction `−sgn F` of the net force.
//!
//! Without memory, viscous term, friction and forcing the motion is conservative and, where
//! bounded, periodic: [`period`] (the cubic spring's closed form [`duffing_period`] with
//! [`complete_elliptic_k`], or [`period_quadrature`] for any law) and [`turning_points`].

mod period;

pub use period::{
    PERIOD_MAX_NODES, Period, PeriodMethod, TURNING_POINT_SCAN_STEPS, complete_elliptic_k,
    duffing_period, period, period_quadrature, turning_points,
};

use crate::error::ModelError;
use crate::forcing::Forcing;
use crate::law::DamperLaw;
use crate::motion::{Mode, State};

/// The force `F = g(x) + 2c y` (`x + α x³ + f0 + 2c y` for the paper's law) that friction must
/// balance to hold the mass at `v = 0`.
pub fn holding_force<L: DamperLaw + ?Sized>(p: &L, x: f64, y: f64) -> f64 {
    p.holding_force(x, y)
}

/// The stick test `|g(x) + 2c y| ≤ φ(0)` (`|x + α x³ + f0 + 2c y| ≤ β` for the paper's law): can
/// friction hold the mass at rest? (The viscous and post-yield terms vanish at `v = 0`.)
pub fn can_hold<L: DamperLaw + ?Sized>(p: &L, x: f64, y: f64) -> bool {
    mode_at_rest(p, x, y) == Mode::Stick
}

/// The mode a state at rest (`v = 0`) enters: [`Mode::Stick`] if friction can hold it, else slip
/// in the direction `−sgn F` of the net force.
pub fn mode_at_rest<L: DamperLaw + ?Sized>(p: &L, x: f64, y: f64) -> Mode {
    let f = holding_force(p, x, y);
    if f.abs() <= p.yield_force() {
        Mode::Stick
    } else {
        Mode::slip_for(-f)
    }
}

/// Closed-form end of a stick phase that starts at `t_s` in `(x_s, 0, y_s)`.
///
/// While stuck, `x = x_s`, `v = 0` and `y = y_s e^{−μ(t−t_s)}`, so the holding force
/// `F(t) = G + 2c y_s e^{−μ(t−t_s)}` (`G = g(x_s)`, the part that does not relax)
/// moves monotonically from `F(t_s)` to `G`. If `|G| ≤ β + margin` (`β = φ(0)`, the yield
/// force) the mass never slips again (`None`); otherwise `|F|` reaches `β + margin` at
///
/// ```text
/// t_slip = t_s + (1/μ) ln( 2c y_s / ((β + margin) sgn G − G) )
/// ```
///
/// (`t_s` itself if `|F(t_s)|` is already at or beyond the level) and the mass slips in the
/// direction `−sgn G`: `Some((t_slip, mode))`. `margin` is `0` except where a caller needs the
/// next slip to start with a resolvable acceleration (the reference solver's degenerate zeros).
/// Both the reference solver and the OHAM segment driver use this one formula, for every law.
pub fn slip_time<L: DamperLaw + ?Sized>(
    p: &L,
    t_s: f64,
    x_s: f64,
    y_s: f64,
    margin: f64,
) -> Option<(f64, Mode)> {
    let level = p.yield_force() + margin;
    let g = holding_force(p, x_s, 0.0);
    if g.abs() <= level {
        return None;
    }
    let new_mode = Mode::slip_for(-g);
    let f_s = holding_force(p, x_s, y_s);
    if f_s.abs() >= level {
        return Some((t_s, new_mode));
    }
    // 2c y_s e^{−μτ} = level·sgn G − G  ⇒  τ = ln(2c y_s / (level·sgn G − G)) / μ.
    let d = level.copysign(g) - g;
    let ratio = 2.0 * p.c() * y_s / d;
    let tau = if ratio > 1.0 {
        ratio.ln() / p.mu()
    } else {
        0.0
    };
    Some((t_s + tau, new_mode))
}

/// The net non-friction force on the mass at rest under a forcing `F(t)`:
/// `F_net = g(x) + 2c y − F(t)` (friction must balance it to hold the mass).
pub fn net_force<L: DamperLaw + ?Sized>(p: &L, forcing: &Forcing, t: f64, x: f64, y: f64) -> f64 {
    if forcing.is_zero() {
        holding_force(p, x, y)
    } else {
        holding_force(p, x, y) - forcing.eval(t)
    }
}

/// The damper's resisting force on the mass at a sample `(t, s)` — memory, viscous and
/// friction, `2c y + c0 v + φ(|v|) sgn v` — the ordinate of the force–velocity and
/// force–displacement loops. Moving (`v ≠ 0`) it is the law's; at rest it is the memory plus
/// the friction that holds the mass, `−F_net` ([`net_force`]) clamped to `±φ(0)` (Filippov):
/// while stuck, `F(t) − g(x)`, the load friction balances.
pub fn resisting_force<L: DamperLaw + ?Sized>(p: &L, forcing: &Forcing, t: f64, s: &State) -> f64 {
    let memory = 2.0 * p.c() * s.y;
    if s.v != 0.0 {
        memory + p.dissipative_force(s.v, s.v.signum())
    } else {
        let level = p.yield_force();
        memory + (-net_force(p, forcing, t, s.x, s.y)).clamp(-level, level)
    }
}

/// The stick test under forcing: at `v = 0` and time `t` the mass sticks while
/// `|g(x) + 2c y − F(t)| ≤ φ(0)`, otherwise it slips in the direction `−sgn F_net`. With no
/// forcing this is [`mode_at_rest`] itself.
pub fn mode_at_rest_forced<L: DamperLaw + ?Sized>(
    p: &L,
    forcing: &Forcing,
    t: f64,
    x: f64,
    y: f64,
) -> Mode {
    if forcing.is_zero() {
        return mode_at_rest(p, x, y);
    }
    let f = net_force(p, forcing, t, x, y);
    if f.abs() <= p.yield_force() {
        Mode::Stick
    } else {
        Mode::slip_for(-f)
    }
}

/// The work bound of [`break_away`]: evaluations of the net force per stick phase.
pub const BREAK_AWAY_MAX_EVALS: usize = 1_000_000;

/// End of a stick phase that starts at `t_s` in `(x_s, 0, y_s)` under a forcing `F(t)`: the
/// first `t ∈ [t_s, t_max]` where `|F_net(t)| = β + margin`, with
/// `F_net(t) = g(x_s) + 2c y_s e^{−μ(t−t_s)} − F(t)` ([`net_force`]), and the slip direction
/// `−sgn F_net` there; `Ok(None)` if the mass is still stuck at `t_max`. The one break-away
/// root finder of the workspace: the reference and the OHAM driver both call it.
///
/// With no forcing this is the closed form [`slip_time`] (bit for bit; `t_max` is not used).
/// Otherwise the search is a *certified scan*: with `u±(t) = ±F_net(t) − (β + margin) < 0`
/// and `M ≥ sup |F_net''|` (`2c μ² |y(t)| + sup|F''|`; `F''` vanishes between a record's
/// samples, and the scan stops at every sample time, where `F'` jumps),
///
/// ```text
/// u±(t + τ) ≤ u±(t) ± F_net'(t) τ + M τ²/2,
/// ```
///
/// so no root lies before the first positive zero of the right-hand side,
/// `τ = 2|u| / (±F_net' + √(F_net'² + 2M|u|))`. The scan advances by that `τ` (never less
/// than `√(16 ε S / M)`, with `S` the scale of the forces: an excursion missed within such a
/// step is below `4εS`, the rounding level of `F_net` — a grazing touch), and the first
/// bracket is refined by Brent's method ([`brent`]) to machine precision.
///
/// # Errors
/// [`ModelError::BreakAwayUnbounded`] after [`BREAK_AWAY_MAX_EVALS`] evaluations, with the
/// time reached.
pub fn break_away<L: DamperLaw + ?Sized>(
    p: &L,
    forcing: &Forcing,
    t_s: f64,
    x_s: f64,
    y_s: f64,
    t_max: f64,
    margin: f64,
) -> Result<Option<(f64, Mode)>, ModelError> {
    if forcing.is_zero() {
        return Ok(slip_time(p, t_s, x_s, y_s, margin));
    }
    let level = p.yield_force() + margin;
    let (c2, mu) = (2.0 * p.c(), p.mu());
    let y_at = |t: f64| y_s * (-mu * (t - t_s)).exp();
    let g = |t: f64| holding_force(p, x_s, y_at(t)) - forcing.eval(t);
    let u = |t: f64| g(t).abs() - level;
    let g_s = g(t_s);
    if g_s.abs() >= level {
        return Ok(Some((t_s, Mode::slip_for(-g_s))));
    }
    let scale = p.restoring_magnitude(x_s) + (c2 * y_s).abs() + forcing.magnitude_bound() + level;
    let f_curv = forcing.curvature_bound();
    // The smallest positive zero of −d + slope·τ + Mτ²/2 (d > 0), ∞ if there is none.
    let safe = |d: f64, slope: f64, m: f64| {
        let den = slope + (slope * slope + 2.0 * m * d).sqrt();
        if den > 0.0 {
            2.0 * d / den
        } else {
            f64::INFINITY
        }
    };
    let mut t = t_s;
    let mut gt = g_s;
    for _ in 0..BREAK_AWAY_MAX_EVALS {
        let m = c2.abs() * mu * mu * y_at(t).abs() + f_curv;
        let dg = -c2 * mu * y_at(t) - forcing.derivative(t);
        let tau_plus = safe(level - gt, dg, m);
        let tau_minus = safe(level + gt, -dg, m);
        let floor = if m > 0.0 {
            (16.0 * f64::EPSILON * scale / m).sqrt()
        } else {
            0.0
        };
        let mut t_next = t + tau_plus.min(tau_minus).max(floor);
        if let Some(b) = forcing.next_break_after(t) {
            t_next = t_next.min(b);
        }
        t_next = t_next.min(t_max);
        if t_next <= t {
            t_next = t + 4.0 * f64::EPSILON * t.abs().max(1.0);
        }
        let u_next = u(t_next);
        if u_next >= 0.0 {
            let tb = brent(|s| -u(s), t, t_next, -u(t), -u_next);
            // Brent's estimate is within a few ulps of the root; step to its slipping side.
            let mut tb = tb;
            for _ in 0..64 {
                if u(tb) >= 0.0 || tb >= t_next {
                    break;
                }
                tb = tb.next_up();
            }
            let tb = tb.min(t_next);
            return Ok(Some((tb, Mode::slip_for(-g(tb)))));
        }
        if t_next >= t_max {
            return Ok(None);
        }
        t = t_next;
        gt = g(t);
    }
    Err(ModelError::BreakAwayUnbounded {
        t_stick: t_s,
        t_reached: t,
        evaluations: BREAK_AWAY_MAX_EVALS,
    })
}

/// Brent's method (`zeroin`) for a zero of `g` in `[a, b]`, `g(a) > 0 ≥ g(b)`, to machine
/// precision (at most 200 evaluations). The one scalar root finder of the break-away search
/// and of the reference's event location.
pub fn brent(g: impl Fn(f64) -> f64, a: f64, b: f64, fa: f64, fb: f64) -> f64 {
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if (fb > 0.0 && fc > 0.0) || (fb < 0.0 && fc < 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * f64::MIN_POSITIVE;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return b;
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * xm * q - (tol1 * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = g(b);
    }
    b
}

/// Right-hand side of the local system in a given mode.
///
/// Slip: `(v, −(2c y + c0 v + g(x) + φ(|v|)·s)/m_e, μ (v − y))` with `s = ±1`
/// (`(v, −2c y − x − α x³ − β·s − f0, μ (v − y))` for the paper's law). Stick: `(0, 0, −μ y)`.
pub fn rhs<L: DamperLaw + ?Sized>(p: &L, mode: Mode, s: &State) -> State {
    match mode {
        Mode::Stick => State::new(0.0, 0.0, -p.mu() * s.y),
        Mode::SlipPositive | Mode::SlipNegative => State::new(
            s.v,
            p.acceleration(s.x, s.v, s.y, mode.sign()),
            p.mu() * (s.v - s.y),
        ),
    }
}

/// Right-hand side of the forced local system: [`rhs`] with `F(t)/m_e` added to `v'` in slip
/// (stick is unchanged: friction balances the load). With no forcing this is [`rhs`] bit for
/// bit.
pub fn rhs_forced<L: DamperLaw + ?Sized>(
    p: &L,
    forcing: &Forcing,
    mode: Mode,
    t: f64,
    s: &State,
) -> State {
    let mut r = rhs(p, mode, s);
    if mode != Mode::Stick && !forcing.is_zero() {
        r.v += forcing.eval(t) / p.mass();
    }
    r
}

/// Energy `E = m_e v²/2 + G(x) + (c/μ) y²` (`v²/2 + x²/2 + α x⁴/4 + f0 x + (c/μ) y²` for the
/// paper's law).
///
/// Along solutions `dE/dt = −D ≤ 0` ([`dissipation_rate`]); the `(c/μ) y²` term is the
/// energy stored in the memory (Maxwell) element.
pub fn energy<L: DamperLaw + ?Sized>(p: &L, s: &State) -> f64 {
    p.energy(s.x, s.v, s.y)
}

/// Dissipation rate `−dE/dt = φ(|v|)|v| + c0 v² + 2c y²` (`β|v| + 2c y²` for the paper's law).
pub fn dissipation_rate<L: DamperLaw + ?Sized>(p: &L, s: &State) -> f64 {
    p.dissipation(s.v, s.y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Params;

    /// An independent event search: march with a step far below the forcing's period and
    /// bisect the first sign change of |F_net| − β (no derivative bounds).
    fn brute_force_break(p: &Params, f: &Forcing, t_s: f64, x_s: f64, y_s: f64, t_max: f64) -> f64 {
        let u = |t: f64| {
            (p.holding_force(x_s, y_s * (-p.mu() * (t - t_s)).exp()) - f.eval(t)).abs()
                - p.yield_force()
        };
        let dt = 1e-4;
        let mut t = t_s;
        while t < t_max {
            let t1 = (t + dt).min(t_max);
            if u(t1) >= 0.0 {
                let (mut a, mut b) = (t, t1);
                for _ in 0..200 {
                    let m = 0.5 * (a + b);
                    if u(m) >= 0.0 { b = m } else { a = m }
                }
                return b;
            }
            t = t1;
        }
        f64::INFINITY
    }

    #[test]
    fn no_forcing_is_the_closed_form() {
        let p = Params::new(0.4, 0.3, 0.5, 0.2, 0.05).unwrap();
        for (x, y) in [(0.3, -0.4), (0.1, 0.2), (-0.5, 0.6)] {
            assert_eq!(
                break_away(&p, &Forcing::none(), 1.5, x, y, 2.0, 0.0).unwrap(),
                slip_time(&p, 1.5, x, y, 0.0)
            );
            assert_eq!(
                mode_at_rest_forced(&p, &Forcing::none(), 3.0, x, y),
                mode_at_rest(&p, x, y)
            );
        }
    }

    #[test]
    fn harmonic_break_away_matches_an_independent_search() {
        let p = Params::new(0.3, 0.5, 0.2, 0.6, 0.0).unwrap();
        for (amp, w, x_s, y_s) in [
            (0.5, 1.3, 0.1, 0.2),
            (0.9, 0.4, 0.2, 0.3),
            (0.62, 3.0, 0.05, 0.0),
        ] {
            let f = Forcing::harmonic(amp, w, 0.3).unwrap();
            let t_s = 0.7;
            assert_eq!(mode_at_rest_forced(&p, &f, t_s, x_s, y_s), Mode::Stick);
            let got = break_away(&p, &f, t_s, x_s, y_s, 40.0, 0.0).unwrap();
            let want = brute_force_break(&p, &f, t_s, x_s, y_s, 40.0);
            let (tb, mode) = got.expect("the forcing beats friction");
            // Both are bisections to machine precision of the same simple root.
            assert!(
                (tb - want).abs() <= 1e-12 * want.abs().max(1.0),
                "{tb} vs {want}"
            );
            let net = net_force(&p, &f, tb, x_s, y_s * (-p.mu() * (tb - t_s)).exp());
            assert!((net.abs() - p.yield_force()).abs() <= 1e-13);
            assert_eq!(mode, Mode::slip_for(-net));
        }
    }

    #[test]
    fn weak_forcing_holds_and_records_stop_at_samples() {
        let p = Params::new(0.0, 1.0, 0.0, 0.6, 0.0).unwrap();
        let weak = Forcing::harmonic(0.5, 2.0, 0.0).unwrap();
        assert_eq!(
            break_away(&p, &weak, 0.0, 0.05, 0.0, 50.0, 0.0).unwrap(),
            None
        );
        // A ramp record: F = t on [0, 1], so |0.05 − t| reaches 0.6 at t = 0.65.
        let ramp = Forcing::force_record(&[0.0, 0.5, 1.0], &[0.0, 0.5, 1.0]).unwrap();
        let (tb, mode) = break_away(&p, &ramp, 0.0, 0.05, 0.0, 5.0, 0.0)
            .unwrap()
            .unwrap();
        assert!((tb - 0.65).abs() <= 1e-15, "{tb}");
        assert_eq!(mode, Mode::SlipPositive);
    }
}
