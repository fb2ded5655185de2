//! Test helpers: an adaptive Gauss–Kronrod (7, 15) quadrature, independent of the crate.
#![allow(dead_code)]

const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_18,
    0.140_653_259_715_525_92,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_83,
];
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// (Kronrod estimate, Gauss estimate, Kronrod estimate of ∫|f|) on [a, b].
fn gk15(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64, f64) {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let fc = f(c);
    let mut k = WGK[7] * fc;
    let mut g = WG[3] * fc;
    let mut l1 = WGK[7] * fc.abs();
    for j in 0..7 {
        let x = h * XGK[j];
        let (f1, f2) = (f(c - x), f(c + x));
        k += WGK[j] * (f1 + f2);
        l1 += WGK[j] * (f1.abs() + f2.abs());
        if j % 2 == 1 {
            g += WG[j / 2] * (f1 + f2);
        }
    }
    (k * h, g * h, l1 * h.abs())
}

fn adapt(f: &impl Fn(f64) -> f64, a: f64, b: f64, tol: f64, depth: u32) -> (f64, f64) {
    let (k, g, l1) = gk15(f, a, b);
    if (k - g).abs() <= tol || depth == 0 {
        return (k, l1);
    }
    let m = 0.5 * (a + b);
    let (k1, l1a) = adapt(f, a, m, 0.5 * tol, depth - 1);
    let (k2, l1b) = adapt(f, m, b, 0.5 * tol, depth - 1);
    (k1 + k2, l1a + l1b)
}

/// `(∫_a^b f, ∫_a^b |f|)` by adaptive GK15 with absolute tolerance `tol` (the error estimate is
/// the Kronrod–Gauss difference, very pessimistic for smooth integrands).
pub fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> (f64, f64) {
    if a == b {
        return (0.0, 0.0);
    }
    adapt(&f, a, b, tol, 20)
}

/// `∫_a^b f` to a tolerance relative to `∫|f|`: one pass to find the scale, a second to refine.
pub fn integrate_rel(f: impl Fn(f64) -> f64, a: f64, b: f64, rel: f64) -> (f64, f64) {
    let (_, scale) = integrate(&f, a, b, 1e-3 * (b - a).abs().max(1e-300));
    integrate(&f, a, b, rel * scale.max(1e-300))
}

/// Nodes and weights of the `n`-point Gauss–Legendre rule on `[−1, 1]`, by Newton's method on
/// `P_n` from Tricomi's initial guesses (converged to rounding level: the update is repeated
/// until it stops shrinking).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    let nf = n as f64;
    for i in 0..n {
        let mut t = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, t);
            for k in 2..=n {
                let kf = k as f64;
                (p0, p1) = (p1, ((2.0 * kf - 1.0) * t * p1 - (kf - 1.0) * p0) / kf);
            }
            dp = nf * (t * p1 - p0) / (t * t - 1.0);
            let dt = p1 / dp;
            t -= dt;
            if dt.abs() <= 1e-17 {
                break;
            }
        }
        x[i] = t;
        w[i] = 2.0 / ((1.0 - t * t) * dp * dp);
    }
    (x, w)
}

/// `a·b` as an unevaluated sum `hi + lo` (exact, by a fused multiply-add).
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let hi = a * b;
    (hi, a.mul_add(b, -hi))
}

/// `e^{s·z}` for a real `s`, accurate to a few ulps relative however large `|s z|` is: the
/// exponent `s·z` is formed exactly (hi + lo) before the exponential is taken.
fn exp_scaled(z: (f64, f64), s: f64) -> (f64, f64) {
    let (rh, rl) = two_prod(s, z.0);
    let (ih, il) = two_prod(s, z.1);
    let m = rh.exp() * (1.0 + rl);
    let (sn, cs) = ih.sin_cos();
    // rotate (cos ih, sin ih) by the tiny angle il: multiply by (1 + i·il)
    (m * (cs - sn * il), m * (sn + cs * il))
}

/// Neumaier's compensated sum: error ≤ 2ε|Σ| + O(nε²)·Σ|terms|.
#[derive(Default, Clone, Copy)]
struct Neumaier {
    sum: f64,
    comp: f64,
}

impl Neumaier {
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.comp += (self.sum - t) + x;
        } else {
            self.comp += (x - t) + self.sum;
        }
        self.sum = t;
    }
    fn value(self) -> f64 {
        self.sum + self.comp
    }
}

/// Reference values of the kernel integrals `∫0^1 u^k e^{−z(1−u)} du` (`tail = true`, φ_k) or
/// `∫0^1 u^k e^{−z u} du` (`tail = false`, χ_k) for `k = 0..n`, with `∫0^1 u^k |e^{…}| du`
/// beside each (the L1 norm the accuracy is measured against).
///
/// Composite 20-point Gauss–Legendre on `P = 2^m ≥ |z|` equal panels: panel ends are exact
/// binary fractions, the panel's exponential factor is formed with an exact exponent
/// ([`exp_scaled`]), and inside a panel `|z|·h ≤ 1`, so every node value carries a relative
/// error of at most about `(k + 6)ε`; sums are compensated. The rule is exact for degree 39,
/// and with `|z h / 2| ≤ 1/2` the truncation of `e^{…}` after degree `39 − k ≥ 16` is below
/// `1e-19` relative for `k ≤ 23`. So the values are within `(k + 10)·ε·L1_k` of the integrals.
pub fn kernel_reference(z: (f64, f64), n: usize, tail: bool) -> Vec<((f64, f64), f64)> {
    let (gx, gw) = gauss_legendre(20);
    let r = z.0.hypot(z.1);
    let mut panels = 1usize;
    while (panels as f64) < r {
        panels *= 2;
    }
    let h = 1.0 / panels as f64;
    let mut acc = vec![
        (
            Neumaier::default(),
            Neumaier::default(),
            Neumaier::default()
        );
        n
    ];
    for j in 0..panels {
        let a = j as f64 * h;
        // panel factor e^{−z(1−a)} (φ) or e^{−z a} (χ); inside, e^{±z d} with d = u − a.
        let (sf, dsign) = if tail { (-(1.0 - a), 1.0) } else { (-a, -1.0) };
        let pf = exp_scaled(z, sf);
        for (&t, &w) in gx.iter().zip(&gw) {
            let d = 0.5 * h * (1.0 + t);
            let u = a + d;
            let (er, ei) = exp_scaled(z, dsign * d);
            let g = (pf.0 * er - pf.1 * ei, pf.0 * ei + pf.1 * er);
            let ww = 0.5 * h * w;
            let mut uk = ww;
            for slot in acc.iter_mut() {
                slot.0.add(uk * g.0);
                slot.1.add(uk * g.1);
                slot.2.add(uk * g.0.hypot(g.1));
                uk *= u;
            }
        }
    }
    acc.into_iter()
        .map(|(re, im, l1)| ((re.value(), im.value()), l1.value()))
        .collect()
}

/// `(∫_a^b f, ∫_a^b |f|)` by composite 20-point Gauss–Legendre on `P = ⌈rate·(b − a)⌉` equal
/// panels (at least one), compensated sums. `rate` must bound how fast `f` varies: for
/// `f = Σ c τ^n e^{σ τ}` times a kernel `e^{κ(t−τ)}`, `|κ| + max |σ|`. Then on each panel the
/// exponentials change by at most `e^{±1}`, the rule is exact to degree 39, and the truncation
/// error is below `1e-20` relative to `∫|f|`; the result is within a few ε·(condition of
/// evaluating `f`)·`∫|f|`. Unlike an adaptive rule this has no error *estimate* that an
/// oscillation can fool. (`∫|f|` is only a scale: `|f|` has kinks, where the rule is less
/// accurate.)
pub fn integrate_resolved(f: impl Fn(f64) -> f64, a: f64, b: f64, rate: f64) -> (f64, f64) {
    if a == b {
        return (0.0, 0.0);
    }
    let (gx, gw) = gauss_legendre(20);
    let panels = (rate * (b - a)).ceil().clamp(1.0, 1e6) as usize;
    let h = (b - a) / panels as f64;
    let (mut sum, mut l1) = (Neumaier::default(), Neumaier::default());
    for j in 0..panels {
        let c = a + (j as f64 + 0.5) * h;
        for (&t, &w) in gx.iter().zip(&gw) {
            let v = 0.5 * h * w * f(c + 0.5 * h * t);
            sum.add(v);
            l1.add(v.abs());
        }
    }
    (sum.value(), l1.value())
}
