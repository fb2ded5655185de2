//! Reading measurements: every bad-data rule is a typed error naming file, line and column;
//! the derivative's error on a noisy sinusoid is within its stated bound.

use oham_identify::IdentifyError;
use oham_identify::config::Config;
use oham_identify::data::{
    Column, DataSpec, Differentiator, SignRule, Skip, Units, expected_sign_errors,
    local_derivatives, measurement_from_text, noise_level, sg_gain, sg_noise_gain,
};
use oham_identify::fit::{FitSettings, fit_law};
use oham_identify::laws::{LawKind, LawSpec};
use oham_identify::synth::Gaussian;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn spec(columns: &[Column], skip: Skip) -> DataSpec {
    DataSpec {
        columns: columns.to_vec(),
        units: Units::default(),
        skip,
        differentiator: Differentiator::default(),
        sign: SignRule::default(),
        smooth_x: true,
        from_name: None,
        table: BTreeMap::new(),
    }
}

const TXFV: [Column; 4] = [Column::T, Column::X, Column::V, Column::F];

/// `cycles` cycles of a 1 Hz sinusoid, `per` samples per cycle, as text.
fn sine_text(cycles: usize, per: usize, sep: &str) -> String {
    let mut s = String::new();
    for i in 0..=cycles * per {
        let t = i as f64 / per as f64;
        let w = 2.0 * std::f64::consts::PI;
        s.push_str(&format!(
            "{t}{sep}{}{sep}{}{sep}{}\n",
            (w * t).sin(),
            w * (w * t).cos(),
            (w * t).cos().signum()
        ));
    }
    s
}

fn read(text: &str, s: &DataSpec) -> Result<oham_identify::data::Measurement, IdentifyError> {
    measurement_from_text(Path::new("rig.txt"), text, s, false)
}

#[test]
fn header_comments_and_csv_are_read() {
    let s = spec(&TXFV, Skip::Cycles(0.0));
    let text = format!("# a comment\ntime x v F\n{}", sine_text(2, 50, " "));
    let m = read(&text, &s).unwrap();
    assert_eq!(m.t.len(), 101);
    let csv = format!("t,x,v,F # header\n{}", sine_text(2, 50, ","));
    let m2 = read(&csv, &s).unwrap();
    assert_eq!(m.x, m2.x);
    let semi = format!("t;x;v;F\n{}", sine_text(2, 50, " ; "));
    let m3 = read(&semi, &s).unwrap();
    assert_eq!(m.x, m3.x);
}

#[test]
fn a_decimal_comma_in_a_semicolon_file_is_an_error_not_a_split() {
    let s = spec(&TXFV, Skip::Cycles(0.0));
    let text = format!("t;x;v;F\n0;0,5;1;2\n{}", sine_text(2, 50, ";"));
    match read(&text, &s) {
        Err(IdentifyError::NotANumber {
            line, column, text, ..
        }) => {
            assert_eq!((line, column, text.as_str()), (2, 2, "0,5"));
        }
        other => panic!("expected NotANumber, got {other:?}"),
    }
}

#[test]
fn a_non_number_names_line_and_column() {
    let s = spec(&TXFV, Skip::Cycles(0.0));
    let mut text = sine_text(2, 50, " ");
    text = text.replacen("\n", "\n0.005 0.1 abc 1\n", 1);
    match read(&text, &s) {
        Err(IdentifyError::NotANumber {
            line, column, text, ..
        }) => {
            assert_eq!((line, column, text.as_str()), (2, 3, "abc"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn nan_names_line_and_column() {
    let s = spec(&TXFV, Skip::Cycles(0.0));
    let text = format!("0 0 0 0\n0.01 NaN 0 0\n{}", "");
    match read(&text, &s) {
        Err(IdentifyError::NotFinite { line, column, .. }) => assert_eq!((line, column), (2, 2)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn time_that_does_not_increase_names_line_and_column() {
    let s = spec(&TXFV, Skip::Cycles(0.0));
    let text = "0 0 0 0\n0.1 0 0 0\n0.1 0 0 0\n";
    match read(text, &s) {
        Err(IdentifyError::TimeNotIncreasing { line, column, .. }) => {
            assert_eq!((line, column), (3, 1));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_row_with_another_column_count_names_line_and_column() {
    let s = spec(&TXFV, Skip::Cycles(0.0));
    let text = "0 0 0 0\n0.1 0 0\n";
    match read(text, &s) {
        Err(IdentifyError::ColumnCount {
            line,
            column,
            expected,
            found,
            ..
        }) => {
            assert_eq!((line, column, expected, found), (2, 4, 4, 3));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn less_than_one_cycle_after_the_skip_is_an_error() {
    let text = sine_text(2, 50, " ");
    assert!(read(&text, &spec(&TXFV, Skip::Cycles(1.0))).is_ok());
    match read(&text, &spec(&TXFV, Skip::Cycles(1.5))) {
        Err(IdentifyError::TooFewCycles { cycles, .. }) => assert!((cycles - 0.51).abs() < 0.02),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        read(&text, &spec(&TXFV, Skip::Seconds(1.5))),
        Err(IdentifyError::TooFewCycles { .. })
    ));
}

#[test]
fn fewer_than_twenty_samples_per_parameter_is_an_error() {
    // 2 cycles × 30 samples = 61 samples: 3 parameters need 60 (passes), 4 need 80 (fails).
    let m = read(&sine_text(2, 30, " "), &spec(&TXFV, Skip::Cycles(0.0))).unwrap();
    let st = FitSettings::default();
    assert!(fit_law(&m, &LawSpec::new(LawKind::Bingham), &st).is_ok());
    match fit_law(&m, &LawSpec::new(LawKind::Paper), &st) {
        Err(IdentifyError::TooFewSamples {
            samples,
            parameters,
            needed,
            ..
        }) => {
            assert_eq!((samples, parameters, needed), (61, 4, 80));
        }
        other => panic!("{other:?}"),
    }
}

fn config_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/rig.toml")
}

const GOOD: &str = r#"[data]
files = ["rig/*.txt"]
columns = ["t", "x", "v", "F"]
units = { t = "s", x = "mm", v = "mm/s", F = "N" }
skip_cycles = 1
"#;

#[test]
fn an_unknown_unit_names_line_and_column() {
    let c = Config::from_toml(&config_dir(), GOOD).unwrap();
    assert_eq!(c.files.len(), 5);
    let bad = GOOD.replace("x = \"mm\"", "x = \"inch\"");
    match Config::from_toml(&config_dir(), &bad) {
        Err(IdentifyError::ConfigValue {
            line,
            column,
            field,
            value,
            ..
        }) => {
            assert_eq!(
                (line, field.as_str(), value.as_str()),
                (4, "data.units.x", "inch")
            );
            assert_eq!(
                column,
                bad.lines().nth(3).unwrap().find("\"inch\"").unwrap() + 1
            );
        }
        other => panic!("{other:?}"),
    }
}

/// Units of quantities a rig file does not hold (an acceleration, which the forcing records
/// read) are errors naming the key, not accepted nor a panic.
#[test]
fn a_unit_of_a_quantity_rig_files_lack_is_an_error() {
    for (q, unit) in [("a", "g"), ("a", "m/s^2"), ("y", "m")] {
        let bad = GOOD.replace("F = \"N\" }", &format!("F = \"N\", {q} = \"{unit}\" }}"));
        match Config::from_toml(&config_dir(), &bad) {
            Err(IdentifyError::ConfigValue { field, .. }) => {
                assert_eq!(field, format!("data.units.{q}"));
            }
            other => panic!("{q} = {unit}: {other:?}"),
        }
    }
}

#[test]
fn config_errors_name_line_and_column() {
    let bad = GOOD.replace("skip_cycles = 1", "skip_cycles = 1\ncolour = 3");
    assert!(matches!(
        Config::from_toml(&config_dir(), &bad),
        Err(IdentifyError::ConfigSyntax { line: 6, .. })
    ));
    let bad = GOOD.replace("\"F\"]", "\"G\"]");
    assert!(matches!(
        Config::from_toml(&config_dir(), &bad),
        Err(IdentifyError::ConfigValue { line: 3, .. })
    ));
    let bad = GOOD.replace("rig/*.txt", "rig/*.dat");
    assert!(matches!(
        Config::from_toml(&config_dir(), &bad),
        Err(IdentifyError::NoFiles { .. })
    ));
    // The sign rule: its two names, anything else an error at its line.
    for (name, rule) in [("expected", SignRule::Expected), ("sgn", SignRule::Plain)] {
        let ok = GOOD.replace(
            "skip_cycles = 1",
            &format!("skip_cycles = 1\nsign = \"{name}\""),
        );
        assert_eq!(
            Config::from_toml(&config_dir(), &ok).unwrap().data.sign,
            rule
        );
    }
    assert_eq!(
        Config::from_toml(&config_dir(), GOOD).unwrap().data.sign,
        SignRule::Expected
    );
    let bad = GOOD.replace("skip_cycles = 1", "skip_cycles = 1\nsign = \"median\"");
    match Config::from_toml(&config_dir(), &bad) {
        Err(IdentifyError::ConfigValue { line: 6, field, .. }) => assert_eq!(field, "data.sign"),
        other => panic!("{other:?}"),
    }
}

/// `[data] smooth_x`: a boolean (default true); with it, a record whose x noise is resolved
/// integrates its internal states along the smoothed path (and its notes say so), a clean
/// one keeps x; with `false`, x as measured.
#[test]
fn the_states_path_is_smoothed_where_x_is_noisy() {
    for (key, want) in [
        ("", true),
        ("smooth_x = true\n", true),
        ("smooth_x = false\n", false),
    ] {
        let ok = GOOD.replace("skip_cycles = 1", &format!("skip_cycles = 1\n{key}"));
        assert_eq!(
            Config::from_toml(&config_dir(), &ok).unwrap().data.smooth_x,
            want
        );
    }
    let bad = GOOD.replace("skip_cycles = 1", "skip_cycles = 1\nsmooth_x = \"yes\"");
    assert!(matches!(
        Config::from_toml(&config_dir(), &bad),
        Err(IdentifyError::ConfigSyntax { .. } | IdentifyError::ConfigValue { .. })
    ));
    let clean = sine_text(3, 200, " ");
    let mut g = Gaussian::new(3);
    let noisy: String = clean
        .lines()
        .map(|l| {
            let mut f: Vec<f64> = l.split(' ').map(|v| v.parse().unwrap()).collect();
            f[1] += 1e-4 * g.draw();
            format!("{} {} {} {}\n", f[0], f[1], f[2], f[3])
        })
        .collect();
    let on = spec(&TXFV, Skip::Cycles(0.0));
    let off = DataSpec {
        smooth_x: false,
        ..on.clone()
    };
    let m = read(&noisy, &on).unwrap();
    assert!(m.state_x.is_some());
    assert!(
        m.notes
            .iter()
            .any(|n| n.starts_with("x smoothed for the internal states"))
    );
    // The smoothed path is closer to the clean sinusoid than x as measured.
    let err = |p: &[f64]| -> f64 {
        p.iter()
            .zip(&m.t)
            .map(|(x, t)| (x - (2.0 * std::f64::consts::PI * t).sin()).powi(2))
            .sum::<f64>()
    };
    assert!(err(m.state_path()) < 0.5 * err(&m.x));
    assert_eq!(read(&noisy, &off).unwrap().state_x, None);
    assert_eq!(read(&clean, &on).unwrap().state_x, None);
    // A sinusoid loses only noise to the smoothing; a triangle wave loses its corners too,
    // and the notes say so.
    let excess = |m: &oham_identify::data::Measurement| {
        m.notes
            .iter()
            .any(|n| n.starts_with("the smoothing took out more than x's noise"))
    };
    assert!(!excess(&m));
    let triangle: String = noisy
        .lines()
        .map(|l| {
            let mut f: Vec<f64> = l.split(' ').map(|v| v.parse().unwrap()).collect();
            let w = 2.0 * std::f64::consts::PI;
            f[1] += (w * f[0]).sin().asin() * 2.0 / std::f64::consts::PI - (w * f[0]).sin();
            format!("{} {} {} {}\n", f[0], f[1], f[2], f[3])
        })
        .collect();
    let tri = read(&triangle, &on).unwrap();
    assert!(tri.state_x.is_some() && excess(&tri), "{:?}", tri.notes);
}

/// A law is named in the config as the reports label it (`bingham+memory`, `paper-memory`)
/// as well as by a table; both give the same law, and every report label reads back as its
/// law.
#[test]
fn config_laws_take_the_report_labels() {
    let text = format!(
        "{GOOD}[identify]\nlaws = [\"bingham+memory\", \"paper-memory\", {{ law = \"bingham\", memory = true }}]\n\
         field = {{ law = \"bingham+memory\", parameters = [\"fc\", \"c\"] }}\n"
    );
    let c = Config::from_toml(&config_dir(), &text).unwrap();
    let mut with_memory = LawSpec::new(LawKind::Bingham);
    with_memory.memory = true;
    let mut paper = LawSpec::new(LawKind::Paper);
    paper.memory = false;
    assert_eq!(c.laws, vec![with_memory, paper, with_memory]);
    assert_eq!(c.field.unwrap().law, with_memory);
    for spec in [with_memory, paper, LawSpec::new(LawKind::BoucWen)] {
        assert_eq!(
            oham_identify::config::parse_label(&spec.label()).unwrap(),
            spec
        );
    }
    let bad = text.replace("paper-memory", "paper+colour");
    match Config::from_toml(&config_dir(), &bad) {
        Err(IdentifyError::ConfigValue { field, value, .. }) => {
            assert_eq!(
                (field.as_str(), value.as_str()),
                ("identify.laws", "paper+colour")
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn conditions_come_from_the_file_name() {
    let text = format!(
        "{GOOD}conditions = {{ from_name = \"(?P<amplitude>[0-9x]+)mm(?P<frequency>[0-9x]+)Hz(?P<current>[0-9x]+)A\", decimal = \"x\" }}\n"
    );
    let c = Config::from_toml(&config_dir(), &text).unwrap();
    let f = c
        .files
        .iter()
        .find(|f| f.ends_with("10mm1Hz0x25A.txt"))
        .unwrap();
    let cond = oham_identify::data::conditions_for(f, &c.data).unwrap();
    assert_eq!(cond["current"], 0.25);
    assert_eq!(cond["amplitude"], 10.0);
    assert_eq!(cond["frequency"], 1.0);
}

/// The local-quadratic derivative of `A sin ωt + noise` (σ, even sampling `dt`) has, at the
/// interior samples, the error `(gain − 1)·Aω cos ωt` (its exact bias, [`sg_gain`]) plus noise
/// of standard deviation `noise_gain·σ/dt` ([`sg_noise_gain`]). The RMS error is checked
/// against `√(bias² + noise²)` with a 25 % allowance for the sampling spread of an RMS over
/// ~2000 samples (its relative standard deviation is ≈ 1/√(2N) ≈ 1.6 %); and the noise is
/// below a central difference's `σ/(√2 dt)`.
#[test]
fn derivative_error_on_a_noisy_sinusoid_is_within_its_bound() {
    let (a, w, dt, sigma, h) = (2.0, 2.0 * std::f64::consts::PI, 1e-3, 1e-4, 20usize);
    let mut g = Gaussian::new(7);
    let t: Vec<f64> = (0..2001).map(|i| i as f64 * dt).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|&t| a * (w * t).sin() + sigma * g.draw())
        .collect();
    let (d1, _) = local_derivatives(&t, &y, h);
    let inner = h..t.len() - h;
    let n = inner.len() as f64;
    let rms = (inner
        .clone()
        .map(|i| (d1[i] - a * w * (w * t[i]).cos()).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let bias = (1.0 - sg_gain(w * dt, h)).abs() * a * w / 2f64.sqrt();
    let noise = sg_noise_gain(h) * sigma / dt;
    let bound = (bias * bias + noise * noise).sqrt();
    assert!(rms <= 1.25 * bound, "rms {rms} bound {bound}");
    assert!(
        rms >= 0.75 * bound,
        "rms {rms} bound {bound}: the bound is not tight"
    );
    assert!(noise < sigma / dt / 2f64.sqrt() / 10.0);
}

/// A record without `v`: the derived velocity is divided by the differentiator's gain at the
/// excitation frequency, so a clean sinusoid's is exact in the interior (the local quadratic
/// derivative of `sin` is `gain · cos`, a linear filter), where the uncorrected one is off by
/// `1 − gain` (about 0.25 % at the default window); the report says which. A window wide enough
/// to take the gain below ½ is left uncorrected, and says so.
#[test]
fn derived_velocity_is_corrected_for_the_gain_at_the_drive_frequency() {
    let cols = [Column::T, Column::X, Column::F];
    let text = |per: usize| -> String {
        let (a, f) = (3.0, 1.7);
        let w = 2.0 * std::f64::consts::PI * f;
        (0..=4 * per)
            .map(|i| {
                let t = i as f64 / (per as f64 * f);
                format!("{t} {} {}\n", a * (w * t).sin(), (w * t).cos().signum())
            })
            .collect()
    };
    let mut s = spec(&cols, Skip::Cycles(0.0));
    s.table.insert(
        "rig.txt".into(),
        BTreeMap::from([("frequency".into(), 1.7)]),
    );
    let m = read(&text(400), &s).unwrap();
    let w = 2.0 * std::f64::consts::PI * 1.7;
    let h = 10; // 400 samples per cycle / 40
    let exact = |t: f64| 3.0 * w * (w * t).cos();
    let worst = (h..m.t.len() - h)
        .map(|i| (m.v[i] - exact(m.t[i])).abs())
        .fold(0.0f64, f64::max);
    assert!(worst <= 1e-9 * 3.0 * w, "worst {worst}");
    let gain = sg_gain(w / (400.0 * 1.7), h);
    assert!(1.0 - gain > 1e-3, "the correction matters: gain {gain}");
    assert!(
        m.notes
            .iter()
            .any(|n| n.contains(&format!("divided by its gain {gain:.6}"))),
        "{:?}",
        m.notes
    );
    // 40 samples per cycle with a 19-sample half-width: the window spans the whole cycle.
    s.differentiator = Differentiator::with_half_width(19).unwrap();
    let wide = read(&text(40), &s).unwrap();
    assert!(
        wide.notes.iter().any(|n| n.contains("not corrected")),
        "{:?}",
        wide.notes
    );
}

/// The noise level from fourth differences recovers white noise on a densely sampled sinusoid:
/// at 20 000 samples the median-based scale has a relative standard error of about 1.5 % (the
/// differences are correlated over four lags), the sinusoid contributes `A(2π/N)⁴ ≈ 3e-9`
/// against the noise's `√70 σ ≈ 8e-4`; 8 % is over five standard errors. On the clean
/// sinusoid nothing is estimated: its own fourth differences are no noise.
#[test]
fn noise_level_recovers_white_noise_on_a_sinusoid() {
    let (a, sigma, dt) = (2.0, 1e-4, 1e-3);
    let mut g = Gaussian::new(11);
    let y: Vec<f64> = (0..20_001)
        .map(|i| a * (2.0 * std::f64::consts::PI * i as f64 * dt).sin() + sigma * g.draw())
        .collect();
    let theta = 2.0 * std::f64::consts::PI * dt;
    let est = noise_level(&y, theta).expect("noise well above the sinusoid's differences");
    assert!(
        (est / sigma - 1.0).abs() < 0.08,
        "estimate {est} for {sigma}"
    );
    let clean: Vec<f64> = (0..20_001)
        .map(|i| a * (2.0 * std::f64::consts::PI * i as f64 * dt).sin())
        .collect();
    // Noise-free: only the sinusoid's own fourth differences, which are no noise.
    assert_eq!(noise_level(&clean, theta), None);
    assert_eq!(noise_level(&[1.0, 2.0, 3.0, 4.0], theta), None);
}

/// The report's expected count of wrong `sgn v` (a derived velocity, its noise from the
/// estimated noise of `x`) against the count of samples whose derived `sgn v` differs from the
/// true one, over 100 draws of 4 cycles: each reversal contributes about `|δ|/dt` wrong samples
/// (`δ` the shift of the derived zero crossing), whose mean the sum `Σ Φ(−|v_i|/σ_v)` has; its
/// spread is about its mean, so over the 800 reversals the total's relative standard error is
/// about 3 %, and 15 % is five of them.
#[test]
fn expected_sign_errors_match_the_count_of_wrong_signs() {
    let (a, f, dt, sigma, h) = (2.0, 1.0, 1e-3, 0.01, 20usize);
    let w = 2.0 * std::f64::consts::PI * f;
    let gain = sg_gain(w * dt, h);
    let t: Vec<f64> = (0..4001).map(|i| i as f64 * dt).collect();
    let inner = h..t.len() - h;
    let mut g = Gaussian::new(5);
    let (mut wrong, mut expected) = (0.0, 0.0);
    for _ in 0..100 {
        let x: Vec<f64> = t
            .iter()
            .map(|&t| a * (w * t).sin() + sigma * g.draw())
            .collect();
        let v: Vec<f64> = local_derivatives(&t, &x, h)
            .0
            .iter()
            .map(|d| d / gain)
            .collect();
        let sv = sg_noise_gain(h) * noise_level(&x, w * dt).expect("a noisy record") / dt / gain;
        expected += expected_sign_errors(&v[inner.clone()], sv);
        wrong += inner
            .clone()
            .filter(|&i| v[i].signum() != (w * t[i]).cos().signum())
            .count() as f64;
    }
    assert!(
        wrong > 100.0,
        "the case must have sign errors to count: {wrong}"
    );
    assert!(
        (expected / wrong - 1.0).abs() < 0.15,
        "expected {expected} against {wrong} counted"
    );
}

/// The sign rule on a Herschel–Bulkley damper identified from `t, x, F` (the velocity
/// derived) with 10 µm of noise on a 3 mm stroke, 16 cycles at 2 kHz, 40 noise draws: the
/// derived velocity's noise flips `sgn v` at about twenty samples per record next to the
/// reversals, each a residual of about `2 fc`. Regressed on `sgn v` itself (`"sgn"`) the
/// yield force comes out some 60 N (thirty standard errors) low, or at its bound 0; on its
/// expectation given the noise (`"expected"`, the default) at least 80 % of that bias is
/// gone (the mean over the draws has a standard error of about 1 N). What is left, and a
/// scatter over the draws some three times the standard errors (the samples next to a
/// reversal carry a residual of up to `fc`, which the standard errors' equal-variance
/// assumption does not see), are in docs/identify.md.
#[test]
fn the_expected_sign_removes_the_bias_of_flipped_signs() {
    let fc = FLIPPED_TRUTH.0;
    let fc_of = |text: &str, sign: SignRule| {
        let fit = flipped_fit(text, sign);
        let e = fit.estimates.iter().find(|e| e.name == "fc").unwrap();
        (e.value, e.std_error)
    };
    let draws = 40;
    let (mut expected, mut plain) = (0.0, 0.0);
    for seed in 1..=draws {
        let text = flipped_record(seed);
        let (p, se) = fc_of(&text, SignRule::Plain);
        // Ten standard errors low, or at the bound (no standard error).
        let low = se.map_or(p == 0.0, |se| p < fc - 10.0 * se);
        assert!(low, "sgn v itself, draw {seed}: fc {p} ± {se:?}");
        plain += (p - fc) / draws as f64;
        expected += (fc_of(&text, SignRule::Expected).0 - fc) / draws as f64;
    }
    assert!(
        expected.abs() <= 0.2 * plain.abs(),
        "mean bias of fc: {expected:.2} N with the expected sign, {plain:.2} N without"
    );
}

/// The Herschel–Bulkley damper of [`the_expected_sign_removes_the_bias_of_flipped_signs`]:
/// `(fc, k, m, f0)`.
const FLIPPED_TRUTH: (f64, f64, f64, f64) = (150.0, 1000.0, 2.5, 5.0);

/// One draw of that test's record: 3 mm at 2 Hz, 2000 samples/s, 16 cycles, 2 N of noise on
/// `F` and 10 µm on `x` (no `v` column: about twenty samples per record get the wrong sign).
fn flipped_record(seed: u64) -> String {
    let (fs, f, amp) = (2000.0, 2.0, 3e-3);
    let (fc, k, m, f0) = FLIPPED_TRUTH;
    let w = 2.0 * std::f64::consts::PI * f;
    let mut g = Gaussian::new(seed);
    (0..(16.0 * fs / f) as usize)
        .map(|i| {
            let t = i as f64 / fs;
            let v: f64 = amp * w * (w * t + 0.123).cos();
            let force = (fc + k * v.abs().powf(1.0 / m)) * v.signum() + f0 + 2.0 * g.draw();
            let x = amp * (w * t + 0.123).sin() + 1e-5 * g.draw();
            format!("{t} {x} {force}\n")
        })
        .collect()
}

/// The Herschel–Bulkley fit of a [`flipped_record`] under the sign rule `sign`.
fn flipped_fit(text: &str, sign: SignRule) -> oham_identify::fit::LawFit {
    let mut s = spec(&[Column::T, Column::X, Column::F], Skip::Cycles(1.0));
    s.sign = sign;
    let law = LawSpec::new(LawKind::HerschelBulkley);
    fit_law(&read(text, &s).unwrap(), &law, &FitSettings::default()).unwrap()
}

/// The samples next to a reversal carry residuals of up to `fc` (their sign is a coin toss):
/// errors of unequal variance, which the plain standard errors spread over all samples —
/// they understate the scatter of the expected-sign estimates over draws by about 3×. The
/// robust ones (heteroscedasticity- and autocorrelation-consistent) are within a factor 2 of
/// the spread over 24 draws for every parameter (the sample standard deviation of 24 draws
/// has a relative spread of about 15 %).
#[test]
fn robust_errors_cover_the_scatter_of_flipped_signs() {
    let draws = 24;
    let fits: Vec<_> = (1..=draws)
        .map(|seed| flipped_fit(&flipped_record(seed), SignRule::Expected))
        .collect();
    for j in 0..fits[0].estimates.len() {
        let vals: Vec<f64> = fits.iter().map(|f| f.estimates[j].value).collect();
        let mean = vals.iter().sum::<f64>() / draws as f64;
        let sd = (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (draws - 1) as f64).sqrt();
        let robust = fits
            .iter()
            .map(|f| f.estimates[j].robust_std_error.unwrap())
            .sum::<f64>()
            / draws as f64;
        let name = fits[0].estimates[j].name;
        assert!(
            sd / robust > 0.5 && sd / robust < 2.0,
            "{name}: spread {sd}, robust s.e. {robust}"
        );
    }
}
