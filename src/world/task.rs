//! The goals of a world's tasks (`tasks` in the world file) as the learner checks them:
//! regions of the pose that a graph node's pose can lie in. See [`task_goals`].

use crate::math::Pose;
use crate::world::chain::pose_from_def;
use crate::world::schema::{ConditionDef, MechanismDef, WorldDef};

/// One goal of a task: the poses within `radius_m` of `pose`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalRegion {
    /// The goal pose (`tcp_in_world`).
    pub pose: Pose,
    /// Radius in m; rotations count as arc length on the lever.
    pub radius_m: f64,
    /// Compare positions only (a chain world's goal is a grip position).
    pub position_only: bool,
}

impl GoalRegion {
    /// Whether `pose` lies in the region, rotations measured on a lever of `lever_m`.
    pub fn contains(&self, pose: &Pose, lever_m: f64) -> bool {
        let dp = (pose.position_m - self.pose.position_m).norm();
        let d = if self.position_only {
            dp
        } else {
            let dq = pose.orientation * self.pose.orientation.inverse();
            dp.hypot(lever_m * dq.angle())
        };
        d <= self.radius_m
    }
}

/// Why a task's goals could not be given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TaskGoalError {
    /// The world has no task of that name.
    #[error("world `{world}` has no task `{task}` (its tasks: {known})")]
    UnknownTask {
        /// The world's name.
        world: String,
        /// The task asked for.
        task: String,
        /// The world's task names, comma-separated, or "none".
        known: String,
    },
    /// A goal is not `Near` (a validated world has none).
    #[error(
        "task `{task}` goal {goal}: only Near(point, radius_m) goals can be checked on a pose"
    )]
    NotNear {
        /// The task.
        task: String,
        /// The goal's index.
        goal: usize,
    },
}

/// The goals of task `name` of a validated `world`, in order.
///
/// A slot world's `Near(point, radius_m)` is a point in slot coordinates: its pose is the
/// start pose with the slot coordinates replaced (`SlotDef::pose_of_slot`). A chain world's
/// is the grip's world position.
pub fn task_goals(world: &WorldDef, name: &str) -> Result<Vec<GoalRegion>, TaskGoalError> {
    let Some(task) = world.tasks.iter().find(|t| t.name == name) else {
        let known: Vec<&str> = world.tasks.iter().map(|t| t.name.as_str()).collect();
        return Err(TaskGoalError::UnknownTask {
            world: world.name.clone(),
            task: name.to_string(),
            known: if known.is_empty() {
                "none".to_string()
            } else {
                known.join(", ")
            },
        });
    };
    task.goals
        .iter()
        .enumerate()
        .map(|(k, g)| {
            let ConditionDef::Near { point, radius_m } = g else {
                return Err(TaskGoalError::NotNear {
                    task: name.to_string(),
                    goal: k,
                });
            };
            Ok(match &world.mechanism {
                MechanismDef::Slot(slot) => GoalRegion {
                    pose: pose_from_def(&slot.pose_of_slot(&world.start, point)),
                    radius_m: *radius_m,
                    position_only: false,
                },
                MechanismDef::Chain(_) => {
                    let mut pose = pose_from_def(&world.start);
                    for (i, v) in point.iter().take(3).enumerate() {
                        pose.position_m[i] = *v;
                    }
                    GoalRegion {
                        pose,
                        radius_m: *radius_m,
                        position_only: true,
                    }
                }
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::resolve_world;

    fn bayonet_like() -> WorldDef {
        let (mut w, _) = resolve_world("bayonet").unwrap();
        w.tasks = vec![crate::world::schema::TaskDef {
            name: "seat".into(),
            description: String::new(),
            goals: vec![ConditionDef::Near {
                point: vec![-0.004, 0.6],
                radius_m: 0.002,
            }],
        }];
        w
    }

    /// By hand: the notch at z = −4 mm, rz = 0.6 rad on the 0.03 m lever. A pose 1 mm off
    /// in z is inside a 2 mm goal; one 0.05 rad off in rz is 1.5 mm of arc, inside too, and
    /// both together are √(1² + 1.5²) = 1.80 mm: inside; 0.1 rad off (3 mm of arc): outside.
    #[test]
    fn a_slot_goal_is_the_start_pose_with_slot_coordinates_replaced() {
        let w = bayonet_like();
        let g = task_goals(&w, "seat").unwrap();
        assert_eq!(g.len(), 1);
        let goal = g[0];
        assert!((goal.pose.position_m.z + 0.004).abs() < 1e-12);
        assert!((goal.pose.orientation.angle() - 0.6).abs() < 1e-12);
        let at = |dz: f64, drz: f64| Pose {
            position_m: goal.pose.position_m + crate::math::Vec3::new(0.0, 0.0, dz),
            orientation: crate::math::Quat::from_euler_angles(0.0, 0.0, 0.6 + drz),
        };
        assert!(goal.contains(&at(0.001, 0.0), 0.03));
        assert!(goal.contains(&at(0.0, 0.05), 0.03));
        assert!(goal.contains(&at(0.001, 0.05), 0.03));
        assert!(!goal.contains(&at(0.0, 0.1), 0.03));
        assert!(!goal.contains(&at(0.0025, 0.0), 0.03));
    }

    #[test]
    fn an_unknown_task_names_the_known_ones() {
        let w = bayonet_like();
        let e = task_goals(&w, "turn").unwrap_err();
        assert_eq!(
            e.to_string(),
            "world `bayonet` has no task `turn` (its tasks: seat)"
        );
    }
}
