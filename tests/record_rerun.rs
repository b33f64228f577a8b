//! The Rerun sink against Rerun's own reader: a recording of a real simulation on the built-in
//! maze (CSF passes wall-following through it, then the task graph that discovery finds) is
//! written by `RerunRecorder` and read back with the `rerun` command of the `rerun-sdk`
//! Python package of the same version (`rerun rrd verify`, `rerun rrd print`). The test skips,
//! saying so, where no `rerun` command is on `PATH`, and fails there under `CI=true` (`.ci/run`
//! installs it).
//!
//! `CONTEX_RRD_OUT=FILE` keeps a copy of the recording (for `scripts/rerun-screenshot`).
#![cfg(feature = "rerun")]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use contex::control::{follow, ObserverAction, PathSample, StopReason};
use contex::dmp::DmpConfig;
use contex::graph::{Discoverer, DiscoveryConfig, TaskGraph, WorldHash, WorldId};
use contex::record::{Event, RecordError, Recorder, RerunRecorder, Stamp};
use contex::spec::{Direction, Probe};
use contex::world::schema::WorldDef;
use contex::world::{resolve_world, Sim};

#[path = "common/tools.rs"]
mod tools;

fn config_for(world: &WorldDef) -> DiscoveryConfig {
    let mut cfg = DiscoveryConfig {
        directions: world.explore.directions.clone(),
        probes: world.explore.probes.clone(),
        kappa: world.explore.kappa,
        node_tolerance_m: world.explore.node_tolerance_m,
        ..DiscoveryConfig::default()
    };
    cfg.csf.frame.pin_binormal = world.explore.pinned_binormal;
    cfg
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("contex-rerun-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Feed `rec` as a discovery run would: the world, CSF passes wall-following through the maze
/// (each from where the last one stopped, trying the world's directions and probes in turn
/// until one moves), then the task graph discovery finds, its nodes and edges as events, and
/// a scalar per pass. Returns the number of samples and of passes started.
fn drive<R: Recorder>(rec: &mut R, world: &WorldDef, graph: &TaskGraph) -> (u64, u64) {
    let cfg = config_for(world);
    let mut sim = Sim::new(world, 7);
    rec.world(world);
    let pairs: Vec<(Direction, Probe)> = cfg
        .directions
        .iter()
        .flat_map(|d| cfg.probes.iter().map(move |p| (*d, *p)))
        .collect();
    let mut step = 0u64;
    let mut time_s = 0.0;
    let mut path = Vec::new();
    let mut next = 0;
    let mut started = 0;
    for _ in 0..10 {
        for k in 0..pairs.len() {
            let (direction, probe) = pairs[(next + k) % pairs.len()];
            let pass = started as usize;
            let stamp = Stamp {
                time_s,
                step,
                episode: None,
            };
            started += 1;
            rec.event(
                stamp,
                &Event::PassStarted {
                    pass,
                    direction,
                    probe,
                },
            );
            path.clear();
            let mut observer = |s: &PathSample| {
                rec.sample(
                    Stamp {
                        time_s: s.time_s,
                        step,
                        episode: None,
                    },
                    s,
                );
                step += 1;
                time_s = s.time_s;
                ObserverAction::Continue
            };
            let out = follow(
                &mut sim,
                direction,
                probe,
                &cfg.csf,
                &mut observer,
                &mut path,
            )
            .expect("the maze is followable");
            let stamp = Stamp {
                time_s,
                step,
                episode: None,
            };
            rec.event(
                stamp,
                &Event::PassEnded {
                    pass,
                    reason: out.reason,
                    note: "",
                },
            );
            rec.scalar(stamp, "pass_length_m", out.distance_m);
            if out.reason != StopReason::NotPossible {
                next = (next + k + 1) % pairs.len();
                break;
            }
        }
    }
    let stamp = Stamp {
        time_s,
        step,
        episode: None,
    };
    for (id, n) in graph.nodes() {
        rec.event(
            stamp,
            &Event::NodeCreated {
                node: id,
                kind: n.kind(),
                pose: *n.pose(),
            },
        );
    }
    for (_, a, b, e) in graph.edges() {
        rec.event(
            stamp,
            &Event::EdgeFitted {
                from: a,
                to: b,
                length_m: e.length_m,
            },
        );
    }
    rec.graph(stamp, graph);
    rec.event(stamp, &Event::Message("recording done"));
    (step, started)
}

fn maze_graph(world: &WorldDef) -> TaskGraph {
    let mut sim = Sim::new(world, 7);
    let d = Discoverer::new(config_for(world))
        .unwrap()
        .run(&mut sim)
        .unwrap();
    let id = WorldId {
        name: world.name.clone(),
        hash: WorldHash::of_ron_text(""),
    };
    d.to_task_graph(id, &DmpConfig::with_basis(10), true)
        .unwrap()
}

/// The `rerun` command, if there is one on `PATH`.
fn rerun_cli() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("rerun"))
        .find(|p| p.is_file())
}

/// (entity path, archetype) pairs that `rerun rrd print` lists, from its chunk lines:
/// `Chunk(…) with N rows (…) - /entity - data columns: [Archetype:field …]`.
fn printed_contents(text: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for line in text.lines().filter(|l| l.starts_with("Chunk(")) {
        let Some((_, rest)) = line.split_once(" - /") else {
            continue;
        };
        let Some((entity, cols)) = rest.split_once(" - data columns: [") else {
            continue;
        };
        for col in cols.trim_end_matches(']').split_whitespace() {
            if let Some((arch, _)) = col.split_once(':') {
                out.push((format!("/{entity}"), arch.to_string()));
            }
        }
    }
    out.sort();
    out.dedup();
    out
}

#[test]
fn maze_recording_reads_back_with_rerun() {
    // Not tested here: `RERUN=off` (overridden by the recorder). The variable is process-wide
    // and the SDK reads it on every stream, so setting it would race the other tests.
    let (world, _) = resolve_world("maze").unwrap();
    let graph = maze_graph(&world);
    let dir = temp_dir("maze");
    let file = dir.join("maze.rrd");

    let t = Instant::now();
    let (plain, _) = drive(&mut (), &world, &graph);
    let plain_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let mut rec = RerunRecorder::create(&file, "contex-test").unwrap();
    let (samples, passes) = drive(&mut rec, &world, &graph);
    assert!(!file.exists(), "nothing is at the final name before finish");
    rec.finish().unwrap();
    let rec_s = t.elapsed().as_secs_f64();
    assert_eq!(samples, plain, "recording does not change the simulation");
    assert!(samples > 1000, "a real run: {samples} samples");
    let size = std::fs::metadata(&file).unwrap().len();
    println!(
        "maze: {samples} samples; without recorder {:.1} ms, with Rerun {:.1} ms \
         ({:.2} µs per sample more); {} KiB",
        plain_s * 1e3,
        rec_s * 1e3,
        (rec_s - plain_s) / samples as f64 * 1e6,
        size / 1024
    );
    // No temporary file is left beside it.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("maze.rrd")]);
    if let Some(out) = std::env::var_os("CONTEX_RRD_OUT") {
        std::fs::copy(&file, out).unwrap();
    }

    let Some(cli) = rerun_cli() else {
        tools::tool_missing("the `rerun` command", "pip install rerun-sdk==0.36.3");
        return;
    };
    let verify = Command::new(&cli)
        .env_remove("RERUN")
        .args(["rrd", "verify"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        verify.status.success(),
        "rerun rrd verify: {}\n{}",
        String::from_utf8_lossy(&verify.stdout),
        String::from_utf8_lossy(&verify.stderr)
    );
    let print = Command::new(&cli)
        .env_remove("RERUN")
        .args(["rrd", "print"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(print.status.success());
    let text = String::from_utf8_lossy(&print.stdout);
    let got = printed_contents(&text);
    let has = |entity: &str, arch: &str| got.iter().any(|(e, a)| e == entity && a == arch);
    for (entity, arch) in [
        ("/world", "ViewCoordinates"),
        ("/world/walls", "LineStrips3D"),
        ("/world/slot/centre_lines", "LineStrips3D"),
        ("/world/start", "Points3D"),
        ("/world/goal", "Points3D"),
        ("/world/tcp", "Points3D"),
        ("/world/tcp/setpoint", "Points3D"),
        ("/world/tcp/fs_frame", "Arrows3D"),
        ("/world/tcp/force/measured", "Arrows3D"),
        ("/world/tcp/force/commanded", "Arrows3D"),
        ("/world/tcp/force/probe", "Arrows3D"),
        ("/world/path/pass_0000/chunk_00000", "LineStrips3D"),
        ("/world/fs_frames/pass_0000/chunk_00000", "Arrows3D"),
        ("/world/nodes", "Points3D"),
        ("/world/edges", "LineStrips3D"),
        ("/graph", "GraphNodes"),
        ("/graph", "GraphEdges"),
        ("/events", "TextLog"),
        ("/scalars/tcp/speed_m_s", "Scalars"),
        ("/scalars/tcp/force_n", "Scalars"),
        ("/scalars/pass_length_m", "Scalars"),
    ] {
        assert!(
            has(entity, arch),
            "{entity} {arch} not in the recording: {got:?}"
        );
    }
    // Path chunks are logged once each, not re-logged per sample: a chunk holds 32 samples,
    // the last of which starts the next chunk of its pass.
    let chunks = got
        .iter()
        .filter(|(e, a)| e.starts_with("/world/path/") && a == "LineStrips3D")
        .count() as u64;
    assert!(
        (samples / 32..=samples / 31 + passes).contains(&chunks),
        "{chunks} path chunks for {samples} samples"
    );
    // The timelines: `-vv` prints chunk headers with their time columns.
    let headers = Command::new(&cli)
        .env_remove("RERUN")
        .args(["rrd", "print", "-vv"])
        .arg(&file)
        .output()
        .unwrap();
    let headers = String::from_utf8_lossy(&headers.stdout);
    for timeline in ["sim_time", "step"] {
        assert!(headers.contains(timeline), "no {timeline} timeline");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_recording_that_cannot_be_written_says_where() {
    let dir = temp_dir("bad");
    let file = dir.join("no-such-dir").join("x.rrd");
    let e = RerunRecorder::create(&file, "contex-test").unwrap_err();
    match &e {
        RecordError::Write { path, .. } => assert_eq!(Path::new(path), file),
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("no-such-dir"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unfinished_recording_leaves_nothing() {
    let dir = temp_dir("drop");
    let file = dir.join("x.rrd");
    {
        let mut rec = RerunRecorder::create(&file, "contex-test").unwrap();
        rec.event(Stamp::default(), &Event::Message("the run fails"));
    }
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    let _ = std::fs::remove_dir_all(&dir);
}
