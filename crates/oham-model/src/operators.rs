//! The OHAM operators: the residual of eq. (29), the linear operator (34) and the z-form
//! nonlinear operator (35).
//!
//! The operators are generic over the *candidate*: anything that can report, at a time `t`, its
//! value, first and second derivative and its memory value (a [`Jet`], or a [`ZJet`] for the
//! z-form). The ansatz crate supplies closed-form candidates; tests supply numerical ones.

use crate::error::ModelError;
use crate::jet::Jet;
use crate::law::DamperLaw;
use crate::params::Case;

/// `sgn` with `sgn(0) = 0`, as used for the residual of a candidate (a smooth candidate crosses
/// `x' = 0` on a null set, so the value there does not change `∫R²`).
pub fn sgn(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Residual of eq. (29) with a caller-supplied value for `sgn(x')`:
///
/// ```text
/// R = x'' + 2c y + x + α x³ + β·sgn_v + f0          (29), (26)
/// ```
///
/// Use this form to replace `sgn` by a Fourier series (the paper's route) or to impose the stick
/// value.
///
/// For any law: `R = m_e x'' + 2c y + c0 x' + g(x) + φ(|x'|)·sgn_v` ([`DamperLaw`]).
pub fn residual_with_sign<L: DamperLaw + ?Sized>(p: &L, j: &Jet, sgn_v: f64) -> f64 {
    p.residual_with_sign(j, sgn_v)
}

/// Residual of eq. (29), `R = x'' + 2c y + x + α x³ + β sgn(x') + f0` (any law:
/// [`residual_with_sign`]), with the exact `sgn`.
pub fn residual<L: DamperLaw + ?Sized>(p: &L, j: &Jet) -> f64 {
    residual_with_sign(p, j, sgn(j.dx))
}

/// Linear operator of eq. (34): `L(z) = z'' + ω² z`.
pub fn linear_operator(omega: f64, z: f64, ddz: f64) -> f64 {
    ddz + omega * omega * z
}

/// A z-form candidate at one time: `z`, `z'`, `z''` and the kernel integral
/// `K(t) = ∫0^t e^{(λ−μ)(t−τ)} z(τ) dτ` of eq. (35).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ZJet {
    /// `z(t)`.
    pub z: f64,
    /// `z'(t)`.
    pub dz: f64,
    /// `z''(t)`.
    pub ddz: f64,
    /// `K(t) = ∫0^t e^{(λ−μ)(t−τ)} z(τ) dτ`.
    pub kernel: f64,
}

/// The z-form of eq. (29) under the transformation (31) `x = A e^{−λt} z`, split as
/// `L(z) + N(z) = 0` with `L` from (34) and `N` from (35). Holds `A`, `λ`, `ω` and the damper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZForm {
    case: Case,
    lambda: f64,
    omega: f64,
}

impl ZForm {
    /// The z-form for a case and the parameters `λ`, `ω`.
    ///
    /// # Errors
    /// [`ModelError::ZeroAmplitude`] if `A = 0` (eq. (31) divides by `A`);
    /// [`ModelError::NotFinite`] for a non-finite `λ` or `ω`.
    pub fn new(case: Case, lambda: f64, omega: f64) -> Result<Self, ModelError> {
        if case.a() == 0.0 {
            return Err(ModelError::ZeroAmplitude { value: case.a() });
        }
        Ok(Self {
            case,
            lambda: crate::error::finite("lambda", lambda)?,
            omega: crate::error::finite("omega", omega)?,
        })
    }

    /// `L(z) = z'' + ω² z` (34).
    pub fn linear(&self, j: &ZJet) -> f64 {
        linear_operator(self.omega, j.z, j.ddz)
    }

    /// Nonlinear operator of eq. (35) with a caller-supplied value for `sgn(z' − λz)`:
    ///
    /// ```text
    /// N(z) = −2λ z' + (λ² + 2μc + 1 − ω²) z − 2cμ² K(t) + α A² e^{−2λt} z³
    ///        + (β/|A|) e^{λt} sgn(z' − λz) + (f0/A) e^{λt} − 2cμ e^{(λ−μ)t}               (35)
    /// ```
    ///
    /// The paper writes `β/A`; that holds for `A > 0`. For either sign of `A`,
    /// `sgn(x') = sgn(A) sgn(z' − λz)`, which gives `β/|A|` as above.
    pub fn nonlinear_with_sign(&self, t: f64, j: &ZJet, sgn_value: f64) -> f64 {
        let p = self.case.params();
        let (a, l, w) = (self.case.a(), self.lambda, self.omega);
        let (c, mu) = (p.c(), p.mu());
        let el = (l * t).exp();
        -2.0 * l * j.dz + (l * l + 2.0 * mu * c + 1.0 - w * w) * j.z - 2.0 * c * mu * mu * j.kernel
            + p.alpha() * a * a * (-2.0 * l * t).exp() * j.z * j.z * j.z
            + p.beta() / a.abs() * el * sgn_value
            + p.f0() / a * el
            - 2.0 * c * mu * ((l - mu) * t).exp()
    }

    /// Eq. (35) with the exact `sgn(z' − λz)`.
    pub fn nonlinear(&self, t: f64, j: &ZJet) -> f64 {
        self.nonlinear_with_sign(t, j, sgn(j.dz - self.lambda * j.z))
    }

    /// Eq. (32) as a whole, `L(z) + N(z)`: equals `R(x) / (A e^{−λt})` for `x = A e^{−λt} z`.
    pub fn full(&self, t: f64, j: &ZJet) -> f64 {
        self.linear(j) + self.nonlinear(t, j)
    }
}
