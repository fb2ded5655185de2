//! Parameters of the damper, in dimensionless (29)–(30) and dimensional (10)–(11) form.

use crate::error::{ModelError, finite, non_negative, positive};
use crate::jet::Jet;
use crate::law::{DamperLaw, LawStructure, general};

/// Dimensionless damper parameters of eq. (29): `c`, `μ`, `α`, `β`, `f0`.
///
/// ```text
/// x'' + 2c ∫0^t μ e^{−μ(t−τ)} x'(τ) dτ + x + α x³ + β sgn(x') + f0 = 0        (29)
/// ```
///
/// Invariants (checked by [`Params::new`]): every value finite, `c ≥ 0`, `μ > 0`, `β ≥ 0`.
/// `α` and `f0` may have either sign (a softening spring, an offset either way).
///
/// The paper's law is what [`Params::new`] builds. The other built-in laws of
/// [`DamperLaw`](crate::DamperLaw) add a viscous term ([`Params::with_viscous`]), a Herschel–Bulkley
/// post-yield branch ([`Params::with_herschel_bulkley`]) or an added fluid mass
/// ([`Params::with_added_mass`]); `Params` implements [`DamperLaw`] for all of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    c: f64,
    mu: f64,
    alpha: f64,
    beta: f64,
    f0: f64,
    /// Viscous coefficient `c0 ≥ 0` (Bingham with viscosity, eq. (2)).
    c0: f64,
    /// Herschel–Bulkley consistency `k ≥ 0` (eq. (3)); 0 for the other laws.
    consistency: f64,
    /// Herschel–Bulkley flow index `m > 0`: `φ = β + k|v|^{1/m}`.
    flow_index: f64,
    /// Li's added fluid mass `m_a` (eq. (7)); the effective mass is `1 + m_a`.
    added_mass: f64,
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
            c0: 0.0,
            consistency: 0.0,
            flow_index: 1.0,
            added_mass: 0.0,
        })
    }

    /// Add viscous damping `c0·x'` (Stanway's Bingham model, eq. (2)): `c0` is added to the
    /// viscous coefficient already there.
    ///
    /// # Errors
    /// [`ModelError`] if `c0` is not finite and `≥ 0`.
    pub fn with_viscous(mut self, c0: f64) -> Result<Self, ModelError> {
        self.c0 += non_negative("c0", c0)?;
        Ok(self)
    }

    /// Replace the Coulomb friction `β` by the Herschel–Bulkley law (eq. (3))
    /// `φ(|v|) = β + k|v|^{1/m}`: consistency `k ≥ 0`, flow index `m > 0`. `k = 0` is the
    /// Coulomb law itself; `m = 1` is viscous damping with coefficient `k` and is stored as
    /// such ([`Params::with_viscous`]), so the two give identical results.
    ///
    /// # Errors
    /// [`ModelError`] for `k` not finite and `≥ 0` (field `consistency`) or `m` not finite
    /// and `> 0` (field `flow_index`).
    pub fn with_herschel_bulkley(mut self, k: f64, m: f64) -> Result<Self, ModelError> {
        let k = non_negative("consistency", k)?;
        let m = positive("flow_index", m)?;
        self.consistency = 0.0;
        self.flow_index = 1.0;
        if k == 0.0 {
            return Ok(self);
        }
        if m == 1.0 {
            return self.with_viscous(k);
        }
        self.consistency = k;
        self.flow_index = m;
        Ok(self)
    }

    /// Add a fluid mass `m_a ≥ 0` to the unit mass (Li's model, eq. (7)): the law becomes
    /// `(1 + m_a) x'' + … = 0`.
    ///
    /// # Errors
    /// [`ModelError`] if `m_a` is not finite and `≥ 0` (field `added_mass`).
    pub fn with_added_mass(mut self, m_a: f64) -> Result<Self, ModelError> {
        self.added_mass += non_negative("added_mass", m_a)?;
        Ok(self)
    }

    /// Viscous coefficient `c0` (0 for the paper's law).
    pub const fn c0(&self) -> f64 {
        self.c0
    }
    /// Herschel–Bulkley consistency `k` (0 unless [`Params::with_herschel_bulkley`]).
    pub const fn consistency(&self) -> f64 {
        self.consistency
    }
    /// Herschel–Bulkley flow index `m` (1 unless [`Params::with_herschel_bulkley`]).
    pub const fn flow_index(&self) -> f64 {
        self.flow_index
    }
    /// Effective mass `1 + m_a`.
    pub fn mass(&self) -> f64 {
        1.0 + self.added_mass
    }
    /// The added fluid mass `m_a` (0 unless [`Params::with_added_mass`]).
    pub const fn added_mass(&self) -> f64 {
        self.added_mass
    }
    /// Whether this is the paper's law (29): no viscous term, Coulomb friction, unit mass.
    pub fn is_paper_law(&self) -> bool {
        // (`&`, not `&&`: three compares and no branches, on every right-hand side.)
        (self.c0 == 0.0) & (self.consistency == 0.0) & (self.mass() == 1.0)
    }
    /// The law's name: `"paper"`, `"bingham"` (with a viscous term) or `"herschel-bulkley"`
    /// (each possibly with an added mass).
    pub fn law_name(&self) -> &'static str {
        if self.consistency != 0.0 {
            "herschel-bulkley"
        } else if self.c0 != 0.0 {
            "bingham"
        } else {
            "paper"
        }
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
            c0: 0.0,
            consistency: 0.0,
            flow_index: 1.0,
            added_mass: 0.0,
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
        Dimensional::new(DimensionalSpec {
            m,
            c_bar: 2.0 * p.c * (k * m).sqrt(),
            mu_bar: p.mu * scaling.omega_n(),
            k,
            alpha: p.alpha,
            beta: p.beta,
            f0: p.f0,
            a: self.a,
            x_dot0: self.v0 * scaling.omega_n(),
        })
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

/// The values of a [`Dimensional`] damper, unvalidated: what [`Dimensional::new`] checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DimensionalSpec {
    /// Mass `m > 0`.
    pub m: f64,
    /// Damping coefficient `c̄ ≥ 0` of the memory term.
    pub c_bar: f64,
    /// Relaxation rate `μ̄ > 0` (per unit dimensional time).
    pub mu_bar: f64,
    /// Linear stiffness `k > 0`.
    pub k: f64,
    /// Cubic stiffness coefficient `α` (the cubic stiffness is `α k`).
    pub alpha: f64,
    /// Friction level `β ≥ 0` (the friction force is `k β`).
    pub beta: f64,
    /// Offset `f0` (the offset force is `k f0`).
    pub f0: f64,
    /// Initial displacement `A`.
    pub a: f64,
    /// Initial physical velocity `ẋ(0)`.
    pub x_dot0: f64,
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
    pub fn new(spec: DimensionalSpec) -> Result<Self, ModelError> {
        let DimensionalSpec {
            m,
            c_bar,
            mu_bar,
            k,
            alpha,
            beta,
            f0,
            a,
            x_dot0,
        } = spec;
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

/// The built-in laws (see [`DamperLaw`](crate::DamperLaw)). For the paper's law every method evaluates the
/// expression the code used before laws existed, operation for operation, so results are
/// bit-identical; the other laws take the general form.
impl DamperLaw for Params {
    fn c(&self) -> f64 {
        self.c
    }
    fn mu(&self) -> f64 {
        self.mu
    }
    fn mass(&self) -> f64 {
        Params::mass(self)
    }
    fn viscous(&self) -> f64 {
        self.c0
    }
    /// The damper's offset is `f0` (eq. (10)): [`DamperLaw::damper_force`] includes it.
    fn damper_offset(&self) -> f64 {
        self.f0
    }
    fn restoring(&self, x: f64) -> f64 {
        x + self.alpha * x * x * x + self.f0
    }
    fn restoring_slope(&self, x: f64) -> f64 {
        1.0 + 3.0 * self.alpha * x * x
    }
    fn restoring_magnitude(&self, x: f64) -> f64 {
        x.abs() + self.alpha.abs() * x.abs().powi(3) + self.f0.abs()
    }
    fn potential(&self, x: f64) -> f64 {
        let x2 = x * x;
        0.5 * x2 + 0.25 * self.alpha * x2 * x2 + self.f0 * x
    }
    fn friction(&self, speed: f64) -> f64 {
        if self.consistency == 0.0 {
            self.beta
        } else {
            self.beta + self.consistency * speed.powf(1.0 / self.flow_index)
        }
    }
    fn friction_slope(&self, speed: f64) -> f64 {
        if self.consistency == 0.0 {
            0.0
        } else {
            let e = 1.0 / self.flow_index;
            self.consistency * e * speed.powf(e - 1.0)
        }
    }
    fn yield_force(&self) -> f64 {
        self.beta
    }
    /// `β = 0` and no Herschel–Bulkley branch (what [`DamperLaw::structure`] says, without
    /// building it).
    fn is_frictionless(&self) -> bool {
        self.beta == 0.0 && self.consistency == 0.0
    }
    /// `c = 0`, `c0 = 0` and no friction: eq. (29) is then the free Duffing oscillator
    /// `m_e x'' + x + αx³ + f0 = 0`.
    fn is_conservative(&self) -> bool {
        self.c == 0.0 && self.c0 == 0.0 && self.is_frictionless()
    }
    /// `(1, α)` without an offset (`f0 = 0`).
    fn cubic_spring(&self) -> Option<(f64, f64)> {
        (self.f0 == 0.0).then_some((1.0, self.alpha))
    }
    /// Spring powers 1 (and 3 if `α ≠ 0`), friction powers 0 (if `β ≠ 0`) and `1/m` (if
    /// `k ≠ 0`), memory if `c ≠ 0`; the paper's case gives [`LawStructure::paper`]. The viscous
    /// term and the offset add no shape of their own (rate `λ` harmonic 1, the constant).
    fn structure(&self) -> Option<LawStructure> {
        let mut spring_powers = vec![1];
        if self.alpha != 0.0 {
            spring_powers.push(3);
        }
        let mut friction_powers = Vec::new();
        if self.beta != 0.0 {
            friction_powers.push(0.0);
        }
        if self.consistency != 0.0 {
            friction_powers.push(1.0 / self.flow_index);
        }
        Some(LawStructure {
            spring_powers,
            friction_powers,
            memory: self.c != 0.0,
        })
    }
    /// The harmonic-balance frequency of [`general::frequency_guess`] in closed form for the
    /// Duffing spring (the energy taken with unit mass, as the optimiser's starts always were).
    fn frequency_guess(&self, x: f64, v: f64) -> f64 {
        let al = self.alpha;
        let e = 0.5 * v * v + 0.5 * x * x + 0.25 * al * x.powi(4);
        // a² solves (α/4) A² + A/2 − e = 0 for A = a².
        let a2 = if al > 0.0 {
            (-0.5 + (0.25 + al * e).sqrt()) / (0.5 * al)
        } else {
            2.0 * e
        };
        // The effective mass of the law (1 for the paper's; dividing by it is then exact).
        let w2 = (1.0 + 0.75 * al * a2) / self.mass();
        if w2.is_finite() && w2 > 0.0 {
            w2.sqrt()
        } else {
            1.0
        }
    }
    fn residual_with_sign(&self, j: &Jet, s: f64) -> f64 {
        if self.is_paper_law() {
            j.ddx
                + 2.0 * self.c * j.memory
                + j.x
                + self.alpha * j.x * j.x * j.x
                + self.beta * s
                + self.f0
        } else {
            general::residual_with_sign(self, j, s)
        }
    }
    /// Without a velocity term and with unit mass (the paper's law, away from a viscous or
    /// post-yield slope) the expression the optimiser used before laws existed.
    fn residual_variation(&self, x_slope: f64, v_slope: f64, d: &Jet) -> f64 {
        if v_slope == 0.0 && self.mass() == 1.0 {
            d.ddx + 2.0 * self.c * d.memory + x_slope * d.x
        } else {
            general::residual_variation(self, x_slope, v_slope, d)
        }
    }
    /// Without a velocity term and with unit mass the expression the error estimate used
    /// before laws existed.
    fn variation_acceleration(&self, r: f64, x_slope: f64, v_slope: f64, d: &Jet) -> f64 {
        if v_slope == 0.0 && self.mass() == 1.0 {
            -r - 2.0 * self.c * d.memory - x_slope * d.x
        } else {
            general::variation_acceleration(self, r, x_slope, v_slope, d)
        }
    }
    // (`#[inline]`: the integrators' stages call it across the crate boundary.)
    #[inline]
    fn acceleration(&self, x: f64, v: f64, y: f64, s: f64) -> f64 {
        if self.is_paper_law() {
            -self.holding_force(x, y) - self.beta * s
        } else {
            general::acceleration(self, x, v, y, s)
        }
    }
    fn energy(&self, x: f64, v: f64, y: f64) -> f64 {
        if self.is_paper_law() {
            let x2 = x * x;
            0.5 * v * v
                + 0.5 * x2
                + 0.25 * self.alpha * x2 * x2
                + self.f0 * x
                + self.c / self.mu * y * y
        } else {
            general::energy(self, x, v, y)
        }
    }
    fn dissipation(&self, v: f64, y: f64) -> f64 {
        if self.is_paper_law() {
            self.beta * v.abs() + 2.0 * self.c * y * y
        } else {
            general::dissipation(self, v, y)
        }
    }
}
