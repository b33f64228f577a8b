//! Graph topology discovery by wall-following (Simonič 2024, Algorithm 1).
//!
//! The robot explores with constraint-space-following passes. From the node closest to the
//! start (by recorded route length) that still has an unexamined (search direction, probing
//! wrench) pair, it tries that pair: if motion is possible it follows the constraint with the
//! probing wrench applied and records the path. A pass stops where motion cannot continue, at
//! the goal, on reaching an existing node, or where it rejoins an earlier path (a junction seen
//! from a side branch); where it diverges from an earlier path (a junction seen from the shared
//! corridor) a node is created and the pass goes on. A pair that gives no motion removes the
//! direction from that node. When no pair is left, the recorded passes are cut at every node
//! they pass into node-to-node edges.
//!
//! **States.** A node is a state s_k = (place, the κ places visited before it) (Simonič 2024,
//! Eq. 10); a place is a pose cluster of radius `node_tolerance_m`. With κ = 0 a node is a
//! place; with κ ≥ 1 the same place reached from different places is a different node, which
//! separates hidden states such as a lock that was released by an earlier motion.
//!
//! **Moving between nodes.** To start a pass from a node the plant is reset to the start and
//! the passes of the node's route are followed again, each stopped where it reached the next
//! place of the route, so the robot arrives with the same history. Only [`Plant`] is used.
//!
//! **Stop-and-probe** (the earlier strategy, for comparison): every pass advances at most
//! `probe_step_m` and then stops, so that the next pass probes all directions from there; a
//! step that stalls sooner, even less than a node tolerance on, ends at a place of its own.

use std::collections::HashMap;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::control::{follow, CsfConfig, FollowError, ObserverAction, PathSample, StopReason};
use crate::math::{Pose, Vec3};
use crate::spec::{Direction, Probe};
use crate::world::Plant;

mod monitor;
mod record;
mod rules;
mod stop_probe;
#[cfg(test)]
mod tests;
mod tour;

pub use rules::DiscoveryRules;

/// Which exploration strategy to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Strategy {
    /// Wall-following passes with probing wrenches, one pass per (node, direction, probe),
    /// each stopped at the first known place or earlier path it meets.
    #[default]
    WallFollow,
    /// Algorithm 1's iterations as a hand-on-wall tour (Simonič 2024, lines 8–16): each
    /// follows the constraint through known nodes, turns back at dead ends and ends where a
    /// loop closes (see `discover/tour.rs`). Planar translation slots with κ = 0.
    Tour,
    /// The earlier stop-and-probe search: short steps, probing all directions after each.
    StopAndProbe,
    /// Stop-and-probe as Simonič 2024 compares wall-following with (its ref. [7]): steps of
    /// `probe_step_m`, and after each the directions across probed at rest (see
    /// `discover/stop_probe.rs`). Planar translation slots with κ = 0, like the tour; the
    /// baseline of the robot-time comparison, not yet exact on every maze.
    ProbeAtRest,
}

/// Which node with an untried (direction, probe) pair discovery goes to next.
///
/// Either way the robot gets there by the cheapest chain of recorded passes, from where it
/// is or from the start after a reset (a reset costs no robot time in the simulator).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Order {
    /// The node nearest to the robot along recorded passes (resets included): exploration
    /// moves on from where it is, so robot time grows with the graph, not with the graph
    /// times its depth.
    #[default]
    Nearest,
    /// The node closest to the start, as Algorithm 1 reads (Simonič 2024): breadth-first,
    /// each node reached by replaying its route from the start.
    FromStart,
}

/// Settings of the discovery.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DiscoveryConfig {
    /// Search directions tried from every node.
    pub directions: Vec<Direction>,
    /// Probing wrenches tried in every direction.
    pub probes: Vec<Probe>,
    /// History length κ of the states (Eq. 10). Default 0.
    pub kappa: usize,
    /// Two poses closer than this are the same place, in m (rotations as arc length on the
    /// controller's lever). Default 0.02.
    pub node_tolerance_m: f64,
    /// A sample closer than this to an earlier pass is on that pass, in m. Default 0.006
    /// (three times a groove's 2 mm play).
    pub path_tolerance_m: f64,
    /// Stop-and-probe step length, in m; longer than the node tolerance so that steps make
    /// distinct places. Default 0.05.
    pub probe_step_m: f64,
    /// Explicit (direction, probe) pairs; when not empty they replace the product of
    /// `directions` and `probes`. Default empty.
    pub pairs: Vec<(Direction, Probe)>,
    /// Leave the search directions of target nodes untried (default `false`).
    pub stop_at_target: bool,
    /// Which node to explore next.
    pub order: Order,
    /// The strategy.
    pub strategy: Strategy,
    /// Most passes before discovery gives up (a bound against endless exploration). Default
    /// 100 000 (a 40x40 maze needs about 9000).
    pub max_passes: usize,
    /// How often a direction that gives no motion is tried, each time after a fresh replay of
    /// the node's route (a new episode, so hidden state drawn per episode is drawn again),
    /// before it counts as impossible; a route replay that misses its node is tried
    /// `max(3, 2 · attempts)` times. Default 1 (worlds without random hidden state).
    pub attempts: usize,
    /// Move every place to the centre of the corridors that meet there once exploration is
    /// over ([`Run::centre_places`]), so that a replayed edge sets off from inside a
    /// crossing rather than from the corner where discovery turned. Default `true`; off for
    /// a held joint chain ([`DiscoveryConfig::for_world`]), whose limits and springs are no
    /// corridor walls.
    pub centre_places: bool,
    /// Most robot time discovery may take, in s, route replays and probes included (a
    /// bound against endless exploration). Default 36 000 (ten hours).
    pub max_robot_time_s: f64,
    /// Most wall-clock time discovery may take, in s (`None`: no bound). A bound for the
    /// person waiting on a simulation; it makes the result depend on the machine, so it
    /// is off unless asked for.
    pub max_wall_time_s: Option<f64>,
    /// The thresholds of the tour ([`Strategy::Tour`]), as multiples of what the robot
    /// measures.
    pub rules: DiscoveryRules,
    /// The controller.
    pub csf: CsfConfig,
}

impl Default for DiscoveryConfig {
    fn default() -> Self {
        let e = crate::world::schema::ExploreDef::default();
        Self {
            directions: e.directions,
            probes: e.probes,
            kappa: e.kappa,
            node_tolerance_m: e.node_tolerance_m,
            path_tolerance_m: e.path_tolerance_m.unwrap_or(0.006),
            probe_step_m: 0.05,
            strategy: Strategy::WallFollow,
            max_passes: 100_000,
            attempts: e.attempts,
            pairs: e.pairs,
            stop_at_target: e.stop_at_target,
            order: Order::default(),
            centre_places: true,
            max_robot_time_s: 36_000.0,
            max_wall_time_s: None,
            rules: DiscoveryRules::default(),
            csf: CsfConfig::default(),
        }
    }
}

/// The CSF configuration a world suggests: its pinned binormal, the followed space from its
/// slot coordinates, how springs in a slot count against blocking, and a compliant wrist for a
/// held joint chain.
pub fn csf_config_for_world(world: &crate::world::schema::WorldDef) -> CsfConfig {
    let mut cfg = CsfConfig::default();
    cfg.frame.pin_binormal = world.explore.pinned_binormal;
    if let crate::world::schema::MechanismDef::Slot(slot) = &world.mechanism {
        let rot = slot.coords.iter().filter(|c| c.is_rotation()).count();
        cfg.space = match (rot, slot.coords.len() - rot) {
            (0, _) => crate::control::FollowSpace::Translation,
            (_, 0) => crate::control::FollowSpace::Rotation,
            _ => crate::control::FollowSpace::Mixed,
        };
        cfg.setpoint.lever_m_per_rad = slot.lever_m;
        if cfg.space == crate::control::FollowSpace::Mixed {
            // One translation and one rotation (a bayonet in z and about z): probe within
            // their plane, and meet rotation and translation with one impedance on the lever.
            if let [a, b] = slot.coords.as_slice() {
                let along = |c: crate::spec::Coord| Direction {
                    coord: c,
                    positive: true,
                };
                let (t, r) = if a.is_rotation() { (*b, *a) } else { (*a, *b) };
                cfg.frame.plane = Some([along(t), along(r)]);
            }
            cfg.impedance.lever_scaled_rotation = true;
        }
        // Springs along the way resist a motion that goes on: while the robot moves, that is
        // no wall. A bayonet's spring pushes it out all the way in, head-on against every
        // push inwards. On a gear lever's 3-D lanes a contact within 45° of head-on still
        // blocks while the robot moves (the creep into the return spring at a lane's end
        // counted as moving, and the pass traced round the end instead of stalling), and one
        // met at a slant does not: the lane's ceiling, met 27° off its plane after the return
        // spring lifted the lever, had frozen the tangent into it, and the pass ground along
        // the ceiling and stalled 9 mm short of the reverse lane.
        cfg.tangent.blocked_only_at_standstill = !slot.springs.is_empty();
        if cfg.space == crate::control::FollowSpace::Translation && !slot.springs.is_empty() {
            cfg.tangent.blocked_while_advancing_angle_rad = std::f64::consts::FRAC_PI_4;
            // The return spring lifts the lever while it moves along the lane behind the
            // push-down: a tangent within 45° of the plane of a pinned binormal is kept in it.
            cfg.frame.plane_snap_rad = std::f64::consts::FRAC_PI_4;
        }
        // A return spring in the slot (a gear lever's push-down) resists the whole way: a start
        // that keeps moving is a start.
        cfg.stop.advance_against_resistance = !slot.springs.is_empty();
    }
    if let crate::world::schema::MechanismDef::Chain(_) = &world.mechanism {
        // The held handle turns the hand with it: a wrist held at its start orientation would
        // take the handle's torque (60 Nm/rad against a 1.5 Nm/rad return spring stops the
        // door's handle after 0.02 rad), so the wrist is left compliant and the grasp sets it.
        cfg.hold.stiffness_nm_per_rad = 0.0;
        // Return springs resist every motion of a chain: a start that keeps moving is a start.
        cfg.stop.advance_against_resistance = true;
    }
    cfg
}

impl DiscoveryConfig {
    /// The discovery configuration a world file suggests: its explore hints (directions,
    /// probes or explicit pairs, κ, tolerances, attempts) and [`csf_config_for_world`].
    pub fn for_world(world: &crate::world::schema::WorldDef) -> DiscoveryConfig {
        let e = &world.explore;
        DiscoveryConfig {
            directions: e.directions.clone(),
            probes: e.probes.clone(),
            kappa: e.kappa,
            node_tolerance_m: e.node_tolerance_m,
            path_tolerance_m: e
                .path_tolerance_m
                .unwrap_or(DiscoveryConfig::default().path_tolerance_m),
            attempts: e.attempts,
            pairs: e.pairs.clone(),
            stop_at_target: e.stop_at_target,
            centre_places: !matches!(
                world.mechanism,
                crate::world::schema::MechanismDef::Chain(_)
            ),
            csf: csf_config_for_world(world),
            ..DiscoveryConfig::default()
        }
    }

    /// The (direction, probe) pairs tried from every node, in order: `pairs` if given, else
    /// every direction with every probe.
    pub fn search_pairs(&self) -> Vec<(Direction, Probe)> {
        if !self.pairs.is_empty() {
            return self.pairs.clone();
        }
        self.directions
            .iter()
            .flat_map(|d| self.probes.iter().map(move |p| (*d, *p)))
            .collect()
    }
}

/// Why discovery failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DiscoveryError {
    /// A pass could not run.
    #[error("pass {pass}: {source}")]
    Follow {
        /// Index of the pass.
        pass: usize,
        /// What went wrong.
        source: FollowError,
    },
    /// Exploration did not finish within the pass budget.
    #[error("discovery did not finish within {max_passes} passes ({nodes} nodes so far)")]
    PassBudget {
        /// The budget.
        max_passes: usize,
        /// Nodes found so far.
        nodes: usize,
    },
    /// Exploration did not finish within the robot-time budget.
    #[error(
        "discovery did not finish within {max_robot_time_s} s of robot time ({nodes} nodes so far)"
    )]
    RobotTimeBudget {
        /// The budget, in s.
        max_robot_time_s: f64,
        /// Nodes found so far.
        nodes: usize,
    },
    /// Exploration did not finish within the wall-clock budget.
    #[error(
        "discovery did not finish within {max_wall_time_s} s of wall-clock time ({nodes} nodes so far)"
    )]
    WallTimeBudget {
        /// The budget, in s.
        max_wall_time_s: f64,
        /// Nodes found so far.
        nodes: usize,
    },
    /// Moving back to a node along its route did not arrive there.
    #[error("could not return to node {node}: the route replay stopped {distance_m:.4} m away")]
    Lost {
        /// The node.
        node: usize,
        /// Where the replay ended, as distance from the node's place.
        distance_m: f64,
    },
    /// The configuration is unusable.
    #[error("discovery configuration: {0}")]
    Config(String),
    /// An edge's path could not be fitted as a CDMP.
    #[error("edge {from} -> {to}: {source}")]
    Fit {
        /// Start node.
        from: usize,
        /// End node.
        to: usize,
        /// What went wrong.
        source: crate::dmp::DmpError,
    },
    /// The task graph rejected a node or edge.
    #[error(transparent)]
    Graph(#[from] super::GraphError),
}

/// Status of one (direction, probe) pair at a node.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum PairStatus {
    /// Not tried yet.
    Untried,
    /// Tried; motion was possible.
    Examined,
    /// Tried; no motion was possible in that direction.
    Impossible,
}

/// A discovered place: a cluster of poses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Place {
    /// The pose where the place was first found.
    pub pose: Pose,
    /// `true` if the goal signal was on there.
    pub goal: bool,
    /// Per position coordinate (x, y, z), whether the place was moved to the centre between
    /// two walls felt across it ([`DiscoveryConfig::centre_places`]).
    #[serde(default)]
    pub centred: [bool; 3],
}

/// A discovered state: a place and the κ places before it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiscoveredNode {
    /// Index into [`Discovery::places`].
    pub place: usize,
    /// The κ previous places, most recent first (shorter near the start).
    pub history: Vec<usize>,
    /// The passes that lead here from the start: (pass index, place index where it stopped).
    pub route: Vec<usize>,
    /// Length of the route in m.
    pub route_length_m: f64,
    /// Status per (direction, probe) pair, in the order of the config's lists.
    pub pairs: Vec<PairStatus>,
}

/// One recorded pass.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pass {
    /// Node the pass started from.
    pub from: usize,
    /// Search direction.
    pub direction: Direction,
    /// Probing wrench.
    pub probe: Probe,
    /// Why it ended.
    pub reason: StopReason,
    /// Node where it ended.
    pub to: usize,
    /// Sampled poses with their times (s, since the pass started).
    pub poses: Vec<(f64, Pose)>,
}

/// A node-to-node edge cut from a pass.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiscoveredEdge {
    /// Start node.
    pub from: usize,
    /// End node.
    pub to: usize,
    /// Direction of the pass it was cut from.
    pub direction: Direction,
    /// Probe of the pass it was cut from.
    pub probe: Probe,
    /// The pass it was cut from.
    pub pass: usize,
    /// The path (times from the edge's start, in s).
    pub path: Vec<(f64, Pose)>,
    /// Path length in m.
    pub length_m: f64,
    /// Duration in s.
    pub duration_s: f64,
}

/// Discovery statistics.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DiscoveryStats {
    /// Passes run (including route replays).
    pub passes: usize,
    /// Exploring passes (without route replays).
    pub exploring_passes: usize,
    /// Simulated robot time in s, route replays included.
    pub robot_time_s: f64,
    /// Path length travelled in m, route replays included.
    pub path_length_m: f64,
    /// Wall-clock time in ms.
    pub wall_time_ms: f64,
    /// Iterations of the tour (Algorithm 1; 0 for the other strategies).
    #[serde(default)]
    pub iterations: usize,
    /// Directions probed at rest at nodes ([`Strategy::Tour`]).
    #[serde(default)]
    pub rest_probes: usize,
    /// The play measured between opposite walls, in m (0 if none was measured).
    #[serde(default)]
    pub play_m: f64,
}

/// The result of a discovery.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Discovery {
    /// κ used.
    pub kappa: usize,
    /// The search directions.
    pub directions: Vec<Direction>,
    /// The probing wrenches.
    pub probes: Vec<Probe>,
    /// The (direction, probe) pairs tried from every node; a node's `pairs` are indexed in
    /// this order ([`DiscoveryConfig::search_pairs`]).
    pub search_pairs: Vec<(Direction, Probe)>,
    /// Lever in m that turned rotations into distances when matching places.
    pub lever_m: f64,
    /// Places found.
    pub places: Vec<Place>,
    /// States (graph nodes); node 0 is the start.
    pub nodes: Vec<DiscoveredNode>,
    /// Recorded passes.
    pub passes: Vec<Pass>,
    /// Edges cut from the passes; one per (from, to) pair, the first found. Cut at the
    /// places as found; `places` holds them centred afterwards ([`DiscoveryConfig::centre_places`]).
    pub edges: Vec<DiscoveredEdge>,
    /// Statistics.
    pub stats: DiscoveryStats,
    /// Whether the places were centred once exploration was over
    /// ([`DiscoveryConfig::centre_places`]); only then does [`Discovery::to_task_graph`] move
    /// the edges' paths onto the line between their nodes.
    #[serde(default)]
    pub places_centred: bool,
}

impl Discovery {
    /// The discovered graph as a [`TaskGraph`](super::TaskGraph): one node per state (with
    /// its κ previous place poses, Eq. 10, and its search table), one edge per node pair with
    /// its path fitted as a CDMP (Eq. 11), targets where the goal signal was on, and the
    /// discovery statistics. An edge's fitted path is its cut path moved across onto the line
    /// between its nodes' poses and led in from its tail's pose (`centre_path`, `lead_in`);
    /// [`DiscoveredEdge::path`] keeps the path as recorded.
    pub fn to_task_graph(
        &self,
        world: super::WorldId,
        dmp: &crate::dmp::DmpConfig,
        keep_paths: bool,
    ) -> Result<super::TaskGraph, DiscoveryError> {
        let (search_pairs, lever_m) = (&self.search_pairs, self.lever_m);
        use super::{
            GraphConfig, NodeState, SearchEntry, SearchStatus, SearchTable, TaskEdge, TaskGraph,
        };
        let kappa = self.kappa;
        let state = |n: &DiscoveredNode| {
            let pose = self.places[n.place].pose;
            let recent: Vec<Pose> = n.history.iter().map(|&p| self.places[p].pose).collect();
            NodeState::padded(pose, &recent, kappa)
        };
        let search = |n: &DiscoveredNode| {
            SearchTable::from_entries(n.pairs.iter().enumerate().map(|(i, st)| SearchEntry {
                direction: search_pairs[i].0,
                probe: search_pairs[i].1,
                status: match st {
                    PairStatus::Untried => SearchStatus::Untried,
                    PairStatus::Examined => SearchStatus::Examined,
                    PairStatus::Impossible => SearchStatus::Impossible,
                },
            }))
        };
        let config = GraphConfig {
            world,
            kappa,
            lever_m,
        };
        let mut g = TaskGraph::new(config, state(&self.nodes[0]), search(&self.nodes[0]))?;
        let mut ids = vec![g.start()];
        for n in &self.nodes[1..] {
            ids.push(g.add_node(state(n), search(n))?);
        }
        for (i, n) in self.nodes.iter().enumerate() {
            if self.places[n.place].goal {
                g.set_target(ids[i], true)?;
            }
        }
        for e in &self.edges {
            let tail = &self.places[self.nodes[e.from].place];
            let head = &self.places[self.nodes[e.to].place];
            let path = edge_trajectory(&e.path, (tail, head), self.places_centred, lever_m);
            let edge = TaskEdge::from_path(path, e.direction, e.probe, dmp, lever_m, keep_paths)
                .map_err(|source| DiscoveryError::Fit {
                    from: e.from,
                    to: e.to,
                    source,
                })?;
            g.add_edge(ids[e.from], ids[e.to], edge)?;
        }
        g.statistics = super::Statistics {
            passes: self.stats.passes as u32,
            robot_time_s: self.stats.robot_time_s,
            path_length_m: self.stats.path_length_m,
            nodes: self.nodes.len() as u32,
            edges: self.edges.len() as u32,
            wall_clock_ms: self.stats.wall_time_ms as u64,
        };
        Ok(g)
    }
}

/// An edge path as a trajectory a DMP can be fitted to: at least three samples with strictly
/// increasing times (a very short edge is interpolated between its ends); if `centred`
/// (the places were centred), moved across onto the line between its nodes' poses `tail`
/// and `head` and led in from `tail` ([`centre_path`], [`lead_in`]).
fn edge_trajectory(
    path: &[(f64, Pose)],
    (tail, head): (&Place, &Place),
    centred: bool,
    lever_m: f64,
) -> crate::dmp::PoseTrajectory {
    let mut times = Vec::with_capacity(path.len().max(3));
    let mut poses = Vec::with_capacity(path.len().max(3));
    for (t, p) in path {
        if times.last().is_none_or(|last| t > last) {
            times.push(*t);
            poses.push(*p);
        }
    }
    if times.len() < 3 {
        let a = path.first().map_or(Pose::IDENTITY, |p| p.1);
        let b = path.last().map_or(a, |p| p.1);
        let dt = (path.last().map_or(0.0, |p| p.0) - path.first().map_or(0.0, |p| p.0)).max(0.02);
        times = vec![0.0, dt / 2.0, dt];
        poses = (0..3)
            .map(|k| Pose {
                position_m: a.position_m.lerp(&b.position_m, k as f64 / 2.0),
                orientation: a.orientation.slerp(&b.orientation, k as f64 / 2.0),
            })
            .collect();
    }
    if centred {
        centre_path(
            &mut poses,
            (&tail.pose, tail.centred),
            (&head.pose, head.centred),
        );
        lead_in(&mut times, &mut poses, &tail.pose, lever_m);
    }
    crate::dmp::PoseTrajectory {
        times_s: times,
        poses,
    }
}

/// A gap between an edge's tail pose and its first sample below this is no gap, in m (lever
/// metric).
const LEAD_IN_MIN_M: f64 = 0.001;

/// How far along a cut path its initial (final) direction is measured, in m: the chord from
/// its first (last) sample to the first (last) one this far from it ([`centre_path`]).
const PATH_DIRECTION_M: f64 = 0.005;

/// The unit chord from `poses[0]` to the first of `poses` at least [`PATH_DIRECTION_M`]
/// from it, if any.
fn initial_direction<'a>(mut poses: impl Iterator<Item = &'a Pose>) -> Option<Vec3> {
    let first = poses.next()?.position_m;
    poses
        .map(|p| p.position_m - first)
        .find(|d| d.norm() >= PATH_DIRECTION_M)
        .map(|d| d.normalize())
}

/// Move a cut path across its direction so that it runs between its nodes' poses: at its
/// start by the part of `tail − first sample` across the path's initial direction, at its end
/// by the part of `head − last sample` across its final direction, each only in the
/// coordinates in which that node was centred ([`Place::centred`]), and in between by the
/// blend of the two in proportion to the arc length.
///
/// A pass runs pressed against a wall by its probing wrench, and in a crossing it turns at
/// the inner corner, while the nodes sit at the crossings' centres ([`Run::centre_places`]).
/// Replayed as recorded (compliant across its path, without the probe), an edge that sets off
/// from the centre towards that corner points its tangent at the wall beside the branch's
/// mouth, and a centring spring beside it (the gearbox's 2 N) does the rest: the replay
/// stalled at the mouth. Moved onto the line of the nodes, the path leaves the crossing along
/// the branch and keeps its recorded shape. A path too short to show a direction is not
/// moved at that end.
fn centre_path(
    poses: &mut [Pose],
    (tail, tail_centred): (&Pose, [bool; 3]),
    (head, head_centred): (&Pose, [bool; 3]),
) {
    let (Some(first), Some(last)) = (poses.first().copied(), poses.last().copied()) else {
        return;
    };
    // Only along the coordinates in which the node was centred: elsewhere its pose is where
    // a pass found it (a corner's stall point in a branch's mouth), no better than the path.
    let across = |gap: Vec3, u: Option<Vec3>, centred: [bool; 3]| {
        let mut v = u.map_or(Vec3::zeros(), |u| gap - u * gap.dot(&u));
        for (k, c) in centred.iter().enumerate() {
            if !c {
                v[k] = 0.0;
            }
        }
        v
    };
    let start = across(
        tail.position_m - first.position_m,
        initial_direction(poses.iter()),
        tail_centred,
    );
    let end = across(
        head.position_m - last.position_m,
        initial_direction(poses.iter().rev()).map(|u| -u),
        head_centred,
    );
    if start.norm() < LEAD_IN_MIN_M && end.norm() < LEAD_IN_MIN_M {
        return;
    }
    let total_m: f64 = poses
        .windows(2)
        .map(|w| (w[1].position_m - w[0].position_m).norm())
        .sum();
    let mut s_m = 0.0;
    let mut previous = first.position_m;
    for p in poses.iter_mut() {
        s_m += (p.position_m - previous).norm();
        previous = p.position_m;
        let f = if total_m > 0.0 { s_m / total_m } else { 0.0 };
        p.position_m += start.lerp(&end, f);
    }
}

/// Start a cut path at its tail node's pose: a straight lead-in from `tail` to the first
/// sample ([`centre_path`] has put it abeam of the tail along the path), sampled at the
/// path's own interval and travelled at its mean speed, put before it. A pass is cut at its
/// sample nearest to the node, a few mm from it in a crossing.
fn lead_in(times: &mut Vec<f64>, poses: &mut Vec<Pose>, tail: &Pose, lever_m: f64) {
    let (Some(&first), Some(&t0)) = (poses.first(), times.first()) else {
        return;
    };
    let gap_m = pose_distance(tail, &first, lever_m);
    if gap_m < LEAD_IN_MIN_M || times.len() < 2 {
        return;
    }
    let duration_s = times[times.len() - 1] - t0;
    let length_m: f64 = poses
        .windows(2)
        .map(|w| pose_distance(&w[0], &w[1], lever_m))
        .sum();
    // A path that hardly moved (a recorded standstill) is led in at the CSF set-point's
    // default speed.
    let speed_m_per_s = if duration_s > 0.0 && length_m > LEAD_IN_MIN_M {
        length_m / duration_s
    } else {
        0.05
    };
    let lead_s = gap_m / speed_m_per_s;
    let interval_s = times[1] - t0;
    let steps = (lead_s / interval_s).ceil().max(1.0) as usize;
    let mut t = Vec::with_capacity(times.len() + steps);
    let mut p = Vec::with_capacity(times.len() + steps);
    for j in 0..steps {
        let f = j as f64 / steps as f64;
        t.push(lead_s * f);
        p.push(Pose {
            position_m: tail.position_m.lerp(&first.position_m, f),
            orientation: tail.orientation.slerp(&first.orientation, f),
        });
    }
    t.extend(times.iter().map(|x| x - t0 + lead_s));
    p.append(poses);
    *times = t;
    *poses = p;
}

/// The signed world axis closest to a unit vector, if it is not zero.
fn nearest_direction(t: &Vec3) -> Option<Direction> {
    let (k, v) = t
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
    if *v == 0.0 {
        return None;
    }
    Some(Direction {
        coord: crate::spec::Coord::ALL[k],
        positive: *v > 0.0,
    })
}

/// Pose distance: position plus rotation angle as arc length on `lever_m`.
fn pose_distance(a: &Pose, b: &Pose, lever_m: f64) -> f64 {
    let dp = (a.position_m - b.position_m).norm();
    let da = a.orientation.angle_to(&b.orientation) * lever_m;
    (dp * dp + da * da).sqrt()
}

/// The centre of the corridors that meet at `p` ([`Run::centre_places`]): per coordinate k,
/// the midpoint of the mean k of the `samples` (position, translational tangent, measured
/// contact force in N) on the low wall and of those on the high wall, where both were felt
/// and the midpoint is within `radius_m` of `p`; else `p`'s k. Samples count that lie within
/// `radius_m` of `p`, move across k (tangent within [`CORRIDOR_MAX_ANGLE_RAD`] of the plane
/// normal to k) and are pressed along ±k by at least `min_force_n` (the force points away
/// from the wall: + on the low wall).
fn centred_position(
    p: &Vec3,
    samples: impl Iterator<Item = (Vec3, Vec3, Vec3)>,
    radius_m: f64,
    min_force_n: f64,
) -> (Vec3, [bool; 3]) {
    let max_across = CORRIDOR_MAX_ANGLE_RAD.sin();
    // Per coordinate: (sum, count) on the low wall and on the high wall.
    let mut sides = [[(0.0f64, 0usize); 2]; 3];
    for (q, t, f) in samples {
        let norm = t.norm();
        if norm < 0.5 || (q - p).norm() >= radius_m {
            continue;
        }
        for (k, side) in sides.iter_mut().enumerate() {
            if t[k].abs() > max_across * norm {
                continue;
            }
            let wall = if f[k] >= min_force_n {
                0
            } else if f[k] <= -min_force_n {
                1
            } else {
                continue;
            };
            side[wall].0 += q[k];
            side[wall].1 += 1;
        }
    }
    let mut centre = *p;
    let mut centred = [false; 3];
    for (k, [(lo_sum, lo_n), (hi_sum, hi_n)]) in sides.into_iter().enumerate() {
        if lo_n == 0 || hi_n == 0 {
            continue;
        }
        let c = 0.5 * (lo_sum / lo_n as f64 + hi_sum / hi_n as f64);
        if (c - p[k]).abs() < radius_m {
            centre[k] = c;
            centred[k] = true;
        }
    }
    (centre, centred)
}

/// Arrival at a place: within `radius_m`, at the closest approach — the first sample that has
/// come abeam of the place (the place no longer ahead along the tangent), that is
/// `ARRIVAL_SLACK_M` farther than the nearest one so far, or that is within `ARRIVAL_SNAP_M`.
///
/// The abeam rule matters in a groove: a robot pressed against one wall passes a junction place
/// a few mm to the side, and the slack rule alone would stop it only once it is `ARRIVAL_SLACK_M`
/// past the closest distance, several mm beyond the junction and outside a side branch's
/// opening.
#[derive(Clone, Copy, Debug)]
struct Approach {
    best_m: f64,
}

/// Largest angle between an earlier sample's tangent and a search direction for the sample to
/// count as moving along that direction's corridor ([`PathIndex::corridor_start`]).
const CORRIDOR_MAX_ANGLE_RAD: f64 = 0.35;
/// Largest angle between the tangents of a sample and an earlier pass's sample for the pass to
/// count as following that earlier pass there, forwards or backwards (40°).
const FOLLOW_MAX_ANGLE_RAD: f64 = 0.7;
/// Contact force across a corridor above which a sample counts as pressed against its wall,
/// in N (the probing force is 7 N).
const CORRIDOR_MIN_CONTACT_N: f64 = 2.0;

/// Least contact force across a corridor, as a share of the probing force, for a sample to
/// count as pressed against one of its walls when a place is centred ([`Run::centre_places`]):
/// half the probe, so that a centring spring's push (the gearbox's 2 N) alone is no wall.
const CENTRE_MIN_CONTACT_SHARE: f64 = 0.5;

/// Largest angle between a search direction and the way a pass has gone once it is half a
/// node tolerance from where it started, for the pass to count as moving in that direction
/// (45°; see [`leaves_along`]).
const START_MAX_ANGLE_RAD: f64 = std::f64::consts::FRAC_PI_4;

/// Whether a pass that has gone `moved` (from its first sample, in m; half a node tolerance
/// far) went in the search direction `heading` (a unit vector), within
/// [`START_MAX_ANGLE_RAD`]. Checked for translational directions in planar wall-following.
///
/// A place found where a pass stalled in a junction can lie beside the opening of one of its
/// corridors by more than the groove's play (a robot pressed into the far wall creeps along
/// it before it stalls). A pass into that corridor then crosses the play, is confirmed as
/// moving, meets the far wall and slides along it into a neighbouring corridor: it explores
/// that corridor again, and the one it was sent into is missed. Half a node tolerance
/// (10 mm) from its start such a pass has gone mostly across the direction (about 60° after
/// 5 mm of play); one that goes into the corridor has gone along it. Half a tolerance, not a
/// whole one, because a place can also lie up to about half a tolerance short of a corner
/// (where the goal signal came on, or a stall short of it), and a pass along the corridor
/// must not count as sideways because it turned at the corner. A pass that went sideways
/// found the direction not possible from its start, as if it had been blocked: a start
/// inside the corridor is tried ([`Run::corridor_start`]), and failing that the direction is
/// impossible from the node until a pass arrives there along it ([`Run::reopen_reverse`]).
fn leaves_along(moved: &Vec3, heading: &Vec3) -> bool {
    moved.dot(heading) >= START_MAX_ANGLE_RAD.cos() * moved.norm()
}

/// The motion that [`leaves_along`] compares with a search direction `heading` in planar
/// following (pinned binormal `pin`): for a direction in the plane only the part of `moved`
/// in the plane, because motion along the pin is no sideways slide into a neighbouring
/// corridor (a gear lever's return spring lifts it while it moves along the lane behind the
/// push-down); for a direction along the pin all of it (a start up from a lane's floor that
/// crosses the lane's height and goes on along the lane has found no way up).
fn planar_motion(moved: &Vec3, heading: &Vec3, pin: &Vec3) -> Vec3 {
    if heading.dot(pin).abs() < 0.5 {
        moved - pin * moved.dot(pin)
    } else {
        *moved
    }
}

/// The unit translational axis of a pinned binormal, if it is a translation.
fn pinned_axis(pin: Option<Direction>) -> Option<Vec3> {
    pin.filter(|d| !d.coord.is_rotation())
        .map(|d| d.linear_angular().0)
}

/// The way a pass arrived where it ended: the unit chord from its last sample at least
/// `span_m` (a node tolerance) before its end, or from its first sample, to its end; `None`
/// for a pass that did not move.
///
/// Not the last sample's tangent: a pass that stops at a junction's place is already in the
/// crossing, where its probing wrench pushes it into a side opening, and its last tangent can
/// lie 35° off the corridor it came along.
fn arrival_heading(samples: &[PathSample], span_m: f64) -> Option<Vec3> {
    let end = samples.last()?.pose.position_m;
    let from = samples
        .iter()
        .rev()
        .map(|s| s.pose.position_m)
        .find(|p| (end - p).norm() >= span_m)
        .or_else(|| samples.first().map(|s| s.pose.position_m))?;
    (end - from).try_normalize(1e-9)
}

/// Where a pass that came back onto its own path at its last sample turned back, if it did:
/// `None` for a pass that went round a loop.
///
/// The own path it met is its sample nearest to the last one among those at least two path
/// tolerances (`path_tol_m`) of path length back, as the observer's own path index holds
/// them. A pass that went round a loop left a node tolerance (`tol_m`) of the last sample
/// between that sample and its end (a loop of corridors is longer than that); one that stayed
/// within it all the way turned back where it was: a pass that crept along a corridor with
/// its tangent stuck (its probe pushing it, its tangent into the side wall) bounces off the
/// far wall of the corner it reaches and comes back along the corridor's other wall, and the
/// loop closes a few mm short of that corner. The corner is where it turned: of those
/// samples, the one farthest from the last. (Measured: the 40x40 perfect maze of seed 1 closed
/// such a loop 8 mm above the corner at (3.55, 1.05); from a place there, every pass into the
/// corner's -x corridor met the side wall, and 202 of its 1106 nodes were never found.)
fn turned_back_at(
    samples: &[PathSample],
    tol_m: f64,
    path_tol_m: f64,
    lever_m: f64,
) -> Option<usize> {
    let last = &samples.last()?.pose;
    let mut behind_m = 0.0;
    let mut met: Option<(f64, usize)> = None;
    for k in (0..samples.len() - 1).rev() {
        behind_m += (samples[k + 1].pose.position_m - samples[k].pose.position_m).norm();
        if behind_m < 2.0 * path_tol_m {
            continue;
        }
        let d = pose_distance(&samples[k].pose, last, lever_m);
        if met.is_none_or(|(b, _)| d < b) {
            met = Some((d, k));
        }
    }
    let (_, met) = met?;
    let mut turn: Option<(f64, usize)> = None;
    for (k, s) in samples.iter().enumerate().skip(met) {
        let d = pose_distance(&s.pose, last, lever_m);
        if d >= tol_m {
            return None;
        }
        if turn.is_none_or(|(b, _)| d > b) {
            turn = Some((d, k));
        }
    }
    turn.map(|(_, k)| k)
}

/// How often a route replay is tried before discovery gives up on reaching a node.
const ROUTE_ATTEMPTS: usize = 3;

/// How much farther than the closest approach a sample may be before the approach counts as
/// passed, in m.
const ARRIVAL_SLACK_M: f64 = 0.002;
/// A sample this close to a place has arrived, in m.
const ARRIVAL_SNAP_M: f64 = 0.002;

impl Approach {
    const NONE: Approach = Approach {
        best_m: f64::INFINITY,
    };

    /// Feed the distance of a sample and how far the place is still ahead along the tangent
    /// (`None` where that is not meaningful); `true` when the approach is complete.
    fn arrived(&mut self, d_m: f64, ahead_m: Option<f64>, radius_m: f64) -> bool {
        if d_m >= radius_m {
            let was_near = self.best_m < radius_m;
            self.best_m = f64::INFINITY;
            return was_near;
        }
        let abeam = ahead_m.is_some_and(|a| a <= 0.0);
        if abeam || d_m < ARRIVAL_SNAP_M || d_m > self.best_m + ARRIVAL_SLACK_M {
            return true;
        }
        self.best_m = self.best_m.min(d_m);
        false
    }
}

/// How far `target` is still ahead of a sample along its tangent, in m; `None` where the
/// rotation is the larger part of the distance (the tangent then says little).
fn ahead_along_tangent(s: &PathSample, target: &Pose, lever_m: f64) -> Option<f64> {
    let dp = target.position_m - s.pose.position_m;
    let da = s.pose.orientation.angle_to(&target.orientation) * lever_m;
    (dp.norm() >= da).then(|| dp.dot(&s.frame.t))
}

/// Earlier path samples, hashed on a grid of the path tolerance for fast "on an earlier path",
/// each with the translational tangent it was moving along and the measured contact force
/// (zero where unknown).
#[derive(Default)]
struct PathIndex {
    cell_m: f64,
    cells: HashMap<[i64; 3], Vec<IndexedSample>>,
}

/// A sample in a [`PathIndex`]: pose, translational tangent, measured contact force in N and
/// the index of its pass (`u32::MAX` for the running pass's own samples).
type IndexedSample = (Pose, Vec3, Vec3, u32);

impl PathIndex {
    fn key(&self, p: &Vec3) -> [i64; 3] {
        [
            (p.x / self.cell_m).floor() as i64,
            (p.y / self.cell_m).floor() as i64,
            (p.z / self.cell_m).floor() as i64,
        ]
    }

    /// The samples in the cell of `p` and in its 26 neighbours, cell by cell.
    fn around(&self, p: &Vec3) -> impl Iterator<Item = &IndexedSample> + '_ {
        let k = self.key(p);
        (-1..=1)
            .flat_map(move |dx| {
                (-1..=1)
                    .flat_map(move |dy| (-1..=1).map(move |dz| [k[0] + dx, k[1] + dy, k[2] + dz]))
            })
            .filter_map(move |c| self.cells.get(&c))
            .flatten()
    }

    fn insert(&mut self, pose: &Pose, tangent: Vec3, force_n: Vec3, pass: u32) {
        let k = self.key(&pose.position_m);
        self.cells
            .entry(k)
            .or_default()
            .push((*pose, tangent, force_n, pass));
    }

    /// Into `out` (cleared first), the earlier passes followed at `pose`: (pass, sense) for
    /// every pass with a sample within `tol_m` whose tangent is within
    /// [`FOLLOW_MAX_ANGLE_RAD`] of `tangent` (sense +1) or of its reverse (sense −1).
    fn followed(
        &self,
        pose: &Pose,
        tangent: &Vec3,
        tol_m: f64,
        lever_m: f64,
        out: &mut Vec<(u32, bool)>,
    ) {
        out.clear();
        if tangent.norm_squared() < 0.25 {
            return;
        }
        let min_cos = FOLLOW_MAX_ANGLE_RAD.cos();
        for q in self.around(&pose.position_m) {
            let c = tangent.dot(&q.1);
            if c.abs() < min_cos || pose_distance(pose, &q.0, lever_m) >= tol_m {
                continue;
            }
            let key = (q.3, c > 0.0);
            if !out.contains(&key) {
                out.push(key);
            }
        }
    }

    /// A start inside the corridor that leaves `place` along the unit vector `d`: of the
    /// earlier samples that moved along ±`d` (tangent within [`CORRIDOR_MAX_ANGLE_RAD`]), lie
    /// at least `min_ahead_m` and less than `max_ahead_m` ahead of the place along `d` and
    /// within `max_lateral_m` of its line, the one nearest to the place along `d`, moved by
    /// `off_wall_m` away from the wall it was pressed against (along the part of its measured
    /// contact force across `d`, if that is at least [`CORRIDOR_MIN_CONTACT_N`]).
    fn corridor_start(
        &self,
        place: &Pose,
        d: &Vec3,
        min_ahead_m: f64,
        max_ahead_m: f64,
        max_lateral_m: f64,
        off_wall_m: f64,
    ) -> Option<Pose> {
        let reach = max_ahead_m.max(max_lateral_m);
        let lo = self.key(&(place.position_m - Vec3::repeat(reach)));
        let hi = self.key(&(place.position_m + Vec3::repeat(reach)));
        let cos_max = CORRIDOR_MAX_ANGLE_RAD.cos();
        let mut best: Option<(f64, Pose)> = None;
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    for (q, t, f, _) in self.cells.get(&[x, y, z]).into_iter().flatten() {
                        if t.dot(d).abs() < cos_max {
                            continue;
                        }
                        let v = q.position_m - place.position_m;
                        let ahead = v.dot(d);
                        if ahead < min_ahead_m || ahead >= max_ahead_m {
                            continue;
                        }
                        if (v - d * ahead).norm() > max_lateral_m {
                            continue;
                        }
                        if best.is_none_or(|(b, _)| ahead < b) {
                            let across = f - d * f.dot(d);
                            let mut start = *q;
                            if across.norm() >= CORRIDOR_MIN_CONTACT_N {
                                start.position_m += across.normalize() * off_wall_m;
                            }
                            best = Some((ahead, start));
                        }
                    }
                }
            }
        }
        best.map(|(_, q)| q)
    }

    /// The earlier sample nearest to `pose` within one cell around it.
    fn nearest(&self, pose: &Pose, lever_m: f64) -> Option<Pose> {
        let mut best: Option<(f64, Pose)> = None;
        for q in self.around(&pose.position_m) {
            let d = pose_distance(pose, &q.0, lever_m);
            if best.is_none_or(|(b, _)| d < b) {
                best = Some((d, q.0));
            }
        }
        best.map(|(_, q)| q)
    }

    fn near(&self, pose: &Pose, tol_m: f64, lever_m: f64) -> bool {
        self.around(&pose.position_m)
            .any(|q| pose_distance(pose, &q.0, lever_m) < tol_m)
    }
}

/// What [`Run::cut_edges`] keeps between cuts.
#[derive(Default)]
struct CutCache {
    /// The radius the visits were found with; another clears the cache.
    radius_m: f64,
    /// Every position at which a place appeared, or which a place left or moved to, in order.
    changes: Vec<Vec3>,
    /// Per pass, where it enters places.
    passes: Vec<PassVisits>,
    /// Per edge of the last cut, (pass, first sample, last sample).
    spans: Vec<(usize, usize, usize)>,
}

/// Where one pass enters places, as found against the places of [`PassVisits::changes_seen`].
struct PassVisits {
    /// (sample index, place) at the pass's nearest approach to each place it enters, in order
    /// (consecutive repeats included).
    entered: Vec<(usize, usize)>,
    /// The corners of the box around the pass's positions.
    lo: Vec3,
    hi: Vec3,
    /// How many [`CutCache::changes`] the visits account for.
    changes_seen: usize,
}

impl PassVisits {
    fn find(
        pass: &Pass,
        places: &[Place],
        grid: &PlaceGrid,
        radius_m: f64,
        lever_m: f64,
    ) -> PassVisits {
        let mut entered = Vec::new();
        let mut lo = Vec3::repeat(f64::INFINITY);
        let mut hi = Vec3::repeat(f64::NEG_INFINITY);
        let mut current: Option<usize> = None;
        let mut best: Option<(usize, usize, f64)> = None;
        for (si, (_, pose)) in pass.poses.iter().enumerate() {
            lo = lo.inf(&pose.position_m);
            hi = hi.sup(&pose.position_m);
            match (grid.nearest(places, pose, radius_m, lever_m), current) {
                (Some((p, d)), Some(c)) if p == c => {
                    if let Some(b) = &mut best {
                        if d < b.2 {
                            *b = (si, p, d);
                        }
                    }
                }
                (near, _) => {
                    if let Some((i, q, _)) = best.take() {
                        entered.push((i, q));
                    }
                    current = near.map(|(p, _)| p);
                    best = near.map(|(p, d)| (si, p, d));
                }
            }
        }
        if let Some((i, q, _)) = best {
            entered.push((i, q));
        }
        PassVisits {
            entered,
            lo,
            hi,
            changes_seen: 0,
        }
    }

    /// Whether the visits still hold: no change since they were found lies within
    /// `radius_m` of the pass's box.
    fn holds(&self, changes: &[Vec3], radius_m: f64) -> bool {
        let r = Vec3::repeat(radius_m);
        let (lo, hi) = (self.lo - r, self.hi + r);
        changes[self.changes_seen.min(changes.len())..]
            .iter()
            .all(|c| (0..3).any(|k| c[k] < lo[k] || c[k] > hi[k]))
    }
}

/// The edge from `from` to `to` cut from samples `a..=b` of pass `pi`.
fn edge_between(
    pass: &Pass,
    pi: usize,
    a: usize,
    b: usize,
    from: usize,
    to: usize,
) -> DiscoveredEdge {
    let path: Vec<(f64, Pose)> = pass.poses[a..=b]
        .iter()
        .map(|(t, p)| (t - pass.poses[a].0, *p))
        .collect();
    let length_m = path
        .windows(2)
        .map(|w| (w[1].1.position_m - w[0].1.position_m).norm())
        .sum();
    let duration_s = path.last().map_or(0.0, |p| p.0);
    DiscoveredEdge {
        from,
        to,
        direction: pass.direction,
        probe: pass.probe,
        pass: pi,
        path,
        length_m,
        duration_s,
    }
}

/// The places binned in cubic cells of one query radius, so that the places within that
/// radius of a pose are found in the 27 cells around it instead of among all places.
struct PlaceGrid {
    cell_m: f64,
    cells: HashMap<[i64; 3], Vec<usize>>,
}

impl PlaceGrid {
    fn new(places: &[Place], cell_m: f64) -> PlaceGrid {
        let mut grid = PlaceGrid {
            cell_m,
            cells: HashMap::new(),
        };
        for (i, p) in places.iter().enumerate() {
            let k = grid.key(&p.pose.position_m);
            grid.cells.entry(k).or_default().push(i);
        }
        grid
    }

    fn key(&self, p: &Vec3) -> [i64; 3] {
        [
            (p.x / self.cell_m).floor() as i64,
            (p.y / self.cell_m).floor() as i64,
            (p.z / self.cell_m).floor() as i64,
        ]
    }

    /// The place nearest to `pose` by [`pose_distance`] and its distance, if one is closer
    /// than `radius_m` (at most the cell size); of equally near places the first.
    fn nearest(
        &self,
        places: &[Place],
        pose: &Pose,
        radius_m: f64,
        lever_m: f64,
    ) -> Option<(usize, f64)> {
        debug_assert!(radius_m <= self.cell_m);
        let k = self.key(&pose.position_m);
        let mut best: Option<(usize, f64)> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let c = [k[0] + dx, k[1] + dy, k[2] + dz];
                    for &i in self.cells.get(&c).into_iter().flatten() {
                        let p = &places[i].pose;
                        if (pose.position_m - p.position_m).norm_squared() >= radius_m * radius_m {
                            continue;
                        }
                        let d = pose_distance(pose, p, lever_m);
                        if d < radius_m && best.is_none_or(|(j, b)| (d, i) < (b, j)) {
                            best = Some((i, d));
                        }
                    }
                }
            }
        }
        best
    }
}

/// Runs Algorithm 1 on a plant.
pub struct Discoverer {
    cfg: DiscoveryConfig,
}

impl Discoverer {
    /// A discoverer with these settings.
    pub fn new(cfg: DiscoveryConfig) -> Result<Discoverer, DiscoveryError> {
        if cfg.directions.is_empty() || cfg.probes.is_empty() {
            return Err(DiscoveryError::Config(
                "at least one direction and one probe are needed".into(),
            ));
        }
        cfg.rules.validate().map_err(DiscoveryError::Config)?;
        if matches!(cfg.strategy, Strategy::Tour | Strategy::ProbeAtRest) && cfg.kappa > 0 {
            return Err(DiscoveryError::Config(
                "the tour and probe-at-rest explore with kappa = 0; use the wall-following \
                 passes for kappa >= 1"
                    .into(),
            ));
        }
        for (name, v) in [
            ("node_tolerance_m", cfg.node_tolerance_m),
            ("path_tolerance_m", cfg.path_tolerance_m),
            ("probe_step_m", cfg.probe_step_m),
            ("max_robot_time_s", cfg.max_robot_time_s),
            ("max_wall_time_s", cfg.max_wall_time_s.unwrap_or(1.0)),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(DiscoveryError::Config(format!(
                    "{name} must be positive, got {v}"
                )));
            }
        }
        Ok(Discoverer { cfg })
    }

    /// Explore `plant` from its start until every node's pairs are examined.
    pub fn run(&mut self, plant: &mut impl Plant) -> Result<Discovery, DiscoveryError> {
        self.run_recorded(plant, &mut ())
    }

    /// [`Discoverer::run`], telling `recorder` what happens: passes, samples, nodes, the
    /// growing graph and the final edges (see `discover/record.rs`). Recording does not
    /// change the result. The world's geometry is the caller's to record: discovery sees
    /// only the plant.
    pub fn run_recorded(
        &mut self,
        plant: &mut impl Plant,
        recorder: &mut impl crate::record::Recorder,
    ) -> Result<Discovery, DiscoveryError> {
        match self.run_keeping(plant, recorder) {
            (d, None) => Ok(d),
            (_, Some(e)) => Err(e),
        }
    }

    /// [`Discoverer::run_recorded`] that keeps what was found when exploration fails: the
    /// discovery so far (its passes cut into edges, as after a complete run) and the error,
    /// if any. A caller saves the partial graph and says so.
    pub fn run_keeping(
        &mut self,
        plant: &mut impl Plant,
        recorder: &mut impl crate::record::Recorder,
    ) -> (Discovery, Option<DiscoveryError>) {
        let wall = Instant::now();
        let mut run = match Run::new(&self.cfg, plant, recorder) {
            Ok(run) => run,
            Err(e) => return (Discovery::empty(&self.cfg), Some(e)),
        };
        run.record_started();
        let explored = match self.cfg.strategy {
            Strategy::Tour => run.explore_tour(plant),
            Strategy::ProbeAtRest => run.explore_stop_and_probe(plant),
            _ => run.explore(plant),
        };
        run.cut_edges();
        run.centre_places();
        run.record_cut();
        let mut d = run.finish();
        d.stats.wall_time_ms = wall.elapsed().as_secs_f64() * 1e3;
        (d, explored.err())
    }
}

impl Discovery {
    /// A discovery with no place (the plant could not even be reset).
    fn empty(cfg: &DiscoveryConfig) -> Discovery {
        Discovery {
            kappa: cfg.kappa,
            directions: cfg.directions.clone(),
            probes: cfg.probes.clone(),
            search_pairs: cfg.search_pairs(),
            lever_m: cfg.csf.setpoint.lever_m_per_rad,
            places: Vec::new(),
            nodes: Vec::new(),
            passes: Vec::new(),
            edges: Vec::new(),
            stats: DiscoveryStats::default(),
            places_centred: false,
        }
    }
}

struct Run<'a> {
    cfg: &'a DiscoveryConfig,
    lever_m: f64,
    d: Discovery,
    index: PathIndex,
    buffer: Vec<PathSample>,
    /// Where the goal signal came on during exploring passes.
    goal_poses: Vec<Pose>,
    /// `false` while replaying routes (their goal sightings repeat known ones).
    recording_goals: bool,
    /// The node the robot is at, if known (`None` after a lost replay).
    here: Option<usize>,
    /// Path length of every pass, in m (parallel to `d.passes`).
    pass_len: Vec<f64>,
    /// The pose every pass was started from (settled onto), parallel to `d.passes`: its
    /// node's place, or a start inside the corridor (see [`Run::corridor_start`]). A route
    /// replay starts the pass from the same pose.
    pass_start: Vec<Pose>,
    /// (node, direction) whose impossible pairs were tried again ([`Run::reopen_reverse`]).
    reopened: Vec<(usize, Direction)>,
    /// Where discovery is recorded (`()` for nowhere).
    feed: crate::record::Feed<&'a mut dyn crate::record::Recorder>,
    /// (nodes, passes) at the last recorded graph snapshot.
    recorded_size: (usize, usize),
    /// Two poses closer than this are one place, in m: the configured node tolerance, or for
    /// the tour the larger of it and a multiple of the measured play.
    node_tol_m: f64,
    /// A sample closer than this to an earlier pass is on it, in m (likewise).
    path_tol_m: f64,
    /// The tour's own state ([`Strategy::Tour`]).
    tour: tour::TourState,
    /// When discovery started, for [`DiscoveryConfig::max_wall_time_s`].
    started: Instant,
    /// The work of earlier cuts ([`Run::cut_edges`]).
    cuts: CutCache,
}

/// The cheapest way to every node: robot travel in m, and how to get there.
struct Plan {
    dist_m: Vec<f64>,
    /// The pass that reaches each node on its cheapest way, if any.
    via: Vec<Option<usize>>,
    /// Whether the cheapest way starts with a reset.
    reset: Vec<bool>,
}

/// What stopped a pass from the observer's side.
#[derive(Clone, Copy, Debug, PartialEq)]
enum ObserverStop {
    None,
    /// Reached this existing place.
    Place(usize),
    /// Rejoined an earlier path here (sample index).
    Rejoin(usize),
    /// Stop-and-probe step completed at this sample.
    Step(usize),
    /// Route replay arrived at the wanted place.
    Arrived,
    /// The pass left its node's place sideways: it slid into another corridor
    /// ([`leaves_along`]).
    Sideways,
}

impl<'a> Run<'a> {
    fn new(
        cfg: &'a DiscoveryConfig,
        plant: &mut impl Plant,
        recorder: &'a mut dyn crate::record::Recorder,
    ) -> Result<Run<'a>, DiscoveryError> {
        let m = plant.reset().map_err(|e| DiscoveryError::Follow {
            pass: 0,
            source: FollowError::Plant(e),
        })?;
        let search_pairs = cfg.search_pairs();
        let pairs = search_pairs.len();
        let d = Discovery {
            kappa: cfg.kappa,
            directions: cfg.directions.clone(),
            probes: cfg.probes.clone(),
            search_pairs,
            lever_m: cfg.csf.setpoint.lever_m_per_rad,
            places: vec![Place {
                pose: m.pose,
                goal: m.goal_reached,
                centred: [false; 3],
            }],
            nodes: vec![DiscoveredNode {
                place: 0,
                history: Vec::new(),
                route: Vec::new(),
                route_length_m: 0.0,
                pairs: vec![PairStatus::Untried; pairs],
            }],
            passes: Vec::new(),
            edges: Vec::new(),
            stats: DiscoveryStats::default(),
            places_centred: false,
        };
        Ok(Run {
            cfg,
            lever_m: cfg.csf.setpoint.lever_m_per_rad,
            d,
            index: PathIndex {
                cell_m: cfg.path_tolerance_m,
                cells: HashMap::new(),
            },
            buffer: Vec::with_capacity(1 << 14),
            goal_poses: Vec::new(),
            recording_goals: true,
            here: Some(0),
            pass_len: Vec::new(),
            pass_start: Vec::new(),
            reopened: Vec::new(),
            feed: crate::record::Feed::new(recorder),
            recorded_size: (0, 0),
            node_tol_m: cfg.node_tolerance_m,
            path_tol_m: cfg.path_tolerance_m,
            tour: tour::TourState::default(),
            started: Instant::now(),
            cuts: CutCache::default(),
        })
    }

    fn find_place(&self, pose: &Pose) -> Option<usize> {
        let mut best = None;
        let mut best_d = self.node_tol_m;
        for (i, p) in self.d.places.iter().enumerate() {
            // The position part bounds the distance from below and costs no trigonometry.
            if (pose.position_m - p.pose.position_m).norm_squared() >= best_d * best_d {
                continue;
            }
            let d = pose_distance(pose, &p.pose, self.lever_m);
            if d < best_d {
                best_d = d;
                best = Some(i);
            }
        }
        best
    }

    fn place_at(&mut self, pose: &Pose, goal: bool) -> usize {
        if let Some(i) = self.find_place(pose) {
            self.d.places[i].goal |= goal;
            return i;
        }
        self.new_place(pose, goal)
    }

    /// Add a place at `pose`.
    fn new_place(&mut self, pose: &Pose, goal: bool) -> usize {
        self.d.places.push(Place {
            pose: *pose,
            goal,
            centred: [false; 3],
        });
        self.cuts.changes.push(pose.position_m);
        self.d.places.len() - 1
    }

    /// Move place `i` to `pose`.
    fn move_place(&mut self, i: usize, pose: Pose) {
        self.cuts.changes.push(self.d.places[i].pose.position_m);
        self.cuts.changes.push(pose.position_m);
        self.d.places[i].pose = pose;
    }

    /// The place where a short stop-and-probe step stalled (see `short_step` in
    /// [`Run::explore_pair`]): a place of its own even within the node tolerance of the place
    /// `from` it set out from, else the place there as [`Run::place_at`] finds it.
    fn step_end_place(&mut self, pose: &Pose, goal: bool, from: usize) -> usize {
        match self.find_place(pose) {
            Some(i) if i != from => self.place_at(pose, goal),
            _ => self.new_place(pose, goal),
        }
    }

    /// Record an exploring pass from `node` along `pair` that ended at `end_place` with
    /// `samples` (started from `start_pose`): its samples go into the path index, the node
    /// it reached is found or made. That node.
    fn record_exploring_pass(
        &mut self,
        node: usize,
        (direction, probe): (Direction, Probe),
        reason: StopReason,
        samples: &[PathSample],
        end_place: usize,
        start_pose: Pose,
    ) -> usize {
        let length: f64 = samples
            .windows(2)
            .map(|w| (w[1].pose.position_m - w[0].pose.position_m).norm())
            .sum();
        let pass_index = self.d.passes.len();
        let pass_id = pass_index as u32;
        for s in samples {
            self.index
                .insert(&s.pose, s.frame.t, s.wrench.force_n, pass_id);
        }
        let to = self.node_at(end_place, node, Some(pass_index), length);
        let t0 = samples.first().map_or(0.0, |s| s.time_s);
        self.d.passes.push(Pass {
            from: node,
            direction,
            probe,
            reason,
            to,
            poses: samples.iter().map(|s| (s.time_s - t0, s.pose)).collect(),
        });
        self.pass_len.push(length);
        self.pass_start.push(start_pose);
        self.d.stats.exploring_passes += 1;
        to
    }

    /// The node for arriving at `place` from node `from`: its history is `from`'s place
    /// followed by `from`'s history, cut to κ.
    fn node_at(
        &mut self,
        place: usize,
        from: usize,
        via_pass: Option<usize>,
        added_length_m: f64,
    ) -> usize {
        let mut history = Vec::with_capacity(self.cfg.kappa);
        if self.cfg.kappa > 0 {
            let f = &self.d.nodes[from];
            history.push(f.place);
            history.extend(f.history.iter().copied());
            history.truncate(self.cfg.kappa);
        }
        if let Some(i) = self
            .d
            .nodes
            .iter()
            .position(|n| n.place == place && n.history == history)
        {
            return i;
        }
        let f = &self.d.nodes[from];
        let mut route = f.route.clone();
        route.extend(via_pass);
        let node = DiscoveredNode {
            place,
            history,
            route,
            route_length_m: f.route_length_m + added_length_m,
            pairs: vec![PairStatus::Untried; self.d.search_pairs.len()],
        };
        self.d.nodes.push(node);
        self.record_node(self.d.nodes.len() - 1);
        self.d.nodes.len() - 1
    }

    /// Dijkstra over the recorded passes from where the robot is (cost 0) and from the start
    /// after a reset (cost 0; ties go to not resetting).
    fn plan(&self) -> Plan {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        let n = self.d.nodes.len();
        let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, p) in self.d.passes.iter().enumerate() {
            out[p.from].push(i);
        }
        let mut plan = Plan {
            dist_m: vec![f64::INFINITY; n],
            via: vec![None; n],
            reset: vec![true; n],
        };
        // Keys: (distance as ordered bits, reset flag, node) — non-negative f64 bits order
        // like the values.
        let mut heap = BinaryHeap::new();
        if let Some(h) = self.here {
            plan.dist_m[h] = 0.0;
            plan.reset[h] = false;
            heap.push(Reverse((0u64, false, h)));
        }
        if plan.dist_m[0] > 0.0 {
            plan.dist_m[0] = 0.0;
            heap.push(Reverse((0u64, true, 0)));
        }
        while let Some(Reverse((bits, reset, u))) = heap.pop() {
            let d = f64::from_bits(bits);
            if d > plan.dist_m[u] || (d == plan.dist_m[u] && reset != plan.reset[u]) {
                continue;
            }
            for &p in &out[u] {
                let v = self.d.passes[p].to;
                let nd = d + self.pass_len[p];
                if nd < plan.dist_m[v] || (nd == plan.dist_m[v] && !reset && plan.reset[v]) {
                    plan.dist_m[v] = nd;
                    plan.via[v] = Some(p);
                    plan.reset[v] = reset;
                    heap.push(Reverse((nd.to_bits(), reset, v)));
                }
            }
        }
        plan
    }

    fn next_pair(&self) -> Option<(usize, usize)> {
        let plan = (self.cfg.order == Order::Nearest).then(|| self.plan());
        let mut best: Option<(f64, usize, usize)> = None;
        for (ni, n) in self.d.nodes.iter().enumerate() {
            if self.cfg.stop_at_target && self.d.places[n.place].goal {
                continue;
            }
            if let Some(pi) = n.pairs.iter().position(|s| *s == PairStatus::Untried) {
                let cost = plan.as_ref().map_or(n.route_length_m, |p| p.dist_m[ni]);
                if best.is_none_or(|(l, _, _)| cost < l) {
                    best = Some((cost, ni, pi));
                }
            }
        }
        best.map(|(_, n, p)| (n, p))
    }

    /// Err once the pass, robot-time or wall-time budget is spent.
    fn check_budget(&self) -> Result<(), DiscoveryError> {
        if self.d.stats.passes >= self.cfg.max_passes {
            return Err(DiscoveryError::PassBudget {
                max_passes: self.cfg.max_passes,
                nodes: self.d.nodes.len(),
            });
        }
        if self.d.stats.robot_time_s > self.cfg.max_robot_time_s {
            return Err(DiscoveryError::RobotTimeBudget {
                max_robot_time_s: self.cfg.max_robot_time_s,
                nodes: self.d.nodes.len(),
            });
        }
        if let Some(max_wall_time_s) = self.cfg.max_wall_time_s {
            if self.started.elapsed().as_secs_f64() > max_wall_time_s {
                return Err(DiscoveryError::WallTimeBudget {
                    max_wall_time_s,
                    nodes: self.d.nodes.len(),
                });
            }
        }
        Ok(())
    }

    fn explore(&mut self, plant: &mut impl Plant) -> Result<(), DiscoveryError> {
        while let Some((node, pair)) = self.next_pair() {
            self.check_budget()?;
            let (direction, probe) = self.d.search_pairs[pair];
            let mut attempt = 1;
            let status = loop {
                if attempt > 1 {
                    // A retry is worth something only in a new episode.
                    self.here = None;
                }
                self.go_to(plant, node)?;
                let place = self.d.places[self.d.nodes[node].place].pose;
                let mut status = self.explore_pair(plant, node, direction, probe, place)?;
                if status == PairStatus::Impossible {
                    if let Some(start) = self.corridor_start(node, direction) {
                        // The place may sit a few mm beside the corridor's opening; an earlier
                        // pass that moved along the corridor shows where it is.
                        self.go_to(plant, node)?;
                        self.settle_to_start(plant, &place, &start, direction)?;
                        status = self.explore_pair(plant, node, direction, probe, start)?;
                    }
                }
                if status == PairStatus::Impossible {
                    // No pass has gone along the corridor yet, or not near enough: try from
                    // a groove's play to either side of the place.
                    for start in self.beside_starts(node, direction) {
                        self.go_to(plant, node)?;
                        self.settle(plant, &start)?;
                        status = self.explore_pair(plant, node, direction, probe, start)?;
                        if status != PairStatus::Impossible {
                            break;
                        }
                    }
                }
                if status != PairStatus::Impossible || attempt >= self.cfg.attempts {
                    break status;
                }
                attempt += 1;
            };
            self.record_growth(false);
            self.d.nodes[node].pairs[pair] = status;
            if status == PairStatus::Impossible {
                // No motion in this direction: no probe will change that.
                let pairs = &self.d.search_pairs;
                for (s, (d, _)) in self.d.nodes[node].pairs.iter_mut().zip(pairs) {
                    if *d == direction {
                        *s = PairStatus::Impossible;
                    }
                }
            }
        }
        Ok(())
    }

    /// Run one pass; the observer decides with `stop_rule`, which sees every sample and its
    /// index in the pass.
    ///
    /// The goal signal marks a place but does not end the pass: the constraint, not the size of
    /// the goal region, decides where the node is, so the pass goes on in the direction it was
    /// moving until motion cannot continue or the observer stops it. The last value says
    /// whether the goal was reached.
    fn pass(
        &mut self,
        plant: &mut impl Plant,
        direction: Direction,
        probe: Probe,
        mut stop_rule: impl FnMut(&Run, &PathSample, usize) -> ObserverStop,
    ) -> Result<(StopReason, ObserverStop, Vec<PathSample>, bool), DiscoveryError> {
        let mut samples: Vec<PathSample> = Vec::new();
        let mut goal_seen = false;
        let record_goal = self.recording_goals;
        let mut pass_direction = direction;
        loop {
            let mut buffer = std::mem::take(&mut self.buffer);
            buffer.clear();
            let mut stop = ObserverStop::None;
            let offset = samples.len();
            let mut count = 0usize;
            let pass_index = self.d.stats.passes;
            let start_time_s = plant.measurement().time_s;
            let this = &*self;
            let mut observer = |s: &PathSample| {
                let r = stop_rule(this, s, offset + count);
                count += 1;
                if r == ObserverStop::None {
                    ObserverAction::Continue
                } else {
                    stop = r;
                    ObserverAction::Stop
                }
            };
            let out = follow(
                plant,
                pass_direction,
                probe,
                &self.cfg.csf,
                &mut observer,
                &mut buffer,
            )
            .map_err(|source| DiscoveryError::Follow {
                pass: pass_index,
                source,
            })?;
            self.record_pass(
                start_time_s,
                pass_direction,
                probe,
                &buffer,
                plant.measurement().time_s,
                out.reason,
                stop,
            );
            self.d.stats.passes += 1;
            self.d.stats.robot_time_s += out.robot_time_s;
            self.d.stats.path_length_m += out.distance_m;
            samples.extend_from_slice(&buffer);
            self.buffer = buffer;
            match out.reason {
                StopReason::Goal if !goal_seen => {
                    goal_seen = true;
                    if record_goal {
                        self.goal_poses.push(plant.measurement().pose);
                    }
                    if let Some(last) = samples.last() {
                        pass_direction = nearest_direction(&last.frame.t).unwrap_or(pass_direction);
                    }
                }
                // At the goal against a wall: the goal is where the robot already is.
                StopReason::NotPossible if goal_seen => {
                    return Ok((StopReason::Stalled, stop, samples, goal_seen))
                }
                reason => return Ok((reason, stop, samples, goal_seen)),
            }
        }
    }

    /// Reset and replay the route of `node`. A replay that ends elsewhere (the controller
    /// stalled at a corner it went round before) is tried again from the start, with the
    /// sensor noise of a new episode, up to `ROUTE_ATTEMPTS` times.
    fn go_to(&mut self, plant: &mut impl Plant, node: usize) -> Result<(), DiscoveryError> {
        let mut attempt = 1;
        loop {
            match self.try_go_to(plant, node) {
                Err(DiscoveryError::Lost { .. })
                    if attempt < ROUTE_ATTEMPTS.max(2 * self.cfg.attempts) =>
                {
                    // Start over from a reset, in a new episode.
                    self.here = None;
                    attempt += 1
                }
                other => return other,
            }
        }
    }

    /// Move back onto a place's pose with a plain stiff spring-damper (capped at 10 N, as the
    /// CSF set-point lead is) for at most 0.5 s: after a pass that found no motion the robot
    /// leans against a wall up to the groove's play away, and a pass started there can slip
    /// into a side branch that a pass from the node itself would not find.
    fn settle(&mut self, plant: &mut impl Plant, target: &Pose) -> Result<(), DiscoveryError> {
        const K_N_PER_M: f64 = 2000.0;
        const D_N_S_PER_M: f64 = 126.0;
        const K_NM_PER_RAD: f64 = 60.0;
        const D_NM_S_PER_RAD: f64 = 2.2;
        const MAX_LEAD_M: f64 = 0.005;
        let plant_error = |pass, e| DiscoveryError::Follow {
            pass,
            source: FollowError::Plant(e),
        };
        let mut m = plant.measurement();
        let t0 = m.time_s;
        let steps = (0.5 / plant.control_period_s()).ceil() as usize;
        for _ in 0..steps {
            let mut dp = target.position_m - m.pose.position_m;
            let dr = (target.orientation * m.pose.orientation.inverse()).scaled_axis();
            if dp.norm() < 2e-4 && dr.norm() < 2e-3 && m.twist.linear_m_per_s.norm() < 2e-3 {
                break;
            }
            if dp.norm() > MAX_LEAD_M {
                dp *= MAX_LEAD_M / dp.norm();
            }
            let command = crate::math::Wrench {
                force_n: dp * K_N_PER_M - m.twist.linear_m_per_s * D_N_S_PER_M,
                torque_nm: dr * K_NM_PER_RAD - m.twist.angular_rad_per_s * D_NM_S_PER_RAD,
            };
            m = plant
                .step(&command)
                .map_err(|e| plant_error(self.d.stats.passes, e))?;
        }
        self.d.stats.robot_time_s += m.time_s - t0;
        Ok(())
    }

    /// Settle from `place` onto a pass's `start`: straight if it is the place, else across
    /// `direction` first, at the place, and then along it, because the straight way from a
    /// place beside a corridor's opening to a start inside the corridor catches on the
    /// opening's rim.
    fn settle_to_start(
        &mut self,
        plant: &mut impl Plant,
        place: &Pose,
        start: &Pose,
        direction: Direction,
    ) -> Result<(), DiscoveryError> {
        if start != place && !direction.coord.is_rotation() {
            let (d, _) = direction.linear_angular();
            let v = start.position_m - place.position_m;
            let across = Pose {
                position_m: place.position_m + (v - d * v.dot(&d)),
                orientation: place.orientation,
            };
            self.settle(plant, &across)?;
        }
        self.settle(plant, start)
    }

    fn try_go_to(&mut self, plant: &mut impl Plant, node: usize) -> Result<(), DiscoveryError> {
        if self.here == Some(node) {
            let target = self.d.places[self.d.nodes[node].place].pose;
            return self.settle(plant, &target);
        }
        let plan = self.plan();
        let mut route = Vec::new();
        let mut at = node;
        while let Some(p) = plan.via[at] {
            route.push(p);
            at = self.d.passes[p].from;
            if route.len() > self.d.passes.len() {
                break;
            }
        }
        route.reverse();
        let chained = plan.dist_m[node].is_finite() && (at == 0 || Some(at) == self.here);
        if !chained || plan.reset[node] {
            plant.reset().map_err(|e| DiscoveryError::Follow {
                pass: self.d.stats.passes,
                source: FollowError::Plant(e),
            })?;
            self.here = Some(0);
            if !chained {
                route = self.d.nodes[node].route.clone();
            }
        }
        self.here = None;
        let tol = self.cfg.node_tolerance_m;
        self.recording_goals = false;
        let lever = self.lever_m;
        for &p in &route {
            let (direction, probe, target) = {
                let pass = &self.d.passes[p];
                (pass.direction, pass.probe, self.d.nodes[pass.to].place)
            };
            // Every pass starts from the pose it started from when exploring.
            let from_pose = self.pass_start[p];
            let from_place = self.d.places[self.d.nodes[self.d.passes[p].from].place].pose;
            self.settle_to_start(plant, &from_place, &from_pose, direction)?;
            let target_pose = self.d.places[target].pose;
            let mut restart = self.corridor_start_at(&from_pose, direction);
            let (heading, _) = direction.linear_angular();
            let pin = pinned_axis(self.cfg.csf.frame.pin_binormal);
            let check_heading = self.cfg.strategy == Strategy::WallFollow
                && !direction.coord.is_rotation()
                && pin.is_some();
            loop {
                let start_pose = plant.measurement().pose;
                // A short stop-and-probe step (`short_step` in `explore_pair`) ends at a place
                // of its own less than a node tolerance from its start, and its replay arrives
                // there without having got a node tolerance away first: one that went round
                // the corner the step stalled in had run on to the next wall and was lost
                // (measured: the 7x7 perfect maze of seed 13, 0.2 m from the corner at
                // (0.55, 0.35)).
                let to_target_m = pose_distance(&start_pose, &target_pose, lever);
                let mut left = to_target_m >= tol
                    || (self.cfg.strategy == Strategy::StopAndProbe
                        && to_target_m > self.cfg.path_tolerance_m);
                let mut approach = Approach::NONE;
                // As an exploring pass (see `leaves_along`): a replay that slid sideways
                // out of its start is as lost as one that was blocked there.
                let mut heading_checked = !check_heading;
                // Whether the replay got a node tolerance away from its start.
                let mut went = false;
                let (reason, stop, ..) = self.pass(plant, direction, probe, |_, s, _| {
                    if let (false, Some(b)) = (heading_checked, pin) {
                        let moved = s.pose.position_m - start_pose.position_m;
                        let moved = planar_motion(&moved, &heading, &b);
                        if moved.norm() > 0.5 * tol {
                            heading_checked = true;
                            if !leaves_along(&moved, &heading) {
                                return ObserverStop::Sideways;
                            }
                        }
                    }
                    let d = pose_distance(&s.pose, &target_pose, lever);
                    let away = pose_distance(&s.pose, &start_pose, lever) > tol;
                    left |= away;
                    went |= away;
                    let ahead = ahead_along_tangent(s, &target_pose, lever);
                    if left && approach.arrived(d, ahead, tol) {
                        ObserverStop::Arrived
                    } else {
                        ObserverStop::None
                    }
                })?;
                // Blocked at the start: the start lies beside the corridor's opening (by
                // more than the groove's play; the exploring pass got in by the draw of the
                // noise). The pass itself and any other that moved along the corridor show
                // where it is, as they do for an exploring pass that found no motion. A
                // replay that stalled before it got a node tolerance from its start was
                // blocked there too (a start in a crossing's corner creeps a few mm towards
                // the opening beside it and stalls), as an exploring pass that never got
                // that far found no motion.
                let blocked = reason == StopReason::NotPossible
                    || stop == ObserverStop::Sideways
                    || (!went && stop != ObserverStop::Arrived);
                match restart.take() {
                    Some(inside) if blocked => {
                        self.settle_to_start(plant, &from_pose, &inside, direction)?;
                    }
                    _ => break,
                }
            }
            let d = pose_distance(&plant.measurement().pose, &target_pose, lever);
            if d > tol {
                return Err(DiscoveryError::Lost {
                    node,
                    distance_m: d,
                });
            }
        }
        let target = self.d.places[self.d.nodes[node].place].pose;
        self.settle(plant, &target)?;
        self.here = Some(node);
        Ok(())
    }

    /// Where a pass from `node` in a translational `direction` may start inside the corridor
    /// it leaves by, when the node's place sits beside the corridor's opening (a junction
    /// place estimated from passes pressed against the walls is off the crossing by about
    /// the groove's play, which can be more than the opening's half width): the earlier sample
    /// nearest to the place that moved along the direction's axis at least a path tolerance
    /// ahead of the place and within a path tolerance of its line, with the place's
    /// orientation. `None` for a rotation, where no earlier pass moved along that corridor,
    /// and unless the following is planar (a pinned binormal, as in a maze): on the
    /// gearbox's sprung lanes in 3-D, starts moved off the place made route replays miss
    /// their nodes (not yet understood).
    fn corridor_start(&self, node: usize, direction: Direction) -> Option<Pose> {
        self.corridor_start_at(&self.d.places[self.d.nodes[node].place].pose, direction)
    }

    /// Starts a groove's play (a third of the path tolerance, see its default) to either side
    /// of `node`'s place across a translational `direction`, in the plane of planar following
    /// (across the pinned binormal), for a direction that found no motion from the place or a
    /// corridor start. A junction place estimated from passes pressed against the walls can
    /// sit just beside the opening of a corridor no pass has gone along yet (by less than a
    /// millimetre, but the opening's rim then blocks the start), and nothing shows on which
    /// side the opening lies. Empty for a rotation and unless the following is planar.
    fn beside_starts(&self, node: usize, direction: Direction) -> Vec<Pose> {
        let Some(binormal) = self.cfg.csf.frame.pin_binormal else {
            return Vec::new();
        };
        if direction.coord.is_rotation() || binormal.coord.is_rotation() {
            return Vec::new();
        }
        let (d, _) = direction.linear_angular();
        let (b, _) = binormal.linear_angular();
        let across = b.cross(&d);
        if across.norm() < 0.5 {
            return Vec::new();
        }
        let place = self.d.places[self.d.nodes[node].place].pose;
        let play_m = self.cfg.path_tolerance_m / 3.0;
        [1.0, -1.0]
            .iter()
            .map(|s| Pose {
                position_m: place.position_m + across * (s * play_m),
                orientation: place.orientation,
            })
            .collect()
    }

    /// [`Run::corridor_start`] for a pass from `place`, which need not be a node's place.
    fn corridor_start_at(&self, place: &Pose, direction: Direction) -> Option<Pose> {
        if direction.coord.is_rotation() || self.cfg.csf.frame.pin_binormal.is_none() {
            return None;
        }
        let (d, _) = direction.linear_angular();
        let path_tol = self.cfg.path_tolerance_m;
        // The path tolerance is about three times a groove's play (see its default).
        let off_wall_m = path_tol / 3.0;
        let tol = self.cfg.node_tolerance_m;
        self.index
            .corridor_start(place, &d, path_tol, tol, path_tol, off_wall_m)
            .map(|q| Pose {
                position_m: q.position_m,
                orientation: place.orientation,
            })
    }

    /// Explore one pair from `node`, the robot settled at `start` (the node's place or a
    /// start inside the corridor).
    fn explore_pair(
        &mut self,
        plant: &mut impl Plant,
        node: usize,
        direction: Direction,
        probe: Probe,
        start: Pose,
    ) -> Result<PairStatus, DiscoveryError> {
        let tol = self.cfg.node_tolerance_m;
        let path_tol = self.cfg.path_tolerance_m;
        let lever = self.lever_m;
        let start_place = self.d.nodes[node].place;
        let start_pose = self.d.places[start_place].pose;
        let stop_and_probe = self.cfg.strategy == Strategy::StopAndProbe;
        let step_m = self.cfg.probe_step_m;
        let mut left = false;
        let mut was_on_path = true;
        let mut divergences: Vec<usize> = Vec::new();
        let mut approach = Approach::NONE;
        let mut approaching: Option<usize> = None;
        let mut rejoining: Option<(usize, Pose)> = None;
        // The pass's own samples, each added once the robot is two path tolerances away from
        // it: a pass that comes back onto itself has gone round a loop (wall-following with
        // the same probe would circle it for ever), which rejoins like an earlier path.
        let mut own = PathIndex {
            cell_m: path_tol,
            cells: HashMap::new(),
        };
        let mut pending: std::collections::VecDeque<Pose> = std::collections::VecDeque::new();
        // The earlier passes followed at the previous and at this sample, with their sense.
        let mut followed_before: Vec<(u32, bool)> = Vec::with_capacity(16);
        let mut followed_now: Vec<(u32, bool)> = Vec::with_capacity(16);
        let pin = pinned_axis(self.cfg.csf.frame.pin_binormal);
        let (heading, _) = direction.linear_angular();
        let planar = pin.is_some();
        // The first sample's position while the heading is still to be checked.
        let mut heading_from: Option<Vec3> = None;
        // Stop-and-probe steps are checked as well: a step that ended a few mm short of a
        // corner, beside the opening of the corridor that turns off there, slid along its
        // corridor away from the opening when sent into it (the opening's rim deflects it),
        // and a direction that slid was taken as examined, so the starts beside the place
        // were never tried and everything behind the corner stayed unexplored (measured: the
        // 5x5 perfect maze of seed 7, 13 of 18 places, from a step place 2.4 mm beside the
        // +y opening at (0.35, 0.15)).
        let mut heading_checked = !planar || direction.coord.is_rotation();
        // The sample at which the pass came back onto its own path, if that ended it.
        let mut looped_at: Option<usize> = None;
        let (reason, stop, samples, _goal) = self.pass(plant, direction, probe, |run, s, i| {
            let from_start = pose_distance(&s.pose, &start_pose, lever);
            if stop_and_probe && from_start > step_m {
                return ObserverStop::Step(i);
            }
            while pending
                .front()
                .is_some_and(|q| pose_distance(q, &s.pose, lever) > 2.0 * path_tol)
            {
                if let Some(q) = pending.pop_front() {
                    own.insert(&q, Vec3::zeros(), Vec3::zeros(), u32::MAX);
                }
            }
            pending.push_back(s.pose);
            let near_any = |pose: &Pose, tol_m: f64| {
                run.index.near(pose, tol_m, lever) || own.near(pose, tol_m, lever)
            };
            let on_path = near_any(&s.pose, path_tol);
            if let (false, Some(b)) = (heading_checked, pin) {
                let from = *heading_from.get_or_insert(s.pose.position_m);
                let moved = s.pose.position_m - from;
                let moved = planar_motion(&moved, &heading, &b);
                if moved.norm() > 0.5 * tol {
                    heading_checked = true;
                    if !leaves_along(&moved, &heading) {
                        return ObserverStop::Sideways;
                    }
                }
            }
            if !left {
                left = from_start > tol;
                // Whether the pass leaves along an earlier path or into a new corridor is no
                // divergence: that is decided at the node it starts from.
                was_on_path = on_path;
                return ObserverStop::None;
            }
            if let Some(p) =
                approaching.or_else(|| run.find_place(&s.pose).filter(|p| *p != start_place))
            {
                let target = run.d.places[p].pose;
                let d = pose_distance(&s.pose, &target, lever);
                if approach.arrived(d, ahead_along_tangent(s, &target, lever), tol) {
                    if d < tol {
                        return ObserverStop::Place(p);
                    }
                    approaching = None;
                } else {
                    approaching = Some(p);
                }
            }
            // A rejoin counts once the pass is within half the path tolerance of the earlier
            // path, so the junction estimate below is not pulled into the side branch — or, for
            // a pass that runs along the earlier path on the groove's other wall and so never
            // comes that close, once it has stayed within the path tolerance for a path
            // tolerance's length; the junction is then where it first came within it.
            let close = on_path && near_any(&s.pose, 0.5 * path_tol);
            // A pass that came within the path tolerance of an earlier path and leaves it
            // again before it has gone a path tolerance along it has crossed that path: in a
            // planar world two paths meet so briefly only where they turn at one junction
            // from different corridors (a crossing where every earlier pass turned, so no
            // pass shares a corridor with this one through it). That is a rejoin where it
            // first came within the tolerance.
            let crossed = match rejoining {
                Some((first, _)) if planar && !on_path && !was_on_path => Some(first),
                _ => None,
            };
            if !on_path || was_on_path {
                rejoining = None;
            }
            // A pass on earlier paths all along can still cross into another corridor: at a
            // crossing narrower than the path tolerance, the passes that turned there lie
            // within it of each other. It then stops following the earlier passes it followed
            // (pass and sense) and follows only others: it has left the earlier paths at a
            // junction and joined others there, a rejoin. Only for planar following (a pinned
            // binormal, as in a maze): on the gearbox's lanes in 3-D the rule made a route
            // replay miss its node (not yet understood).
            //
            // The passes followed before are the last ones followed: turning across a
            // junction, the tangent can lie more than `FOLLOW_MAX_ANGLE_RAD` off every
            // earlier pass there for a few samples (a pass pressed into a crossing's far
            // corner), and the switch goes through an empty set.
            if !followed_now.is_empty() {
                std::mem::swap(&mut followed_before, &mut followed_now);
            }
            if !on_path {
                followed_before.clear();
            }
            run.index
                .followed(&s.pose, &s.frame.t, path_tol, lever, &mut followed_now);
            let switched = planar
                && was_on_path
                && on_path
                && !followed_before.is_empty()
                && !followed_now.is_empty()
                && followed_now.iter().all(|f| !followed_before.contains(f));
            // Back within half the path tolerance of its own path, the pass has gone round a
            // loop, even if it has been on earlier paths all along (an earlier pass went round
            // the same loop and this one follows it): without this it would follow that pass
            // round the loop until its time limit. (Off earlier paths, `close` sees it too.)
            let looped = own.near(&s.pose, 0.5 * path_tol, lever);
            let r = if let Some(first) = crossed {
                ObserverStop::Rejoin(first)
            } else if (close && !was_on_path) || switched || looped {
                if looped {
                    looped_at = Some(i);
                }
                ObserverStop::Rejoin(i)
            } else if on_path && !was_on_path {
                match rejoining {
                    Some((first, pose)) if pose_distance(&s.pose, &pose, lever) > path_tol => {
                        ObserverStop::Rejoin(first)
                    }
                    Some(_) => ObserverStop::None,
                    None => {
                        rejoining = Some((i, s.pose));
                        ObserverStop::None
                    }
                }
            } else {
                if !on_path && was_on_path && i > 0 {
                    divergences.push(i - 1);
                }
                ObserverStop::None
            };
            was_on_path = on_path && (was_on_path || close);
            r
        })?;
        // A pass that never got farther than the node tolerance from its node (a latch or a
        // lock that gives a few millimetres) found no way on: for the graph that is no motion.
        if stop == ObserverStop::Sideways {
            // No motion along the direction from here; back onto the place, so that the next
            // pair (or a start inside the corridor) goes from there without a replay.
            self.settle(plant, &start_pose)?;
            let at = plant.measurement().pose;
            self.here = (pose_distance(&at, &start_pose, lever) <= tol).then_some(node);
            return Ok(PairStatus::Impossible);
        }
        // A stop-and-probe step ends anywhere along a corridor, so the next one can stall
        // against the corridor's end less than a node tolerance on. The rule above, made for
        // wall-following (whose places are where passes stalled, so that a few mm more is a
        // latch's give), took that as no motion, and the stall merged with the step's own
        // place: the corner was never reached, the ways on from it were tried from the place
        // short of it, where they are walls, and everything behind it stayed unexplored
        // (measured: the 6x6 perfect maze of seed 7, 17 of 24 places). A step that went more
        // than a path tolerance (more than a groove's width) along its direction and stalled
        // found that corridor's end: a place of its own there ([`Run::step_end_place`]).
        let short_step = stop_and_probe
            && !left
            && reason == StopReason::Stalled
            && stop == ObserverStop::None
            && samples.last().is_some_and(|s| {
                let moved = s.pose.position_m - start_pose.position_m;
                let along = match pin {
                    Some(b) if !direction.coord.is_rotation() => {
                        leaves_along(&planar_motion(&moved, &heading, &b), &heading)
                    }
                    _ => true,
                };
                along && pose_distance(&s.pose, &start_pose, lever) > path_tol
            });
        if reason == StopReason::NotPossible || !(left || short_step) {
            let at = plant.measurement().pose;
            self.here = (pose_distance(&at, &start_pose, lever) <= tol).then_some(node);
            return Ok(PairStatus::Impossible);
        }
        let m = plant.measurement();
        // Divergence and rejoin points become places (junctions seen from the shared corridor
        // or from a side branch). There the two paths are already apart, each on its own side
        // of the junction; the midpoint with the earlier path's nearest sample is the better
        // estimate of the junction itself.
        // Junctions against the earlier paths; a loop closed on the pass itself has no earlier
        // path there, and then the pass's own samples are the other side.
        let nearest = |run: &Self, here: &Pose| {
            run.index
                .nearest(here, lever)
                .or_else(|| own.nearest(here, lever))
        };
        let junction = |run: &Self, here: Pose| match nearest(run, &here) {
            Some(q) => Pose {
                position_m: (here.position_m + q.position_m) * 0.5,
                orientation: here.orientation.slerp(&q.orientation, 0.5),
            },
            None => here,
        };
        for &i in &divergences {
            let pose = junction(self, samples[i].pose);
            self.place_at(&pose, false);
        }
        let end_place = match stop {
            ObserverStop::Place(p) => p,
            ObserverStop::Rejoin(i) => {
                let pose = match looped_at
                    .and_then(|l| {
                        (l == i).then(|| turned_back_at(&samples[..=i], tol, path_tol, lever))
                    })
                    .flatten()
                {
                    Some(turn) => samples[turn].pose,
                    None => junction(self, samples[i].pose),
                };
                self.place_at(&pose, false)
            }
            // The step stopped the robot there: the goal signal now is the signal at its end.
            ObserverStop::Step(i) => self.place_at(&samples[i].pose, m.goal_reached),
            _ if short_step => self.step_end_place(&m.pose, m.goal_reached, start_place),
            _ => self.place_at(&m.pose, m.goal_reached),
        };
        let to = self.record_exploring_pass(
            node,
            (direction, probe),
            reason,
            &samples,
            end_place,
            start,
        );
        if let Some(heading) = arrival_heading(&samples, tol) {
            self.reopen_reverse(to, &heading);
        }
        let at = plant.measurement().pose;
        self.here =
            (pose_distance(&at, &self.d.places[end_place].pose, lever) <= tol).then_some(to);
        Ok(PairStatus::Examined)
    }

    /// A pass that arrived at `node` moving along `tangent` (its [`arrival_heading`], within
    /// [`CORRIDOR_MAX_ANGLE_RAD`] of a world axis) shows that the way back out is open: if the
    /// reverse direction was found impossible from the node (tried before any pass had come
    /// along that corridor, from a place beside its opening), its pairs are tried again, once,
    /// now that a start inside the corridor is known.
    fn reopen_reverse(&mut self, node: usize, tangent: &Vec3) {
        let Some(arrived) = nearest_direction(tangent) else {
            return;
        };
        let (axis, _) = arrived.linear_angular();
        if tangent.dot(&axis) < CORRIDOR_MAX_ANGLE_RAD.cos() * tangent.norm() {
            return;
        }
        let back = arrived.reversed();
        let pairs = &self.d.search_pairs;
        let status = &self.d.nodes[node].pairs;
        let mut of_back = pairs.iter().zip(status).filter(|((d, _), _)| *d == back);
        let all_impossible = of_back.clone().next().is_some()
            && of_back.all(|(_, st)| *st == PairStatus::Impossible);
        if !all_impossible
            || self.reopened.contains(&(node, back))
            || self.corridor_start(node, back).is_none()
        {
            return;
        }
        self.reopened.push((node, back));
        for (st, (d, _)) in self.d.nodes[node].pairs.iter_mut().zip(pairs) {
            if *d == back {
                *st = PairStatus::Untried;
            }
        }
    }

    /// Move every place but the start to the centre of the corridors that meet there, in each
    /// position coordinate across which both walls were felt.
    ///
    /// A place is created where a pass stopped, turned or left an earlier path, and a pass
    /// pressed against a wall by its probing wrench turns at the inner corner of a crossing:
    /// the gearbox's 1/2 junction was placed 4 mm from the crossing, 0.5 mm outside the
    /// 8 mm gear lanes, and a replayed edge that set off from there into a lane (compliant
    /// across its path, no probe) met the neutral lane's wall beside the lane's mouth and
    /// stalled. So, once exploration is over: of the recorded samples within the path
    /// tolerance of the place that move across coordinate k (tangent within
    /// [`CORRIDOR_MAX_ANGLE_RAD`] of a plane normal to k) and are pressed against a wall along
    /// k (a contact force along ±k of at least [`CENTRE_MIN_CONTACT_SHARE`] of the probing
    /// force; the force points away from the wall), the mean k of those on the low wall and
    /// of those on the high wall are the corridor's two sides, and their midpoint is the
    /// place's k. Where only one wall, or none, was felt along k (a dead end's end wall, a
    /// floor the return spring lifts the robot from), k stays. A centre farther than the path
    /// tolerance from the place is not taken.
    ///
    /// The passes were cut at the places as found ([`Run::cut_edges`]); the task graph's
    /// edges start at their tail's centred pose ([`Discovery::to_task_graph`]).
    fn centre_places(&mut self) {
        let r = self.path_tol_m;
        let min_force_n = CENTRE_MIN_CONTACT_SHARE * self.cfg.csf.probe.force_n;
        if !self.cfg.centre_places || min_force_n <= 0.0 {
            return;
        }
        self.d.places_centred = true;
        for i in 1..self.d.places.len() {
            let p = self.d.places[i].pose.position_m;
            let lo = self.index.key(&(p - Vec3::repeat(r)));
            let hi = self.index.key(&(p + Vec3::repeat(r)));
            let cells = (lo[0]..=hi[0]).flat_map(|x| {
                (lo[1]..=hi[1]).flat_map(move |y| (lo[2]..=hi[2]).map(move |z| [x, y, z]))
            });
            let samples = cells
                .filter_map(|k| self.index.cells.get(&k))
                .flatten()
                .map(|(q, t, f, _)| (q.position_m, *t, *f));
            let (centre, centred) = centred_position(&p, samples, r, min_force_n);
            let mut pose = self.d.places[i].pose;
            pose.position_m = centre;
            self.move_place(i, pose);
            self.d.places[i].centred = centred;
        }
    }

    /// Cut every pass at the places it passes into node-to-node edges.
    ///
    /// The tour cuts before every iteration, so the work of earlier cuts is kept in
    /// [`CutCache`]: a pass's visits are found again only where a place was added or moved
    /// within reach of it, and an edge's path is copied again only when its span changed.
    fn cut_edges(&mut self) {
        let tol = self.node_tol_m;
        // A pass goes through a place where it comes within half the node tolerance of it, or
        // within the path tolerance: the width within which two passes are one path is also
        // how far off a place a pass through it may run (a bayonet's groove is 2 mm wide, its
        // places 4 mm apart; in mazes half the node tolerance is the larger).
        let radius = (0.5 * tol).max(self.path_tol_m);
        let lever = self.lever_m;
        if self.cuts.radius_m != radius {
            self.cuts = CutCache {
                radius_m: radius,
                ..CutCache::default()
            };
        }
        let mut old: HashMap<(usize, usize, usize), DiscoveredEdge> = self
            .cuts
            .spans
            .drain(..)
            .zip(std::mem::take(&mut self.d.edges))
            .collect();
        let mut edges: Vec<DiscoveredEdge> = Vec::new();
        let mut cut: std::collections::HashSet<(usize, usize)> = Default::default();
        let mut grid: Option<PlaceGrid> = None;
        let passes = std::mem::take(&mut self.d.passes);
        let changes = self.cuts.changes.len();
        for (pi, pass) in passes.iter().enumerate() {
            let fresh = self
                .cuts
                .passes
                .get(pi)
                .is_some_and(|v| v.holds(&self.cuts.changes, radius));
            if !fresh {
                let grid = grid.get_or_insert_with(|| PlaceGrid::new(&self.d.places, radius));
                let visits = PassVisits::find(pass, &self.d.places, grid, radius, lever);
                if pi < self.cuts.passes.len() {
                    self.cuts.passes[pi] = visits;
                } else {
                    self.cuts.passes.push(visits);
                }
            }
            let cached = &mut self.cuts.passes[pi];
            cached.changes_seen = changes;
            // The sequence of (sample index, place) where the pass is nearest to each place it
            // enters, from its start node's place to its end node's.
            let mut visits: Vec<(usize, usize)> = vec![(0, self.d.nodes[pass.from].place)];
            for &(i, q) in &cached.entered {
                if visits.last().map(|v| v.1) != Some(q) {
                    visits.push((i, q));
                }
            }
            let end_place = self.d.nodes[pass.to].place;
            if visits.last().map(|v| v.1) != Some(end_place) {
                visits.push((pass.poses.len().saturating_sub(1), end_place));
            }
            // Map places back to states along the pass: the history grows as it goes.
            let mut from_node = pass.from;
            for w in visits.windows(2) {
                let ((a, _), (b, place)) = (w[0], w[1]);
                let to_node = if place == end_place && b + 1 >= pass.poses.len() {
                    pass.to
                } else {
                    self.find_node(place, from_node)
                };
                if from_node != to_node && cut.insert((from_node, to_node)) {
                    let edge = match old.remove(&(pi, a, b)) {
                        Some(e) => DiscoveredEdge {
                            from: from_node,
                            to: to_node,
                            ..e
                        },
                        None => edge_between(pass, pi, a, b, from_node, to_node),
                    };
                    edges.push(edge);
                    self.cuts.spans.push((pi, a, b));
                }
                from_node = to_node;
            }
        }
        self.d.passes = passes;
        self.d.edges = edges;
    }

    /// The node for `place` reached from `from`, created if needed (cutting can reveal states
    /// that no pass ended in).
    fn find_node(&mut self, place: usize, from: usize) -> usize {
        self.node_at(place, from, None, 0.0)
    }

    /// Mark as target the place nearest to each pose where the goal signal came on (within
    /// the node tolerance): the constraint, not the goal region's rim, fixes the node.
    fn finish(mut self) -> Discovery {
        for g in &self.goal_poses {
            if let Some(p) = self.find_place(g) {
                self.d.places[p].goal = true;
            }
        }
        self.d
    }
}
