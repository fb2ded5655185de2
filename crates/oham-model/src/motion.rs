//! The state of the local system (29) and the switching events of a motion: [`State`], the
//! [`Mode`] that governs it, and an [`Event`] of some [`EventKind`].

/// State of the local system: displacement, velocity and memory variable.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// Displacement `x`.
    pub x: f64,
    /// Velocity `v = x'`.
    pub v: f64,
    /// Memory `y = ∫0^t μ e^{−μ(t−τ)} x'(τ) dτ`.
    pub y: f64,
}

impl State {
    /// A state from its three components.
    pub const fn new(x: f64, v: f64, y: f64) -> Self {
        Self { x, v, y }
    }
    /// The components as an array `[x, v, y]`.
    pub const fn to_array(self) -> [f64; 3] {
        [self.x, self.v, self.y]
    }
    /// A state from an array `[x, v, y]`.
    pub const fn from_array(a: [f64; 3]) -> Self {
        Self {
            x: a[0],
            v: a[1],
            y: a[2],
        }
    }
}

/// Which smooth vector field governs the motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    /// Slipping with `v > 0`: `sgn(v) = +1`.
    SlipPositive,
    /// Slipping with `v < 0`: `sgn(v) = −1`.
    SlipNegative,
    /// Held by friction at `v = 0`.
    Stick,
}

impl Mode {
    /// The value `sgn(v)` takes in this mode (`0` in stick, where friction balances the load).
    pub const fn sign(self) -> f64 {
        match self {
            Mode::SlipPositive => 1.0,
            Mode::SlipNegative => -1.0,
            Mode::Stick => 0.0,
        }
    }
    /// The slip mode for a velocity sign (`v > 0` gives [`Mode::SlipPositive`]).
    pub fn slip_for(direction: f64) -> Self {
        if direction > 0.0 {
            Mode::SlipPositive
        } else {
            Mode::SlipNegative
        }
    }
}

/// What happened at a switching event of a motion (a numerical solution's or an
/// approximation's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EventKind {
    /// `v` crossed zero and friction could not hold the mass: the slip direction flipped.
    Reversal,
    /// `v` reached zero (or started at zero) and friction holds the mass: stick begins.
    Stick,
    /// The holding force `|x + αx³ + f0 + 2cy|` reached `β`: stick ends, slip begins.
    Slip,
}

impl std::fmt::Display for EventKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            EventKind::Reversal => "reversal",
            EventKind::Stick => "stick",
            EventKind::Slip => "slip",
        })
    }
}

/// A located switching event: its time, kind and the state there (`v = 0` exactly).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Event time.
    pub t: f64,
    /// What happened.
    pub kind: EventKind,
    /// The state at the event.
    pub state: State,
}
