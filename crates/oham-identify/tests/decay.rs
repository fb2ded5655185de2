//! The free-decay entry (issue 20 §4): a noisy record of eq. (29) that sticks is fitted by
//! the reference solution and every parameter is recovered within 3 standard errors; the
//! sensitivities are as accurate as stated; every bad input is an error naming its field.

use oham_identify::IdentifyError;
use oham_identify::data::{Column, Units};
use oham_identify::decay::{
    DecayConfig, DecayParams, DecaySettings, NAMES, TimeScale, fit_decay, record_from_text,
    synthetic_record, trajectory,
};
use oham_identify::run::{IdentifyOptions, identify_text};
use oham_model::{Case, EventKind, Params};
use std::path::Path;

const MM: f64 = 1e-3;

/// The sticking case of `examples/make_decay.rs` (SI).
fn sticking() -> DecayParams {
    DecayParams {
        case: Case::new(
            Params::new(0.04, 1.5, 0.01 / (MM * MM), 0.25 * MM, 0.1 * MM).unwrap(),
            8.0 * MM,
            0.5 * MM,
        )
        .unwrap(),
        omega_n: 2.0 * std::f64::consts::PI * 1.5,
    }
}

#[test]
fn a_noisy_sticking_record_gives_its_parameters_within_three_standard_errors() {
    let truth = sticking();
    let settings = DecaySettings::default();
    // The record does stick: the true motion ends in stick well before the record does.
    let rec = synthetic_record(&truth, 0.005, 1601, 0.02 * MM, 11).unwrap();
    let (sol, ..) = trajectory(&truth, &rec.t, &settings).unwrap();
    let last = sol.events().last().unwrap();
    assert_eq!(last.kind, EventKind::Stick);
    assert!(
        last.t < 0.6 * sol.t_end(),
        "sticks at {} of {}",
        last.t,
        sol.t_end()
    );
    let fit = fit_decay(&rec, TimeScale::Fitted, &settings).unwrap();
    assert!(fit.search.converged);
    assert!(fit.events.iter().any(|e| e.1 == EventKind::Stick));
    let want = truth.values();
    for e in &fit.estimates {
        let j = NAMES.iter().position(|n| *n == e.name).unwrap();
        let se = e
            .std_error
            .unwrap_or_else(|| panic!("{} has no standard error", e.name));
        assert!(
            (e.value - want[j]).abs() <= 3.0 * se,
            "{}: {} vs truth {} (se {se})",
            e.name,
            e.value,
            want[j]
        );
        // The robust error is there (its meaning is tested on the rig fits, which share it:
        // a parameter set by the record's first cycles, as `A` is, has few effective samples
        // and a single record's robust error of it scatters by tens of per cent).
        let robust = e.robust_std_error.unwrap();
        assert!(robust > 0.0 && robust.is_finite(), "{}: {robust}", e.name);
        // Each error is checked against the cost (fit::curvature::curvature_along) and stands:
        // the cost rises over it at least a quarter of what the linearisation says (an error
        // two times too small would give κ < 1/4).
        let kappa = e
            .curvature
            .unwrap_or_else(|| panic!("{} has no curvature check", e.name));
        assert!(kappa > 0.25, "{}: κ = {kappa}", e.name);
    }
    // The residual is the noise: RMSE within 10 % of σ (N = 1601, k = 8: the chi-square
    // spread of s/σ is about 1/√(2N) ≈ 1.8 %).
    let rmse = fit.scores.nrmse * rec.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!((rmse / (0.02 * MM) - 1.0).abs() < 0.1, "rmse {rmse}");
}

#[test]
fn a_given_time_scale_is_not_fitted() {
    let truth = sticking();
    let rec = synthetic_record(&truth, 0.005, 1601, 0.02 * MM, 3).unwrap();
    let mass = 2.0;
    let stiffness = mass * truth.omega_n.powi(2);
    let fit = fit_decay(
        &rec,
        TimeScale::Given { mass, stiffness },
        &DecaySettings::default(),
    )
    .unwrap();
    assert_eq!(fit.estimates.len(), 7);
    assert_eq!(fit.params.omega_n, (stiffness / mass).sqrt());
    let want = truth.values();
    for (j, e) in fit.estimates.iter().enumerate() {
        let se = e.std_error.unwrap();
        assert!(
            (e.value - want[j]).abs() <= 3.0 * se,
            "{}: {} vs truth {} (se {se}); {fit:?}",
            e.name,
            e.value,
            want[j]
        );
    }
}

fn config(text: &str) -> Result<DecayConfig, IdentifyError> {
    DecayConfig::from_toml(Path::new("examples/decay.toml"), text)
}

#[track_caller]
fn check_field(text: &str, field: &str) {
    match config(text) {
        Err(IdentifyError::ConfigValue { field: f, .. }) => assert_eq!(f, field),
        other => panic!("expected an error naming {field}, got {other:?}"),
    }
}

#[test]
fn bad_configs_name_their_field() {
    let ok = "[free_decay]\nfiles = [\"decay/*.csv\"]\ncolumns = [\"t\", \"x\", \"_\"]\n";
    assert!(config(ok).is_ok());
    check_field(
        "[free_decay]\nfiles = [\"decay/*.csv\"]\ncolumns = [\"t\", \"x\", \"F\"]\n",
        "free_decay.columns",
    );
    check_field(
        "[free_decay]\nfiles = [\"decay/*.csv\"]\ncolumns = [\"t\", \"_\"]\n",
        "free_decay.columns",
    );
    check_field(
        &format!("{ok}units = {{ t = \"s\", v = \"mm/s\" }}\n"),
        "free_decay.units.v",
    );
    check_field(
        &format!("{ok}units = {{ x = \"inch\" }}\n"),
        "free_decay.units.x",
    );
    check_field(&format!("{ok}mass = 2.0\n"), "free_decay.mass");
    check_field(&format!("{ok}stiffness = 1.0\n"), "free_decay.stiffness");
    check_field(
        &format!("{ok}mass = -2.0\nstiffness = 1.0\n"),
        "free_decay.mass",
    );
    check_field(&format!("{ok}rtol = 0.1\n"), "free_decay.rtol");
    check_field(&format!("{ok}[data]\nfiles = []\n"), "data");
    check_field(
        "[free_decay]\nfiles = []\ncolumns = [\"t\", \"x\"]\n",
        "free_decay.files",
    );
    assert!(matches!(
        config(&format!("{ok}force = 1\n")),
        Err(IdentifyError::ConfigSyntax { .. })
    ));
    assert!(matches!(
        config("[free_decay]\nfiles = [\"nothing-*.csv\"]\ncolumns = [\"t\", \"x\"]\n"),
        Err(IdentifyError::NoFiles { .. })
    ));
}

#[test]
fn bad_records_are_errors_naming_file_line_and_column() {
    let cols = [Column::T, Column::X];
    let u = Units::default();
    let p = Path::new("r.csv");
    match record_from_text(p, "t, x\n0, 1\n0.1, 2\n0.1, 3\n", &cols, &u) {
        Err(IdentifyError::TimeNotIncreasing { line, column, .. }) => {
            assert_eq!((line, column), (4, 1));
        }
        other => panic!("{other:?}"),
    }
    match record_from_text(p, "0, 1\n0.1, two\n", &cols, &u) {
        Err(IdentifyError::NotANumber { line, column, .. }) => assert_eq!((line, column), (2, 2)),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        record_from_text(p, "0, 1, 2\n", &cols, &u),
        Err(IdentifyError::ColumnsConfig { .. })
    ));
    let short = record_from_text(p, "0, 1\n0.1, 2\n0.2, 3\n", &cols, &u).unwrap();
    assert!(matches!(
        fit_decay(&short, TimeScale::Fitted, &DecaySettings::default()),
        Err(IdentifyError::TooFewSamples { needed: 160, .. })
    ));
    let mut text = String::new();
    for i in 0..200 {
        text.push_str(&format!("{}, 0.5\n", i as f64 * 0.01));
    }
    let flat = record_from_text(p, &text, &cols, &u).unwrap();
    let e = fit_decay(&flat, TimeScale::Fitted, &DecaySettings::default()).unwrap_err();
    assert!(matches!(e, IdentifyError::NoMotion { .. }) && e.is_input());
}

#[test]
fn rig_options_are_refused_for_a_decay_config() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/decay.toml");
    let text = std::fs::read_to_string(&dir).unwrap();
    let opts = IdentifyOptions {
        laws: Some(oham_identify::config::default_laws()),
        ..Default::default()
    };
    let e = identify_text(&dir, &text, &opts).unwrap_err();
    assert!(matches!(e, IdentifyError::NotForDecay { option: "--law" }) && e.is_input());
}

#[test]
fn finite_differences_match_the_exact_time_scale_sensitivity() {
    // ∂x(ω_n τ)/∂ln ω_n = t·x'(t) exactly; the central difference of the reference at the
    // fit's step h = 1e-5 (relative) and tolerance ε = 1e-12 has error O(h² + ε_g/h), ε_g the
    // global error of the solution (≲ 1e-10 of the amplitude over this record): ≲ 1e-5 of the
    // sensitivity's scale.
    let truth = sticking();
    let s = DecaySettings::default();
    let t: Vec<f64> = (0..801).map(|i| i as f64 * 0.005).collect();
    let (sol, len, _) = trajectory(&truth, &t, &s).unwrap();
    let step = |f: f64| {
        let mut p = truth;
        p.omega_n *= f;
        trajectory(&p, &t, &s).unwrap().2
    };
    let h = s.fd_step;
    let (up, dn) = (step(h.exp()), step((-h).exp()));
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    for (i, &ti) in t.iter().enumerate() {
        let tt = truth.omega_n * ti;
        let exact = tt * sol.state_at(tt.min(sol.t_end())).unwrap().v * len;
        let fd = (up[i] - dn[i]) / (2.0 * h);
        worst = worst.max((fd - exact).abs());
        scale = scale.max(exact.abs());
    }
    assert!(worst <= 1e-5 * scale, "worst {worst:e} of {scale:e}");
}
