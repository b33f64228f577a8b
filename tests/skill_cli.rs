//! `contex skill train|run` end to end: a short PI² run writes its curve, plot and learned
//! skill, which `skill run` executes; a malformed skill file is one line naming the file,
//! line and field, with a non-zero exit and nothing written.

use std::process::Command;

fn contex() -> Command {
    Command::new(env!("CARGO_BIN_EXE_contex"))
}

#[test]
fn train_writes_curve_plot_and_learned_skill_and_run_executes_it() {
    let dir = std::env::temp_dir().join(format!("contex-skill-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let skill = format!("{}/skills/lever-door.skill.ron", env!("CARGO_MANIFEST_DIR"));
    let (csv, svg, learned) = (
        dir.join("c.csv"),
        dir.join("c.svg"),
        dir.join("learned.ron"),
    );
    let out = contex()
        .args([
            "skill",
            "train",
            &skill,
            "--episodes",
            "3",
            "--seed",
            "1",
            "--json",
        ])
        .arg("--csv")
        .arg(&csv)
        .arg("--plot")
        .arg(&svg)
        .arg("-o")
        .arg(&learned)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["episodes"].as_array().unwrap().len(), 3);
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 4);
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    let run = contex()
        .args(["skill", "run"])
        .arg(&learned)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(r["success"], summary["episodes"][2]["greedy_success"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_skill_file_without_a_force_limit_is_rejected_with_its_line() {
    let dir = std::env::temp_dir().join(format!("contex-skill-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(format!(
        "{}/skills/cucumber-linear.skill.ron",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let bad = dir.join("bad.skill.ron");
    std::fs::write(&bad, text.replace("max_force_n: 40.0,", "")).unwrap();
    let learned = dir.join("never.ron");
    let out = contex()
        .args(["skill", "train"])
        .arg(&bad)
        .arg("-o")
        .arg(&learned)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("bad.skill.ron:") && err.contains("limits.max_force_n"),
        "{err}"
    );
    assert!(!learned.exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn train_takes_a_built_in_skill_by_name() {
    let out = contex()
        .args(["skill", "train", "lever-door", "--episodes", "1", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["episodes"].as_array().unwrap().len(), 1);
    let bad = contex()
        .args(["skill", "train", "no-such-skill"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("no-such-skill") && err.contains("lever-door"),
        "{err}"
    );
}
