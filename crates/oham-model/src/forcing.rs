//! External forcing of the damper: the right-hand side `F(t)` of the forced eq. (29),
//!
//! ```text
//! m_e x'' + 2c y + c0 x' + g(x) + φ(|x'|) sgn(x') = F(t),      y' = μ (x' − y)      (29) + F
//! ```
//!
//! [`Forcing`] is one of
//!
//! - **none**: `F ≡ 0`, the paper's free vibration (every solver keeps its unforced path, bit
//!   for bit);
//! - **harmonics**: `F(t) = Σ_k F_k cos(Ω_k t + φ_k)` ([`Harmonic`]; one term is the harmonic
//!   forcing `F cos(Ωt + φ)`), in (29)'s scaling (time `t = ω_n t̄`, force over `k·x_ref`);
//! - **a sampled force record** `(t_i, F_i)`, linearly interpolated, `F = 0` outside
//!   `[t_0, t_N]` (the record ends: the excitation stops);
//! - **a sampled ground acceleration** `(t_i, a_i)`: base excitation, the unknown `x` being the
//!   displacement relative to the base, so the force is `F(t) = −m a_g(t)` with the structural
//!   mass `m` (1 in (29)'s scaling; Li's added fluid mass belongs to the damper's relative motion
//!   and is *not* in `m`).
//!
//! A record is only piecewise smooth: `F'` jumps at its sample times, [`Forcing::breaks`], where
//! solvers end their steps.

use crate::error::{ModelError, finite};

/// One harmonic `F cos(Ω t + φ)` of a forcing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    /// Amplitude `F` (any sign; in (29)'s force scale).
    pub amplitude: f64,
    /// Angular frequency `Ω > 0` (in (29)'s time).
    pub frequency: f64,
    /// Phase `φ` (radians).
    pub phase: f64,
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    None,
    Harmonics(Vec<Harmonic>),
    Record {
        times: Vec<f64>,
        values: Vec<f64>,
        /// Force per sample unit: `1` for a force record, `−m` for a ground acceleration.
        scale: f64,
    },
}

/// A validated external force `F(t)` on the mass (module docs: the kinds and their units).
#[derive(Debug, Clone, PartialEq)]
pub struct Forcing(Kind);

impl Default for Forcing {
    fn default() -> Self {
        Self::none()
    }
}

impl Forcing {
    /// No forcing: `F ≡ 0`.
    pub const fn none() -> Self {
        Forcing(Kind::None)
    }

    /// The harmonic forcing `F cos(Ω t + φ)`.
    ///
    /// # Errors
    /// As [`Forcing::harmonics`].
    pub fn harmonic(amplitude: f64, frequency: f64, phase: f64) -> Result<Self, ModelError> {
        Self::harmonics(&[Harmonic {
            amplitude,
            frequency,
            phase,
        }])
    }

    /// A sum of harmonics `Σ_k F_k cos(Ω_k t + φ_k)`.
    ///
    /// # Errors
    /// [`ModelError::EmptyForcing`] for no terms; [`ModelError::NotFinite`] /
    /// [`ModelError::NotPositive`] naming `amplitude`, `frequency` or `phase` of a term
    /// (frequencies must be `> 0`).
    pub fn harmonics(terms: &[Harmonic]) -> Result<Self, ModelError> {
        if terms.is_empty() {
            return Err(ModelError::EmptyForcing { what: "harmonics" });
        }
        for h in terms {
            finite("amplitude", h.amplitude)?;
            crate::error::positive("frequency", h.frequency)?;
            finite("phase", h.phase)?;
        }
        Ok(Forcing(Kind::Harmonics(terms.to_vec())))
    }

    /// A sampled force record `(t_i, F_i)`, linearly interpolated.
    ///
    /// # Errors
    /// [`ModelError::RecordLength`] if the lengths differ or fewer than 2 samples are given,
    /// [`ModelError::NotFinite`] for a non-finite sample (field `time` or `value`),
    /// [`ModelError::NotIncreasing`] if the times are not strictly increasing.
    pub fn force_record(times: &[f64], values: &[f64]) -> Result<Self, ModelError> {
        Self::record(times, values, 1.0)
    }

    /// A sampled ground acceleration `(t_i, a_i)` under a structure of mass `mass` (1 in
    /// (29)'s scaling): the force `F(t) = −mass · a_g(t)` on the relative motion.
    ///
    /// # Errors
    /// As [`Forcing::force_record`], and [`ModelError::NotPositive`] for `mass` (field
    /// `mass`).
    pub fn ground_acceleration(
        times: &[f64],
        values: &[f64],
        mass: f64,
    ) -> Result<Self, ModelError> {
        let m = crate::error::positive("mass", mass)?;
        Self::record(times, values, -m)
    }

    fn record(times: &[f64], values: &[f64], scale: f64) -> Result<Self, ModelError> {
        if times.len() != values.len() || times.len() < 2 {
            return Err(ModelError::RecordLength {
                times: times.len(),
                values: values.len(),
            });
        }
        for (i, (&t, &v)) in times.iter().zip(values).enumerate() {
            finite("time", t)?;
            finite("value", v)?;
            if i > 0 && t <= times[i - 1] {
                return Err(ModelError::NotIncreasing { index: i, value: t });
            }
        }
        Ok(Forcing(Kind::Record {
            times: times.to_vec(),
            values: values.to_vec(),
            scale,
        }))
    }

    /// Whether `F ≡ 0`: [`Forcing::none`], harmonics whose amplitudes are all 0, or a record
    /// whose values are all 0. Solvers then run their unforced code, bit for bit.
    pub fn is_zero(&self) -> bool {
        match &self.0 {
            Kind::None => true,
            Kind::Harmonics(h) => h.iter().all(|h| h.amplitude == 0.0),
            Kind::Record { values, .. } => values.iter().all(|&v| v == 0.0),
        }
    }

    /// The harmonics of a harmonic forcing (empty for none and for records).
    pub fn harmonic_terms(&self) -> &[Harmonic] {
        match &self.0 {
            Kind::Harmonics(h) => h,
            _ => &[],
        }
    }

    /// The period `2π/Ω` of a forcing whose harmonics are all integer multiples of the lowest
    /// frequency `Ω` (to 1e-12 relative); `None` for none, records and incommensurate sums.
    pub fn period(&self) -> Option<f64> {
        let h = self.harmonic_terms();
        let w0 = h.iter().map(|h| h.frequency).fold(f64::INFINITY, f64::min);
        if !w0.is_finite() {
            return None;
        }
        let commensurate = h.iter().all(|h| {
            let r = h.frequency / w0;
            (r - r.round()).abs() <= 1e-12 * r
        });
        commensurate.then(|| 2.0 * std::f64::consts::PI / w0)
    }

    /// The sample times of a record (where `F'` jumps); empty for the smooth kinds.
    pub fn breaks(&self) -> &[f64] {
        match &self.0 {
            Kind::Record { times, .. } => times,
            _ => &[],
        }
    }

    /// The first sample time strictly after `t`, if any.
    pub fn next_break_after(&self, t: f64) -> Option<f64> {
        let b = self.breaks();
        let i = b.partition_point(|&s| s <= t);
        b.get(i).copied()
    }

    /// `F(t)`.
    pub fn eval(&self, t: f64) -> f64 {
        match &self.0 {
            Kind::None => 0.0,
            Kind::Harmonics(h) => h
                .iter()
                .map(|h| h.amplitude * (h.frequency * t + h.phase).cos())
                .sum(),
            Kind::Record {
                times,
                values,
                scale,
            } => {
                let (i, w) = match locate(times, t) {
                    Some(iw) => iw,
                    None => return 0.0,
                };
                let v = if w == 0.0 {
                    values[i]
                } else {
                    values[i] + w * (values[i + 1] - values[i])
                };
                scale * v
            }
        }
    }

    /// `F'(t)`; for a record the slope of the sample interval `[t_i, t_{i+1})` containing `t`
    /// (the right derivative at a sample time), 0 outside the record.
    pub fn derivative(&self, t: f64) -> f64 {
        match &self.0 {
            Kind::None => 0.0,
            Kind::Harmonics(h) => h
                .iter()
                .map(|h| -h.amplitude * h.frequency * (h.frequency * t + h.phase).sin())
                .sum(),
            Kind::Record {
                times,
                values,
                scale,
            } => {
                let i = times.partition_point(|&s| s <= t);
                if i == 0 || i >= times.len() {
                    return 0.0;
                }
                scale * (values[i] - values[i - 1]) / (times[i] - times[i - 1])
            }
        }
    }

    /// A bound `sup |F''|` between breaks: `Σ |F_k| Ω_k²` for harmonics, 0 for records
    /// (linear between samples) and for none.
    pub fn curvature_bound(&self) -> f64 {
        self.harmonic_terms()
            .iter()
            .map(|h| h.amplitude.abs() * h.frequency * h.frequency)
            .sum()
    }

    /// A bound `sup |F|`: `Σ |F_k|`, or the largest sample magnitude times `|scale|`.
    pub fn magnitude_bound(&self) -> f64 {
        match &self.0 {
            Kind::None => 0.0,
            Kind::Harmonics(h) => h.iter().map(|h| h.amplitude.abs()).sum(),
            Kind::Record { values, scale, .. } => {
                scale.abs() * values.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
            }
        }
    }
}

/// The sample interval `i` and weight `w ∈ [0, 1)` with `t = t_i + w (t_{i+1} − t_i)`, or the
/// last sample (`w = 0`); `None` outside `[t_0, t_N]`.
fn locate(times: &[f64], t: f64) -> Option<(usize, f64)> {
    let n = times.len();
    if !(t >= times[0] && t <= times[n - 1]) {
        return None;
    }
    let i = times.partition_point(|&s| s <= t);
    if i >= n {
        return Some((n - 1, 0.0));
    }
    let i = i - 1;
    Some((i, (t - times[i]) / (times[i + 1] - times[i])))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_values_and_derivatives() {
        let f = Forcing::harmonic(0.5, 1.3, 0.2).unwrap();
        for t in [0.0, 0.7, 3.1] {
            let exact = 0.5 * (1.3 * t + 0.2_f64).cos();
            assert!((f.eval(t) - exact).abs() <= 1e-16);
            // Central difference: error ≤ h²/6 sup|F'''| + rounding ≈ 1e-9.
            let h = 1e-5;
            let fd = (f.eval(t + h) - f.eval(t - h)) / (2.0 * h);
            assert!((f.derivative(t) - fd).abs() <= 1e-9);
        }
        let p = f.period().unwrap();
        assert!((p - 2.0 * std::f64::consts::PI / 1.3).abs() <= 1e-15);
        assert!(f.breaks().is_empty());
    }

    #[test]
    fn records_interpolate_linearly_and_stop_outside() {
        let f = Forcing::force_record(&[0.0, 1.0, 3.0], &[0.0, 2.0, -2.0]).unwrap();
        assert_eq!(f.eval(0.5), 1.0);
        assert_eq!(f.eval(2.0), 0.0);
        assert_eq!(f.eval(3.0), -2.0);
        assert_eq!(f.eval(3.5), 0.0);
        assert_eq!(f.eval(-0.1), 0.0);
        assert_eq!(f.derivative(1.0), -2.0);
        assert_eq!(f.derivative(0.5), 2.0);
        assert_eq!(f.next_break_after(1.0), Some(3.0));
        assert_eq!(f.next_break_after(3.0), None);
        let g = Forcing::ground_acceleration(&[0.0, 1.0], &[0.0, 2.0], 1.0).unwrap();
        assert_eq!(g.eval(0.5), -1.0);
    }

    #[test]
    fn bad_input_names_the_field() {
        assert!(matches!(
            Forcing::harmonic(1.0, 0.0, 0.0),
            Err(ModelError::NotPositive {
                field: "frequency",
                ..
            })
        ));
        assert!(matches!(
            Forcing::harmonic(f64::NAN, 1.0, 0.0),
            Err(ModelError::NotFinite {
                field: "amplitude",
                ..
            })
        ));
        assert!(matches!(
            Forcing::harmonics(&[]),
            Err(ModelError::EmptyForcing { .. })
        ));
        assert!(matches!(
            Forcing::force_record(&[0.0, 1.0], &[0.0]),
            Err(ModelError::RecordLength {
                times: 2,
                values: 1
            })
        ));
        assert!(matches!(
            Forcing::force_record(&[0.0, 1.0, 1.0], &[0.0, 1.0, 2.0]),
            Err(ModelError::NotIncreasing { index: 2, .. })
        ));
    }
}
