//! The simulated plant: a compliant TCP holding, or guided by, a constraint mechanism.
//!
//! Everything above this module sees a world only through [`Plant`]. The ground truth of a
//! world (its true topology) is kept apart in [`truth`] and is used only by tests and by
//! `contex world check`; it is deliberately not re-exported here, so every use of it reads
//! `world::truth::…` in the imports. [`Sim::true_state`] likewise serves tests and
//! recordings only.

mod chain;
mod cutting;
mod fixtures;
mod gate;
mod load;
mod maze;
mod noise;
mod plant;
pub mod schema;
mod sim;
mod slot;
mod task;
pub mod truth;

pub use chain::pose_from_def;
pub use cutting::{
    builtin_cutting_world, cutting_builtin_names, parse_cutting_world, resolve_cutting_world,
    BoardDef, CuttingSim, CuttingTruth, CuttingWorldDef, PreviousCutDef, SawingDef, VariationDef,
    VegetableDef,
};
pub use fixtures::planar_slot_world;
pub use load::{
    builtin_names, builtin_world, describe_ron_error, load_world, locate_field, parse_world,
    path_at, resolve_world, validate_world, world_to_ron, RonErrorPlace, WorldError, MAX_EXTENT_M,
    MAX_KAPPA, MAX_SUBSTEPS, MIN_CONTROL_PERIOD_S,
};
pub use maze::{
    carve_maze, generate_maze, grid_to_world, parse_grid, MazeGrid, MazeSpec, GROOVE_CLEARANCE_M,
    MAX_MAZE_CELLS,
};
pub use plant::{Measurement, Plant, PlantError};
pub use sim::{Sim, TrueState};
pub use slot::{ContactCache, SlotContact, SlotGeometry, SlotVec, MAX_SLOT_DIMS};
pub use task::{task_goals, GoalRegion, TaskGoalError};
