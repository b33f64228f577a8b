//! Leaf skills as task-graph edges: a graph whose edge is a PI² force profile (lever door,
//! the example graph `graphs/lever-door.ron`) or a TFF cut followed by a CDMP retract (cucumber) survives its RON file, and a walk
//! through it executes edge by edge through the one `Primitive` trait, on the plant only.

use contex::dmp::{CartesianDmp, DmpConfig, PoseTrajectory};
use contex::graph::{
    EdgePrimitive, GraphConfig, NodeState, SearchTable, TaskEdge, TaskGraph, WorldId,
};
use contex::math::{Pose, Vec3};
use contex::skills::{
    train, PolicySpec, Primitive, SkillFile, SkillTask, TaskSpec, TffPrimitive, WorldSource,
};
use contex::spec::{Direction, Probe};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn skill(name: &str) -> SkillFile {
    let path = format!("{}/skills/{name}.skill.ron", env!("CARGO_MANIFEST_DIR"));
    SkillFile::load(std::path::Path::new(&path)).unwrap_or_else(|e| panic!("{e}"))
}

fn edge(primitive: EdgePrimitive, duration_s: f64) -> TaskEdge {
    TaskEdge {
        primitive,
        direction: "+y".parse::<Direction>().unwrap(),
        probe: Probe::None,
        length_m: 0.0,
        duration_s,
        path: None,
    }
}

fn graph(world: &str, start: Pose) -> TaskGraph {
    // The hash of the world's canonical text, as `contex explore` writes it; the cutting
    // worlds are their own file kind and hash their built-in text.
    let text = match contex::world::resolve_world(world) {
        Ok((def, _)) => contex::world::world_to_ron(&def),
        Err(_) => contex::world::builtin_cutting_world(world)
            .unwrap()
            .to_string(),
    };
    let config = GraphConfig {
        world: WorldId {
            name: world.to_string(),
            hash: contex::graph::WorldHash::of_ron_text(&text),
        },
        kappa: 0,
        lever_m: 0.05,
    };
    TaskGraph::new(config, NodeState::at(start), SearchTable::default()).unwrap()
}

/// Walk from the start along the first outgoing edge of each node until a node without one,
/// executing every edge's primitive on `plant`; the outcomes in order.
fn walk(
    g: &TaskGraph,
    plant: &mut dyn contex::world::Plant,
) -> Vec<contex::skills::PrimitiveOutcome> {
    let mut node = g.start();
    let mut out = Vec::new();
    while let Some(&e) = g.outgoing(node).first() {
        let o = g.edge(e).unwrap().primitive.execute(plant).unwrap();
        out.push(o);
        node = g.endpoints(e).unwrap().1;
        assert!(out.len() < 10, "the walk loops");
    }
    out
}

#[test]
fn a_pi2_door_edge_round_trips_and_opens_the_door_in_a_walk() {
    // Learn the door's force profile (3 updates of 10 roll-outs), put it on the edge
    // rest → door-open.
    let mut s = skill("lever-door");
    if let contex::skills::LearnerSpec::Pi2 { episodes, .. } = &mut s.learner {
        *episodes = 3;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let learned = train(&s, &mut rng, &mut |_| std::ops::ControlFlow::Continue(())).unwrap();
    let SkillTask::ForceProfile(profile) = learned.learned.task.clone() else {
        panic!("a force-profile skill")
    };
    let world = WorldSource::resolve("lever-door").unwrap();
    let mut plant = world.plant(4);
    // The start node at the world's start (the grip at rest), the target where the
    // demonstration ends.
    let mut g = graph(
        "lever-door",
        Pose::from_position(Vec3::new(0.58, 0.06, 1.0)),
    );
    let length_m: f64 = profile
        .path
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0].position_m, w[1].position_m);
            ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2) + (b.2 - a.2).powi(2)).sqrt()
        })
        .sum();
    let mut door_edge = edge(EdgePrimitive::ForceProfile(profile), 5.0);
    door_edge.length_m = length_m;
    let open = g
        .add_node(
            NodeState::at(Pose::from_position(Vec3::new(0.38071, 0.47811, 0.92269))),
            SearchTable::default(),
        )
        .unwrap();
    g.set_target(open, true).unwrap();
    let id = g.add_edge(g.start(), open, door_edge).unwrap();
    assert_eq!(g.edge(id).unwrap().primitive.kind(), "force-profile");
    let text = g.to_ron();
    // The example graph `graphs/lever-door.ron` is this graph: a leaf-skill edge for
    // `contex run` to execute. Rewrite it with CONTEX_BLESS=1 and review the diff.
    let golden = format!("{}/graphs/lever-door.ron", env!("CARGO_MANIFEST_DIR"));
    if std::env::var_os("CONTEX_BLESS").is_some() {
        std::fs::write(&golden, &text).unwrap();
    }
    let stored = std::fs::read_to_string(&golden).unwrap();
    assert!(
        stored == text,
        "graphs/lever-door.ron is stale: rerun with CONTEX_BLESS=1"
    );
    let back =
        TaskGraph::from_ron(&stored, "graphs/lever-door.ron").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(back.to_ron(), text);
    let outcomes = walk(&back, &mut plant);
    assert_eq!(outcomes.len(), 1);
    assert!(
        outcomes[0].completed && outcomes[0].goal_reached,
        "{:?}",
        outcomes[0]
    );
}

#[test]
fn a_cut_then_retract_walk_executes_tff_and_cdmp_edges() {
    let spec = TaskSpec::from_ron_str(include_str!("../skills/cut.ron"), "skills/cut.ron").unwrap();
    let geometry = contex::skills::CuttingGeometry {
        stroke_length_m: 0.1,
        top_z_m: 0.035,
        board_z_m: 0.0,
    };
    let cut = EdgePrimitive::Tff(TffPrimitive {
        spec,
        policy: PolicySpec::LinearCutting {
            theta: [200.0, 40.0, 8.0],
            geometry,
        },
    });
    // The retract: 5 cm straight up from where a cut along y ends, in 1 s.
    let n = 101;
    let from = Vec3::new(0.5, 0.095, 0.1);
    let poses: Vec<Pose> = (0..n)
        .map(|i| Pose::from_position(from + Vec3::new(0.0, 0.0, 0.05 * i as f64 / (n - 1) as f64)))
        .collect();
    let times: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
    let path = PoseTrajectory::new(times, poses).unwrap();
    let retract =
        EdgePrimitive::Cdmp(CartesianDmp::fit(&path, &DmpConfig::with_basis(10)).unwrap());

    let world = WorldSource::resolve("cucumber").unwrap();
    let mut plant = world.plant(2);
    let start = contex::world::Plant::measurement(&plant).pose;
    let mut g = graph("cucumber", start);
    let below = g
        .add_node(
            NodeState::at(Pose::from_position(from)),
            SearchTable::default(),
        )
        .unwrap();
    let above = g
        .add_node(
            NodeState::at(Pose::from_position(from + Vec3::new(0.0, 0.0, 0.05))),
            SearchTable::default(),
        )
        .unwrap();
    g.set_target(above, true).unwrap();
    g.add_edge(g.start(), below, edge(cut, 5.0)).unwrap();
    g.add_edge(below, above, edge(retract, 1.0)).unwrap();
    let back = TaskGraph::from_ron(&g.to_ron(), "cut-graph.ron").unwrap_or_else(|e| panic!("{e}"));
    let out = walk(&back, &mut plant);
    assert_eq!(out.len(), 2);
    assert!(out[0].completed && out[0].goal_reached, "cut: {:?}", out[0]);
    // The knife comes back up by about the retract's 5 cm (the DMP starts where it was fitted).
    let rise = out[1].final_pose.position_m.z - out[1].start_pose.position_m.z;
    assert!(out[1].completed && rise > 0.03, "retract: {:?}", out[1]);
}
