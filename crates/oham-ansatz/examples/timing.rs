//! A quick, informal timing loop (not a test, not a benchmark harness): nanoseconds per
//! `eval` / `eval_grad` of Eq40 and of the builder's (40), over 0 ≤ s ≤ 3.5.
//!
//! Run: `cargo run --release -p oham-ansatz --example timing`
#![allow(clippy::print_stdout, clippy::print_stderr)]

use oham_ansatz::{Ansatz, AnsatzBuilder, Eq40, InitialState};
use oham_model::Jet;
use std::hint::black_box;
use std::time::Instant;

fn time(name: &str, a: &dyn Ansatz, p: &[f64]) -> Result<(), oham_ansatz::AnsatzError> {
    let st = InitialState { x0: 5.0, v0: 0.1 };
    let n = 400_000;
    let mut g = vec![Jet::default(); a.n_params()];
    let mut acc = 0.0;
    for grad in [false, true] {
        let t0 = Instant::now();
        for k in 0..n {
            let s = 3.5 * (k % 1000) as f64 / 1000.0;
            let j = if grad {
                a.eval_grad(&st, black_box(p), black_box(s), &mut g)?
            } else {
                a.eval(&st, black_box(p), black_box(s))?
            };
            acc += j.memory + g[0].x;
        }
        let ns = t0.elapsed().as_nanos() as f64 / f64::from(n);
        println!(
            "{name:>10} {:>9}: {ns:7.1} ns/call",
            if grad { "eval_grad" } else { "eval" }
        );
    }
    black_box(acc);
    Ok(())
}

fn main() {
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
    let run = || -> Result<(), oham_ansatz::AnsatzError> {
        time("Eq40", &Eq40::new(20.0)?, &p)?;
        time("builder", &AnsatzBuilder::eq40(20.0).build()?, &p)?;
        Ok(())
    };
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
