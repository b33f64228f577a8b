//! Level 2: the task graph that topology discovery fills, and its files.
//!
//! A node holds the state s_k = (p_k, q_k, p_{k−1}, q_{k−1}, …, p_{k−κ}, q_{k−κ})
//! (Simonič 2024, Eq. 10): its pose and the poses of the κ nodes passed before it; its kind
//! after Fig. 1 (start, decision, degree 1, degree 0, target), kept up to date by the graph;
//! and the (search direction, probing wrench) pairs tried from it (Algorithm 1). An edge
//! holds the movement primitive that executes it — a Cartesian DMP a = {w, g, τ} (Eq. 11) —
//! the direction and probe of the pass that found it, its length and duration, and
//! optionally the recorded path.
//!
//! Files: [`TaskGraph::to_ron`] / [`TaskGraph::from_ron`] (complete, versioned, validated),
//! [`TaskGraph::to_dot`] (Graphviz, coloured as Fig. 1) and [`TaskGraph::summary`] (JSON in
//! the shape of `contex world check --json`). [`TaskGraph::to_learn`] hands the graph to
//! Q(λ).
//!
//! ```
//! use contex::graph::*;
//! use contex::math::{Pose, Vec3};
//! let world = WorldId { name: "tube".into(), hash: WorldHash::of_ron_text("(...)") };
//! let config = GraphConfig { world, kappa: 0, lever_m: 0.05 };
//! let at = |x| NodeState::at(Pose::from_position(Vec3::new(x, 0.0, 0.0)));
//! let mut g = TaskGraph::new(config, at(0.0), SearchTable::default())?;
//! let end = g.add_node(at(0.3), SearchTable::default())?;
//! assert_eq!(g.find_node(&Pose::from_position(Vec3::new(0.301, 0.0, 0.0)), &[], 0.01), Some(end));
//! let back = TaskGraph::from_ron(&g.to_ron(), "tube.graph.ron")?;
//! assert_eq!(back, g);
//! assert_task_graph_consistent(&g);
//! # Ok::<(), GraphError>(())
//! ```
//!
//! **Architecture Invariant:** `graph::` never reads world ground truth; it knows a world
//! only by its name and hash.
//!
//! # References
//! - M. Simonič, A. Ude, B. Nemec (2024). Hierarchical learning of robotic contact policies.
//!   Robotics and Computer-Integrated Manufacturing 86, 102657.

mod check;
mod discover;
mod dot;
mod edge;
mod error;
mod execute;
mod file;
mod flat;
mod hash;
mod ids;
mod leaf;
mod node;
mod summary;
mod task_graph;
mod world_env;

pub use check::{assert_task_graph_consistent, task_graph_problems};
pub use discover::{
    csf_config_for_world, DiscoveredEdge, DiscoveredNode, Discoverer, Discovery, DiscoveryConfig,
    DiscoveryError, DiscoveryRules, DiscoveryStats, Order, PairStatus, Pass, Place, Strategy,
};
pub use dot::DotConfig;
pub use edge::{path_length_m, EdgePrimitive, TaskEdge};
pub use error::GraphError;
pub use execute::{
    execute_edge, recognise_node, EdgeRun, ExecuteConfig, ExecuteError, ExecutionEnd,
    TransitionOutcome,
};
pub use file::{builtin_graph, builtin_graph_names, FORMAT_VERSION, MAX_FILE_ID};
pub use flat::{FlatGridConfig, FlatGridEnv, FlatGridError};
pub use hash::{fnv1a_64, ParseHashError, WorldHash};
pub use ids::{EdgeId, NodeId};
pub use leaf::{train_leaf_edges, LeafError, LeafReport};
pub use node::{pose_distance_m, NodeState, SearchEntry, SearchStatus, SearchTable, TaskNode};
pub use summary::{GraphSummary, GraphSummaryEdge, GraphSummaryNode};
pub use task_graph::{GraphConfig, LearnView, Statistics, TaskGraph, WorldId, MAX_KAPPA};
pub use world_env::{place_graph, TransitionCounts, WorldEnv, WorldEnvError, WorldOracle};
