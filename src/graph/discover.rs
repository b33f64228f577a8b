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

mod cut;
mod monitor;
mod path;
mod record;
mod rules;
mod run;
mod stop_probe;
#[cfg(test)]
mod tests;
mod tour;
mod wall_follow;

use cut::*;
use path::*;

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
    /// crossing rather than from the corner where discovery turned. Default `true`; a world
    /// file sets it with `explore.centre_places` (off for a held joint chain, whose limits
    /// and springs are no corridor walls).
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

/// The CSF configuration a world's explore hints give: its pinned binormal and
/// `explore.controller` ([`crate::world::schema::ControllerDef`]). The mechanism is not read:
/// a robot on a real fixture knows only what its integrator says about it.
pub fn csf_config_for_world(world: &crate::world::schema::WorldDef) -> CsfConfig {
    use crate::world::schema::FollowedDef;
    let hints = &world.explore.controller;
    let mut cfg = CsfConfig::default();
    cfg.frame.pin_binormal = world.explore.pinned_binormal;
    cfg.space = match hints.space {
        FollowedDef::Translation => crate::control::FollowSpace::Translation,
        FollowedDef::Rotation => crate::control::FollowSpace::Rotation,
        FollowedDef::Mixed => crate::control::FollowSpace::Mixed,
    };
    if let Some(lever) = hints.lever_m_per_rad {
        cfg.setpoint.lever_m_per_rad = lever;
    }
    cfg.frame.plane = hints.plane.map(|(a, b)| [a, b]);
    // A translation and a rotation followed together meet one impedance on the lever.
    cfg.impedance.lever_scaled_rotation = hints.space == FollowedDef::Mixed;
    cfg.tangent.blocked_only_at_standstill = hints.springs_along_the_way;
    cfg.tangent.blocked_while_advancing_angle_rad = hints.blocked_while_advancing_rad;
    cfg.frame.plane_snap_rad = hints.plane_snap_rad;
    cfg.stop.advance_against_resistance = hints.resisted_start;
    if hints.compliant_wrist {
        cfg.hold.stiffness_nm_per_rad = 0.0;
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
            centre_places: e.centre_places,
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
