//! `contex skill train|run`: learn a leaf skill on its world, execute a learned one.

use std::ops::ControlFlow;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use contex::learn::{
    plot_svg, Band, BandConfig, CostKind, EpisodeStats, LearningCurve, PlotConfig, PlotSeries,
};
use contex::record::{Event, Stamp};
use contex::skills::{
    run_skill, train_recorded, EpisodeReport, LearnerSpec, PolicySpec, PrimitiveOutcome, SkillCost,
    SkillFile, SkillTask, WorldSource, MAX_UPDATES,
};

use super::budget::BudgetArgs;
use super::output::{json, print, write_atomic, written_and_next, Next};
use super::progress;
use super::record::RecordArgs;

#[derive(Debug, Subcommand)]
pub enum SkillCommand {
    /// Learn a skill on its world (PoWER, REINFORCE or PI², as the skill file says).
    Train(TrainArgs),
    /// Execute a (learned) skill once, without exploration.
    Run(RunArgs),
}

#[derive(Debug, Args)]
pub struct TrainArgs {
    /// The skill file (`skills/*.skill.ron`) or a built-in skill's name (`lever-door`, …).
    skill: PathBuf,
    /// Updates (episodes), instead of the skill file's.
    #[arg(long)]
    episodes: Option<usize>,
    /// Seed of the run (plants and exploration).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the learning curve as CSV.
    #[arg(long, value_name = "FILE.csv")]
    csv: Option<PathBuf>,
    /// Write the learning curve as SVG.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
    /// Write the learned skill (the skill file with the learned parameters).
    #[arg(short, long, value_name = "FILE.ron")]
    output: Option<PathBuf>,
    /// Print machine-readable JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    budget: BudgetArgs,
    #[command(flatten)]
    record: RecordArgs,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The skill file, e.g. one written by `contex skill train -o`.
    skill: PathBuf,
    /// Seed of the plant (sensor noise, the drawn vegetable).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print machine-readable JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct TrainSummary<'a> {
    skill: &'a str,
    world: &'a str,
    learner: &'static str,
    score: &'static str,
    seed: u64,
    episodes: &'a [EpisodeReport],
    first_success: Option<usize>,
    success_after: Option<usize>,
}

fn learner_name(l: &LearnerSpec) -> &'static str {
    match l {
        LearnerSpec::Power { .. } => "PoWER",
        LearnerSpec::Reinforce { .. } => "REINFORCE",
        LearnerSpec::Pi2 { .. } => "PI2",
    }
}

fn curve_csv(reports: &[EpisodeReport]) -> String {
    let mut s = String::from("episode,trials,mean,min,max,success_rate,greedy,greedy_success\n");
    for r in reports {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            r.episode, r.trials, r.mean, r.min, r.max, r.success_rate, r.greedy, r.greedy_success
        ));
    }
    s
}

/// The learning curve through learn's plot: the roll-outs of each update as a mean line in a
/// min–max band, and the noiseless policy after it as a second line.
fn curve_svg(reports: &[EpisodeReport], title: &str, score: &str) -> String {
    let band = BandConfig {
        lower: 0.0,
        upper: 1.0,
    };
    let stats = |mean: f64, lo: f64, hi: f64, ep: usize, rate: f64| {
        let b = Band {
            mean,
            lower: lo,
            upper: hi,
            min: lo,
            max: hi,
        };
        EpisodeStats {
            episode: ep as u32,
            edges: b,
            length_m: b,
            robot_time_s: b,
            success_rate: rate,
        }
    };
    let trials = LearningCurve {
        band,
        episodes: reports
            .iter()
            .map(|r| stats(r.mean, r.min, r.max, r.episode, r.success_rate))
            .collect(),
    };
    let greedy = LearningCurve {
        band,
        episodes: reports
            .iter()
            .filter(|r| r.greedy.is_finite())
            .map(|r| {
                stats(
                    r.greedy,
                    r.greedy,
                    r.greedy,
                    r.episode,
                    f64::from(u8::from(r.greedy_success)),
                )
            })
            .collect(),
    };
    plot_svg(
        &[
            PlotSeries {
                label: "roll-outs of the update",
                curve: &trials,
            },
            PlotSeries {
                label: "noiseless policy after it",
                curve: &greedy,
            },
        ],
        &[],
        &PlotConfig {
            title: title.to_string(),
            cost: CostKind::Edges,
            x_label: "episode (update)".to_string(),
            y_label: Some(score.to_string()),
            ..PlotConfig::default()
        },
    )
}

fn load(path: &std::path::Path) -> Result<SkillFile> {
    // A file of that name first, else a built-in skill (`lever-door`, `cucumber-linear`, …).
    // The error names the file, line, column and field.
    if path.exists() {
        return Ok(SkillFile::load(path)?);
    }
    Ok(SkillFile::resolve(&path.display().to_string())?)
}

pub fn run(cmd: SkillCommand) -> Result<()> {
    match cmd {
        SkillCommand::Train(a) => train_cmd(a),
        SkillCommand::Run(a) => run_cmd(a),
    }
}

fn train_cmd(a: TrainArgs) -> Result<()> {
    let mut skill = load(&a.skill)?;
    if let Some(e) = a.episodes {
        if !(1..=MAX_UPDATES).contains(&e) {
            anyhow::bail!("--episodes {e}: expected 1 to {MAX_UPDATES}");
        }
        match &mut skill.learner {
            LearnerSpec::Power { episodes, .. }
            | LearnerSpec::Reinforce { episodes, .. }
            | LearnerSpec::Pi2 { episodes, .. } => *episodes = e,
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(a.seed);
    let total = skill.updates();
    let mut budget = a.budget.start(skill.max_training_robot_time_s())?;
    let mut spent = None;
    let tap = a.record.tap(Stamp::default())?;
    if let Ok(WorldSource::World(w)) = WorldSource::resolve(&skill.world) {
        tap.world(&w);
    }
    // Stamps carry the update the roll-outs belong to (from 1).
    tap.set_episode(Some(1));
    let bar = progress::bar(total as u64, "train");
    bar.set_message("updates");
    let result = train_recorded(
        &skill,
        &mut rng,
        &mut |r| {
            tap.event(&Event::PolicyUpdate {
                update: r.episode,
                value: r.mean,
            });
            tap.scalar("skill/mean", r.mean);
            tap.scalar("skill/noiseless", r.greedy);
            tap.scalar("skill/success_rate", r.success_rate);
            tap.set_episode(Some(r.episode as u64 + 1));
            bar.inc(1);
            bar.set_message(format!(
                "updates: mean {:.2}, {:.0} % reached the goal; noiseless {:.2}, {}",
                r.mean,
                100.0 * r.success_rate,
                r.greedy,
                if r.greedy_success {
                    "succeeds"
                } else {
                    "fails"
                }
            ));
            budget.spend(r.robot_time_s);
            spent = budget.spent();
            if spent.is_some() {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
        &tap,
    )
    .with_context(|| format!("training {}", a.skill.display()))?;
    bar.finish_and_clear();
    tap.set_episode(None);
    if let (Some(clock), true) = (spent, result.stopped) {
        // Keep what was learned: the skill after the last update done, and its curve.
        let _ = tap.finish();
        let skill_path = a.output.as_deref().map_or_else(
            || PathBuf::from(format!("{}.partial.skill.ron", skill.name)),
            |p| p.with_extension("partial.ron"),
        );
        let mut kept = Vec::new();
        if write_atomic(&skill_path, result.learned.to_ron().as_bytes()).is_ok() {
            kept.push(skill_path.display().to_string());
        }
        if let Some(p) = &a.csv {
            let p = super::learn::partial_path(p);
            if write_atomic(&p, curve_csv(&result.episodes).as_bytes()).is_ok() {
                kept.push(p.display().to_string());
            }
        }
        let kept = if kept.is_empty() {
            String::new()
        } else {
            format!(
                "; the skill after update {} of {total} is in {}",
                result.episodes.len(),
                kept.join(" and its curve in ")
            )
        };
        return Err(budget
            .error(clock, &format!("training {}", a.skill.display()), kept)
            .into());
    }
    tap.finish()?;
    if let Some(p) = &a.csv {
        write_atomic(p, curve_csv(&result.episodes).as_bytes())?;
    }
    if let Some(p) = &a.plot {
        let title = format!(
            "{} on {} ({})",
            skill.name,
            skill.world,
            learner_name(&skill.learner)
        );
        write_atomic(
            p,
            curve_svg(&result.episodes, &title, result.score).as_bytes(),
        )?;
    }
    if let Some(p) = &a.output {
        write_atomic(p, result.learned.to_ron().as_bytes())?;
    }
    let summary = TrainSummary {
        skill: &skill.name,
        world: &skill.world,
        learner: learner_name(&skill.learner),
        score: result.score,
        seed: a.seed,
        episodes: &result.episodes,
        first_success: result.first_success(),
        success_after: result.success_after(),
    };
    let then = match &a.output {
        Some(p) => vec![Next::new(
            format!("contex skill run {}", p.display()),
            "execute the learned skill once, on a fresh trial",
        )],
        None => Vec::new(),
    };
    let guide = written_and_next(
        [&a.csv, &a.plot, &a.output]
            .into_iter()
            .flatten()
            .chain(a.record.files()),
        then,
    );
    if a.json {
        print(&json(&summary)?);
        eprint!("{guide}");
    } else {
        let last = result.episodes.last();
        print(&(format!(
            "{} on {} with {}: {} updates, {} trials\nnoiseless policy first succeeds after update {}, and from update {} on\nfinal {} of the noiseless policy: {:.2}\nlearned parameters: {:.3?}\n",
            summary.skill,
            summary.world,
            summary.learner,
            result.episodes.len(),
            last.map_or(0, |e| e.trials),
            summary.first_success.map_or("-".to_string(), |e| e.to_string()),
            summary.success_after.map_or("-".to_string(), |e| e.to_string()),
            result.score,
            last.map_or(f64::NAN, |e| e.greedy),
            last.map(|e| e.parameters.clone()).unwrap_or_default(),
        ) + &guide));
    }
    Ok(())
}

#[derive(Serialize)]
struct RunSummary<'a> {
    skill: &'a str,
    world: &'a str,
    seed: u64,
    success: bool,
    outcome: &'a PrimitiveOutcome,
    /// Named phase or angle values at the end (cutting: phi_y, phi_z; door: angles in rad).
    phases: Vec<(&'static str, f64)>,
}

fn run_cmd(a: RunArgs) -> Result<()> {
    let skill = load(&a.skill)?;
    let out =
        run_skill(&skill, a.seed).with_context(|| format!("running {}", a.skill.display()))?;
    let mut phases = Vec::new();
    match (&skill.task, &skill.cost) {
        (SkillTask::Tff(t), _) => {
            if let PolicySpec::LinearCutting { geometry, .. }
            | PolicySpec::GaussianCutting { geometry, .. } = &t.policy
            {
                let inv = t.spec.frame.orientation.inverse();
                let start = inv * (out.start_pose.position_m - t.spec.frame.position_m);
                let end = inv * (out.final_pose.position_m - t.spec.frame.position_m);
                phases.push(("phi_y", geometry.phi_y(end.y, start.y)));
                phases.push(("phi_z", geometry.phi_z(end.z)));
            }
        }
        (SkillTask::ForceProfile(_), SkillCost::Door(c)) => {
            phases.push(("door_rad", c.door_angle(&out.final_pose.position_m)));
            phases.push(("handle_rad", c.handle_angle(&out.final_pose.position_m)));
        }
        _ => {}
    }
    let success = out.completed && out.goal_reached;
    let s = RunSummary {
        skill: &skill.name,
        world: &skill.world,
        seed: a.seed,
        success,
        outcome: &out,
        phases,
    };
    if a.json {
        print(&json(&s)?);
    } else {
        let phases: Vec<String> = s
            .phases
            .iter()
            .map(|(n, v)| format!("{n} {v:.3}"))
            .collect();
        print(&format!(
            "{} on {}: {}\nstopped by {} after {} steps ({:.3} s); goal reached: {}\nlargest measured force {:.2} N\n{}\n",
            s.skill,
            s.world,
            if success { "success" } else { "failure" },
            out.stop,
            out.steps,
            out.duration_s,
            out.goal_reached,
            out.max_force_n,
            phases.join(", ")
        ));
    }
    Ok(())
}

/// The leaf skills a world names (`explore.leaves`), trained on plants of that world and
/// added to its discovered graph as edges from the start node (`graph::train_leaf_edges`);
/// `contex run`'s hook. Nothing to do, and no randomness drawn, for a world that names none.
pub fn train_world_leaves(
    graph: &mut contex::graph::TaskGraph,
    world: &contex::world::schema::WorldDef,
    seed: u64,
) -> Result<Vec<contex::graph::LeafReport>> {
    if world.explore.leaves.is_empty() {
        return Ok(Vec::new());
    }
    // Its own stream, so that the leaves do not shift the learner's draws.
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x1EAF_5EED);
    contex::graph::train_leaf_edges(
        graph,
        &world.explore.leaves,
        |s| contex::world::Sim::new(world, s),
        world.explore.node_tolerance_m,
        &mut rng,
        &mut |_, _| {},
    )
    .with_context(|| format!("world `{}`", world.name))
}

/// One line per trained leaf skill for `contex run`'s summary.
pub fn leaf_lines(reports: &[contex::graph::LeafReport]) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    for r in reports {
        let _ = writeln!(
            s,
            "leaf skill `{}` ({}, {} trials): noiseless {} after {}; learned edge e{} n{} -> n{}{} {} ({:.1} s, peak {:.1} N)",
            r.skill,
            r.learner,
            r.trials,
            if r.goal_reached { "success" } else { "failure" },
            r.success_after_trials
                .map_or("no update".to_string(), |t| format!("{t} trials")),
            r.edge,
            r.from,
            r.to,
            if r.new_node { " (new node)" } else { "" },
            if r.goal_reached && r.completed {
                "reaches the goal"
            } else {
                "does not reach the goal"
            },
            r.duration_s,
            r.max_force_n
        );
    }
    s
}
