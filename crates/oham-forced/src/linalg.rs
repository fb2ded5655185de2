//! Small dense linear algebra: Gaussian elimination and the eigenvalues of a 3×3 matrix.

/// Solve `A x = b` by Gaussian elimination with partial pivoting; `None` if a pivot is zero
/// or not finite.
pub(crate) fn solve<const N: usize>(a: [[f64; N]; N], b: [f64; N]) -> Option<[f64; N]> {
    // One right-hand side of [`solve_columns`]: the same operations in the same order.
    solve_columns(a, b.map(|v| [v])).map(|x| x.map(|[v]| v))
}

/// Solve `A X = B` for `R` right-hand sides at once by Gaussian elimination with partial
/// pivoting; `None` if a pivot is zero or an entry of the result is not finite.
pub(crate) fn solve_columns<const N: usize, const R: usize>(
    mut a: [[f64; N]; N],
    mut b: [[f64; R]; N],
) -> Option<[[f64; R]; N]> {
    for col in 0..N {
        let piv = (col..N).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col] == 0.0 || !a[piv][col].is_finite() {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        let (pivot_row, pivot_rhs) = (a[col], b[col]);
        for r in col + 1..N {
            let m = a[r][col] / pivot_row[col];
            for (ark, ack) in a[r].iter_mut().zip(pivot_row).skip(col) {
                *ark -= m * ack;
            }
            for (brk, bck) in b[r].iter_mut().zip(pivot_rhs) {
                *brk -= m * bck;
            }
        }
    }
    let mut x = [[0.0; R]; N];
    for r in (0..N).rev() {
        for q in 0..R {
            let s: f64 = (r + 1..N).map(|k| a[r][k] * x[k][q]).sum();
            x[r][q] = (b[r][q] - s) / a[r][r];
        }
    }
    x.iter().flatten().all(|v| v.is_finite()).then_some(x)
}

/// The eigenvalues `(re, im)` of a real 3×3 matrix, by modulus descending: the characteristic
/// polynomial `λ³ + aλ² + bλ + c` (`a = −tr M`, `b` the sum of the principal 2×2 minors,
/// `c = −det M`), its real root by bisection inside Cauchy's bound `1 + max(|a|, |b|, |c|)`
/// (to machine precision), the other two from the deflated quadratic.
pub(crate) fn eig3(m: &[[f64; 3]; 3]) -> [(f64, f64); 3] {
    let tr = m[0][0] + m[1][1] + m[2][2];
    let minors = m[0][0] * m[1][1] - m[0][1] * m[1][0] + m[0][0] * m[2][2] - m[0][2] * m[2][0]
        + m[1][1] * m[2][2]
        - m[1][2] * m[2][1];
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    let (a, b, c) = (-tr, minors, -det);
    let p = |l: f64| ((l + a) * l + b) * l + c;
    let bound = 1.0 + a.abs().max(b.abs()).max(c.abs());
    let (mut lo, mut hi) = (-bound, bound);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if p(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let r = 0.5 * (lo + hi);
    // λ² + (a + r) λ + (b + r (a + r)) = 0.
    let (qb, qc) = (a + r, b + r * (a + r));
    let disc = qb * qb - 4.0 * qc;
    let mut out = if disc >= 0.0 {
        let s = disc.sqrt();
        let q = -0.5 * (qb + s.copysign(qb));
        let (l1, l2) = if q != 0.0 { (q, qc / q) } else { (0.0, 0.0) };
        [(r, 0.0), (l1, 0.0), (l2, 0.0)]
    } else {
        let im = 0.5 * (-disc).sqrt();
        [(r, 0.0), (-0.5 * qb, im), (-0.5 * qb, -im)]
    };
    out.sort_by(|x, y| y.0.hypot(y.1).total_cmp(&x.0.hypot(x.1)));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_known_matrices() {
        // Block diagonal: a rotation-scaling (0.5 ± 0.5i) and a real 0.2.
        let m = [[0.5, -0.5, 0.0], [0.5, 0.5, 0.0], [0.0, 0.0, 0.2]];
        let e = eig3(&m);
        assert!((e[0].0 - 0.5).abs() < 1e-14 && (e[0].1.abs() - 0.5).abs() < 1e-14);
        assert!((e[2].0 - 0.2).abs() < 1e-14 && e[2].1 == 0.0);
        let t = [[2.0, 1.0, 0.0], [0.0, -3.0, 1.0], [0.0, 0.0, 0.5]];
        let e = eig3(&t);
        for (got, want) in e.iter().zip([-3.0, 2.0, 0.5]) {
            assert!((got.0 - want).abs() < 1e-12 && got.1 == 0.0, "{e:?}");
        }
        let x = solve([[2.0, 1.0], [1.0, 3.0]], [3.0, 5.0]).unwrap();
        assert!((x[0] - 0.8).abs() < 1e-15 && (x[1] - 1.4).abs() < 1e-15);
        assert!(solve([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0]).is_none());
        let x = solve_columns([[2.0, 1.0], [1.0, 3.0]], [[3.0, 1.0], [5.0, 0.0]]).unwrap();
        assert!((x[0][0] - 0.8).abs() < 1e-15 && (x[1][0] - 1.4).abs() < 1e-15);
        assert!((x[0][1] - 0.6).abs() < 1e-15 && (x[1][1] + 0.2).abs() < 1e-15);
        assert!(solve_columns([[1.0, 2.0], [2.0, 4.0]], [[1.0], [1.0]]).is_none());
    }
}
