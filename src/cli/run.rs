//! `contex run [WORLD]`: the main job — explore the world (Simonič 2024, Algorithm 1),
//! learn the walk to the goal with Q(λ) over R runs (Eqs. 12–13), execute the learned greedy
//! policy once more in the world, and write the graph, the learning curve and a summary.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use serde::Serialize;

use contex::dmp::DmpConfig;
use contex::graph::{Discoverer, DotConfig, EdgeId, TaskGraph, WorldHash, WorldId};
use contex::learn::{curve_with_greedy_csv, runs_csv};
use contex::record::{Event, Recorder, Tap, TappedPlant};
use contex::world::schema::WorldDef;
use contex::world::{resolve_world, world_to_ron, Sim};

use super::budget::{tour_s, Budget, BudgetArgs, LearningStopped, Metered, TOURS_PER_RUN};
use super::explore::{discovery_config_for, discovery_failed, keep_partial};
use super::learn::{
    check_counts, curve_by_draw_csv, execute_policy, keep_stopped, learn_observed,
    learning_budget_s, plot, plot_by_draw, q_table_csv, successes_by_draw, summary_text, walk_line,
    Algo, JudgeArg, LearnOutcome, LearnPlan, LearnerArgs, Mode, RewardArg, SequenceGoals,
    WalkReport,
};
use super::output::{json, print, write_atomic, write_kept, written_and_next, Next};
use super::progress::PassProgress;
use super::record::{LearnWatch, RecordArgs};

#[derive(Debug, Args)]
pub struct RunArgs {
    /// A built-in world name (see `contex world list`) or a world file; default: the maze.
    #[arg(default_value = "maze")]
    world: String,
    /// Episodes per learning run.
    #[arg(long, default_value_t = 30)]
    episodes: u32,
    /// Independent learning runs (the paper: 20).
    #[arg(long, default_value_t = 20)]
    runs: u32,
    /// Seed of the sensor noise, the per-episode hidden state and the learner.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Learn in the world (every edge executed by the controller) or on the graph's
    /// recorded transitions.
    #[arg(long, value_enum, default_value = "world")]
    mode: Mode,
    /// The goal reward.
    #[arg(long, value_enum, default_value = "inverse-steps")]
    reward: RewardArg,
    /// The learner: `q-lambda`, `q` (the paper's Eq. 13 alone) or `model` (value iteration
    /// on the counted outcomes); the baselines are `contex learn`'s.
    #[arg(long, value_enum, default_value = "q-lambda")]
    algo: Algo,
    /// Learn a task of the world file (`tasks`: goals to reach in order, e.g. the gearbox's
    /// `shift-up`) instead of reaching the world's goal.
    #[arg(long, value_name = "NAME")]
    task: Option<String>,
    /// What "episodes to converge" asks of the greedy policy.
    #[arg(long, value_enum, default_value = "optimal")]
    judge: JudgeArg,
    /// Write graph.ron, graph.dot, curve.csv, curve.svg, runs.csv, q_table.csv and
    /// summary.json here (default: runs/WORLD-SEED/, or runs/WORLD-TASK-SEED/ with --task).
    #[arg(short, long, value_name = "DIR")]
    output: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    learner: LearnerArgs,
    #[command(flatten)]
    budget: BudgetArgs,
    #[command(flatten)]
    record: RecordArgs,
}

#[derive(Serialize)]
struct Discovered {
    nodes: usize,
    edges: usize,
    kappa: usize,
    targets: usize,
    passes: usize,
    robot_time_s: f64,
}

#[derive(Serialize)]
struct RunSummary {
    world: String,
    discovery: Discovered,
    learning: LearnOutcome,
    /// Leaf skills the world names, trained and added to the graph before learning.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    leaves: Vec<contex::graph::LeafReport>,
    /// The learned policy (run 0's table) executed once more in a fresh episode.
    execution: WalkReport,
    /// Worlds with a per-episode draw (the door's lock): of the R learned policies, how many
    /// reach the goal with the draw forced to "never" and to "always" (locked / unlocked in
    /// every episode); `null` for a world without draws.
    #[serde(skip_serializing_if = "Option::is_none")]
    successes_by_draw: Option<[u32; 2]>,
}

/// Explore `world` and return its task graph.
pub fn explore(world: &WorldDef, seed: u64) -> Result<TaskGraph> {
    let (cfg, dmp) = (discovery_config_for(world), DmpConfig::with_basis(30));
    let discovery = Discoverer::new(cfg)?
        .run(&mut Sim::new(world, seed))
        .with_context(|| format!("exploring `{}`", world.name))?;
    Ok(discovery.to_task_graph(world_id(world), &dmp, false)?)
}

fn world_id(world: &WorldDef) -> WorldId {
    WorldId {
        name: world.name.clone(),
        hash: WorldHash::of_ron_text(&world_to_ron(world)),
    }
}

/// [`explore`] within what is left of `budget`, telling `recorder` what discovery does; on
/// failure the graph found so far is written to `partial`.
fn explore_within(
    world: &WorldDef,
    seed: u64,
    budget: &mut Budget,
    partial: &std::path::Path,
    recorder: &mut dyn Recorder,
) -> Result<TaskGraph> {
    let mut cfg = discovery_config_for(world);
    budget.limit(&mut cfg);
    let dmp = DmpConfig::with_basis(30);
    let mut sim = Sim::new(world, seed);
    let (discovery, failed) = Discoverer::new(cfg)?.run_keeping(&mut sim, &mut &mut *recorder);
    budget.spend(discovery.stats.robot_time_s);
    if let Some(error) = failed {
        let saved = keep_partial(&discovery, world_id(world), &dmp, partial);
        return Err(discovery_failed(error, &world.name, saved, budget));
    }
    Ok(discovery.to_task_graph(world_id(world), &dmp, false)?)
}

pub fn run(a: RunArgs) -> Result<()> {
    check_counts(a.runs, a.episodes)?;
    if matches!(a.algo, Algo::ShortestPath | Algo::FlatQ) {
        anyhow::bail!(
            "--algo: `contex run` learns with q-lambda, q or model; run the baselines with `contex learn GRAPH --mode world --algo ...`"
        );
    }
    a.learner.config(a.algo, a.reward)?;
    let (world, _origin) = resolve_world(&a.world)?;
    // One budget over discovery and learning: a discovery's and every episode's worth.
    let mut budget = a
        .budget
        .start(TOURS_PER_RUN * tour_s(&world) + learning_budget_s(&world, a.runs, a.episodes))?;
    // What a cut run keeps goes into the output directory (made when something is kept), or
    // the working folder.
    let keep_in = |name: &str| match &a.output {
        Some(dir) => dir.join(name),
        None => PathBuf::from(format!("{}.{name}", world.name)),
    };
    // One recording over discovery, learning and the final execution.
    let mut sinks = a.record.open()?;
    sinks.world(&world);
    let mut graph = {
        let mut progress = PassProgress::new("explore");
        let partial = match &a.output {
            Some(dir) => dir.join("graph.partial.ron"),
            None => PathBuf::from(format!("{}.partial.ron", world.name)),
        };
        explore_within(
            &world,
            a.seed,
            &mut budget,
            &partial,
            &mut (&mut sinks, &mut progress),
        )?
    };
    let leaves = super::skill::train_world_leaves(&mut graph, &world, a.seed)?;
    let tap = if a.record.is_empty() {
        Tap::off()
    } else {
        let start = sinks.last_stamp();
        Tap::new(Box::new(sinks), start)
    };
    tap.graph(&graph);
    let task = a
        .task
        .as_deref()
        .map(|name| SequenceGoals::new(&graph, &world, name))
        .transpose()?;
    let plan = LearnPlan {
        mode: a.mode,
        algo: a.algo,
        runs: a.runs,
        episodes: a.episodes,
        seed: a.seed,
        reward: a.reward,
        learner: a.learner,
        task: task.clone(),
        judge: a.judge,
    };
    let mut watch = LearnWatch::new(tap.clone(), plan.runs, plan.episodes, "learn");
    let mut metered = Metered::new(&mut watch, &mut budget);
    let learned = learn_observed(&graph, Some(&world), &plan, &tap, &mut metered);
    let spent = metered.spent;
    drop(watch);
    let outcome = match learned {
        Ok(o) => o,
        Err(e) => {
            let (Some(clock), Some(LearningStopped(runs))) = (spent, e.downcast_ref()) else {
                return Err(e.context(format!("learning on the task graph of `{}`", world.name)));
            };
            // The graph is whole: keep it beside what was learned.
            let mut kept = keep_stopped(
                &graph,
                runs,
                plan.runs,
                task.as_ref(),
                &keep_in("runs.partial.csv"),
                Some(&keep_in("q_table.partial.csv")),
            );
            let graph_path = keep_in("graph.ron");
            if write_kept(&graph_path, graph.to_ron().as_bytes()).is_ok() {
                kept.push_str(&format!("; the graph is in {}", graph_path.display()));
            }
            let _ = tap.finish();
            return Err(budget.error(clock, "learning", kept).into());
        }
    };
    // Execute run 0's learned policy once more, in a fresh episode of the world.
    let table = outcome
        .tables
        .first()
        .cloned()
        .context("the learning batch has no run")?;
    tap.event(&Event::Message(
        "executing the learned policy (run 0) in a fresh episode",
    ));
    let (execution, _) = execute_policy(
        &graph,
        &world,
        task.as_ref(),
        &table,
        TappedPlant::new(Sim::new(&world, a.seed ^ 0xE7EC), tap.clone()),
        a.seed,
    )?;
    tap.event(&Event::Message(if execution.success {
        "the learned policy reached the goal"
    } else {
        "the learned policy did not reach the goal"
    }));
    tap.finish()?;
    let successes_by_draw =
        successes_by_draw(&graph, &world, task.as_ref(), &outcome.tables, a.seed)?;
    let summary = RunSummary {
        world: world.name.clone(),
        discovery: Discovered {
            nodes: graph.node_count(),
            edges: graph.edge_count(),
            kappa: graph.kappa(),
            targets: graph.targets().len(),
            passes: graph.statistics.passes as usize,
            robot_time_s: graph.statistics.robot_time_s,
        },
        learning: outcome,
        leaves,
        execution,
        successes_by_draw,
    };
    let mut written = Vec::new();
    let dir = a
        .output
        .clone()
        .unwrap_or_else(|| default_output_dir(&world.name, a.task.as_deref(), a.seed));
    let replaced = dir.join("summary.json").exists();
    {
        let dir = &dir;
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the output directory {}", dir.display()))?;
        let reward = match a.reward {
            RewardArg::InverseSteps => "",
            RewardArg::Constant => ", constant reward",
        };
        let title = match &a.task {
            Some(t) => format!(
                "{}, task {t}: {}, {} mode{reward}",
                world.name,
                a.algo.label(),
                a.mode.label()
            ),
            None => format!(
                "{}: {}, {} mode{reward}",
                world.name,
                a.algo.label(),
                a.mode.label()
            ),
        };
        // The walk run 0's policy took in the final execution, drawn bold in the picture.
        let walk: Vec<EdgeId> = summary.execution.edges.iter().map(|&e| EdgeId(e)).collect();
        let mut files: Vec<(&str, String)> = vec![
            ("graph.ron", graph.to_ron()),
            (
                "graph.dot",
                graph.to_dot_with_walk(&DotConfig::default(), &walk),
            ),
            (
                "curve.csv",
                summary
                    .learning
                    .curve
                    .as_ref()
                    .map(|c| curve_with_greedy_csv(c, summary.learning.greedy_curve.as_ref()))
                    .unwrap_or_default(),
            ),
            (
                "runs.csv",
                summary
                    .learning
                    .runs_record
                    .as_ref()
                    .map(runs_csv)
                    .unwrap_or_default(),
            ),
            (
                "curve.svg",
                plot(&summary.learning, &title).unwrap_or_default(),
            ),
            (
                "q_table.csv",
                q_table_csv(&graph, &summary.learning.tables, task.as_ref()),
            ),
            ("summary.json", json(&summary)?),
        ];
        // A world with a per-episode draw (the door's lock): the curve split by it.
        if let Some(svg) = plot_by_draw(
            &summary.learning,
            &format!("{title}, split by the per-episode draw"),
        ) {
            files.push(("curve-by-draw.svg", svg));
            files.push(("curve-by-draw.csv", curve_by_draw_csv(&summary.learning)));
        }
        for (name, text) in files {
            let path = dir.join(name);
            write_atomic(&path, text.as_bytes())?;
            written.push(path);
        }
    }
    let mut then = vec![Next::new(
        format!(
            "contex learn {} --mode world --runs 5",
            dir.join("graph.ron").display()
        ),
        "learn again on the discovered graph, without exploring",
    )];
    if a.record.is_empty() {
        then.push(Next::new(
            format!(
                "contex run {} --rrd {}",
                a.world,
                dir.join("run.rrd").display()
            ),
            "the same run, recorded for Rerun (--mcap FILE for Foxglove)",
        ));
    }
    let mut guide = String::new();
    if replaced {
        guide.push_str(&format!(
            "replaced the files of an earlier run in {}\n",
            dir.display()
        ));
    }
    guide.push_str(&written_and_next(
        written.iter().chain(a.record.files()),
        then,
    ));
    if a.json {
        print(&json(&summary)?);
        eprint!("{guide}");
    } else {
        let d = &summary.discovery;
        let mut s = format!(
            "{}: discovered {} nodes, {} edges (κ = {}, {} target node(s)) in {} passes, {:.0} s of robot time\n",
            summary.world, d.nodes, d.edges, d.kappa, d.targets, d.passes, d.robot_time_s
        );
        s.push_str(&super::skill::leaf_lines(&summary.leaves));
        s.push_str(&summary_text(&summary.learning));
        let _ = writeln!(
            s,
            "run 0's policy executed in a fresh episode of the world: {}",
            walk_line(&summary.execution)
        );
        if let Some([never, always]) = summary.successes_by_draw {
            let n = summary.learning.runs;
            let _ = writeln!(
                s,
                "learned policies executed with the per-episode draw forced off / on (e.g. the door locked / unlocked): {never}/{n} and {always}/{n} reach the goal"
            );
        }
        s.push_str(&guide);
        print(&s);
    }
    Ok(())
}

/// Where `contex run` writes without `-o`: `runs/WORLD-SEED/`, with the task's name between
/// for `--task`, so that runs of other worlds, tasks or seeds keep their files. Characters
/// other than letters, digits, `-` and `_` in a world file's name become `-`.
fn default_output_dir(world: &str, task: Option<&str>, seed: u64) -> PathBuf {
    let clean = |s: &str| -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                    c
                } else {
                    '-'
                }
            })
            .collect()
    };
    let name = match task {
        Some(t) => format!("{}-{}-{seed}", clean(world), clean(t)),
        None => format!("{}-{seed}", clean(world)),
    };
    PathBuf::from("runs").join(name)
}
