//! Gauss–Legendre nodes for the xtask's own integrals (the memory of the printed formulas,
//! RMS errors are *not* integrals: they are grid means).

/// Nodes and weights of the `n`-point Gauss–Legendre rule on [−1, 1] (Newton on `P_n`).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    let nf = n as f64;
    for i in 0..n.div_ceil(2) {
        // Tricomi's initial guess, then Newton.
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * z * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else { p1 };
            let pnm1 = if n == 1 { 1.0 } else { p0 };
            dp = nf * (z * pn - pnm1) / (z * z - 1.0);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = -z;
        x[n - 1 - i] = z;
        let wi = 2.0 / ((1.0 - z * z) * dp * dp);
        w[i] = wi;
        w[n - 1 - i] = wi;
    }
    (x, w)
}

/// `∫_a^b f` by `panels` equal panels of the `n`-point rule `(x, w)`.
pub fn composite(
    a: f64,
    b: f64,
    panels: usize,
    rule: &(Vec<f64>, Vec<f64>),
    mut f: impl FnMut(f64) -> f64,
) -> f64 {
    let h = (b - a) / panels as f64;
    let mut sum = 0.0;
    for p in 0..panels {
        let lo = a + h * p as f64;
        let mid = lo + 0.5 * h;
        for (xi, wi) in rule.0.iter().zip(&rule.1) {
            sum += wi * 0.5 * h * f(mid + 0.5 * h * xi);
        }
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_polynomials_exactly() {
        for n in 1..=20 {
            let rule = gauss_legendre(n);
            assert!((rule.1.iter().sum::<f64>() - 2.0).abs() < 1e-13, "n = {n}");
            // x^(2n-2) is integrated exactly: ∫_{-1}^{1} x^(2n-2) = 2/(2n-1).
            let d = (2 * n - 2) as i32;
            let exact = 2.0 / (2.0 * n as f64 - 1.0);
            let got: f64 = rule.0.iter().zip(&rule.1).map(|(x, w)| w * x.powi(d)).sum();
            assert!((got - exact).abs() < 1e-13, "n = {n}: {got} vs {exact}");
        }
    }

    #[test]
    fn composite_integrates_exp() {
        let rule = gauss_legendre(10);
        let got = composite(0.0, 3.0, 4, &rule, f64::exp);
        assert!((got - (3f64.exp() - 1.0)).abs() < 1e-12);
    }
}
