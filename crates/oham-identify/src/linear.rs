//! Bounded linear least squares: the inner problem of variable projection.
//!
//! `min ‖A p − b‖` with `p_j ≥ 0` for the bounded columns and the rest free. The tall system
//! (`N × n`, `N` samples) is reduced once by a Householder QR (`A = QR`, `‖Ap − b‖² =
//! ‖Rp − Qᵀb‖² + const`), and the small `n × n` problem is solved by the Lawson–Hanson
//! active-set algorithm for non-negative least squares (Lawson & Hanson 1974, ch. 23), with
//! the free variables kept in the passive set throughout. The columns are scaled to unit norm
//! first (the solution is mapped back), so the tolerances are relative.

use nalgebra::{DMatrix, DVector, Dyn, SVD};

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

/// The triangular factor `R` of column-scaled columns (`A S = Q R`, `S` the unit-norm
/// scaling, `Q` orthonormal but not necessarily formed): what a linear solve and the standard
/// errors need.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Triangular {
    /// `R`, column-major, `n × n`, upper triangular.
    pub(crate) r: Vec<f64>,
    /// The scaling `S` (`1/‖a_j‖`, 1 for a zero column).
    pub(crate) scale: Vec<f64>,
    /// Columns.
    pub(crate) n: usize,
    /// The smallest `|r_jj|` (the columns have unit norm: below ~1e-10 they are dependent to
    /// the data's precision).
    pub(crate) min_diag: f64,
}

impl Triangular {
    /// `r_ij`.
    pub(crate) fn r(&self, i: usize, j: usize) -> f64 {
        self.r[j * self.n + i]
    }

    /// Solve `R x = c` (back substitution).
    pub(crate) fn solve_r(&self, c: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut x = c.to_vec();
        for i in (0..n).rev() {
            let mut s = x[i];
            for (j, xj) in x.iter().enumerate().skip(i + 1) {
                s -= self.r(i, j) * xj;
            }
            x[i] = s / self.r(i, i);
        }
        x
    }

    /// Solve `Rᵀ x = c` (forward substitution).
    pub(crate) fn solve_rt(&self, c: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut x = c.to_vec();
        for i in 0..n {
            let mut s = x[i];
            for (j, xj) in x.iter().enumerate().take(i) {
                s -= self.r(j, i) * xj;
            }
            x[i] = s / self.r(i, i);
        }
        x
    }
}

/// A thin QR factorisation `A S = Q R` of column-scaled columns (`S` the unit-norm
/// scaling), by classical Gram–Schmidt with a reorthogonalisation where the first pass lost
/// more than half the norm (CGS2 with Kahan–Parlett's test: orthogonal to working precision,
/// Giraud et al. 2005).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ThinQr {
    /// `Q`, column-major, `rows × n`.
    pub(crate) q: Vec<f64>,
    /// Rows.
    pub(crate) rows: usize,
    /// `R` and `S`.
    pub(crate) tri: Triangular,
}

impl ThinQr {
    /// Column `j` of `Q`.
    pub(crate) fn qcol(&self, j: usize) -> &[f64] {
        &self.q[j * self.rows..(j + 1) * self.rows]
    }

    /// `Qᵀ b`.
    pub(crate) fn qt(&self, b: &[f64]) -> Vec<f64> {
        (0..self.tri.n).map(|j| dot(self.qcol(j), b)).collect()
    }

    /// `b − Q Qᵀ b` in place (the projection onto the orthogonal complement of the columns).
    pub(crate) fn project_out(&self, b: &mut [f64]) {
        for j in 0..self.tri.n {
            let qj = self.qcol(j);
            let c = dot(qj, b);
            for (bi, qi) in b.iter_mut().zip(qj) {
                *bi -= c * qi;
            }
        }
    }

    /// `Q w`, added to `out`.
    pub(crate) fn add_q_times(&self, w: &[f64], out: &mut [f64]) {
        for (j, &wj) in w.iter().enumerate() {
            for (o, qi) in out.iter_mut().zip(self.qcol(j)) {
                *o += wj * qi;
            }
        }
    }
}

/// `aᵀb` with eight partial sums (lane `k` takes the indices `≡ k mod 8`), added pairwise at
/// the end: a fixed order (deterministic on every machine and thread count), and a loop the
/// compiler keeps in vector registers without shuffles.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    sum_map2(a, b, |x, y| x * y)
}

/// `Σ g(a_i, b_i)` over the common length, with the eight partial sums of [`dot`] (the same
/// fixed order; [`dot`] is this with `g = ×`).
#[inline]
pub(crate) fn sum_map2(a: &[f64], b: &[f64], g: impl Fn(f64, f64) -> f64) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            s[k] += g(x[k], y[k]);
        }
    }
    for (k, (&x, &y)) in ra.iter().zip(rb).enumerate() {
        s[k] += g(x, y);
    }
    ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]))
}

/// `Σ g(x_i)` with the eight partial sums of [`dot`] (the same fixed order).
#[inline]
pub(crate) fn sum_map(x: &[f64], g: impl Fn(f64) -> f64) -> f64 {
    let mut s = [0.0f64; 8];
    let c = x.chunks_exact(8);
    let rest = c.remainder();
    for x in c {
        for k in 0..8 {
            s[k] += g(x[k]);
        }
    }
    for (k, &v) in rest.iter().enumerate() {
        s[k] += g(v);
    }
    ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]))
}

/// The thin QR of the columns `cols` (each a function `i ↦ a_j[i]` over `rows` samples),
/// scaled to unit norm. A column whose remainder vanishes gets a zero column of `Q` and
/// `r_jj = 0` (then `A S = Q R` still holds).
pub(crate) fn thin_qr(cols: &[&[f64]]) -> ThinQr {
    let n = cols.len();
    let rows = cols.first().map_or(0, |c| c.len());
    let mut q = vec![0.0; rows * n];
    let mut r = vec![0.0; n * n];
    let mut scale = vec![1.0; n];
    let mut min_diag = f64::INFINITY;
    for (j, c) in cols.iter().enumerate() {
        let nrm = dot(c, c).sqrt();
        scale[j] = if nrm > 0.0 { 1.0 / nrm } else { 1.0 };
        let (done, rest) = q.split_at_mut(j * rows);
        let qj = &mut rest[..rows];
        for (o, v) in qj.iter_mut().zip(c.iter()) {
            *o = v * scale[j];
        }
        // The second pass only where the first lost more than half the norm ("twice is
        // enough", Kahan–Parlett): then the result is orthogonal to working precision.
        for pass in 0..2 {
            if pass == 1 && dot(qj, qj) > 0.25 {
                break;
            }
            for i in 0..j {
                let qi = &done[i * rows..(i + 1) * rows];
                let cij = dot(qi, qj);
                r[j * n + i] += cij;
                for (o, v) in qj.iter_mut().zip(qi) {
                    *o -= cij * v;
                }
            }
        }
        let rem = dot(qj, qj).sqrt();
        min_diag = min_diag.min(rem);
        r[j * n + j] = rem;
        if rem > 0.0 {
            let inv = 1.0 / rem;
            for o in qj.iter_mut() {
                *o *= inv;
            }
        } else {
            qj.fill(0.0);
        }
    }
    ThinQr {
        q,
        rows,
        tri: Triangular {
            r,
            scale,
            n,
            min_diag: if n == 0 { 1.0 } else { min_diag },
        },
    }
}

/// Below this `|r_jj|` (unit-norm columns) the columns count as dependent: the fast path of
/// [`bounded_ls_qr`] is left for the rank-revealing one of [`bounded_ls`].
pub(crate) const DEPENDENT: f64 = 1e-10;

/// The largest Frobenius condition number `‖R‖_F ‖R⁻¹‖_F` (an upper bound of `κ₂` of the
/// unit-norm columns) at which [`gram_triangular`] accepts the normal equations.
pub(crate) const GRAM_KAPPA: f64 = 100.0;

/// `R` of the unit-norm columns from their Gram matrix (`SAᵀAS = RᵀR`, Cholesky) and
/// `c = Qᵀb = R⁻ᵀ S Aᵀ b`, `bᵀb` beside it — without forming `Q`: the residual evaluations of
/// variable projection need only the solution, and the standard errors only `R`.
///
/// **Accuracy.** The Gram entries are dot products with eight partial sums, each within
/// `γ_N ‖a_i‖‖a_j‖` of the exact one (`γ_N ≈ N u`, `u = 2⁻⁵³`); the Cholesky factor of the
/// perturbed matrix then gives a solution within about `κ₂² γ_N` (relative) of the exact
/// least-squares one, where a QR gives `κ₂ γ_N` (Higham, *Accuracy and Stability*, §20.4).
/// The normal equations are therefore accepted only where `κ_F = ‖R‖_F‖R⁻¹‖_F ≤`
/// [`GRAM_KAPPA`] (`κ₂ ≤ κ_F`): at most 4 more digits lost than by QR — for 5 000 samples a
/// worst-case relative error of `10⁴ · 5 000 · 1.1·10⁻¹⁶ ≈ 6·10⁻⁹`, far below any fitted
/// parameter's standard error. `None` otherwise (no columns, a zero column, a failed pivot, a
/// larger `κ_F`): then the caller takes the thin QR ([`thin_qr`]).
///
/// `known` holds products already formed (those of columns that do not change between the
/// calls of one fit): they are taken as they stand, bit for bit the products `dot` would form.
pub(crate) fn gram_triangular(
    cols: &[&[f64]],
    b: &[f64],
    known: &Known,
) -> Option<(Triangular, Vec<f64>, f64)> {
    let n = cols.len();
    if n == 0 {
        return None;
    }
    let mut g = vec![0.0; n * n];
    let mut scale = vec![0.0; n];
    for j in 0..n {
        for i in 0..=j {
            g[j * n + i] = known.pair(i, j).unwrap_or_else(|| dot(cols[i], cols[j]));
        }
        let d = g[j * n + j];
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        scale[j] = 1.0 / d.sqrt();
    }
    // Cholesky of S G S, column by column: r_ij = (g_ij s_i s_j − Σ_{k<i} r_ki r_kj) / r_ii.
    let mut r = vec![0.0; n * n];
    let mut min_diag = f64::INFINITY;
    for j in 0..n {
        for i in 0..j {
            let mut v = g[j * n + i] * scale[i] * scale[j];
            for k in 0..i {
                v -= r[i * n + k] * r[j * n + k];
            }
            r[j * n + i] = v / r[i * n + i];
        }
        let mut d = g[j * n + j] * scale[j] * scale[j];
        for k in 0..j {
            d -= r[j * n + k] * r[j * n + k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let rjj = d.sqrt();
        min_diag = min_diag.min(rjj);
        r[j * n + j] = rjj;
    }
    let tri = Triangular {
        r,
        scale,
        n,
        min_diag,
    };
    // ‖R⁻¹‖_F from the columns of R⁻¹ (back substitution on each unit vector).
    let mut inv2 = 0.0;
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        inv2 += tri.solve_r(&e).iter().map(|v| v * v).sum::<f64>();
    }
    let r2: f64 = tri.r.iter().map(|v| v * v).sum();
    let kappa = (r2 * inv2).sqrt();
    if kappa.is_nan() || kappa > GRAM_KAPPA {
        return None;
    }
    let satb: Vec<f64> = cols
        .iter()
        .zip(&tri.scale)
        .enumerate()
        .map(|(j, (c, s))| s * known.with_b(j).unwrap_or_else(|| dot(c, b)))
        .collect();
    let c = tri.solve_rt(&satb);
    Some((tri, c, known.btb.unwrap_or_else(|| dot(b, b))))
}

/// Products that [`gram_triangular`] may take as given: `a_iᵀa_j` of pairs of columns, `a_iᵀb`
/// and `bᵀb`, each where known (formed by [`dot`] on the same vectors; the default knows none).
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Known {
    /// Columns.
    n: usize,
    /// `a_iᵀa_j` at `j n + i` (`i ≤ j`).
    pairs: Vec<Option<f64>>,
    /// `a_iᵀb`.
    with_b: Vec<Option<f64>>,
    /// `bᵀb`.
    btb: Option<f64>,
}

impl Known {
    /// The products among the columns marked `fixed` (and with `b` where given) — those that
    /// stay the same from one call to the next.
    pub(crate) fn of(cols: &[&[f64]], fixed: &[bool], b: Option<&[f64]>) -> Self {
        let n = cols.len();
        let mut pairs = vec![None; n * n];
        for j in 0..n {
            for i in 0..=j {
                if fixed[i] && fixed[j] {
                    pairs[j * n + i] = Some(dot(cols[i], cols[j]));
                }
            }
        }
        let with_b = (0..n)
            .map(|j| b.filter(|_| fixed[j]).map(|b| dot(cols[j], b)))
            .collect();
        Known {
            n,
            pairs,
            with_b,
            btb: b.map(|b| dot(b, b)),
        }
    }

    /// The products of the columns `keep` (in order), a subset of these.
    fn subset(&self, keep: &[usize]) -> Self {
        let n = keep.len();
        let mut pairs = vec![None; n * n];
        for (j, &kj) in keep.iter().enumerate() {
            for (i, &ki) in keep.iter().enumerate().take(j + 1) {
                pairs[j * n + i] = self.pair(ki, kj);
            }
        }
        Known {
            n,
            pairs,
            with_b: keep.iter().map(|&k| self.with_b(k)).collect(),
            btb: self.btb,
        }
    }

    /// `a_iᵀa_j` (`i ≤ j`) if known.
    fn pair(&self, i: usize, j: usize) -> Option<f64> {
        if i < self.n && j < self.n {
            self.pairs[j * self.n + i]
        } else {
            None
        }
    }

    /// `a_jᵀb` if known.
    fn with_b(&self, j: usize) -> Option<f64> {
        self.with_b.get(j).copied().flatten()
    }
}

/// [`bounded_ls`] on columns already restricted to the scored rows, with the thin QR of the
/// columns that are free at the solution (the passive set, in column order) for the
/// projected Jacobian: `(solution, passive columns, their QR)`. The QR is `None` where the
/// columns are (nearly) dependent; the solution is then [`bounded_ls`]'s.
///
/// The solution comes from the normal equations where they are well conditioned
/// ([`gram_triangular`], with the products in `known`), else from the thin QR of all the
/// columns; only the passive columns' QR is formed for the Jacobian. Fast path: when the
/// unconstrained solution (back substitution in `R`) satisfies the bounds, it is the bounded
/// solution (the Kuhn–Tucker conditions hold with zero multipliers); otherwise Lawson–Hanson
/// on the small system.
pub(crate) fn bounded_ls_qr(
    cols: &[&[f64]],
    b: &[f64],
    nonneg: &[bool],
    known: &Known,
) -> (BoundedLs, Vec<usize>, Option<ThinQr>) {
    match gram_triangular(cols, b, known) {
        Some((tri, c, btb)) => {
            let (s, passive) = on_factor(&tri, &c, btb, nonneg);
            let q = passive_qr(cols, &passive);
            (s, passive, q)
        }
        None => by_thin_qr(cols, b, nonneg),
    }
}

/// [`bounded_ls_qr`] where only `R` is wanted (a residual evaluation, the standard errors of
/// a law without nonlinear parameters): by the normal equations where they are well
/// conditioned ([`gram_triangular`]), else by the thin QR.
///
/// `known`: the products already formed ([`Known`]).
pub(crate) fn bounded_ls_r(
    cols: &[&[f64]],
    b: &[f64],
    nonneg: &[bool],
    known: &Known,
) -> (BoundedLs, Vec<usize>, Option<Triangular>) {
    let Some((tri, c, btb)) = gram_triangular(cols, b, known) else {
        let (s, passive, qr) = by_thin_qr(cols, b, nonneg);
        return (s, passive, qr.map(|q| q.tri));
    };
    let (s, passive) = on_factor(&tri, &c, btb, nonneg);
    if passive.len() == cols.len() {
        return (s, passive, Some(tri));
    }
    let sub: Vec<&[f64]> = passive.iter().map(|&j| cols[j]).collect();
    let tri2 = gram_triangular(&sub, b, &known.subset(&passive))
        .map(|(t, _, _)| t)
        .or_else(|| passive_qr(cols, &passive).map(|q| q.tri));
    (s, passive, tri2)
}

/// The bounded solve from the thin QR of all the columns (where the normal equations are
/// refused): the rank-revealing path where they are nearly dependent, the QR itself when every
/// column is passive, else that of the passive ones.
fn by_thin_qr(
    cols: &[&[f64]],
    b: &[f64],
    nonneg: &[bool],
) -> (BoundedLs, Vec<usize>, Option<ThinQr>) {
    let qr = thin_qr(cols);
    if cols.is_empty() || qr.tri.min_diag <= DEPENDENT {
        return rank_revealing(cols, b, nonneg);
    }
    let c = qr.qt(b);
    let (s, passive) = on_factor(&qr.tri, &c, dot(b, b), nonneg);
    if passive.len() == cols.len() {
        return (s, passive, Some(qr));
    }
    let q = passive_qr(cols, &passive);
    (s, passive, q)
}

/// The thin QR of the columns `passive` of `cols`, `None` where they are nearly dependent.
fn passive_qr(cols: &[&[f64]], passive: &[usize]) -> Option<ThinQr> {
    let sub: Vec<&[f64]> = passive.iter().map(|&j| cols[j]).collect();
    let q = thin_qr(&sub);
    (q.tri.min_diag > DEPENDENT).then_some(q)
}

/// The rank-revealing path for (nearly) dependent columns: [`bounded_ls`], no factor.
fn rank_revealing<F>(
    cols: &[&[f64]],
    b: &[f64],
    nonneg: &[bool],
) -> (BoundedLs, Vec<usize>, Option<F>) {
    let n = cols.len();
    let s = bounded_ls(cols, b, 0..b.len(), nonneg);
    let passive = (0..n).filter(|&j| !s.at_bound[j]).collect();
    (s, passive, None)
}

/// The bounded solve on the reduced system `R x ≈ c` (`R` of the unit-norm columns, `c =
/// Qᵀb`, `bᵀb` for the part of `b` outside the columns' range): the unconstrained solution
/// where it is feasible, else Lawson–Hanson. Returns the solution and its passive columns.
fn on_factor(tri: &Triangular, c: &[f64], btb: f64, nonneg: &[bool]) -> (BoundedLs, Vec<usize>) {
    let n = tri.n;
    let outside = (btb - c.iter().map(|v| v * v).sum::<f64>()).max(0.0);
    let x = tri.solve_r(c);
    if x.iter().zip(nonneg).all(|(&v, &nn)| !nn || v > 0.0) {
        let p = x.iter().zip(&tri.scale).map(|(v, s)| v * s).collect();
        let s = BoundedLs {
            p,
            ssr: outside,
            at_bound: vec![false; n],
            converged: true,
        };
        return (s, (0..n).collect());
    }
    let rr = DMatrix::from_fn(n, n, |i, j| tri.r(i, j));
    let (x, converged) = nnls_small(&rr, c, nonneg);
    let fit = &rr * DVector::from_column_slice(&x);
    let res: f64 = (0..n).map(|i| (fit[i] - c[i]).powi(2)).sum();
    let at_bound: Vec<bool> = (0..n).map(|j| nonneg[j] && x[j] == 0.0).collect();
    let passive: Vec<usize> = (0..n).filter(|&j| !at_bound[j]).collect();
    let s = BoundedLs {
        p: x.iter().zip(&tri.scale).map(|(v, s)| v * s).collect(),
        ssr: res + outside,
        at_bound,
        converged,
    };
    (s, passive)
}

/// The most QR sweeps [`svd_bounded`] allows (the matrices here are at most a law's
/// parameter count square; a converging SVD of such needs a few dozen).
pub(crate) const SVD_MAX_ITERS: usize = 10_000;

/// The SVD of a small matrix, or `None` where an entry is not finite or the iteration has not
/// converged after [`SVD_MAX_ITERS`] sweeps. (nalgebra's `svd` iterates without a bound: on
/// a matrix it cannot reduce it never returns, which a fit must not do.)
pub(crate) fn svd_bounded(a: DMatrix<f64>, u: bool, v: bool) -> Option<SVD<f64, Dyn, Dyn>> {
    if a.iter().any(|x| !x.is_finite()) {
        return None;
    }
    a.try_svd(u, v, f64::EPSILON, SVD_MAX_ITERS)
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
    // No SVD (a non-finite entry): NaN, which the callers see as a failed evaluation.
    let sol = match svd_bounded(sub, true, true) {
        Some(svd) => svd
            .solve(&rhs, 1e-13 * svd.singular_values.max())
            .unwrap_or_else(|_| DVector::zeros(idx.len())),
        None => DVector::from_element(idx.len(), f64::NAN),
    };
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

    /// The bounded SVD returns (nalgebra's unbounded one never does on a NaN matrix): `None`
    /// for a non-finite entry, the singular values of a finite one.
    #[test]
    fn the_bounded_svd_refuses_non_finite_matrices() {
        let mut a = DMatrix::from_row_slice(2, 2, &[3.0, 0.0, 0.0, -4.0]);
        let sv = svd_bounded(a.clone(), false, false)
            .unwrap()
            .singular_values;
        assert_eq!((sv.max(), sv.min()), (4.0, 3.0));
        a[(0, 1)] = f64::NAN;
        assert!(svd_bounded(a.clone(), true, true).is_none());
        a[(0, 1)] = f64::NEG_INFINITY;
        assert!(svd_bounded(a, false, true).is_none());
        // A least-squares solve on such a factor is NaN (a failed evaluation), not a hang.
        let r = DMatrix::from_row_slice(2, 2, &[f64::NAN, 0.0, 0.0, 1.0]);
        assert!(
            ls_on(&r, &[1.0, 1.0], &[true, true])
                .iter()
                .all(|v| v.is_nan())
        );
    }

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

    /// Columns of a rig-like record: `sgn v`, `v` and ones along a noisy sinusoid.
    fn rig_columns(n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let v: Vec<f64> = (0..n)
            .map(|i| (i as f64 * 0.013).sin() + 0.01 * ((i * 7919 % 101) as f64 - 50.0) / 50.0)
            .collect();
        let s: Vec<f64> = v
            .iter()
            .map(|&x| if x >= 0.0 { 1.0 } else { -1.0 })
            .collect();
        let one = vec![1.0; n];
        let b: Vec<f64> = (0..n)
            .map(|i| 300.0 * s[i] + 7.5 * v[i] - 0.2 + ((i * 104729 % 97) as f64 - 48.0) * 0.5)
            .collect();
        (s, v, one, b)
    }

    /// The normal equations' `R` and solution agree with the thin QR's within the bound of
    /// [`gram_triangular`]: `κ² γ_N` with `γ_N = N u`.
    #[test]
    fn gram_factor_agrees_with_the_thin_qr_within_its_bound() {
        let n = 4900;
        let (s, v, one, b) = rig_columns(n);
        let cols: [&[f64]; 3] = [&s, &v, &one];
        let (tri, c, btb) =
            gram_triangular(&cols, &b, &Known::default()).expect("well conditioned");
        let qr = thin_qr(&cols);
        let kappa = {
            let r = DMatrix::from_fn(3, 3, |i, j| qr.tri.r(i, j));
            let sv = r.svd(false, false).singular_values;
            sv.max() / sv.min()
        };
        let bound = kappa * kappa * n as f64 * f64::EPSILON / 2.0;
        for (x, y) in tri.r.iter().zip(&qr.tri.r) {
            assert!((x - y).abs() <= bound, "R: {x} vs {y} (bound {bound:e})");
        }
        let (g, _, _) = bounded_ls_r(&cols, &b, &[true, true, false], &Known::default());
        // The products known beforehand give the same solve, bit for bit.
        let known = Known::of(&cols, &[true, false, true], Some(&b));
        assert_eq!(
            bounded_ls_r(&cols, &b, &[true, true, false], &known),
            (g.clone(), vec![0, 1, 2], Some(tri.clone()))
        );
        let (h, _, _) = bounded_ls_qr(&cols, &b, &[true, true, false], &Known::default());
        for (x, y) in g.p.iter().zip(&h.p) {
            assert!((x - y).abs() <= bound * y.abs().max(1.0), "p: {x} vs {y}");
        }
        assert!((btb - dot(&b, &b)).abs() <= f64::EPSILON * btb);
        assert_eq!(c.len(), 3);
    }

    /// Nearly dependent columns (κ far above [`GRAM_KAPPA`]) are left to the thin QR, and the
    /// solve that falls back gives the thin QR's answer bit for bit.
    #[test]
    fn ill_conditioned_columns_fall_back_to_the_thin_qr() {
        let n = 500;
        let (s, v, _, b) = rig_columns(n);
        let w: Vec<f64> = v.iter().zip(&s).map(|(x, y)| x + 1e-4 * y).collect();
        let cols: [&[f64]; 3] = [&s, &v, &w];
        assert!(gram_triangular(&cols, &b, &Known::default()).is_none());
        let (g, pg, tg) = bounded_ls_r(&cols, &b, &[false; 3], &Known::default());
        let (h, ph, th) = bounded_ls_qr(&cols, &b, &[false; 3], &Known::default());
        assert_eq!((g, pg), (h, ph));
        assert_eq!(tg, th.map(|q| q.tri));
        // A zero column has no unit-norm scaling: also the QR's case.
        let z = vec![0.0; n];
        assert!(gram_triangular(&[&s, &z], &b, &Known::default()).is_none());
    }
}
