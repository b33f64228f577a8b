//! `contex export GRAPH.ron --format dot|ron|json [-o FILE]`.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, ValueEnum};

use contex::graph::{DotConfig, TaskGraph};

use super::output::{json, print, write_atomic, written_and_next};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Graphviz DOT, nodes coloured by kind and pinned at their position.
    Dot,
    /// The graph file itself, rewritten in canonical form.
    Ron,
    /// A summary: nodes and edges as lists, as `contex world check --json` prints them.
    Json,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// A task-graph file (RON) written by discovery, or a built-in graph (`example`,
    /// `lever-door`).
    graph: String,
    /// What to write.
    #[arg(long, value_enum, default_value_t = Format::Dot)]
    format: Format,
    /// Write here instead of to stdout.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Least DOT drawing scale in inches per m of world; it grows so that no two nodes at
    /// different places are drawn closer than an inch.
    #[arg(long, default_value_t = DotConfig::default().inches_per_m, value_name = "IN_PER_M")]
    scale: f64,
}

pub fn run(a: ExportArgs) -> Result<()> {
    let graph = TaskGraph::resolve(&a.graph)?;
    if !(a.scale.is_finite() && a.scale > 0.0) {
        anyhow::bail!("--scale {}: expected inches per m, finite and > 0", a.scale);
    }
    let text = match a.format {
        Format::Dot => graph.to_dot(&DotConfig {
            inches_per_m: a.scale,
            ..DotConfig::default()
        }),
        Format::Ron => graph.to_ron(),
        Format::Json => json(&graph.summary())?,
    };
    match &a.output {
        Some(path) => {
            write_atomic(path, text.as_bytes())?;
            eprint!("{}", written_and_next([path], Vec::new()));
        }
        None => print(&text),
    }
    Ok(())
}
