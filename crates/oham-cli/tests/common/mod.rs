//! What the end-to-end tests share: running the binary, the example configs, a scratch
//! directory. Each test binary uses part of it.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// Run the `oham` binary with `args`.
pub fn oham(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_oham"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// The path of an example config of the `oham` crate.
pub fn example(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../oham/examples")
        .join(name)
        .display()
        .to_string()
}

/// `name` in the scratch directory `dir` (one per test binary), created if needed.
pub fn tmp_in(dir: &str, name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A process's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
