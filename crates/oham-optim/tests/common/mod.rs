//! A damper law of the test's own type, not one of `Params`' built-in laws: everything it
//! reaches in the optimiser goes through the `DamperLaw` trait.

use oham_model::DamperLaw;

/// `m_e x'' + 2c y + c0 x' + g(x) + φ(|x'|) sgn x' = 0` with a hardening spring and offset
/// `g(x) = x + γx³ + f0`, a friction that saturates with the speed,
/// `φ(|v|) = β (1 + σ(1 − e^{−|v|/v_s}))`, a viscous term, a mass and the memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saturating {
    pub mass: f64,
    pub c0: f64,
    pub c: f64,
    pub mu: f64,
    pub gamma: f64,
    pub f0: f64,
    pub beta: f64,
    pub sigma: f64,
    pub v_s: f64,
}

impl Saturating {
    /// The values the tests use (a damper no other test names).
    pub const EXAMPLE: Saturating = Saturating {
        mass: 1.25,
        c0: 0.04,
        c: 0.15,
        mu: 6.0,
        gamma: 0.3,
        f0: 0.03,
        beta: 0.12,
        sigma: 0.8,
        v_s: 0.4,
    };
}

impl DamperLaw for Saturating {
    fn c(&self) -> f64 {
        self.c
    }
    fn mu(&self) -> f64 {
        self.mu
    }
    fn mass(&self) -> f64 {
        self.mass
    }
    fn viscous(&self) -> f64 {
        self.c0
    }
    fn restoring(&self, x: f64) -> f64 {
        x + self.gamma * x * x * x + self.f0
    }
    fn restoring_slope(&self, x: f64) -> f64 {
        1.0 + 3.0 * self.gamma * x * x
    }
    fn potential(&self, x: f64) -> f64 {
        0.5 * x * x + 0.25 * self.gamma * x * x * x * x + self.f0 * x
    }
    fn friction(&self, speed: f64) -> f64 {
        self.beta * (1.0 + self.sigma * (1.0 - (-speed / self.v_s).exp()))
    }
    fn friction_slope(&self, speed: f64) -> f64 {
        self.beta * self.sigma * (-speed / self.v_s).exp() / self.v_s
    }
}
