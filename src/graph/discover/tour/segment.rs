//! One segment of a tour's iteration: a pass from a node until a new node, a closed loop or
//! a stall, with the rules that place corners, junctions, goals and stalls on the way.

use super::*;

/// Why a segment of an iteration ended.
#[derive(Clone, Copy, Debug, PartialEq)]
enum SegmentEnd {
    /// A node not known before: the pose estimated for it, the pass sample it belongs to
    /// and whether the goal signal marks it.
    NewNode { pose: Pose, at: usize, goal: bool },
    /// The pass left this known place along a direction examined already.
    Loop { place: usize },
    /// The pass ended for its own reason (a stall, no start, the time limit).
    Pass(StopReason),
}

/// A corridor's centre line: a point on it and its unit direction.
type Line = (Vec3, Vec3);

/// The rules' state during one segment (see [`super::monitor`]).
struct Segment {
    arc: ArcPath,
    corner: CornerRule,
    paths: PathRule,
    goal: GoalRule,
    /// Every sample's pose, tangent and measured contact force.
    poses: Vec<(Pose, Vec3, Vec3)>,
    /// The place the pass is within the node tolerance of.
    inside: Option<usize>,
    /// Places left during the segment, with the direction.
    leaves: Vec<(usize, Direction)>,
    /// A corner found and not yet placed: its sample, the first and last samples of the
    /// chord before it, and the arc length at which it was found. It is placed a chord later, once the
    /// pass runs along the corridor after it ([`Segment::line`]).
    corner_pending: Option<(usize, usize, usize, f64)>,
    /// A divergence found and not yet placed: its sample, the earlier path's centre line
    /// there, and the arc length at which it was found.
    junction_pending: Option<(usize, Option<Line>, f64)>,
    /// The unit vectors of the translational search directions.
    axes: Vec<Vec3>,
    /// Places the goal signal marks.
    goal_marks: Vec<usize>,
    /// The line the segment sets off along: its node's place and the search direction.
    origin: Line,
    /// How far from its start a chord still measures the segment's first crossing of the
    /// play, in m (two corner chords).
    start_chords_m: f64,
    end: Option<SegmentEnd>,
}

impl Segment {
    /// The first and last samples of the chord of length `chord_m` that ends a chord before
    /// arc length `s_m`: the corridor the robot ran along before it turned at `s_m`.
    fn chord_before(&self, s_m: f64, chord_m: f64) -> (usize, usize) {
        (
            self.arc.sample[self.arc.at(s_m - 2.0 * chord_m)],
            self.arc.sample[self.arc.at(s_m - chord_m)],
        )
    }

    /// The centre line of the corridor the pass ran along between samples `a` and `b`
    /// (indices into the pass): along the chord, through the samples' mean position moved
    /// half a play off the wall their mean contact force shows ([`centre_line`]).
    fn line(&self, a: usize, b: usize, half_play_m: f64, wall_n: f64) -> (Vec3, Vec3) {
        self.settled_line(a, b, half_play_m, wall_n).0
    }

    /// The centre line of the corridor before a corner whose chord before it runs from
    /// sample `a` to `b`: the chord's line where the robot ran along a wall there; the line
    /// the segment set off along from its node, where the chord still lies within the
    /// robot's first crossing of the play (in the first two chords); else none (the robot
    /// drifted across the play, which is no corner).
    fn before_line(&self, a: usize, b: usize, half_play_m: f64, wall_n: f64) -> Option<Line> {
        let (line, settled) = self.settled_line(a, b.max(a + 1), half_play_m, wall_n);
        if settled {
            return Some(line);
        }
        let (origin, along) = self.origin;
        let s_a = self.arc.s_m[self.arc.of_sample(a)];
        (s_a <= self.start_chords_m).then_some((origin, along))
    }

    /// [`Segment::line`], and whether the robot ran along a wall there: the chord within
    /// [`SNAP_MAX_ANGLE_RAD`] of a search direction, pressed against the wall by at least
    /// `wall_n` across it. Right after a turn the robot still crosses the play, and the line
    /// is not yet the corridor's.
    fn settled_line(&self, a: usize, b: usize, half_play_m: f64, wall_n: f64) -> (Line, bool) {
        let (a, b) = (a.min(b), a.max(b));
        let span = &self.poses[a..=b];
        let n = span.len().max(1) as f64;
        let mean = span.iter().fold(Vec3::zeros(), |m, s| m + s.0.position_m) / n;
        let force = span.iter().fold(Vec3::zeros(), |m, s| m + s.2) / n;
        let chord = self.poses[b].0.position_m - self.poses[a].0.position_m;
        let t = chord.try_normalize(1e-9).unwrap_or(span[span.len() - 1].1);
        let along = snap(&t, &self.axes);
        let pressed = (force - along * force.dot(&along)).norm() >= wall_n;
        let snapped = self.axes.contains(&along);
        (
            centre_line(&mean, &along, &force, half_play_m, wall_n),
            snapped && pressed,
        )
    }
}

/// Largest angle between a corridor's measured direction and a search direction for the
/// corridor to be taken as running along that direction (20°): a chord measured while the
/// robot still crosses the play is a few degrees off, and a crossing of two centre lines
/// extrapolated along it is off by that times the distance.
const SNAP_MAX_ANGLE_RAD: f64 = 0.35;

/// `t` (a unit vector) replaced by the nearest of the unit `axes` within
/// [`SNAP_MAX_ANGLE_RAD`], else itself.
fn snap(t: &Vec3, axes: &[Vec3]) -> Vec3 {
    axes.iter()
        .map(|a| (a, a.dot(t)))
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .filter(|(_, c)| *c >= SNAP_MAX_ANGLE_RAD.cos())
        .map_or(*t, |(a, _)| *a)
}

impl Run<'_> {
    /// One segment of an iteration: a pass from `node` until a new node, a closed loop or a
    /// stall. The next (node, direction) of the iteration, if it goes on.
    pub(super) fn tour_segment(
        &mut self,
        plant: &mut impl Plant,
        node: usize,
        direction: Direction,
        probe: Probe,
    ) -> Result<Option<(usize, Direction)>, DiscoveryError> {
        let lever = self.lever_m;
        let tol = self.node_tol_m;
        let path_tol = self.path_tol_m;
        let rules = self.cfg.rules.clone();
        let resume = self.tour.resume.take();
        // A segment sets off from its node's place: a probe at rest or a stall may have left
        // the robot up to a play away, in the mouth of another corridor.
        let start_at = self.d.places[self.d.nodes[node].place].pose;
        if pose_distance(&plant.measurement().pose, &start_at, self.lever_m) > 0.5 * self.play_m() {
            self.settle(plant, &start_at)?;
        }
        let wall_n = rules.wall_per_probe_force * self.cfg.csf.probe.force_n;
        let start_place = self.d.nodes[node].place;
        let start_pose = self.d.places[start_place].pose;
        let mut seg = Segment {
            arc: ArcPath::new(self.cfg.csf.tangent.min_motion_m),
            corner: CornerRule::new(self.corner_chord_m(), rules.corner_min_turn_rad),
            paths: PathRule::new(rules.settle_per_path * path_tol),
            goal: GoalRule::default(),
            poses: Vec::with_capacity(4096),
            inside: Some(start_place),
            leaves: Vec::new(),
            corner_pending: None,
            junction_pending: None,
            axes: self
                .tour_directions()
                .iter()
                .map(|d| d.linear_angular().0)
                .collect(),
            goal_marks: Vec::new(),
            origin: (start_pose.position_m, direction.linear_angular().0),
            start_chords_m: 2.0 * self.corner_chord_m(),
            end: None,
        };
        let leave_r = rules.leave_per_node * tol;
        // A pass is off an earlier path once it is a path tolerance from every sample of
        // it, and those samples lie anywhere across the play, as does the pass: where it
        // left or met the path is up to a path tolerance and a play from the crossing of the
        // two corridors' centre lines.
        let junction_reach = tol.max(path_tol + self.play_m());
        // A turn is measured between two chords, so it is seen up to a chord past the
        // corner, and the pass runs anywhere across the play.
        let corner_reach = tol.max(self.corner_chord_m() + self.play_m());
        let half_play = 0.5 * self.play_m();
        let corner_chord = self.corner_chord_m();
        let wait_m = rules.corner_wait_chords * corner_chord;
        let (outcome, mut samples) =
            self.tour_follow(plant, direction, probe, "tour", |run, s, i| {
                seg.poses.push((s.pose, s.frame.t, s.wrench.force_n));
                // A node candidate: new unless a known place is there.
                let new_node = |run: &Run, pose: Pose, at: usize, goal: bool| {
                    let known = run.find_place(&pose).is_some()
                        || pose_distance(&pose, &start_pose, lever) < tol;
                    (!known).then_some(SegmentEnd::NewNode { pose, at, goal })
                };
                // Where two centre lines cross, if within `reach` of `near`; else `near`
                // itself.
                let cross_at =
                    |near: &Pose, la: (Vec3, Vec3), lb: (Vec3, Vec3), reach: f64| match crossing(
                        &la, &lb,
                    ) {
                        Some(c) if (c - near.position_m).norm() < reach => Pose {
                            position_m: c,
                            orientation: near.orientation,
                        },
                        _ => *near,
                    };
                if let Some((a, b)) = seg.goal.update(s.goal, i) {
                    let mid = (a + b) / 2;
                    let pose = seg.poses[mid].0;
                    match run.find_place(&pose) {
                        Some(p) => seg.goal_marks.push(p),
                        None => {
                            seg.end = new_node(run, pose, mid, true);
                            if seg.end.is_none() {
                                seg.goal_marks.push(start_place);
                            }
                        }
                    }
                }
                if seg.end.is_none() && s.phase == Phase::Following {
                    let p = s.pose.position_m;
                    if seg.arc.push(p, i) {
                        let s_now = seg.arc.length_m();
                        // The chord the pass has just run along.
                        let last = seg.arc.sample[seg.arc.at(s_now - corner_chord)];
                        if let Some(m) = seg.corner.update(&seg.arc) {
                            // The corridor before the corner: the chord before the one that
                            // turns (the robot crosses the play as it turns).
                            let s_m = seg.arc.s_m[m];
                            let (a, b) = seg.chord_before(s_m, corner_chord);
                            seg.corner_pending = Some((seg.arc.sample[m], a, b, s_now));
                        }
                        if let Some((j, a, b, found)) = seg.corner_pending {
                            let (after, settled) = seg.settled_line(last, i, half_play, wall_n);
                            if s_now - found >= corner_chord && (settled || s_now - found >= wait_m)
                            {
                                // The corner is where the corridor before it and the one
                                // after it cross.
                                seg.corner_pending = None;
                                let before = seg.before_line(a, b, half_play, wall_n);
                                // Corridors that do not cross (an S-bend across the play, a
                                // pass drifting onto its wall) make no corner.
                                if let Some(before) =
                                    before.filter(|b| crossing(b, &after).is_some())
                                {
                                    let pose =
                                        cross_at(&seg.poses[j].0, before, after, corner_reach);
                                    seg.end = new_node(run, pose, j, false);
                                }
                            }
                        }
                        let on = run
                            .index
                            .nearest_visible(&s.pose, &s.wrench.force_n, path_tol, lever, wall_n)
                            .is_some();
                        let event = seg.paths.update(on, seg.arc.length_m(), i);
                        // The junction is where the earlier path's corridor and this pass's
                        // branch cross. The earlier path's centre line is taken where the
                        // pass left or met it.
                        let earlier_line = |j: usize| {
                            let (here, _, f) = seg.poses[j];
                            run.index
                                .nearest_visible(&here, &f, path_tol, lever, wall_n)
                                .map(|q| {
                                    centre_line(
                                        &q.0.position_m,
                                        &snap(&q.1, &seg.axes),
                                        &q.2,
                                        half_play,
                                        wall_n,
                                    )
                                })
                        };
                        match (seg.end, event) {
                            (None, Some(PathEvent::Diverged(j))) => {
                                // Where the earlier path ends, the pass runs on past it:
                                // that path went no farther, and turned nowhere else.
                                let (here, _, f) = seg.poses[j];
                                let past_end = run
                                    .index
                                    .nearest_visible(&here, &f, path_tol, lever, wall_n)
                                    .is_some_and(|q| run.near_pass_end(&q, path_tol));
                                // The branch is measured once the pass has run a chord
                                // along it.
                                if !past_end {
                                    seg.junction_pending = Some((j, earlier_line(j), s_now));
                                }
                            }
                            (None, Some(PathEvent::Rejoined(j))) => {
                                // The branch is the chord before the one that turns onto
                                // the earlier path.
                                let s_j = seg.arc.s_m[seg.arc.of_sample(j)];
                                let (a, b) = seg.chord_before(s_j, corner_chord);
                                let here = seg.poses[j].0;
                                let pose = match earlier_line(j) {
                                    Some(e) => cross_at(
                                        &here,
                                        e,
                                        seg.line(a, b.max(a + 1), half_play, wall_n),
                                        junction_reach,
                                    ),
                                    None => here,
                                };
                                seg.end = new_node(run, pose, j, false);
                            }
                            _ => {}
                        }
                        if let (None, Some((j, earlier, found))) = (seg.end, seg.junction_pending) {
                            let (branch, settled) = seg.settled_line(last, i, half_play, wall_n);
                            if s_now - found >= corner_chord && (settled || s_now - found >= wait_m)
                            {
                                seg.junction_pending = None;
                                let here = seg.poses[j].0;
                                let pose = match earlier {
                                    // Along the earlier path's own corridor the pass runs
                                    // on past where that path ended: no junction.
                                    Some(e) if crossing(&e, &branch).is_none() => None,
                                    Some(e) => Some(cross_at(&here, e, branch, junction_reach)),
                                    None => Some(here),
                                };
                                if let Some(pose) = pose {
                                    seg.end = new_node(run, pose, j, false);
                                }
                            }
                        }
                    }
                }
                // Leaving a known place: a waypoint, unless the direction is examined.
                if let (None, Some(q)) = (seg.end, seg.inside) {
                    let qp = run.d.places[q].pose;
                    if pose_distance(&s.pose, &qp, lever) >= leave_r.max(tol) {
                        seg.inside = None;
                        if let Some(d) = leave_direction(
                            &(s.pose.position_m - qp.position_m),
                            &run.tour_directions(),
                        ) {
                            if q != start_place || !seg.leaves.is_empty() {
                                let n = run.d.nodes.iter().position(|n| n.place == q);
                                let done = n.is_some_and(|n| run.examined(n, d, probe))
                                    || seg.leaves.contains(&(q, d));
                                if done {
                                    seg.end = Some(SegmentEnd::Loop { place: q });
                                } else {
                                    seg.leaves.push((q, d));
                                }
                            } else {
                                seg.leaves.push((q, d));
                            }
                        }
                    }
                }
                if seg.inside.is_none() && seg.end.is_none() {
                    seg.inside = run.find_place(&s.pose);
                }
                seg.end.is_some()
            })?;
        if seg.end.is_none() && seg.arc.len() > 1 {
            // A corner or junction still waiting for the corridor after it when the pass
            // stalls (a dead end shortly after it) is placed with the chord the pass ran.
            let i = seg.poses.len() - 1;
            let last = seg.arc.sample[seg.arc.at(seg.arc.length_m() - corner_chord)];
            let pending = match (seg.corner_pending, seg.junction_pending) {
                (Some((j, a, b, _)), _) => {
                    Some((j, seg.before_line(a, b, half_play, wall_n), true))
                }
                (None, Some((j, earlier, _))) => Some((j, earlier, false)),
                _ => None,
            };
            if let Some((j, line, corner)) = pending.filter(|p| last < i && p.0 < last) {
                let here = seg.poses[j].0;
                let after = seg.line(last, i, half_play, wall_n);
                let reach = if corner { corner_reach } else { junction_reach };
                let pose = match line.map(|l| (crossing(&l, &after), l)) {
                    Some((Some(c), _)) if (c - here.position_m).norm() < reach => Some(Pose {
                        position_m: c,
                        orientation: here.orientation,
                    }),
                    // Corridors that do not cross make no corner, nor a junction: the
                    // pass ran on along the earlier path's corridor.
                    Some((None, _)) => None,
                    _ => Some(here),
                };
                if let Some(pose) = pose {
                    let known = self.find_place(&pose).is_some()
                        || pose_distance(&pose, &start_pose, lever) < tol;
                    if !known {
                        seg.end = Some(SegmentEnd::NewNode {
                            pose,
                            at: j,
                            goal: false,
                        });
                    }
                }
            }
        }
        let mut end = seg.end.unwrap_or(SegmentEnd::Pass(outcome.reason));
        let open_goal = seg.goal.close(samples.len().saturating_sub(1));
        // The place the segment ended at.
        let (end_place, next) = match end {
            SegmentEnd::NewNode { pose, goal, .. } => {
                let place = self.place_at(&pose, goal);
                // The pass ends where it came nearest the node: the samples after that (the
                // robot rounding a corner into the next corridor) belong to the next segment,
                // and would make a path that runs on past the node.
                let at = samples
                    .iter()
                    .enumerate()
                    .min_by(|a, b| {
                        let d = |s: &PathSample| pose_distance(&s.pose, &pose, lever);
                        d(a.1).total_cmp(&d(b.1))
                    })
                    .map_or(0, |(k, _)| k);
                end = SegmentEnd::NewNode { pose, at, goal };
                let leave = samples
                    .last()
                    .map_or(Vec3::zeros(), |s| s.pose.position_m - pose.position_m);
                (place, Some((at, leave)))
            }
            SegmentEnd::Loop { place } => (place, None),
            SegmentEnd::Pass(reason) => {
                let mut at = plant.measurement().pose;
                if reason == StopReason::Stalled {
                    // Half a play off the walls it stalled against.
                    let n = samples.len().min(10);
                    let f = samples[samples.len() - n..]
                        .iter()
                        .fold(Vec3::zeros(), |a, s| a + s.wrench.force_n)
                        / n.max(1) as f64;
                    let axes: Vec<Vec3> = self
                        .tour_directions()
                        .iter()
                        .map(|d| d.linear_angular().0)
                        .collect();
                    at.position_m =
                        stall_centre(&at.position_m, &f, &axes, 0.5 * self.play_m(), wall_n);
                    // Across the corridor it arrived along, on that corridor's centre line:
                    // a stall in a junction, pressed against a corner post, is off it by
                    // more than the walls show.
                    if seg.arc.len() > 1 {
                        let s_end = seg.arc.length_m();
                        let (a, b) = seg.chord_before(s_end, corner_chord);
                        if let (((p0, u), true), true) = (
                            seg.settled_line(a, b.max(a + 1), half_play, wall_n),
                            b < samples.len(),
                        ) {
                            at.position_m = onto_line(&at.position_m, &(p0, u), self.play_m());
                        }
                    }
                }
                let place = match self.find_place(&at) {
                    Some(p) => p,
                    None => self.place_at(&at, plant.measurement().goal_reached),
                };
                (place, None)
            }
        };
        // A pass that ran on past a new node to place it ends at the node: the next segment
        // travels on from there, and a path that stops short in a corridor would make a
        // divergence where it ends.
        if let SegmentEnd::NewNode { at, .. } = end {
            samples.truncate(at + 1);
        }
        for p in seg.goal_marks.drain(..) {
            self.d.places[p].goal = true;
        }
        if let Some((a, b)) = open_goal {
            let mid = seg.poses[(a + b) / 2].0;
            match self.find_place(&mid) {
                Some(p) => self.d.places[p].goal = true,
                None => {
                    self.place_at(&mid, true);
                }
            }
        }
        let to = self.record_exploring_pass(
            node,
            (direction, probe),
            outcome.reason,
            &samples,
            end_place,
            start_pose,
        );
        let mut from = node;
        for (q, d) in seg.leaves.drain(..) {
            let n = self.node_of_place(q, from);
            self.mark_examined(n, d, probe);
            from = n;
        }
        let to_pose = self.d.places[end_place].pose;
        let dirs = self.tour_directions();
        // The way the pass arrived: its chord over the last node tolerance before the node.
        let arrival = |upto: usize| -> Option<Direction> {
            let end = samples.get(upto)?.pose.position_m;
            let from = samples[..=upto]
                .iter()
                .rev()
                .map(|s| s.pose.position_m)
                .find(|p| (end - p).norm() >= tol)
                .or_else(|| samples.first().map(|s| s.pose.position_m))?;
            leave_direction(&(end - from), &dirs)
        };
        match (end, next) {
            (SegmentEnd::NewNode { .. }, Some((at, leave))) => {
                let stopped = plant.measurement().pose;
                self.settle(plant, &to_pose)?;
                self.here = Some(to);
                let back = arrival(at).map(|d| d.reversed());
                let on = leave_direction(&leave, &dirs);
                let free: Vec<Direction> = back.into_iter().chain(on).collect();
                self.probe_node(plant, to, &free, None)?;
                self.tour.resume = Some(stopped);
                Ok(on.map(|d| (to, d)))
            }
            (SegmentEnd::Loop { .. }, _) => {
                self.settle(plant, &to_pose)?;
                self.here = Some(to);
                Ok(None)
            }
            (SegmentEnd::Pass(StopReason::Stalled), _) => {
                self.here = Some(to);
                let last = samples.len().saturating_sub(1);
                let arrived = arrival(last);
                let back = arrived.map(|d| d.reversed());
                // The way it arrived is probed at rest like the others: a robot held by
                // friction stalls in the mouth of a corridor that goes on.
                self.probe_node(plant, to, &back.into_iter().collect::<Vec<_>>(), None)?;
                let Some(arrived) = arrived else {
                    return Ok(None);
                };
                let hand = samples
                    .iter()
                    .rev()
                    .map(|s| s.probe.force_n)
                    .find(|f| f.norm() > 0.0)
                    .unwrap_or_default();
                let order = hand_order(&arrived.linear_angular().0, &hand, &dirs);
                let way = order.into_iter().find(|d| !self.impossible(to, *d));
                Ok(way.map(|d| (to, d)))
            }
            (SegmentEnd::Pass(StopReason::NotPossible), _) if resume.is_some() => {
                // The node's place lies beside the corridor's opening: start again from
                // where the robot stopped inside it.
                if let Some(p) = resume {
                    let place = self.d.places[self.d.nodes[node].place].pose;
                    self.settle_to_start(plant, &place, &p, direction)?;
                }
                self.tour_segment(plant, node, direction, probe)
            }
            (SegmentEnd::Pass(StopReason::NotPossible), _) => {
                self.set_status(node, direction, None, PairStatus::Impossible);
                self.here = Some(node);
                Ok(None)
            }
            _ => {
                let at = plant.measurement().pose;
                self.here = (pose_distance(&at, &to_pose, lever) <= tol).then_some(to);
                Ok(None)
            }
        }
    }
}
