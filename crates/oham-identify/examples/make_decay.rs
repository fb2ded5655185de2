//! Writes the committed free-decay example (`examples/decay/`, `examples/decay.toml`): a
//! record of eq. (29) that sticks, in mm and s, with a header line, a column the config skips
//! and an odd file name.
//!
//! ```sh
//! cargo run -p oham-identify --example make_decay
//! ```
//!
//! The truth ([`truth`]): `ω_n = 2π·1.5 1/s`, `c = 0.04`, `μ = 1.5`, `α = 0.01 1/mm²`,
//! `β = 0.25 mm`, `f0 = 0.1 mm`, `A = 8 mm`, `v0 = 0.5 mm` (`ẋ(0) = v0 ω_n`), sampled every
//! 5 ms for 8 s (1601 samples), with Gaussian noise of 0.02 mm (seed 7) on `x`. The mass comes
//! to rest inside the friction band after a few cycles and stays (the last 4 s are stick).

// An example: it reports the file it wrote.
#![allow(clippy::print_stdout)]

use oham_identify::decay::{DecayParams, synthetic_record};
use oham_model::{Case, Params};
use std::fmt::Write as _;
use std::path::PathBuf;

/// The example's parameters (SI).
fn truth() -> DecayParams {
    let mm = 1e-3;
    DecayParams {
        case: Case::new(
            Params::new(0.04, 1.5, 0.01 / (mm * mm), 0.25 * mm, 0.1 * mm).expect("valid"),
            8.0 * mm,
            0.5 * mm,
        )
        .expect("valid"),
        omega_n: 2.0 * std::f64::consts::PI * 1.5,
    }
}

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples");
    let rec = synthetic_record(&truth(), 0.005, 1601, 0.02e-3, 7).expect("the reference solves");
    let mut text = String::from("time [s], displacement [mm], temperature [C]\n");
    for (i, (t, x)) in rec.t.iter().zip(&rec.x).enumerate() {
        let temp = 21.5 + 0.0005 * i as f64;
        writeln!(text, "{t:.3}, {:.6}, {temp:.2}", x * 1e3).expect("a String");
    }
    std::fs::create_dir_all(dir.join("decay")).expect("create examples/decay");
    let file = dir.join("decay").join("free decay #7 (mm, s).csv");
    std::fs::write(&file, text).expect("write the record");
    println!("wrote {}", file.display());
}
