//! The local quadratic least-squares (Savitzky–Golay) derivative and smoothing of a record,
//! with their gains on a sinusoid and the derivative's noise gain.

/// First and second derivatives of `y(t)` by the local quadratic least-squares fit over the
/// `2h + 1` samples around each sample (the window is shifted inwards at the record's ends;
/// `h` is reduced to fit a record shorter than `2h + 1`). Returns `(y', y'')`.
///
/// On even sampling `dt` the derivative of a sinusoid `sin ωt` is `ω cos ωt` times
/// [`sg_gain`]`(ωdt, h)` (a symmetric window), and white noise of standard deviation `σ` on `y`
/// gives a derivative noise of standard deviation [`sg_noise_gain`]`(h)·σ/dt`: the noise is
/// averaged down, not amplified as by a difference quotient (`σ/dt·√2/2`).
pub fn local_derivatives(t: &[f64], y: &[f64], h: usize) -> (Vec<f64>, Vec<f64>) {
    let [_, d1, d2] = local_fit(t, y, h);
    (d1, d2)
}

/// The value at each sample of the same local quadratic fit as [`local_derivatives`]: the
/// Savitzky–Golay smoothing of `y`. On even sampling a sinusoid comes out times
/// [`sg_value_gain`]`(ωdt, h)` (a symmetric window), and white noise of standard deviation
/// `σ` as noise of about `σ·√(3(3h² + 3h − 1)/((2h − 1)(2h + 1)(2h + 3)))` (≈ `1.06σ/√h`).
pub fn local_values(t: &[f64], y: &[f64], h: usize) -> Vec<f64> {
    let [d0, _, _] = local_fit(t, y, h);
    d0
}

/// The differentiator's (and the state path's smoothing's) half-width: the one given, else
/// `max(2, ⌊samples per cycle / 40⌋)`.
pub(crate) fn half_width_rule(given: Option<usize>, per_cycle: f64) -> usize {
    given.unwrap_or_else(|| ((per_cycle / 40.0).floor() as usize).max(2))
}

/// The internal states' path of a record ([`super::Measurement::state_path`]) and `x`'s noise
/// `σ_x`, where that noise is resolved ([`super::noise_level`] at the drive's phase per sample
/// `theta`); `None` for a clean record, which keeps its `x`. The path is [`local_values`]
/// over half-width `h` with the deviation from the mean divided by the smoothing's gain at the
/// drive's frequency ([`sg_value_gain`] at `theta`; uncorrected where that gain is not above
/// ½), so that the drive's fundamental keeps its amplitude.
pub(crate) fn state_path_of(t: &[f64], x: &[f64], theta: f64, h: usize) -> Option<(Vec<f64>, f64)> {
    let sigma = super::noise_level(x, theta)?;
    let gain = sg_value_gain(theta, h);
    let gain = if gain.is_finite() && gain > 0.5 {
        gain
    } else {
        1.0
    };
    let s = local_values(t, x, h);
    let mean = s.iter().sum::<f64>() / s.len().max(1) as f64;
    Some((s.iter().map(|&v| mean + (v - mean) / gain).collect(), sigma))
}

/// What the state path's smoothing (`smooth`, [`state_path_of`] over half-width `h`) took out
/// of `x` beyond its noise `sigma`: the RMS of `x − x̃` where it exceeds both twice the noise
/// alone's `σ_x √(1 − w₀)` ([`noise_removed_by_smoothing`]) and `10⁻⁴` of the stroke (half the
/// range of `x`; a rig's displacement transducer is good to about `10⁻³` of its range), else
/// `None`. A drive with corners (a triangle wave) or harmonics above the window's reach loses
/// signal there ([`super::prepare`]'s note).
pub(crate) fn smoothing_excess(x: &[f64], smooth: &[f64], h: usize, sigma: f64) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    let removed = (x
        .iter()
        .zip(smooth)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / x.len() as f64)
        .sqrt();
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    (removed > 2.0 * noise_removed_by_smoothing(sigma, h) && removed > 1e-4 * 0.5 * (hi - lo))
        .then_some(removed)
}

/// The RMS that the symmetric local-quadratic smoothing over `2h + 1` samples takes out of
/// white noise of standard deviation `sigma`: `σ √(1 − w₀)` (for a least-squares projection
/// the removed part has variance `σ²(1 − w₀)`, `w₀` the central weight of
/// [`sg_value_weight`]).
pub(crate) fn noise_removed_by_smoothing(sigma: f64, h: usize) -> f64 {
    sigma * (1.0 - sg_value_weight(h, 0)).max(0.0).sqrt()
}

/// The Savitzky–Golay weight `w_j = (3(3h² + 3h − 1) − 15j²) / ((2h − 1)(2h + 1)(2h + 3))` of
/// sample `j` (of `−h..h`) in the symmetric local-quadratic smoothing over `2h + 1` samples
/// (for `h = 0` the identity: `w_0 = 1`).
fn sg_value_weight(h: usize, j: usize) -> f64 {
    if h == 0 {
        return if j == 0 { 1.0 } else { 0.0 };
    }
    let (hf, jf) = (h as f64, j as f64);
    (3.0 * (3.0 * hf * hf + 3.0 * hf - 1.0) - 15.0 * jf * jf)
        / ((2.0 * hf - 1.0) * (2.0 * hf + 1.0) * (2.0 * hf + 3.0))
}

/// `[y, y', y'']` of the local quadratic fit at each sample ([`local_derivatives`]).
fn local_fit(t: &[f64], y: &[f64], h: usize) -> [Vec<f64>; 3] {
    let n = t.len();
    let mut d0 = y.to_vec();
    let mut d1 = vec![0.0; n];
    let mut d2 = vec![0.0; n];
    if n < 3 {
        if n == 2 {
            let s = (y[1] - y[0]) / (t[1] - t[0]);
            d1 = vec![s, s];
        }
        return [d0, d1, d2];
    }
    let h = h.min((n - 1) / 2).max(1);
    let w = 2 * h + 1;
    for i in 0..n {
        let lo = i.saturating_sub(h).min(n - w);
        let hi = lo + w;
        let scale = (t[hi - 1] - t[lo]).max(f64::MIN_POSITIVE);
        // Normal equations of y ≈ b0 + b1 τ + b2 τ², τ = (t_j − t_i)/scale.
        let mut m = [[0.0f64; 3]; 3];
        let mut r = [0.0f64; 3];
        for j in lo..hi {
            let tau = (t[j] - t[i]) / scale;
            let p = [1.0, tau, tau * tau];
            for a in 0..3 {
                r[a] += p[a] * y[j];
                for b in 0..3 {
                    m[a][b] += p[a] * p[b];
                }
            }
        }
        let b = solve3(m, r);
        d0[i] = b[0];
        d1[i] = b[1] / scale;
        d2[i] = 2.0 * b[2] / (scale * scale);
    }
    [d0, d1, d2]
}

/// Gaussian elimination with partial pivoting for a 3×3 system.
fn solve3(mut m: [[f64; 3]; 3], mut r: [f64; 3]) -> [f64; 3] {
    for c in 0..3 {
        let p = (c..3)
            .max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))
            .unwrap_or(c);
        m.swap(c, p);
        r.swap(c, p);
        let d = m[c][c];
        if d == 0.0 {
            continue;
        }
        let pivot_row = m[c];
        for k in c + 1..3 {
            let f = m[k][c] / d;
            for (v, p) in m[k].iter_mut().zip(pivot_row).skip(c) {
                *v -= f * p;
            }
            r[k] -= f * r[c];
        }
    }
    let mut x = [0.0; 3];
    for c in (0..3).rev() {
        let s: f64 = (c + 1..3).map(|j| m[c][j] * x[j]).sum();
        x[c] = if m[c][c] == 0.0 {
            0.0
        } else {
            (r[c] - s) / m[c][c]
        };
    }
    x
}

/// The gain of the symmetric local-quadratic derivative on `sin(ωt)` sampled at `θ = ω dt`:
/// `Σ_j j sin(jθ) / (θ Σ_j j²)`, `j = −h..h` (1 for `θ → 0`).
pub fn sg_gain(theta: f64, h: usize) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for j in 1..=h {
        let j = j as f64;
        num += 2.0 * j * (j * theta).sin();
        den += 2.0 * j * j;
    }
    num / (theta * den)
}

/// The noise gain of the symmetric local-quadratic derivative: white noise `σ` on `y` gives
/// derivative noise `σ/dt · (Σ_j j²)^{−1/2}`, `j = −h..h`.
pub fn sg_noise_gain(h: usize) -> f64 {
    let s: f64 = (1..=h).map(|j| 2.0 * (j * j) as f64).sum();
    1.0 / s.sqrt()
}

/// The gain of the symmetric local-quadratic smoothing ([`local_values`]) on `cos(ωt)` sampled
/// at `θ = ω dt`: `Σ_j w_j cos(jθ)`, `j = −h..h`, with the Savitzky–Golay weights
/// `w_j = (3(3h² + 3h − 1) − 15j²) / ((2h − 1)(2h + 1)(2h + 3))` (1 for `θ → 0`; for `h = 0`
/// the identity).
pub fn sg_value_gain(theta: f64, h: usize) -> f64 {
    let mut g = sg_value_weight(h, 0);
    for j in 1..=h {
        g += 2.0 * sg_value_weight(h, j) * (j as f64 * theta).cos();
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The smoothing reproduces a quadratic exactly (also where the window is shifted at the
    /// ends and the sampling is uneven), and its gain on a sampled cosine is `sg_value_gain`.
    #[test]
    fn local_values_keep_quadratics_and_have_their_gain() {
        let t: Vec<f64> = (0..60)
            .map(|i| i as f64 * 0.01 + 1e-3 * (i % 3) as f64)
            .collect();
        let q: Vec<f64> = t.iter().map(|&t| 2.0 - 3.0 * t + 5.0 * t * t).collect();
        for (a, b) in local_values(&t, &q, 4).iter().zip(&q) {
            assert!((a - b).abs() <= 1e-12, "{a} vs {b}");
        }
        let (theta, h) = (0.05, 6usize);
        let te: Vec<f64> = (0..200).map(|i| i as f64).collect();
        let c: Vec<f64> = te.iter().map(|&k| (theta * k).cos()).collect();
        let s = local_values(&te, &c, h);
        let g = sg_value_gain(theta, h);
        assert!(g < 1.0 && g > 0.99, "gain {g}");
        for i in h..200 - h {
            assert!(
                (s[i] - g * c[i]).abs() <= 1e-12,
                "sample {i}: {} vs {}",
                s[i],
                g * c[i]
            );
        }
        // The weights sum to 1 (the gain at θ = 0).
        assert!((sg_value_gain(0.0, 7) - 1.0).abs() <= 1e-14);
    }
}
