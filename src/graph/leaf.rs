//! Leaf-skill edges: skills that constraint following cannot find, trained on the world and
//! added to a discovered task graph; and their execution as edges.
//!
//! Some contact skills are not a path along a constraint: how hard to press a lever handle
//! and pull a door that a door closer holds shut (Kalakrishnan et al. 2011), how hard to
//! press a knife through a vegetable (Padalkar et al. 2020). A world file names them
//! (`explore.leaves`, each a skill file); [`train_leaf_edges`] trains each one with its own
//! learner (PoWER, PI²; [`crate::skills::train_on`]) on plants of the world, executes the
//! learned skill once more without exploration, and adds it to the graph as an edge from the
//! start node to the node where that execution ended — an existing node if the measured pose
//! matches one, else a new node, a target if the plant's goal signal was on. Q(λ) then
//! learns walks through the whole graph as usual, and [`execute_edge`](super::execute_edge)
//! executes a leaf edge through [`Primitive`].
//!
//! A leaf skill learns from the world's start state (every roll-out begins with
//! [`Plant::reset`]), so its edge leaves the start node. Like everything in `graph::`, this
//! sees the world only through [`Plant`]: the caller builds the plants (`Sim::new`).
//!
//! ```no_run
//! use contex::graph::train_leaf_edges;
//! # fn demo(graph: &mut contex::graph::TaskGraph, world: &contex::world::schema::WorldDef)
//! # -> Result<(), contex::graph::LeafError> {
//! use rand::SeedableRng;
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
//! let reports = train_leaf_edges(
//!     graph,
//!     &world.explore.leaves,
//!     |seed| contex::world::Sim::new(world, seed),
//!     world.explore.node_tolerance_m,
//!     &mut rng,
//!     &mut |_, _| {},
//! )?;
//! # Ok(()) }
//! ```
//!
//! # References
//! - M. Kalakrishnan, L. Righetti, P. Pastor, S. Schaal (2011). Learning force control policies
//!   for compliant manipulation. IROS.
//! - A. Padalkar, M. Nieuwenhuisen, S. Schneider, D. Schulz (2020). Learning to close the gap:
//!   combining task frame formalism and reinforcement learning for compliant vegetable
//!   cutting. ICINCO.

use rand::RngCore;
use serde::Serialize;

use crate::math::{Pose, Vec3, Wrench};
use crate::skills::{
    train_on, EpisodeReport, Primitive, PrimitiveError, SkillFile, SkillFileError, SkillTask,
    TrainError,
};
use crate::spec::{Coord, Direction, Probe};
use crate::world::schema::LeafDef;
use crate::world::{Measurement, Plant, PlantError};

use super::edge::{EdgePrimitive, TaskEdge};
use super::error::GraphError;
use super::execute::{recognise_node, EdgeRun, ExecuteConfig, ExecuteError, ExecutionEnd};
use super::ids::{EdgeId, NodeId};
use super::node::{pose_distance_m, NodeState, SearchTable};
use super::task_graph::TaskGraph;

/// Why the leaf skills of a world could not be trained or added.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LeafError {
    /// The skill file named by `explore.leaves[index].skill` is unknown or invalid.
    #[error("explore.leaves[{index}].skill `{skill}`: {problem}")]
    Skill {
        /// Index into `explore.leaves`.
        index: usize,
        /// The name or path given.
        skill: String,
        /// What is wrong with it.
        problem: Box<SkillFileError>,
    },
    /// Training failed.
    #[error("training leaf skill `{skill}`: {problem}")]
    Train {
        /// The skill's name.
        skill: String,
        /// What failed.
        problem: Box<TrainError>,
    },
    /// Executing the learned skill failed.
    #[error("executing leaf skill `{skill}`: {problem}")]
    Execute {
        /// The skill's name.
        skill: String,
        /// What failed.
        problem: Box<PrimitiveError>,
    },
    /// The plant does not start at the graph's start node, where a leaf edge begins.
    #[error("leaf skill `{skill}`: the plant starts {distance_m:.3} m from the graph's start node (tolerance {tolerance_m} m)")]
    NotAtStart {
        /// The skill's name.
        skill: String,
        /// Distance of the plant's start pose from the start node (lever metric), in m.
        distance_m: f64,
        /// The node tolerance, in m.
        tolerance_m: f64,
    },
    /// The graph refused the node or edge.
    #[error(transparent)]
    Graph(#[from] GraphError),
    /// The plant failed.
    #[error(transparent)]
    Plant(#[from] PlantError),
}

/// What training one leaf skill did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LeafReport {
    /// The skill's name.
    pub skill: String,
    /// The learner (`PoWER`, `REINFORCE`, `PI²`).
    pub learner: &'static str,
    /// The edge added.
    pub edge: u32,
    /// Its tail (the start node).
    pub from: u32,
    /// Its head.
    pub to: u32,
    /// `true` if the head is a new node of the graph.
    pub new_node: bool,
    /// Roll-outs used for learning.
    pub trials: usize,
    /// `"cost"` (lower is better) or `"return"` (higher is better).
    pub score: &'static str,
    /// The first update after which the noiseless skill succeeded and kept succeeding.
    pub success_after_update: Option<usize>,
    /// Learning roll-outs up to that update.
    pub success_after_trials: Option<usize>,
    /// The score of the noiseless evaluations after every update (the learning curve).
    pub curve: Vec<f64>,
    /// The learned skill executed once more on a fresh plant: it reached the world's goal.
    pub goal_reached: bool,
    /// … and ran to its own end without a safety stop.
    pub completed: bool,
    /// … its robot time, in s.
    pub duration_s: f64,
    /// … the largest measured force, in N.
    pub max_force_n: f64,
}

/// Train every leaf skill `leaves` names on plants from `plant_for_seed` and add it to
/// `graph` as an edge from the start node (see the module docs). `node_tolerance_m` decides
/// whether the learned skill ends at an existing node; `progress` sees every update of every
/// skill. All randomness (plant seeds, exploration) comes from `rng`.
pub fn train_leaf_edges<P: Plant>(
    graph: &mut TaskGraph,
    leaves: &[LeafDef],
    mut plant_for_seed: impl FnMut(u64) -> P,
    node_tolerance_m: f64,
    rng: &mut dyn RngCore,
    progress: &mut dyn FnMut(&str, &EpisodeReport),
) -> Result<Vec<LeafReport>, LeafError> {
    let mut reports = Vec::with_capacity(leaves.len());
    for (index, leaf) in leaves.iter().enumerate() {
        let skill = SkillFile::resolve(&leaf.skill).map_err(|problem| LeafError::Skill {
            index,
            skill: leaf.skill.clone(),
            problem: Box::new(problem),
        })?;
        let name = skill.name.clone();
        let mut plant = plant_for_seed(rng.next_u64());
        let mut eval_plant = plant_for_seed(rng.next_u64());
        let trained = train_on(&skill, &mut plant, &mut eval_plant, rng, &mut |r| {
            progress(&name, r);
            std::ops::ControlFlow::Continue(())
        })
        .map_err(|problem| LeafError::Train {
            skill: name.clone(),
            problem: Box::new(problem),
        })?;
        let primitive = match trained.learned.task.clone() {
            SkillTask::Tff(t) => EdgePrimitive::Tff(t),
            SkillTask::ForceProfile(f) => EdgePrimitive::ForceProfile(f),
        };
        // Once more, noiseless, on a fresh plant: where does the learned skill end?
        let mut plant = plant_for_seed(rng.next_u64());
        let start = plant.reset()?.pose;
        let from = graph.start();
        let start_node = graph.node(from).map(|n| n.state.pose).unwrap_or(start);
        let lever = graph.config().lever_m;
        let distance_m = pose_distance_m(&start, &start_node, lever);
        if distance_m > node_tolerance_m {
            return Err(LeafError::NotAtStart {
                skill: name,
                distance_m,
                tolerance_m: node_tolerance_m,
            });
        }
        let mut odometer = Odometer::new(&mut plant, ExecuteConfig::default().min_motion_m);
        let out = primitive
            .execute(&mut odometer)
            .map_err(|problem| LeafError::Execute {
                skill: name.clone(),
                problem: Box::new(problem),
            })?;
        let length_m = odometer.length_m;
        let end = out.final_pose;
        let history = graph
            .node(from)
            .map(|n| {
                std::iter::once(n.state.pose)
                    .chain(n.state.history.iter().copied())
                    .take(graph.kappa())
                    .collect::<Vec<Pose>>()
            })
            .unwrap_or_default();
        let existing = graph.find_node(&end, &history, node_tolerance_m);
        let to = match existing {
            Some(n) => n,
            None => graph.add_node(
                NodeState::padded(end, &history, graph.kappa()),
                SearchTable::default(),
            )?,
        };
        if out.goal_reached && out.completed {
            graph.set_target(to, true)?;
        }
        let edge = graph.add_edge(
            from,
            to,
            TaskEdge {
                primitive,
                direction: chord_direction(end.position_m - start.position_m),
                probe: Probe::None,
                length_m,
                duration_s: out.duration_s,
                path: None,
            },
        )?;
        let last_trials = trained.episodes.last().map_or(0, |e| e.trials);
        let success_after_update = trained.success_after();
        reports.push(LeafReport {
            skill: name,
            learner: match skill.learner {
                crate::skills::LearnerSpec::Power { .. } => "PoWER",
                crate::skills::LearnerSpec::Reinforce { .. } => "REINFORCE",
                crate::skills::LearnerSpec::Pi2 { .. } => "PI²",
            },
            edge: edge.0,
            from: from.0,
            to: to.0,
            new_node: existing.is_none(),
            trials: last_trials,
            score: trained.score,
            success_after_update,
            success_after_trials: success_after_update.and_then(|u| {
                trained
                    .episodes
                    .iter()
                    .find(|e| e.episode == u)
                    .map(|e| e.trials)
            }),
            curve: trained.episodes.iter().map(|e| e.greedy).collect(),
            goal_reached: out.goal_reached,
            completed: out.completed,
            duration_s: out.duration_s,
            max_force_n: out.max_force_n,
        });
    }
    Ok(reports)
}

/// The world axis nearest to a displacement (a leaf edge has no search direction; this one
/// labels it in files and pictures).
fn chord_direction(d: Vec3) -> Direction {
    let (coord, v) = [(Coord::X, d.x), (Coord::Y, d.y), (Coord::Z, d.z)]
        .into_iter()
        .fold((Coord::X, 0.0f64), |best, (c, v)| {
            if v.abs() > best.1.abs() {
                (c, v)
            } else {
                best
            }
        });
    Direction {
        coord,
        positive: v >= 0.0,
    }
}

/// Execute a leaf edge (a TFF or force-profile primitive) from wherever the robot is and
/// recognise the node reached: the head when the primitive ran to its end with the plant's
/// goal signal on and the head is a target (a leaf skill ends where its task is done, which
/// a force-controlled door or cut does not pin to a pose), else the head if the measured pose
/// is within the node tolerance of it, else the node that matches the pose and the history
/// (Simonič 2024, Eq. 10), as for a CDMP edge.
pub(crate) fn execute_leaf(
    plant: &mut impl Plant,
    graph: &TaskGraph,
    edge: EdgeId,
    (from, to): (NodeId, NodeId),
    primitive: &EdgePrimitive,
    config: &ExecuteConfig,
) -> Result<EdgeRun, ExecuteError> {
    let mut odometer = Odometer::new(plant, config.min_motion_m);
    let out = primitive.execute(&mut odometer)?;
    let length_m = odometer.length_m;
    let head = graph.node(to).ok_or(ExecuteError::UnknownEdge(edge))?;
    let lever = graph.config().lever_m;
    let reached = if (out.completed && out.goal_reached && head.is_target())
        || pose_distance_m(&out.final_pose, &head.state.pose, lever) <= config.node_tolerance_m
    {
        Some(to)
    } else {
        recognise_node(graph, from, &out.final_pose, config.node_tolerance_m)
    };
    Ok(EdgeRun {
        edge,
        expected: to,
        reached,
        end: if out.completed {
            ExecutionEnd::Settled
        } else if out.stop == "timeout" {
            ExecutionEnd::TimeLimit
        } else {
            ExecutionEnd::Stalled
        },
        final_pose: out.final_pose,
        robot_time_s: out.duration_s,
        length_m,
        goal_signal: out.goal_reached,
    })
}

/// A plant that sums the path length its measurements travel, in steps of at least
/// `min_motion_m` so that sensor noise at rest does not add up (as the CDMP executor does).
struct Odometer<'a, P: ?Sized> {
    plant: &'a mut P,
    counted: Vec3,
    min_motion_m: f64,
    length_m: f64,
}

impl<'a, P: Plant + ?Sized> Odometer<'a, P> {
    fn new(plant: &'a mut P, min_motion_m: f64) -> Self {
        let counted = plant.measurement().pose.position_m;
        Self {
            plant,
            counted,
            min_motion_m,
            length_m: 0.0,
        }
    }
}

impl<P: Plant + ?Sized> Plant for Odometer<'_, P> {
    fn step(&mut self, command: &Wrench) -> Result<Measurement, PlantError> {
        let m = self.plant.step(command)?;
        let moved = (m.pose.position_m - self.counted).norm();
        if moved >= self.min_motion_m {
            self.length_m += moved;
            self.counted = m.pose.position_m;
        }
        Ok(m)
    }
    fn measurement(&self) -> Measurement {
        self.plant.measurement()
    }
    fn control_period_s(&self) -> f64 {
        self.plant.control_period_s()
    }
    fn reset(&mut self) -> Result<Measurement, PlantError> {
        let m = self.plant.reset()?;
        self.counted = m.pose.position_m;
        Ok(m)
    }
}
