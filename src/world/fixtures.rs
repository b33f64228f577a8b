//! Small worlds built in code: for tests, examples and users who generate worlds
//! programmatically rather than writing RON.

use crate::spec::Coord;
use crate::world::schema::{
    ConditionDef, CornerStyle, ExploreDef, GraspDef, HoldDef, MechanismDef, NoiseDef, PoseDef,
    RobotDef, SimDef, SlotDef, WallDef, WorldDef,
};

/// A planar (x, y) slot world at z = 0 with the default plant: centre-line `points` joined by
/// `tubes`, a clearance of 0.025 m (a 0.02 m TCP sphere in 0.09 m wide corridors), square
/// corners, the start at `start` and the goal within 0.02 m of `goal`.
pub fn planar_slot_world(
    name: &str,
    points: &[[f64; 2]],
    tubes: &[(usize, usize)],
    start: [f64; 2],
    goal: [f64; 2],
) -> WorldDef {
    WorldDef {
        name: name.to_string(),
        description: String::new(),
        sim: SimDef::default(),
        robot: RobotDef::default(),
        grasp: GraspDef::default(),
        noise: NoiseDef::default(),
        start: PoseDef {
            position_m: [start[0], start[1], 0.0],
            rpy_rad: [0.0; 3],
        },
        mechanism: MechanismDef::Slot(SlotDef {
            coords: vec![Coord::X, Coord::Y],
            lever_m: 0.05,
            clearance_m: 0.025,
            corners: CornerStyle::Square,
            points: points.iter().map(|p| p.to_vec()).collect(),
            tubes: tubes.to_vec(),
            wall: WallDef::default(),
            hold: HoldDef::default(),
            springs: Vec::new(),
        }),
        gates: Vec::new(),
        goal: ConditionDef::Near {
            point: goal.to_vec(),
            radius_m: 0.02,
        },
        explore: ExploreDef::default(),
        tasks: Vec::new(),
        truth: None,
    }
}
