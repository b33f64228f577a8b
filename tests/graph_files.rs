//! Task-graph files: the golden RON and DOT of the built-in maze, round trips of random
//! graphs, and one-line errors for broken files.

#[path = "common/cli.rs"]
mod cli;
mod graph_common;

use contex::graph::{
    assert_task_graph_consistent, DotConfig, GraphError, NodeState, SearchTable, TaskGraph,
};
use contex::math::{Pose, Quat, Vec3};
use contex::spec::NodeKind;
use contex::world::resolve_world;
use contex::world::truth::ground_truth;
use graph_common::*;

#[test]
fn maze_graph_kinds_agree_with_the_ground_truth() {
    let g = maze_graph();
    let truth = ground_truth(&resolve_world("maze").unwrap().0);
    assert_task_graph_consistent(&g);
    assert_eq!(g.node_count(), truth.nodes.len());
    for (id, n) in g.nodes() {
        assert_eq!(n.kind(), truth.nodes[id.0 as usize].kind, "node {id}");
    }
}

#[test]
fn golden_maze_ron_and_dot() {
    let g = maze_graph();
    check_golden("example.ron", &g.to_ron());
    check_golden("example.dot", &g.to_dot(&DotConfig::default()));
}

#[test]
fn golden_ron_reads_back_equal_and_rewrites_the_same_bytes() {
    let g = maze_graph();
    let text = std::fs::read_to_string(golden("example.ron")).unwrap();
    let back = TaskGraph::from_ron(&text, "example.ron").unwrap();
    assert_eq!(back, g);
    assert_eq!(back.to_ron(), text);
    assert_task_graph_consistent(&back);
}

#[test]
fn json_summary_has_the_shape_of_world_check() {
    let g = maze_graph();
    let truth = ground_truth(&resolve_world("maze").unwrap().0);
    let v: serde_json::Value = serde_json::to_value(g.summary()).unwrap();
    let nodes = v["nodes"].as_array().unwrap();
    let edges = v["edges"].as_array().unwrap();
    assert_eq!(nodes.len(), truth.nodes.len());
    assert_eq!(edges.len(), truth.edges.len());
    for (n, t) in nodes.iter().zip(&truth.nodes) {
        let p: Vec<f64> = n["position_m"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(p, t.position_m.to_vec());
        assert_eq!(n["kind"], serde_json::to_value(t.kind).unwrap());
    }
    for (e, t) in edges.iter().zip(&truth.edges) {
        assert_eq!(e["from"], t.from);
        assert_eq!(e["to"], t.to);
        let l = e["length_m"].as_f64().unwrap();
        assert!((l - t.length_m).abs() < 1e-9, "{l} vs {}", t.length_m);
        assert!(e["direction"].is_string() && e["probe"].is_string());
    }
}

#[test]
fn dot_colours_nodes_as_the_paper_does() {
    let dot = maze_graph().to_dot(&DotConfig::default());
    assert!(dot.contains("n0 [label=\"S0\", fillcolor=yellow"), "{dot}");
    assert!(dot.contains("fillcolor=green"));
    assert!(dot.contains("fillcolor=orange"));
    assert!(dot.contains("fillcolor=lightblue"));
    assert!(dot.contains("pos=\""));
    // The legend names every kind by its letter and colour.
    for cell in [
        "<td bgcolor=\"yellow\" border=\"1\">S start</td>",
        "<td bgcolor=\"orange\" border=\"1\">J junction</td>",
        "<td bgcolor=\"lightblue\" border=\"1\">C corner</td>",
        "<td bgcolor=\"white\" border=\"1\">D dead end</td>",
        "<td bgcolor=\"green\" border=\"1\">T target</td>",
    ] {
        assert!(dot.contains(cell), "{cell} missing from the legend:\n{dot}");
    }
}

/// Height is drawn as a receding axis: a place 0.02 m below the start (a gear lever's
/// push-down) is drawn 0.02·cos 45° m down and to the left of it, 0.2828 in at 20 in/m,
/// instead of on top of it.
#[test]
fn dot_draws_a_place_below_another_beside_it() {
    let mut g = graph_at_the_origin("push-down");
    g.add_node(
        NodeState::at(Pose::from_position(Vec3::new(0.0, 0.0, -0.02))),
        SearchTable::default(),
    )
    .unwrap();
    let fixed = DotConfig {
        min_node_spacing_in: 0.0,
        ..DotConfig::default()
    };
    let dot = g.to_dot(&fixed);
    assert!(dot.contains("pos=\"0.0000,0.0000!\""), "{dot}");
    assert!(dot.contains("pos=\"-0.2828,-0.2828!\""), "{dot}");
}

/// A small mechanism is drawn at a larger scale, so that its closest nodes lie an inch
/// apart and their labels fit: two places 0.02 m apart at 1 in / 0.02 m = 50 in/m; a maze's
/// 0.1 m cells keep the least scale of 20 in/m (2 in apart).
#[test]
fn dot_draws_close_nodes_an_inch_apart() {
    let mut g = graph_at_the_origin("lanes");
    g.add_node(
        NodeState::at(Pose::from_position(Vec3::new(0.02, 0.0, 0.0))),
        SearchTable::default(),
    )
    .unwrap();
    let dot = g.to_dot(&DotConfig::default());
    assert!(dot.contains("pos=\"1.0000,0.0000!\""), "{dot}");
    let cells = maze_graph().to_dot(&DotConfig::default());
    assert!(cells.contains("pos=\"3.0000,1.0000!\""), "{cells}");
}

fn load_err(text: &str) -> GraphError {
    TaskGraph::from_ron(text, "g.ron").unwrap_err()
}

/// A κ = 0 graph of world `name` with its start node at the origin and nothing else.
fn graph_at_the_origin(name: &str) -> TaskGraph {
    TaskGraph::new(
        contex::graph::GraphConfig {
            world: contex::graph::WorldId {
                name: name.into(),
                hash: contex::graph::WorldHash(1),
            },
            kappa: 0,
            lever_m: 0.05,
        },
        NodeState::at(Pose::IDENTITY),
        SearchTable::default(),
    )
    .unwrap()
}

fn small_text() -> String {
    // Two nodes, one edge each way; compact enough to edit by string replacement.
    let mut g = graph_at_the_origin("tube");
    let b = Pose::from_position(Vec3::new(0.2, 0.0, 0.0));
    let end = g
        .add_node(NodeState::at(b), SearchTable::default())
        .unwrap();
    let [p, _] = probes();
    g.add_edge(g.start(), end, straight_edge(Pose::IDENTITY, b, p, 5, true))
        .unwrap();
    g.add_edge(
        end,
        g.start(),
        straight_edge(b, Pose::IDENTITY, p, 5, false),
    )
    .unwrap();
    g.to_ron()
}

#[test]
fn truncated_file_is_a_syntax_error_with_a_place() {
    let text = small_text();
    let e = load_err(&text[..text.len() / 2]);
    let msg = e.to_string();
    assert!(
        matches!(e, GraphError::Syntax { line, .. } if line > 1),
        "{msg}"
    );
    assert!(msg.starts_with("g.ron:"), "{msg}");
    assert!(!msg.contains('\n'), "{msg}");
    assert!(load_err("").to_string().starts_with("g.ron:"));
}

#[test]
fn other_or_missing_version_is_named_as_such() {
    let text = small_text();
    let e = load_err(&text.replacen("version: 1,", "version: 99,", 1));
    assert!(
        matches!(
            e,
            GraphError::UnsupportedVersion {
                found: 99,
                line: 2,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("version 1"), "{e}");
    let e = load_err(&text.replacen("version: 1,", "", 1));
    assert!(matches!(e, GraphError::MissingVersion { .. }), "{e}");
}

#[test]
fn dangling_edge_names_the_field_and_line() {
    let text = small_text();
    let bad = text.replacen("to: 1,", "to: 7,", 1);
    assert_ne!(bad, text);
    let e = load_err(&bad);
    let msg = e.to_string();
    let GraphError::Invalid { field, line, .. } = &e else {
        panic!("{msg}")
    };
    assert_eq!(field, "edges[0].to");
    let want = bad.lines().position(|l| l.contains("to: 7,")).unwrap() + 1;
    assert_eq!(*line, want, "{msg}");
    assert!(msg.contains("node 7 does not exist"), "{msg}");
    assert!(msg.contains("nodes 0, 1"), "{msg}");
}

#[test]
fn nan_is_refused_with_its_field() {
    let text = small_text();
    // The end node's x position.
    let bad = text.replacen("0.2,", "NaN,", 1);
    assert_ne!(bad, text);
    let e = load_err(&bad);
    assert!(e.to_string().contains("finite"), "{e}");
    // A NaN inside a primitive fails the DMP's own validation, with a place.
    let at = text.find("weights: [").unwrap();
    let mut bad = text.clone();
    let comma = at + text[at..].find(',').unwrap();
    let open = at + "weights: [".len() + text[at + "weights: [".len()..].find('(').unwrap();
    bad.replace_range(open + 1..comma, "NaN");
    let e = load_err(&bad);
    assert!(matches!(e, GraphError::Syntax { .. }), "{e}");
    assert!(e.to_string().contains("weights"), "{e}");
}

/// A zero goal quaternion in a CDMP edge cannot be normalised (it would become NaN), so a
/// graph file holding one is refused on reading, with its place, rather than read into a
/// graph that `export --format ron` would write and contex then refuse.
#[test]
fn a_zero_goal_quaternion_is_refused_on_reading_with_its_place() {
    let text = std::fs::read_to_string(golden("example.ron")).unwrap();
    let goal = "goal: (position_m: (0.15, 0.05, 0.0), orientation: (0.0, 0.0, 0.0, 1.0))";
    assert!(text.contains(goal));
    let bad = text.replacen(
        goal,
        "goal: (position_m: (0.15, 0.05, 0.0), orientation: (0.0, 0.0, 0.0, 0.0))",
        1,
    );
    let e = load_err(&bad);
    let msg = e.to_string();
    assert!(
        matches!(e, GraphError::Syntax { line, .. } if line > 1),
        "{msg}"
    );
    assert!(msg.starts_with("g.ron:") && !msg.contains('\n'), "{msg}");
    assert!(msg.contains("goal.orientation"), "{msg}");
    assert!(!msg.contains("NaN"), "{msg}");
    // The command line refuses it the same way and writes nothing.
    let file = cli::scratch("graph-files", "zero-goal.ron");
    std::fs::write(&file, &bad).unwrap();
    let out = cli::scratch("graph-files", "zero-goal-out.ron");
    let _ = std::fs::remove_file(&out);
    let o = cli::contex(&[
        "export",
        file.to_str().unwrap(),
        "--format",
        "ron",
        "-o",
        out.to_str().unwrap(),
    ]);
    let err = cli::stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!out.exists());
}

#[test]
fn wrong_kind_and_unknown_field_are_refused() {
    let text = small_text();
    let e = load_err(&text.replacen("kind: Degree0", "kind: Decision", 1));
    assert!(
        matches!(&e, GraphError::Invalid { field, .. } if field == "nodes[1].kind"),
        "{e}"
    );
    let e = load_err(&text.replacen("kappa: 0,", "kappa: 0, colour: 3,", 1));
    assert!(e.to_string().contains("colour"), "{e}");
}

#[test]
fn ids_with_holes_survive_a_round_trip() {
    let mut g = maze_graph();
    let mid = g.nodes().nth(3).unwrap().0;
    g.remove_node(mid).unwrap();
    let e = g.edges().nth(2).unwrap().0;
    g.remove_edge(e);
    assert_task_graph_consistent(&g);
    let back = TaskGraph::from_ron(&g.to_ron(), "holes.ron").unwrap();
    assert_eq!(back, g);
    assert_eq!(back.node(mid).map(|_| ()), None);
    assert_eq!(back.kind(back.start()), Some(NodeKind::Start));
}

#[test]
fn turned_poses_round_trip_bit_for_bit() {
    let mut g = maze_graph();
    let p = Pose {
        position_m: Vec3::new(0.01, 0.02, 0.03),
        orientation: Quat::from_euler_angles(0.3, -1.2, 2.9),
    };
    g.add_node(NodeState::at(p), SearchTable::default())
        .unwrap();
    let back = TaskGraph::from_ron(&g.to_ron(), "turned.ron").unwrap();
    assert_eq!(back, g);
}
