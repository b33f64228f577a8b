//! The thresholds of discovery's tour (Simonič 2024, Algorithm 1), each a multiple of
//! something the robot knows or measures: the play between the walls its probes meet, the
//! probing force, the node tolerance the user gives, the start progress of its controller.

use serde::{Deserialize, Serialize};

/// The rules of the tour ([`super::Strategy::Tour`]).
///
/// The **play** is the free width between two opposite walls, measured at the first node
/// where the robot's probes at rest meet a wall on both sides of an axis (a dead end or a
/// corridor's start): the distance between where the two probes stopped. Until it is
/// measured, [`DiscoveryRules::initial_play_per_start_progress`] stands in for it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DiscoveryRules {
    /// Path tolerance as a multiple of the play: an earlier sample closer than this, with no
    /// wall felt between the two, is on the same path. Default 1.5: a pass along a corridor's
    /// other wall runs one play from the first, and a neighbouring corridor is behind a wall.
    pub path_per_play: f64,
    /// Least node tolerance as a multiple of the play: two places closer than the larger of
    /// this and the explore hint's `node_tolerance_m` are one place. Default 1.25: where a
    /// pass turns, diverges or stalls lies anywhere across the play.
    pub node_per_play: f64,
    /// The play assumed until one is measured, as a multiple of the controller's start
    /// progress (`csf.stop.start_progress_m`, the motion that counts as a start). Default 2.
    pub initial_play_per_start_progress: f64,
    /// A pass turns a corner where its heading turns by more than this between two chords,
    /// in rad. Default 0.5 (29°): a polyline arc's bends are gentler, and a corridor's corner
    /// is sharper.
    pub corner_min_turn_rad: f64,
    /// The length of each of the two chords that measure a turn, as a share of the node
    /// tolerance. Default 0.5: a corner turns within less than a node tolerance.
    pub corner_chord_per_node: f64,
    /// The chords are at least this many plays long. Default 1: the robot crosses the play
    /// as it turns, and a chord shorter than that measures the crossing, not the corridor.
    pub corner_chord_per_play: f64,
    /// A corner or junction is placed once the pass runs along a wall after it (see
    /// `settled_line`), or at the latest after this many chords of travel. Default 4.
    pub corner_wait_chords: f64,
    /// A pass has left or rejoined an earlier path once it has stayed off or on it for this
    /// many path tolerances of travel. Default 1.
    pub settle_per_path: f64,
    /// A measured contact force of at least this share of the probing force is a wall.
    /// Default 0.5: a centring spring's push is smaller.
    pub wall_per_probe_force: f64,
    /// A pass leaves a place once it is this share of the node tolerance from it; the
    /// direction it leaves along is the search direction nearest to that chord. Default 0.5.
    pub leave_per_node: f64,
    /// Whether a direction counts as examined only for the probe that left along it, as in
    /// the paper (`true`), or for every probe (`false`, the default): a hand-on-wall tour
    /// travels every corridor both ways with one probe, and the second probe's tour finds
    /// nothing more on the worlds measured, for twice the robot time.
    pub examine_per_probe: bool,
}

impl Default for DiscoveryRules {
    fn default() -> Self {
        Self {
            path_per_play: 1.5,
            node_per_play: 1.25,
            initial_play_per_start_progress: 2.0,
            corner_min_turn_rad: 0.5,
            corner_chord_per_node: 0.5,
            corner_chord_per_play: 1.0,
            corner_wait_chords: 4.0,
            settle_per_path: 1.0,
            wall_per_probe_force: 0.5,
            leave_per_node: 0.5,
            examine_per_probe: false,
        }
    }
}

impl DiscoveryRules {
    /// `Err` naming the first field that is not usable.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("path_per_play", self.path_per_play),
            ("node_per_play", self.node_per_play),
            (
                "initial_play_per_start_progress",
                self.initial_play_per_start_progress,
            ),
            ("corner_min_turn_rad", self.corner_min_turn_rad),
            ("corner_chord_per_node", self.corner_chord_per_node),
            ("corner_chord_per_play", self.corner_chord_per_play),
            ("corner_wait_chords", self.corner_wait_chords),
            ("settle_per_path", self.settle_per_path),
            ("wall_per_probe_force", self.wall_per_probe_force),
            ("leave_per_node", self.leave_per_node),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("rules.{name} must be positive, got {v}"));
            }
        }
        if self.corner_min_turn_rad >= std::f64::consts::PI {
            return Err("rules.corner_min_turn_rad must be below pi".into());
        }
        Ok(())
    }
}
