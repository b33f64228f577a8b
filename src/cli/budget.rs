//! `--max-robot-time` and `--max-wall-time`: the budgets of the long commands (`explore`,
//! `run`, `learn`, `skill train`).
//!
//! A budget is spent by what the robot does: discovery's passes, learning episodes, skill
//! roll-outs. Each command checks it where its work divides (between discovery's passes,
//! after every learning episode, after every skill update), so a run ends at most one such
//! piece past the budget, and every piece is itself bounded (a pass by its stall and time
//! limits, an episode by `--max-steps`, a roll-out by [`contex::skills::MAX_ROLLOUT_S`]).
//! A spent budget ends the command with [`Spent`] (exit code 4), after it has written what
//! it has so far as `*.partial.*` files.
//!
//! **Defaults.** Robot time: [`TOURS_PER_RUN`] tours of the world
//! ([`contex::world::truth::tour_bound_s`], every corridor once each way at the
//! controller's speed) for discovery, the same for each learning episode in the world (none
//! for learning on the graph's recorded transitions, where no robot moves), and for skill
//! training the most its skill file allows (updates × (roll-outs + evaluations) × the
//! longest roll-out). Wall-clock time: no bound, so that what a command does never depends
//! on the machine unless asked.

use std::time::Instant;

use anyhow::{bail, Result};
use clap::Args;

use contex::world::schema::WorldDef;

/// The robot-time default, in tours of the world ([`contex::world::truth::tour_bound_s`]):
/// discovery of the built-in worlds takes 3 (door, bayonet) to 16 (gearbox) tours.
pub const TOURS_PER_RUN: f64 = 20.0;

/// The largest budget either flag accepts, in s (a year).
pub const MAX_BUDGET_S: f64 = 3.15e7;

/// The budget flags.
#[derive(Clone, Copy, Debug, Default, Args)]
pub struct BudgetArgs {
    /// Most robot time the command may take, in s; when it is spent the command stops,
    /// writes what it has as *.partial.* files and exits with code 4 [default: 20 tours of
    /// the world per discovery and per learning episode in the world (none for learning on
    /// the graph); a skill file's own worst case]
    #[arg(long, value_name = "SECONDS")]
    pub max_robot_time: Option<f64>,
    /// Most wall-clock time the command may take, in s, with the same ending [default: no
    /// bound]
    #[arg(long, value_name = "SECONDS")]
    pub max_wall_time: Option<f64>,
}

/// A spent budget: the error a command ends with once it has kept what it has (exit code 4).
#[derive(Debug, thiserror::Error)]
#[error("{what} did not finish within {limit_s} s of {clock} ({flag}){kept}")]
pub struct Spent {
    /// What was cut, e.g. "learning".
    pub what: String,
    /// The budget, in s.
    pub limit_s: f64,
    /// "robot time" or "wall-clock time".
    pub clock: &'static str,
    /// The flag that sets it.
    pub flag: &'static str,
    /// What was kept, e.g. "; 3 of 20 runs are in runs.partial.csv".
    pub kept: String,
}

/// Which budget ran out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Clock {
    /// `--max-robot-time`.
    Robot,
    /// `--max-wall-time`.
    Wall,
}

/// A command's budget as it is spent.
#[derive(Clone, Debug)]
pub struct Budget {
    /// Most robot time, in s.
    pub robot_s: f64,
    /// Most wall-clock time, in s.
    pub wall_s: Option<f64>,
    spent_robot_s: f64,
    started: Instant,
}

/// A budget value from the command line: positive, finite, at most [`MAX_BUDGET_S`].
fn checked(flag: &str, v: Option<f64>) -> Result<Option<f64>> {
    match v {
        Some(s) if !(s.is_finite() && s > 0.0 && s <= MAX_BUDGET_S) => {
            bail!("{flag} {s}: expected a positive number of seconds, at most {MAX_BUDGET_S:e}")
        }
        _ => Ok(v),
    }
}

impl BudgetArgs {
    /// The budget these flags set, with `default_robot_s` (`f64::INFINITY` for none) where
    /// `--max-robot-time` is not given; the clock starts now.
    pub fn start(self, default_robot_s: f64) -> Result<Budget> {
        let robot = checked("--max-robot-time", self.max_robot_time)?;
        let wall_s = checked("--max-wall-time", self.max_wall_time)?;
        Ok(Budget {
            robot_s: robot.unwrap_or(default_robot_s),
            wall_s,
            spent_robot_s: 0.0,
            started: Instant::now(),
        })
    }
}

/// The robot time of one tour of `world` at the discovery controller's speed.
pub fn tour_s(world: &WorldDef) -> f64 {
    let speed = contex::graph::csf_config_for_world(world)
        .setpoint
        .speed_m_per_s;
    contex::world::truth::tour_bound_s(world, speed)
}

impl Budget {
    /// Give discovery what is left of this budget
    /// ([`DiscoveryConfig::max_robot_time_s`](contex::graph::DiscoveryConfig::max_robot_time_s)
    /// and `max_wall_time_s`).
    pub fn limit(&self, cfg: &mut contex::graph::DiscoveryConfig) {
        // Discovery refuses a budget of 0; one that is spent already ends it at its first
        // check.
        cfg.max_robot_time_s = self.robot_left_s().clamp(f64::MIN_POSITIVE, f64::MAX);
        cfg.max_wall_time_s = self.wall_left_s().map(|w| w.max(f64::MIN_POSITIVE));
    }

    /// Count `robot_s` of robot time as spent.
    pub fn spend(&mut self, robot_s: f64) {
        if robot_s.is_finite() {
            self.spent_robot_s += robot_s.max(0.0);
        }
    }

    /// Robot time left, in s (0 once spent).
    pub fn robot_left_s(&self) -> f64 {
        (self.robot_s - self.spent_robot_s).max(0.0)
    }

    /// Wall-clock time left, in s (`None`: no bound).
    pub fn wall_left_s(&self) -> Option<f64> {
        self.wall_s
            .map(|w| (w - self.started.elapsed().as_secs_f64()).max(0.0))
    }

    /// Which budget is spent, if one is.
    pub fn spent(&self) -> Option<Clock> {
        if self.spent_robot_s > self.robot_s {
            return Some(Clock::Robot);
        }
        match self.wall_s {
            Some(w) if self.started.elapsed().as_secs_f64() > w => Some(Clock::Wall),
            _ => None,
        }
    }

    /// The error for `clock` running out while doing `what`; `kept` says what was written.
    pub fn error(&self, clock: Clock, what: &str, kept: String) -> Spent {
        let (limit_s, clock, flag) = match clock {
            Clock::Robot => (self.robot_s, "robot time", "--max-robot-time"),
            Clock::Wall => (
                self.wall_s.unwrap_or(f64::INFINITY),
                "wall-clock time",
                "--max-wall-time",
            ),
        };
        Spent {
            what: what.to_string(),
            limit_s,
            clock,
            flag,
            kept,
        }
    }
}

/// Learning stopped by its budget: every episode so far ([`contex::learn::LearnError::Stopped`]),
/// for the command to write before it reports [`Spent`].
#[derive(Debug, thiserror::Error)]
#[error("learning was stopped by its budget")]
pub struct LearningStopped(pub Box<contex::learn::Runs>);

/// An [`EpisodeObserver`](contex::learn::EpisodeObserver) that spends the robot time of
/// every episode from a [`Budget`] and ends the batch once it is spent; everything else goes
/// to `inner`.
pub struct Metered<'a> {
    inner: &'a mut dyn contex::learn::EpisodeObserver,
    budget: &'a mut Budget,
    /// The budget that ended the batch, if one did.
    pub spent: Option<Clock>,
}

impl<'a> Metered<'a> {
    /// Watch with `inner`, spending from `budget`.
    pub fn new(
        inner: &'a mut dyn contex::learn::EpisodeObserver,
        budget: &'a mut Budget,
    ) -> Metered<'a> {
        Metered {
            inner,
            budget,
            spent: None,
        }
    }
}

impl contex::learn::EpisodeObserver for Metered<'_> {
    fn episode_started(&mut self, run: contex::learn::RunId, episode: u32) {
        self.inner.episode_started(run, episode);
    }

    fn episode_finished(
        &mut self,
        run: contex::learn::RunId,
        episode: u32,
        record: &contex::learn::EpisodeRecord,
        reward: f64,
    ) {
        self.budget.spend(record.cost.robot_time_s);
        self.inner.episode_finished(run, episode, record, reward);
    }

    fn proceed(&mut self) -> std::ops::ControlFlow<()> {
        if let Some(c) = self.budget.spent() {
            self.spent = Some(c);
            return std::ops::ControlFlow::Break(());
        }
        self.inner.proceed()
    }
}

/// A learning error with [`contex::learn::LearnError::Stopped`] turned into
/// [`LearningStopped`], which keeps the runs for the command to write.
pub fn stopped<E: std::error::Error + Send + Sync + 'static>(
    e: contex::learn::LearnError<E>,
) -> anyhow::Error {
    match e {
        contex::learn::LearnError::Stopped { runs } => LearningStopped(runs).into(),
        e => e.into(),
    }
}
