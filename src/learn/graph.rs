//! A plain directed graph given as a list of edges, and the [`Environment`] over it.
//!
//! This is the "recorded transitions" way of running an episode (no robot motion): each
//! node is a state, each outgoing edge an action, and executing an edge moves to its head at
//! the edge's recorded cost. It is also the adjacency the shortest-path baselines
//! ([`bfs_path`](super::bfs_path), [`dijkstra_path`](super::dijkstra_path)) work on.

use rand::RngCore;
use serde::{Deserialize, Serialize};

use super::env::{ActionId, Environment, StateId, StepCost, Transition};
use super::robust::{KnownOutcomes, OutcomeModel};

/// A node of an [`EdgeList`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct NodeId(pub u32);

/// An edge of an [`EdgeList`]: its index in the list.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct EdgeId(pub u32);

/// A directed edge with its recorded cost.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Edge {
    /// Tail node.
    pub from: NodeId,
    /// Head node.
    pub to: NodeId,
    /// Path length of the edge's motion, in m (≥ 0).
    pub length_m: f64,
    /// Robot time of the edge's motion, in s (≥ 0).
    pub robot_time_s: f64,
}

impl Edge {
    /// An edge of length 1 m taking 1 s.
    pub fn unit(from: NodeId, to: NodeId) -> Edge {
        Edge {
            from,
            to,
            length_m: 1.0,
            robot_time_s: 1.0,
        }
    }
}

/// What is wrong with a graph or a request on it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GraphError {
    /// An edge or a request names a node that does not exist.
    #[error("node {node} does not exist; the graph has nodes 0..{num_nodes}")]
    UnknownNode {
        /// The node index given.
        node: u32,
        /// Number of nodes.
        num_nodes: u32,
    },
    /// An edge's length or time is negative or not finite.
    #[error("edge {edge} has length {length_m} m and time {robot_time_s} s; both must be finite and ≥ 0")]
    InvalidCost {
        /// The edge index.
        edge: u32,
        /// Its length in m.
        length_m: f64,
        /// Its time in s.
        robot_time_s: f64,
    },
    /// More than 2³² − 1 edges.
    #[error("too many edges: {0}")]
    TooManyEdges(usize),
    /// An action is not an outgoing edge of the state it was taken in.
    #[error("action {action} is not an outgoing edge of node {node}")]
    NotOutgoing {
        /// The action (edge index).
        action: u32,
        /// The node (state).
        node: u32,
    },
}

/// A directed graph as a validated edge list with per-node outgoing lists.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EdgeList {
    num_nodes: u32,
    edges: Vec<Edge>,
    outgoing: Vec<Vec<EdgeId>>,
}

impl EdgeList {
    /// A graph on nodes `0..num_nodes` with the given edges (parallel edges and self-loops
    /// allowed). Outgoing lists keep the order of `edges`.
    pub fn new(num_nodes: u32, edges: Vec<Edge>) -> Result<EdgeList, GraphError> {
        u32::try_from(edges.len()).map_err(|_| GraphError::TooManyEdges(edges.len()))?;
        let mut outgoing = vec![Vec::new(); num_nodes as usize];
        for (i, e) in edges.iter().enumerate() {
            for n in [e.from, e.to] {
                if n.0 >= num_nodes {
                    return Err(GraphError::UnknownNode {
                        node: n.0,
                        num_nodes,
                    });
                }
            }
            let ok = |x: f64| x.is_finite() && x >= 0.0;
            if !ok(e.length_m) || !ok(e.robot_time_s) {
                return Err(GraphError::InvalidCost {
                    edge: i as u32,
                    length_m: e.length_m,
                    robot_time_s: e.robot_time_s,
                });
            }
            outgoing[e.from.0 as usize].push(EdgeId(i as u32));
        }
        Ok(EdgeList {
            num_nodes,
            edges,
            outgoing,
        })
    }

    /// Number of nodes.
    pub fn num_nodes(&self) -> u32 {
        self.num_nodes
    }

    /// All edges, indexed by [`EdgeId`].
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// One edge.
    pub fn edge(&self, id: EdgeId) -> Option<&Edge> {
        self.edges.get(id.0 as usize)
    }

    /// The outgoing edges of `node` (empty for an unknown node).
    pub fn outgoing(&self, node: NodeId) -> &[EdgeId] {
        self.outgoing
            .get(node.0 as usize)
            .map_or(&[], |v| v.as_slice())
    }

    /// `Ok` if `node` exists.
    pub fn check_node(&self, node: NodeId) -> Result<(), GraphError> {
        if node.0 < self.num_nodes {
            Ok(())
        } else {
            Err(GraphError::UnknownNode {
                node: node.0,
                num_nodes: self.num_nodes,
            })
        }
    }
}

/// The deterministic [`Environment`] over an [`EdgeList`]: state `StateId(n)` is node `n`,
/// action `ActionId(e)` is edge `e`; each step costs one edge and the edge's length and time;
/// the task is complete on arrival at the goal node.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraphEnv {
    graph: EdgeList,
    start: NodeId,
    goal: NodeId,
    /// Further goal nodes: the task is complete at any of them (several κ-history states of
    /// one target place).
    #[serde(default)]
    more_goals: Vec<NodeId>,
}

impl GraphEnv {
    /// An environment that starts every episode at `start` and ends it at `goal`.
    pub fn new(graph: EdgeList, start: NodeId, goal: NodeId) -> Result<GraphEnv, GraphError> {
        graph.check_node(start)?;
        graph.check_node(goal)?;
        Ok(GraphEnv {
            graph,
            start,
            goal,
            more_goals: Vec::new(),
        })
    }

    /// An environment whose task is complete at any of `goals` (at least one).
    pub fn with_goals(
        graph: EdgeList,
        start: NodeId,
        goals: &[NodeId],
    ) -> Result<GraphEnv, GraphError> {
        let (&first, rest) = goals.split_first().ok_or(GraphError::UnknownNode {
            node: u32::MAX,
            num_nodes: graph.num_nodes(),
        })?;
        for &g in rest {
            graph.check_node(g)?;
        }
        let mut env = GraphEnv::new(graph, start, first)?;
        env.more_goals = rest.to_vec();
        Ok(env)
    }

    /// `true` if `node` is a goal.
    pub fn is_goal(&self, node: NodeId) -> bool {
        node == self.goal || self.more_goals.contains(&node)
    }

    /// The graph.
    pub fn graph(&self) -> &EdgeList {
        &self.graph
    }

    /// The start node.
    pub fn start(&self) -> NodeId {
        self.start
    }

    /// The (first) goal node.
    pub fn goal(&self) -> NodeId {
        self.goal
    }
}

impl KnownOutcomes for GraphEnv {
    /// Every edge with its head, counted once; goals are the goal nodes.
    fn outcome_model(&self) -> OutcomeModel {
        let mut goals = vec![StateId(self.goal.0)];
        goals.extend(self.more_goals.iter().map(|g| StateId(g.0)));
        let mut m = OutcomeModel::new(self.graph.num_nodes, &goals);
        for (i, e) in self.graph.edges.iter().enumerate() {
            m.add(StateId(e.from.0), ActionId(i as u32), StateId(e.to.0));
        }
        m
    }

    fn start_state(&self) -> StateId {
        StateId(self.start.0)
    }
}

impl Environment for GraphEnv {
    type Error = GraphError;

    fn reset(&mut self, _rng: &mut dyn RngCore) -> Result<StateId, GraphError> {
        Ok(StateId(self.start.0))
    }

    fn actions(&self, state: StateId, out: &mut Vec<ActionId>) -> Result<(), GraphError> {
        let node = NodeId(state.0);
        self.graph.check_node(node)?;
        out.extend(self.graph.outgoing(node).iter().map(|e| ActionId(e.0)));
        Ok(())
    }

    fn step(
        &mut self,
        state: StateId,
        action: ActionId,
        _rng: &mut dyn RngCore,
    ) -> Result<Transition, GraphError> {
        let not_outgoing = GraphError::NotOutgoing {
            action: action.0,
            node: state.0,
        };
        let edge = self
            .graph
            .edge(EdgeId(action.0))
            .ok_or(not_outgoing.clone())?;
        if edge.from.0 != state.0 {
            return Err(not_outgoing);
        }
        Ok(Transition {
            next: StateId(edge.to.0),
            cost: StepCost::edge(edge.length_m, edge.robot_time_s),
            goal_reached: self.is_goal(edge.to),
        })
    }

    fn num_states_hint(&self) -> usize {
        self.graph.num_nodes as usize
    }
}
