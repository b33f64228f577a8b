//! Every long command stops at its budget (`--max-robot-time`, `--max-wall-time`) with exit
//! code 4, one line naming the flag, and what it had so far written as `*.partial.*` files
//! that contex reads back; counts beyond their documented caps are refused with exit code 1
//! and a line naming the flag or the file, line, column and field.

#[path = "common/cli.rs"]
mod cli;

use cli::{contex, scratch, stderr};
use contex::graph::TaskGraph;
use contex::skills::SkillFile;
use rand::SeedableRng;

/// Exit code 4, one line naming `flag`, no panic.
fn assert_spent(o: &std::process::Output, flag: &str) -> String {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(4), "{e}");
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    assert!(e.contains(flag), "{e}");
    e
}

/// The data rows of a CSV file.
fn rows(path: &std::path::Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines().count() - 1
}

#[test]
fn explore_stops_at_its_robot_time_budget_and_keeps_the_graph_found() {
    let out = scratch("bounded-explore", "maze.ron");
    let partial = out.with_extension("partial.ron");
    std::fs::remove_file(&partial).ok();
    let o = contex(&[
        "explore",
        "maze",
        "-o",
        out.to_str().unwrap(),
        "--max-robot-time",
        "20",
    ]);
    let e = assert_spent(&o, "--max-robot-time");
    assert!(e.contains("20 s of robot time"), "{e}");
    assert!(e.contains(partial.to_str().unwrap()), "{e}");
    assert!(
        !out.exists(),
        "a cut discovery wrote the whole graph's file"
    );
    let g = TaskGraph::load(&partial).unwrap_or_else(|e| panic!("{e}"));
    // The maze has 10 nodes; 20 s of robot time find some of them, not all.
    assert!(
        (2..10).contains(&g.node_count()),
        "{} nodes",
        g.node_count()
    );
}

#[test]
fn explore_stops_at_its_wall_time_budget() {
    let out = scratch("bounded-explore-wall", "maze.ron");
    let o = contex(&[
        "explore",
        "maze",
        "-o",
        out.to_str().unwrap(),
        "--max-wall-time",
        "0.02",
    ]);
    let e = assert_spent(&o, "--max-wall-time");
    assert!(e.contains("wall-clock time"), "{e}");
}

#[test]
fn learning_in_the_world_stops_at_its_budget_and_keeps_every_episode() {
    let q = scratch("bounded-learn", "q.csv");
    let runs = scratch("bounded-learn", "runs.csv");
    let curve = scratch("bounded-learn", "curve.csv");
    let (q_partial, runs_partial) = (
        q.with_extension("partial.csv"),
        runs.with_extension("partial.csv"),
    );
    for p in [&q_partial, &runs_partial] {
        std::fs::remove_file(p).ok();
    }
    let graph = concat!(env!("CARGO_MANIFEST_DIR"), "/graphs/example.ron");
    let o = contex(&[
        "learn",
        graph,
        "--mode",
        "world",
        "--runs",
        "3",
        "--episodes",
        "5",
        "--max-robot-time",
        "100",
        "--q-table",
        q.to_str().unwrap(),
        "--runs-csv",
        runs.to_str().unwrap(),
        "--csv",
        curve.to_str().unwrap(),
    ]);
    let e = assert_spent(&o, "--max-robot-time");
    assert!(
        e.starts_with("contex: learning did not finish within 100 s"),
        "{e}"
    );
    // The episodes run up to and including the one that spent the budget.
    let n = rows(&runs_partial);
    assert!((1..15).contains(&n), "{n} episodes kept");
    assert!(e.contains(&format!("the {n} episodes")), "{e}");
    let spent: f64 = std::fs::read_to_string(&runs_partial)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(6).unwrap().parse::<f64>().unwrap())
        .sum();
    assert!(spent > 100.0, "{spent} s of robot time kept");
    assert!(rows(&q_partial) > 0);
    for p in [&q, &runs, &curve] {
        assert!(!p.exists(), "{} written by a cut run", p.display());
    }
}

#[test]
fn skill_training_stops_at_its_budget_and_keeps_the_skill_learned_so_far() {
    let out = scratch("bounded-skill", "door.ron");
    let csv = scratch("bounded-skill", "door.csv");
    let (partial, csv_partial) = (
        out.with_extension("partial.ron"),
        csv.with_extension("partial.csv"),
    );
    for p in [&partial, &csv_partial] {
        std::fs::remove_file(p).ok();
    }
    // One update of the lever door's PI² (10 roll-outs and 3 evaluations) takes more than
    // 20 s of robot time: training ends after the first.
    let o = contex(&[
        "skill",
        "train",
        "lever-door",
        "-o",
        out.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--max-robot-time",
        "20",
    ]);
    let e = assert_spent(&o, "--max-robot-time");
    assert!(e.contains("the skill after update 1 of"), "{e}");
    assert!(!out.exists() && !csv.exists());
    let learned = SkillFile::load(&partial).unwrap_or_else(|e| panic!("{e}"));
    let built_in = SkillFile::resolve("lever-door").unwrap();
    assert_eq!(learned.name, built_in.name);
    assert_ne!(learned.task, built_in.task, "no parameters learned");
    assert_eq!(rows(&csv_partial), 1);
}

#[test]
fn run_keeps_the_partial_graph_when_discovery_is_cut() {
    let dir = scratch("bounded-run-explore", "out");
    std::fs::remove_dir_all(&dir).ok();
    let o = contex(&[
        "run",
        "maze",
        "-o",
        dir.to_str().unwrap(),
        "--max-robot-time",
        "30",
    ]);
    let e = assert_spent(&o, "--max-robot-time");
    assert!(e.contains("discovery of `maze`"), "{e}");
    TaskGraph::load(&dir.join("graph.partial.ron")).unwrap_or_else(|e| panic!("{e}"));
    assert!(!dir.join("summary.json").exists());
}

#[test]
fn run_keeps_the_graph_and_the_episodes_when_learning_is_cut() {
    let dir = scratch("bounded-run-learn", "out");
    std::fs::remove_dir_all(&dir).ok();
    // Discovery of the maze takes about 230 s of robot time, every learning episode 10–60 s.
    let o = contex(&[
        "run",
        "maze",
        "-o",
        dir.to_str().unwrap(),
        "--runs",
        "2",
        "--episodes",
        "4",
        "--max-robot-time",
        "320",
    ]);
    let e = assert_spent(&o, "--max-robot-time");
    assert!(e.contains("learning did not finish"), "{e}");
    TaskGraph::load(&dir.join("graph.ron")).unwrap_or_else(|e| panic!("{e}"));
    assert!(rows(&dir.join("runs.partial.csv")) >= 1);
    assert!(rows(&dir.join("q_table.partial.csv")) >= 1);
    for name in ["summary.json", "curve.csv", "runs.csv", "q_table.csv"] {
        assert!(!dir.join(name).exists(), "{name} written by a cut run");
    }
}

/// Exit code 1, one line naming `what`, no panic.
fn assert_refused(args: &[&str], what: &str) {
    let o = contex(args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
    assert_eq!(e.trim_end().lines().count(), 1, "{args:?}: {e}");
    assert!(e.contains(what), "{args:?}: {e}");
}

#[test]
fn budgets_outside_their_range_are_refused() {
    for flag in ["--max-robot-time", "--max-wall-time"] {
        for v in ["0", "NaN", "inf", "1e99"] {
            assert_refused(&["explore", "maze", &format!("{flag}={v}")], flag);
        }
    }
    assert_refused(
        &["skill", "train", "lever-door", "--max-robot-time=0"],
        "--max-robot-time",
    );
}

#[test]
fn learning_counts_beyond_their_caps_are_refused() {
    let graph = concat!(env!("CARGO_MANIFEST_DIR"), "/graphs/example.ron");
    for (args, what) in [
        (
            &["learn", graph, "--runs", "1001"][..],
            "--runs 1001: expected 1 to 1000",
        ),
        (&["learn", graph, "--runs", "4294967295"], "--runs"),
        (
            &["learn", graph, "--episodes", "10001"],
            "--episodes 10001: expected 1 to 10000",
        ),
        (&["learn", graph, "--max-steps", "1000001"], "--max-steps"),
        (&["run", "maze", "--runs", "0"], "--runs 0"),
        (&["run", "maze", "--episodes", "4294967295"], "--episodes"),
        (&["results", "--runs", "1001"], "--runs"),
        (
            &["results", "--jobs", "257"],
            "--jobs 257: expected 1 to 256",
        ),
        (&["results", "--jobs", "0"], "--jobs 0"),
    ] {
        assert_refused(args, what);
    }
}

#[test]
fn discovery_and_skill_counts_beyond_their_caps_are_refused() {
    for (args, what) in [
        (
            &["explore", "maze", "--kappa", "17"][..],
            "--kappa 17: expected 0 to 16",
        ),
        (&["explore", "maze", "--kappa", "4294967295"], "--kappa"),
        (
            &["explore", "maze", "--basis", "1"],
            "--basis 1: expected 2 to 100000",
        ),
        (&["explore", "maze", "--basis", "100001"], "--basis 100001"),
        (
            &["skill", "train", "lever-door", "--episodes", "10001"],
            "--episodes 10001: expected 1 to 10000",
        ),
        (
            &[
                "skill",
                "train",
                "lever-door",
                "--episodes",
                "18446744073709551615",
            ],
            "--episodes",
        ),
    ] {
        assert_refused(args, what);
    }
}

#[test]
fn a_graph_file_with_kappa_beyond_its_cap_is_refused_naming_the_field() {
    let text = include_str!("../graphs/example.ron").replacen("kappa: 0,", "kappa: 17,", 1);
    let e = TaskGraph::from_ron(&text, "g.ron").unwrap_err().to_string();
    assert!(e.starts_with("g.ron:7:"), "{e}");
    assert!(e.contains("`kappa`") && e.contains("κ ≤ 16"), "{e}");
}

#[test]
fn a_learning_batch_beyond_its_caps_is_refused_by_the_library() {
    use contex::learn::{run_many, GraphEnv, LearnError, QLambdaConfig, RunsConfig};
    let g = TaskGraph::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/graphs/example.ron"
    )))
    .unwrap();
    let view = g.to_learn();
    let env = GraphEnv::with_goals(view.edges.clone(), view.start, &view.targets).unwrap();
    for (runs, episodes, field) in [(1001, 1, "runs"), (1, 10_001, "episodes"), (0, 1, "runs")] {
        let r = run_many(
            &QLambdaConfig::default(),
            &RunsConfig { runs, episodes },
            |_| Ok(env.clone()),
            &mut (),
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(0),
        );
        match r {
            Err(LearnError::Config(c)) => assert_eq!(c.field, field),
            other => panic!("{runs} x {episodes}: {:?}", other.map(|_| ())),
        }
    }
}

/// The default robot-time budget (20 tours of the world) lets discovery of every built-in
/// world finish; the gearbox comes closest (about 16 tours).
#[test]
fn the_default_budget_lets_every_built_in_world_be_explored() {
    // In a folder of its own: a failed discovery leaves NAME.partial.ron where it runs.
    let dir = scratch("bounded-defaults", "x");
    let dir = dir.parent().unwrap();
    for name in contex::world::builtin_names() {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_contex"))
            .args(["explore", name, "--json"])
            .current_dir(dir)
            .output()
            .unwrap();
        // Not code 4; other endings are discovery's own (the lever door never sees its goal
        // without its leaf skill, exit 3).
        assert_ne!(o.status.code(), Some(4), "{name}: {}", stderr(&o));
        assert!(
            !stderr(&o).contains("--max-robot-time"),
            "{name}: {}",
            stderr(&o)
        );
    }
}
