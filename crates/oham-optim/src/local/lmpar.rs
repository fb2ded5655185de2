//! The linear algebra of Moré's trust-region Levenberg–Marquardt step (MINPACK's `qrfac`,
//! `qrsolv`, `lmpar`): one column-pivoted Householder QR per Jacobian, and every damped step
//! of that Jacobian from the triangular factor by Givens rotations — never a second
//! factorisation of `J`, never `JᵀJ`.
//!
//! With `J P = Q R` (`P` the column permutation, `R` upper triangular `n × n`) and the
//! diagonal scaling `D`, the damped least-squares problem of one trial step
//!
//! ```text
//! min ‖ [ J      ] x − [ r ] ‖         (the step is p = −x)
//!       [ √par D ]     [ 0 ]
//! ```
//!
//! is, after `Qᵀ`, `min ‖[R; √par Pᵀ D P] z − [Qᵀr; 0]‖` (`x = P z`). The `n` diagonal rows are
//! rotated into `R` one at a time (`qrsolv`): `O(n²)` per damping value against `O(m n²)` for
//! a fresh QR. `lmpar` finds the damping `par` for which the scaled step length `‖D x‖` is
//! within 10 % of the trust radius `Δ` (or `par = 0` when the Gauss–Newton step is already
//! inside), by Moré's safeguarded Newton iteration on `φ(par) = ‖D x(par)‖ − Δ`, at most 10
//! solves.
//!
//! Storage is MINPACK's: `a` is `rows × n` column-major (`rows = max(m, n)`, a short system
//! padded with zero rows); after [`PivotedQr::factor`] its upper triangle holds `R`, and the
//! strict lower triangle of its leading `n × n` block is free for `qrsolv`'s `S`. Every buffer
//! is allocated once per problem size: a factorisation and its trial steps allocate nothing.
//!
//! # References
//! J. J. Moré, *The Levenberg–Marquardt algorithm: implementation and theory*, LNM 630 (1978);
//! J. J. Moré, B. S. Garbow, K. E. Hillstrom, *User guide for MINPACK-1*, ANL-80-74 (1980).

// MINPACK's loops index several arrays (R's columns, the permutation, the scaling) by the same
// counter; written as in the reference so that a reader can check them line by line.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

/// `‖x‖₂`.
fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// A column-pivoted QR of one Jacobian with `Qᵀr`, and the workspace of its damped steps.
#[derive(Debug, Clone, Default)]
pub(crate) struct PivotedQr {
    rows: usize,
    n: usize,
    /// `rows × n`, column-major: `R` on and above the diagonal, `S` below it (after `solve`).
    a: Vec<f64>,
    /// The permutation: column `j` of `J P` is column `ipvt[j]` of `J`.
    ipvt: Vec<usize>,
    /// `‖J_{:,j}‖` in the original column order.
    pub(crate) acnorm: Vec<f64>,
    /// The first `n` components of `Qᵀ r`.
    qtf: Vec<f64>,
    rdiag: Vec<f64>,
    wa: Vec<f64>,
    wa1: Vec<f64>,
    wa2: Vec<f64>,
    sdiag: Vec<f64>,
    /// The Householder-transformed residual (length `rows`).
    qtr: Vec<f64>,
}

impl PivotedQr {
    fn at(&self, i: usize, j: usize) -> f64 {
        self.a[i + j * self.rows]
    }

    /// Factor `J` (`m × n`) with column pivoting (MINPACK `qrfac`) and form `Qᵀ r`.
    ///
    /// # Panics
    /// Never for consistent sizes (`r.len() == jac.nrows()`), which the solver guarantees.
    pub(crate) fn factor(&mut self, jac: &DMatrix<f64>, r: &[f64]) {
        let (m, n) = (jac.nrows(), jac.ncols());
        let rows = m.max(n);
        self.rows = rows;
        self.n = n;
        self.a.clear();
        self.a.resize(rows * n, 0.0);
        for j in 0..n {
            self.a[j * rows..j * rows + m].copy_from_slice(jac.column(j).as_slice());
        }
        for v in [
            &mut self.acnorm,
            &mut self.qtf,
            &mut self.rdiag,
            &mut self.wa,
            &mut self.wa1,
            &mut self.wa2,
            &mut self.sdiag,
        ] {
            v.clear();
            v.resize(n, 0.0);
        }
        self.ipvt.clear();
        self.ipvt.extend(0..n);
        self.qtr.clear();
        self.qtr.extend_from_slice(r);
        self.qtr.resize(rows, 0.0);
        let eps = f64::EPSILON;
        for j in 0..n {
            let c = norm(&self.a[j * rows..(j + 1) * rows]);
            self.acnorm[j] = c;
            self.rdiag[j] = c;
            self.wa[j] = c;
        }
        for j in 0..n.min(rows) {
            // Bring the column of largest remaining norm to the pivot position.
            let mut kmax = j;
            for k in j..n {
                if self.rdiag[k] > self.rdiag[kmax] {
                    kmax = k;
                }
            }
            if kmax != j {
                for i in 0..rows {
                    self.a.swap(i + j * rows, i + kmax * rows);
                }
                self.rdiag[kmax] = self.rdiag[j];
                self.wa[kmax] = self.wa[j];
                self.ipvt.swap(j, kmax);
            }
            // The Householder reflection that zeroes column j below the diagonal.
            let mut ajnorm = norm(&self.a[j + j * rows..(j + 1) * rows]);
            if ajnorm != 0.0 {
                if self.at(j, j) < 0.0 {
                    ajnorm = -ajnorm;
                }
                for i in j..rows {
                    self.a[i + j * rows] /= ajnorm;
                }
                self.a[j + j * rows] += 1.0;
                let ajj = self.at(j, j);
                for k in j + 1..n {
                    let mut sum = 0.0;
                    for i in j..rows {
                        sum += self.at(i, j) * self.at(i, k);
                    }
                    let temp = sum / ajj;
                    for i in j..rows {
                        self.a[i + k * rows] -= temp * self.a[i + j * rows];
                    }
                    if self.rdiag[k] != 0.0 {
                        // Downdate the remaining column norm; recompute when it lost digits.
                        let t = self.at(j, k) / self.rdiag[k];
                        self.rdiag[k] *= (1.0 - t * t).max(0.0).sqrt();
                        if 0.05 * (self.rdiag[k] / self.wa[k]).powi(2) <= eps {
                            self.rdiag[k] = norm(&self.a[j + 1 + k * rows..(k + 1) * rows]);
                            self.wa[k] = self.rdiag[k];
                        }
                    }
                }
                // Apply the same reflection to the residual.
                let mut sum = 0.0;
                for i in j..rows {
                    sum += self.at(i, j) * self.qtr[i];
                }
                let temp = -sum / ajj;
                for i in j..rows {
                    self.qtr[i] += temp * self.a[i + j * rows];
                }
            }
            self.rdiag[j] = -ajnorm;
        }
        for j in 0..n {
            self.a[j + j * rows] = self.rdiag[j];
            self.qtf[j] = self.qtr[j];
        }
    }

    /// MINPACK's scaled gradient `max_j |J_{:,j}·r| / (‖J_{:,j}‖ ‖r‖)` from the factor
    /// (`J_{:,l}·r = (Rᵀ Qᵀr)_j` for `l = ipvt[j]`); `rnorm = ‖r‖ > 0`.
    pub(crate) fn scaled_gradient(&self, rnorm: f64) -> f64 {
        let mut g: f64 = 0.0;
        for j in 0..self.n {
            let l = self.ipvt[j];
            if self.acnorm[l] != 0.0 {
                let mut sum = 0.0;
                for i in 0..=j {
                    sum += self.at(i, j) * (self.qtf[i] / rnorm);
                }
                g = g.max((sum / self.acnorm[l]).abs());
            }
        }
        g
    }

    /// `‖R Pᵀ p‖` — the linear model's residual decrease for the step `p` is
    /// `‖r‖² − ‖r + J p‖² = −2 rᵀJp − ‖Jp‖²`, and MINPACK's predicted reduction uses `‖Jp‖ = ‖R Pᵀ p‖`.
    pub(crate) fn r_times(&mut self, p: &[f64]) -> f64 {
        let n = self.n;
        self.wa.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..n {
            let temp = p[self.ipvt[j]];
            for i in 0..=j {
                self.wa[i] += self.at(i, j) * temp;
            }
        }
        norm(&self.wa)
    }

    /// MINPACK `qrsolv`: `x` minimising `‖[R; D_p] z − [qtf; 0]‖` with `D_p = Pᵀ diag P`
    /// (`diag` already multiplied by `√par`), by Givens rotations on `R`; leaves `S` (the
    /// triangular factor of the rotated system) in `sdiag` and the strict lower triangle.
    fn qrsolv(&mut self, diag: &[f64], x: &mut [f64]) {
        let (n, rows) = (self.n, self.rows);
        // Copy R and Qᵀr; save the diagonal of R in x.
        for j in 0..n {
            for i in j..n {
                self.a[i + j * rows] = self.a[j + i * rows];
            }
            x[j] = self.a[j + j * rows];
            self.wa[j] = self.qtf[j];
        }
        for j in 0..n {
            let l = self.ipvt[j];
            if diag[l] != 0.0 {
                for k in j..n {
                    self.sdiag[k] = 0.0;
                }
                self.sdiag[j] = diag[l];
                // Eliminate row j of D_p, one rotation per nonzero.
                let mut qtbpj = 0.0;
                for k in j..n {
                    if self.sdiag[k] == 0.0 {
                        continue;
                    }
                    let rkk = self.a[k + k * rows];
                    let (sin, cos) = if rkk.abs() < self.sdiag[k].abs() {
                        let cotan = rkk / self.sdiag[k];
                        let sin = 0.5 / (0.25 + 0.25 * cotan * cotan).sqrt();
                        (sin, sin * cotan)
                    } else {
                        let tan = self.sdiag[k] / rkk;
                        let cos = 0.5 / (0.25 + 0.25 * tan * tan).sqrt();
                        (cos * tan, cos)
                    };
                    self.a[k + k * rows] = cos * rkk + sin * self.sdiag[k];
                    let temp = cos * self.wa[k] + sin * qtbpj;
                    qtbpj = -sin * self.wa[k] + cos * qtbpj;
                    self.wa[k] = temp;
                    for i in k + 1..n {
                        let rik = self.a[i + k * rows];
                        let temp = cos * rik + sin * self.sdiag[i];
                        self.sdiag[i] = -sin * rik + cos * self.sdiag[i];
                        self.a[i + k * rows] = temp;
                    }
                }
            }
            self.sdiag[j] = self.a[j + j * rows];
            self.a[j + j * rows] = x[j];
        }
        // Back substitution in S; a singular S gives the least-squares solution.
        let mut nsing = n;
        for j in 0..n {
            if self.sdiag[j] == 0.0 && nsing == n {
                nsing = j;
            }
            if nsing < n {
                self.wa[j] = 0.0;
            }
        }
        for j in (0..nsing).rev() {
            let mut sum = 0.0;
            for i in j + 1..nsing {
                sum += self.a[i + j * rows] * self.wa[i];
            }
            self.wa[j] = (self.wa[j] - sum) / self.sdiag[j];
        }
        for j in 0..n {
            x[self.ipvt[j]] = self.wa[j];
        }
    }

    /// MINPACK `lmpar`: the damping `par ≥ 0` and the solution `x` (the step is `−x`) of the
    /// damped problem with `‖D x‖ ≤ 1.1 Δ`, and `|‖D x‖ − Δ| ≤ 0.1 Δ` unless `par = 0` (the
    /// Gauss–Newton step is inside the region) or 10 Newton iterations ran out. `par` on input
    /// is the previous value (the initial guess). Returns `(par, ‖D x‖)`.
    pub(crate) fn lmpar(
        &mut self,
        diag: &[f64],
        delta: f64,
        par: f64,
        x: &mut [f64],
    ) -> (f64, f64) {
        const P1: f64 = 0.1;
        const P001: f64 = 0.001;
        let dwarf = f64::MIN_POSITIVE;
        let (n, rows) = (self.n, self.rows);
        // The Gauss–Newton direction (least squares if R is singular).
        let mut nsing = n;
        for j in 0..n {
            self.wa1[j] = self.qtf[j];
            if self.a[j + j * rows] == 0.0 && nsing == n {
                nsing = j;
            }
            if nsing < n {
                self.wa1[j] = 0.0;
            }
        }
        for j in (0..nsing).rev() {
            self.wa1[j] /= self.a[j + j * rows];
            let temp = self.wa1[j];
            for i in 0..j {
                self.wa1[i] -= self.a[i + j * rows] * temp;
            }
        }
        for j in 0..n {
            x[self.ipvt[j]] = self.wa1[j];
        }
        for j in 0..n {
            self.wa2[j] = diag[j] * x[j];
        }
        let mut dxnorm = norm(&self.wa2);
        let mut fp = dxnorm - delta;
        if fp <= P1 * delta {
            return (0.0, dxnorm);
        }
        // Lower bound parl of the Newton iteration (zero if J is rank-deficient).
        let mut parl = 0.0;
        if nsing >= n {
            for j in 0..n {
                let l = self.ipvt[j];
                self.wa1[j] = diag[l] * (self.wa2[l] / dxnorm);
            }
            for j in 0..n {
                let mut sum = 0.0;
                for i in 0..j {
                    sum += self.a[i + j * rows] * self.wa1[i];
                }
                self.wa1[j] = (self.wa1[j] - sum) / self.a[j + j * rows];
            }
            let temp = norm(&self.wa1);
            parl = ((fp / delta) / temp) / temp;
        }
        // Upper bound paru.
        for j in 0..n {
            let mut sum = 0.0;
            for i in 0..=j {
                sum += self.a[i + j * rows] * self.qtf[i];
            }
            self.wa1[j] = sum / diag[self.ipvt[j]];
        }
        let gnorm = norm(&self.wa1);
        let mut paru = gnorm / delta;
        if paru == 0.0 {
            paru = dwarf / delta.min(P1);
        }
        let mut par = par.max(parl).min(paru);
        if par == 0.0 {
            par = gnorm / dxnorm;
        }
        let mut scaled = std::mem::take(&mut self.wa1);
        for iter in 1..=10 {
            if par == 0.0 {
                par = dwarf.max(P001 * paru);
            }
            let sq = par.sqrt();
            for j in 0..n {
                scaled[j] = sq * diag[j];
            }
            self.qrsolv(&scaled, x);
            for j in 0..n {
                self.wa2[j] = diag[j] * x[j];
            }
            dxnorm = norm(&self.wa2);
            let temp = fp;
            fp = dxnorm - delta;
            if fp.abs() <= P1 * delta || (parl == 0.0 && fp <= temp && temp < 0.0) || iter == 10 {
                break;
            }
            // Newton correction of par, from S.
            for j in 0..n {
                let l = self.ipvt[j];
                scaled[j] = diag[l] * (self.wa2[l] / dxnorm);
            }
            for j in 0..n {
                scaled[j] /= self.sdiag[j];
                let temp = scaled[j];
                for i in j + 1..n {
                    scaled[i] -= self.a[i + j * rows] * temp;
                }
            }
            let temp = norm(&scaled);
            let parc = ((fp / delta) / temp) / temp;
            if fp > 0.0 {
                parl = parl.max(par);
            }
            if fp < 0.0 {
                paru = paru.min(par);
            }
            par = parl.max(par + parc);
        }
        self.wa1 = scaled;
        (par, dxnorm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed, well-conditioned but non-trivial `m × n` matrix and right-hand side.
    fn system(m: usize, n: usize) -> (DMatrix<f64>, Vec<f64>) {
        let a = DMatrix::from_fn(m, n, |i, j| {
            ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i == j { 6.0 } else { 0.0 }
        });
        let b = (0..m).map(|i| (i as f64 * 0.7).sin()).collect();
        (a, b)
    }

    /// The damped problem solved directly: `(AᵀA + par D²) x = Aᵀ b`, by nalgebra's LU.
    fn normal_solution(a: &DMatrix<f64>, b: &[f64], d: &[f64], par: f64) -> Vec<f64> {
        let n = a.ncols();
        let mut h = a.transpose() * a;
        for j in 0..n {
            h[(j, j)] += par * d[j] * d[j];
        }
        let g = a.transpose() * nalgebra::DVector::from_column_slice(b);
        h.lu().solve(&g).expect("regular").as_slice().to_vec()
    }

    #[test]
    fn qrsolv_solves_the_damped_normal_equations() {
        // The rotated triangular solve equals the normal-equations solution of the damped
        // problem; both are backward stable here (κ(AᵀA + par D²) < 1e3), so they agree to
        // a few hundred ulps.
        for (m, n) in [(9, 4), (4, 4), (3, 5)] {
            let (a, b) = system(m, n);
            let d: Vec<f64> = (0..n).map(|j| 1.0 + j as f64).collect();
            let mut qr = PivotedQr::default();
            qr.factor(&a, &b);
            for par in [1e-3_f64, 0.5, 30.0] {
                let scaled: Vec<f64> = d.iter().map(|v| par.sqrt() * v).collect();
                let mut x = vec![0.0; n];
                qr.qrsolv(&scaled, &mut x);
                let want = normal_solution(&a, &b, &d, par);
                for (k, (x, w)) in x.iter().zip(&want).enumerate() {
                    assert!(
                        (x - w).abs() <= 1e-11 * (1.0 + w.abs()),
                        "{m}×{n}, par {par}: x{k} = {x}, want {w}"
                    );
                }
            }
        }
    }

    #[test]
    fn lmpar_puts_the_step_on_the_trust_radius() {
        let (a, b) = system(9, 4);
        let d = [1.0, 2.0, 0.5, 3.0];
        let mut qr = PivotedQr::default();
        qr.factor(&a, &b);
        let mut x = vec![0.0; 4];
        let (par0, gn) = qr.lmpar(&d, 1e9, 0.0, &mut x);
        assert_eq!(par0, 0.0, "a huge radius takes the Gauss–Newton step");
        for delta in [0.5 * gn, 0.1 * gn, 1e-3 * gn] {
            let (par, dx) = qr.lmpar(&d, delta, 0.0, &mut x);
            assert!(par > 0.0);
            assert!(
                (dx - delta).abs() <= 0.1 * delta,
                "‖Dx‖ = {dx}, Δ = {delta}"
            );
            // And x is the damped solution for that par.
            let want = normal_solution(&a, &b, &d, par);
            for (x, w) in x.iter().zip(&want) {
                assert!((x - w).abs() <= 1e-10 * (1.0 + w.abs()), "{x} vs {w}");
            }
        }
    }

    #[test]
    fn the_scaled_gradient_is_minpacks() {
        let (a, b) = system(9, 4);
        let mut qr = PivotedQr::default();
        qr.factor(&a, &b);
        let rn = norm(&b);
        let bv = nalgebra::DVector::from_column_slice(&b);
        let want = (0..4)
            .map(|j| (a.column(j).dot(&bv) / (a.column(j).norm() * rn)).abs())
            .fold(0.0, f64::max);
        let g = qr.scaled_gradient(rn);
        assert!((g - want).abs() <= 1e-13, "{g} vs {want}");
    }
}
