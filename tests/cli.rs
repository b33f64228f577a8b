//! End-to-end tests of the `contex` binary on the built-in worlds.

#[path = "common/cli.rs"]
mod cli;
use cli::*;

use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    cli::scratch("cli", name)
}

#[test]
fn world_check_succeeds_on_every_built_in_world() {
    let list = contex(&["world", "list"]);
    assert!(list.status.success());
    let names: Vec<String> = stdout(&list)
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(String::from))
        .collect();
    for required in ["maze", "maze-locked", "door", "gearbox", "bayonet"] {
        assert!(
            names.iter().any(|n| n == required),
            "{required} missing from {names:?}"
        );
    }
    for name in &names {
        let o = contex(&["world", "check", name, "--json"]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(
            v["nodes"].as_array().is_some_and(|n| !n.is_empty()),
            "{name}"
        );
        assert!(v["edges"].is_array(), "{name}");
        let kinds: Vec<&str> = v["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|n| n["kind"].as_str())
            .collect();
        assert!(kinds.contains(&"Target"), "{name}: {kinds:?}");
    }
}

#[test]
fn a_generated_30x30_maze_checks_and_is_deterministic() {
    let a = scratch("m30a.ron");
    let b = scratch("m30b.ron");
    for p in [&a, &b] {
        let o = contex(&[
            "world",
            "new",
            "maze",
            "--size",
            "30x30",
            "--seed",
            "7",
            "-o",
            p.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let o = contex(&["world", "check", a.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["nodes"].as_array().unwrap().len() > 100);
}

#[test]
fn broken_world_files_fail_with_one_line_naming_the_place() {
    let good = stdout(&contex(&[
        "world", "new", "maze", "--size", "3x3", "--seed", "1",
    ]));
    assert!(
        good.contains("stiffness_n_per_m: 50000.0"),
        "the generated file has a wall stiffness"
    );
    let cases = [
        ("syntax", good.replacen("tubes: [", "tubes: [[", 1), "tubes"),
        (
            "unknown",
            good.replacen("clearance_m:", "clearence_m:", 1),
            "clearence_m",
        ),
        (
            "negative",
            good.replacen("stiffness_n_per_m: 50000.0", "stiffness_n_per_m: -5.0", 1),
            "stiffness_n_per_m",
        ),
        (
            "disconnected",
            good.replacen("tubes: [", "tubes: [\n            (0, 0),", 1),
            "tubes",
        ),
    ];
    for (name, text, field) in cases {
        let path = scratch(&format!("broken-{name}.ron"));
        std::fs::write(&path, text).unwrap();
        let o = contex(&["world", "check", path.to_str().unwrap()]);
        assert!(!o.status.success(), "{name} was accepted");
        let err = stderr(&o);
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
        assert!(
            err.contains(&format!("{}:", path.display())),
            "{name}: {err}"
        );
        assert!(
            err.split(':')
                .nth(2)
                .is_some_and(|l| l.trim().parse::<usize>().is_ok()),
            "{name} has no line: {err}"
        );
        assert!(err.contains(field), "{name} does not name {field}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
}

#[test]
fn follow_from_the_maze_start_reports_why_it_stopped() {
    for probe in ["+n", "-n"] {
        let o = contex(&[
            "follow",
            "maze",
            "--direction",
            "+x",
            "--probe",
            probe,
            "--json",
        ]);
        assert!(o.status.success(), "{probe}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let reason = v["reason"].as_str().unwrap();
        assert!(
            ["Stalled", "Goal", "NotPossible", "TimeLimit"].contains(&reason),
            "{reason}"
        );
        assert!(v["distance_m"].as_f64().unwrap() > 0.05, "{probe}: {v}");
    }
}

#[test]
fn the_same_seed_writes_the_same_path_bytes() {
    let run = |file: &str, seed: &str| {
        let p = scratch(file);
        let o = contex(&[
            "follow",
            "maze",
            "-d",
            "+x",
            "-p",
            "-n",
            "--seed",
            seed,
            "-o",
            p.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read(p).unwrap()
    };
    let a = run("a.csv", "5");
    assert_eq!(a, run("b.csv", "5"));
    assert_ne!(a, run("c.csv", "6"));
    assert!(String::from_utf8(a)
        .unwrap()
        .starts_with("t,x,y,z,qw,qx,qy,qz,"));
}

#[test]
fn bad_arguments_are_errors_not_panics() {
    for args in [
        &["follow", "maze", "--direction", "+q"][..],
        &["follow", "no-such-world", "--direction", "+x"],
        &["follow", "maze", "--direction", "+x", "--from", "1,2"],
        &["world", "new", "maze", "--size", "0x5"],
        &["world", "new", "maze", "--size", "axb"],
    ] {
        let o = contex(args);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(!stderr(&o).contains("panicked"), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn explore_finds_the_maze_ground_truth_and_writes_loadable_files() {
    let ron = scratch("maze-graph.ron");
    let dot = scratch("maze-graph.dot");
    let o = contex(&[
        "explore",
        "maze",
        "--json",
        "-o",
        ron.to_str().unwrap(),
        "--dot",
        dot.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let found: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let truth: serde_json::Value =
        serde_json::from_slice(&contex(&["world", "check", "maze", "--json"]).stdout).unwrap();
    assert_eq!(
        found["nodes"].as_array().unwrap().len(),
        truth["nodes"].as_array().unwrap().len()
    );
    assert_eq!(
        found["edges"].as_array().unwrap().len(),
        truth["edges"].as_array().unwrap().len()
    );
    for key in ["passes", "robot_time_s", "path_length_m", "wall_time_ms"] {
        assert!(
            found[key].as_f64().is_some_and(|v| v > 0.0),
            "{key}: {found}"
        );
    }
    // The RON file loads back and exports again.
    let o = contex(&["export", ron.to_str().unwrap(), "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&dot)
        .unwrap()
        .starts_with("digraph"));
}

#[test]
fn world_render_draws_every_built_in_world() {
    for name in ["maze", "maze-locked", "door", "gearbox", "bayonet"] {
        let out = scratch(&format!("{name}.svg"));
        let o = contex(&["world", "render", name, "-o", out.to_str().unwrap()]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let svg = std::fs::read_to_string(&out).unwrap();
        let truth: serde_json::Value =
            serde_json::from_slice(&contex(&["world", "check", name, "--json"]).stdout).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{name}"
        );
        // One circle per ground-truth node (the goal ring is drawn only for `Near` goals).
        let nodes = truth["nodes"].as_array().unwrap().len();
        let circles = svg.matches("<circle").count();
        assert!(
            circles == nodes || circles == nodes + 1,
            "{name}: {circles} circles for {nodes} nodes"
        );
    }
}

/// `contex bench` measures and reports (no time is asserted, only that the numbers are
/// there and the workloads did what they should): the CDMP reproduces its demonstration and
/// discovery finds every node of a 3x3 maze; a maze side out of range is a clear error.
#[test]
fn bench_reports_its_workloads() {
    let o = contex(&["bench", "--only", "dmp,discover", "--sizes", "3", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let d = &v["dmp"];
    assert!(d["fit_ms"].as_f64().unwrap() > 0.0, "{d}");
    assert!(d["rollout_ms"].as_f64().unwrap() > 0.0, "{d}");
    assert!(d["rms_position_m"].as_f64().unwrap() < 1e-3, "{d}");
    let m = &v["discover"][0];
    assert_eq!(m["maze"], "3x3");
    assert_eq!(m["nodes"], m["truth_nodes"], "{m}");
    assert!(m["robot_time_s"].as_f64().unwrap() > 0.0, "{m}");
    assert!(v.get("step").is_none() && v.get("learn").is_none(), "{v}");
    let o = contex(&[
        "bench",
        "--only",
        "discover",
        "--sizes",
        "3",
        "--strategy",
        "tour",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let m = &v["discover"][0];
    assert_eq!(m["strategy"], "Tour", "{m}");
    assert_eq!(m["nodes"], m["truth_nodes"], "{m}");
    assert_eq!(m["iterations"], 1, "{m}");

    let bad = contex(&["bench", "--only", "discover", "--sizes", "1"]);
    assert!(!bad.status.success());
    assert_eq!(
        stderr(&bad).trim(),
        "contex: --sizes: 1 is not a maze side in 2..=100"
    );
}

/// `contex run` without `-o` writes into `runs/WORLD-SEED/` under the working directory,
/// says so, and prints the commands that look at what it wrote; its graph.dot draws the
/// executed walk's edges bold. A user who only types `contex run` must find the results.
#[test]
fn run_without_an_output_directory_writes_into_runs_and_says_what_to_open() {
    let dir = scratch("run-default");
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    std::fs::create_dir_all(&dir).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_contex"))
        .args(["run", "--runs", "1", "--episodes", "3", "--seed", "2"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let runs = dir.join("runs").join("maze-2");
    for file in [
        "graph.ron",
        "graph.dot",
        "curve.csv",
        "curve.svg",
        "runs.csv",
        "q_table.csv",
        "summary.json",
    ] {
        assert!(runs.join(file).is_file(), "{file} missing");
        assert!(
            out.contains(&format!("wrote runs/maze-2/{file}")),
            "{file} not reported:\n{out}"
        );
    }
    let next = out
        .split("\nnext:\n")
        .nth(1)
        .unwrap_or_else(|| panic!("{out}"));
    for hint in [
        "open runs/maze-2/curve.svg",
        "dot -Tsvg runs/maze-2/graph.dot -o runs/maze-2/graph.svg",
        "contex learn runs/maze-2/graph.ron",
        "contex run maze --rrd runs/maze-2/run.rrd",
    ] {
        assert!(next.contains(hint), "`{hint}` missing from:\n{next}");
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(runs.join("summary.json")).unwrap()).unwrap();
    let walk = summary["execution"]["edges"].as_array().unwrap();
    assert!(!walk.is_empty(), "{summary}");
    let dot = std::fs::read_to_string(runs.join("graph.dot")).unwrap();
    let bold = dot.lines().filter(|l| l.contains("penwidth=2.5")).count();
    let distinct: std::collections::BTreeSet<_> = walk.iter().map(|e| e.to_string()).collect();
    assert_eq!(bold, distinct.len(), "{dot}");
    assert!(dot.contains("the learned walk"), "{dot}");

    // A second run of the same world and seed replaces the files, and says so.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_contex"))
        .args([
            "run",
            "--runs",
            "1",
            "--episodes",
            "3",
            "--seed",
            "2",
            "--json",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_slice::<serde_json::Value>(&o.stdout).expect("stdout stays JSON");
    assert!(
        stderr(&o).contains("replaced the files of an earlier run in runs/maze-2"),
        "{}",
        stderr(&o)
    );
}

/// The path CSV that `contex follow -o` writes (pose, wrenches, frame, set-point) is a
/// demonstration `contex dmp fit` reads as it stands, and the DMP it writes replays.
#[test]
fn dmp_fit_reads_the_csv_that_follow_writes() {
    let csv = scratch("follow-demo.csv");
    let dmp = scratch("follow-demo.dmp.ron");
    let o = contex(&[
        "follow",
        "maze",
        "-d",
        "+x",
        "-p",
        "-n",
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains(&format!("contex dmp fit {}", csv.display())),
        "follow suggests fitting its CSV:\n{}",
        stdout(&o)
    );
    let o = contex(&[
        "dmp",
        "fit",
        csv.to_str().unwrap(),
        "-o",
        dmp.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["samples"].as_u64().unwrap() > 100, "{v}");
    assert!(v["rms_position_m"].as_f64().unwrap() < 1e-3, "{v}");
    assert!(stderr(&o).contains(&format!("wrote {}", dmp.display())));
    let o = contex(&["demo", "replay", dmp.to_str().unwrap(), "maze", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));

    // A row that lacks a field of the header is an error naming its line.
    let ragged = scratch("ragged.csv");
    std::fs::write(&ragged, "t,x,y,z,qw,qx,qy,qz,fx\n0,0,0,0,1,0,0,0\n").unwrap();
    let o = contex(&["dmp", "fit", ragged.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("line 2: 8 fields, expected 9"),
        "{}",
        stderr(&o)
    );
}
