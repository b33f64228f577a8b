//! Same seed, same bytes: `explore`, `run --runs 3` and `skill train` run twice with the same
//! seed write identical files, byte for byte — graph.ron, graph.dot, curve.csv, curve.svg,
//! q_table.csv, summary.json, MCAP recordings, learned skills — and print identical
//! summaries. The only exceptions are named timing fields of the JSON summaries
//! ([`TIMING_FIELDS`]), which report the wall-clock time a run took.
//!
//! Rerun recordings (`.rrd`) are not compared: Rerun's SDK stamps every recording with random
//! ids and wall-clock times of its own.

#[path = "common/cli.rs"]
mod cli;
use cli::*;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// JSON fields that hold wall-clock time, left out of the comparison wherever they appear.
const TIMING_FIELDS: [&str; 1] = ["wall_time_ms"];

fn dir(name: &str) -> PathBuf {
    let d = scratch("byte-stable", name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every file under `d`, by name, with its bytes.
fn files(d: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(d)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect()
}

/// A JSON text with the timing fields removed, at any depth.
fn without_timing(text: &[u8]) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                for f in TIMING_FIELDS {
                    m.remove(f);
                }
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v: serde_json::Value =
        serde_json::from_slice(text).unwrap_or_else(|e| panic!("not JSON ({e})"));
    strip(&mut v);
    v
}

/// Run `args` (with `{OUT}` replaced by a fresh directory) twice; compare every file written
/// and the standard output (JSON, timing fields left out).
fn assert_twice_the_same(name: &str, args: &[&str]) {
    let mut outs = Vec::new();
    for round in ["a", "b"] {
        let d = dir(&format!("{name}-{round}"));
        let out = d.to_str().unwrap().to_string();
        let args: Vec<String> = args.iter().map(|a| a.replace("{OUT}", &out)).collect();
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = contex(&args);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        outs.push((files(&d), o.stdout));
    }
    let ((fa, sa), (fb, sb)) = (&outs[0], &outs[1]);
    assert!(!fa.is_empty(), "{name}: no files written");
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        fb.keys().collect::<Vec<_>>(),
        "{name}: different files"
    );
    for (f, a) in fa {
        let b = &fb[f];
        if f.ends_with(".json") {
            assert_eq!(without_timing(a), without_timing(b), "{name}: {f} differs");
        } else {
            let first = a.iter().zip(b).position(|(x, y)| x != y);
            assert!(
                a.len() == b.len() && first.is_none(),
                "{name}: {f} differs ({} and {} bytes, first at byte {first:?})",
                a.len(),
                b.len()
            );
        }
    }
    assert_eq!(
        without_timing(sa),
        without_timing(sb),
        "{name}: stdout differs"
    );
}

#[test]
fn explore_twice_with_the_same_seed_writes_the_same_bytes() {
    assert_twice_the_same(
        "explore",
        &[
            "explore",
            "maze",
            "--seed",
            "3",
            "-o",
            "{OUT}/graph.ron",
            "--dot",
            "{OUT}/graph.dot",
            "--mcap",
            "{OUT}/explore.mcap",
            "--decimate",
            "20",
            "--json",
            "--quiet",
        ],
    );
}

#[test]
fn run_with_three_runs_twice_with_the_same_seed_writes_the_same_bytes() {
    assert_twice_the_same(
        "run",
        &[
            "run",
            "maze",
            "--runs",
            "3",
            "--episodes",
            "3",
            "--seed",
            "5",
            "-o",
            "{OUT}",
            "--mcap",
            "{OUT}/run.mcap",
            "--decimate",
            "50",
            "--json",
            "--quiet",
        ],
    );
}

#[test]
fn skill_train_twice_with_the_same_seed_writes_the_same_bytes() {
    assert_twice_the_same(
        "skill",
        &[
            "skill",
            "train",
            "cucumber-linear",
            "--episodes",
            "2",
            "--seed",
            "4",
            "--csv",
            "{OUT}/curve.csv",
            "--plot",
            "{OUT}/curve.svg",
            "-o",
            "{OUT}/learned.skill.ron",
            "--mcap",
            "{OUT}/train.mcap",
            "--decimate",
            "50",
            "--json",
            "--quiet",
        ],
    );
}
