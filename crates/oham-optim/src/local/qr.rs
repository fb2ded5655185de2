//! The least-squares step both local solvers take: faer's column-pivoted Householder QR,
//! sequential (`Par::Seq`: the multistart runs solvers in parallel), never `JᵀJ`.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::qr::col_pivoting;
use faer::{Conj, Mat, MatRef, Par};

/// Least-squares solution of `A x ≈ b` by faer's column-pivoted QR, sequential.
#[cfg(test)]
pub(crate) fn lstsq_col_piv(a: MatRef<'_, f64>, b: &[f64]) -> Vec<f64> {
    ColPivLstsq::new(a).solve(b)
}

/// A column-pivoted Householder QR of `A` (`m × n`, sequential), kept for several
/// least-squares solves with the same matrix (the LM velocity and acceleration).
pub(crate) struct ColPivLstsq {
    basis: Mat<f64>,
    q_coeff: Mat<f64>,
    rr: Mat<f64>,
    perm_fwd: Vec<usize>,
    perm_bwd: Vec<usize>,
    buf: MemBuffer,
}

impl ColPivLstsq {
    pub(crate) fn new(a: MatRef<'_, f64>) -> Self {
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

    /// The least-squares solution `x` (length `n`) for the right-hand side `b` (length `m`).
    pub(crate) fn solve(&mut self, b: &[f64]) -> Vec<f64> {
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
