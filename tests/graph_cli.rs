//! `contex export`: the golden graph to DOT, RON and JSON; Graphviz renders the DOT; broken
//! graph files give one-line errors, never a panic.

#[path = "common/cli.rs"]
mod cli;
#[path = "common/tools.rs"]
mod tools;
use cli::*;
use std::process::Command;

mod graph_common;

use std::path::PathBuf;

use graph_common::golden;

fn scratch(name: &str) -> PathBuf {
    cli::scratch("graph_cli", name)
}

fn example() -> String {
    golden("example.ron").display().to_string()
}

#[test]
fn export_writes_the_golden_dot_and_rewrites_the_ron_unchanged() {
    let out = contex(&["export", &example(), "--format", "dot"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let want = std::fs::read_to_string(golden("example.dot")).unwrap();
    assert_eq!(String::from_utf8_lossy(&out.stdout), want);

    let path = scratch("example.ron");
    let out = contex(&[
        "export",
        &example(),
        "--format",
        "ron",
        "-o",
        path.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let want = std::fs::read_to_string(golden("example.ron")).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), want);
}

#[test]
fn export_json_lists_the_same_nodes_as_world_check() {
    let out = contex(&["export", &example(), "--format", "json"]);
    assert!(out.status.success());
    let g: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let out = contex(&["world", "check", "maze", "--json"]);
    assert!(out.status.success());
    let t: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let key = |v: &serde_json::Value| -> Vec<(serde_json::Value, serde_json::Value)> {
        v["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| (n["kind"].clone(), n["position_m"].clone()))
            .collect()
    };
    assert_eq!(key(&g), key(&t));
    let ends = |v: &serde_json::Value| -> Vec<(u64, u64)> {
        v["edges"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| (e["from"].as_u64().unwrap(), e["to"].as_u64().unwrap()))
            .collect()
    };
    assert_eq!(ends(&g), ends(&t));
}

#[test]
fn graphviz_renders_the_dot() {
    let Ok(status) = Command::new("dot").arg("-V").output() else {
        tools::tool_missing("Graphviz `dot`", "apt-get install graphviz");
        return;
    };
    assert!(status.status.success());
    let svg = scratch("example.svg");
    let out = Command::new("dot")
        .args(["-Tsvg", "-o"])
        .arg(&svg)
        .arg(golden("example.dot"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "dot failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("<svg"));
    // One drawn node per graph node.
    assert_eq!(text.matches("class=\"node\"").count(), 10);
}

#[test]
fn broken_graph_files_give_one_line_errors() {
    let good = std::fs::read_to_string(golden("example.ron")).unwrap();
    let cases = [
        (
            "truncated.ron",
            good[..good.len() / 3].to_string(),
            "ends early",
        ),
        (
            "v99.ron",
            good.replacen("version: 1,", "version: 99,", 1),
            "unsupported version 99",
        ),
        (
            "dangling.ron",
            good.replacen("to: 2,", "to: 42,", 1),
            "node 42 does not exist",
        ),
        (
            "nan.ron",
            good.replacen("lever_m: 0.05,", "lever_m: NaN,", 1),
            "lever_m",
        ),
    ];
    for (name, text, says) in cases {
        assert_ne!(text, good, "{name}: the edit did not apply");
        let path = scratch(name);
        std::fs::write(&path, &text).unwrap();
        let out = contex(&["export", path.to_str().unwrap(), "--format", "dot"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{name}");
        assert!(
            out.stdout.is_empty(),
            "{name}: wrote {}",
            String::from_utf8_lossy(&out.stdout)
        );
        assert_eq!(err.lines().count(), 1, "{name}: {err}");
        assert!(err.starts_with("contex: "), "{name}: {err}");
        assert!(err.contains(name), "{name}: the file is not named: {err}");
        assert!(err.contains(says), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    let out = contex(&["export", "/nonexistent/g.ron"]);
    assert!(!out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stderr).lines().count(), 1);
}
