//! The task graph: κ-history states joined by movement primitives, on a petgraph
//! `StableDiGraph` so ids stay valid when discovery splits or removes edges.

use petgraph::stable_graph::StableDiGraph;
use petgraph::visit::EdgeRef;
use petgraph::Direction as Dir;
use serde::{Deserialize, Serialize};

use crate::learn;
use crate::math::Pose;
use crate::spec::NodeKind;

use super::edge::TaskEdge;
use super::error::GraphError;
use super::hash::WorldHash;
use super::ids::{EdgeId, NodeId};
use super::node::{NodeState, SearchTable, TaskNode};

/// Which world a graph was found in: its name and the hash of its definition.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct WorldId {
    /// The world's name.
    pub name: String,
    /// FNV-1a 64 of the world's canonical RON text (`world::world_to_ron`).
    pub hash: WorldHash,
}

/// What discovery cost; filled by the discoverer, kept in the graph file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Statistics {
    /// Passes (constraint-following runs) made.
    pub passes: u32,
    /// Robot time spent, in s.
    pub robot_time_s: f64,
    /// Path length travelled by the TCP, in m.
    pub path_length_m: f64,
    /// Nodes found.
    pub nodes: u32,
    /// Edges found.
    pub edges: u32,
    /// Wall-clock time of the discovery run, in ms (not reproducible; 0 when unknown, and
    /// always 0 in a graph file, so that the same seed writes the same bytes).
    pub wall_clock_ms: u64,
}

/// Settings of a task graph that its states and matching depend on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraphConfig {
    /// The world the graph belongs to.
    pub world: WorldId,
    /// κ, the number of previous node poses in a state (Simonič 2024, Eq. 10): 0 for mazes
    /// and gearboxes, 1 for the locked door.
    pub kappa: usize,
    /// Lever in m that turns a rotation angle into a distance in [`pose_distance_m`]
    /// (typical 0.05 m, the worlds' default).
    ///
    /// [`pose_distance_m`]: super::pose_distance_m
    pub lever_m: f64,
}

/// Largest κ a graph may have: histories beyond this are not a sensible task state.
pub const MAX_KAPPA: usize = 16;

/// The task graph of Simonič 2024, Sec. 3: nodes are κ-history states, edges the movement
/// primitives between them. Node and edge ids are stable.
///
/// Kinds (Fig. 1) are kept up to date on every change: the start node is `Start`, a node
/// marked as target is `Target`, any other node is `NodeKind::from_ways_on(k − 1)`, where k
/// is the number of distinct neighbouring nodes (by an edge either way, self-loops not
/// counted). Counting neighbours rather than edges makes the two directions of a tube, and
/// passes with different probing wrenches along it, one way, as the ground truth counts it.
#[derive(Clone, Debug)]
pub struct TaskGraph {
    config: GraphConfig,
    start: NodeId,
    graph: StableDiGraph<TaskNode, TaskEdge, u32>,
    /// What discovery cost.
    pub statistics: Statistics,
}

fn check_config(c: &GraphConfig) -> Result<(), GraphError> {
    if !(c.lever_m.is_finite() && c.lever_m > 0.0) {
        return Err(GraphError::OutOfRange {
            what: "lever_m",
            value: c.lever_m,
            valid: "a lever in m, finite and > 0",
        });
    }
    if c.kappa > MAX_KAPPA {
        return Err(GraphError::OutOfRange {
            what: "kappa",
            value: c.kappa as f64,
            valid: "κ ≤ 16",
        });
    }
    Ok(())
}

impl TaskGraph {
    /// A graph with only its start node.
    pub fn new(
        config: GraphConfig,
        start: NodeState,
        search: SearchTable,
    ) -> Result<TaskGraph, GraphError> {
        check_config(&config)?;
        let mut g = TaskGraph {
            config,
            start: NodeId(0),
            graph: StableDiGraph::default(),
            statistics: Statistics::default(),
        };
        g.check_state(&start)?;
        let ix = g.graph.add_node(TaskNode {
            state: start,
            search,
            target: false,
            kind: NodeKind::Start,
        });
        g.start = NodeId::of(ix);
        Ok(g)
    }

    /// The settings.
    pub fn config(&self) -> &GraphConfig {
        &self.config
    }

    /// κ.
    pub fn kappa(&self) -> usize {
        self.config.kappa
    }

    /// The start node.
    pub fn start(&self) -> NodeId {
        self.start
    }

    /// The target nodes, in id order.
    pub fn targets(&self) -> Vec<NodeId> {
        self.nodes()
            .filter(|(_, n)| n.target)
            .map(|(id, _)| id)
            .collect()
    }

    fn check_state(&self, s: &NodeState) -> Result<(), GraphError> {
        if s.history.len() != self.config.kappa {
            return Err(GraphError::HistoryLength {
                expected: self.config.kappa,
                found: s.history.len(),
            });
        }
        if !s.is_finite() {
            return Err(GraphError::OutOfRange {
                what: "a node pose component",
                value: f64::NAN,
                valid: "finite numbers",
            });
        }
        Ok(())
    }

    /// Adds a node; its history must have κ entries and every number must be finite.
    pub fn add_node(
        &mut self,
        state: NodeState,
        search: SearchTable,
    ) -> Result<NodeId, GraphError> {
        self.check_state(&state)?;
        let ix = self.graph.add_node(TaskNode {
            state,
            search,
            target: false,
            kind: NodeKind::Degree0,
        });
        Ok(NodeId::of(ix))
    }

    /// Adds an edge from `from` to `to` (both must exist); its length and duration must be
    /// finite and ≥ 0.
    pub fn add_edge(
        &mut self,
        from: NodeId,
        to: NodeId,
        edge: TaskEdge,
    ) -> Result<EdgeId, GraphError> {
        for n in [from, to] {
            self.node(n).ok_or(GraphError::UnknownNode { node: n })?;
        }
        for (what, v) in [("length_m", edge.length_m), ("duration_s", edge.duration_s)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(GraphError::OutOfRange {
                    what,
                    value: v,
                    valid: "a finite number ≥ 0",
                });
            }
        }
        if !edge.primitive.is_finite() {
            return Err(GraphError::OutOfRange {
                what: "a primitive parameter",
                value: f64::NAN,
                valid: "finite numbers",
            });
        }
        let ix = self.graph.add_edge(from.ix(), to.ix(), edge);
        self.refresh_kind(from);
        self.refresh_kind(to);
        Ok(EdgeId::of(ix))
    }

    /// Removes an edge; the ids of all other edges stay.
    pub fn remove_edge(&mut self, id: EdgeId) -> Option<TaskEdge> {
        let (a, b) = self.endpoints(id)?;
        let e = self.graph.remove_edge(id.ix());
        self.refresh_kind(a);
        self.refresh_kind(b);
        e
    }

    /// Removes a node and its edges; the start cannot be removed.
    pub fn remove_node(&mut self, id: NodeId) -> Result<TaskNode, GraphError> {
        if id == self.start {
            return Err(GraphError::StartRemoval { node: id });
        }
        let neighbours = self.neighbours(id);
        let n = self
            .graph
            .remove_node(id.ix())
            .ok_or(GraphError::UnknownNode { node: id })?;
        for m in neighbours {
            self.refresh_kind(m);
        }
        Ok(n)
    }

    /// Marks a node as a target (the goal signal was seen there) or clears the mark.
    pub fn set_target(&mut self, id: NodeId, target: bool) -> Result<(), GraphError> {
        let n = self
            .graph
            .node_weight_mut(id.ix())
            .ok_or(GraphError::UnknownNode { node: id })?;
        n.target = target;
        self.refresh_kind(id);
        Ok(())
    }

    /// One node.
    pub fn node(&self, id: NodeId) -> Option<&TaskNode> {
        self.graph.node_weight(id.ix())
    }

    /// The search table of a node, to mark pairs examined or impossible.
    pub fn search_mut(&mut self, id: NodeId) -> Option<&mut SearchTable> {
        self.graph.node_weight_mut(id.ix()).map(|n| &mut n.search)
    }

    /// One edge.
    pub fn edge(&self, id: EdgeId) -> Option<&TaskEdge> {
        self.graph.edge_weight(id.ix())
    }

    /// The (tail, head) of an edge.
    pub fn endpoints(&self, id: EdgeId) -> Option<(NodeId, NodeId)> {
        self.graph
            .edge_endpoints(id.ix())
            .map(|(a, b)| (NodeId::of(a), NodeId::of(b)))
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.graph.node_count()
    }

    /// Number of edges.
    pub fn edge_count(&self) -> usize {
        self.graph.edge_count()
    }

    /// The nodes in id order.
    pub fn nodes(&self) -> impl Iterator<Item = (NodeId, &TaskNode)> + '_ {
        // StableGraph visits its slots in index order, skipping vacant ones.
        self.graph
            .node_indices()
            .map(|ix| (NodeId::of(ix), &self.graph[ix]))
    }

    /// The edges in id order, with their tail and head.
    pub fn edges(&self) -> impl Iterator<Item = (EdgeId, NodeId, NodeId, &TaskEdge)> + '_ {
        self.graph.edge_indices().filter_map(|ix| {
            let (a, b) = self.graph.edge_endpoints(ix)?;
            Some((
                EdgeId::of(ix),
                NodeId::of(a),
                NodeId::of(b),
                &self.graph[ix],
            ))
        })
    }

    /// The edges leaving `id`, in id order.
    pub fn outgoing(&self, id: NodeId) -> Vec<EdgeId> {
        let mut v: Vec<EdgeId> = self
            .graph
            .edges_directed(id.ix(), Dir::Outgoing)
            .map(|e| EdgeId::of(e.id()))
            .collect();
        v.sort();
        v
    }

    /// The distinct nodes joined to `id` by an edge either way (not `id` itself), in id order.
    pub fn neighbours(&self, id: NodeId) -> Vec<NodeId> {
        let mut v: Vec<NodeId> = self
            .graph
            .neighbors_undirected(id.ix())
            .map(NodeId::of)
            .filter(|&n| n != id)
            .collect();
        v.sort();
        v.dedup();
        v
    }

    /// The kind the graph gives a node now (see the type's docs); `None` for an unknown node.
    pub fn kind(&self, id: NodeId) -> Option<NodeKind> {
        let n = self.node(id)?;
        Some(if id == self.start {
            NodeKind::Start
        } else if n.target {
            NodeKind::Target
        } else {
            NodeKind::from_ways_on(self.neighbours(id).len().saturating_sub(1))
        })
    }

    fn refresh_kind(&mut self, id: NodeId) {
        if let Some(k) = self.kind(id) {
            self.graph[id.ix()].kind = k;
        }
    }

    /// The node whose state matches `pose` after passing `history` (most recent first):
    /// every pose of the state — the node's own and, for κ ≥ 1, each of its κ history poses —
    /// lies within `tolerance_m` of the corresponding given pose, distances measured by
    /// [`pose_distance_m`](super::pose_distance_m) with the graph's lever. A `history`
    /// shorter than κ is padded as [`NodeState::padded`] does; extra entries are ignored.
    ///
    /// Of several matching nodes the one with the smallest largest distance wins, the lower
    /// id on a tie.
    pub fn find_node(&self, pose: &Pose, history: &[Pose], tolerance_m: f64) -> Option<NodeId> {
        let query = NodeState::padded(*pose, history, self.config.kappa);
        let mut best: Option<(f64, NodeId)> = None;
        for (id, n) in self.nodes() {
            let Some(d) = query.distance_m(&n.state, self.config.lever_m) else {
                continue;
            };
            if d <= tolerance_m && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, id));
            }
        }
        best.map(|(_, id)| id)
    }

    /// The graph as the learner's [`EdgeList`](learn::EdgeList), with dense ids: learn node
    /// `i` is the `i`-th node in id order, learn edge `j` the `j`-th edge in id order.
    pub fn to_learn(&self) -> LearnView {
        let nodes: Vec<NodeId> = self.nodes().map(|(id, _)| id).collect();
        let dense = |id: NodeId| -> learn::NodeId {
            // Every endpoint is a node of the graph, so the search succeeds.
            learn::NodeId(nodes.binary_search(&id).unwrap_or(0) as u32)
        };
        let mut edge_ids = Vec::with_capacity(self.edge_count());
        let mut edges = Vec::with_capacity(self.edge_count());
        for (id, a, b, e) in self.edges() {
            edge_ids.push(id);
            edges.push(learn::Edge {
                from: dense(a),
                to: dense(b),
                length_m: e.length_m,
                robot_time_s: e.duration_s,
            });
        }
        let start = dense(self.start);
        let targets = self.targets().into_iter().map(dense).collect();
        // Lengths and durations are checked on every insertion, so the list is valid.
        let list = learn::EdgeList::new(nodes.len() as u32, edges)
            .expect("a task graph's edges are valid for an EdgeList");
        LearnView {
            edges: list,
            nodes,
            edge_ids,
            start,
            targets,
        }
    }

    /// Raw access for the file reader, which must rebuild ids exactly.
    pub(crate) fn from_parts(
        config: GraphConfig,
        start: NodeId,
        graph: StableDiGraph<TaskNode, TaskEdge, u32>,
        statistics: Statistics,
    ) -> TaskGraph {
        let mut g = TaskGraph {
            config,
            start,
            graph,
            statistics,
        };
        let ids: Vec<NodeId> = g.nodes().map(|(id, _)| id).collect();
        for id in ids {
            g.refresh_kind(id);
        }
        g
    }
}

/// A task graph seen by the learner: the dense [`EdgeList`](learn::EdgeList) and the maps
/// between its ids and the graph's.
#[derive(Clone, Debug, PartialEq)]
pub struct LearnView {
    /// The edges with their length and duration as cost.
    pub edges: learn::EdgeList,
    /// Graph node of each learn node (index = `learn::NodeId`).
    pub nodes: Vec<NodeId>,
    /// Graph edge of each learn edge (index = `learn::EdgeId`).
    pub edge_ids: Vec<EdgeId>,
    /// The start as a learn node.
    pub start: learn::NodeId,
    /// The targets as learn nodes.
    pub targets: Vec<learn::NodeId>,
}

impl LearnView {
    /// The learn node of a graph node.
    pub fn learn_node(&self, id: NodeId) -> Option<learn::NodeId> {
        self.nodes
            .binary_search(&id)
            .ok()
            .map(|i| learn::NodeId(i as u32))
    }

    /// The graph node of a learn node.
    pub fn graph_node(&self, id: learn::NodeId) -> Option<NodeId> {
        self.nodes.get(id.0 as usize).copied()
    }

    /// The graph edge of a learn edge.
    pub fn graph_edge(&self, id: learn::EdgeId) -> Option<EdgeId> {
        self.edge_ids.get(id.0 as usize).copied()
    }

    /// The learner's environment from the start to `goal` over the recorded edges.
    pub fn env(&self, goal: learn::NodeId) -> Result<learn::GraphEnv, learn::GraphError> {
        learn::GraphEnv::new(self.edges.clone(), self.start, goal)
    }
}

impl PartialEq for TaskGraph {
    /// Equal settings, start, statistics, and the same nodes and edges under the same ids.
    fn eq(&self, other: &TaskGraph) -> bool {
        self.config == other.config
            && self.start == other.start
            && self.statistics == other.statistics
            && self.nodes().eq(other.nodes())
            && self.edges().eq(other.edges())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dmp::{DmpConfig, PoseTrajectory};
    use crate::graph::{assert_task_graph_consistent, WorldHash};
    use crate::math::{Quat, Vec3};

    fn at(x: f64, y: f64) -> Pose {
        Pose::from_position(Vec3::new(x, y, 0.0))
    }

    fn config(kappa: usize) -> GraphConfig {
        GraphConfig {
            world: WorldId {
                name: "test".into(),
                hash: WorldHash(7),
            },
            kappa,
            lever_m: 0.05,
        }
    }

    fn edge(a: Pose, b: Pose) -> TaskEdge {
        let times: Vec<f64> = (0..5).map(|k| k as f64 * 0.25).collect();
        let poses = (0..5)
            .map(|k| Pose::from_position(a.position_m.lerp(&b.position_m, k as f64 / 4.0)))
            .collect();
        let path = PoseTrajectory::new(times, poses).unwrap();
        TaskEdge::from_path(
            path,
            "+x".parse().unwrap(),
            "+n".parse().unwrap(),
            &DmpConfig::with_basis(3),
            0.05,
            false,
        )
        .unwrap()
    }

    /// Joins a and b both ways, as a tube is travelled.
    fn join(g: &mut TaskGraph, a: NodeId, b: NodeId) {
        let (pa, pb) = (g.node(a).unwrap().state.pose, g.node(b).unwrap().state.pose);
        g.add_edge(a, b, edge(pa, pb)).unwrap();
        g.add_edge(b, a, edge(pb, pa)).unwrap();
    }

    #[test]
    fn kinds_follow_the_number_of_neighbours() {
        // A T: start s — junction j — {corner c — dead end d, target t}.
        let mut g = TaskGraph::new(
            config(0),
            NodeState::at(at(0.0, 0.0)),
            SearchTable::default(),
        )
        .unwrap();
        let s = g.start();
        let j = g
            .add_node(NodeState::at(at(0.1, 0.0)), SearchTable::default())
            .unwrap();
        let c = g
            .add_node(NodeState::at(at(0.1, 0.1)), SearchTable::default())
            .unwrap();
        let d = g
            .add_node(NodeState::at(at(0.2, 0.1)), SearchTable::default())
            .unwrap();
        let t = g
            .add_node(NodeState::at(at(0.1, -0.1)), SearchTable::default())
            .unwrap();
        assert_eq!(g.kind(j), Some(NodeKind::Degree0));
        join(&mut g, s, j);
        join(&mut g, j, c);
        assert_eq!(g.kind(j), Some(NodeKind::Degree1));
        join(&mut g, c, d);
        join(&mut g, j, t);
        g.set_target(t, true).unwrap();
        assert_eq!(g.kind(s), Some(NodeKind::Start));
        assert_eq!(g.kind(j), Some(NodeKind::Decision));
        assert_eq!(g.kind(c), Some(NodeKind::Degree1));
        assert_eq!(g.kind(d), Some(NodeKind::Degree0));
        assert_eq!(g.kind(t), Some(NodeKind::Target));
        // A second pass along j → c with another probe is the same way, not a new one.
        let (pj, pc) = (g.node(j).unwrap().state.pose, g.node(c).unwrap().state.pose);
        g.add_edge(j, c, edge(pj, pc)).unwrap();
        assert_eq!(g.kind(c), Some(NodeKind::Degree1));
        assert_task_graph_consistent(&g);
        // Removing the corner leaves the junction with two neighbours and d alone.
        g.remove_node(c).unwrap();
        assert_eq!(g.kind(j), Some(NodeKind::Degree1));
        assert_eq!(g.kind(d), Some(NodeKind::Degree0));
        assert!(g.remove_node(s).is_err());
        assert_task_graph_consistent(&g);
        assert_eq!(g.node(c), None);
        // Ids are stable after the removal.
        assert_eq!(g.node(t).unwrap().state.pose, at(0.1, -0.1));
    }

    #[test]
    fn find_node_matches_position_within_tolerance_and_picks_the_closest() {
        let mut g = TaskGraph::new(
            config(0),
            NodeState::at(at(0.0, 0.0)),
            SearchTable::default(),
        )
        .unwrap();
        let a = g
            .add_node(NodeState::at(at(0.1, 0.0)), SearchTable::default())
            .unwrap();
        let b = g
            .add_node(NodeState::at(at(0.115, 0.0)), SearchTable::default())
            .unwrap();
        assert_eq!(g.find_node(&at(0.104, 0.0), &[], 0.01), Some(a));
        assert_eq!(g.find_node(&at(0.111, 0.0), &[], 0.01), Some(b));
        assert_eq!(g.find_node(&at(0.05, 0.0), &[], 0.01), None);
        assert_eq!(g.find_node(&at(0.0, 0.0099), &[], 0.01), Some(g.start()));
        // κ = 0: the history is ignored.
        assert_eq!(g.find_node(&at(0.1, 0.0), &[at(9.0, 9.0)], 0.01), Some(a));
    }

    #[test]
    fn find_node_counts_rotation_on_the_lever() {
        let mut g = TaskGraph::new(
            config(0),
            NodeState::at(at(0.0, 0.0)),
            SearchTable::default(),
        )
        .unwrap();
        let turned = Pose {
            position_m: Vec3::new(0.2, 0.0, 0.0),
            orientation: Quat::from_axis_angle(&Vec3::z_axis(), 1.0),
        };
        let n = g
            .add_node(NodeState::at(turned), SearchTable::default())
            .unwrap();
        // Same position, 0.1 rad off: 5 mm of arc on the 5 cm lever.
        let near = Pose {
            orientation: Quat::from_axis_angle(&Vec3::z_axis(), 1.1),
            ..turned
        };
        assert_eq!(g.find_node(&near, &[], 0.006), Some(n));
        assert_eq!(g.find_node(&near, &[], 0.004), None);
    }

    #[test]
    fn with_kappa_one_the_history_tells_states_at_one_place_apart() {
        // The door: the same handle pose reached from two different places is two states.
        let mut g = TaskGraph::new(
            config(1),
            NodeState::padded(at(0.0, 0.0), &[], 1),
            SearchTable::default(),
        )
        .unwrap();
        let from_a = g
            .add_node(
                NodeState::padded(at(0.1, 0.0), &[at(0.0, 0.0)], 1),
                SearchTable::default(),
            )
            .unwrap();
        let from_b = g
            .add_node(
                NodeState::padded(at(0.1, 0.0), &[at(0.1, 0.1)], 1),
                SearchTable::default(),
            )
            .unwrap();
        assert_eq!(
            g.find_node(&at(0.1, 0.0), &[at(0.0, 0.001)], 0.01),
            Some(from_a)
        );
        assert_eq!(
            g.find_node(&at(0.1, 0.0), &[at(0.1, 0.1)], 0.01),
            Some(from_b)
        );
        assert_eq!(g.find_node(&at(0.1, 0.0), &[at(0.3, 0.3)], 0.01), None);
        // The start matches with an empty history: it is padded with the pose itself.
        assert_eq!(g.find_node(&at(0.0, 0.0), &[], 0.01), Some(g.start()));
        // A state with the wrong number of history poses is refused.
        assert!(matches!(
            g.add_node(NodeState::at(at(0.5, 0.0)), SearchTable::default()),
            Err(GraphError::HistoryLength {
                expected: 1,
                found: 0
            })
        ));
    }

    #[test]
    fn edits_reject_unknown_nodes_and_bad_numbers() {
        let mut g = TaskGraph::new(
            config(0),
            NodeState::at(at(0.0, 0.0)),
            SearchTable::default(),
        )
        .unwrap();
        let s = g.start();
        let e = edge(at(0.0, 0.0), at(0.1, 0.0));
        assert!(matches!(
            g.add_edge(s, NodeId(5), e.clone()),
            Err(GraphError::UnknownNode { node: NodeId(5) })
        ));
        let mut bad = e.clone();
        bad.length_m = f64::NAN;
        assert!(g.add_edge(s, s, bad).is_err());
        assert!(g
            .add_node(
                NodeState::at(at(f64::INFINITY, 0.0)),
                SearchTable::default()
            )
            .is_err());
        let mut c = config(0);
        c.lever_m = 0.0;
        assert!(TaskGraph::new(c, NodeState::at(at(0.0, 0.0)), SearchTable::default()).is_err());
    }

    #[test]
    fn learn_view_has_dense_ids_in_graph_order() {
        let mut g = TaskGraph::new(
            config(0),
            NodeState::at(at(0.0, 0.0)),
            SearchTable::default(),
        )
        .unwrap();
        let s = g.start();
        let a = g
            .add_node(NodeState::at(at(0.1, 0.0)), SearchTable::default())
            .unwrap();
        let b = g
            .add_node(NodeState::at(at(0.2, 0.0)), SearchTable::default())
            .unwrap();
        let c = g
            .add_node(NodeState::at(at(0.3, 0.0)), SearchTable::default())
            .unwrap();
        join(&mut g, s, a);
        join(&mut g, a, b);
        join(&mut g, b, c);
        g.set_target(c, true).unwrap();
        g.remove_node(a).unwrap();
        join(&mut g, s, b);
        let v = g.to_learn();
        assert_eq!(v.nodes, vec![s, b, c]);
        assert_eq!(v.edges.num_nodes(), 3);
        assert_eq!(v.edges.edges().len(), g.edge_count());
        assert_eq!(v.learn_node(c), Some(learn::NodeId(2)));
        assert_eq!(v.learn_node(a), None);
        assert_eq!(v.targets, vec![learn::NodeId(2)]);
        for (j, e) in v.edges.edges().iter().enumerate() {
            let id = v.graph_edge(learn::EdgeId(j as u32)).unwrap();
            let (from, to) = g.endpoints(id).unwrap();
            assert_eq!(v.graph_node(e.from), Some(from));
            assert_eq!(v.graph_node(e.to), Some(to));
            assert_eq!(e.robot_time_s, g.edge(id).unwrap().duration_s);
        }
        let path = learn::bfs_path(&v.edges, v.start, v.targets[0])
            .unwrap()
            .unwrap();
        assert_eq!(path.edges.len(), 2);
        assert!(v.env(v.targets[0]).is_ok());
    }
}
