//! Geometry of recorded paths shared by the strategies: distances between poses, the path
//! index of every exploring sample, arrival at a place, and an edge's path as a trajectory.

use super::*;

/// An edge path as a trajectory a DMP can be fitted to: at least three samples with strictly
/// increasing times (a very short edge is interpolated between its ends); if `centred`
/// (the places were centred), moved across onto the line between its nodes' poses `tail`
/// and `head` and led in from `tail` ([`centre_path`], [`lead_in`]).
pub(super) fn edge_trajectory(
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
pub(super) const LEAD_IN_MIN_M: f64 = 0.001;

/// How far along a cut path its initial (final) direction is measured, in m: the chord from
/// its first (last) sample to the first (last) one this far from it ([`centre_path`]).
pub(super) const PATH_DIRECTION_M: f64 = 0.005;

/// The unit chord from `poses[0]` to the first of `poses` at least [`PATH_DIRECTION_M`]
/// from it, if any.
pub(super) fn initial_direction<'a>(mut poses: impl Iterator<Item = &'a Pose>) -> Option<Vec3> {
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
pub(super) fn centre_path(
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
pub(super) fn lead_in(times: &mut Vec<f64>, poses: &mut Vec<Pose>, tail: &Pose, lever_m: f64) {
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
pub(super) fn nearest_direction(t: &Vec3) -> Option<Direction> {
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
pub(super) fn pose_distance(a: &Pose, b: &Pose, lever_m: f64) -> f64 {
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
pub(super) fn centred_position(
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
pub(super) struct Approach {
    pub(super) best_m: f64,
}

/// Largest angle between an earlier sample's tangent and a search direction for the sample to
/// count as moving along that direction's corridor ([`PathIndex::corridor_start`]).
pub(super) const CORRIDOR_MAX_ANGLE_RAD: f64 = 0.35;
/// Largest angle between the tangents of a sample and an earlier pass's sample for the pass to
/// count as following that earlier pass there, forwards or backwards (40°).
pub(super) const FOLLOW_MAX_ANGLE_RAD: f64 = 0.7;
/// Contact force across a corridor above which a sample counts as pressed against its wall,
/// in N (the probing force is 7 N).
pub(super) const CORRIDOR_MIN_CONTACT_N: f64 = 2.0;

/// Least contact force across a corridor, as a share of the probing force, for a sample to
/// count as pressed against one of its walls when a place is centred ([`Run::centre_places`]):
/// half the probe, so that a centring spring's push (the gearbox's 2 N) alone is no wall.
pub(super) const CENTRE_MIN_CONTACT_SHARE: f64 = 0.5;

/// Largest angle between a search direction and the way a pass has gone once it is half a
/// node tolerance from where it started, for the pass to count as moving in that direction
/// (45°; see [`leaves_along`]).
pub(super) const START_MAX_ANGLE_RAD: f64 = std::f64::consts::FRAC_PI_4;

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
pub(super) fn leaves_along(moved: &Vec3, heading: &Vec3) -> bool {
    moved.dot(heading) >= START_MAX_ANGLE_RAD.cos() * moved.norm()
}

/// The motion that [`leaves_along`] compares with a search direction `heading` in planar
/// following (pinned binormal `pin`): for a direction in the plane only the part of `moved`
/// in the plane, because motion along the pin is no sideways slide into a neighbouring
/// corridor (a gear lever's return spring lifts it while it moves along the lane behind the
/// push-down); for a direction along the pin all of it (a start up from a lane's floor that
/// crosses the lane's height and goes on along the lane has found no way up).
pub(super) fn planar_motion(moved: &Vec3, heading: &Vec3, pin: &Vec3) -> Vec3 {
    if heading.dot(pin).abs() < 0.5 {
        moved - pin * moved.dot(pin)
    } else {
        *moved
    }
}

/// The unit translational axis of a pinned binormal, if it is a translation.
pub(super) fn pinned_axis(pin: Option<Direction>) -> Option<Vec3> {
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
pub(super) fn arrival_heading(samples: &[PathSample], span_m: f64) -> Option<Vec3> {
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
/// samples, the one farthest from the last. A place where the loop closed, a few mm short of
/// the corner, would send every pass into the corner's other corridor against its side wall.
pub(super) fn turned_back_at(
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
pub(super) const ROUTE_ATTEMPTS: usize = 3;

/// How much farther than the closest approach a sample may be before the approach counts as
/// passed, in m.
pub(super) const ARRIVAL_SLACK_M: f64 = 0.002;
/// A sample this close to a place has arrived, in m.
pub(super) const ARRIVAL_SNAP_M: f64 = 0.002;

impl Approach {
    pub(super) const NONE: Approach = Approach {
        best_m: f64::INFINITY,
    };

    /// Feed the distance of a sample and how far the place is still ahead along the tangent
    /// (`None` where that is not meaningful); `true` when the approach is complete.
    pub(super) fn arrived(&mut self, d_m: f64, ahead_m: Option<f64>, radius_m: f64) -> bool {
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
pub(super) fn ahead_along_tangent(s: &PathSample, target: &Pose, lever_m: f64) -> Option<f64> {
    let dp = target.position_m - s.pose.position_m;
    let da = s.pose.orientation.angle_to(&target.orientation) * lever_m;
    (dp.norm() >= da).then(|| dp.dot(&s.frame.t))
}

/// Earlier path samples, hashed on a grid of the path tolerance for fast "on an earlier path",
/// each with the translational tangent it was moving along and the measured contact force
/// (zero where unknown).
#[derive(Default)]
pub(super) struct PathIndex {
    pub(super) cell_m: f64,
    pub(super) cells: HashMap<[i64; 3], Vec<IndexedSample>>,
}

/// A sample in a [`PathIndex`]: pose, translational tangent, measured contact force in N and
/// the index of its pass (`u32::MAX` for the running pass's own samples).
pub(super) type IndexedSample = (Pose, Vec3, Vec3, u32);

impl PathIndex {
    pub(super) fn key(&self, p: &Vec3) -> [i64; 3] {
        cell_key(p, self.cell_m)
    }

    /// The samples in the cell of `p` and in its 26 neighbours, cell by cell.
    pub(super) fn around(&self, p: &Vec3) -> impl Iterator<Item = &IndexedSample> + '_ {
        let k = self.key(p);
        (-1..=1)
            .flat_map(move |dx| {
                (-1..=1)
                    .flat_map(move |dy| (-1..=1).map(move |dz| [k[0] + dx, k[1] + dy, k[2] + dz]))
            })
            .filter_map(move |c| self.cells.get(&c))
            .flatten()
    }

    pub(super) fn insert(&mut self, pose: &Pose, tangent: Vec3, force_n: Vec3, pass: u32) {
        let k = self.key(&pose.position_m);
        self.cells
            .entry(k)
            .or_default()
            .push((*pose, tangent, force_n, pass));
    }

    /// Into `out` (cleared first), the earlier passes followed at `pose`: (pass, sense) for
    /// every pass with a sample within `tol_m` whose tangent is within
    /// [`FOLLOW_MAX_ANGLE_RAD`] of `tangent` (sense +1) or of its reverse (sense −1).
    pub(super) fn followed(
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
    pub(super) fn corridor_start(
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
    pub(super) fn nearest(&self, pose: &Pose, lever_m: f64) -> Option<Pose> {
        let mut best: Option<(f64, Pose)> = None;
        for q in self.around(&pose.position_m) {
            let d = pose_distance(pose, &q.0, lever_m);
            if best.is_none_or(|(b, _)| d < b) {
                best = Some((d, q.0));
            }
        }
        best.map(|(_, q)| q)
    }

    pub(super) fn near(&self, pose: &Pose, tol_m: f64, lever_m: f64) -> bool {
        self.around(&pose.position_m)
            .any(|q| pose_distance(pose, &q.0, lever_m) < tol_m)
    }
}

/// The cubic cell of side `cell_m` that holds `p`, as integer coordinates.
pub(super) fn cell_key(p: &Vec3, cell_m: f64) -> [i64; 3] {
    [
        (p.x / cell_m).floor() as i64,
        (p.y / cell_m).floor() as i64,
        (p.z / cell_m).floor() as i64,
    ]
}
