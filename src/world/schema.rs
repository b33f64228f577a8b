//! The world file format: what `worlds/*.ron` contains, field by field.
//!
//! A world is data. These types are deserialised with `deny_unknown_fields`, so a misspelt
//! field is an error that names it; [`crate::world::parse_world`] then validates the values
//! (stiffness positive, clearances non-zero, tubes connected, no NaN) and reports the file,
//! line, column and field of the first problem.
//!
//! Units follow the field names: `_m`, `_rad`, `_n_per_m`, `_s`. Rotational slot coordinates are
//! in radians; their distances are measured as arc length on a lever of `lever_m`, so that one
//! wall stiffness in N/m serves every coordinate.
//!
//! RON notes for people writing world files:
//! - fixed-size arrays (`position_m`, `rpy_rad`, `axis`, inertias) are tuples: `(0.05, 0.05, 0.0)`;
//!   variable-length lists (`points`, `coords`, `Near.point`) are lists: `[0.05, 0.05]`;
//! - optional fields may be written plainly (`truth: (...)`, `gate: "lock"`) or as `Some(...)`:
//!   [`crate::world::parse_world`] enables RON's `implicit_some`;
//! - a newtype variant is `mechanism: Slot((coords: ...))`; with
//!   `#![enable(unwrap_variant_newtypes)]` at the top of the file it may be `Slot(coords: ...)`,
//!   as the built-in worlds do.
//!
//! Optional sections added after the first version (`truth`) have serde defaults, so older
//! files keep loading.

use serde::{Deserialize, Serialize};

use crate::spec::{Coord, Direction, NodeKind, Probe};

/// A complete world: plant parameters, the constraint mechanism, gates, goal and the hints
/// the explorer is given (search directions, probing wrenches, κ).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldDef {
    /// Short name, e.g. `maze`.
    pub name: String,
    /// What the world is and what its goal is, in a sentence or two.
    #[serde(default)]
    pub description: String,
    /// Integration settings.
    #[serde(default)]
    pub sim: SimDef,
    /// The robot's end effector (TCP) as a rigid body.
    #[serde(default)]
    pub robot: RobotDef,
    /// The compliant coupling between the TCP and the held object (the F/T sensor measures it).
    #[serde(default)]
    pub grasp: GraspDef,
    /// Sensor noise.
    #[serde(default)]
    pub noise: NoiseDef,
    /// Start pose of the held object (and of the TCP).
    pub start: PoseDef,
    /// The constraint mechanism.
    pub mechanism: MechanismDef,
    /// Interlocks with hidden state.
    #[serde(default)]
    pub gates: Vec<GateDef>,
    /// When the task is done.
    pub goal: ConditionDef,
    /// What the explorer is told about this task.
    #[serde(default)]
    pub explore: ExploreDef,
    /// Tasks beyond `goal`: goals to reach in order (`contex run WORLD --task NAME`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tasks: Vec<TaskDef>,
    /// Explicit ground truth (nodes and edges), for worlds whose topology cannot be derived
    /// from their geometry, such as a joint chain. Slot worlds derive theirs from the tube
    /// network when this is absent. Only `world::truth` reads it: the explorer and the
    /// learners never see it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth: Option<TruthDef>,
}

/// Integration settings of the simulator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimDef {
    /// Control period in s (default 0.001).
    pub control_period_s: f64,
    /// Longest allowed integration substep in s (default 0.0005); the number of substeps per
    /// control period is chosen so that no substep is longer.
    pub max_substep_s: f64,
    /// Largest wall penetration in m before the simulation is declared diverged (default 0.01).
    pub max_penetration_m: f64,
    /// Largest TCP speed in m/s before the simulation is declared diverged (default 10).
    pub max_speed_m_per_s: f64,
}

impl Default for SimDef {
    fn default() -> Self {
        Self {
            control_period_s: 0.001,
            max_substep_s: 0.0005,
            max_penetration_m: 0.01,
            max_speed_m_per_s: 10.0,
        }
    }
}

/// The TCP rigid body: the apparent Cartesian inertia of a gravity-compensated arm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotDef {
    /// Mass in kg (default 2.0).
    pub mass_kg: f64,
    /// Principal rotational inertia in kg m² (default 0.02 each).
    pub inertia_kg_m2: [f64; 3],
    /// Viscous loss of the arm itself in N s/m (default 1.0).
    pub damping_n_s_per_m: f64,
    /// Rotational viscous loss in N m s/rad (default 0.01).
    pub damping_nm_s_per_rad: f64,
}

impl Default for RobotDef {
    fn default() -> Self {
        Self {
            mass_kg: 2.0,
            inertia_kg_m2: [0.02; 3],
            damping_n_s_per_m: 1.0,
            damping_nm_s_per_rad: 0.01,
        }
    }
}

/// The 6-D spring–damper between the TCP and the held object (tool, peg or handle grip).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GraspDef {
    /// Translational stiffness in N/m (default 20 000).
    pub stiffness_n_per_m: f64,
    /// Rotational stiffness in Nm/rad (default 200).
    pub stiffness_nm_per_rad: f64,
    /// Translational damping in N s/m (default 60).
    pub damping_n_s_per_m: f64,
    /// Rotational damping in N m s/rad (default 0.6).
    pub damping_nm_s_per_rad: f64,
    /// Mass of the held object in kg (default 0.2; for a joint chain the joints' inertias are used).
    pub object_mass_kg: f64,
    /// Principal inertia of the held object in kg m² (default 1e-3 each).
    pub object_inertia_kg_m2: [f64; 3],
}

impl Default for GraspDef {
    fn default() -> Self {
        Self {
            stiffness_n_per_m: 20_000.0,
            stiffness_nm_per_rad: 200.0,
            damping_n_s_per_m: 60.0,
            damping_nm_s_per_rad: 0.6,
            object_mass_kg: 0.2,
            object_inertia_kg_m2: [1e-3; 3],
        }
    }
}

/// Gaussian sensor noise (standard deviations), drawn from the simulator's seeded RNG.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseDef {
    /// Position noise in m (default 2e-5).
    pub position_m: f64,
    /// Orientation noise in rad (default 1e-4).
    pub orientation_rad: f64,
    /// Force noise in N (default 0.05).
    pub force_n: f64,
    /// Torque noise in Nm (default 0.002).
    pub torque_nm: f64,
}

impl Default for NoiseDef {
    fn default() -> Self {
        Self {
            position_m: 2e-5,
            orientation_rad: 1e-4,
            force_n: 0.05,
            torque_nm: 0.002,
        }
    }
}

/// A pose in a world file: position in m and roll–pitch–yaw in rad (rotations about world
/// x, then y, then z).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseDef {
    /// Position in m.
    pub position_m: [f64; 3],
    /// Roll, pitch, yaw in rad (default 0, 0, 0).
    #[serde(default)]
    pub rpy_rad: [f64; 3],
}

/// The constraint mechanism that guides the held object.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum MechanismDef {
    /// A free region made of tubes in chosen pose coordinates (a peg in a groove).
    Slot(SlotDef),
    /// A chain of revolute and prismatic joints ending in a grip (door leaf → handle).
    Chain(ChainDef),
}

/// How two tubes meet at a shared point and how a tube ends.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum CornerStyle {
    /// Tubes end flat, `clearance_m` beyond their end points: rectangular corridors with
    /// square corners, as in a milled maze.
    #[default]
    Square,
    /// Tubes end in round caps (capsules): smooth bends for polylines approximating arcs.
    Round,
}

/// A slot: the free region is the union of tubes of radius `clearance_m` around centre-line
/// segments in the coordinates `coords`. Coordinates not in the slot are held at their start
/// values by stiff springs (`hold`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlotDef {
    /// The pose coordinates that span the slot, 1 to 3 of them, e.g. `[X, Y]` for a planar maze.
    pub coords: Vec<Coord>,
    /// Lever in m that turns a rotational coordinate into arc length (default 0.05).
    #[serde(default = "default_lever_m")]
    pub lever_m: f64,
    /// Free half-width of every tube about its centre line, in m (TCP centre free space).
    pub clearance_m: f64,
    /// Corner and end style.
    #[serde(default)]
    pub corners: CornerStyle,
    /// Centre-line points, each with one value per slot coordinate (m or rad).
    pub points: Vec<Vec<f64>>,
    /// Tubes as pairs of indices into `points`.
    pub tubes: Vec<(usize, usize)>,
    /// Wall contact law.
    #[serde(default)]
    pub wall: WallDef,
    /// Springs that hold the coordinates not in the slot.
    #[serde(default)]
    pub hold: HoldDef,
    /// Extra springs acting inside the slot, such as the centring spring of a gearbox.
    #[serde(default)]
    pub springs: Vec<SlotSpringDef>,
}

fn default_lever_m() -> f64 {
    0.05
}

/// Penalty wall with Coulomb friction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WallDef {
    /// Normal stiffness in N/m (default 50 000).
    pub stiffness_n_per_m: f64,
    /// Normal damping in N s/m while in contact (default 100).
    pub damping_n_s_per_m: f64,
    /// Coulomb friction coefficient (default 0.15).
    pub friction: f64,
    /// Sliding speed in m/s below which friction is regularised to viscous (default 0.002).
    pub stick_speed_m_per_s: f64,
}

impl Default for WallDef {
    fn default() -> Self {
        Self {
            stiffness_n_per_m: 50_000.0,
            damping_n_s_per_m: 100.0,
            friction: 0.15,
            stick_speed_m_per_s: 0.002,
        }
    }
}

/// Stiff springs that keep the non-slot coordinates at their start values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HoldDef {
    /// Translational stiffness in N/m (default 50 000).
    pub stiffness_n_per_m: f64,
    /// Rotational stiffness in Nm/rad (default 500).
    pub stiffness_nm_per_rad: f64,
    /// Translational damping in N s/m (default 100).
    pub damping_n_s_per_m: f64,
    /// Rotational damping in N m s/rad (default 1).
    pub damping_nm_s_per_rad: f64,
}

impl Default for HoldDef {
    fn default() -> Self {
        Self {
            stiffness_n_per_m: 50_000.0,
            stiffness_nm_per_rad: 500.0,
            damping_n_s_per_m: 100.0,
            damping_nm_s_per_rad: 1.0,
        }
    }
}

/// A spring along one slot coordinate, active while another coordinate is within a band:
/// the centring spring on the neutral lane of a gearbox.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlotSpringDef {
    /// Index of the slot coordinate the spring acts along.
    pub coord: usize,
    /// Rest value (m or rad).
    pub rest: f64,
    /// Stiffness in N/m of slot distance.
    pub stiffness_n_per_m: f64,
    /// The spring acts only while `|value[band_coord] - band_centre| <= band_half_width`.
    pub band_coord: usize,
    /// Centre of the band (m or rad).
    pub band_centre: f64,
    /// Half-width of the band (m or rad).
    pub band_half_width: f64,
    /// Further bands that must all hold as well (default none): the gearbox's centring spring
    /// acts in the neutral lane (a band in y) of the upper plane only (a band in z), not in
    /// the reverse gate behind the push-down.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub also_within: Vec<SlotBandDef>,
}

/// A band of one slot coordinate: `|value[coord] - centre| <= half_width`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlotBandDef {
    /// Index of the slot coordinate.
    pub coord: usize,
    /// Centre of the band (m or rad).
    pub centre: f64,
    /// Half-width of the band (m or rad).
    pub half_width: f64,
}

/// A joint chain: joint 0 hangs from the world, joint i from link i−1; the grip is fixed
/// in the last link.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainDef {
    /// The joints, from the world outwards.
    pub joints: Vec<JointDef>,
    /// The grip frame in the last link's frame.
    pub grip_in_last: PoseDef,
}

/// Revolute or prismatic.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointKind {
    /// Rotation about `axis` (value in rad).
    Revolute,
    /// Translation along `axis` (value in m).
    Prismatic,
}

/// One joint of a chain, with its limits, return spring, damping, friction and detents.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointDef {
    /// Name, e.g. `leaf` or `handle`.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The joint frame in the parent link's frame (the world for joint 0) at joint value 0.
    pub origin: PoseDef,
    /// Joint axis in the joint frame (normalised on load).
    pub axis: [f64; 3],
    /// Lower limit (rad or m).
    pub min: f64,
    /// Upper limit (rad or m).
    pub max: f64,
    /// Value at the start of an episode (rad or m).
    #[serde(default)]
    pub initial: f64,
    /// Inertia about / mass along the axis (kg m² or kg).
    pub inertia: f64,
    /// Return-spring stiffness (Nm/rad or N/m; default 0).
    #[serde(default)]
    pub spring_stiffness: f64,
    /// Return-spring rest value (rad or m; default 0).
    #[serde(default)]
    pub spring_rest: f64,
    /// Viscous damping (N m s/rad or N s/m; default 0).
    #[serde(default)]
    pub damping: f64,
    /// Coulomb friction (Nm or N; default 0).
    #[serde(default)]
    pub friction: f64,
    /// Stiffness of the limits (Nm/rad or N/m; default 2000).
    #[serde(default = "default_limit_stiffness")]
    pub limit_stiffness: f64,
    /// Detents: small energy wells along the joint.
    #[serde(default)]
    pub detents: Vec<DetentDef>,
}

fn default_limit_stiffness() -> f64 {
    2000.0
}

/// A detent: a Gaussian-shaped potential well at `position` that takes a peak torque (or
/// force) of `peak` to leave.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetentDef {
    /// Centre (rad or m).
    pub position: f64,
    /// Peak holding torque or force (Nm or N).
    pub peak: f64,
    /// Width (standard deviation) of the well (rad or m).
    pub width: f64,
}

/// An interlock: `block` is in force until `open_when` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GateDef {
    /// Name, e.g. `latch`.
    pub name: String,
    /// What is blocked while the gate is closed.
    pub block: BlockDef,
    /// When the gate is open.
    pub open_when: ConditionDef,
}

/// What a closed gate blocks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum BlockDef {
    /// Joint `joint` cannot exceed `value`.
    JointMax {
        /// Joint index.
        joint: usize,
        /// Value (rad or m).
        value: f64,
    },
    /// Joint `joint` cannot go below `value`.
    JointMin {
        /// Joint index.
        joint: usize,
        /// Value (rad or m).
        value: f64,
    },
    /// A wall across a slot: the half-space `normal · (s − at) > 0` is blocked within
    /// `radius_m` of `at` (slot coordinates, rotations as arc length).
    Barrier {
        /// A point on the barrier plane (slot coordinates).
        at: Vec<f64>,
        /// The normal, pointing into the blocked side.
        normal: Vec<f64>,
        /// Extent of the barrier around `at` in m.
        radius_m: f64,
    },
}

/// A task beyond the world's single goal: goals to reach one after the other, such as the
/// gearbox's shift sequence 1 → 2 → 3 → 4 → 5 (Simonič 2024, Sec. 4.3). The task is complete,
/// and the learner rewarded, when the last goal is reached.
///
/// The learner checks a goal on the pose of the graph node it has reached, not on the
/// simulator's state: a goal is a region a node's pose can lie in, so it works on the graph's
/// recorded transitions as in the world, and on a real robot as in simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskDef {
    /// Short name, e.g. `shift-up` (letters, digits and `-`).
    pub name: String,
    /// What the task is, in a sentence.
    #[serde(default)]
    pub description: String,
    /// The goals in order, each `Near(point, radius_m)`: in slot coordinates for a slot
    /// world (a node whose pose is within `radius_m` of the point, rotations counted as arc
    /// length on the lever), the grip's world position for a chain world.
    pub goals: Vec<ConditionDef>,
}

/// A condition on the mechanism's state. `Ever` and `Chance` hold hidden state: `Ever` latches
/// once its inner condition has held; `Chance` is drawn once per episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ConditionDef {
    /// Joint value above `value`.
    JointAbove {
        /// Joint index.
        joint: usize,
        /// Value (rad or m).
        value: f64,
    },
    /// Joint value below `value`.
    JointBelow {
        /// Joint index.
        joint: usize,
        /// Value (rad or m).
        value: f64,
    },
    /// The slot point within `radius_m` of `point` (slot coordinates).
    Near {
        /// Point in slot coordinates.
        point: Vec<f64>,
        /// Radius in m.
        radius_m: f64,
    },
    /// Latches true once the inner condition has held during this episode.
    Ever(Box<ConditionDef>),
    /// True with this probability, drawn at each episode start.
    Chance(f64),
    /// Any of these.
    Any(Vec<ConditionDef>),
    /// All of these.
    All(Vec<ConditionDef>),
    /// Not this.
    Not(Box<ConditionDef>),
}

/// What the explorer is told about the task: where to search and how to probe.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExploreDef {
    /// Search directions tried from every node (default `["+x", "-x", "+y", "-y"]`).
    pub directions: Vec<Direction>,
    /// Probing wrenches tried in each direction (default `["+n", "-n"]`).
    pub probes: Vec<Probe>,
    /// History length κ of the graph states (Simonič 2024, Eq. 10; default 0).
    pub kappa: usize,
    /// Two node poses closer than this are the same node, in m (default 0.02).
    pub node_tolerance_m: f64,
    /// World axis that the FS binormal is pinned to for planar tasks (default `Some("+z")`).
    pub pinned_binormal: Option<Direction>,
    /// How often a search direction that gives no motion is tried, each time in a new episode,
    /// before it counts as impossible; route replays that miss their node are tried twice as
    /// often (at least 3 times). Default 1. Worlds whose hidden state is drawn per episode (a door
    /// locked at random) need more: with a lock engaged in half of the episodes, 8 attempts
    /// miss an open door with probability 2⁻⁸.
    #[serde(skip_serializing_if = "is_one")]
    pub attempts: usize,
    /// Explicit (direction, probe) pairs to try from every node, e.g.
    /// `[("-z", "none"), ("+y", "-z")]`, replacing the product of `directions` and `probes`
    /// when not empty (default empty). For tasks where a probe makes sense in one direction
    /// only: a door is pulled open while the handle is held down.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub pairs: Vec<(Direction, Probe)>,
    /// Do not explore onwards from a node where the goal signal is on (default `false`: the
    /// whole reachable topology is explored, as a maze's ground truth asks). A task that ends
    /// at its goal (a door swung open) needs nothing beyond it.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub stop_at_target: bool,
    /// A sample closer than this to an earlier pass is on that pass, in m (default: the
    /// explorer's 6 mm, three times a groove's play). Paths that run apart by more make a
    /// junction; a handle pressed with and without a sideways pull runs a few millimetres
    /// apart and is still one path.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub path_tolerance_m: Option<f64>,
    /// Leaf-skill edges that constraint following cannot find (default empty): each names a
    /// skill file whose skill `contex run` trains on this world and adds to the discovered
    /// graph as an edge from the start node, e.g. `[(skill: "lever-door")]` for a door whose
    /// opening needs a learned force profile (see `graph::train_leaf_edges`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub leaves: Vec<LeafDef>,
    /// How the constraint-space-following controller is set up for this task, as a robot
    /// integrator would set it up for a fixture (default: translation, the paper's gains).
    /// Discovery and execution read the controller from here and from `pinned_binormal`,
    /// never from the mechanism, which a real robot does not know.
    #[serde(skip_serializing_if = "ControllerDef::is_default")]
    pub controller: ControllerDef,
    /// Move every place to the centre of the corridors that meet there once exploration is
    /// over, so that a replayed edge sets off from inside a crossing rather than from the
    /// corner where discovery turned (default `true`; `false` for a held joint chain, whose
    /// limits and springs are no corridor walls).
    #[serde(skip_serializing_if = "is_true")]
    pub centre_places: bool,
}

/// The part of the pose the controller follows ([`ControllerDef::space`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum FollowedDef {
    /// Position only (mazes, a gear lever).
    #[default]
    Translation,
    /// Orientation only (a knob).
    Rotation,
    /// One translation and one rotation together (a bayonet pushed in and turned).
    Mixed,
}

/// The controller hints of a world ([`ExploreDef::controller`]): what a robot integrator
/// says about a fixture. Fields left out keep their defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerDef {
    /// The part of the pose that is followed (default `Translation`). `Mixed` also meets
    /// rotation and translation with one impedance on the lever.
    pub space: FollowedDef,
    /// Metres of motion per radian of rotation in the controller's distances and set-point
    /// (default: the controller's own, `SetpointConfig::lever_m_per_rad`).
    pub lever_m_per_rad: Option<f64>,
    /// Probe within the plane of these two directions (default none): for `Mixed`, the one
    /// translation and the one rotation that move, e.g. `("+z", "+rz")`.
    pub plane: Option<(Direction, Direction)>,
    /// Springs along the way (a return spring, a bayonet's spring) resist a motion that goes
    /// on, head-on like a wall: a contact blocks the robot only while it does not advance
    /// (default `false`).
    pub springs_along_the_way: bool,
    /// With `springs_along_the_way`, a contact within this angle of head-on, in rad, blocks
    /// even while the robot advances (default 0): on a gear lever's lanes, the creep into a
    /// lane end's spring must stall (0.785, 45°), and a ceiling met at a slant must not.
    pub blocked_while_advancing_rad: f64,
    /// A tangent within this angle, in rad, of the plane of the pinned binormal is kept in
    /// that plane (default 0: off). A gear lever lifted by its return spring while it moves
    /// along a lane stays in the lane's plane with 0.785 (45°).
    pub plane_snap_rad: f64,
    /// Return springs resist the whole way (a gear lever's push-down, a door handle): a start
    /// that keeps moving against them is a start (default `false`).
    pub resisted_start: bool,
    /// The wrist is left compliant and the grasp sets its orientation (default `false`): a
    /// held handle turns the hand with it, and a wrist held at its start orientation would
    /// take the handle's torque.
    pub compliant_wrist: bool,
}

impl Default for ControllerDef {
    fn default() -> Self {
        Self {
            space: FollowedDef::Translation,
            lever_m_per_rad: None,
            plane: None,
            springs_along_the_way: false,
            blocked_while_advancing_rad: 0.0,
            plane_snap_rad: 0.0,
            resisted_start: false,
            compliant_wrist: false,
        }
    }
}

impl ControllerDef {
    fn is_default(&self) -> bool {
        *self == ControllerDef::default()
    }
}

/// A leaf-skill edge a world names (see [`ExploreDef::leaves`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeafDef {
    /// The skill: a built-in skill name (`lever-door`, `cucumber-linear`, …; see
    /// `skills::builtin_skill_names`) or the path of a `*.skill.ron` file. Its own `world`
    /// field is not used: the skill is trained on the world that names it.
    pub skill: String,
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

fn is_true(b: &bool) -> bool {
    *b
}

impl Default for ExploreDef {
    fn default() -> Self {
        use crate::spec::FrameAxis;
        let d = |s: &str| s.parse::<Direction>().expect("built-in direction");
        Self {
            directions: vec![d("+x"), d("-x"), d("+y"), d("-y")],
            probes: vec![
                Probe::Frame {
                    axis: FrameAxis::Normal,
                    positive: true,
                },
                Probe::Frame {
                    axis: FrameAxis::Normal,
                    positive: false,
                },
            ],
            kappa: 0,
            node_tolerance_m: 0.02,
            pinned_binormal: Some(d("+z")),
            attempts: 1,
            pairs: Vec::new(),
            stop_at_target: false,
            path_tolerance_m: None,
            leaves: Vec::new(),
            controller: ControllerDef::default(),
            centre_places: true,
        }
    }
}

impl SlotDef {
    /// Metres per unit of slot coordinate `i`: 1 for a translation, `lever_m` for a rotation
    /// (arc length on the lever), so that every distance in the slot is in m.
    pub fn scale_m(&self, i: usize) -> f64 {
        match self.coords.get(i) {
            Some(c) if c.is_rotation() => self.lever_m,
            _ => 1.0,
        }
    }

    /// Distance in m between two points given in slot coordinates (rotations as arc length).
    pub fn distance_m(&self, a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .enumerate()
            .map(|(i, (x, y))| ((x - y) * self.scale_m(i)).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// The slot coordinates of a pose: translations from `position_m`, rotations from
    /// `rpy_rad` (exact while the slot's rotation is the only non-zero angle, as in a bayonet).
    pub fn slot_of_pose(&self, pose: &PoseDef) -> Vec<f64> {
        self.coords
            .iter()
            .map(|c| match c.index() {
                i @ 0..=2 => pose.position_m[i],
                i => pose.rpy_rad[i - 3],
            })
            .collect()
    }

    /// The pose whose slot coordinates are `slot` and whose other coordinates are those of
    /// `base` (the held coordinates keep their start values).
    pub fn pose_of_slot(&self, base: &PoseDef, slot: &[f64]) -> PoseDef {
        let mut pose = base.clone();
        for (c, v) in self.coords.iter().zip(slot) {
            match c.index() {
                i @ 0..=2 => pose.position_m[i] = *v,
                i => pose.rpy_rad[i - 3] = *v,
            }
        }
        pose
    }

    /// The closest place to `slot` on tube `tube`'s centre line: the parameter `t` in [0, 1]
    /// from its first point to its second and the distance in m. `None` if the tube's
    /// indices are out of range.
    pub fn project_on_tube(&self, tube: usize, slot: &[f64]) -> Option<(f64, f64)> {
        let (ia, ib) = *self.tubes.get(tube)?;
        let (a, b) = (self.points.get(ia)?, self.points.get(ib)?);
        let mut ab2 = 0.0;
        let mut ap_ab = 0.0;
        for i in 0..a.len().min(b.len()).min(slot.len()) {
            let k = self.scale_m(i);
            let ab = (b[i] - a[i]) * k;
            ab2 += ab * ab;
            ap_ab += (slot[i] - a[i]) * k * ab;
        }
        let t = if ab2 > 0.0 {
            (ap_ab / ab2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let on: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect();
        Some((t, self.distance_m(&on, slot)))
    }

    /// Whether `slot` lies in the free region of tube `tube`: within `clearance_m` of its
    /// centre line, and for [`CornerStyle::Square`] up to `clearance_m` beyond its ends
    /// measured along the tube (a flat end), for [`CornerStyle::Round`] within a round cap.
    pub fn tube_contains(&self, tube: usize, slot: &[f64]) -> bool {
        let Some((ia, ib)) = self.tubes.get(tube).copied() else {
            return false;
        };
        let (Some(a), Some(b)) = (self.points.get(ia), self.points.get(ib)) else {
            return false;
        };
        let len = self.distance_m(a, b);
        if len <= 0.0 {
            return false;
        }
        // Along-tube coordinate u (m from a) and squared distance from the infinite line.
        let mut u = 0.0;
        for i in 0..a.len().min(b.len()).min(slot.len()) {
            let k = self.scale_m(i);
            u += (slot[i] - a[i]) * k * (b[i] - a[i]) * k / len;
        }
        let d2 = self.distance_m(a, slot).powi(2) - u * u;
        let c = self.clearance_m;
        match self.corners {
            CornerStyle::Square => d2 <= c * c + 1e-15 && u >= -c && u <= len + c,
            CornerStyle::Round => self
                .project_on_tube(tube, slot)
                .is_some_and(|(_, d)| d <= c),
        }
    }
}

impl PoseDef {
    /// The pose as an isometry: translation `position_m`, rotation
    /// R = Rz(yaw) · Ry(pitch) · Rx(roll) (about world x, then y, then z).
    pub fn to_isometry(&self) -> nalgebra::Isometry3<f64> {
        let [x, y, z] = self.position_m;
        let [roll, pitch, yaw] = self.rpy_rad;
        nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(x, y, z),
            nalgebra::UnitQuaternion::from_euler_angles(roll, pitch, yaw),
        )
    }
}

impl ChainDef {
    /// Forward kinematics: the grip frame in the world for the given joint values (one per
    /// joint; missing values count as 0). Link i's frame is link i−1's frame · `origin` ·
    /// (rotation about, or translation along, the normalised `axis` by the joint value).
    pub fn grip_in_world(&self, joint_values: &[f64]) -> nalgebra::Isometry3<f64> {
        let mut world_from_link = nalgebra::Isometry3::identity();
        for (i, j) in self.joints.iter().enumerate() {
            let q = joint_values.get(i).copied().unwrap_or(0.0);
            let axis = nalgebra::Vector3::from(j.axis);
            let norm = axis.norm();
            let unit = if norm > 0.0 { axis / norm } else { axis };
            let motion = match j.kind {
                JointKind::Revolute => nalgebra::Isometry3::rotation(unit * q),
                JointKind::Prismatic => {
                    nalgebra::Isometry3::translation(unit.x * q, unit.y * q, unit.z * q)
                }
            };
            world_from_link = world_from_link * j.origin.to_isometry() * motion;
        }
        world_from_link * self.grip_in_last.to_isometry()
    }

    /// The grip's world position in m for the given joint values.
    pub fn grip_position_m(&self, joint_values: &[f64]) -> [f64; 3] {
        let t = self.grip_in_world(joint_values).translation.vector;
        [t.x, t.y, t.z]
    }
}

/// An explicit ground truth: the nodes and edges the discovered graph should have.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthDef {
    /// The nodes.
    pub nodes: Vec<TruthNodeDef>,
    /// The edges, as indices into `nodes`.
    pub edges: Vec<TruthEdgeDef>,
}

/// A ground-truth node: a resting place of the mechanism.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthNodeDef {
    /// Name, e.g. `handle-down`.
    pub name: String,
    /// Kind after Simonič 2024, Fig. 1.
    pub kind: NodeKind,
    /// Generalised coordinates of the node: one joint value per joint (rad or m) for a chain,
    /// one value per slot coordinate (m or rad) for a slot.
    pub values: Vec<f64>,
}

/// A ground-truth edge between two nodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthEdgeDef {
    /// Index of the node the edge leaves.
    pub from: usize,
    /// Index of the node the edge reaches.
    pub to: usize,
    /// The robot can also move back along this edge (default `true`); the truth then holds
    /// the edge in both directions.
    #[serde(default = "default_true")]
    pub reversible: bool,
    /// Name of the gate that can block this edge (default none).
    #[serde(default)]
    pub gate: Option<String>,
}

fn default_true() -> bool {
    true
}
