//! The standard errors of a law's fit at its optimum (the module docs of [`super`]: `cov =
//! s² (JᵀJ)⁺` with the unidentifiable parameters marked), shared with the free-decay fit.

use crate::data::Measurement;
use crate::dual::Dual;
use crate::laws::{Col, Columns, LawSpec, Pre};
use crate::linear::{Triangular, thin_qr};
use nalgebra::DMatrix;

/// What the standard errors need of a fit's optimum.
pub(super) struct Optimum<'a> {
    /// The nonlinear parameters.
    pub(super) theta: &'a [f64],
    /// The linear coefficients.
    pub(super) lin: &'a [f64],
    /// The columns at `theta`.
    pub(super) columns: &'a Columns<'a, f64>,
    /// Which of the `k` parameters sit at a bound.
    pub(super) at_bound: &'a [bool],
    /// The residual sum of squares over the scored window.
    pub(super) ssr: f64,
    /// The residual `F − model` over the scored window (for the robust errors).
    pub(super) resid: &'a [f64],
    /// The linear solve's triangular factor of its free columns: for a law without
    /// nonlinear parameters the Jacobian is those columns, and its standard errors reuse it.
    pub(super) inner_qr: Option<&'a Triangular>,
}

/// `∂F/∂θ_k` over the scored rows at the optimum (natural units), from the states' exact
/// sensitivities: `∂F_fixed/∂θ_k + Σ_j p_j ∂A_j/∂θ_k`.
fn sensitivities<const N: usize>(
    m: &Measurement,
    spec: &LawSpec,
    pre: &Pre,
    theta: &[f64],
    lin: &[f64],
) -> Vec<Vec<f64>> {
    let th: Vec<Dual<N>> = theta
        .iter()
        .enumerate()
        .map(|(k, &v)| Dual::var(v, k, 1.0))
        .collect();
    let c = spec.columns(m, &th, pre);
    let rows = m.scored_from..m.t.len();
    (0..N)
        .map(|k| {
            rows.clone()
                .map(|i| {
                    let mut v = c.fixed.get(i).map_or(0.0, |f| f.d[k]);
                    for (col, &p) in c.cols.iter().zip(lin) {
                        if let Col::Param(q) = col {
                            v += p * q[i].d[k];
                        }
                    }
                    v
                })
                .collect()
        })
        .collect()
}

/// Relative singular value (of the column-scaled Jacobian) at or below which a direction
/// counts as not determined by the data.
pub const RANK_TOL: f64 = 1e-10;

/// Weight (squared norm of a parameter's row of `V` in the numerical null space) above which
/// a parameter is unidentifiable.
pub const NULL_WEIGHT: f64 = 1e-6;

/// `sqrt(diag(s² (JᵀJ)⁺))` over the parameters not at a bound (module docs), with the
/// identifiability rule: `J D = U Σ Vᵀ` (`D` the unit-norm column scaling); the singular
/// values `σ_q ≤ RANK_TOL · σ_max` span the numerical null space `V₀`; parameter `j` is
/// *unidentifiable* (no standard error) when `‖V₀ᵀ e_j‖² > NULL_WEIGHT`, i.e. when moving
/// along an undetermined direction moves it; the others — the estimable ones — get
/// `s² Σ_{σ_q > tol} (V_jq/σ_q)² D_j²`. With full rank this is `s² (JᵀJ)⁻¹`.
pub(super) fn standard_errors(
    m: &Measurement,
    spec: &LawSpec,
    pre: &Pre,
    o: &Optimum<'_>,
    k: usize,
) -> Errors {
    let Optimum {
        theta,
        lin,
        columns,
        at_bound,
        ssr,
        resid,
        inner_qr,
    } = *o;
    let rows = m.scored_from..m.t.len();
    let nr = rows.len();
    let free: Vec<usize> = (0..k).filter(|&j| !at_bound[j]).collect();
    let mut out = Errors::none(k);
    if free.is_empty() || nr <= k {
        return out;
    }
    let sens = match theta.len() {
        0 => Vec::new(),
        1 => sensitivities::<1>(m, spec, pre, theta, lin),
        2 => sensitivities::<2>(m, spec, pre, theta, lin),
        3 => sensitivities::<3>(m, spec, pre, theta, lin),
        4 => sensitivities::<4>(m, spec, pre, theta, lin),
        5 => sensitivities::<5>(m, spec, pre, theta, lin),
        6 => sensitivities::<6>(m, spec, pre, theta, lin),
        _ => return out,
    };
    let cols: Vec<&[f64]> = free
        .iter()
        .map(|&j| {
            if j < theta.len() {
                sens[j].as_slice()
            } else {
                &columns.cols[j - theta.len()].values()[rows.clone()]
            }
        })
        .collect();
    let s2 = ssr / (nr - k) as f64;
    let fit = Residual {
        r: resid,
        dof: nr - k,
    };
    // Without nonlinear parameters the free columns are the linear solve's passive ones, in
    // the same order: their triangular factor is already there.
    let errors = match inner_qr {
        Some(qr) if theta.is_empty() && qr.n == cols.len() => errors_from_qr(qr, &cols, s2, &fit),
        _ => estimable_errors(&cols, s2, &fit),
    };
    for (j, &c) in free.iter().enumerate() {
        out.iid[c] = errors.iid[j];
        out.robust[c] = errors.robust[j];
    }
    out.pinv = errors.pinv.map(|p| spread(&p, &free, k));
    out
}

/// Both standard errors of every parameter (or column), `None` where there is none.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Errors {
    /// `sqrt(s² ((JᵀJ)⁺)_jj)`: independent, equal-variance errors.
    pub(crate) iid: Vec<Option<f64>>,
    /// The autocorrelation- and heteroscedasticity-robust ones ([`hac_sum_variance`]).
    pub(crate) robust: Vec<Option<f64>>,
    /// `(JᵀJ)⁺` in natural units over the same columns (rows and columns of the ones
    /// without an error are 0); `None` where the SVD failed.
    pub(crate) pinv: Option<DMatrix<f64>>,
}

impl Errors {
    fn none(k: usize) -> Self {
        Errors {
            iid: vec![None; k],
            robust: vec![None; k],
            pinv: None,
        }
    }
}

/// The residual at the optimum over the `N` scored samples, with `N − k` (`k` the law's
/// parameter count, bounded ones included) — what the robust errors need beside `J`.
pub(crate) struct Residual<'a> {
    /// `F − model` (or the free decay's `x − model`), one per row of `J`.
    pub(crate) r: &'a [f64],
    /// `N − k`.
    pub(crate) dof: usize,
}

/// The standard errors `sqrt(s² ((JᵀJ)⁺)_jj)` of the columns `cols` of `J`, `None` for the
/// unidentifiable ones, by the rule of [`standard_errors`]: `J D = Q R` (thin QR of the
/// unit-norm columns), `R = U Σ Vᵀ` (so `J D = (QU) Σ Vᵀ`), null space `σ_q ≤ RANK_TOL σ_max`,
/// parameter `j` unidentifiable when `Σ_{q null} V_jq² > NULL_WEIGHT`. The rig fits and the
/// free-decay fit ([`crate::decay`]) both take their errors from here.
///
/// A column with a non-finite entry (a sensitivity that does not exist at the optimum, e.g.
/// Bouc–Wen's with a flow exponent `n < 1`, whose `|z|^{n−1}` is unbounded where `z`
/// crosses zero) gets no error, and the others the errors they have with it held fixed —
/// the rule's answer for a parameter the data do not determine.
///
/// Beside each, the robust error of the same parameter from the residual `fit` (the
/// sandwich of [`errors_from_qr`]).
pub(crate) fn estimable_errors(cols: &[&[f64]], s2: f64, fit: &Residual<'_>) -> Errors {
    let finite: Vec<usize> = (0..cols.len())
        .filter(|&j| cols[j].iter().all(|v| v.is_finite()))
        .collect();
    let mut out = Errors::none(cols.len());
    if finite.is_empty() {
        return out;
    }
    let kept: Vec<&[f64]> = finite.iter().map(|&j| cols[j]).collect();
    let e = errors_from_qr(&thin_qr(&kept).tri, &kept, s2, fit);
    for (c, &j) in finite.iter().enumerate() {
        out.iid[j] = e.iid[c];
        out.robust[j] = e.robust[c];
    }
    out.pinv = e.pinv.map(|p| spread(&p, &finite, cols.len()));
    out
}

/// The `n × n` matrix with `p`'s entries at the rows and columns `at` (zeros elsewhere).
fn spread(p: &DMatrix<f64>, at: &[usize], n: usize) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(n, n);
    for (a, &i) in at.iter().enumerate() {
        for (b, &j) in at.iter().enumerate() {
            out[(i, j)] = p[(a, b)];
        }
    }
    out
}

/// [`estimable_errors`] from the thin QR `qr` of the (finite) columns `cols`.
///
/// **The robust errors** (a sandwich, White 1980; Newey & West 1987): the linearised
/// estimator is `θ̂ − θ ≈ (JᵀJ)⁺ Jᵀ ε = Σ_t w_t`, `w_t = (JᵀJ)⁺ J_tᵀ ε_t` one term per sample,
/// so `Var θ̂_j = Var(Σ_t w_tj)`, which [`hac_sum_variance`] estimates from the series
/// `w_tj = r_t ((JᵀJ)⁺ J_tᵀ)_j` (the residual `r` for `ε`), times `N/(N − k)`. With
/// independent equal-variance errors it has the expectation of the plain error squared
/// (`σ² ((JᵀJ)⁺)_jj`); unlike that, it stays consistent where the errors are correlated from
/// sample to sample or their variance changes along the record. `(JᵀJ)⁺ = D V Σ⁻² Vᵀ D` over
/// the directions above the rank tolerance, from the same SVD; the unidentifiable parameters
/// have neither error.
fn errors_from_qr(qr: &Triangular, cols: &[&[f64]], s2: f64, fit: &Residual<'_>) -> Errors {
    let nf = qr.n;
    let mut out = Errors::none(nf);
    let r = DMatrix::from_fn(nf, nf, |i, j| qr.r(i, j));
    let Some(svd) = crate::linear::svd_bounded(r, false, true) else {
        return out;
    };
    let Some(vt) = svd.v_t else {
        return out;
    };
    let sv = &svd.singular_values;
    let smax = sv.max();
    if !smax.is_finite() || smax <= 0.0 {
        return out;
    }
    let null: Vec<bool> = sv.iter().map(|&s| s <= RANK_TOL * smax).collect();
    for (c, o) in out.iid.iter_mut().enumerate() {
        let weight: f64 = (0..sv.len())
            .filter(|&q| null[q])
            .map(|q| vt[(q, c)].powi(2))
            .sum();
        if weight > NULL_WEIGHT {
            continue;
        }
        let var: f64 = (0..sv.len())
            .filter(|&q| !null[q])
            .map(|q| (vt[(q, c)] / sv[q]).powi(2))
            .sum();
        *o = Some((s2 * var).sqrt() * qr.scale[c]);
    }
    // (JᵀJ)⁺ = D V Σ⁻² Vᵀ D over the directions above the tolerance, for the parameters
    // that have an error.
    let has = |c: usize| out.iid[c].is_some();
    let pinv = DMatrix::from_fn(nf, nf, |c, a| {
        if !(has(c) && has(a)) {
            return 0.0;
        }
        (0..sv.len())
            .filter(|&q| !null[q])
            .map(|q| vt[(q, c)] * vt[(q, a)] / (sv[q] * sv[q]))
            .sum::<f64>()
            * qr.scale[c]
            * qr.scale[a]
    });
    // The robust ones, for the parameters that have the plain one.
    let n = fit.r.len();
    if cols.len() == nf && cols.iter().all(|c| c.len() == n) && fit.dof > 0 {
        out.robust = robust_errors(&pinv, cols, fit, &out.iid);
    }
    out.pinv = Some(pinv);
    out
}

/// The robust errors of [`errors_from_qr`] from `(JᵀJ)⁺` (`pinv`), for the columns with a
/// plain error (`iid`).
fn robust_errors(
    pinv: &DMatrix<f64>,
    cols: &[&[f64]],
    fit: &Residual<'_>,
    iid: &[Option<f64>],
) -> Vec<Option<f64>> {
    let n = fit.r.len();
    let mut out = vec![None; iid.len()];
    let mut w = vec![0.0; n];
    for c in 0..iid.len() {
        if iid[c].is_none() {
            continue;
        }
        // Row c of (JᵀJ)⁺.
        let row: Vec<f64> = (0..cols.len()).map(|a| pinv[(c, a)]).collect();
        let m = scores_and_moments(&mut w, cols, &row, fit.r);
        let hv = hac_sum_variance(&w, &m);
        if hv.too_short {
            continue;
        }
        let var = hv.variance * n as f64 / fit.dof as f64;
        out[c] = (var.is_finite() && var >= 0.0).then(|| var.sqrt());
    }
    out
}

/// The estimate of `Var(Σ_t w_t)` of [`hac_sum_variance`], with the batch length it used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SumVariance {
    /// The estimate.
    pub(crate) variance: f64,
    /// The batch length `b` (the Bartlett kernel's bandwidth).
    pub(crate) batch: usize,
    /// Whether Andrews' bandwidth exceeded `N/4`: the series is correlated over too much of
    /// its length for an estimate (`variance` is then the one at `b = N/4`, not to be used).
    pub(crate) too_short: bool,
}

/// `Var(Σ_t w_t)` of a stationary series `w_1..w_N` with unknown autocorrelation: `N` times
/// its long-run variance `σ²_LR = Σ_l γ_l`, estimated by overlapping batch means (Meketon &
/// Schmeiser 1984) — `σ̂²_LR = N/(b (N−b+1)(N−b)) Σ_s (W_s − b w̄)²` over the `N − b + 1`
/// windows `W_s = w_s + … + w_{s+b−1}` — which is the Bartlett-kernel (Newey–West) estimator
/// of bandwidth `b` up to end effects, in `O(N)` whatever `b`. The bandwidth is Andrews'
/// (1991) AR(1) plug-in for that kernel: `b = 1.1447 (α N)^{1/3}`, `α = 4ρ²/((1−ρ)²(1+ρ)²)`,
/// `ρ` the series' lag-1 autocorrelation (clamped to ±0.999), rounded, at least 1 (then it is
/// the sample variance: White's heteroscedasticity-consistent estimator). Above `N/4` the
/// series is too short for its correlation: the estimator's relative variance `4b/3N` would
/// exceed 1/3, and where the correlation is a misfit that repeats every cycle, windows of
/// whole cycles cancel it and the estimate depends on `b` modulo the period — the result is
/// flagged `too_short` and the caller reports no robust error.
///
/// `moments` are `w`'s (formed in the pass that writes `w`: [`scores_and_moments`]).
pub(crate) fn hac_sum_variance(w: &[f64], moments: &Moments) -> SumVariance {
    let n = w.len();
    if n < 2 {
        return SumVariance {
            variance: w.iter().map(|v| v * v).sum(),
            batch: 1,
            too_short: false,
        };
    }
    let nf = n as f64;
    let mean = moments.sum / nf;
    // Centred moments from the raw ones (the mean of a series of scores at an optimum is 0
    // to rounding, so nothing cancels there; elsewhere the loss is the mean's size against
    // the spread, which is what a centred pass would lose too).
    let c0 = moments.squares - nf * mean * mean;
    let c1 = moments.lag1 - mean * (2.0 * moments.sum - w[0] - w[n - 1]) + (nf - 1.0) * mean * mean;
    if !(c0 > 0.0 && c0.is_finite()) {
        return SumVariance {
            variance: if c0.is_finite() { 0.0 } else { f64::NAN },
            batch: 1,
            too_short: false,
        };
    }
    let rho = (c1 / c0).clamp(-0.999, 0.999);
    let alpha = 4.0 * rho * rho / ((1.0 - rho).powi(2) * (1.0 + rho).powi(2));
    let andrews = (1.1447 * (alpha * nf).cbrt()).round();
    let cap = (n / 4).max(1);
    let b = if andrews.is_finite() {
        (andrews as usize).clamp(1, cap)
    } else {
        cap
    };
    let bf = b as f64;
    // W_s − b w̄ = P_{s+b} − P_s − b w̄ with P the prefix sums of the series.
    let p = prefix_sums(w);
    let c = bf * mean;
    let acc = crate::linear::sum_map2(&p[b..], &p[..=n - b], |x, y| {
        let d = x - y - c;
        d * d
    });
    let lrv = nf / (bf * (nf - bf + 1.0) * (nf - bf)) * acc;
    SumVariance {
        variance: nf * lrv,
        batch: b,
        // (NaN, from an infinite α, counts as too long a correlation.)
        too_short: andrews.is_nan() || andrews > cap as f64,
    }
}

/// `Σ w_t`, `Σ w_t²` and `Σ_{t≥1} w_t w_{t−1}` in one pass, four partial sums each (lane `k`
/// takes the indices `≡ k mod 4`), added pairwise: a fixed order.
pub(crate) struct Moments {
    sum: f64,
    squares: f64,
    lag1: f64,
}

/// The series `w_t = r_t Σ_a row_a cols_a[t]` (the sum in column order) written into `w`,
/// and its [`moments`]: bit for bit what forming `w` column by column over the whole record
/// and then calling [`moments`] gives, with the column passes done per block of 256 samples
/// (held in the first-level cache) instead of over the record `cols.len() + 1` times.
fn scores_and_moments(w: &mut [f64], cols: &[&[f64]], row: &[f64], r: &[f64]) -> Moments {
    const BLOCK: usize = 256;
    let n = w.len();
    for start in (0..n).step_by(BLOCK) {
        let end = (start + BLOCK).min(n);
        let wc = &mut w[start..end];
        wc.fill(0.0);
        for (col, &m) in cols.iter().zip(row) {
            for (wi, ji) in wc.iter_mut().zip(&col[start..end]) {
                *wi += m * ji;
            }
        }
        for (wi, ri) in wc.iter_mut().zip(&r[start..end]) {
            *wi *= ri;
        }
    }
    moments(w)
}

fn moments(w: &[f64]) -> Moments {
    let (mut s, mut q, mut l) = ([0.0f64; 4], [0.0f64; 4], [0.0f64; 4]);
    let mut prev = 0.0;
    let chunks = w.chunks_exact(4);
    let rest = chunks.remainder();
    for x in chunks {
        let before = [prev, x[0], x[1], x[2]];
        for k in 0..4 {
            s[k] += x[k];
            q[k] += x[k] * x[k];
            l[k] += x[k] * before[k];
        }
        prev = x[3];
    }
    for (k, &v) in rest.iter().enumerate() {
        s[k] += v;
        q[k] += v * v;
        l[k] += v * prev;
        prev = v;
    }
    let add = |a: [f64; 4]| (a[0] + a[1]) + (a[2] + a[3]);
    Moments {
        sum: add(s),
        squares: add(q),
        lag1: add(l),
    }
}

/// `P_0 = 0, P_{i+1} = P_i + d_i` (`n + 1` values), as four independent running sums over
/// the quarters of `d`, each then offset by the totals before it: a fixed order (the same
/// result on every machine), a quarter of the sequential chain's latency.
fn prefix_sums(d: &[f64]) -> Vec<f64> {
    let n = d.len();
    let q = n / 4;
    let mut p = vec![0.0; n + 1];
    let mut acc = [0.0f64; 4];
    for i in 0..q {
        for (k, a) in acc.iter_mut().enumerate() {
            *a += d[k * q + i];
            p[k * q + i + 1] = *a;
        }
    }
    // The tail of the last quarter.
    for i in 4 * q..n {
        acc[3] += d[i];
        p[i + 1] = acc[3];
    }
    let mut offset = 0.0;
    for k in 1..4 {
        offset += acc[k - 1];
        let end = if k == 3 { n } else { (k + 1) * q };
        for v in &mut p[k * q + 1..=end] {
            *v += offset;
        }
    }
    p
}

#[cfg(test)]
mod tests {
    /// The plain errors alone (a zero residual for the robust ones).
    fn iid(cols: &[&[f64]], s2: f64) -> Vec<Option<f64>> {
        let r = vec![0.0; cols[0].len()];
        estimable_errors(cols, s2, &Residual { r: &r, dof: 1 }).iid
    }

    use super::*;

    /// The estimator on a series alone.
    fn hac(w: &[f64]) -> SumVariance {
        hac_sum_variance(w, &moments(w))
    }

    /// The fused pass writes the series and its moments bit for bit as the two steps do.
    #[test]
    fn the_fused_pass_is_the_two_steps() {
        for n in [0usize, 1, 5, 8, 103] {
            let a: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 1.3).cos() + 0.2).collect();
            let r: Vec<f64> = (0..n).map(|i| ((i * 7 % 11) as f64 - 5.0) * 0.1).collect();
            let row = [0.7, -1.9];
            let mut w = vec![0.0; n];
            let m = scores_and_moments(&mut w, &[&a, &b], &row, &r);
            let mut two = vec![0.0; n];
            for (a, col) in [&a, &b].iter().enumerate() {
                for (wi, ji) in two.iter_mut().zip(col.iter()) {
                    *wi += row[a] * ji;
                }
            }
            for (wi, ri) in two.iter_mut().zip(&r) {
                *wi *= ri;
            }
            let m2 = moments(&two);
            assert_eq!(w, two);
            assert_eq!((m.sum, m.squares, m.lag1), (m2.sum, m2.squares, m2.lag1));
        }
    }

    /// Full rank: the rule gives `s² (JᵀJ)⁻¹` — for orthogonal columns `s²/‖a_j‖²`.
    #[test]
    fn full_rank_errors_are_the_inverse_normal_matrix() {
        let a = [1.0, 1.0, 1.0, 1.0];
        let b = [2.0, -2.0, 2.0, -2.0];
        let e = iid(&[&a, &b], 4.0);
        let sa = e[0].unwrap();
        let sb = e[1].unwrap();
        assert!((sa - (4.0f64 / 4.0).sqrt()).abs() < 1e-14, "{sa}");
        assert!((sb - (4.0f64 / 16.0).sqrt()).abs() < 1e-14, "{sb}");
    }

    /// A column with a NaN (a sensitivity that does not exist) has no error; the others
    /// keep the errors they have without it (here: orthogonal columns, `s/‖a_j‖`).
    #[test]
    fn a_non_finite_column_loses_only_its_own_error() {
        let a = [1.0, 1.0, 1.0, 1.0];
        let b = [2.0, -2.0, 2.0, -2.0];
        let bad = [0.5, f64::NAN, 1.0, 0.0];
        let e = iid(&[&a, &bad, &b], 4.0);
        assert!(e[1].is_none(), "{e:?}");
        assert!((e[0].unwrap() - 1.0).abs() < 1e-14, "{e:?}");
        assert!((e[2].unwrap() - 0.5).abs() < 1e-14, "{e:?}");
        let inf = [f64::INFINITY; 4];
        assert_eq!(iid(&[&inf], 1.0), vec![None]);
    }

    /// A zero column (a parameter the force does not depend on) and an exactly dependent
    /// pair: only the parameters that move along the null space lose their error; the one
    /// orthogonal to it keeps the error it has without them.
    #[test]
    fn only_the_unidentifiable_parameters_lose_their_errors() {
        let a = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
        let b = [1.0, -1.0, 1.0, -1.0, 1.0, -1.0];
        let z = [0.0; 6];
        let c = [1.0, 2.0, -1.0, 0.5, 0.0, -2.5]; // orthogonal to a and b
        let e = iid(&[&a, &z, &b], 1.0);
        assert!(e[0].is_some() && e[2].is_some() && e[1].is_none(), "{e:?}");
        assert!((e[0].unwrap() - (1.0f64 / 6.0).sqrt()).abs() < 1e-14);
        // b2 = 2b: (b, b2) dependent; a and c (orthogonal to both) keep theirs.
        let b2: Vec<f64> = b.iter().map(|v| 2.0 * v).collect();
        let e = iid(&[&a, &b, &c, &b2], 1.0);
        assert!(e[1].is_none() && e[3].is_none(), "{e:?}");
        let cc: f64 = c.iter().map(|v| v * v).sum();
        assert!(
            (e[0].unwrap() - (1.0f64 / 6.0).sqrt()).abs() < 1e-12,
            "{e:?}"
        );
        assert!((e[2].unwrap() - (1.0 / cc).sqrt()).abs() < 1e-12, "{e:?}");
    }

    /// A stationary AR(1) series, `w_t = ρ w_{t−1} + √(1−ρ²) g_t` (unit variance).
    fn ar1(n: usize, rho: f64, seed: u64) -> Vec<f64> {
        let mut g = crate::synth::Gaussian::new(seed);
        let mut w = Vec::with_capacity(n);
        let mut e = g.draw();
        for _ in 0..n {
            w.push(e);
            e = rho * e + (1.0 - rho * rho).sqrt() * g.draw();
        }
        w
    }

    /// Independent unit-variance samples: `Var(Σ w) = N`, the bandwidth 1 or 2 (ρ̂ ~ N^{-1/2});
    /// the estimator's relative spread is about `√(2/N)` ≈ 1 % at N = 20 000: 5 % is 5 of it.
    #[test]
    fn sum_variance_of_independent_samples() {
        let n = 20_000;
        let e = hac(&ar1(n, 0.0, 3));
        assert!(e.batch <= 3, "{e:?}");
        assert!((e.variance / n as f64 - 1.0).abs() < 0.05, "{e:?}");
        // No variation: nothing to estimate.
        assert_eq!(hac(&[2.5; 100]).variance, 0.0);
        assert_eq!(hac(&[]).variance, 0.0);
    }

    /// AR(1), ρ = 0.9: `Var(Σ w)/N → (1+ρ)/(1−ρ) = 19`. Andrews' bandwidth at the true ρ is
    /// `1.1447 (α N)^{1/3}` ≈ 300 for N = 200 000 (ρ̂ is within 0.1 % of ρ: `b` within 1 %);
    /// the Bartlett bias is `−(Σ|l|ρ^|l| / Σρ^|l|)/b = −(2ρ/(1−ρ²))/b` ≈ −3 % and the
    /// estimator's relative spread `√(4b/3N)` ≈ 4.5 %: 15 % holds the bias and 2.6 spreads.
    #[test]
    fn sum_variance_of_an_autocorrelated_series() {
        let (n, rho) = (200_000, 0.9);
        let e = hac(&ar1(n, rho, 11));
        let alpha = 4.0 * rho * rho / ((1.0 - rho) * (1.0 + rho)).powi(2);
        let b = 1.1447 * (alpha * n as f64).cbrt();
        assert!((e.batch as f64 / b - 1.0).abs() < 0.02, "{e:?} against {b}");
        assert!(!e.too_short);
        let truth = (1.0 + rho) / (1.0 - rho);
        assert!(
            (e.variance / n as f64 / truth - 1.0).abs() < 0.15,
            "{e:?}: {} against {truth}",
            e.variance / n as f64
        );
    }

    /// The robust errors of a regression on a constant under AR(1) noise: the robust one is
    /// `√(Var(Σ w))/N`-sized, near `σ √((1+ρ)/(1−ρ)/N)` (within the bounds of
    /// [`sum_variance_of_an_autocorrelated_series`]), the plain one `σ/√N`.
    #[test]
    fn robust_error_of_a_mean_under_correlated_noise() {
        let (n, rho) = (200_000, 0.9);
        let r = ar1(n, rho, 5);
        let mean = r.iter().sum::<f64>() / n as f64;
        let r: Vec<f64> = r.iter().map(|v| v - mean).collect();
        let one = vec![1.0; n];
        let ssr: f64 = r.iter().map(|v| v * v).sum();
        let e = estimable_errors(
            &[&one],
            ssr / (n - 1) as f64,
            &Residual { r: &r, dof: n - 1 },
        );
        let plain = e.iid[0].unwrap();
        let robust = e.robust[0].unwrap();
        assert!((plain * (n as f64).sqrt() - 1.0).abs() < 0.02, "{plain}");
        let want = ((1.0 + rho) / (1.0 - rho) / n as f64).sqrt();
        assert!(
            (robust / want - 1.0).abs() < 0.08,
            "{robust} against {want}"
        );
    }

    /// The blocked prefix sums are the running sums (exactly, on integers) for every length,
    /// those with a tail after the four quarters and those too short for any quarter.
    #[test]
    fn prefix_sums_are_the_running_sums() {
        for n in [0usize, 1, 2, 3, 4, 5, 7, 8, 13, 100, 103] {
            let d: Vec<f64> = (0..n).map(|i| ((i * 7919) % 23) as f64 - 11.0).collect();
            let mut want = vec![0.0];
            for v in &d {
                want.push(want.last().unwrap() + v);
            }
            assert_eq!(prefix_sums(&d), want, "n = {n}");
        }
    }

    /// The one-pass moments are the sums they stand for (exactly, on integers).
    #[test]
    fn moments_are_the_sums() {
        for n in [1usize, 3, 4, 5, 9, 101] {
            let w: Vec<f64> = (0..n).map(|i| ((i * 104729) % 31) as f64 - 15.0).collect();
            let m = moments(&w);
            assert_eq!(m.sum, w.iter().sum::<f64>(), "n = {n}");
            assert_eq!(m.squares, w.iter().map(|v| v * v).sum::<f64>(), "n = {n}");
            let lag: f64 = (1..n).map(|t| w[t] * w[t - 1]).sum();
            assert_eq!(m.lag1, lag, "n = {n}");
        }
    }

    /// A residual that is a misfit repeating every quarter of the record (plus a little
    /// noise): its correlation spans more than `N/4` samples, so there is no robust error
    /// (windows of a whole period would cancel the misfit and report the noise alone), while
    /// the plain one is there.
    #[test]
    fn a_residual_correlated_beyond_a_quarter_of_the_record_has_no_robust_error() {
        let n = 800;
        let mut g = crate::synth::Gaussian::new(9);
        let r: Vec<f64> = (0..n)
            .map(|t| (2.0 * std::f64::consts::PI * t as f64 / 200.0).sin() + 0.01 * g.draw())
            .collect();
        let e = hac(&r);
        assert!(e.too_short && e.batch == n / 4, "{e:?}");
        let one = vec![1.0; n];
        let ramp: Vec<f64> = (0..n).map(|t| t as f64 / n as f64).collect();
        let ssr: f64 = r.iter().map(|v| v * v).sum();
        let fit = Residual { r: &r, dof: n - 2 };
        let e = estimable_errors(&[&one, &ramp], ssr / (n - 2) as f64, &fit);
        assert!(e.iid.iter().all(Option::is_some), "{e:?}");
        assert!(e.robust.iter().all(Option::is_none), "{e:?}");
    }
}
