//! `contex world new|check|list`.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};

use contex::world::truth::{ground_truth, summary};
use contex::world::{
    builtin_names, generate_maze, grid_to_world, resolve_world, world_to_ron, MazeSpec,
};

use super::output::{json, print, write_atomic, written_and_next, Next};

#[derive(Debug, Subcommand)]
pub enum WorldCommand {
    /// Generate a world: a random maze, or a maze from a text grid.
    New(NewArgs),
    /// Validate a world (a built-in name or a file) and print its ground-truth topology.
    Check(CheckArgs),
    /// List the built-in worlds.
    List,
    /// Draw a world's top view as SVG: free region, ground-truth nodes, start and goal.
    Render(RenderArgs),
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// A built-in world name (see `contex world list`) or a path to a world file.
    world: String,
    /// Write the SVG here.
    #[arg(short, long, value_name = "FILE.svg")]
    output: PathBuf,
}

#[derive(Debug, Args)]
pub struct NewArgs {
    /// What to generate (only `maze` for now).
    kind: String,
    /// Size in cells, COLSxROWS (e.g. 12x9).
    #[arg(long, default_value = "10x10", value_name = "COLSxROWS")]
    size: String,
    /// Seed of the generator; the same seed writes the same bytes.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Fraction of the remaining interior walls to remove, making cycles (0 = perfect maze).
    #[arg(long, default_value_t = 0.0)]
    loops: f64,
    /// Read the maze from a text grid ('#' wall, anything else free) instead of generating it.
    #[arg(long, value_name = "FILE.txt")]
    grid: Option<PathBuf>,
    /// Cell size in m.
    #[arg(long, default_value_t = 0.1, value_name = "M")]
    cell: f64,
    /// Write the world here instead of to stdout.
    #[arg(short, long, value_name = "FILE.ron")]
    output: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// A built-in world name (see `contex world list`) or a path to a world file.
    world: String,
    /// Print machine-readable JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(cmd: WorldCommand) -> Result<()> {
    match cmd {
        WorldCommand::New(a) => new(a),
        WorldCommand::Check(a) => check(a),
        WorldCommand::Render(a) => {
            let (world, _) = resolve_world(&a.world)?;
            let svg = super::render::world_svg(&world, &ground_truth(&world));
            write_atomic(&a.output, svg.as_bytes())?;
            eprint!("{}", written_and_next([&a.output], Vec::new()));
            Ok(())
        }
        WorldCommand::List => {
            let mut s = String::new();
            for name in builtin_names() {
                let (w, _) = resolve_world(name)?;
                let first = w.description.split(". ").next().unwrap_or("");
                s.push_str(&format!("{name:<12} {first}\n"));
            }
            print(&s);
            Ok(())
        }
    }
}

fn parse_size(s: &str) -> Result<(usize, usize)> {
    let parse = || -> Option<(usize, usize)> {
        let (c, r) = s.split_once(['x', 'X'])?;
        Some((c.trim().parse().ok()?, r.trim().parse().ok()?))
    };
    parse().with_context(|| format!("--size `{s}`: expected COLSxROWS, e.g. 12x9"))
}

fn new(a: NewArgs) -> Result<()> {
    if a.kind != "maze" {
        bail!(
            "cannot generate `{}`: the generator makes `maze` worlds",
            a.kind
        );
    }
    let world = match &a.grid {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            grid_to_world(&text, &path.display().to_string(), a.cell)?
        }
        None => {
            let (cols, rows) = parse_size(&a.size)?;
            generate_maze(&MazeSpec {
                cols,
                rows,
                seed: a.seed,
                loops: a.loops,
                cell_m: a.cell,
            })?
        }
    };
    let text = world_to_ron(&world);
    match &a.output {
        Some(path) => {
            write_atomic(path, text.as_bytes())?;
            let p = path.display();
            eprint!(
                "{}",
                written_and_next(
                    [path],
                    vec![
                        Next::new(
                            format!("contex world check {p}"),
                            "its ground-truth nodes and edges"
                        ),
                        Next::new(
                            format!("contex run {p}"),
                            "explore it, learn the walk to its goal, execute it",
                        ),
                    ],
                )
            );
        }
        None => print(&text),
    }
    Ok(())
}

fn check(a: CheckArgs) -> Result<()> {
    let (world, origin) = resolve_world(&a.world)?;
    let truth = ground_truth(&world);
    let s = summary(&world, &origin, &truth);
    if a.json {
        print(&json(&s)?);
    } else {
        print(&format!("{s}"));
    }
    Ok(())
}
