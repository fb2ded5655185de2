//! `cargo xtask <task>`: the project's tasks, thin wrappers over the `oham-study` crate with the
//! same flags as `oham reproduce | sweep | convergence` (one clap definition of each, in
//! `oham_study`), their unset paths rooted at the workspace.
//!
//! - `cargo xtask reproduce [--out DIR] [--check [FILE]] [--published FILE]` remakes the paper's
//!   §4 numbers and Fig. 5 (`oham_study::reproduction`); with `--check` it also compares the
//!   result with the committed `docs/reproduction/fig5.json`.
//! - `cargo xtask sweep [--n N] [--seed S] [--out DIR] [--tol T] [--max-fits M] [--part K/N]
//!   [--from FILE]... [--law LAW] [--ansatz SPEC]` runs the robustness sweep of the refined OHAM
//!   driver over random dampers (`oham_study::sweep`).
//! - `cargo xtask convergence [--out DIR] [--quick]` runs the convergence study
//!   (`oham_study::convergence`).
//! - `cargo xtask help` (or `--help`) prints the usage.
//!
//! Every number the tasks print or write is computed by the run, from the workspace's crates;
//! the only hard-coded input is the paper's published coefficients in
//! `crates/oham-study/data/published.json`.
#![allow(clippy::print_stdout, clippy::print_stderr)] // A binary: it reports to the terminal.

use clap::{Parser, Subcommand};
use oham_study::StudyError;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "cargo xtask",
    about = "The project's tasks (paths default under the workspace root)"
)]
struct Cli {
    #[command(subcommand)]
    task: Task,
}

#[derive(Subcommand)]
enum Task {
    /// Recompute the paper's §4 results and Fig. 5 into DIR [default: target/reproduce].
    Reproduce(oham_study::reproduction::ReproduceOpts),
    /// The robustness sweep [default output: target/sweep; `--out docs` remakes the page].
    Sweep(oham_study::sweep::SweepOpts),
    /// The convergence study [default output: target/convergence].
    Convergence(oham_study::convergence::ConvergenceOpts),
}

/// The workspace root (the parent of this crate's manifest directory).
fn workspace_root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().map(PathBuf::from).unwrap_or(manifest)
}

fn run(task: Task) -> Result<(), (&'static str, StudyError)> {
    let root = workspace_root();
    match task {
        Task::Reproduce(opts) => {
            let opts = opts.with_root(&root);
            let outcome =
                oham_study::reproduction::run(&opts, &mut |line| eprintln!("reproduce: {line}"))
                    .map_err(|e| ("reproduce", e))?;
            print!("{}", outcome.text);
        }
        Task::Sweep(opts) => {
            let opts = opts.with_root(&root);
            let start = std::time::Instant::now();
            let progress = |done: usize, total: usize, failed: usize| {
                eprint!(
                    "{}",
                    oham_study::sweep::progress_line(done, total, failed, start.elapsed())
                );
            };
            oham_study::sweep::run(&opts, &progress).map_err(|e| ("sweep", e))?;
            println!("sweep: wrote {}", opts.out_dir().display());
        }
        Task::Convergence(opts) => {
            let opts = opts.with_root(&root);
            let start = std::time::Instant::now();
            let progress = |done: usize, total: usize| {
                eprint!(
                    "{}",
                    oham_study::convergence::progress_line(done, total, start.elapsed())
                );
            };
            oham_study::convergence::run(&opts, &progress).map_err(|e| ("convergence", e))?;
            println!("convergence: wrote {}", opts.out_dir().display());
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    // `cargo xtask help` as before, beside clap's `--help` and `help`.
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli.task) {
        Ok(()) => ExitCode::SUCCESS,
        Err((task, e)) => {
            eprintln!("xtask {task}: {e}");
            ExitCode::from(if e.is_input() { 2 } else { 1 })
        }
    }
}
