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
) -> Vec<Option<f64>> {
    let Optimum {
        theta,
        lin,
        columns,
        at_bound,
        ssr,
        inner_qr,
    } = *o;
    let rows = m.scored_from..m.t.len();
    let nr = rows.len();
    let free: Vec<usize> = (0..k).filter(|&j| !at_bound[j]).collect();
    let mut out = vec![None; k];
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
    // Without nonlinear parameters the free columns are the linear solve's passive ones, in
    // the same order: their triangular factor is already there.
    let errors = match inner_qr {
        Some(qr) if theta.is_empty() && qr.n == cols.len() => errors_from_qr(qr, s2),
        _ => estimable_errors(&cols, s2),
    };
    for (c, se) in free.iter().zip(errors) {
        out[*c] = se;
    }
    out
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
pub(crate) fn estimable_errors(cols: &[&[f64]], s2: f64) -> Vec<Option<f64>> {
    let finite: Vec<usize> = (0..cols.len())
        .filter(|&j| cols[j].iter().all(|v| v.is_finite()))
        .collect();
    let mut out = vec![None; cols.len()];
    if finite.is_empty() {
        return out;
    }
    let kept: Vec<&[f64]> = finite.iter().map(|&j| cols[j]).collect();
    for (&j, se) in finite.iter().zip(errors_from_qr(&thin_qr(&kept).tri, s2)) {
        out[j] = se;
    }
    out
}

/// [`estimable_errors`] from the columns' thin QR.
fn errors_from_qr(qr: &Triangular, s2: f64) -> Vec<Option<f64>> {
    let nf = qr.n;
    let mut out = vec![None; nf];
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
    for (c, o) in out.iter_mut().enumerate() {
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
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Full rank: the rule gives `s² (JᵀJ)⁻¹` — for orthogonal columns `s²/‖a_j‖²`.
    #[test]
    fn full_rank_errors_are_the_inverse_normal_matrix() {
        let a = [1.0, 1.0, 1.0, 1.0];
        let b = [2.0, -2.0, 2.0, -2.0];
        let e = estimable_errors(&[&a, &b], 4.0);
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
        let e = estimable_errors(&[&a, &bad, &b], 4.0);
        assert!(e[1].is_none(), "{e:?}");
        assert!((e[0].unwrap() - 1.0).abs() < 1e-14, "{e:?}");
        assert!((e[2].unwrap() - 0.5).abs() < 1e-14, "{e:?}");
        let inf = [f64::INFINITY; 4];
        assert_eq!(estimable_errors(&[&inf], 1.0), vec![None]);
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
        let e = estimable_errors(&[&a, &z, &b], 1.0);
        assert!(e[0].is_some() && e[2].is_some() && e[1].is_none(), "{e:?}");
        assert!((e[0].unwrap() - (1.0f64 / 6.0).sqrt()).abs() < 1e-14);
        // b2 = 2b: (b, b2) dependent; a and c (orthogonal to both) keep theirs.
        let b2: Vec<f64> = b.iter().map(|v| 2.0 * v).collect();
        let e = estimable_errors(&[&a, &b, &c, &b2], 1.0);
        assert!(e[1].is_none() && e[3].is_none(), "{e:?}");
        let cc: f64 = c.iter().map(|v| v * v).sum();
        assert!(
            (e[0].unwrap() - (1.0f64 / 6.0).sqrt()).abs() < 1e-12,
            "{e:?}"
        );
        assert!((e[2].unwrap() - (1.0 / cc).sqrt()).abs() < 1e-12, "{e:?}");
    }
}
