//! Checks that need an ecosystem's own tool (Graphviz `dot`, the Python `mcap` package, the
//! `rerun` command). Each test binary that uses it declares
//! `#[path = "common/tools.rs"] mod tools;`.
#![allow(dead_code)]

/// Report that `tool` is missing. Under `CI=true` (as `.ci/run` and CI services set it) the
/// test fails here: a CI run whose checks skipped would prove less than it says. Elsewhere
/// the test notes it on stderr and the caller skips the check.
pub fn tool_missing(tool: &str, install: &str) {
    let message = format!("{tool} is missing ({install})");
    if in_ci() {
        panic!("{message}; with CI=true the check must run, not skip");
    }
    eprintln!("skipped: {message}");
}

/// `CI` is set to `true` (or `1`).
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v.eq_ignore_ascii_case("true") || v == "1")
}
