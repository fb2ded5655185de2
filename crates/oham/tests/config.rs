//! The configuration loader: every rule, and random TOML values never panic it.

use oham::config::{Config, FitMode};
use proptest::prelude::*;

const BASE: &str = "[model]\nc = 0.1\nmu = 20.0\nalpha = 1.0\nbeta = 0.1\nf0 = 0.1\nA = 5.0\nv0 = 0.1\n[time]\nt_end = 10.0\n";

fn load(text: &str) -> Result<Config, String> {
    Config::from_toml(text, "test").map_err(|e| e.to_string())
}

#[test]
fn defaults_and_modes() {
    let c = load(BASE).unwrap();
    assert_eq!(c.case.params().mu(), 20.0);
    assert_eq!(c.t_end, 10.0);
    assert!(matches!(c.fit.mode, FitMode::Refine { tol } if tol == oham::config::DEFAULT_TOL));
    assert_eq!(c.fit.ansatz, oham::config::AnsatzChoice::recommended());
    assert_eq!(c.fit.starts, 4);
    let c = load(&format!("{BASE}[fit]\nbreakpoints = [0.0, 3.5, 10.0]\n")).unwrap();
    assert_eq!(c.fit.mode, FitMode::Breakpoints(vec![0.0, 3.5, 10.0]));
    assert_eq!(c.fit.starts, 16);
    let c = load(&format!(
        "{BASE}[fit]\nansatz = {{ degree = 3, rates = [1.0], harmonics = [0, 1, 3] }}\n"
    ))
    .unwrap();
    assert_eq!(
        c.fit.ansatz,
        oham::config::AnsatzChoice::Grid {
            degree: 3,
            rates: vec![1.0],
            harmonics: vec![0, 1, 3]
        }
    );
    let law = |t: &str| load(&format!("{BASE}[fit]\nansatz = {t}\n")).map(|c| c.fit.ansatz);
    use oham::config::AnsatzChoice::Law;
    assert_eq!(
        law("\"law\""),
        Ok(Law {
            degree: 1,
            terms: 2
        })
    );
    assert_eq!(
        law("{ law = { degree = 0, terms = 3 } }"),
        Ok(Law {
            degree: 0,
            terms: 3
        })
    );
    assert_eq!(load(BASE).unwrap().fit.warm_accept, 0.0);
    let w = load(&format!("{BASE}[fit]\nwarm_accept = 1\n")).unwrap();
    assert_eq!(w.fit.warm_accept, 1.0);
    assert_eq!(load(BASE).unwrap().fit.screen, None);
    let sc = load(&format!(
        "{BASE}[fit]\nscreen = {{ iterations = 10, keep = 8 }}\n"
    ))
    .unwrap();
    assert_eq!(
        sc.fit.screen,
        Some(oham_optim::Screen {
            iterations: 10,
            keep: 8
        })
    );
    // Integers are accepted where a number is expected.
    assert_eq!(
        load(&BASE.replace("mu = 20.0", "mu = 20"))
            .unwrap()
            .case
            .params()
            .mu(),
        20.0
    );
}

#[test]
fn each_rule_names_its_field() {
    let bad = [
        (
            format!("{BASE}[fit]\nrefine = 1e-5\nbreakpoints = [0.0, 10.0]\n"),
            "give at most one",
        ),
        (
            format!("{BASE}[fit]\nrefine = -1.0\n"),
            "fit.refine = -1: must be finite and > 0",
        ),
        (
            format!("{BASE}[fit]\nbreakpoints = [0.0, 5.0]\n"),
            "must run from 0 to time.t_end = 10",
        ),
        (
            format!("{BASE}[fit]\ncriterion = \"newton\"\n"),
            "fit.criterion = \"newton\"",
        ),
        (format!("{BASE}[fit]\nansatz = \"grid\"\n"), "fit.ansatz"),
        (
            format!("{BASE}[fit]\nansatz = {{ degree = 9, rates = [1.0], harmonics = [1] }}\n"),
            "fit.ansatz.degree = 9: must be in 0..=8",
        ),
        (
            format!("{BASE}[fit]\nansatz = {{ degree = 2, rates = [-1.0], harmonics = [1] }}\n"),
            "fit.ansatz.rates",
        ),
        (
            format!("{BASE}[fit]\nansatz = {{ degree = 2, rates = [1.0], harmonics = [] }}\n"),
            "fit.ansatz.harmonics",
        ),
        (
            format!(
                "{BASE}[fit]\nansatz = {{ degree = 2, rates = [1.0], harmonics = [1], bogus = 1 }}\n"
            ),
            "bogus",
        ),
        (
            format!(
                "{BASE}[fit]\nansatz = {{ degree = 8, rates = [1.0, 2.0, 3.0], harmonics = [0, 1, 2, 3] }}\n"
            ),
            "builder rejects it",
        ),
        (
            format!("{BASE}[fit]\nansatz = {{ law = {{ degree = 1, terms = 0 }} }}\n"),
            "fit.ansatz.law.terms = 0: must be in 1..=8",
        ),
        (
            format!("{BASE}[fit]\nansatz = {{ law = {{ degree = 1 }} }}\n"),
            "missing field `terms`",
        ),
        (
            format!("{BASE}[fit]\nansatz = {{ law = {{ degree = 8, terms = 8 }} }}\n"),
            "the builder rejects the law's shapes",
        ),
        (
            format!("{BASE}[fit]\nscreen = {{ iterations = 0, keep = 8 }}\n"),
            "fit.screen.iterations = 0: must be >= 1",
        ),
        (
            format!("{BASE}[fit]\nscreen = {{ iterations = 10, keep = -2 }}\n"),
            "fit.screen.keep = -2: must be >= 1",
        ),
        (
            format!("{BASE}[fit]\nscreen = {{ iterations = 10 }}\n"),
            "missing field `keep`",
        ),
        (
            format!("{BASE}[fit]\nwarm_accept = -1.0\n"),
            "fit.warm_accept = -1: must be finite and >= 0",
        ),
        (
            format!("{BASE}[fit]\nbreakpoints = [0.0, 10.0]\nwarm_accept = 1.0\n"),
            "fit.warm_accept = 1: belongs to refined mode",
        ),
        (
            format!("{BASE}[fit]\nstarts = 5000\n"),
            "fit.starts = 5000: must be in 1..=4096",
        ),
        (
            BASE.replace("[model]", "[dimensional]"),
            "unknown field `c`",
        ),
        (
            BASE.replace("beta = 0.1", "beta = -0.5"),
            "model.beta = -0.5: must be >= 0",
        ),
        (
            BASE.replace("t_end = 10.0", "t_end = inf"),
            "time.t_end = inf",
        ),
        (BASE.replace("[time]\nt_end = 10.0\n", ""), "time"),
        ("[time]\nt_end = 1.0\n".to_string(), "give exactly one"),
        (format!("{BASE}[extra]\n"), "extra"),
        ("not toml at all ===".to_string(), "test:"),
    ];
    for (text, needle) in bad {
        let e = load(&text).unwrap_err();
        assert!(e.contains(needle), "{e:?} lacks {needle:?} for\n{text}");
        assert!(!e.contains('\n'), "{e:?}");
    }
}

#[test]
fn the_dimensional_form_scales_by_the_corrected_eq_28() {
    let text = "[dimensional]\nm = 2.0\nc_bar = 8.0\nmu_bar = 100.0\nk = 800.0\nalpha = 0.5\nbeta = 0.05\nf0 = 0.02\nA = 0.8\nv0_bar = 4.0\n[time]\nt_end = 10.0\n";
    let c = load(text).unwrap();
    let p = c.case.params();
    assert_eq!((p.c(), p.mu(), c.case.v0()), (0.1, 5.0, 0.2));
    let e = load(&text.replace("m = 2.0", "m = 0.0")).unwrap_err();
    assert!(e.contains("dimensional.m = 0: must be > 0"), "{e}");
    let e = load(&text.replace("v0_bar = 4.0", "v0_bar = nan")).unwrap_err();
    assert!(e.contains("dimensional.v0_bar = NaN"), "{e}");
}

/// A TOML value of any type, including the awkward floats.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}").replace("NaN", "nan")),
        (-1e6f64..1e6).prop_map(|v| format!("{v:?}")),
        any::<i64>().prop_map(|v| v.to_string()),
        Just("nan".to_string()),
        Just("-inf".to_string()),
        Just("true".to_string()),
        "[a-z]{0,6}".prop_map(|s| format!("\"{s}\"")),
        proptest::collection::vec(-20.0f64..20.0, 0..5).prop_map(|v| format!("{v:?}")),
    ]
}

const KEYS: [&str; 14] = [
    "model.c",
    "model.mu",
    "model.alpha",
    "model.beta",
    "model.f0",
    "model.A",
    "model.v0",
    "time.t_end",
    "fit.refine",
    "fit.breakpoints",
    "fit.starts",
    "fit.criterion",
    "fit.ansatz",
    "model.bogus",
];

proptest! {
    #![proptest_config(oham_testkit::config(10_000, 100_000))]
    /// Any value for any key: the loader returns a config or an error, never panics, and an
    /// accepted config satisfies the rules.
    #[test]
    fn random_values_never_panic_the_loader(key in 0..KEYS.len(), v in value()) {
        let (table, name) = KEYS[key].split_once('.').unwrap();
        let mut text = String::new();
        for t in ["model", "time", "fit"] {
            text += &format!("[{t}]\n");
            for line in BASE.lines().filter(|l| !l.starts_with('[')) {
                let k = line.split('=').next().unwrap().trim();
                let belongs = if t == "time" { k == "t_end" } else { t == "model" && k != "t_end" };
                if belongs && !(t == table && k == name) {
                    text += line;
                    text.push('\n');
                }
            }
            if t == table {
                text += &format!("{name} = {v}\n");
            }
        }
        if let Ok(c) = Config::from_toml(&text, "prop") {
            let p = c.case.params();
            prop_assert!(p.mu() > 0.0 && p.c() >= 0.0 && p.beta() >= 0.0);
            prop_assert!(c.t_end.is_finite() && c.t_end > 0.0);
            prop_assert!((1..=4096).contains(&c.fit.starts));
        }
    }
}

/// A harmonic forcing adds `cos, sin` of `Ω` and `3Ω` to the family's shapes; a grid the
/// builder takes alone (63 shapes) but not with those 4 (67 > `MAX_SHAPES` = 64) is refused
/// when the config is read, naming `fit.ansatz`, not in mid-fit.
#[test]
fn a_forced_grid_is_checked_with_its_harmonics() {
    let big = format!(
        "{BASE}[fit]\nansatz = {{ degree = 8, rates = [1.0], harmonics = [0, 1, 2, 3] }}\n"
    );
    assert!(load(&big).is_ok());
    let forced = format!("{big}[forcing]\nkind = \"harmonic\"\namplitude = 0.5\nfrequency = 1.3\n");
    let e = load(&forced).unwrap_err();
    assert!(e.starts_with("fit.ansatz = "), "{e}");
    assert!(e.contains("harmonics kΩ"), "{e}");
    // Amplitude 0 is no forcing: no harmonics, the grid alone.
    assert!(load(&forced.replace("amplitude = 0.5", "amplitude = 0.0")).is_ok());
}
