//! Parameters of the damper, in dimensionless (29)–(30) and dimensional (10)–(11) form.

use crate::error::{ModelError, finite, non_negative, positive};

/// Dimensionless damper parameters of eq. (29): `c`, `μ`, `α`, `β`, `f0`.
///
/// ```text
/// x'' + 2c ∫0^t μ e^{−μ(t−τ)} x'(τ) dτ + x + α x³ + β sgn(x') + f0 = 0        (29)
/// ```
///
/// Invariants (checked by [`Params::new`]): every value finite, `c ≥ 0`, `μ > 0`, `β ≥ 0`.
/// `α` and `f0` may have either sign (a softening spring, an offset either way).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    c: f64,
    mu: f64,
    alpha: f64,
    beta: f64,
    f0: f64,
}

impl Params {
    /// Validated constructor.
    ///
    /// # Errors
    /// [`ModelError`] naming the first field that is non-finite or out of range.
    pub fn new(c: f64, mu: f64, alpha: f64, beta: f64, f0: f64) -> Result<Self, ModelError> {
        Ok(Self {
            c: non_negative("c", c)?,
            mu: positive("mu", mu)?,
            alpha: finite("alpha", alpha)?,
            beta: non_negative("beta", beta)?,
            f0: finite("f0", f0)?,
        })
    }

    /// Damping coefficient `c = c̄ / (2√(k m))` of the memory term.
    pub const fn c(&self) -> f64 {
        self.c
    }
    /// Relaxation rate `μ = μ̄ √(m/k)` of the exponential kernel.
    pub const fn mu(&self) -> f64 {
        self.mu
    }
    /// Cubic stiffness coefficient `α`.
    pub const fn alpha(&self) -> f64 {
        self.alpha
    }
    /// Friction (yield) level `β`: the Coulomb force divided by `k`.
    pub const fn beta(&self) -> f64 {
        self.beta
    }
    /// Force offset `f0` (divided by `k`).
    pub const fn f0(&self) -> f64 {
        self.f0
    }
}

/// A complete dimensionless initial-value problem: parameters plus the initial conditions (30)
/// `x(0) = A`, `x'(0) = v0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    params: Params,
    a: f64,
    v0: f64,
}

impl Case {
    /// The parameter set of the paper's §4: `c = 0.1, μ = 20, α = 1, β = 0.1, f0 = 0.1, A = 5,
    /// v0 = 0.1`.
    pub const PAPER: Case = Case {
        params: Params {
            c: 0.1,
            mu: 20.0,
            alpha: 1.0,
            beta: 0.1,
            f0: 0.1,
        },
        a: 5.0,
        v0: 0.1,
    };

    /// Validated constructor.
    ///
    /// # Errors
    /// [`ModelError::NotFinite`] if `a` or `v0` is not finite.
    pub fn new(params: Params, a: f64, v0: f64) -> Result<Self, ModelError> {
        Ok(Self {
            params,
            a: finite("A", a)?,
            v0: finite("v0", v0)?,
        })
    }

    /// The damper parameters.
    pub const fn params(&self) -> &Params {
        &self.params
    }
    /// Initial displacement `A = x(0)`.
    pub const fn a(&self) -> f64 {
        self.a
    }
    /// Initial (dimensionless) velocity `v0 = x'(0)`.
    pub const fn v0(&self) -> f64 {
        self.v0
    }

    /// Convert to dimensional form for a chosen mass `m` and stiffness `k` (the inverse of
    /// [`Dimensional::to_dimensionless`]).
    ///
    /// # Errors
    /// [`ModelError`] if `m` or `k` is not finite and positive.
    pub fn to_dimensional(&self, m: f64, k: f64) -> Result<Dimensional, ModelError> {
        let scaling = Scaling::new(m, k)?;
        let p = &self.params;
        Dimensional::new(
            m,
            2.0 * p.c * (k * m).sqrt(),
            p.mu * scaling.omega_n(),
            k,
            p.alpha,
            p.beta,
            p.f0,
            self.a,
            self.v0 * scaling.omega_n(),
        )
    }
}

/// The time scale linking dimensional time `t̄` and dimensionless time `t`.
///
/// The paper prints eq. (28) as `t = t̄ √(m/k)`. That is inverted: only `t = t̄ √(k/m)`
/// (dimensionless time = natural frequency × time) turns `m ẍ + k x` into `x'' + x` and agrees
/// with the paper's own `c = c̄/(2√(km))`, `μ = μ̄ √(m/k)` and with (11) `ẋ(0) = v0 √(k/m)`.
/// This type implements the corrected scaling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scaling {
    omega_n: f64,
}

impl Scaling {
    /// The scaling for mass `m` and linear stiffness `k`.
    ///
    /// # Errors
    /// [`ModelError`] if `m` or `k` is not finite and positive.
    pub fn new(m: f64, k: f64) -> Result<Self, ModelError> {
        let m = positive("m", m)?;
        let k = positive("k", k)?;
        Ok(Self {
            omega_n: (k / m).sqrt(),
        })
    }
    /// Natural frequency `ω_n = √(k/m)`: dimensionless time per unit of dimensional time.
    pub const fn omega_n(&self) -> f64 {
        self.omega_n
    }
    /// Corrected eq. (28): `t = t̄ √(k/m)`.
    pub fn to_dimensionless_time(&self, t_bar: f64) -> f64 {
        t_bar * self.omega_n
    }
    /// Inverse of (28): `t̄ = t √(m/k)`.
    pub fn to_dimensional_time(&self, t: f64) -> f64 {
        t / self.omega_n
    }
    /// Dimensionless velocity `x' = ẋ / ω_n` from a dimensional one.
    pub fn to_dimensionless_velocity(&self, x_dot: f64) -> f64 {
        x_dot / self.omega_n
    }
    /// Dimensional velocity `ẋ = ω_n x'` from a dimensionless one.
    pub fn to_dimensional_velocity(&self, v: f64) -> f64 {
        v * self.omega_n
    }
}

/// Dimensional damper of eq. (10) with initial conditions (11):
///
/// ```text
/// m ẍ + c̄ ∫0^t̄ μ̄ e^{−μ̄(t̄−τ̄)} ẋ(τ̄) dτ̄ + k x + α k x³ + k β sgn(ẋ) + k f0 = 0      (10)
/// x(0) = A,  ẋ(0) = v0 √(k/m)                                                      (11)
/// ```
///
/// `x_dot0` is the physical initial velocity ẋ(0); the dimensionless `v0` of (30) is
/// `x_dot0 / √(k/m)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dimensional {
    m: f64,
    c_bar: f64,
    mu_bar: f64,
    k: f64,
    alpha: f64,
    beta: f64,
    f0: f64,
    a: f64,
    x_dot0: f64,
}

impl Dimensional {
    /// Validated constructor: every value finite, `m, k, μ̄ > 0`, `c̄ ≥ 0`, `β ≥ 0`.
    ///
    /// # Errors
    /// [`ModelError`] naming the first offending field.
    pub fn new(
        m: f64,
        c_bar: f64,
        mu_bar: f64,
        k: f64,
        alpha: f64,
        beta: f64,
        f0: f64,
        a: f64,
        x_dot0: f64,
    ) -> Result<Self, ModelError> {
        Ok(Self {
            m: positive("m", m)?,
            c_bar: non_negative("c_bar", c_bar)?,
            mu_bar: positive("mu_bar", mu_bar)?,
            k: positive("k", k)?,
            alpha: finite("alpha", alpha)?,
            beta: non_negative("beta", beta)?,
            f0: finite("f0", f0)?,
            a: finite("A", a)?,
            x_dot0: finite("x_dot0", x_dot0)?,
        })
    }

    /// Mass `m`.
    pub const fn m(&self) -> f64 {
        self.m
    }
    /// Damping coefficient `c̄` of the memory term.
    pub const fn c_bar(&self) -> f64 {
        self.c_bar
    }
    /// Relaxation rate `μ̄` (per unit dimensional time).
    pub const fn mu_bar(&self) -> f64 {
        self.mu_bar
    }
    /// Linear stiffness `k`.
    pub const fn k(&self) -> f64 {
        self.k
    }
    /// Cubic stiffness coefficient `α` (the cubic stiffness is `α k`).
    pub const fn alpha(&self) -> f64 {
        self.alpha
    }
    /// Friction level `β` (the friction force is `k β`).
    pub const fn beta(&self) -> f64 {
        self.beta
    }
    /// Offset `f0` (the offset force is `k f0`).
    pub const fn f0(&self) -> f64 {
        self.f0
    }
    /// Initial displacement `A`.
    pub const fn a(&self) -> f64 {
        self.a
    }
    /// Initial physical velocity `ẋ(0)`.
    pub const fn x_dot0(&self) -> f64 {
        self.x_dot0
    }

    /// The time scale `ω_n = √(k/m)` (corrected eq. (28)).
    pub fn scaling(&self) -> Scaling {
        Scaling {
            omega_n: (self.k / self.m).sqrt(),
        }
    }

    /// Eqs. (28)–(30): the dimensionless case, `c = c̄/(2√(km))`, `μ = μ̄ √(m/k)`,
    /// `v0 = ẋ(0)/√(k/m)`; `α`, `β`, `f0`, `A` carry over unchanged.
    ///
    /// # Errors
    /// Cannot fail for a validated `Dimensional` except through overflow to a non-finite value.
    pub fn to_dimensionless(&self) -> Result<Case, ModelError> {
        let s = self.scaling();
        let params = Params::new(
            self.c_bar / (2.0 * (self.k * self.m).sqrt()),
            self.mu_bar / s.omega_n(),
            self.alpha,
            self.beta,
            self.f0,
        )?;
        Case::new(params, self.a, s.to_dimensionless_velocity(self.x_dot0))
    }

    /// Left-hand side of eq. (10) for given dimensional `x`, `ẍ`, the memory integral
    /// `ȳ = ∫0^t̄ μ̄ e^{−μ̄(t̄−τ̄)} ẋ(τ̄) dτ̄` and the value of `sgn(ẋ)` (the caller chooses the
    /// value at `ẋ = 0`).
    pub fn residual(&self, x: f64, x_ddot: f64, memory: f64, sgn_v: f64) -> f64 {
        self.m * x_ddot
            + self.c_bar * memory
            + self.k * x
            + self.alpha * self.k * x * x * x
            + self.k * self.beta * sgn_v
            + self.k * self.f0
    }
}
