//! Walks through an environment: the greedy policy's walk start → goal, an open-loop replay
//! of a fixed action sequence (a baseline's path), and the optimality oracle that decides
//! when a run has converged.

use std::collections::BTreeSet;

use rand::RngCore;
use serde::{Deserialize, Serialize};

use super::env::{ActionId, CostKind, Environment, StateId, StepCost};
use super::table::QTable;

/// Limits of a walk.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct WalkConfig {
    /// The walk stops after this many steps. Default 1000.
    pub max_steps: u32,
    /// Stop (with [`WalkEnd::Undecided`]) in a state where several actions share the greedy
    /// value, instead of taking the first of them. Default `true`: before learning every
    /// Q value is 0, and an untrained table must not count as a policy by luck.
    pub stop_at_ties: bool,
    /// Stop (with [`WalkEnd::Loop`]) when a state repeats. Default `true`: for a
    /// deterministic environment and a greedy policy a repeat means the walk cycles forever.
    pub stop_at_repeats: bool,
}

impl Default for WalkConfig {
    fn default() -> Self {
        WalkConfig {
            max_steps: 1000,
            stop_at_ties: true,
            stop_at_repeats: true,
        }
    }
}

/// One executed step of a walk.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WalkStep {
    /// State the step started in.
    pub state: StateId,
    /// Action taken.
    pub action: ActionId,
    /// State reached.
    pub next: StateId,
    /// Cost of the step.
    pub cost: StepCost,
}

/// Why a walk ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum WalkEnd {
    /// The task was completed.
    Goal,
    /// A state was reached a second time.
    Loop {
        /// The repeated state.
        state: StateId,
    },
    /// [`WalkConfig::max_steps`] steps were taken.
    StepLimit,
    /// A state without actions was reached.
    DeadEnd {
        /// That state.
        state: StateId,
    },
    /// The table has never seen this state, so the policy has no action for it.
    Unknown {
        /// That state.
        state: StateId,
    },
    /// Several actions share the greedy value here ([`WalkConfig::stop_at_ties`]).
    Undecided {
        /// That state.
        state: StateId,
    },
    /// A replayed action sequence ran out before the goal.
    Exhausted,
    /// A replayed action is not available in the state reached.
    Unavailable {
        /// The state.
        state: StateId,
        /// The action that is not among its actions.
        action: ActionId,
    },
}

/// A walk through an environment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Walk {
    /// The state the walk started in.
    pub start: StateId,
    /// The steps taken.
    pub steps: Vec<WalkStep>,
    /// Why it ended.
    pub end: WalkEnd,
    /// Summed cost of the steps.
    pub cost: StepCost,
}

impl Walk {
    /// `true` if the walk completed the task.
    pub fn reached_goal(&self) -> bool {
        self.end == WalkEnd::Goal
    }

    /// The actions taken, in order: the learned sequence of edge primitives.
    pub fn actions(&self) -> Vec<ActionId> {
        self.steps.iter().map(|s| s.action).collect()
    }

    /// The states visited, start first.
    pub fn states(&self) -> Vec<StateId> {
        std::iter::once(self.start)
            .chain(self.steps.iter().map(|s| s.next))
            .collect()
    }
}

/// Follow the greedy policy of `table` from `env.reset` (first action in the environment's
/// order among ties, unless [`WalkConfig::stop_at_ties`]) until the goal or a stop.
///
/// The walk steps `env`: for a world environment that is robot motion; evaluate on a model
/// environment (the discovered graph) where motion is expensive.
pub fn greedy_walk<E: Environment>(
    env: &mut E,
    table: &QTable,
    config: &WalkConfig,
    rng: &mut dyn RngCore,
) -> Result<Walk, E::Error> {
    walk(env, config, rng, |_, s, _| {
        if !table.is_known(s) {
            return Ok(Err(WalkEnd::Unknown { state: s }));
        }
        if config.stop_at_ties && table.greedy_is_tied(s) {
            return Ok(Err(WalkEnd::Undecided { state: s }));
        }
        Ok(table.greedy(s).ok_or(WalkEnd::DeadEnd { state: s }))
    })
}

/// Execute `actions` open-loop from `env.reset`: the way a baseline's planned path is run on
/// the robot. Stops at the goal, when an action is not available in the state reached, or
/// when the sequence runs out.
pub fn replay<E: Environment>(
    env: &mut E,
    actions: &[ActionId],
    rng: &mut dyn RngCore,
) -> Result<Walk, E::Error> {
    let config = WalkConfig {
        max_steps: u32::try_from(actions.len()).unwrap_or(u32::MAX),
        stop_at_ties: false,
        stop_at_repeats: false,
    };
    let mut buf = Vec::new();
    let w = walk(env, &config, rng, |env, s, i| {
        let Some(&a) = actions.get(i) else {
            return Ok(Err(WalkEnd::Exhausted));
        };
        buf.clear();
        env.actions(s, &mut buf)?;
        if buf.contains(&a) {
            Ok(Ok(a))
        } else {
            Ok(Err(WalkEnd::Unavailable {
                state: s,
                action: a,
            }))
        }
    })?;
    // A sequence that ran out exactly at its last step ends as StepLimit in the loop.
    Ok(match w.end {
        WalkEnd::StepLimit => Walk {
            end: WalkEnd::Exhausted,
            ..w
        },
        _ => w,
    })
}

/// What a walk's policy answers: an action, or why the walk ends (or an environment error).
type PolicyAnswer<E> = Result<Result<ActionId, WalkEnd>, <E as Environment>::Error>;

/// The shared walking loop: `policy(env, state, step_index)` names the action or why to stop.
fn walk<E: Environment>(
    env: &mut E,
    config: &WalkConfig,
    rng: &mut dyn RngCore,
    mut policy: impl FnMut(&E, StateId, usize) -> PolicyAnswer<E>,
) -> Result<Walk, E::Error> {
    let start = env.reset(rng)?;
    let mut seen = BTreeSet::from([start]);
    let mut steps = Vec::new();
    let mut cost = StepCost::ZERO;
    let mut s = start;
    let end = loop {
        if steps.len() >= config.max_steps as usize {
            break WalkEnd::StepLimit;
        }
        let a = match policy(&*env, s, steps.len())? {
            Ok(a) => a,
            Err(end) => break end,
        };
        let tr = env.step(s, a, rng)?;
        steps.push(WalkStep {
            state: s,
            action: a,
            next: tr.next,
            cost: tr.cost,
        });
        cost += tr.cost;
        if tr.goal_reached {
            break WalkEnd::Goal;
        }
        if !seen.insert(tr.next) && config.stop_at_repeats {
            break WalkEnd::Loop { state: tr.next };
        }
        s = tr.next;
    };
    Ok(Walk {
        start,
        steps,
        end,
        cost,
    })
}

/// Decides, after each learning episode, whether the greedy policy is optimal: the basis of
/// "episodes to converge" in [`run_many`](super::run_many).
///
/// An oracle may step the environment it is given (a greedy evaluation walk); that is
/// robot motion in world mode, so an oracle for a world may instead own a model
/// environment and ignore the argument. `()` is the oracle that never decides (`None`).
pub trait Oracle<E: Environment> {
    /// `Some(true)` if the greedy policy of `table` is optimal, `Some(false)` if not, `None`
    /// if this oracle does not judge.
    fn is_optimal(
        &mut self,
        env: &mut E,
        table: &QTable,
        rng: &mut dyn RngCore,
    ) -> Result<Option<bool>, E::Error>;

    /// The verdict on the greedy policy of `table` together with its cost, for the greedy
    /// curve beside the executed one ([`Runs::greedy_curve`](super::Runs::greedy_curve)).
    /// The default judges with [`Oracle::is_optimal`] and knows no cost.
    fn judge(
        &mut self,
        env: &mut E,
        table: &QTable,
        rng: &mut dyn RngCore,
    ) -> Result<Verdict, E::Error> {
        Ok(Verdict {
            optimal: self.is_optimal(env, table, rng)?,
            cost: None,
        })
    }
}

/// What an [`Oracle`] says of the greedy policy after an episode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// Optimal or not; `None` if the oracle does not judge.
    pub optimal: Option<bool>,
    /// The greedy policy's cost, in the oracle's cost unit (edges, on average where outcomes
    /// are random): `Some(f64::INFINITY)` if it may never complete the task, `None` if the
    /// oracle does not say.
    pub cost: Option<f64>,
}

impl<E: Environment> Oracle<E> for () {
    fn is_optimal(
        &mut self,
        _env: &mut E,
        _table: &QTable,
        _rng: &mut dyn RngCore,
    ) -> Result<Option<bool>, E::Error> {
        Ok(None)
    }
}

/// The oracle for a task whose optimal cost is known (from [`bfs_path`](super::bfs_path) or
/// [`dijkstra_path`](super::dijkstra_path) on a model, or by hand): the greedy walk is
/// optimal if it completes the task at no more than the optimal cost plus a tolerance.
///
/// It judges one greedy walk, which suffices for a deterministic environment; a task with
/// hidden state drawn per episode (a door locked at random) needs its own oracle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptimalCost {
    /// The cost component compared.
    pub kind: CostKind,
    /// The optimal cost, in the unit of `kind`.
    pub optimal: f64,
    /// Absolute tolerance, in the unit of `kind`; typical 1e-9 · optimal.
    pub tolerance: f64,
    /// Limits of the evaluation walk.
    pub walk: WalkConfig,
}

impl OptimalCost {
    /// An oracle for `optimal` in `kind`, with tolerance 1e-9 · max(1, |optimal|) and the
    /// default walk limits.
    pub fn new(kind: CostKind, optimal: f64) -> OptimalCost {
        OptimalCost {
            kind,
            optimal,
            tolerance: 1e-9 * optimal.abs().max(1.0),
            walk: WalkConfig::default(),
        }
    }

    /// An oracle for an optimal walk of `edges` edges.
    pub fn edges(edges: u32) -> OptimalCost {
        OptimalCost::new(CostKind::Edges, f64::from(edges))
    }
}

impl<E: Environment> Oracle<E> for OptimalCost {
    fn is_optimal(
        &mut self,
        env: &mut E,
        table: &QTable,
        rng: &mut dyn RngCore,
    ) -> Result<Option<bool>, E::Error> {
        Ok(self.judge(env, table, rng)?.optimal)
    }

    fn judge(
        &mut self,
        env: &mut E,
        table: &QTable,
        rng: &mut dyn RngCore,
    ) -> Result<Verdict, E::Error> {
        let w = greedy_walk(env, table, &self.walk, rng)?;
        let cost = w.cost.get(self.kind);
        Ok(Verdict {
            optimal: Some(w.reached_goal() && cost <= self.optimal + self.tolerance),
            cost: Some(if w.reached_goal() {
                cost
            } else {
                f64::INFINITY
            }),
        })
    }
}

/// An oracle that judges the greedy policy on a model it owns — the discovered graph's
/// recorded transitions — instead of on the environment being learned in, so that judging
/// convergence in world mode costs no robot motion. The table's states must be the model's
/// (a world environment over the same graph numbers its states as the graph does).
#[derive(Clone, Debug, PartialEq)]
pub struct ModelOracle<M> {
    /// The model environment the greedy walk is taken in.
    pub model: M,
    /// The verdict on that walk.
    pub judge: OptimalCost,
}

impl<E, M> Oracle<E> for ModelOracle<M>
where
    E: Environment,
    M: Environment,
    E::Error: From<M::Error>,
{
    fn is_optimal(
        &mut self,
        _env: &mut E,
        table: &QTable,
        rng: &mut dyn RngCore,
    ) -> Result<Option<bool>, E::Error> {
        Ok(self.judge.is_optimal(&mut self.model, table, rng)?)
    }

    fn judge(
        &mut self,
        _env: &mut E,
        table: &QTable,
        rng: &mut dyn RngCore,
    ) -> Result<Verdict, E::Error> {
        Ok(Oracle::<M>::judge(
            &mut self.judge,
            &mut self.model,
            table,
            rng,
        )?)
    }
}
