//! Properties of random small task graphs: the RON file reads back equal (and rewrites the
//! same bytes), the DOT picture has one node line per node, and every graph stays consistent
//! through additions and removals.

mod graph_common;

use contex::graph::{
    assert_task_graph_consistent, DotConfig, GraphConfig, NodeState, SearchStatus, SearchTable,
    Statistics, TaskEdge, TaskGraph, WorldHash, WorldId,
};
use contex::math::{Pose, Quat, Vec3};
use graph_common::{planar_directions, probes, straight_edge};
use proptest::prelude::*;

#[derive(Clone, Debug)]
struct Plan {
    kappa: usize,
    poses: Vec<(f64, f64, f64)>,
    edges: Vec<(usize, usize, usize, bool)>,
    remove_nodes: Vec<usize>,
    remove_edges: Vec<usize>,
    target: Option<usize>,
    statuses: Vec<u8>,
}

fn plan() -> impl Strategy<Value = Plan> {
    (0usize..3, 1usize..7).prop_flat_map(|(kappa, n)| {
        (
            Just(kappa),
            prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -3.0f64..3.0), n),
            prop::collection::vec((0..n, 0..n, 0usize..3, any::<bool>()), 0..10),
            prop::collection::vec(0..n, 0..2),
            prop::collection::vec(0usize..10, 0..3),
            prop::option::of(0..n),
            prop::collection::vec(0u8..3, 8),
        )
            .prop_map(
                |(kappa, poses, edges, remove_nodes, remove_edges, target, statuses)| Plan {
                    kappa,
                    poses,
                    edges,
                    remove_nodes,
                    remove_edges,
                    target,
                    statuses,
                },
            )
    })
}

fn pose((x, y, angle): (f64, f64, f64)) -> Pose {
    Pose {
        position_m: Vec3::new(x, y, 0.0),
        orientation: Quat::from_axis_angle(&Vec3::z_axis(), angle),
    }
}

/// Three fitted edges reused by every case, so a case costs no DMP fit.
fn prototypes() -> Vec<TaskEdge> {
    let [a, b] = probes();
    let o = Pose::IDENTITY;
    let p = Pose::from_position(Vec3::new(0.1, 0.0, 0.0));
    let q = Pose::from_position(Vec3::new(0.0, -0.2, 0.0));
    vec![
        straight_edge(o, p, a, 5, false),
        straight_edge(p, q, b, 7, true),
        straight_edge(q, o, a, 3, false),
    ]
}

fn build(plan: &Plan, protos: &[TaskEdge]) -> TaskGraph {
    let config = GraphConfig {
        world: WorldId {
            name: "random \"maze\"".into(),
            hash: WorldHash(0xdead_beef),
        },
        kappa: plan.kappa,
        lever_m: 0.05,
    };
    let poses: Vec<Pose> = plan.poses.iter().copied().map(pose).collect();
    let table = |k: usize| {
        let mut t = SearchTable::new(&planar_directions(), &probes());
        let s = [
            SearchStatus::Untried,
            SearchStatus::Examined,
            SearchStatus::Impossible,
        ];
        for (i, e) in t.entries().to_vec().iter().enumerate() {
            t.set(e.direction, e.probe, s[plan.statuses[(i + k) % 8] as usize]);
        }
        t
    };
    let state = |i: usize| NodeState::padded(poses[i], &poses[..i], plan.kappa);
    let mut g = TaskGraph::new(config, state(0), table(0)).unwrap();
    let mut ids = vec![g.start()];
    for i in 1..poses.len() {
        ids.push(g.add_node(state(i), table(i)).unwrap());
    }
    let mut edge_ids = Vec::new();
    for &(a, b, k, keep) in &plan.edges {
        let mut e = protos[k].clone();
        if !keep {
            e.path = None;
        }
        edge_ids.push(g.add_edge(ids[a], ids[b], e).unwrap());
    }
    if let Some(t) = plan.target {
        if ids[t] != g.start() {
            g.set_target(ids[t], true).unwrap();
        }
    }
    for &k in &plan.remove_edges {
        if let Some(&e) = edge_ids.get(k) {
            g.remove_edge(e);
        }
    }
    for &i in &plan.remove_nodes {
        // The start cannot be removed: that is an error, not a panic. Removing a node
        // twice is an error too.
        let r = g.remove_node(ids[i]);
        if i == 0 {
            assert!(r.is_err());
        }
    }
    g.statistics = Statistics {
        passes: plan.edges.len() as u32,
        robot_time_s: 1.5,
        path_length_m: 0.25,
        nodes: g.node_count() as u32,
        edges: g.edge_count() as u32,
        // A graph file always holds 0 here (wall-clock time is not reproducible).
        wall_clock_ms: 0,
    };
    g
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn ron_round_trip_is_equal_and_stable(plan in plan()) {
        let protos = prototypes();
        let g = build(&plan, &protos);
        assert_task_graph_consistent(&g);
        let text = g.to_ron();
        let back = TaskGraph::from_ron(&text, "random.ron").map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(&back, &g);
        prop_assert_eq!(back.to_ron(), text);
        assert_task_graph_consistent(&back);
    }

    #[test]
    fn dot_has_one_line_per_node_and_edge(plan in plan()) {
        let protos = prototypes();
        let g = build(&plan, &protos);
        let dot = g.to_dot(&DotConfig::default());
        let node_lines = dot.lines().filter(|l| l.trim_start().starts_with('n') && l.contains("fillcolor=")).count();
        let edge_lines = dot.lines().filter(|l| l.contains(" -> ")).count();
        prop_assert_eq!(node_lines, g.node_count());
        prop_assert_eq!(edge_lines, g.edge_count());
        for (id, _) in g.nodes() {
            let prefix = format!("    n{} [", id.0);
            prop_assert_eq!(dot.lines().filter(|l| l.starts_with(&prefix)).count(), 1);
        }
    }

    #[test]
    fn every_node_finds_itself(plan in plan()) {
        let protos = prototypes();
        let g = build(&plan, &protos);
        for (id, n) in g.nodes() {
            let found = g.find_node(&n.state.pose, &n.state.history, 1e-9).unwrap();
            // Another node may share the state exactly (random poses rarely do); then the
            // lower id wins.
            prop_assert!(found <= id);
            prop_assert_eq!(&g.node(found).unwrap().state, &n.state);
        }
        let view = g.to_learn();
        prop_assert_eq!(view.edges.num_nodes() as usize, g.node_count());
        prop_assert_eq!(view.edges.edges().len(), g.edge_count());
        prop_assert_eq!(view.graph_node(view.start), Some(g.start()));
    }
}
