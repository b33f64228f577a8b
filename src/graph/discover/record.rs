//! What discovery tells a [`Recorder`](crate::record::Recorder): every pass (start and end
//! events with the reason, and its samples), every node as it is created, the growing graph,
//! and the edges once the passes are cut.
//!
//! Samples are handed over when a pass has ended, from the buffer the pass filled, with the
//! stamps they would have had live: the discoverer's observer borrows the whole discovery
//! state while a pass runs, and recording after the pass keeps this module out of the
//! control loop (so a recorder can neither slow it down nor allocate in it).
//!
//! **The growing graph** is a snapshot built from the discovery state after every exploring
//! pass that added a node or a pass: the nodes so far, and one edge per (from, to) pair of the
//! passes so far, each pass being one edge before the final cutting at intermediate nodes.
//! Its edges carry their recorded path and a CDMP of [`SNAPSHOT_BASIS`] basis functions —
//! enough to draw, not the edges the caller fits with `Discovery::to_task_graph`. After the
//! cutting a last snapshot holds the final nodes and edges. Snapshots are built only when the
//! recorder `wants_graph`; with `()` none is, and discovery costs what it did.
//!
//! Recording only reads the discovery state, so the same seed gives the same graph with and
//! without a recorder (tested in `tests/record_discovery.rs`).

use super::{Discovery, ObserverStop, Run};
use crate::control::{PathSample, StopReason};
use crate::dmp::DmpConfig;
use crate::graph::{NodeId, WorldHash, WorldId};
use crate::record::Event;
use crate::spec::{Direction, NodeKind, Probe};

/// Basis functions of the CDMPs in graph snapshots (drawing only).
pub const SNAPSHOT_BASIS: usize = 10;

/// The world name graph snapshots carry: discovery sees only the plant.
const SNAPSHOT_WORLD: &str = "discovery snapshot";

impl Run<'_> {
    /// Discovery began: the start node exists.
    pub(super) fn record_started(&mut self) {
        self.record_node(0);
        self.record_growth(true);
    }

    /// A pass ran from plant time `start_time_s` to `end_time_s` and filled `samples`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn record_pass(
        &mut self,
        start_time_s: f64,
        direction: Direction,
        probe: Probe,
        samples: &[PathSample],
        end_time_s: f64,
        reason: StopReason,
        stop: ObserverStop,
    ) {
        let note = match (self.recording_goals, stop) {
            (false, ObserverStop::Arrived) => "route replay: arrived",
            (false, _) => "route replay",
            (true, ObserverStop::Place(_)) => "reached a known place",
            (true, ObserverStop::Rejoin(_)) => "rejoined an earlier path",
            (true, ObserverStop::Step(_)) => "stop-and-probe step",
            (true, ObserverStop::Sideways) => "left sideways: direction not possible",
            (true, _) => "exploring",
        };
        self.feed.record_pass(
            start_time_s,
            direction,
            probe,
            samples,
            end_time_s,
            reason,
            note,
        );
    }

    /// Node `i` was created.
    pub(super) fn record_node(&mut self, i: usize) {
        let n = &self.d.nodes[i];
        let place = &self.d.places[n.place];
        // At creation a node has no known way on yet.
        let kind = if i == 0 {
            NodeKind::Start
        } else if place.goal {
            NodeKind::Target
        } else {
            NodeKind::Degree0
        };
        let event = Event::NodeCreated {
            node: NodeId(i as u32),
            kind,
            pose: place.pose,
        };
        self.feed.event(&event);
    }

    /// After an exploring pass: a graph snapshot if nodes or passes were added (or `force`).
    pub(super) fn record_growth(&mut self, force: bool) {
        let size = (self.d.nodes.len(), self.d.passes.len());
        if !self.feed.recorder().wants_graph() || (!force && size == self.recorded_size) {
            return;
        }
        self.recorded_size = size;
        let mut snapshot = Discovery {
            kappa: self.d.kappa,
            directions: self.d.directions.clone(),
            probes: self.d.probes.clone(),
            search_pairs: self.d.search_pairs.clone(),
            lever_m: self.d.lever_m,
            places: self.d.places.clone(),
            nodes: self.d.nodes.clone(),
            passes: Vec::new(),
            edges: Vec::new(),
            stats: self.d.stats.clone(),
            places_centred: false,
        };
        for (i, p) in self.d.passes.iter().enumerate() {
            if p.from == p.to
                || snapshot
                    .edges
                    .iter()
                    .any(|e| e.from == p.from && e.to == p.to)
            {
                continue;
            }
            let length_m = p
                .poses
                .windows(2)
                .map(|w| (w[1].1.position_m - w[0].1.position_m).norm())
                .sum();
            snapshot.edges.push(super::DiscoveredEdge {
                from: p.from,
                to: p.to,
                direction: p.direction,
                probe: p.probe,
                pass: i,
                path: p.poses.clone(),
                length_m,
                duration_s: p.poses.last().map_or(0.0, |x| x.0),
            });
        }
        self.record_snapshot(&snapshot);
    }

    /// After the cutting: the final edges as events, and a last snapshot.
    pub(super) fn record_cut(&mut self) {
        if self.feed.recorder().wants_graph() {
            // `finish` marks the goal places after this; the snapshot marks them now.
            let mut snapshot = self.d.clone();
            for g in &self.goal_poses {
                if let Some(p) = self.find_place(g) {
                    snapshot.places[p].goal = true;
                }
            }
            self.record_snapshot(&snapshot);
        }
        for i in 0..self.d.edges.len() {
            let e = &self.d.edges[i];
            let event = Event::EdgeFitted {
                from: NodeId(e.from as u32),
                to: NodeId(e.to as u32),
                length_m: e.length_m,
            };
            self.feed.event(&event);
        }
    }

    fn record_snapshot(&mut self, snapshot: &Discovery) {
        let world = WorldId {
            name: SNAPSHOT_WORLD.into(),
            hash: WorldHash::of_ron_text(""),
        };
        // A snapshot that cannot be built (an edge too degenerate to fit) is skipped: recording
        // must never make discovery fail.
        if let Ok(g) = snapshot.to_task_graph(world, &DmpConfig::with_basis(SNAPSHOT_BASIS), true) {
            self.feed.graph(&g);
        }
    }
}
