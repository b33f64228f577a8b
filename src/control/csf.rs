//! The constraint-space-following controller: tangent filter → modified Frenet–Serret frame →
//! impedance law + probing wrench, one control step at a time (Simonič 2024, Sec. 3.1).
//!
//! **Set-point.** The desired pose advances along the tangent at `speed_m_per_s`. So that it
//! cannot wind up while the robot is blocked, it is then put back on the tangent line through
//! the measured pose, at a lead λ ∈ [0, `max_lead_m`] ahead of it (in the lever metric). With
//! the stiffness only along the tangent, the lead is all the set-point does, so the tangential
//! force is bounded by K_t · `max_lead_m` (default 2000 N/m · 5 mm = 10 N), and after a stall
//! the robot restarts without a jump. In free motion the lead settles at D_t v / K_t
//! (126 N s/m · 0.05 m/s / 2000 N/m = 3.2 mm with the defaults), because Eq. 7 damps the
//! absolute velocity.
//!
//! **Spaces.** In [`FollowSpace::Translation`] (the default) the tangent is the position chord
//! and the orientation is held at its value at the start of the pass with isotropic `hold`
//! gains; [`FollowSpace::Rotation`] is the mirror image; in [`FollowSpace::Mixed`] one 6-D
//! tangent (Δp, L·Δr)/‖·‖ drives both: its linear part, normalised, is the tangent of the
//! translational FS frame and its angular part that of the rotational one. A part whose share of
//! the 6-D tangent is below 10 % leaves its frame as it was, so that noise in a coordinate the
//! world holds does not spin that frame.
//!
//! **Probe drift.** The tangent is estimated from motion, and the probing wrench itself moves
//! the robot sideways where no wall stops it (7 N against 346 N s/m: 0.02 m/s, 22° off a
//! 0.05 m/s tangent). Followed naively, that drift turns the tangent, the tangent turns n and
//! with it the probe, and the robot circles in any space wider than a few millimetres (a
//! junction, a corridor wider than the paper's grooves) and meets walls head-on. So before the
//! chord is normalised, the controller removes from it the drift its own probe would cause in
//! free space, f_s / D per FS axis, weighted by how free the robot is: by (1 − contact), where
//! contact is the share of the probe that the measured wrench opposes (a wall on the probing
//! side guides the motion, so nothing is removed), and by (1 − blocked), where blocked is the
//! measured wrench against t as a share of K_t · `max_lead_m` (blocked along t, as at a corner,
//! the probe's drift *is* the new direction, so nothing is removed). `probe.drift_compensation`
//! scales this; 0 gives the paper's plain filter. This is our addition to the paper.
//!
//! **Known limit.** In free space the compensated tangent keeps whatever direction it had, so
//! after a turn into a wide corridor the robot crosses to the probing-side wall slowly, and it
//! may reach the end of a short branch before it touches that wall; a wall follower then traces
//! round the dead end instead of stalling there. On the test plant, L corners and T junctions
//! come out right for corridors up to 4 mm wide (clearance ≤ 2 mm); at 6–10 mm they do not.
//! The drift is removed sample by sample (see [`super::ChordCorrection`]), so a long chord that
//! reaches back into free drift loses it even after a wall has stopped the robot; weighting the
//! whole chord by the contact of its newest sample tilted the tangent into the wall at every
//! first contact.
//!
//! **Compliance.** The F/T wrench deflects the grasp and the wall: the TCP moves into a wall
//! while the contact force builds up and back out while it relaxes, although the held object
//! does not move. The filter therefore samples p + C·F (`tangent.compliance_m_per_n`, the
//! simulator's grasp and wall in series by default), the contact point of the held object.
//!
//! **Rebounds.** A robot that hits a wall bounces off it through the wall and grasp
//! compliance, and the one-step chord would follow the bounce back the way it came. When the
//! sensed wrench exceeds `tangent.contact_threshold_n`, its direction is the contact normal, and
//! for the next window of samples the chord's component along that normal (motion the way the
//! wall pushes) is removed. Sliding along a wall is perpendicular to it and untouched. Where
//! the world has springs (`tangent.blocked_only_at_standstill`), a wrench that pushes along t
//! is one of them helping the motion, not a wall the robot has met (a gear lever's centring
//! spring on the way back to neutral): taken for a contact, the motion it helps would be
//! removed from the chord and the tangent would turn to the noise that is left. (Without
//! springs every sensed wrench is a wall's, also one that a tangent turning round a corner
//! has left a little behind it.)
//!
//! **Blocked.** A contact whose wrench lies within `tangent.blocked_angle_rad` of −t meets the
//! robot head-on: an end wall, a corner, a rounded dead end. The set-point's push is then
//! deflected sideways by whatever tilt the wall has, and a tangent that followed that deflection
//! slides the robot round a rounded end and back the way it came (a capsule-ended tube would be
//! traversed to and fro until the time limit). So while blocked the chord keeps only its part
//! along the probe (the probe sliding the robot into a side branch is the one way on, as at a T
//! junction), and nothing without a probe, so the pass stalls. A pass does not count as started
//! while blocked along its search direction either (see [`super::StopConfig`]). Where the world
//! has springs, a robot that still advances is not blocked (a spring along the way resists the
//! motion head-on too), unless the wrench lies within `tangent.blocked_while_advancing_angle_rad`
//! of −t: a wall met at a slant (a gear lever lifted by its return spring into the ceiling of
//! the lane behind the push-down) guides the motion and must not freeze the tangent.
//!
//! **Phases.** After [`CsfController::reset`] the controller is [`Phase::Starting`]: the tangent
//! is the search direction and no probing wrench is applied, so that "is motion possible in this
//! direction?" is asked without the probe moving the robot somewhere else. The caller (see
//! [`super::follow`]) calls [`CsfController::begin_following`] once motion is confirmed; from
//! then on the tangent comes from the filter and the probe is on.
//!
//! The controller allocates only in [`CsfController::new`]; `reset` and `command` never do.
//!
//! ```
//! use contex::control::{CsfConfig, CsfController};
//! use contex::world::Measurement;
//! let mut c = CsfController::new(&CsfConfig::default(), 0.001).unwrap();
//! let m = Measurement::default();
//! c.reset(&m, "+x".parse().unwrap()).unwrap();
//! let w = c.command(&m);
//! assert!(w.force_n.x > 0.0); // the set-point leads along +x
//! ```

use serde::{Deserialize, Serialize};

use super::follow::StopConfig;
use super::frame::FsFrame;
use super::impedance::{impedance_wrench, ImpedanceConfig, ImpedanceGains};
use super::probe::{probing_wrench, ProbeConfig};
use super::space::{direction6, join, split, FollowSpace, PoseMetric, Vec6};
use super::tangent::{
    ChordCorrection, ChordMode, TangentConfig, TangentFilter, MAX_WINDOW_SAMPLES,
};
use crate::math::{quat_exp, Pose, Vec3, Wrench};
use crate::spec::{Direction, Probe};
use crate::world::Measurement;

/// Cosine of the largest angle between the motion since the last sample and the tangent for
/// the robot to count as advancing along it (45°; see `TangentConfig::blocked_only_at_standstill`).
const ADVANCE_MIN_COS: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// A part of the 6-D tangent below this share leaves its FS frame unchanged.
const MIN_TANGENT_SHARE: f64 = 0.1;

/// How the set-point advances.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SetpointConfig {
    /// Speed of the set-point along the tangent, in m/s (lever metric: a pure rotation advances
    /// at speed / lever rad/s). Typical 0.02–0.1; default 0.05.
    pub speed_m_per_s: f64,
    /// Lever L that compares rotations with translations, in m/rad (> 0). Default 0.05, as the
    /// simulator's rotational slots.
    pub lever_m_per_rad: f64,
    /// Largest lead of the set-point over the measured pose along the tangent, in m (lever
    /// metric), > 0. It bounds the tangential force when blocked to K_t · lead: default 5 mm,
    /// i.e. 10 N at 2000 N/m, and for rotation 0.1 rad, i.e. 6 Nm at 60 Nm/rad. Because the
    /// rotational damping of Eq. 9 is large (15.5 N m s/rad), rotation saturates this bound above
    /// K_q · lead / (L · D_q) ≈ 0.39 rad/s with the defaults.
    pub max_lead_m: f64,
}

impl Default for SetpointConfig {
    fn default() -> Self {
        Self {
            speed_m_per_s: 0.05,
            lever_m_per_rad: 0.05,
            max_lead_m: 0.005,
        }
    }
}

/// Gains that hold the part of the pose a pass does not follow at its start value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct HoldConfig {
    /// Isotropic translational stiffness in N/m, ≥ 0, used in [`FollowSpace::Rotation`].
    /// Default 2000 (the paper's tangential gain).
    pub stiffness_n_per_m: f64,
    /// Isotropic rotational stiffness in Nm/rad, ≥ 0, used in [`FollowSpace::Translation`].
    /// Default 60 (the paper's tangential gain). Damping follows from Eq. 9 with the tangential
    /// desired inertia of [`ImpedanceConfig`] on every axis.
    pub stiffness_nm_per_rad: f64,
}

impl Default for HoldConfig {
    fn default() -> Self {
        Self {
            stiffness_n_per_m: 2000.0,
            stiffness_nm_per_rad: 60.0,
        }
    }
}

/// Optional world axes the FS binormals are pinned to.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FrameConfig {
    /// Pin the translational binormal to this world axis (the axis of the direction; for a
    /// rotation, its rotation axis), e.g. `Some("+z")` for a maze in the xy-plane: then
    /// n = b × t lies in the plane and `+n` is to the left of the direction of travel.
    /// Default: none (carried over by Gram–Schmidt; for starts in the xy-plane the first frame
    /// equals the +z-pinned one).
    pub pin_binormal: Option<Direction>,
    /// Pin the rotational binormal likewise. Default: none.
    pub pin_angular_binormal: Option<Direction>,
    /// The plane of a [`FollowSpace::Mixed`] pass, spanned by one translation and one rotation
    /// (a bayonet: `Some(["+z", "+rz"])`), the 6-D counterpart of a pinned binormal: the probe
    /// `±n` is the 6-D tangent turned by ±90° in this plane, from the first direction towards
    /// the second (moving along `+z`, `+n` turns about `+rz`; moving along `+rz`, `+n` pushes
    /// along `−z`), as a force of `probe.force_n` for its translational part and a torque of
    /// `probe.torque_nm` for its rotational part; `±b` probes nothing. Without it the two 3-D
    /// frames' normals point across the plane, into the coordinates the world holds, and the
    /// probe never turns the robot into a side branch. Default: none.
    pub plane: Option<[Direction; 2]>,
    /// With `pin_binormal`, a translational tangent within this angle, in rad, of the plane
    /// across the pin is projected into the plane: motion along the pin while the pass goes
    /// along the plane is not the constraint's direction (a gear lever's return spring lifts
    /// it while it moves along the lane behind the push-down, and a tangent that followed the
    /// lift would meet the lane's ceiling at a slant). A tangent farther out of the plane (a
    /// pass down the push-down) is followed as it is. In 0 ..< π/2; default 0 (off).
    pub plane_snap_rad: f64,
}

/// Everything the CSF controller and a pass need.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CsfConfig {
    /// The part of the pose that is followed. Default: translation.
    pub space: FollowSpace,
    /// The tangent filter (Eqs. 3–4).
    pub tangent: TangentConfig,
    /// Pinning of the FS frames.
    pub frame: FrameConfig,
    /// The impedance law (Eqs. 7–9).
    pub impedance: ImpedanceConfig,
    /// The set-point.
    pub setpoint: SetpointConfig,
    /// Holding what is not followed.
    pub hold: HoldConfig,
    /// The probing wrench.
    pub probe: ProbeConfig,
    /// When a pass stops.
    pub stop: StopConfig,
}

/// A configuration or a call that cannot work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// A number outside its valid range.
    #[error("CSF config field `{field}` = {value} is invalid; expected {expected}")]
    Invalid {
        /// Dotted path of the field, e.g. `setpoint.speed_m_per_s`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What would be valid.
        expected: &'static str,
    },
    /// The plant's control period is not a positive finite number.
    #[error(
        "the plant's control period {control_period_s} s is invalid; expected a positive number"
    )]
    ControlPeriod {
        /// The control period in s.
        control_period_s: f64,
    },
    /// A pass was asked to start in a direction its space does not follow.
    #[error("cannot start in direction {direction} while following {space:?}; use a space that contains it (Mixed follows both)")]
    DirectionOutsideSpace {
        /// The requested start direction.
        direction: Direction,
        /// The configured space.
        space: FollowSpace,
    },
}

impl CsfConfig {
    /// Check every number; the first problem names its field and what would be valid.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let check = |field, value: f64, ok: bool, expected| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(ConfigError::Invalid {
                    field,
                    value,
                    expected,
                })
            }
        };
        let t = &self.tangent;
        check(
            "tangent.sample_period_s",
            t.sample_period_s,
            t.sample_period_s > 0.0,
            "a positive number of seconds",
        )?;
        check(
            "tangent.window_samples",
            t.window_samples as f64,
            (1..=MAX_WINDOW_SAMPLES).contains(&t.window_samples),
            "1 to 64 samples",
        )?;
        check(
            "tangent.epsilon_leave_m",
            t.epsilon_leave_m,
            t.epsilon_leave_m > 0.0,
            "a positive length",
        )?;
        check(
            "tangent.epsilon_return_m",
            t.epsilon_return_m,
            t.epsilon_return_m >= 0.0 && t.epsilon_return_m <= t.epsilon_leave_m,
            "a length from 0 to epsilon_leave_m",
        )?;
        check(
            "tangent.min_motion_m",
            t.min_motion_m,
            t.min_motion_m > 0.0,
            "a positive length",
        )?;
        check(
            "tangent.min_speed_m_per_s",
            t.min_speed_m_per_s,
            t.min_speed_m_per_s >= 0.0,
            "a non-negative speed",
        )?;
        check(
            "tangent.max_turn_rad",
            t.max_turn_rad,
            t.max_turn_rad > 0.0,
            "a positive angle",
        )?;
        let i = &self.impedance;
        for (field, k, expected) in [
            (
                "impedance.stiffness_n_per_m",
                &i.stiffness_n_per_m,
                "non-negative stiffnesses",
            ),
            (
                "impedance.stiffness_nm_per_rad",
                &i.stiffness_nm_per_rad,
                "non-negative stiffnesses",
            ),
            (
                "impedance.desired_inertia_n_per_m",
                &i.desired_inertia_n_per_m,
                "non-negative numbers",
            ),
            (
                "impedance.desired_inertia_nm_per_rad",
                &i.desired_inertia_nm_per_rad,
                "non-negative numbers",
            ),
        ] {
            for v in k.iter() {
                check(field, *v, *v >= 0.0, expected)?;
            }
        }
        let s = &self.setpoint;
        check(
            "setpoint.speed_m_per_s",
            s.speed_m_per_s,
            s.speed_m_per_s > 0.0,
            "a positive speed",
        )?;
        check(
            "setpoint.lever_m_per_rad",
            s.lever_m_per_rad,
            s.lever_m_per_rad > 0.0,
            "a positive length per radian",
        )?;
        check(
            "setpoint.max_lead_m",
            s.max_lead_m,
            s.max_lead_m > 0.0,
            "a positive length",
        )?;
        let h = &self.hold;
        check(
            "hold.stiffness_n_per_m",
            h.stiffness_n_per_m,
            h.stiffness_n_per_m >= 0.0,
            "a non-negative stiffness",
        )?;
        check(
            "hold.stiffness_nm_per_rad",
            h.stiffness_nm_per_rad,
            h.stiffness_nm_per_rad >= 0.0,
            "a non-negative stiffness",
        )?;
        check(
            "tangent.blocked_angle_rad",
            t.blocked_angle_rad,
            t.blocked_angle_rad >= 0.0 && t.blocked_angle_rad < std::f64::consts::FRAC_PI_2,
            "an angle from 0 to below π/2",
        )?;
        check(
            "tangent.blocked_while_advancing_angle_rad",
            t.blocked_while_advancing_angle_rad,
            t.blocked_while_advancing_angle_rad >= 0.0
                && t.blocked_while_advancing_angle_rad <= t.blocked_angle_rad,
            "an angle from 0 to tangent.blocked_angle_rad",
        )?;
        check(
            "frame.plane_snap_rad",
            self.frame.plane_snap_rad,
            self.frame.plane_snap_rad >= 0.0
                && self.frame.plane_snap_rad < std::f64::consts::FRAC_PI_2,
            "an angle from 0 to below π/2",
        )?;
        check(
            "tangent.compliance_m_per_n",
            t.compliance_m_per_n,
            t.compliance_m_per_n >= 0.0,
            "a non-negative compliance",
        )?;
        check(
            "tangent.contact_threshold_n",
            t.contact_threshold_n,
            t.contact_threshold_n > 0.0,
            "a positive force",
        )?;
        let p = &self.probe;
        check(
            "probe.drift_compensation",
            p.drift_compensation,
            (0.0..=1.0).contains(&p.drift_compensation),
            "a share from 0 to 1",
        )?;
        check(
            "probe.force_n",
            p.force_n,
            p.force_n >= 0.0,
            "a non-negative force",
        )?;
        check(
            "probe.torque_nm",
            p.torque_nm,
            p.torque_nm >= 0.0,
            "a non-negative torque",
        )?;
        self.stop.validate()
    }
}

/// Where the controller is in a pass.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Phase {
    /// Pushing along the search direction without probing, to see whether motion is possible.
    #[default]
    Starting,
    /// Following the constraint with the filtered tangent and the probing wrench.
    Following,
}

/// The CSF controller, one control step per [`CsfController::command`].
#[derive(Clone, Debug)]
pub struct CsfController {
    cfg: CsfConfig,
    metric: PoseMetric,
    filter: TangentFilter,
    gains: ImpedanceGains,
    control_period_s: f64,
    steps_per_sample: u32,
    step_in_sample: u32,
    sampled: bool,
    tangent: Vec6,
    linear: FsFrame,
    angular: FsFrame,
    pin_linear: Option<Vec3>,
    pin_angular: Option<Vec3>,
    desired: Pose,
    hold: Pose,
    contact_normal: Vec6,
    contact_hold: usize,
    blocked_share: f64,
    blocked: bool,
    /// The measured pose at the previous sample (`None` right after `reset`).
    last_sample: Option<Pose>,
    phase: Phase,
    probe: Probe,
    last_impedance: Wrench,
    last_probe: Wrench,
}

impl CsfController {
    /// A controller for a plant with control period `control_period_s`. Pose samples are taken
    /// every round(sample_period / control_period) steps (at least every step).
    pub fn new(cfg: &CsfConfig, control_period_s: f64) -> Result<Self, ConfigError> {
        cfg.validate()?;
        if !(control_period_s > 0.0 && control_period_s.is_finite()) {
            return Err(ConfigError::ControlPeriod { control_period_s });
        }
        let ratio = (cfg.tangent.sample_period_s / control_period_s).round();
        let steps_per_sample = if ratio >= 1.0 {
            ratio.min(u32::MAX as f64) as u32
        } else {
            1
        };
        let metric = cfg.space.metric(cfg.setpoint.lever_m_per_rad);
        let follow = cfg.impedance.gains_on_lever(cfg.setpoint.lever_m_per_rad);
        // Held parts must not depend on the frame, so they use the tangential inertia term
        // for every axis.
        let hold = ImpedanceGains::isotropic(
            cfg.hold.stiffness_n_per_m,
            cfg.impedance.desired_inertia_n_per_m.x,
            cfg.hold.stiffness_nm_per_rad,
            cfg.impedance.desired_inertia_nm_per_rad.x,
        );
        let (lin, ang) = (
            cfg.space.follows_translation(),
            cfg.space.follows_rotation(),
        );
        let gains = ImpedanceGains {
            stiffness_n_per_m: if lin {
                follow.stiffness_n_per_m
            } else {
                hold.stiffness_n_per_m
            },
            damping_n_s_per_m: if lin {
                follow.damping_n_s_per_m
            } else {
                hold.damping_n_s_per_m
            },
            stiffness_nm_per_rad: if ang {
                follow.stiffness_nm_per_rad
            } else {
                hold.stiffness_nm_per_rad
            },
            damping_nm_s_per_rad: if ang {
                follow.damping_nm_s_per_rad
            } else {
                hold.damping_nm_s_per_rad
            },
        };
        let axis = |d: Option<Direction>| d.map(|d| d.coord.axis());
        Ok(Self {
            filter: TangentFilter::new(&cfg.tangent, metric),
            metric,
            gains,
            control_period_s,
            steps_per_sample,
            step_in_sample: 0,
            sampled: false,
            tangent: Vec6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            linear: FsFrame::default(),
            angular: FsFrame::default(),
            pin_linear: axis(cfg.frame.pin_binormal),
            pin_angular: axis(cfg.frame.pin_angular_binormal),
            desired: Pose::IDENTITY,
            hold: Pose::IDENTITY,
            contact_normal: Vec6::zeros(),
            contact_hold: 0,
            blocked_share: 0.0,
            blocked: false,
            last_sample: None,
            phase: Phase::Starting,
            probe: Probe::None,
            last_impedance: Wrench::ZERO,
            last_probe: Wrench::ZERO,
            cfg: cfg.clone(),
        })
    }

    /// Begin a pass from the measured pose in direction `start`: the tangent and both FS frames
    /// start along it, the set-point at the measured pose, the phase is [`Phase::Starting`].
    /// The probe is kept (see [`CsfController::set_probe`]).
    pub fn reset(
        &mut self,
        measurement: &Measurement,
        start: Direction,
    ) -> Result<(), ConfigError> {
        if !self.cfg.space.contains(start) {
            return Err(ConfigError::DirectionOutsideSpace {
                direction: start,
                space: self.cfg.space,
            });
        }
        self.tangent = direction6(start);
        self.filter.reset(&self.tangent);
        let (l, a) = split(&self.tangent);
        // A start in rotation leaves the translational frame at its axis-aligned default, and
        // vice versa; that part carries no stiffness error until it moves.
        self.linear = FsFrame::initial(
            &if l.norm() > 0.0 { l } else { Vec3::x() },
            self.pin_linear.as_ref(),
        );
        self.angular = FsFrame::initial(
            &if a.norm() > 0.0 { a } else { Vec3::z() },
            self.pin_angular.as_ref(),
        );
        self.desired = measurement.pose;
        self.hold = measurement.pose;
        self.contact_hold = 0;
        self.blocked_share = 0.0;
        self.blocked = false;
        self.last_sample = None;
        self.phase = Phase::Starting;
        self.step_in_sample = 0;
        self.sampled = false;
        self.last_impedance = Wrench::ZERO;
        self.last_probe = Wrench::ZERO;
        Ok(())
    }

    /// The probing wrench applied while [`Phase::Following`].
    pub fn set_probe(&mut self, probe: Probe) {
        self.probe = probe;
    }

    /// Motion is confirmed: take the tangent from the filter and switch the probe on.
    pub fn begin_following(&mut self) {
        self.phase = Phase::Following;
    }

    /// One control step: the commanded wrench (impedance + probing) for `measurement`.
    pub fn command(&mut self, measurement: &Measurement) -> Wrench {
        self.sampled = self.step_in_sample == 0;
        self.step_in_sample = (self.step_in_sample + 1) % self.steps_per_sample;
        if self.sampled {
            let sensed6 = self.sensed6(measurement);
            self.blocked_share = self.blocked_share_of(&sensed6);
            let firm = self.cfg.tangent.blocked_while_advancing_angle_rad;
            self.blocked = self.head_on(&sensed6, self.cfg.tangent.blocked_angle_rad)
                && (!self.advancing(&measurement.pose)
                    || (firm > 0.0 && self.head_on(&sensed6, firm)));
            self.last_sample = Some(measurement.pose);
            let blocked = self.phase == Phase::Following && self.blocked;
            let drift = if blocked {
                Vec6::zeros()
            } else {
                self.probe_drift_per_sample(measurement)
            };
            self.note_contact(&sensed6);
            let correction = ChordCorrection {
                contact_normal: if self.contact_hold > 0 {
                    self.contact_normal
                } else {
                    Vec6::zeros()
                },
                drift_per_sample: drift,
                blocked_towards: blocked.then(|| self.probe_direction6()),
            };
            // The contact point of the held object: the TCP less the compliance's deflection.
            let sample = Pose {
                position_m: measurement.pose.position_m
                    + measurement.wrench.force_n * self.cfg.tangent.compliance_m_per_n,
                orientation: measurement.pose.orientation,
            };
            let t = self.filter.push_compensated(&sample, &correction);
            if self.phase == Phase::Following {
                self.set_tangent(&t);
            }
        }
        self.advance_setpoint(&measurement.pose);
        self.last_impedance = impedance_wrench(
            &self.linear,
            &self.angular,
            &self.gains,
            &measurement.pose,
            &measurement.twist,
            &self.desired,
        );
        self.last_probe = match (self.phase, self.plane_probe()) {
            (Phase::Starting, _) => Wrench::ZERO,
            (Phase::Following, Some(w)) => w,
            (Phase::Following, None) => probing_wrench(
                self.probe,
                &self.linear,
                &self.angular,
                self.cfg.space,
                &self.cfg.probe,
            ),
        };
        self.last_impedance + self.last_probe
    }

    /// The probing wrench of a frame probe in the pinned plane of a mixed space
    /// ([`FrameConfig::plane`]); `None` where no plane is pinned or the probe is not `±n`/`±b`.
    fn plane_probe(&self) -> Option<Wrench> {
        let [first, second] = self.cfg.frame.plane?;
        if self.cfg.space != FollowSpace::Mixed {
            return None;
        }
        let Probe::Frame { axis, positive } = self.probe else {
            return None;
        };
        if axis == crate::spec::FrameAxis::Binormal {
            return Some(Wrench::ZERO);
        }
        let n = plane_normal(&self.tangent, &direction6(first), &direction6(second))?;
        let sign = if positive { 1.0 } else { -1.0 };
        let (l, a) = split(&n);
        Some(Wrench {
            force_n: l * (sign * self.cfg.probe.force_n),
            torque_nm: a * (sign * self.cfg.probe.torque_nm),
        })
    }

    /// Remember the direction of a contact for one window of samples (module docs, "Contacts").
    fn note_contact(&mut self, sensed6: &Vec6) {
        let norm = sensed6.norm();
        // With springs in the world, a wrench along t is one of them helping the motion.
        let helps = self.cfg.tangent.blocked_only_at_standstill && sensed6.dot(&self.tangent) > 0.0;
        if norm > self.cfg.tangent.contact_threshold_n && !helps {
            self.contact_normal = sensed6 / norm;
            self.contact_hold = self.cfg.tangent.window_samples + 1;
        } else {
            self.contact_hold = self.contact_hold.saturating_sub(1);
        }
    }

    /// The sensed wrench in the lever metric of the followed space: (F, τ / L), with the parts
    /// the space does not follow set to zero.
    fn sensed6(&self, measurement: &Measurement) -> Vec6 {
        let lever = self.cfg.setpoint.lever_m_per_rad;
        let w = &measurement.wrench;
        let angular = if self.metric.lever_m_per_rad > 0.0 {
            w.torque_nm / lever
        } else {
            Vec3::zeros()
        };
        join(&(w.force_n * self.metric.linear_weight), &angular)
    }

    /// The wrench the environment exerts against t, as a share of K_t λ_max (the most the lead
    /// can push), clamped to 0 ..= 1 (module docs, "Blocked").
    fn blocked_share_of(&self, sensed6: &Vec6) -> f64 {
        // K_t λ_max in the lever metric (e_p = λ t_lin, e_q = λ t_ang / L).
        let lever = self.cfg.setpoint.lever_m_per_rad;
        let (tl, ta) = split(&self.tangent);
        let scale = self.cfg.setpoint.max_lead_m
            * (self.gains.stiffness_n_per_m.x * tl.norm_squared()
                + self.gains.stiffness_nm_per_rad.x * ta.norm_squared() / (lever * lever));
        if scale > 0.0 {
            (-sensed6.dot(&self.tangent) / scale).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// `true` if `tangent.blocked_only_at_standstill` is set and the robot advanced along its
    /// tangent since the previous sample by at least `tangent.min_speed_m_per_s` × the sample
    /// period, within 45° of it: a spring that resists a motion which goes on is no wall. A
    /// robot stopped by a wall moves, if at all, sideways (a rebound, the probe sliding it
    /// along the wall), and that stays blocked.
    fn advancing(&self, pose: &Pose) -> bool {
        let min_step_m = self.cfg.tangent.min_speed_m_per_s * self.cfg.tangent.sample_period_s;
        let Some(previous) = self
            .last_sample
            .filter(|_| self.cfg.tangent.blocked_only_at_standstill)
        else {
            return false;
        };
        let step = self.metric.delta(&previous, pose);
        let along = step.dot(&self.tangent);
        along >= min_step_m && along >= ADVANCE_MIN_COS * step.norm()
    }

    /// `true` if the sensed wrench is a contact that meets the tangent head-on, within
    /// `angle_rad` of −t (module docs, "Blocked").
    fn head_on(&self, sensed6: &Vec6, angle_rad: f64) -> bool {
        let norm = sensed6.norm();
        norm > self.cfg.tangent.contact_threshold_n
            && -sensed6.dot(&self.tangent) >= angle_rad.cos() * norm
    }

    /// The unit direction of the last probing wrench in the lever metric of the followed
    /// space, or zero without a probe.
    fn probe_direction6(&self) -> Vec6 {
        let p = self.last_probe;
        let lever = self.cfg.setpoint.lever_m_per_rad;
        let angular = if self.metric.lever_m_per_rad > 0.0 {
            p.torque_nm / lever
        } else {
            Vec3::zeros()
        };
        let d = join(&(p.force_n * self.metric.linear_weight), &angular);
        let norm = d.norm();
        if norm > 0.0 && norm.is_finite() {
            d / norm
        } else {
            Vec6::zeros()
        }
    }

    /// The displacement per sample (lever metric) that the probing wrench alone would cause in
    /// free space, weighted by how free the robot is (module docs, "Probe drift").
    fn probe_drift_per_sample(&self, measurement: &Measurement) -> Vec6 {
        let k = self.cfg.probe.drift_compensation;
        let p = self.last_probe;
        if self.phase != Phase::Following || k == 0.0 || p == Wrench::ZERO {
            return Vec6::zeros();
        }
        let lever = self.cfg.setpoint.lever_m_per_rad;
        let v_lin = free_velocity(&self.linear, &self.gains.damping_n_s_per_m, &p.force_n);
        let v_ang = free_velocity(
            &self.angular,
            &self.gains.damping_nm_s_per_rad,
            &p.torque_nm,
        );
        let period_s = self.cfg.tangent.sample_period_s;
        let drift = join(
            &(v_lin * self.metric.linear_weight),
            &(v_ang * self.metric.lever_m_per_rad),
        ) * period_s;
        // Torques over the lever are forces, so one dot product weighs both.
        let probe6 = join(&p.force_n, &(p.torque_nm / lever));
        let sensed6 = join(
            &measurement.wrench.force_n,
            &(measurement.wrench.torque_nm / lever),
        );
        let contact = (-sensed6.dot(&probe6) / probe6.norm_squared()).clamp(0.0, 1.0);
        drift * (k * (1.0 - contact) * (1.0 - self.blocked_share))
    }

    fn set_tangent(&mut self, t: &Vec6) {
        let mut t = *t;
        if let (Some(pin), true) = (self.pin_linear, self.cfg.frame.plane_snap_rad > 0.0) {
            let (l, a) = split(&t);
            let out = l.dot(&pin);
            if out.abs() <= self.cfg.frame.plane_snap_rad.sin() * l.norm() {
                t = join(&(l - pin * out), &a);
            }
        }
        let norm = t.norm();
        if !(norm > 0.0 && norm.is_finite()) {
            return;
        }
        self.tangent = t / norm;
        let (l, a) = split(&self.tangent);
        if l.norm() >= MIN_TANGENT_SHARE {
            self.linear = self.linear.advanced(&l, self.pin_linear.as_ref());
        }
        if a.norm() >= MIN_TANGENT_SHARE {
            self.angular = self.angular.advanced(&a, self.pin_angular.as_ref());
        }
    }

    /// Advance the set-point along the tangent, then clamp its lead (module docs).
    fn advance_setpoint(&mut self, pose: &Pose) {
        let lever = self.cfg.setpoint.lever_m_per_rad;
        let step = self.cfg.setpoint.speed_m_per_s * self.control_period_s;
        let (tl, ta) = split(&self.tangent);
        // quat_exp(r) turns by 2‖r‖, so a rotation vector φ is quat_exp(φ / 2).
        let advanced = Pose {
            position_m: self.desired.position_m + tl * step,
            orientation: quat_exp(&(ta * (step / (2.0 * lever)))) * self.desired.orientation,
        };
        let lead = self
            .metric
            .delta(pose, &advanced)
            .dot(&self.tangent)
            .clamp(0.0, self.cfg.setpoint.max_lead_m);
        let (dl, da) = split(&(self.tangent * lead));
        self.desired.position_m = if self.cfg.space.follows_translation() {
            pose.position_m + dl
        } else {
            self.hold.position_m
        };
        self.desired.orientation = if self.cfg.space.follows_rotation() {
            quat_exp(&(da / (2.0 * lever))) * pose.orientation
        } else {
            self.hold.orientation
        };
    }

    /// `true` if the last [`CsfController::command`] took a pose sample (the first step after
    /// `reset`, then every [`CsfController::steps_per_sample`] steps).
    pub fn sampled(&self) -> bool {
        self.sampled
    }

    /// Control steps between pose samples.
    pub fn steps_per_sample(&self) -> u32 {
        self.steps_per_sample
    }

    /// The wrench the environment exerts against the tangent at the last sample, as a share
    /// (0 ..= 1) of K_t · `max_lead_m`, the most the set-point's lead can push.
    pub fn blocked_share(&self) -> f64 {
        self.blocked_share
    }

    /// `true` if at the last sample the robot was blocked along its tangent: in contact, with
    /// the sensed wrench within `tangent.blocked_angle_rad` of −t (module docs, "Blocked").
    pub fn blocked(&self) -> bool {
        self.blocked
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The unit 6-D tangent (t_linear, L·t_angular) in the lever metric.
    pub fn tangent(&self) -> Vec6 {
        self.tangent
    }

    /// The translational FS frame.
    pub fn linear_frame(&self) -> &FsFrame {
        &self.linear
    }

    /// The rotational FS frame.
    pub fn angular_frame(&self) -> &FsFrame {
        &self.angular
    }

    /// The set-point of the last step.
    pub fn desired_pose(&self) -> &Pose {
        &self.desired
    }

    /// The impedance part of the last command (Eqs. 7–8).
    pub fn impedance_wrench(&self) -> Wrench {
        self.last_impedance
    }

    /// The probing part of the last command.
    pub fn probing_wrench(&self) -> Wrench {
        self.last_probe
    }

    /// The chord the tangent filter uses.
    pub fn chord_mode(&self) -> ChordMode {
        self.filter.mode()
    }

    /// The metric of the followed space (rotations on the configured lever).
    pub fn metric(&self) -> PoseMetric {
        self.metric
    }

    /// The gains in use: the followed part from [`ImpedanceConfig`], the held part from
    /// [`HoldConfig`].
    pub fn gains(&self) -> &ImpedanceGains {
        &self.gains
    }

    /// The configuration.
    pub fn config(&self) -> &CsfConfig {
        &self.cfg
    }
}

/// The unit normal of the 6-D tangent `t` in the plane of the unit vectors `e1`, `e2`: `t`'s
/// part in the plane, (a, b) = (t·e1, t·e2), turned by +90° from `e1` towards `e2`, i.e.
/// (−b e1 + a e2)/‖(a, b)‖; `None` if `t` has no part in the plane.
fn plane_normal(t: &Vec6, e1: &Vec6, e2: &Vec6) -> Option<Vec6> {
    let (a, b) = (t.dot(e1), t.dot(e2));
    let norm = a.hypot(b);
    (norm > 1e-9).then(|| (e2 * a - e1 * b) / norm)
}

/// The velocity a force (or torque) causes against a damping diagonal in `frame` when nothing
/// else acts: Σᵢ rᵢ (rᵢ·f) / Dᵢ over the axes with Dᵢ > 0.
fn free_velocity(frame: &FsFrame, damping: &Vec3, force: &Vec3) -> Vec3 {
    let mut v = Vec3::zeros();
    for (i, axis) in [frame.t, frame.n, frame.b].iter().enumerate() {
        if damping[i] > 0.0 {
            v += axis * (axis.dot(force) / damping[i]);
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Quat;

    fn at_rest(x: f64) -> Measurement {
        Measurement {
            pose: Pose::from_position(Vec3::new(x, 0.0, 0.0)),
            ..Measurement::default()
        }
    }

    #[test]
    fn the_lead_is_clamped_while_blocked() {
        // Standing still, the set-point runs ahead at 0.05 m/s until it leads by 5 mm, then
        // stays: the force is 2000 N/m · 5 mm = 10 N.
        let mut c = CsfController::new(&CsfConfig::default(), 0.001).unwrap();
        let m = at_rest(0.0);
        c.reset(&m, "+x".parse().unwrap()).unwrap();
        let first = c.command(&m);
        assert!(
            (first.force_n.x - 2000.0 * 0.05 * 0.001).abs() < 1e-9,
            "{first:?}"
        );
        let mut w = first;
        for _ in 0..1000 {
            w = c.command(&m);
        }
        assert!(
            (w.force_n - Vec3::new(10.0, 0.0, 0.0)).norm() < 1e-9,
            "{w:?}"
        );
        assert!((c.desired_pose().position_m.x - 0.005).abs() < 1e-12);
    }

    #[test]
    fn probing_starts_only_when_following() {
        let mut c = CsfController::new(&CsfConfig::default(), 0.001).unwrap();
        let m = at_rest(0.0);
        c.reset(&m, "+x".parse().unwrap()).unwrap();
        c.set_probe("+n".parse().unwrap());
        c.command(&m);
        assert_eq!(c.probing_wrench(), Wrench::ZERO);
        c.begin_following();
        c.command(&m);
        assert!((c.probing_wrench().force_n - Vec3::new(0.0, 7.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn translation_holds_the_start_orientation() {
        let mut c = CsfController::new(&CsfConfig::default(), 0.001).unwrap();
        let m = at_rest(0.0);
        c.reset(&m, "+y".parse().unwrap()).unwrap();
        let turned = Measurement {
            pose: Pose {
                position_m: Vec3::zeros(),
                orientation: Quat::from_axis_angle(&Vec3::z_axis(), 0.01),
            },
            ..m
        };
        let w = c.command(&turned);
        // 60 Nm/rad isotropic hold pulls back by 0.6 Nm about −z.
        assert!(
            (w.torque_nm - Vec3::new(0.0, 0.0, -0.6)).norm() < 1e-9,
            "{w:?}"
        );
    }

    #[test]
    fn mixed_space_leads_in_rotation_for_a_rotational_start() {
        let cfg = CsfConfig {
            space: FollowSpace::Mixed,
            ..CsfConfig::default()
        };
        let mut c = CsfController::new(&cfg, 0.001).unwrap();
        let m = at_rest(0.0);
        c.reset(&m, "-rz".parse().unwrap()).unwrap();
        let mut w = Wrench::ZERO;
        for _ in 0..1000 {
            w = c.command(&m);
        }
        // Lead 5 mm on a 0.05 m/rad lever = 0.1 rad; 60 Nm/rad → 6 Nm about −z; no force.
        assert!(
            (w.torque_nm - Vec3::new(0.0, 0.0, -6.0)).norm() < 1e-9,
            "{w:?}"
        );
        assert!(w.force_n.norm() < 1e-12);
    }

    /// The bayonet's configuration: the (z, rz) plane, rotation on a 0.03 m lever.
    fn bayonet_config() -> CsfConfig {
        let mut cfg = CsfConfig {
            space: FollowSpace::Mixed,
            ..CsfConfig::default()
        };
        cfg.frame.plane = Some(["+z".parse().unwrap(), "+rz".parse().unwrap()]);
        cfg.impedance.lever_scaled_rotation = true;
        cfg.setpoint.lever_m_per_rad = 0.03;
        cfg
    }

    #[test]
    fn plane_normal_turns_the_tangent_by_90_degrees_in_the_plane() {
        let (z, rz) = (
            direction6("+z".parse().unwrap()),
            direction6("+rz".parse().unwrap()),
        );
        // Along −z the normal is −rz; along +rz it is −z; a part outside the plane is dropped.
        let t = direction6("-z".parse().unwrap());
        assert!((plane_normal(&t, &z, &rz).unwrap() + rz).norm() < 1e-12);
        let t = direction6("+rz".parse().unwrap());
        assert!((plane_normal(&t, &z, &rz).unwrap() + z).norm() < 1e-12);
        let t = Vec6::new(1.0, 0.0, 3.0, 0.0, 0.0, 4.0) / 26f64.sqrt();
        let n = plane_normal(&t, &z, &rz).unwrap();
        assert!(
            (n - Vec6::new(0.0, 0.0, -0.8, 0.0, 0.0, 0.6)).norm() < 1e-12,
            "{n:?}"
        );
        assert!(plane_normal(&direction6("+x".parse().unwrap()), &z, &rz).is_none());
    }

    #[test]
    fn a_plane_probe_turns_about_z_while_pushing_along_z() {
        let mut c = CsfController::new(&bayonet_config(), 0.001).unwrap();
        let m = at_rest(0.0);
        c.reset(&m, "-z".parse().unwrap()).unwrap();
        c.set_probe("-n".parse().unwrap());
        c.begin_following();
        c.command(&m);
        // Along −z, +n is −rz, so −n is a 0.1 Nm torque about +z and no force.
        let p = c.probing_wrench();
        assert!(
            (p.torque_nm - Vec3::new(0.0, 0.0, 0.1)).norm() < 1e-12,
            "{p:?}"
        );
        assert!(p.force_n.norm() < 1e-12, "{p:?}");
    }

    #[test]
    fn lever_scaled_rotation_leads_with_the_translational_force_on_the_lever() {
        let mut c = CsfController::new(&bayonet_config(), 0.001).unwrap();
        let m = at_rest(0.0);
        c.reset(&m, "+rz".parse().unwrap()).unwrap();
        let mut w = Wrench::ZERO;
        for _ in 0..1000 {
            w = c.command(&m);
        }
        // Lead 5 mm on the 0.03 m lever = 0.1667 rad; K_q = 2000 N/m · (0.03 m)² = 1.8 Nm/rad
        // → 0.3 Nm, i.e. 10 N at the lever, as the 10 N of a translational lead.
        assert!(
            (w.torque_nm - Vec3::new(0.0, 0.0, 0.3)).norm() < 1e-9,
            "{w:?}"
        );
    }

    #[test]
    fn a_spring_met_head_on_while_moving_is_no_wall() {
        let mut cfg = CsfConfig::default();
        cfg.tangent.blocked_only_at_standstill = true;
        let mut c = CsfController::new(&cfg, 0.001).unwrap();
        let pushed = |x: f64| Measurement {
            pose: Pose::from_position(Vec3::new(x, 0.0, 0.0)),
            wrench: Wrench {
                force_n: Vec3::new(-3.0, 0.0, 0.0),
                torque_nm: Vec3::zeros(),
            },
            ..Measurement::default()
        };
        c.reset(&pushed(0.0), "+x".parse().unwrap()).unwrap();
        // 3 N against +x; two samples 10 ms apart, 0.5 mm on: advancing, not blocked.
        for k in 0..=10 {
            c.command(&pushed(if k < 10 { 0.0 } else { 0.0005 }));
        }
        assert!(!c.blocked());
        // The same wrench at a standstill is a wall.
        for _ in 0..20 {
            c.command(&pushed(0.0005));
        }
        assert!(c.blocked());
        // Without the option, the moving robot counts as blocked too.
        let mut c = CsfController::new(&CsfConfig::default(), 0.001).unwrap();
        c.reset(&pushed(0.0), "+x".parse().unwrap()).unwrap();
        for k in 0..=10 {
            c.command(&pushed(if k < 10 { 0.0 } else { 0.0005 }));
        }
        assert!(c.blocked());
    }

    /// A robot moving along +x at 0.05 m/s (0.5 mm per 10 ms sample) while sensing `force`;
    /// returns whether it counts as blocked after `samples` samples.
    fn blocked_while_moving(cfg: &CsfConfig, force: Vec3, samples: usize) -> bool {
        let mut c = CsfController::new(cfg, 0.001).unwrap();
        let at = |k: usize| Measurement {
            pose: Pose::from_position(Vec3::new(0.0005 * (k / 10) as f64, 0.0, 0.0)),
            wrench: Wrench {
                force_n: force,
                torque_nm: Vec3::zeros(),
            },
            ..Measurement::default()
        };
        c.reset(&at(0), "+x".parse().unwrap()).unwrap();
        for k in 0..=10 * samples {
            c.command(&at(k));
        }
        c.blocked()
    }

    #[test]
    fn a_wall_met_at_a_slant_blocks_a_moving_robot_only_near_head_on() {
        let mut cfg = CsfConfig::default();
        cfg.tangent.blocked_only_at_standstill = true;
        cfg.tangent.blocked_while_advancing_angle_rad = 45f64.to_radians();
        // 5 N at 30° and at 60° from −t (both within the 70° of blocked_angle_rad).
        let at = |deg: f64| {
            let a = deg.to_radians();
            Vec3::new(-a.cos(), 0.0, -a.sin()) * 5.0
        };
        assert!(blocked_while_moving(&cfg, at(30.0), 5));
        assert!(!blocked_while_moving(&cfg, at(60.0), 5));
        // Without the angle (the bayonet's setting) neither blocks a moving robot; with the
        // default (no standstill rule) both do.
        cfg.tangent.blocked_while_advancing_angle_rad = 0.0;
        assert!(!blocked_while_moving(&cfg, at(30.0), 5));
        let cfg = CsfConfig::default();
        assert!(blocked_while_moving(&cfg, at(30.0), 5));
        assert!(blocked_while_moving(&cfg, at(60.0), 5));
    }

    /// Follow a robot that moves by `step` (m per 10 ms sample) while sensing `force`, and
    /// return the tangent after 20 samples.
    fn followed_tangent(cfg: &CsfConfig, step: &dyn Fn(usize) -> Vec3, force: Vec3) -> Vec6 {
        let mut c = CsfController::new(cfg, 0.001).unwrap();
        let mut p = Vec3::zeros();
        let at = |p: Vec3| Measurement {
            pose: Pose::from_position(p),
            wrench: Wrench {
                force_n: force,
                torque_nm: Vec3::zeros(),
            },
            ..Measurement::default()
        };
        c.reset(&at(p), "+x".parse().unwrap()).unwrap();
        c.begin_following();
        for k in 0..20 {
            for _ in 0..10 {
                c.command(&at(p));
            }
            p += step(k);
        }
        c.tangent()
    }

    #[test]
    fn a_spring_that_helps_the_motion_is_no_contact() {
        // 0.5 mm along +x and 0.2 mm across per sample (a robot crossing a wide lane while it
        // moves along it: 22° off +x), helped by a 2 N spring along +x (a gear lever's
        // centring spring on the way back to neutral). Taken for a contact, the spring's
        // direction is removed from the chord and the tangent turns to +y, across the lane.
        let step = |_| Vec3::new(0.0005, 0.0002, 0.0);
        let mut cfg = CsfConfig::default();
        cfg.tangent.compliance_m_per_n = 0.0;
        cfg.tangent.blocked_only_at_standstill = true;
        let expected = 0.5 / 0.29f64.sqrt(); // cos 21.8°
        let t = followed_tangent(&cfg, &step, Vec3::new(2.0, 0.0, 0.0));
        assert!((t[0] - expected).abs() < 1e-9, "{t:?}");
        // A side wall's 2 N along −y is still a contact: moving away from it is a rebound,
        // removed, and the tangent stays along the wall.
        let away = |_| Vec3::new(0.0005, -0.0002, 0.0);
        let t = followed_tangent(&cfg, &away, Vec3::new(0.0, -2.0, 0.0));
        assert!((t[0] - 1.0).abs() < 1e-12, "{t:?}");
    }

    #[test]
    fn a_tangent_near_the_plane_of_a_pinned_binormal_is_kept_in_it() {
        let mut cfg = CsfConfig::default();
        cfg.frame.pin_binormal = Some("+z".parse().unwrap());
        cfg.frame.plane_snap_rad = 45f64.to_radians();
        // Lifted 24° out of the plane while moving along +x: the tangent stays +x.
        let lifted = |_| Vec3::new(0.0005, 0.0, 0.000225);
        let t = followed_tangent(&cfg, &lifted, Vec3::zeros());
        assert!((t[0] - 1.0).abs() < 1e-12 && t[2] == 0.0, "{t:?}");
        // Down a push-down, 72° out of the plane: followed as it is.
        let down = |_| Vec3::new(0.00016, 0.0, -0.0005);
        let t = followed_tangent(&cfg, &down, Vec3::zeros());
        let expected = Vec3::new(0.00016, 0.0, -0.0005).normalize();
        assert!(
            (t[0] - expected.x).abs() < 1e-9 && (t[2] - expected.z).abs() < 1e-9,
            "{t:?}"
        );
        // Off by default.
        cfg.frame.plane_snap_rad = 0.0;
        let t = followed_tangent(&cfg, &lifted, Vec3::zeros());
        assert!(t[2] > 0.3, "{t:?}");
    }

    #[test]
    fn rejects_bad_config_and_directions_outside_the_space() {
        let mut cfg = CsfConfig::default();
        cfg.setpoint.speed_m_per_s = -1.0;
        let e = CsfController::new(&cfg, 0.001).unwrap_err();
        assert!(e.to_string().contains("setpoint.speed_m_per_s"), "{e}");
        assert!(CsfController::new(&CsfConfig::default(), 0.0).is_err());
        let mut c = CsfController::new(&CsfConfig::default(), 0.001).unwrap();
        assert!(matches!(
            c.reset(&at_rest(0.0), "+rz".parse().unwrap()),
            Err(ConfigError::DirectionOutsideSpace { .. })
        ));
    }

    #[test]
    fn samples_every_tenth_step_at_one_millisecond() {
        let mut c = CsfController::new(&CsfConfig::default(), 0.001).unwrap();
        assert_eq!(c.steps_per_sample(), 10);
        let m = at_rest(0.0);
        c.reset(&m, "+x".parse().unwrap()).unwrap();
        let sampled: Vec<bool> = (0..21)
            .map(|_| {
                c.command(&m);
                c.sampled()
            })
            .collect();
        assert_eq!(sampled.iter().filter(|s| **s).count(), 3);
        assert!(sampled[0] && sampled[10] && sampled[20]);
    }

    #[test]
    fn config_round_trips_through_ron_with_defaults_filled_in() {
        let cfg: CsfConfig =
            ron::from_str("(space: Mixed, frame: (pin_binormal: Some(\"+z\")))").unwrap();
        assert_eq!(cfg.space, FollowSpace::Mixed);
        assert_eq!(cfg.frame.pin_binormal, Some("+z".parse().unwrap()));
        assert_eq!(cfg.setpoint, SetpointConfig::default());
        let text = ron::to_string(&cfg).unwrap();
        assert_eq!(ron::from_str::<CsfConfig>(&text).unwrap(), cfg);
    }
}
