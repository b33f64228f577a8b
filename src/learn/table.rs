//! The tabular action-value function Q(s, a), grown as states are discovered.
//!
//! Layout: one row per known state, indexed by [`StateId`]; a row is a contiguous slice of
//! a flat action list and a flat value list, so a state's actions and values sit next to
//! each other in memory and a state-action pair is one `usize` (its slot) that stays valid
//! while the table grows (rows are only ever appended).

use serde::{Deserialize, Serialize};

use super::env::{ActionId, Environment, StateId};
use super::error::LearnError;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Row {
    start: u32,
    len: u32,
}

/// Q(s, a) for every state seen so far and each of its actions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QTable {
    rows: Vec<Option<Row>>,
    actions: Vec<ActionId>,
    values: Vec<f64>,
    initial_q: f64,
    known: u32,
}

impl QTable {
    /// An empty table whose new entries start at `initial_q` (0 in the paper).
    pub fn new(initial_q: f64) -> QTable {
        QTable {
            rows: Vec::new(),
            actions: Vec::new(),
            values: Vec::new(),
            initial_q,
            known: 0,
        }
    }

    /// `true` once `state` has been seen (its actions are in the table).
    pub fn is_known(&self, state: StateId) -> bool {
        self.row(state).is_some()
    }

    /// Number of states seen so far.
    pub fn num_known_states(&self) -> usize {
        self.known as usize
    }

    /// Number of state-action pairs in the table.
    pub fn num_entries(&self) -> usize {
        self.values.len()
    }

    /// The states seen so far, in increasing id order.
    pub fn known_states(&self) -> impl Iterator<Item = StateId> + '_ {
        self.rows
            .iter()
            .enumerate()
            .filter(|(_, r)| r.is_some())
            .map(|(i, _)| StateId(i as u32))
    }

    /// The actions of `state` in the environment's order (empty if unknown).
    pub fn actions(&self, state: StateId) -> &[ActionId] {
        match self.row(state) {
            Some(r) => &self.actions[r.start as usize..(r.start + r.len) as usize],
            None => &[],
        }
    }

    /// Q(state, ·) in the order of [`QTable::actions`] (empty if unknown).
    pub fn values(&self, state: StateId) -> &[f64] {
        match self.row(state) {
            Some(r) => &self.values[r.start as usize..(r.start + r.len) as usize],
            None => &[],
        }
    }

    /// Q(state, action), or `None` if the pair is not in the table.
    pub fn q(&self, state: StateId, action: ActionId) -> Option<f64> {
        let i = self.actions(state).iter().position(|&a| a == action)?;
        Some(self.values(state)[i])
    }

    /// max_a Q(state, a); 0 for an unknown state or one without actions (nothing more can
    /// be earned from there).
    pub fn max_q(&self, state: StateId) -> f64 {
        self.values(state)
            .iter()
            .copied()
            .reduce(f64::max)
            .unwrap_or(0.0)
    }

    /// The greedy action argmax_a Q(state, a), the first in the environment's order among
    /// ties; `None` for an unknown state or one without actions.
    pub fn greedy(&self, state: StateId) -> Option<ActionId> {
        let v = self.values(state);
        let best = first_argmax(v)?;
        Some(self.actions(state)[best])
    }

    /// `true` if more than one action of `state` attains max_a Q(state, a).
    pub fn greedy_is_tied(&self, state: StateId) -> bool {
        let v = self.values(state);
        let m = self.max_q(state);
        v.iter().filter(|&&x| x == m).count() > 1
    }

    fn row(&self, state: StateId) -> Option<Row> {
        self.rows.get(state.index()).copied().flatten()
    }

    /// Slot range of a known state.
    pub(crate) fn slots(&self, state: StateId) -> std::ops::Range<usize> {
        match self.row(state) {
            Some(r) => r.start as usize..(r.start + r.len) as usize,
            None => 0..0,
        }
    }

    pub(crate) fn reserve_states(&mut self, n: usize) {
        self.rows.reserve(n.saturating_sub(self.rows.len()));
    }

    pub(crate) fn value_at(&self, slot: usize) -> f64 {
        self.values[slot]
    }

    pub(crate) fn action_at(&self, slot: usize) -> ActionId {
        self.actions[slot]
    }

    pub(crate) fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    /// Make sure `state` has a row, asking `env` for its actions the first time.
    pub(crate) fn ensure<E: Environment>(
        &mut self,
        state: StateId,
        env: &E,
        buf: &mut Vec<ActionId>,
        max_states: u32,
    ) -> Result<(), LearnError<E::Error>> {
        if self.is_known(state) {
            return Ok(());
        }
        if state.0 >= max_states {
            return Err(LearnError::TooManyStates {
                state,
                limit: max_states,
            });
        }
        buf.clear();
        env.actions(state, buf).map_err(LearnError::Environment)?;
        let start = u32::try_from(self.actions.len()).map_err(|_| LearnError::TooManyEntries)?;
        let len = u32::try_from(buf.len()).map_err(|_| LearnError::TooManyEntries)?;
        start.checked_add(len).ok_or(LearnError::TooManyEntries)?;
        if self.rows.len() <= state.index() {
            self.rows.resize(state.index() + 1, None);
        }
        self.rows[state.index()] = Some(Row { start, len });
        self.actions.extend_from_slice(buf);
        self.values
            .extend(std::iter::repeat_n(self.initial_q, buf.len()));
        self.known += 1;
        Ok(())
    }
}

#[cfg(test)]
impl QTable {
    /// A row for `state` with these actions and values (unit tests of other modules).
    pub(crate) fn set_row(&mut self, state: StateId, row: &[(ActionId, f64)]) {
        let start = self.actions.len() as u32;
        if self.rows.len() <= state.index() {
            self.rows.resize(state.index() + 1, None);
        }
        if self.rows[state.index()].is_none() {
            self.known += 1;
        }
        self.rows[state.index()] = Some(Row {
            start,
            len: row.len() as u32,
        });
        self.actions.extend(row.iter().map(|r| r.0));
        self.values.extend(row.iter().map(|r| r.1));
    }
}

/// Index of the first maximum of `v`, `None` if empty.
pub(crate) fn first_argmax(v: &[f64]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, &x) in v.iter().enumerate() {
        match best {
            Some(b) if x <= v[b] => {}
            _ => best = Some(i),
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_argmax_prefers_the_first_of_ties() {
        assert_eq!(first_argmax(&[]), None);
        assert_eq!(first_argmax(&[1.0, 3.0, 3.0, 2.0]), Some(1));
        assert_eq!(first_argmax(&[0.0, 0.0]), Some(0));
    }
}
