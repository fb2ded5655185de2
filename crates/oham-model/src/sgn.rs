//! The Fourier series of `sgn(cos θ)` used to expand `N(z0)` (eq. (38)).
//!
//! ```text
//! sgn(cos θ) = (4/π) Σ_{k≥0} (−1)^k cos((2k+1)θ) / (2k+1)
//! ```
//!
//! The paper's (38) prints the prefactor of this series as `−4β/(λA)`; the `λ` stands where `π`
//! belongs (the correct factor is `−4β/(πA)`, from `sgn(z0' − λz0) = −sgn(cos ωt)`).

use crate::error::ModelError;
use std::f64::consts::PI;

/// The first `n` terms of the sgn(cos θ) series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SgnSeries {
    n: usize,
}

impl SgnSeries {
    /// The series truncated after `n ≥ 1` terms (harmonics 1, 3, …, 2n−1).
    ///
    /// # Errors
    /// [`ModelError::EmptySeries`] for `n = 0`.
    pub fn new(n: usize) -> Result<Self, ModelError> {
        if n == 0 {
            Err(ModelError::EmptySeries { n })
        } else {
            Ok(Self { n })
        }
    }

    /// Number of terms.
    pub const fn len(&self) -> usize {
        self.n
    }

    /// Always `false`: a series has at least one term.
    pub const fn is_empty(&self) -> bool {
        false
    }

    /// Harmonic `2k+1` of term `k`.
    pub const fn harmonic(k: usize) -> usize {
        2 * k + 1
    }

    /// Coefficient `(4/π)(−1)^k/(2k+1)` of `cos((2k+1)θ)`.
    pub fn coefficient(k: usize) -> f64 {
        let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
        4.0 / PI * sign / (2 * k + 1) as f64
    }

    /// The terms as `(harmonic, coefficient)` pairs.
    pub fn terms(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        (0..self.n).map(|k| (Self::harmonic(k), Self::coefficient(k)))
    }

    /// The truncated series at `θ`.
    pub fn eval(&self, theta: f64) -> f64 {
        self.terms()
            .map(|(h, b)| b * (h as f64 * theta).cos())
            .sum()
    }
}
