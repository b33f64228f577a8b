//! The graph file: RON, complete (every node, edge, primitive, path and statistic), versioned,
//! and written deterministically (nodes and edges in id order, fixed layout), so the same
//! graph always gives the same bytes and reads back equal.
//!
//! ```text
//! (
//!     version: 1,
//!     world: (name: "maze", hash: "1f0c…"),
//!     kappa: 0,
//!     lever_m: 0.05,
//!     start: 0,
//!     statistics: (passes: 5, robot_time_s: 41.2, …),
//!     nodes: [(id: 0, kind: Start, target: false, pose: …, history: [], search: […]), …],
//!     edges: [(id: 0, from: 0, to: 2, direction: "+x", probe: "+n", length_m: 0.1, …), …],
//! )
//! ```
//!
//! Reading checks the version first (a missing or other version is named as such, not as
//! whatever field it does not know), then the format, then the values: ids unique, edges
//! between existing nodes, histories of κ poses, every number finite, lengths and durations
//! ≥ 0, quaternions unit, and each node's `kind` equal to what the graph gives.
//!
//! Nothing that differs between two runs of the same seed is written: `statistics.wall_clock_ms`
//! is always 0 in a file (the field stays, so older files read).
//!
//! A CDMP edge whose start or goal quaternion is zero (or not finite) is refused when read,
//! naming the file, line, column and field, rather than normalised into NaN.

use std::path::Path;

use petgraph::stable_graph::StableDiGraph;
use serde::{Deserialize, Serialize};

use crate::dmp::{PoseTrajectory, QUATERNION_NORM_TOLERANCE};
use crate::math::{Pose, Quat};
use crate::spec::{Direction, NodeKind, Probe};
use crate::world::{describe_ron_error, locate_field};

use super::edge::{EdgePrimitive, TaskEdge};
use super::error::GraphError;
use super::ids::{EdgeId, NodeId};
use super::node::{pose_is_finite, NodeState, SearchTable, TaskNode};
use super::task_graph::{GraphConfig, Statistics, TaskGraph, WorldId, MAX_KAPPA};

/// The file format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// Ids in a file must be below this, so a typo cannot make the reader reserve gigabytes.
pub const MAX_FILE_ID: u32 = 1 << 20;

#[derive(Serialize, Deserialize)]
#[serde(rename = "TaskGraph", deny_unknown_fields)]
struct FileV1 {
    version: u32,
    world: WorldId,
    kappa: usize,
    lever_m: f64,
    start: NodeId,
    statistics: Statistics,
    nodes: Vec<FileNode>,
    edges: Vec<FileEdge>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileNode {
    id: NodeId,
    kind: NodeKind,
    target: bool,
    pose: Pose,
    history: Vec<Pose>,
    search: SearchTable,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileEdge {
    id: EdgeId,
    from: NodeId,
    to: NodeId,
    direction: Direction,
    probe: Probe,
    length_m: f64,
    duration_s: f64,
    primitive: EdgePrimitive,
    path: Option<PoseTrajectory>,
}

/// Only the version, read before the rest so that a file of another version is reported as
/// such. Unknown fields are skipped.
#[derive(Deserialize)]
#[serde(rename = "TaskGraph")]
struct Header {
    version: Option<u64>,
}

impl TaskGraph {
    /// The graph as RON text (see the [module docs](self)); the same graph always gives the
    /// same bytes.
    pub fn to_ron(&self) -> String {
        let file = FileV1 {
            version: FORMAT_VERSION,
            world: self.config().world.clone(),
            kappa: self.kappa(),
            lever_m: self.config().lever_m,
            start: self.start(),
            // Wall-clock time differs from run to run; a file written twice from the same
            // seed must not. The time a run took is in its summary (`--json`, summary.json).
            statistics: Statistics {
                wall_clock_ms: 0,
                ..self.statistics
            },
            nodes: self
                .nodes()
                .map(|(id, n)| FileNode {
                    id,
                    kind: n.kind(),
                    target: n.is_target(),
                    pose: n.state.pose,
                    history: n.state.history.clone(),
                    search: n.search.clone(),
                })
                .collect(),
            edges: self
                .edges()
                .map(|(id, from, to, e)| FileEdge {
                    id,
                    from,
                    to,
                    direction: e.direction,
                    probe: e.probe,
                    length_m: e.length_m,
                    duration_s: e.duration_s,
                    primitive: e.primitive.clone(),
                    path: e.path.clone(),
                })
                .collect(),
        };
        let config = ron::ser::PrettyConfig::new()
            .depth_limit(4)
            .indentor("    ".to_string())
            .new_line("\n".to_string());
        let mut text =
            ron::ser::to_string_pretty(&file, config).expect("a task graph always serialises");
        text.push('\n');
        text
    }

    /// Reads a graph from RON text; `origin` names the text in messages (a file path).
    pub fn from_ron(text: &str, origin: &str) -> Result<TaskGraph, GraphError> {
        // `implicit_some` reads `version: 1` into the `Option`.
        let header: Header = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_str(text)
            .map_err(|e| syntax(text, origin, &e))?;
        match header.version {
            None => {
                return Err(GraphError::MissingVersion {
                    origin: origin.to_string(),
                    supported: FORMAT_VERSION,
                })
            }
            Some(v) if v != u64::from(FORMAT_VERSION) => {
                let (line, col) = locate_field(text, "version").unwrap_or((0, 0));
                return Err(GraphError::UnsupportedVersion {
                    origin: origin.to_string(),
                    line,
                    col,
                    found: v,
                    supported: FORMAT_VERSION,
                });
            }
            Some(_) => {}
        }
        let file: FileV1 = ron::from_str(text).map_err(|e| syntax(text, origin, &e))?;
        build(file).map_err(|(field, message)| {
            let (line, col) = locate_field(text, &field).unwrap_or((0, 0));
            GraphError::Invalid {
                origin: origin.to_string(),
                line,
                col,
                field,
                message,
            }
        })
    }

    /// Reads a graph file.
    pub fn load(path: &Path) -> Result<TaskGraph, GraphError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| GraphError::Io {
            origin: origin.clone(),
            message: e.to_string(),
        })?;
        TaskGraph::from_ron(&text, &origin)
    }

    /// An existing graph file by path, else a built-in graph by name (see
    /// [`builtin_graph_names`]); a file of the same name as a built-in graph wins, since a
    /// graph file is what a user's own work produces.
    pub fn resolve(name_or_path: &str) -> Result<TaskGraph, GraphError> {
        let path = Path::new(name_or_path);
        if path.exists() {
            return TaskGraph::load(path);
        }
        match builtin_graph(name_or_path) {
            Some(text) => TaskGraph::from_ron(text, &format!("builtin:{name_or_path}")),
            None => Err(GraphError::UnknownGraph {
                name: name_or_path.to_string(),
                builtins: builtin_graph_names().join(", "),
            }),
        }
    }
}

/// The names of the built-in task graphs (`graphs/*.ron`, embedded in the binary): `example`,
/// discovered on the built-in `maze`, and `lever-door`, whose edge is a learned force profile.
pub fn builtin_graph_names() -> &'static [&'static str] {
    &["example", "lever-door"]
}

/// The RON text of a built-in task graph, or `None` for an unknown name.
pub fn builtin_graph(name: &str) -> Option<&'static str> {
    Some(match name {
        "example" => include_str!("../../graphs/example.ron"),
        "lever-door" => include_str!("../../graphs/lever-door.ron"),
        _ => return None,
    })
}

fn syntax(text: &str, origin: &str, e: &ron::error::SpannedError) -> GraphError {
    let d = describe_ron_error(text, e);
    GraphError::Syntax {
        origin: origin.to_string(),
        line: d.line,
        col: d.col,
        field: d.field,
        message: d.message,
    }
}

type Problem = (String, String);

fn check_pose(field: String, p: &Pose) -> Result<Pose, Problem> {
    if !pose_is_finite(p) {
        return Err((field, "every component must be finite".to_string()));
    }
    let norm = p.orientation.coords.norm();
    if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err((
            format!("{field}.orientation"),
            format!("has norm {norm}; expected a unit quaternion (norm within {QUATERNION_NORM_TOLERANCE} of 1)"),
        ));
    }
    // Renormalise only what is visibly off, so that written files read back bit for bit.
    let orientation = if (norm - 1.0).abs() > 1e-12 {
        Quat::new_normalize(p.orientation.into_inner())
    } else {
        p.orientation
    };
    Ok(Pose {
        position_m: p.position_m,
        orientation,
    })
}

fn check_number(field: String, v: f64, what: &str) -> Result<(), Problem> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err((field, format!("is {v}; expected {what}, finite and ≥ 0")))
    }
}

fn build(f: FileV1) -> Result<TaskGraph, Problem> {
    if !(f.lever_m.is_finite() && f.lever_m > 0.0) {
        return Err((
            "lever_m".into(),
            format!("is {}; expected a lever in m, finite and > 0", f.lever_m),
        ));
    }
    if f.kappa > MAX_KAPPA {
        return Err((
            "kappa".into(),
            format!("is {}; expected κ ≤ {MAX_KAPPA}", f.kappa),
        ));
    }
    let s = &f.statistics;
    for (name, v) in [
        ("robot_time_s", s.robot_time_s),
        ("path_length_m", s.path_length_m),
    ] {
        check_number(format!("statistics.{name}"), v, "a total")?;
    }

    // Nodes, by id; holes in the ids are rebuilt as vacant slots.
    let mut order: Vec<usize> = (0..f.nodes.len()).collect();
    order.sort_by_key(|&i| f.nodes[i].id);
    for w in order.windows(2) {
        if f.nodes[w[0]].id == f.nodes[w[1]].id {
            return Err((
                format!("nodes[{}].id", w[1].max(w[0])),
                format!("node id {} is given twice", f.nodes[w[1]].id.0),
            ));
        }
    }
    let mut slots: Vec<Option<TaskNode>> = Vec::new();
    for (i, n) in f.nodes.iter().enumerate() {
        let field = |name: &str| format!("nodes[{i}].{name}");
        if n.id.0 >= MAX_FILE_ID {
            return Err((
                field("id"),
                format!("is {}; expected an id below {MAX_FILE_ID}", n.id.0),
            ));
        }
        if n.history.len() != f.kappa {
            return Err((
                field("history"),
                format!(
                    "has {} poses; expected κ = {} (the graph's `kappa`)",
                    n.history.len(),
                    f.kappa
                ),
            ));
        }
        let pose = check_pose(field("pose"), &n.pose)?;
        let history = n
            .history
            .iter()
            .enumerate()
            .map(|(k, p)| check_pose(format!("nodes[{i}].history[{k}]"), p))
            .collect::<Result<Vec<_>, _>>()?;
        let ix = n.id.0 as usize;
        if slots.len() <= ix {
            slots.resize_with(ix + 1, || None);
        }
        slots[ix] = Some(TaskNode {
            state: NodeState { pose, history },
            search: n.search.clone(),
            target: n.target,
            kind: n.kind,
        });
    }
    if slots.get(f.start.0 as usize).is_none_or(Option::is_none) {
        return Err((
            "start".into(),
            format!(
                "node {} does not exist ({})",
                f.start.0,
                known_nodes(&f.nodes)
            ),
        ));
    }

    let mut graph: StableDiGraph<TaskNode, TaskEdge, u32> = StableDiGraph::default();
    let mut vacant_nodes = Vec::new();
    for (ix, slot) in slots.iter().enumerate() {
        let id = match slot {
            Some(n) => graph.add_node(n.clone()),
            None => {
                let id = graph.add_node(TaskNode {
                    state: NodeState::at(Pose::IDENTITY),
                    search: SearchTable::default(),
                    target: false,
                    kind: NodeKind::Degree0,
                });
                vacant_nodes.push(id);
                id
            }
        };
        debug_assert_eq!(id.index(), ix);
    }

    // Edges, by id, likewise.
    let mut order: Vec<usize> = (0..f.edges.len()).collect();
    order.sort_by_key(|&i| f.edges[i].id);
    for w in order.windows(2) {
        if f.edges[w[0]].id == f.edges[w[1]].id {
            return Err((
                format!("edges[{}].id", w[1].max(w[0])),
                format!("edge id {} is given twice", f.edges[w[1]].id.0),
            ));
        }
    }
    // The edges by id; the ids between them are holes.
    let mut edge_slots: std::collections::BTreeMap<usize, (NodeId, NodeId, TaskEdge)> =
        std::collections::BTreeMap::new();
    for (i, e) in f.edges.iter().enumerate() {
        let field = |name: &str| format!("edges[{i}].{name}");
        if e.id.0 >= MAX_FILE_ID {
            return Err((
                field("id"),
                format!("is {}; expected an id below {MAX_FILE_ID}", e.id.0),
            ));
        }
        for (name, n) in [("from", e.from), ("to", e.to)] {
            if slots.get(n.0 as usize).is_none_or(Option::is_none) {
                return Err((
                    field(name),
                    format!("node {} does not exist ({})", n.0, known_nodes(&f.nodes)),
                ));
            }
        }
        check_number(field("length_m"), e.length_m, "a length in m")?;
        check_number(field("duration_s"), e.duration_s, "a duration in s")?;
        if let Some(p) = &e.path {
            p.validate(1)
                .map_err(|err| (field("path"), format!("{err}")))?;
        }
        let ix = e.id.0 as usize;
        edge_slots.insert(
            ix,
            (
                e.from,
                e.to,
                TaskEdge {
                    primitive: e.primitive.clone(),
                    direction: e.direction,
                    probe: e.probe,
                    length_m: e.length_m,
                    duration_s: e.duration_s,
                    path: e.path.clone(),
                },
            ),
        );
    }
    let mut vacant_edges = Vec::new();
    // The holes' placeholder is the smallest edge there is (a 2-basis CDMP, no path), so a
    // file whose ids run up to MAX_FILE_ID costs slots, not copies of a real edge.
    let filler = edge_slots.values().next().and_then(|(_, _, e)| {
        let dmp = crate::dmp::CartesianDmp::from_parameters(
            crate::dmp::DmpConfig::with_basis(crate::dmp::MIN_BASIS),
            1.0,
            Pose::IDENTITY,
            Pose::IDENTITY,
            vec![[0.0; 6]; crate::dmp::MIN_BASIS],
        )
        .ok()?;
        Some(TaskEdge {
            primitive: EdgePrimitive::Cdmp(dmp),
            path: None,
            ..e.clone()
        })
    });
    let end = edge_slots.keys().next_back().map_or(0, |&last| last + 1);
    for ix in 0..end {
        let id = match edge_slots.remove(&ix) {
            Some((a, b, e)) => graph.add_edge(a.ix(), b.ix(), e),
            None => {
                // A hole needs some edge weight for a moment; there is at least one real edge
                // (the one with the largest id).
                let Some(w) = filler.clone() else { break };
                let id = graph.add_edge(f.start.ix(), f.start.ix(), w);
                vacant_edges.push(id);
                id
            }
        };
        debug_assert_eq!(id.index(), ix);
    }
    // Newest first: petgraph links a node's edges newest first and unlinks an edge by walking
    // that list, so the holes (all on the start node) go in constant time each, not in time
    // growing with their number (an edge id near MAX_FILE_ID made a million of them).
    for id in vacant_edges.into_iter().rev() {
        graph.remove_edge(id);
    }
    for id in vacant_nodes {
        graph.remove_node(id);
    }

    let g = TaskGraph::from_parts(
        GraphConfig {
            world: f.world,
            kappa: f.kappa,
            lever_m: f.lever_m,
        },
        f.start,
        graph,
        f.statistics,
    );
    for (i, n) in f.nodes.iter().enumerate() {
        let derived = g.kind(n.id).unwrap_or(n.kind);
        if derived != n.kind {
            return Err((
                format!("nodes[{i}].kind"),
                format!(
                    "is {:?}, but the graph makes node {} a {:?} (start, target, else by its number of neighbours)",
                    n.kind, n.id.0, derived
                ),
            ));
        }
    }
    Ok(g)
}

fn known_nodes(nodes: &[FileNode]) -> String {
    let mut ids: Vec<u32> = nodes.iter().map(|n| n.id.0).collect();
    ids.sort_unstable();
    let shown: Vec<String> = ids.iter().take(12).map(u32::to_string).collect();
    let more = if ids.len() > 12 { ", …" } else { "" };
    format!("the graph has nodes {}{more}", shown.join(", "))
}
