//! `Strategy::WallFollow` and `Strategy::StopAndProbe`: one pass per (node, direction,
//! probe), from the node nearest the start by recorded route, routes replayed from the start.

use super::*;

impl Run<'_> {
    /// The place where a short stop-and-probe step stalled (see `short_step` in
    /// [`Run::explore_pair`]): a place of its own even within the node tolerance of the place
    /// `from` it set out from, else the place there as [`Run::place_at`] finds it.
    pub(super) fn step_end_place(&mut self, pose: &Pose, goal: bool, from: usize) -> usize {
        match self.find_place(pose) {
            Some(i) if i != from => self.place_at(pose, goal),
            _ => self.new_place(pose, goal),
        }
    }

    /// Dijkstra over the recorded passes from where the robot is (cost 0) and from the start
    /// after a reset (cost 0; ties go to not resetting).
    pub(super) fn plan(&self) -> Plan {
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

    pub(super) fn next_pair(&self) -> Option<(usize, usize)> {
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

    pub(super) fn explore(&mut self, plant: &mut impl Plant) -> Result<(), DiscoveryError> {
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
    pub(super) fn pass(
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
    pub(super) fn go_to(
        &mut self,
        plant: &mut impl Plant,
        node: usize,
    ) -> Result<(), DiscoveryError> {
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

    pub(super) fn try_go_to(
        &mut self,
        plant: &mut impl Plant,
        node: usize,
    ) -> Result<(), DiscoveryError> {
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
    pub(super) fn corridor_start(&self, node: usize, direction: Direction) -> Option<Pose> {
        self.corridor_start_at(&self.d.places[self.d.nodes[node].place].pose, direction)
    }

    /// Starts a groove's play (a third of the path tolerance, see its default) to either side
    /// of `node`'s place across a translational `direction`, in the plane of planar following
    /// (across the pinned binormal), for a direction that found no motion from the place or a
    /// corridor start. A junction place estimated from passes pressed against the walls can
    /// sit just beside the opening of a corridor no pass has gone along yet (by less than a
    /// millimetre, but the opening's rim then blocks the start), and nothing shows on which
    /// side the opening lies. Empty for a rotation and unless the following is planar.
    pub(super) fn beside_starts(&self, node: usize, direction: Direction) -> Vec<Pose> {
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
    pub(super) fn corridor_start_at(&self, place: &Pose, direction: Direction) -> Option<Pose> {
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
    pub(super) fn explore_pair(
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
    pub(super) fn reopen_reverse(&mut self, node: usize, tangent: &Vec3) {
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
}
