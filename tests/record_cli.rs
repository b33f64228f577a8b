//! The recording options on the command line: `--mcap`, `--rrd`, `--decimate`, `--svg`,
//! `--quiet`, on `follow`, `explore`, `learn`, `run` and `skill train`; recording never
//! changes what a command computes.

#[path = "common/cli.rs"]
mod cli;
#[path = "common/tools.rs"]
mod tools;
use cli::*;
use std::process::{Command, Output};

use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    let p = cli::scratch("record-cli", name);
    let _ = std::fs::remove_file(&p);
    p
}

fn topic_counts(path: &PathBuf) -> std::collections::BTreeMap<String, u64> {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let stats = summary.stats.unwrap();
    summary
        .channels
        .iter()
        .map(|(id, c)| {
            (
                c.topic.clone(),
                stats.channel_message_counts.get(id).copied().unwrap_or(0),
            )
        })
        .collect()
}

/// The `message` of every `/events` log entry, in file order.
fn event_texts(path: &PathBuf) -> Vec<String> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/events")
        .map(|m| {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            v["message"].as_str().unwrap().to_string()
        })
        .collect()
}

fn read(path: &PathBuf) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn run_records_discovery_learning_and_the_final_walk_without_changing_them() {
    let mcap = scratch("run.mcap");
    let plain = scratch("run-plain");
    let recorded = scratch("run-recorded");
    let args = ["run", "maze", "--runs", "2", "--episodes", "3", "--quiet"];
    let o = contex(&[&args[..], &["-o", plain.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = contex(
        &[
            &args[..],
            &[
                "-o",
                recorded.to_str().unwrap(),
                "--mcap",
                mcap.to_str().unwrap(),
                "--decimate",
                "25",
            ],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("run.mcap"));
    for f in ["graph.ron", "summary.json", "curve.csv"] {
        // Everything but the wall-clock time of discovery.
        let strip = |t: String| -> Vec<String> {
            t.lines()
                .filter(|l| !l.contains("wall_clock_ms"))
                .map(str::to_string)
                .collect()
        };
        let (a, b) = (strip(read(&plain.join(f))), strip(read(&recorded.join(f))));
        let first = a.iter().zip(&b).position(|(x, y)| x != y);
        assert!(
            a.len() == b.len() && first.is_none(),
            "{f} changed by recording, first at line {first:?}"
        );
    }
    let events = event_texts(&mcap);
    let episodes: Vec<&String> = events.iter().filter(|e| e.contains(" episode ")).collect();
    assert_eq!(episodes.len(), 2 * 3, "{episodes:?}");
    assert!(episodes[0].starts_with("run 0 episode 0 finished"));
    assert!(episodes[5].starts_with("run 1 episode 2 finished"));
    // Discovery's passes come first, the final execution last.
    let first_episode = events.iter().position(|e| e.contains(" episode ")).unwrap();
    assert!(events[..first_episode]
        .iter()
        .any(|e| e.starts_with("pass 0 started")));
    assert!(events[first_episode..]
        .iter()
        .any(|e| e.starts_with("plant reset")));
    assert!(events.last().unwrap().starts_with("the learned policy"));
    let counts = topic_counts(&mcap);
    for t in [
        "/scalar/learn/return",
        "/scalar/learn/edges",
        "/scalar/learn/robot_time_s",
    ] {
        assert_eq!(counts[t], 6, "{t}: {counts:?}");
    }
    assert!(counts["/tcp"] > 100, "{counts:?}");
}

#[test]
fn learn_in_the_world_records_every_episode() {
    let graph = format!("{}/graphs/example.ron", env!("CARGO_MANIFEST_DIR"));
    let mcap = scratch("learn.mcap");
    let args = [
        "learn",
        &graph,
        "--mode",
        "world",
        "--runs",
        "1",
        "--episodes",
        "2",
        "--json",
    ];
    let plain = contex(&args);
    assert!(
        plain.status.success(),
        "{}",
        String::from_utf8_lossy(&plain.stderr)
    );
    let o = contex(&[&args[..], &["--mcap", mcap.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(plain.stdout, o.stdout, "recording changed the result");
    let events = event_texts(&mcap);
    let episodes = events.iter().filter(|e| e.contains(" episode ")).count();
    assert_eq!(episodes, 2, "{events:?}");
    let counts = topic_counts(&mcap);
    assert_eq!(counts["/world"], 1);
    assert!(counts["/tcp"] > 1000, "{counts:?}");
}

#[test]
fn skill_training_records_its_roll_outs_and_updates() {
    let skill = format!("{}/skills/lever-door.skill.ron", env!("CARGO_MANIFEST_DIR"));
    let mcap = scratch("skill.mcap");
    let args = ["skill", "train", &skill, "--episodes", "2", "--json"];
    let plain = contex(&args);
    assert!(
        plain.status.success(),
        "{}",
        String::from_utf8_lossy(&plain.stderr)
    );
    let o = contex(
        &[
            &args[..],
            &["--mcap", mcap.to_str().unwrap(), "--decimate", "10"],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(plain.stdout, o.stdout, "recording changed the result");
    let events = event_texts(&mcap);
    let updates: Vec<&String> = events
        .iter()
        .filter(|e| e.starts_with("policy update"))
        .collect();
    assert_eq!(updates.len(), 2, "{events:?}");
    assert!(updates[1].starts_with("policy update 2:"));
    // Every roll-out starts with a reset.
    assert!(
        events
            .iter()
            .filter(|e| e.starts_with("plant reset"))
            .count()
            >= 2
    );
    let counts = topic_counts(&mcap);
    assert_eq!(counts["/scalar/skill/mean"], 2);
    assert!(counts["/tcp"] > 100, "{counts:?}");
}

#[test]
fn explore_writes_an_mcap_recording_and_the_graph_over_the_world() {
    let mcap = scratch("maze.mcap");
    let svg = scratch("maze.svg");
    let o = contex(&[
        "explore",
        "maze",
        "--mcap",
        mcap.to_str().unwrap(),
        "--decimate",
        "10",
        "--svg",
        svg.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // No progress bar when stderr is not a terminal.
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let counts = topic_counts(&mcap);
    assert_eq!(counts["/world"], 1);
    assert!(counts["/tcp"] > 1000, "{counts:?}");
    assert!(counts["/graph"] > 3, "{counts:?}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"), "{text}");
    assert!(text.contains("discovered 10 nodes, 18 edges (ground truth 10, 18)"));
    assert_eq!(text.matches("<polyline").count(), 18, "one path per edge");
    assert!(text.contains("n0 start") && text.contains("goal"));
}

#[test]
fn follow_records_one_pass() {
    let mcap = scratch("follow.mcap");
    let o = contex(&[
        "follow",
        "maze",
        "--direction",
        "+x",
        "--probe",
        "+n",
        "--mcap",
        mcap.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let counts = topic_counts(&mcap);
    assert_eq!(counts["/path"], 1);
    assert_eq!(counts["/events"], 2, "pass started and ended");
    assert_eq!(counts["/graph"], 0);
    assert_eq!(counts["/tf"], 2 * counts["/tcp"]);
}

/// With the `rerun` feature, `--rrd` writes a recording beside the MCAP one.
#[cfg(feature = "rerun")]
#[test]
fn rrd_and_mcap_are_written_together() {
    let rrd = scratch("both.rrd");
    let mcap = scratch("both.mcap");
    let o = contex(&[
        "explore",
        "maze",
        "--rrd",
        rrd.to_str().unwrap(),
        "--mcap",
        mcap.to_str().unwrap(),
        "--decimate",
        "20",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [&rrd, &mcap] {
        assert!(
            std::fs::metadata(f).map(|m| m.len() > 0).unwrap_or(false),
            "{f:?}"
        );
    }
}

/// `contex explore maze --rrd RRD --mcap MCAP`.
fn explore_into(rrd: &std::path::Path, mcap: &std::path::Path) -> Output {
    contex(&[
        "explore",
        "maze",
        "--rrd",
        rrd.to_str().unwrap(),
        "--mcap",
        mcap.to_str().unwrap(),
    ])
}

/// Without the `rerun` feature, `--rrd` says how to get it, and nothing is written.
#[cfg(not(feature = "rerun"))]
#[test]
fn rrd_without_the_feature_is_refused_clearly_and_nothing_is_written() {
    let rrd = scratch("x.rrd");
    let mcap = scratch("not-written.mcap");
    let o = explore_into(&rrd, &mcap);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--features rerun"), "{err}");
    assert!(!rrd.exists() && !mcap.exists());
}

/// An `--rrd` file that cannot be created is an error naming it, and nothing is written.
#[test]
fn rrd_into_a_missing_directory_is_an_error() {
    let rrd = scratch("no-such-dir").join("x.rrd");
    let mcap = scratch("not-written-either.mcap");
    let o = explore_into(&rrd, &mcap);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("x.rrd"), "{err}");
    assert!(!rrd.exists() && !mcap.exists());
}

#[test]
fn decimate_zero_is_a_usage_error() {
    let o = contex(&["explore", "maze", "--decimate", "0"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--decimate"));
}

/// The `rerun` command of the Python `rerun-sdk` package, if it is on `PATH` (`.ci/run`
/// installs it).
fn rerun_cli() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("rerun"))
        .find(|p| p.is_file())
}

/// `contex run maze` for one run of two episodes, recorded with `option` (`--mcap` or
/// `--rrd`) into `file`, one sample in ten.
fn record_a_short_run(option: &str, file: &std::path::Path) {
    let out = file.with_extension("files");
    let o = contex(&[
        "run",
        "maze",
        "--runs",
        "1",
        "--episodes",
        "2",
        "--quiet",
        option,
        file.to_str().unwrap(),
        "--decimate",
        "10",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `rerun mcap check` (Rerun's own MCAP reader) finds no structural or timeline issue in a
/// `contex run` recording: discovery, learning episodes and the final walk on one timeline.
#[test]
fn rerun_mcap_check_accepts_a_run_recording() {
    let Some(cli) = rerun_cli() else {
        tools::tool_missing("the `rerun` command", "pip install rerun-sdk==0.36.3");
        return;
    };
    let mcap = scratch("checked.mcap");
    record_a_short_run("--mcap", &mcap);
    let check = Command::new(cli)
        .args(["mcap", "check"])
        .arg(&mcap)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&check.stdout);
    assert!(
        check.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&check.stderr)
    );
    // One status row per topic; every one `ok`.
    let rows: Vec<&str> = text.lines().filter(|l| l.contains(" /")).collect();
    assert!(rows.len() >= 10, "{text}");
    assert!(
        rows.iter().all(|l| l.trim_start().starts_with("ok")),
        "{text}"
    );
    assert!(
        rows.iter().any(|l| l.contains("/scalar/learn/return")),
        "{text}"
    );
}

/// A `contex run` Rerun recording passes `rerun rrd verify` and holds the learning series
/// and the robot's path.
#[cfg(feature = "rerun")]
#[test]
fn a_run_rrd_verifies_with_rerun() {
    let Some(cli) = rerun_cli() else {
        tools::tool_missing("the `rerun` command", "pip install rerun-sdk==0.36.3");
        return;
    };
    let rrd = scratch("run.rrd");
    record_a_short_run("--rrd", &rrd);
    let verify = Command::new(&cli)
        .args(["rrd", "verify"])
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(
        verify.status.success(),
        "{}{}",
        String::from_utf8_lossy(&verify.stdout),
        String::from_utf8_lossy(&verify.stderr)
    );
    let print = Command::new(&cli)
        .args(["rrd", "print"])
        .arg(&rrd)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&print.stdout);
    assert!(text.contains("/scalars/learn/return"), "no learning series");
    assert!(text.contains("/world/path/"), "no path");
}
