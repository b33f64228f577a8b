//! `contex explore`: discover a world's task graph by wall-following (Simonič 2024,
//! Algorithm 1) and write it as RON and DOT.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use serde::Serialize;

use contex::dmp::{DmpConfig, MAX_BASIS, MIN_BASIS};
use contex::graph::{
    Discoverer, Discovery, DiscoveryConfig, DiscoveryError, DotConfig, GraphSummaryEdge,
    GraphSummaryNode, Strategy, WorldHash, WorldId, MAX_KAPPA,
};
use contex::record::Recorder;
use contex::world::schema::WorldDef;
use contex::world::{resolve_world, world_to_ron, Sim};

use super::budget::{tour_s, Budget, BudgetArgs, Clock, TOURS_PER_RUN};
use super::output::{json, print, write_atomic, write_kept, written_and_next, Next};
use super::progress::PassProgress;
use super::record::RecordArgs;

#[derive(Clone, Copy, Debug, ValueEnum)]
pub(super) enum StrategyArg {
    /// Wall-following passes with probing wrenches, one per (node, direction, probe).
    WallFollow,
    /// Algorithm 1's iterations as a hand-on-wall tour (planar slots, kappa 0).
    Tour,
    /// Stop-and-probe: short steps, all directions probed after each.
    StopAndProbe,
}

impl StrategyArg {
    pub(super) fn strategy(self) -> Strategy {
        match self {
            StrategyArg::WallFollow => Strategy::WallFollow,
            StrategyArg::Tour => Strategy::Tour,
            StrategyArg::StopAndProbe => Strategy::StopAndProbe,
        }
    }
}

#[derive(Debug, Args)]
pub struct ExploreArgs {
    /// A built-in world name (see `contex world list`) or a path to a world file.
    world: String,
    /// Write the task graph (complete, loadable) as RON.
    #[arg(short, long, value_name = "GRAPH.ron")]
    output: Option<PathBuf>,
    /// Write the task graph as Graphviz DOT (nodes coloured by kind as in the paper's Fig. 1).
    #[arg(long, value_name = "GRAPH.dot")]
    dot: Option<PathBuf>,
    /// History length κ of the states (default: the world's).
    #[arg(long)]
    kappa: Option<usize>,
    /// Exploration strategy.
    #[arg(long, value_enum, default_value = "wall-follow")]
    strategy: StrategyArg,
    /// Gaussian basis functions per dimension of each edge's CDMP.
    #[arg(long, default_value_t = 30)]
    basis: usize,
    /// Keep each edge's raw path in the RON file (for plots).
    #[arg(long)]
    keep_paths: bool,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Draw the discovered graph over the world's top view as SVG (edges along their paths).
    #[arg(long, value_name = "GRAPH.svg")]
    svg: Option<PathBuf>,
    /// Print machine-readable JSON.
    #[arg(long)]
    json: bool,
    /// Exit 0 even if discovery never saw the goal signal (default: exit code 3, after
    /// writing the graph found).
    #[arg(long)]
    allow_no_goal: bool,
    #[command(flatten)]
    budget: BudgetArgs,
    #[command(flatten)]
    record: RecordArgs,
}

/// Discovery finished without seeing the goal signal: the graph has no target (exit code 3).
#[derive(Debug, thiserror::Error)]
#[error("discovery of `{0}` never saw the goal signal: the graph has no target node (pass --allow-no-goal to accept it)")]
pub struct NoGoal(pub String);

/// Write the graph `discovery` found before it failed to `path`; the sentence the error adds
/// ("; the graph found so far (3 nodes) is in …"), empty when there was nothing to write.
pub fn keep_partial(
    discovery: &Discovery,
    id: WorldId,
    dmp: &DmpConfig,
    path: &std::path::Path,
) -> String {
    match (
        discovery.nodes.is_empty(),
        discovery.to_task_graph(id, dmp, false),
    ) {
        (false, Ok(g)) => write_kept(path, g.to_ron().as_bytes())
            .map(|()| {
                format!(
                    "; the graph found so far ({} nodes) is in {}",
                    g.node_count(),
                    path.display()
                )
            })
            .unwrap_or_default(),
        _ => String::new(),
    }
}

/// The error of a failed discovery of `world`: a spent budget as [`Spent`] (exit code 4),
/// anything else with its cause; `saved` says where the partial graph is.
pub fn discovery_failed(
    error: DiscoveryError,
    world: &str,
    saved: String,
    budget: &Budget,
) -> anyhow::Error {
    let clock = match error {
        DiscoveryError::RobotTimeBudget { .. } => Clock::Robot,
        DiscoveryError::WallTimeBudget { .. } => Clock::Wall,
        error => {
            return anyhow::Error::new(error).context(format!("exploring `{world}`{saved}"));
        }
    };
    let mut spent = budget.error(clock, &format!("discovery of `{world}`"), saved);
    if clock == Clock::Robot {
        // Discovery was given what was left of the command's budget.
        spent.limit_s = budget.robot_s;
    }
    spent.into()
}

/// The discovery configuration a world suggests ([`DiscoveryConfig::for_world`]).
pub fn discovery_config_for(world: &WorldDef) -> DiscoveryConfig {
    DiscoveryConfig::for_world(world)
}

#[derive(Serialize)]
struct ExploreSummary {
    world: String,
    strategy: String,
    kappa: usize,
    nodes: Vec<GraphSummaryNode>,
    edges: Vec<GraphSummaryEdge>,
    passes: usize,
    exploring_passes: usize,
    robot_time_s: f64,
    path_length_m: f64,
    wall_time_ms: f64,
    iterations: usize,
    rest_probes: usize,
    play_m: f64,
    warnings: Vec<String>,
}

pub fn run(a: ExploreArgs) -> Result<()> {
    let (world, _origin) = resolve_world(&a.world)?;
    let mut cfg = discovery_config_for(&world);
    if let Some(k) = a.kappa {
        cfg.kappa = k;
    }
    cfg.strategy = a.strategy.strategy();
    if cfg.kappa > MAX_KAPPA {
        bail!("--kappa {}: expected 0 to {MAX_KAPPA}", cfg.kappa);
    }
    if !(MIN_BASIS..=MAX_BASIS).contains(&a.basis) {
        bail!("--basis {}: expected {MIN_BASIS} to {MAX_BASIS}", a.basis);
    }
    let budget = a.budget.start(TOURS_PER_RUN * tour_s(&world))?;
    budget.limit(&mut cfg);
    let mut sim = Sim::new(&world, a.seed);
    let mut sinks = a.record.open()?;
    sinks.world(&world);
    sinks.push("progress", Box::new(PassProgress::new("explore")));
    let (discovery, failed) = Discoverer::new(cfg)?.run_keeping(&mut sim, &mut sinks);
    let id = WorldId {
        name: world.name.clone(),
        hash: WorldHash::of_ron_text(&world_to_ron(&world)),
    };
    let dmp = DmpConfig::with_basis(a.basis);
    if let Some(error) = failed {
        // Keep what was found: the graph so far beside the output, or in the working folder.
        let partial = a.output.as_ref().map_or_else(
            || PathBuf::from(format!("{}.partial.ron", world.name)),
            |p| p.with_extension("partial.ron"),
        );
        let saved = keep_partial(&discovery, id, &dmp, &partial);
        let _ = sinks.close();
        return Err(discovery_failed(error, &world.name, saved, &budget));
    }
    let graph = discovery.to_task_graph(id.clone(), &dmp, a.keep_paths)?;
    // The recording ends with the graph as written (its real CDMPs and world id).
    let end = sinks.last_stamp();
    sinks.graph(end, &graph);
    sinks.close()?;
    if let Some(path) = &a.svg {
        // The picture draws edges along their recorded paths.
        let with_paths;
        let drawn = if a.keep_paths {
            &graph
        } else {
            with_paths = discovery.to_task_graph(id, &dmp, true)?;
            &with_paths
        };
        let truth = contex::world::truth::ground_truth(&world);
        let svg = super::render::graph_over_world_svg(&world, &truth, drawn);
        write_atomic(path, svg.as_bytes())?;
    }
    if let Some(path) = &a.output {
        write_atomic(path, graph.to_ron().as_bytes())?;
    }
    if let Some(path) = &a.dot {
        write_atomic(path, graph.to_dot(&DotConfig::default()).as_bytes())?;
    }
    let summary = graph.summary();
    let st = &discovery.stats;
    let goal_seen = discovery.places.iter().any(|p| p.goal);
    let mut warnings = Vec::new();
    if !goal_seen {
        warnings
            .push("discovery never saw the goal signal: the graph has no target node".to_string());
    }
    let then = match &a.output {
        Some(ron) => vec![Next::new(
            format!("contex learn {} --mode world --runs 5", ron.display()),
            "learn the walk to the goal on this graph (Q(λ))",
        )],
        None => Vec::new(),
    };
    let files: Vec<&PathBuf> = [&a.output, &a.dot, &a.svg]
        .into_iter()
        .flatten()
        .chain(a.record.files())
        .collect();
    let guide = written_and_next(files, then);
    if a.json {
        eprint!("{guide}");
        print(&json(&ExploreSummary {
            world: world.name.clone(),
            strategy: format!("{:?}", a.strategy),
            kappa: graph.kappa(),
            nodes: summary.nodes,
            edges: summary.edges,
            passes: st.passes,
            exploring_passes: st.exploring_passes,
            robot_time_s: st.robot_time_s,
            path_length_m: st.path_length_m,
            wall_time_ms: st.wall_time_ms,
            iterations: st.iterations,
            rest_probes: st.rest_probes,
            play_m: st.play_m,
            warnings: warnings.clone(),
        })?);
    } else {
        let mut s = format!(
            "{}: {} nodes, {} edges (κ = {}) in {} passes ({} exploring), {:.1} s of robot time, {:.2} m travelled, {:.0} ms wall time\n",
            world.name,
            summary.nodes.len(),
            summary.edges.len(),
            graph.kappa(),
            st.passes,
            st.exploring_passes,
            st.robot_time_s,
            st.path_length_m,
            st.wall_time_ms
        );
        for n in &summary.nodes {
            let p = n.position_m;
            let _ = writeln!(
                s,
                "  node {:>3}  {:<9} ({:.4}, {:.4}, {:.4}) m",
                n.id,
                format!("{:?}", n.kind),
                p[0],
                p[1],
                p[2]
            );
        }
        for w in &warnings {
            let _ = writeln!(s, "warning: {w}");
        }
        s.push_str(&guide);
        print(&s);
    }
    if !goal_seen && !a.allow_no_goal {
        return Err(NoGoal(world.name.clone()).into());
    }
    Ok(())
}
