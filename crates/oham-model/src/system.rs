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
