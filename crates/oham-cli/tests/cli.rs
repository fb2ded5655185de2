//! The `oham` binary end to end: each command on the example configs, and bad input giving
//! exit code 2 with a one-line message that names the field.

mod common;

use common::{example, oham, stderr, tmp_in};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    tmp_in("oham-cli", name)
}

#[test]
fn check_prints_the_dimensionless_case_and_the_scaling() {
    let o = oham(&["check", &example("dimensional.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    // c = c_bar/(2√(km)) = 8/(2·40) = 0.1; μ = μ̄/ω_n = 100/20 = 5; v0 = 4/20 = 0.2.
    for line in ["c = 0.1", "mu = 5.0", "v0 = 0.2", "omega_n = 20.0"] {
        assert!(out.contains(line), "missing {line:?} in\n{out}");
    }
    for name in ["paper.toml", "stick_slip.toml"] {
        assert!(oham(&["check", &example(name)]).status.success());
    }
    // The speed target's job (docs/performance.md §1) is the SciPy peer's: eq. (40), 64 starts.
    let o = oham(&["check", &example("step1_64.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(
        out.contains("breakpoints [0.0, 3.5]")
            && out.contains("starts = 64, criterion = least-squares")
            && out.contains("ansatz = eq40"),
        "{out}"
    );
}

#[test]
fn check_prints_the_law_and_the_field_dependent_parameters() {
    let o = oham(&["check", &example("herschel_bulkley.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(
        out.contains("law: herschel-bulkley, k = 0.3, m = 2"),
        "{out}"
    );
    let o = oham(&["check", &example("field.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    // eq. (4) at B = 0.6, rate 1.5, from 0.02 (no field) to 0.3 (saturation), computed here
    // independently of the library.
    let e = (-0.6f64 * 1.5).exp();
    let beta = 0.3 + (0.02 - 0.3) * (2.0 * e - e * e);
    let line = out
        .lines()
        .find(|l| l.trim_start().starts_with("beta = "))
        .unwrap();
    let shown: f64 = line.trim_start()["beta = ".len()..].parse().unwrap();
    assert!(
        (shown - beta).abs() <= 4.0 * f64::EPSILON * beta,
        "{shown} vs {beta}"
    );
    assert!(out.contains("law: bingham, c0 = 0.15"), "{out}");
}

#[test]
fn simulate_writes_csv_with_t_end_included_and_json_with_events() {
    let o = oham(&["simulate", &example("paper.toml"), "--dt", "0.3"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "t,x,v,y");
    assert_eq!(lines[1], "0.0,5.0,0.1,0.0");
    // 0, 0.3, …, 9.9, then 10: 34 + 1 samples.
    assert_eq!(lines.len(), 1 + 35);
    assert!(lines[35].starts_with("10.0,"));

    let json = tmp("sim.json");
    let svg = tmp("sim.svg");
    let o = oham(&[
        "simulate",
        &example("stick_slip.toml"),
        "--format",
        "json",
        "--out",
        json.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let kinds: Vec<&str> = v["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["kind"].as_str().unwrap())
        .collect();
    assert_eq!(
        kinds,
        [
            "reversal", "reversal", "stick", "slip", "stick", "slip", "stick", "slip", "stick",
            "slip"
        ]
    );
    assert_eq!(
        v["t"].as_array().unwrap().len(),
        v["x"].as_array().unwrap().len()
    );
    assert!(v["stats"]["accepted_steps"].as_u64().unwrap() > 0);
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
}

#[test]
fn fit_reports_pieces_events_and_errors_against_the_reference() {
    let json = tmp("fit.json");
    let svg = tmp("fit.svg");
    let o = oham(&[
        "fit",
        &example("dimensional.toml"),
        "--out",
        json.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["complete"], true);
    let grid = v["grid"].as_array().unwrap();
    assert!(grid.len() >= 401);
    assert_eq!(grid.last().unwrap().as_f64(), Some(10.0));
    let (x, r) = (
        v["x"].as_array().unwrap(),
        v["reference_x"].as_array().unwrap(),
    );
    let max = oham::reference::Score::of_pairs(
        x.iter()
            .zip(r)
            .map(|(a, b)| (a.as_f64().unwrap(), b.as_f64().unwrap())),
    )
    .max_abs;
    assert_eq!(v["max_abs_error"].as_f64(), Some(max));
    let segs = v["segments"].as_array().unwrap();
    assert!(!segs.is_empty());
    assert_eq!(segs[0]["interval"][0].as_f64(), Some(0.0));
    assert_eq!(segs.last().unwrap()["interval"][1].as_f64(), Some(10.0));
    assert_eq!(v["settings"]["mode"], "refine");
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
}

/// The conservative Duffing example: one period fitted, its period from the closed form,
/// repeated over `[0, 500]` within 1e-6 of the reference; the exports say it is periodic.
#[test]
fn a_conservative_fit_is_one_period_repeated() {
    let json = tmp("fit-duffing.json");
    let o = oham(&[
        "fit",
        &example("duffing.toml"),
        "--out",
        json.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("one period") && out.contains("closed-form"),
        "{out}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["complete"], true);
    assert_eq!(v["t_reached"].as_f64(), Some(500.0));
    let per = &v["period"];
    assert_eq!(per["source"], "closed-form");
    // a = 5, α = 1: m = 25/52, T = 4K(m)/√26.
    let want =
        4.0 * oham::model::system::complete_elliptic_k(25.0 / 52.0).unwrap() / 26.0_f64.sqrt();
    let t = per["period"].as_f64().unwrap();
    assert!(
        (t - want).abs() <= 4.0 * f64::EPSILON * want,
        "{t} vs {want}"
    );
    let segs = v["segments"].as_array().unwrap();
    let end = segs.last().unwrap()["interval"][1].as_f64().unwrap();
    assert!((end - t).abs() <= 1e-12 * t);
    let err = v["max_abs_error"].as_f64().unwrap();
    assert!(err <= 1e-6, "max error {err} on [0, 500]");
    let count = |k: &str| v[k].as_array().unwrap().len();
    assert!(count("events").abs_diff(count("reference_events")) <= 1);
    let text = oham(&["export", json.to_str().unwrap(), "--format", "text"]);
    assert!(text.status.success(), "{}", stderr(&text));
    assert!(String::from_utf8_lossy(&text.stdout).starts_with("periodic with period T = "));
    let py = oham(&["export", json.to_str().unwrap(), "--format", "python"]);
    assert!(String::from_utf8_lossy(&py.stdout).contains("np.mod(t - 0.0, "));
}

/// Every example configuration fits through to its end within 1e-3 of the reference (the
/// issue's target for the refined driver; each example states its own case).
#[test]
fn every_example_fits() {
    for name in [
        "paper.toml",
        "stick_slip.toml",
        "dimensional.toml",
        "grid.toml",
        "herschel_bulkley.toml",
        "field.toml",
    ] {
        let json = tmp(&format!("fit-{name}.json"));
        let o = oham(&[
            "fit",
            &example(name),
            "--out",
            json.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(v["complete"], true, "{name}");
        let err = v["max_abs_error"].as_f64().unwrap();
        assert!(err <= 1e-3, "{name}: max error {err}");
        if name == "paper.toml" {
            // The tool's defaults (issue 13's target): the paper's case within 1e-6.
            assert!(err <= 1e-6, "paper.toml at the defaults: max error {err}");
            assert_eq!(v["settings"]["ansatz"], "grid", "{name}");
        }
        // The approximation sees the reference's events, kind for kind (every law).
        let kinds = |k: &str| -> Vec<String> {
            v[k].as_array()
                .unwrap()
                .iter()
                .map(|e| e["kind"].as_str().unwrap().to_string())
                .collect()
        };
        assert_eq!(kinds("events"), kinds("reference_events"), "{name}");
        let e = oham(&["export", json.to_str().unwrap(), "--format", "mathematica"]);
        assert!(e.status.success(), "{name}: {}", stderr(&e));
    }
}

#[test]
fn bad_laws_exit_2_naming_the_field() {
    let base = "c = 0.1\nmu = 20.0\nalpha = 1.0\nbeta = 0.1\nf0 = 0.1\nA = 5.0\nv0 = 0.1\n";
    let time = "[time]\nt_end = 1.0\n";
    for (label, model, field, want) in [
        (
            "unknown law",
            "law = \"maxwell\"\n",
            "",
            "model.law = \"maxwell\": must be",
        ),
        (
            "bingham without c0",
            "law = \"bingham\"\n",
            "",
            "model.c0 = missing",
        ),
        (
            "paper with c0",
            "c0 = 0.2\n",
            "",
            "model.c0 = 0.2: does not belong",
        ),
        (
            "hb without index",
            "law = \"herschel-bulkley\"\nconsistency = 0.2\n",
            "",
            "model.flow_index = missing",
        ),
        (
            "hb negative consistency",
            "law = \"herschel-bulkley\"\nconsistency = -0.2\nflow_index = 2.0\n",
            "",
            "model.consistency = -0.2: must be >= 0",
        ),
        (
            "hb zero index",
            "law = \"herschel-bulkley\"\nconsistency = 0.2\nflow_index = 0.0\n",
            "",
            "model.flow_index = 0: must be > 0",
        ),
        (
            "negative mass",
            "added_mass = -1.0\n",
            "",
            "model.added_mass = -1: must be >= 0",
        ),
        (
            "beta twice",
            "",
            "[field]\nB = 1.0\nrate = 1.0\nbeta = { zero = 0.1, saturated = 0.3 }\n",
            "model.beta, field.beta = both",
        ),
        (
            "negative field",
            "",
            "[field]\nB = -1.0\nrate = 1.0\n",
            "field.B = -1: must be finite and >= 0",
        ),
    ] {
        let text = format!("[model]\n{base}{model}{field}{time}");
        let path = tmp(&format!("law-{}.toml", label.replace(' ', "-")));
        std::fs::write(&path, text).unwrap();
        let o = oham(&["check", path.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{label}: {}", stderr(&o));
        let e = stderr(&o);
        assert_eq!(e.lines().count(), 1, "{label}: {e}");
        assert!(e.contains(want), "{label}: {e}");
    }
}

#[test]
fn bad_input_exits_2_naming_the_field() {
    let base = "[model]\nc = 0.1\nmu = 20.0\nalpha = 1.0\nbeta = 0.1\nf0 = 0.1\nA = 5.0\nv0 = 0.1\n[time]\nt_end = 10.0\n";
    let cases: [(&str, String, &str); 7] = [
        ("unknown", format!("{base}bogus = 1\n"), "bogus"),
        (
            "negative_mu",
            base.replace("mu = 20.0", "mu = -1.0"),
            "model.mu = -1: must be > 0",
        ),
        (
            "nan",
            base.replace("c = 0.1", "c = nan"),
            "model.c = NaN: must be finite",
        ),
        (
            "t_end",
            base.replace("t_end = 10.0", "t_end = 0.0"),
            "time.t_end = 0",
        ),
        (
            "unordered",
            format!("{base}[fit]\nbreakpoints = [0.0, 5.0, 3.0, 10.0]\n"),
            "fit.breakpoints",
        ),
        ("missing", base.replace("beta = 0.1\n", ""), "beta"),
        (
            "starts",
            format!("{base}[fit]\nstarts = 0\n"),
            "fit.starts = 0",
        ),
    ];
    for (name, text, needle) in cases {
        let path = tmp(&format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        for cmd in ["check", "simulate", "fit"] {
            let o = oham(&[cmd, path.to_str().unwrap()]);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{name}/{cmd}: {err}");
            assert!(
                err.contains(needle),
                "{name}/{cmd}: {err:?} lacks {needle:?}"
            );
            assert_eq!(err.trim_end().lines().count(), 1, "{name}/{cmd}: {err}");
        }
    }
    let o = oham(&["check", "/nonexistent/oham.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/nonexistent/oham.toml"));
    let o = oham(&["simulate", &example("paper.toml"), "--dt=-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--dt = -1"), "{}", stderr(&o));
    for args in [
        &["frobnicate"][..],
        &["simulate"],
        &["fit", "a.toml", "--bogus"],
    ] {
        let o = oham(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert_eq!(
            stderr(&o).trim_end().lines().count(),
            1,
            "{args:?}: {}",
            stderr(&o)
        );
    }
    let o = oham(&["--help"]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("simulate"));
}

/// `oham reproduce` runs the same code as `cargo xtask reproduce`: from the published data
/// built into the program, its `--check` against the committed `fig5.json` passes and the
/// files are written.
#[test]
fn reproduce_checks_against_the_committed_run() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = tmp("reproduce");
    let o = oham(&[
        "reproduce",
        "--out",
        out.to_str().unwrap(),
        "--check",
        root.join("docs/reproduction/fig5.json").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("matches this run within tolerances"),
        "{text}"
    );
    for f in ["fig5.svg", "fig5.csv", "fig5.json", "report.md"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // A missing input is bad input, and named.
    let o = oham(&[
        "reproduce",
        "--out",
        out.to_str().unwrap(),
        "--published",
        "/nonexistent.json",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/nonexistent.json"), "{}", stderr(&o));
}

/// A fit whose last piece is stuck up to t_end: the per-piece error was measured at
/// `a + (b − a)·20/20`, which rounded past t_end and made the reference refuse (exit 1). The
/// report must cover t_end exactly.
#[test]
fn a_fit_ending_stuck_reports_up_to_t_end() {
    let path = tmp("ends_stuck.toml");
    std::fs::write(
        &path,
        "[model]\nc = 0.4\nmu = 3.0\nalpha = 0.7\nbeta = 0.35\nf0 = 0.05\nA = 1.2\nv0 = -0.3\n[time]\nt_end = 15\n",
    )
    .unwrap();
    let json = tmp("ends_stuck.json");
    let o = oham(&[
        "fit",
        path.to_str().unwrap(),
        "--out",
        json.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let segs = v["segments"].as_array().unwrap();
    let last = segs.last().unwrap();
    assert_eq!(last["kind"], "stuck");
    assert_eq!(last["interval"][1].as_f64(), Some(15.0));
    assert_eq!(
        v["grid"].as_array().unwrap().last().unwrap().as_f64(),
        Some(15.0)
    );
    assert!(v["max_abs_error"].as_f64().unwrap() <= 1e-3);
}
