//! `cargo xtask <task>`: the project's tasks.
//!
//! - `cargo xtask reproduce [--out DIR] [--check]` remakes the paper's §4 numbers and Fig. 5
//!   (see [`reproduce`]); with `--check` it also compares the result with the committed
//!   `docs/reproduction/fig5.json` (see [`check`]).
//! - `cargo xtask help` prints the usage.
//!
//! Every number the tasks print or write is computed by the run, from the workspace's crates;
//! the only hard-coded input is the paper's published coefficients in `data/published.json`.
#![allow(clippy::print_stdout, clippy::print_stderr)] // A binary: it reports to the terminal.

mod check;
mod cli;
mod errata;
mod fits;
mod functional;
mod output;
mod plot;
mod published;
mod reference;
mod report;
mod reproduce;

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match cli::parse(&args) {
        Ok(cli::Task::Help) => {
            println!("{}", cli::USAGE);
            ExitCode::SUCCESS
        }
        Ok(cli::Task::Reproduce(opts)) => match reproduce::run(&opts) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("xtask reproduce: {e}");
                ExitCode::FAILURE
            }
        },
        Err(e) => {
            eprintln!("xtask: {e} (try `cargo xtask help`)");
            ExitCode::from(2)
        }
    }
}
