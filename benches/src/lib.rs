//! Shared set-up for the criterion benchmarks in `benches/benches/`.
//!
//! - [`paper_step1`]: the least-squares problem of the paper's first step `[0, 3.5]` (eq. (40),
//!   ω free, the optimiser's default quadrature), and [`paper_step1_params`], a start: the
//!   paper's printed C1..C7, λ, ω.
//! - [`ArgminBaseline`]: the same residual vector wrapped as an argmin `Operator` + `Jacobian`
//!   on nalgebra `DVector`/`DMatrix`, so argmin's built-in `GaussNewton` can be run on exactly
//!   the problem the project's Levenberg–Marquardt solver solves (same internal coordinates
//!   `u = (C1..C7, ln λ, ln ω)`, same analytic Jacobian).
//!
//! Quick profile: every group uses `sample_size(10)` and a short measurement time.
#![warn(missing_docs)]

use argmin::core::{Error, Jacobian, Operator};
use nalgebra::{DMatrix, DVector};
use oham_ansatz::{Ansatz, Eq40};
use oham_model::Case;
use oham_optim::to_internal;
use oham_optim::{FitSettings, SegmentProblem, SegmentSetup};

pub use oham_ansatz as ansatz;

/// The paper's printed step-1 parameters `[C1..C7, λ, ω]` (§4, above eq. (41)), from the
/// project's one copy of them (`oham_study::published`).
pub fn paper_step1_params() -> [f64; 9] {
    let printed = oham_study::published::Published::paper()
        .ok()
        .and_then(|p| p.printed_step1(true));
    match printed.as_deref().map(<[f64; 9]>::try_from) {
        Some(Ok(p)) => p,
        _ => unreachable!("the embedded published data lists C1..C7, λ, ω (a test holds it)"),
    }
}

/// The ansatz of the first step and its segment setup on `[0, 3.5]`
/// ([`oham_study::paper::step1_setup`] with the optimiser's default quadrature).
pub fn paper_step1() -> (Eq40, SegmentSetup) {
    let published = oham_study::published::Published::paper();
    match published.and_then(|p| {
        oham_study::paper::step1_setup(&Case::PAPER, &p, FitSettings::default().quadrature)
    }) {
        Ok(s) => s,
        Err(e) => unreachable!("the paper's step 1 is a valid problem: {e}"),
    }
}

/// The internal coordinates of [`paper_step1_params`] for `ansatz`.
pub fn internal_start(ansatz: &dyn Ansatz) -> Vec<f64> {
    let kinds: Vec<_> = (0..ansatz.n_params())
        .map(|i| ansatz.param_kind(i))
        .collect();
    to_internal(&kinds, &paper_step1_params())
}

/// A [`SegmentProblem`]'s residual vector as an argmin problem on nalgebra types.
pub struct ArgminBaseline<'p, 'a> {
    /// The wrapped problem.
    pub inner: &'p SegmentProblem<'a>,
}

impl Operator for ArgminBaseline<'_, '_> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;

    fn apply(&self, u: &Self::Param) -> Result<Self::Output, Error> {
        let mut r = DVector::zeros(self.inner.n_residuals());
        if self.inner.residuals(u.as_slice(), r.as_mut_slice()) {
            Ok(r)
        } else {
            Err(Error::msg("the ansatz refused the parameters"))
        }
    }
}

impl Jacobian for ArgminBaseline<'_, '_> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;

    fn jacobian(&self, u: &Self::Param) -> Result<Self::Jacobian, Error> {
        let (m, n) = (self.inner.n_residuals(), self.inner.n_params());
        let mut jac = vec![0.0; m * n];
        if self.inner.jacobian(u.as_slice(), &mut jac) {
            // Column-major m × n, as the optimiser writes it.
            Ok(DMatrix::from_column_slice(m, n, &jac))
        } else {
            Err(Error::msg("the ansatz refused the parameters"))
        }
    }
}
