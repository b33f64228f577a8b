//! Watkins's Q(λ) with ε-greedy action choice: the learner of level 3 (see [`QLambda`]).

use std::collections::VecDeque;

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::env::{Environment, StateId, StepCost};
use super::error::{ConfigError, LearnError};
use super::model::{ExperienceModel, Planning};
use super::table::QTable;

/// How the eligibility of a state-action pair grows when it is visited again.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum TraceKind {
    /// e(s, a) ← 1 (Singh & Sutton 1996). Safe with the paper's large α = 0.9: a loop in a
    /// walk cannot make a trace exceed 1. The default.
    ///
    /// Singh & Sutton also set the traces of the state's other actions to 0 on a revisit. We
    /// do not: with hidden state an observed state recurs with the world changed (the door's
    /// lift, rest, press passes the start state twice, the lock released the second time),
    /// and zeroing would deny the lift its credit; measured, the door's policies succeeded in
    /// 14–16 of 20 runs with it against 18 without, and the locked maze gained nothing.
    #[default]
    Replacing,
    /// e(s, a) ← e(s, a) + 1, the textbook form; with α = 0.9 and loops it can overshoot.
    Accumulating,
}

/// How the exploration probability 1 − ε changes from episode to episode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum ExploreDecay {
    /// 1 − ε in every episode, as in the paper. The default.
    #[default]
    Constant,
    /// p_explore(n) = max(floor, (1 − ε) · factorⁿ) in episode n = 0, 1, …
    Exponential {
        /// Factor per episode, in (0, 1]; typical 0.9.
        factor_per_episode: f64,
        /// Lowest exploration probability, in [0, 1]; typical 0.02.
        floor: f64,
    },
}

/// ε-greedy action choice (Simonič 2024, Eq. 12).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EpsilonGreedy {
    /// The paper's ε: probability of taking the greedy action, in [0, 1]. Default 0.8
    /// (Simonič 2024). See [`QLambda`] for why ε is read this way.
    pub greedy_probability: f64,
    /// Change of the exploration probability over episodes. Default [`ExploreDecay::Constant`].
    pub decay: ExploreDecay,
}

impl Default for EpsilonGreedy {
    fn default() -> Self {
        EpsilonGreedy {
            greedy_probability: 0.8,
            decay: ExploreDecay::Constant,
        }
    }
}

impl EpsilonGreedy {
    /// Probability of an exploratory (uniformly random) action in episode `episode`
    /// (0-based): 1 − ε, or max(floor, (1 − ε) · factorⁿ) with [`ExploreDecay::Exponential`].
    pub fn explore_probability(&self, episode: u32) -> f64 {
        let base = 1.0 - self.greedy_probability;
        match self.decay {
            ExploreDecay::Constant => base,
            ExploreDecay::Exponential {
                factor_per_episode,
                floor,
            } => (base * factor_per_episode.powf(f64::from(episode))).max(floor),
        }
    }
}

/// Parameters of [`QLambda`]. Defaults are the paper's where it gives them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct QLambdaConfig {
    /// α, the learning rate, in (0, 1]. Default 0.9 (Simonič 2024).
    pub learning_rate: f64,
    /// γ, the discount factor, in [0, 1]. Default 0.92 (Simonič 2024).
    pub discount: f64,
    /// λ, the trace decay, in [0, 1]; 0 gives one-step Q-learning. Default 0.9 (our
    /// choice: with γ = 0.92 a trace falls to (γλ)¹⁰ ≈ 0.15 after ten edges, so one
    /// successful episode credits about the last ten decisions).
    pub trace_decay: f64,
    /// Replacing or accumulating traces. Default [`TraceKind::Replacing`].
    pub traces: TraceKind,
    /// Action choice. Default ε = 0.8 greedy, constant.
    pub exploration: EpsilonGreedy,
    /// The reward for completing the task. Default [`Reward::InverseSteps`] with R = 20
    /// (Simonič 2024).
    pub reward: Reward,
    /// An episode that has not reached the goal after this many steps ends. Default 200.
    pub max_steps_per_episode: u32,
    /// Value of a new table entry. Default 0.
    pub initial_q: f64,
    /// Traces that have decayed below this are dropped, oldest first (an approximation
    /// that keeps the trace list short). Default 1e-6; 0 keeps every trace until it is cut
    /// or underflows.
    pub trace_cutoff: f64,
    /// Largest state id + 1 the table accepts, guarding against a sparse id scheme that
    /// would allocate a huge table. Default 1 000 000.
    pub max_states: u32,
    /// The temporal-difference update of Eq. 13, or value iteration on the counted
    /// outcomes ([`Planning`]). Default [`Planning::None`] (the paper's).
    pub planning: Planning,
}

impl Default for QLambdaConfig {
    fn default() -> Self {
        QLambdaConfig {
            learning_rate: 0.9,
            discount: 0.92,
            trace_decay: 0.9,
            traces: TraceKind::Replacing,
            exploration: EpsilonGreedy::default(),
            reward: Reward::default(),
            max_steps_per_episode: 200,
            initial_q: 0.0,
            trace_cutoff: 1e-6,
            max_states: 1_000_000,
            planning: Planning::None,
        }
    }
}

/// Most steps an episode may take (`max_steps_per_episode`): a million edges per episode,
/// far beyond any walk through a graph that fits in memory.
pub const MAX_STEPS_PER_EPISODE: u32 = 1_000_000;

impl QLambdaConfig {
    /// Plain one-step Q-learning: the defaults with λ = 0 (the baseline without traces).
    pub fn q_learning() -> QLambdaConfig {
        QLambdaConfig {
            trace_decay: 0.0,
            ..QLambdaConfig::default()
        }
    }

    /// Check every field against its valid range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let check = |field, value: f64, ok: bool, expected| {
            if ok {
                Ok(())
            } else {
                Err(ConfigError {
                    field,
                    value,
                    expected,
                })
            }
        };
        let unit = |x: f64| (0.0..=1.0).contains(&x);
        check(
            "learning_rate",
            self.learning_rate,
            self.learning_rate > 0.0 && self.learning_rate <= 1.0,
            "a value in (0, 1]",
        )?;
        check(
            "discount",
            self.discount,
            unit(self.discount),
            "a value in [0, 1]",
        )?;
        check(
            "trace_decay",
            self.trace_decay,
            unit(self.trace_decay),
            "a value in [0, 1]",
        )?;
        let g = self.exploration.greedy_probability;
        check(
            "exploration.greedy_probability",
            g,
            unit(g),
            "a probability in [0, 1]",
        )?;
        if let ExploreDecay::Exponential {
            factor_per_episode,
            floor,
        } = self.exploration.decay
        {
            check(
                "exploration.decay.factor_per_episode",
                factor_per_episode,
                factor_per_episode > 0.0 && factor_per_episode <= 1.0,
                "a value in (0, 1]",
            )?;
            check(
                "exploration.decay.floor",
                floor,
                unit(floor),
                "a probability in [0, 1]",
            )?;
        }
        let r = self.reward.goal_reward();
        check("reward.goal_reward", r, r.is_finite(), "a finite number")?;
        check(
            "max_steps_per_episode",
            f64::from(self.max_steps_per_episode),
            (1..=MAX_STEPS_PER_EPISODE).contains(&self.max_steps_per_episode),
            "1 to 1 000 000 (MAX_STEPS_PER_EPISODE)",
        )?;
        check(
            "initial_q",
            self.initial_q,
            self.initial_q.is_finite(),
            "a finite number",
        )?;
        check(
            "trace_cutoff",
            self.trace_cutoff,
            self.trace_cutoff.is_finite() && self.trace_cutoff >= 0.0,
            "a finite number ≥ 0",
        )?;
        check(
            "max_states",
            f64::from(self.max_states),
            self.max_states >= 1,
            "at least 1",
        )
    }
}

/// The reward paid on the step that completes the task; every other step earns 0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Reward {
    /// R / k after k steps (Simonič 2024, with Eq. 13). The default, with R = 20.
    InverseSteps {
        /// R; default 20.
        goal_reward: f64,
    },
    /// R whatever the number of steps; the discount γ alone makes shorter walks worth more.
    Constant {
        /// R; typical 20.
        goal_reward: f64,
    },
}

impl Default for Reward {
    fn default() -> Self {
        Reward::InverseSteps { goal_reward: 20.0 }
    }
}

impl Reward {
    /// R.
    pub fn goal_reward(&self) -> f64 {
        match *self {
            Reward::InverseSteps { goal_reward } | Reward::Constant { goal_reward } => goal_reward,
        }
    }

    /// The reward for completing the task on step `k` (1-based) of an episode:
    /// R / k for [`Reward::InverseSteps`] (Simonič 2024, with Eq. 13), R for
    /// [`Reward::Constant`].
    pub fn on_goal(&self, k: u32) -> f64 {
        match *self {
            Reward::InverseSteps { goal_reward } => goal_reward / f64::from(k.max(1)), // r = 20/k
            Reward::Constant { goal_reward } => goal_reward,
        }
    }
}

/// How an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum EpisodeEnd {
    /// The task was completed.
    Goal,
    /// [`QLambdaConfig::max_steps_per_episode`] steps were taken without completing it.
    StepLimit,
    /// A state without actions was reached.
    DeadEnd {
        /// That state.
        state: StateId,
    },
}

/// What one learning episode did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Summed cost of all steps.
    pub cost: StepCost,
    /// Number of steps (calls to [`Environment::step`]).
    pub steps: u32,
    /// How it ended.
    pub end: EpisodeEnd,
    /// The exploration probability 1 − ε used in this episode.
    pub explore_probability: f64,
}

impl EpisodeRecord {
    /// `true` if the task was completed.
    pub fn goal_reached(&self) -> bool {
        self.end == EpisodeEnd::Goal
    }
}

/// Marks a trace entry superseded by a later visit of the same pair.
const SUPERSEDED: usize = usize::MAX;

/// The eligibility traces of one episode, stored sparsely and decayed lazily.
///
/// Every live trace is `stored · scale`; decaying all traces by γλ multiplies `scale` only,
/// so a step costs O(1) plus the Q update over live traces (skipped when δ = 0, the common
/// case before the goal reward has spread). Entries are kept in order of their last visit:
/// a revisit supersedes the old entry and appends a new one, so the oldest (smallest, for
/// replacing traces) entries sit at the front, where they are dropped once below the cutoff.
#[derive(Clone, Debug)]
struct Traces {
    /// (slot or [`SUPERSEDED`], stored value), oldest visit first.
    entries: VecDeque<(usize, f64)>,
    /// Sequence number of `entries[0]`; entry i has number `front_seq + i`.
    front_seq: u64,
    /// Per slot: sequence number + 1 of its latest entry (0: none). Stale numbers (below
    /// `front_seq`) mean no live trace.
    latest: Vec<u64>,
    /// Common factor of every stored value.
    scale: f64,
}

impl Default for Traces {
    fn default() -> Self {
        Traces {
            entries: VecDeque::new(),
            front_seq: 0,
            latest: Vec::new(),
            scale: 1.0,
        }
    }
}

impl Traces {
    /// Drop every trace (the cut after an exploratory action, or a new episode).
    fn clear(&mut self) {
        self.front_seq += self.entries.len() as u64;
        self.entries.clear();
        self.scale = 1.0;
    }

    fn live_index(&self, slot: usize) -> Option<usize> {
        let seq = self.latest.get(slot).copied()?.checked_sub(1)?;
        let i = usize::try_from(seq.checked_sub(self.front_seq)?).ok()?;
        (self.entries.get(i)?.0 == slot).then_some(i)
    }

    /// The trace e of `slot` (0 if none).
    #[cfg(test)]
    fn get(&self, slot: usize) -> f64 {
        self.live_index(slot)
            .map_or(0.0, |i| self.entries[i].1 * self.scale)
    }

    /// Number of live traces.
    #[cfg(test)]
    fn live(&self) -> usize {
        self.entries.iter().filter(|e| e.0 != SUPERSEDED).count()
    }

    /// e(s, a) ← 1 (replacing) or e(s, a) ← e(s, a) + 1 (accumulating).
    fn visit(&mut self, slot: usize, kind: TraceKind) {
        if self.latest.len() <= slot {
            self.latest.resize(slot + 1, 0);
        }
        let one = 1.0 / self.scale;
        let live = self.live_index(slot);
        let stored = match (kind, live) {
            (TraceKind::Accumulating, Some(i)) => self.entries[i].1 + one,
            _ => one,
        };
        if let Some(i) = live {
            self.entries[i].0 = SUPERSEDED;
        }
        self.entries.push_back((slot, stored));
        self.latest[slot] = self.front_seq + self.entries.len() as u64;
    }

    /// Q ← Q + step · e for every live trace, step = α δ (Eq. 13 with traces).
    fn update(&self, values: &mut [f64], step: f64) {
        if step == 0.0 {
            return;
        }
        let f = step * self.scale;
        for &(slot, stored) in &self.entries {
            if slot != SUPERSEDED {
                values[slot] += f * stored; // Eq. (13)
            }
        }
    }

    /// e ← factor · e for every trace; drop the oldest traces below `cutoff`.
    fn decay(&mut self, factor: f64, cutoff: f64) {
        self.scale *= factor;
        if self.scale < 1e-150 {
            // Fold the scale into the stored values before 1/scale can overflow.
            for e in &mut self.entries {
                e.1 *= self.scale;
            }
            self.scale = 1.0;
        }
        while let Some(&(slot, stored)) = self.entries.front() {
            let e = stored * self.scale;
            if slot == SUPERSEDED || e < cutoff || e == 0.0 {
                self.entries.pop_front();
                self.front_seq += 1;
            } else {
                break;
            }
        }
    }
}

/// Watkins's Q(λ) learner with ε-greedy action choice, and its table.
///
/// One step from state s with action a to s′, with reward r:
///
/// ```text
/// a′  ← ε-greedy choice in s′                                   (Simonič 2024, Eq. 12)
/// a*  ← argmax_b Q(s′, b)            (a* = a′ if a′ ties for the max)
/// δ   ← r + γ Q(s′, a*) − Q(s, a)    (δ = r − Q(s, a) if s′ completes the task)
/// e(s, a) ← 1                        (replacing trace; accumulating: e(s, a) ← e(s, a) + 1)
/// Q   ← Q + α δ e                    for every pair with a trace       (Simonič 2024, Eq. 13)
/// e   ← γ λ e  if a′ = a*, else e ← 0                  (Sutton & Barto 2018, Sec. 12.10)
/// ```
///
/// With λ = 0 this is exactly one-step Q-learning, Q(s,a) ← Q(s,a) + α[r + γ max_a′ Q(s′,a′)
/// − Q(s,a)] (Simonič 2024, Eq. 13): [`QLambdaConfig::q_learning`] is that baseline.
///
/// **Reward.** r = R / k on the step that completes the task after k steps of the episode,
/// 0 on every other step (Simonič 2024, with Eq. 13: R = 20). A shorter walk earns more.
/// This reward depends on the whole episode, not on the last state and action, so it is not
/// Markov: with the paper's large α every long exploratory episode pulls the values near the
/// goal down to 20/k, and the greedy policy can flip back and forth between episodes on a
/// graph with dead ends, loops or locks. A decaying exploration ([`ExploreDecay`]) damps the
/// flipping but can freeze a suboptimal walk once exploration has died out;
/// [`Reward::Constant`] (R on completion, γ alone preferring short walks) is the Markov
/// alternative, and converged in every run of the tests in `tests/learn_*.rs`.
///
/// **ε.** We read the paper's ε = 0.8 as the probability of the *greedy* action (so 20 % of
/// the choices explore): with 80 % random choices the cost per episode could not fall near
/// the optimum within the handful of episodes the paper reports (≤ 5 for the maze), whereas
/// greedy choice with probability 0.8 is consistent with that. The field is therefore named
/// [`EpsilonGreedy::greedy_probability`]; the exploration probability 1 − ε may decay per
/// episode ([`ExploreDecay`]).
///
/// **Planning.** With [`QLambdaConfig::planning`] = [`Planning::ValueIteration`] the
/// update above is not made: the learner counts the outcome of every step and, after every
/// episode, sets the table to the values of the optimality equation on the counted outcome
/// frequencies (model-based, Dyna-style; see [`Planning`]). The action choice is the same.
///
/// **Ties and randomness.** The exploration draw is uniform over all actions of the state
/// (it may land on a greedy one; then the traces are kept, as Watkins's rule asks). Ties for
/// the greedy action are broken uniformly by the RNG, so an untrained agent does not always
/// try the environment's first action. Every draw comes from the caller's RNG.
///
/// **Traces.** Only pairs with a non-zero trace are stored, and the decay by γλ is applied
/// lazily through one common factor, so a step costs O(1) plus, when δ ≠ 0, O(live traces),
/// never O(table). Traces below [`QLambdaConfig::trace_cutoff`] are dropped.
///
/// ```
/// use contex::learn::{Edge, EdgeList, GraphEnv, NodeId, QLambda, QLambdaConfig};
/// use rand::SeedableRng;
/// // 0 → 1 → 2 (goal), and a detour 0 → 3 → 1.
/// let e = |a, b| Edge::unit(NodeId(a), NodeId(b));
/// let graph = EdgeList::new(4, vec![e(0, 1), e(1, 2), e(0, 3), e(3, 1)]).unwrap();
/// let mut env = GraphEnv::new(graph, NodeId(0), NodeId(2)).unwrap();
/// let mut learner = QLambda::new(QLambdaConfig::default()).unwrap();
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
/// for _ in 0..20 {
///     learner.run_episode(&mut env, &mut rng).unwrap();
/// }
/// let walk = contex::learn::greedy_walk(&mut env, learner.table(), &Default::default(), &mut rng).unwrap();
/// assert_eq!(walk.cost.edges, 2);
/// ```
///
/// # References
/// - M. Simonič, A. Ude, B. Nemec (2024). Hierarchical learning of robotic contact policies.
///   Robotics and Computer-Integrated Manufacturing 86, 102657.
/// - R. S. Sutton, A. G. Barto (2018). Reinforcement Learning: An Introduction, 2nd ed.,
///   Sec. 12.10 (Watkins's Q(λ)). C. J. C. H. Watkins (1989), PhD thesis, Cambridge.
#[derive(Clone, Debug)]
pub struct QLambda {
    config: QLambdaConfig,
    table: QTable,
    traces: Traces,
    episodes_done: u32,
    actions_buf: Vec<super::env::ActionId>,
    ties: Vec<usize>,
    /// The outcomes counted, with [`Planning::ValueIteration`].
    model: ExperienceModel,
}

impl QLambda {
    /// A learner with an empty table.
    pub fn new(config: QLambdaConfig) -> Result<QLambda, ConfigError> {
        config.validate()?;
        Ok(QLambda {
            config,
            table: QTable::new(config.initial_q),
            traces: Traces::default(),
            episodes_done: 0,
            actions_buf: Vec::new(),
            ties: Vec::new(),
            model: ExperienceModel::default(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &QLambdaConfig {
        &self.config
    }

    /// The learned table.
    pub fn table(&self) -> &QTable {
        &self.table
    }

    /// The learned table, consuming the learner.
    pub fn into_table(self) -> QTable {
        self.table
    }

    /// Episodes run so far.
    pub fn episodes_done(&self) -> u32 {
        self.episodes_done
    }

    /// The exploration probability the next episode will use.
    pub fn explore_probability(&self) -> f64 {
        self.config
            .exploration
            .explore_probability(self.episodes_done)
    }

    /// Run one episode from `env.reset` until the goal, a dead end or the step limit,
    /// updating the table after every step.
    pub fn run_episode<E: Environment>(
        &mut self,
        env: &mut E,
        rng: &mut impl Rng,
    ) -> Result<EpisodeRecord, LearnError<E::Error>> {
        let c = self.config;
        let p_explore = self.explore_probability();
        self.traces.clear();
        if self.table.num_known_states() == 0 {
            self.table
                .reserve_states(env.num_states_hint().min(c.max_states as usize));
        }
        let mut s = env.reset(rng).map_err(LearnError::Environment)?;
        self.table
            .ensure(s, &*env, &mut self.actions_buf, c.max_states)?;
        let mut slot = self.choose(s, p_explore, rng);
        let mut cost = StepCost::ZERO;
        let mut steps = 0u32;
        let end = loop {
            let Some(sa) = slot else {
                break EpisodeEnd::DeadEnd { state: s };
            };
            if steps >= c.max_steps_per_episode {
                break EpisodeEnd::StepLimit;
            }
            let action = self.table.action_at(sa);
            let tr = env.step(s, action, rng).map_err(LearnError::Environment)?;
            steps += 1;
            cost += tr.cost;
            let (target, next_slot, next_is_greedy) = if tr.goal_reached {
                (c.reward.on_goal(steps), None, false)
            } else {
                self.table
                    .ensure(tr.next, &*env, &mut self.actions_buf, c.max_states)?;
                let next = self.choose(tr.next, p_explore, rng);
                let max_next = self.table.max_q(tr.next);
                // Watkins: a* = a′ when a′ ties for the max, so only a strictly worse a′ cuts.
                let greedy = next.is_some_and(|n| self.table.value_at(n) == max_next);
                (c.discount * max_next, next, greedy)
            };
            match c.planning {
                Planning::None => {
                    let delta = target - self.table.value_at(sa); // TD error of Eq. (13)
                    self.backup(sa, delta, next_is_greedy);
                }
                Planning::ValueIteration => self.model.add(s, sa, tr.next, tr.goal_reached),
            }
            if tr.goal_reached {
                break EpisodeEnd::Goal;
            }
            s = tr.next;
            slot = next_slot;
        };
        if c.planning == Planning::ValueIteration {
            self.model
                .plan(&mut self.table, c.reward.goal_reward(), c.discount);
        }
        self.episodes_done = self.episodes_done.saturating_add(1);
        Ok(EpisodeRecord {
            cost,
            steps,
            end,
            explore_probability: p_explore,
        })
    }

    /// Mark `sa` eligible, move every eligible pair by α δ e (Eq. 13 with traces), then
    /// decay the traces by γλ, or cut them all if the next action is exploratory
    /// (Sutton & Barto 2018, Sec. 12.10).
    fn backup(&mut self, sa: usize, delta: f64, next_is_greedy: bool) {
        let c = &self.config;
        self.traces.visit(sa, c.traces);
        self.traces
            .update(self.table.values_mut(), c.learning_rate * delta);
        let decay = c.discount * c.trace_decay;
        if next_is_greedy && decay > 0.0 {
            self.traces.decay(decay, c.trace_cutoff);
        } else {
            self.traces.clear();
        }
    }

    /// ε-greedy choice (Simonič 2024, Eq. 12): with probability `p_explore` a uniformly
    /// random action, else a greedy one with ties broken uniformly. Returns the slot, or
    /// `None` if the state has no actions.
    fn choose(&mut self, s: StateId, p_explore: f64, rng: &mut impl Rng) -> Option<usize> {
        let slots = self.table.slots(s);
        if slots.is_empty() {
            return None;
        }
        if rng.random::<f64>() < p_explore {
            // Eq. (12), exploratory branch
            return Some(slots.start + rng.random_range(0..slots.len()));
        }
        let max = self.table.max_q(s);
        self.ties.clear();
        self.ties
            .extend(slots.filter(|&i| self.table.value_at(i) == max));
        match self.ties.len() {
            0 => None,
            1 => Some(self.ties[0]),
            n => Some(self.ties[rng.random_range(0..n)]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::env::{ActionId, StateId};

    struct Two;
    impl Environment for Two {
        type Error = std::convert::Infallible;
        fn reset(&mut self, _: &mut dyn rand::RngCore) -> Result<StateId, Self::Error> {
            Ok(StateId(0))
        }
        fn actions(&self, _: StateId, out: &mut Vec<ActionId>) -> Result<(), Self::Error> {
            out.extend([ActionId(0), ActionId(1)]);
            Ok(())
        }
        fn step(
            &mut self,
            _: StateId,
            _: ActionId,
            _: &mut dyn rand::RngCore,
        ) -> Result<super::super::env::Transition, Self::Error> {
            unreachable!("not stepped in these tests")
        }
    }

    fn learner_with_states(config: QLambdaConfig, n: u32) -> QLambda {
        let mut l = QLambda::new(config).unwrap();
        for s in 0..n {
            l.table
                .ensure(StateId(s), &Two, &mut Vec::new(), 100)
                .unwrap();
        }
        l
    }

    #[test]
    fn goal_reward_is_twenty_over_k() {
        let r = Reward::default();
        assert_eq!(r.on_goal(1), 20.0);
        assert_eq!(r.on_goal(4), 5.0);
        assert_eq!(r.on_goal(8), 2.5);
        assert_eq!(Reward::Constant { goal_reward: 20.0 }.on_goal(8), 20.0);
    }

    #[test]
    fn explore_probability_constant_and_exponential() {
        let c = EpsilonGreedy::default();
        assert!((c.explore_probability(0) - 0.2).abs() < 1e-15);
        assert!((c.explore_probability(50) - 0.2).abs() < 1e-15);
        let d = EpsilonGreedy {
            greedy_probability: 0.8,
            decay: ExploreDecay::Exponential {
                factor_per_episode: 0.5,
                floor: 0.03,
            },
        };
        // 0.2 · 0.5² = 0.05; 0.2 · 0.5³ = 0.025 < floor 0.03.
        assert!((d.explore_probability(2) - 0.05).abs() < 1e-15);
        assert!((d.explore_probability(3) - 0.03).abs() < 1e-15);
    }

    /// Hand-computed Eq. (13) with traces: α = 0.9, γλ = 0.92 · 0.9 = 0.828.
    #[test]
    fn backup_moves_every_eligible_pair_and_decays() {
        let mut l = learner_with_states(QLambdaConfig::default(), 2);
        // Slots: state 0 → 0, 1; state 1 → 2, 3.
        l.backup(0, 0.0, true); // e(0) = 1 → 0.828, Q unchanged
        assert_eq!(l.traces.live(), 1);
        assert!((l.traces.get(0) - 0.828).abs() < 1e-12);
        l.backup(2, 10.0, true); // e(2) = 1; Q(0) += 0.9·10·0.828 = 7.452, Q(2) += 9
        assert!((l.table.value_at(0) - 7.452).abs() < 1e-12);
        assert!((l.table.value_at(2) - 9.0).abs() < 1e-12);
        assert!((l.traces.get(0) - 0.828 * 0.828).abs() < 1e-12);
        assert!((l.traces.get(2) - 0.828).abs() < 1e-12);
        // An exploratory next action cuts every trace after the update.
        l.backup(1, 1.0, false); // Q(1) += 0.9; Q(0) += 0.9·0.685584; Q(2) += 0.9·0.828
        assert!((l.table.value_at(1) - 0.9).abs() < 1e-12);
        assert!((l.table.value_at(0) - (7.452 + 0.9 * 0.685_584)).abs() < 1e-12);
        assert!((l.table.value_at(2) - (9.0 + 0.9 * 0.828)).abs() < 1e-12);
        assert_eq!(l.traces.live(), 0);
        assert_eq!(l.traces.get(0), 0.0);
    }

    #[test]
    fn replacing_and_accumulating_traces_differ_on_a_revisit() {
        for (kind, expected) in [
            (TraceKind::Replacing, 1.0 * 0.828),
            (TraceKind::Accumulating, (1.0 + 0.828) * 0.828),
        ] {
            let config = QLambdaConfig {
                traces: kind,
                ..QLambdaConfig::default()
            };
            let mut l = learner_with_states(config, 1);
            l.backup(0, 0.0, true);
            l.backup(0, 0.0, true);
            assert_eq!(l.traces.live(), 1);
            assert!((l.traces.get(0) - expected).abs() < 1e-12, "{kind:?}");
        }
    }

    #[test]
    fn lambda_zero_is_one_step_q_learning() {
        let mut l = learner_with_states(QLambdaConfig::q_learning(), 2);
        l.backup(0, 0.0, true);
        assert_eq!(l.traces.live(), 0);
        l.backup(2, 10.0, true);
        assert_eq!(l.table.value_at(0), 0.0);
        assert!((l.table.value_at(2) - 9.0).abs() < 1e-12);
    }

    /// Lazy decay and pruning against a plain dense reference: the trace of a pair visited
    /// n steps ago is (γλ)ⁿ, exactly as if every trace were multiplied at every step.
    #[test]
    fn lazy_traces_match_dense_decay() {
        let factor = 0.828;
        for kind in [TraceKind::Replacing, TraceKind::Accumulating] {
            let mut lazy = Traces::default();
            let mut dense = [0.0f64; 5];
            let visits = [0usize, 1, 0, 2, 2, 3, 0, 4, 1, 1, 0, 3];
            for (step, &slot) in visits.iter().cycle().take(2000).enumerate() {
                lazy.visit(slot, kind);
                dense[slot] = match kind {
                    TraceKind::Replacing => 1.0,
                    TraceKind::Accumulating => dense[slot] + 1.0,
                };
                lazy.decay(factor, 1e-9);
                for d in &mut dense {
                    *d *= factor;
                }
                for (s, &d) in dense.iter().enumerate() {
                    let l = lazy.get(s);
                    assert!(
                        (l - d).abs() <= 1e-12 * d.max(1.0) || (l == 0.0 && d < 1e-9),
                        "{kind:?} step {step} slot {s}: {l} vs {d}"
                    );
                }
                assert!(lazy.entries.len() <= 16, "entries are pruned");
            }
        }
    }

    #[test]
    fn invalid_config_names_the_field() {
        let c = QLambdaConfig {
            discount: 1.5,
            ..QLambdaConfig::default()
        };
        let e = QLambda::new(c).unwrap_err();
        assert_eq!(e.field, "discount");
        assert_eq!(e.value, 1.5);
    }
}
