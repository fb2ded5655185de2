//! `oham response`, `oham simulate` and `oham check` with a `[forcing]` table, end to end.

mod common;

use common::{example, oham, stderr, tmp_in};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    tmp_in("oham-cli-forced", name)
}

#[test]
fn response_writes_the_curve_as_json() {
    let out = tmp("response.json");
    let o = oham(&[
        "response",
        &example("forced_stick_slip.toml"),
        "--omega",
        "0.5:1.0:8",
        "--out",
        out.to_str().unwrap(),
        "--plot",
        tmp("response.svg").to_str().unwrap(),
        "--loops",
        "0.6,0.9",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let curve = std::fs::read_to_string(tmp("response.svg")).unwrap();
    assert!(
        curve.contains("<svg") && curve.contains("stable") && curve.contains("peak damper force")
    );
    let loops = std::fs::read_to_string(tmp("response_loops.svg")).unwrap();
    assert!(
        loops.contains("Ω = 0.6") && loops.contains("Ω = 0.9"),
        "{loops}"
    );
    // --loops needs --plot: bad input.
    let o = oham(&[
        "response",
        &example("forced_stick_slip.toml"),
        "--omega",
        "0.5:1.0:8",
        "--loops",
        "0.6",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let pts = v["points"].as_array().unwrap();
    assert!(pts.len() >= 8);
    for key in [
        "omega",
        "amplitude",
        "phase",
        "stuck_fraction",
        "peak_force",
        "periodic",
        "stable",
        "multipliers",
        "monodromy",
        "oham_error",
        "branch",
        "turning_point",
    ] {
        assert!(pts[0].get(key).is_some(), "missing {key}");
    }
    assert!(pts[0]["stuck_fraction"].as_f64().unwrap() > 0.0);
}

#[test]
fn check_and_simulate_with_forcing_and_bad_input_exit_2() {
    let o = oham(&["check", &example("forced_ground_record.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("forcing: ground-acceleration"));
    let o = oham(&[
        "simulate",
        &example("forced_stick_slip.toml"),
        "--dt",
        "1.0",
    ]);
    assert!(o.status.success());
    let bad = tmp("bad.toml");
    let text = std::fs::read_to_string(example("forced_stick_slip.toml"))
        .unwrap()
        .replace("frequency = 0.6", "frequency = -0.6");
    std::fs::write(&bad, text).unwrap();
    let o = oham(&["check", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("forcing."));
    let o = oham(&[
        "response",
        &example("forced_stick_slip.toml"),
        "--omega",
        "1:2",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--omega"));
}

/// `oham fit` under a harmonic forcing with stick–slip (`examples/forced_fit.toml`) at the
/// defaults: complete, within 1e-6 of the forced reference (the target; the library
/// test `crates/oham-optim/tests/forced.rs` measures 3e-8 on this case), stuck pieces between
/// slips, the harmonics `kΩ` recorded for `oham export`, which prints every piece.
#[test]
fn fit_under_forcing_sticks_and_slips_within_1e6() {
    let json = tmp("forced-fit.json");
    let o = oham(&[
        "fit",
        &example("forced_fit.toml"),
        "--out",
        json.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["complete"], true);
    assert_eq!(v["t_reached"].as_f64(), Some(30.0));
    let err = v["max_abs_error"].as_f64().unwrap();
    assert!(err <= 1e-6, "max |x̄ − x_ref| = {err:e}");
    let segs = v["segments"].as_array().unwrap();
    let stuck = segs.iter().filter(|s| s["kind"] == "stuck").count();
    assert!(stuck >= 2, "{stuck} stuck pieces");
    let slips = |key: &str| {
        v[key]
            .as_array()
            .unwrap()
            .iter()
            .filter(|e| e["kind"] == "slip")
            .count()
    };
    assert_eq!(slips("events"), slips("reference_events"));
    // The approximation sees the reference's events, kind for kind.
    let kinds = |k: &str| -> Vec<String> {
        v[k].as_array()
            .unwrap()
            .iter()
            .map(|e| e["kind"].as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(kinds("events"), kinds("reference_events"));
    let shapes = v["settings"]["forcing_shapes"].as_array().unwrap();
    let freqs: Vec<f64> = shapes
        .iter()
        .map(|s| s["frequency_fixed"].as_f64().unwrap())
        .collect();
    assert_eq!(freqs, [0.6, 0.6, 1.7999999999999998, 1.7999999999999998]);
    for format in ["text", "latex", "python", "mathematica"] {
        let e = oham(&["export", json.to_str().unwrap(), "--format", format]);
        assert!(
            e.status.success(),
            "{format}: {}",
            String::from_utf8_lossy(&e.stderr)
        );
    }
}

/// A `[forcing]` table of amplitude 0 is no forcing: `oham fit` writes the very report of the
/// config without it, byte for byte (through stick and slip: `examples/stick_slip.toml`).
#[test]
fn fit_with_zero_forcing_is_the_free_fit_byte_for_byte() {
    let base = std::fs::read_to_string(example("stick_slip.toml")).unwrap();
    let zero = tmp("stick_slip_zero_forcing.toml");
    std::fs::write(
        &zero,
        format!("{base}\n[forcing]\nkind = \"harmonic\"\namplitude = 0.0\nfrequency = 0.6\n"),
    )
    .unwrap();
    let run = |cfg: &str, out: &str| {
        let json = tmp(out);
        let o = oham(&["fit", cfg, "--out", json.to_str().unwrap(), "--quiet"]);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read_to_string(&json).unwrap()
    };
    let free = run(&example("stick_slip.toml"), "free-fit.json");
    let forced = run(zero.to_str().unwrap(), "zero-forcing-fit.json");
    assert!(free.contains("\"stuck\""));
    assert!(free == forced, "the reports differ");
}
