//! Ground truth: the true topology of a world, as the task graph that discovery should find.
//!
//! **Boundary.** This module is for tests and for `contex world check` only. The explorer,
//! the learners and the controller never import it: they see a world through
//! [`crate::world::Plant`] alone. Keeping it a module of its own makes any crossing visible
//! in the imports.
//!
//! For a slot world the truth is derived from the tube network: its nodes are the points of
//! degree ≠ 2 (junctions and dead ends), the points of degree 2 where the centre line turns
//! (corners; for [`CornerStyle::Round`] only turns sharper than [`ROUND_CORNER_MIN_TURN_RAD`],
//! so a polyline arc is one edge), the start and the goal's `Near` point. Where the start or
//! the goal lies on a tube but not within `explore.node_tolerance_m` of a point, the tube is
//! split there. Edges are the chains of tubes between nodes, with their length in m
//! (rotations as arc length on `lever_m`), held **in both directions**, as the robot can move
//! both ways along a tube. A `Barrier` gate cuts its tube: every edge whose chain passes
//! through the barrier's blocked half-ball carries the gate's name in [`TruthEdge::gate`]
//! (the edge exists, but only while the gate is open).
//!
//! Kinds follow Simonič 2024, Fig. 1: `Start`, `Target`, else by the ways on
//! (`NodeKind::from_ways_on(degree − 1)`): a junction is `Decision`, a corner `Degree1`, a
//! dead end `Degree0`.
//!
//! A chain world (a door) has no geometry to derive a topology from; its file gives one in
//! its `truth` section, whose node positions are the grip positions at the nodes' joint
//! values. A world with neither has the start as its only node.
//!
//! ```
//! use contex::world::resolve_world;
//! use contex::world::truth::{ground_truth, summary};
//! use contex::spec::NodeKind;
//! let (world, origin) = resolve_world("maze").unwrap();
//! let truth = ground_truth(&world);
//! assert_eq!(truth.nodes[0].kind, NodeKind::Start);
//! assert!(truth.nodes.len() >= 8);
//! println!("{}", summary(&world, &origin, &truth));
//! ```

use std::fmt;

use serde::Serialize;

use crate::spec::NodeKind;
use crate::world::schema::{
    BlockDef, ConditionDef, CornerStyle, MechanismDef, SlotDef, TruthDef, WorldDef,
};

/// Smallest turn in rad at a degree-2 point of a [`CornerStyle::Square`] slot that makes it a
/// corner node (0.01 rad: anything but numerically straight).
pub const SQUARE_CORNER_MIN_TURN_RAD: f64 = 0.01;
/// Smallest turn in rad at a degree-2 point of a [`CornerStyle::Round`] slot that makes it a
/// corner node (0.5 rad ≈ 29°): gentler bends of a polyline arc do not stop wall-following.
pub const ROUND_CORNER_MIN_TURN_RAD: f64 = 0.5;

/// The true task graph of a world.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Truth {
    /// Nodes; the start is node 0, the target (if any) node 1.
    pub nodes: Vec<TruthNode>,
    /// Directed edges; a reversible connection appears once in each direction.
    pub edges: Vec<TruthEdge>,
}

/// A ground-truth node.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TruthNode {
    /// Name: from the world file's `truth`, else `p<point index>` (or `start`, `goal` for a
    /// split tube).
    pub name: String,
    /// World position of the TCP at the node, in m.
    pub position_m: [f64; 3],
    /// Slot coordinates of the node (m or rad), for a slot world; empty otherwise.
    pub slot: Vec<f64>,
    /// Joint values of the node (rad or m), for a chain world; empty otherwise.
    pub joints: Vec<f64>,
    /// Kind after Simonič 2024, Fig. 1.
    pub kind: NodeKind,
}

/// A ground-truth edge.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TruthEdge {
    /// Index of the node the edge leaves.
    pub from: usize,
    /// Index of the node the edge reaches.
    pub to: usize,
    /// Length of the path in m (slot: along the tubes, rotations as arc length; chain: of
    /// the grip's path under linear joint interpolation).
    pub length_m: f64,
    /// The gate that can block this edge, if any; the edge is passable only while it is open.
    pub gate: Option<String>,
}

impl TruthEdge {
    /// `true` if a gate can block this edge.
    pub fn gated(&self) -> bool {
        self.gate.is_some()
    }
}

/// The ground truth of a validated world. On an invalid world it does not panic but may be
/// meaningless.
pub fn ground_truth(world: &WorldDef) -> Truth {
    if let Some(t) = &world.truth {
        return explicit_truth(world, t);
    }
    match &world.mechanism {
        MechanismDef::Slot(slot) => slot_truth(world, slot),
        MechanismDef::Chain(chain) => {
            let joints: Vec<f64> = chain.joints.iter().map(|j| j.initial).collect();
            Truth {
                nodes: vec![TruthNode {
                    name: "start".to_string(),
                    position_m: chain.grip_position_m(&joints),
                    slot: Vec::new(),
                    joints,
                    kind: NodeKind::Start,
                }],
                edges: Vec::new(),
            }
        }
    }
}

fn explicit_truth(world: &WorldDef, t: &TruthDef) -> Truth {
    let nodes: Vec<TruthNode> = t
        .nodes
        .iter()
        .map(|n| match &world.mechanism {
            MechanismDef::Chain(chain) => TruthNode {
                name: n.name.clone(),
                position_m: chain.grip_position_m(&n.values),
                slot: Vec::new(),
                joints: n.values.clone(),
                kind: n.kind,
            },
            MechanismDef::Slot(slot) => TruthNode {
                name: n.name.clone(),
                position_m: slot.pose_of_slot(&world.start, &n.values).position_m,
                slot: n.values.clone(),
                joints: Vec::new(),
                kind: n.kind,
            },
        })
        .collect();
    let length = |a: usize, b: usize| -> f64 {
        let (Some(na), Some(nb)) = (t.nodes.get(a), t.nodes.get(b)) else {
            return 0.0;
        };
        match &world.mechanism {
            MechanismDef::Slot(slot) => slot.distance_m(&na.values, &nb.values),
            MechanismDef::Chain(chain) => {
                // The grip's path under linear joint interpolation, in 64 chords.
                const STEPS: usize = 64;
                let at = |s: f64| -> Vec<f64> {
                    na.values
                        .iter()
                        .zip(&nb.values)
                        .map(|(x, y)| x + s * (y - x))
                        .collect()
                };
                let mut prev = chain.grip_position_m(&at(0.0));
                let mut sum = 0.0;
                for k in 1..=STEPS {
                    let p = chain.grip_position_m(&at(k as f64 / STEPS as f64));
                    sum += dist3(&prev, &p);
                    prev = p;
                }
                sum
            }
        }
    };
    let mut edges = Vec::new();
    for e in &t.edges {
        let l = length(e.from, e.to);
        edges.push(TruthEdge {
            from: e.from,
            to: e.to,
            length_m: l,
            gate: e.gate.clone(),
        });
        if e.reversible {
            edges.push(TruthEdge {
                from: e.to,
                to: e.from,
                length_m: l,
                gate: e.gate.clone(),
            });
        }
    }
    sort_edges(&mut edges);
    Truth { nodes, edges }
}

fn dist3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn sort_edges(edges: &mut [TruthEdge]) {
    edges.sort_by(|a, b| {
        (a.from, a.to)
            .cmp(&(b.from, b.to))
            .then(a.length_m.total_cmp(&b.length_m))
    });
}

/// The point of the first `Near` in a goal condition (through `Ever`, `Any`, `All`; not
/// through `Not`, whose point is where the goal is *not*).
fn goal_point(c: &ConditionDef) -> Option<&[f64]> {
    match c {
        ConditionDef::Near { point, .. } => Some(point),
        ConditionDef::Ever(inner) => goal_point(inner),
        ConditionDef::Any(cs) | ConditionDef::All(cs) => cs.iter().find_map(goal_point),
        _ => None,
    }
}

/// Puts `s` on the network: an existing point within `tol_m`, else the foot of `s` on the
/// nearest tube, splitting it. Returns the vertex index, or `None` for an empty network.
fn attach(net: &mut SlotDef, s: &[f64], tol_m: f64) -> Option<usize> {
    let near_point = (0..net.points.len())
        .map(|i| (i, net.distance_m(&net.points[i], s)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    if let Some((i, d)) = near_point {
        if d <= tol_m {
            return Some(i);
        }
    }
    let (t, par, _) = (0..net.tubes.len())
        .filter_map(|t| net.project_on_tube(t, s).map(|(par, d)| (t, par, d)))
        .min_by(|a, b| a.2.total_cmp(&b.2))?;
    let (a, b) = net.tubes[t];
    let foot: Vec<f64> = net.points[a]
        .iter()
        .zip(&net.points[b])
        .map(|(x, y)| x + par * (y - x))
        .collect();
    for end in [a, b] {
        if net.distance_m(&net.points[end], &foot) <= tol_m {
            return Some(end);
        }
    }
    let v = net.points.len();
    net.points.push(foot);
    net.tubes[t] = (a, v);
    net.tubes.push((v, b));
    Some(v)
}

/// Whether the segment a–b passes through the blocked half-ball
/// {s : normal · (s − at) > 0, |s − at| ≤ radius} of a barrier (metric coordinates).
fn cuts(net: &SlotDef, a: &[f64], b: &[f64], at: &[f64], normal: &[f64], radius_m: f64) -> bool {
    let k = a.len().min(b.len()).min(at.len()).min(normal.len());
    let side = |p: &[f64]| -> f64 {
        (0..k)
            .map(|i| normal[i] * (p[i] - at[i]) * net.scale_m(i))
            .sum()
    };
    let (fa, fb) = (side(a), side(b));
    // Clip the segment to the open positive side.
    let (t0, t1) = match (fa > 0.0, fb > 0.0) {
        (true, true) => (0.0, 1.0),
        (false, false) => return false,
        (true, false) => (0.0, fa / (fa - fb)),
        (false, true) => (fa / (fa - fb), 1.0),
    };
    let lerp = |t: f64| -> Vec<f64> { (0..k).map(|i| a[i] + t * (b[i] - a[i])).collect() };
    segment_distance_m(net, &lerp(t0), &lerp(t1), at) <= radius_m
}

/// Distance in m from `p` to the segment a–b (metric coordinates of `net`).
fn segment_distance_m(net: &SlotDef, a: &[f64], b: &[f64], p: &[f64]) -> f64 {
    let k = a.len().min(b.len()).min(p.len());
    let (mut ab2, mut ap_ab) = (0.0, 0.0);
    for i in 0..k {
        let ab = (b[i] - a[i]) * net.scale_m(i);
        ab2 += ab * ab;
        ap_ab += (p[i] - a[i]) * net.scale_m(i) * ab;
    }
    let t = if ab2 > 0.0 {
        (ap_ab / ab2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let foot: Vec<f64> = (0..k).map(|i| a[i] + t * (b[i] - a[i])).collect();
    net.distance_m(&foot, p)
}

fn slot_truth(world: &WorldDef, slot: &SlotDef) -> Truth {
    let mut net = slot.clone();
    let tol = world.explore.node_tolerance_m;
    let start_s = slot.slot_of_pose(&world.start);
    let Some(start) = attach(&mut net, &start_s, tol) else {
        return Truth {
            nodes: vec![TruthNode {
                name: "start".to_string(),
                position_m: world.start.position_m,
                slot: start_s,
                joints: Vec::new(),
                kind: NodeKind::Start,
            }],
            edges: Vec::new(),
        };
    };
    let split_start = start >= slot.points.len();
    let goal = goal_point(&world.goal).and_then(|g| attach(&mut net, g, tol));
    let goal = goal.filter(|&g| g != start);

    let nv = net.points.len();
    let mut adj: Vec<Vec<(usize, usize)>> = vec![Vec::new(); nv];
    for (t, &(a, b)) in net.tubes.iter().enumerate() {
        if a < nv && b < nv {
            adj[a].push((b, t));
            adj[b].push((a, t));
        }
    }
    let min_turn = match slot.corners {
        CornerStyle::Square => SQUARE_CORNER_MIN_TURN_RAD,
        CornerStyle::Round => ROUND_CORNER_MIN_TURN_RAD,
    };
    let is_corner = |v: usize| -> bool {
        let [(u1, _), (u2, _)] = adj[v][..] else {
            return false;
        };
        let d = |u: usize| -> Vec<f64> {
            (0..net.points[v].len())
                .map(|i| (net.points[u][i] - net.points[v][i]) * net.scale_m(i))
                .collect()
        };
        let (d1, d2) = (d(u1), d(u2));
        let dot: f64 = d1.iter().zip(&d2).map(|(x, y)| x * y).sum();
        let n1 = d1.iter().map(|x| x * x).sum::<f64>().sqrt();
        let n2 = d2.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n1 == 0.0 || n2 == 0.0 {
            return false;
        }
        // Straight through means the two directions are opposite: cos(angle) = −1.
        dot / (n1 * n2) > -min_turn.cos()
    };
    let is_node: Vec<bool> = (0..nv)
        .map(|v| v == start || Some(v) == goal || adj[v].len() != 2 || is_corner(v))
        .collect();

    // Node order: start, goal, then the other nodes by point index (deterministic).
    let mut order = vec![start];
    order.extend(goal);
    order.extend((0..nv).filter(|&v| is_node[v] && v != start && Some(v) != goal));
    let mut node_of = vec![usize::MAX; nv];
    for (id, &v) in order.iter().enumerate() {
        node_of[v] = id;
    }
    let nodes: Vec<TruthNode> = order
        .iter()
        .map(|&v| {
            let s = net.points[v].clone();
            let kind = if v == start {
                NodeKind::Start
            } else if Some(v) == goal {
                NodeKind::Target
            } else {
                NodeKind::from_ways_on(adj[v].len().saturating_sub(1))
            };
            let name = if v == start && split_start {
                "start".to_string()
            } else if v >= slot.points.len() {
                "goal".to_string()
            } else {
                format!("p{v}")
            };
            TruthNode {
                name,
                position_m: slot.pose_of_slot(&world.start, &s).position_m,
                slot: s,
                joints: Vec::new(),
                kind,
            }
        })
        .collect();

    // Which tubes each barrier cuts.
    let barriers: Vec<(&str, &[f64], &[f64], f64)> = world
        .gates
        .iter()
        .filter_map(|g| match &g.block {
            BlockDef::Barrier {
                at,
                normal,
                radius_m,
            } => Some((g.name.as_str(), at.as_slice(), normal.as_slice(), *radius_m)),
            _ => None,
        })
        .collect();
    let tube_gate: Vec<Option<&str>> = net
        .tubes
        .iter()
        .map(|&(a, b)| {
            barriers
                .iter()
                .find(|(_, at, n, r)| cuts(&net, &net.points[a], &net.points[b], at, n, *r))
                .map(|(name, ..)| *name)
        })
        .collect();

    // Walk from every node along every tube to the next node: each edge is found once from
    // each end, which gives both directions.
    let mut edges = Vec::new();
    for &u in &order {
        for &(first, t0) in &adj[u] {
            let (mut prev, mut cur, mut tube) = (u, first, t0);
            let mut length = net.distance_m(&net.points[prev], &net.points[cur]);
            let mut gate = tube_gate[tube];
            // A chain of degree-2 points ends at a node within nv steps on a valid network.
            let mut steps = 0;
            while !is_node[cur] && steps < nv {
                let Some(&(next, t)) = adj[cur].iter().find(|&&(_, t)| t != tube) else {
                    break;
                };
                prev = cur;
                cur = next;
                tube = t;
                length += net.distance_m(&net.points[prev], &net.points[cur]);
                gate = gate.or(tube_gate[tube]);
                steps += 1;
            }
            if is_node[cur] {
                edges.push(TruthEdge {
                    from: node_of[u],
                    to: node_of[cur],
                    length_m: length,
                    gate: gate.map(str::to_string),
                });
            }
        }
    }
    sort_edges(&mut edges);
    Truth { nodes, edges }
}

/// Robot time of one tour of a world's ground truth, in s: every edge of [`ground_truth`]
/// travelled once at `speed_m_per_s` (a slot's tubes once each way; a chain's `truth`
/// edges as the file lists them), and never less than [`MIN_TOUR_S`], so that a world whose
/// truth has no edges (a held chain without a `truth` section) still gets a tour's worth.
///
/// It measures a world's size in robot time, and the CLI's default budgets are multiples
/// of it (20 tours for `explore`; see `contex explore --help`). It sets how long a run may
/// take, never what the run does.
///
/// ```
/// use contex::world::resolve_world;
/// use contex::world::truth::{ground_truth, tour_bound_s};
/// let (world, _) = resolve_world("maze").unwrap();
/// let metres: f64 = ground_truth(&world).edges.iter().map(|e| e.length_m).sum();
/// assert!((tour_bound_s(&world, 0.05) - metres / 0.05).abs() < 1e-9);
/// ```
pub fn tour_bound_s(world: &WorldDef, speed_m_per_s: f64) -> f64 {
    let metres: f64 = ground_truth(world)
        .edges
        .iter()
        .map(|e| e.length_m)
        .filter(|l| l.is_finite())
        .sum();
    let t = metres / speed_m_per_s;
    if t.is_finite() {
        t.max(MIN_TOUR_S)
    } else {
        MIN_TOUR_S
    }
}

/// The shortest tour [`tour_bound_s`] gives, in s (10 s of robot time).
pub const MIN_TOUR_S: f64 = 10.0;

/// What `contex world check --json` prints: the world, its size and its ground truth.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorldSummary {
    /// The world's name.
    pub world: String,
    /// Where it came from: a file path or `builtin:NAME`.
    pub origin: String,
    /// `Slot` or `Chain`.
    pub mechanism: String,
    /// The slot coordinates (`X`, `RotZ`, …), or the joint names of a chain.
    pub coords: Vec<String>,
    /// Number of tubes (0 for a chain).
    pub tubes: usize,
    /// Number of centre-line points (0 for a chain).
    pub points: usize,
    /// The ground-truth nodes.
    pub nodes: Vec<SummaryNode>,
    /// The ground-truth edges, both directions.
    pub edges: Vec<SummaryEdge>,
}

/// A node in a [`WorldSummary`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SummaryNode {
    /// Index in the truth.
    pub id: usize,
    /// Name.
    pub name: String,
    /// Kind.
    pub kind: NodeKind,
    /// TCP position in m.
    pub position_m: [f64; 3],
}

/// An edge in a [`WorldSummary`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SummaryEdge {
    /// Node it leaves.
    pub from: usize,
    /// Node it reaches.
    pub to: usize,
    /// Length in m.
    pub length_m: f64,
    /// Gate that can block it.
    pub gate: Option<String>,
}

/// The summary of a world and its truth; `origin` is where the world came from.
pub fn summary(world: &WorldDef, origin: &str, truth: &Truth) -> WorldSummary {
    let (mechanism, coords, tubes, points) = match &world.mechanism {
        MechanismDef::Slot(s) => (
            "Slot",
            s.coords.iter().map(|c| format!("{c:?}")).collect(),
            s.tubes.len(),
            s.points.len(),
        ),
        MechanismDef::Chain(c) => (
            "Chain",
            c.joints.iter().map(|j| j.name.clone()).collect(),
            0,
            0,
        ),
    };
    WorldSummary {
        world: world.name.clone(),
        origin: origin.to_string(),
        mechanism: mechanism.to_string(),
        coords,
        tubes,
        points,
        nodes: truth
            .nodes
            .iter()
            .enumerate()
            .map(|(id, n)| SummaryNode {
                id,
                name: n.name.clone(),
                kind: n.kind,
                position_m: n.position_m,
            })
            .collect(),
        edges: truth
            .edges
            .iter()
            .map(|e| SummaryEdge {
                from: e.from,
                to: e.to,
                length_m: e.length_m,
                gate: e.gate.clone(),
            })
            .collect(),
    }
}

impl fmt::Display for WorldSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "world {} ({}): {} in [{}]",
            self.world,
            self.origin,
            self.mechanism,
            self.coords.join(", ")
        )?;
        if self.mechanism == "Slot" {
            write!(f, ", {} points, {} tubes", self.points, self.tubes)?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "ground truth: {} nodes, {} edges (each direction counted)",
            self.nodes.len(),
            self.edges.len()
        )?;
        for n in &self.nodes {
            let [x, y, z] = n.position_m;
            writeln!(
                f,
                "  node {:>3}  {:<9} {:<12} ({x:.4}, {y:.4}, {z:.4}) m",
                n.id,
                format!("{:?}", n.kind),
                n.name
            )?;
        }
        for e in &self.edges {
            write!(f, "  edge {:>3} -> {:<3} {:.4} m", e.from, e.to, e.length_m)?;
            if let Some(g) = &e.gate {
                write!(f, "  gated by `{g}`")?;
            }
            writeln!(f)?;
        }
        Ok(())
    }
}
