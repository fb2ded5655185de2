//! The closed-form printer: the text form reads back to the same function, and the published
//! step-1 parameters give back (41).

use oham_ansatz::print::{Format, closed_form};
use oham_ansatz::{AnsatzBuilder, Eq40, InitialState, Shape, TermSum, Trig};
use proptest::prelude::*;

/// Evaluates the printed text at `t`.
fn read_back(text: &str, t: f64) -> f64 {
    let body = text.strip_prefix("x(t) = ").expect("starts with x(t) = ");
    let (expr, w) = match body.find("\nw = ") {
        Some(k) => (&body[..k], body[k + 5..].trim().parse::<f64>().unwrap()),
        None => (body, f64::NAN),
    };
    oham_testkit::eval_text(expr, t, w)
}

fn scale(ts: &TermSum, t: f64) -> f64 {
    1.0 + ts
        .terms()
        .iter()
        .map(|x| x.coef.abs() * t.powi(x.power as i32) * (x.exponent.re * t).exp())
        .sum::<f64>()
}

proptest! {
    #![proptest_config(oham_testkit::config(100, 100_000))]

    /// Eq. (40) closed forms print and read back to the same values.
    #[test]
    fn eq40_text_reads_back(c in prop::collection::vec(-20.0..20.0f64, 7), l in 0.05..3.0f64, w in 0.2..4.0f64,
                            x0 in -10.0..10.0f64, v0 in -5.0..5.0f64, t in 0.0..3.5f64) {
        let mut p = c.clone();
        p.push(l);
        p.push(w);
        let ts = Eq40::new(20.0).unwrap().closed_form(&InitialState { x0, v0 }, &p).unwrap();
        let exact = ts.eval(t).0;
        let text10 = closed_form(&ts, Some(w), Format::Text, 10);
        prop_assert!((read_back(&text10, t) - exact).abs() <= 1e-9 * scale(&ts, t), "{text10}");
        let text16 = closed_form(&ts, Some(w), Format::Text, 16);
        prop_assert!((read_back(&text16, t) - exact).abs() <= 1e-13 * scale(&ts, t), "{text16}");
    }

    /// Richer builder forms (other harmonics, undamped and fixed-rate terms) too.
    #[test]
    fn builder_text_reads_back(seed in prop::collection::vec(-5.0..5.0f64, 64), l in 0.1..2.0f64, w in 0.3..3.0f64, t in 0.0..4.0f64) {
        use oham_ansatz::Ansatz;
        let a = AnsatzBuilder::new(20.0)
            .grid(2, &[1.0, 3.0], &[1, 3, 5])
            .shape(Shape::new(0, 0.0, 1, Trig::Cos))
            .shape(Shape::new(0, 0.0, 0, Trig::Cos).with_fixed_rate(20.0))
            .build()
            .unwrap();
        let mut p = seed[..a.n_params()].to_vec();
        let n = p.len();
        p[n - 2] = l;
        p[n - 1] = w;
        let ts = a.closed_form(&InitialState { x0: 1.0, v0: 0.5 }, &p).unwrap();
        let text = closed_form(&ts, Some(w), Format::Text, 16);
        prop_assert!((read_back(&text, t) - ts.eval(t).0).abs() <= 1e-13 * scale(&ts, t), "{text}");
        let text = closed_form(&ts, None, Format::Text, 16);
        prop_assert!((read_back(&text, t) - ts.eval(t).0).abs() <= 1e-12 * scale(&ts, t), "{text}");
    }
}

/// The number printed between `before` and `after`.
fn between(text: &str, before: &str, after: &str) -> f64 {
    let i = text
        .find(before)
        .unwrap_or_else(|| panic!("{before:?} not in {text}"))
        + before.len();
    let j = text[i..].find(after).unwrap() + i;
    text[i..j].trim().parse().unwrap()
}

/// Step 1 of §4: the published C1..C7, λ, ω = 1.17 and A = 5 through Eq40 and the printer give
/// back the numbers of (41). The C's reappear verbatim; the two derived numbers — `(ω/λ)A` and the
/// `t cos 3ωt` coefficient K — agree within what the rounding of the printed λ and C7 (±5e-11)
/// allows, and only with **v0 = 0**: K(v0 = 0.1) misses (41) by 0.1.
#[test]
fn published_step1_reprints_eq41() {
    let p = [
        -8.3835528344,
        0.4059363155,
        9.8101433224,
        12.7300955924,
        -8.3640772984,
        -14.6926248464,
        -15.2775231617,
        0.4221369200,
        1.17,
    ];
    // The numbers above are the project's copy of the published step-1 data, word for word.
    let published = include_str!("../../oham-study/data/published.json");
    for (i, name) in ["C1", "C2", "C3", "C4", "C5", "C6", "C7"]
        .iter()
        .enumerate()
    {
        let entry = format!("\"{name}\": {:.10}", p[i]);
        assert!(
            published.contains(&entry),
            "{entry} not in oham-study/data/published.json"
        );
    }
    for entry in [
        "\"lambda\": 0.4221369200",
        "\"omega\": 1.17,",
        "\"p0\": 5.0,",
    ] {
        assert!(
            published.contains(entry),
            "{entry} not in oham-study/data/published.json"
        );
    }
    let (l, w, c7, a) = (p[7], p[8], p[6], 5.0);
    let eq = Eq40::new(20.0).unwrap();
    let print = |v0: f64| {
        let ts = eq.closed_form(&InitialState { x0: a, v0 }, &p).unwrap();
        closed_form(&ts, Some(w), Format::Text, 10)
    };
    let text = print(0.0);
    for s in [
        "[(-8.3835528344*t^2 + 5.0000000000)*cos(w*t) + (0.4059363155*t^2 + 9.8101433224*t - ",
        ")*sin(w*t)]*exp(-0.4221369200*t)",
        "+ [(12.7300955924*t^2 - ",
        "*t)*cos(3*w*t) + (-8.3640772984*t^2 - 14.6926248464*t)*sin(3*w*t) - 15.2775231617]*exp(-1.2664107600*t)",
        "+ 15.2775231617*cos(w*t)",
        "w = 1.1700000000",
    ] {
        assert!(text.contains(s), "{s:?} not in\n{text}");
    }
    // (41) as printed
    let (q0_41, r1_41) = (13.8580629241, -1.0230014969);
    let q0 = between(&text, "9.8101433224*t - ", ")*sin");
    let r1 = -between(&text, "12.7300955924*t^2 - ", "*t)*cos(3*w*t)");
    // propagated rounding: |∂q0/∂λ| = ωA/λ², |∂K/∂λ| = |A(1 − ω²/λ²) + 3C7|, ∂K/∂C7 = 3λ
    let h = 5e-11;
    let bq = w * a / (l * l) * h + h;
    let bk = (a * (1.0 - w * w / (l * l)) + 3.0 * c7).abs() * h + 3.0 * l * h + h;
    assert!((q0 - q0_41).abs() <= bq, "{q0} vs {q0_41} (bound {bq})");
    assert!((r1 - r1_41).abs() <= bk, "{r1} vs {r1_41} (bound {bk})");
    // with the paper's v0 = 0.1 the coefficient is K + 0.1: not what (41) prints
    let r1_v = -between(&print(0.1), "12.7300955924*t^2 - ", "*t)*cos(3*w*t)");
    assert!((r1_v - (r1 + 0.1)).abs() < 1e-9);
    assert!((r1_v - r1_41).abs() > 0.09);
    // the printed bracket read literally, (v0 + (ω²+λ²)/λ)A + 3λC7, is a third value
    let literal = (0.1 + (w * w + l * l) / l) * a + 3.0 * l * c7;
    assert!((literal - r1_41).abs() > 0.4);
}

/// LaTeX and NumPy forms carry the same numbers in the same order.
#[test]
fn latex_and_numpy_layouts() {
    let p = [1.5, -2.0, 0.25, 3.0, -1.0, 0.5, -4.0, 0.5, 1.2];
    let ts = Eq40::new(20.0)
        .unwrap()
        .closed_form(&InitialState { x0: 2.0, v0: 0.0 }, &p)
        .unwrap();
    let tex = closed_form(&ts, Some(1.2), Format::Latex, 10);
    assert!(
        tex.starts_with(r"\bar{x}(t) = \left[ (1.5000000000 t^2 + 2.0000000000) \cos \omega t"),
        "{tex}"
    );
    assert!(
        tex.contains(r"\sin 3\omega t - 4.0000000000 \right] e^{-1.5000000000 t}"),
        "{tex}"
    );
    assert!(tex.contains(r"+ 4.0000000000 \cos \omega t"), "{tex}");
    let py = closed_form(&ts, Some(1.2), Format::Numpy, 10);
    assert!(py.starts_with("import numpy as np\nw = 1.2000000000\ndef x(t):\n    return ((1.5000000000*t**2 + 2.0000000000)*np.cos(w*t)"), "{py}");
    assert!(py.contains("np.exp(-1.5000000000*t)"), "{py}");
    // python-style power and text-style power differ only in notation
    let txt = closed_form(&ts, Some(1.2), Format::Text, 10);
    assert_eq!(txt.matches("t^2").count(), py.matches("t**2").count());
}

/// (41) exactly as printed (its own numbers) starts with x(0) = 5 and x'(0) = 0 — not the
/// problem's x'(0) = v0 = 0.1.
#[test]
fn printed_eq41_has_zero_initial_slope() {
    use oham_ansatz::Term;
    let (l, w, l3) = (0.4221369200, 1.17, 1.2664107600);
    let f = TermSum::from_terms(vec![
        Term::cos(-8.3835528344, 2, -l, w),
        Term::cos(5.0, 0, -l, w),
        Term::sin(0.4059363155, 2, -l, w),
        Term::sin(9.8101433224, 1, -l, w),
        Term::sin(-13.8580629241, 0, -l, w),
        Term::cos(12.7300955924, 2, -l3, 3.0 * w),
        Term::cos(-1.0230014969, 1, -l3, 3.0 * w),
        Term::sin(-8.3640772984, 2, -l3, 3.0 * w),
        Term::sin(-14.692624846, 1, -l3, 3.0 * w),
        Term::cos(-15.2775231617, 0, -l3, 0.0),
        Term::cos(15.2775231617, 0, 0.0, w),
    ]);
    let (x0, dx0, _) = f.eval(0.0);
    assert!((x0 - 5.0).abs() < 1e-12, "{x0}");
    assert!(dx0.abs() < 1e-9, "x'(0) = {dx0}");
    assert!((dx0 - 0.1).abs() > 0.09);
}
