//! The half-cycle analysis of a record: the deterministic starts of the fit.

use crate::data::estimate_frequency;

/// What the half-cycle analysis of a record gives (internal units, time in s).
#[derive(Debug, Clone)]
pub(super) struct Analysis {
    /// Centre of the oscillation.
    pub(super) centre: f64,
    /// Damped angular frequency at zero amplitude (rad/s), if two crossings were found.
    pub(super) omega: Option<f64>,
    /// Cubic coefficient from the frequency–amplitude regression (0 without one).
    pub(super) alpha: f64,
    /// Coulomb level from the decrement regression.
    pub(super) beta: f64,
    /// Equivalent damping ratio.
    pub(super) zeta: f64,
    /// The level crossings (s).
    pub(super) crossings: Vec<f64>,
}

/// Least-squares line `y = a + b x`; `None` with fewer than 3 points or no spread.
fn line(xs: &[f64], ys: &[f64]) -> Option<(f64, f64)> {
    let n = xs.len() as f64;
    if xs.len() < 3 {
        return None;
    }
    let mx = xs.iter().sum::<f64>() / n;
    let my = ys.iter().sum::<f64>() / n;
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let b = sxy / sxx;
    Some((my - b * mx, b))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The half-cycle analysis of the module docs, on `x̂`.
pub(super) fn analyse(t: &[f64], x: &[f64]) -> Analysis {
    let n = x.len();
    let level = median(x[n - n / 10 - 1..].to_vec());
    let amp = x.iter().fold(0.0f64, |a, v| a.max((v - level).abs()));
    let band = 0.05 * amp;
    // Crossings of `level` (interpolated) after being beyond the band on the other side, and
    // the signed peak of `x − level` in each stretch between them.
    let mut crossings = Vec::new();
    let mut peaks = vec![0.0f64];
    let mut side = 0i8;
    for k in 0..n {
        let d = x[k] - level;
        let last = peaks.len() - 1;
        if d.abs() > peaks[last].abs() {
            peaks[last] = d;
        }
        if k > 0 && side != 0 {
            let a = x[k - 1] - level;
            let crossed = if side > 0 {
                a > 0.0 && d <= 0.0
            } else {
                a < 0.0 && d >= 0.0
            };
            if crossed {
                crossings.push(t[k - 1] + a / (a - d) * (t[k] - t[k - 1]));
                side = 0;
                peaks.push(d);
            }
        }
        if d > band {
            side = 1;
        } else if d < -band {
            side = -1;
        }
    }
    // (p_{k−1} + 2p_k + p_{k+1})/4 cancels a decrement that is linear in k.
    let centre = if peaks.len() >= 3 {
        level
            + median(
                peaks
                    .windows(3)
                    .map(|w| 0.25 * (w[0] + 2.0 * w[1] + w[2]))
                    .collect(),
            )
    } else {
        level
    };
    let amps: Vec<f64> = peaks.iter().map(|p| (p + level - centre).abs()).collect();
    // Frequency against squared amplitude: half cycle k spans crossings k−1..k, peak k.
    let (mut a2, mut w) = (Vec::new(), Vec::new());
    for k in 1..crossings.len() {
        a2.push(amps[k].powi(2));
        w.push(std::f64::consts::PI / (crossings[k] - crossings[k - 1]));
    }
    let (omega, alpha) = match line(&a2, &w) {
        Some((w0, w1)) if w0 > 0.0 => (Some(w0), (8.0 * w1 / (3.0 * w0)).clamp(-0.2, 2.0)),
        _ => (
            estimate_frequency(t, x).map(|f| 2.0 * std::f64::consts::PI * f),
            0.0,
        ),
    };
    // Decrement against amplitude.
    let (mut ak, mut dk) = (Vec::new(), Vec::new());
    for k in 0..amps.len().saturating_sub(1) {
        ak.push(amps[k]);
        dk.push(amps[k] - amps[k + 1]);
    }
    let (beta, zeta) = match line(&ak, &dk) {
        Some((d0, d1)) => (
            (0.5 * d0).max(0.002 * amp),
            (d1 / std::f64::consts::PI).max(1e-3),
        ),
        None => (0.01 * amp, 0.02),
    };
    Analysis {
        centre,
        omega,
        alpha,
        beta,
        zeta,
        crossings,
    }
}
