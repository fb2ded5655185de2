//! The paper's §4 case on [0, 10], solved by DOP853 at rtol = atol = 1e-12, printed as CSV
//! (`t,x,v`, 41 rows for t = 0, 0.25, …, 10, 15 significant digits).
//!
//! `cargo run --release -p oham-reference --example paper_case`
#![allow(clippy::print_stdout, clippy::print_stderr)]

use oham_model::Case;
use oham_reference::{Dop853, Problem, ReferenceError};

fn run() -> Result<String, ReferenceError> {
    let problem = Problem::new(Case::PAPER, 0.0, 10.0)?;
    let solution = Dop853::new(1e-12, 1e-12)?.solve(&problem)?;
    let mut out = String::from("t,x,v\n");
    for k in 0..=40 {
        let t = 0.25 * f64::from(k);
        let s = solution.state_at(t)?;
        out.push_str(&format!("{t},{:.14e},{:.14e}\n", s.x, s.v));
    }
    Ok(out)
}

fn main() {
    match run() {
        Ok(csv) => print!("{csv}"),
        Err(e) => {
            eprintln!("paper_case: {e}");
            std::process::exit(1);
        }
    }
}
