//! The tour: Algorithm 1's iterations as a hand on a wall (Simonič 2024, lines 8–16 and
//! Fig. 5).
//!
//! An iteration starts at a node with a direction that no iteration has left along, and
//! follows the constraint with one probing wrench:
//! - **through known nodes**: a known place on the way is a waypoint, not an end;
//! - **creating nodes** where the pass turns a corner, diverges from an earlier path or
//!   rejoins one ([`super::monitor`]), and where the goal signal is on away from any node;
//!   at a new node the robot stops, moves back onto it and probes its other directions at
//!   rest, so that no iteration has to come back for them (line 18: a direction with no
//!   motion is removed);
//! - **where motion cannot continue** (a stall: a dead end, or a corner turning away from
//!   the probe's side), it tries the ways on as a hand on a wall does
//!   ([`super::monitor::hand_order`]): towards the probe's side, straight on, away from it,
//!   and back the way it came last. Turning back keeps the probe, which then presses on the
//!   same hand;
//! - **until a loop closes**: the pass leaves a node along a direction that has been
//!   examined already.
//!
//! Every (node, direction) the iteration leaves along is marked examined (for the probe it
//! used, or for every probe: [`DiscoveryRules::examine_per_probe`]). In a perfect maze one
//! iteration travels every corridor both ways. Between iterations the robot goes to the next
//! start along the edges found so far, replaying each with the probe it was found with; a
//! replay that fails marks that edge unusable for navigation and the robot plans again from
//! where it stands.

use super::monitor::{
    centre_line, crossing, hand_order, leave_direction, onto_line, stall_centre, ArcPath,
    CornerRule, GoalRule, PathEvent, PathRule,
};
use super::*;
use crate::control::Phase;

mod segment;

/// What the tour keeps besides the discovery itself.
#[derive(Clone, Debug, Default)]
pub(super) struct TourState {
    /// The measured play, in m.
    pub play_m: Option<f64>,
    /// Per node: whether its directions were probed at rest.
    pub probed: Vec<bool>,
    /// Edges (tail, head) whose replay failed: not used for navigation.
    pub failed: Vec<(usize, usize)>,
    /// The controller of the tour's passes: the discovery's, going on through the goal.
    pub csf: Option<CsfConfig>,
    /// Number of passes when the edges were last cut for navigation.
    pub cut_at_passes: Option<usize>,
    /// Edges (tail, head) whose tail's way out was marked examined.
    pub credited: std::collections::HashSet<(usize, usize)>,
    /// Where the last segment stopped past a new node, inside the corridor it goes on
    /// along: the next segment starts there if it cannot start from the node's place.
    pub resume: Option<Pose>,
    /// Whether probes at rest reach a whole node tolerance while the play is unmeasured
    /// ([`Run::rest_reach_m`]).
    pub wide_reach: bool,
}

impl PathIndex {
    /// Re-hash every sample on a grid of `cell_m` (the neighbour search needs cells at least
    /// as large as the tolerance it looks within).
    fn rebuild(&mut self, cell_m: f64) {
        let all: Vec<IndexedSample> = self.cells.drain().flat_map(|(_, v)| v).collect();
        self.cell_m = cell_m;
        for (pose, t, f, pass) in all {
            self.insert(&pose, t, f, pass);
        }
    }

    /// The earlier sample nearest to `pose` within `tol_m` from which no wall separates it:
    /// neither sample pressed against a wall (a measured contact force of at least
    /// `wall_n`, which points away from its wall) that lies between them, more than 45° into
    /// that wall. Two passes on a corridor's two walls see each other; two on either side of
    /// a wall between parallel corridors do not, however close.
    fn nearest_visible(
        &self,
        pose: &Pose,
        force_n: &Vec3,
        tol_m: f64,
        lever_m: f64,
        wall_n: f64,
    ) -> Option<IndexedSample> {
        let c45 = std::f64::consts::FRAC_1_SQRT_2;
        let behind = |f: &Vec3, v: &Vec3| {
            let (nf, nv) = (f.norm(), v.norm());
            nf >= wall_n && nv > 0.25 * tol_m && f.dot(v) < -c45 * nf * nv
        };
        let mut best: Option<(f64, IndexedSample)> = None;
        for q in self.around(&pose.position_m) {
            let d = pose_distance(pose, &q.0, lever_m);
            if d >= tol_m || best.is_some_and(|(b, _)| d >= b) {
                continue;
            }
            let v = pose.position_m - q.0.position_m;
            if behind(&q.2, &v) || behind(force_n, &-v) {
                continue;
            }
            best = Some((d, *q));
        }
        best.map(|(_, q)| q)
    }
}

impl Run<'_> {
    /// Whether the earlier sample `q` lies within `tol_m` of the last sample of its pass.
    pub(super) fn near_pass_end(&self, q: &IndexedSample, tol_m: f64) -> bool {
        self.d
            .passes
            .get(q.3 as usize)
            .and_then(|p| p.poses.last())
            .is_some_and(|(_, end)| pose_distance(end, &q.0, self.lever_m) < tol_m)
    }

    /// The play used for the tolerances: measured, or assumed from the start progress.
    pub(super) fn play_m(&self) -> f64 {
        self.tour.play_m.unwrap_or(
            self.cfg.rules.initial_play_per_start_progress * self.cfg.csf.stop.start_progress_m,
        )
    }

    /// Set the tolerances from the play: the path tolerance a multiple of it, the node
    /// tolerance at least one (and at least the explore hint's).
    pub(super) fn tolerances_from_play(&mut self) {
        let play = self.play_m();
        self.path_tol_m = self.cfg.rules.path_per_play * play;
        self.node_tol_m = self
            .cfg
            .node_tolerance_m
            .max(self.cfg.rules.node_per_play * play);
        if self.index.cell_m < self.path_tol_m {
            self.index.rebuild(self.path_tol_m);
        }
    }

    /// Whether `direction` at `node` showed no motion.
    pub(super) fn impossible(&self, node: usize, direction: Direction) -> bool {
        self.d
            .search_pairs
            .iter()
            .zip(&self.d.nodes[node].pairs)
            .any(|((d, _), s)| *d == direction && *s == PairStatus::Impossible)
    }

    /// Whether an iteration has left `node` along `direction` (with `probe`, if
    /// [`DiscoveryRules::examine_per_probe`]).
    pub(super) fn examined(&self, node: usize, direction: Direction, probe: Probe) -> bool {
        let per_probe = self.cfg.rules.examine_per_probe;
        self.d
            .search_pairs
            .iter()
            .zip(&self.d.nodes[node].pairs)
            .any(|((d, p), s)| {
                *d == direction && (!per_probe || *p == probe) && *s == PairStatus::Examined
            })
    }

    pub(super) fn set_status(
        &mut self,
        node: usize,
        direction: Direction,
        probe: Option<Probe>,
        st: PairStatus,
    ) {
        let pairs = &self.d.search_pairs;
        for (s, (d, p)) in self.d.nodes[node].pairs.iter_mut().zip(pairs) {
            if *d == direction && probe.is_none_or(|q| q == *p) && *s != PairStatus::Impossible {
                *s = st;
            }
        }
    }

    pub(super) fn mark_examined(&mut self, node: usize, direction: Direction, probe: Probe) {
        let probe = self.cfg.rules.examine_per_probe.then_some(probe);
        self.set_status(node, direction, probe, PairStatus::Examined);
    }

    /// The node of `place` with κ = 0 (created if needed).
    fn node_of_place(&mut self, place: usize, from: usize) -> usize {
        self.node_at(place, from, None, 0.0)
    }

    /// The translational search directions, each once.
    pub(super) fn tour_directions(&self) -> Vec<Direction> {
        let mut out: Vec<Direction> = Vec::new();
        for (d, _) in &self.d.search_pairs {
            if !d.coord.is_rotation() && !out.contains(d) {
                out.push(*d);
            }
        }
        out
    }

    /// The probes, each once, in the order given.
    pub(super) fn tour_probes(&self) -> Vec<Probe> {
        let mut out: Vec<Probe> = Vec::new();
        for (_, p) in &self.d.search_pairs {
            if !out.contains(p) {
                out.push(*p);
            }
        }
        out
    }

    /// Run one pass with the tour's controller; `stop` sees every sample with its index.
    /// Counts robot time, path length and the pass, and records it with `note`.
    fn tour_follow(
        &mut self,
        plant: &mut impl Plant,
        direction: Direction,
        probe: Probe,
        note: &'static str,
        mut stop: impl FnMut(&Run, &PathSample, usize) -> bool,
    ) -> Result<(crate::control::PassOutcome, Vec<PathSample>), DiscoveryError> {
        let mut buffer = std::mem::take(&mut self.buffer);
        buffer.clear();
        let pass_index = self.d.stats.passes;
        let start_time_s = plant.measurement().time_s;
        let csf = self
            .tour
            .csf
            .clone()
            .unwrap_or_else(|| self.cfg.csf.clone());
        let out = {
            let this = &*self;
            let mut count = 0usize;
            let mut observer = |s: &PathSample| {
                let r = stop(this, s, count);
                count += 1;
                if r {
                    ObserverAction::Stop
                } else {
                    ObserverAction::Continue
                }
            };
            follow(plant, direction, probe, &csf, &mut observer, &mut buffer).map_err(|source| {
                DiscoveryError::Follow {
                    pass: pass_index,
                    source,
                }
            })?
        };
        self.feed.record_pass(
            start_time_s,
            direction,
            probe,
            &buffer,
            plant.measurement().time_s,
            out.reason,
            note,
        );
        self.d.stats.passes += 1;
        self.d.stats.robot_time_s += out.robot_time_s;
        self.d.stats.path_length_m += out.distance_m;
        let samples = buffer.clone();
        self.buffer = buffer;
        self.check_budget()?;
        Ok((out, samples))
    }

    /// Apply `direction` at rest from where the robot is, as a pass's start does (the
    /// set-point pushes along it, no probe) and watch: the direction is a way if the robot
    /// gets [`Run::rest_reach_m`] along it; it is blocked where a wall pushes back against
    /// the push (a measured force of at least the wall force against the direction) with
    /// the robot at a standstill, where the robot slides off sideways as far, or where it
    /// does not get there within the time a free start would take three times over. Also
    /// where the robot was when it stopped (at the wall, for a blocked direction).
    pub(super) fn rest_probe(
        &mut self,
        plant: &mut impl Plant,
        direction: Direction,
    ) -> Result<(bool, Pose), DiscoveryError> {
        let reach = self.rest_reach_m();
        self.rest_probe_by(plant, direction, reach)
            .map(|(possible, at, _)| (possible, at))
    }

    /// [`Run::rest_probe`] that counts `reach` along `direction` as motion, with the samples
    /// of the motion.
    pub(super) fn rest_probe_by(
        &mut self,
        plant: &mut impl Plant,
        direction: Direction,
        reach: f64,
    ) -> Result<(bool, Pose, Vec<PathSample>), DiscoveryError> {
        let probe = self.d.search_pairs[0].1;
        let wall_n = self.cfg.rules.wall_per_probe_force * self.cfg.csf.probe.force_n;
        let speed = self.cfg.csf.setpoint.speed_m_per_s;
        let saved = self.tour.csf.clone();
        let mut csf = saved.clone().unwrap_or_else(|| self.cfg.csf.clone());
        // The start phase never confirms: the observer decides.
        csf.stop.start_progress_m = f64::MAX / 4.0;
        csf.stop.start_window_s = 3.0 * reach / speed + csf.stop.start_confirm_s;
        self.tour.csf = Some(csf);
        let (u, _) = direction.linear_angular();
        let start = plant.measurement().pose.position_m;
        let mut verdict: Option<bool> = None;
        let mut still = 0usize;
        let outcome = self.tour_follow(plant, direction, probe, "probe at rest", |_, s, _| {
            let moved = s.pose.position_m - start;
            let along = moved.dot(&u);
            if along >= reach {
                verdict = Some(true);
            } else if (moved - u * along).norm() >= reach {
                verdict = Some(false);
            } else {
                let pushed_back = s.wrench.force_n.dot(&u) <= -wall_n;
                still = if pushed_back { still + 1 } else { 0 };
                if still >= 3 {
                    verdict = Some(false);
                }
            }
            verdict.is_some()
        });
        self.tour.csf = saved;
        let (out, samples) = outcome?;
        self.d.stats.rest_probes += 1;
        let possible = verdict.unwrap_or(false);
        Ok((possible, out.final_pose, samples))
    }

    /// The chords that measure a turn ([`CornerRule`]): a share of the node tolerance, and
    /// at least a multiple of the play. A drift across the play (an S-bend) may turn them
    /// as much as a corner does; the corridors before and after it are parallel, so it
    /// makes no node ([`crossing`]).
    fn corner_chord_m(&self) -> f64 {
        let rules = &self.cfg.rules;
        (rules.corner_chord_per_node * self.node_tol_m)
            .max(rules.corner_chord_per_play * self.play_m())
    }

    /// How far a probe at rest must move the robot for its direction to count as a way: the
    /// play and twice the start progress beyond it, or half a node tolerance, the larger; a
    /// whole node tolerance while [`TourState::wide_reach`] is set.
    pub(super) fn rest_reach_m(&self) -> f64 {
        let least = if self.tour.wide_reach && self.tour.play_m.is_none() {
            self.node_tol_m
        } else {
            0.5 * self.node_tol_m
        };
        (self.play_m() + 2.0 * self.cfg.csf.stop.start_progress_m).max(least)
    }

    /// Probe at rest every direction of `node` not known yet, once per node: `free` are
    /// known to be ways (the one the robot came along, the one it goes on along), `blocked`
    /// is known to have stalled with the robot pressed there. A direction with no motion is
    /// impossible (Algorithm 1, line 18). Where both directions of an axis meet a wall, the
    /// distance between where the robot stopped is the play, if none is measured yet.
    pub(super) fn probe_node(
        &mut self,
        plant: &mut impl Plant,
        node: usize,
        free: &[Direction],
        blocked: Option<Direction>,
    ) -> Result<(), DiscoveryError> {
        self.tour.probed.resize(self.d.nodes.len(), false);
        if self.tour.probed[node] {
            return Ok(());
        }
        self.tour.probed[node] = true;
        let place = self.d.places[self.d.nodes[node].place].pose;
        let mut walls: Vec<(Direction, Pose)> = Vec::new();
        if let Some(b) = blocked {
            walls.push((b, plant.measurement().pose));
            self.set_status(node, b, None, PairStatus::Impossible);
        }
        for d in self.tour_directions() {
            if free.contains(&d) || Some(d) == blocked || self.impossible(node, d) {
                continue;
            }
            if self.examined(node, d, self.d.search_pairs[0].1) {
                continue;
            }
            self.settle(plant, &place)?;
            let (possible, reach) = self.rest_probe(plant, d)?;
            if !possible {
                walls.push((d, reach));
            }
        }
        let centred = self.centre_on_walls(node, &walls);
        if pose_distance(&centred, &place, self.lever_m) > 0.25 * self.play_m() {
            // The place lay in the mouth of a corridor: a wall met from there may be the
            // side of the corridor the robot stood in, so probe again from the centre.
            let again: Vec<Direction> = walls
                .iter()
                .map(|(d, _)| *d)
                .filter(|d| Some(*d) != blocked)
                .collect();
            walls.retain(|(d, _)| Some(*d) == blocked);
            for d in again {
                self.settle(plant, &centred)?;
                let (possible, reach) = self.rest_probe(plant, d)?;
                if !possible {
                    walls.push((d, reach));
                }
            }
        }
        for (d, _) in &walls {
            self.set_status(node, *d, None, PairStatus::Impossible);
        }
        let place = self.d.places[self.d.nodes[node].place].pose;
        self.settle(plant, &place)?;
        if self.tour.play_m.is_none() {
            let spans = walls.iter().flat_map(|(a, pa)| {
                walls
                    .iter()
                    .filter(move |(b, _)| a.coord == b.coord && a.positive && !b.positive)
                    .map(move |(_, pb)| {
                        let (u, _) = a.linear_angular();
                        (pa.position_m - pb.position_m).dot(&u).abs()
                    })
            });
            if let Some(play) = spans.max_by(f64::total_cmp) {
                if play > 0.0 {
                    self.tour.play_m = Some(play);
                    self.d.stats.play_m = play;
                    self.tolerances_from_play();
                }
            }
        }
        Ok(())
    }

    /// Measure the play where the start shows no two opposite walls (a corner): a probe at
    /// rest moves the robot into the first corridor that leaves the start, and two more
    /// across it meet its walls; the play is the span between where they stopped. The
    /// robot then settles back onto the start.
    pub(super) fn measure_play(&mut self, plant: &mut impl Plant) -> Result<(), DiscoveryError> {
        let start = self.d.places[self.d.nodes[0].place].pose;
        let dirs = self.tour_directions();
        let Some(way) = dirs.iter().copied().find(|d| !self.impossible(0, *d)) else {
            return Ok(());
        };
        let (along, _) = way.linear_angular();
        self.settle(plant, &start)?;
        let (free, _) = self.rest_probe(plant, way)?;
        if free {
            let across: Vec<Direction> = dirs
                .iter()
                .copied()
                .filter(|d| d.linear_angular().0.dot(&along).abs() < 1e-9)
                .collect();
            let mid = plant.measurement().pose;
            let mut stops: Vec<(Direction, Pose)> = Vec::new();
            for d in across {
                self.settle(plant, &mid)?;
                let (free, at) = self.rest_probe(plant, d)?;
                if !free {
                    stops.push((d, at));
                }
            }
            let span = stops.iter().flat_map(|(a, pa)| {
                stops
                    .iter()
                    .filter(move |(b, _)| a.coord == b.coord && a.positive && !b.positive)
                    .map(move |(_, pb)| {
                        (pa.position_m - pb.position_m)
                            .dot(&a.linear_angular().0)
                            .abs()
                    })
            });
            if let Some(play) = span.max_by(f64::total_cmp).filter(|p| *p > 0.0) {
                self.tour.play_m = Some(play);
                self.d.stats.play_m = play;
                self.tolerances_from_play();
            }
        }
        self.settle(plant, &start)
    }

    /// Move `node`'s place half a play off each wall a probe at rest met there (`walls`:
    /// the direction and where the robot stopped against it; between the two where both
    /// directions of an axis met one; the play as measured, or as estimated until it is).
    /// A node made where a goal
    /// came on, or at a stall, then sits at its crossing's centre, where every corridor
    /// that leaves it opens. The place, as it now is.
    fn centre_on_walls(&mut self, node: usize, walls: &[(Direction, Pose)]) -> Pose {
        let place = self.d.nodes[node].place;
        let mut pose = self.d.places[place].pose;
        if node == 0 {
            // The start is where a reset puts the robot.
            return pose;
        }
        let play = self.play_m();
        let reach = self.rest_reach_m();
        for (d, at) in walls {
            let (u, _) = d.linear_angular();
            if u.norm() == 0.0 {
                continue;
            }
            let wall = at.position_m.dot(&u);
            let opposite = walls
                .iter()
                .find(|(e, _)| e.coord == d.coord && e.positive != d.positive);
            let centre = match opposite {
                Some((_, other)) => 0.5 * (wall + other.position_m.dot(&u)),
                None => wall - 0.5 * play,
            };
            let now = pose.position_m.dot(&u);
            // A probe at rest stops within its reach of the place, so a wall is felt no
            // farther off; a larger correction would be another corridor's.
            if (centre - now).abs() <= reach {
                pose.position_m += u * (centre - now);
            }
        }
        self.move_place(place, pose);
        pose
    }

    /// The start of the tour and of probe-at-rest: passes that go on through the goal, the
    /// start node probed at rest and the play measured.
    pub(super) fn start_at_rest(&mut self, plant: &mut impl Plant) -> Result<(), DiscoveryError> {
        let mut csf = self.cfg.csf.clone();
        csf.stop.stop_at_goal = false;
        self.tour.csf = Some(csf);
        self.tolerances_from_play();
        self.probe_node(plant, 0, &[], None)?;
        if self.tour.play_m.is_none() {
            self.measure_play(plant)?;
        }
        if self.tour.play_m.is_none() {
            // No two opposite walls within the guessed play's reach: the groove may be wider
            // than guessed, and its walls taken for ways. Probe again as far as a node
            // tolerance, the least distance the user says tells two places apart.
            self.tour.wide_reach = true;
            self.tour.probed[0] = false;
            self.probe_node(plant, 0, &[], None)?;
            if self.tour.play_m.is_none() {
                self.measure_play(plant)?;
            }
        }
        self.record_growth(false);
        Ok(())
    }

    /// Explore by iterations of the tour until no node has a direction left to examine.
    pub(super) fn explore_tour(&mut self, plant: &mut impl Plant) -> Result<(), DiscoveryError> {
        self.start_at_rest(plant)?;
        while let Some((node, direction, probe)) = self.tour_next() {
            self.tour_go_to(plant, node)?;
            self.d.stats.iterations += 1;
            self.tour_iteration(plant, node, direction, probe)?;
            self.record_growth(false);
        }
        Ok(())
    }

    /// Cut the passes into edges for navigation, if passes were added since the last cut.
    ///
    /// Every edge cut marks its tail's (direction it leaves along, probe) examined: that
    /// probe has travelled it in that direction (Simonič 2024, Algorithm 1's loop). A node
    /// found where an earlier pass went through, as a junction is seen on the tour's way back,
    /// is so credited with the way that pass left it.
    fn cut_for_navigation(&mut self) {
        if self.tour.cut_at_passes == Some(self.d.passes.len()) {
            return;
        }
        self.cut_edges();
        self.tour.cut_at_passes = Some(self.d.passes.len());
        for i in 0..self.d.edges.len() {
            let e = &self.d.edges[i];
            if !self.tour.credited.insert((e.from, e.to)) {
                continue;
            }
            let (from, probe) = (e.from, e.probe);
            if let Some(d) = self.edge_leave_direction(i) {
                self.mark_examined(from, d, probe);
            }
        }
    }

    /// The search direction nearest to the way edge `i` leaves its tail: its chord from the
    /// tail's place to the first point of its path half a node tolerance away (or its head).
    fn edge_leave_direction(&self, i: usize) -> Option<Direction> {
        let e = &self.d.edges[i];
        let tail = self.d.places[self.d.nodes[e.from].place].pose;
        let head = self.d.places[self.d.nodes[e.to].place].pose;
        let reach = 0.5 * self.node_tol_m;
        let chord = e
            .path
            .iter()
            .map(|(_, p)| p.position_m - tail.position_m)
            .find(|v| v.norm() >= reach)
            .unwrap_or(head.position_m - tail.position_m);
        leave_direction(&chord, &self.tour_directions())
    }

    /// Shortest distances along the usable edges from `source`, and the edge that reaches
    /// each node on its shortest way.
    fn edge_distances(&self, source: usize) -> (Vec<f64>, Vec<Option<usize>>) {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        let n = self.d.nodes.len();
        let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, e) in self.d.edges.iter().enumerate() {
            if !self.tour.failed.contains(&(e.from, e.to)) {
                out[e.from].push(i);
            }
        }
        let mut dist = vec![f64::INFINITY; n];
        let mut via = vec![None; n];
        let mut heap = BinaryHeap::new();
        dist[source] = 0.0;
        heap.push(Reverse((0u64, source)));
        while let Some(Reverse((bits, u))) = heap.pop() {
            let d = f64::from_bits(bits);
            if d > dist[u] {
                continue;
            }
            for &i in &out[u] {
                let e = &self.d.edges[i];
                let nd = d + e.length_m;
                if nd < dist[e.to] {
                    dist[e.to] = nd;
                    via[e.to] = Some(i);
                    heap.push(Reverse((nd.to_bits(), e.to)));
                }
            }
        }
        (dist, via)
    }

    /// The next iteration's start: of the nodes with a direction not impossible and not yet
    /// examined, the nearest to the start along the edges found (Algorithm 1, line 4), or to
    /// the robot ([`Order::Nearest`]); its first such direction and probe.
    pub(super) fn tour_next(&mut self) -> Option<(usize, Direction, Probe)> {
        self.cut_for_navigation();
        let source = match self.cfg.order {
            Order::FromStart => 0,
            Order::Nearest => self.here.unwrap_or(0),
        };
        let (dist, _) = self.edge_distances(source);
        let directions = self.tour_directions();
        let probes = self.tour_probes();
        let mut best: Option<(f64, usize, Direction, Probe)> = None;
        for (ni, n) in self.d.nodes.iter().enumerate() {
            if self.cfg.stop_at_target && self.d.places[n.place].goal {
                continue;
            }
            let cost = if dist[ni].is_finite() {
                dist[ni]
            } else {
                n.route_length_m + 1e6
            };
            if best.is_some_and(|(b, ..)| cost >= b) {
                continue;
            }
            'found: for d in &directions {
                if self.impossible(ni, *d) {
                    continue;
                }
                for p in &probes {
                    if !self.examined(ni, *d, *p) {
                        best = Some((cost, ni, *d, *p));
                        break 'found;
                    }
                }
            }
        }
        best.map(|(_, n, d, p)| (n, d, p))
    }

    /// Go to `target` along the edges found so far, from the node the robot is at (or from
    /// the start after a reset, if it is lost). A replay that does not arrive marks its edge
    /// unusable and the robot plans again from where it stands.
    pub(super) fn tour_go_to(
        &mut self,
        plant: &mut impl Plant,
        target: usize,
    ) -> Result<(), DiscoveryError> {
        let lever = self.lever_m;
        let bound = 4 * self.d.edges.len().max(self.d.nodes.len()) + 8;
        for _ in 0..bound {
            let at = plant.measurement().pose;
            let here = self
                .here
                .or_else(|| self.find_place(&at).map(|p| self.node_of_place(p, 0)));
            let Some(here) = here else {
                self.reset_to_start(plant)?;
                continue;
            };
            if here == target {
                let pose = self.d.places[self.d.nodes[target].place].pose;
                self.settle(plant, &pose)?;
                self.here = Some(target);
                return Ok(());
            }
            self.cut_for_navigation();
            let (dist, via) = self.edge_distances(here);
            if !dist[target].is_finite() {
                if here != 0 {
                    self.reset_to_start(plant)?;
                    continue;
                }
                let pose = self.d.places[self.d.nodes[target].place].pose;
                return Err(DiscoveryError::Lost {
                    node: target,
                    distance_m: pose_distance(&plant.measurement().pose, &pose, lever),
                });
            }
            let mut route = Vec::new();
            let mut v = target;
            while let Some(i) = via[v] {
                route.push(i);
                v = self.d.edges[i].from;
                if v == here {
                    break;
                }
            }
            route.reverse();
            for i in route {
                if !self.replay_edge(plant, i)? {
                    let e = &self.d.edges[i];
                    self.tour.failed.push((e.from, e.to));
                    self.here = None;
                    break;
                }
            }
        }
        Err(DiscoveryError::Lost {
            node: target,
            distance_m: pose_distance(
                &plant.measurement().pose,
                &self.d.places[self.d.nodes[target].place].pose,
                lever,
            ),
        })
    }

    fn reset_to_start(&mut self, plant: &mut impl Plant) -> Result<(), DiscoveryError> {
        plant.reset().map_err(|e| DiscoveryError::Follow {
            pass: self.d.stats.passes,
            source: FollowError::Plant(e),
        })?;
        self.here = Some(0);
        Ok(())
    }

    /// Replay edge `i` from its tail: a pass in the search direction nearest to the edge's
    /// first chord, with the probe it was found with, stopped where it arrives at the head;
    /// `true` if it did.
    fn replay_edge(&mut self, plant: &mut impl Plant, i: usize) -> Result<bool, DiscoveryError> {
        let (from, to, probe) = {
            let e = &self.d.edges[i];
            (e.from, e.to, e.probe)
        };
        let tail = self.d.places[self.d.nodes[from].place].pose;
        let head = self.d.places[self.d.nodes[to].place].pose;
        let tol = self.node_tol_m;
        let lever = self.lever_m;
        let Some(direction) = self.edge_leave_direction(i) else {
            return Ok(false);
        };
        self.settle(plant, &tail)?;
        let start = plant.measurement().pose;
        let mut approach = Approach::NONE;
        let mut left = pose_distance(&start, &head, lever) >= tol;
        self.tour_follow(plant, direction, probe, "route replay", |_, s, _| {
            left |= pose_distance(&s.pose, &start, lever) > tol;
            let d = pose_distance(&s.pose, &head, lever);
            left && approach.arrived(d, ahead_along_tangent(s, &head, lever), tol)
        })?;
        let d = pose_distance(&plant.measurement().pose, &head, lever);
        if d > tol {
            return Ok(false);
        }
        self.settle(plant, &head)?;
        self.here = Some(to);
        Ok(true)
    }

    /// One iteration from `node` (the robot settled there) along `direction` with `probe`.
    fn tour_iteration(
        &mut self,
        plant: &mut impl Plant,
        node: usize,
        direction: Direction,
        probe: Probe,
    ) -> Result<(), DiscoveryError> {
        let (mut at, mut direction) = (node, direction);
        loop {
            if self.examined(at, direction, probe) {
                return Ok(());
            }
            self.mark_examined(at, direction, probe);
            match self.tour_segment(plant, at, direction, probe)? {
                Some(next) => (at, direction) = next,
                None => return Ok(()),
            }
        }
    }
}
