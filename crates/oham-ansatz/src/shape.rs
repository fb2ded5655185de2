//! The basis functions of a built ansatz: `s^n e^{−(rλ + f)s} {cos | sin}((hω + Ω)s)`, `Ω`
//! a fixed frequency (0 for the free vibration's shapes; a forcing frequency's multiple for
//! the forced eq. (29) + F).

/// Largest number of shapes a builder accepts.
pub const MAX_SHAPES: usize = 64;
/// Largest number of distinct exponents `(r, f, h)` (x0's included).
pub const MAX_GROUPS: usize = 64;
/// Largest polynomial degree of a shape.
pub const MAX_POWER: u32 = 8;

/// `cos` or `sin`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Trig {
    /// `cos(h ω s)`.
    Cos,
    /// `sin(h ω s)`.
    Sin,
}

/// One basis function
/// `s^power · e^{−(rate_lambda·λ + rate_fixed)·s} · trig((harmonic·ω + frequency_fixed)·s)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// Power of `s`.
    pub power: u32,
    /// Decay rate as a multiple of `λ` (the paper uses 1 and 3; 0 for undamped terms).
    pub rate_lambda: f64,
    /// Fixed extra decay rate (e.g. `μ` for the `e^{−μt}` shape of `N(z0)`); default 0.
    pub rate_fixed: f64,
    /// Harmonic: multiple of `ω` (0 for a pure exponential, which must be `Cos`, or for a
    /// shape of fixed frequency).
    pub harmonic: u32,
    /// Fixed extra angular frequency `Ω ≥ 0`, not a parameter (e.g. `kΩ` of a harmonic
    /// forcing `F cos(Ωt + φ)`, [`crate::AnsatzBuilder::forcing_shapes`]); default 0.
    pub frequency_fixed: f64,
    /// `cos` or `sin`.
    pub trig: Trig,
}

impl Shape {
    /// `s^power e^{−rate_lambda·λ s} trig(harmonic·ω s)`.
    pub const fn new(power: u32, rate_lambda: f64, harmonic: u32, trig: Trig) -> Self {
        Self {
            power,
            rate_lambda,
            rate_fixed: 0.0,
            harmonic,
            frequency_fixed: 0.0,
            trig,
        }
    }

    /// The same shape with a fixed extra angular frequency (`trig((hω + Ω)s)`).
    pub const fn with_fixed_frequency(mut self, frequency: f64) -> Self {
        self.frequency_fixed = frequency;
        self
    }

    /// The shape's angular frequency `hω + Ω` at `ω = w` (without a fixed frequency exactly
    /// `hω`, as before fixed frequencies existed).
    pub(crate) fn frequency(&self, w: f64) -> f64 {
        if self.frequency_fixed == 0.0 {
            f64::from(self.harmonic) * w
        } else {
            f64::from(self.harmonic) * w + self.frequency_fixed
        }
    }

    /// The same shape with an extra fixed decay rate.
    pub const fn with_fixed_rate(mut self, rate: f64) -> Self {
        self.rate_fixed = rate;
        self
    }

    /// `(φ(0), φ'(0))` for the given `λ`, `ω`.
    pub(crate) fn ic(&self, l: f64, w: f64) -> (f64, f64) {
        match (self.power, self.trig) {
            (0, Trig::Cos) => (1.0, -(self.rate_lambda * l + self.rate_fixed)),
            (0, Trig::Sin) => (0.0, self.frequency(w)),
            (1, Trig::Cos) => (0.0, 1.0),
            _ => (0.0, 0.0),
        }
    }

    /// `(∂φ'(0)/∂λ, ∂φ'(0)/∂ω)` (`φ(0)` never depends on λ, ω).
    pub(crate) fn dic(&self) -> (f64, f64) {
        match (self.power, self.trig) {
            (0, Trig::Cos) => (-self.rate_lambda, 0.0),
            (0, Trig::Sin) => (0.0, f64::from(self.harmonic)),
            _ => (0.0, 0.0),
        }
    }

    pub(crate) fn same_exponent(&self, o: &Shape) -> bool {
        self.rate_lambda == o.rate_lambda
            && self.rate_fixed == o.rate_fixed
            && self.harmonic == o.harmonic
            && self.frequency_fixed == o.frequency_fixed
    }
}
