//! The pass monitor of the tour: it classifies the samples of a pass as they come, one rule a
//! type, each testable on a hand-made sample stream.
//!
//! - [`ArcPath`]: the pass's positions by arc length (motion below the tangent filter's
//!   least step is noise and adds none).
//! - [`CornerRule`]: a corner is where the heading turns by more than
//!   [`DiscoveryRules::corner_min_turn_rad`](super::DiscoveryRules::corner_min_turn_rad)
//!   between the chords before and after a sample.
//! - [`PathRule`]: a divergence is where a pass that was on an earlier path leaves it, a
//!   rejoin where one that was off comes onto one; each only once the new state has held for
//!   a settling length, so that a pass grazing an earlier one makes no junction.
//! - [`GoalRule`]: the stretch of a pass where the goal signal is on.
//! - [`leave_direction`]: the search direction along which a pass leaves a place.

use crate::math::Vec3;
use crate::spec::Direction;

/// A pass's positions indexed by arc length.
#[derive(Clone, Debug, Default)]
pub(super) struct ArcPath {
    /// Arc length at each kept point, in m.
    pub s_m: Vec<f64>,
    /// The kept points.
    pub p: Vec<Vec3>,
    /// The index of the pass sample each point was taken from.
    pub sample: Vec<usize>,
    min_step_m: f64,
}

impl ArcPath {
    pub(super) fn new(min_step_m: f64) -> ArcPath {
        ArcPath {
            min_step_m,
            ..ArcPath::default()
        }
    }

    /// Adds sample `i` at `p` if it moved at least the least step since the last kept point;
    /// `true` if it was kept.
    pub(super) fn push(&mut self, p: Vec3, i: usize) -> bool {
        let s = match (self.p.last(), self.s_m.last()) {
            (Some(q), Some(s)) => {
                let d = (p - q).norm();
                if d < self.min_step_m {
                    return false;
                }
                s + d
            }
            _ => 0.0,
        };
        self.s_m.push(s);
        self.p.push(p);
        self.sample.push(i);
        true
    }

    pub(super) fn len(&self) -> usize {
        self.p.len()
    }

    /// The last kept point at or before arc length `s_m` (the first point before the start).
    pub(super) fn at(&self, s_m: f64) -> usize {
        self.s_m.partition_point(|&x| x <= s_m).saturating_sub(1)
    }

    /// The last kept point taken at or before pass sample `i`.
    pub(super) fn of_sample(&self, i: usize) -> usize {
        self.sample.partition_point(|&k| k <= i).saturating_sub(1)
    }

    /// The arc length so far, in m.
    pub(super) fn length_m(&self) -> f64 {
        self.s_m.last().copied().unwrap_or(0.0)
    }
}

/// The angle between the chords a → m and m → b, in rad; `None` if either is empty.
pub(super) fn chord_turn(a: &Vec3, m: &Vec3, b: &Vec3) -> Option<f64> {
    let (u, v) = (m - a, b - m);
    let (nu, nv) = (u.norm(), v.norm());
    if nu < 1e-12 || nv < 1e-12 {
        return None;
    }
    Some((u.dot(&v) / (nu * nv)).clamp(-1.0, 1.0).acos())
}

/// Finds corners: the point of a pass where the heading turns by more than `min_turn_rad`
/// between the chord of `chord_m` before it and the chord of `chord_m` after it, reported at
/// the greatest turn once the turn has passed (the chords behind it turn less again, or the
/// greatest turn lies a chord back).
#[derive(Clone, Debug)]
pub(super) struct CornerRule {
    pub chord_m: f64,
    pub min_turn_rad: f64,
    best: Option<(f64, usize)>,
}

impl CornerRule {
    pub(super) fn new(chord_m: f64, min_turn_rad: f64) -> CornerRule {
        CornerRule {
            chord_m,
            min_turn_rad,
            best: None,
        }
    }

    /// Call after every point kept in `path`; the point index of a corner once it is found.
    pub(super) fn update(&mut self, path: &ArcPath) -> Option<usize> {
        let n = path.len();
        if n < 3 {
            return None;
        }
        let s_m = path.length_m() - self.chord_m;
        if s_m - self.chord_m < 0.0 {
            return None;
        }
        let m = path.at(s_m);
        let a = path.at(path.s_m[m] - self.chord_m);
        let turn = chord_turn(&path.p[a], &path.p[m], &path.p[n - 1]).unwrap_or(0.0);
        let turning = turn > self.min_turn_rad;
        match self.best {
            None if turning => {
                self.best = Some((turn, m));
                None
            }
            Some((b, _)) if turning && turn > b => {
                self.best = Some((turn, m));
                None
            }
            Some((_, bm)) if !turning || path.s_m[m] - path.s_m[bm] > self.chord_m => {
                self.best = None;
                Some(bm)
            }
            _ => None,
        }
    }
}

/// What [`PathRule`] found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum PathEvent {
    /// The pass left an earlier path; the sample index of its last sample on it.
    Diverged(usize),
    /// The pass came onto an earlier path; the sample index of its first sample on it.
    Rejoined(usize),
}

/// Divergence from and rejoining of earlier paths: the state (on an earlier path or off)
/// changes once the new state has held for `settle_m` of travel.
#[derive(Clone, Debug)]
pub(super) struct PathRule {
    pub settle_m: f64,
    /// The confirmed state, once known.
    on: Option<bool>,
    /// The last sample in the confirmed "on" state.
    last_on: usize,
    /// Where the state started to differ from the confirmed one: (arc length, sample index).
    pending: Option<(f64, usize)>,
}

impl PathRule {
    pub(super) fn new(settle_m: f64) -> PathRule {
        PathRule {
            settle_m,
            on: None,
            last_on: 0,
            pending: None,
        }
    }

    /// Feed sample `i` at arc length `s_m`, on an earlier path or not.
    pub(super) fn update(&mut self, on_now: bool, s_m: f64, i: usize) -> Option<PathEvent> {
        let Some(on) = self.on else {
            self.on = Some(on_now);
            self.last_on = i;
            return None;
        };
        if on_now == on {
            self.pending = None;
            if on {
                self.last_on = i;
            }
            return None;
        }
        let (s0, i0) = *self.pending.get_or_insert((s_m, i));
        if s_m - s0 < self.settle_m {
            return None;
        }
        self.on = Some(on_now);
        self.pending = None;
        if on_now {
            self.last_on = i;
            Some(PathEvent::Rejoined(i0))
        } else {
            Some(PathEvent::Diverged(self.last_on))
        }
    }
}

/// The stretches of a pass where the goal signal is on.
#[derive(Clone, Debug, Default)]
pub(super) struct GoalRule {
    since: Option<usize>,
}

impl GoalRule {
    /// Feed sample `i`; the closed stretch (first and last sample with the signal on) when
    /// the signal falls.
    pub(super) fn update(&mut self, goal: bool, i: usize) -> Option<(usize, usize)> {
        match (goal, self.since) {
            (true, None) => {
                self.since = Some(i);
                None
            }
            (false, Some(a)) => {
                self.since = None;
                Some((a, i.saturating_sub(1).max(a)))
            }
            _ => None,
        }
    }

    /// The stretch still open at the pass's last sample `last`, if any.
    pub(super) fn close(&mut self, last: usize) -> Option<(usize, usize)> {
        self.since.take().map(|a| (a, last.max(a)))
    }
}

/// The centre line of the corridor a sample moves along: through its position `p` moved by
/// half the play `half_play_m` away from the wall it is pressed against (the part of the
/// measured contact force `f` across the tangent `t`, if at least `wall_n`), along `t`.
pub(super) fn centre_line(
    p: &Vec3,
    t: &Vec3,
    f: &Vec3,
    half_play_m: f64,
    wall_n: f64,
) -> (Vec3, Vec3) {
    let t = t.try_normalize(1e-12).unwrap_or_else(Vec3::x);
    let across = f - t * f.dot(&t);
    let point = if across.norm() >= wall_n {
        p + across.normalize() * half_play_m
    } else {
        *p
    };
    (point, t)
}

/// Where two centre lines (point, unit direction) cross: the midpoint of their closest
/// points; `None` if they are within 20° of parallel.
pub(super) fn crossing(a: &(Vec3, Vec3), b: &(Vec3, Vec3)) -> Option<Vec3> {
    let (p, u) = a;
    let (q, v) = b;
    let c = u.dot(v);
    let denom = 1.0 - c * c;
    if denom < 20f64.to_radians().sin().powi(2) {
        return None;
    }
    let w = p - q;
    let (d, e) = (u.dot(&w), v.dot(&w));
    let s = (c * e - d) / denom;
    let t = (e - c * d) / denom;
    Some(((p + u * s) + (q + v * t)) * 0.5)
}

/// The centre of a stall where the measured contact force `f` presses the robot at `p` off
/// the walls: along each of the unit `axes`, half the play `half_play_m` away from a wall
/// felt along it (a force component of at least `wall_n`).
pub(super) fn stall_centre(
    p: &Vec3,
    f: &Vec3,
    axes: &[Vec3],
    half_play_m: f64,
    wall_n: f64,
) -> Vec3 {
    let mut c = *p;
    for a in axes {
        let k = f.dot(a);
        if k >= wall_n {
            c += a * half_play_m;
        }
    }
    c
}

/// `p` moved across the centre line `line` (a point, a unit direction) onto it, if it lies
/// within `max_m` of it; else `p` unchanged (it is in another corridor).
pub(super) fn onto_line(p: &Vec3, line: &(Vec3, Vec3), max_m: f64) -> Vec3 {
    let (q, u) = line;
    let v = p - q;
    let across = v - u * v.dot(u);
    if across.norm() <= max_m {
        p - across
    } else {
        *p
    }
}

/// The search direction among `directions` (translations) nearest to the displacement `v`;
/// `None` if `v` is zero or none is a translation.
pub(super) fn leave_direction(v: &Vec3, directions: &[Direction]) -> Option<Direction> {
    let n = v.norm();
    if n < 1e-12 {
        return None;
    }
    directions
        .iter()
        .filter(|d| !d.coord.is_rotation())
        .map(|d| (d, d.linear_angular().0.dot(v) / n))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(d, _)| *d)
}

/// The order in which a pass that stalled tries the ways on, as a hand on a wall does: the
/// direction towards the probe's side `hand` first, then straight on along `arrival`, then
/// away from the hand, and back the way it came last. Directions are compared by their unit
/// vectors; rotations are left out.
pub(super) fn hand_order(arrival: &Vec3, hand: &Vec3, directions: &[Direction]) -> Vec<Direction> {
    let mut ds: Vec<(Direction, f64, f64)> = directions
        .iter()
        .filter(|d| !d.coord.is_rotation())
        .map(|d| {
            let u = d.linear_angular().0;
            (*d, u.dot(hand), u.dot(arrival))
        })
        .collect();
    let back = |a: f64| a < -std::f64::consts::FRAC_1_SQRT_2;
    ds.sort_by(|x, y| {
        back(x.2)
            .cmp(&back(y.2))
            .then(y.1.total_cmp(&x.1))
            .then(y.2.total_cmp(&x.2))
    });
    ds.into_iter().map(|d| d.0).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path_of(points: &[Vec3]) -> ArcPath {
        let mut p = ArcPath::new(1e-4);
        for (i, q) in points.iter().enumerate() {
            p.push(*q, i);
        }
        p
    }

    /// Samples every 0.5 mm along a polyline through `corners`.
    fn polyline(corners: &[Vec3]) -> Vec<Vec3> {
        let mut out = vec![corners[0]];
        for w in corners.windows(2) {
            let n = ((w[1] - w[0]).norm() / 0.0005).ceil() as usize;
            for k in 1..=n {
                out.push(w[0].lerp(&w[1], k as f64 / n as f64));
            }
        }
        out
    }

    fn corners_of(points: &[Vec3], chord_m: f64, min_turn_rad: f64) -> Vec<Vec3> {
        let mut path = ArcPath::new(1e-4);
        let mut rule = CornerRule::new(chord_m, min_turn_rad);
        let mut found = Vec::new();
        for (i, q) in points.iter().enumerate() {
            if path.push(*q, i) {
                if let Some(m) = rule.update(&path) {
                    found.push(path.p[m]);
                }
            }
        }
        found
    }

    /// A robot moving +x pressed on the +y wall (force −y) of a corridor with 4 mm play, and
    /// one moving +y pressed on the −x wall (force +x): their corridors' centre lines cross at
    /// the crossing's centre.
    #[test]
    fn centre_lines_of_pressed_passes_cross_at_the_crossing_centre() {
        let a = centre_line(
            &Vec3::new(0.10, 0.052, 0.0),
            &Vec3::x(),
            &Vec3::new(0.5, -7.0, 0.0),
            0.002,
            3.5,
        );
        assert!((a.0 - Vec3::new(0.10, 0.050, 0.0)).norm() < 1e-12);
        let b = centre_line(
            &Vec3::new(0.148, 0.09, 0.0),
            &Vec3::y(),
            &Vec3::new(7.0, 0.0, 0.0),
            0.002,
            3.5,
        );
        let c = crossing(&a, &b).unwrap();
        assert!((c - Vec3::new(0.150, 0.050, 0.0)).norm() < 1e-9, "{c:?}");
        // A free sample is its own centre line; parallel lines do not cross.
        let free = centre_line(
            &Vec3::zeros(),
            &Vec3::x(),
            &Vec3::new(0.0, 1.0, 0.0),
            0.002,
            3.5,
        );
        assert_eq!(free.0, Vec3::zeros());
        assert_eq!(crossing(&a, &free), None);
    }

    /// A point is moved across a centre line onto it, keeping its place along the line, up to
    /// the given distance; farther off it is left where it is.
    #[test]
    fn onto_line_moves_across_the_line_only_within_reach() {
        let line = (Vec3::new(1.75, 0.0, 0.0), Vec3::y());
        let p = Vec3::new(1.7424, 3.3472, 0.0);
        let on = onto_line(&p, &line, 0.008);
        assert!((on - Vec3::new(1.75, 3.3472, 0.0)).norm() < 1e-12, "{on:?}");
        assert_eq!(onto_line(&p, &line, 0.005), p);
    }

    /// A stall in the +x, +y corner of a dead end (the walls push −x and −y) is half a play
    /// off each wall.
    #[test]
    fn a_stall_centre_is_half_a_play_off_the_walls_felt() {
        let axes = [Vec3::x(), -Vec3::x(), Vec3::y(), -Vec3::y()];
        let c = stall_centre(
            &Vec3::new(0.352, 0.052, 0.0),
            &Vec3::new(-6.0, -7.0, 0.0),
            &axes,
            0.002,
            3.5,
        );
        assert!((c - Vec3::new(0.350, 0.050, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn chord_turn_is_the_angle_between_the_chords() {
        let t = chord_turn(&Vec3::zeros(), &Vec3::x(), &Vec3::new(1.0, 1.0, 0.0)).unwrap();
        assert!((t - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let straight = chord_turn(&Vec3::zeros(), &Vec3::x(), &Vec3::new(2.0, 0.0, 0.0));
        assert!(straight.unwrap().abs() < 1e-7);
        assert_eq!(chord_turn(&Vec3::zeros(), &Vec3::zeros(), &Vec3::x()), None);
    }

    #[test]
    fn arc_path_ignores_motion_below_its_least_step() {
        let mut p = ArcPath::new(0.001);
        assert!(p.push(Vec3::zeros(), 0));
        assert!(!p.push(Vec3::new(0.0005, 0.0, 0.0), 1));
        assert!(p.push(Vec3::new(0.002, 0.0, 0.0), 2));
        assert_eq!(p.len(), 2);
        assert!((p.length_m() - 0.002).abs() < 1e-12);
        assert_eq!(p.sample, vec![0, 2]);
        assert_eq!(p.at(0.001), 0);
        assert_eq!(p.at(0.003), 1);
    }

    /// A right-angled corner at (0.1, 0) is found once, within a chord of the corner.
    #[test]
    fn a_square_corner_is_one_corner_at_the_turn() {
        let pts = polyline(&[
            Vec3::zeros(),
            Vec3::new(0.1, 0.0, 0.0),
            Vec3::new(0.1, 0.1, 0.0),
        ]);
        let found = corners_of(&pts, 0.01, 0.5);
        assert_eq!(found.len(), 1, "{found:?}");
        assert!((found[0] - Vec3::new(0.1, 0.0, 0.0)).norm() < 0.002);
    }

    /// A quarter circle of radius 0.1 m drawn as ten 9° segments is no corner.
    #[test]
    fn a_polyline_arc_of_gentle_bends_has_no_corner() {
        let arc: Vec<Vec3> = (0..=10)
            .map(|k| {
                let a = std::f64::consts::FRAC_PI_2 * k as f64 / 10.0;
                Vec3::new(0.1 * a.sin(), 0.1 * (1.0 - a.cos()), 0.0)
            })
            .collect();
        let mut corners = vec![Vec3::new(-0.05, 0.0, 0.0)];
        corners.extend(arc);
        corners.push(Vec3::new(0.1, 0.2, 0.0));
        assert!(corners_of(&polyline(&corners), 0.01, 0.5).is_empty());
    }

    /// Sensor noise of 20 µm on a straight pass makes no corner.
    #[test]
    fn a_noisy_straight_pass_has_no_corner() {
        let pts: Vec<Vec3> = (0..400)
            .map(|k| {
                let wobble = 2e-5 * ((k * 7919 % 13) as f64 / 6.0 - 1.0);
                Vec3::new(k as f64 * 0.0005, wobble, 0.0)
            })
            .collect();
        let mut path = ArcPath::new(1e-4);
        let mut rule = CornerRule::new(0.01, 0.5);
        for (i, q) in pts.iter().enumerate() {
            if path.push(*q, i) {
                assert_eq!(rule.update(&path), None);
            }
        }
        assert_eq!(path_of(&pts).len(), path.len());
    }

    /// On for a while, off for longer than the settling length: one divergence at the last
    /// sample on; back on for longer than it: one rejoin at the first sample on. A blip off
    /// shorter than the settling length is nothing.
    #[test]
    fn a_path_is_left_and_rejoined_only_after_the_settling_length() {
        let mut rule = PathRule::new(0.006);
        let mut events = Vec::new();
        let on = |i: usize| !(20..60).contains(&i) && !(80..82).contains(&i);
        for i in 0..120 {
            // 0.5 mm a sample.
            if let Some(e) = rule.update(on(i), i as f64 * 0.0005, i) {
                events.push((i, e));
            }
        }
        assert_eq!(
            events,
            vec![(32, PathEvent::Diverged(19)), (72, PathEvent::Rejoined(60))]
        );
    }

    #[test]
    fn the_goal_stretch_is_where_the_signal_is_on() {
        let mut rule = GoalRule::default();
        let signal = [false, true, true, true, false, false, true, true];
        let mut closed = Vec::new();
        for (i, g) in signal.iter().enumerate() {
            closed.extend(rule.update(*g, i));
        }
        assert_eq!(closed, vec![(1, 3)]);
        assert_eq!(rule.close(7), Some((6, 7)));
        assert_eq!(rule.close(7), None);
    }

    fn dirs() -> Vec<Direction> {
        ["+x", "-x", "+y", "-y"]
            .iter()
            .map(|s| s.parse().unwrap())
            .collect()
    }

    #[test]
    fn the_leave_direction_is_the_nearest_search_direction() {
        let d = leave_direction(&Vec3::new(0.3, -1.0, 0.0), &dirs()).unwrap();
        assert_eq!(d, "-y".parse().unwrap());
        assert_eq!(leave_direction(&Vec3::zeros(), &dirs()), None);
    }

    /// Moving +x with the probe pressing +y (the left hand): left first, then straight on,
    /// then right, then back.
    #[test]
    fn a_stalled_pass_tries_the_ways_on_as_a_hand_on_the_wall() {
        let order = hand_order(&Vec3::x(), &Vec3::y(), &dirs());
        let names: Vec<String> = order.iter().map(|d| d.to_string()).collect();
        assert_eq!(names, ["+y", "+x", "-y", "-x"]);
        let order = hand_order(&Vec3::x(), &-Vec3::y(), &dirs());
        let names: Vec<String> = order.iter().map(|d| d.to_string()).collect();
        assert_eq!(names, ["-y", "+x", "+y", "-x"]);
    }
}
