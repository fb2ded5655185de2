//! `oham identify` end to end on the committed example rig data: report, figures, emitted
//! config; bad input gives exit code 2 with a one-line message naming file, line and column.

mod common;

use common::{oham, stderr, tmp_in};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    tmp_in("oham-identify-cli", name)
}

fn rig_config() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../oham-identify/examples/rig.toml")
}

#[test]
fn identify_writes_report_figures_and_a_simulation_config() {
    let out = tmp("report.json");
    let plots = tmp("plots");
    let emitted = tmp("damper.toml");
    let cfg = rig_config();
    let o = oham(&[
        "identify",
        cfg.to_str().unwrap(),
        "--law",
        "bingham+memory",
        "--out",
        out.to_str().unwrap(),
        "--plot",
        plots.to_str().unwrap(),
        "--emit-config",
        emitted.to_str().unwrap(),
        "--mass",
        "20",
        "--stiffness",
        "4e4",
        "--x0",
        "0.01",
        "--current",
        "1.0",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let files = report["files"].as_array().unwrap();
    assert_eq!(files.len(), 6);
    for f in files {
        for key in [
            "file",
            "conditions",
            "samples",
            "scored_from",
            "fits",
            "best",
        ] {
            assert!(f.get(key).is_some(), "missing {key}");
        }
        let fit = &f["fits"][0];
        assert_eq!(fit["law"], "bingham+memory");
        for key in [
            "parameters",
            "nrmse",
            "r2",
            "aic",
            "bic",
            "lag1_autocorrelation",
            "converged",
            "at_bound",
        ] {
            assert!(fit.get(key).is_some(), "missing {key}");
        }
        for p in fit["parameters"].as_object().unwrap().values() {
            for key in ["value", "std_error", "robust_std_error", "unit"] {
                assert!(p.get(key).is_some(), "missing {key}");
            }
        }
    }
    assert!(out.with_extension("md").exists());
    assert!(plots.join("nrmse.svg").exists() && plots.join("10mm1Hz1A.svg").exists());
    let text = std::fs::read_to_string(&emitted).unwrap();
    let sim = oham(&["check", emitted.to_str().unwrap()]);
    assert!(
        sim.status.success(),
        "{}\n{text}",
        String::from_utf8_lossy(&sim.stderr)
    );
}

#[test]
fn identify_bad_input_exits_2_naming_file_line_and_column() {
    let bad = tmp("bad.toml");
    let text = std::fs::read_to_string(rig_config())
        .unwrap()
        .replace("x = \"mm\"", "x = \"inch\"")
        .replace(
            "files = [\"rig/*.txt\", \"rig/*.csv\"]",
            &format!(
                "files = [\"{}/rig/*.txt\"]",
                rig_config().parent().unwrap().display()
            ),
        );
    std::fs::write(&bad, text).unwrap();
    let o = oham(&["identify", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let msg = stderr(&o);
    assert_eq!(msg.trim().lines().count(), 1, "{msg}");
    assert!(
        msg.contains("bad.toml:6:") && msg.contains("data.units.x"),
        "{msg}"
    );
    let o = oham(&[
        "identify",
        rig_config().to_str().unwrap(),
        "--law",
        "newton",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn identify_fits_a_free_decay_record() {
    let cfg =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../oham-identify/examples/decay.toml");
    let out = tmp("decay.json");
    let emitted = tmp("decay_case.toml");
    let o = oham(&[
        "identify",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--emit-config",
        emitted.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let fit = &report["files"][0]["fits"][0];
    assert_eq!(fit["law"], "free-decay");
    assert_eq!(fit["converged"], true);
    let params = fit["parameters"].as_object().unwrap();
    for name in ["c", "mu", "alpha", "beta", "f0", "A", "v0", "omega_n"] {
        assert!(params[name]["std_error"].is_number(), "{name}");
        assert!(params[name]["robust_std_error"].is_number(), "{name}");
    }
    // The emitted config is the identified case of (29) itself, value for value (the report
    // and the TOML both print the shortest round-trip decimal), and `oham check` takes it.
    let text = std::fs::read_to_string(&emitted).unwrap();
    let case = oham::config::Config::from_toml(&text, "emitted")
        .unwrap()
        .case;
    let value = |name: &str| params[name]["value_si"].as_f64().unwrap();
    let p = case.params();
    let got = [
        p.c(),
        p.mu(),
        p.alpha(),
        p.beta(),
        p.f0(),
        case.a(),
        case.v0(),
    ];
    for (name, g) in ["c", "mu", "alpha", "beta", "f0", "A", "v0"]
        .iter()
        .zip(got)
    {
        assert_eq!(g, value(name), "{name}\n{text}");
    }
    let check = oham(&["check", emitted.to_str().unwrap()]);
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    // The rig's options do not apply: bad input, exit 2, one line, before any fit runs.
    for args in [
        &["--law", "bingham"][..],
        &["--emit-config", "x.toml", "--mass", "2"][..],
        &["--emit-config", "x.toml", "--current", "1"][..],
    ] {
        let mut all = vec!["identify", cfg.to_str().unwrap()];
        all.extend_from_slice(args);
        let o = oham(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = stderr(&o);
        assert!(
            err.contains(args[args.len() - 2]) && err.lines().count() == 1,
            "{err}"
        );
    }
}
