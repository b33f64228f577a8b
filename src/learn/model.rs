//! Model-based learning over counted outcomes: certainty-equivalence value iteration,
//! Dyna-style, as an alternative to the temporal-difference update of Eq. 13.
//!
//! The learner counts, for every state-action pair it has executed, the states it led to
//! and whether the task was complete there. After every episode it solves the Bellman
//! optimality equation on the empirical outcome probabilities p̂(s' | s, a) = n(s, a, s') /
//! n(s, a):
//!
//! ```text
//! Q(s, a) = Σ_{s'} p̂(s' | s, a) · ( R                        if the task is complete in s'
//!                                  γ · max_b Q(s', b)        otherwise )
//! ```
//!
//! (Sutton & Barto 2018, Eq. 3.20, the optimality equation for q*, on the estimated model;
//! solved by value iteration, their Sec. 4.4, until no value moves by more than 1e-9). This
//! is the "planning" step of Dyna-Q (Sutton 1990; Sutton & Barto 2018, Sec. 8.2) carried to
//! its fixed point instead of n random backups. Pairs never executed keep the table's
//! initial value.
//!
//! Why it suits this level: the reward of Simonič 2024, 20/k after k steps, depends on the
//! whole episode; with α = 0.9 every long exploratory episode overwrites the values near the
//! goal, and the door's random lock makes the last outcome of a press decide its value. The
//! model averages over every outcome seen with its frequency, so one unlucky episode moves a
//! value by 1/n instead of by α. The goal is valued at R whatever k is
//! ([`Reward::goal_reward`](super::Reward::goal_reward)): 20/k is no function of (s, a, s'),
//! so a model cannot hold it; γ prefers short walks.
//!
//! Equal positive values are broken towards the action listed first by the environment, by a
//! 1e-9 · (position in the row) offset written into the table, so that the greedy policy is
//! one policy (an oracle stops a greedy walk at a tie). A pair worth nothing (it has never
//! led towards the goal) gets no offset: it ties with the pairs never tried, and ε-greedy
//! choice breaks that tie at random, so exploration goes on.
//!
//! ```
//! use contex::learn::{Edge, EdgeList, GraphEnv, NodeId, Planning, QLambda, QLambdaConfig, Reward};
//! use rand::SeedableRng;
//! let e = |a, b| Edge::unit(NodeId(a), NodeId(b));
//! // 0 → 1 → 2 (goal), and a detour 0 → 3 → 1.
//! let graph = EdgeList::new(4, vec![e(0, 1), e(1, 2), e(0, 3), e(3, 1)]).unwrap();
//! let mut env = GraphEnv::new(graph, NodeId(0), NodeId(2)).unwrap();
//! let config = QLambdaConfig {
//!     planning: Planning::ValueIteration,
//!     reward: Reward::Constant { goal_reward: 20.0 },
//!     ..QLambdaConfig::default()
//! };
//! let mut learner = QLambda::new(config).unwrap();
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
//! for _ in 0..5 {
//!     learner.run_episode(&mut env, &mut rng).unwrap();
//! }
//! let walk = contex::learn::greedy_walk(&mut env, learner.table(), &Default::default(), &mut rng).unwrap();
//! assert_eq!(walk.cost.edges, 2);
//! ```
//!
//! # References
//! - R. S. Sutton (1990). Integrated architectures for learning, planning, and reacting
//!   based on approximating dynamic programming. ICML.
//! - R. S. Sutton, A. G. Barto (2018). Reinforcement Learning: An Introduction, 2nd ed.,
//!   MIT Press, Eq. 3.20, Secs. 4.4 and 8.2.
//! - M. Simonič, A. Ude, B. Nemec (2024). Hierarchical learning of robotic contact policies.
//!   Robotics and Computer-Integrated Manufacturing 86, 102657.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::env::StateId;
use super::table::QTable;

/// How the learner turns experience into values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Planning {
    /// None: the temporal-difference update of Eq. 13 (with traces if λ > 0) after every
    /// step, as in Simonič 2024. The default.
    #[default]
    None,
    /// Count the outcomes of every executed pair and, after every episode, set the table to
    /// the solution of the optimality equation on them (see the module docs). α, λ and the
    /// traces are not used; ε-greedy choice is.
    ValueIteration,
}

/// Value iteration stops when no value moves by more than this.
const TOLERANCE: f64 = 1e-9;
/// Most sweeps (γ = 0.92 converges to 1e-9 in about 300).
const MAX_SWEEPS: usize = 100_000;
/// Tie-breaking offset per position in a state's row.
const TIE_STEP: f64 = 1e-9;

/// The counted outcomes of one pair: (next state, task complete, times seen).
type Outcomes = Vec<(StateId, bool, f64)>;

/// The outcomes counted so far: (slot, next state, task complete) → times seen, and the
/// state of every slot counted.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct ExperienceModel {
    outcomes: BTreeMap<(usize, StateId, bool), u32>,
    state_of: BTreeMap<usize, StateId>,
}

impl ExperienceModel {
    /// The pair of `state` in table slot `slot` led to `next` once more (`goal`: the task
    /// was complete there).
    pub(crate) fn add(&mut self, state: StateId, slot: usize, next: StateId, goal: bool) {
        *self.outcomes.entry((slot, next, goal)).or_insert(0) += 1;
        self.state_of.insert(slot, state);
    }

    /// Set every counted pair of `table` to its value under the model (Sutton & Barto 2018,
    /// Eq. 3.20, iterated to its fixed point), with goal reward `goal_reward` and discount
    /// `discount`, less the tie offset of the module docs. Pairs never executed keep their
    /// value.
    pub(crate) fn plan(&self, table_mut: &mut QTable, goal_reward: f64, discount: f64) {
        // Per slot: its outcomes as (next, goal, count), and the count total.
        let mut pairs: Vec<(usize, Outcomes, f64)> = Vec::new();
        for (&(slot, next, goal), &c) in &self.outcomes {
            let c = f64::from(c);
            match pairs.last_mut() {
                Some((s, list, n)) if *s == slot => {
                    list.push((next, goal, c));
                    *n += c;
                }
                _ => pairs.push((slot, vec![(next, goal, c)], c)),
            }
        }
        if pairs.is_empty() {
            return;
        }
        // The values without offsets: the planned pairs' offsets must not feed back.
        let mut v: Vec<f64> = table_mut.values_mut().to_vec();
        let table = &*table_mut;
        let offset = |slot: usize| {
            let start = self
                .state_of
                .get(&slot)
                .map_or(slot, |&s| table.slots(s).start);
            TIE_STEP * (slot - start) as f64
        };
        for (slot, _, _) in &pairs {
            if v[*slot] > 0.0 {
                v[*slot] += offset(*slot);
            }
        }
        let max_q = |v: &[f64], s: StateId| {
            v[table.slots(s)]
                .iter()
                .copied()
                .reduce(f64::max)
                .unwrap_or(0.0)
        };
        for _ in 0..MAX_SWEEPS {
            let mut change: f64 = 0.0;
            for (slot, outcomes, n) in &pairs {
                let mut q = 0.0;
                for &(next, goal, c) in outcomes {
                    let value = if goal {
                        goal_reward
                    } else {
                        discount * max_q(&v, next) // Eq. (3.20) of Sutton & Barto 2018
                    };
                    q += c / n * value;
                }
                change = change.max((q - v[*slot]).abs());
                v[*slot] = q;
            }
            if change <= TOLERANCE {
                break;
            }
        }
        let offsets: Vec<(usize, f64)> = pairs.iter().map(|(s, _, _)| (*s, offset(*s))).collect();
        let values = table_mut.values_mut();
        for (slot, off) in offsets {
            // A pair that never led towards the goal keeps its value untouched: equal to the
            // pairs never tried, so that ε-greedy choice breaks that tie at random and keeps
            // exploring instead of always taking the first action listed.
            values[slot] = if v[slot] > 0.0 {
                v[slot] - off
            } else {
                v[slot]
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::env::ActionId;

    fn table(rows: &[(u32, &[u32])]) -> QTable {
        let mut t = QTable::new(0.0);
        for &(s, acts) in rows {
            let row: Vec<(ActionId, f64)> = acts.iter().map(|&a| (ActionId(a), 0.0)).collect();
            t.set_row(StateId(s), &row);
        }
        t
    }

    /// By hand, R = 20, γ = 0.92. State 0 has actions a (slot 0) and b (slot 1), state 1 has
    /// c (slot 2). c completes the task: Q(1, c) = 20. a completed it once and led to 1
    /// once: Q(0, a) = ½ · 20 + ½ · 0.92 · 20 = 19.2. b led to 1 three times: 0.92 · 20 =
    /// 18.4. Then the tie offsets: slot 1 is second in its row, −1e-9.
    #[test]
    fn values_are_the_expected_backup_over_the_counted_outcomes() {
        let mut t = table(&[(0, &[0, 1]), (1, &[2])]);
        let mut m = ExperienceModel::default();
        m.add(StateId(1), 2, StateId(9), true);
        m.add(StateId(0), 0, StateId(9), true);
        m.add(StateId(0), 0, StateId(1), false);
        for _ in 0..3 {
            m.add(StateId(0), 1, StateId(1), false);
        }
        m.plan(&mut t, 20.0, 0.92);
        let q = |s, a| t.q(StateId(s), ActionId(a)).unwrap();
        assert!((q(1, 2) - 20.0).abs() < 1e-12);
        assert!((q(0, 0) - 19.2).abs() < 1e-8);
        assert!((q(0, 1) - (18.4 - 1e-9)).abs() < 1e-8);
        // Planning again changes nothing: the offsets do not accumulate.
        let before = t.clone();
        m.plan(&mut t, 20.0, 0.92);
        assert!(
            (t.q(StateId(0), ActionId(1)).unwrap() - before.q(StateId(0), ActionId(1)).unwrap())
                .abs()
                < 1e-15
        );
    }

    /// Two equally good actions get distinct values, the first listed one greater.
    #[test]
    fn equal_values_are_broken_towards_the_first_action() {
        let mut t = table(&[(0, &[0, 1])]);
        let mut m = ExperienceModel::default();
        m.add(StateId(0), 0, StateId(5), true);
        m.add(StateId(0), 1, StateId(5), true);
        m.plan(&mut t, 20.0, 0.92);
        assert!(!t.greedy_is_tied(StateId(0)));
        assert_eq!(t.greedy(StateId(0)), Some(ActionId(0)));
    }

    /// A loop is worth γ times the best value it returns to, and a pair never executed
    /// keeps its value.
    #[test]
    fn loops_are_worth_nothing_and_unseen_pairs_are_left_alone() {
        let mut t = table(&[(0, &[0, 1])]);
        t.values_mut()[1] = 3.0;
        let mut m = ExperienceModel::default();
        m.add(StateId(0), 0, StateId(0), false); // a leads back to 0
        m.plan(&mut t, 20.0, 0.92);
        // Q(0, a) = 0.92 · max(Q(0, a), Q(0, b)) = 0.92 · 3, b untouched.
        let qa = t.q(StateId(0), ActionId(0)).unwrap();
        assert!((qa - 0.92 * 3.0).abs() < 1e-8, "{qa}");
        assert_eq!(t.q(StateId(0), ActionId(1)), Some(3.0));
        // Without b's value the loop is worth nothing: value iteration stops once no value
        // moves by more than TOLERANCE, within TOLERANCE · γ / (1 − γ) of the fixed point.
        t.values_mut()[1] = 0.0;
        m.plan(&mut t, 20.0, 0.92);
        let qa = t.q(StateId(0), ActionId(0)).unwrap();
        assert!(qa.abs() <= TOLERANCE * 0.92 / (1.0 - 0.92), "{qa}");
    }
}
