//! `cargo xtask <task>`: the project's tasks.
#![allow(clippy::print_stdout, clippy::print_stderr)] // A binary: it reports to the terminal.

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        None | Some("help") | Some("--help") | Some("-h") => {
            println!("usage: cargo xtask <task>\n\ntasks:\n  help       this message");
            ExitCode::SUCCESS
        }
        Some(other) => {
            eprintln!("xtask: unknown task `{other}` (try `cargo xtask help`)");
            ExitCode::from(2)
        }
    }
}
