//! Tasks beyond one goal: a sequence of goals to visit in order (the gearbox: shift
//! 1 → 2 → 3 → 4 → 5), expressed as a wrapper environment so the learner stays generic.
//! See [`GoalSequence`].

use rand::RngCore;
use serde::{Deserialize, Serialize};

use super::env::{ActionId, Environment, StateId, Transition};
use super::robust::{KnownOutcomes, OutcomeModel, PolicyCriterion};
use super::table::QTable;
use super::walk::{Oracle, Verdict};

/// Index of a goal in a [`GoalSequence`], from 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct GoalIndex(pub u32);

/// Errors of a [`GoalSequence`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TaskError<E: std::error::Error + 'static> {
    /// The inner environment failed.
    #[error("the inner environment failed")]
    Inner(#[source] E),
    /// A sequence needs at least one goal.
    #[error("a goal sequence needs at least one goal")]
    NoGoals,
    /// A state id outside this goal sequence's range.
    #[error("state {} is not a state of this goal sequence", .0.0)]
    UnknownState(StateId),
    /// The inner environment handed out a state id at or beyond the stride.
    #[error("the inner environment's state {} is beyond the stride {stride} of the goal sequence", .state.0)]
    BeyondStride {
        /// The inner state.
        state: StateId,
        /// The stride.
        stride: u32,
    },
    /// More than 2³² augmented states.
    #[error("more than 2^32 (state, goal) pairs")]
    TooManyStates,
}

/// A goal-sequence task over an inner environment.
///
/// [`GoalSequence`] augments every state of the inner environment with the index of the goal
/// to reach next: its state is the pair (inner state s, k), numbered densely as
/// k · stride + s. Reaching goal k moves to k + 1; the task is complete, and the only reward
/// is paid, when the last goal is reached. The same inner state thus has one Q row per stage
/// of the task, which is what lets the policy go 1 → N → 2 from the neutral lane instead of
/// stopping at gear 1.
///
/// The numbering depends only on the stride, not on the order states were met, so a table
/// learned on one inner environment (a graph's recorded transitions) drives a sequence over
/// another with the same inner numbering (the world over the same graph), given the same
/// stride.
///
/// ```
/// use contex::learn::{Edge, EdgeList, GoalIndex, GoalSequence, GraphEnv, NodeId, StateId};
/// // A star: neutral 0 with gears 1 and 2; visit 1, then 2.
/// let e = |a, b| Edge::unit(NodeId(a), NodeId(b));
/// let g = EdgeList::new(3, vec![e(0, 1), e(1, 0), e(0, 2), e(2, 0)]).unwrap();
/// let inner = GraphEnv::new(g, NodeId(0), NodeId(2)).unwrap();
/// let gears = [StateId(1), StateId(2)];
/// let task = GoalSequence::new(inner, 2, move |_: &GraphEnv, s, k: GoalIndex| {
///     gears[k.0 as usize] == s
/// })
/// .unwrap();
/// assert_eq!(task.num_goals(), 2);
/// // Gear 2 (inner state 2) while gear 1 (goal 0) is still to be reached:
/// assert_eq!(task.decode(StateId(2)), Some((StateId(2), GoalIndex(0))));
/// assert_eq!(task.encode(StateId(2), GoalIndex(1)), Some(StateId(5)));
/// ```
///
/// `is_goal(inner_env, inner_state, k)` says whether `inner_state` satisfies goal k. The inner
/// environment's own `goal_reached` flag is ignored: the sequence defines the task. Goals
/// already satisfied by the reset state count as reached.
pub struct GoalSequence<E, F> {
    inner: E,
    num_goals: u32,
    stride: u32,
    is_goal: F,
}

impl<E, F> GoalSequence<E, F>
where
    E: Environment,
    F: Fn(&E, StateId, GoalIndex) -> bool,
{
    /// A task of `num_goals` goals (≥ 1) over `inner`, whose states must be numbered below
    /// its [`num_states_hint`](Environment::num_states_hint) (the stride).
    pub fn new(inner: E, num_goals: u32, is_goal: F) -> Result<Self, TaskError<E::Error>> {
        let stride =
            u32::try_from(inner.num_states_hint()).map_err(|_| TaskError::TooManyStates)?;
        Self::with_stride(inner, num_goals, stride, is_goal)
    }

    /// A task of `num_goals` goals (≥ 1) over `inner`, whose states are numbered below
    /// `stride` (≥ 1).
    pub fn with_stride(
        inner: E,
        num_goals: u32,
        stride: u32,
        is_goal: F,
    ) -> Result<Self, TaskError<E::Error>> {
        if num_goals == 0 {
            return Err(TaskError::NoGoals);
        }
        if stride == 0 || u64::from(stride) * (u64::from(num_goals) + 1) > u64::from(u32::MAX) {
            return Err(TaskError::TooManyStates);
        }
        Ok(GoalSequence {
            inner,
            num_goals,
            stride,
            is_goal,
        })
    }

    /// Number of goals.
    pub fn num_goals(&self) -> u32 {
        self.num_goals
    }

    /// The stride of the state numbering: state (s, k) is k · stride + s.
    pub fn stride(&self) -> u32 {
        self.stride
    }

    /// The inner environment.
    pub fn inner(&self) -> &E {
        &self.inner
    }

    /// The inner environment, consuming the wrapper.
    pub fn into_inner(self) -> E {
        self.inner
    }

    /// The inner state and the index of the next goal (equal to `num_goals` once complete)
    /// of an augmented state, `None` outside the range.
    pub fn decode(&self, state: StateId) -> Option<(StateId, GoalIndex)> {
        let k = state.0 / self.stride;
        (k <= self.num_goals).then(|| (StateId(state.0 % self.stride), GoalIndex(k)))
    }

    /// The augmented state of inner state `inner_state` with goal `k` next, `None` outside
    /// the range.
    pub fn encode(&self, inner_state: StateId, k: GoalIndex) -> Option<StateId> {
        (inner_state.0 < self.stride && k.0 <= self.num_goals)
            .then(|| StateId(k.0 * self.stride + inner_state.0))
    }

    /// The augmented state the task starts in when the inner environment starts in
    /// `inner_start` (goals the start satisfies already count as reached).
    pub fn start_state(&self, inner_start: StateId) -> Option<StateId> {
        self.encode(inner_start, GoalIndex(self.advance(inner_start, 0)))
    }

    /// Advance past every goal `inner_state` satisfies, from goal `k`.
    fn advance(&self, inner_state: StateId, mut k: u32) -> u32 {
        while k < self.num_goals && (self.is_goal)(&self.inner, inner_state, GoalIndex(k)) {
            k += 1;
        }
        k
    }

    fn id(&self, inner_state: StateId, k: u32) -> Result<StateId, TaskError<E::Error>> {
        self.encode(inner_state, GoalIndex(k))
            .ok_or(TaskError::BeyondStride {
                state: inner_state,
                stride: self.stride,
            })
    }

    fn pair(&self, state: StateId) -> Result<(StateId, u32), TaskError<E::Error>> {
        self.decode(state)
            .map(|(s, k)| (s, k.0))
            .ok_or(TaskError::UnknownState(state))
    }

    /// The task's outcome model lifted from `inner`, a model of the inner environment
    /// (states below the stride): every recorded outcome (s, a) → s′ becomes
    /// ((s, k), a) → (s′, k′) for every stage k, with k′ the stage after s′'s goals, and the
    /// goals are the states of the last stage. With it [`OutcomeModel::optimal_cost`] gives
    /// the fewest edges (on average, where hidden state makes outcomes uncertain) to visit
    /// the goals in order, and [`OutcomeModel::greedy_is_optimal`] judges a policy learned
    /// on this task.
    pub fn lift(&self, inner: &OutcomeModel) -> OutcomeModel {
        let n = self.stride;
        let done = self.num_goals;
        let goals: Vec<StateId> = (0..n).map(|s| StateId(done * n + s)).collect();
        let mut m = OutcomeModel::new(n * (done + 1), &goals);
        for (s, a, next, c) in inner.outcomes() {
            if s.0 >= n || next.0 >= n {
                continue;
            }
            for k in 0..done {
                let k_next = self.advance(next, k);
                m.add_count(StateId(k * n + s.0), a, StateId(k_next * n + next.0), c);
            }
        }
        m
    }
}

impl<E, F> Environment for GoalSequence<E, F>
where
    E: Environment,
    F: Fn(&E, StateId, GoalIndex) -> bool,
{
    type Error = TaskError<E::Error>;

    fn reset(&mut self, rng: &mut dyn RngCore) -> Result<StateId, Self::Error> {
        let s = self.inner.reset(rng).map_err(TaskError::Inner)?;
        self.id(s, self.advance(s, 0))
    }

    fn actions(&self, state: StateId, out: &mut Vec<ActionId>) -> Result<(), Self::Error> {
        let (s, _) = self.pair(state)?;
        self.inner.actions(s, out).map_err(TaskError::Inner)
    }

    fn step(
        &mut self,
        state: StateId,
        action: ActionId,
        rng: &mut dyn RngCore,
    ) -> Result<Transition, Self::Error> {
        let (s, k) = self.pair(state)?;
        let tr = self.inner.step(s, action, rng).map_err(TaskError::Inner)?;
        let k_next = self.advance(tr.next, k);
        Ok(Transition {
            next: self.id(tr.next, k_next)?,
            cost: tr.cost,
            goal_reached: k_next == self.num_goals,
        })
    }

    fn num_states_hint(&self) -> usize {
        self.stride as usize * (self.num_goals as usize + 1)
    }
}

/// The oracle of "episodes to converge" for a goal sequence: the greedy policy is optimal
/// when it is sure to visit the goals in order and needs as few edges on average as the best
/// policy, on the inner environment's known outcomes lifted to the task
/// ([`GoalSequence::lift`]). It moves no robot: over a graph's recorded transitions this is
/// the shortest walk through the goals; in the world it also counts every outcome executed
/// so far (`contex::graph::WorldEnv`), as the single-goal world oracle does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SequenceOracle {
    /// Stop the judged policy at tied greedy values (an untrained table is no policy).
    pub stop_at_ties: bool,
    /// What the policy must do. Default [`PolicyCriterion::Optimal`].
    pub criterion: PolicyCriterion,
}

impl Default for SequenceOracle {
    fn default() -> Self {
        SequenceOracle {
            stop_at_ties: true,
            criterion: PolicyCriterion::Optimal,
        }
    }
}

impl SequenceOracle {
    /// The fewest edges (on average) to complete `task` from its start, on what its inner
    /// environment knows; `None` if no policy is sure to.
    pub fn optimal_cost<E, F>(task: &GoalSequence<E, F>) -> Option<f64>
    where
        E: Environment + KnownOutcomes,
        F: Fn(&E, StateId, GoalIndex) -> bool,
    {
        let start = task.start_state(task.inner().start_state())?;
        task.lift(&task.inner().outcome_model()).optimal_cost(start)
    }
}

impl<E, F> Oracle<GoalSequence<E, F>> for SequenceOracle
where
    E: Environment + KnownOutcomes,
    F: Fn(&E, StateId, GoalIndex) -> bool,
{
    fn is_optimal(
        &mut self,
        env: &mut GoalSequence<E, F>,
        table: &QTable,
        rng: &mut dyn RngCore,
    ) -> Result<Option<bool>, TaskError<E::Error>> {
        Ok(self.judge(env, table, rng)?.optimal)
    }

    fn judge(
        &mut self,
        env: &mut GoalSequence<E, F>,
        table: &QTable,
        _rng: &mut dyn RngCore,
    ) -> Result<Verdict, TaskError<E::Error>> {
        let inner_start = env.inner().start_state();
        let start = env.id(inner_start, env.advance(inner_start, 0))?;
        let model = env.lift(&env.inner().outcome_model());
        Ok(model.verdict(table, start, self.stop_at_ties, self.criterion))
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;
    use crate::learn::{Edge, EdgeList, GraphEnv, NodeId};

    /// Neutral 0 with gears 1 and 2 (a star); visit 1, then 2.
    fn star() -> GoalSequence<GraphEnv, impl Fn(&GraphEnv, StateId, GoalIndex) -> bool> {
        let e = |a, b| Edge::unit(NodeId(a), NodeId(b));
        let g = EdgeList::new(3, vec![e(0, 1), e(1, 0), e(0, 2), e(2, 0)]).unwrap();
        let inner = GraphEnv::new(g, NodeId(0), NodeId(2)).unwrap();
        GoalSequence::new(inner, 2, |_: &GraphEnv, s: StateId, k: GoalIndex| {
            s.0 == k.0 + 1
        })
        .unwrap()
    }

    #[test]
    fn states_are_numbered_by_stage_and_stride() {
        let t = star();
        assert_eq!(t.stride(), 3);
        assert_eq!(t.num_states_hint(), 9);
        assert_eq!(t.encode(StateId(1), GoalIndex(2)), Some(StateId(7)));
        assert_eq!(t.decode(StateId(7)), Some((StateId(1), GoalIndex(2))));
        assert_eq!(t.decode(StateId(9)), None);
        assert_eq!(t.encode(StateId(3), GoalIndex(0)), None);
        assert_eq!(t.start_state(StateId(0)), Some(StateId(0)));
        // Starting on gear 1 counts goal 0 as reached.
        assert_eq!(t.start_state(StateId(1)), Some(StateId(4)));
    }

    /// By hand: 0 → 1 (goal 0 reached, stage 1) → 0 → 2 (done): 3 edges; the lifted model
    /// has the 4 edges once per unfinished stage, and its goals are the last stage.
    #[test]
    fn the_lifted_model_gives_the_shortest_walk_through_the_goals() {
        let t = star();
        let m = t.lift(&t.inner().outcome_model());
        assert_eq!(m.num_states(), 9);
        assert_eq!(m.len(), 8);
        assert_eq!(SequenceOracle::optimal_cost(&t), Some(3.0));
        // Edge 0 (0 → 1) from stage 0 lands at gear 1 in stage 1; from stage 1 it stays.
        let lifted: Vec<_> = m.outcomes().filter(|o| o.1 == ActionId(0)).collect();
        assert_eq!(
            lifted,
            vec![
                (StateId(0), ActionId(0), StateId(4), 1),
                (StateId(3), ActionId(0), StateId(4), 1)
            ]
        );
    }

    #[test]
    fn the_oracle_accepts_the_shortest_walk_and_refuses_a_detour() {
        let mut t = star();
        // Greedy: 0 -e0-> 1 -e1-> 0 -e2-> 2 (states 0, 4, 3, then done).
        let a = ActionId;
        let mut table = QTable::new(0.0);
        table.set_row(StateId(0), &[(a(0), 1.0), (a(2), 0.5)]);
        table.set_row(StateId(4), &[(a(1), 1.0)]);
        table.set_row(StateId(3), &[(a(0), 0.5), (a(2), 1.0)]);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let mut oracle = SequenceOracle::default();
        assert_eq!(
            oracle.is_optimal(&mut t, &table, &mut rng).unwrap(),
            Some(true)
        );
        // From stage 1 at neutral, back to gear 1 instead: a loop that never finishes.
        table.set_row(StateId(3), &[(a(0), 2.0), (a(2), 1.0)]);
        assert_eq!(
            oracle.is_optimal(&mut t, &table, &mut rng).unwrap(),
            Some(false)
        );
    }
}
