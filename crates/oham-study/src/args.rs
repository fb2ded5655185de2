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
  sweep [--n N] [--seed S] [--out DIR] [--tol T] [--max-fits M] [--part K/N] [--from FILE]...
        [--law paper|bingham|herschel-bulkley] [--ansatz eq40|law:D:N|grid:D:RATES:HARMONICS]
             the robustness sweep: N random dampers (default 200, seed 1) refined by OHAM and
             compared with the reference; writes sweep.jsonl, robustness.md and robustness.svg
             into DIR (default: target/sweep; `--out docs` remakes the committed page).
             --tol, --max-fits: the refined driver's tolerance J/L and fit budget per case
             (default: RefineSettings's).
             --part K/N: run only the cases i = K-1 (mod N), write sweep-K-of-N.jsonl and stop.
             --from FILE: no cases; write the page from JSON lines (e.g. the parts, concatenated).
  convergence [--out DIR] [--quick]
             the convergence study: refined OHAM over ansatz families x tolerances on four cases;
             writes convergence.md, three SVGs and convergence.jsonl into DIR (default:
             target/convergence; `--out docs` remakes the committed page). --quick: the two
             loosest tolerances only.
  help       this message";

pub use oham::reproduction::ReproduceOpts;

/// A parsed command line.
#[derive(Debug, Clone, PartialEq)]
pub enum Task {
    /// `help`, `--help`, `-h` or nothing.
    Help,
    /// `reproduce`.
    Reproduce(ReproduceOpts),
    /// `sweep`.
    Sweep(oham::sweep::SweepOpts),
    /// `convergence`.
    Convergence(oham::convergence::ConvergenceOpts),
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
    /// A flag's value is not valid.
    BadValue {
        flag: &'static str,
        value: String,
        rule: &'static str,
    },
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::UnknownTask(t) => write!(f, "unknown task `{t}`"),
            CliError::UnknownFlag { task, flag } => write!(f, "`{task}` has no flag `{flag}`"),
            CliError::MissingValue(flag) => write!(f, "`{flag}` needs a value"),
            CliError::BadValue { flag, value, rule } => {
                write!(f, "`{flag} {value}`: {rule}")
            }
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
            let root = workspace_root();
            let mut opts = ReproduceOpts {
                out: root.join("target").join("reproduce"),
                check: None,
                published: root.join("data").join("published.json"),
            };
            let committed = root.join("docs").join("reproduction").join("fig5.json");
            let mut it = args[1..].iter();
            while let Some(a) = it.next() {
                match a.as_str() {
                    "--check" => opts.check = Some(committed.clone()),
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
        "sweep" => parse_sweep(&args[1..]).map(Task::Sweep),
        "convergence" => {
            let mut o = oham::convergence::ConvergenceOpts {
                out: workspace_root().join("target").join("convergence"),
                quick: false,
            };
            let mut it = args[1..].iter();
            while let Some(a) = it.next() {
                match a.as_str() {
                    "--quick" => o.quick = true,
                    "--out" => {
                        o.out = PathBuf::from(it.next().ok_or(CliError::MissingValue("--out"))?);
                    }
                    s if s.starts_with("--out=") => o.out = PathBuf::from(&s["--out=".len()..]),
                    other => {
                        return Err(CliError::UnknownFlag {
                            task: "convergence",
                            flag: other.to_string(),
                        });
                    }
                }
            }
            Ok(Task::Convergence(o))
        }
        other => Err(CliError::UnknownTask(other.to_string())),
    }
}

/// `eq40`, `law:DEGREE:TERMS` (the law's own shapes), or `grid:DEGREE:RATES:HARMONICS` with
/// comma-separated lists (`grid:2:1:1,2,3`).
fn parse_ansatz(v: &str) -> Option<oham::config::AnsatzChoice> {
    if v == "eq40" {
        return Some(oham::config::AnsatzChoice::Eq40);
    }
    if let Some(rest) = v.strip_prefix("law:") {
        let (d, n) = rest.split_once(':')?;
        let terms: usize = n.parse().ok()?;
        return (1..=8)
            .contains(&terms)
            .then_some(oham::config::AnsatzChoice::Law {
                degree: d.parse().ok()?,
                terms,
            });
    }
    let mut parts = v.strip_prefix("grid:")?.split(':');
    let degree = parts.next()?.parse().ok()?;
    let rates = parts
        .next()?
        .split(',')
        .map(|r| r.parse().ok())
        .collect::<Option<Vec<f64>>>()?;
    let harmonics = parts
        .next()?
        .split(',')
        .map(|h| h.parse().ok())
        .collect::<Option<Vec<u32>>>()?;
    if parts.next().is_some() {
        return None;
    }
    Some(oham::config::AnsatzChoice::Grid {
        degree,
        rates,
        harmonics,
    })
}

fn parse_sweep(args: &[String]) -> Result<oham::sweep::SweepOpts, CliError> {
    let mut o = oham::sweep::SweepOpts {
        n: 200,
        seed: 1,
        out: workspace_root().join("target").join("sweep"),
        part: None,
        tol: None,
        max_fits: None,
        from: Vec::new(),
        law: oham::sweep::SweepLaw::Paper,
        ansatz: oham::config::AnsatzChoice::Eq40,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let (flag, inline) = match a.split_once('=') {
            Some((f, v)) => (f, Some(v.to_string())),
            None => (a.as_str(), None),
        };
        let flag: &'static str = match flag {
            "--n" => "--n",
            "--seed" => "--seed",
            "--out" => "--out",
            "--tol" => "--tol",
            "--max-fits" => "--max-fits",
            "--part" => "--part",
            "--from" => "--from",
            "--law" => "--law",
            "--ansatz" => "--ansatz",
            other => {
                return Err(CliError::UnknownFlag {
                    task: "sweep",
                    flag: other.to_string(),
                });
            }
        };
        let value = match inline {
            Some(v) => v,
            None => it.next().ok_or(CliError::MissingValue(flag))?.clone(),
        };
        let bad = |rule| CliError::BadValue {
            flag,
            value: value.clone(),
            rule,
        };
        match flag {
            "--n" => {
                o.n = value
                    .parse()
                    .ok()
                    .filter(|&n: &usize| n >= 1)
                    .ok_or_else(|| bad("must be an integer >= 1"))?;
            }
            "--seed" => o.seed = value.parse().map_err(|_| bad("must be an integer >= 0"))?,
            "--ansatz" => {
                o.ansatz = parse_ansatz(&value).ok_or_else(|| {
                    bad("must be eq40, law:DEGREE:TERMS or grid:DEGREE:RATES:HARMONICS, e.g. grid:2:1:1,2,3")
                })?;
            }
            "--law" => {
                o.law = match value.as_str() {
                    "paper" => oham::sweep::SweepLaw::Paper,
                    "bingham" => oham::sweep::SweepLaw::Bingham,
                    "herschel-bulkley" => oham::sweep::SweepLaw::HerschelBulkley,
                    _ => return Err(bad("must be paper, bingham or herschel-bulkley")),
                };
            }
            "--max-fits" => {
                o.max_fits = Some(
                    value
                        .parse()
                        .ok()
                        .filter(|&n: &usize| n >= 1)
                        .ok_or_else(|| bad("must be an integer >= 1"))?,
                );
            }
            "--out" => o.out = PathBuf::from(&value),
            "--from" => o.from.push(PathBuf::from(&value)),
            "--tol" => {
                o.tol = Some(
                    value
                        .parse()
                        .ok()
                        .filter(|t: &f64| t.is_finite() && *t > 0.0)
                        .ok_or_else(|| bad("must be a finite number > 0"))?,
                );
            }
            _ => {
                let part = value
                    .split_once('/')
                    .and_then(|(k, n)| Some((k.parse().ok()?, n.parse().ok()?)))
                    .filter(|&(k, n): &(usize, usize)| n >= 1 && (1..=n).contains(&k))
                    .ok_or_else(|| bad("must be K/N with 1 <= K <= N"))?;
                o.part = Some(part);
            }
        }
    }
    Ok(o)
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
        assert!(o.check.is_some());
        let Ok(Task::Reproduce(o)) = parse(&args(&["reproduce", "--out=y"])) else {
            panic!("expected reproduce");
        };
        assert_eq!(o.out, PathBuf::from("y"));
        assert!(o.check.is_none());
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

    #[test]
    fn parses_sweep_flags() {
        let Ok(Task::Sweep(o)) = parse(&args(&[
            "sweep", "--n", "12", "--seed=5", "--part", "2/3", "--tol", "1e-7", "--from", "a",
            "--from", "b",
        ])) else {
            panic!("expected sweep");
        };
        assert_eq!(
            (o.n, o.seed, o.part, o.tol),
            (12, 5, Some((2, 3)), Some(1e-7))
        );
        assert_eq!(o.from, [PathBuf::from("a"), PathBuf::from("b")]);
        for bad in [
            &["sweep", "--n", "0"][..],
            &["sweep", "--part", "4/3"],
            &["sweep", "--part", "0/3"],
            &["sweep", "--part", "x"],
            &["sweep", "--tol", "-1"],
            &["sweep", "--seed", "-1"],
        ] {
            assert!(
                matches!(parse(&args(bad)), Err(CliError::BadValue { .. })),
                "{bad:?}"
            );
        }
        assert_eq!(
            parse(&args(&["sweep", "--n"])),
            Err(CliError::MissingValue("--n"))
        );
    }
}
