//! Skill files (`skills/*.skill.ron`): a world, a task (a TFF specification with its policy,
//! or a force-profile skill), a learner with its parameters, and the task's cost; and the
//! training loops that learn them on the world through [`Plant`] only.
//!
//! ```text
//! Skill(
//!     name: "cut-cucumber",
//!     world: "cucumber",
//!     task: Tff(spec: TaskSpec(...), policy: LinearCutting(theta: (0.0, 0.0, 3.0))),
//!     learner: Power(std: [60.0, 20.0, 4.0], episodes: 6, trials: 10),
//!     cost: Cutting(()),
//! )
//! ```
//!
//! A learned skill is the same file with the learned parameters in the task; `contex skill
//! run` executes it. Malformed or unsafe files (an axis missing, no force limit, a NaN, a
//! wrong parameter count) are rejected with the file, line, column and field, as are budgets
//! beyond the documented caps ([`MAX_UPDATES`], [`MAX_ROLLOUTS_PER_UPDATE`],
//! [`MAX_EVALUATIONS`], [`MAX_ROLLOUT_S`]), which would otherwise exhaust memory or run for days.
//!
//! **Evaluation.** After every update the noiseless policy (the mean θ, no exploration) is
//! executed `evaluations` times on a separate plant with its own seed; it *succeeds* when
//! every one of them reaches the world's goal (cut through; door open). These roll-outs are
//! not used for learning and not counted as trials.

use std::cell::Cell;
use std::ops::ControlFlow;

use rand::RngCore;
use serde::{Deserialize, Serialize};

use crate::math::Wrench;
use crate::record::{Tap, TappedPlant};
use crate::world::{
    parse_cutting_world, parse_world, resolve_cutting_world, resolve_world, CuttingSim,
    Measurement, Plant, PlantError, Sim,
};

use super::cutting::{CuttingReward, CuttingTrace};
use super::error::SkillError;
use super::force_profile::{DoorCost, DoorCostTrace, ForceProfileSkill};
use super::pi2::{ControlCost, Pi2, Pi2AxisSpec, Pi2Config, Pi2Rollout};
use super::policy::{DifferentiablePolicy, Parameterized};
use super::power::{Power, PowerConfig, PowerTrial};
use super::primitive::{BuiltPolicy, PolicySpec, PrimitiveError, TffPrimitive};
use super::reinforce::{Eligibility, NoisyPolicy, Reinforce, ReinforceConfig};
use super::tff::spec::{locate_keys, validate_raw, RawSpec};
use super::tff::{SpecError, StopReason, TffConfig, TffController};

/// What a skill executes.
// Built once per skill file, never in a loop: the size difference does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SkillTask {
    /// A task-frame specification and its policy.
    Tff(TffPrimitive),
    /// A demonstrated path with learned force profiles.
    ForceProfile(ForceProfileSkill),
}

/// The learner and its budget.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LearnerSpec {
    /// PoWER (Padalkar et al. 2020, Eq. 7): `episodes` updates of `trials` roll-outs each,
    /// exploration standard deviations `std` (one per parameter, parameter units).
    Power {
        /// Exploration standard deviations.
        std: Vec<f64>,
        /// Updates.
        episodes: usize,
        /// Roll-outs per update.
        trials: usize,
        /// PoWER settings.
        #[serde(default)]
        config: PowerConfig,
    },
    /// Episodic REINFORCE with per-step action noise of `noise_std` (N) on the policy's
    /// set-point.
    Reinforce {
        /// Per-step noise standard deviation, in set-point units (N).
        noise_std: f64,
        /// Updates.
        episodes: usize,
        /// Roll-outs per update.
        trials: usize,
        /// REINFORCE settings.
        #[serde(default)]
        config: ReinforceConfig,
    },
    /// PI² over the force profiles of a force-profile skill (Kalakrishnan et al. 2011).
    Pi2 {
        /// Updates.
        episodes: usize,
        /// New roll-outs per update.
        rollouts: usize,
        /// PI² settings.
        #[serde(default)]
        config: Pi2Config,
        /// The control cost R of every profile.
        #[serde(default)]
        control_cost: ControlCost,
    },
}

/// The task's cost or reward, computed from what the skill measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SkillCost {
    /// The cutting reward (Padalkar et al. 2020, Eq. 8), higher is better.
    Cutting(#[serde(default)] CuttingReward),
    /// The door cost (Kalakrishnan et al. 2011), lower is better.
    Door(#[serde(default)] DoorCost),
}

/// A skill file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Skill")]
pub struct SkillFile {
    /// Short name.
    pub name: String,
    /// What the skill does.
    #[serde(default)]
    pub description: String,
    /// The world: a built-in name (`cucumber`, `banana`, `lever-door`, …) or a path.
    pub world: String,
    /// What is executed.
    pub task: SkillTask,
    /// How it is learned.
    pub learner: LearnerSpec,
    /// How a roll-out is scored.
    pub cost: SkillCost,
    /// Noiseless evaluation roll-outs after every update (default 3).
    #[serde(default = "default_evaluations")]
    pub evaluations: usize,
}

fn default_evaluations() -> usize {
    3
}

/// The file as read: the specification raw, so that its validation can name lines.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename = "Skill")]
struct RawSkill {
    name: String,
    #[serde(default)]
    description: String,
    world: String,
    task: RawTask,
    learner: LearnerSpec,
    cost: SkillCost,
    #[serde(default = "default_evaluations")]
    evaluations: usize,
}

#[derive(Deserialize)]
#[allow(clippy::large_enum_variant)]
enum RawTask {
    Tff { spec: RawSpec, policy: PolicySpec },
    ForceProfile(ForceProfileSkill),
}

/// Why a skill file could not be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SkillFileError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Io {
        /// The file.
        file: String,
        /// The system's message.
        message: String,
    },
    /// Not RON, or not the schema.
    #[error("{file}:{line}:{column}: {}{message}", field.as_ref().map(|f| format!("field `{f}`: ")).unwrap_or_default())]
    Syntax {
        /// The file.
        file: String,
        /// Line from 1.
        line: usize,
        /// Column from 1.
        column: usize,
        /// The field being read, if known.
        field: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// The task specification is invalid.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// A value is out of range.
    #[error("{file}:{line}:{column}: field `{field}`: {message}")]
    Invalid {
        /// The file.
        file: String,
        /// Line from 1.
        line: usize,
        /// Column from 1.
        column: usize,
        /// The field.
        field: String,
        /// What is wrong and what would be valid.
        message: String,
    },
}

/// Most updates (`learner.episodes`) a skill file may ask for.
pub const MAX_UPDATES: usize = 10_000;

/// Most roll-outs per update (`learner.trials`, `learner.rollouts`) a skill file may ask for:
/// a batch is held in memory while it is weighted.
pub const MAX_ROLLOUTS_PER_UPDATE: usize = 10_000;

/// Most noiseless evaluation roll-outs after each update (`evaluations`).
pub const MAX_EVALUATIONS: usize = 1_000;

/// Longest robot time one roll-out may take, in s: a TFF specification's `max_duration_s`, a
/// force profile's duration (its path's last time).
pub const MAX_ROLLOUT_S: f64 = 3_600.0;

/// What range a validated number must lie in.
#[derive(Clone, Copy)]
enum Bound {
    Any,
    NonNegative,
    Positive,
}

struct At<'a> {
    file: &'a str,
    text: &'a str,
}

impl At<'_> {
    fn invalid(&self, field: &str, message: impl Into<String>) -> SkillFileError {
        let keys: Vec<&str> = field
            .split('.')
            .map(|k| k.split('[').next().unwrap_or(k))
            .collect();
        let (line, column) = locate_keys(self.text, &keys);
        SkillFileError::Invalid {
            file: self.file.to_string(),
            line,
            column,
            field: field.to_string(),
            message: message.into(),
        }
    }

    /// Every value finite and within `bound`.
    fn finite_all(&self, field: &str, values: &[f64], bound: Bound) -> Result<(), SkillFileError> {
        for (i, v) in values.iter().enumerate() {
            if !v.is_finite() {
                return Err(self.invalid(
                    field,
                    format!("value {i} is {v} (expected a finite number)"),
                ));
            }
            let (ok, expected) = match bound {
                Bound::Any => (true, ""),
                Bound::NonNegative => (*v >= 0.0, ">= 0"),
                Bound::Positive => (*v > 0.0, "> 0"),
            };
            if !ok {
                return Err(self.invalid(field, format!("value {i} is {v} (expected {expected})")));
            }
        }
        Ok(())
    }

    /// A count from 1 to `cap`.
    fn count(&self, field: &str, n: usize, cap: usize) -> Result<(), SkillFileError> {
        if n == 0 {
            return Err(self.invalid(field, format!("is 0 (expected 1 to {cap})")));
        }
        if n > cap {
            return Err(self.invalid(field, format!("is {n} (expected 1 to {cap})")));
        }
        Ok(())
    }

    /// A roll-out's robot time within [`MAX_ROLLOUT_S`].
    fn duration(&self, field: &str, t_s: f64) -> Result<(), SkillFileError> {
        if t_s > MAX_ROLLOUT_S {
            return Err(self.invalid(
                field,
                format!("is {t_s} s (expected a roll-out of at most {MAX_ROLLOUT_S} s)"),
            ));
        }
        Ok(())
    }
}

impl SkillFile {
    /// Parse and validate a skill file; `file` names it in messages.
    pub fn from_ron_str(text: &str, file: &str) -> Result<SkillFile, SkillFileError> {
        let raw: RawSkill = ron::Options::default()
            .with_default_extension(
                ron::extensions::Extensions::IMPLICIT_SOME
                    | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
            )
            .from_str(text)
            .map_err(|e| {
                let d = crate::world::describe_ron_error(text, &e);
                SkillFileError::Syntax {
                    file: file.to_string(),
                    line: d.line,
                    column: d.col,
                    field: d.field,
                    message: d.message,
                }
            })?;
        let at = At { file, text };
        let task = match raw.task {
            RawTask::Tff { spec, policy } => {
                let spec = validate_raw(spec, file, text, &["task", "spec"])?;
                at.duration("task.spec.max_duration_s", spec.max_duration_s)?;
                at.finite_all("task.policy.theta", policy.parameters(), Bound::Any)?;
                policy
                    .build()
                    .map_err(|e| at.invalid("task.policy.theta", e.to_string()))?;
                let uses_policy = spec.axes.iter().any(|a| a.uses_policy());
                if uses_policy && matches!(policy, PolicySpec::None) {
                    return Err(at.invalid(
                        "task.policy",
                        "is None, but the specification has Policy axes (expected LinearCutting or GaussianCutting)",
                    ));
                }
                SkillTask::Tff(TffPrimitive { spec, policy })
            }
            RawTask::ForceProfile(p) => {
                if let Err(e) = p.validate() {
                    let (field, message) = match &e {
                        super::force_profile::ProfileError::Invalid { field, message } => {
                            (format!("task.{field}"), message.clone())
                        }
                        other => ("task".to_string(), other.to_string()),
                    };
                    return Err(at.invalid(&field, message));
                }
                if let Some(last) = p.path.last() {
                    at.duration(&format!("task.path[{}].t_s", p.path.len() - 1), last.t_s)?;
                }
                SkillTask::ForceProfile(p)
            }
        };
        // The learner's own settings; then its budget, which every learner has: updates and
        // roll-outs per update.
        let (episodes, batch, batch_field) = match (&raw.learner, &task) {
            (LearnerSpec::Power { std, episodes, trials, .. }, SkillTask::Tff(t)) => {
                at.finite_all("learner.std", std, Bound::NonNegative)?;
                if std.len() != t.policy.parameters().len() {
                    return Err(at.invalid(
                        "learner.std",
                        format!(
                            "has {} values for {} policy parameters (expected one per parameter)",
                            std.len(),
                            t.policy.parameters().len()
                        ),
                    ));
                }
                (*episodes, *trials, "learner.trials")
            }
            (LearnerSpec::Reinforce { noise_std, episodes, trials, config }, SkillTask::Tff(_)) => {
                at.finite_all("learner.noise_std", &[*noise_std], Bound::Positive)?;
                at.finite_all("learner.config.learning_rate", &[config.learning_rate], Bound::Positive)?;
                (*episodes, *trials, "learner.trials")
            }
            (LearnerSpec::Pi2 { episodes, rollouts, config, .. }, SkillTask::ForceProfile(_)) => {
                at.finite_all(
                    "learner.config.exploration_variance",
                    &[config.exploration_variance],
                    Bound::Positive,
                )?;
                (*episodes, *rollouts, "learner.rollouts")
            }
            (LearnerSpec::Pi2 { .. }, _) => {
                return Err(at.invalid("learner", "Pi2 learns a ForceProfile task (expected Power or Reinforce for a Tff task)"))
            }
            (_, _) => {
                return Err(at.invalid("learner", "Power and Reinforce learn a Tff task's policy (expected Pi2 for a ForceProfile task)"))
            }
        };
        at.count("learner.episodes", episodes, MAX_UPDATES)?;
        at.count(batch_field, batch, MAX_ROLLOUTS_PER_UPDATE)?;
        match (&raw.cost, &task) {
            (SkillCost::Cutting(_), SkillTask::Tff(_)) | (SkillCost::Door(_), SkillTask::ForceProfile(_)) => {}
            _ => return Err(at.invalid("cost", "does not fit the task (expected Cutting for a Tff task, Door for a ForceProfile task)")),
        }
        at.count("evaluations", raw.evaluations, MAX_EVALUATIONS)?;
        Ok(SkillFile {
            name: raw.name,
            description: raw.description,
            world: raw.world,
            task,
            learner: raw.learner,
            cost: raw.cost,
            evaluations: raw.evaluations,
        })
    }

    /// Updates the learner makes (`learner.episodes`).
    pub fn updates(&self) -> usize {
        match &self.learner {
            LearnerSpec::Power { episodes, .. }
            | LearnerSpec::Reinforce { episodes, .. }
            | LearnerSpec::Pi2 { episodes, .. } => *episodes,
        }
    }

    /// Roll-outs per update (`learner.trials`, `learner.rollouts`).
    pub fn rollouts_per_update(&self) -> usize {
        match &self.learner {
            LearnerSpec::Power { trials, .. } | LearnerSpec::Reinforce { trials, .. } => *trials,
            LearnerSpec::Pi2 { rollouts, .. } => *rollouts,
        }
    }

    /// The longest robot time one roll-out can take, in s: a TFF specification's
    /// `max_duration_s`, a force profile's duration.
    pub fn longest_rollout_s(&self) -> f64 {
        match &self.task {
            SkillTask::Tff(t) => t.spec.max_duration_s,
            SkillTask::ForceProfile(f) => f.duration_s(),
        }
    }

    /// The most robot time training can take, in s: every update's roll-outs and
    /// evaluations at [`SkillFile::longest_rollout_s`].
    pub fn max_training_robot_time_s(&self) -> f64 {
        (self.updates() * (self.rollouts_per_update() + self.evaluations)) as f64
            * self.longest_rollout_s()
    }

    /// A built-in skill by name (see [`builtin_skill_names`]) or else a skill file's path.
    pub fn resolve(name_or_path: &str) -> Result<SkillFile, SkillFileError> {
        if let Some(text) = builtin_skill(name_or_path) {
            return Self::from_ron_str(text, &format!("skills/{name_or_path}.skill.ron"));
        }
        let path = std::path::Path::new(name_or_path);
        if !path.exists() {
            return Err(SkillFileError::Io {
                file: name_or_path.to_string(),
                message: format!(
                    "neither a built-in skill ({}) nor a skill file",
                    builtin_skill_names().collect::<Vec<_>>().join(", ")
                ),
            });
        }
        Self::load(path)
    }

    /// Read and validate a skill file.
    pub fn load(path: &std::path::Path) -> Result<SkillFile, SkillFileError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SkillFileError::Io {
            file: file.clone(),
            message: e.to_string(),
        })?;
        Self::from_ron_str(&text, &file)
    }

    /// The file as pretty RON that [`SkillFile::from_ron_str`] reads back.
    pub fn to_ron(&self) -> String {
        let config = ron::ser::PrettyConfig::new()
            .depth_limit(4)
            .indentor("    ".to_string())
            .extensions(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
        let mut s = ron::ser::to_string_pretty(self, config)
            .unwrap_or_else(|e| format!("// cannot serialise: {e}\n"));
        s.push('\n');
        s
    }
}

/// The skill files in `skills/`, embedded so that `contex run` finds the leaf skills its
/// built-in worlds name with no files at hand.
const BUILTIN_SKILLS: &[(&str, &str)] = &[
    (
        "lever-door",
        include_str!("../../skills/lever-door.skill.ron"),
    ),
    (
        "cucumber-linear",
        include_str!("../../skills/cucumber-linear.skill.ron"),
    ),
    (
        "cucumber-gaussian",
        include_str!("../../skills/cucumber-gaussian.skill.ron"),
    ),
    (
        "cucumber-reinforce",
        include_str!("../../skills/cucumber-reinforce.skill.ron"),
    ),
    (
        "banana-linear",
        include_str!("../../skills/banana-linear.skill.ron"),
    ),
];

/// The text of the built-in skill `name` (`skills/NAME.skill.ron`), if there is one.
pub fn builtin_skill(name: &str) -> Option<&'static str> {
    BUILTIN_SKILLS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

/// The names of the built-in skills.
pub fn builtin_skill_names() -> impl Iterator<Item = &'static str> {
    BUILTIN_SKILLS.iter().map(|(n, _)| *n)
}

/// A world of either kind, as a [`Plant`].
#[derive(Clone, Debug)]
pub enum SkillPlant {
    /// A cutting world.
    Cutting(Box<CuttingSim>),
    /// A mechanism world (joint chain or slot).
    World(Box<Sim>),
}

impl Plant for SkillPlant {
    fn step(&mut self, command: &Wrench) -> Result<Measurement, PlantError> {
        match self {
            SkillPlant::Cutting(s) => s.step(command),
            SkillPlant::World(s) => s.step(command),
        }
    }
    fn measurement(&self) -> Measurement {
        match self {
            SkillPlant::Cutting(s) => s.measurement(),
            SkillPlant::World(s) => s.measurement(),
        }
    }
    fn control_period_s(&self) -> f64 {
        match self {
            SkillPlant::Cutting(s) => s.control_period_s(),
            SkillPlant::World(s) => s.control_period_s(),
        }
    }
    fn reset(&mut self) -> Result<Measurement, PlantError> {
        match self {
            SkillPlant::Cutting(s) => s.reset(),
            SkillPlant::World(s) => s.reset(),
        }
    }
}

/// How to build the plants of a skill's world.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum WorldSource {
    /// A cutting world.
    Cutting(crate::world::CuttingWorldDef),
    /// A mechanism world.
    World(Box<crate::world::schema::WorldDef>),
}

impl WorldSource {
    /// Resolve a built-in name or a file path (either kind of world file).
    pub fn resolve(name_or_path: &str) -> Result<WorldSource, crate::world::WorldError> {
        if crate::world::builtin_cutting_world(name_or_path).is_some() {
            return Ok(WorldSource::Cutting(resolve_cutting_world(name_or_path)?.0));
        }
        if crate::world::builtin_world(name_or_path).is_some() {
            return Ok(WorldSource::World(Box::new(resolve_world(name_or_path)?.0)));
        }
        let path = std::path::Path::new(name_or_path);
        match std::fs::read_to_string(path) {
            Ok(text) if text.contains("CuttingWorld(") => Ok(WorldSource::Cutting(
                parse_cutting_world(&text, name_or_path)?,
            )),
            Ok(text) => Ok(WorldSource::World(Box::new(parse_world(
                &text,
                name_or_path,
            )?))),
            Err(_) => Err(crate::world::WorldError::UnknownWorld {
                name: name_or_path.to_string(),
                builtins: crate::world::builtin_names()
                    .iter()
                    .chain(crate::world::cutting_builtin_names())
                    .copied()
                    .collect::<Vec<_>>()
                    .join(", "),
            }),
        }
    }

    /// A plant with sensor noise and per-trial draws from `seed`.
    pub fn plant(&self, seed: u64) -> SkillPlant {
        match self {
            WorldSource::Cutting(d) => SkillPlant::Cutting(Box::new(CuttingSim::new(d, seed))),
            WorldSource::World(d) => SkillPlant::World(Box::new(Sim::new(d, seed))),
        }
    }
}

/// One update of a training run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EpisodeReport {
    /// Update number from 1.
    pub episode: usize,
    /// Roll-outs used for learning so far.
    pub trials: usize,
    /// Mean score of this update's roll-outs (return for cutting, cost for the door).
    pub mean: f64,
    /// Smallest score of this update's roll-outs.
    pub min: f64,
    /// Largest score of this update's roll-outs.
    pub max: f64,
    /// Fraction of this update's roll-outs that reached the goal.
    pub success_rate: f64,
    /// Mean score of the noiseless evaluation roll-outs after the update.
    pub greedy: f64,
    /// `true` if every evaluation roll-out after the update reached the goal.
    pub greedy_success: bool,
    /// The mean parameters after the update (for a force profile: its mean force per axis).
    pub parameters: Vec<f64>,
    /// Robot time of the update, in s: its roll-outs and the evaluations after it.
    pub robot_time_s: f64,
}

/// The result of training a skill.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainResult {
    /// One report per update.
    pub episodes: Vec<EpisodeReport>,
    /// The skill with the learned parameters.
    pub learned: SkillFile,
    /// `"return"` (higher is better) or `"cost"` (lower is better).
    pub score: &'static str,
    /// `true` if the caller's `progress` ended training before the skill's last update:
    /// `episodes` and `learned` are then the updates done.
    pub stopped: bool,
}

impl TrainResult {
    /// The first update after which the noiseless policy succeeded and kept succeeding to
    /// the end of the run; `None` if it did not succeed after the last one.
    pub fn success_after(&self) -> Option<usize> {
        let last_bad = self.episodes.iter().rposition(|e| !e.greedy_success);
        match last_bad {
            None => self.episodes.first().map(|e| e.episode),
            Some(i) => self.episodes.get(i + 1).map(|e| e.episode),
        }
    }

    /// The first update after which the noiseless policy succeeded.
    pub fn first_success(&self) -> Option<usize> {
        self.episodes
            .iter()
            .find(|e| e.greedy_success)
            .map(|e| e.episode)
    }
}

/// Why training failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// The learner refused its input.
    #[error(transparent)]
    Skill(#[from] SkillError),
    /// Executing a roll-out failed.
    #[error(transparent)]
    Primitive(#[from] PrimitiveError),
    /// The world could not be loaded.
    #[error(transparent)]
    World(#[from] crate::world::WorldError),
    /// The skill's parts do not fit (checked when a file is read).
    #[error("{0}")]
    Mismatch(&'static str),
}

impl EpisodeReport {
    /// The report of update `e` (from 0) of `batch` roll-outs each: the scores and goal
    /// count of its roll-outs, the noiseless evaluation after it, the mean parameters.
    fn new(
        e: usize,
        batch: usize,
        scores: &[f64],
        successes: usize,
        (greedy, greedy_success): (f64, bool),
        parameters: Vec<f64>,
        robot_time_s: f64,
    ) -> EpisodeReport {
        EpisodeReport {
            episode: e + 1,
            trials: (e + 1) * batch,
            mean: scores.iter().sum::<f64>() / scores.len().max(1) as f64,
            min: scores.iter().copied().fold(f64::INFINITY, f64::min),
            max: scores.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            success_rate: successes as f64 / batch.max(1) as f64,
            greedy,
            greedy_success,
            parameters,
            robot_time_s,
        }
    }
}

/// Execute a TFF skill once on `plant` (after a reset): its return (Eq. 8) and whether it
/// cut through without a safety stop.
pub fn cutting_rollout<A: super::policy::AxisPolicy + ?Sized>(
    spec: &super::tff::TaskSpec,
    plant: &mut dyn Plant,
    policy: &mut A,
    trace: &mut CuttingTrace,
    reward: &CuttingReward,
) -> Result<(f64, bool), PrimitiveError> {
    plant.reset()?;
    trace.clear();
    // A safety stop ends the roll-out where it is: what it cut so far counts, but a cut
    // that ends with the knife slammed into the board past the force limit is not a success
    // and earns no terminal reward.
    let out = TffController::new(TffConfig::default()).run(spec, plant, policy, trace)?;
    let cut = out.measurement.goal_reached && !matches!(out.reason, StopReason::Safety(_));
    Ok((reward.evaluate(trace.steps(), cut), cut))
}

/// Execute a force-profile skill once on `plant` (after a reset): its cost trace and
/// whether the door opened.
pub fn door_rollout(
    skill: &ForceProfileSkill,
    plant: &mut dyn Plant,
    trace: &mut DoorCostTrace,
) -> Result<bool, PrimitiveError> {
    plant.reset()?;
    trace.clear();
    let out = skill.run(plant, trace)?;
    Ok(out.goal_reached && !out.force_limit)
}

/// Train `skill` on its world; `progress` sees every update as it finishes, and `Break`
/// ends training there ([`TrainResult::stopped`]). All randomness
/// comes from `rng`: the training and evaluation plants' seeds and the exploration.
pub fn train(
    skill: &SkillFile,
    rng: &mut dyn RngCore,
    progress: &mut dyn FnMut(&EpisodeReport) -> ControlFlow<()>,
) -> Result<TrainResult, TrainError> {
    train_recorded(skill, rng, progress, &Tap::off())
}

/// [`train`], recording the motion of every roll-out (training and noiseless evaluation)
/// into `tap`. What is learned does not depend on the tap.
pub fn train_recorded(
    skill: &SkillFile,
    rng: &mut dyn RngCore,
    progress: &mut dyn FnMut(&EpisodeReport) -> ControlFlow<()>,
    tap: &Tap,
) -> Result<TrainResult, TrainError> {
    let world = WorldSource::resolve(&skill.world)?;
    let mut plant = TappedPlant::new(world.plant(rng.next_u64()), tap.clone());
    let mut eval_plant = TappedPlant::new(world.plant(rng.next_u64()), tap.clone());
    train_on(skill, &mut plant, &mut eval_plant, rng, progress)
}

/// Train `skill` on the plants given, whatever its `world` field names: roll-outs for
/// learning on `plant`, the noiseless evaluations after every update on `eval_plant` (give
/// it its own seed). Every roll-out begins with a [`Plant::reset`], so the skill learns from
/// the world's start state. This is how a world that names a leaf skill trains it on itself
/// (`graph::train_leaf_edges`); [`train`] builds both plants from the skill's world.
pub fn train_on(
    skill: &SkillFile,
    plant: &mut dyn Plant,
    eval_plant: &mut dyn Plant,
    rng: &mut dyn RngCore,
    progress: &mut dyn FnMut(&EpisodeReport) -> ControlFlow<()>,
) -> Result<TrainResult, TrainError> {
    let meter = Meter::default();
    let plant = &mut Metered {
        plant,
        meter: &meter,
    };
    let eval_plant = &mut Metered {
        plant: eval_plant,
        meter: &meter,
    };
    let meter = &meter;
    match (&skill.task, &skill.learner, &skill.cost) {
        (SkillTask::Tff(t), LearnerSpec::Power { .. }, SkillCost::Cutting(r)) => {
            match t.policy.build()? {
                BuiltPolicy::Linear(p) => {
                    train_power(skill, t, p, r, plant, eval_plant, meter, rng, progress)
                }
                BuiltPolicy::Gaussian(p) => {
                    train_power(skill, t, p, r, plant, eval_plant, meter, rng, progress)
                }
                BuiltPolicy::None => Err(TrainError::Mismatch("PoWER needs a policy to learn")),
            }
        }
        (SkillTask::Tff(t), LearnerSpec::Reinforce { .. }, SkillCost::Cutting(r)) => {
            match t.policy.build()? {
                BuiltPolicy::Linear(p) => {
                    train_reinforce(skill, t, p, r, plant, eval_plant, meter, rng, progress)
                }
                BuiltPolicy::Gaussian(p) => {
                    train_reinforce(skill, t, p, r, plant, eval_plant, meter, rng, progress)
                }
                BuiltPolicy::None => Err(TrainError::Mismatch("REINFORCE needs a policy to learn")),
            }
        }
        (SkillTask::ForceProfile(f), LearnerSpec::Pi2 { .. }, SkillCost::Door(c)) => {
            train_pi2(skill, f, c, plant, eval_plant, meter, rng, progress)
        }
        _ => Err(TrainError::Mismatch(
            "the task, learner and cost of the skill do not fit together",
        )),
    }
}

/// The robot time the plants of one training run were stepped, in s, since it was last
/// taken: each update's [`EpisodeReport::robot_time_s`].
#[derive(Default)]
struct Meter {
    robot_s: Cell<f64>,
}

impl Meter {
    fn take_s(&self) -> f64 {
        self.robot_s.replace(0.0)
    }
}

/// A plant that adds every control period it is stepped to a [`Meter`].
struct Metered<'a> {
    plant: &'a mut dyn Plant,
    meter: &'a Meter,
}

impl Plant for Metered<'_> {
    fn step(
        &mut self,
        command: &crate::math::Wrench,
    ) -> Result<crate::world::Measurement, crate::world::PlantError> {
        let m = self.plant.step(command)?;
        self.meter
            .robot_s
            .set(self.meter.robot_s.get() + self.plant.control_period_s());
        Ok(m)
    }

    fn measurement(&self) -> crate::world::Measurement {
        self.plant.measurement()
    }

    fn control_period_s(&self) -> f64 {
        self.plant.control_period_s()
    }

    fn reset(&mut self) -> Result<crate::world::Measurement, crate::world::PlantError> {
        self.plant.reset()
    }
}

const TRACE_CAPACITY: usize = 40_000;

#[allow(clippy::too_many_arguments)]
fn evaluate_cutting<P: super::policy::AxisPolicy>(
    t: &TffPrimitive,
    policy: &mut P,
    reward: &CuttingReward,
    plant: &mut dyn Plant,
    trace: &mut CuttingTrace,
    n: usize,
) -> Result<(f64, bool), TrainError> {
    let mut sum = 0.0;
    let mut all = true;
    for _ in 0..n {
        let (r, cut) = cutting_rollout(&t.spec, plant, policy, trace, reward)?;
        sum += r;
        all &= cut;
    }
    Ok((sum / n as f64, all))
}

fn learned_tff(skill: &SkillFile, t: &TffPrimitive, theta: &[f64]) -> SkillFile {
    let mut policy = t.policy.clone();
    policy.set_parameters(theta);
    let mut learned = skill.clone();
    learned.task = SkillTask::Tff(TffPrimitive {
        spec: t.spec.clone(),
        policy,
    });
    learned
}

#[allow(clippy::too_many_arguments)]
fn train_power<P: super::policy::AxisPolicy + Parameterized + Clone>(
    skill: &SkillFile,
    t: &TffPrimitive,
    mut policy: P,
    reward: &CuttingReward,
    plant: &mut dyn Plant,
    eval_plant: &mut dyn Plant,
    meter: &Meter,
    rng: &mut dyn RngCore,
    progress: &mut dyn FnMut(&EpisodeReport) -> ControlFlow<()>,
) -> Result<TrainResult, TrainError> {
    let LearnerSpec::Power {
        std,
        episodes,
        trials,
        config,
    } = &skill.learner
    else {
        return Err(TrainError::Mismatch("not a PoWER skill"));
    };
    let geometry = policy_geometry(&t.policy);
    let mut trace = CuttingTrace::with_capacity(geometry, TRACE_CAPACITY);
    let mut power = Power::new(policy.parameters().to_vec(), std.clone(), *config)?;
    let mut reports = Vec::with_capacity(*episodes);
    let mut theta = vec![0.0; std.len()];
    for e in 0..*episodes {
        let mut batch = Vec::with_capacity(*trials);
        let mut successes = 0;
        for _ in 0..*trials {
            power.sample_into(&mut *rng, &mut theta);
            policy.set_parameters(&theta)?;
            let (ret, cut) = cutting_rollout(&t.spec, plant, &mut policy, &mut trace, reward)?;
            successes += usize::from(cut);
            batch.push(PowerTrial {
                parameters: theta.clone(),
                ret,
            });
        }
        power.update(&batch)?;
        policy.set_parameters(power.parameters())?;
        let (greedy, ok) = evaluate_cutting(
            t,
            &mut policy,
            reward,
            eval_plant,
            &mut trace,
            skill.evaluations,
        )?;
        let returns: Vec<f64> = batch.iter().map(|b| b.ret).collect();
        let report = EpisodeReport::new(
            e,
            *trials,
            &returns,
            successes,
            (greedy, ok),
            power.parameters().to_vec(),
            meter.take_s(),
        );
        let flow = progress(&report);
        reports.push(report);
        if flow.is_break() {
            break;
        }
    }
    Ok(TrainResult {
        stopped: reports.len() < *episodes,
        episodes: reports,
        learned: learned_tff(skill, t, power.parameters()),
        score: "return",
    })
}

fn policy_geometry(p: &PolicySpec) -> super::cutting::CuttingGeometry {
    match p {
        PolicySpec::LinearCutting { geometry, .. }
        | PolicySpec::GaussianCutting { geometry, .. } => *geometry,
        PolicySpec::None => Default::default(),
    }
}

#[allow(clippy::too_many_arguments)]
fn train_reinforce<P: DifferentiablePolicy + Clone>(
    skill: &SkillFile,
    t: &TffPrimitive,
    mut policy: P,
    reward: &CuttingReward,
    plant: &mut dyn Plant,
    eval_plant: &mut dyn Plant,
    meter: &Meter,
    rng: &mut dyn RngCore,
    progress: &mut dyn FnMut(&EpisodeReport) -> ControlFlow<()>,
) -> Result<TrainResult, TrainError> {
    let LearnerSpec::Reinforce {
        noise_std,
        episodes,
        trials,
        config,
    } = &skill.learner
    else {
        return Err(TrainError::Mismatch("not a REINFORCE skill"));
    };
    let geometry = policy_geometry(&t.policy);
    let mut trace = CuttingTrace::with_capacity(geometry, TRACE_CAPACITY);
    let mut learner = Reinforce::new(policy.parameters().to_vec(), *config)?;
    let mut reports = Vec::with_capacity(*episodes);
    // A diverged learner ends early by itself; only the caller's stop counts here.
    let mut stopped = false;
    for e in 0..*episodes {
        let mut batch: Vec<(Eligibility, f64)> = Vec::with_capacity(*trials);
        let mut successes = 0;
        for _ in 0..*trials {
            policy.set_parameters(learner.parameters())?;
            let mut noisy = NoisyPolicy::new(&mut policy, *noise_std, &mut *rng);
            let (ret, cut) = cutting_rollout(&t.spec, plant, &mut noisy, &mut trace, reward)?;
            successes += usize::from(cut);
            batch.push((noisy.into_eligibility(), ret));
        }
        learner.update(&batch)?;
        // A diverged θ (not finite) ends the run: report what the learner did.
        let finite = learner.parameters().iter().all(|v| v.is_finite());
        let (greedy, ok) = if finite {
            policy.set_parameters(learner.parameters())?;
            evaluate_cutting(
                t,
                &mut policy,
                reward,
                eval_plant,
                &mut trace,
                skill.evaluations,
            )?
        } else {
            (f64::NAN, false)
        };
        let returns: Vec<f64> = batch.iter().map(|b| b.1).collect();
        let report = EpisodeReport::new(
            e,
            *trials,
            &returns,
            successes,
            (greedy, ok),
            learner.parameters().to_vec(),
            meter.take_s(),
        );
        let flow = progress(&report);
        reports.push(report);
        if !finite {
            break;
        }
        if flow.is_break() {
            stopped = true;
            break;
        }
    }
    Ok(TrainResult {
        stopped,
        episodes: reports,
        learned: learned_tff(skill, t, learner.parameters()),
        score: "return",
    })
}

#[allow(clippy::too_many_arguments)]
fn train_pi2(
    skill: &SkillFile,
    f: &ForceProfileSkill,
    cost: &DoorCost,
    plant: &mut dyn Plant,
    eval_plant: &mut dyn Plant,
    meter: &Meter,
    rng: &mut dyn RngCore,
    progress: &mut dyn FnMut(&EpisodeReport) -> ControlFlow<()>,
) -> Result<TrainResult, TrainError> {
    let LearnerSpec::Pi2 {
        episodes,
        rollouts,
        config,
        control_cost,
    } = &skill.learner
    else {
        return Err(TrainError::Mismatch("not a PI² skill"));
    };
    let axes = f
        .forces
        .iter()
        .map(|initial| Pi2AxisSpec::Trajectory {
            initial: initial.clone(),
            cost: *control_cost,
        })
        .collect();
    let mut pi2 = Pi2::new(axes, f.samples, *config)?;
    let mut trace = DoorCostTrace::new(*cost, f.samples);
    let mut current = f.clone();
    let mut reports = Vec::with_capacity(*episodes);
    let mut params = vec![Vec::new(); f.axes.len()];
    for e in 0..*episodes {
        let mut batch = Vec::with_capacity(*rollouts);
        let mut totals = Vec::with_capacity(*rollouts);
        let mut successes = 0;
        for _ in 0..*rollouts {
            pi2.sample_into(&mut *rng, &mut params);
            current.forces.clone_from(&params);
            let ok = door_rollout(&current, plant, &mut trace)?;
            successes += usize::from(ok);
            totals.push(trace.total());
            batch.push(Pi2Rollout {
                parameters: params.clone(),
                state_costs: trace.state_costs.clone(),
                terminal_cost: trace.terminal_cost(),
            });
        }
        pi2.update(batch)?;
        for (d, p) in current.forces.iter_mut().enumerate() {
            p.clear();
            p.extend_from_slice(pi2.parameters(d));
        }
        let mut greedy = 0.0;
        let mut all = true;
        for _ in 0..skill.evaluations {
            all &= door_rollout(&current, eval_plant, &mut trace)?;
            greedy += trace.total();
        }
        greedy /= skill.evaluations as f64;
        let report = EpisodeReport::new(
            e,
            *rollouts,
            &totals,
            successes,
            (greedy, all),
            current
                .forces
                .iter()
                .map(|p| p.iter().sum::<f64>() / p.len().max(1) as f64)
                .collect(),
            meter.take_s(),
        );
        let flow = progress(&report);
        reports.push(report);
        if flow.is_break() {
            break;
        }
    }
    let mut learned = skill.clone();
    learned.task = SkillTask::ForceProfile(current);
    Ok(TrainResult {
        stopped: reports.len() < *episodes,
        episodes: reports,
        learned,
        score: "cost",
    })
}

/// Execute a skill's current parameters once on a fresh plant of its world (seeded by
/// `seed`), without exploration.
pub fn run_skill(
    skill: &SkillFile,
    seed: u64,
) -> Result<super::primitive::PrimitiveOutcome, TrainError> {
    use super::primitive::Primitive;
    let world = WorldSource::resolve(&skill.world)?;
    let mut plant = world.plant(seed);
    let out = match &skill.task {
        SkillTask::Tff(t) => t.execute(&mut plant)?,
        SkillTask::ForceProfile(f) => f.execute(&mut plant)?,
    };
    Ok(out)
}
