//! The command-line flags of the studies, defined once: [`ReproduceOpts`], [`SweepOpts`] and
//! [`ConvergenceOpts`] derive `clap::Args`, and both binaries (`oham reproduce | sweep |
//! convergence` and `cargo xtask reproduce | sweep | convergence`) flatten them into their
//! subcommands. This module holds the value parsers the flags share and the default paths.
//!
//! Paths left unset mean the defaults below, relative to the current directory (`oham`) or, via
//! the options' `with_root`, to the workspace root (`cargo xtask`).
//!
//! [`ReproduceOpts`]: crate::reproduction::ReproduceOpts
//! [`SweepOpts`]: crate::sweep::SweepOpts
//! [`ConvergenceOpts`]: crate::convergence::ConvergenceOpts

use std::path::{Path, PathBuf};

/// Default output directory of the reproduction.
pub const REPRODUCE_OUT: &str = "target/reproduce";
/// Default committed `fig5.json` of `reproduce --check`.
pub const COMMITTED_FIG5: &str = "docs/reproduction/fig5.json";
/// Default output directory of the sweep.
pub const SWEEP_OUT: &str = "target/sweep";
/// Default output directory of the convergence study.
pub const CONVERGENCE_OUT: &str = "target/convergence";

/// A progress line for a terminal: back to the line's start (`\r`) to overwrite the previous
/// one, and a newline after the last (`done == total`).
pub fn progress_text(line: std::fmt::Arguments<'_>, done: usize, total: usize) -> String {
    format!("\r{line}{}", if done == total { "\n" } else { "" })
}

/// `path`, or `root/default` if unset.
pub(crate) fn or_default(path: &Option<PathBuf>, root: &Path, default: &str) -> PathBuf {
    path.clone().unwrap_or_else(|| root.join(default))
}

/// An integer `≥ 1`.
pub(crate) fn at_least_one(s: &str) -> Result<usize, String> {
    s.parse()
        .ok()
        .filter(|&n: &usize| n >= 1)
        .ok_or_else(|| "must be an integer >= 1".to_string())
}

/// A finite number `> 0`.
pub(crate) fn positive(s: &str) -> Result<f64, String> {
    s.parse()
        .ok()
        .filter(|t: &f64| t.is_finite() && *t > 0.0)
        .ok_or_else(|| "must be a finite number > 0".to_string())
}

/// `K/N` with `1 ≤ K ≤ N`.
pub(crate) fn part(s: &str) -> Result<(usize, usize), String> {
    s.split_once('/')
        .and_then(|(k, n)| Some((k.parse().ok()?, n.parse().ok()?)))
        .filter(|&(k, n): &(usize, usize)| n >= 1 && (1..=n).contains(&k))
        .ok_or_else(|| "must be K/N with 1 <= K <= N".to_string())
}

/// An ansatz in the compact form of [`oham::config::AnsatzChoice::parse`].
pub(crate) fn ansatz(s: &str) -> Result<oham::config::AnsatzChoice, String> {
    oham::config::AnsatzChoice::parse(s, "--ansatz").map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use crate::convergence::ConvergenceOpts;
    use crate::reproduction::ReproduceOpts;
    use crate::sweep::SweepOpts;
    use clap::Parser;
    use std::path::{Path, PathBuf};

    /// What a binary does with the shared flags: flatten them into a subcommand.
    #[derive(Parser, Debug)]
    enum Task {
        Reproduce(ReproduceOpts),
        Sweep(SweepOpts),
        Convergence(ConvergenceOpts),
    }

    fn parse(args: &[&str]) -> Result<Task, clap::Error> {
        Task::try_parse_from(std::iter::once("xtask").chain(args.iter().copied()))
    }

    #[test]
    fn parses_reproduce_flags() {
        let Ok(Task::Reproduce(o)) = parse(&["reproduce", "--out", "x", "--check"]) else {
            panic!("expected reproduce");
        };
        let o = o.with_root(Path::new("/root"));
        assert_eq!(o.out, Some(PathBuf::from("x")));
        assert_eq!(
            o.check,
            Some(Some(PathBuf::from("/root/docs/reproduction/fig5.json")))
        );
        let Ok(Task::Reproduce(o)) = parse(&["reproduce", "--out=y"]) else {
            panic!("expected reproduce");
        };
        assert_eq!(o.out, Some(PathBuf::from("y")));
        assert!(o.check.is_none());
        let o = o.with_root(Path::new("/root"));
        assert_eq!(o.check, None);
        let Ok(Task::Reproduce(o)) = parse(&["reproduce"]) else {
            panic!("expected reproduce");
        };
        assert_eq!(
            o.with_root(Path::new("/root")).out,
            Some(PathBuf::from("/root/target/reproduce"))
        );
    }

    #[test]
    fn rejects_bad_input() {
        use clap::error::ErrorKind;
        let kind = |a: &[&str]| parse(a).map(|_| ()).unwrap_err().kind();
        assert_eq!(kind(&["reproduce", "--bogus"]), ErrorKind::UnknownArgument);
        assert_eq!(kind(&["reproduce", "--out"]), ErrorKind::InvalidValue);
        assert_eq!(kind(&["frobnicate"]), ErrorKind::InvalidSubcommand);
    }

    #[test]
    fn parses_sweep_flags() {
        let Ok(Task::Sweep(o)) = parse(&[
            "sweep", "--n", "12", "--seed=5", "--part", "2/3", "--tol", "1e-7", "--from", "a",
            "--from", "b",
        ]) else {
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
            &["sweep", "--ansatz", "grid:2"],
            &["sweep", "--law", "newtonian"],
        ] {
            assert!(
                matches!(parse(bad), Err(e) if e.kind() == clap::error::ErrorKind::ValueValidation
                    || e.kind() == clap::error::ErrorKind::InvalidValue
                    || e.kind() == clap::error::ErrorKind::UnknownArgument),
                "{bad:?}"
            );
        }
        assert!(parse(&["sweep", "--n"]).is_err());
    }

    #[test]
    fn sweep_defaults_and_ansatz_forms() {
        let Ok(Task::Sweep(o)) = parse(&["sweep"]) else {
            panic!("expected sweep");
        };
        assert_eq!(
            (o.n, o.seed, o.part, o.tol, o.max_fits),
            (200, 1, None, None, None)
        );
        assert_eq!(o.law, crate::sweep::SweepLaw::Paper);
        assert_eq!(o.ansatz, oham::config::AnsatzChoice::Eq40);
        let Ok(Task::Sweep(o)) = parse(&[
            "sweep",
            "--ansatz",
            "grid:2:1:1,2,3",
            "--law",
            "herschel-bulkley",
        ]) else {
            panic!("expected sweep");
        };
        assert_eq!(o.ansatz, oham::config::AnsatzChoice::recommended());
        assert_eq!(o.law, crate::sweep::SweepLaw::HerschelBulkley);
        let Ok(Task::Sweep(o)) = parse(&["sweep", "--ansatz", "law:1:2"]) else {
            panic!("expected sweep");
        };
        assert_eq!(
            o.ansatz,
            oham::config::AnsatzChoice::Law {
                degree: 1,
                terms: 2
            }
        );
    }

    #[test]
    fn parses_convergence_flags() {
        let Ok(Task::Convergence(o)) = parse(&["convergence", "--quick"]) else {
            panic!("expected convergence");
        };
        assert!(o.quick);
        assert_eq!(
            o.with_root(Path::new("/r")).out,
            Some(PathBuf::from("/r/target/convergence"))
        );
    }
}
