//! The least-squares step both local solvers take: a column-pivoted Householder QR, never
//! `JᵀJ`. Tall and narrow systems (at most [`SMALL_COLUMNS`] columns: the rig identification's
//! projected problems, the paper's few-parameter fits) use a plain unblocked one here; wider
//! ones faer's, sequential (`Par::Seq`: the multistart runs solvers in parallel). Both are
//! LAPACK's `dgeqp3` algorithm (Businger–Golub pivoting on the largest remaining column norm);
//! the unblocked one recomputes the remaining norms exactly at every step instead of
//! downdating them, and sums squares directly — faer's overflow-safe scaled norm was a fifth
//! of an identification's time — falling back to a scaled sum where the direct one leaves
//! the normal range.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::qr::col_pivoting;
use faer::{Conj, Mat, MatRef, Par};

/// Least-squares solution of `A x ≈ b` by faer's column-pivoted QR, sequential.
#[cfg(test)]
pub(crate) fn lstsq_col_piv(a: MatRef<'_, f64>, b: &[f64]) -> Vec<f64> {
    ColPivLstsq::new(a).solve(b)
}

/// Widest system the unblocked QR takes.
pub(crate) const SMALL_COLUMNS: usize = 8;

/// A column-pivoted Householder QR of `A` (`m × n`, sequential), kept for several
/// least-squares solves with the same matrix (the LM velocity and acceleration).
pub(crate) enum ColPivLstsq {
    /// `n ≤ SMALL_COLUMNS ≤ m`: the unblocked factorisation.
    Small(SmallQr),
    /// Everything else: faer's.
    Faer(FaerQr),
}

impl ColPivLstsq {
    pub(crate) fn new(a: MatRef<'_, f64>) -> Self {
        if a.ncols() <= SMALL_COLUMNS && a.ncols() <= a.nrows() {
            ColPivLstsq::Small(SmallQr::new(a))
        } else {
            ColPivLstsq::Faer(FaerQr::new(a))
        }
    }

    /// The least-squares solution `x` (length `n`) for the right-hand side `b` (length `m`).
    pub(crate) fn solve(&mut self, b: &[f64]) -> Vec<f64> {
        match self {
            ColPivLstsq::Small(q) => q.solve(b),
            ColPivLstsq::Faer(q) => q.solve(b),
        }
    }
}

/// `Σ x_i²`, four partial sums in a fixed order (vectorisable, deterministic).
fn sum_squares(x: &[f64]) -> f64 {
    dot(x, x)
}

/// `Σ a_i b_i`, four partial sums in a fixed order.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let (mut s0, mut s1, mut s2, mut s3) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let n = a.len().min(b.len());
    let (ca, ra) = a[..n].split_at(n - n % 4);
    let (cb, rb) = b[..n].split_at(ca.len());
    for (x, y) in ca.chunks_exact(4).zip(cb.chunks_exact(4)) {
        s0 += x[0] * y[0];
        s1 += x[1] * y[1];
        s2 += x[2] * y[2];
        s3 += x[3] * y[3];
    }
    let mut t = (s0 + s1) + (s2 + s3);
    for (x, y) in ra.iter().zip(rb) {
        t += x * y;
    }
    t
}

/// `‖x‖₂`: the direct sum of squares where it stays in the normal range, else the sum of
/// `(x_i/s)²` with `s = max|x_i|` (no overflow or underflow).
fn norm2(x: &[f64]) -> f64 {
    let s = sum_squares(x);
    if s.is_finite() && s > 1e-290 {
        return s.sqrt();
    }
    let big = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if big == 0.0 || !big.is_finite() {
        return big;
    }
    let inv = 1.0 / big;
    big * x.iter().map(|v| (v * inv) * (v * inv)).sum::<f64>().sqrt()
}

/// The unblocked column-pivoted Householder QR of a tall narrow `A` (module docs), packed
/// as LAPACK packs it: `R` on and above the diagonal, the Householder vectors `v_j` (with
/// `v_j[0] = 1` implied) below it.
pub(crate) struct SmallQr {
    /// The packed factor, column-major `m × n`.
    a: Vec<f64>,
    /// The reflectors' `τ_j` (`H_j = I − τ_j v_j v_jᵀ`).
    tau: Vec<f64>,
    /// Column `j` of `R` is column `perm[j]` of `A`.
    perm: Vec<usize>,
    m: usize,
    n: usize,
}

impl SmallQr {
    fn new(mat: MatRef<'_, f64>) -> Self {
        let (m, n) = (mat.nrows(), mat.ncols());
        let mut a = vec![0.0; m * n];
        for j in 0..n {
            for i in 0..m {
                a[j * m + i] = mat[(i, j)];
            }
        }
        let mut tau = vec![0.0; n];
        let mut perm: Vec<usize> = (0..n).collect();
        // Squared norms of the remaining parts (rows j..m) of the columns.
        let mut cn: Vec<f64> = (0..n)
            .map(|j| sum_squares(&a[j * m..(j + 1) * m]))
            .collect();
        for j in 0..n {
            // Pivot: the largest remaining norm (ties to the first).
            let mut p = j;
            for k in j + 1..n {
                if cn[k] > cn[p] {
                    p = k;
                }
            }
            if p != j {
                for i in 0..m {
                    a.swap(j * m + i, p * m + i);
                }
                cn.swap(j, p);
                perm.swap(j, p);
            }
            let (head, tail) = a.split_at_mut((j + 1) * m);
            let col = &mut head[j * m + j..];
            let alpha = col[0];
            let xnorm = norm2(&col[1..]);
            if xnorm == 0.0 || !xnorm.is_finite() {
                // H = I (a column already reduced, or not finite: left as it is, like LAPACK).
                tau[j] = 0.0;
            } else {
                let beta = -alpha.signum() * alpha.hypot(xnorm);
                tau[j] = (beta - alpha) / beta;
                let scale = 1.0 / (alpha - beta);
                for v in &mut col[1..] {
                    *v *= scale;
                }
                col[0] = beta;
                // Apply H_j to the columns to the right, and recompute their remaining norms.
                let t = tau[j];
                let v = &col[1..];
                for k in 0..n - j - 1 {
                    let ck = &mut tail[k * m + j..(k + 1) * m];
                    let w = t * (ck[0] + dot(v, &ck[1..]));
                    ck[0] -= w;
                    for (c, vi) in ck[1..].iter_mut().zip(v) {
                        *c -= w * vi;
                    }
                    cn[j + 1 + k] = sum_squares(&ck[1..]);
                }
                continue;
            }
            for k in 0..n - j - 1 {
                let ck = &tail[k * m + j..(k + 1) * m];
                cn[j + 1 + k] = sum_squares(&ck[1..]);
            }
        }
        SmallQr { a, tau, perm, m, n }
    }

    fn solve(&self, b: &[f64]) -> Vec<f64> {
        let (m, n) = (self.m, self.n);
        let mut c: Vec<f64> = b[..m].to_vec();
        for j in 0..n {
            let t = self.tau[j];
            if t == 0.0 {
                continue;
            }
            let v = &self.a[j * m + j + 1..(j + 1) * m];
            let w = t * (c[j] + dot(v, &c[j + 1..]));
            c[j] -= w;
            for (ci, vi) in c[j + 1..].iter_mut().zip(v) {
                *ci -= w * vi;
            }
        }
        // Back substitution R z = (Qᵀb)[..n], then x[perm[j]] = z[j].
        let mut z = c[..n].to_vec();
        for i in (0..n).rev() {
            let mut s = z[i];
            for (k, zk) in z.iter().enumerate().skip(i + 1) {
                s -= self.a[k * m + i] * zk;
            }
            z[i] = s / self.a[i * m + i];
        }
        let mut x = vec![0.0; n];
        for (j, &pj) in self.perm.iter().enumerate() {
            x[pj] = z[j];
        }
        x
    }
}

/// faer's column-pivoted Householder QR of `A` (`m × n`, sequential).
pub(crate) struct FaerQr {
    basis: Mat<f64>,
    q_coeff: Mat<f64>,
    rr: Mat<f64>,
    perm_fwd: Vec<usize>,
    perm_bwd: Vec<usize>,
    buf: MemBuffer,
}

impl FaerQr {
    fn new(a: MatRef<'_, f64>) -> Self {
        let (m, n) = (a.nrows(), a.ncols());
        let mut qr = a.to_owned();
        let size = m.min(n);
        let bs = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(m, n);
        let mut q_coeff = Mat::<f64>::zeros(bs, size);
        let mut perm_fwd = vec![0usize; n];
        let mut perm_bwd = vec![0usize; n];
        let par = Par::Seq;
        let mut buf = MemBuffer::new(
            col_pivoting::factor::qr_in_place_scratch::<usize, f64>(
                m,
                n,
                bs,
                par,
                Default::default(),
            )
            .or(col_pivoting::solve::solve_lstsq_in_place_scratch::<
                usize,
                f64,
            >(m, n, bs, 1, par)),
        );
        let stack = MemStack::new(&mut buf);
        col_pivoting::factor::qr_in_place(
            qr.as_mut(),
            q_coeff.as_mut(),
            &mut perm_fwd,
            &mut perm_bwd,
            par,
            stack,
            Default::default(),
        );
        // Split the packed factor into the Householder basis (unit diagonal) and R.
        let mut basis = qr.clone();
        let mut rr = Mat::<f64>::zeros(size, n);
        for j in 0..n {
            for i in 0..m {
                if i < j {
                    basis[(i, j)] = 0.0;
                }
                if i <= j && i < size {
                    rr[(i, j)] = qr[(i, j)];
                }
            }
            if j < m {
                basis[(j, j)] = 1.0;
            }
        }
        Self {
            basis,
            q_coeff,
            rr,
            perm_fwd,
            perm_bwd,
            buf,
        }
    }

    fn solve(&mut self, b: &[f64]) -> Vec<f64> {
        let (m, n) = (self.basis.nrows(), self.basis.ncols());
        let mut rhs = Mat::<f64>::from_fn(m, 1, |i, _| b[i]);
        // The permutation comes from the factorisation: valid and mutually inverse.
        let perm = faer::perm::PermRef::new_checked(&self.perm_fwd, &self.perm_bwd, n);
        let stack = MemStack::new(&mut self.buf);
        col_pivoting::solve::solve_lstsq_in_place_with_conj(
            self.basis.as_ref(),
            self.q_coeff.as_ref(),
            self.rr.as_ref(),
            perm,
            Conj::No,
            rhs.as_mut(),
            Par::Seq,
            stack,
        );
        (0..n).map(|i| rhs[(i, 0)]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unblocked and faer's factorisations solve the same systems (tall, narrow, columns
    /// of different scales). Both are backward stable, so each solution is within the
    /// least-squares perturbation bound `ε (κ + κ² ‖r‖/(‖A‖ ‖x‖)) ‖x‖` of the exact one
    /// (Golub & Van Loan, §5.3.8); their difference within twice that, times 100 for the
    /// constants (sums over m = 500 rows).
    #[test]
    fn the_unblocked_qr_agrees_with_faers() {
        for n in 1..=SMALL_COLUMNS {
            let m = 500;
            let a = Mat::<f64>::from_fn(m, n, |i, j| {
                let t = i as f64 / m as f64;
                (1.0 + j as f64 * t).powi(j as i32 + 1) * 10f64.powi(j as i32 % 3)
                    + (7.0 * t + j as f64).sin() * 1e-3
            });
            let b: Vec<f64> = (0..m).map(|i| (i as f64 * 0.37).cos()).collect();
            let x1 = SmallQr::new(a.as_ref()).solve(&b);
            let x2 = FaerQr::new(a.as_ref()).solve(&b);
            let na = nalgebra::DMatrix::from_fn(m, n, |i, j| a[(i, j)]);
            let sv = na.clone().singular_values();
            let (smax, smin) = (sv.max(), sv.min());
            let kappa = smax / smin;
            let x = nalgebra::DVector::from_column_slice(&x2);
            let r = &na * &x - nalgebra::DVector::from_column_slice(&b);
            let bound = 200.0
                * f64::EPSILON
                * (kappa + kappa * kappa * r.norm() / (smax * x.norm()))
                * x.norm();
            for (u, v) in x1.iter().zip(&x2) {
                assert!(
                    (u - v).abs() <= bound,
                    "n = {n}: {u} vs {v}, bound {bound:e}"
                );
            }
        }
    }

    #[test]
    fn the_unblocked_norm_survives_extreme_scales() {
        assert!((norm2(&[3e200, 4e200]) / 5e200 - 1.0).abs() < 1e-15);
        assert!((norm2(&[3e-200, 4e-200]) / 5e-200 - 1.0).abs() < 1e-15);
        assert_eq!(norm2(&[0.0, 0.0]), 0.0);
    }

    #[test]
    fn lstsq_matches_normal_equations_on_a_well_conditioned_system() {
        let (m, n) = (7, 3);
        let a = Mat::<f64>::from_fn(m, n, |i, j| {
            ((i * 3 + j * 5) % 7) as f64 + if i == j { 4.0 } else { 0.5 }
        });
        let b: Vec<f64> = (0..m).map(|i| (i as f64).sin()).collect();
        let x = lstsq_col_piv(a.as_ref(), &b);
        // Normal equations residual: Aᵀ(Ax − b) = 0.
        for j in 0..n {
            let mut g = 0.0;
            for i in 0..m {
                let ax: f64 = (0..n).map(|k| a[(i, k)] * x[k]).sum();
                g += a[(i, j)] * (ax - b[i]);
            }
            assert!(g.abs() < 1e-12, "gradient component {j}: {g}");
        }
    }
}
