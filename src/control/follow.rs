//! One pass of constraint-space following: start in a search direction, follow the constraint
//! with the probing wrench applied, and stop where motion cannot continue (Simonič 2024,
//! Sec. 3.1–3.2). This is the motion primitive the graph discoverer (Algorithm 1) is built on.
//!
//! - **Motion not possible**: during the start window the set-point pushes along the search
//!   direction without probing; motion is confirmed once the measured progress along that
//!   direction has stayed at or above `start_progress_m` for `start_confirm_s` without the
//!   robot being blocked along it (a contact wrench within `tangent.blocked_angle_rad` of the
//!   reverse direction). If that does not happen within
//!   `start_window_s`, the pass ends with [`StopReason::NotPossible`]. Progress is measured
//!   *along* the direction so that a robot which only rattles in its grasp compliance
//!   (≈ 0.7 mm at 10 N in the simulator) does not count as moving, and a blocked robot is not
//!   confirmed so that one which crosses the free play of a groove (2 mm for a centred peg at
//!   2 mm clearance) and then meets the wall does not count either.
//! - **Motion cannot continue**: while following, if the displacement over the last
//!   `stall_window_s` is below `stall_progress_m` (defaults: 2 mm in 0.3 s, against 15 mm at the
//!   default 0.05 m/s), the pass ends with [`StopReason::Stalled`].
//! - It also stops when the plant's goal signal rises ([`StopReason::Goal`]; a pass that starts
//!   inside the goal stops only after leaving and re-entering it), after `max_pass_time_s`
//!   ([`StopReason::TimeLimit`]), when the observer asks ([`StopReason::Observer`]), and on a
//!   plant error (returned as `Err`).
//!
//! ```
//! use contex::control::{follow, CsfConfig, PathSample, StopReason};
//! # use contex::math::{Pose, Twist, Wrench};
//! # use contex::world::{Measurement, Plant, PlantError};
//! # /// A TCP that cannot move: every pass is "not possible".
//! # struct Wall(Measurement);
//! # impl Plant for Wall {
//! #     fn step(&mut self, _: &Wrench) -> Result<Measurement, PlantError> { self.0.time_s += 0.001; Ok(self.0) }
//! #     fn measurement(&self) -> Measurement { self.0 }
//! #     fn control_period_s(&self) -> f64 { 0.001 }
//! #     fn reset(&mut self) -> Result<Measurement, PlantError> { Ok(self.0) }
//! # }
//! # let mut plant = Wall(Measurement::default());
//! let mut path: Vec<PathSample> = Vec::with_capacity(10_000);
//! let outcome = follow(&mut plant, "+x".parse()?, "+n".parse()?, &CsfConfig::default(), &mut (), &mut path)?;
//! assert_eq!(outcome.reason, StopReason::NotPossible);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use serde::{Deserialize, Serialize};

use super::csf::{ConfigError, CsfConfig, CsfController, Phase};
use super::frame::FsFrame;
use super::ring::Ring;
use super::space::{direction6, PoseMetric, Vec6};
use crate::math::{Pose, Wrench};
use crate::spec::{Direction, Probe};
use crate::world::{Measurement, Plant, PlantError};

/// When a pass stops.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StopConfig {
    /// Time allowed for the first `start_progress_m` along the search direction, in s. Typical
    /// 0.3–1; default 0.5 (free motion covers 2 mm in ≈ 0.1 s with the default gains).
    pub start_window_s: f64,
    /// Progress along the search direction that confirms motion is possible, in m (lever metric).
    /// Default 2 mm, above the ≈ 0.7 mm a 10 N push deflects grasp and wall in the simulator.
    /// In a groove the robot may also cross its free play before it meets a wall (2 mm for a
    /// centred peg at 2 mm clearance), which is why progress alone does not confirm a start
    /// (see `start_confirm_s`).
    pub start_progress_m: f64,
    /// How long the robot must stay past `start_progress_m` without being blocked along the
    /// search direction (see [`super::TangentConfig::blocked_angle_rad`]) before the motion counts
    /// as possible, in s (rounded up to whole samples). A robot that crosses the free play of a
    /// groove and meets its wall is blocked within a few samples. Typical 0.03–0.1; default
    /// 0.05 (5 samples, one tangent window).
    pub start_confirm_s: f64,
    /// Sliding window of the stall test, in s. Default 0.3.
    pub stall_window_s: f64,
    /// Displacement over the stall window below which motion cannot continue, in m (lever
    /// metric). Default 2 mm.
    pub stall_progress_m: f64,
    /// Longest pass, in s of robot time. Default 60.
    pub max_pass_time_s: f64,
    /// Whether a start that keeps advancing (at least half of `start_progress_m` per
    /// `start_confirm_s`) counts as motion although the wrench opposes it. Off by default: in a
    /// groove the robot that has crossed its play still advances a little while it presses
    /// into the wall. On for joint chains, whose return springs resist every motion.
    pub advance_against_resistance: bool,
    /// Whether the pass ends when the goal signal rises ([`StopReason::Goal`]). Default
    /// `true`; a discovery tour that records where the signal is on and goes on sets it off.
    pub stop_at_goal: bool,
}

impl Default for StopConfig {
    fn default() -> Self {
        Self {
            start_window_s: 0.5,
            start_progress_m: 0.002,
            start_confirm_s: 0.05,
            stall_window_s: 0.3,
            stall_progress_m: 0.002,
            max_pass_time_s: 60.0,
            advance_against_resistance: false,
            stop_at_goal: true,
        }
    }
}

impl StopConfig {
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        for (field, value) in [
            ("stop.start_window_s", self.start_window_s),
            ("stop.start_progress_m", self.start_progress_m),
            ("stop.start_confirm_s", self.start_confirm_s),
            ("stop.stall_window_s", self.stall_window_s),
            ("stop.stall_progress_m", self.stall_progress_m),
            ("stop.max_pass_time_s", self.max_pass_time_s),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(ConfigError::Invalid {
                    field,
                    value,
                    expected: "a positive number",
                });
            }
        }
        Ok(())
    }
}

/// Why a pass ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum StopReason {
    /// No progress along the search direction within the start window.
    NotPossible,
    /// Motion cannot continue: too little displacement over the stall window.
    Stalled,
    /// The plant's goal signal rose.
    Goal,
    /// The pass reached `max_pass_time_s`.
    TimeLimit,
    /// The observer asked to stop.
    Observer,
}

/// What one pass did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PassOutcome {
    /// Why it ended.
    pub reason: StopReason,
    /// Translational path length, in m (summed in steps of at least the tangent filter's
    /// `min_motion_m`, so sensor noise at a standstill does not add up).
    pub distance_m: f64,
    /// Rotational path length, in rad (likewise, in steps of `min_motion_m / lever`).
    pub rotation_rad: f64,
    /// Robot time of the pass, in s.
    pub robot_time_s: f64,
    /// The measured pose when it ended.
    pub final_pose: Pose,
    /// Number of samples pushed to the path.
    pub samples: usize,
}

/// One recorded sample of a pass, taken every `tangent.sample_period_s`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PathSample {
    /// Plant time, in s.
    pub time_s: f64,
    /// Measured TCP pose.
    pub pose: Pose,
    /// Measured wrench (environment on the TCP, world frame).
    pub wrench: Wrench,
    /// Commanded wrench (impedance + probing).
    pub command: Wrench,
    /// The probing part of the command.
    pub probe: Wrench,
    /// Translational FS frame.
    pub frame: FsFrame,
    /// Rotational FS frame.
    pub angular_frame: FsFrame,
    /// Set-point of the impedance law.
    pub setpoint: Pose,
    /// Phase of the pass.
    pub phase: Phase,
    /// Whether the plant's goal signal was on.
    pub goal: bool,
}

/// The observer's answer at a sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ObserverAction {
    /// Go on.
    Continue,
    /// End the pass with [`StopReason::Observer`].
    Stop,
}

/// Watches a pass sample by sample, and may stop it (the discoverer stops at an existing node or
/// where the path rejoins an earlier one). `()` observes nothing; a closure
/// `FnMut(&PathSample) -> ObserverAction` is an observer too.
pub trait PassObserver {
    /// Called at every sample, after it has been pushed to the path.
    fn on_sample(&mut self, sample: &PathSample) -> ObserverAction;
}

impl PassObserver for () {
    fn on_sample(&mut self, _sample: &PathSample) -> ObserverAction {
        ObserverAction::Continue
    }
}

impl<F: FnMut(&PathSample) -> ObserverAction> PassObserver for F {
    fn on_sample(&mut self, sample: &PathSample) -> ObserverAction {
        self(sample)
    }
}

/// Why a pass could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FollowError {
    /// The configuration or the start direction is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The plant failed.
    #[error(transparent)]
    Plant(#[from] PlantError),
}

/// Run one pass from the plant's current pose: start in `start`, follow with `probe`, push one
/// [`PathSample`] per sample period to `path` (reserve it to keep the loop allocation-free),
/// and report why and where it stopped. The plant is left where the pass ended.
pub fn follow<P, O>(
    plant: &mut P,
    start: Direction,
    probe: Probe,
    cfg: &CsfConfig,
    observer: &mut O,
    path: &mut Vec<PathSample>,
) -> Result<PassOutcome, FollowError>
where
    P: Plant + ?Sized,
    O: PassObserver + ?Sized,
{
    let mut ctrl = CsfController::new(cfg, plant.control_period_s())?;
    let mut m = plant.measurement();
    ctrl.reset(&m, start)?;
    ctrl.set_probe(probe);
    let metric = ctrl.metric();
    let direction = direction6(start);
    let stop = &cfg.stop;
    let sample_period_s = ctrl.steps_per_sample() as f64 * plant.control_period_s();
    let stall_samples = (stop.stall_window_s / sample_period_s).ceil().max(1.0) as usize;
    let confirm_samples = (stop.start_confirm_s / sample_period_s - 1e-9)
        .ceil()
        .max(1.0) as usize;
    let mut start = StartCheck {
        confirm_samples,
        clear_samples: 0,
        last_progress_m: 0.0,
        min_advance_m: stop.start_progress_m / (2.0 * confirm_samples as f64),
    };
    // Counting steps as well as reading the plant clock means a plant whose clock does not
    // advance still ends at the time limit instead of hanging.
    let max_steps = (stop.max_pass_time_s / plant.control_period_s()).ceil() as u64;
    let mut window: Ring<Pose> = Ring::with_capacity(stall_samples + 1);
    let mut odometer = Odometer::new(cfg.tangent.min_motion_m, cfg.setpoint.lever_m_per_rad);
    let start_pose = m.pose;
    let t0 = m.time_s;
    let mut goal_armed = !m.goal_reached;
    let mut samples = 0usize;
    let mut steps = 0u64;
    let reason = loop {
        let elapsed_s = m.time_s - t0;
        if goal_armed && m.goal_reached && stop.stop_at_goal {
            break StopReason::Goal;
        }
        goal_armed |= !m.goal_reached;
        if elapsed_s >= stop.max_pass_time_s || steps >= max_steps {
            break StopReason::TimeLimit;
        }
        let command = ctrl.command(&m);
        if ctrl.sampled() {
            odometer.push(&m.pose);
            let sample = PathSample {
                time_s: m.time_s,
                pose: m.pose,
                wrench: m.wrench,
                command,
                probe: ctrl.probing_wrench(),
                frame: *ctrl.linear_frame(),
                angular_frame: *ctrl.angular_frame(),
                setpoint: *ctrl.desired_pose(),
                phase: ctrl.phase(),
                goal: m.goal_reached,
            };
            path.push(sample);
            samples += 1;
            if observer.on_sample(&sample) == ObserverAction::Stop {
                break StopReason::Observer;
            }
            window.push(m.pose);
            if let Some(reason) = progress_check(
                &mut ctrl,
                &mut start,
                &metric,
                &window,
                &start_pose,
                &direction,
                &m,
                elapsed_s,
                stop,
            ) {
                break reason;
            }
        }
        m = plant.step(&command)?;
        steps += 1;
    };
    Ok(PassOutcome {
        reason,
        distance_m: odometer.distance_m,
        rotation_rad: odometer.rotation_rad,
        robot_time_s: m.time_s - t0,
        final_pose: m.pose,
        samples,
    })
}

/// Samples of unblocked progress seen so far in the start phase.
struct StartCheck {
    confirm_samples: usize,
    clear_samples: usize,
    /// Progress along the search direction at the previous sample, in m.
    last_progress_m: f64,
    /// Advance per sample that counts as still moving although the wrench opposes the
    /// motion, in m: half the start progress over the confirmation window (1 mm in 50 ms by
    /// default, 0.02 m/s).
    min_advance_m: f64,
}

/// The start and stall tests at a sample; switches the controller to following once motion is
/// confirmed.
#[allow(clippy::too_many_arguments)]
fn progress_check(
    ctrl: &mut CsfController,
    start: &mut StartCheck,
    metric: &PoseMetric,
    window: &Ring<Pose>,
    start_pose: &Pose,
    direction: &Vec6,
    m: &Measurement,
    elapsed_s: f64,
    stop: &StopConfig,
) -> Option<StopReason> {
    match ctrl.phase() {
        Phase::Starting => {
            let progress = metric.delta(start_pose, &m.pose).dot(direction);
            // A wrench against the motion means a wall only if the robot stops: a spring-loaded
            // joint (a door handle) resists all the way and still moves.
            let advancing = stop.advance_against_resistance
                && progress - start.last_progress_m >= start.min_advance_m;
            start.last_progress_m = progress;
            if progress >= stop.start_progress_m && (!ctrl.blocked() || advancing) {
                start.clear_samples += 1;
            } else {
                start.clear_samples = 0;
            }
            if start.clear_samples >= start.confirm_samples {
                ctrl.begin_following();
                None
            } else if elapsed_s >= stop.start_window_s {
                Some(StopReason::NotPossible)
            } else {
                None
            }
        }
        Phase::Following => {
            let (Some(newest), Some(oldest)) =
                (window.back(0), window.back(window.len().saturating_sub(1)))
            else {
                return None;
            };
            (window.is_full() && metric.delta(oldest, newest).norm() < stop.stall_progress_m)
                .then_some(StopReason::Stalled)
        }
    }
}

/// Path length summed in steps of at least a minimum length, so that sensor noise at a
/// standstill does not accumulate.
struct Odometer {
    min_step_m: f64,
    min_step_rad: f64,
    anchor: Option<Pose>,
    anchor_rot: Option<Pose>,
    distance_m: f64,
    rotation_rad: f64,
}

impl Odometer {
    fn new(min_step_m: f64, lever_m_per_rad: f64) -> Self {
        Self {
            min_step_m,
            min_step_rad: min_step_m / lever_m_per_rad,
            anchor: None,
            anchor_rot: None,
            distance_m: 0.0,
            rotation_rad: 0.0,
        }
    }

    fn push(&mut self, pose: &Pose) {
        let a = *self.anchor.get_or_insert(*pose);
        let d = (pose.position_m - a.position_m).norm();
        if d >= self.min_step_m {
            self.distance_m += d;
            self.anchor = Some(*pose);
        }
        let a = *self.anchor_rot.get_or_insert(*pose);
        let r = a.orientation.angle_to(&pose.orientation);
        if r >= self.min_step_rad {
            self.rotation_rad += r;
            self.anchor_rot = Some(*pose);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::mock::MockPlant;
    use super::*;
    use crate::control::FollowSpace;
    use crate::math::Vec3;

    /// The default configuration with the mock plant's compliance: it has no grasp spring,
    /// only its 50 kN/m walls (the default is the simulator's grasp and walls in series).
    fn mock_config() -> CsfConfig {
        let mut cfg = CsfConfig::default();
        cfg.tangent.compliance_m_per_n = 1.0 / 50_000.0;
        cfg
    }

    fn run(
        plant: &mut MockPlant,
        dir: &str,
        probe: &str,
        cfg: &CsfConfig,
    ) -> (PassOutcome, Vec<PathSample>) {
        let mut path = Vec::with_capacity(20_000);
        let out = follow(
            plant,
            dir.parse().unwrap(),
            probe.parse().unwrap(),
            cfg,
            &mut (),
            &mut path,
        )
        .unwrap();
        (out, path)
    }

    #[test]
    fn moves_along_the_channel_and_stalls_at_the_end_wall() {
        let mut plant = MockPlant::channel_x(0.1, 0.0005);
        let (out, path) = run(&mut plant, "+x", "none", &mock_config());
        assert_eq!(out.reason, StopReason::Stalled, "{out:?}");
        let p = out.final_pose.position_m;
        assert!((p.x - 0.1).abs() < 1e-3 && p.y.abs() < 1e-3, "{p:?}");
        assert!((out.distance_m - 0.1).abs() < 5e-3, "{out:?}");
        // 0.1 m at 0.05 m/s is 2 s, plus the stall window.
        assert!(out.robot_time_s > 2.0 && out.robot_time_s < 3.0, "{out:?}");
        assert!(path
            .windows(2)
            .all(|w| w[1].pose.position_m.x >= w[0].pose.position_m.x - 5e-4));
        // Along the way the tangent is +x and the set-point leads by at most 5 mm.
        let mid = &path[path.len() / 2];
        assert!((mid.frame.t - Vec3::x()).norm() < 0.05, "{:?}", mid.frame);
        assert!((mid.setpoint.position_m - mid.pose.position_m).norm() <= 0.005 + 1e-9);
    }

    #[test]
    fn moves_along_the_channel_while_probing_into_its_wall() {
        let mut plant = MockPlant::channel_x(0.1, 0.0005);
        let (out, _) = run(&mut plant, "+x", "-n", &mock_config());
        assert_eq!(out.reason, StopReason::Stalled, "{out:?}");
        assert!((out.final_pose.position_m.x - 0.1).abs() < 1e-3, "{out:?}");
    }

    #[test]
    fn reports_not_possible_when_started_into_a_wall() {
        for dir in ["+y", "-x", "+z"] {
            let mut plant = MockPlant::channel_x(0.1, 0.0005);
            let (out, path) = run(&mut plant, dir, "+n", &mock_config());
            assert_eq!(out.reason, StopReason::NotPossible, "{dir}: {out:?}");
            assert!((out.robot_time_s - 0.5).abs() < 0.02, "{out:?}");
            assert!(path
                .iter()
                .all(|s| s.phase == Phase::Starting && s.probe == Wrench::ZERO));
        }
    }

    #[test]
    fn pushes_one_sample_per_sample_period_and_no_more() {
        let mut plant = MockPlant::channel_x(0.1, 0.0005);
        let mut path = Vec::with_capacity(1000);
        let capacity = path.capacity();
        let out = follow(
            &mut plant,
            "+x".parse().unwrap(),
            Probe::None,
            &mock_config(),
            &mut (),
            &mut path,
        )
        .unwrap();
        assert_eq!(path.capacity(), capacity, "the path grew its allocation");
        assert_eq!(path.len(), out.samples);
        let expected = (out.robot_time_s / 0.01).round() as usize + 1;
        assert!(
            path.len() <= expected && path.len() + 1 >= expected,
            "{} vs {expected}",
            path.len()
        );
        assert!(path
            .windows(2)
            .all(|w| ((w[1].time_s - w[0].time_s) - 0.01).abs() < 1e-9));
    }

    #[test]
    fn goes_round_an_l_corner_when_probing_toward_the_turn_and_stalls_otherwise() {
        let cfg = mock_config();
        let mut plant = MockPlant::l_corner(0.05, 0.002);
        let (out, _) = run(&mut plant, "+x", "+n", &cfg);
        let p = out.final_pose.position_m;
        assert_eq!(out.reason, StopReason::Stalled, "{out:?}");
        assert!(
            p.y > 0.045 && (p.x - 0.05).abs() < 0.003,
            "went round to the far end: {p:?}"
        );
        let mut plant = MockPlant::l_corner(0.05, 0.002);
        let (out, _) = run(&mut plant, "+x", "-n", &cfg);
        let p = out.final_pose.position_m;
        assert_eq!(out.reason, StopReason::Stalled, "{out:?}");
        assert!(
            p.y.abs() < 0.003 && p.x > 0.047,
            "stalled in the corner: {p:?}"
        );
    }

    #[test]
    fn plus_and_minus_n_take_the_two_branches_of_a_t_junction() {
        let cfg = mock_config();
        for (probe, sign) in [("+n", 1.0), ("-n", -1.0)] {
            let mut plant = MockPlant::t_junction(0.05, 0.002);
            let (out, _) = run(&mut plant, "+x", probe, &cfg);
            let p = out.final_pose.position_m;
            assert_eq!(out.reason, StopReason::Stalled, "{probe}: {out:?}");
            assert!(p.y * sign > 0.045, "{probe}: {p:?}");
        }
    }

    #[test]
    fn corners_and_junctions_work_for_corridors_up_to_4_mm_wide() {
        // Clearance 0.5, 1 and 2 mm (corridor 1–4 mm wide), with wall friction 0.15.
        // Wider corridors are a known limit; see the controller's module docs.
        let cfg = mock_config();
        for c in [0.0005, 0.001, 0.002] {
            let (out, _) = run(&mut MockPlant::l_corner(0.05, c), "+x", "+n", &cfg);
            assert!(
                out.final_pose.position_m.y > 0.045,
                "L +n, c = {c}: {out:?}"
            );
            let (out, _) = run(&mut MockPlant::l_corner(0.05, c), "+x", "-n", &cfg);
            assert!(
                out.final_pose.position_m.y.abs() < 0.003,
                "L -n, c = {c}: {out:?}"
            );
            for (probe, sign) in [("+n", 1.0), ("-n", -1.0)] {
                let (out, _) = run(&mut MockPlant::t_junction(0.05, c), "+x", probe, &cfg);
                assert!(
                    out.final_pose.position_m.y * sign > 0.045,
                    "T {probe}, c = {c}: {out:?}"
                );
                assert_eq!(out.reason, StopReason::Stalled);
            }
        }
    }

    #[test]
    fn pinned_binormal_takes_the_same_branches() {
        let mut cfg = mock_config();
        cfg.frame.pin_binormal = Some("+z".parse().unwrap());
        let mut plant = MockPlant::t_junction(0.05, 0.002);
        let (out, path) = run(&mut plant, "+x", "+n", &cfg);
        assert!(out.final_pose.position_m.y > 0.045, "{out:?}");
        assert!(path.iter().all(|s| s.frame.n.z.abs() < 1e-9));
    }

    #[test]
    fn stops_at_the_goal_on_time_and_on_request() {
        let cfg = mock_config();
        let mut plant = MockPlant::channel_x(0.1, 0.0005);
        plant.goal_x_m = Some(0.06);
        let (out, _) = run(&mut plant, "+x", "none", &cfg);
        assert_eq!(out.reason, StopReason::Goal);
        assert!(out.final_pose.position_m.x > 0.06);

        let mut short = cfg.clone();
        short.stop.max_pass_time_s = 0.7;
        let mut plant = MockPlant::channel_x(0.1, 0.0005);
        let (out, _) = run(&mut plant, "+x", "none", &short);
        assert_eq!(out.reason, StopReason::TimeLimit);
        assert!((out.robot_time_s - 0.7).abs() < 1e-6, "{out:?}");

        let mut plant = MockPlant::channel_x(0.1, 0.0005);
        let mut path = Vec::new();
        let mut count = 0;
        let mut stop_after_20 = |_: &PathSample| {
            count += 1;
            if count == 20 {
                ObserverAction::Stop
            } else {
                ObserverAction::Continue
            }
        };
        let out = follow(
            &mut plant,
            "+x".parse().unwrap(),
            Probe::None,
            &cfg,
            &mut stop_after_20,
            &mut path,
        )
        .unwrap();
        assert_eq!(out.reason, StopReason::Observer);
        assert_eq!(path.len(), 20);
    }

    #[test]
    fn mixed_space_turns_until_the_rotation_stops() {
        let cfg = CsfConfig {
            space: FollowSpace::Mixed,
            ..mock_config()
        };
        // A cell that holds the position within 0.3 mm, as a bayonet's guide holds x and y: a
        // pass in the mixed space then turns, since that is all the world allows.
        let c = 0.0003;
        let mut plant = MockPlant::new(vec![(Vec3::repeat(-c), Vec3::repeat(c))]);
        plant.rot_z_limit_rad = Some(0.5);
        let (out, _) = run(&mut plant, "+rz", "none", &cfg);
        assert_eq!(out.reason, StopReason::Stalled, "{out:?}");
        let angle = crate::math::rotation_vector(&out.final_pose.orientation).z;
        assert!((angle - 0.5).abs() < 0.03, "{angle}");
        assert!((out.rotation_rad - 0.5).abs() < 0.05, "{out:?}");
        assert!(out.final_pose.position_m.norm() < 1e-3);
    }

    #[test]
    fn a_plant_error_is_returned() {
        let mut plant = MockPlant::channel_x(0.1, 0.0005);
        plant.fail_at_step = Some(100);
        let mut path = Vec::new();
        let e = follow(
            &mut plant,
            "+x".parse().unwrap(),
            Probe::None,
            &mock_config(),
            &mut (),
            &mut path,
        );
        assert!(
            matches!(e, Err(FollowError::Plant(PlantError::NonFinite { .. }))),
            "{e:?}"
        );
    }
}
