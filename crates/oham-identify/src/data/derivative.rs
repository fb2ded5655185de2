//! The local quadratic least-squares (Savitzky–Golay) derivative of a record, with its gain
//! on a sinusoid and its noise gain.

/// First and second derivatives of `y(t)` by the local quadratic least-squares fit over the
/// `2h + 1` samples around each sample (the window is shifted inwards at the record's ends;
/// `h` is reduced to fit a record shorter than `2h + 1`). Returns `(y', y'')`.
///
/// On even sampling `dt` the derivative of a sinusoid `sin ωt` is `ω cos ωt` times
/// [`sg_gain`]`(ωdt, h)` (a symmetric window), and white noise of standard deviation `σ` on `y`
/// gives a derivative noise of standard deviation [`sg_noise_gain`]`(h)·σ/dt`: the noise is
/// averaged down, not amplified as by a difference quotient (`σ/dt·√2/2`).
pub fn local_derivatives(t: &[f64], y: &[f64], h: usize) -> (Vec<f64>, Vec<f64>) {
    let n = t.len();
    let mut d1 = vec![0.0; n];
    let mut d2 = vec![0.0; n];
    if n < 3 {
        if n == 2 {
            let s = (y[1] - y[0]) / (t[1] - t[0]);
            d1 = vec![s, s];
        }
        return (d1, d2);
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
        d1[i] = b[1] / scale;
        d2[i] = 2.0 * b[2] / (scale * scale);
    }
    (d1, d2)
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
