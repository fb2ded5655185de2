//! `oham export`: the printed closed forms evaluate to the approximation itself.
//!
//! The text export of a fit (16 decimals) is parsed by a small evaluator and compared with the
//! report's `x` on its grid. Printing rounds every coefficient, rate and frequency to 1e-16
//! absolute, and the terms of these fits are below 1e3 in size on their pieces, so the printed
//! form agrees with the approximation to about 1e-13; a wrong sign, power, frequency or
//! time shift gives errors of order one. The tolerance 1e-10 sits between.

use oham::config::Config;
use oham::export::{Language, export};
use std::ops::ControlFlow;

/// The text export at `t` (every frequency is printed as a number, so no `w`).
fn eval(expr: &str, t: f64) -> f64 {
    oham_testkit::eval_text(expr, t, f64::NAN)
}

#[test]
fn the_text_export_evaluates_to_the_fitted_approximation() {
    // Stick–slip, so that stuck pieces are exported too.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/stick_slip.toml"
    ))
    .unwrap()
    .replace("refine = 1e-9", "refine = 1e-7");
    let cfg = Config::from_toml(&text, "stick_slip").unwrap();
    let rep = oham::run::fit(&cfg, &mut |_| ControlFlow::Continue(())).unwrap();
    assert!(rep.segments.iter().any(|s| s.kind == "stuck"));
    let json = serde_json::to_string(&rep).unwrap();
    let out = export(&json, "report", Language::Text, 16).unwrap();
    // "piece k on [a, b]:\nx(t) = <expr>\n\n"
    let pieces: Vec<(f64, f64, String)> = out
        .split("piece ")
        .skip(1)
        .map(|p| {
            let (head, body) = p.split_once(":\nx(t) = ").unwrap();
            let iv = head.split_once(" on [").unwrap().1.trim_end_matches(']');
            let (a, b) = iv.split_once(", ").unwrap();
            (
                a.parse().unwrap(),
                b.parse().unwrap(),
                body.trim().to_string(),
            )
        })
        .collect();
    assert_eq!(pieces.len(), rep.segments.len());
    let mut checked = 0;
    for (t, x) in rep.grid.iter().zip(&rep.x) {
        let k = pieces
            .iter()
            .position(|(a, b, _)| a <= t && t < b)
            .unwrap_or(pieces.len() - 1);
        let v = eval(&pieces[k].2, *t);
        assert!((v - x).abs() <= 1e-10, "t = {t}: printed {v}, fitted {x}");
        checked += 1;
    }
    assert_eq!(checked, rep.grid.len());
}

#[test]
fn a_grid_ansatz_exports_too() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/grid.toml"))
        .unwrap()
        .replace("t_end = 10.0", "t_end = 1.5");
    let cfg = Config::from_toml(&text, "grid").unwrap();
    let rep = oham::run::fit(&cfg, &mut |_| ControlFlow::Continue(())).unwrap();
    assert_eq!(rep.settings.ansatz, "grid");
    assert_export_matches(&rep);
}

/// The law's own shapes (Herschel–Bulkley: with the rate λ/m of `k|v|^{1/m}`), recorded in the
/// report and rebuilt by the export.
#[test]
fn a_law_ansatz_exports_too() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/herschel_bulkley.toml"
    ))
    .unwrap()
    .replace("t_end = 20.0", "t_end = 3.0")
    .replace(
        "refine = 1e-7",
        "refine = 1e-7\nansatz = { law = { degree = 1, terms = 2 } }",
    );
    let cfg = Config::from_toml(&text, "hb").unwrap();
    let rep = oham::run::fit(&cfg, &mut |_| ControlFlow::Continue(())).unwrap();
    assert_eq!(rep.settings.ansatz, "law");
    let shapes = rep.settings.shapes.as_ref().unwrap();
    // m = 2: the friction power 1/2 is the rate λ/2.
    assert!(shapes.iter().any(|s| s.rate_lambda == 0.5), "{shapes:?}");
    assert_export_matches(&rep);
}

/// A harmonically forced fit (`examples/forced_fit.toml`, shortened to its first stick and
/// slip): the harmonics `cos/sin(kΩs)` appended to the grid are recorded in the report
/// (`settings.forcing_shapes`) and rebuilt by the export, which evaluates to the fit.
#[test]
fn a_forced_fit_exports_its_harmonics_too() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/forced_fit.toml"
    ))
    .unwrap()
    .replace("t_end = 30.0", "t_end = 6.0");
    let cfg = Config::from_toml(&text, "forced").unwrap();
    let rep = oham::run::fit(&cfg, &mut |_| ControlFlow::Continue(())).unwrap();
    assert!(rep.segments.iter().any(|s| s.kind == "stuck"));
    let shapes = rep.settings.forcing_shapes.as_ref().unwrap();
    assert_eq!(shapes.len(), 4);
    assert!(
        shapes
            .iter()
            .all(|s| s.harmonic == 0 && s.frequency_fixed > 0.0)
    );
    assert_export_matches(&rep);
}

/// The text export of `rep`, evaluated on the report's grid, piece by piece, is its `x`.
#[track_caller]
fn assert_export_matches(rep: &oham::run::FitReport) {
    let json = serde_json::to_string(rep).unwrap();
    let out = export(&json, "report", Language::Text, 16).unwrap();
    for (k, p) in out.split("piece ").skip(1).enumerate() {
        let (head, body) = p.split_once(":\nx(t) = ").unwrap();
        let iv = head.split_once(" on [").unwrap().1.trim_end_matches(']');
        let (a, b) = iv.split_once(", ").unwrap();
        let (a, b): (f64, f64) = (a.parse().unwrap(), b.parse().unwrap());
        for (t, x) in rep
            .grid
            .iter()
            .zip(&rep.x)
            .filter(|(t, _)| a <= **t && **t < b)
        {
            let v = eval(body.trim(), *t);
            assert!(
                (v - x).abs() <= 1e-10,
                "piece {k}, t = {t}: printed {v}, fitted {x}"
            );
        }
    }
}

#[test]
fn the_other_languages_frame_every_piece() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/dimensional.toml"
    ))
    .unwrap();
    let cfg = Config::from_toml(&text, "dimensional").unwrap();
    let rep = oham::run::fit(&cfg, &mut |_| ControlFlow::Continue(())).unwrap();
    let json = serde_json::to_string(&rep).unwrap();
    let n = rep.segments.len();
    let m = export(&json, "r", Language::Mathematica, 10).unwrap();
    assert!(m.starts_with("x[t_] := Piecewise[{"));
    assert!(m.trim_end().ends_with("}, Indeterminate]"));
    assert_eq!(m.matches(" <= t ").count(), n);
    assert!(!m.contains("cos(") && m.contains("Cos["));
    let py = export(&json, "r", Language::Python, 10).unwrap();
    assert!(py.contains("def x(t):") && py.contains("np.piecewise"));
    assert_eq!(py.matches("lambda t:").count(), n);
    let tex = export(&json, "r", Language::Latex, 10).unwrap();
    assert!(tex.contains("\\begin{cases}") && tex.contains("\\end{cases}"));
    assert_eq!(tex.matches(" \\le t ").count(), n);
    // Not a fit report, and a report of an ansatz we cannot rebuild.
    assert!(export("{}", "r", Language::Text, 10).is_err());
    let other = json.replace("\"ansatz\":\"grid\"", "\"ansatz\":\"spline\"");
    assert_ne!(other, json, "the report names its ansatz");
    let e = export(&other, "r", Language::Text, 10)
        .unwrap_err()
        .to_string();
    assert!(e.contains("settings.ansatz"), "{e}");
}
