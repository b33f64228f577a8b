//! `contex run` on a world that names a leaf skill: the lever door, whose opening
//! constraint following cannot find, is explored, its door-opening force profile learned by
//! PI² (Kalakrishnan et al. 2011) and added as an edge, the walk learned by Q(λ) and executed
//! in the world; a leaf that names no known skill is a one-line error with nothing written.

use std::path::{Path, PathBuf};
use std::process::Command;

use contex::graph::{EdgePrimitive, TaskGraph};

fn contex() -> Command {
    Command::new(env!("CARGO_BIN_EXE_contex"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("contex-skill-run-{tag}-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run_lever_door(out: &Path) -> serde_json::Value {
    let o = contex()
        .args([
            "run",
            "lever-door",
            "--runs",
            "2",
            "--episodes",
            "3",
            "--seed",
            "0",
            "--json",
        ])
        .arg("-o")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn exploration_alone_does_not_open_the_lever_door() {
    // Why the door needs a leaf skill: the discovered graph has no target. `explore` writes
    // its summary, lists the missing goal under `warnings` and exits 3.
    let o = contex()
        .args(["explore", "lever-door", "--seed", "0", "--json"])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("never saw the goal signal"));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let kinds: Vec<&str> = s["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n["kind"].as_str().unwrap())
        .collect();
    assert!(!kinds.contains(&"Target"), "{kinds:?}");
    assert_eq!(s["warnings"].as_array().map(Vec::len), Some(1), "{s}");
    // Accepted on request.
    let o = contex()
        .args(["explore", "lever-door", "--seed", "0", "--allow-no-goal"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn run_lever_door_learns_the_pi2_leaf_and_opens_the_door() {
    let dir = temp_dir("door");
    let s = run_lever_door(&dir);
    let leaves = s["leaves"].as_array().unwrap();
    assert_eq!(leaves.len(), 1, "{s}");
    let leaf = &leaves[0];
    assert_eq!(leaf["learner"], "PI²");
    // The acceptance budget: the noiseless profile opens the door by 110 trials (paper: 110)
    // and still does after the last update.
    assert!(leaf["trials"].as_u64().unwrap() <= 110, "{leaf}");
    assert!(
        leaf["success_after_trials"]
            .as_u64()
            .is_some_and(|t| t <= 110),
        "{leaf}"
    );
    assert_eq!(leaf["goal_reached"], true, "{leaf}");
    assert_eq!(leaf["completed"], true, "{leaf}");
    // The cost curve of the noiseless profile falls.
    let curve: Vec<f64> = leaf["curve"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(curve.last().unwrap() < &(0.5 * curve[0]), "{curve:?}");

    // Q(λ) learned the walk over the leaf edge and the executed walk opened the door.
    let leaf_edge = leaf["edge"].as_u64().unwrap();
    let e = &s["execution"];
    assert_eq!(e["success"], true, "{e}");
    assert_eq!(e["end"], "Goal", "{e}");
    assert_eq!(e["edges"], serde_json::json!([leaf_edge]), "{e}");
    assert_eq!(s["discovery"]["targets"], 1, "{s}");

    // graph.ron holds the learned force profile on that edge (not the zero profile of the
    // skill file) and reads back; the head is the target.
    let text = std::fs::read_to_string(dir.join("graph.ron")).unwrap();
    let g = TaskGraph::from_ron(&text, "graph.ron").unwrap_or_else(|e| panic!("{e}"));
    let (_, from, to, edge) = g
        .edges()
        .find(|(id, ..)| u64::from(id.0) == leaf_edge)
        .expect("the leaf edge");
    assert_eq!(from, g.start());
    assert!(g.node(to).unwrap().is_target());
    let EdgePrimitive::ForceProfile(f) = &edge.primitive else {
        panic!("a force-profile edge: {:?}", edge.primitive.name())
    };
    let peak = f
        .forces
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak > 1.0, "learned forces, peak {peak} N");
    let dot = std::fs::read_to_string(dir.join("graph.dot")).unwrap();
    assert!(dot.contains(&format!("n{} -> n{}", from.0, to.0)), "{dot}");
    for f in ["curve.csv", "curve.svg", "summary.json"] {
        assert!(dir.join(f).exists(), "{f}");
    }

    // Same seed, same leaf: the training is deterministic.
    let again = run_lever_door(&dir);
    assert_eq!(again["leaves"], s["leaves"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_leaf_naming_an_unknown_skill_is_one_line_and_writes_nothing() {
    let dir = temp_dir("bad");
    let text = std::fs::read_to_string(format!(
        "{}/worlds/lever-door.ron",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let world = dir.join("door.ron");
    std::fs::write(
        &world,
        text.replace("(skill: \"lever-door\")", "(skill: \"no-such-skill\")"),
    )
    .unwrap();
    let out = dir.join("out");
    let o = contex()
        .arg("run")
        .arg(&world)
        .args(["--runs", "1", "--episodes", "1", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("explore.leaves[0].skill") && err.contains("no-such-skill"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");

    // An empty skill name is caught when the world file is read, with its line.
    std::fs::write(
        &world,
        text.replace("(skill: \"lever-door\")", "(skill: \"\")"),
    )
    .unwrap();
    let o = contex()
        .args(["world", "check"])
        .arg(&world)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    let line = text.lines().position(|l| l.contains("leaves:")).unwrap() + 1;
    assert!(
        err.contains(&format!("door.ron:{line}:")) && err.contains("explore.leaves[0].skill"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
