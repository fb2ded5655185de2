//! Evidence for docs/errata.md: (41) re-printed from the published step-1 parameters, and the
//! derived N(z0) compared with (38) as printed, at the paper's parameters.
//!
//! Run: `cargo run -p oham-ansatz --example paper`
#![allow(clippy::print_stdout, clippy::print_stderr)]

use oham_ansatz::nz0::{compare_with_eq38, n_of_z0, shapes};
use oham_ansatz::print::{Format, closed_form};
use oham_ansatz::{Eq40, InitialState, Term, TermSum};
use oham_model::{Case, SgnSeries};

fn main() {
    // §4, step 1: C1..C7, λ, ω as printed before (41).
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
    let a = match Eq40::new(Case::PAPER.params().mu()) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    for v0 in [0.0, 0.1] {
        let st = InitialState { x0: 5.0, v0 };
        match a.closed_form(&st, &p) {
            Ok(ts) => {
                println!("--- (40) with A = 5, v0 = {v0}:");
                print!("{}", closed_form(&ts, Some(1.17), Format::Text, 10));
            }
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(1);
            }
        }
    }
    println!(
        "--- K as the printed bracket of (40) reads, (v0 + (w^2+l^2)/l) A + 3 l C7: {:.10}",
        (0.1 + (1.17f64.powi(2) + p[7] * p[7]) / p[7]) * 5.0 + 3.0 * p[7] * p[6]
    );
    // (41) exactly as printed (its own numbers, not recomputed): initial value and slope
    let (l1, w1, l3) = (0.4221369200, 1.17, 1.2664107600);
    let printed41 = TermSum::from_terms(vec![
        Term::cos(-8.3835528344, 2, -l1, w1),
        Term::cos(5.0, 0, -l1, w1),
        Term::sin(0.4059363155, 2, -l1, w1),
        Term::sin(9.8101433224, 1, -l1, w1),
        Term::sin(-13.8580629241, 0, -l1, w1),
        Term::cos(12.7300955924, 2, -l3, 3.0 * w1),
        Term::cos(-1.0230014969, 1, -l3, 3.0 * w1),
        Term::sin(-8.3640772984, 2, -l3, 3.0 * w1),
        Term::sin(-14.692624846, 1, -l3, 3.0 * w1),
        Term::cos(-15.2775231617, 0, -l3, 0.0),
        Term::cos(15.2775231617, 0, 0.0, w1),
    ]);
    let (x0, dx0, _) = printed41.eval(0.0);
    println!("--- (41) as printed: x(0) = {x0:.10}, x'(0) = {dx0:+.3e} (the problem has v0 = 0.1)");
    let st = InitialState { x0: 5.0, v0: 0.0 };
    if let Ok(ts) = a.closed_form(&st, &p) {
        println!("--- LaTeX:");
        print!("{}", closed_form(&ts, Some(1.17), Format::Latex, 10));
        println!("--- NumPy:");
        print!("{}", closed_form(&ts, Some(1.17), Format::Numpy, 10));
    }
    let (l, w) = (p[7], p[8]);
    let Ok(series) = SgnSeries::new(5) else {
        return;
    };
    println!("--- N(z0) at the paper's parameters, lambda = {l}, omega = {w}, 5 sgn terms:");
    if let Ok(n) = n_of_z0(&Case::PAPER, l, w, series) {
        for s in shapes(&n) {
            let t = n
                .terms()
                .iter()
                .find(|t| t.exponent.re == s.rate && t.exponent.im == s.frequency);
            if let Some(t) = t {
                println!(
                    "  t^{} e^({:+.6} t) freq {:.6}: cos {:+.10}  sin {:+.10}",
                    s.power,
                    s.rate,
                    s.frequency,
                    t.coef.re,
                    0.0 - t.coef.im
                );
            }
        }
    }
    println!("--- (38) as printed vs derived (relative difference > 1e-9):");
    if let Ok(d) = compare_with_eq38(&Case::PAPER, l, w, series, 1e-9) {
        for x in d {
            println!(
                "  rate {:+.6} freq {:.6} {}: derived {:+.10}  printed {:+.10}",
                x.shape.rate,
                x.shape.frequency,
                if x.sine { "sin" } else { "cos" },
                x.derived,
                x.printed
            );
        }
    }
}
