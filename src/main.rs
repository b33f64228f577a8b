//! The `contex` command-line tool: worlds, constraint-space following, movement primitives.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line: what went wrong and where, with its causes.
            eprintln!("contex: {e:#}");
            if e.downcast_ref::<cli::explore::NoGoal>().is_some() {
                // Documented in README.md: the task ran, but its graph has no target.
                ExitCode::from(3)
            } else if e.downcast_ref::<cli::budget::Spent>().is_some() {
                // Documented in README.md: a budget ended the run; what it had is written.
                ExitCode::from(4)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
