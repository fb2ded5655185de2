//! Eq. (4) across currents: five synthetic files recover `zero`, `saturated`, `rate`.

use oham_identify::field::{FieldPoint, fit_field};
use oham_identify::fit::{FitSettings, fit_law};
use oham_identify::laws::{LawKind, LawSpec};
use oham_identify::synth::{Gaussian, drive, record};
use oham_model::field_dependent;

#[test]
fn field_dependence_recovers_zero_saturated_rate_from_five_currents() {
    let spec = LawSpec::new(LawKind::Bingham);
    let (rate, fc0, fci, c00, c0i) = (1.3, 40.0, 700.0, 900.0, 5000.0);
    let mut fc_pts = Vec::new();
    let mut c0_pts = Vec::new();
    for (i, &current) in [0.0, 0.3, 0.7, 1.2, 2.0].iter().enumerate() {
        let fc = field_dependent(current, rate, fc0, fci);
        let c0 = field_dependent(current, rate, c00, c0i);
        let mut m = record(
            &spec,
            &[],
            &[fc, c0, 10.0],
            drive(0.010, 1.0, 4.0, 200, 0.3),
            1.0,
            1.0,
        )
        .unwrap();
        let mut g = Gaussian::new(40 + i as u64);
        for f in &mut m.f {
            *f += 5.0 * g.draw();
        }
        let fit = fit_law(&m, &spec, &FitSettings::default()).unwrap();
        let get = |n: &str| fit.estimates.iter().find(|e| e.name == n).unwrap().clone();
        let (a, b) = (get("fc"), get("c0"));
        fc_pts.push(FieldPoint {
            b: current,
            value: a.value,
            std_error: a.std_error.unwrap(),
            robust: false,
        });
        c0_pts.push(FieldPoint {
            b: current,
            value: b.value,
            std_error: b.std_error.unwrap(),
            robust: false,
        });
    }
    for (pts, zero, sat, name) in [(&fc_pts, fc0, fci, "fc"), (&c0_pts, c00, c0i, "c0")] {
        let f = fit_field("bingham", name, "current", "N", pts).unwrap();
        assert!(f.converged);
        for (v, se, t, what) in [
            (f.zero, f.zero_std_error, zero, "zero"),
            (f.saturated, f.saturated_std_error, sat, "saturated"),
            (f.rate, f.rate_std_error, rate, "rate"),
        ] {
            let se = se.unwrap();
            assert!(
                (v - t).abs() <= 3.0 * se,
                "{name}.{what} = {v} ± {se}, truth {t}"
            );
            assert!(
                se < 0.1 * t.abs(),
                "{name}.{what}: s.e. {se} is not informative"
            );
        }
    }
}

#[test]
fn field_dependence_needs_four_currents() {
    let pts: Vec<FieldPoint> = [0.0, 1.0, 2.0, 2.0]
        .iter()
        .map(|&b| FieldPoint {
            b,
            value: field_dependent(b, 1.0, 1.0, 2.0),
            std_error: 0.1,
            robust: false,
        })
        .collect();
    assert!(matches!(
        fit_field("bingham", "fc", "current", "N", &pts),
        Err(oham_identify::IdentifyError::TooFewCurrents {
            distinct: 3,
            needed: 4,
            ..
        })
    ));
}

/// Through `identify_arrays` the eq. (4) fit weighs each file by its robust error (where the
/// force noise is coloured the plain ones are 2-3 times too small): five records at five
/// currents with AR(1) force noise (ρ = 0.8) recover `zero`, `saturated` and `rate` of `fc`
/// within 3 of the standard errors so weighted, and each point carries its file's robust
/// error.
#[test]
fn field_fits_weigh_the_files_by_their_robust_errors() {
    use oham_identify::arrays::Arrays;
    use oham_identify::config::FieldSpec;
    use oham_identify::run::{IdentifyOptions, identify_arrays};
    let spec = LawSpec::new(LawKind::Bingham);
    let (rate, fc0, fci) = (1.3, 40.0, 700.0);
    let currents = [0.0, 0.3, 0.7, 1.2, 2.0];
    let arrays: Vec<Arrays> = currents
        .iter()
        .enumerate()
        .map(|(i, &current)| {
            let fc = field_dependent(current, rate, fc0, fci);
            let m = record(
                &spec,
                &[],
                &[fc, 2000.0, 10.0],
                drive(0.010, 1.0, 6.0, 200, 0.3),
                1.0,
                1.0,
            )
            .unwrap();
            let mut g = Gaussian::new(70 + i as u64);
            let mut e = 0.0;
            let f: Vec<f64> =
                m.f.iter()
                    .map(|f| {
                        e = 0.8 * e + 0.6 * 5.0 * g.draw();
                        f + e
                    })
                    .collect();
            let mut a = Arrays::new(&format!("I{current}"), m.t, m.x, Some(m.v), f);
            a.skip = oham_identify::data::Skip::cycles(1.0).unwrap();
            a.conditions.insert("current".into(), current);
            a.conditions.insert("frequency".into(), 1.0);
            a
        })
        .collect();
    let field = FieldSpec::new(spec, vec!["fc".into()]).unwrap();
    let out = identify_arrays(&arrays, &[spec], Some(&field), &IdentifyOptions::default()).unwrap();
    let f = &out.report.field[0];
    assert_eq!(f.errors, "robust");
    for (p, fits) in f.points.iter().zip(&out.fits) {
        let e = fits[0].estimates.iter().find(|e| e.name == "fc").unwrap();
        assert!(p.robust);
        assert_eq!(p.std_error, e.robust_std_error.unwrap());
        assert!(p.std_error > e.std_error.unwrap());
    }
    for (v, se, t, what) in [
        (f.zero, f.zero_std_error, fc0, "zero"),
        (f.saturated, f.saturated_std_error, fci, "saturated"),
        (f.rate, f.rate_std_error, rate, "rate"),
    ] {
        let se = se.unwrap();
        assert!(
            (v - t).abs() <= 3.0 * se,
            "fc.{what} = {v} ± {se}, truth {t}"
        );
    }
}
