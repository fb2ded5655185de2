//! What an approximation reports at one time: its [`Jet`] (value, derivatives, memory), and the
//! [`Candidate`] trait of anything that can be evaluated that way.

/// A candidate `x(t)` at one time: value, derivatives and memory
/// `y(t) = ∫0^t μ e^{−μ(t−τ)} x'(τ) dτ`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Jet {
    /// `x(t)`.
    pub x: f64,
    /// `x'(t)`.
    pub dx: f64,
    /// `x''(t)`.
    pub ddx: f64,
    /// The memory value `y(t)` (history included).
    pub memory: f64,
}

/// A candidate that can be evaluated at any time in its range.
pub trait Candidate {
    /// The candidate's [`Jet`] at `t`.
    fn jet(&self, t: f64) -> Jet;
}
