//! World files: the built-in worlds, their ground truth, the maze generator and importer, and
//! the one-line error messages for broken files.

use std::collections::BTreeMap;

use contex::spec::NodeKind;
use contex::world::schema::{ConditionDef, MechanismDef, WorldDef};
use contex::world::truth::{ground_truth, summary, Truth};
use contex::world::{
    builtin_names, builtin_world, carve_maze, generate_maze, grid_to_world, parse_world,
    resolve_world, validate_world, world_to_ron, MazeGrid, MazeSpec, WorldError,
};
use proptest::prelude::*;

fn builtin(name: &str) -> WorldDef {
    resolve_world(name).unwrap_or_else(|e| panic!("{e}")).0
}

fn kinds(t: &Truth) -> BTreeMap<NodeKind, usize> {
    let mut m = BTreeMap::new();
    for n in &t.nodes {
        *m.entry(n.kind).or_insert(0) += 1;
    }
    m
}

/// Checks what every truth must satisfy: indices in range, every edge has its reverse
/// (slot worlds), the start is node 0.
fn assert_truth_consistent(t: &Truth) {
    assert_eq!(t.nodes[0].kind, NodeKind::Start);
    for e in &t.edges {
        assert!(e.from < t.nodes.len() && e.to < t.nodes.len(), "{e:?}");
        assert!(e.length_m.is_finite() && e.length_m > 0.0, "{e:?}");
    }
}

/// Shortest path lengths from node 0 (Dijkstra on the small truth graphs), optionally
/// without gated edges; also returns each node's predecessor.
fn shortest(t: &Truth, use_gated: bool) -> (Vec<f64>, Vec<Option<usize>>) {
    let n = t.nodes.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut prev = vec![None; n];
    let mut done = vec![false; n];
    dist[0] = 0.0;
    for _ in 0..n {
        let Some(u) = (0..n)
            .filter(|&i| !done[i] && dist[i].is_finite())
            .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
        else {
            break;
        };
        done[u] = true;
        for e in t
            .edges
            .iter()
            .filter(|e| e.from == u && (use_gated || !e.gated()))
        {
            if dist[u] + e.length_m < dist[e.to] {
                dist[e.to] = dist[u] + e.length_m;
                prev[e.to] = Some(u);
            }
        }
    }
    (dist, prev)
}

fn target(t: &Truth) -> usize {
    t.nodes
        .iter()
        .position(|n| n.kind == NodeKind::Target)
        .expect("a target node")
}

fn undirected_edges(t: &Truth) -> usize {
    t.edges.iter().filter(|e| e.from <= e.to).count()
}

#[test]
fn every_builtin_world_parses_validates_and_round_trips() {
    assert!(builtin_world("no-such-world").is_none());
    for name in builtin_names() {
        let text = builtin_world(name).unwrap();
        let origin = format!("builtin:{name}");
        let world = parse_world(text, &origin).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(&world.name, name);
        assert!(
            world.description.len() > 40,
            "{name} needs a description of its truth and goal"
        );
        let again = parse_world(&world_to_ron(&world), &origin).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(again, world, "{name} does not survive world_to_ron");
        let truth = ground_truth(&world);
        assert_truth_consistent(&truth);
        assert!(
            truth.nodes.iter().any(|n| n.kind == NodeKind::Target),
            "{name} has no target node"
        );
        // The start node is where the TCP starts.
        let d: f64 = (0..3)
            .map(|i| (truth.nodes[0].position_m[i] - world.start.position_m[i]).powi(2))
            .sum();
        assert!(
            d.sqrt() < 1e-3,
            "{name}: start node {:?}",
            truth.nodes[0].position_m
        );
        let s = summary(&world, &origin, &truth);
        let json = serde_json::to_value(&s).unwrap();
        for key in [
            "world",
            "origin",
            "mechanism",
            "coords",
            "tubes",
            "points",
            "nodes",
            "edges",
        ] {
            assert!(json.get(key).is_some(), "summary lacks {key}");
        }
        assert!(s.to_string().contains(&format!("world {name}")));
    }
}

#[test]
fn unknown_world_names_the_builtins() {
    let e = resolve_world("no-such-world.ron").unwrap_err();
    assert!(matches!(e, WorldError::UnknownWorld { .. }));
    assert!(e.to_string().contains("maze-locked"), "{e}");
}

#[test]
fn maze_truth_has_junctions_corners_and_dead_ends() {
    let world = builtin("maze");
    let t = ground_truth(&world);
    assert!(t.nodes.len() >= 8);
    let k = kinds(&t);
    assert_eq!(k[&NodeKind::Start], 1);
    assert_eq!(k[&NodeKind::Target], 1);
    assert_eq!(k[&NodeKind::Decision], 2);
    assert_eq!(k[&NodeKind::Degree1], 3);
    assert_eq!(k[&NodeKind::Degree0], 3);
    // A tree of 10 nodes, each edge in both directions.
    assert_eq!(t.edges.len(), 18);
    for e in &t.edges {
        assert!(t
            .edges
            .iter()
            .any(|r| r.from == e.to && r.to == e.from && r.length_m == e.length_m));
    }
    let (dist, _) = shortest(&t, true);
    assert!((dist[target(&t)] - 0.5).abs() < 1e-9);
}

#[test]
fn maze_file_follows_the_generator_conventions() {
    // The same layout built from passages gives the same points and tubes.
    let mut g = MazeGrid::closed(4, 3).unwrap();
    for (r, c, east) in [
        (0, 0, true),
        (0, 1, true),
        (0, 2, true),
        (0, 1, false),
        (0, 3, false),
        (1, 0, true),
        (1, 0, false),
        (1, 2, false),
        (1, 3, false),
        (2, 1, true),
        (2, 2, true),
    ] {
        g.open(r, c, east);
    }
    assert_eq!(g.passage_count(), 11);
    let generated = g.to_world("maze", "", 0.1);
    let file = builtin("maze");
    let (MechanismDef::Slot(a), MechanismDef::Slot(b)) = (&generated.mechanism, &file.mechanism)
    else {
        panic!("slot worlds expected");
    };
    assert_eq!(a.tubes, b.tubes);
    assert_eq!(a.points.len(), b.points.len());
    for (p, q) in a.points.iter().zip(&b.points) {
        assert!((p[0] - q[0]).abs() < 1e-12 && (p[1] - q[1]).abs() < 1e-12);
    }
    assert_eq!(a.clearance_m, b.clearance_m);
    assert_eq!(generated.goal, file.goal);
}

#[test]
fn locked_maze_exit_is_gated_and_the_key_is_off_the_shortest_path() {
    let world = builtin("maze-locked");
    let t = ground_truth(&world);
    assert_eq!(t.nodes.len(), 10);
    let goal = target(&t);
    let gated: Vec<_> = t.edges.iter().filter(|e| e.gated()).collect();
    assert_eq!(gated.len(), 2, "one passage, both directions: {gated:?}");
    assert!(gated
        .iter()
        .all(|e| e.gate.as_deref() == Some("exit") && (e.to == goal || e.from == goal)));
    // Without the gated edge the target cannot be reached ...
    let (closed, _) = shortest(&t, false);
    assert!(closed[goal].is_infinite());
    // ... and the shortest path does not pass the key.
    let ConditionDef::Ever(inner) = &world.gates[0].open_when else {
        panic!()
    };
    let ConditionDef::Near { point, .. } = inner.as_ref() else {
        panic!()
    };
    let key = t
        .nodes
        .iter()
        .position(|n| n.slot == *point)
        .expect("the key is a node");
    assert_eq!(t.nodes[key].kind, NodeKind::Degree0);
    let (dist, prev) = shortest(&t, true);
    assert!((dist[goal] - 0.5).abs() < 1e-9);
    let mut at = goal;
    while let Some(p) = prev[at] {
        assert_ne!(p, key);
        at = p;
    }
}

#[test]
fn door_truth_is_explicit_and_the_lock_gates_pressing() {
    let world = builtin("door");
    let t = ground_truth(&world);
    let names: Vec<&str> = t.nodes.iter().map(|n| n.name.as_str()).collect();
    assert_eq!(names, ["rest", "handle-up", "handle-down", "door-open"]);
    assert_eq!(t.edges.len(), 6);
    assert!(t
        .edges
        .iter()
        .filter(|e| e.gated())
        .all(|e| e.gate.as_deref() == Some("lock")));
    // Pressing the handle moves the grip down, lifting it up; opening swings it towards +y.
    assert!(t.nodes[2].position_m[2] < t.nodes[0].position_m[2] - 0.05);
    assert!(t.nodes[1].position_m[2] > t.nodes[0].position_m[2] + 0.05);
    assert!(t.nodes[3].position_m[1] > 0.3);
}

#[test]
fn gearbox_and_bayonet_truths() {
    let g = ground_truth(&builtin("gearbox"));
    assert_eq!(g.nodes.len(), 11);
    let k = kinds(&g);
    assert_eq!(
        (
            k[&NodeKind::Decision],
            k[&NodeKind::Degree0],
            k[&NodeKind::Degree1]
        ),
        (2, 5, 2)
    );
    let b = ground_truth(&builtin("bayonet"));
    let k = kinds(&b);
    assert_eq!(b.nodes.len(), 5);
    assert_eq!(
        (
            k[&NodeKind::Decision],
            k[&NodeKind::Degree0],
            k[&NodeKind::Degree1]
        ),
        (1, 1, 1)
    );
    // Rotations count as arc length on the lever: the turn is 0.6 rad · 0.03 m.
    let turn = b
        .edges
        .iter()
        .find(|e| {
            b.nodes[e.from].kind == NodeKind::Decision && b.nodes[e.to].kind == NodeKind::Degree1
        })
        .unwrap();
    assert!((turn.length_m - 0.018).abs() < 1e-12);
}

#[test]
fn a_start_in_the_middle_of_a_tube_splits_it() {
    let mut world = builtin("maze");
    world.start.position_m = [0.25, 0.05, 0.0]; // cell (0,2), inside the merged tube 1-2
    validate_world(&world, "test").unwrap();
    let t = ground_truth(&world);
    assert_eq!(t.nodes[0].name, "start");
    assert_eq!(t.nodes.len(), 11);
    let from_start: Vec<f64> = t
        .edges
        .iter()
        .filter(|e| e.from == 0)
        .map(|e| e.length_m)
        .collect();
    assert_eq!(from_start.len(), 2);
    assert!(from_start.iter().all(|l| (l - 0.1).abs() < 1e-9));
}

#[test]
fn generated_mazes_are_byte_identical_per_seed() {
    let spec = MazeSpec {
        cols: 12,
        rows: 9,
        seed: 42,
        loops: 0.1,
        ..MazeSpec::default()
    };
    let a = world_to_ron(&generate_maze(&spec).unwrap());
    let b = world_to_ron(&generate_maze(&spec).unwrap());
    assert_eq!(a, b);
    let c = world_to_ron(&generate_maze(&MazeSpec { seed: 43, ..spec }).unwrap());
    assert_ne!(a, c);
}

#[test]
fn loops_add_cycles() {
    let spec = MazeSpec {
        cols: 10,
        rows: 10,
        seed: 5,
        loops: 0.3,
        ..MazeSpec::default()
    };
    let grid = carve_maze(&spec).unwrap();
    let standing = 2 * 10 * 9 - 99;
    assert_eq!(
        grid.passage_count(),
        99 + (0.3 * standing as f64).round() as usize
    );
    let world = generate_maze(&spec).unwrap();
    validate_world(&world, "generated").unwrap();
    let t = ground_truth(&world);
    assert!(
        undirected_edges(&t) > t.nodes.len() - 1,
        "a graph with cycles has more edges than a tree"
    );
}

#[test]
fn large_mazes_generate_and_validate() {
    for n in [30, 100] {
        let world = generate_maze(&MazeSpec {
            cols: n,
            rows: n,
            seed: 1,
            ..MazeSpec::default()
        })
        .unwrap();
        validate_world(&world, "generated").unwrap_or_else(|e| panic!("{e}"));
        let text = world_to_ron(&world);
        assert_eq!(parse_world(&text, "generated.ron").unwrap(), world);
        let t = ground_truth(&world);
        assert_eq!(undirected_edges(&t), t.nodes.len() - 1);
    }
}

#[test]
fn bad_maze_specs_are_errors() {
    for spec in [
        MazeSpec {
            cols: 1,
            rows: 1,
            ..MazeSpec::default()
        },
        MazeSpec {
            cols: 0,
            rows: 5,
            ..MazeSpec::default()
        },
        MazeSpec {
            cols: usize::MAX,
            rows: 3,
            ..MazeSpec::default()
        },
        MazeSpec {
            loops: 1.5,
            ..MazeSpec::default()
        },
        MazeSpec {
            loops: f64::NAN,
            ..MazeSpec::default()
        },
        MazeSpec {
            cell_m: 0.0,
            ..MazeSpec::default()
        },
    ] {
        assert!(
            matches!(generate_maze(&spec), Err(WorldError::MazeSpec { .. })),
            "{spec:?}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn perfect_mazes_are_spanning_trees(cols in 2usize..=12, rows in 2usize..=12, seed in any::<u64>()) {
        let spec = MazeSpec { cols, rows, seed, ..MazeSpec::default() };
        let grid = carve_maze(&spec).unwrap();
        prop_assert_eq!(grid.passage_count(), cols * rows - 1);
        prop_assert!(grid.reachable().iter().all(|&r| r));
        let world = generate_maze(&spec).unwrap();
        prop_assert!(validate_world(&world, "generated").is_ok());
        // Merged tubes still cover every passage exactly once.
        let MechanismDef::Slot(slot) = &world.mechanism else { unreachable!() };
        let cells: f64 = slot.tubes.iter().map(|&(a, b)| slot.distance_m(&slot.points[a], &slot.points[b]) / 0.1).sum();
        prop_assert!((cells - (cols * rows - 1) as f64).abs() < 1e-6);
        let t = ground_truth(&world);
        prop_assert_eq!(undirected_edges(&t), t.nodes.len() - 1);
        prop_assert!(t.nodes.iter().any(|n| n.kind == NodeKind::Target));
    }
}

fn shared_grid() -> Option<String> {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/maze10x10.txt");
    std::fs::read_to_string(path).ok()
}

#[test]
fn the_shared_10x10_grid_imports_as_a_connected_maze() {
    let Some(text) = shared_grid() else {
        eprintln!("skipped: ../shared/data/maze10x10.txt is not present");
        return;
    };
    let mut world = grid_to_world(&text, "maze10x10.txt", 0.1).unwrap();
    // The built-in copy keeps the shared benchmark's geometry: a 0.02 m sphere between
    // 0.01 m walls in 0.1 m cells has 0.025 m of play.
    if let MechanismDef::Slot(s) = &mut world.mechanism {
        s.clearance_m = 0.025;
    }
    validate_world(&world, "maze10x10.txt").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(world.start.position_m, [0.05, 0.05, 0.0]);
    let t = ground_truth(&world);
    let (dist, _) = shortest(&t, true);
    assert!(
        dist.iter().all(|d| d.is_finite()),
        "every node reachable from the start"
    );
    // The built-in copy is this import; regenerate with CONTEX_BLESS=1.
    let ron = world_to_ron(&world);
    if std::env::var_os("CONTEX_BLESS").is_some() {
        let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/maze10x10.ron");
        std::fs::write(out, &ron).unwrap();
    } else {
        assert_eq!(
            builtin_world("maze10x10").unwrap(),
            ron,
            "worlds/maze10x10.ron is stale: rerun with CONTEX_BLESS=1"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Broken files: one line, naming file, line, column and field.

const ORIGIN: &str = "worlds/broken.ron";

fn maze_text() -> String {
    builtin_world("maze").unwrap().to_string()
}

/// (line, column) of the first occurrence of `needle` in `text`, from 1.
fn pos_of(text: &str, needle: &str) -> (usize, usize) {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` not in the text"));
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let col = at - before.rfind('\n').map_or(0, |p| p + 1) + 1;
    (line, col)
}

fn broken(text: &str) -> String {
    let e = parse_world(text, ORIGIN)
        .expect_err("the broken file must not load")
        .to_string();
    assert!(!e.contains('\n'), "not one line: {e}");
    e
}

fn edit(from: &str, to: &str) -> String {
    let t = maze_text();
    assert!(t.contains(from), "`{from}` not in maze.ron");
    t.replacen(from, to, 1)
}

#[test]
fn syntax_error_names_the_place() {
    let t = edit("clearance_m: 0.002,", "clearance_m: 0.002");
    let e = broken(&t);
    let (l, c) = pos_of(&t, "corners: Square");
    assert!(e.starts_with(&format!("{ORIGIN}:{l}:{c}: ")), "{e}");
    assert!(e.contains("mechanism.Slot.clearance_m"), "{e}");
}

#[test]
fn unknown_field_is_named_with_the_valid_ones() {
    let t = edit("clearance_m: 0.002", "clearence_m: 0.002");
    let e = broken(&t);
    let (l, _) = pos_of(&t, "clearence_m");
    assert!(e.starts_with(&format!("{ORIGIN}:{l}:")), "{e}");
    assert!(
        e.contains("field `mechanism.Slot.clearence_m`: unknown field"),
        "{e}"
    );
    assert!(e.contains("`clearance_m`"), "{e}");
}

#[test]
fn missing_field_is_named() {
    let t = edit("    goal: Near(point: [0.35, 0.25], radius_m: 0.01),\n", "");
    let e = broken(&t);
    assert!(e.starts_with(&format!("{ORIGIN}:")), "{e}");
    assert!(e.contains("field `goal`: missing"), "{e}");
}

#[test]
fn negative_wall_stiffness() {
    let t = edit(
        "corners: Square,",
        "corners: Square,\n        wall: (stiffness_n_per_m: -5),",
    );
    let e = broken(&t);
    let (l, c) = pos_of(&t, "-5)");
    assert_eq!(
        e,
        format!("{ORIGIN}:{l}:{c}: field `mechanism.Slot.wall.stiffness_n_per_m`: must be positive, got -5 (expected a stiffness in N/m > 0)")
    );
}

#[test]
fn zero_clearance() {
    let t = edit("clearance_m: 0.002", "clearance_m: 0.0");
    let e = broken(&t);
    let (l, c) = pos_of(&t, "0.0,\n        corners");
    assert!(
        e.starts_with(&format!(
            "{ORIGIN}:{l}:{c}: field `mechanism.Slot.clearance_m`: must be positive, got 0"
        )),
        "{e}"
    );
}

#[test]
fn disconnected_tube_is_named() {
    let t = edit(
        "[0.35, 0.25], // 9 T  cell (2,3)",
        "[0.35, 0.25], [0.9, 0.9], [0.9, 1.0],",
    )
    .replacen("(8, 9)]", "(8, 9), (10, 11)]", 1);
    let e = broken(&t);
    let (l, c) = pos_of(&t, "(10, 11)");
    assert!(
        e.starts_with(&format!(
            "{ORIGIN}:{l}:{c}: field `mechanism.Slot.tubes[9]`: tube 9"
        )),
        "{e}"
    );
    assert!(e.contains("does not connect"), "{e}");
}

/// A tube that crosses two others without sharing a point would make a junction the tube
/// list does not have: refused, naming the tube.
#[test]
fn tubes_that_cross_without_sharing_a_point_are_refused() {
    // S (0.05, 0.05) to J8 (0.25, 0.25) runs through the corner C4 at (0.15, 0.15).
    let t = edit("(8, 9)]", "(8, 9), (0, 8)]");
    let e = broken(&t);
    let (l, c) = pos_of(&t, "(0, 8)]");
    assert!(
        e.starts_with(&format!(
            "{ORIGIN}:{l}:{c}: field `mechanism.Slot.tubes[9]`: tube 9 (points 0–8) shares no point with, but comes within 0.0000 m of, tube"
        )),
        "{e}"
    );
    assert!(e.contains("2 × clearance_m = 0.004 m"), "{e}");
}

/// Two tubes from one point at a sliver of an angle run inside each other.
#[test]
fn tubes_that_leave_a_point_side_by_side_are_refused() {
    // From J1 (0.15, 0.05) beside tube 1–2, ending 2 mm off it (the gap is 4 mm).
    let t = edit(
        "[0.35, 0.25], // 9 T  cell (2,3)",
        "[0.35, 0.25], [0.3, 0.052],",
    )
    .replacen("(8, 9)]", "(8, 9), (1, 10)]", 1);
    let e = broken(&t);
    let (l, c) = pos_of(&t, "(1, 10)]");
    assert!(
        e.starts_with(&format!(
            "{ORIGIN}:{l}:{c}: field `mechanism.Slot.tubes[9]`: tube 9 (points 1–10) leaves point 1 at an acute angle to, and within 0.0020 m of, tube 1 (points 1–2)"
        )),
        "{e}"
    );
}

/// Tubes that pass close but more than two clearances apart, or meet at a shared point at any
/// angle, are accepted.
#[test]
fn tubes_apart_or_meeting_at_a_shared_point_are_accepted() {
    // A stub from C4 (0.15, 0.15) towards D5 that stops 5 mm short of it: 5 mm > 4 mm.
    let near = edit(
        "[0.35, 0.25], // 9 T  cell (2,3)",
        "[0.35, 0.25], [0.245, 0.15],",
    )
    .replacen("(8, 9)]", "(8, 9), (4, 10)]", 1);
    parse_world(&near, ORIGIN).unwrap_or_else(|e| panic!("{e}"));
    // A diagonal from J1 at 45° to the tube 1–2 it shares J1 with, ending well clear of it.
    let diagonal = edit("(8, 9)]", "(8, 9), (1, 5)]");
    parse_world(&diagonal, ORIGIN).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn nan_is_rejected_where_it_is() {
    let t = edit("[0.25, 0.15], // 5", "[0.25, NaN], // 5");
    let e = broken(&t);
    let (l, c) = pos_of(&t, "NaN");
    assert!(
        e.starts_with(&format!(
            "{ORIGIN}:{l}:{c}: field `mechanism.Slot.points[5][1]`: must be finite, got NaN"
        )),
        "{e}"
    );
}

#[test]
fn tube_index_out_of_range() {
    let t = edit("(8, 9)]", "(8, 19)]");
    let e = broken(&t);
    let (l, c) = pos_of(&t, "19)]");
    assert!(
        e.starts_with(&format!(
            "{ORIGIN}:{l}:{c}: field `mechanism.Slot.tubes[8].1`: point index 19 is out of range"
        )),
        "{e}"
    );
}

#[test]
fn a_start_outside_the_free_region_is_rejected() {
    let t = edit(
        "start: (position_m: (0.05, 0.05, 0.0))",
        "start: (position_m: (0.25, 0.1, 0.0))",
    );
    let e = broken(&t);
    let (l, c) = pos_of(&t, "(0.25, 0.1, 0.0)");
    assert!(
        e.starts_with(&format!("{ORIGIN}:{l}:{c}: field `start.position_m`")),
        "{e}"
    );
}

#[test]
fn door_errors_name_joint_fields() {
    let door = builtin_world("door").unwrap();
    let t = door.replacen("min: -0.8,", "min: 0.8,", 1);
    let e = parse_world(&t, ORIGIN).unwrap_err().to_string();
    assert!(
        e.contains("field `mechanism.Chain.joints[1].max`: the limits are not ordered"),
        "{e}"
    );
    let t = door.replacen("Chance(0.5)", "Chance(1.5)", 1);
    let e = parse_world(&t, ORIGIN).unwrap_err().to_string();
    let (l, c) = pos_of(&t, "1.5)"); // the number inside `Chance(...)`
    assert!(
        e.starts_with(&format!(
            "{ORIGIN}:{l}:{c}: field `gates[1].open_when.Any[0].Chance`"
        )),
        "{e}"
    );
    let t = door.replacen(
        "JointAbove(joint: 1, value: 0.45)",
        "JointAbove(joint: 2, value: 0.45)",
        1,
    );
    let e = parse_world(&t, ORIGIN).unwrap_err().to_string();
    assert!(e.contains("field `gates[1].open_when.Any[1].Ever.JointAbove.joint`: joint index 2 is out of range"), "{e}");
    let t = door.replacen(
        "(from: 0, to: 2, gate: Some(\"lock\"))",
        "(from: 0, to: 2, gate: Some(\"lok\"))",
        1,
    );
    let e = parse_world(&t, ORIGIN).unwrap_err().to_string();
    assert!(
        e.contains("field `truth.edges[1].gate`: no gate is named `lok`"),
        "{e}"
    );
}

#[test]
fn more_invalid_values_name_their_fields() {
    let maze = maze_text();
    let door = builtin_world("door").unwrap();
    let cases: [(&str, &str, &str, &str); 10] = [
        (
            &maze,
            "start: (",
            "sim: (control_period_s: 0.001, max_substep_s: 0.002),\n    start: (",
            "sim.max_substep_s",
        ),
        (
            &maze,
            "coords: [X, Y]",
            "coords: [X, X]",
            "mechanism.Slot.coords[1]",
        ),
        (
            &maze,
            "coords: [X, Y]",
            "coords: []",
            "mechanism.Slot.coords",
        ),
        (
            &maze,
            "[0.15, 0.25], // 7",
            "[0.15], // 7",
            "mechanism.Slot.points[7]",
        ),
        (&maze, "(7, 8)", "(7, 7)", "mechanism.Slot.tubes[7]"),
        (
            &maze,
            "goal: Near(point: [0.35, 0.25]",
            "goal: Near(point: [0.35, 0.25, 0.0]",
            "goal.Near.point",
        ),
        (
            &maze,
            "radius_m: 0.01",
            "radius_m: inf",
            "goal.Near.radius_m",
        ),
        (
            door,
            "axis: (0.0, 1.0, 0.0)",
            "axis: (0.0, 0.0, 0.0)",
            "mechanism.Chain.joints[1].axis",
        ),
        (
            door,
            "initial: 0.0,\n                inertia: 0.002",
            "initial: 0.7,\n                inertia: 0.002",
            "mechanism.Chain.joints[1].initial",
        ),
        (
            door,
            "block: JointMin(joint: 1",
            "block: JointMin(joint: 5",
            "gates[1].block.JointMin.joint",
        ),
    ];
    for (text, from, to, field) in cases {
        assert!(text.contains(from), "`{from}`");
        let t = text.replacen(from, to, 1);
        let e = parse_world(&t, ORIGIN).expect_err(field).to_string();
        assert!(!e.contains('\n'), "{e}");
        assert!(e.contains(&format!("field `{field}`: ")), "{field}: {e}");
        // A located error has a line and column.
        let loc = e.strip_prefix(&format!("{ORIGIN}:")).unwrap();
        let mut parts = loc.splitn(3, ':');
        let (l, c) = (parts.next().unwrap(), parts.next().unwrap());
        assert!(
            l.parse::<usize>().unwrap() > 0 && c.parse::<usize>().unwrap() > 0,
            "{e}"
        );
    }
    // A start away from the grip of a chain.
    let t = door.replacen(
        "start: (position_m: (0.58, 0.06, 1.0))",
        "start: (position_m: (0.58, 0.06, 1.1))",
        1,
    );
    let e = parse_world(&t, ORIGIN).unwrap_err().to_string();
    assert!(
        e.contains("field `start.position_m`: is 0.1000 m from the grip"),
        "{e}"
    );
}

#[test]
fn unreadable_file_is_an_io_error() {
    let e = contex::world::load_world(std::path::Path::new("no/such/world.ron")).unwrap_err();
    assert!(matches!(e, WorldError::Io { .. }));
    assert!(
        e.to_string().starts_with("no/such/world.ron: cannot read"),
        "{e}"
    );
}

#[test]
fn a_spring_band_outside_the_slot_coordinates_is_named() {
    let t = builtin_world("gearbox").unwrap().to_string();
    let from = "also_within: [(coord: 2,";
    assert!(t.contains(from), "`{from}` not in gearbox.ron");
    let t = t.replacen(from, "also_within: [(coord: 5,", 1);
    let e = broken(&t);
    let (l, c) = pos_of(&t, "5, centre");
    assert!(
        e.starts_with(&format!(
            "{ORIGIN}:{l}:{c}: field `mechanism.Slot.springs[1].also_within[0].coord`: slot coordinate index 5 is out of range"
        )),
        "{e}"
    );
}

/// Values whose simulation cost would be absurd (issue 20: runs that never end, aborts on
/// allocation) are refused on load, each with one line naming file:line:col:field and the cap.
#[test]
fn absurd_values_are_refused_with_their_place_and_cap() {
    let maze = maze_text();
    let door = builtin_world("door").unwrap();
    // (world, from, to, field, words the message must contain)
    let cases: [(&str, &str, &str, &str, &str); 16] = [
        (
            &maze,
            "start: (",
            "sim: (control_period_s: 1e-7, max_substep_s: 1e-8),\n    start: (",
            "sim.control_period_s",
            "at least 0.00001 s",
        ),
        (
            &maze,
            "start: (",
            "sim: (control_period_s: 0.001, max_substep_s: 1e-9),\n    start: (",
            "sim.max_substep_s",
            "at most 1000",
        ),
        (
            &maze,
            "[0.35, 0.05], // 2",
            "[1e30, 0.05], // 2",
            "mechanism.Slot.points[2][0]",
            "within 100 m",
        ),
        (
            &maze,
            "[0.35, 0.05], // 2",
            "[150.0, 0.05], // 2",
            "mechanism.Slot.points[2][0]",
            "within 100 m",
        ),
        (
            &maze,
            "clearance_m: 0.002",
            "clearance_m: 1.0",
            "mechanism.Slot.clearance_m",
            "larger than the world",
        ),
        (
            &maze,
            "node_tolerance_m: 0.02",
            "node_tolerance_m: 9e15",
            "explore.node_tolerance_m",
            "larger than the world",
        ),
        (
            &maze,
            "node_tolerance_m: 0.02,",
            "node_tolerance_m: 0.02, path_tolerance_m: 5.0,",
            "explore.path_tolerance_m",
            "larger than the world",
        ),
        (
            &maze,
            "kappa: 0",
            "kappa: 4294967295",
            "explore.kappa",
            "expected 0 to 16",
        ),
        (
            &maze,
            "node_tolerance_m: 0.02,",
            "node_tolerance_m: 0.02, controller: (lever_m_per_rad: 1e30),",
            "explore.controller.lever_m_per_rad",
            "at most 10 m",
        ),
        (
            &maze,
            "node_tolerance_m: 0.02,",
            "node_tolerance_m: 0.02, controller: (plane_snap_rad: 2.0),",
            "explore.controller.plane_snap_rad",
            "below pi/2",
        ),
        (
            &maze,
            "node_tolerance_m: 0.02,",
            "node_tolerance_m: 0.02, controller: (plane: (\"+z\", \"-z\")),",
            "explore.controller.plane",
            "different axes",
        ),
        (
            &maze,
            "directions: [\"+x\", \"-x\", \"+y\", \"-y\"]",
            "directions: [\"+x\", \"-x\", \"+y\", \"-y\", \"+x\"]",
            "explore.directions[4]",
            "also item 0",
        ),
        (
            &maze,
            "probes: [\"+n\", \"-n\"]",
            "probes: [\"+n\", \"-n\", \"-n\"]",
            "explore.probes[2]",
            "also item 1",
        ),
        (
            &maze,
            "directions: [\"+x\", \"-x\", \"+y\", \"-y\"]",
            "directions: [\"+x\", \"-x\", \"+y\", \"-z\"]",
            "explore.directions[3]",
            "not a coordinate of the slot",
        ),
        (
            door,
            "kappa: 1",
            "kappa: 17",
            "explore.kappa",
            "expected 0 to 16",
        ),
        (
            door,
            "start: (position_m: (0.58, 0.06, 1.0))",
            "start: (position_m: (0.58, 0.06, 1e9))",
            "start.position_m.2",
            "within 100 m",
        ),
    ];
    for (text, from, to, field, words) in cases {
        assert!(text.contains(from), "`{from}`");
        let t = text.replacen(from, to, 1);
        let e = parse_world(&t, ORIGIN).expect_err(field).to_string();
        assert!(!e.contains('\n'), "{e}");
        assert!(e.contains(&format!("field `{field}`: ")), "{field}: {e}");
        assert!(e.contains(words), "{field}: {e}");
        let loc = e.strip_prefix(&format!("{ORIGIN}:")).unwrap();
        let mut parts = loc.splitn(3, ':');
        let (l, c) = (parts.next().unwrap(), parts.next().unwrap());
        assert!(
            l.parse::<usize>().unwrap() > 0 && c.parse::<usize>().unwrap() > 0,
            "{e}"
        );
    }
}

/// A goal inside the walls or outside every tube is refused (the ground truth would move it
/// to the nearest corridor, and discovery would never see it).
#[test]
fn a_goal_outside_the_free_region_is_refused() {
    // 50 mm inside the wall between the dead end (2,2)–(1,2) and the exit corridor.
    for point in ["[0.30, 0.20]", "[5.0, 5.0]"] {
        let t = edit(
            "goal: Near(point: [0.35, 0.25]",
            &format!("goal: Near(point: {point}"),
        );
        let e = broken(&t);
        let (l, c) = pos_of(&t, point);
        assert!(
            e.starts_with(&format!("{ORIGIN}:{l}:{c}: field `goal.Near.point`: ")),
            "{e}"
        );
        assert!(e.contains("inside the walls"), "{e}");
    }
    // Under `Ever`, too; a goal region that reaches a corridor is fine.
    let t = edit(
        "goal: Near(point: [0.35, 0.25], radius_m: 0.01)",
        "goal: Ever(Near(point: [0.30, 0.20], radius_m: 0.01))",
    );
    assert!(broken(&t).contains("field `goal.Ever.Near.point`"));
    let t = edit(
        "goal: Near(point: [0.35, 0.25], radius_m: 0.01)",
        "goal: Near(point: [0.35, 0.26], radius_m: 0.01)",
    );
    parse_world(&t, ORIGIN).unwrap();
}

/// The world's κ cap and the graph file's are one number.
#[test]
fn the_world_and_graph_kappa_caps_agree() {
    assert_eq!(contex::world::MAX_KAPPA, contex::graph::MAX_KAPPA);
}
