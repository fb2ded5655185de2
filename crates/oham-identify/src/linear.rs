//! Bounded linear least squares: the inner problem of variable projection.
//!
//! `min ‖A p − b‖` with `p_j ≥ 0` for the bounded columns and the rest free. The tall system
//! (`N × n`, `N` samples) is reduced once by a Householder QR (`A = QR`, `‖Ap − b‖² =
//! ‖Rp − Qᵀb‖² + const`), and the small `n × n` problem is solved by the Lawson–Hanson
//! active-set algorithm for non-negative least squares (Lawson & Hanson 1974, ch. 23), with
//! the free variables kept in the passive set throughout. The columns are scaled to unit norm
//! first (the solution is mapped back), so the tolerances are relative.

use nalgebra::{DMatrix, DVector};

/// The solution of a bounded least-squares problem.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundedLs {
    /// The coefficients.
    pub p: Vec<f64>,
    /// `‖A p − b‖²` (from the reduced system plus the part of `b` outside the range of `A`).
    pub ssr: f64,
    /// Which bounded coefficients ended at their bound 0.
    pub at_bound: Vec<bool>,
    /// Whether the Kuhn–Tucker conditions hold at the end (the algorithm's own criterion).
    pub converged: bool,
}

/// Solve `min ‖A p − b‖`, `p_j ≥ 0` where `nonneg[j]`, for the columns `cols` (each of length
/// `rows.len()` after restriction to `rows`) and right-hand side `b` on the rows `rows`.
pub fn bounded_ls(
    cols: &[&[f64]],
    b: &[f64],
    rows: std::ops::Range<usize>,
    nonneg: &[bool],
) -> BoundedLs {
    let n = cols.len();
    let m = rows.len();
    if n == 0 {
        let ssr = b[rows].iter().map(|v| v * v).sum();
        return BoundedLs {
            p: vec![],
            ssr,
            at_bound: vec![],
            converged: true,
        };
    }
    let mut scale = vec![1.0; n];
    let mut a = DMatrix::<f64>::zeros(m, n);
    for (j, c) in cols.iter().enumerate() {
        let s: f64 = c[rows.clone()].iter().map(|v| v * v).sum::<f64>().sqrt();
        scale[j] = if s > 0.0 { 1.0 / s } else { 1.0 };
        for (i, r) in rows.clone().enumerate() {
            a[(i, j)] = c[r] * scale[j];
        }
    }
    let rhs = DVector::from_iterator(m, b[rows.clone()].iter().copied());
    let btb = rhs.norm_squared();
    let qr = a.qr();
    let r = qr.r();
    let mut qtb = rhs;
    qr.q_tr_mul(&mut qtb);
    let c: Vec<f64> = (0..n.min(m)).map(|i| qtb[i]).collect();
    let outside = btb - c.iter().map(|v| v * v).sum::<f64>();
    let rr = DMatrix::from_fn(c.len(), n, |i, j| r[(i, j)]);
    let (p, converged) = nnls_small(&rr, &c, nonneg);
    let fit = &rr * DVector::from_column_slice(&p);
    let res: f64 = (0..c.len()).map(|i| (fit[i] - c[i]).powi(2)).sum();
    let at_bound = (0..n).map(|j| nonneg[j] && p[j] == 0.0).collect();
    BoundedLs {
        p: p.iter().zip(&scale).map(|(v, s)| v * s).collect(),
        ssr: res + outside.max(0.0),
        at_bound,
        converged,
    }
}

/// Unconstrained least squares on the passive set `passive` (others zero), by QR of the
/// passive columns.
fn ls_on(r: &DMatrix<f64>, c: &[f64], passive: &[bool]) -> Vec<f64> {
    let idx: Vec<usize> = (0..passive.len()).filter(|&j| passive[j]).collect();
    let mut out = vec![0.0; passive.len()];
    if idx.is_empty() {
        return out;
    }
    let sub = DMatrix::from_fn(r.nrows(), idx.len(), |i, k| r[(i, idx[k])]);
    let rhs = DVector::from_column_slice(c);
    let svd = sub.svd(true, true);
    let sol = svd
        .solve(&rhs, 1e-13 * svd.singular_values.max())
        .unwrap_or_else(|_| DVector::zeros(idx.len()));
    for (k, &j) in idx.iter().enumerate() {
        out[j] = sol[k];
    }
    out
}

/// Lawson–Hanson NNLS on the small system `R p ≈ c` with free variables (`!nonneg[j]`)
/// always passive. Returns the solution and whether the Kuhn–Tucker test passed.
fn nnls_small(r: &DMatrix<f64>, c: &[f64], nonneg: &[bool]) -> (Vec<f64>, bool) {
    let n = nonneg.len();
    let mut passive: Vec<bool> = nonneg.iter().map(|&b| !b).collect();
    let mut x = ls_on(r, c, &passive);
    let cvec = DVector::from_column_slice(c);
    let tol = 1e-12 * (1.0 + cvec.norm());
    for _outer in 0..3 * n + 3 {
        // First try the unconstrained solution with everything passive that is positive.
        let resid = &cvec - r * DVector::from_column_slice(&x);
        let w = r.transpose() * resid;
        let cand = (0..n)
            .filter(|&j| nonneg[j] && !passive[j] && w[j] > tol)
            .max_by(|&a, &b| w[a].total_cmp(&w[b]));
        let Some(j) = cand else {
            return (x, true);
        };
        passive[j] = true;
        for _inner in 0..3 * n + 3 {
            let z = ls_on(r, c, &passive);
            let bad: Vec<usize> = (0..n)
                .filter(|&k| nonneg[k] && passive[k] && z[k] <= 0.0)
                .collect();
            if bad.is_empty() {
                x = z;
                break;
            }
            let alpha = bad
                .iter()
                .map(|&k| x[k] / (x[k] - z[k]))
                .fold(f64::INFINITY, f64::min)
                .clamp(0.0, 1.0);
            for k in 0..n {
                x[k] += alpha * (z[k] - x[k]);
            }
            for k in 0..n {
                if nonneg[k] && passive[k] && x[k] <= tol * 1e-3 {
                    passive[k] = false;
                    x[k] = 0.0;
                }
            }
        }
    }
    (x, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unconstrained_solution_when_it_is_feasible() {
        let c1 = [1.0, 2.0, 3.0, 4.0];
        let c2 = [1.0, 1.0, 1.0, 1.0];
        let b: Vec<f64> = (0..4).map(|i| 2.0 * c1[i] + 0.5 * c2[i]).collect();
        let s = bounded_ls(&[&c1, &c2], &b, 0..4, &[true, false]);
        assert!((s.p[0] - 2.0).abs() < 1e-12 && (s.p[1] - 0.5).abs() < 1e-12);
        assert!(s.ssr < 1e-20 && s.converged);
    }

    #[test]
    fn bound_active_when_the_free_optimum_is_negative() {
        // b = −x + 1: the best p1 ≥ 0 is 0, then p2 = mean(b).
        let c1 = [0.0, 1.0, 2.0, 3.0];
        let c2 = [1.0; 4];
        let b: Vec<f64> = c1.iter().map(|x| 1.0 - x).collect();
        let s = bounded_ls(&[&c1, &c2], &b, 0..4, &[true, false]);
        assert_eq!(s.p[0], 0.0);
        assert!((s.p[1] - (-0.5)).abs() < 1e-12);
        assert!(s.at_bound[0] && !s.at_bound[1] && s.converged);
        let expect: f64 = b.iter().map(|v| (v + 0.5).powi(2)).sum();
        assert!((s.ssr - expect).abs() < 1e-12);
    }
}
