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
