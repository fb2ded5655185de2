//! The value of `sgn v` the laws with a yield force regress on (`[data] sign`), and what it
//! needs: the velocity's noise from the record ([`noise_level`]), the expected sign given that
//! noise, the expected count of wrong signs (docs/identify.md, *Sign flips at reversals*).

use oham_model::sgn;

/// Which value of `sgn v` the laws with a yield force regress on (`[data] sign`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SignRule {
    /// `"expected"` (the default): `E[sgn v_true | v] = erf(v/(√2σ_v))` where the velocity's
    /// noise `σ_v` can be estimated ([`noise_level`]), else `sgn v`. Removes the bias of the
    /// samples next to a reversal whose sign the noise flipped (docs/identify.md).
    #[default]
    Expected,
    /// `"sgn"`: `sgn v` of the measured or derived velocity as it stands.
    Plain,
}

impl SignRule {
    /// The rule of a config's or a caller's name: `"expected"` or `"sgn"`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "expected" => Some(SignRule::Expected),
            "sgn" => Some(SignRule::Plain),
            _ => None,
        }
    }
}

/// The standard deviation of white noise on a densely sampled smooth signal `y` driven at
/// `theta = ω dt` per sample, from its fourth differences `Δ⁴y_i = y_{i−2} − 4y_{i−1} + 6y_i −
/// 4y_{i+1} + y_{i+2}`: white noise `σ` gives them the variance `70σ²`, a sinusoid of amplitude
/// `A` at most `Aθ⁴` (`3·10⁻⁸ A` at a rig's 400 samples per cycle). Their median absolute
/// value over `0.6745·√70` (the normal's quartile) is robust to the odd spike. `None` for
/// fewer than five samples, and where that median is not above twice the sinusoid's own
/// `Aθ⁴` (`A` half the range of `y`): the noise is then not resolved (a clean record).
pub fn noise_level(y: &[f64], theta: f64) -> Option<f64> {
    let mut d: Vec<f64> = y
        .windows(5)
        .map(|w| ((w[0] + w[4]) - 4.0 * (w[1] + w[3]) + 6.0 * w[2]).abs())
        .collect();
    if d.is_empty() {
        return None;
    }
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let signal = 0.5 * (hi - lo) * theta.powi(4);
    let mid = d.len() / 2;
    let (_, med, _) = d.select_nth_unstable_by(mid, f64::total_cmp);
    (*med > 2.0 * signal).then(|| *med / (0.674_489_750_196_081_7 * 70f64.sqrt()))
}

/// The expected number of samples whose `sgn v` is wrong when each `v_i` carries normal noise
/// of standard deviation `sigma`: `Σ Φ(−|v_i|/σ)`.
pub fn expected_sign_errors(v: &[f64], sigma: f64) -> f64 {
    v.iter()
        .map(|&vi| 0.5 * erfc(vi.abs() / (sigma * std::f64::consts::SQRT_2)))
        .sum()
}

/// `E[sgn v_true | v]` for `v = v_true + N(0, σ²)` where `v_true` is locally uniform (a
/// reversal: `v_true` passes through zero at a steady rate): `erf(v/(√2σ)) = 1 − erfc(…)`,
/// `sgn v` itself where `|v| ≫ σ`.
#[inline]
pub fn expected_sign(v: f64, sigma: f64) -> f64 {
    if v.abs() > 9.0 * sigma {
        // erfc(9/√2) ≈ 2e-19 < u/2: 1 − erfc rounds to 1.
        return sgn(v);
    }
    1.0 - erfc(v / (sigma * std::f64::consts::SQRT_2))
}

/// The complementary error function, to a relative error below 1.2e-7 everywhere (the
/// Chebyshev fit of Press et al., *Numerical Recipes*, §6.2): enough for a count.
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 { r } else { 2.0 - r }
}
