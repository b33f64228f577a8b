//! The variable-rate tangent filter (Simonič 2024, Eqs. 3–4).
//!
//! Poses are sampled every `sample_period_s` (default 10 ms, every 10th control step at 1 ms).
//! Over a window of w samples (paper: w = 5) the filter uses the long chord
//!
//! t_k = (x_k − x_{k−w}) / ‖x_k − x_{k−w}‖   while every intermediate sample x_{k−1} … x_{k−w+1}
//! lies within ε of that chord, and the one-step chord
//!
//! t_k = (x_k − x_{k−1}) / ‖x_k − x_{k−1}‖   once one does not (the path has bent, and the short
//! chord reacts w times faster),
//!
//! where x = (p, L·r) is a pose in the lever metric ([`PoseMetric`]): the position part is
//! Eq. 3 and the orientation part is Eq. 4, Δr = 2 log(q_k ⊗ q_{k−w}⁻¹). The long chord averages
//! sensor noise and the small motions a stiff grasp makes in blocked directions; the short one
//! turns corners.
//!
//! Two thresholds give the choice a hysteresis so that it does not chatter when a sample sits
//! at ε: the filter leaves the long chord when the deviation exceeds `epsilon_leave_m` and
//! returns to it only when the deviation falls below `epsilon_return_m`.
//!
//! When the robot does not move (the chosen chord is shorter than `min_motion_m`, or slower than
//! `min_speed_m_per_s`), the filter
//! keeps its last tangent: a stalled robot has no direction of motion, and noise must not
//! invent one. It also keeps it when the chord would turn the tangent by more than
//! `max_turn_rad` (default 100°): that is a rebound, not the constraint's direction.
//!
//! ```
//! use contex::control::{FollowSpace, TangentConfig, TangentFilter};
//! use contex::math::{Pose, Vec3};
//! let mut f = TangentFilter::new(&TangentConfig::default(), FollowSpace::Translation.metric(0.05));
//! for k in 0..10 {
//!     f.push(&Pose::from_position(Vec3::new(0.0005 * k as f64, 0.0, 0.0)));
//! }
//! assert!((f.tangent()[0] - 1.0).abs() < 1e-12);
//! ```
//!
//! # References
//! - M. Simonič, A. Ude, B. Nemec (2024). Hierarchical learning of robotic contact policies.
//!   Robotics and Computer-Integrated Manufacturing 86, 102657.

use serde::{Deserialize, Serialize};

use super::ring::Ring;
use super::space::{PoseMetric, Vec6};
use crate::math::Pose;

/// Largest window the filter accepts, in samples; it bounds the ring buffer.
pub const MAX_WINDOW_SAMPLES: usize = 64;

/// Settings of the tangent filter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TangentConfig {
    /// Time between pose samples, in s. Typical 0.005–0.02; default 0.01 (100 Hz, as the paper).
    pub sample_period_s: f64,
    /// Window w of the long chord, in samples (1 ..= 64). Paper and default: 5.
    pub window_samples: usize,
    /// Deviation of an intermediate sample from the long chord above which the filter switches
    /// to the one-step chord, in m (lever metric). Typical 0.1–1 mm; default 0.3 mm, well above
    /// the simulator's default 0.02 mm position noise and below the ≈ 0.6 mm a square corner
    /// produces at 0.05 m/s.
    pub epsilon_leave_m: f64,
    /// Deviation below which the filter returns to the long chord, in m; at most
    /// `epsilon_leave_m`. Default 0.15 mm.
    pub epsilon_return_m: f64,
    /// Chords shorter than this (m, lever metric) mean "not moving": the last tangent is kept.
    /// Typical 0.1–0.5 mm; default 0.15 mm (the one-step chord at 0.05 m/s is 0.5 mm; a noisy
    /// standstill chord about 0.05 mm).
    pub min_motion_m: f64,
    /// Motion slower than this, in m/s (lever metric), also counts as "not moving": a chord over
    /// k samples must be at least `min_speed_m_per_s · k · sample_period_s` long. It keeps the
    /// slow creep of a blocked robot through its grasp compliance and its wall contacts (mm/s)
    /// from turning the tangent at a dead end. Typical 0.2 × the set-point speed; default 0.01.
    pub min_speed_m_per_s: f64,
    /// A chord that turns the tangent by more than this, in rad, is ignored like a standstill.
    /// The set-point pushes along the tangent, so motion against it is a rebound (off a wall
    /// the robot has just hit, through the grasp compliance), not a direction the constraint
    /// allows; following it would drive the robot back the way it came. Default 100° (1.745), which
    /// still passes a square corner.
    pub max_turn_rad: f64,
    /// A sensed wrench above this, in N (torques count divided by the lever), marks a contact;
    /// for the next window of samples, motion along its direction is a rebound and is removed
    /// from the chord (used by [`super::CsfController`]). Default 1 N, 20 × the simulator's
    /// force noise and well below the 7 N probe.
    pub contact_threshold_n: f64,
    /// The robot counts as blocked along its tangent when it is in contact (see
    /// `contact_threshold_n`) and the sensed wrench lies within this angle, in rad, of −t: the
    /// wall is met head-on rather than slid along. Blocked, only the probe may turn the
    /// tangent (see [`ChordCorrection::blocked_towards`]), and a pass does not count as started
    /// ([`super::StopConfig::start_confirm_s`]). Default 70° (1.222): sliding along a wall tilts
    /// the wrench off the wall's normal by at most the friction angle (8.5° at μ = 0.15), so a
    /// side wall stays near 90°; an end wall is near 0°, and a rounded end (a capsule cap of
    /// the clearance's radius) is blocked unless it is met within 6 % of the clearance from
    /// its rim.
    pub blocked_angle_rad: f64,
    /// Count a head-on contact as blocked only while the robot does not advance along its
    /// tangent (by at least `min_speed_m_per_s` × the sample period since the previous sample):
    /// a return spring along the way resists a motion that goes on and is no wall (a bayonet's
    /// spring meets every push inwards head-on). Default `false`; set for slots with springs.
    pub blocked_only_at_standstill: bool,
    /// With `blocked_only_at_standstill`, a contact whose wrench lies within this angle, in rad,
    /// of −t blocks even while the robot advances: it is a wall met head-on, not a spring along
    /// the way nor a wall met at a slant. In 0 ..= `blocked_angle_rad`; default 0 (a bayonet's
    /// spring is met exactly head-on, so no angle may block a moving robot there).
    pub blocked_while_advancing_angle_rad: f64,
    /// Compliance between the measured TCP and the constraint, in m/N: the grasp (tool) spring
    /// in series with the wall. A wrench F on the TCP deflects the held object's contact
    /// point by C·F from the TCP, so the filter samples p + C·F instead of p: the motion of
    /// the TCP into a wall while the contact force builds up, and back out while it relaxes,
    /// is the compliance giving way, not the constraint's direction (the "small motions in
    /// blocked directions" of Sec. 3.1). ≥ 0; 0 samples the bare TCP. Default 7e-5, the
    /// simulator's 20 kN/m grasp in series with its 50 kN/m walls. Only the position is
    /// corrected; orientation samples are taken as measured.
    pub compliance_m_per_n: f64,
}

impl Default for TangentConfig {
    fn default() -> Self {
        Self {
            sample_period_s: 0.01,
            window_samples: 5,
            epsilon_leave_m: 3e-4,
            epsilon_return_m: 1.5e-4,
            min_motion_m: 1.5e-4,
            min_speed_m_per_s: 0.01,
            max_turn_rad: 100f64.to_radians(),
            contact_threshold_n: 1.0,
            blocked_angle_rad: 70f64.to_radians(),
            blocked_only_at_standstill: false,
            blocked_while_advancing_angle_rad: 0.0,
            compliance_m_per_n: 7e-5,
        }
    }
}

/// Which chord of Eq. 3 the filter currently uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ChordMode {
    /// The long chord over the whole window (straight path).
    Long,
    /// The one-step chord (the path has bent).
    Short,
}

/// The variable-rate tangent filter over sampled poses (Simonič 2024, Eqs. 3–4).
#[derive(Clone, Debug)]
pub struct TangentFilter {
    cfg: TangentConfig,
    metric: PoseMetric,
    samples: Ring<Pose>,
    /// Per sample, the drift removed so far (cumulative, lever metric).
    removed: Ring<Vec6>,
    removed_total: Vec6,
    mode: ChordMode,
    tangent: Vec6,
    switches: u64,
}

impl TangentFilter {
    /// A filter with an empty window and tangent +x. `cfg.window_samples` is clamped to
    /// 1 ..= [`MAX_WINDOW_SAMPLES`]; [`super::CsfConfig::validate`] reports it instead.
    pub fn new(cfg: &TangentConfig, metric: PoseMetric) -> Self {
        let mut cfg = cfg.clone();
        cfg.window_samples = cfg.window_samples.clamp(1, MAX_WINDOW_SAMPLES);
        Self {
            samples: Ring::with_capacity(cfg.window_samples + 1),
            removed: Ring::with_capacity(cfg.window_samples + 1),
            removed_total: Vec6::zeros(),
            cfg,
            metric,
            mode: ChordMode::Long,
            tangent: Vec6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            switches: 0,
        }
    }

    /// Forget all samples and start from `initial` (normalised; a zero vector keeps the old
    /// tangent) in long-chord mode.
    pub fn reset(&mut self, initial: &Vec6) {
        self.samples.clear();
        self.removed.clear();
        self.removed_total = Vec6::zeros();
        self.mode = ChordMode::Long;
        self.switches = 0;
        let norm = initial.norm();
        if norm > 0.0 && norm.is_finite() {
            self.tangent = initial / norm;
        }
    }

    /// Add the next sample and return the current unit tangent in the lever metric.
    pub fn push(&mut self, pose: &Pose) -> Vec6 {
        self.push_compensated(pose, &ChordCorrection::default())
    }

    /// Like [`TangentFilter::push`], but first corrects the chosen chord for motion that is
    /// known not to come from the constraint, as `correction` says (see [`ChordCorrection`]).
    /// [`super::CsfController`] passes the free drift of its probing wrench, the normal of the
    /// last contact and whether it is blocked; see its module docs.
    pub fn push_compensated(&mut self, pose: &Pose, correction: &ChordCorrection) -> Vec6 {
        // The drift is removed sample by sample from the one-step motion, and the chords
        // below subtract what was removed over their span: a chord that reaches back into free
        // drift loses that drift even after a wall has stopped it.
        if let Some(previous) = self.samples.back(0) {
            let step = self.metric.delta(previous, pose);
            self.removed_total += step - remove_drift(&step, &correction.drift_per_sample);
        }
        self.samples.push(*pose);
        self.removed.push(self.removed_total);
        let n = self.samples.len();
        if n < 2 {
            return self.tangent;
        }
        // Until the window has filled, the long chord spans what there is.
        let w = (n - 1).min(self.cfg.window_samples);
        let (Some(newest), Some(oldest)) = (self.samples.back(0), self.samples.back(w)) else {
            return self.tangent;
        };
        let removed_since = |age: usize| {
            self.removed_total
                - self
                    .removed
                    .back(age)
                    .copied()
                    .unwrap_or(self.removed_total)
        };
        let long = self.metric.delta(oldest, newest) - removed_since(w); // Eq. (3), Eq. (4): long chord
        let long_min_m = self.min_chord_m(w);
        if long.norm() >= long_min_m {
            let mut deviation: f64 = 0.0;
            for age in 1..w {
                if let Some(s) = self.samples.back(age) {
                    let x = self.metric.delta(oldest, s) - (removed_since(w) - removed_since(age));
                    deviation = deviation.max(distance_to_chord(&x, &long));
                }
            }
            let mode = next_mode(self.mode, deviation, &self.cfg);
            if mode != self.mode {
                self.switches += 1;
                self.mode = mode;
            }
        }
        let chord = match (self.mode, self.samples.back(1)) {
            (ChordMode::Short, Some(previous)) => {
                self.metric.delta(previous, newest) - removed_since(1) // Eq. (3): one-step chord
            }
            _ => long,
        };
        let spanned = if self.mode == ChordMode::Short { 1 } else { w };
        let chord = correction.apply(&chord);
        let len = chord.norm();
        let turn_ok = chord.dot(&self.tangent) > self.cfg.max_turn_rad.cos() * len;
        if len >= self.min_chord_m(spanned) && len.is_finite() && turn_ok {
            self.tangent = chord / len;
        }
        self.tangent
    }

    /// The shortest chord over `samples` sample periods that counts as motion.
    fn min_chord_m(&self, samples: usize) -> f64 {
        self.cfg
            .min_motion_m
            .max(self.cfg.min_speed_m_per_s * self.cfg.sample_period_s * samples as f64)
    }

    /// The current unit tangent `(t_linear, L·t_angular)` in the lever metric.
    pub fn tangent(&self) -> Vec6 {
        self.tangent
    }

    /// The chord currently in use.
    pub fn mode(&self) -> ChordMode {
        self.mode
    }

    /// How many times the chord choice has changed since the last reset.
    pub fn mode_switches(&self) -> u64 {
        self.switches
    }
}

/// Motion in a chord that is known not to come from the constraint, removed before the chord
/// becomes the tangent ([`TangentFilter::push_compensated`]). The default removes nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChordCorrection {
    /// Unit normal of a wall the robot has just touched (the direction of the wrench it
    /// exerted), or zero for none. The chord's part along it, if positive, goes: a robot that
    /// moves the way a wall pushes it is bouncing off that wall. Sliding along the wall is
    /// perpendicular to it and stays.
    pub contact_normal: Vec6,
    /// The drift (lever metric, m) that something other than the constraint (the probing
    /// wrench) has caused since the previous sample. It is removed from that sample's one-step
    /// motion, only the motion's part along it and never reversing that part, and every chord
    /// later spanning the sample loses what was removed.
    pub drift_per_sample: Vec6,
    /// `Some(d)` when the robot is blocked along its tangent: then the chord keeps only its
    /// part along the unit direction `d`, and only if positive; `d` is the direction the probe
    /// pushes (zero: no probe, so nothing is kept and the tangent stays). Blocked head-on, the
    /// robot is deflected sideways by whatever tilt the blocking wall has (a rounded dead end,
    /// a chamfer), and following that would steer it round the dead end and back; the one
    /// sideways motion that is a way on is the one the probe causes (a side branch). The drift
    /// should not be removed then ([`super::CsfController`] passes none): it *is* the new
    /// direction.
    pub blocked_towards: Option<Vec6>,
}

impl ChordCorrection {
    /// The chord less the rebound and, when blocked, less all but its part along the probe
    /// (the drift is removed per sample inside [`TangentFilter::push_compensated`]).
    fn apply(&self, chord: &Vec6) -> Vec6 {
        let chord = chord - self.contact_normal * chord.dot(&self.contact_normal).max(0.0);
        match &self.blocked_towards {
            Some(d) => d * chord.dot(d).max(0.0),
            None => chord,
        }
    }
}

/// The hysteresis of the chord choice: leave the long chord above `epsilon_leave_m`, return
/// to it below `epsilon_return_m`.
fn next_mode(mode: ChordMode, deviation_m: f64, cfg: &TangentConfig) -> ChordMode {
    match mode {
        ChordMode::Long if deviation_m > cfg.epsilon_leave_m => ChordMode::Short,
        ChordMode::Short if deviation_m < cfg.epsilon_return_m => ChordMode::Long,
        m => m,
    }
}

/// `chord` less its component along `drift`, by at most ‖drift‖ and never past zero.
fn remove_drift(chord: &Vec6, drift: &Vec6) -> Vec6 {
    let m = drift.norm();
    if !(m > 0.0 && m.is_finite()) {
        return *chord;
    }
    let u = drift / m;
    chord - u * chord.dot(&u).clamp(0.0, m)
}

/// Distance of point `x` from the segment from the origin to `c`.
fn distance_to_chord(x: &Vec6, c: &Vec6) -> f64 {
    let cc = c.norm_squared();
    if cc == 0.0 {
        return x.norm();
    }
    let s = (x.dot(c) / cc).clamp(0.0, 1.0);
    (x - c * s).norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::space::FollowSpace;
    use crate::math::{Quat, Vec3};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn at(x_mm: f64, y_mm: f64) -> Pose {
        Pose::from_position(Vec3::new(x_mm * 1e-3, y_mm * 1e-3, 0.0))
    }

    fn translation_filter(window: usize) -> TangentFilter {
        let cfg = TangentConfig {
            window_samples: window,
            ..TangentConfig::default()
        };
        TangentFilter::new(&cfg, FollowSpace::Translation.metric(0.05))
    }

    #[test]
    fn eq3_straight_path_uses_the_long_chord() {
        // Samples 0, 1, 2 mm along x with 0.1 mm of sideways wobble in the middle: the middle
        // sample lies 0.1 mm < ε = 0.3 mm from the chord (2, 0) mm, so t = (1, 0, 0).
        let mut f = translation_filter(2);
        f.push(&at(0.0, 0.0));
        f.push(&at(1.0, 0.1));
        let t = f.push(&at(2.0, 0.0));
        assert_eq!(f.mode(), ChordMode::Long);
        assert!(
            (t - Vec6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0)).norm() < 1e-12,
            "{t:?}"
        );
    }

    #[test]
    fn eq3_bent_path_uses_the_one_step_chord() {
        // Samples (0,0), (1,0), (1,1) mm: the chord is (1,1) mm and the middle sample (1,0) lies
        // 1/√2 mm ≈ 0.707 mm > ε from it, so the filter takes the one-step chord (0,1) mm: t = +y.
        let mut f = translation_filter(2);
        f.push(&at(0.0, 0.0));
        f.push(&at(1.0, 0.0));
        let t = f.push(&at(1.0, 1.0));
        assert_eq!(f.mode(), ChordMode::Short);
        assert!(
            (t - Vec6::new(0.0, 1.0, 0.0, 0.0, 0.0, 0.0)).norm() < 1e-12,
            "{t:?}"
        );
    }

    #[test]
    fn eq4_orientation_chord_is_twice_the_quaternion_log() {
        // q_{k−w} = identity, q_k = 0.2 rad about z: Δr = 2 log(q_k ⊗ q_{k−w}⁻¹) = (0, 0, 0.2);
        // with L = 0.05 m/rad the chord is 10 mm, so the unit tangent is pure +rz.
        let cfg = TangentConfig {
            window_samples: 2,
            ..TangentConfig::default()
        };
        let mut f = TangentFilter::new(&cfg, FollowSpace::Rotation.metric(0.05));
        for k in 0..3 {
            let q = Quat::from_axis_angle(&Vec3::z_axis(), 0.1 * k as f64);
            f.push(&Pose {
                position_m: Vec3::new(0.3 * k as f64, 0.0, 0.0), // ignored in rotation space
                orientation: q,
            });
        }
        assert!((f.tangent() - Vec6::new(0.0, 0.0, 0.0, 0.0, 0.0, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn keeps_the_last_tangent_when_the_robot_stands_still() {
        let mut f = translation_filter(5);
        for k in 0..10 {
            f.push(&at(0.5 * k as f64, 0.0));
        }
        // Standing at x = 4.5 mm with 0.02 mm of noise, the default sensor noise. While the
        // window still reaches back into the motion the long chord is a real one; once it has
        // filled with standstill samples the tangent must not move.
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut still = |f: &mut TangentFilter| {
            let mut n = || rng.random_range(-0.02..0.02);
            let (nx, ny) = (n(), n());
            f.push(&at(4.5 + nx, ny));
        };
        for _ in 0..6 {
            still(&mut f);
        }
        let kept = f.tangent();
        assert!(
            (kept - Vec6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0)).norm() < 0.05,
            "{kept:?}"
        );
        for _ in 0..200 {
            still(&mut f);
        }
        assert_eq!(f.tangent(), kept);
    }

    #[test]
    fn ignores_a_rebound_against_the_tangent() {
        // Moving +x, then 1 mm back (a rebound off a wall): the tangent stays +x.
        let mut f = translation_filter(5);
        for k in 0..10 {
            f.push(&at(0.5 * k as f64, 0.0));
        }
        for k in 0..10 {
            f.push(&at(4.5 - 0.1 * k as f64, 0.0));
        }
        assert!((f.tangent() - Vec6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn does_not_chatter_when_the_deviation_hovers_at_epsilon() {
        // A zigzag along x whose odd samples sit ε_leave ± 25 % of the hysteresis band off the
        // axis: with window 2 every middle sample deviates by about ε_leave. A single threshold
        // would switch at almost every sample; the hysteresis switches once.
        let run = |cfg: TangentConfig| {
            let mut f = TangentFilter::new(&cfg, FollowSpace::Translation.metric(0.05));
            let band = cfg.epsilon_leave_m - cfg.epsilon_return_m;
            let mut rng = ChaCha8Rng::seed_from_u64(3);
            for k in 0..400 {
                let y = if k % 2 == 1 {
                    cfg.epsilon_leave_m + rng.random_range(-0.25..0.25) * band.max(1e-4)
                } else {
                    0.0
                };
                f.push(&Pose::from_position(Vec3::new(k as f64 * 1e-3, y, 0.0)));
            }
            f.mode_switches()
        };
        let cfg = TangentConfig {
            window_samples: 2,
            ..TangentConfig::default()
        };
        assert!(run(cfg.clone()) <= 1, "{}", run(cfg.clone()));
        let single_threshold = TangentConfig {
            epsilon_return_m: cfg.epsilon_leave_m,
            ..cfg
        };
        assert!(run(single_threshold) > 50);
    }

    #[test]
    fn a_rebound_along_the_contact_normal_is_removed() {
        // Moving +x into a wall whose normal is −x, then bouncing back 0.3 mm per sample while
        // sliding 0.3 mm per sample along +y: only the +y motion is left, t = +y.
        let mut f = translation_filter(1);
        f.push(&at(0.0, 0.0));
        f.push(&at(0.5, 0.0));
        let normal = Vec6::new(-1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let correction = ChordCorrection {
            contact_normal: normal,
            ..ChordCorrection::default()
        };
        let t = f.push_compensated(&at(0.2, 0.3), &correction);
        assert!(
            (t - Vec6::new(0.0, 1.0, 0.0, 0.0, 0.0, 0.0)).norm() < 1e-12,
            "{t:?}"
        );
    }

    #[test]
    fn blocked_the_chord_keeps_only_its_part_along_the_probe() {
        // Moving +x into an end wall, then deflected 0.3 mm per sample along −y by a tilted
        // wall while pressing 0.1 mm further in: with the probe along +y nothing is kept and the
        // tangent stays +x; sliding +y (the probe's way) turns it to +y.
        let mut f = translation_filter(1);
        f.push(&at(0.0, 0.0));
        f.push(&at(0.5, 0.0));
        let probe = Vec6::new(0.0, 1.0, 0.0, 0.0, 0.0, 0.0);
        let blocked = ChordCorrection {
            blocked_towards: Some(probe),
            ..ChordCorrection::default()
        };
        let t = f.push_compensated(&at(0.6, -0.3), &blocked);
        assert!(
            (t - Vec6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0)).norm() < 1e-12,
            "{t:?}"
        );
        let t = f.push_compensated(&at(0.6, 0.0), &blocked);
        assert!((t - probe).norm() < 1e-12, "{t:?}");
        // Without a probe nothing is kept.
        let none = ChordCorrection {
            blocked_towards: Some(Vec6::zeros()),
            ..ChordCorrection::default()
        };
        let t = f.push_compensated(&at(0.6, 0.3), &none);
        assert!((t - probe).norm() < 1e-12, "{t:?}");
    }

    #[test]
    fn drift_removed_per_sample_stays_removed_after_contact() {
        // Four samples of 0.5 mm along x with 0.2 mm of probe drift along y each (removed),
        // then a wall stops the drift: the long chord over the window is still along x.
        let mut f = translation_filter(5);
        let drift = ChordCorrection {
            drift_per_sample: Vec6::new(0.0, 2e-4, 0.0, 0.0, 0.0, 0.0),
            ..ChordCorrection::default()
        };
        f.push_compensated(&at(0.0, 0.0), &drift);
        for k in 1..=4 {
            f.push_compensated(&at(0.5 * k as f64, 0.2 * k as f64), &drift);
        }
        let t = f.push_compensated(&at(2.5, 0.8), &ChordCorrection::default());
        assert!(
            (t - Vec6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0)).norm() < 1e-9,
            "{t:?}"
        );
    }

    #[test]
    fn slow_creep_does_not_turn_the_tangent() {
        // Moving +x, then creeping +y at 5 mm/s (0.05 mm per sample): below 0.01 m/s.
        let mut f = translation_filter(5);
        for k in 0..10 {
            f.push(&at(0.5 * k as f64, 0.0));
        }
        for k in 0..50 {
            f.push(&at(4.5, 0.05 * k as f64));
        }
        // Chords that still reach back into the motion may tilt it a little; the creep alone,
        // 2.5 mm of it, does not turn it.
        assert!(f.tangent()[0] > 0.9, "{:?}", f.tangent());
    }

    #[test]
    fn drift_compensation_removes_only_the_drift() {
        // Chord (2, 1) mm, drift (0, 0.8) mm: (2, 0.2) mm. A drift larger than the chord's part
        // along it removes that part only: (2, 0).
        let c = Vec6::new(2.0, 1.0, 0.0, 0.0, 0.0, 0.0);
        let d = Vec6::new(0.0, 0.8, 0.0, 0.0, 0.0, 0.0);
        assert!((remove_drift(&c, &d) - Vec6::new(2.0, 0.2, 0.0, 0.0, 0.0, 0.0)).norm() < 1e-12);
        assert!(
            (remove_drift(&c, &(d * 5.0)) - Vec6::new(2.0, 0.0, 0.0, 0.0, 0.0, 0.0)).norm() < 1e-12
        );
        // Motion against the drift is kept.
        assert_eq!(remove_drift(&c, &-d), c);
    }

    #[test]
    fn deviation_is_measured_from_the_segment() {
        let c = Vec6::new(2.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        assert!(
            (distance_to_chord(&Vec6::new(1.0, 1.0, 0.0, 0.0, 0.0, 0.0), &c) - 1.0).abs() < 1e-12
        );
        // Behind the start point: distance to the start point.
        assert!(
            (distance_to_chord(&Vec6::new(-3.0, 4.0, 0.0, 0.0, 0.0, 0.0), &c) - 5.0).abs() < 1e-12
        );
    }
}
