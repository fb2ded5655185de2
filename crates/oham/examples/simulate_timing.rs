//! The Rust side of the Python package's overhead benchmark (`crates/oham-py/bench/overhead.py`):
//! times `oham::run::simulate` on the paper's case (`t_end = 10`, `dt = 0.005`, DOP853 at
//! `rtol = 1e-10`, the configuration parsed once, outside the clock) and prints the per-call
//! times in seconds as one JSON line.
//!
//! ```sh
//! cargo run --release -p oham --example simulate_timing -- 200
//! ```
#![allow(clippy::print_stdout)] // An example: it reports to the terminal.

use std::hint::black_box;
use std::time::Instant;

fn main() -> Result<(), oham::Error> {
    let repeats: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(100);
    let cfg = oham::config::Config::from_toml(
        "[model]\nc = 0.1\nmu = 20.0\nalpha = 1.0\nbeta = 0.1\nf0 = 0.1\nA = 5.0\nv0 = 0.1\n\
         [time]\nt_end = 10.0\n",
        "paper",
    )?;
    let method = oham::run::Method::Dop853 { rtol: 1e-10 };
    let mut times = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let start = Instant::now();
        let sim = oham::run::simulate(black_box(&cfg), method, 0.005)?;
        times.push(start.elapsed().as_secs_f64());
        black_box(sim);
    }
    let list: Vec<String> = times.iter().map(|t| format!("{t:e}")).collect();
    println!("{{\"seconds\": [{}]}}", list.join(", "));
    Ok(())
}
