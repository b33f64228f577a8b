//! Running the `contex` binary from end-to-end tests, and scratch paths for their files.
//! Each test binary that uses it declares `#[path = "common/cli.rs"] mod cli;`.
#![allow(dead_code)] // each test binary uses its own part

use std::path::PathBuf;
use std::process::{Command, Output};

/// Run the built `contex` binary with `args` and wait for it.
pub fn contex(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_contex"))
        .args(args)
        .output()
        .expect("the contex binary runs")
}

/// Its standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Its standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A path for `name` in the test binary's scratch directory `dir` (created), under cargo's
/// temporary directory for integration tests.
pub fn scratch(dir: &str, name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}
