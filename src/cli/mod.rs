//! Argument parsing and the subcommands of the `contex` binary.

mod bench;
pub(crate) mod budget;
mod demo;
mod dmp;
pub(crate) mod explore;
mod export;
mod follow;
mod learn;
mod output;
mod progress;
mod record;
mod render;
mod results;
mod run;
mod skill;
mod world;

use anyhow::Result;
use clap::{Parser, Subcommand};

/// A compliant robot learns contact tasks by itself: constraint-space following, task-graph
/// discovery and Q(λ) over movement primitives (Simonič, Ude & Nemec 2024).
#[derive(Debug, Parser)]
#[command(name = "contex", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
    /// No progress bars on stderr (they are also off when stderr is not a terminal).
    #[arg(long, short, global = true)]
    quiet: bool,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Make, check and list worlds.
    #[command(subcommand)]
    World(world::WorldCommand),
    /// Discover the task graph of a world by wall-following (Simonič 2024, Algorithm 1).
    Explore(explore::ExploreArgs),
    /// Follow the constraint from the world's start in one direction (one CSF pass).
    Follow(follow::FollowArgs),
    /// Cartesian dynamic movement primitives.
    #[command(subcommand)]
    Dmp(dmp::DmpCommand),
    /// Convert a task-graph file to DOT, canonical RON or a JSON summary.
    Export(export::ExportArgs),
    /// Learn which walk through a task graph reaches the goal (Q(λ), Simonič 2024, Eq. 13).
    Learn(learn::LearnArgs),
    /// Explore a world, learn the walk to its goal, and execute it: the main job.
    Run(run::RunArgs),
    /// Reproduce the paper's experiments in simulation; prints docs/RESULTS.md.
    Results(results::ResultsArgs),
    /// Leaf skills: learn (PoWER, REINFORCE, PI²) and execute TFF and force-profile skills.
    #[command(subcommand)]
    Skill(skill::SkillCommand),
    /// Demonstrations from MCAP: import a pose stream as a DMP, replay it in a world.
    #[command(subcommand)]
    Demo(demo::DemoCommand),
    /// How fast this build runs here: controller steps, CDMP fit, discovery, Q(λ).
    Bench(bench::BenchArgs),
}

/// Run one parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    progress::set_quiet(cli.quiet);
    match cli.command {
        Command::World(c) => world::run(c),
        Command::Follow(a) => follow::run(a),
        Command::Explore(a) => explore::run(a),
        Command::Dmp(c) => dmp::run(c),
        Command::Export(a) => export::run(a),
        Command::Learn(a) => learn::run(a),
        Command::Run(a) => run::run(a),
        Command::Results(a) => results::run(a),
        Command::Skill(c) => skill::run(c),
        Command::Demo(c) => demo::run(c),
        Command::Bench(a) => bench::run(a),
    }
}
