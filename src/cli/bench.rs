//! `contex bench`: how fast this build runs on this machine, measured on the workloads of
//! `benches/` (`contex::bench`): plant + CSF controller steps, a CDMP fit and roll-out,
//! discovery on generated mazes, and Q(λ) on a 40 × 40 maze graph. A quick look; the
//! criterion benchmarks (`cargo bench`) give the statistics.
//!
//! `--peers DIR` measures the stepping side by side with MuJoCo's C loop on the same 10x10
//! maze, from the peers kit set up in DIR (`setup.sh DIR`: `DIR/venv`, `DIR/bench/maze.py`):
//! rounds of ours then theirs, back to back, both in thread CPU time (which other processes on
//! the cores do not inflate the way they inflate wall time), and prints the ratio per round.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use contex::bench::{
    csf_steps, maze_learning_workload, ms_per_call, synthetic_demo, thread_cpu_ns, Clock,
};
use contex::dmp::{rms_errors, CartesianDmp, DmpConfig};
use contex::graph::{Discoverer, DiscoveryConfig, Strategy};
use contex::learn::{bfs_path, run_many, BandConfig, OptimalCost};
use contex::world::truth::ground_truth;
use contex::world::{generate_maze, resolve_world, MazeSpec, Plant, Sim};

use super::output::{json, print};
use super::progress::spinner;

/// One benchmark.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BenchKind {
    /// Plant + CSF controller steps per second on the built-in maze, the 10x10 maze and a
    /// generated 100x100 maze.
    Step,
    /// CDMP fit (50 basis functions) of a 1000-sample pose trajectory, and its roll-out.
    Dmp,
    /// Discovery (Algorithm 1) on generated perfect mazes of the `--sizes` given.
    Discover,
    /// Q(λ), 20 runs × 50 episodes on the graph of a 40 × 40 perfect maze.
    Learn,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Only these benchmarks (comma-separated) [default: all, none with `--peers`]
    #[arg(long, value_enum, value_delimiter = ',', value_name = "KIND,...")]
    only: Vec<BenchKind>,
    /// Maze sides for the discovery benchmark (n for an n x n maze); 40 takes minutes.
    #[arg(long, value_delimiter = ',', value_name = "N,...", default_values_t = [5, 10, 20])]
    sizes: Vec<usize>,
    /// Exploration strategy of the discovery benchmark.
    #[arg(long, value_enum, default_value = "wall-follow")]
    strategy: super::explore::StrategyArg,
    /// Print machine-readable JSON.
    #[arg(long)]
    json: bool,
    /// Also step MuJoCo's C loop on the same 10x10 maze, from the peers kit set up in DIR
    /// (`setup.sh DIR`), back to back with ours, and print the ratios.
    #[arg(long, value_name = "DIR")]
    peers: Option<PathBuf>,
    /// Rounds of the side-by-side comparison (ours, then MuJoCo's, per round).
    #[arg(long, default_value_t = 3, value_name = "N")]
    rounds: u32,
}

#[derive(Debug, Default, Serialize)]
struct BenchReport {
    #[serde(skip_serializing_if = "Vec::is_empty")]
    step: Vec<StepResult>,
    #[serde(skip_serializing_if = "Option::is_none")]
    dmp: Option<DmpResult>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    discover: Vec<DiscoverResult>,
    #[serde(skip_serializing_if = "Option::is_none")]
    learn: Option<LearnResult>,
    #[serde(skip_serializing_if = "Option::is_none")]
    peers: Option<PeersResult>,
}

/// Ours against MuJoCo's C loop on maze10x10, round by round.
#[derive(Debug, Serialize)]
struct PeersResult {
    mujoco: String,
    walls: u32,
    steps: u64,
    rounds: Vec<PeerRound>,
    /// The median over the rounds of ours ÷ MuJoCo's steps per CPU second.
    median_ratio: f64,
}

#[derive(Debug, Serialize)]
struct PeerRound {
    /// Plant + CSF controller on maze10x10, steps per second of thread CPU time.
    ours_steps_per_s: f64,
    /// MuJoCo's `mj_step(m, d, nstep)` on the kit's maze, steps per second of thread CPU time.
    mujoco_steps_per_s: f64,
    /// MuJoCo's rate in wall time (inflated by other load, for reference).
    mujoco_wall_steps_per_s: f64,
    ratio: f64,
}

/// What the peer script prints.
#[derive(Debug, serde::Deserialize)]
struct MujocoRun {
    mujoco: String,
    walls: u32,
    cpu_steps_per_s: f64,
    wall_steps_per_s: f64,
}

/// The MuJoCo side, run with the kit's Python as `python -c SCRIPT KIT_BENCH_DIR N REPS`.
const MUJOCO_SCRIPT: &str = include_str!("../../benches/peers/mujoco_maze.py");

/// Steps per side and batch in the side-by-side comparison.
const PEER_STEPS: u64 = 200_000;

/// Steps per CPU second of plant + CSF controller on `sim`: the best of 3 batches of `steps`.
fn ours_cpu_steps_per_s(sim: &Sim, steps: u64) -> Result<f64> {
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t0 = thread_cpu_ns().context("thread CPU time is not reported on this platform")?;
        std::hint::black_box(csf_steps(sim, steps));
        let t1 = thread_cpu_ns().context("thread CPU time is not reported on this platform")?;
        best = best.min((t1 - t0) as f64 * 1e-9);
    }
    Ok(steps as f64 / best)
}

fn mujoco_run(python: &Path, kit: &Path, steps: u64) -> Result<MujocoRun> {
    let out = Command::new(python)
        .arg("-c")
        .arg(MUJOCO_SCRIPT)
        .arg(kit)
        .arg(steps.to_string())
        .arg("3")
        .output()
        .with_context(|| format!("running {}", python.display()))?;
    if !out.status.success() {
        bail!(
            "the MuJoCo peer script failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.trim())
        .with_context(|| format!("reading the MuJoCo peer script's output {:?}", text.trim()))
}

fn bench_peers(dir: &Path, rounds: u32) -> Result<PeersResult> {
    let python = dir.join("venv/bin/python");
    let kit = dir.join("bench");
    if !python.is_file() || !kit.join("maze.py").is_file() {
        bail!(
            "--peers {}: no venv/bin/python and bench/maze.py there; set the kit up with \
             `bash setup.sh {}` first",
            dir.display(),
            dir.display()
        );
    }
    let (world, _) = resolve_world("maze10x10")?;
    let sim = Sim::new(&world, 1);
    let progress = spinner("peers");
    let mut out = Vec::new();
    let mut version = (String::new(), 0);
    for k in 0..rounds.max(1) {
        progress.set_message(format!("round {}: ours", k + 1));
        let ours = ours_cpu_steps_per_s(&sim, PEER_STEPS)?;
        progress.set_message(format!("round {}: MuJoCo", k + 1));
        let theirs = mujoco_run(&python, &kit, PEER_STEPS)?;
        version = (theirs.mujoco.clone(), theirs.walls);
        out.push(PeerRound {
            ours_steps_per_s: ours,
            mujoco_steps_per_s: theirs.cpu_steps_per_s,
            mujoco_wall_steps_per_s: theirs.wall_steps_per_s,
            ratio: ours / theirs.cpu_steps_per_s,
        });
    }
    progress.finish_and_clear();
    let mut ratios: Vec<f64> = out.iter().map(|r| r.ratio).collect();
    ratios.sort_by(f64::total_cmp);
    Ok(PeersResult {
        mujoco: version.0,
        walls: version.1,
        steps: PEER_STEPS,
        median_ratio: ratios[ratios.len() / 2],
        rounds: out,
    })
}

#[derive(Debug, Serialize)]
struct StepResult {
    world: String,
    steps: u64,
    steps_per_s: f64,
    /// Simulated seconds per wall-clock second.
    real_time_factor: f64,
}

#[derive(Debug, Serialize)]
struct DmpResult {
    samples: usize,
    basis: usize,
    fit_ms: f64,
    rollout_ms: f64,
    /// The clock of the two times: thread CPU time, or wall time where that is not reported.
    clock: Clock,
    rms_position_m: f64,
    rms_angle_rad: f64,
}

#[derive(Debug, Serialize)]
struct DiscoverResult {
    maze: String,
    truth_nodes: usize,
    nodes: usize,
    edges: usize,
    strategy: String,
    passes: usize,
    iterations: usize,
    corridor_m: f64,
    robot_time_s: f64,
    robot_s_per_corridor_m: f64,
    wall_time_s: f64,
}

#[derive(Debug, Serialize)]
struct LearnResult {
    states: u32,
    runs: u32,
    episodes: u32,
    steps: u64,
    wall_time_s: f64,
    steps_per_s: f64,
    /// Runs whose greedy policy was optimal from some episode on.
    converged: u32,
    median_episodes: Option<f64>,
    /// Share of the runs whose last episode reached the goal, and its mean edges.
    last_success_rate: f64,
    last_mean_edges: f64,
    optimal_edges: u32,
}

const STEPS: u64 = 20_000;

fn bench_step() -> Result<Vec<StepResult>> {
    let mut out = Vec::new();
    // A generated 100x100 maze (20 000 tubes) shows that the contact query does not grow
    // with the maze.
    let big = generate_maze(&MazeSpec {
        cols: 100,
        rows: 100,
        seed: 1,
        ..MazeSpec::default()
    })?;
    for name in ["maze", "maze10x10", "maze100x100"] {
        let world = if name == "maze100x100" {
            big.clone()
        } else {
            resolve_world(name)?.0
        };
        let sim = Sim::new(&world, 1);
        let period = sim.control_period_s();
        let progress = spinner("step");
        progress.set_message(name.to_string());
        // The best of 5 batches: the one least disturbed by other load.
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let t = Instant::now();
            std::hint::black_box(csf_steps(&sim, STEPS));
            best = best.min(t.elapsed().as_secs_f64());
        }
        progress.finish_and_clear();
        out.push(StepResult {
            world: name.into(),
            steps: STEPS,
            steps_per_s: STEPS as f64 / best,
            real_time_factor: STEPS as f64 * period / best,
        });
    }
    Ok(out)
}

fn bench_dmp() -> Result<DmpResult> {
    let progress = spinner("dmp");
    let demo = synthetic_demo(1000, 1.0, 170.0, false);
    let config = DmpConfig::with_basis(50);
    let dmp = CartesianDmp::fit(&demo, &config)?;
    let rollout = dmp.rollout(0.001, 1.0)?;
    let errors = rms_errors(&demo, &rollout)?;
    let (fit_ms, clock) = ms_per_call(10, 10, || CartesianDmp::fit(&demo, &config));
    let (rollout_ms, _) = ms_per_call(10, 10, || dmp.rollout(0.001, 1.0));
    progress.finish_and_clear();
    Ok(DmpResult {
        samples: demo.len(),
        basis: 50,
        fit_ms,
        rollout_ms,
        clock,
        rms_position_m: errors.rms_position_m,
        rms_angle_rad: errors.rms_angle_rad,
    })
}

fn bench_discover(sizes: &[usize], strategy: Strategy) -> Result<Vec<DiscoverResult>> {
    let mut out = Vec::new();
    for &n in sizes {
        if !(2..=100).contains(&n) {
            bail!("--sizes: {n} is not a maze side in 2..=100");
        }
        let world = generate_maze(&MazeSpec {
            cols: n,
            rows: n,
            seed: 1,
            ..MazeSpec::default()
        })?;
        let truth = ground_truth(&world);
        let corridor_m: f64 = truth.edges.iter().map(|e| e.length_m).sum::<f64>() / 2.0;
        let progress = spinner("discover");
        progress.set_message(format!("{n}x{n}"));
        let mut sim = Sim::new(&world, 1);
        let t = Instant::now();
        let d = Discoverer::new(DiscoveryConfig {
            strategy,
            ..DiscoveryConfig::for_world(&world)
        })?
        .run(&mut sim)
        .with_context(|| format!("exploring the {n}x{n} maze"))?;
        let wall_time_s = t.elapsed().as_secs_f64();
        progress.finish_and_clear();
        out.push(DiscoverResult {
            maze: format!("{n}x{n}"),
            truth_nodes: truth.nodes.len(),
            nodes: d.nodes.len(),
            edges: d.edges.len(),
            strategy: format!("{strategy:?}"),
            passes: d.stats.passes,
            iterations: d.stats.iterations,
            corridor_m,
            robot_time_s: d.stats.robot_time_s,
            robot_s_per_corridor_m: d.stats.robot_time_s / corridor_m,
            wall_time_s,
        });
    }
    Ok(out)
}

fn bench_learn() -> Result<LearnResult> {
    let progress = spinner("learn");
    let (env, learner, runs) = maze_learning_workload();
    let optimal = bfs_path(env.graph(), env.start(), env.goal())?
        .context("a spanning tree connects its corners")?;
    let t = Instant::now();
    let (result, _) = run_many(
        &learner,
        &runs,
        |_| Ok(env.clone()),
        &mut OptimalCost::edges(optimal.edges.len() as u32),
        &mut ChaCha8Rng::seed_from_u64(7),
    )?;
    let wall_time_s = t.elapsed().as_secs_f64();
    progress.finish_and_clear();
    let steps: u64 = result
        .runs
        .iter()
        .flat_map(|r| r.episodes.iter())
        .map(|e| u64::from(e.steps))
        .sum();
    let conv = result.convergence(&BandConfig::default())?;
    let curve = result.curve(&BandConfig::default())?;
    let last = curve.episodes.last().context("50 episodes")?;
    Ok(LearnResult {
        states: env.graph().num_nodes(),
        runs: runs.runs,
        episodes: runs.episodes,
        steps,
        wall_time_s,
        steps_per_s: steps as f64 / wall_time_s,
        converged: conv.converged,
        median_episodes: conv.median,
        last_success_rate: last.success_rate,
        last_mean_edges: last.edges.mean,
        optimal_edges: optimal.edges.len() as u32,
    })
}

fn text(r: &BenchReport) -> String {
    let mut s = String::new();
    for x in &r.step {
        let _ = writeln!(
            s,
            "step      {:<10} {:>10.0} steps/s ({:.0}x real time)",
            x.world, x.steps_per_s, x.real_time_factor
        );
    }
    if let Some(d) = &r.dmp {
        let clock = match d.clock {
            Clock::ThreadCpu => "CPU time",
            Clock::Wall => "wall time",
        };
        let _ = writeln!(
            s,
            "dmp       fit {} samples, {} basis: {:.2} ms; {}-step roll-out: {:.2} ms ({clock}); \
             RMS error {:.2e} m, {:.2e} rad",
            d.samples,
            d.basis,
            d.fit_ms,
            d.samples,
            d.rollout_ms,
            d.rms_position_m,
            d.rms_angle_rad
        );
    }
    for x in &r.discover {
        let _ = writeln!(
            s,
            "discover  {:<7} {:>4}/{:<4} nodes, {:>5} edges, {:>5} passes, {:>4} iterations \
             ({}), {:>8.1} s robot time ({:.1} s per m of corridor), {:.2} s wall",
            x.maze,
            x.nodes,
            x.truth_nodes,
            x.edges,
            x.passes,
            x.iterations,
            x.strategy,
            x.robot_time_s,
            x.robot_s_per_corridor_m,
            x.wall_time_s
        );
    }
    if let Some(l) = &r.learn {
        let _ = writeln!(
            s,
            "learn     Q(λ) {} runs x {} episodes, {} states: {} steps in {:.2} s ({:.1} M steps/s); \
             last episode: {:.0} % reach the goal, {:.0} edges on average (optimal {}); {}/{} runs converged",
            l.runs,
            l.episodes,
            l.states,
            l.steps,
            l.wall_time_s,
            l.steps_per_s / 1e6,
            100.0 * l.last_success_rate,
            l.last_mean_edges,
            l.optimal_edges,
            l.converged,
            l.runs
        );
    }
    if let Some(p) = &r.peers {
        for (k, x) in p.rounds.iter().enumerate() {
            let _ = writeln!(
                s,
                "peers     maze10x10 round {}: ours {:>9.0} steps/s, MuJoCo {} C loop ({} walls) \
                 {:>8.0} steps/s (CPU time; {:.0} in wall time): {:.1}x",
                k + 1,
                x.ours_steps_per_s,
                p.mujoco,
                p.walls,
                x.mujoco_steps_per_s,
                x.mujoco_wall_steps_per_s,
                x.ratio
            );
        }
        let _ = writeln!(
            s,
            "peers     maze10x10 ours / MuJoCo: {:.1}x (median of {} rounds)",
            p.median_ratio,
            p.rounds.len()
        );
    }
    s
}

pub fn run(a: BenchArgs) -> Result<()> {
    // `--peers` alone is the side-by-side comparison only.
    let all = a.only.is_empty() && a.peers.is_none();
    let on = |k: BenchKind| all || a.only.contains(&k);
    if on(BenchKind::Discover) && a.sizes.is_empty() {
        bail!("--sizes: give at least one maze side");
    }
    let mut report = BenchReport::default();
    if on(BenchKind::Step) {
        report.step = bench_step()?;
    }
    if on(BenchKind::Dmp) {
        report.dmp = Some(bench_dmp()?);
    }
    if on(BenchKind::Discover) {
        report.discover = bench_discover(&a.sizes, a.strategy.strategy())?;
    }
    if on(BenchKind::Learn) {
        report.learn = Some(bench_learn()?);
    }
    if let Some(dir) = &a.peers {
        report.peers = Some(bench_peers(dir, a.rounds)?);
    }
    if a.json {
        print(&json(&report)?);
    } else {
        print(&text(&report));
    }
    Ok(())
}
