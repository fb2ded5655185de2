//! Composite Gauss–Legendre quadrature for `J = ∫ R² dt`.

use crate::error::OptimError;
use std::f64::consts::PI;

/// Largest number of Gauss–Legendre nodes per panel supported.
pub const MAX_NODES: usize = 128;

/// Largest number of panels supported (bounds the node count, and so the memory, of a rule).
pub const MAX_PANELS: usize = 1 << 16;

/// Composite Gauss–Legendre rule: `[a, b]` is cut into `panels` equal panels, each integrated
/// by the `nodes`-point Gauss–Legendre rule (exact for polynomials of degree `2·nodes − 1` on
/// each panel).
///
/// Defaults ([`Quadrature::default`]): **16 panels × 8 nodes** = 128 nodes per segment. For
/// the paper's case (oscillation frequency up to ≈ 4.5, third harmonic ≈ 13 rad per unit time,
/// segments of length ≤ 3.5) the rule integrates the smooth part of `R²` to far below the
/// optimiser's tolerances. With the exact `sgn`, `R` jumps by `2β` where `x̄'` changes sign;
/// the rule is then first-order accurate in the panel holding the jump — which is why the
/// refined driver puts breakpoints at velocity reversals.
#[derive(Debug, Clone, PartialEq)]
pub struct Quadrature {
    panels: usize,
    nodes: usize,
    /// Reference nodes on `[-1, 1]`.
    x: Vec<f64>,
    /// Reference weights on `[-1, 1]`.
    w: Vec<f64>,
}

impl Default for Quadrature {
    fn default() -> Self {
        // 16 × 8 is within range; construction cannot fail.
        Self::new(16, 8).unwrap_or_else(|_| unreachable!("16 x 8 is a valid rule"))
    }
}

impl Quadrature {
    /// `panels` panels of `nodes` Gauss–Legendre nodes each.
    ///
    /// # Errors
    /// [`OptimError::ZeroCount`] naming `panels` or `nodes` if either is zero;
    /// [`OptimError::TooLarge`] for more than [`MAX_NODES`] nodes or [`MAX_PANELS`] panels.
    pub fn new(panels: usize, nodes: usize) -> Result<Self, OptimError> {
        if panels == 0 {
            return Err(OptimError::ZeroCount { field: "panels" });
        }
        if nodes == 0 {
            return Err(OptimError::ZeroCount { field: "nodes" });
        }
        if panels > MAX_PANELS {
            return Err(OptimError::TooLarge {
                field: "panels",
                value: panels,
                max: MAX_PANELS,
            });
        }
        if nodes > MAX_NODES {
            return Err(OptimError::TooLarge {
                field: "nodes",
                value: nodes,
                max: MAX_NODES,
            });
        }
        let (x, w) = gauss_legendre(nodes);
        Ok(Self {
            panels,
            nodes,
            x,
            w,
        })
    }

    /// Number of panels.
    pub fn panels(&self) -> usize {
        self.panels
    }

    /// Nodes per panel.
    pub fn nodes(&self) -> usize {
        self.nodes
    }

    /// Total number of nodes, `panels × nodes`.
    pub fn len(&self) -> usize {
        self.panels * self.nodes
    }

    /// Always `false`: a rule has at least one node.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Nodes and weights of the composite rule on `[a, b]`, node order increasing in `t`.
    pub fn nodes_on(&self, a: f64, b: f64) -> Vec<(f64, f64)> {
        let h = (b - a) / self.panels as f64;
        let mut out = Vec::with_capacity(self.len());
        for k in 0..self.panels {
            let lo = a + h * k as f64;
            let mid = lo + 0.5 * h;
            for (xi, wi) in self.x.iter().zip(&self.w) {
                out.push((mid + 0.5 * h * xi, 0.5 * h * wi));
            }
        }
        out
    }

    /// `∫_a^b f` by the composite rule.
    pub fn integrate(&self, a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
        self.nodes_on(a, b).into_iter().map(|(t, w)| w * f(t)).sum()
    }
}

/// Nodes and weights of the `n`-point Gauss–Legendre rule on `[-1, 1]`, increasing order.
///
/// Newton's iteration on `P_n` from the Chebyshev-like guesses `cos(π(i − 1/4)/(n + 1/2))`,
/// weights `2 / ((1 − x²) P_n'(x)²)`. Symmetrised so that `x_{n−1−i} = −x_i` exactly.
fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    let m = n.div_ceil(2);
    for i in 0..m {
        let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (p, d) = legendre(n, z);
            dp = d;
            let dz = p / d;
            z -= dz;
            if dz.abs() <= 1e-16 {
                break;
            }
        }
        let (_, d) = legendre(n, z);
        if d.is_finite() {
            dp = d;
        }
        let wi = 2.0 / ((1.0 - z * z) * dp * dp);
        // z decreases with i: put it at the top end.
        x[n - 1 - i] = z;
        x[i] = -z;
        w[n - 1 - i] = wi;
        w[i] = wi;
    }
    if n % 2 == 1 {
        x[n / 2] = 0.0;
    }
    (x, w)
}

/// `(P_n(z), P_n'(z))` by the three-term recurrence.
fn legendre(n: usize, z: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, z);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let k = k as f64;
        let p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
    }
    let d = n as f64 * (z * p1 - p0) / (z * z - 1.0);
    (p1, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_for_polynomials_up_to_degree_2n_minus_1() {
        for n in 1..=20 {
            let q = Quadrature::new(1, n).unwrap();
            for deg in 0..(2 * n) {
                let got = q.integrate(-1.0, 1.0, |t| t.powi(deg as i32));
                let want = if deg % 2 == 1 {
                    0.0
                } else {
                    2.0 / (deg as f64 + 1.0)
                };
                assert!(
                    (got - want).abs() < 1e-13,
                    "n={n} deg={deg}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn composite_rule_integrates_oscillations() {
        let q = Quadrature::default();
        let got = q.integrate(0.0, 3.5, |t| (13.0 * t).cos().powi(2) * (-0.4 * t).exp());
        // ∫ cos²(at) e^{-bt} = (1/2)∫e^{-bt} + (1/2)∫cos(2at) e^{-bt}
        let (a, b, t) = (13.0_f64, 0.4_f64, 3.5_f64);
        let i1 = (1.0 - (-b * t).exp()) / b;
        let w = 2.0 * a;
        let i2 = (b - (-b * t).exp() * (b * (w * t).cos() - w * (w * t).sin())) / (b * b + w * w);
        let want = 0.5 * i1 + 0.5 * i2;
        assert!((got - want).abs() < 1e-11, "{got} vs {want}");
    }

    #[test]
    fn zero_panels_or_nodes_are_errors() {
        assert_eq!(
            Quadrature::new(0, 4),
            Err(OptimError::ZeroCount { field: "panels" })
        );
        assert_eq!(
            Quadrature::new(4, 0),
            Err(OptimError::ZeroCount { field: "nodes" })
        );
        assert!(matches!(
            Quadrature::new(1, MAX_NODES + 1),
            Err(OptimError::TooLarge { field: "nodes", .. })
        ));
        assert_eq!(
            Quadrature::new(MAX_PANELS + 1, 4),
            Err(OptimError::TooLarge {
                field: "panels",
                value: MAX_PANELS + 1,
                max: MAX_PANELS
            })
        );
    }
}
