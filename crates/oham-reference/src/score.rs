//! The error of an approximation against the numerical reference, on a grid of points: the
//! one scoring rule every command, study, benchmark and test uses.
//!
//! ```
//! use oham_reference::{Score, uniform_grid};
//! let t = uniform_grid(0.0, 1.0, 4);
//! assert_eq!(t, [0.0, 0.25, 0.5, 0.75, 1.0]);
//! let s = Score::of_pairs(t.iter().map(|&t| (t, 0.0)));
//! assert_eq!((s.max_abs, s.points), (1.0, 5));
//! ```

use crate::{ReferenceError, Solution};

/// `n + 1` equally spaced points `t0 + (t1 − t0)·k/n`, `k = 0, …, n`; the last one is `t1`
/// itself, not a product that may round past it (outside the reference's interval). `n = 0`
/// gives `[t0]`.
pub fn uniform_grid(t0: f64, t1: f64, n: usize) -> Vec<f64> {
    if n == 0 {
        return vec![t0];
    }
    (0..=n)
        .map(|k| {
            if k == n {
                t1
            } else {
                t0 + (t1 - t0) * k as f64 / n as f64
            }
        })
        .collect()
}

/// The error statistics of an approximation `x̄` against a reference `x` over a set of points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    /// `max |x̄ − x|`; NaN if any difference is NaN (a NaN must show, not vanish in the max);
    /// NaN for no points.
    pub max_abs: f64,
    /// `√(Σ (x̄ − x)² / n)`; NaN for no points.
    pub rms: f64,
    /// How many points were scored.
    pub points: usize,
}

impl Score {
    /// The statistics of `(x̄, x)` pairs, summed in the order given.
    pub fn of_pairs(pairs: impl IntoIterator<Item = (f64, f64)>) -> Self {
        let (mut max, mut sq, mut n) = (0.0f64, 0.0, 0usize);
        for (x, r) in pairs {
            let e = x - r;
            max = if e.is_nan() || max.is_nan() {
                f64::NAN
            } else {
                max.max(e.abs())
            };
            sq += e * e;
            n += 1;
        }
        if n == 0 {
            return Self {
                max_abs: f64::NAN,
                rms: f64::NAN,
                points: 0,
            };
        }
        Self {
            max_abs: max,
            rms: (sq / n as f64).sqrt(),
            points: n,
        }
    }

    /// `approx` against `reference`'s displacement at each of `points`.
    ///
    /// # Errors
    /// The first error of `approx` or of the reference (a point outside its interval), in the
    /// caller's error type `E`, which must hold a [`ReferenceError`].
    pub fn against<E>(
        mut approx: impl FnMut(f64) -> Result<f64, E>,
        reference: &Solution,
        points: impl IntoIterator<Item = f64>,
    ) -> Result<Self, E>
    where
        E: From<ReferenceError>,
    {
        let pairs = points
            .into_iter()
            .map(|t| Ok((approx(t)?, reference.state_at(t)?.x)))
            .collect::<Result<Vec<_>, E>>()?;
        Ok(Self::of_pairs(pairs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_of_known_pairs() {
        let s = Score::of_pairs([(1.0, 1.0), (2.0, 1.0), (5.0, 1.0)]);
        assert_eq!(s.max_abs, 4.0);
        assert!((s.rms - (17.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(s.points, 3);
        let s = Score::of_pairs([(f64::NAN, 0.0), (0.0, 0.0)]);
        assert!(s.max_abs.is_nan(), "a NaN must not vanish in the max");
        assert!(Score::of_pairs([]).rms.is_nan());
    }

    #[test]
    fn grid_ends_on_its_end() {
        let g = uniform_grid(0.1, 0.7, 3);
        assert_eq!(g.len(), 4);
        assert_eq!(g[0], 0.1);
        assert_eq!(g[3], 0.7);
        assert_eq!(uniform_grid(2.0, 3.0, 0), [2.0]);
    }
}
