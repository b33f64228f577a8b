//! The learner's environment in the world: every chosen edge is executed through the
//! controller ([`execute_edge`]) and the state reached is recognised from the measured pose
//! and the κ history (Simonič 2024, Sec. 3.4). See [`WorldEnv`].
//!
//! Also here: [`place_graph`], the κ = 0 projection of a κ-history graph — the naive graph a
//! shortest-path planner sees, which knows places and passages but not the hidden state.

use std::collections::BTreeMap;

use rand::RngCore;
use serde::{Deserialize, Serialize};

use crate::learn::{
    self, ActionId, Environment, KnownOutcomes, Oracle, OutcomeModel, PolicyCriterion, QTable,
    StateId, StepCost, Transition,
};
use crate::world::{Plant, PlantError};

use super::error::GraphError;
use super::execute::{execute_edge, EdgeRun, ExecuteConfig, ExecuteError, TransitionOutcome};
use super::ids::NodeId;
use super::node::{pose_distance_m, NodeState, SearchTable};
use super::task_graph::{GraphConfig, LearnView, TaskGraph};

/// Counts of executed transitions by outcome.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransitionCounts {
    /// Edges executed.
    pub executed: u64,
    /// Arrived at the edge's head.
    pub expected: u64,
    /// Arrived at another node (a closed gate, a slip into another branch).
    pub unexpected: u64,
    /// Arrived at no node of the graph; the episode ends there.
    pub missed: u64,
    /// Of `unexpected`: recognised as the node the edge started from (κ ≥ 1; the learner
    /// goes on from the state blocked there, see [`WorldEnv::blocked_state`]).
    #[serde(default)]
    pub blocked: u64,
}

impl TransitionCounts {
    fn count(&mut self, outcome: TransitionOutcome) {
        self.executed += 1;
        match outcome {
            TransitionOutcome::Expected => self.expected += 1,
            TransitionOutcome::Unexpected => self.unexpected += 1,
            TransitionOutcome::Missed => self.missed += 1,
        }
    }
}

/// Errors of a [`WorldEnv`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WorldEnvError {
    /// An edge could not be executed.
    #[error(transparent)]
    Execute(#[from] ExecuteError),
    /// The plant could not be reset.
    #[error("resetting the plant: {0}")]
    Reset(PlantError),
    /// After a reset the robot is not at the graph's start node.
    #[error("after a reset the robot is {distance_m:.4} m from the graph's start node")]
    NotAtStart {
        /// Distance from the start node's pose, in m.
        distance_m: f64,
    },
    /// An action is not an outgoing edge of the state it was taken in.
    #[error("action {action} is not an outgoing edge of state {state}")]
    NotOutgoing {
        /// The action.
        action: u32,
        /// The state.
        state: u32,
    },
    /// A state this environment never handed out.
    #[error("state {0} does not exist")]
    UnknownState(u32),
    /// The model of the graph (used to judge the greedy policy) failed.
    #[error("the graph model: {0}")]
    Model(#[from] learn::GraphError),
}

/// The [`Environment`] in the world: states are the graph's nodes (κ-history states, in the
/// dense order of [`TaskGraph::to_learn`]) plus one *lost* state (id = number of nodes, no
/// actions) for a robot that arrived at no node and, for κ ≥ 1, a state *blocked at* each
/// node (see [`WorldEnv::blocked_state`]); actions are outgoing edges (learn edge ids). A step executes the edge's CDMP through the impedance controller on the plant and
/// recognises the node reached; the task is complete at a target node or when the plant's
/// goal signal is on. Cost: one edge, the measured path length and the robot time.
///
/// `reset` resets the plant, which draws the world's per-episode hidden state (a door
/// locked or not) from the plant's own seeded generator, so a run is reproducible from the
/// seed the plant was built with.
pub struct WorldEnv<P> {
    graph: TaskGraph,
    view: LearnView,
    plant: P,
    config: ExecuteConfig,
    counts: TransitionCounts,
    last: Option<EdgeRun>,
    observed: BTreeMap<(StateId, ActionId, StateId), u32>,
}

impl<P: Plant> WorldEnv<P> {
    /// An environment over `graph` on `plant`.
    pub fn new(graph: TaskGraph, plant: P, config: ExecuteConfig) -> WorldEnv<P> {
        let view = graph.to_learn();
        WorldEnv {
            graph,
            view,
            plant,
            config,
            counts: TransitionCounts::default(),
            last: None,
            observed: BTreeMap::new(),
        }
    }

    /// The graph.
    pub fn graph(&self) -> &TaskGraph {
        &self.graph
    }

    /// The learner's view of the graph (dense ids).
    pub fn view(&self) -> &LearnView {
        &self.view
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The plant, consuming the environment.
    pub fn into_plant(self) -> P {
        self.plant
    }

    /// Transitions executed so far, by outcome.
    pub fn counts(&self) -> TransitionCounts {
        self.counts
    }

    /// The last executed edge.
    pub fn last_run(&self) -> Option<&EdgeRun> {
        self.last.as_ref()
    }

    /// Every (state, action, state reached) executed so far, in order, with how often.
    pub fn observed(&self) -> impl Iterator<Item = (StateId, ActionId, StateId, u32)> + '_ {
        self.observed.iter().map(|(&(s, a, n), &c)| (s, a, n, c))
    }

    /// The id of the lost state.
    pub fn lost_state(&self) -> StateId {
        StateId(self.view.nodes.len() as u32)
    }

    /// The id of the state *blocked at* `node` (κ ≥ 1): the robot took an edge from
    /// `node`, did not leave, and was recognised as `node` again (a press against a locked
    /// door), id = number of nodes + 1 + node's learn id. Its actions are `node`'s.
    ///
    /// In Eq. 10 the previous node of such a state is the node itself, a κ-history that
    /// discovery records for no node but the start (whose history it pads with its own
    /// pose). Yet it is exactly the bit of history that tells a locked door from an
    /// unlocked one, so it gets a state of its own instead of being taken for `node` (the
    /// same pose with another history: the learner would believe that trying again works)
    /// or for no node (lost, the episode over).
    pub fn blocked_state(&self, node: learn::NodeId) -> StateId {
        StateId(self.view.nodes.len() as u32 + 1 + node.0)
    }

    /// Number of states: nodes, the lost state, and one blocked state per node.
    fn num_states(&self) -> u32 {
        2 * self.view.nodes.len() as u32 + 1
    }

    /// The graph node of a state (`None` for the lost state; the node itself for a state
    /// blocked at a node).
    pub fn node_of(&self, state: StateId) -> Option<NodeId> {
        self.view.graph_node(self.acting_node(state)?)
    }

    fn state_of(&self, node: Option<NodeId>) -> StateId {
        node.and_then(|n| self.view.learn_node(n))
            .map_or(self.lost_state(), |n| StateId(n.0))
    }

    /// The learner's node whose edges `state` takes (`None` for the lost state and ids
    /// beyond the blocked states).
    fn acting_node(&self, state: StateId) -> Option<learn::NodeId> {
        let n = self.view.nodes.len() as u32;
        match state.0 {
            s if s < n => Some(learn::NodeId(s)),
            s if s > n && s < self.num_states() => Some(learn::NodeId(s - n - 1)),
            _ => None,
        }
    }

    fn is_target(&self, node: Option<NodeId>) -> bool {
        node.and_then(|n| self.graph.node(n))
            .is_some_and(|n| n.is_target())
    }
}

impl<P: Plant> KnownOutcomes for WorldEnv<P> {
    /// The outcome model of what this environment can do as far as it is known: every edge
    /// of the graph with its recorded head (counted once), and every outcome executed in the
    /// world, counted ([`OutcomeModel`]); goals are the graph's targets.
    fn outcome_model(&self) -> OutcomeModel {
        let goals: Vec<StateId> = self.view.targets.iter().map(|n| StateId(n.0)).collect();
        let mut m = OutcomeModel::new(self.num_states(), &goals);
        for (i, e) in self.view.edges.edges().iter().enumerate() {
            m.add(StateId(e.from.0), ActionId(i as u32), StateId(e.to.0));
        }
        for (s, a, n, c) in self.observed() {
            m.add_count(s, a, n, c);
        }
        m
    }

    fn start_state(&self) -> StateId {
        StateId(self.view.start.0)
    }
}

impl<P: Plant> Environment for WorldEnv<P> {
    type Error = WorldEnvError;

    fn reset(&mut self, _rng: &mut dyn RngCore) -> Result<StateId, WorldEnvError> {
        let m = self.plant.reset().map_err(WorldEnvError::Reset)?;
        let start = self.graph.start();
        let pose = self.graph.node(start).map(|n| n.state.pose);
        let d = pose.map_or(f64::INFINITY, |p| {
            pose_distance_m(&p, &m.pose, self.graph.config().lever_m)
        });
        if d > self.config.node_tolerance_m {
            return Err(WorldEnvError::NotAtStart { distance_m: d });
        }
        self.view
            .learn_node(start)
            .map(|n| StateId(n.0))
            .ok_or(WorldEnvError::UnknownState(start.0))
    }

    fn actions(&self, state: StateId, out: &mut Vec<ActionId>) -> Result<(), WorldEnvError> {
        if state == self.lost_state() {
            return Ok(());
        }
        let Some(node) = self.acting_node(state) else {
            return Err(WorldEnvError::UnknownState(state.0));
        };
        if self.graph.kappa() == 0 && state.0 >= self.lost_state().0 {
            return Err(WorldEnvError::UnknownState(state.0));
        }
        let edges = self.view.edges.outgoing(node);
        out.extend(edges.iter().map(|e| ActionId(e.0)));
        Ok(())
    }

    fn step(
        &mut self,
        state: StateId,
        action: ActionId,
        _rng: &mut dyn RngCore,
    ) -> Result<Transition, WorldEnvError> {
        let not_outgoing = WorldEnvError::NotOutgoing {
            action: action.0,
            state: state.0,
        };
        let e = self
            .view
            .edges
            .edge(learn::EdgeId(action.0))
            .ok_or(not_outgoing.clone())?;
        if Some(e.from) != self.acting_node(state) {
            return Err(not_outgoing);
        }
        let id = self
            .view
            .graph_edge(learn::EdgeId(action.0))
            .ok_or(not_outgoing)?;
        let run = execute_edge(&mut self.plant, &self.graph, id, &self.config)?;
        self.counts.count(run.outcome());
        self.last = Some(run);
        let mut next = self.state_of(run.reached);
        // Recognised as the very node the edge started from, not where it leads: blocked.
        // (An edge that ends at no node — the recorded path left behind a closed gate — is
        // missed and ends the episode in the lost state.)
        let tail = self.graph.endpoints(id).map(|(a, _)| a);
        if self.graph.kappa() > 0 && run.reached != Some(run.expected) && run.reached == tail {
            next = self.blocked_state(e.from);
            self.counts.blocked += 1;
        }
        *self.observed.entry((state, action, next)).or_insert(0) += 1;
        Ok(Transition {
            next,
            cost: StepCost::edge(run.length_m, run.robot_time_s),
            goal_reached: run.goal_signal || self.is_target(run.reached),
        })
    }

    fn num_states_hint(&self) -> usize {
        self.num_states() as usize
    }
}

/// The oracle of "episodes to converge" in the world: the greedy policy is optimal when it
/// is sure to reach the goal and needs as few edges on average as the best policy, over the
/// outcome frequencies known so far — the graph's recorded transitions and every transition
/// executed in the world up to this episode ([`OutcomeModel`]). It moves no robot. On a
/// world without hidden state, whose transitions all arrive where the graph says, this is
/// the graph's shortest walk; where a gate or a lock drawn per episode sends an edge
/// elsewhere, it is the walk that works in every case (the door: lift the handle first, or
/// press and lift where the press failed, whichever is shorter on average).
///
/// With [`PolicyCriterion::Sure`] it asks less: sure to reach the goal, however long.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WorldOracle {
    /// Stop the judged policy at tied greedy values (an untrained table is no policy).
    /// Default `true`, as [`learn::WalkConfig`].
    pub stop_at_ties: bool,
    /// What the policy must do. Default [`PolicyCriterion::Optimal`].
    pub criterion: PolicyCriterion,
}

impl WorldOracle {
    /// The oracle of `criterion`, with ties stopping the policy.
    pub fn new(criterion: PolicyCriterion) -> WorldOracle {
        WorldOracle {
            stop_at_ties: true,
            criterion,
        }
    }
}

impl<P: Plant> Oracle<WorldEnv<P>> for WorldOracle {
    fn is_optimal(
        &mut self,
        env: &mut WorldEnv<P>,
        table: &QTable,
        rng: &mut dyn RngCore,
    ) -> Result<Option<bool>, WorldEnvError> {
        Ok(self.judge(env, table, rng)?.optimal)
    }

    fn judge(
        &mut self,
        env: &mut WorldEnv<P>,
        table: &QTable,
        _rng: &mut dyn RngCore,
    ) -> Result<learn::Verdict, WorldEnvError> {
        let model = env.outcome_model();
        let start = env.start_state();
        Ok(model.verdict(table, start, self.stop_at_ties, self.criterion))
    }
}

/// The κ = 0 projection of `graph`: one node per place (nodes whose own poses lie within
/// `merge_m` of each other are one place; the first in id order gives the pose), one edge
/// per ordered pair of places (the first edge found between them, in id order), targets and
/// start carried over. For a κ = 0 graph it is the graph itself, renumbered.
///
/// This is what a planner that ignores hidden state sees: on the locked maze it contains the
/// passage into the target (found with the key visited) from the junction before it, and
/// knows nothing of the key.
pub fn place_graph(graph: &TaskGraph, merge_m: f64) -> Result<TaskGraph, GraphError> {
    let lever = graph.config().lever_m;
    let mut places: Vec<(NodeId, NodeId)> = Vec::new(); // (graph node, place node in new graph)
    let config = GraphConfig {
        kappa: 0,
        ..graph.config().clone()
    };
    let start = graph.start();
    let start_node = graph
        .node(start)
        .ok_or(GraphError::UnknownNode { node: start })?;
    let mut out = TaskGraph::new(
        config,
        NodeState::at(start_node.state.pose),
        SearchTable::default(),
    )?;
    out.statistics = graph.statistics;
    let mut reps: Vec<(NodeId, crate::math::Pose)> = vec![(out.start(), start_node.state.pose)];
    for (id, n) in graph.nodes() {
        let found = reps
            .iter()
            .find(|(_, p)| pose_distance_m(p, &n.state.pose, lever) <= merge_m)
            .map(|(pid, _)| *pid);
        let pid = match found {
            Some(pid) => pid,
            None => {
                let pid = out.add_node(NodeState::at(n.state.pose), SearchTable::default())?;
                reps.push((pid, n.state.pose));
                pid
            }
        };
        if n.is_target() {
            out.set_target(pid, true)?;
        }
        places.push((id, pid));
    }
    let place_of = |id: NodeId| places.iter().find(|(g, _)| *g == id).map(|(_, p)| *p);
    let mut seen: Vec<(NodeId, NodeId)> = Vec::new();
    for (_, a, b, e) in graph.edges() {
        let (Some(pa), Some(pb)) = (place_of(a), place_of(b)) else {
            continue;
        };
        if pa == pb || seen.contains(&(pa, pb)) {
            continue;
        }
        seen.push((pa, pb));
        out.add_edge(pa, pb, e.clone())?;
    }
    Ok(out)
}
