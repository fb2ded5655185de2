//! Hand-rolled argument parsing: a task name and a few flags.

use std::fmt;
use std::path::PathBuf;

/// The usage text of `cargo xtask help`.
pub const USAGE: &str = "\
usage: cargo xtask <task> [options]

tasks:
  reproduce [--out DIR] [--check]
             recompute the paper's §4 results and Fig. 5: reference solutions (DOP853 and RK4),
             the published formulas (41)-(43) as printed, our own OHAM fits; print the tables and
             write fig5.svg, fig5.csv, fig5.json and report.md into DIR (default: target/reproduce).
             --check: also compare with the committed docs/reproduction/fig5.json and fail,
             naming the field, if a value drifted (1e-9 for reference/published, 1e-6 for fits).
  help       this message";

/// Options of `reproduce`.
#[derive(Debug, Clone, PartialEq)]
pub struct ReproduceOpts {
    /// Output directory (default `target/reproduce`, relative to the workspace root).
    pub out: PathBuf,
    /// Compare with the committed outputs.
    pub check: bool,
}

/// A parsed command line.
#[derive(Debug, Clone, PartialEq)]
pub enum Task {
    /// `help`, `--help`, `-h` or nothing.
    Help,
    /// `reproduce`.
    Reproduce(ReproduceOpts),
}

/// A command line that cannot be understood.
#[derive(Debug, Clone, PartialEq)]
pub enum CliError {
    /// A task that does not exist.
    UnknownTask(String),
    /// A flag the task does not take.
    UnknownFlag { task: &'static str, flag: String },
    /// A flag that needs a value got none.
    MissingValue(&'static str),
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::UnknownTask(t) => write!(f, "unknown task `{t}`"),
            CliError::UnknownFlag { task, flag } => write!(f, "`{task}` has no flag `{flag}`"),
            CliError::MissingValue(flag) => write!(f, "`{flag}` needs a value"),
        }
    }
}

/// The workspace root (the parent of this crate's manifest directory).
pub fn workspace_root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().map(PathBuf::from).unwrap_or(manifest)
}

/// Parse the arguments after the program name.
pub fn parse(args: &[String]) -> Result<Task, CliError> {
    let Some(task) = args.first() else {
        return Ok(Task::Help);
    };
    match task.as_str() {
        "help" | "--help" | "-h" => Ok(Task::Help),
        "reproduce" => {
            let mut opts = ReproduceOpts {
                out: workspace_root().join("target").join("reproduce"),
                check: false,
            };
            let mut it = args[1..].iter();
            while let Some(a) = it.next() {
                match a.as_str() {
                    "--check" => opts.check = true,
                    "--out" => {
                        let dir = it.next().ok_or(CliError::MissingValue("--out"))?;
                        opts.out = PathBuf::from(dir);
                    }
                    s if s.starts_with("--out=") => opts.out = PathBuf::from(&s["--out=".len()..]),
                    other => {
                        return Err(CliError::UnknownFlag {
                            task: "reproduce",
                            flag: other.to_string(),
                        });
                    }
                }
            }
            Ok(Task::Reproduce(opts))
        }
        other => Err(CliError::UnknownTask(other.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &[&str]) -> Vec<String> {
        s.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn parses_reproduce_flags() {
        let Ok(Task::Reproduce(o)) = parse(&args(&["reproduce", "--out", "x", "--check"])) else {
            panic!("expected reproduce");
        };
        assert_eq!(o.out, PathBuf::from("x"));
        assert!(o.check);
        let Ok(Task::Reproduce(o)) = parse(&args(&["reproduce", "--out=y"])) else {
            panic!("expected reproduce");
        };
        assert_eq!(o.out, PathBuf::from("y"));
        assert!(!o.check);
    }

    #[test]
    fn rejects_bad_input() {
        assert_eq!(
            parse(&args(&["reproduce", "--bogus"])),
            Err(CliError::UnknownFlag {
                task: "reproduce",
                flag: "--bogus".into()
            })
        );
        assert_eq!(
            parse(&args(&["reproduce", "--out"])),
            Err(CliError::MissingValue("--out"))
        );
        assert_eq!(
            parse(&args(&["frobnicate"])),
            Err(CliError::UnknownTask("frobnicate".into()))
        );
        assert_eq!(parse(&[]), Ok(Task::Help));
    }
}
