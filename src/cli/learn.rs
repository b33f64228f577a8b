//! `contex learn GRAPH.ron`: learn which walk through a discovered task graph reaches the
//! goal — Q(λ) (Simonič 2024, Eqs. 12–13), plain Q-learning, the shortest-path baseline or
//! flat Q-learning on a grid — on the graph's recorded transitions or in the world, over R
//! independent runs; learning curve as CSV and SVG.
//!
//! The functions here are shared with `contex run` and `contex results`.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use contex::experiment::{forced_chance, DrawnPlant};
use contex::graph::{
    place_graph, ExecuteConfig, FlatGridConfig, FlatGridEnv, TaskGraph, TransitionCounts, WorldEnv,
    WorldHash, WorldOracle,
};
use contex::learn::{
    bfs_path, curve_with_greedy_csv, dijkstra_path, greedy_walk, plot_bands_svg, replay,
    run_many_observed, runs_csv, Band, BandConfig, BandSeries, ConvergenceSummary, CostKind,
    Environment, EpisodeObserver, GoalIndex, GoalSequence, GraphEnv, GreedyCurve, KnownOutcomes,
    LearningCurve, LearningMetrics, NodeId, OptimalCost, PlotConfig, PolicyCriterion,
    QLambdaConfig, QTable, ReferenceLine, Reward, Runs, RunsConfig, SequenceOracle, StateId, Walk,
    WalkConfig, MAX_EPISODES, MAX_RUNS,
};
use contex::record::{Tap, TappedPlant};
use contex::world::schema::WorldDef;
use contex::world::{load_world, resolve_world, task_goals, world_to_ron, Plant, Sim};

use super::budget::{stopped, tour_s, BudgetArgs, LearningStopped, Metered, TOURS_PER_RUN};
use super::follow::csf_config_for;
use super::output::{json, print, write_atomic, write_kept, written_and_next};
use super::record::{LearnWatch, RecordArgs};

/// Where an episode's transitions come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// The discovered graph's recorded transitions (no robot motion).
    Graph,
    /// The world: every edge executed by the controller, the node reached recognised.
    World,
}

/// Which learner or baseline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algo {
    /// Watkins's Q(λ), λ = 0.9, replacing traces (the paper's learner).
    QLambda,
    /// One-step Q-learning (λ = 0).
    Q,
    /// Model-based: the outcomes of every executed edge counted, and after every episode
    /// the values solved on them by value iteration (`contex::learn::Planning`); ε-greedy
    /// as Q(λ), α and λ unused. Our best learner. Needs `--reward constant`: a model holds
    /// a reward per transition, and 20/k depends on the whole episode.
    Model,
    /// Shortest path (BFS) on the place graph, which ignores hidden state; executed open-loop.
    ShortestPath,
    /// Q(λ) on a grid of the free space without the graph; moves by the impedance controller.
    FlatQ,
}

impl Mode {
    pub fn label(self) -> &'static str {
        match self {
            Mode::Graph => "graph",
            Mode::World => "world",
        }
    }
}

impl Algo {
    pub fn label(self) -> &'static str {
        match self {
            Algo::QLambda => "Q(λ)",
            Algo::Q => "Q (λ = 0)",
            Algo::Model => "value iteration on counted outcomes",
            Algo::ShortestPath => "shortest path",
            Algo::FlatQ => "flat Q(λ) on a grid",
        }
    }
}

/// What "episodes to converge" asks of the greedy policy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum JudgeArg {
    /// Sure to reach the goal and as short on average as the best policy.
    Optimal,
    /// Sure to reach the goal, however long (one policy for a door locked or not).
    Sure,
}

impl JudgeArg {
    fn criterion(self) -> PolicyCriterion {
        match self {
            JudgeArg::Optimal => PolicyCriterion::Optimal,
            JudgeArg::Sure => PolicyCriterion::Sure,
        }
    }

    /// An oracle on a known optimal cost, or on reaching the goal at all.
    fn on_cost(self, optimal: OptimalCost) -> OptimalCost {
        match self {
            JudgeArg::Optimal => optimal,
            JudgeArg::Sure => OptimalCost {
                optimal: f64::MAX,
                ..optimal
            },
        }
    }
}

/// The goal reward.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RewardArg {
    /// 20/k after k steps (the paper's).
    InverseSteps,
    /// 20 whatever the number of steps (γ alone prefers short walks).
    Constant,
}

/// The learner's parameters; each defaults to the paper's value (Simonič 2024) where it gives
/// one ([`QLambdaConfig::default`]).
#[derive(Clone, Copy, Debug, Default, Args)]
pub struct LearnerArgs {
    /// α, the learning rate of Eq. 13, in (0, 1] [default: 0.9, the paper's]
    #[arg(long, value_name = "ALPHA")]
    pub alpha: Option<f64>,
    /// γ, the discount factor, in [0, 1] [default: 0.92, the paper's]
    #[arg(long, value_name = "GAMMA")]
    pub gamma: Option<f64>,
    /// λ, the trace decay, in [0, 1]; `--algo q` forces 0 [default: 0.9]
    #[arg(long, value_name = "LAMBDA")]
    pub lambda: Option<f64>,
    /// ε of Eq. 12, read as the probability of the greedy action, in [0, 1] [default: 0.8,
    /// the paper's]
    #[arg(long, value_name = "EPSILON")]
    pub epsilon: Option<f64>,
    /// Steps after which an episode that has not reached the goal ends [default: 200]
    #[arg(long, value_name = "N")]
    pub max_steps: Option<u32>,
}

/// The learner's parameters as used, in the JSON summary.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct LearnerSummary {
    pub alpha: f64,
    pub gamma: f64,
    pub lambda: f64,
    pub epsilon: f64,
    pub max_steps: u32,
    pub reward: RewardArg,
}

#[derive(Debug, Args)]
pub struct LearnArgs {
    /// A task-graph file (RON) written by `contex explore` or `contex run`, or a built-in
    /// graph (`example`, discovered on the maze; `lever-door`).
    graph: String,
    /// Learn on the graph's recorded transitions or in the world.
    #[arg(long, value_enum, default_value = "graph")]
    mode: Mode,
    /// The learner or baseline.
    #[arg(long, value_enum, default_value = "q-lambda")]
    algo: Algo,
    /// Episodes per run.
    #[arg(long, default_value_t = 30)]
    episodes: u32,
    /// Independent runs (the paper: 20).
    #[arg(long, default_value_t = 20)]
    runs: u32,
    /// Seed of the learner and of the simulated worlds.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The world file the graph was discovered in (built-in worlds are found by name).
    #[arg(long, value_name = "WORLD.ron")]
    world: Option<PathBuf>,
    /// The goal reward.
    #[arg(long, value_enum, default_value = "inverse-steps")]
    reward: RewardArg,
    /// Learn a task of the world file (`tasks`: goals to reach in order, e.g. the gearbox's
    /// `shift-up`) instead of reaching the graph's target.
    #[arg(long, value_name = "NAME")]
    task: Option<String>,
    /// What "episodes to converge" asks of the greedy policy.
    #[arg(long, value_enum, default_value = "optimal")]
    judge: JudgeArg,
    /// Write the learning curve (mean and 70 % band per episode) as CSV.
    #[arg(long, value_name = "FILE.csv")]
    csv: Option<PathBuf>,
    /// Write the learning curve as an SVG plot.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
    /// Write every episode of every run as CSV (`contex::learn::runs_csv`): the episode as
    /// executed, and the greedy policy's verdict and cost after it.
    #[arg(long, value_name = "FILE.csv")]
    runs_csv: Option<PathBuf>,
    /// Write every run's learned Q table as CSV (state, the node it stands for, action, edge,
    /// Q value, greedy or not).
    #[arg(long, value_name = "FILE.csv")]
    q_table: Option<PathBuf>,
    /// Print machine-readable JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    learner: LearnerArgs,
    #[command(flatten)]
    budget: BudgetArgs,
    #[command(flatten)]
    record: RecordArgs,
}

/// `--runs` and `--episodes` within 1 ..= [`MAX_RUNS`] and 1 ..= [`MAX_EPISODES`].
pub fn check_counts(runs: u32, episodes: u32) -> Result<()> {
    for (flag, v, cap) in [
        ("--runs", runs, MAX_RUNS),
        ("--episodes", episodes, MAX_EPISODES),
    ] {
        if !(1..=cap).contains(&v) {
            bail!("{flag} {v}: expected 1 to {cap}");
        }
    }
    Ok(())
}

/// The default robot-time budget of learning in `world`: [`TOURS_PER_RUN`] tours of the
/// world per episode of every run.
pub fn learning_budget_s(world: &WorldDef, runs: u32, episodes: u32) -> f64 {
    TOURS_PER_RUN * tour_s(world) * f64::from(runs) * f64::from(episodes)
}

/// Write what a batch stopped by its budget has learned: every episode as CSV
/// ([`runs_csv`]) to `runs_path`, and every run's Q table to `q_path`. Returns the sentence
/// the error adds ("; 3 of 20 runs … are in …").
pub fn keep_stopped(
    graph: &TaskGraph,
    runs: &Runs,
    planned_runs: u32,
    task: Option<&SequenceGoals>,
    runs_path: &std::path::Path,
    q_path: Option<&std::path::Path>,
) -> String {
    let episodes: usize = runs.runs.iter().map(|r| r.episodes.len()).sum();
    let mut kept = Vec::new();
    if write_kept(runs_path, runs_csv(runs).as_bytes()).is_ok() {
        kept.push(runs_path.display().to_string());
    }
    if let Some(q) = q_path {
        let tables: Vec<QTable> = runs.runs.iter().map(|r| r.table.clone()).collect();
        if write_kept(q, q_table_csv(graph, &tables, task).as_bytes()).is_ok() {
            kept.push(q.display().to_string());
        }
    }
    if kept.is_empty() {
        return String::new();
    }
    format!(
        "; the {episodes} episodes of the {} run(s) begun (of {planned_runs}) are in {}",
        runs.runs.len(),
        kept.join(" and ")
    )
}

/// `path` with `.partial` before its extension: `runs.csv` → `runs.partial.csv`.
pub fn partial_path(path: &std::path::Path) -> PathBuf {
    match path.extension() {
        Some(ext) => path.with_extension(format!("partial.{}", ext.to_string_lossy())),
        None => path.with_extension("partial"),
    }
}

/// What to learn and how.
#[derive(Clone, Debug)]
pub struct LearnPlan {
    pub mode: Mode,
    pub algo: Algo,
    pub runs: u32,
    pub episodes: u32,
    pub seed: u64,
    pub reward: RewardArg,
    /// Parameters given on the command line instead of the defaults.
    pub learner: LearnerArgs,
    /// A goal sequence (a task of the world file) instead of the graph's target.
    pub task: Option<SequenceGoals>,
    /// What "episodes to converge" asks of the greedy policy.
    pub judge: JudgeArg,
}

/// A [`GoalSequence`] over `E`, or why it could not be made.
type TaskResult<E, F> =
    std::result::Result<GoalSequence<E, F>, contex::learn::TaskError<<E as Environment>::Error>>;

/// A task of the world file (`tasks`) over a graph: which learner states satisfy each of
/// its goals, checked on the pose of the node the state stands for
/// ([`contex::world::GoalRegion`]). States are numbered as a world environment over the
/// graph numbers them (nodes, the lost state, the states blocked at a node), which is also
/// the stride of the [`GoalSequence`], so that a table learned on the graph's recorded
/// transitions drives the same task in the world.
#[derive(Clone, Debug)]
pub struct SequenceGoals {
    /// The task's name.
    pub name: String,
    stride: u32,
    /// `member[k][s]`: state s satisfies goal k.
    member: std::sync::Arc<Vec<Vec<bool>>>,
}

impl SequenceGoals {
    /// The goals of `world`'s task `name` on `graph`; an error names a goal no node of the
    /// graph satisfies.
    pub fn new(graph: &TaskGraph, world: &WorldDef, name: &str) -> Result<SequenceGoals> {
        let regions = task_goals(world, name)?;
        let view = graph.to_learn();
        let lever = graph.config().lever_m;
        let stride = 2 * view.nodes.len() as u32 + 1;
        let task = world.tasks.iter().find(|t| t.name == name);
        let mut member = Vec::with_capacity(regions.len());
        for (k, region) in regions.iter().enumerate() {
            let row: Vec<bool> = (0..stride)
                .map(|s| {
                    state_node(&view, s)
                        .and_then(|n| graph.node(contex::graph::NodeId(n)))
                        .is_some_and(|n| region.contains(&n.state.pose, lever))
                })
                .collect();
            if !row.iter().any(|&b| b) {
                let point = task
                    .and_then(|t| t.goals.get(k))
                    .map(|g| format!("{g:?}"))
                    .unwrap_or_default();
                bail!(
                    "task `{name}` of world `{}`: goal {k} ({point}) is at no node of the discovered graph, so the task cannot be learned on it",
                    world.name
                );
            }
            member.push(row);
        }
        Ok(SequenceGoals {
            name: name.to_string(),
            stride,
            member: std::sync::Arc::new(member),
        })
    }

    /// Number of goals.
    pub fn len(&self) -> usize {
        self.member.len()
    }

    /// The inner (world-environment) state of a task state.
    pub fn inner_state(&self, s: u32) -> u32 {
        s % self.stride
    }

    /// The goal a task state waits for (0-based).
    pub fn goal_of(&self, s: u32) -> u32 {
        s / self.stride
    }

    /// `env` wrapped into the task.
    pub fn wrap<E: Environment>(
        &self,
        env: E,
    ) -> TaskResult<E, impl Fn(&E, StateId, GoalIndex) -> bool> {
        let member = self.member.clone();
        let is_goal = move |_: &E, s: StateId, k: GoalIndex| {
            member
                .get(k.0 as usize)
                .and_then(|row| row.get(s.index()))
                .copied()
                .unwrap_or(false)
        };
        GoalSequence::with_stride(env, self.member.len() as u32, self.stride, is_goal)
    }
}

/// The greedy walk after learning, as graph node and edge ids.
#[derive(Clone, Debug, Serialize)]
pub struct WalkReport {
    /// Graph nodes visited, start first (`null` for a node not recognised).
    pub nodes: Vec<Option<u32>>,
    /// Graph edges executed.
    pub edges: Vec<u32>,
    /// Did it complete the task?
    pub success: bool,
    /// Edges, metres and robot time.
    pub edges_count: u32,
    pub length_m: f64,
    pub robot_time_s: f64,
    /// Why it ended.
    pub end: String,
}

/// Everything a learning batch produced.
#[derive(Clone, Debug, Serialize)]
pub struct LearnOutcome {
    pub algo: Algo,
    pub mode: Mode,
    pub runs: u32,
    pub episodes: u32,
    pub seed: u64,
    /// What "episodes to converge" asked of the greedy policy.
    pub judge: JudgeArg,
    /// The learner's parameters (`null` for the shortest-path baseline, which learns nothing).
    pub learner: Option<LearnerSummary>,
    /// The goal sequence learned (a task of the world file), `null` for the graph's target.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub task: Option<String>,
    /// The optimal walk on the κ-history graph, in edges (`null` if the goal is unreachable).
    pub optimal_edges: Option<u32>,
    /// World mode: the fewest edges on average of a policy sure to reach the goal, over the
    /// outcome frequencies seen in the world during learning (all runs) and the recorded
    /// transitions — the optimum "episodes to converge" is judged against
    /// (`contex::graph::WorldOracle`); `null` if no policy is sure, or in graph mode.
    pub optimal_expected_edges: Option<f64>,
    /// Episodes to converge: median and 70 % band over runs.
    pub convergence: Option<ConvergenceSummary>,
    /// Runs whose greedy policy, executed once more after learning (in the world where there
    /// is one), completed the task.
    pub final_successes: u32,
    /// Robot time of all learning episodes of a run, in s, over runs.
    pub robot_time_s: Option<Band>,
    /// Robot time until the episode after which the run converged, in s, over converged runs.
    pub robot_time_to_converge_s: Option<Band>,
    /// Transitions executed in the world during learning, by outcome.
    pub transitions: TransitionCounts,
    /// Run 0's greedy walk after learning.
    pub walk: Option<WalkReport>,
    /// Every run's greedy walk after learning, in run order.
    pub walks: Vec<WalkReport>,
    /// The walk most runs took after learning, and how many took it.
    pub common_walk: Option<CommonWalk>,
    /// The measures comparable with Simonič 2024 beside "optimal and stays so"
    /// (`contex::learn::LearningMetrics`), against the optimum of `optimal_expected_edges`
    /// where there is one, else `optimal_edges` (flat Q-learning: the walk in grid cells).
    pub metrics: Option<LearningMetrics>,
    /// World mode in a world with one per-episode draw (the door locked or not): the
    /// executed cost over the episodes of each draw, [no, yes] (Simonič 2024, Fig. 9 splits
    /// its curves by lock state); `null` elsewhere.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub by_draw: Option<Vec<DrawSplit>>,
    /// The learning curve.
    #[serde(skip)]
    pub curve: Option<LearningCurve>,
    /// The greedy walk's cost per episode, beside the executed cost of `curve`.
    #[serde(skip)]
    pub greedy_curve: Option<GreedyCurve>,
    /// Every run's episodes, for `runs.csv`.
    #[serde(skip)]
    pub runs_record: Option<Runs>,
    /// The optimum the metrics are measured against when it is not the graph's (flat
    /// Q-learning counts grid cells).
    #[serde(skip)]
    metric_optimum: Option<f64>,
    /// Each run's learned table.
    #[serde(skip)]
    pub tables: Vec<contex::learn::QTable>,
}

/// The executed cost over the episodes of one per-episode draw, and episodes to the
/// optimum on average on it.
#[derive(Clone, Debug, Serialize)]
pub struct DrawSplit {
    /// The draw: `true` where the world's `Chance` came true (the door unlocked).
    pub draw: bool,
    /// Episodes of this draw, over all runs.
    pub episodes: u32,
    /// The fewest edges of an episode of this draw that reached the goal, over all runs:
    /// the optimum of this draw as far as the batch shows it (the learner is not told the
    /// draw, so no policy can be optimal for each draw apart).
    pub best_edges: Option<u32>,
    /// The first episode whose mean executed cost over the runs that drew this is within
    /// max(1 edge, 10 %) of `best_edges` (`contex::learn::episodes_to_mean_optimum`).
    pub to_mean_optimum: Option<u32>,
    /// The curve.
    #[serde(skip)]
    pub curve: LearningCurve,
}

/// The batch split by each run's per-episode `draws` (`draws[r][e]` for run r, episode e);
/// `None` if nothing was drawn.
fn split_by_draw(runs: &Runs, draws: &[Vec<bool>], band: &BandConfig) -> Option<Vec<DrawSplit>> {
    if draws.iter().all(Vec::is_empty) {
        return None;
    }
    let mut out = Vec::new();
    for draw in [false, true] {
        let keep = |r: usize, e: usize| draws.get(r).and_then(|d| d.get(e)) == Some(&draw);
        let curve = runs.curve_where(band, keep).ok()?;
        let mut episodes = 0u32;
        let mut best: Option<u32> = None;
        for (r, run) in runs.runs.iter().enumerate() {
            for (e, ep) in run.episodes.iter().enumerate() {
                if keep(r, e) {
                    episodes += 1;
                    if ep.goal_reached() {
                        best = Some(best.map_or(ep.cost.edges, |b| b.min(ep.cost.edges)));
                    }
                }
            }
        }
        let to_mean_optimum = best.and_then(|b| {
            contex::learn::episodes_to_mean_optimum(
                curve.episodes.iter().map(|e| (e.episode, e.edges.mean)),
                f64::from(b),
            )
        });
        out.push(DrawSplit {
            draw,
            episodes,
            best_edges: best,
            to_mean_optimum,
            curve,
        });
    }
    Some(out)
}

/// A walk several runs share.
#[derive(Clone, Debug, Serialize)]
pub struct CommonWalk {
    /// The walk (as the first run that took it walked it).
    pub walk: WalkReport,
    /// Runs whose greedy walk visited the same nodes by the same edges.
    pub runs: u32,
}

/// The most common of `walks` (same nodes, same edges); among equally common ones the one
/// an earlier run took. `None` for no walks.
pub fn common_walk(walks: &[WalkReport]) -> Option<CommonWalk> {
    let same = |a: &WalkReport, b: &WalkReport| a.nodes == b.nodes && a.edges == b.edges;
    let mut best: Option<(usize, u32)> = None;
    for (i, w) in walks.iter().enumerate() {
        let n = walks.iter().filter(|v| same(v, w)).count() as u32;
        if best.is_none_or(|(_, m)| n > m) {
            best = Some((i, n));
        }
    }
    best.map(|(i, runs)| CommonWalk {
        walk: walks[i].clone(),
        runs,
    })
}

impl LearnOutcome {
    /// The measures of the finished batch and the most common walk.
    fn measure(&mut self) {
        self.common_walk = common_walk(&self.walks);
        let optimum = self
            .metric_optimum
            .or(self.optimal_expected_edges)
            .or(self.optimal_edges.map(f64::from));
        if let (Some(runs), Some(optimal)) = (&self.runs_record, optimum) {
            self.metrics = runs.metrics(optimal, &BandConfig::default()).ok();
        }
    }

    /// The outcome of `plan` before anything was learned: what it is about, no results yet.
    fn before(
        plan: &LearnPlan,
        learner: &QLambdaConfig,
        optimal_edges: Option<u32>,
    ) -> LearnOutcome {
        LearnOutcome {
            algo: plan.algo,
            // Flat Q-learning has no graph to learn on: it always moves the robot.
            mode: if plan.algo == Algo::FlatQ {
                Mode::World
            } else {
                plan.mode
            },
            runs: plan.runs,
            episodes: plan.episodes,
            seed: plan.seed,
            judge: plan.judge,
            learner: (plan.algo != Algo::ShortestPath)
                .then(|| learner_summary(learner, plan.reward)),
            task: plan.task.as_ref().map(|t| t.name.clone()),
            optimal_edges,
            optimal_expected_edges: None,
            convergence: None,
            final_successes: 0,
            robot_time_s: None,
            robot_time_to_converge_s: None,
            transitions: TransitionCounts::default(),
            walk: None,
            walks: Vec::new(),
            common_walk: None,
            metrics: None,
            by_draw: None,
            curve: None,
            greedy_curve: None,
            runs_record: None,
            metric_optimum: None,
            tables: Vec::new(),
        }
    }
}

/// The world a graph belongs to: `--world FILE`, or the built-in world of the graph's name;
/// refused if its hash differs from the graph's.
pub fn world_for(graph: &TaskGraph, file: Option<&PathBuf>, origin: &str) -> Result<WorldDef> {
    let name = &graph.config().world.name;
    let world = match file {
        Some(path) => load_world(path)?,
        None => resolve_world(name).map(|(w, _)| w).with_context(|| {
            format!("{origin}: graph of world `{name}`, which is not built in; pass --world FILE")
        })?,
    };
    let hash = WorldHash::of_ron_text(&world_to_ron(&world));
    let want = graph.config().world.hash;
    if hash != want {
        bail!(
            "{origin}: field `world.hash`: the graph was discovered in world `{name}` with hash {want}, but the world given has hash {hash}; rediscover with `contex explore`, or pass the world file it came from with --world"
        );
    }
    Ok(world)
}

/// The executor settings a world suggests.
pub fn execute_config_for(world: &WorldDef) -> ExecuteConfig {
    ExecuteConfig::from_csf(&csf_config_for(world), world.explore.node_tolerance_m)
}

/// The learner `plan` asks for; an error names the command-line flag of a value out of range.
fn learner_config(plan: &LearnPlan) -> Result<QLambdaConfig> {
    plan.learner.config(plan.algo, plan.reward)
}

impl LearnerArgs {
    /// The configuration of `algo` with these parameters and `reward`; an error names the
    /// command-line flag of a value out of range.
    pub fn config(self, algo: Algo, reward: RewardArg) -> Result<QLambdaConfig> {
        let p = self;
        if algo == Algo::Model && reward == RewardArg::InverseSteps {
            bail!(
                "--algo model: the reward must be --reward constant (the model values reaching \
                 the goal at 20 per transition; 20/k after k steps depends on the whole episode, \
                 which no model of single transitions holds)"
            );
        }
        let base = match algo {
            Algo::Q => QLambdaConfig::q_learning(),
            Algo::Model => QLambdaConfig {
                planning: contex::learn::Planning::ValueIteration,
                ..QLambdaConfig::default()
            },
            _ => QLambdaConfig::default(),
        };
        let mut c = QLambdaConfig {
            reward: match reward {
                RewardArg::InverseSteps => Reward::default(),
                RewardArg::Constant => Reward::Constant { goal_reward: 20.0 },
            },
            learning_rate: p.alpha.unwrap_or(base.learning_rate),
            discount: p.gamma.unwrap_or(base.discount),
            max_steps_per_episode: p.max_steps.unwrap_or(base.max_steps_per_episode),
            ..base
        };
        if algo != Algo::Q {
            c.trace_decay = p.lambda.unwrap_or(base.trace_decay);
        }
        c.exploration.greedy_probability = p.epsilon.unwrap_or(base.exploration.greedy_probability);
        if c.max_steps_per_episode == 0 {
            bail!("--max-steps must be at least 1");
        }
        c.validate().map_err(|e| {
            let flag = match e.field {
                "learning_rate" => "--alpha",
                "discount" => "--gamma",
                "trace_decay" => "--lambda",
                "exploration.greedy_probability" => "--epsilon",
                "max_steps_per_episode" => "--max-steps",
                other => other,
            };
            anyhow::anyhow!("{flag} {}: expected {}", e.value, e.expected)
        })?;
        Ok(c)
    }
}

/// The parameters `config` learns with, for the JSON summary.
fn learner_summary(config: &QLambdaConfig, reward: RewardArg) -> LearnerSummary {
    LearnerSummary {
        alpha: config.learning_rate,
        gamma: config.discount,
        lambda: config.trace_decay,
        epsilon: config.exploration.greedy_probability,
        max_steps: config.max_steps_per_episode,
        reward,
    }
}

/// The seed of run r's simulated world.
fn sim_seed(seed: u64, run: u32) -> u64 {
    seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(u64::from(run).wrapping_mul(0xBF58_476D_1CE4_E5B9))
        ^ 0x5851_F42D_4C95_7F2D
}

/// The fewest edges from the start to any target, and the shortest length, on `env`'s graph.
fn optimal(env: &GraphEnv, targets: &[NodeId]) -> (Option<u32>, Option<f64>) {
    let mut edges: Option<u32> = None;
    let mut length: Option<f64> = None;
    for &t in targets {
        if let Ok(Some(p)) = bfs_path(env.graph(), env.start(), t) {
            let n = p.edges.len() as u32;
            edges = Some(edges.map_or(n, |e| e.min(n)));
        }
        if let Ok(Some(p)) = dijkstra_path(env.graph(), env.start(), t) {
            length = Some(length.map_or(p.length_m, |l| l.min(p.length_m)));
        }
    }
    (edges, length)
}

fn walk_report(
    walk: &Walk,
    node_of: impl Fn(u32) -> Option<u32>,
    edge_of: impl Fn(u32) -> u32,
) -> WalkReport {
    WalkReport {
        nodes: walk.states().iter().map(|s| node_of(s.0)).collect(),
        edges: walk.actions().iter().map(|a| edge_of(a.0)).collect(),
        success: walk.reached_goal(),
        edges_count: walk.cost.edges,
        length_m: walk.cost.length_m,
        robot_time_s: walk.cost.robot_time_s,
        end: format!("{:?}", walk.end),
    }
}

/// The graph node of a world-mode state: a node, the lost state (`None`) or a state blocked
/// at a node (`contex::graph::WorldEnv::blocked_state`, shown as that node).
pub fn state_node(view: &contex::graph::LearnView, s: u32) -> Option<u32> {
    let n = view.nodes.len() as u32;
    let node = if s > n { s - n - 1 } else { s };
    view.graph_node(NodeId(node)).map(|n| n.0)
}

/// Every run's learned table as CSV, one row per (state, action), in state order: what the
/// state stands for (its graph node, and whether it is that node's state or the state blocked
/// there, or the state of an edge that ended at no node: see `WorldEnv`; with a task, the
/// goal it waits for, 0-based), the action's graph edge, its Q value, and whether the action
/// is greedy (its value the state's largest).
pub fn q_table_csv(graph: &TaskGraph, tables: &[QTable], task: Option<&SequenceGoals>) -> String {
    let view = graph.to_learn();
    let n = view.nodes.len() as u32;
    let mut out = String::from("run,state,goal,node,at,action,edge,q,greedy\n");
    for (r, table) in tables.iter().enumerate() {
        let mut states: Vec<StateId> = table.known_states().collect();
        states.sort_unstable();
        for s in states {
            let (goal, inner) = match task {
                Some(t) => (t.goal_of(s.0).to_string(), t.inner_state(s.0)),
                None => (String::new(), s.0),
            };
            let (node, at) = match inner.cmp(&n) {
                std::cmp::Ordering::Less => (state_node(&view, inner), "node"),
                std::cmp::Ordering::Equal => (None, "lost"),
                std::cmp::Ordering::Greater => (state_node(&view, inner), "blocked"),
            };
            let node = node.map_or(String::new(), |v| v.to_string());
            let best = table.max_q(s);
            for (a, q) in table.actions(s).iter().zip(table.values(s)) {
                let edge = view
                    .graph_edge(contex::learn::EdgeId(a.0))
                    .map_or(String::new(), |e| e.0.to_string());
                let _ = writeln!(
                    out,
                    "{r},{},{goal},{node},{at},{},{edge},{q},{}",
                    s.0,
                    a.0,
                    *q == best
                );
            }
        }
    }
    out
}

/// Successes of each table's greedy policy executed once in `world` with its per-episode
/// draws forced to "never" and to "always" ([`forced_chance`]); `None` for a world without
/// draws.
pub fn successes_by_draw(
    graph: &TaskGraph,
    world: &WorldDef,
    goals: Option<&SequenceGoals>,
    tables: &[QTable],
    seed: u64,
) -> Result<Option<[u32; 2]>> {
    let mut out = [0u32; 2];
    for (i, value) in [false, true].into_iter().enumerate() {
        let Some(w) = forced_chance(world, value) else {
            return Ok(None);
        };
        for (r, table) in tables.iter().enumerate() {
            let plant = Sim::new(&w, sim_seed(seed, r as u32) ^ 2);
            let (walk, _) = execute_policy(graph, &w, goals, table, plant, seed)?;
            out[i] += u32::from(walk.success);
        }
    }
    Ok(Some(out))
}

/// Execute `table`'s greedy policy once, in a fresh episode of `world` on `plant`, for the
/// task `goals` (the graph's targets if `None`); the walk as graph nodes and edges, and the
/// transitions by outcome.
pub fn execute_policy<P: Plant>(
    graph: &TaskGraph,
    world: &WorldDef,
    goals: Option<&SequenceGoals>,
    table: &QTable,
    plant: P,
    walk_seed: u64,
) -> Result<(WalkReport, TransitionCounts)> {
    let view = graph.to_learn();
    let mut env = WorldEnv::new(graph.clone(), plant, execute_config_for(world));
    let mut rng = ChaCha8Rng::seed_from_u64(walk_seed);
    let cfg = WalkConfig::default();
    let (walk, counts) = match goals {
        None => {
            let walk = greedy_walk(&mut env, table, &cfg, &mut rng)?;
            (walk, env.counts())
        }
        Some(g) => {
            let mut task = g.wrap(env)?;
            let walk = greedy_walk(&mut task, table, &cfg, &mut rng)?;
            (walk, task.inner().counts())
        }
    };
    Ok((report_walk(&view, goals, &walk), counts))
}

/// `walk` (over world-environment states, or task states of `goals`) as graph nodes and
/// edges.
fn report_walk(
    view: &contex::graph::LearnView,
    goals: Option<&SequenceGoals>,
    walk: &Walk,
) -> WalkReport {
    let inner = |s: u32| goals.map_or(s, |g| g.inner_state(s));
    walk_report(
        walk,
        |s| state_node(view, inner(s)),
        |a| {
            view.graph_edge(contex::learn::EdgeId(a))
                .map_or(u32::MAX, |e| e.0)
        },
    )
}

/// Robot time summaries of a batch: all episodes per run, and up to convergence.
fn robot_times(runs: &Runs) -> (Option<Band>, Option<Band>) {
    let band = BandConfig::default();
    let total: Vec<f64> = runs
        .runs
        .iter()
        .map(|r| r.episodes.iter().map(|e| e.cost.robot_time_s).sum())
        .collect();
    let to_converge: Vec<f64> = runs
        .runs
        .iter()
        .filter_map(|r| {
            let n = r.converged_after()? as usize;
            Some(r.episodes[..n].iter().map(|e| e.cost.robot_time_s).sum())
        })
        .collect();
    (Band::of(&total, &band), Band::of(&to_converge, &band))
}

/// Learn on `graph` (and in `world` where the mode or algorithm needs it).
pub fn learn(
    graph: &TaskGraph,
    world: Option<&WorldDef>,
    plan: &LearnPlan,
) -> Result<LearnOutcome> {
    learn_observed(graph, world, plan, &Tap::off(), &mut ())
}

/// [`learn`], recording the robot's motion in the world into `tap` and telling `observer`
/// about every learning episode.
pub fn learn_observed(
    graph: &TaskGraph,
    world: Option<&WorldDef>,
    plan: &LearnPlan,
    tap: &Tap,
    observer: &mut dyn EpisodeObserver,
) -> Result<LearnOutcome> {
    let mut outcome = match &plan.task {
        Some(goals) => learn_sequence(graph, world, plan, goals, tap, observer)?,
        None => learn_single(graph, world, plan, tap, observer)?,
    };
    outcome.measure();
    Ok(outcome)
}

/// [`learn_observed`] for the graph's targets.
fn learn_single(
    graph: &TaskGraph,
    world: Option<&WorldDef>,
    plan: &LearnPlan,
    tap: &Tap,
    observer: &mut dyn EpisodeObserver,
) -> Result<LearnOutcome> {
    let view = graph.to_learn();
    if view.targets.is_empty() {
        bail!("the task graph has no target node: discovery never saw the goal signal, so there is nothing to learn");
    }
    let model = GraphEnv::with_goals(view.edges.clone(), view.start, &view.targets)?;
    let (optimal_edges, optimal_length) = optimal(&model, &view.targets);
    let needs_world = plan.mode == Mode::World || plan.algo == Algo::FlatQ;
    let world = match (needs_world, world) {
        (true, None) => bail!(
            "{} in {} mode needs the world the graph was discovered in",
            plan.algo.label(),
            plan.mode.label()
        ),
        (_, w) => w,
    };
    let runs_cfg = RunsConfig {
        runs: plan.runs,
        episodes: plan.episodes,
    };
    let learner = learner_config(plan)?;
    let mut rng = ChaCha8Rng::seed_from_u64(plan.seed);
    let judge = plan
        .judge
        .on_cost(OptimalCost::edges(optimal_edges.unwrap_or(u32::MAX)));
    let mut outcome = LearnOutcome::before(plan, &learner, optimal_edges);
    let node_of = |s: u32| state_node(&view, s);
    let edge_of = |a: u32| {
        view.graph_edge(contex::learn::EdgeId(a))
            .map_or(u32::MAX, |e| e.0)
    };
    let band = BandConfig::default();
    match plan.algo {
        Algo::ShortestPath => {
            // The planner sees places and passages, not hidden state.
            let places = place_graph(graph, 1e-6)?;
            let pview = places.to_learn();
            let penv = GraphEnv::with_goals(pview.edges.clone(), pview.start, &pview.targets)?;
            let plan_path = pview
                .targets
                .iter()
                .filter_map(|&t| bfs_path(penv.graph(), penv.start(), t).ok().flatten())
                .min_by_key(|p| p.edges.len());
            let Some(path) = plan_path else {
                bail!("no path to a target on the place graph");
            };
            let actions = path.actions();
            let mut times = Vec::new();
            for r in 0..plan.runs {
                let mut walk_rng = ChaCha8Rng::seed_from_u64(sim_seed(plan.seed, r));
                let walk = match (plan.mode, world) {
                    (Mode::World, Some(w)) => {
                        let mut env = WorldEnv::new(
                            places.clone(),
                            TappedPlant::new(Sim::new(w, sim_seed(plan.seed, r)), tap.clone()),
                            execute_config_for(w),
                        );
                        let walk = replay(&mut env, &actions, &mut walk_rng)?;
                        add_counts(&mut outcome.transitions, env.counts());
                        walk
                    }
                    _ => replay(&mut penv.clone(), &actions, &mut walk_rng)?,
                };
                times.push(walk.cost.robot_time_s);
                let pnode = |s: u32| pview.graph_node(contex::learn::NodeId(s)).map(|n| n.0);
                let pedge = |a: u32| {
                    pview
                        .graph_edge(contex::learn::EdgeId(a))
                        .map_or(u32::MAX, |e| e.0)
                };
                record_walk(&mut outcome, r as usize, &walk, &pnode, &pedge);
            }
            outcome.robot_time_s = Band::of(&times, &band);
        }
        Algo::QLambda | Algo::Q | Algo::Model => match (plan.mode, world) {
            (Mode::Graph, _) => {
                let (runs, mut envs) = run_many_observed(
                    &learner,
                    &runs_cfg,
                    |_| Ok(model.clone()),
                    &mut judge.clone(),
                    observer,
                    &mut rng,
                )
                .map_err(stopped)?;
                finish(&mut outcome, &runs, &band);
                // Execute the learned policy once more: in the world if there is one.
                for (r, run) in runs.runs.iter().enumerate() {
                    let walk = match world {
                        Some(w) => {
                            let mut env = WorldEnv::new(
                                graph.clone(),
                                TappedPlant::new(
                                    Sim::new(w, sim_seed(plan.seed, r as u32) ^ 1),
                                    tap.clone(),
                                ),
                                execute_config_for(w),
                            );
                            greedy_walk(
                                &mut env,
                                &run.table,
                                &WalkConfig::default(),
                                &mut ChaCha8Rng::seed_from_u64(run.seed),
                            )?
                        }
                        None => greedy_walk(
                            &mut envs[r],
                            &run.table,
                            &WalkConfig::default(),
                            &mut ChaCha8Rng::seed_from_u64(run.seed),
                        )?,
                    };
                    record_walk(&mut outcome, r, &walk, &node_of, &edge_of);
                }
            }
            (Mode::World, Some(w)) => {
                let exec = execute_config_for(w);
                // Judged on the outcomes known so far: hidden state can send an edge elsewhere
                // than the recorded graph says (see `WorldOracle`).
                let mut oracle = WorldOracle::new(plan.judge.criterion());
                let seed = plan.seed;
                let (runs, mut envs) = run_many_observed(
                    &learner,
                    &runs_cfg,
                    |r| {
                        Ok(WorldEnv::new(
                            graph.clone(),
                            TappedPlant::new(DrawnPlant::new(w, sim_seed(seed, r.0)), tap.clone()),
                            exec.clone(),
                        ))
                    },
                    &mut oracle,
                    observer,
                    &mut rng,
                )
                .map_err(stopped)?;
                finish(&mut outcome, &runs, &band);
                let draws: Vec<Vec<bool>> = envs
                    .iter()
                    .map(|e| e.plant().inner().draws().to_vec())
                    .collect();
                outcome.by_draw = split_by_draw(&runs, &draws, &band);
                if let Some((first, rest)) = envs.split_first() {
                    let mut all = first.outcome_model();
                    for env in rest {
                        for (s, a, n, c) in env.observed() {
                            all.add_count(s, a, n, c);
                        }
                    }
                    outcome.optimal_expected_edges =
                        all.optimal_cost(contex::learn::StateId(view.start.0));
                }
                for (r, (run, env)) in runs.runs.iter().zip(envs.iter_mut()).enumerate() {
                    add_counts(&mut outcome.transitions, env.counts());
                    let walk = greedy_walk(
                        env,
                        &run.table,
                        &WalkConfig::default(),
                        &mut ChaCha8Rng::seed_from_u64(run.seed),
                    )?;
                    record_walk(&mut outcome, r, &walk, &node_of, &edge_of);
                }
            }
            (Mode::World, None) => unreachable!("checked above"),
        },
        Algo::FlatQ => {
            let Some(w) = world else {
                unreachable!("checked above")
            };
            let cfg = FlatGridConfig {
                directions: w
                    .explore
                    .directions
                    .iter()
                    .copied()
                    .filter(|d| !d.coord.is_rotation())
                    .collect(),
                ..FlatGridConfig::default()
            };
            // Judged by a greedy walk in the world as long as the graph's shortest walk,
            // counted in cells (the graph serves only as the judge, not the learner).
            let cells = optimal_length.map_or(u32::MAX, |l| (l / cfg.cell_m).round() as u32);
            let mut judge = OptimalCost::edges(cells);
            judge.tolerance = 1.0;
            let mut judge = plan.judge.on_cost(judge);
            let seed = plan.seed;
            let (runs, mut envs) = run_many_observed(
                &learner,
                &runs_cfg,
                |r| {
                    FlatGridEnv::new(
                        TappedPlant::new(Sim::new(w, sim_seed(seed, r.0)), tap.clone()),
                        cfg.clone(),
                    )
                },
                &mut judge,
                observer,
                &mut rng,
            )
            .map_err(stopped)?;
            finish(&mut outcome, &runs, &band);
            outcome.metric_optimum = (cells != u32::MAX).then_some(f64::from(cells));
            for (r, (run, env)) in runs.runs.iter().zip(envs.iter_mut()).enumerate() {
                let walk = greedy_walk(
                    env,
                    &run.table,
                    &WalkConfig::default(),
                    &mut ChaCha8Rng::seed_from_u64(run.seed),
                )?;
                record_walk(&mut outcome, r, &walk, &Some, &|a| a);
            }
        }
    }
    Ok(outcome)
}

/// [`learn_observed`] for a goal sequence (`plan.task`): Q(λ) or Q over the task states
/// (node, next goal) of [`GoalSequence`], judged by [`SequenceOracle`]; the shortest-path
/// baseline plans leg by leg on the place graph.
fn learn_sequence(
    graph: &TaskGraph,
    world: Option<&WorldDef>,
    plan: &LearnPlan,
    goals: &SequenceGoals,
    tap: &Tap,
    observer: &mut dyn EpisodeObserver,
) -> Result<LearnOutcome> {
    let Some(w) = world else {
        bail!(
            "the task `{}` is defined by the world file: pass the world the graph was discovered in",
            goals.name
        );
    };
    let view = graph.to_learn();
    // The inner environment's own goal does not matter: the sequence defines the task.
    let model = GraphEnv::new(view.edges.clone(), view.start, view.start)?;
    let optimal = SequenceOracle::optimal_cost(&goals.wrap(model.clone())?);
    let learner = learner_config(plan)?;
    let mut outcome = LearnOutcome::before(plan, &learner, optimal.map(|e| e.round() as u32));
    let runs_cfg = RunsConfig {
        runs: plan.runs,
        episodes: plan.episodes,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(plan.seed);
    let band = BandConfig::default();
    let exec = execute_config_for(w);
    let seed = plan.seed;
    let plant =
        |r: u32, salt: u64| TappedPlant::new(Sim::new(w, sim_seed(seed, r) ^ salt), tap.clone());
    let mut oracle = SequenceOracle {
        criterion: plan.judge.criterion(),
        ..SequenceOracle::default()
    };
    match (plan.algo, plan.mode) {
        (Algo::FlatQ, _) => bail!(
            "{} does not take a goal sequence (--task): its grid states know no graph nodes to check goals on",
            plan.algo.label()
        ),
        (Algo::ShortestPath, _) => {
            let places = place_graph(graph, 1e-6)?;
            let pgoals = SequenceGoals::new(&places, w, &goals.name)?;
            let pview = places.to_learn();
            let actions = sequence_plan(&pview, &pgoals)
                .with_context(|| format!("no walk through the goals of task `{}` on the place graph", goals.name))?;
            let mut times = Vec::new();
            for r in 0..plan.runs {
                let mut walk_rng = ChaCha8Rng::seed_from_u64(sim_seed(seed, r));
                let env = WorldEnv::new(places.clone(), plant(r, 0), exec.clone());
                let mut task = pgoals.wrap(env)?;
                let walk = replay(&mut task, &actions, &mut walk_rng)?;
                add_counts(&mut outcome.transitions, task.inner().counts());
                times.push(walk.cost.robot_time_s);
                record_report(&mut outcome, r as usize, report_walk(&pview, Some(&pgoals), &walk));
            }
            outcome.robot_time_s = Band::of(&times, &band);
        }
        (Algo::QLambda | Algo::Q | Algo::Model, Mode::Graph) => {
            let (runs, _) = run_many_observed(
                &learner,
                &runs_cfg,
                |_| goals.wrap(model.clone()),
                &mut oracle,
                observer,
                &mut rng,
            ).map_err(stopped)?;
            finish(&mut outcome, &runs, &band);
            for (r, run) in runs.runs.iter().enumerate() {
                let (walk, _) =
                    execute_policy(graph, w, Some(goals), &run.table, plant(r as u32, 1), run.seed)?;
                record_report(&mut outcome, r, walk);
            }
        }
        (Algo::QLambda | Algo::Q | Algo::Model, Mode::World) => {
            let (runs, mut envs) = run_many_observed(
                &learner,
                &runs_cfg,
                |r| goals.wrap(WorldEnv::new(graph.clone(), plant(r.0, 0), exec.clone())),
                &mut oracle,
                observer,
                &mut rng,
            ).map_err(stopped)?;
            finish(&mut outcome, &runs, &band);
            if let Some((first, rest)) = envs.split_first() {
                let mut all = first.inner().outcome_model();
                for env in rest {
                    for (s, a, n, c) in env.inner().observed() {
                        all.add_count(s, a, n, c);
                    }
                }
                outcome.optimal_expected_edges = first
                    .start_state(first.inner().start_state())
                    .and_then(|start| first.lift(&all).optimal_cost(start));
            }
            for (r, (run, env)) in runs.runs.iter().zip(envs.iter_mut()).enumerate() {
                add_counts(&mut outcome.transitions, env.inner().counts());
                let walk = greedy_walk(
                    env,
                    &run.table,
                    &WalkConfig::default(),
                    &mut ChaCha8Rng::seed_from_u64(run.seed),
                )?;
                record_report(&mut outcome, r, report_walk(&view, Some(goals), &walk));
            }
        }
    }
    Ok(outcome)
}

/// The shortest walk through the goals in order, leg by leg: from where the last leg ended,
/// the fewest edges (BFS) to a node of the next goal. Exact where each goal is one node.
fn sequence_plan(
    view: &contex::graph::LearnView,
    goals: &SequenceGoals,
) -> Option<Vec<contex::learn::ActionId>> {
    let mut at = view.start;
    let mut actions = Vec::new();
    for row in goals.member.iter() {
        if row.get(at.0 as usize).copied().unwrap_or(false) {
            continue;
        }
        let leg = view
            .nodes
            .iter()
            .enumerate()
            .filter(|&(i, _)| row.get(i).copied().unwrap_or(false))
            .filter_map(|(i, _)| bfs_path(&view.edges, at, NodeId(i as u32)).ok().flatten())
            .min_by_key(|p| p.edges.len())?;
        at = *leg.nodes.last()?;
        actions.extend(leg.actions());
    }
    Some(actions)
}

fn add_counts(sum: &mut TransitionCounts, c: TransitionCounts) {
    sum.executed += c.executed;
    sum.expected += c.expected;
    sum.unexpected += c.unexpected;
    sum.missed += c.missed;
    sum.blocked += c.blocked;
}

fn record_report(outcome: &mut LearnOutcome, r: usize, walk: WalkReport) {
    outcome.final_successes += u32::from(walk.success);
    if r == 0 {
        outcome.walk = Some(walk.clone());
    }
    outcome.walks.push(walk);
}

fn finish(outcome: &mut LearnOutcome, runs: &Runs, band: &BandConfig) {
    outcome.curve = runs.curve(band).ok();
    outcome.greedy_curve = runs.greedy_curve(band).ok().flatten();
    outcome.runs_record = Some(runs.clone());
    outcome.tables = runs.runs.iter().map(|r| r.table.clone()).collect();
    outcome.convergence = runs.convergence(band).ok();
    let (total, to_converge) = robot_times(runs);
    outcome.robot_time_s = total;
    outcome.robot_time_to_converge_s = to_converge;
}

fn record_walk(
    outcome: &mut LearnOutcome,
    r: usize,
    walk: &Walk,
    node_of: &impl Fn(u32) -> Option<u32>,
    edge_of: &impl Fn(u32) -> u32,
) {
    record_report(outcome, r, walk_report(walk, node_of, edge_of));
}

/// The SVG plot of a batch: edges per episode as executed (exploration included) and of the
/// greedy walk after each episode, mean and 70 % band over runs, the optimum as a dashed
/// line.
pub fn plot(outcome: &LearnOutcome, title: &str) -> Option<String> {
    let curve = outcome.curve.as_ref()?;
    let label = format!(
        "{} ({} mode), executed, over {} runs",
        outcome.algo.label(),
        outcome.mode.label(),
        outcome.runs
    );
    let executed: Vec<(u32, Band)> = curve
        .episodes
        .iter()
        .map(|e| (e.episode, e.edges))
        .collect();
    let greedy = outcome.greedy_curve.as_ref().map(GreedyCurve::points);
    let mut series = vec![BandSeries {
        label: &label,
        band: curve.band,
        points: &executed,
    }];
    if let (Some(points), Some(g)) = (&greedy, &outcome.greedy_curve) {
        series.push(BandSeries {
            label: "greedy walk after the episode",
            band: g.band,
            points,
        });
    }
    let optimal = outcome
        .metrics
        .map(|m| m.optimal)
        .or(outcome.optimal_edges.map(f64::from));
    let refs: Vec<ReferenceLine> = optimal
        .iter()
        .map(|&v| ReferenceLine {
            label: if outcome.algo == Algo::FlatQ {
                "optimal walk, in cells"
            } else {
                "optimal walk"
            },
            value: v,
        })
        .collect();
    let y_label = if outcome.algo == Algo::FlatQ {
        "grid moves per episode"
    } else {
        "edges per episode"
    };
    Some(cost_plot(&series, &refs, title, y_label))
}

/// The SVG of cost bands per episode with reference lines, as every learning plot draws it.
fn cost_plot(series: &[BandSeries], refs: &[ReferenceLine], title: &str, y_label: &str) -> String {
    plot_bands_svg(
        series,
        refs,
        &PlotConfig {
            title: title.to_string(),
            cost: CostKind::Edges,
            y_label: Some(y_label.into()),
            ..PlotConfig::default()
        },
    )
}

/// The name of a per-episode draw in legends: the door's lock is the one built-in draw
/// (its `Chance` true where the lock is disengaged).
fn draw_name(draw: bool) -> &'static str {
    if draw {
        "drawn on (the door unlocked)"
    } else {
        "drawn off (the door locked)"
    }
}

/// The executed cost split by the per-episode draw (Simonič 2024, Fig. 9, splits the door's
/// curves by lock state): one band per draw, each over the runs that drew it in that
/// episode, with the shortest episode of that draw as its reference line; `None` for a
/// batch without a draw.
pub fn plot_by_draw(outcome: &LearnOutcome, title: &str) -> Option<String> {
    let split = outcome.by_draw.as_ref()?;
    let labels: Vec<String> = split
        .iter()
        .map(|d| format!("{}, executed", draw_name(d.draw)))
        .collect();
    let points: Vec<Vec<(u32, Band)>> = split
        .iter()
        .map(|d| {
            d.curve
                .episodes
                .iter()
                .map(|e| (e.episode, e.edges))
                .collect()
        })
        .collect();
    let series: Vec<BandSeries> = split
        .iter()
        .zip(&labels)
        .zip(&points)
        .map(|((d, label), points)| BandSeries {
            label,
            band: d.curve.band,
            points,
        })
        .collect();
    let ref_labels: Vec<String> = split
        .iter()
        .map(|d| format!("shortest episode {}", draw_name(d.draw)))
        .collect();
    let refs: Vec<ReferenceLine> = split
        .iter()
        .zip(&ref_labels)
        .filter_map(|(d, label)| {
            d.best_edges.map(|b| ReferenceLine {
                label,
                value: f64::from(b),
            })
        })
        .collect();
    Some(cost_plot(&series, &refs, title, "edges per episode"))
}

/// The curve of each per-episode draw as CSV: a `draw` column (`false`: the world's
/// `Chance` came false, the door locked), then the columns of `contex::learn::curve_csv`.
/// Empty for a batch without a draw.
pub fn curve_by_draw_csv(outcome: &LearnOutcome) -> String {
    let mut out = String::new();
    for (i, d) in outcome.by_draw.iter().flatten().enumerate() {
        let csv = contex::learn::curve_csv(&d.curve);
        for (k, line) in csv.lines().enumerate() {
            match k {
                0 if i == 0 => {
                    let _ = writeln!(out, "draw,{line}");
                }
                0 => {}
                _ => {
                    let _ = writeln!(out, "{},{line}", d.draw);
                }
            }
        }
    }
    out
}

fn fmt_band(b: &Option<Band>, unit: &str) -> String {
    match b {
        Some(b) => format!(
            "mean {:.1} {unit} (70 % band {:.1}–{:.1})",
            b.mean, b.lower, b.upper
        ),
        None => "—".into(),
    }
}

fn fmt_conv(c: &Option<ConvergenceSummary>) -> String {
    match c {
        Some(c) => {
            let f = |x: Option<f64>| x.map_or("never".to_string(), |v| format!("{v:.0}"));
            format!(
                "{}/{} runs converged; episodes to converge: median {}, 70 % band {}–{}",
                c.converged,
                c.runs,
                f(c.median),
                f(c.lower),
                f(c.upper)
            )
        }
        None => "not judged".into(),
    }
}

/// The human summary of a batch.
pub fn summary_text(o: &LearnOutcome) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} in {} mode: {} runs x {} episodes (seed {}); optimal walk {} edges",
        o.algo.label(),
        o.mode.label(),
        o.runs,
        o.episodes,
        o.seed,
        o.optimal_edges.map_or("—".into(), |e| e.to_string())
    );
    if let Some(l) = &o.learner {
        let reward = match l.reward {
            RewardArg::InverseSteps => "20/k",
            RewardArg::Constant => "20",
        };
        if o.algo == Algo::Model {
            let _ = writeln!(
                s,
                "  γ = {}, ε = {} (greedy), reward {reward}, at most {} steps per episode (α and λ unused)",
                l.gamma, l.epsilon, l.max_steps
            );
        } else {
            let _ = writeln!(
                s,
                "  α = {}, γ = {}, λ = {}, ε = {} (greedy), reward {reward}, at most {} steps per episode",
                l.alpha, l.gamma, l.lambda, l.epsilon, l.max_steps
            );
        }
    }
    if let Some(e) = o.optimal_expected_edges {
        let _ = writeln!(
            s,
            "  optimal policy over the outcomes seen in the world: {e:.2} edges on average"
        );
    }
    if let Some(m) = &o.metrics {
        s.push_str(&metrics_text(m));
    }
    if o.algo != Algo::ShortestPath {
        let _ = writeln!(s, "  optimal and stays so: {}", fmt_conv(&o.convergence));
        let _ = writeln!(
            s,
            "  robot time while learning: {}",
            fmt_band(&o.robot_time_s, "s")
        );
        let _ = writeln!(
            s,
            "  robot time to converge: {}",
            fmt_band(&o.robot_time_to_converge_s, "s")
        );
    } else {
        let _ = writeln!(
            s,
            "  robot time per execution: {}",
            fmt_band(&o.robot_time_s, "s")
        );
    }
    if o.transitions.executed > 0 {
        let t = &o.transitions;
        let _ = writeln!(
            s,
            "  transitions in the world: {} executed, {} as the graph says, {} unexpected, {} missed ({} of the unexpected blocked: recognised as the node they started from)",
            t.executed, t.expected, t.unexpected, t.missed, t.blocked
        );
    }
    let _ = writeln!(
        s,
        "  greedy policy executed after learning: {}/{} runs complete the task",
        o.final_successes, o.runs
    );
    if let Some(c) = &o.common_walk {
        let _ = writeln!(
            s,
            "  most common walk ({}/{} runs): {}",
            c.runs,
            o.walks.len(),
            walk_line(&c.walk)
        );
    }
    s
}

/// A walk as `n0 -> n3 -> n5 (goal reached; 2 edges, 0.300 m, 6.0 s)`.
pub fn walk_line(w: &WalkReport) -> String {
    let nodes: Vec<String> = w
        .nodes
        .iter()
        .map(|n| n.map_or("?".into(), |n| format!("n{n}")))
        .collect();
    format!(
        "{} ({}; {} edges, {:.3} m, {:.1} s)",
        nodes.join(" -> "),
        if w.success {
            "goal reached".to_string()
        } else {
            format!("failed: {}", w.end)
        },
        w.edges_count,
        w.length_m,
        w.robot_time_s
    )
}

/// The measures of `m`, one per line.
fn metrics_text(m: &LearningMetrics) -> String {
    let ep = |x: Option<u32>| x.map_or("never".to_string(), |v| v.to_string());
    let mut s = String::new();
    let _ = writeln!(
        s,
        "  episodes to the optimum on average (mean cost within {:.1} of {:.2} edges): {} executed, {} greedy",
        m.tolerance,
        m.optimal,
        ep(m.to_mean_optimum),
        ep(m.greedy_to_mean_optimum)
    );
    let _ = writeln!(
        s,
        "  mean first-optimal episode: {} ({}/{} runs executed an optimal walk)",
        m.first_optimal_mean
            .map_or("never".to_string(), |v| format!("{v:.1}")),
        m.first_optimal_runs,
        m.runs
    );
    s
}

pub fn run(a: LearnArgs) -> Result<()> {
    let origin = a.graph.clone();
    let graph = TaskGraph::resolve(&a.graph)?;
    let needs_world = a.mode == Mode::World || a.algo == Algo::FlatQ || a.task.is_some();
    let world = if needs_world || a.world.is_some() {
        Some(world_for(&graph, a.world.as_ref(), &origin)?)
    } else {
        None
    };
    check_counts(a.runs, a.episodes)?;
    let task = match (&a.task, &world) {
        (Some(name), Some(w)) => Some(SequenceGoals::new(&graph, w, name)?),
        _ => None,
    };
    let plan = LearnPlan {
        mode: a.mode,
        algo: a.algo,
        runs: a.runs,
        episodes: a.episodes,
        seed: a.seed,
        reward: a.reward,
        learner: a.learner,
        task,
        judge: a.judge,
    };
    learner_config(&plan)?;
    if a.q_table.is_some() && matches!(a.algo, Algo::ShortestPath | Algo::FlatQ) {
        bail!(
            "--q-table: {} learns no table over the graph",
            a.algo.label()
        );
    }
    let tap = a.record.tap(contex::record::Stamp::default())?;
    if let Some(w) = &world {
        tap.world(w);
    }
    tap.graph(&graph);
    // A robot-time default only where learning moves the robot.
    let default_s = match (&world, a.mode == Mode::World || a.algo == Algo::FlatQ) {
        (Some(w), true) => learning_budget_s(w, a.runs, a.episodes),
        _ => f64::INFINITY,
    };
    let mut budget = a.budget.start(default_s)?;
    let mut watch = LearnWatch::new(tap.clone(), plan.runs, plan.episodes, "learn");
    let mut metered = Metered::new(&mut watch, &mut budget);
    let learned = learn_observed(&graph, world.as_ref(), &plan, &tap, &mut metered);
    let spent = metered.spent;
    drop(watch);
    let outcome = match learned {
        Ok(o) => o,
        Err(e) => {
            let (Some(clock), Some(LearningStopped(runs))) = (spent, e.downcast_ref()) else {
                return Err(e);
            };
            // Keep every episode: beside --runs-csv (else in the working folder) and --q-table.
            let runs_path = a.runs_csv.as_deref().map_or_else(
                || PathBuf::from(format!("{}.runs.partial.csv", graph.config().world.name)),
                partial_path,
            );
            let q_path = a.q_table.as_deref().map(partial_path);
            let kept = keep_stopped(
                &graph,
                runs,
                plan.runs,
                plan.task.as_ref(),
                &runs_path,
                q_path.as_deref(),
            );
            let _ = tap.finish();
            return Err(budget.error(clock, "learning", kept).into());
        }
    };
    tap.finish()?;
    let curve_csv = outcome
        .curve
        .as_ref()
        .map(|c| curve_with_greedy_csv(c, outcome.greedy_curve.as_ref()));
    let svg = plot(
        &outcome,
        &format!("{}: {}", graph.config().world.name, outcome.algo.label()),
    );
    if let Some(path) = &a.csv {
        let Some(csv) = &curve_csv else {
            bail!("--csv: {} has no learning curve", a.algo.label())
        };
        write_atomic(path, csv.as_bytes())?;
    }
    if let Some(path) = &a.plot {
        let Some(svg) = &svg else {
            bail!("--plot: {} has no learning curve", a.algo.label())
        };
        write_atomic(path, svg.as_bytes())?;
    }
    if let Some(path) = &a.q_table {
        let csv = q_table_csv(&graph, &outcome.tables, plan.task.as_ref());
        write_atomic(path, csv.as_bytes())?;
    }
    if let Some(path) = &a.runs_csv {
        let Some(runs) = &outcome.runs_record else {
            bail!("--runs-csv: {} has no learning runs", a.algo.label())
        };
        write_atomic(path, runs_csv(runs).as_bytes())?;
    }
    let files: Vec<&PathBuf> = [&a.csv, &a.plot, &a.q_table, &a.runs_csv]
        .into_iter()
        .flatten()
        .chain(a.record.files())
        .collect();
    let guide = written_and_next(files, Vec::new());
    if a.json {
        print(&json(&outcome)?);
        eprint!("{guide}");
    } else {
        let mut s = summary_text(&outcome);
        s.push_str(&guide);
        print(&s);
    }
    Ok(())
}
