//! NIST StRD nonlinear regression problems with certified values
//! (<https://www.itl.nist.gov/div898/strd/nls/nls_main.shtml>), for the solver tests
//! (`oham-optim/tests/nist.rs`) and the performance report's solver table (`benches`' `perf`):
//! Misra1a (lower difficulty, 2 parameters) and Thurber (higher difficulty, 7 parameters, a
//! rational model), with NIST's two starting points each. NIST certifies 11 significant digits.

use argmin::core::{Error, Jacobian, Operator};
use nalgebra::{DMatrix, DVector};

/// A model `y ≈ f(x; b)` on data, as residuals `f(x_i; b) − y_i`, with its analytic gradient.
#[derive(Clone, Copy)]
pub struct Regression<'d> {
    /// The predictor.
    pub x: &'d [f64],
    /// The response.
    pub y: &'d [f64],
    /// `f(x; b)`.
    pub f: fn(f64, &[f64]) -> f64,
    /// `∂f/∂b` into the slice.
    pub df: fn(f64, &[f64], &mut [f64]),
}

impl Operator for Regression<'_> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, b: &DVector<f64>) -> Result<DVector<f64>, Error> {
        Ok(DVector::from_iterator(
            self.x.len(),
            self.x
                .iter()
                .zip(self.y)
                .map(|(&x, &y)| (self.f)(x, b.as_slice()) - y),
        ))
    }
}

impl Jacobian for Regression<'_> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, b: &DVector<f64>) -> Result<DMatrix<f64>, Error> {
        let n = b.len();
        let mut jac = DMatrix::zeros(self.x.len(), n);
        let mut row = vec![0.0; n];
        for (i, &x) in self.x.iter().enumerate() {
            (self.df)(x, b.as_slice(), &mut row);
            for (k, v) in row.iter().enumerate() {
                jac[(i, k)] = *v;
            }
        }
        Ok(jac)
    }
}

/// A certified problem: its data, model, NIST's starts, the certified parameters and sum of
/// squares.
#[derive(Clone, Copy)]
pub struct Certified {
    /// NIST's name.
    pub name: &'static str,
    /// The residuals.
    pub problem: Regression<'static>,
    /// NIST's starting points.
    pub starts: &'static [&'static [f64]],
    /// The certified parameters.
    pub certified: &'static [f64],
    /// The certified residual sum of squares.
    pub sse: f64,
}

/// Misra1a: `y = b1 (1 − e^{−b2 x})`.
pub const MISRA1A: Certified = Certified {
    name: "Misra1a",
    problem: Regression {
        x: &MISRA1A_X,
        y: &MISRA1A_Y,
        f: misra1a,
        df: misra1a_grad,
    },
    starts: &[&MISRA1A_STARTS[0], &MISRA1A_STARTS[1]],
    certified: &MISRA1A_B,
    sse: MISRA1A_SSE,
};

/// Thurber: a cubic over a cubic.
pub const THURBER: Certified = Certified {
    name: "Thurber",
    problem: Regression {
        x: &THURBER_X,
        y: &THURBER_Y,
        f: thurber,
        df: thurber_grad,
    },
    starts: &[&THURBER_STARTS[0], &THURBER_STARTS[1]],
    certified: &THURBER_B,
    sse: THURBER_SSE,
};

/// Both problems.
pub const ALL: [Certified; 2] = [MISRA1A, THURBER];

/// Misra1a's predictor.
pub const MISRA1A_X: [f64; 14] = [
    77.6, 114.9, 141.1, 190.8, 239.9, 289.0, 332.8, 378.4, 434.8, 477.3, 536.8, 593.1, 689.1, 760.0,
];
/// Misra1a's response.
pub const MISRA1A_Y: [f64; 14] = [
    10.07, 14.73, 17.94, 23.93, 29.61, 35.18, 40.02, 44.82, 50.76, 55.05, 61.01, 66.40, 75.47,
    81.78,
];
/// Misra1a's certified parameters.
pub const MISRA1A_B: [f64; 2] = [2.3894212918e+02, 5.5015643181e-04];
/// Misra1a's certified residual sum of squares.
pub const MISRA1A_SSE: f64 = 1.2455138894e-01;
/// NIST's two starts for Misra1a.
pub const MISRA1A_STARTS: [[f64; 2]; 2] = [[500.0, 1e-4], [250.0, 5e-4]];

/// Misra1a's model.
pub fn misra1a(x: f64, b: &[f64]) -> f64 {
    b[0] * (1.0 - (-b[1] * x).exp())
}

/// Its gradient in `b`.
pub fn misra1a_grad(x: f64, b: &[f64], g: &mut [f64]) {
    let e = (-b[1] * x).exp();
    g[0] = 1.0 - e;
    g[1] = b[0] * x * e;
}

/// Thurber's predictor.
pub const THURBER_X: [f64; 37] = [
    -3.067, -2.981, -2.921, -2.912, -2.840, -2.797, -2.702, -2.699, -2.633, -2.481, -2.363, -2.322,
    -1.501, -1.460, -1.274, -1.212, -1.100, -1.046, -0.915, -0.714, -0.566, -0.545, -0.400, -0.309,
    -0.109, -0.103, 0.010, 0.119, 0.377, 0.790, 0.963, 1.006, 1.115, 1.572, 1.841, 2.047, 2.200,
];
/// Thurber's response.
pub const THURBER_Y: [f64; 37] = [
    80.574, 84.248, 87.264, 87.195, 89.076, 89.608, 89.868, 90.101, 92.405, 95.854, 100.696,
    101.060, 401.672, 390.724, 567.534, 635.316, 733.054, 759.087, 894.206, 990.785, 1090.109,
    1080.914, 1122.643, 1178.351, 1260.531, 1273.514, 1288.339, 1327.543, 1353.863, 1414.509,
    1425.208, 1421.384, 1442.962, 1464.350, 1468.705, 1447.894, 1457.628,
];
/// Thurber's certified parameters.
pub const THURBER_B: [f64; 7] = [
    1.2881396800e+03,
    1.4910792535e+03,
    5.8323836877e+02,
    7.5416644291e+01,
    9.6629502864e-01,
    3.9797285797e-01,
    4.9727297349e-02,
];
/// Thurber's certified residual sum of squares.
pub const THURBER_SSE: f64 = 5.6427082397e+03;
/// NIST's two starts for Thurber.
pub const THURBER_STARTS: [[f64; 7]; 2] = [
    [1000.0, 1000.0, 400.0, 40.0, 0.7, 0.3, 0.03],
    [1300.0, 1500.0, 500.0, 75.0, 1.0, 0.4, 0.05],
];

/// Thurber's model.
pub fn thurber(x: f64, b: &[f64]) -> f64 {
    let num = b[0] + x * (b[1] + x * (b[2] + x * b[3]));
    let den = 1.0 + x * (b[4] + x * (b[5] + x * b[6]));
    num / den
}

/// Its gradient in `b`.
pub fn thurber_grad(x: f64, b: &[f64], g: &mut [f64]) {
    let num = b[0] + x * (b[1] + x * (b[2] + x * b[3]));
    let den = 1.0 + x * (b[4] + x * (b[5] + x * b[6]));
    let mut p = 1.0;
    for gk in g.iter_mut().take(4) {
        *gk = p / den;
        p *= x;
    }
    let q = -num / (den * den);
    g[4] = q * x;
    g[5] = q * x * x;
    g[6] = q * x * x * x;
}
