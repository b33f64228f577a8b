//! `contex results`: the paper's experiments in simulation, printed as the Markdown of
//! docs/RESULTS.md (`contex results > docs/RESULTS.md` regenerates it).

use std::fmt::Write as _;
use std::time::Instant;

use anyhow::Result;
use clap::Args;

use contex::learn::{Band, ConvergenceSummary};
use contex::world::resolve_world;

use super::learn::{
    learn, successes_by_draw, Algo, JudgeArg, LearnOutcome, LearnPlan, LearnerArgs, Mode,
    RewardArg, SequenceGoals,
};
use super::output::print;
use super::run::explore;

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
    /// output is then not the whole of docs/RESULTS.md.
    #[arg(long, value_delimiter = ',', value_name = "WORLD,...")]
    only: Vec<String>,
}

struct Experiment {
    world: &'static str,
    paper: &'static str,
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

const MAZE_NOTE: &str = "With the paper's reward 20/k the greedy policy keeps flipping between episodes: a long exploratory episode pays little at the goal, and with α = 0.9 that pulls the values near the goal down (the reward depends on the whole episode, so it is not Markov). \"Optimal and stays so\" is therefore reached late, far from the paper's ≤ 5; the cost per episode itself falls near the optimum within a few episodes (see `contex run`'s curve.svg). A constant reward of 20, with γ alone preferring short walks, converges after the first successful episode. We keep the paper's reward as the default and report both.";
const LOCKED_NOTE: &str = "The shortest path on the place graph (which sees passages, not the key) plans through the locked exit and fails in every run; Q(λ) over κ = 1 states learns the detour past the key. The acceptance bar is ≥ 95 % of runs. With the constant reward it is met (80 of 80 runs over seeds 0–3, the row *constant reward 20*). With the paper's reward 20/k it is not: 71 of 80 runs over seeds 0–3 (`locked_maze_with_the_paper_reward_succeeds_in_most_runs`). The failing greedy policies loop, e.g. from the state (J6, previous node the key) back to the key, or from the first junction back to the start. Their tables show why: 20/k depends on the whole episode, and with α = 0.9 the value of the way out is overwritten by the little that the last, long exploratory episode paid, while the action that loops back keeps γ² times an older, higher value. The Markov constant reward has no such whipsaw; a smaller α averages it out (`--alpha 0.5`: 77 of 80). Flat Q(λ) cannot succeed: a grid cell has no memory of the key, and the walk must pass the junction cell twice with different moves. The built-in world's barrier sits 15 mm past the junction J6 (it was at the cell boundary, where a blocked push made a node of its own and put the hidden state two nodes deep, beyond κ = 1). The discovered κ = 1 graph's shortest walk (4 edges) ends with J6 → exit from the state (J6, previous node below it), a transition discovery recorded after it had visited the key three nodes earlier, beyond κ = 1: in the world that edge stops at the closed barrier, at no node (the *missed* transitions below), so no policy can take it. World-mode convergence is therefore judged against the best policy over the outcomes actually executed (6 edges: past the key), not against the recorded graph; graph-mode learners, which only see the recorded transitions, learn the 4-edge walk and fail in the world.";
const DOOR_NOTE: &str = "One learned policy opens the door whether it was locked or not: every run's greedy policy is executed once more with the lock forced engaged and forced disengaged (the line below the table). A press against the locked door leaves the handle at rest and the robot is recognised at the start node again; the world environment gives that the state *blocked at the start* (in Eq. 10 the start has no previous node, so \"at rest after a press that did not move\" is history the start state lacks), from which the learner goes on to lift the handle. Two policies work in both cases: lift, rest, press, pull (4 edges), and press, then lift where the press failed (2 or 5 edges, 3.5 on average with the lock engaged in half of the episodes); the second is optimal on average, the first in the worst case. *Episodes to converge* asks for the optimum on average, and with the paper's reward and α = 0.9 the greedy policy flips between the two (a pull after a lucky press pays 20/2, a lift-first walk 20/4), so few runs converge by that definition although all of them open the door. The row *judged: sure to reach the goal* (`--judge sure`) asks only for a greedy policy that opens the door whatever the outcomes seen, as the paper's curves (Fig. 9) show it: learning is the same, only the verdict differs. Graph-mode learners see only the recorded transitions, where the press always works, and learn press-pull, which fails when the door is locked. The latch of the built-in door releases at −0.4 rad (it was at −0.5 rad, the angle the 7 N probe holds the handle at against its spring, so a pull opened the leaf only when it began from a deep press: discovery did, CDMP replay did not).";
const GEARBOX_NOTE: &str = "The task is the paper's shift sequence 1 → 2 → 3 → 4 → 5 from neutral (the world file's task `shift-up`; its goals are regions around each gear's end of lane, checked on the pose of the node reached). Q(λ) learns over states (node, next goal), so the neutral lanes get one Q row per stage of the sequence, and is rewarded once, on engaging 5th gear after the other four. On the discovered graph's recorded transitions the 12-edge walk is learned; with the paper's reward 20/k a walk of 12 edges pays 1.7 at best and exploratory episodes of up to 200 steps pay almost nothing, so the greedy policy settles late, while a constant reward converges within 2 episodes. In the world the sequence is executed as on the graph: the replayed edges from the 1/2 junction into gears 1 and 2 used to stall at the lane mouth, because discovery placed that junction where its passes turned, at the mouth's inner corner 0.5 mm outside the 8 mm lanes, and cut the edges there, pressed against the lane wall. Discovery now centres every place between the walls felt across it and moves each edge's path onto the line between its nodes (README, *Edges between crossings*), and every gearbox edge arrives where the graph says, also those behind the push-down: discovery finds reverse there (11 places, 20 transitions; README, *Gearbox and bayonet*), which the shift sequence does not use but the learner must explore. What is left is the learner's: with the paper's reward about half the runs do not settle within 30 episodes, in the world as on the graph, while the constant reward converges within 2 episodes in the world too.";

const BAYONET_NOTE: &str = "The licence-plate light: push the lamp in 8 mm against its spring, turn it by 0.6 rad, and let the spring seat it 4 mm back in the locking notch; pushing on past the turn junction reaches a dead end. Discovery follows the (z, rotation about z) slot with its probe in that plane and rotational gains scaled to the lamp's 0.03 m lever (the paper's 60 Nm/rad would be stiffer than the walls there), and finds the five places of the mechanism and its eight transitions.";

const EXPERIMENTS: [Experiment; 5] = [
    Experiment {
        world: "maze",
        paper: "≤ 5 episodes (Fig. 7)",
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
        flat: true,
        world_batch: None,
        note: LOCKED_NOTE,
        gap: Some("maze-locked with the paper's reward 20/k (Q(λ) below the 95 % bar; met with the constant reward)"),
        task: None,
        sure_row: true,
    },
    Experiment {
        world: "door",
        paper: "≈ 6–7 episodes (Fig. 9)",
        flat: false,
        world_batch: None,
        note: DOOR_NOTE,
        gap: None,
        task: None,
        sure_row: true,
    },
    Experiment {
        world: "gearbox",
        paper: "6–7 cycles (Fig. 11)",
        flat: false,
        world_batch: None,
        note: GEARBOX_NOTE,
        gap: Some("gearbox (the 12-edge sequence settles late with the paper's reward)"),
        task: Some("shift-up"),
        sure_row: false,
    },
    Experiment {
        world: "bayonet",
        paper: "— (Sec. 4.4)",
        flat: false,
        world_batch: None,
        note: BAYONET_NOTE,
        gap: None,
        task: None,
        sure_row: false,
    },
];

fn conv(c: &Option<ConvergenceSummary>) -> String {
    match c {
        Some(c) => {
            let f = |x: Option<f64>| x.map_or("∞".to_string(), |v| format!("{v:.0}"));
            format!(
                "{} [{}–{}] ({}/{} conv.)",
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

fn row(label: &str, o: &LearnOutcome) -> String {
    format!(
        "| {label} | {} | {}/{} | {} | {} |\n",
        if o.algo == Algo::ShortestPath {
            "— (no learning)".into()
        } else {
            conv(&o.convergence)
        },
        o.final_successes,
        o.runs,
        time(&o.robot_time_to_converge_s),
        time(&o.robot_time_s),
    )
}

pub fn run(a: ResultsArgs) -> Result<()> {
    let wall = Instant::now();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Results: the experiments of Simonič, Ude & Nemec (2024) in simulation\n\n\
Generated by `contex results --runs {r} --episodes {e} --seed {seed}{only} > docs/RESULTS.md` \
(release build); do not edit by hand. Every number is measured in the simulator: discovery \
(Algorithm 1) with seed {seed}, then {r} independent learning runs of {e} episodes each.\n\n\
**Columns.** *Episodes to converge*: the first episode after which the greedy policy is \
optimal and stays so to the last episode, median [15th–85th percentile] over runs (∞: the \
run never converged; Simonič 2024 reads it off Figs. 7, 9, 11). Optimal means: in graph \
mode, as short as the discovered graph's shortest walk; in world mode, sure to reach the \
goal and as short on average as the best policy over the outcome frequencies executed in \
the world so far (the recorded transitions plus every transition executed up to that \
episode; a stochastic shortest-path problem, `learn::OutcomeModel`), because hidden state \
can send an edge elsewhere than discovery saw it go. Without hidden state both are the \
same walk. \
*Success*: runs whose greedy policy, executed once more in the world after learning, reaches \
the goal. *Robot time*: simulated seconds of robot motion until convergence, and over all \
{e} learning episodes, mean [15th–85th percentile]. *World mode*: every chosen edge is \
executed by replaying its CDMP through the impedance controller and the node reached is \
recognised from the measured pose and the κ history; *graph mode*: the discovered graph's \
recorded transitions. Defaults as the paper: α = 0.9, γ = 0.92, ε = 0.8 (greedy probability), \
reward 20/k; λ = 0.9 with replacing traces (ours). *Flat Q(λ)*: the same learner on a 5 cm \
grid of the measured position, moves of one cell by the impedance controller, no graph \
(its optimum, for convergence only, is the discovered graph's shortest walk in cells).\n",
        r = a.runs,
        e = a.episodes,
        seed = a.seed,
        only = if a.only.is_empty() {
            String::new()
        } else {
            format!(" --only {}", a.only.join(","))
        }
    );
    let mut uncovered = Vec::new();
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
    for x in EXPERIMENTS
        .iter()
        .filter(|x| a.only.is_empty() || a.only.iter().any(|w| w == x.world))
    {
        let (world, _) = resolve_world(x.world)?;
        let _ = writeln!(s, "## {}\n\nPaper: {}.\n", x.world, x.paper);
        if let Some(gap) = x.gap {
            uncovered.push(gap.to_string());
        }
        if !x.note.is_empty() {
            let _ = writeln!(s, "{}\n", x.note);
        }
        let graph = match explore(&world, a.seed) {
            Ok(g) => g,
            Err(e) => {
                let _ = writeln!(s, "**Not covered:** discovery failed: {e:#}.\n");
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
        if graph.targets().is_empty() && x.task.is_none() {
            let _ = writeln!(s, "**Not covered:** discovery never saw the goal signal, so the graph has no target to learn.\n");
            uncovered.push(x.world.to_string());
            continue;
        }
        let (wr, we) = x.world_batch.unwrap_or((a.runs, a.episodes));
        if x.world_batch.is_some() {
            let _ = writeln!(s, "World-mode learners here run {wr} runs × {we} episodes only (each failing episode runs to the 200-step limit).\n");
        }
        let task = match x.task {
            Some(name) => match SequenceGoals::new(&graph, &world, name) {
                Ok(t) => Some(t),
                Err(e) => {
                    let _ = writeln!(s, "**Not covered:** {e:#}.\n");
                    uncovered.push(x.world.to_string());
                    continue;
                }
            },
            None => None,
        };
        if let Some(t) = &task {
            let _ = writeln!(
                s,
                "Task learned: `{}` of the world file, {} goals in order, rewarded on completion.\n",
                t.name,
                t.len()
            );
        }
        let plan = |mode, algo, reward, judge| LearnPlan {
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
            learner: LearnerArgs::default(),
            task: task.clone(),
            judge,
        };
        let mut table = String::from(
            "| learner | episodes to converge | success | robot time to converge (s) | robot time, all episodes (s) |\n|---|---|---|---|---|\n",
        );
        let mut runs: Vec<(String, LearnPlan)> = vec![
            (
                "Q(λ), world mode".into(),
                plan(
                    Mode::World,
                    Algo::QLambda,
                    RewardArg::InverseSteps,
                    JudgeArg::Optimal,
                ),
            ),
            (
                "Q (λ = 0), world mode".into(),
                plan(
                    Mode::World,
                    Algo::Q,
                    RewardArg::InverseSteps,
                    JudgeArg::Optimal,
                ),
            ),
            (
                "shortest path (place graph), world".into(),
                plan(
                    Mode::World,
                    Algo::ShortestPath,
                    RewardArg::InverseSteps,
                    JudgeArg::Optimal,
                ),
            ),
            (
                "Q(λ), graph mode".into(),
                plan(
                    Mode::Graph,
                    Algo::QLambda,
                    RewardArg::InverseSteps,
                    JudgeArg::Optimal,
                ),
            ),
            (
                "Q(λ), graph mode, constant reward 20".into(),
                plan(
                    Mode::Graph,
                    Algo::QLambda,
                    RewardArg::Constant,
                    JudgeArg::Optimal,
                ),
            ),
        ];
        if x.sure_row {
            runs.insert(
                1,
                (
                    "Q(λ), world mode, judged: sure to reach the goal".into(),
                    plan(
                        Mode::World,
                        Algo::QLambda,
                        RewardArg::InverseSteps,
                        JudgeArg::Sure,
                    ),
                ),
            );
        }
        runs.insert(
            if x.sure_row { 2 } else { 1 },
            (
                "Q(λ), world mode, constant reward 20".into(),
                plan(
                    Mode::World,
                    Algo::QLambda,
                    RewardArg::Constant,
                    JudgeArg::Optimal,
                ),
            ),
        );
        if x.flat {
            runs.push((
                "flat Q(λ) on a grid, world".into(),
                plan(
                    Mode::World,
                    Algo::FlatQ,
                    RewardArg::InverseSteps,
                    JudgeArg::Optimal,
                ),
            ));
        }
        let mut hier_time = None;
        let mut flat_time = None;
        for (label, p) in runs {
            match learn(&graph, Some(&world), &p) {
                Ok(o) => {
                    table.push_str(&row(&label, &o));
                    if p.algo == Algo::QLambda
                        && p.mode == Mode::World
                        && p.reward == RewardArg::InverseSteps
                        && p.judge == JudgeArg::Optimal
                    {
                        hier_time = o.robot_time_to_converge_s.map(|b| b.mean);
                        if o.transitions.executed > 0 {
                            let t = o.transitions;
                            let _ = writeln!(s, "Q(λ) world mode: {} edges executed, {} as the graph says, {} unexpected, {} missed; {} of the unexpected were blocked (recognised as the node they started from).\n", t.executed, t.expected, t.unexpected, t.missed, t.blocked);
                        }
                        if let Some(e) = o.optimal_expected_edges {
                            let _ = writeln!(s, "Optimal walk: {} edges on the discovered graph's recorded transitions; {e:.2} edges on average for the best policy over the outcomes executed in the world (what world-mode convergence is judged against).\n", o.optimal_edges.map_or("—".into(), |e| e.to_string()));
                        }
                    }
                    if p.algo == Algo::QLambda
                        && p.reward == RewardArg::InverseSteps
                        && p.judge == JudgeArg::Optimal
                    {
                        if let Some([never, always]) =
                            successes_by_draw(&graph, &world, task.as_ref(), &o.tables, a.seed)?
                        {
                            let _ = writeln!(s, "Q(λ), {} mode: the {} learned policies executed with every per-episode draw forced (the door locked / unlocked in every episode): {never}/{n} and {always}/{n} reach the goal.\n", p.mode.label(), o.runs, n = o.runs);
                        }
                    }
                    if p.algo == Algo::FlatQ {
                        flat_time = o.robot_time_to_converge_s.map(|b| b.mean);
                    }
                }
                Err(e) => {
                    let _ = writeln!(table, "| {label} | failed: {e:#} | | | |");
                }
            }
        }
        s.push_str(&table);
        if let (Some(h), Some(f)) = (hier_time, flat_time) {
            let d = graph.statistics.robot_time_s;
            let _ = writeln!(
                s,
                "\nRobot time to converge, flat / hierarchical learning: {f:.0} s / {h:.0} s = {:.1}; \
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
            uncovered.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "_Generated in {:.0} s of wall time._",
        wall.elapsed().as_secs_f64()
    );
    print(&s);
    Ok(())
}
