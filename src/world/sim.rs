//! The simulator: a compliant TCP coupled through a 6-D grasp spring to a held object that a
//! constraint mechanism guides, integrated at a fixed control period with substeps.
//!
//! Two bodies take part. The *TCP* stands in for a torque-controlled arm with gravity
//! compensation: a rigid body (mass, inertia, a little viscous loss) driven by the commanded
//! Cartesian wrench. The *held object* is either a peg in a slot (a rigid body in penalty
//! contact with the tube walls, with Coulomb friction, its non-slot coordinates held by stiff
//! springs) or the grip of a joint chain (joint-space dynamics through the grip Jacobian). The
//! grasp spring–damper between the two is what the wrist F/T sensor measures, and its
//! deflection gives the small motions in blocked directions that make tangent estimation hard
//! (Simonič 2024, Sec. 3.1).
//!
//! Integration is semi-implicit Euler on substeps no longer than `sim.max_substep_s`;
//! Coulomb friction is applied as a velocity-limited impulse, so sticking is exact and cannot
//! excite the stiff contact. Divergence (NaN, runaway speed, deep penetration) is an error.
//!
//! ```
//! use contex::math::{Vec3, Wrench};
//! use contex::world::{planar_slot_world, Plant, Sim};
//! // A straight 0.3 m corridor along x; push the TCP along it with 2 N for half a second.
//! let def = planar_slot_world("tube", &[[0.0, 0.0], [0.3, 0.0]], &[(0, 1)], [0.0, 0.0], [0.3, 0.0]);
//! let mut sim = Sim::new(&def, 7);
//! let push = Wrench { force_n: Vec3::new(2.0, 0.0, 0.0), torque_nm: Vec3::zeros() };
//! for _ in 0..500 {
//!     sim.step(&push).unwrap();
//! }
//! assert!(sim.measurement().pose.position_m.x > 0.05);
//! ```

use rand::Rng;
use rand_distr::StandardNormal;

use nalgebra::Quaternion;

use crate::math::{rotation_vector, Pose, Quat, Twist, Vec3, Wrench};
use crate::spec::Coord;
use crate::world::chain::{pose_from_def, Chain, ChainKinematics, MAX_JOINTS};
use crate::world::gate::{Block, Condition, Gate, MechState};
use crate::world::noise::NoiseRng;
use crate::world::schema::{
    GraspDef, HoldDef, MechanismDef, NoiseDef, RobotDef, SlotSpringDef, WallDef, WorldDef,
};
use crate::world::slot::{ContactCache, SlotGeometry, SlotVec, MAX_SLOT_DIMS};
use crate::world::{Measurement, Plant, PlantError};

/// How far past a gate's value (rad or m) a closed joint block still acts: a gate that closes
/// after the mechanism went past it (the latch after the door has swung open) does not throw
/// the mechanism back.
const GATE_BAND: f64 = 0.1;

/// Velocity noise per unit of position noise, in 1/s: encoder-derived velocities are filtered
/// on a real arm, so their noise is far below position noise divided by the period.
const VELOCITY_NOISE_PER_S: f64 = 10.0;

/// The angle vector a rotational spring acts on: 2 sin(θ/2) u for a rotation by θ about u.
/// It equals the rotation vector θ u to within θ³/24 and needs no arctangent, which matters
/// in the substep loop; springs with large rotations (slot coordinates) use the exact form.
fn spring_angle(q: &Quat) -> Vec3 {
    let q = q.quaternion();
    let s = if q.w < 0.0 { -2.0 } else { 2.0 };
    q.imag() * s
}

#[derive(Clone, Debug)]
struct Body {
    p: Vec3,
    v: Vec3,
    q: Quat,
    w: Vec3,
    mass: f64,
    inertia: Vec3,
}

impl Body {
    fn at(pose: &Pose, mass: f64, inertia: [f64; 3]) -> Body {
        Body {
            p: pose.position_m,
            v: Vec3::zeros(),
            q: pose.orientation,
            w: Vec3::zeros(),
            mass,
            inertia: Vec3::from(inertia),
        }
    }

    fn pose(&self) -> Pose {
        Pose {
            position_m: self.p,
            orientation: self.q,
        }
    }

    fn integrate_pose(&mut self, h: f64) {
        self.p += self.v * h;
        // q̇ = ½ ω ⊗ q, first order and renormalised: per substep |ω h| is far below 1e-2 rad
        // here, so the error (of order |ω h|²) is below the sensors' noise, and it saves the
        // sine and cosine of the exponential map.
        let half = self.w * (0.5 * h);
        let dq = Quaternion::new(0.0, half.x, half.y, half.z) * self.q.into_inner();
        self.q = Quat::new_normalize(self.q.into_inner() + dq);
    }

    fn is_finite(&self) -> bool {
        // One array, which the compiler unrolls, instead of a chain of iterators.
        let (p, v, w, q) = (&self.p, &self.v, &self.w, &self.q.coords);
        [
            p.x, p.y, p.z, v.x, v.y, v.z, w.x, w.y, w.z, q.x, q.y, q.z, q.w,
        ]
        .iter()
        .fold(true, |all, x| all & x.is_finite())
    }
}

/// A peg in a slot.
#[derive(Clone, Debug)]
struct SlotHeld {
    geom: SlotGeometry,
    body: Body,
    /// Rest pose of the hold springs (the world's start pose).
    rest: Pose,
    wall: WallDef,
    hold: HoldDef,
    springs: Vec<SlotSpringDef>,
    /// Which of the six coordinates is slot coordinate i (or `None`: held).
    slot_of: [Option<usize>; 6],
    /// Slot point and velocity after the last substep.
    s: SlotVec,
    penetration_m: f64,
    /// What the last contact query found (the nearest tube and how clear it was of the
    /// others), so that the next one usually looks at that tube alone.
    contact_cache: ContactCache,
}

/// The grip of a joint chain.
#[derive(Clone, Debug)]
struct ChainHeld {
    chain: Chain,
    q: [f64; MAX_JOINTS],
    qd: [f64; MAX_JOINTS],
    kin: ChainKinematics<MAX_JOINTS>,
}

#[derive(Clone, Debug)]
enum Held {
    Slot(Box<SlotHeld>),
    Chain(Box<ChainHeld>),
}

/// The ground-truth state of a simulation, for tests, `world check` and recordings only.
/// Nothing above `world::` may use it to decide anything.
#[derive(Clone, Debug, PartialEq)]
pub struct TrueState {
    /// True TCP pose.
    pub tcp: Pose,
    /// True pose of the held object (peg or grip).
    pub held: Pose,
    /// Slot coordinates of the peg in coordinate units (m or rad); empty for chains.
    pub slot: Vec<f64>,
    /// Joint values (rad or m); empty for slots.
    pub joints: Vec<f64>,
    /// Open/closed state of each gate.
    pub gates_open: Vec<bool>,
    /// Current wall penetration in m.
    pub penetration_m: f64,
}

/// A simulated world implementing [`Plant`].
#[derive(Clone, Debug)]
pub struct Sim {
    name: String,
    control_period_s: f64,
    substeps: usize,
    h: f64,
    max_penetration_m: f64,
    max_speed_m_per_s: f64,
    robot_def: RobotDef,
    grasp: GraspDef,
    noise: NoiseDef,
    start: Pose,
    robot: Body,
    held: Held,
    initial_held: Held,
    gates: Vec<Gate>,
    goal: Condition,
    rng: NoiseRng,
    time_s: f64,
    last: Measurement,
    /// The grasp wrench of the current state: each substep starts from it and the measurement
    /// reads it, so it is computed once per substep.
    grasp_now: Wrench,
    max_penetration_seen_m: f64,
}

impl Sim {
    /// Build a simulation of `def` (validated by [`crate::world::parse_world`]) whose sensor
    /// noise and per-episode draws come from `seed`.
    pub fn new(def: &WorldDef, seed: u64) -> Sim {
        let start_def = pose_from_def(&def.start);
        let (held, start) = match &def.mechanism {
            MechanismDef::Slot(slot) => {
                let geom = SlotGeometry::new(slot, def.sim.max_penetration_m);
                let mut slot_of = [None; 6];
                for (i, c) in geom.coords().iter().enumerate() {
                    slot_of[c.index()] = Some(i);
                }
                let mut held = SlotHeld {
                    body: Body::at(
                        &start_def,
                        def.grasp.object_mass_kg,
                        def.grasp.object_inertia_kg_m2,
                    ),
                    geom,
                    rest: start_def,
                    wall: slot.wall.clone(),
                    hold: slot.hold.clone(),
                    springs: slot.springs.clone(),
                    slot_of,
                    s: [0.0; MAX_SLOT_DIMS],
                    penetration_m: 0.0,
                    contact_cache: ContactCache::default(),
                };
                held.s = held.slot_point();
                (Held::Slot(Box::new(held)), start_def)
            }
            MechanismDef::Chain(chain_def) => {
                let chain = Chain::new(chain_def);
                let mut q = [0.0; MAX_JOINTS];
                for (i, j) in chain.joints.iter().enumerate() {
                    q[i] = j.initial;
                }
                let kin = chain.kinematics(&q);
                let grip = kin.grip;
                (
                    Held::Chain(Box::new(ChainHeld {
                        chain,
                        q,
                        qd: [0.0; MAX_JOINTS],
                        kin,
                    })),
                    grip,
                )
            }
        };
        let scale = match &held {
            Held::Slot(s) => *s.geom.scale(),
            Held::Chain(_) => [1.0; MAX_SLOT_DIMS],
        };
        let dt = def.sim.control_period_s;
        let substeps = ((dt / def.sim.max_substep_s).ceil() as usize).max(1);
        let mut sim = Sim {
            name: def.name.clone(),
            control_period_s: dt,
            substeps,
            h: dt / substeps as f64,
            max_penetration_m: def.sim.max_penetration_m,
            max_speed_m_per_s: def.sim.max_speed_m_per_s,
            robot_def: def.robot.clone(),
            grasp: def.grasp.clone(),
            noise: def.noise.clone(),
            start,
            robot: Body::at(&start, def.robot.mass_kg, def.robot.inertia_kg_m2),
            initial_held: held.clone(),
            held,
            gates: def.gates.iter().map(|g| Gate::new(g, &scale)).collect(),
            goal: Condition::new(&def.goal, &scale),
            rng: NoiseRng::seed_from_u64(seed),
            time_s: 0.0,
            last: Measurement::default(),
            grasp_now: Wrench::ZERO,
            max_penetration_seen_m: 0.0,
        };
        sim.begin_episode();
        sim
    }

    /// The world's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of integration substeps per control period.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Move the start of the following episodes to `position_m` (a slot world's peg and TCP;
    /// the held coordinates stay at the world's start values). The current episode restarts.
    /// Does nothing for chain worlds, whose start is the mechanism's initial configuration.
    pub fn set_start_position(&mut self, position_m: Vec3) {
        if let Held::Slot(s) = &mut self.initial_held {
            let pose = Pose {
                position_m,
                orientation: s.rest.orientation,
            };
            s.body = Body::at(&pose, s.body.mass, s.body.inertia.into());
            s.s = s.slot_point();
            self.start = pose;
        }
        self.begin_episode();
    }

    /// The start pose of an episode.
    pub fn start_pose(&self) -> Pose {
        self.start
    }

    /// The deepest wall penetration seen since the simulation was built, in m.
    pub fn max_penetration_seen_m(&self) -> f64 {
        self.max_penetration_seen_m
    }

    /// Ground truth, for tests and recordings only.
    pub fn true_state(&self) -> TrueState {
        let (held, slot, joints, penetration_m) = match &self.held {
            Held::Slot(s) => {
                let scale = s.geom.scale();
                let slot = (0..s.geom.dims()).map(|i| s.s[i] / scale[i]).collect();
                (s.body.pose(), slot, Vec::new(), s.penetration_m)
            }
            Held::Chain(c) => (
                c.kin.grip,
                Vec::new(),
                c.q[..c.chain.joints.len()].to_vec(),
                0.0,
            ),
        };
        TrueState {
            tcp: self.robot.pose(),
            held,
            slot,
            joints,
            gates_open: self.gates.iter().map(|g| g.open).collect(),
            penetration_m,
        }
    }

    fn begin_episode(&mut self) {
        self.held = self.initial_held.clone();
        self.robot = Body::at(
            &self.start,
            self.robot_def.mass_kg,
            self.robot_def.inertia_kg_m2,
        );
        self.time_s = 0.0;
        self.grasp_now = self.grasp_wrench();
        for g in &mut self.gates {
            g.open_when.reset(&mut self.rng);
        }
        self.goal.reset(&mut self.rng);
        let goal = self.update_conditions();
        self.last = self.measure(Wrench::ZERO, goal);
    }

    /// Evaluate the gates and the goal on the current state; returns whether the goal holds.
    fn update_conditions(&mut self) -> bool {
        let (slot, joints): (SlotVec, &[f64]) = match &self.held {
            Held::Slot(s) => (s.s, &[]),
            Held::Chain(c) => ([0.0; MAX_SLOT_DIMS], &c.q[..c.chain.joints.len()]),
        };
        let state = MechState {
            slot: &slot,
            joints,
        };
        for g in &mut self.gates {
            g.open = g.open_when.update(&state);
        }
        self.goal.update(&state)
    }

    /// The grasp wrench acting on the held object (its negative acts on the TCP).
    fn grasp_wrench(&self) -> Wrench {
        let (held_pose, held_twist) = match &self.held {
            Held::Slot(s) => (s.body.pose(), (s.body.v, s.body.w)),
            Held::Chain(c) => (c.kin.grip, c.grip_twist()),
        };
        let g = &self.grasp;
        let e_p = self.robot.p - held_pose.position_m;
        let e_r = spring_angle(&(self.robot.q * held_pose.orientation.inverse()));
        Wrench {
            force_n: e_p * g.stiffness_n_per_m
                + (self.robot.v - held_twist.0) * g.damping_n_s_per_m,
            torque_nm: e_r * g.stiffness_nm_per_rad
                + (self.robot.w - held_twist.1) * g.damping_nm_s_per_rad,
        }
    }

    fn substep(&mut self, command: &Wrench) {
        let h = self.h;
        let w = self.grasp_now;
        let r = &mut self.robot;
        let d = &self.robot_def;
        r.v += (command.force_n - w.force_n - r.v * d.damping_n_s_per_m) * (h / r.mass);
        let tau = command.torque_nm - w.torque_nm - r.w * d.damping_nm_s_per_rad;
        r.w += tau.component_div(&r.inertia) * h;
        r.integrate_pose(h);
        match &mut self.held {
            Held::Slot(s) => s.substep(&w, &self.gates, h),
            Held::Chain(c) => c.substep(&w, &self.gates, h),
        }
        self.grasp_now = self.grasp_wrench();
    }

    fn measure(&mut self, grasp_on_held: Wrench, goal_reached: bool) -> Measurement {
        let n = &self.noise;
        let mut gauss3 = |sigma: f64| {
            if sigma > 0.0 {
                let rng = &mut self.rng;
                Vec3::new(
                    rng.sample(StandardNormal),
                    rng.sample(StandardNormal),
                    rng.sample(StandardNormal),
                ) * sigma
            } else {
                Vec3::zeros()
            }
        };
        let dp = gauss3(n.position_m);
        let dr = gauss3(n.orientation_rad);
        let dv = gauss3(n.position_m * VELOCITY_NOISE_PER_S);
        let dw = gauss3(n.orientation_rad * VELOCITY_NOISE_PER_S);
        let df = gauss3(n.force_n);
        let dt = gauss3(n.torque_nm);
        Measurement {
            time_s: self.time_s,
            pose: Pose {
                position_m: self.robot.p + dp,
                // A rotation by the noise angle vector dr, to first order (|dr| ~ 1e-4 rad).
                orientation: Quat::new_normalize(
                    self.robot.q.into_inner()
                        + Quaternion::new(0.0, 0.5 * dr.x, 0.5 * dr.y, 0.5 * dr.z)
                            * self.robot.q.into_inner(),
                ),
            },
            twist: Twist {
                linear_m_per_s: self.robot.v + dv,
                angular_rad_per_s: self.robot.w + dw,
            },
            wrench: Wrench {
                force_n: -grasp_on_held.force_n + df,
                torque_nm: -grasp_on_held.torque_nm + dt,
            },
            goal_reached,
        }
    }

    fn check(&mut self) -> Result<(), PlantError> {
        let finite = self.robot.is_finite()
            && match &self.held {
                Held::Slot(s) => s.body.is_finite(),
                Held::Chain(c) => c.q.iter().chain(c.qd.iter()).all(|x| x.is_finite()),
            };
        if !finite {
            return Err(PlantError::NonFinite {
                time_s: self.time_s,
            });
        }
        let speed = self.robot.v.norm();
        if speed > self.max_speed_m_per_s {
            return Err(PlantError::Runaway {
                time_s: self.time_s,
                speed_m_per_s: speed,
                limit_m_per_s: self.max_speed_m_per_s,
            });
        }
        if let Held::Slot(s) = &self.held {
            self.max_penetration_seen_m = self.max_penetration_seen_m.max(s.penetration_m);
            if s.penetration_m > self.max_penetration_m {
                return Err(PlantError::Penetration {
                    time_s: self.time_s,
                    penetration_m: s.penetration_m,
                    limit_m: self.max_penetration_m,
                });
            }
        }
        Ok(())
    }
}

impl Plant for Sim {
    fn step(&mut self, command: &Wrench) -> Result<Measurement, PlantError> {
        if !command.is_finite() {
            return Err(PlantError::NonFiniteCommand {
                force_n: command.force_n.into(),
                torque_nm: command.torque_nm.into(),
            });
        }
        for _ in 0..self.substeps {
            self.substep(command);
        }
        self.time_s += self.control_period_s;
        self.check()?;
        let goal = self.update_conditions();
        self.last = self.measure(self.grasp_now, goal);
        Ok(self.last)
    }

    fn measurement(&self) -> Measurement {
        self.last
    }

    fn control_period_s(&self) -> f64 {
        self.control_period_s
    }

    fn reset(&mut self) -> Result<Measurement, PlantError> {
        self.begin_episode();
        Ok(self.last)
    }
}

impl SlotHeld {
    /// Slot coordinates of the peg, in slot metres.
    fn slot_point(&self) -> SlotVec {
        // Rotational slot coordinates are absolute angles, as the world file writes them.
        let r = if self.geom.coords().iter().any(|c| c.is_rotation()) {
            rotation_vector(&self.body.q)
        } else {
            Vec3::zeros()
        };
        let scale = self.geom.scale();
        let mut s = [0.0; MAX_SLOT_DIMS];
        for (i, c) in self.geom.coords().iter().enumerate() {
            let k = c.index();
            s[i] = scale[i] * if k < 3 { self.body.p[k] } else { r[k - 3] };
        }
        s
    }

    /// Slot velocity for body velocities `v`, `w`.
    fn slot_velocity(&self, v: &Vec3, w: &Vec3) -> SlotVec {
        let scale = self.geom.scale();
        let mut sd = [0.0; MAX_SLOT_DIMS];
        for (i, c) in self.geom.coords().iter().enumerate() {
            let k = c.index();
            sd[i] = scale[i] * if k < 3 { v[k] } else { w[k - 3] };
        }
        sd
    }

    /// Add a slot-space force to a world force and torque (a rotational coordinate's force
    /// acts on its lever: τ = F · lever).
    fn add_slot_force(&self, fs: &SlotVec, f: &mut Vec3, tau: &mut Vec3) {
        let scale = self.geom.scale();
        for (i, c) in self.geom.coords().iter().enumerate() {
            let k = c.index();
            if k < 3 {
                f[k] += fs[i];
            } else {
                tau[k - 3] += fs[i] * scale[i];
            }
        }
    }

    fn substep(&mut self, grasp: &Wrench, gates: &[Gate], h: f64) {
        let mut f = grasp.force_n;
        let mut tau = grasp.torque_nm;
        let b = &self.body;
        // Stiff springs hold the coordinates the slot does not span (a peg in a groove).
        let r = spring_angle(&(b.q * self.rest.orientation.inverse()));
        for c in Coord::ALL {
            if self.slot_of[c.index()].is_some() {
                continue;
            }
            let k = c.index();
            if k < 3 {
                f[k] += -self.hold.stiffness_n_per_m * (b.p[k] - self.rest.position_m[k])
                    - self.hold.damping_n_s_per_m * b.v[k];
            } else {
                tau[k - 3] += -self.hold.stiffness_nm_per_rad * r[k - 3]
                    - self.hold.damping_nm_s_per_rad * b.w[k - 3];
            }
        }
        self.s = self.slot_point();
        let s = self.s;
        let sd = self.slot_velocity(&b.v, &b.w);
        let scale = *self.geom.scale();
        let mut fs = [0.0; MAX_SLOT_DIMS];
        for sp in &self.springs {
            let within = |coord: usize, centre: f64, half_width: f64| {
                (s[coord] / scale[coord] - centre).abs() <= half_width
            };
            if within(sp.band_coord, sp.band_centre, sp.band_half_width)
                && sp
                    .also_within
                    .iter()
                    .all(|b| within(b.coord, b.centre, b.half_width))
            {
                fs[sp.coord] -= sp.stiffness_n_per_m * (s[sp.coord] - sp.rest * scale[sp.coord]);
            }
        }
        // Wall contact: penalty along the outward normal, damped, never pulling.
        let contact = self.geom.contact_cached(&s, &mut self.contact_cache);
        self.penetration_m = contact.penetration_m;
        let mut normal_force = 0.0;
        let n = contact.normal;
        if contact.penetration_m > 0.0 {
            let vn: f64 = (0..MAX_SLOT_DIMS).map(|k| sd[k] * n[k]).sum();
            normal_force = (self.wall.stiffness_n_per_m * contact.penetration_m
                + self.wall.damping_n_s_per_m * vn)
                .max(0.0);
            for k in 0..MAX_SLOT_DIMS {
                fs[k] -= normal_force * n[k];
            }
        }
        // Closed barriers: a penalty slab on the blocked side.
        for g in gates.iter().filter(|g| !g.open) {
            if let Block::Barrier {
                at,
                normal,
                radius_m,
            } = &g.block
            {
                let rel = [s[0] - at[0], s[1] - at[1], s[2] - at[2]];
                let depth: f64 = (0..MAX_SLOT_DIMS).map(|k| rel[k] * normal[k]).sum();
                let lateral2: f64 = (0..MAX_SLOT_DIMS)
                    .map(|k| (rel[k] - depth * normal[k]).powi(2))
                    .sum();
                if depth > 0.0 && depth < *radius_m && lateral2 < radius_m * radius_m {
                    let vn: f64 = (0..MAX_SLOT_DIMS).map(|k| sd[k] * normal[k]).sum();
                    let fb = (self.wall.stiffness_n_per_m * depth
                        + self.wall.damping_n_s_per_m * vn)
                        .max(0.0);
                    for k in 0..MAX_SLOT_DIMS {
                        fs[k] -= fb * normal[k];
                    }
                    self.penetration_m = self.penetration_m.max(depth);
                }
            }
        }
        self.add_slot_force(&fs, &mut f, &mut tau);
        let b = &mut self.body;
        b.v += f * (h / b.mass);
        b.w += tau.component_div(&b.inertia) * h;
        // Coulomb friction as an impulse that may stop the sliding but never reverse it.
        if normal_force > 0.0 && self.wall.friction > 0.0 {
            let sd = {
                let scale = self.geom.scale();
                let mut sd = [0.0; MAX_SLOT_DIMS];
                for (i, c) in self.geom.coords().iter().enumerate() {
                    let k = c.index();
                    sd[i] = scale[i] * if k < 3 { b.v[k] } else { b.w[k - 3] };
                }
                sd
            };
            let vn: f64 = (0..MAX_SLOT_DIMS).map(|k| sd[k] * n[k]).sum();
            let vt = [sd[0] - vn * n[0], sd[1] - vn * n[1], sd[2] - vn * n[2]];
            let speed = (vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]).sqrt();
            if speed > 1e-12 {
                // Effective inverse mass along the sliding direction in slot space.
                let mut inv_m = 0.0;
                let mut inv = [0.0; MAX_SLOT_DIMS];
                for (i, c) in self.geom.coords().iter().enumerate() {
                    let k = c.index();
                    let sc = self.geom.scale()[i];
                    inv[i] = if k < 3 {
                        1.0 / b.mass
                    } else {
                        sc * sc / b.inertia[k - 3]
                    };
                    inv_m += (vt[i] / speed).powi(2) * inv[i];
                }
                let impulse = (self.wall.friction * normal_force * h).min(speed / inv_m);
                for (i, c) in self.geom.coords().iter().enumerate() {
                    let k = c.index();
                    let dsd = -impulse * (vt[i] / speed) * inv[i];
                    if k < 3 {
                        b.v[k] += dsd;
                    } else {
                        b.w[k - 3] += dsd / self.geom.scale()[i];
                    }
                }
            }
        }
        b.integrate_pose(h);
    }
}

impl ChainHeld {
    fn grip_twist(&self) -> (Vec3, Vec3) {
        let mut v = Vec3::zeros();
        let mut w = Vec3::zeros();
        for i in 0..self.chain.joints.len() {
            v += self.kin.jac_linear[i] * self.qd[i];
            w += self.kin.jac_angular[i] * self.qd[i];
        }
        (v, w)
    }

    fn substep(&mut self, grasp: &Wrench, gates: &[Gate], h: f64) {
        for (i, j) in self.chain.joints.iter().enumerate() {
            let (q, qd) = (self.q[i], self.qd[i]);
            // Generalised force of the grasp wrench on joint i: Jᵀ W.
            let mut tau = self.kin.jac_linear[i].dot(&grasp.force_n)
                + self.kin.jac_angular[i].dot(&grasp.torque_nm);
            tau += -j.spring_stiffness * (q - j.spring_rest) - j.damping * qd + j.detent_torque(q);
            let limit_damping = 2.0 * (j.limit_stiffness * j.inertia).sqrt();
            let mut lower = j.min;
            let mut upper = j.max;
            for g in gates.iter().filter(|g| !g.open) {
                match g.block {
                    Block::JointMax(k, v) if k == i && q < v + GATE_BAND => upper = upper.min(v),
                    Block::JointMin(k, v) if k == i && q > v - GATE_BAND => lower = lower.max(v),
                    _ => {}
                }
            }
            if q < lower {
                tau += j.limit_stiffness * (lower - q) - limit_damping * qd.min(0.0);
            } else if q > upper {
                tau += j.limit_stiffness * (upper - q) - limit_damping * qd.max(0.0);
            }
            let mut qd_new = qd + tau / j.inertia * h;
            // Coulomb friction: slows the joint by at most friction·h/I, never reverses it.
            let dv = j.friction * h / j.inertia;
            qd_new = if qd_new.abs() <= dv {
                0.0
            } else {
                qd_new - dv * qd_new.signum()
            };
            self.qd[i] = qd_new;
            self.q[i] = q + qd_new * h;
        }
        self.kin = self.chain.kinematics(&self.q);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::planar_slot_world;

    fn push(x: f64, y: f64) -> Wrench {
        Wrench {
            force_n: Vec3::new(x, y, 0.0),
            torque_nm: Vec3::zeros(),
        }
    }

    fn corridor() -> Sim {
        let mut def = planar_slot_world(
            "corridor",
            &[[0.0, 0.0], [0.3, 0.0]],
            &[(0, 1)],
            [0.0, 0.0],
            [0.3, 0.0],
        );
        def.noise = NoiseDef {
            position_m: 0.0,
            orientation_rad: 0.0,
            force_n: 0.0,
            torque_nm: 0.0,
        };
        Sim::new(&def, 1)
    }

    #[test]
    fn a_push_into_the_wall_is_held_by_the_wall_and_read_by_the_sensor() {
        let mut sim = corridor();
        // 10 N into the +y wall: at rest the peg penetrates F/k = 0.2 mm and the F/T sensor
        // reads the wall's reaction, −10 N along y, on the TCP.
        let mut m = sim.measurement();
        for _ in 0..3000 {
            m = sim.step(&push(0.0, 10.0)).unwrap();
        }
        let t = sim.true_state();
        assert!(
            (t.penetration_m - 10.0 / 50_000.0).abs() < 2e-6,
            "{}",
            t.penetration_m
        );
        assert!((m.wrench.force_n.y + 10.0).abs() < 0.05, "{:?}", m.wrench);
        // The grasp spring deflects by F/k_g = 0.5 mm: the TCP is further in than the peg.
        assert!((t.tcp.position_m.y - t.held.position_m.y - 10.0 / 20_000.0).abs() < 2e-6);
    }

    #[test]
    fn friction_holds_below_and_slides_above_the_coulomb_limit() {
        // Pressed into the wall with 10 N (friction limit 1.5 N), a 1 N push along the
        // corridor does not move the peg; a 3 N push does.
        let mut sim = corridor();
        for _ in 0..1000 {
            sim.step(&push(0.0, 10.0)).unwrap();
        }
        let x0 = sim.true_state().held.position_m.x;
        for _ in 0..1000 {
            sim.step(&push(1.0, 10.0)).unwrap();
        }
        let stuck = sim.true_state().held.position_m.x - x0;
        // The grasp spring stretches (1 N / 20 000 N/m) but the peg stays.
        assert!(stuck.abs() < 1e-5, "moved {stuck}");
        for _ in 0..300 {
            sim.step(&push(3.0, 10.0)).unwrap();
        }
        let slid = sim.true_state().held.position_m.x - x0;
        assert!(slid > 0.01, "slid {slid}");
    }

    #[test]
    fn the_end_wall_stops_a_push_along_the_corridor() {
        let mut sim = corridor();
        for _ in 0..4000 {
            sim.step(&push(5.0, 0.0)).unwrap();
        }
        let x = sim.true_state().held.position_m.x;
        // Square end: the free region ends `clearance` past the end point.
        assert!((x - 0.325 - 5.0 / 50_000.0).abs() < 1e-4, "{x}");
    }

    #[test]
    fn non_finite_commands_and_runaway_are_errors() {
        let mut sim = corridor();
        assert!(matches!(
            sim.step(&push(f64::NAN, 0.0)),
            Err(PlantError::NonFiniteCommand { .. })
        ));
        // 600 N into a 50 000 N/m wall would sink 12 mm, past the 10 mm bound.
        let mut sim = corridor();
        let err = (0..100_000).find_map(|_| sim.step(&push(0.0, 600.0)).err());
        assert!(
            matches!(err, Some(PlantError::Penetration { .. })),
            "{err:?}"
        );
        // 5000 N along the corridor accelerates the TCP past 10 m/s before the end wall.
        let mut sim = corridor();
        let err = (0..100_000).find_map(|_| sim.step(&push(5000.0, 0.0)).err());
        assert!(matches!(err, Some(PlantError::Runaway { .. })), "{err:?}");
    }

    #[test]
    fn same_seed_same_measurements() {
        let def = planar_slot_world(
            "c",
            &[[0.0, 0.0], [0.3, 0.0]],
            &[(0, 1)],
            [0.0, 0.0],
            [0.3, 0.0],
        );
        let run = |seed| {
            let mut sim = Sim::new(&def, seed);
            (0..200)
                .map(|_| sim.step(&push(1.0, 1.0)).unwrap())
                .collect::<Vec<_>>()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }
}

#[cfg(test)]
mod door_tests {
    use super::*;
    use crate::world::schema::*;

    /// A door leaf (hinge about −z, so positive angles swing it towards −y) with a lever
    /// handle that rotates about the door normal; the grip sits 0.12 m from the pivot.
    fn door(unlocked_chance: f64) -> WorldDef {
        let pose = |p: [f64; 3]| PoseDef {
            position_m: p,
            rpy_rad: [0.0; 3],
        };
        let joint = |name: &str, origin, axis, min, max, inertia, spring, friction| JointDef {
            name: String::from(name),
            kind: JointKind::Revolute,
            origin,
            axis,
            min,
            max,
            initial: 0.0,
            inertia,
            spring_stiffness: spring,
            spring_rest: 0.0,
            damping: 0.2,
            friction,
            limit_stiffness: 2000.0,
            detents: vec![],
        };
        let mut def = crate::world::planar_slot_world(
            "door",
            &[[0.0, 0.0], [1.0, 0.0]],
            &[(0, 1)],
            [0.0, 0.0],
            [1.0, 0.0],
        );
        def.mechanism = MechanismDef::Chain(ChainDef {
            joints: vec![
                joint(
                    "leaf",
                    pose([0.0; 3]),
                    [0.0, 0.0, -1.0],
                    0.0,
                    1.6,
                    2.0,
                    0.0,
                    0.5,
                ),
                joint(
                    "handle",
                    pose([0.7, -0.05, 1.0]),
                    [0.0, 1.0, 0.0],
                    -0.8,
                    0.6,
                    0.002,
                    1.0,
                    0.02,
                ),
            ],
            grip_in_last: pose([-0.12, 0.0, 0.0]),
        });
        def.gates = vec![
            GateDef {
                name: "latch".into(),
                block: BlockDef::JointMax {
                    joint: 0,
                    value: 0.01,
                },
                open_when: ConditionDef::JointBelow {
                    joint: 1,
                    value: -0.5,
                },
            },
            GateDef {
                name: "lock".into(),
                block: BlockDef::JointMin {
                    joint: 1,
                    value: -0.05,
                },
                open_when: ConditionDef::Any(vec![
                    ConditionDef::Chance(unlocked_chance),
                    ConditionDef::Ever(Box::new(ConditionDef::JointAbove {
                        joint: 1,
                        value: 0.45,
                    })),
                ]),
            },
        ];
        def.goal = ConditionDef::JointAbove {
            joint: 0,
            value: 1.0,
        };
        def
    }

    fn hold(sim: &mut Sim, f: [f64; 3], steps: usize) -> Measurement {
        let w = Wrench {
            force_n: Vec3::from(f),
            torque_nm: Vec3::zeros(),
        };
        let mut m = sim.measurement();
        for _ in 0..steps {
            m = sim.step(&w).unwrap();
        }
        m
    }

    #[test]
    fn a_locked_door_opens_only_after_the_hook_was_turned_up() {
        let mut sim = Sim::new(&door(0.0), 3);
        // Locked: the handle will not go down, so the latch holds the leaf shut.
        hold(&mut sim, [0.0, 0.0, -15.0], 1500);
        let q = sim.true_state().joints;
        assert!(q[1] > -0.06, "handle pressed to {}", q[1]);
        hold(&mut sim, [0.0, -20.0, -15.0], 1500);
        assert!(
            sim.true_state().joints[0] < 0.03,
            "leaf at {}",
            sim.true_state().joints[0]
        );
        // Turn the hook: lift the handle to its top, then let it spring back.
        hold(&mut sim, [0.0, 0.0, 15.0], 1500);
        assert!(sim.true_state().joints[1] > 0.45);
        hold(&mut sim, [0.0, 0.0, 0.0], 1500);
        // Now the handle goes down, the latch frees the leaf and pulling opens the door.
        hold(&mut sim, [0.0, 0.0, -15.0], 1500);
        assert!(
            sim.true_state().joints[1] < -0.5,
            "handle at {}",
            sim.true_state().joints[1]
        );
        let m = hold(&mut sim, [0.0, -20.0, -15.0], 6000);
        let q = sim.true_state().joints;
        assert!(q[0] > 1.0 && m.goal_reached, "leaf at {}", q[0]);
    }

    #[test]
    fn an_unlocked_door_opens_with_press_and_pull() {
        let mut sim = Sim::new(&door(1.0), 3);
        hold(&mut sim, [0.0, 0.0, -15.0], 1500);
        let m = hold(&mut sim, [0.0, -20.0, -15.0], 6000);
        assert!(m.goal_reached, "leaf at {}", sim.true_state().joints[0]);
    }
}
