//! The reference-free error estimate against the true error.

use oham_ansatz::Eq40;
use oham_model::{Case, Params};
use oham_optim::*;
use oham_reference::{Dop853, Problem};
use std::sync::Arc;

/// On smooth motion (no stick) the linearised propagation of the defect is the first-order
/// error itself, so the estimate's maximum must agree with the true one to first order; the
/// issue asks for a factor 3, which is what is checked (measured ratios are near 1, see
/// `docs/convergence.md`). Paper's case and its mirror image (negative A), [0, 5].
#[test]
fn the_estimate_tracks_the_true_error_on_smooth_motion() {
    for a in [5.0, -5.0] {
        let p = Params::new(0.1, 20.0, 1.0, 0.1, 0.1).unwrap();
        let case = Case::new(p, a, 0.1).unwrap();
        let t1 = 5.0;
        let sol = refine(
            &case,
            0.0,
            t1,
            Arc::new(Eq40::new(20.0).unwrap()),
            &RefineSettings::default(),
        )
        .unwrap();
        let r = Dop853::new(1e-12, 1e-12)
            .unwrap()
            .solve(&Problem::new(case, 0.0, t1).unwrap())
            .unwrap();
        let est = defect_error_estimate(&sol, &p, 1000).unwrap();
        assert_eq!(est.t.len(), est.e.len());
        assert_eq!(*est.t.last().unwrap(), t1);
        let truth = est
            .t
            .iter()
            .map(|&t| (r.state_at(t).unwrap().x - sol.eval(t).unwrap().x).abs())
            .fold(0.0, f64::max);
        let ratio = est.max_abs() / truth;
        assert!(
            (1.0 / 3.0..=3.0).contains(&ratio),
            "A = {a}: estimate {:.3e}, true {truth:.3e}",
            est.max_abs()
        );
    }
}

#[test]
fn a_zero_step_count_is_an_error() {
    let case = Case::new(Params::new(0.1, 20.0, 1.0, 0.1, 0.1).unwrap(), 5.0, 0.1).unwrap();
    let sol = refine(
        &case,
        0.0,
        0.5,
        Arc::new(Eq40::new(20.0).unwrap()),
        &RefineSettings::default(),
    )
    .unwrap();
    assert!(matches!(
        defect_error_estimate(&sol, case.params(), 0),
        Err(OptimError::InvalidSetting {
            field: "steps_per_unit",
            ..
        })
    ));
}
