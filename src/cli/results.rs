//! `contex results`: the paper's experiments in simulation, printed as the Markdown of
//! docs/RESULTS.md (`contex results > docs/RESULTS.md` regenerates it).

use std::fmt::Write as _;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::Result;
use clap::Args;

use contex::graph::TaskGraph;
use contex::learn::{Band, ConvergenceSummary, LearningMetrics};
use contex::world::resolve_world;
use contex::world::schema::WorldDef;

use super::learn::{
    learn, successes_by_draw, Algo, DrawSplit, JudgeArg, LearnOutcome, LearnPlan, LearnerArgs,
    Mode, RewardArg, SequenceGoals,
};
use super::output::print;
use super::progress;
use super::run::explore;

/// Most threads `--jobs` starts.
pub const MAX_JOBS: usize = 256;

#[derive(Debug, Args)]
pub struct ResultsArgs {
    /// Independent runs per experiment (the paper: 20).
    #[arg(long, default_value_t = 20)]
    runs: u32,
    /// Episodes per run.
    #[arg(long, default_value_t = 30)]
    episodes: u32,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Run only these experiments (world names, comma-separated), for a quick look; the
    /// output is then not the whole of docs/RESULTS.md. With `--runs 5` one world takes
    /// well under a minute.
    #[arg(long, value_delimiter = ',', value_name = "WORLD,...")]
    only: Vec<String>,
    /// Learning batches run at once, on as many threads [default: the machine's cores; at most 256].
    /// Every batch is seeded on its own, so the output is the same bytes at any number.
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
}

struct Experiment {
    world: &'static str,
    paper: &'static str,
    /// The learner the paper used here (Simonič 2024, Sec. 4): plain Q-learning (Eq. 13)
    /// for the maze, the gearbox and the plate, Q with eligibility traces for the door.
    paper_algo: Algo,
    /// Also run the paper's learner with ε of Eq. 12 read literally (exploration
    /// probability 0.8, `--epsilon 0.2`), once.
    literal_epsilon: bool,
    /// Flat Q-learning on a grid applies (planar slot worlds).
    flat: bool,
    /// Runs and episodes of the world-mode learners, where the full batch would take too
    /// long (episodes that never reach the goal run to the 200-step limit).
    world_batch: Option<(u32, u32)>,
    /// What the numbers mean, written by hand (the numbers themselves are measured).
    note: &'static str,
    /// What of the paper's experiment is not reproduced, for the closing list.
    gap: Option<&'static str>,
    /// A task of the world file learned instead of the world's single goal.
    task: Option<&'static str>,
    /// Hidden state: also judge Q(λ) by "sure to reach the goal", not only by the optimum.
    sure_row: bool,
}

const MAZE_NOTE: &str = "The paper's learner here is plain Q-learning (Eq. 13) with the reward 20/k, and the paper's \"five or fewer episodes on average\" is read off the mean curve of Fig. 7: the first column of the table is that reading. With 20/k and α = 0.9 the greedy policy keeps flipping between episodes after it has found the optimum: a long exploratory episode pays little at the goal and pulls the values near the goal down (the reward depends on the whole episode, so it is not Markov). \"Optimal and stays so\" is therefore reached late or never with the paper's settings; with a constant reward of 20, γ alone preferring short walks, the greedy policy stays optimal after the first successful episode. The row *ε read literally* explores with probability 0.8, as Eq. 12 written with ε = 0.8 as the exploration probability would: its executed cost stays far above the optimum, which is why we read ε as the greedy probability.";
const LOCKED_NOTE: &str = "The shortest path on the place graph (which sees passages, not the key) plans through the locked exit and fails in every run; Q(λ) over κ = 1 states learns the detour past the key. The acceptance bar is ≥ 95 % of runs. With the constant reward it is met (80 of 80 runs over seeds 0–3 in the tests; the row *ours*). With Q(λ) and the paper's reward 20/k it is not: 71 of 80 runs over seeds 0–3 (`locked_maze_with_the_paper_reward_succeeds_in_most_runs`). The failing greedy policies loop, e.g. from the state (J6, previous node the key) back to the key, or from the first junction back to the start. Their tables show why: 20/k depends on the whole episode, and with α = 0.9 the value of the way out is overwritten by the little that the last, long exploratory episode paid, while the action that loops back keeps γ² times an older, higher value. The Markov constant reward has no such whipsaw; a smaller α averages it out (`--alpha 0.5`: 77 of 80). Flat Q(λ) cannot succeed: a grid cell has no memory of the key, and the walk must pass the junction cell twice with different moves. The built-in world's barrier sits 15 mm past the junction J6, inside the corridor, so that a blocked push makes no node of its own and the hidden state stays within κ = 1. The discovered κ = 1 graph's shortest walk (4 edges) ends with J6 → exit from the state (J6, previous node below it), a transition discovery recorded after it had visited the key three nodes earlier, beyond κ = 1: in the world that edge stops at the closed barrier, at no node (the *missed* transitions below), so no policy can take it. World-mode learners are therefore measured against the best policy over the outcomes actually executed (6 edges: past the key), not against the recorded graph; graph-mode learners, which only see the recorded transitions, learn the 4-edge walk and fail in the world.";
const DOOR_NOTE: &str = "One learned policy opens the door whether it was locked or not: every run's greedy policy is executed once more with the lock forced engaged and forced disengaged (the lines below). A press against the locked door leaves the handle at rest and the robot is recognised at the start node again; the world environment gives that the state *blocked at the start* (in Eq. 10 the start has no previous node, so \"at rest after a press that did not move\" is history the start state lacks), from which the learner goes on to lift the handle. Two policies work in both cases: lift, rest, press, pull (4 edges), and press, then lift where the press failed (2 or 5 edges, 3.5 on average with the lock engaged in half of the episodes); the second is optimal on average, the first in the worst case. Fig. 9's caption says the paper's learner rejects the lift-first policy, that is, it learns the policy that is optimal on average: what the default `--judge optimal` asks. With the paper's reward and α = 0.9 the greedy policy flips between the two (a pull after a lucky press pays 20/2, a lift-first walk 20/4), so few runs stay optimal by that definition although all of them open the door. The row *judged: sure to reach the goal* (`--judge sure`) asks less, a greedy policy that opens the door whatever the outcomes seen; learning is the same, only the verdict differs. Fig. 9 counts states visited, one more than the edges counted here: that moves the curves and the optimum alike and changes no measure (the tolerance is one edge for optima below 10). Its curves are split by lock state, and so are ours (the lines *split by the lock state* below): the lock is drawn per episode outside the simulator (`contex::experiment::DrawnPlant`, with the world's probability), so a report can tell the episodes apart while the learner cannot. Each lock state's measure is taken against the shortest executed episode of that state over all runs, since no policy can be optimal for each state apart. The goal is the leaf opened to 1 rad (57°, the world file's `goal`), not yet the paper's 20°. Graph-mode learners see only the recorded transitions, where the press always works, and learn press-pull, which fails when the door is locked. The latch of the built-in door releases at −0.4 rad, below the −0.5 rad the 7 N probe holds the handle at against its spring, so that a replayed pull opens the leaf from any press.";
const GEARBOX_NOTE: &str = "The task is the shift sequence 1 → 2 → 3 → 4 → 5 from neutral (the world file's task `shift-up`; its goals are regions around each gear's end of lane, checked on the pose of the node reached), not yet the paper's Sec. 4.3 (start in 3rd gear, learn the transitions 2 → 3 and 3 → 4 that discovery did not record, any gear from any position): the paper's \"6 to 7 cycles\" measures that task, so the numbers below are not comparable with it. The learner works over states (node, next goal), so the neutral lanes get one Q row per stage of the sequence, and is rewarded once, on engaging 5th gear after the other four. With the reward 20/k a walk of 12 edges pays 1.7 at best and exploratory episodes of up to 200 steps pay almost nothing, so the greedy policy settles late, while a constant reward settles within a few episodes. With 20 % random choices an executed episode of the 12-edge walk takes about 15 edges on average, beyond the 10 % tolerance: only the greedy walk's cost can reach the optimum on average. Every gearbox edge arrives where the graph says, also those behind the push-down: discovery finds reverse there, which the shift sequence does not use but the learner must explore.";

const BAYONET_NOTE: &str = "The licence-plate light: push the lamp in 8 mm against its spring, turn it by 0.6 rad, and let the spring seat it 4 mm back in the locking notch; pushing on past the turn junction reaches a dead end. Discovery follows the (z, rotation about z) slot with its probe in that plane and rotational gains scaled to the lamp's 0.03 m lever (the paper's 60 Nm/rad would be stiffer than the walls there), and finds the five places of the mechanism and its eight transitions.";

const EXPERIMENTS: [Experiment; 5] = [
    Experiment {
        world: "maze",
        paper: "≤ 5 episodes (Fig. 7)",
        paper_algo: Algo::Q,
        literal_epsilon: true,
        flat: true,
        world_batch: None,
        note: MAZE_NOTE,
        gap: None,
        task: None,
        sure_row: false,
    },
    Experiment {
        world: "maze-locked",
        paper: "— (our addition: shortest path fails)",
        paper_algo: Algo::Q,
        literal_epsilon: false,
        flat: true,
        world_batch: None,
        note: LOCKED_NOTE,
        gap: None,
        task: None,
        sure_row: true,
    },
    Experiment {
        world: "door",
        paper: "≈ 6–7 episodes (Fig. 9)",
        paper_algo: Algo::QLambda,
        literal_epsilon: false,
        flat: false,
        world_batch: None,
        note: DOOR_NOTE,
        gap: Some("door: the goal at a 20° opening (ours: 1 rad)"),
        task: None,
        sure_row: true,
    },
    Experiment {
        world: "gearbox",
        paper: "6–7 cycles (Fig. 11)",
        paper_algo: Algo::Q,
        literal_epsilon: false,
        flat: false,
        world_batch: None,
        note: GEARBOX_NOTE,
        gap: Some("gearbox as in Sec. 4.3 (start in 3rd gear, the transitions 2 → 3 and 3 → 4 that discovery did not record, any gear from any position)"),
        task: Some("shift-up"),
        sure_row: false,
    },
    Experiment {
        world: "bayonet",
        paper: "— (Sec. 4.4)",
        paper_algo: Algo::Q,
        literal_epsilon: false,
        flat: false,
        world_batch: None,
        note: BAYONET_NOTE,
        gap: None,
        task: None,
        sure_row: false,
    },
];

/// What a row of an experiment's table stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    /// The paper's learner and settings, in the world.
    Paper,
    /// Our best learner, in the world.
    Ours,
    /// Any other row.
    Other,
}

/// One learning batch of the document.
struct Job {
    experiment: usize,
    label: String,
    role: Role,
    plan: LearnPlan,
    /// Also execute the learned policies with the per-episode draws forced.
    by_draw: bool,
}

/// What a job measured.
struct Done {
    outcome: Result<LearnOutcome>,
    by_draw: Option<[u32; 2]>,
}

/// Run `f` on every item on `jobs` threads; the results in item order, so the output does
/// not depend on `jobs` or on which thread finished first.
fn par_map<T: Sync, R: Send>(
    items: &[T],
    jobs: usize,
    bar: &indicatif::ProgressBar,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, items.len().max(1)) {
            let work = || loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else { break };
                let r = f(item);
                if let Ok(mut o) = out.lock() {
                    o[i] = Some(r);
                }
                bar.inc(1);
            };
            // The main thread's stack size, for discovery's and learning's deep call chains.
            let spawned = std::thread::Builder::new()
                .stack_size(8 << 20)
                .spawn_scoped(scope, work);
            if spawned.is_err() {
                work(); // no thread to be had: do the work here
            }
        }
    });
    out.into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|r| r.expect("every item is mapped once"))
        .collect()
}

fn conv(c: &Option<ConvergenceSummary>) -> String {
    match c {
        Some(c) => {
            let f = |x: Option<f64>| x.map_or("∞".to_string(), |v| format!("{v:.0}"));
            format!(
                "{} [{}–{}] ({}/{})",
                f(c.median),
                f(c.lower),
                f(c.upper),
                c.converged,
                c.runs
            )
        }
        None => "—".into(),
    }
}

fn time(b: &Option<Band>) -> String {
    b.map_or("—".into(), |b| {
        format!("{:.0} [{:.0}–{:.0}]", b.mean, b.lower, b.upper)
    })
}

/// Episodes to the optimum on average, executed · greedy.
fn to_mean(m: &Option<LearningMetrics>) -> String {
    let ep = |x: Option<u32>| x.map_or("∞".to_string(), |v| v.to_string());
    m.map_or("—".into(), |m| {
        format!(
            "{} · {}",
            ep(m.to_mean_optimum),
            ep(m.greedy_to_mean_optimum)
        )
    })
}

/// Mean first-optimal episode (runs that had one).
fn first(m: &Option<LearningMetrics>) -> String {
    m.map_or("—".into(), |m| match m.first_optimal_mean {
        Some(v) => format!("{v:.1} ({}/{})", m.first_optimal_runs, m.runs),
        None => format!("∞ (0/{})", m.runs),
    })
}

fn row(label: &str, o: &LearnOutcome) -> String {
    let learns = o.algo != Algo::ShortestPath;
    let or_dash = |s: String| if learns { s } else { "—".into() };
    format!(
        "| {label} | {} | {} | {} | {}/{} | {} | {} |\n",
        or_dash(to_mean(&o.metrics)),
        or_dash(first(&o.metrics)),
        if learns {
            conv(&o.convergence)
        } else {
            "— (no learning)".into()
        },
        o.final_successes,
        o.runs,
        time(&o.robot_time_to_converge_s),
        time(&o.robot_time_s),
    )
}

/// The executed cost split by the per-episode draw, in words.
fn draw_line(split: &[DrawSplit]) -> String {
    let part = |d: &DrawSplit| {
        let name = if d.draw { "unlocked" } else { "locked" };
        let last = d
            .curve
            .episodes
            .last()
            .map_or("—".into(), |e| format!("{:.1}", e.edges.mean));
        format!(
            "{name} in {} episodes, shortest {} edges, mean within max(1, 10 %) of it from episode {}, mean in the last episode of that state {last}",
            d.episodes,
            d.best_edges.map_or("—".into(), |b| b.to_string()),
            d.to_mean_optimum.map_or("∞".into(), |n| n.to_string()),
        )
    };
    format!(
        "split by the lock state drawn per episode (Fig. 9): {}",
        split.iter().map(part).collect::<Vec<_>>().join("; ")
    )
}

/// The learner's settings in words, for a row label.
fn setting(algo: Algo, reward: RewardArg) -> String {
    let reward = match reward {
        RewardArg::InverseSteps => "reward 20/k",
        RewardArg::Constant => "constant reward 20",
    };
    format!("{}, {reward}", algo.label())
}

/// The rows of experiment `x` (index `i`) whose graph and task are known.
fn jobs_of(i: usize, x: &Experiment, a: &ResultsArgs, task: Option<&SequenceGoals>) -> Vec<Job> {
    let (wr, we) = x.world_batch.unwrap_or((a.runs, a.episodes));
    let plan = |mode, algo, reward, judge, learner: LearnerArgs| LearnPlan {
        mode,
        algo,
        runs: if mode == Mode::World && algo != Algo::ShortestPath {
            wr
        } else {
            a.runs
        },
        episodes: if mode == Mode::World { we } else { a.episodes },
        seed: a.seed,
        reward,
        learner,
        task: task.cloned(),
        judge,
    };
    let default = LearnerArgs::default();
    let (inv, cst) = (RewardArg::InverseSteps, RewardArg::Constant);
    let (opt, sure) = (JudgeArg::Optimal, JudgeArg::Sure);
    let job = |label: String, role, plan, by_draw| Job {
        experiment: i,
        label,
        role,
        plan,
        by_draw,
    };
    let pa = x.paper_algo;
    let mut v = vec![job(
        format!("**paper**: {}, world mode", setting(pa, inv)),
        Role::Paper,
        plan(Mode::World, pa, inv, opt, default),
        true,
    )];
    if pa != Algo::QLambda {
        v.push(job(
            format!("{}, world mode", setting(Algo::QLambda, inv)),
            Role::Other,
            plan(Mode::World, Algo::QLambda, inv, opt, default),
            false,
        ));
    }
    v.push(job(
        format!("**ours**: {}, world mode", setting(Algo::Model, cst)),
        Role::Ours,
        plan(Mode::World, Algo::Model, cst, opt, default),
        true,
    ));
    v.push(job(
        format!("{}, world mode", setting(Algo::QLambda, cst)),
        Role::Other,
        plan(Mode::World, Algo::QLambda, cst, opt, default),
        false,
    ));
    if x.sure_row {
        v.push(job(
            format!(
                "paper: {}, world mode, judged: sure to reach the goal",
                setting(pa, inv)
            ),
            Role::Other,
            plan(Mode::World, pa, inv, sure, default),
            false,
        ));
    }
    if x.literal_epsilon {
        v.push(job(
            format!(
                "paper: {}, world mode, ε of Eq. 12 read literally (greedy probability 0.2)",
                setting(pa, inv)
            ),
            Role::Other,
            plan(
                Mode::World,
                pa,
                inv,
                opt,
                LearnerArgs {
                    epsilon: Some(0.2),
                    ..default
                },
            ),
            false,
        ));
    }
    v.push(job(
        "shortest path (place graph), world".into(),
        Role::Other,
        plan(Mode::World, Algo::ShortestPath, inv, opt, default),
        false,
    ));
    v.push(job(
        format!("paper: {}, graph mode", setting(pa, inv)),
        Role::Other,
        plan(Mode::Graph, pa, inv, opt, default),
        true,
    ));
    v.push(job(
        format!("ours: {}, graph mode", setting(Algo::Model, cst)),
        Role::Other,
        plan(Mode::Graph, Algo::Model, cst, opt, default),
        false,
    ));
    if x.flat {
        v.push(job(
            "flat Q(λ) on a grid, world".into(),
            Role::Other,
            plan(Mode::World, Algo::FlatQ, inv, opt, default),
            false,
        ));
    }
    v
}

/// An experiment's discovered graph and task, or why it is not covered.
struct Prepared {
    world: WorldDef,
    graph: std::result::Result<TaskGraph, String>,
    task: Option<SequenceGoals>,
}

fn prepare(x: &Experiment, seed: u64) -> Result<Prepared> {
    let (world, _) = resolve_world(x.world)?;
    let graph = explore(&world, seed).map_err(|e| format!("discovery failed: {e:#}"));
    let graph = graph.and_then(|g| {
        if g.targets().is_empty() && x.task.is_none() {
            Err("discovery never saw the goal signal, so the graph has no target to learn".into())
        } else {
            Ok(g)
        }
    });
    let (graph, task) = match (graph, x.task) {
        (Ok(g), Some(name)) => match SequenceGoals::new(&g, &world, name) {
            Ok(t) => (Ok(g), Some(t)),
            Err(e) => (Err(format!("{e:#}")), None),
        },
        (g, _) => (g, None),
    };
    Ok(Prepared { world, graph, task })
}

const HEADER: &str = "# Results: the experiments of Simonič, Ude & Nemec (2024) in simulation";

/// The definitions of the columns, written once for the whole document.
const COLUMNS: &str = "**Measures** (`contex::learn::LearningMetrics` and the functions it names, each defined there once), all in edges, over the runs of a batch:
- *to the optimum on average*: the first episode whose mean cost over runs is within max(1 edge, 10 %) of the optimum — how the paper's \"five or fewer episodes on average\" is read off its mean curves (Figs. 7, 9, 11), and the number to compare with it. Two values, *executed · greedy*: the cost of the episode as executed, ε-exploration included (the paper's curves), and the cost of the greedy walk after that episode, without exploration (a greedy policy that may never reach the goal counts as an episode that does not: the 200-step limit). Where 20 % random choices keep the executed cost above the tolerance (long walks), only the greedy value can reach it;
- *mean first-optimal episode*: the mean over runs of the first episode whose executed walk reached the goal at the optimal cost (in brackets the runs that had one);
- *optimal and stays so*: the first episode after which the greedy policy is optimal and stays so to the last episode, median [15th–85th percentile] (runs that got there); ∞ where the median run never did. Stricter than the paper; ours, a measure of robustness.

*Optimal* means: in graph mode, as short as the discovered graph's shortest walk; in world mode, sure to reach the goal and as short on average as the best policy over the outcome frequencies executed in the world (the recorded transitions plus every transition executed; a stochastic shortest-path problem, `learn::OutcomeModel`), because hidden state can send an edge elsewhere than discovery saw it go. Without hidden state both are the same walk. *Success*: runs whose greedy policy, executed once more in the world after learning, reaches the goal. *Robot time*: simulated seconds of robot motion until \"optimal and stays so\", and over all learning episodes, mean [15th–85th percentile].

**Learners.** *paper*: the learner and settings of Simonič 2024 for that experiment — plain Q-learning (Eq. 13, λ = 0) for the maze, the gearbox and the plate, Q with eligibility traces for the door (Q(λ), λ = 0.9 with replacing traces: the paper gives no λ) — with α = 0.9, γ = 0.92, ε = 0.8 and the reward 20/k after k steps. *ours*: model-based, `--algo model` (`contex::learn::Planning::ValueIteration`): the outcomes of every executed edge are counted, and after every episode the values are solved on the counted outcome frequencies by value iteration (Dyna-style certainty equivalence; Sutton & Barto 2018, Eq. 3.20), with a constant reward of 20 on reaching the goal and γ alone preferring short walks (a Markov reward: 20/k depends on the whole episode, so a model cannot hold it), ε-greedy as the paper's. It learns only from what it executed (the discovered graph's recorded transitions are not given to it); one unlucky episode moves a value by 1/n of the outcomes seen instead of by α = 0.9. Q(λ) with the constant reward is shown beside it. ε of Eq. 12 is read as the probability of the greedy action (`learn::QLambda`, *ε*, says why); the maze shows the literal reading (greedy probability 0.2, `--epsilon 0.2`) once. *World mode*: every chosen edge is executed by replaying its CDMP through the impedance controller and the node reached is recognised from the measured pose and the κ history; *graph mode*: the discovered graph's recorded transitions. *Flat Q(λ)*: Q(λ) on a 5 cm grid of the measured position, moves of one cell by the impedance controller, no graph (its optimum is the discovered graph's shortest walk in cells).";

pub fn run(a: ResultsArgs) -> Result<()> {
    let wall = Instant::now();
    if let Some(bad) = a
        .only
        .iter()
        .find(|w| !EXPERIMENTS.iter().any(|x| x.world == w.as_str()))
    {
        let known: Vec<&str> = EXPERIMENTS.iter().map(|x| x.world).collect();
        anyhow::bail!(
            "--only: `{bad}` is not an experiment ({})",
            known.join(", ")
        );
    }
    if let Some(j) = a.jobs {
        if !(1..=MAX_JOBS).contains(&j) {
            anyhow::bail!("--jobs {j}: expected 1 to {MAX_JOBS}");
        }
    }
    super::learn::check_counts(a.runs, a.episodes)?;
    let jobs = a.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let chosen: Vec<&Experiment> = EXPERIMENTS
        .iter()
        .filter(|x| a.only.is_empty() || a.only.iter().any(|w| w == x.world))
        .collect();

    // Discovery, one experiment per job; then every learning batch, one per job.
    let bar = progress::bar(chosen.len() as u64, "explore");
    let prepared: Vec<Result<Prepared>> = par_map(&chosen, jobs, &bar, |x| prepare(x, a.seed));
    bar.finish_and_clear();
    let prepared: Vec<Prepared> = prepared.into_iter().collect::<Result<_>>()?;
    let all_jobs: Vec<Job> = chosen
        .iter()
        .zip(&prepared)
        .enumerate()
        .filter(|(_, (_, p))| p.graph.is_ok())
        .flat_map(|(i, (x, p))| jobs_of(i, x, &a, p.task.as_ref()))
        .collect();
    let bar = progress::bar(all_jobs.len() as u64, "learn");
    let done: Vec<Done> = par_map(&all_jobs, jobs, &bar, |j| {
        let p = &prepared[j.experiment];
        let Ok(graph) = &p.graph else {
            unreachable!("jobs are made only for discovered graphs")
        };
        let outcome = learn(graph, Some(&p.world), &j.plan);
        let by_draw = match (&outcome, j.by_draw) {
            (Ok(o), true) => {
                successes_by_draw(graph, &p.world, j.plan.task.as_ref(), &o.tables, a.seed)
                    .ok()
                    .flatten()
            }
            _ => None,
        };
        Done { outcome, by_draw }
    });
    bar.finish_and_clear();

    let mut s = String::new();
    let _ = writeln!(
        s,
        "{HEADER}\n\n\
Generated by `contex results --runs {r} --episodes {e} --seed {seed}{only} > docs/RESULTS.md` \
(release build; the same bytes at any `--jobs`); do not edit by hand. Every number is measured \
in the simulator: discovery (Algorithm 1) with seed {seed}, then {r} independent learning runs \
of {e} episodes each per row.\n\n{COLUMNS}\n",
        r = a.runs,
        e = a.episodes,
        seed = a.seed,
        only = if a.only.is_empty() {
            String::new()
        } else {
            format!(" --only {}", a.only.join(","))
        }
    );
    // The headline: the paper's number beside the paper's learner and ours.
    let _ = writeln!(
        s,
        "## Summary\n\n\
| experiment | paper | paper's learner: to the optimum on average (executed · greedy) | first optimal | optimal and stays so | success | ours: to the optimum on average (executed · greedy) | first optimal | optimal and stays so | success |\n\
|---|---|---|---|---|---|---|---|---|---|"
    );
    for (i, x) in chosen.iter().enumerate() {
        let find = |role| {
            all_jobs
                .iter()
                .zip(&done)
                .find(|(j, _)| j.experiment == i && j.role == role)
                .and_then(|(_, d)| d.outcome.as_ref().ok())
        };
        let cells = |o: Option<&LearnOutcome>| match o {
            Some(o) => format!(
                "{} | {} | {} | {}/{}",
                to_mean(&o.metrics),
                first(&o.metrics),
                conv(&o.convergence),
                o.final_successes,
                o.runs
            ),
            None => "— | — | — | —".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            x.world,
            x.paper,
            cells(find(Role::Paper)),
            cells(find(Role::Ours))
        );
    }
    s.push('\n');

    let mut uncovered = Vec::new();
    for (i, (x, p)) in chosen.iter().zip(&prepared).enumerate() {
        let _ = writeln!(s, "## {}\n\nPaper: {}.\n", x.world, x.paper);
        if let Some(gap) = x.gap {
            uncovered.push(gap.to_string());
        }
        if !x.note.is_empty() {
            let _ = writeln!(s, "{}\n", x.note);
        }
        let graph = match &p.graph {
            Ok(g) => g,
            Err(e) => {
                let _ = writeln!(s, "**Not covered:** {e}.\n");
                uncovered.push(x.world.to_string());
                continue;
            }
        };
        let _ = writeln!(
            s,
            "Discovered: {} nodes, {} edges, κ = {}, {} target node(s), {:.0} s of robot time in {} passes.\n",
            graph.node_count(),
            graph.edge_count(),
            graph.kappa(),
            graph.targets().len(),
            graph.statistics.robot_time_s,
            graph.statistics.passes
        );
        if let Some((wr, we)) = x.world_batch {
            let _ = writeln!(s, "World-mode learners here run {wr} runs × {we} episodes only (each failing episode runs to the 200-step limit).\n");
        }
        if let Some(t) = &p.task {
            let _ = writeln!(
                s,
                "Task learned: `{}` of the world file, {} goals in order, rewarded on completion.\n",
                t.name,
                t.len()
            );
        }
        let mut table = String::from(
            "| learner | to the optimum on average (executed · greedy) | mean first-optimal episode | optimal and stays so | success | robot time to stay optimal (s) | robot time, all episodes (s) |\n|---|---|---|---|---|---|---|\n",
        );
        let mut hier_time = None;
        let mut flat_time = None;
        let mut notes = String::new();
        for (j, d) in all_jobs
            .iter()
            .zip(&done)
            .filter(|(j, _)| j.experiment == i)
        {
            let o = match &d.outcome {
                Ok(o) => o,
                Err(e) => {
                    let _ = writeln!(table, "| {} | failed: {e:#} | | | | | |", j.label);
                    continue;
                }
            };
            table.push_str(&row(&j.label, o));
            if j.role == Role::Paper {
                hier_time = o.robot_time_to_converge_s.map(|b| b.mean);
                if o.transitions.executed > 0 {
                    let t = o.transitions;
                    let _ = writeln!(notes, "Paper's learner, world mode: {} edges executed, {} as the graph says, {} unexpected, {} missed; {} of the unexpected were blocked (recognised as the node they started from).\n", t.executed, t.expected, t.unexpected, t.missed, t.blocked);
                }
                if let Some(e) = o.optimal_expected_edges {
                    let _ = writeln!(notes, "Optimal walk: {} edges on the discovered graph's recorded transitions; {e:.2} edges on average for the best policy over the outcomes executed in the world (what world mode is measured against).\n", o.optimal_edges.map_or("—".into(), |e| e.to_string()));
                }
            }
            if let Some(c) = &o.common_walk {
                if j.role != Role::Other {
                    let _ = writeln!(
                        notes,
                        "{}: the most common greedy walk after learning ({}/{} runs): {}.\n",
                        j.label,
                        c.runs,
                        o.walks.len(),
                        super::learn::walk_line(&c.walk)
                    );
                }
            }
            if let Some(split) = &o.by_draw {
                if j.role != Role::Other {
                    let _ = writeln!(notes, "{}: {}.\n", j.label, draw_line(split));
                }
            }
            if let Some([never, always]) = d.by_draw {
                let _ = writeln!(notes, "{}: the {n} learned policies executed with every per-episode draw forced (the door locked / unlocked in every episode): {never}/{n} and {always}/{n} reach the goal.\n", j.label, n = o.runs);
            }
            if j.plan.algo == Algo::FlatQ {
                flat_time = o.robot_time_to_converge_s.map(|b| b.mean);
            }
        }
        s.push_str(&notes);
        s.push_str(&table);
        if let (Some(h), Some(f)) = (hier_time, flat_time) {
            let d = graph.statistics.robot_time_s;
            let _ = writeln!(
                s,
                "\nRobot time to stay optimal, flat Q(λ) / the paper's learner: {f:.0} s / {h:.0} s = {:.1}; \
counting discovery too ({d:.0} s), flat / (discovery + learning) = {:.2}.",
                f / h,
                f / (d + h)
            );
        }
        s.push('\n');
    }
    if !uncovered.is_empty() {
        let _ = writeln!(
            s,
            "## Not yet covered\n\n{}: see each section for why.\n",
            uncovered.join("; ")
        );
    }
    print(&s);
    // Wall time goes to stderr: the document must not depend on the machine.
    eprintln!(
        "contex results: {} batches on {jobs} thread(s) in {:.0} s of wall time",
        all_jobs.len(),
        wall.elapsed().as_secs_f64()
    );
    Ok(())
}
