//! MCAP recordings read back with the ecosystem's own readers: the `mcap` crate's reader (summary,
//! schemas, message counts per topic, monotonic log times, every message against the fields
//! its schema requires) and, where it is installed, the Python `mcap` package.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

use contex::control::CsfConfig;
use contex::graph::{Discoverer, DiscoveryConfig};
use contex::record::{Decimate, Feed, McapRecorder, Recorder, SCHEMAS};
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

/// Counts the samples it is given.
#[derive(Default)]
struct CountSamples(u64);

impl Recorder for CountSamples {
    fn wants_samples(&self) -> bool {
        true
    }
    fn sample(&mut self, _stamp: contex::record::Stamp, _sample: &contex::control::PathSample) {
        self.0 += 1;
    }
}

/// Explore the built-in maze into `path`, one sample in `decimate`; (passes, nodes, edges,
/// samples the controller took).
fn record_maze(path: &Path, decimate: u64) -> (usize, usize, usize, u64) {
    let (world, _) = resolve_world("maze").unwrap();
    let mut rec = (
        Decimate::new(McapRecorder::create(path).unwrap(), decimate),
        CountSamples::default(),
    );
    rec.world(&world);
    let mut sim = Sim::new(&world, 3);
    let d = Discoverer::new(config_for(&world))
        .unwrap()
        .run_recorded(&mut sim, &mut rec)
        .unwrap();
    rec.finish().unwrap();
    (d.stats.passes, d.nodes.len(), d.edges.len(), rec.1 .0)
}

/// The `required` fields of a JSON schema object.
fn required(schema: &serde_json::Value) -> Vec<String> {
    schema["required"]
        .as_array()
        .map(|r| {
            r.iter()
                .filter_map(|x| x.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default()
}

/// Every field a schema requires is present in the value, recursively through objects and
/// arrays of objects.
fn check_against(schema: &serde_json::Value, value: &serde_json::Value, at: &str) {
    for field in required(schema) {
        assert!(
            value.get(&field).is_some(),
            "{at}: `{field}` missing in {value}"
        );
    }
    if let (Some(props), Some(obj)) = (schema["properties"].as_object(), value.as_object()) {
        for (k, v) in obj {
            let Some(sub) = props.get(k) else { continue };
            match (sub["type"].as_str(), v) {
                (Some("object"), _) => check_against(sub, v, &format!("{at}.{k}")),
                (Some("array"), serde_json::Value::Array(items)) => {
                    for (i, item) in items.iter().enumerate() {
                        check_against(&sub["items"], item, &format!("{at}.{k}[{i}]"));
                    }
                }
                (Some("number"), v) => assert!(v.is_number(), "{at}.{k} = {v} is not a number"),
                _ => {}
            }
        }
    }
}

#[test]
fn the_mcap_crate_reads_an_explore_recording_back() {
    let dir = tempdir("read-back");
    let path = dir.join("maze.mcap");
    let (passes, nodes, edges, samples) = record_maze(&path, 4);
    // Nothing is left beside the file.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["maze.mcap"]);
    let bytes = std::fs::read(&path).unwrap();

    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let schemas: BTreeSet<String> = summary.schemas.values().map(|s| s.name.clone()).collect();
    let expected: BTreeSet<String> = SCHEMAS.iter().map(|s| s.0.to_string()).collect();
    assert_eq!(schemas, expected);
    for s in summary.schemas.values() {
        assert_eq!(s.encoding, "jsonschema");
    }
    assert!(!summary.chunk_indexes.is_empty(), "chunked and indexed");
    let stats = summary.stats.as_ref().expect("statistics");
    let count = |topic: &str| -> u64 {
        let (id, _) = summary
            .channels
            .iter()
            .find(|(_, c)| c.topic == topic)
            .unwrap_or_else(|| panic!("no channel {topic}"));
        stats.channel_message_counts.get(id).copied().unwrap_or(0)
    };
    assert_eq!(count("/world"), 1);
    assert_eq!(count("/tf"), 2 * count("/tcp"), "tcp and fs per sample");
    assert_eq!(count("/wrench"), count("/tcp"));
    assert_eq!(count("/forces"), count("/tcp"));
    // One sample in four, route replays included.
    assert_eq!(count("/tcp"), samples.div_ceil(4), "of {samples}");
    // A path per pass that kept two samples or more; start and end per pass, one per node
    // and edge on the log.
    let paths = count("/path") as usize;
    assert!(paths <= passes && paths > passes / 2, "{paths} of {passes}");
    assert!(count("/events") as usize >= 2 * passes + edges);
    // The growing graph: the start, once per growth, the final cut.
    assert!(count("/graph") >= 3, "{}", count("/graph"));

    let mut last = 0u64;
    let mut per_topic: BTreeMap<String, u64> = BTreeMap::new();
    let schema_json: BTreeMap<&str, serde_json::Value> = SCHEMAS
        .iter()
        .map(|(n, t)| (*n, serde_json::from_str(t).unwrap()))
        .collect();
    let mut last_graph: Option<serde_json::Value> = None;
    let mut events: Vec<String> = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert!(
            m.log_time >= last,
            "log times go back at {}",
            m.channel.topic
        );
        assert_eq!(m.log_time, m.publish_time);
        last = m.log_time;
        *per_topic.entry(m.channel.topic.clone()).or_default() += 1;
        assert_eq!(m.channel.message_encoding, "json");
        let schema = m.channel.schema.as_ref().unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        check_against(&schema_json[schema.name.as_str()], &v, &m.channel.topic);
        if let Some(ts) = v.get("timestamp") {
            let ns = ts["sec"].as_u64().unwrap() * 1_000_000_000 + ts["nsec"].as_u64().unwrap();
            assert_eq!(ns, m.log_time, "{}: stamp = log time", m.channel.topic);
        }
        match m.channel.topic.as_str() {
            "/graph" => last_graph = Some(v),
            "/events" => events.push(v["message"].as_str().unwrap().to_string()),
            _ => {}
        }
    }
    assert_eq!(per_topic.values().sum::<u64>(), stats.message_count);
    // Simulated time: the last message is at the total robot time, not wall time.
    assert!(last as f64 * 1e-9 > 100.0, "{}", last as f64 * 1e-9);
    let graph = last_graph.unwrap();
    let spheres = graph["entities"][0]["spheres"].as_array().unwrap().len();
    let lines = graph["entities"][0]["lines"].as_array().unwrap().len();
    assert_eq!((spheres, lines), (nodes, edges), "the final graph");
    assert!(
        events[0].starts_with("node n0 created (Start)"),
        "{}",
        events[0]
    );
    assert!(events
        .iter()
        .any(|e| e.contains("ended: motion cannot continue")));
    assert!(events.iter().any(|e| e.starts_with("edge n")));
}

#[test]
fn a_recording_that_is_not_finished_leaves_no_file() {
    let dir = tempdir("unfinished");
    let path = dir.join("x.mcap");
    {
        let (world, _) = resolve_world("maze").unwrap();
        let mut rec = McapRecorder::create(&path).unwrap();
        rec.world(&world);
        let mut sim = Sim::new(&world, 0);
        let mut feed = Feed::new(&mut rec);
        let mut p = Vec::with_capacity(10_000);
        feed.follow(
            &mut sim,
            "+x".parse().unwrap(),
            "+n".parse().unwrap(),
            &CsfConfig::default(),
            &mut (),
            &mut p,
        )
        .unwrap();
    }
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn a_recording_into_a_missing_directory_names_it() {
    let e = McapRecorder::create(Path::new("/nonexistent-dir/x.mcap")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent-dir/x.mcap"), "{e}");
}

/// The Python `mcap` package (with its JSON decoding left to `json`) reads the file: summary,
/// schemas, message counts, monotonic log times. Skips with a note when python3 or the
/// package is missing, and fails then under `CI=true`; `.ci/run` installs it.
#[test]
fn the_python_mcap_package_reads_an_explore_recording() {
    let probe = Command::new("python3")
        .args(["-c", "import mcap.reader"])
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        tools::tool_missing("python3 with the `mcap` package", "pip install mcap");
        return;
    }
    let dir = tempdir("python");
    let path = dir.join("maze.mcap");
    record_maze(&path, 20);
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let stats = summary.stats.unwrap();
    let counts: BTreeMap<String, u64> = summary
        .channels
        .iter()
        .map(|(id, c)| {
            (
                c.topic.clone(),
                stats.channel_message_counts.get(id).copied().unwrap_or(0),
            )
        })
        .collect();
    let script = r#"
import json, sys
from mcap.reader import make_reader
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f)
    summary = reader.get_summary()
    schemas = sorted(s.name for s in summary.schemas.values())
    counts = {summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()}
    last = 0
    seen = {}
    for schema, channel, message in reader.iter_messages(log_time_order=False):
        assert message.log_time >= last, (channel.topic, message.log_time, last)
        last = message.log_time
        json.loads(message.data)
        seen[channel.topic] = seen.get(channel.topic, 0) + 1
    assert seen == {t: n for t, n in counts.items() if n > 0}, (seen, counts)
    print(json.dumps({"schemas": schemas, "counts": counts, "chunks": len(summary.chunk_indexes), "end_ns": last}))
"#;
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "python: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut expected: Vec<&str> = SCHEMAS.iter().map(|s| s.0).collect();
    expected.sort();
    assert_eq!(v["schemas"], serde_json::json!(expected));
    assert_eq!(v["counts"], serde_json::json!(counts));
    assert_eq!(v["counts"]["/world"], 1);
    assert!(v["chunks"].as_u64().unwrap() >= 1);
}

fn tempdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("contex-record-mcap-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
