//! `contex results` and the learning measures in `contex run`: the document is the same
//! bytes at any `--jobs`, and every batch reports the three measures of
//! `contex::learn::LearningMetrics` with the outcome over all runs.

#[path = "common/cli.rs"]
mod cli;
use cli::*;

/// `contex results --only WORLD` with `runs` runs of `episodes` episodes at one job and at
/// two: the same bytes. The document and the one-job run's stderr.
fn results_at_one_and_two_jobs(world: &str, runs: &str, episodes: &str) -> (String, String) {
    let run = |jobs: &str| {
        contex(&[
            "results",
            "--only",
            world,
            "--runs",
            runs,
            "--episodes",
            episodes,
            "--jobs",
            jobs,
        ])
    };
    let one = run("1");
    assert!(one.status.success(), "{}", stderr(&one));
    let two = run("2");
    assert!(two.status.success(), "{}", stderr(&two));
    assert_eq!(stdout(&one), stdout(&two));
    (stdout(&one), stderr(&one))
}

/// Runs are independent and seeded, so running them on two threads must not change a byte
/// of the document (the bayonet: the quickest experiment with every kind of row).
#[test]
fn results_are_the_same_bytes_at_any_number_of_jobs() {
    let (doc, err) = results_at_one_and_two_jobs("bayonet", "3", "4");
    assert!(doc.contains("## bayonet"), "{doc}");
    assert!(
        doc.contains("| bayonet |"),
        "the summary row is missing: {doc}"
    );
    assert!(
        doc.contains("**paper**: Q (λ = 0), reward 20/k, world mode"),
        "{doc}"
    );
    assert!(
        doc.contains(
            "**ours**: value iteration on counted outcomes, constant reward 20, world mode"
        ),
        "{doc}"
    );
    assert!(
        doc.contains("| Q(λ), constant reward 20, world mode |"),
        "{doc}"
    );
    // The wall time is on stderr, never in the document.
    assert!(!doc.contains("wall time"), "{doc}");
    assert!(err.contains("wall time"), "{err}");
}

/// The door's lock is drawn per episode outside the simulator (`experiment::DrawnPlant`,
/// an RNG of its own per run) and the document splits the learning episodes by it: those
/// lines too must not depend on the number of threads.
#[test]
fn door_results_split_by_lock_state_are_the_same_bytes_at_any_number_of_jobs() {
    let (doc, _) = results_at_one_and_two_jobs("door", "2", "3");
    assert!(
        doc.contains("split by the lock state drawn per episode (Fig. 9): locked in "),
        "{doc}"
    );
}

#[test]
fn results_refuse_zero_jobs_and_unknown_experiments_in_one_line() {
    let o = contex(&["results", "--jobs", "0"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--jobs"), "{}", stderr(&o));
    let o = contex(&["results", "--only", "nowhere"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("`nowhere` is not an experiment"),
        "{}",
        stderr(&o)
    );
    assert!(o.stdout.is_empty());
}

/// `contex run --json` gives the three measures side by side, every run's walk and the most
/// common one; `-o` writes the greedy curve beside the executed one and every episode.
#[test]
fn run_reports_the_measures_and_the_outcome_over_all_runs() {
    let dir = scratch("learn_results_cli", "bayonet_run");
    let _ = std::fs::remove_dir_all(&dir);
    let o = contex(&[
        "run",
        "bayonet",
        "--runs",
        "4",
        "--episodes",
        "6",
        "--reward",
        "constant",
        "--json",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let l = &v["learning"];
    let m = &l["metrics"];
    assert_eq!(m["optimal"].as_f64(), Some(3.0), "{m}");
    assert_eq!(m["tolerance"].as_f64(), Some(1.0), "{m}");
    for key in [
        "to_mean_optimum",
        "greedy_to_mean_optimum",
        "first_optimal_mean",
    ] {
        assert!(m.get(key).is_some(), "{key} missing: {m}");
    }
    assert_eq!(m["runs"].as_u64(), Some(4));
    assert_eq!(m["stays_optimal"]["runs"].as_u64(), Some(4));
    assert_eq!(l["walks"].as_array().map(Vec::len), Some(4));
    let common = &l["common_walk"];
    let n = common["runs"].as_u64().unwrap();
    assert!((1..=4).contains(&n), "{common}");
    let successes = l["walks"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|w| w["success"] == true)
        .count() as u64;
    assert_eq!(l["final_successes"].as_u64(), Some(successes));

    // The bayonet draws nothing per episode: no curve split by a draw.
    assert!(!dir.join("curve-by-draw.svg").exists());
    let curve = std::fs::read_to_string(dir.join("curve.csv")).unwrap();
    let header = curve.lines().next().unwrap();
    assert!(
        header.ends_with(
            "success_rate,greedy_edges_mean,greedy_edges_p15,greedy_edges_p85,greedy_success_rate"
        ),
        "{header}"
    );
    assert_eq!(curve.lines().count(), 7, "{curve}");
    assert!(
        curve.lines().skip(1).all(|l| !l.ends_with(",,,,")),
        "{curve}"
    );
    let runs = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    assert!(runs.starts_with(
        "run,seed,episode,steps,edges,length_m,robot_time_s,goal_reached,greedy_optimal,greedy_edges\n"
    ));
    assert_eq!(runs.lines().count(), 1 + 4 * 6, "{runs}");
    let svg = std::fs::read_to_string(dir.join("curve.svg")).unwrap();
    assert!(
        svg.contains("greedy walk after the episode"),
        "the greedy curve is not plotted"
    );

    // The text summary names the measures and the outcome over all runs.
    let out = cli::scratch("learn_results_cli", "run-bayonet");
    let o = contex(&[
        "run",
        "bayonet",
        "--runs",
        "4",
        "--episodes",
        "6",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for line in [
        "episodes to the optimum on average",
        "mean first-optimal episode",
        "optimal and stays so",
        "runs complete the task",
        "most common walk (",
    ] {
        assert!(text.contains(line), "`{line}` missing:\n{text}");
    }
}
