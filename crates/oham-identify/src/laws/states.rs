//! The internal states of the laws, integrated along the samples (never by an ODE of a
//! mass): the memory, the Bingham body, Gamota–Filisko and Bouc–Wen (see [`crate::laws`]).
//! Generic over [`Real`], so that the same recursions carry their parameter derivatives.

use crate::dual::Real;
use oham_model::sgn;

/// The memory state `y(t) = ∫0^t μ e^{−μ(t−τ)} v(τ) dτ` (eqs. (8), (10)), `y(t0) = 0`,
/// exactly for `v` linear between samples: with `h = t_i − t_{i−1}`, `e = e^{−μh}`, slope
/// `s = (v_i − v_{i−1})/h`,
///
/// ```text
/// y_i = e y_{i−1} + (1 − e) v_{i−1} + s (h − (1 − e)/μ)
///     = e y_{i−1} + a v_{i−1} + b v_i,    b = 1 − (1 − e)/(μh),  a = (1 − e) − b,
/// ```
///
/// (`a` and `b` per interval, so no division per sample). Four intervals that share their
/// coefficients (spacings equal to 10⁻¹² relative, as a rig's are) are taken as one block,
/// `y_{i+j} = e^{j+1} y_{i−1} + p_j` with `p_j = e p_{j−1} + w_{i+j}`: the chain from one block
/// to the next is one multiply and one add, the partial sums `p_j` are off it. Mathematically
/// the same recursion; in floating point each `y_i` is within a few ulps of the one-step
/// recursion's (e < 1: no error grows).
///
/// Generic over [`Real`]: on duals it carries `∂y/∂μ` by the derivative of the same
/// recursion (exact for the same piecewise-linear `v`).
pub fn memory_state<T: Real>(t: &[f64], v: &[f64], mu: T) -> Vec<T> {
    let mut y = vec![T::cst(0.0); t.len()];
    let n = t.len().min(v.len());
    // The coefficients (e, a, b, e², e³, e⁴) of the spacing `h`.
    let coefficients = |h: f64| -> [T; 6] {
        // 1 − e without cancellation for small μh.
        let q = mu * h;
        let one_minus_e = -((-q).exp_m1());
        let b = if q.val() < 1e-3 {
            // 1 − (1 − e)/(μh) = μh/2 − (μh)²/6 + (μh)³/24 − …
            q * (T::cst(0.5) - q / 6.0 + q * q / 24.0)
        } else {
            T::cst(1.0) - one_minus_e / q
        };
        let e = T::cst(1.0) - one_minus_e;
        let e2 = e * e;
        [e, one_minus_e - b, b, e2, e2 * e, e2 * e2]
    };
    // Intervals read from text differ in the last bits: those within 1e-12 relative of the
    // cached spacing share its coefficients.
    let mut cache: Option<(f64, [T; 6])> = None;
    let shares = |hc: f64, i: usize| (hc - (t[i] - t[i - 1])).abs() <= 1e-12 * (t[i] - t[i - 1]);
    let mut i = 1;
    while i < n {
        let (hc, c) = match cache {
            Some((hc, c)) if shares(hc, i) => (hc, c),
            _ => {
                let h = t[i] - t[i - 1];
                let c = coefficients(h);
                cache = Some((h, c));
                (h, c)
            }
        };
        let [e, a, b, e2, e3, e4] = c;
        let prev = y[i - 1];
        if i + 3 < n && (i + 1..i + 4).all(|j| shares(hc, j)) {
            let w = |j: usize| a * v[j - 1] + b * v[j];
            let p0 = w(i);
            let p1 = e * p0 + w(i + 1);
            let p2 = e * p1 + w(i + 2);
            let p3 = e * p2 + w(i + 3);
            y[i] = e * prev + p0;
            y[i + 1] = e2 * prev + p1;
            y[i + 2] = e3 * prev + p2;
            y[i + 3] = e4 * prev + p3;
            i += 4;
        } else {
            y[i] = e * prev + a * v[i - 1] + b * v[i];
            i += 1;
        }
    }
    y
}

/// The Bingham body's internal force `u = F − f0` (eq. (5)): a spring `k` in series with the
/// St. Venant element `fc` and the dashpot `c0` in parallel, so only the spring deforms while
/// `|u| ≤ fc` (the paper prints the threshold on `|F|`: with the offset it is `|F − f0|`),
///
/// ```text
/// u' = k v − (k/c0)·dz_fc(u),   dz_fc(u) = sgn(u) max(|u| − fc, 0),
/// ```
///
/// integrated exactly for `x` linear between samples (`v` constant on each interval): the
/// elastic phase is linear, the plastic phase relaxes exponentially towards `±fc + c0 v`, and
/// the instants of entering and leaving the yield surface are solved in closed form. `u(t0) = 0`.
///
/// Generic over [`Real`]: on duals it carries `∂u/∂(k, fc, c0)`, the derivative of the same
/// closed forms (switch instants included).
pub fn bingham_body_force<T: Real>(t: &[f64], x: &[f64], k: T, fc: T, c0: T) -> Vec<T> {
    let zero = T::cst(0.0);
    let mut out = vec![zero; t.len()];
    let mut u = zero;
    let r = k / c0;
    let fcv = fc.val();
    for i in 1..t.len() {
        let h = t[i] - t[i - 1];
        let vb = (x[i] - x[i - 1]) / h;
        let mut tau = T::cst(h);
        // At most: elastic → plastic → elastic → plastic within one interval.
        for _ in 0..4 {
            if tau.val() <= 0.0 {
                break;
            }
            let uv = u.val();
            let outward = uv * vb > 0.0;
            if uv.abs() < fcv
                || (uv.abs() == fcv && !outward)
                || (fcv == 0.0 && uv == 0.0 && vb == 0.0)
            {
                // Elastic.
                if vb == 0.0 {
                    break;
                }
                let target = fc * vb.signum();
                let ts = (target - u) / (k * vb);
                if ts.val() >= tau.val() {
                    u = u + k * vb * tau;
                    break;
                }
                u = target;
                tau = tau - ts.max0();
            } else {
                // Plastic on side s: w = u − s fc obeys w' = k v − (k/c0) w.
                let s = uv.signum();
                let w = u - fc * s;
                let ws = c0 * vb;
                if s * ws.val() >= 0.0 {
                    u = fc * s + ws + (w - ws) * (-(r * tau)).exp();
                    break;
                }
                // w decays towards ws of the other sign: it reaches 0 at ts.
                let ts = ((w - ws) / (-ws)).ln() / r;
                if ts.val() >= tau.val() {
                    u = fc * s + ws + (w - ws) * (-(r * tau)).exp();
                    break;
                }
                u = fc * s;
                tau = tau - ts.max0();
                // Now moving inward: the next pass is elastic (|u| = fc, not outward).
            }
        }
        out[i] = u;
    }
    out
}

/// Gamota–Filisko's internal force `u = F − f0` (eq. (6)): Bingham (`fc`, `c0`) in series with
/// a Kelvin–Voigt element (`k1`, `c1`) and a spring `k2`. With `w` the Kelvin–Voigt
/// extension, `u = k2 (x − x2)`, `u = k1 w + c1 w'`, and the Bingham element slipping at
/// `x1' = dz_fc(u)/c0` only while `|u| > fc` (the paper's pre-yield line prints `k` for `k1`,
/// and its threshold `|F|` is `|F − f0|` with the offset):
///
/// ```text
/// u' = k2 v − (k2/c1)(u − k1 w) − [plastic] (k2/c0)(u − sgn(u) fc),   w' = (u − k1 w)/c1.
/// ```
///
/// Each phase is affine in `(u, w)`; over a sample interval (constant `v`) it is integrated
/// exactly by the exponential of the augmented 3×3 matrix, with the phase chosen by the
/// state at the interval's start. `u(t0) = w(t0) = 0`. Generic over [`Real`] (on duals: the
/// sensitivities by the derivative of the same exponentials).
pub fn gamota_filisko_force<T: Real>(
    t: &[f64],
    x: &[f64],
    k1: T,
    k2: T,
    c1: T,
    c0: T,
    fc: T,
) -> Vec<T> {
    let zero = T::cst(0.0);
    let mut out = vec![zero; t.len()];
    let (mut u, mut w) = (zero, zero);
    type Phases<T> = (f64, [[T; 3]; 3], [[T; 3]; 3]);
    let mut cache: Option<Phases<T>> = None;
    let fcv = fc.val();
    let k2c0 = k2 / c0;
    for i in 1..t.len() {
        let h = t[i] - t[i - 1];
        let vb = (x[i] - x[i - 1]) / h;
        let (el, pl) = match cache {
            // Sample intervals read from text differ in the last bits; intervals equal to
            // 1e-12 relative share one exponential (an error far below the data's digits).
            Some((hc, e, p)) if (hc - h).abs() <= 1e-12 * hc => (e, p),
            _ => {
                // Augmented generator: exp([[M h, e1 h], [0, 0]]) holds e^{Mh} and, in its
                // third column, ∫0^h e^{Mτ} dτ e1 (the response to the forcing (b0, 0)).
                let ge = [
                    [-(k2 / c1) * h, k2 * k1 / c1 * h, T::cst(h)],
                    [T::cst(h) / c1, -(k1 / c1) * h, zero],
                    [zero, zero, zero],
                ];
                let mut gp = ge;
                gp[0][0] = gp[0][0] - k2c0 * h;
                let e = expm3(ge);
                let p = expm3(gp);
                cache = Some((h, e, p));
                (e, p)
            }
        };
        let uv = u.val();
        let plastic = uv.abs() > fcv || (uv.abs() == fcv && uv * vb > 0.0);
        let (e, b0) = if plastic {
            (pl, k2 * vb + k2c0 * fc * uv.signum())
        } else {
            (el, k2 * vb)
        };
        let un = e[0][0] * u + e[0][1] * w + e[0][2] * b0;
        let wn = e[1][0] * u + e[1][1] * w + e[1][2] * b0;
        u = un;
        w = wn;
        out[i] = u;
    }
    out
}

fn mat3_mul<T: Real>(a: &[[T; 3]; 3], b: &[[T; 3]; 3]) -> [[T; 3]; 3] {
    let mut c = [[T::cst(0.0); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

/// `e^G` of a 3×3 matrix by scaling and squaring with an 18-term Taylor series (the scaled
/// matrix has norm ≤ 1/2, so the series' truncation error is below 2^{−18}/18! relative).
/// Generic over [`Real`]: the number of squarings is chosen from the values.
pub fn expm3<T: Real>(g: [[T; 3]; 3]) -> [[T; 3]; 3] {
    let norm = g
        .iter()
        .map(|r| r.iter().map(|v| v.val().abs()).sum::<f64>())
        .fold(0.0f64, f64::max);
    if !norm.is_finite() {
        return [[T::cst(f64::NAN); 3]; 3];
    }
    let mut squarings = 0u32;
    let mut scale = 1.0;
    while norm * scale > 0.5 && squarings < 200 {
        scale *= 0.5;
        squarings += 1;
    }
    let a: [[T; 3]; 3] = g.map(|r| r.map(|v| v * scale));
    let (zero, one) = (T::cst(0.0), T::cst(1.0));
    let mut result = [[one, zero, zero], [zero, one, zero], [zero, zero, one]];
    let mut term = result;
    for k in 1..=18 {
        term = mat3_mul(&term, &a);
        let inv = 1.0 / k as f64;
        for row in &mut term {
            for v in row.iter_mut() {
                *v = *v * inv;
            }
        }
        for i in 0..3 {
            for j in 0..3 {
                result[i][j] = result[i][j] + term[i][j];
            }
        }
    }
    for _ in 0..squarings {
        result = mat3_mul(&result, &result);
    }
    result
}

/// Local error allowed in one Bouc–Wen step, relative to the saturation level
/// `z_s = (β + γ)^{−1/n}` ([`bouc_wen_state`]).
pub const BOUC_WEN_RTOL: f64 = 1e-9;

/// Step attempts per sample interval at most ([`bouc_wen_state`]): past it the remaining
/// steps of the interval are taken without their error test, so one evaluation is bounded
/// by `BOUC_WEN_MAX_STEPS` steps per sample whatever the parameters.
pub const BOUC_WEN_MAX_STEPS: u32 = 2048;

/// Step attempts per sample interval on average over a record at most
/// ([`bouc_wen_state`]): where the law is too stiff for explicit steps (its stiffness
/// `n/z_s` hundreds of times the inverse sample spacing, away from the saturated intervals
/// it takes exactly) the evaluation stops there and the rest of `z` is NaN — a model that
/// cannot be evaluated within the bound, which the fit's search rejects like any non-finite
/// trial. Fits along rig records take 1–3 on average.
pub const BOUC_WEN_MEAN_STEPS: u64 = 32;

/// Bouc–Wen's hysteretic state `z` (Spencer et al. 1997, `A = 1`), `z(t0) = 0`:
/// `z' = −γ |v| z |z|^{n−1} − β v |z|^n + v`, i.e. `dz/dx = 1 − (β + γ sgn(v z)) |z|^n` along
/// the displacement, by the Dormand–Prince 5(4) pair in `x` with error control: each sample
/// interval is tried as one step and halved, recursively, while the embedded estimate of a
/// step's local error exceeds [`BOUC_WEN_RTOL`]` · z_s` (the fifth-order solution is kept;
/// at most [`BOUC_WEN_MAX_STEPS`] attempts per interval). For `n < 1` the right-hand side has
/// a cusp where `z` crosses 0 (`|z|^n` has an unbounded slope there), which no fixed step
/// resolves — a fixed RK4 step of a quarter of `z_s` left errors of 6 % of `z_s` at the
/// 25 mm rig test's optimum (`n` ≈ 0.14); the halving resolves it where it occurs and
/// takes whole sample intervals where `z` saturates.
///
/// **Saturation within an interval.** From any state (`|z| ≤ z_s` along the record) a
/// stroke in one direction reaches `z = 0` within `z_s · max(1, (β + γ)/(2γ))` (the slope on
/// the unloading branch is at least `2γ/(β + γ)`) and then approaches `±z_s` at least as fast
/// as `e^{−min(n, 1) Δx/z_s}` (`1 − w^n ≥ min(n, 1)(1 − w)` for `w = |z|/z_s ∈ [0, 1]`). An
/// interval longer than that distance plus `40 z_s/min(n, 1)` ends at `s z_s` to within
/// `e^{−40} z_s`, below the rounding of `z_s`: it is taken as `s z_s` exactly (with its
/// derivatives). That is where the law is stiff (its stiffness `n/z_s` far above the sample
/// spacing's inverse: parameters the search passes through, e.g. `z_s ≈ 10⁻³³` m) and the
/// explicit steps would spend their whole budget in every interval; where it does not hold
/// the steps run as above, within [`BOUC_WEN_MEAN_STEPS`] attempts per interval on average.
///
/// Generic over [`Real`]: on duals the stages carry `∂z/∂(γ, β, n)`, i.e. the sensitivity
/// equations integrated by the same steps (internal differentiation); the steps are chosen
/// by the values alone.
pub fn bouc_wen_state<T: Real>(x: &[f64], gamma: T, beta: T, n: T) -> Vec<T> {
    let mut out = vec![T::cst(0.0); x.len()];
    let zs = (beta.val() + gamma.val()).powf(-1.0 / n.val());
    let (plus, minus) = (beta + gamma, beta - gamma);
    // The saturation level with its derivatives, and the stroke past which an interval ends
    // there (∞ where γ = 0: the unloading branch can stall at −z_s; NaN never compares).
    let zs_t = plus.abs_pow(T::cst(-1.0) / n);
    let (g, b, nv) = (gamma.val(), beta.val(), n.val());
    let saturating = zs * (1.0f64.max((b + g) / (2.0 * g)) + 40.0 / nv.min(1.0));
    let mut z = T::cst(0.0);
    // `f(z)` of the last step and the direction it was for (first same as last: a step's
    // `k7` is the next one's `k1` while the direction holds).
    let mut last: Option<(f64, T)> = None;
    let mut left = BOUC_WEN_MEAN_STEPS * x.len().saturating_sub(1) as u64;
    for i in 1..x.len() {
        let dx = x[i] - x[i - 1];
        if dx == 0.0 {
            out[i] = z;
            continue;
        }
        let s = dx.signum();
        if dx.abs() >= saturating {
            z = zs_t * s;
            last = None;
            out[i] = z;
            continue;
        }
        let f = |z: T| {
            let c = match sgn(s * z.val()) {
                q if q > 0.0 => plus,
                q if q < 0.0 => minus,
                _ => beta,
            };
            T::cst(1.0) - c * z.abs_pow(n)
        };
        // (Without a finite saturation level — β + γ = 0 — the slope is 1: any step is exact.)
        let tol = if zs.is_finite() && zs > 0.0 {
            BOUC_WEN_RTOL * zs
        } else {
            BOUC_WEN_RTOL * dx.abs()
        };
        if left == 0 {
            for o in &mut out[i..] {
                *o = T::cst(f64::NAN);
            }
            break;
        }
        let k1 = match last {
            Some((ls, k)) if ls == s => k,
            _ => f(z),
        };
        let mut budget = BOUC_WEN_MAX_STEPS.min(u32::try_from(left).unwrap_or(u32::MAX));
        let start = budget;
        let (zn, kn) = controlled_step(z, k1, dx, tol, &f, &mut budget, 0);
        left -= u64::from(start - budget);
        z = zn;
        last = Some((s, kn));
        out[i] = z;
    }
    out
}

/// `z` advanced by `h` and `f` there ([`bouc_wen_state`]; `k1 = f(z)`): one Dormand–Prince
/// step, or, where its error estimate exceeds `tol` and the budget allows, two of half the
/// length each, recursively.
fn controlled_step<T: Real>(
    z: T,
    k1: T,
    h: f64,
    tol: f64,
    f: &impl Fn(T) -> T,
    budget: &mut u32,
    depth: u32,
) -> (T, T) {
    let (y, k7, err) = dormand_prince(z, k1, h, f);
    *budget = budget.saturating_sub(1);
    // (Past 48 halvings the step is below the displacement's rounding.)
    if err.is_nan() || err <= tol || *budget < 2 || depth >= 48 {
        return (y, k7);
    }
    let (m, km) = controlled_step(z, k1, 0.5 * h, tol, f, budget, depth + 1);
    controlled_step(m, km, 0.5 * h, tol, f, budget, depth + 1)
}

/// One step of the Dormand–Prince 5(4) pair (Dormand & Prince 1980) of `z' = f(z)`: the
/// fifth-order solution and the magnitude of its difference from the embedded fourth-order
/// one (of the values; the derivatives follow the same step), with `f` at the new point
/// (`k1 = f(z)` given: first same as last).
fn dormand_prince<T: Real>(z: T, k1: T, h: f64, f: &impl Fn(T) -> T) -> (T, T, f64) {
    let k2 = f(z + k1 * (h / 5.0));
    let k3 = f(z + (k1 * (3.0 / 40.0) + k2 * (9.0 / 40.0)) * h);
    let k4 = f(z + (k1 * (44.0 / 45.0) - k2 * (56.0 / 15.0) + k3 * (32.0 / 9.0)) * h);
    let k5 = f(z
        + (k1 * (19372.0 / 6561.0) - k2 * (25360.0 / 2187.0) + k3 * (64448.0 / 6561.0)
            - k4 * (212.0 / 729.0))
            * h);
    let k6 = f(z
        + (k1 * (9017.0 / 3168.0) - k2 * (355.0 / 33.0)
            + k3 * (46732.0 / 5247.0)
            + k4 * (49.0 / 176.0)
            - k5 * (5103.0 / 18656.0))
            * h);
    let y = z
        + (k1 * (35.0 / 384.0) + k3 * (500.0 / 1113.0) + k4 * (125.0 / 192.0)
            - k5 * (2187.0 / 6784.0)
            + k6 * (11.0 / 84.0))
            * h;
    let k7 = f(y);
    // b − b̂ (the fifth-order weights less the embedded fourth-order ones).
    let e = h
        * (k1.val() * (71.0 / 57600.0) - k3.val() * (71.0 / 16695.0) + k4.val() * (71.0 / 1920.0)
            - k5.val() * (17253.0 / 339200.0)
            + k6.val() * (22.0 / 525.0)
            - k7.val() * (1.0 / 40.0));
    (y, k7, e.abs())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dual::Dual;

    /// The one-step recursion of the docs, `y_i = e y_{i−1} + (1 − e) v_{i−1} + s (h − (1 −
    /// e)/μ)`, each interval on its own.
    fn one_step(t: &[f64], v: &[f64], mu: f64) -> Vec<f64> {
        let mut y = vec![0.0; t.len()];
        for i in 1..t.len() {
            let h = t[i] - t[i - 1];
            let e = (-mu * h).exp();
            let s = (v[i] - v[i - 1]) / h;
            y[i] = e * y[i - 1] + (1.0 - e) * v[i - 1] + s * (h - (1.0 - e) / mu);
        }
        y
    }

    /// A grid with uniform runs (the blocks), a run shorter than a block and jumps of the
    /// spacing between them; a velocity that is not linear.
    fn mixed_grid() -> (Vec<f64>, Vec<f64>) {
        let mut t: Vec<f64> = vec![0.0];
        for (len, h) in [(37, 0.01), (2, 0.013), (9, 0.004), (1, 0.03), (101, 0.002)] {
            for _ in 0..len {
                let last = t[t.len() - 1];
                t.push(last + h);
            }
        }
        let v = t.iter().map(|&x: &f64| (7.0 * x).sin() + 0.3 * x).collect();
        (t, v)
    }

    /// Blocks and single steps agree with the one-step recursion to a few ulps of the state's
    /// scale, at slow, moderate and fast memory (μh from 1e-4 to 30, both branches of `b`).
    #[test]
    fn blocked_recursion_is_the_one_step_recursion() {
        let (t, v) = mixed_grid();
        let scale = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for mu in [0.05, 3.0, 80.0, 3000.0] {
            let y = memory_state(&t, &v, mu);
            let r = one_step(&t, &v, mu);
            for (i, (a, b)) in y.iter().zip(&r).enumerate() {
                // The one-step form loses up to ~|s|h/(μh)·u to the cancellation in
                // h − (1 − e)/μ at small μh; 1e-13 of the scale covers both.
                assert!(
                    (a - b).abs() <= 1e-13 * scale,
                    "μ = {mu}, i = {i}: {a} vs {b}"
                );
            }
        }
    }

    /// On duals the derivative is that of the same recursion: it matches the central
    /// difference of the values to its truncation error (step 1e-5 relative).
    #[test]
    fn memory_derivative_matches_central_differences() {
        let (t, v) = mixed_grid();
        for mu in [0.05, 3.0, 80.0] {
            let d = memory_state(&t, &v, Dual::<1>::var(mu, 0, 1.0));
            let h = 1e-5 * mu;
            let (p, m) = (memory_state(&t, &v, mu + h), memory_state(&t, &v, mu - h));
            for i in 0..t.len() {
                let fd = (p[i] - m[i]) / (2.0 * h);
                assert_eq!(d[i].val(), memory_state(&t, &v, mu)[i]);
                assert!(
                    (d[i].d[0] - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                    "μ = {mu}, i = {i}: {} vs {fd}",
                    d[i].d[0]
                );
            }
        }
    }

    /// Intervals longer than the saturating stroke end at `±z_s` exactly, with the derivative
    /// of `z_s`; the controlled steps over the same stroke in small intervals reach the same
    /// level within their tolerance (`n = 1`, `γ = 3`, `β = 1`: `z_s = 1/4`, stroke 10.25).
    #[test]
    fn saturated_intervals_end_at_the_saturation_level() {
        let z = bouc_wen_state(&[0.0, 20.0, -20.0, 20.0], 3.0, 1.0, 1.0);
        assert_eq!(z, [0.0, 0.25, -0.25, 0.25]);
        let d = bouc_wen_state(
            &[0.0, 20.0, -20.0],
            Dual::<3>::cst(3.0),
            Dual::<3>::var(1.0, 1, 1.0),
            Dual::<3>::cst(1.0),
        );
        // ∂z_s/∂β = −(1/n)(β + γ)^{−1/n − 1} = −1/16.
        assert_eq!((d[1].v, d[1].d[1]), (0.25, -1.0 / 16.0));
        assert_eq!((d[2].v, d[2].d[1]), (-0.25, 1.0 / 16.0));
        let fine: Vec<f64> = (0..=2000).map(|i| 20.0 * i as f64 / 2000.0).collect();
        let zf = *bouc_wen_state(&fine, 3.0, 1.0, 1.0).last().unwrap();
        assert!((zf - 0.25).abs() <= 2000.0 * BOUC_WEN_RTOL * 0.25, "{zf}");
    }

    /// Parameters far too stiff for explicit steps that the saturation rule does not cover
    /// (a slow unloading branch, `β ≫ γ`: `z_s ≈ 6e-8` m against steps of 1e-5 m) are not
    /// integrated past the budget: the rest of the record is NaN.
    #[test]
    fn too_stiff_a_law_is_not_evaluated() {
        let x: Vec<f64> = (0..4000)
            .map(|i| 0.01 * (i as f64 * 2.0 * std::f64::consts::PI / 1000.0).sin())
            .collect();
        let z = bouc_wen_state(&x, 11608.6, 6.33e10, 1.5);
        assert!(z.iter().any(|v| v.is_nan()));
        assert!(z.iter().take_while(|v| !v.is_nan()).all(|v| v.is_finite()));
    }
}
