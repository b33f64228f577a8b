//! Executing a task-graph edge in the world: its Cartesian DMP replayed as the set-point of
//! the impedance law, and the node reached recognised from the measured pose and the κ
//! history (Simonič 2024, Secs. 3.3–3.4).
//!
//! **The law.** Every control period the edge's DMP (Eq. 11; Ude et al. 2014) is stepped
//! from the measured start pose, and its pose p_d, q_d is the set-point of the impedance law
//! f_c = −R D_p Rᵀ ṗ + R K_p Rᵀ e_p (Simonič 2024, Eq. 7; Eq. 8 for the torque), with
//! R = [t n b] a Frenet–Serret frame whose tangent t is the direction of the DMP's velocity.
//! With the paper's gains (2000 N/m along t, 0 across by default; see
//! [`ExecuteConfig::cross_stiffness_n_per_m`]) the robot is stiff along the recorded path and
//! compliant across it, so a set-point a little off the groove slides the robot along the
//! wall instead of pressing it in. The part of the pose the world's space
//! does not follow (the orientation in a maze) is held by isotropic gains, as
//! [`CsfController`](crate::control::CsfController) holds it.
//!
//! **Bounded force.** The set-point may lead the robot along t by at most `max_lead_m`
//! (default 5 mm, so 10 N at 2000 N/m), and while the robot lags more than that the DMP's
//! phase is slowed in proportion (a phase stop, as in Ijspeert et al. 2013), so a blocked
//! edge — a locked gate — pushes with a bounded force and ends as *stalled* where the
//! robot stands.
//!
//! **Approaches.** Before the DMP runs, the robot moves straight onto its recorded start;
//! after it has run its course, straight onto the head node's pose (discovery cuts passes at
//! the sample nearest to a node, and the recorded end can lie a little past it). Both use the
//! same law with the tangent along the line, and stop there, stalled, or after 1 s.
//!
//! **Recognition.** When the DMP has run its course and the robot has come to rest (or has
//! stalled), the node reached is the edge's head if the measured pose is within the node
//! tolerance of the head's pose (the graph's own transition, with the head's κ history), or
//! if the head is a target and the plant's goal signal is on;
//! otherwise the node whose κ-history state matches the measured pose and the history of the
//! node the edge started from ([`TaskGraph::find_node`], Simonič 2024, Eq. 10). It may thus
//! be the edge's head (expected), another node (unexpected: a gate was closed, the robot slid
//! into another branch), or none (missed).
//!
//! The control loop allocates nothing per step: the DMP state, the frames and the gains live
//! on the stack.
//!
//! # References
//! - M. Simonič, A. Ude, B. Nemec (2024). Hierarchical learning of robotic contact policies.
//!   Robotics and Computer-Integrated Manufacturing 86, 102657.
//! - A. Ude, B. Nemec, T. Petrič, J. Morimoto (2014). Orientation in Cartesian space dynamic
//!   movement primitives. ICRA.
//! - A. J. Ijspeert, J. Nakanishi, H. Hoffmann, P. Pastor, S. Schaal (2013). Dynamical
//!   movement primitives: learning attractor models for motor behaviors. Neural Computation
//!   25(2), 328–373 (phase stopping).

use serde::{Deserialize, Serialize};

use crate::control::{
    impedance_wrench, probing_wrench, rotation_from_to, CsfConfig, FollowSpace, FsFrame,
    ImpedanceConfig, ImpedanceGains, ProbeConfig,
};
use crate::math::{Pose, Vec3};
use crate::spec::{Direction, Probe};
use crate::world::{Measurement, Plant, PlantError};

use super::edge::EdgePrimitive;
use super::ids::{EdgeId, NodeId};
use super::node::pose_distance_m;
use super::task_graph::TaskGraph;

/// Settings of edge execution. Defaults follow the CSF controller's (the paper's gains).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ExecuteConfig {
    /// DMP speed factor ν: 1 replays at the recorded speed, 2 twice as fast (Eq. 11's
    /// time scaling τ/ν). Typical 0.5–2; default 1.
    pub speed: f64,
    /// Stiffness and desired inertia of the law along (t, n, b). Default: the paper's
    /// 2000 N/m and 60 Nm/rad along t, compliant across.
    pub impedance: ImpedanceConfig,
    /// Translational stiffness across the tangent (along n and b, equal for Lemma 1), in
    /// N/m; it replaces the n and b entries of `impedance`. Default 0, the paper's. (A few
    /// hundred N/m pull the robot onto the recorded path, but where that path grazes a side
    /// branch's mouth at a junction, they pull the robot into it; the approaches before and
    /// after the primitive do the job of getting onto the path instead.)
    pub cross_stiffness_n_per_m: f64,
    /// Which part of the pose follows the DMP with the compliant law; the rest is held with
    /// isotropic gains. Default: translation.
    pub space: FollowSpace,
    /// Isotropic stiffness that holds the position where the space does not follow it, in
    /// N/m. Default 2000.
    pub hold_stiffness_n_per_m: f64,
    /// Isotropic stiffness that holds the orientation where the space does not follow it,
    /// in Nm/rad. Default 60.
    pub hold_stiffness_nm_per_rad: f64,
    /// Pin the translational binormal to this world axis (`+z` for a planar maze). Default
    /// none.
    pub pin_binormal: Option<Direction>,
    /// Largest lead of the set-point over the measured pose along the tangent, in m (lever
    /// metric). Default 0.005 (10 N at 2000 N/m).
    pub max_lead_m: f64,
    /// Lever that turns rotations into distances, in m/rad. Default 0.05.
    pub lever_m_per_rad: f64,
    /// The robot is at rest below this speed, in m/s (lever metric). Default 0.005.
    pub rest_speed_m_per_s: f64,
    /// The execution ends as stalled when the robot has moved less than `stall_progress_m`
    /// for this long, in s. Default 0.4.
    pub stall_window_s: f64,
    /// See `stall_window_s`, in m. Default 0.002.
    pub stall_progress_m: f64,
    /// The longest execution is `time_limit_factor · τ/ν + settle_s`. Default 3.
    pub time_limit_factor: f64,
    /// Time allowed to come to rest after the DMP's duration τ/ν, in s. Default 1.
    pub settle_s: f64,
    /// A primitive whose path stays this close to its start–goal chord is replayed with the
    /// chord as tangent, in m. Default 0.004 (twice a groove's play).
    pub straight_tolerance_m: f64,
    /// Magnitudes of the probing wrench replayed with an edge found under a world-axis probe.
    /// Default: the CSF controller's (7 N, 0.1 Nm).
    pub probe: ProbeConfig,
    /// A world-axis probe joins the replay once the robot has gone this far from where the
    /// primitive starts, in m (lever metric), as an exploring pass probes only once its start
    /// is confirmed ([`crate::control::StopConfig`]). From the gearbox's 5-lane junction,
    /// above the push-down, the push-down probe replayed from the first step pressed the
    /// lever down the push-down instead of along the neutral lane or into 5th gear. A probe
    /// that the mechanism already pushes back against at the start (a handle held down, a
    /// lever on a lane's floor) holds a state and joins at once. ≥ 0;
    /// default 0 (from the start); [`ExecuteConfig::from_csf`] takes the progress and time
    /// that confirm a start (2 mm, plus 0.05 s at the set-point speed: 4.5 mm).
    pub probe_after_m: f64,
    /// Node matching tolerance, in m (lever metric). Default 0.02, the discovery's.
    pub node_tolerance_m: f64,
    /// Path length is summed in steps of at least this, in m, so sensor noise at rest does
    /// not add up. Default 0.001.
    pub min_motion_m: f64,
}

impl Default for ExecuteConfig {
    fn default() -> Self {
        ExecuteConfig {
            speed: 1.0,
            impedance: ImpedanceConfig::default(),
            cross_stiffness_n_per_m: 0.0,
            space: FollowSpace::Translation,
            hold_stiffness_n_per_m: 2000.0,
            hold_stiffness_nm_per_rad: 60.0,
            pin_binormal: None,
            max_lead_m: 0.005,
            lever_m_per_rad: 0.05,
            rest_speed_m_per_s: 0.005,
            stall_window_s: 0.4,
            stall_progress_m: 0.002,
            time_limit_factor: 3.0,
            settle_s: 1.0,
            straight_tolerance_m: 0.004,
            probe: ProbeConfig::default(),
            probe_after_m: 0.0,
            node_tolerance_m: 0.02,
            min_motion_m: 0.001,
        }
    }
}

impl ExecuteConfig {
    /// The settings that match a CSF configuration (its gains, space, pinned binormal, lead
    /// and lever) and a node tolerance.
    pub fn from_csf(csf: &CsfConfig, node_tolerance_m: f64) -> ExecuteConfig {
        ExecuteConfig {
            impedance: csf.impedance.clone(),
            space: csf.space,
            hold_stiffness_n_per_m: csf.hold.stiffness_n_per_m,
            hold_stiffness_nm_per_rad: csf.hold.stiffness_nm_per_rad,
            pin_binormal: csf.frame.pin_binormal,
            max_lead_m: csf.setpoint.max_lead_m,
            lever_m_per_rad: csf.setpoint.lever_m_per_rad,
            probe: csf.probe.clone(),
            probe_after_m: csf.stop.start_progress_m
                + csf.setpoint.speed_m_per_s * csf.stop.start_confirm_s,
            node_tolerance_m,
            ..ExecuteConfig::default()
        }
    }

    fn validate(&self) -> Result<(), ExecuteError> {
        for (field, v) in [
            ("speed", self.speed),
            ("max_lead_m", self.max_lead_m),
            ("lever_m_per_rad", self.lever_m_per_rad),
            ("rest_speed_m_per_s", self.rest_speed_m_per_s),
            ("stall_window_s", self.stall_window_s),
            ("stall_progress_m", self.stall_progress_m),
            ("time_limit_factor", self.time_limit_factor),
            ("settle_s", self.settle_s),
            ("node_tolerance_m", self.node_tolerance_m),
            ("straight_tolerance_m", self.straight_tolerance_m),
            ("min_motion_m", self.min_motion_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ExecuteError::Config {
                    field,
                    value: v,
                    expected: "a positive number",
                });
            }
        }
        for (field, v) in [
            ("cross_stiffness_n_per_m", self.cross_stiffness_n_per_m),
            ("probe_after_m", self.probe_after_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ExecuteError::Config {
                    field,
                    value: v,
                    expected: "a number ≥ 0",
                });
            }
        }
        Ok(())
    }

    /// The gains of the law: compliant (tangent-only) where the space follows, isotropic
    /// hold elsewhere; damping from Eq. 9 in both (the followed rotation scaled from the
    /// translation on the lever if `impedance.lever_scaled_rotation`).
    fn gains(&self) -> ImpedanceGains {
        let mut imp = self.impedance.clone();
        imp.stiffness_n_per_m.y = self.cross_stiffness_n_per_m;
        imp.stiffness_n_per_m.z = self.cross_stiffness_n_per_m;
        let follow = imp.gains_on_lever(self.lever_m_per_rad);
        let b = &self.impedance.desired_inertia_n_per_m;
        let bq = &self.impedance.desired_inertia_nm_per_rad;
        let hold = ImpedanceGains::isotropic(
            self.hold_stiffness_n_per_m,
            b.x,
            self.hold_stiffness_nm_per_rad,
            bq.x,
        );
        let (lin, ang) = match self.space {
            FollowSpace::Translation => (&follow, &hold),
            FollowSpace::Rotation => (&hold, &follow),
            FollowSpace::Mixed => (&follow, &follow),
        };
        ImpedanceGains {
            stiffness_n_per_m: lin.stiffness_n_per_m,
            damping_n_s_per_m: lin.damping_n_s_per_m,
            stiffness_nm_per_rad: ang.stiffness_nm_per_rad,
            damping_nm_s_per_rad: ang.damping_nm_s_per_rad,
        }
    }
}

/// Why an edge could not be executed at all. A transition that ends at the wrong node is
/// not an error: see [`EdgeRun::outcome`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExecuteError {
    /// The plant failed (diverged, refused the command).
    #[error(transparent)]
    Plant(#[from] PlantError),
    /// The graph has no such edge.
    #[error("edge {0} does not exist in the task graph")]
    UnknownEdge(EdgeId),
    /// A leaf-skill primitive (TFF task, force profile) refused or failed.
    #[error(transparent)]
    Primitive(#[from] crate::skills::PrimitiveError),
    /// The edge's primitive cannot be replayed by this executor.
    #[error("edge {edge}: primitive `{primitive}` cannot be executed by CDMP replay")]
    Unsupported {
        /// The edge.
        edge: EdgeId,
        /// The primitive's name.
        primitive: &'static str,
    },
    /// A setting is out of range.
    #[error("execute config field `{field}` = {value} is invalid; expected {expected}")]
    Config {
        /// The field.
        field: &'static str,
        /// What the field must be.
        expected: &'static str,
        /// Its value.
        value: f64,
    },
}

/// How the control loop of one edge ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ExecutionEnd {
    /// The DMP ran its course and the robot came to rest.
    Settled,
    /// The robot stopped making progress (blocked).
    Stalled,
    /// The time limit was reached.
    TimeLimit,
}

/// Whether an executed edge arrived where the graph says.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TransitionOutcome {
    /// At the edge's head.
    Expected,
    /// At another node of the graph.
    Unexpected,
    /// At no node of the graph (within the tolerance).
    Missed,
}

/// What one executed edge did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EdgeRun {
    /// The edge.
    pub edge: EdgeId,
    /// The node the graph says it leads to.
    pub expected: NodeId,
    /// The node recognised at the end, `None` if no node matches.
    pub reached: Option<NodeId>,
    /// How the control loop ended.
    pub end: ExecutionEnd,
    /// The measured pose at the end.
    pub final_pose: Pose,
    /// Robot time, in s.
    pub robot_time_s: f64,
    /// Path length travelled, in m.
    pub length_m: f64,
    /// The plant's goal signal at the end.
    pub goal_signal: bool,
}

impl EdgeRun {
    /// Expected, unexpected or missed.
    pub fn outcome(&self) -> TransitionOutcome {
        match self.reached {
            Some(n) if n == self.expected => TransitionOutcome::Expected,
            Some(_) => TransitionOutcome::Unexpected,
            None => TransitionOutcome::Missed,
        }
    }
}

/// The node of `graph` that matches `pose` reached from node `from`: the query history is
/// `from`'s pose followed by `from`'s own history, cut to κ (Simonič 2024, Eq. 10).
pub fn recognise_node(
    graph: &TaskGraph,
    from: NodeId,
    pose: &Pose,
    tolerance_m: f64,
) -> Option<NodeId> {
    let history: Vec<Pose> = match graph.node(from) {
        Some(n) if graph.kappa() > 0 => std::iter::once(n.state.pose)
            .chain(n.state.history.iter().copied())
            .take(graph.kappa())
            .collect(),
        _ => Vec::new(),
    };
    graph.find_node(pose, &history, tolerance_m)
}

/// Execute `edge` of `graph` on `plant` from wherever the robot is now, and recognise the
/// node it reaches (see the module docs).
pub fn execute_edge(
    plant: &mut impl Plant,
    graph: &TaskGraph,
    edge: EdgeId,
    config: &ExecuteConfig,
) -> Result<EdgeRun, ExecuteError> {
    config.validate()?;
    let e = graph.edge(edge).ok_or(ExecuteError::UnknownEdge(edge))?;
    let (from, to) = graph
        .endpoints(edge)
        .ok_or(ExecuteError::UnknownEdge(edge))?;
    let dmp = match &e.primitive {
        EdgePrimitive::Cdmp(d) => d,
        // A leaf skill executes through its own controller (`graph::leaf`).
        leaf => return super::leaf::execute_leaf(plant, graph, edge, (from, to), leaf, config),
    };
    // Discovery cuts a pass at its sample nearest to a node, and a pass that stopped where
    // it rejoined an earlier one ends a little past the junction: the recorded end can lie a
    // few mm to cm beyond the head node. The edge leads to its head, so a settled replay
    // finishes with a short straight approach to the head's pose. (Moving the DMP's goal
    // instead made its late forcing term overshoot by centimetres.)
    let head = graph.node(to).ok_or(ExecuteError::UnknownEdge(edge))?;
    // A world-axis probe is part of the motion (the door: the handle kept pressed while the
    // leaf swings); a frame probe (±n, the wall-following side) only served to find the
    // constraint and would press the robot into side branches, so it is not replayed.
    let probe = match e.probe {
        p @ Probe::World(_) => p,
        _ => Probe::None,
    };
    let run = replay(plant, dmp, Some(&head.state.pose), probe, config)?;
    let lever = graph.config().lever_m;
    // Arrived where the edge leads: the head node, whose history the graph gives. Anywhere
    // else: the node that matches the pose and the history passed (Eq. 10).
    // A target is also reached wherever the plant's goal signal is on: discovery stops a pass
    // that reaches the goal where the signal rose (the door open beyond its goal angle), and
    // the replay may swing the leaf further before it settles.
    let at_target = run.goal_signal && head.is_target();
    let reached = if at_target
        || pose_distance_m(&run.final_pose, &head.state.pose, lever) <= config.node_tolerance_m
    {
        Some(to)
    } else {
        recognise_node(graph, from, &run.final_pose, config.node_tolerance_m)
    };
    Ok(EdgeRun {
        edge,
        expected: to,
        reached,
        end: run.end,
        final_pose: run.final_pose,
        robot_time_s: run.robot_time_s,
        length_m: run.length_m,
        goal_signal: run.goal_signal,
    })
}

/// What a replay did, before recognition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Replay {
    pub end: ExecutionEnd,
    pub final_pose: Pose,
    pub robot_time_s: f64,
    pub length_m: f64,
    pub goal_signal: bool,
}

fn pin_axis(d: Option<Direction>) -> Option<Vec3> {
    d.map(|d| {
        let (lin, ang) = d.linear_angular();
        if lin.norm() > 0.0 {
            lin
        } else {
            ang
        }
    })
}

/// The measured state of a replay and its running totals.
struct Track {
    m: crate::world::Measurement,
    t: f64,
    length_m: f64,
    counted: Vec3,
}

impl Track {
    fn step(
        &mut self,
        plant: &mut impl Plant,
        command: &crate::math::Wrench,
        min_motion_m: f64,
    ) -> Result<(), PlantError> {
        self.m = plant.step(command)?;
        self.t += plant.control_period_s();
        let moved = (self.m.pose.position_m - self.counted).norm();
        if moved >= min_motion_m {
            self.length_m += moved;
            self.counted = self.m.pose.position_m;
        }
        Ok(())
    }

    /// Move straight to `target`'s position (orientation held at `target`'s), stiff along the
    /// line with the bounded lead and compliant across, until within `min_motion_m` along
    /// the line, stalled, or `max_s`.
    fn approach(
        &mut self,
        plant: &mut impl Plant,
        target: &Pose,
        config: &ExecuteConfig,
        gains: &ImpedanceGains,
        pin: Option<&Vec3>,
        max_s: f64,
    ) -> Result<(), PlantError> {
        let dir = target.position_m - self.m.pose.position_m;
        if dir.norm() <= config.min_motion_m {
            return Ok(());
        }
        let frame = FsFrame::initial(&dir, pin);
        let ang = FsFrame::initial(&Vec3::z(), None);
        let lead = config.max_lead_m;
        let (t0, mut ref_p, mut ref_t) = (self.t, self.m.pose.position_m, self.t);
        loop {
            let mut desired = *target;
            let along = frame.t.dot(&(desired.position_m - self.m.pose.position_m));
            desired.position_m += frame.t * (along.clamp(-lead, lead) - along);
            let command =
                impedance_wrench(&frame, &ang, gains, &self.m.pose, &self.m.twist, &desired); // Eqs. (7)–(8)
            self.step(plant, &command, config.min_motion_m)?;
            if (self.m.pose.position_m - ref_p).norm() >= config.stall_progress_m {
                ref_p = self.m.pose.position_m;
                ref_t = self.t;
            }
            let left = frame.t.dot(&(target.position_m - self.m.pose.position_m));
            if left < config.min_motion_m
                || self.t - ref_t >= config.stall_window_s
                || self.t - t0 >= max_s
            {
                return Ok(());
            }
        }
    }
}

/// `true` if the mechanism already pushes back against `probe` at `m`, by at least half the
/// probing wrench: the probe holds a state the previous edge left (a door handle held down
/// against its return spring, a gear lever pressed onto a lane's floor) and is kept from the
/// primitive's first step, not delayed by [`ExecuteConfig::probe_after_m`] (the door's pull,
/// replayed with the handle let up for its first 4.5 mm, let the latch close).
fn holds(probe: Probe, m: &Measurement, cfg: &ProbeConfig) -> bool {
    let Probe::World(d) = probe else {
        return false;
    };
    let (l, a) = d.linear_angular();
    let (f, t) = (l * cfg.force_n, a * cfg.torque_nm);
    let size = f.norm_squared() + t.norm_squared();
    size > 0.0 && -(m.wrench.force_n.dot(&f) + m.wrench.torque_nm.dot(&t)) >= 0.5 * size
}

/// The control loop: approach the primitive's start, DMP set-point → compliant impedance
/// law until rest, stall or the time limit, then approach `end` (the head node's pose).
/// Allocates nothing.
pub(crate) fn replay(
    plant: &mut impl Plant,
    dmp: &crate::dmp::CartesianDmp,
    end_pose: Option<&Pose>,
    probe: Probe,
    config: &ExecuteConfig,
) -> Result<Replay, ExecuteError> {
    config.validate()?;
    let dt = plant.control_period_s();
    let gains = config.gains();
    let pin = pin_axis(config.pin_binormal);
    let lever = config.lever_m_per_rad;
    let lead = config.max_lead_m;
    let start = plant.measurement();
    let mut tr = Track {
        m: start,
        t: 0.0,
        length_m: 0.0,
        counted: start.pose.position_m,
    };
    let follows_lin = config.space.follows_translation();
    let follows_ang = config.space.follows_rotation();
    // Approach: move onto the primitive's start (a previous edge may have left the robot a
    // few mm into a side branch, where pushing along the new edge's tangent would only press
    // it into the branch wall), then replay the primitive as recorded from there.
    if follows_lin {
        tr.approach(plant, dmp.start(), config, &gains, pin.as_ref(), 1.0)?;
    }
    let mut state = dmp.initial_state();
    let duration_s = dmp.tau_secs() / config.speed;
    let limit_s = config.time_limit_factor * duration_s + config.settle_s;
    let end_phase = dmp.phase_after(dmp.tau_secs());
    let mut lin = FsFrame::initial(
        &(dmp.goal().position_m - tr.m.pose.position_m),
        pin.as_ref(),
    );
    let mut ang = FsFrame::initial(
        &rotation_from_to(&tr.m.pose.orientation, &dmp.goal().orientation),
        None,
    );
    // A straight primitive (its roll-out within `straight_tolerance_m` of the start–goal
    // chord) is replayed with the chord as its tangent: the wiggles of the recorded path at a
    // junction, where the probing wrench pressed the robot into a branch's mouth, are not
    // intent, and a tangent tilted by them pushes the robot into that mouth.
    let chord = dmp.goal().position_m - dmp.start().position_m;
    let straight = follows_lin && chord.norm() > config.min_motion_m && {
        let u = chord.normalize();
        dmp.rollout(0.01, dmp.tau_secs()).is_ok_and(|r| {
            r.poses.iter().all(|p| {
                let d = p.position_m - dmp.start().position_m;
                (d - u * d.dot(&u)).norm() <= config.straight_tolerance_m
            })
        })
    };
    if straight {
        lin = FsFrame::initial(&chord, pin.as_ref());
    }
    let t_replay = tr.t;
    let replay_start = tr.m.pose;
    let mut probing =
        probe == Probe::None || config.probe_after_m == 0.0 || holds(probe, &tr.m, &config.probe);
    let mut progress_ref = tr.m.pose;
    let mut progress_t = tr.t;
    let end = loop {
        let m = tr.m;
        // Phase stop: while the robot lags more than the lead, slow the DMP in proportion.
        let sp = state.pose();
        let lag = (sp.position_m - m.pose.position_m)
            .norm()
            .hypot(lever * sp.orientation.angle_to(&m.pose.orientation));
        let nu = if lag > lead {
            config.speed * lead / lag
        } else {
            config.speed
        };
        dmp.step(&mut state, dt, nu);
        let mut desired = state.pose();
        let v = state.twist();
        if follows_lin && !straight && v.linear_m_per_s.norm() > 1e-9 {
            lin = lin.advanced(&v.linear_m_per_s, pin.as_ref());
        }
        if follows_ang && v.angular_rad_per_s.norm() > 1e-9 {
            ang = ang.advanced(&v.angular_rad_per_s, None);
        }
        // Bounded lead along the tangent: the force there is at most K_t · lead.
        if follows_lin {
            let e = desired.position_m - m.pose.position_m;
            let along = lin.t.dot(&e);
            let clamped = along.clamp(-lead, lead);
            desired.position_m += lin.t * (clamped - along);
        }
        if follows_ang {
            let e = rotation_from_to(&m.pose.orientation, &desired.orientation);
            let along = ang.t.dot(&e);
            let clamped = along.clamp(-lead / lever, lead / lever);
            if clamped != along {
                let fix = crate::math::quat_exp(&(ang.t * (clamped - along)));
                desired.orientation = fix * desired.orientation;
            }
        }
        probing = probing || pose_distance_m(&m.pose, &replay_start, lever) >= config.probe_after_m;
        let probe_now = if probing { probe } else { Probe::None };
        let command = impedance_wrench(&lin, &ang, &gains, &m.pose, &m.twist, &desired) // Eqs. (7)–(8)
            + probing_wrench(probe_now, &lin, &ang, config.space, &config.probe);
        tr.step(plant, &command, config.min_motion_m)?;
        let m = tr.m;
        let t = tr.t;
        let speed = m
            .twist
            .linear_m_per_s
            .norm()
            .hypot(lever * m.twist.angular_rad_per_s.norm());
        let progress = (m.pose.position_m - progress_ref.position_m)
            .norm()
            .hypot(lever * m.pose.orientation.angle_to(&progress_ref.orientation));
        // Stalled means blocked: the set-point is ahead by more than the lead and the robot
        // does not follow. A primitive that itself moves slowly (a recorded standstill) is not.
        if progress >= config.stall_progress_m || lag <= lead {
            progress_ref = m.pose;
            progress_t = t;
        }
        let dmp_speed = v
            .linear_m_per_s
            .norm()
            .hypot(lever * v.angular_rad_per_s.norm());
        // The DMP has run its course when its phase has reached the value of τ at the
        // recorded speed (its clock alone would not do: the phase stop may have slowed it).
        let done = state.phase() <= end_phase;
        if done && speed < config.rest_speed_m_per_s && dmp_speed < config.rest_speed_m_per_s {
            break ExecutionEnd::Settled;
        }
        if t - progress_t >= config.stall_window_s {
            break ExecutionEnd::Stalled;
        }
        if t - t_replay >= limit_s {
            break ExecutionEnd::TimeLimit;
        }
    };
    // Settle onto the head node: the recorded end may lie a little past it.
    // Also after a stall: a recorded path that swung into a side branch past the head node
    // can leave the robot blocked there; a truly blocked edge (a closed gate) stalls again
    // within the stall window.
    if let (Some(p), true) = (end_pose, follows_lin) {
        tr.approach(plant, p, config, &gains, pin.as_ref(), 1.0)?;
    }
    Ok(Replay {
        end,
        final_pose: tr.m.pose,
        robot_time_s: tr.t,
        length_m: tr.length_m,
        goal_signal: tr.m.goal_reached,
    })
}
