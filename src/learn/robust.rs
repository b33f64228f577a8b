//! The optimal walk where hidden state makes transitions nondeterministic: a model of the
//! outcomes seen, its worst-case optimal cost, and the greedy policy's worst-case cost.
//!
//! On a world with hidden state drawn per episode (a door locked at random) the discovered
//! graph's recorded transitions are not what every episode can execute: the graph holds
//! "press, pull" from rest, found while the door was unlocked, but in a locked episode the
//! press leaves the robot at rest. Judging the greedy policy against the shortest walk of
//! the recorded graph then calls the policy that always works ("lift, rest, press, pull")
//! non-optimal for ever, and a policy that works only when unlocked optimal.
//!
//! An [`OutcomeModel`] therefore counts, for every (state, action), the states it has led
//! to: the recorded head (once) and every outcome observed in the world. With the empirical
//! outcome probabilities p(s' | s, a) this is a stochastic shortest-path problem
//! (Bertsekas & Tsitsiklis 1991), solved by value iteration in edges:
//!
//! V*(s) = 0 at a goal state, V*(s) = min_a (1 + Σ_{s'} p(s' | s, a) V*(s')) elsewhere,
//!
//! V_π(s) = 1 + Σ_{s'} p(s' | s, π(s)) V_π(s'), with V = ∞ where no action leads on (a lost
//! state) or a policy can fail to reach a goal (a cycle it never leaves). The greedy policy
//! is optimal when V_π(start) = V*(start) < ∞ (to 1e-6 edges). With one outcome per action
//! this is the shortest walk in edges. Our addition to Simonič 2024, whose "episodes to
//! converge" (Sec. 4, Figs. 7, 9, 11) does not say how the optimum of a world with hidden
//! state is judged.
//!
//! ```
//! use contex::learn::{ActionId, OutcomeModel, StateId};
//! // Rest (0) --press--> pressed (1) --pull--> open (2), but pressing may leave the robot
//! // at rest (locked); lifting (3) and returning (4) unlocks: 0 -> 3 -> 4 -> 1 -> 2.
//! let mut m = OutcomeModel::new(6, &[StateId(2)]);
//! m.add(StateId(0), ActionId(0), StateId(1));
//! m.add(StateId(1), ActionId(1), StateId(2));
//! m.add(StateId(0), ActionId(2), StateId(3));
//! m.add(StateId(3), ActionId(3), StateId(4));
//! m.add(StateId(4), ActionId(4), StateId(1));
//! assert_eq!(m.optimal_cost(StateId(0)), Some(2.0));
//! // Half of the presses leave the robot at rest, in a state of its own (5) that only
//! // lifting leaves: pressing first costs 1 + (1 + 4) / 2 edges on average.
//! m.add(StateId(0), ActionId(0), StateId(5));
//! m.add(StateId(5), ActionId(2), StateId(3));
//! assert_eq!(m.optimal_cost(StateId(0)), Some(3.5));
//! ```
//!
//! # References
//! - D. P. Bertsekas, J. N. Tsitsiklis (1991). An analysis of stochastic shortest path
//!   problems. Mathematics of Operations Research 16(3), 580–595.
//! - M. Simonič, A. Ude, B. Nemec (2024). Hierarchical learning of robotic contact policies.
//!   Robotics and Computer-Integrated Manufacturing 86, 102657.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::env::{ActionId, StateId};
use super::table::QTable;
use super::walk::Verdict;

/// Value iteration stops when no value changes by more than this, in edges.
const TOLERANCE: f64 = 1e-9;
/// Values above this many edges count as never reaching a goal.
const NEVER: f64 = 1e6;
/// Most sweeps of value iteration.
const MAX_SWEEPS: usize = 100_000;

/// Outcome counts of (state, action) pairs over a finite state space.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct OutcomeModel {
    num_states: u32,
    goals: Vec<bool>,
    /// (state, action, next) → times seen, sorted: the outcomes of one pair are adjacent.
    outcomes: BTreeMap<(StateId, ActionId, StateId), u32>,
}

impl OutcomeModel {
    /// A model over states `0..num_states` whose task is complete at `goals`.
    pub fn new(num_states: u32, goals: &[StateId]) -> OutcomeModel {
        let mut g = vec![false; num_states as usize];
        for s in goals {
            if let Some(x) = g.get_mut(s.index()) {
                *x = true;
            }
        }
        OutcomeModel {
            num_states,
            goals: g,
            outcomes: BTreeMap::new(),
        }
    }

    /// Record that `action` in `state` has led to `next` once more (states outside the
    /// model are ignored).
    pub fn add(&mut self, state: StateId, action: ActionId, next: StateId) {
        self.add_count(state, action, next, 1);
    }

    /// Record `count` more outcomes `next` of `action` in `state`.
    pub fn add_count(&mut self, state: StateId, action: ActionId, next: StateId, count: u32) {
        if state.0 < self.num_states && next.0 < self.num_states && count > 0 {
            *self.outcomes.entry((state, action, next)).or_insert(0) += count;
        }
    }

    /// Every (state, action, next, times seen) recorded, sorted by state, action and next.
    pub fn outcomes(&self) -> impl Iterator<Item = (StateId, ActionId, StateId, u32)> + '_ {
        self.outcomes.iter().map(|(&(s, a, n), &c)| (s, a, n, c))
    }

    /// The model's number of states.
    pub fn num_states(&self) -> u32 {
        self.num_states
    }

    /// Number of distinct (state, action, next) triples recorded.
    pub fn len(&self) -> usize {
        self.outcomes.len()
    }

    /// `true` if nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.outcomes.is_empty()
    }

    fn is_goal(&self, s: StateId) -> bool {
        self.goals.get(s.index()).copied().unwrap_or(false)
    }

    /// 1 + the expected value of the outcomes of `action` in `state` under `v`; ∞ if the
    /// pair was never seen.
    fn expected(&self, v: &[f64], state: StateId, action: ActionId) -> f64 {
        let lo = (state, action, StateId(0));
        let hi = (state, action, StateId(u32::MAX));
        let (mut sum, mut n) = (0.0, 0u64);
        for (&(_, _, next), &c) in self.outcomes.range(lo..=hi) {
            sum += f64::from(c) * v[next.index()];
            n += u64::from(c);
        }
        if n == 0 {
            f64::INFINITY
        } else {
            1.0 + sum / n as f64
        }
    }

    /// Value iteration of `update` from a pessimistic V = 2 · [`NEVER`] (0 at goals) down
    /// to its fixed point, so a state that cannot reach a goal keeps its start value.
    fn iterate(&self, mut update: impl FnMut(&[f64], StateId) -> f64) -> Vec<f64> {
        let n = self.num_states as usize;
        let mut v: Vec<f64> = (0..n)
            .map(|i| {
                if self.is_goal(StateId(i as u32)) {
                    0.0
                } else {
                    2.0 * NEVER
                }
            })
            .collect();
        for _ in 0..MAX_SWEEPS {
            let mut change: f64 = 0.0;
            for i in 0..n {
                let s = StateId(i as u32);
                if self.is_goal(s) {
                    continue;
                }
                let new = update(&v, s).min(2.0 * NEVER);
                change = change.max((new - v[i]).abs());
                v[i] = new;
            }
            if change <= TOLERANCE {
                break;
            }
        }
        v
    }

    /// V*(start): the fewest edges a policy needs on average to reach a goal, over the
    /// outcome frequencies recorded; `None` if no policy is sure to reach one.
    pub fn optimal_cost(&self, start: StateId) -> Option<f64> {
        // The actions seen in each state, so that a sweep visits each pair once.
        let mut actions: Vec<Vec<ActionId>> = vec![Vec::new(); self.num_states as usize];
        for &(s, a, _) in self.outcomes.keys() {
            let list = &mut actions[s.index()];
            if list.last() != Some(&a) {
                list.push(a);
            }
        }
        let v = self.iterate(|v, s| {
            actions[s.index()]
                .iter()
                .map(|&a| self.expected(v, s, a))
                .fold(f64::INFINITY, f64::min)
        });
        finite(v.get(start.index()).copied())
    }

    /// V_π(start) for the greedy policy of `table`, in edges on average (no action where the
    /// table does not know the state or, with `stop_at_ties`, where the greedy value is
    /// tied); `None` if the policy may never reach a goal.
    pub fn policy_cost(&self, table: &QTable, start: StateId, stop_at_ties: bool) -> Option<f64> {
        let v = self.iterate(|v, s| {
            if !table.is_known(s) || (stop_at_ties && table.greedy_is_tied(s)) {
                return f64::INFINITY;
            }
            table
                .greedy(s)
                .map_or(f64::INFINITY, |a| self.expected(v, s, a))
        });
        finite(v.get(start.index()).copied())
    }

    /// Whether the greedy policy of `table` is optimal from `start`: it is sure to reach a
    /// goal and its expected cost equals the optimum to 1e-6 edges.
    pub fn greedy_is_optimal(&self, table: &QTable, start: StateId, stop_at_ties: bool) -> bool {
        match (
            self.optimal_cost(start),
            self.policy_cost(table, start, stop_at_ties),
        ) {
            (Some(best), Some(pi)) => pi <= best + 1e-6,
            _ => false,
        }
    }
}

/// What "the greedy policy has converged" asks of it, judged on an [`OutcomeModel`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PolicyCriterion {
    /// Sure to reach a goal, and as few edges on average as the best policy (the default).
    #[default]
    Optimal,
    /// Sure to reach a goal, however long the walk: every outcome seen leads on to a goal
    /// (a door policy that opens the door whether it was locked or not).
    Sure,
}

impl OutcomeModel {
    /// Whether the greedy policy of `table` meets `criterion` from `start`.
    pub fn greedy_meets(
        &self,
        table: &QTable,
        start: StateId,
        stop_at_ties: bool,
        criterion: PolicyCriterion,
    ) -> bool {
        self.verdict(table, start, stop_at_ties, criterion).optimal == Some(true)
    }

    /// [`OutcomeModel::greedy_meets`] with the greedy policy's expected cost in edges
    /// ([`OutcomeModel::policy_cost`], ∞ where it may never reach a goal).
    pub fn verdict(
        &self,
        table: &QTable,
        start: StateId,
        stop_at_ties: bool,
        criterion: PolicyCriterion,
    ) -> Verdict {
        let cost = self.policy_cost(table, start, stop_at_ties);
        let optimal = match criterion {
            PolicyCriterion::Optimal => match (self.optimal_cost(start), cost) {
                (Some(best), Some(pi)) => pi <= best + 1e-6, // as greedy_is_optimal
                _ => false,
            },
            PolicyCriterion::Sure => cost.is_some(),
        };
        Verdict {
            optimal: Some(optimal),
            cost: Some(cost.unwrap_or(f64::INFINITY)),
        }
    }
}

/// An environment that can say what its actions lead to, as far as it knows: the model an
/// oracle judges a learned policy on without moving the robot
/// ([`SequenceOracle`](super::SequenceOracle)).
pub trait KnownOutcomes {
    /// Every known outcome of every (state, action), counted, with the task's goals.
    fn outcome_model(&self) -> OutcomeModel;
    /// The state every episode starts in.
    fn start_state(&self) -> StateId;
}

fn finite(v: Option<f64>) -> Option<f64> {
    v.filter(|x| *x < NEVER)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The door of the module docs, by hand: press-pull is 2 edges when the press works,
    /// but the press may leave the robot at rest, so only lift-rest-press-pull (4) is sure.
    fn door() -> OutcomeModel {
        let mut m = OutcomeModel::new(6, &[StateId(2)]);
        m.add(StateId(0), ActionId(0), StateId(1)); // press
        m.add(StateId(1), ActionId(1), StateId(2)); // pull
        m.add(StateId(0), ActionId(2), StateId(3)); // lift
        m.add(StateId(3), ActionId(3), StateId(4)); // back to rest, hook turned
        m.add(StateId(4), ActionId(4), StateId(1)); // press (unlocked now)
        m
    }

    fn table(entries: &[(u32, &[(u32, f64)])]) -> QTable {
        let mut t = QTable::new(0.0);
        for &(s, acts) in entries {
            let row: Vec<(ActionId, f64)> = acts.iter().map(|&(a, q)| (ActionId(a), q)).collect();
            t.set_row(StateId(s), &row);
        }
        t
    }

    #[test]
    fn deterministic_outcomes_give_the_shortest_walk() {
        let m = door();
        assert_eq!(m.optimal_cost(StateId(0)), Some(2.0));
        assert_eq!(m.optimal_cost(StateId(3)), Some(3.0));
        assert_eq!(m.optimal_cost(StateId(5)), None);
    }

    #[test]
    fn a_press_that_may_stay_at_rest_makes_lifting_first_optimal() {
        let mut m = door();
        // Locked: the press leaves the robot at rest (state 5), from where pressing again
        // fails again and only lifting goes on. Seen 3 times against the recorded success.
        m.add_count(StateId(0), ActionId(0), StateId(5), 3);
        m.add(StateId(5), ActionId(0), StateId(5));
        m.add(StateId(5), ActionId(2), StateId(3));
        // By hand: press first costs 1 + (1/4) 1 + (3/4) 4 = 4.25; lift first 4.
        assert_eq!(m.optimal_cost(StateId(0)), Some(4.0));
        let lift = table(&[
            (0, &[(0, 0.5), (2, 1.0)]),
            (1, &[(1, 1.0)]),
            (3, &[(3, 1.0)]),
            (4, &[(4, 1.0)]),
        ]);
        assert_eq!(m.policy_cost(&lift, StateId(0), true), Some(4.0));
        assert!(m.greedy_is_optimal(&lift, StateId(0), true));
        // Press first, then lift where the press failed: 4.25 edges on average.
        let mut press = lift.clone();
        press.set_row(StateId(0), &[(ActionId(0), 1.0), (ActionId(2), 0.5)]);
        press.set_row(StateId(5), &[(ActionId(0), 0.0), (ActionId(2), 1.0)]);
        let c = m.policy_cost(&press, StateId(0), true).unwrap();
        assert!((c - 4.25).abs() < 1e-6, "{c}");
        assert!(!m.greedy_is_optimal(&press, StateId(0), true));
        // Pressing again where it failed cycles for ever.
        press.set_row(StateId(5), &[(ActionId(0), 1.0), (ActionId(2), 0.0)]);
        assert_eq!(m.policy_cost(&press, StateId(0), true), None);
        // A tie at the start is no policy.
        let mut tied = lift.clone();
        tied.set_row(StateId(0), &[(ActionId(0), 1.0), (ActionId(2), 1.0)]);
        assert_eq!(m.policy_cost(&tied, StateId(0), true), None);
    }

    #[test]
    fn a_lost_outcome_rules_an_action_out() {
        let mut m = door();
        m.add(StateId(1), ActionId(1), StateId(5)); // the pull once ended nowhere
        assert_eq!(m.optimal_cost(StateId(0)), None);
        m.add(StateId(5), ActionId(7), StateId(2));
        // From 1: pull → 2 or 5 (then 1 more): 1 + 1/2 = 1.5; from 0: 2.5.
        assert_eq!(m.optimal_cost(StateId(0)), Some(2.5));
    }

    #[test]
    fn sure_asks_only_that_every_outcome_leads_on_to_the_goal() {
        let mut m = door();
        m.add_count(StateId(0), ActionId(0), StateId(5), 3);
        m.add(StateId(5), ActionId(0), StateId(5));
        m.add(StateId(5), ActionId(2), StateId(3));
        let lift = table(&[
            (0, &[(0, 0.5), (2, 1.0)]),
            (1, &[(1, 1.0)]),
            (3, &[(3, 1.0)]),
            (4, &[(4, 1.0)]),
        ]);
        let sure = PolicyCriterion::Sure;
        assert!(m.greedy_meets(&lift, StateId(0), true, sure));
        // Press first, lift where it failed: 4.25 edges, not optimal (4), but sure.
        let mut press = lift.clone();
        press.set_row(StateId(0), &[(ActionId(0), 1.0), (ActionId(2), 0.5)]);
        press.set_row(StateId(5), &[(ActionId(0), 0.0), (ActionId(2), 1.0)]);
        assert!(!m.greedy_meets(&press, StateId(0), true, PolicyCriterion::Optimal));
        assert!(m.greedy_meets(&press, StateId(0), true, sure));
        // Pressing again where it failed is neither.
        press.set_row(StateId(5), &[(ActionId(0), 1.0), (ActionId(2), 0.0)]);
        assert!(!m.greedy_meets(&press, StateId(0), true, sure));
    }
}
