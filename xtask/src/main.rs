//! `cargo xtask <task>`: the project's tasks, thin wrappers over the `oham` crate.
//!
//! - `cargo xtask reproduce [--out DIR] [--check]` remakes the paper's §4 numbers and Fig. 5
//!   (`oham::reproduction`, the same code as `oham reproduce`); with `--check` it also compares
//!   the result with the committed `docs/reproduction/fig5.json`.
//! - `cargo xtask sweep [--n N] [--seed S] [--out DIR] [--tol T] [--max-fits M] [--part K/N]
//!   [--from FILE]` runs the robustness sweep of the refined OHAM driver over random dampers
//!   (`oham::sweep`).
//! - `cargo xtask convergence [--out DIR] [--quick]` runs the convergence study
//!   (`oham::convergence`).
//! - `cargo xtask help` prints the usage.
//!
//! Every number the tasks print or write is computed by the run, from the workspace's crates;
//! the only hard-coded input is the paper's published coefficients in `data/published.json`.
#![allow(clippy::print_stdout, clippy::print_stderr)] // A binary: it reports to the terminal.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match cli::parse(&args) {
        Ok(cli::Task::Help) => {
            println!("{}", cli::USAGE);
            ExitCode::SUCCESS
        }
        Ok(cli::Task::Reproduce(opts)) => {
            match oham::reproduction::run(&opts, &mut |line| eprintln!("reproduce: {line}")) {
                Ok(outcome) => {
                    print!("{}", outcome.text);
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("xtask {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Ok(cli::Task::Sweep(opts)) => {
            let start = std::time::Instant::now();
            let progress = |done: usize, total: usize, failed: usize| {
                eprint!(
                    "\rsweep: {done}/{total} cases, {failed} failing the target, {:.0} s",
                    start.elapsed().as_secs_f64()
                );
                if done == total {
                    eprintln!();
                }
            };
            match oham::sweep::run(&opts, &progress) {
                Ok(()) => {
                    println!("sweep: wrote {}", opts.out.display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("xtask {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Ok(cli::Task::Convergence(opts)) => {
            let start = std::time::Instant::now();
            let progress = |done: usize, total: usize| {
                eprint!(
                    "\rconvergence: {done}/{total} runs, {:.0} s",
                    start.elapsed().as_secs_f64()
                );
                if done == total {
                    eprintln!();
                }
            };
            match oham::convergence::run(&opts, &progress) {
                Ok(()) => {
                    println!("convergence: wrote {}", opts.out.display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("xtask {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Err(e) => {
            eprintln!("xtask: {e} (try `cargo xtask help`)");
            ExitCode::from(2)
        }
    }
}
