//! `contex learn --task` and `contex run --task`: a goal sequence of the world file (the
//! gearbox's shift-up, Simonič 2024, Sec. 4.3) learned on the discovered graph, and the errors
//! a user meets on the way.

#[path = "common/cli.rs"]
mod cli;
use cli::*;

use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    cli::scratch("learn_task_cli", name)
}

/// The discovered gearbox graph, in a file of each test's own.
fn gearbox_graph(name: &str) -> PathBuf {
    let path = scratch(name);
    let o = contex(&["explore", "gearbox", "-o", path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    path
}

/// By hand, from neutral at the 3/4 lane: 1/2 lane, gear 1, 1/2 lane, gear 2 (4 edges),
/// 1/2 lane, 3/4 lane, gear 3 (3), 3/4 lane, gear 4 (2), 3/4 lane, 5 lane, gear 5 (3):
/// 12 edges. With the constant reward every run's greedy policy becomes that walk.
#[test]
fn the_shift_sequence_is_learned_on_the_gearbox_graph() {
    let graph = gearbox_graph("shift.ron");
    let csv = scratch("shift.csv");
    let o = contex(&[
        "learn",
        graph.to_str().unwrap(),
        "--task",
        "shift-up",
        "--mode",
        "graph",
        "--reward",
        "constant",
        "--runs",
        "4",
        "--episodes",
        "20",
        "--csv",
        csv.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["task"], "shift-up");
    assert_eq!(v["optimal_edges"], 12);
    assert_eq!(v["convergence"]["converged"], 4, "{}", v["convergence"]);
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 21);
}

#[test]
fn an_unknown_task_is_one_line_naming_the_known_ones_and_writes_nothing() {
    let graph = gearbox_graph("unknown.ron");
    let csv = scratch("unknown.csv");
    let _ = std::fs::remove_file(&csv);
    let o = contex(&[
        "learn",
        graph.to_str().unwrap(),
        "--task",
        "shift-down",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        err.trim_end(),
        "contex: world `gearbox` has no task `shift-down` (its tasks: shift-up)"
    );
    assert!(!csv.exists());
    // Flat Q-learning has no graph nodes to check the goals on.
    let o = contex(&[
        "learn",
        graph.to_str().unwrap(),
        "--task",
        "shift-up",
        "--algo",
        "flat-q",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("does not take a goal sequence"));
}

#[test]
fn a_task_goal_that_is_not_near_is_refused_with_its_place() {
    let text = include_str!("../worlds/gearbox.ron").replacen(
        "Near(point: [-0.04, -0.05, 0.0], radius_m: 0.015)",
        "JointAbove(joint: 0, value: 0.1)",
        1,
    );
    let path = scratch("bad-task.ron");
    std::fs::write(&path, &text).unwrap();
    let o = contex(&["world", "check", path.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    let line = text.lines().position(|l| l.contains("JointAbove")).unwrap() + 1;
    assert!(
        err.contains(&format!("{}:{line}:", path.display())),
        "{err} (expected line {line})"
    );
    assert!(err.contains("tasks[0].goals[1]"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}
