//! Damper laws: the [`DamperLaw`] trait (its docs carry the laws' table), its forwarding to
//! references and smart pointers, and the general forms of its provided methods ([`general`]).

use crate::jet::Jet;

/// A damper law: the one place where the forces of the equation are written. Implementors
/// supply the forces; the residual, its partial derivatives, the stick test, the right-hand
/// side and the energy follow.
///
/// The paper's §1 surveys the MR damper models its eq. (10) comes from. Every law here has the
/// form
///
/// ```text
/// m_e x'' + 2c·y + c0·x' + g(x) + φ(|x'|)·sgn(x') = 0,      y' = μ (x' − y)
/// ```
///
/// with a restoring force `g` (spring and offset), a viscous coefficient `c0 ≥ 0`, a friction
/// law `φ(|v|) ≥ 0` whose value at rest `φ(0)` is the yield force, the Maxwell memory `(c, μ)`
/// of eq. (29), and an effective mass `m_e > 0`. [`DamperLaw`] is that form as a trait;
/// everything else in the workspace — the residual, the local system's right-hand side, the
/// stick test, the energy balance — is derived from its methods (module [`crate::system`],
/// [`crate::residual`]).
///
/// The built-in laws are carried by [`Params`](crate::Params), which implements the trait:
///
/// | law | `g(x)` | `c0` | `φ(|v|)` | `m_e` | source |
/// |:--|:--|:--|:--|:--|:--|
/// | the paper's (29) (default) | `x + αx³ + f0` | 0 | `β` | 1 | (10), (29) |
/// | Bingham with viscosity (Stanway) | same | `c0` | `β` | 1 | (2) |
/// | Herschel–Bulkley | same | `c0` | `β + k|v|^{1/m}` | 1 | (3) |
/// | Li's added fluid mass | same | any | any | `1 + m_a` | (7) |
///
/// with [`Params::with_viscous`](crate::Params::with_viscous),
/// [`Params::with_herschel_bulkley`](crate::Params::with_herschel_bulkley),
/// [`Params::with_added_mass`](crate::Params::with_added_mass). The field dependence of eq.
/// (4), `Y(B) = Y∞ + (Y0 − Y∞)(2e^{−Bα} − e^{−2Bα})`, maps a field density to any of these
/// parameters ([`field_dependent`]).
///
/// **Bit-identity.** A `Params` built by [`Params::new`](crate::Params::new) alone is the
/// paper's law, and its trait methods evaluate the very expressions the code used before laws
/// existed (same operations in the same order), so the paper's reproduction is unchanged bit
/// for bit. A Herschel–Bulkley law with `k = 0` is the paper's law; one with index `m = 1` is
/// stored as Bingham with viscosity `c0 + k` (the same law, and the same bits).
///
/// **Laws with internal state.** The Bingham body (5) and Gamota–Filisko (6) put a spring and
/// dashpot in series with the friction element, so the damper force depends on an internal
/// displacement `z` with its own equation (`z' = …` when the element slips, `z' = 0` when it
/// sticks). They do not fit this trait: it would need a state beyond `(x, v, y)` —
/// `fn internal_dim(&self) -> usize`, `fn internal_rhs(&self, x, v, z, dz)` and a force
/// `g(x, z)` — and the reference, the residual and the ansatz families would all carry `z`.
/// They are not implemented, and nothing here pretends to.
pub trait DamperLaw: Send + Sync {
    /// Memory (Maxwell) coefficient `c ≥ 0` of `2c·y`.
    fn c(&self) -> f64;
    /// Memory relaxation rate `μ > 0`.
    fn mu(&self) -> f64;
    /// Effective mass `m_e > 0` (default 1).
    fn mass(&self) -> f64 {
        1.0
    }
    /// Viscous coefficient `c0 ≥ 0` (default 0).
    fn viscous(&self) -> f64 {
        0.0
    }
    /// Restoring force `g(x)` (spring and offset).
    fn restoring(&self, x: f64) -> f64;
    /// `g'(x)`.
    fn restoring_slope(&self, x: f64) -> f64;
    /// The sum of the magnitudes of the terms of `g(x)` (the scale a residual is small
    /// against; default `|g(x)|`).
    fn restoring_magnitude(&self, x: f64) -> f64 {
        self.restoring(x).abs()
    }
    /// Potential `G(x)` with `G' = g`, `G(0) = 0`.
    fn potential(&self, x: f64) -> f64;
    /// Friction magnitude `φ(|v|) ≥ 0` for a speed `|v| ≥ 0`; `φ(0)` is the yield force.
    fn friction(&self, speed: f64) -> f64;
    /// `φ'(|v|)` for `|v| > 0`.
    fn friction_slope(&self, speed: f64) -> f64;
    /// Yield force `φ(0)`: friction can hold the mass at rest while `|g(x) + 2c y| ≤ φ(0)`.
    fn yield_force(&self) -> f64 {
        self.friction(0.0)
    }
    /// A frequency guess for the starts of a fit from the state `(x, v)`: the harmonic-balance
    /// frequency of the undamped, unforced oscillator at the amplitude the state's energy
    /// reaches (default: [`general::frequency_guess`]; 1 where no positive frequency results).
    fn frequency_guess(&self, x: f64, v: f64) -> f64 {
        general::frequency_guess(self, x, v)
    }

    /// The algebraic structure of the law's forces, if it has one ([`LawStructure`]): what an
    /// ansatz built from `N(z0)` needs to know (default `None`: unknown, e.g. a friction law
    /// that is no sum of powers; use a law-independent ansatz such as the builder's grid).
    fn structure(&self) -> Option<LawStructure> {
        None
    }

    /// Whether the law has no friction (`φ ≡ 0`): its field is then the same in both slip
    /// directions, so `v = 0` is no switch. Default: a [`DamperLaw::structure`] without
    /// friction powers (a law without a structure is not known to be frictionless: `false`).
    fn is_frictionless(&self) -> bool {
        self.structure()
            .is_some_and(|s| s.friction_powers.is_empty())
    }

    /// Whether the law is conservative: no memory force (`c = 0`), no viscous term (`c0 = 0`)
    /// and no friction ([`DamperLaw::is_frictionless`]). The free motion then keeps its energy
    /// `m_e v²/2 + G(x)` and, where it stays bounded, is periodic ([`crate::system::period`]).
    fn is_conservative(&self) -> bool {
        self.c() == 0.0 && self.viscous() == 0.0 && self.is_frictionless()
    }

    /// `Some((k1, k3))` if the restoring force is exactly the cubic (Duffing) spring
    /// `g(x) = k1 x + k3 x³` — no offset, no other power — whose conservative period has a
    /// closed form ([`crate::system::duffing_period`]); default `None` (the period is then
    /// computed by quadrature, [`crate::system::period_quadrature`]).
    fn cubic_spring(&self) -> Option<(f64, f64)> {
        None
    }

    /// The force `F = g(x) + 2c y` friction must balance to hold the mass at `v = 0`.
    fn holding_force(&self, x: f64, y: f64) -> f64 {
        self.restoring(x) + 2.0 * self.c() * y
    }

    /// The damper force `c0 v + φ(|v|) s` for a velocity `v` and a value `s` of `sgn(v)`.
    fn dissipative_force(&self, v: f64, s: f64) -> f64 {
        self.viscous() * v + self.friction(v.abs()) * s
    }

    /// The residual `R = m_e x'' + 2c y + c0 x' + g(x) + φ(|x'|)·s` of a jet (its `memory`
    /// is the full `y`) with a caller-supplied value `s` of `sgn(x')` (a Fourier series, the
    /// stick value).
    fn residual_with_sign(&self, j: &Jet, s: f64) -> f64 {
        general::residual_with_sign(self, j, s)
    }

    /// `∂R/∂x' = c0 + φ'(|x'|)` away from `x' = 0` (the jump of `sgn` contributes nothing
    /// there); `c0` at `x' = 0`.
    fn residual_velocity_slope(&self, v: f64) -> f64 {
        if v == 0.0 {
            self.viscous()
        } else {
            self.viscous() + self.friction_slope(v.abs())
        }
    }

    /// The first variation of the residual (29) along a direction `d` of the candidate (e.g.
    /// `∂x̄/∂p`: its `x`, `dx`, `ddx`, `memory` are the variations `δx, δx', δx'', δy`), at a
    /// point where `g'(x) = x_slope` and `∂R/∂x' = v_slope`:
    /// `δR = m_e δx'' + 2c δy + g'(x) δx + v_slope δx'`.
    fn residual_variation(&self, x_slope: f64, v_slope: f64, d: &Jet) -> f64 {
        general::residual_variation(self, x_slope, v_slope, d)
    }

    /// The linearised equation (29) solved for the second derivative of a perturbation `e`:
    /// `m_e e'' = −r − 2c e_y − g'(x) e − v_slope e'`, with `d.x = e`, `d.dx = e'`,
    /// `d.memory = e_y` (`d.ddx` is not read) and `r` the forcing (a defect `R`).
    fn variation_acceleration(&self, r: f64, x_slope: f64, v_slope: f64, d: &Jet) -> f64 {
        general::variation_acceleration(self, r, x_slope, v_slope, d)
    }

    /// `v' = −(2c y + c0 v + g(x) + φ(|v|) s) / m_e` in a slip mode with sign `s`.
    fn acceleration(&self, x: f64, v: f64, y: f64, s: f64) -> f64 {
        general::acceleration(self, x, v, y, s)
    }

    /// Energy `E = m_e v²/2 + G(x) + (c/μ) y²`; along solutions `dE/dt = −D ≤ 0`
    /// ([`DamperLaw::dissipation`]).
    fn energy(&self, x: f64, v: f64, y: f64) -> f64 {
        general::energy(self, x, v, y)
    }

    /// Dissipation rate `D = φ(|v|)|v| + c0 v² + 2c y²`.
    fn dissipation(&self, v: f64, y: f64) -> f64 {
        general::dissipation(self, v, y)
    }

    /// The damper's own force along a motion: the force the damper exerts, as a test rig
    /// measures it, at acceleration `a`, velocity `v`, memory state `y` (the full
    /// `∫ μ e^{−μ(t−τ)} v dτ`) and a value `s` of `sgn(v)`:
    ///
    /// ```text
    /// F_d = m_f a + 2c y + c0 v + φ(|v|) s + f_d        (eqs. (2), (3), (7), (8), (10))
    /// ```
    ///
    /// with the fluid mass `m_f = m_e − 1` (the effective mass beyond the unit body mass) and
    /// the damper's force offset `f_d` ([`DamperLaw::damper_offset`]). The law's equation is
    /// then `x'' + (g(x) − f_d) + F_d = 0`: the body's unit mass and spring on one side, the
    /// damper on the other. Nothing in the solvers calls it (their residual and right-hand
    /// side are unchanged, bit for bit); it is the definition `oham identify` fits to
    /// measured forces, so that an identified law is the law `simulate` and `fit` run.
    fn damper_force(&self, a: f64, v: f64, y: f64, s: f64) -> f64 {
        (self.mass() - 1.0) * a
            + 2.0 * self.c() * y
            + self.dissipative_force(v, s)
            + self.damper_offset()
    }

    /// The part of the restoring force `g(x)` that is the damper's own force offset `f_d`
    /// (its `f0`, eq. (10)), not the spring's (default 0).
    fn damper_offset(&self) -> f64 {
        0.0
    }
}

/// The algebraic structure of a law whose forces are sums of powers:
///
/// ```text
/// g(x) = Σ_q a_q x^q (+ f0),    φ(|v|) = Σ_p k_p |v|^p,    plus c0 x' and the memory 2c y.
/// ```
///
/// It fixes which exp-trig shapes the first-order problem's forcing `N(z0)` contains (on
/// `x ≈ A e^{−λs} cos ωs`): a term `x^q` has rate `qλ` and harmonics `q, q − 2, …`; a friction
/// power `|v|^p sgn v` has rate `pλ` and the odd harmonics of `|cos|^p sgn cos`; the memory a
/// fixed rate `μ`; an offset (and friction on a half cycle) a constant. The builder turns it
/// into shapes (`oham_ansatz::AnsatzBuilder::law_shapes`).
#[derive(Debug, Clone, PartialEq)]
pub struct LawStructure {
    /// Powers `q ≥ 1` of `x` in the restoring force, ascending (`[1, 3]` for `x + αx³`).
    pub spring_powers: Vec<u32>,
    /// Powers `p ≥ 0` of `|v|` in the friction, ascending (`0` is the yield force; `1/m` for
    /// Herschel–Bulkley).
    pub friction_powers: Vec<f64>,
    /// Whether the memory term `2c y` is present (`c ≠ 0`).
    pub memory: bool,
}

impl LawStructure {
    /// The paper's law (29): spring `x + αx³`, yield force `β`, memory.
    pub fn paper() -> Self {
        LawStructure {
            spring_powers: vec![1, 3],
            friction_powers: vec![0.0],
            memory: true,
        }
    }
}

/// A reference, box or `Arc` of a law is the same law (every method forwarded, overrides
/// included), so `&dyn DamperLaw` and `Arc<dyn DamperLaw>` work wherever a law type is asked.
macro_rules! forward_law {
    ($($ty:ty),*) => {$(
        impl<T: DamperLaw + ?Sized> DamperLaw for $ty {
            fn c(&self) -> f64 { (**self).c() }
            fn mu(&self) -> f64 { (**self).mu() }
            fn mass(&self) -> f64 { (**self).mass() }
            fn viscous(&self) -> f64 { (**self).viscous() }
            fn restoring(&self, x: f64) -> f64 { (**self).restoring(x) }
            fn restoring_slope(&self, x: f64) -> f64 { (**self).restoring_slope(x) }
            fn restoring_magnitude(&self, x: f64) -> f64 { (**self).restoring_magnitude(x) }
            fn potential(&self, x: f64) -> f64 { (**self).potential(x) }
            fn friction(&self, speed: f64) -> f64 { (**self).friction(speed) }
            fn friction_slope(&self, speed: f64) -> f64 { (**self).friction_slope(speed) }
            fn yield_force(&self) -> f64 { (**self).yield_force() }
            fn frequency_guess(&self, x: f64, v: f64) -> f64 { (**self).frequency_guess(x, v) }
            fn structure(&self) -> Option<LawStructure> { (**self).structure() }
            fn is_frictionless(&self) -> bool { (**self).is_frictionless() }
            fn is_conservative(&self) -> bool { (**self).is_conservative() }
            fn cubic_spring(&self) -> Option<(f64, f64)> { (**self).cubic_spring() }
            fn holding_force(&self, x: f64, y: f64) -> f64 { (**self).holding_force(x, y) }
            fn dissipative_force(&self, v: f64, s: f64) -> f64 {
                (**self).dissipative_force(v, s)
            }
            fn residual_with_sign(&self, j: &Jet, s: f64) -> f64 {
                (**self).residual_with_sign(j, s)
            }
            fn residual_velocity_slope(&self, v: f64) -> f64 {
                (**self).residual_velocity_slope(v)
            }
            fn residual_variation(&self, x_slope: f64, v_slope: f64, d: &Jet) -> f64 {
                (**self).residual_variation(x_slope, v_slope, d)
            }
            fn variation_acceleration(&self, r: f64, x_slope: f64, v_slope: f64, d: &Jet) -> f64 {
                (**self).variation_acceleration(r, x_slope, v_slope, d)
            }
            fn acceleration(&self, x: f64, v: f64, y: f64, s: f64) -> f64 {
                (**self).acceleration(x, v, y, s)
            }
            fn energy(&self, x: f64, v: f64, y: f64) -> f64 { (**self).energy(x, v, y) }
            fn dissipation(&self, v: f64, y: f64) -> f64 { (**self).dissipation(v, y) }
            fn damper_force(&self, a: f64, v: f64, y: f64, s: f64) -> f64 {
                (**self).damper_force(a, v, y, s)
            }
            fn damper_offset(&self) -> f64 { (**self).damper_offset() }
        }
    )*};
}

forward_law!(&T, Box<T>, std::sync::Arc<T>);

/// The general form of the provided [`DamperLaw`] methods, as free functions: the trait's
/// defaults call them, and an implementor that overrides a method with a faster special case
/// (as [`crate::Params`] does for the paper's law) falls back on them for everything else.
pub mod general {
    use super::DamperLaw;
    use crate::jet::Jet;

    /// `R = m_e x'' + 2c y + c0 x' + g(x) + φ(|x'|)·s`.
    pub fn residual_with_sign<L: DamperLaw + ?Sized>(law: &L, j: &Jet, s: f64) -> f64 {
        law.mass() * j.ddx
            + 2.0 * law.c() * j.memory
            + law.restoring(j.x)
            + law.dissipative_force(j.dx, s)
    }

    /// `δR = m_e δx'' + 2c δy + g'(x) δx + v_slope δx'`.
    pub fn residual_variation<L: DamperLaw + ?Sized>(
        law: &L,
        x_slope: f64,
        v_slope: f64,
        d: &Jet,
    ) -> f64 {
        law.mass() * d.ddx + 2.0 * law.c() * d.memory + x_slope * d.x + v_slope * d.dx
    }

    /// `e'' = (−r − 2c e_y − g'(x) e − v_slope e') / m_e`.
    pub fn variation_acceleration<L: DamperLaw + ?Sized>(
        law: &L,
        r: f64,
        x_slope: f64,
        v_slope: f64,
        d: &Jet,
    ) -> f64 {
        (-r - 2.0 * law.c() * d.memory - x_slope * d.x - v_slope * d.dx) / law.mass()
    }

    /// `v' = −(g(x) + 2c y + c0 v + φ(|v|) s) / m_e`.
    pub fn acceleration<L: DamperLaw + ?Sized>(law: &L, x: f64, v: f64, y: f64, s: f64) -> f64 {
        -(law.holding_force(x, y) + law.dissipative_force(v, s)) / law.mass()
    }

    /// `E = m_e v²/2 + G(x) + (c/μ) y²`.
    pub fn energy<L: DamperLaw + ?Sized>(law: &L, x: f64, v: f64, y: f64) -> f64 {
        0.5 * law.mass() * v * v + law.potential(x) + law.c() / law.mu() * y * y
    }

    /// `D = φ(|v|)|v| + c0 v² + 2c y²`.
    pub fn dissipation<L: DamperLaw + ?Sized>(law: &L, v: f64, y: f64) -> f64 {
        law.friction(v.abs()) * v.abs() + law.viscous() * v * v + 2.0 * law.c() * y * y
    }

    /// The harmonic-balance frequency guess. With the odd parts `g_o(x) = (g(x) − g(−x))/2`
    /// and `G_e(x) = (G(x) + G(−x))/2` of the restoring force and its potential (the offset
    /// drops out), the amplitude `a > 0` solves `G_e(a) = m_e v²/2 + G_e(x)` (bisection), and
    ///
    /// ```text
    /// ω² = (1/(π a m_e)) ∫0^{2π} g_o(a cos θ) cos θ dθ
    /// ```
    ///
    /// by the 32-point midpoint rule (exact for a polynomial `g` of degree below 63: for the
    /// Duffing spring `x + αx³` it is `(1 + ¾αa²)/m_e`). At `a = 0`, or where `G_e` does not
    /// reach the energy, the linearised `g'(x)/m_e`; 1 where neither is finite and positive.
    pub fn frequency_guess<L: DamperLaw + ?Sized>(law: &L, x: f64, v: f64) -> f64 {
        let m = law.mass();
        let ge = |x: f64| 0.5 * (law.potential(x) + law.potential(-x));
        let e = 0.5 * m * v * v + ge(x);
        let positive = |w2: f64| (w2.is_finite() && w2 > 0.0).then(|| w2.sqrt());
        let linear = || positive(law.restoring_slope(x) / m).unwrap_or(1.0);
        if !(e.is_finite() && e > 0.0) {
            return linear();
        }
        let mut hi = x.abs().max(v.abs()).max(1e-3);
        let mut grown = 0;
        while ge(hi) < e {
            hi *= 2.0;
            grown += 1;
            if grown > 64 || !hi.is_finite() {
                return linear();
            }
        }
        let mut lo = 0.0;
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if ge(mid) < e {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let a = 0.5 * (lo + hi);
        if a <= 0.0 {
            return linear();
        }
        const N: usize = 32;
        let sum: f64 = (0..N)
            .map(|i| {
                let th = 2.0 * std::f64::consts::PI * (i as f64 + 0.5) / N as f64;
                let u = a * th.cos();
                0.5 * (law.restoring(u) - law.restoring(-u)) * th.cos()
            })
            .sum();
        positive(2.0 * sum / (N as f64 * a * m)).unwrap_or_else(linear)
    }
}

/// The field dependence of eq. (4): `Y(B) = Y∞ + (Y0 − Y∞)(2e^{−Bα} − e^{−2Bα})`, a
/// parameter's value at field density `B ≥ 0` from its value at zero field `y0 = Y(0)` and at
/// saturation `y_inf = Y(∞)`, with rate `α > 0`.
pub fn field_dependent(b: f64, rate: f64, y0: f64, y_inf: f64) -> f64 {
    let e = (-b * rate).exp();
    y_inf + (y0 - y_inf) * (2.0 * e - e * e)
}
