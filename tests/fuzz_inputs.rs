//! Mutation fuzzing of every file kind contex reads: worlds, cutting worlds, skill files, TFF
//! specifications, task graphs, DMP files, pose CSVs, text maze grids and MCAP pose streams.
//!
//! Each case takes one of the files contex ships or writes (the seed corpus) and applies a few
//! byte-level mutations (bit flips, overwritten, inserted, deleted or duplicated bytes,
//! truncation) and value-level ones (a number replaced with 0, −1, 1e30, NaN, 2³² − 1, …; in
//! MCAP a length field set to 0, 2⁶⁴ − 1, …). Every case must
//! - not panic (each reader runs under `catch_unwind`, and a panic is a failure that proptest
//!   shrinks and prints);
//! - if the reader accepts the input, write it back through contex's own writer and read that
//!   back (no file contex wrote is refused on reading);
//! - for an accepted world, build its simulator and step it for 0.1 s of robot time, and
//!   compute its ground truth (`world check`), also without a panic;
//! - stage 2: explore an accepted world (also a grid's) within a budget of
//!   [`STAGE2_ROBOT_S`] of robot time, and execute an accepted skill once (`skill run`); each
//!   must end within its budget: discovery's robot time at most the budget and one pass and
//!   one replay past it (the budget is checked between passes), a skill's roll-out within its
//!   longest duration, and either in less than [`STAGE2_WALL_S`] of wall-clock time. A run
//!   past its budget is a failure.
//!
//! MCAP input must also not reach the `mcap` crate's panic: the caught-panic error of
//! `record::read_pose_stream` counts as a failure here, so the length checks before the crate
//! are what keep it out.
//!
//! `cargo test --test fuzz_inputs` runs a short round (a few hundred cases per kind);
//! `cargo test --release --test fuzz_inputs -- --ignored` runs ≥ 100 000 cases per kind
//! (`CONTEX_FUZZ_CASES` sets the number, `CONTEX_FUZZ_KINDS=graph,dmp` the kinds) and
//! prints the counts. An abort (out of memory, stack overflow) cannot be caught in the
//! process: with `CONTEX_FUZZ_LAST=FILE` every case is written to `FILE` before it runs, so
//! the input of an abort is left there. Inputs that once failed are kept in
//! `tests/data/fuzz/` and checked by `fuzz_regressions_are_refused_without_a_panic`.

use std::io::Cursor;
use std::panic::{catch_unwind, AssertUnwindSafe};

use contex::dmp::{CartesianDmp, DmpConfig, PoseTrajectory};
use contex::graph::{Discoverer, DiscoveryConfig, TaskGraph};
use contex::math::{Pose, Quat, Vec3, Wrench};
use contex::record::{read_pose_stream, ImportError};
use contex::skills::{SkillFile, TaskSpec};
use contex::world::{
    builtin_names, builtin_world, grid_to_world, parse_cutting_world, parse_world, world_to_ron,
    Plant, Sim,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

/// The file kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    World,
    CuttingWorld,
    Skill,
    TffSpec,
    Graph,
    Dmp,
    Csv,
    Grid,
    Mcap,
}

const KINDS: [Kind; 9] = [
    Kind::World,
    Kind::CuttingWorld,
    Kind::Skill,
    Kind::TffSpec,
    Kind::Graph,
    Kind::Dmp,
    Kind::Csv,
    Kind::Grid,
    Kind::Mcap,
];

/// A 1 s demonstration along the maze's first corridor, turning slowly about z.
fn demo() -> PoseTrajectory {
    let n = 101;
    let times_s: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let poses = times_s
        .iter()
        .map(|t| Pose {
            position_m: Vec3::new(0.05 + 0.1 * t, 0.05, 0.0),
            orientation: Quat::from_euler_angles(0.0, 0.0, 0.2 * t),
        })
        .collect();
    PoseTrajectory { times_s, poses }
}

/// An MCAP file with a Foxglove PoseInFrame JSON stream on `/pose` and a ROS 2 PoseStamped
/// CDR stream on `/ros`, both in one uncompressed chunk per few messages, and a summary.
fn mcap_seed() -> Vec<u8> {
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .chunk_size(Some(2048))
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let none = std::collections::BTreeMap::new();
    let s = w
        .add_schema(
            "foxglove.PoseInFrame",
            "jsonschema",
            br#"{"type":"object"}"#,
        )
        .unwrap();
    let json = w.add_channel(s, "/pose", "json", &none).unwrap();
    let s = w
        .add_schema(
            "geometry_msgs/msg/PoseStamped",
            "ros2msg",
            b"std_msgs/Header header\ngeometry_msgs/Pose pose\n",
        )
        .unwrap();
    let cdr = w.add_channel(s, "/ros", "cdr", &none).unwrap();
    for k in 0..20u32 {
        let t = u64::from(k) * 10_000_000;
        let x = 0.05 + 0.005 * f64::from(k);
        let text = format!(
            r#"{{"timestamp":{{"sec":1,"nsec":{}}},"frame_id":"world","pose":{{"position":{{"x":{x},"y":0.05,"z":0}},"orientation":{{"x":0,"y":0,"z":0,"w":1}}}}}}"#,
            k * 10_000_000
        );
        let header = mcap::records::MessageHeader {
            channel_id: json,
            sequence: k,
            log_time: t,
            publish_time: t,
        };
        w.write_to_known_channel(&header, text.as_bytes()).unwrap();
        let mut b = vec![0x00, 0x01, 0, 0];
        b.extend(1u32.to_le_bytes());
        b.extend((k * 10_000_000).to_le_bytes());
        b.extend(6u32.to_le_bytes());
        b.extend(b"world\0");
        b.extend([0; 6]);
        for v in [x, 0.05, 0.0, 0.0, 0.0, 0.0, 1.0] {
            b.extend(v.to_le_bytes());
        }
        let header = mcap::records::MessageHeader {
            channel_id: cdr,
            ..header
        };
        w.write_to_known_channel(&header, &b).unwrap();
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

/// The files each kind's mutants start from.
fn corpus(kind: Kind) -> Vec<Vec<u8>> {
    let texts: Vec<String> = match kind {
        Kind::World => builtin_names()
            .iter()
            .map(|n| builtin_world(n).unwrap().to_string())
            .collect(),
        Kind::CuttingWorld => vec![
            include_str!("../worlds/cucumber.ron").into(),
            include_str!("../worlds/banana.ron").into(),
        ],
        Kind::Skill => vec![
            include_str!("../skills/cucumber-linear.skill.ron").into(),
            include_str!("../skills/cucumber-gaussian.skill.ron").into(),
            include_str!("../skills/cucumber-reinforce.skill.ron").into(),
            include_str!("../skills/lever-door.skill.ron").into(),
        ],
        Kind::TffSpec => vec![
            include_str!("../skills/cut.ron").into(),
            include_str!("../skills/door-open.ron").into(),
        ],
        Kind::Graph => vec![
            include_str!("../graphs/example.ron").into(),
            include_str!("../graphs/lever-door.ron").into(),
        ],
        Kind::Dmp => {
            let d = CartesianDmp::fit(&demo(), &DmpConfig::with_basis(8)).unwrap();
            vec![ron::ser::to_string_pretty(&d, Default::default()).unwrap()]
        }
        Kind::Csv => vec![demo().to_csv()],
        Kind::Grid => vec![
            "#########\n#S  #   #\n# # # # #\n# #   #G#\n#########\n".into(),
            "#######\n#S    #\n# ### #\n#    G#\n#######\n".into(),
        ],
        Kind::Mcap => return vec![mcap_seed()],
    };
    texts.into_iter().map(String::into_bytes).collect()
}

/// Values a number in a text file is replaced with.
const NUMBERS: [&str; 16] = [
    "0",
    "-1",
    "1",
    "0.0",
    "-0.0",
    "1e30",
    "-1e30",
    "1e-30",
    "1e-7",
    "NaN",
    "inf",
    "4294967295",
    "18446744073709551615",
    "100000",
    "9e15",
    "2",
];

/// Values a 4- or 8-byte field in a binary file is set to.
const WORDS: [u64; 8] = [
    0,
    1,
    u64::MAX,
    u64::MAX - 8,
    1 << 32,
    (1 << 32) - 1,
    1 << 63,
    4096,
];

/// One mutation; positions are fractions of the input's length, so a mutation fits any input.
#[derive(Clone, Debug)]
enum Op {
    FlipBit(f64, u8),
    SetByte(f64, u8),
    Insert(f64, Vec<u8>),
    Delete(f64, usize),
    Duplicate(f64, usize),
    Truncate(f64),
    /// Replace the number token nearest after this position with `NUMBERS[i]`.
    Number(f64, usize),
    /// Set the 8 (or 4) bytes at this position to `WORDS[i]`, little-endian.
    Word(f64, usize, bool),
}

fn op() -> impl Strategy<Value = Op> {
    let at = 0.0..1.0f64;
    prop_oneof![
        (at.clone(), 0u8..8).prop_map(|(a, b)| Op::FlipBit(a, b)),
        (at.clone(), any::<u8>()).prop_map(|(a, b)| Op::SetByte(a, b)),
        (
            at.clone(),
            prop_oneof![
                proptest::collection::vec(any::<u8>(), 1..8),
                proptest::sample::select(vec![
                    b"(".to_vec(),
                    b")".to_vec(),
                    b"[".to_vec(),
                    b",".to_vec(),
                    b"\"".to_vec(),
                    b"/*".to_vec(),
                    b"\n".to_vec(),
                    b"#".to_vec(),
                    b"Some(".to_vec(),
                ]),
            ]
        )
            .prop_map(|(a, b)| Op::Insert(a, b)),
        (at.clone(), 1usize..64).prop_map(|(a, n)| Op::Delete(a, n)),
        (at.clone(), 1usize..64).prop_map(|(a, n)| Op::Duplicate(a, n)),
        at.clone().prop_map(Op::Truncate),
        (at.clone(), 0..NUMBERS.len()).prop_map(|(a, i)| Op::Number(a, i)),
        (at.clone(), 0..NUMBERS.len()).prop_map(|(a, i)| Op::Number(a, i)),
        (at, 0..WORDS.len(), any::<bool>()).prop_map(|(a, i, w)| Op::Word(a, i, w)),
    ]
}

fn index(len: usize, at: f64) -> usize {
    ((len as f64 * at) as usize).min(len)
}

fn is_number_byte(b: u8) -> bool {
    b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'-' | b'+')
}

fn apply(bytes: &mut Vec<u8>, op: &Op) {
    let n = bytes.len();
    match op {
        Op::FlipBit(a, bit) if n > 0 => {
            let i = index(n - 1, *a);
            bytes[i] ^= 1u8 << *bit;
        }
        Op::SetByte(a, b) if n > 0 => {
            let i = index(n - 1, *a);
            bytes[i] = *b;
        }
        Op::Insert(a, b) => {
            let i = index(n, *a);
            let _: Vec<u8> = bytes.splice(i..i, b.iter().copied()).collect();
        }
        Op::Delete(a, k) => {
            let i = index(n, *a);
            let j = (i + k).min(n);
            bytes.drain(i..j);
        }
        Op::Duplicate(a, k) => {
            let i = index(n, *a);
            let j = (i + k).min(n);
            let part: Vec<u8> = bytes[i..j].to_vec();
            let _: Vec<u8> = bytes.splice(j..j, part).collect();
        }
        Op::Truncate(a) => bytes.truncate(index(n, *a)),
        Op::Number(a, v) => {
            // The first digit at or after the position, and the token around it.
            let Some(d) = (index(n, *a)..n).find(|&i| bytes[i].is_ascii_digit()) else {
                return;
            };
            let mut s = d;
            while s > 0 && is_number_byte(bytes[s - 1]) {
                s -= 1;
            }
            let mut e = d;
            while e < n && is_number_byte(bytes[e]) {
                e += 1;
            }
            let _: Vec<u8> = bytes.splice(s..e, NUMBERS[*v].bytes()).collect();
        }
        Op::Word(a, v, wide) => {
            let w = if *wide { 8 } else { 4 };
            if n < w {
                return;
            }
            let i = index(n - w, *a);
            let le = WORDS[*v].to_le_bytes();
            bytes[i..i + w].copy_from_slice(&le[..w]);
        }
        _ => {}
    }
}

/// Stage 2's discovery budget, in s of robot time: a few passes of any world.
const STAGE2_ROBOT_S: f64 = 10.0;

/// Stage 2's wall-clock bound per case, in s, far above what a case takes (milliseconds).
const STAGE2_WALL_S: f64 = 30.0;

/// Stage 2 of an accepted world: `world check`'s summary, then discovery within
/// [`STAGE2_ROBOT_S`]; `Err` if it ran past its budget.
fn explore_within_budget(w: &contex::world::schema::WorldDef) -> Result<(), String> {
    let truth = contex::world::truth::ground_truth(w);
    let _ = contex::world::truth::summary(w, "fuzz", &truth);
    let mut cfg = DiscoveryConfig::for_world(w);
    cfg.max_robot_time_s = STAGE2_ROBOT_S;
    let slack_s = 2.0 * cfg.csf.stop.max_pass_time_s;
    let Ok(mut d) = Discoverer::new(cfg) else {
        return Ok(()); // a configuration discovery refuses, with its reason
    };
    let t = std::time::Instant::now();
    let (found, _) = d.run_keeping(&mut Sim::new(w, 1), &mut ());
    let wall_s = t.elapsed().as_secs_f64();
    let robot_s = found.stats.robot_time_s;
    if robot_s > STAGE2_ROBOT_S + slack_s || wall_s > STAGE2_WALL_S {
        return Err(format!(
            "discovery ran past its budget of {STAGE2_ROBOT_S} s: {robot_s:.1} s of robot time, {wall_s:.1} s of wall time"
        ));
    }
    Ok(())
}

/// Stage 2 of an accepted skill: one execution, within its longest roll-out and
/// [`STAGE2_WALL_S`].
fn run_skill_within_budget(skill: &SkillFile) -> Result<(), String> {
    let t = std::time::Instant::now();
    let Ok(out) = contex::skills::run_skill(skill, 1) else {
        return Ok(()); // a clear error (a world that does not load, a diverged plant)
    };
    let wall_s = t.elapsed().as_secs_f64();
    // One control period of slack for the last step.
    let longest_s = skill.longest_rollout_s() + 0.01;
    if out.duration_s > longest_s || wall_s > STAGE2_WALL_S {
        return Err(format!(
            "skill run past its budget of {longest_s} s: {:.3} s of robot time, {wall_s:.1} s of wall time",
            out.duration_s
        ));
    }
    Ok(())
}

/// What became of one input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Outcome {
    Accepted,
    Refused,
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Read `bytes` as `kind` the way contex does, and check what the module docs promise.
/// `Err` describes a broken promise (other than a panic, which the caller catches).
fn check(kind: Kind, bytes: &[u8]) -> Result<Outcome, String> {
    let origin = "fuzz";
    let refused = |e: &dyn std::fmt::Display| {
        let e = e.to_string();
        if e.contains('\n') {
            return Err(format!("a refusal of more than one line: {e}"));
        }
        Ok(Outcome::Refused)
    };
    match kind {
        Kind::World => match parse_world(&text(bytes), origin) {
            Err(e) => refused(&e),
            Ok(w) => {
                let again = world_to_ron(&w);
                parse_world(&again, "rewritten")
                    .map_err(|e| format!("rewritten world refused: {e}"))?;
                let _ = contex::world::truth::ground_truth(&w);
                let mut sim = Sim::new(&w, 1);
                let _ = sim.reset();
                let steps = (0.1 / sim.control_period_s()).ceil() as usize;
                let push = Wrench {
                    force_n: Vec3::new(1.0, 1.0, 0.0),
                    torque_nm: Vec3::zeros(),
                };
                for _ in 0..steps {
                    if sim.step(&push).is_err() {
                        break;
                    }
                }
                explore_within_budget(&w)?;
                Ok(Outcome::Accepted)
            }
        },
        Kind::CuttingWorld => match parse_cutting_world(&text(bytes), origin) {
            Err(e) => refused(&e),
            Ok(_) => Ok(Outcome::Accepted),
        },
        Kind::Skill => match SkillFile::from_ron_str(&text(bytes), origin) {
            Err(e) => refused(&e),
            Ok(s) => {
                SkillFile::from_ron_str(&s.to_ron(), "rewritten")
                    .map_err(|e| format!("rewritten skill refused: {e}"))?;
                run_skill_within_budget(&s)?;
                Ok(Outcome::Accepted)
            }
        },
        Kind::TffSpec => match TaskSpec::from_ron_str(&text(bytes), origin) {
            Err(e) => refused(&e),
            Ok(_) => Ok(Outcome::Accepted),
        },
        Kind::Graph => match TaskGraph::from_ron(&text(bytes), origin) {
            Err(e) => refused(&e),
            Ok(g) => {
                let again = g.to_ron();
                let back = TaskGraph::from_ron(&again, "rewritten")
                    .map_err(|e| format!("rewritten graph refused: {e}"))?;
                if back.to_ron() != again {
                    return Err("a rewritten graph does not read back to the same bytes".into());
                }
                Ok(Outcome::Accepted)
            }
        },
        Kind::Dmp => match ron::from_str::<CartesianDmp>(&text(bytes)) {
            Err(e) => refused(&e),
            Ok(d) => {
                let again = ron::to_string(&d).map_err(|e| e.to_string())?;
                ron::from_str::<CartesianDmp>(&again)
                    .map_err(|e| format!("rewritten DMP refused: {e}"))?;
                Ok(Outcome::Accepted)
            }
        },
        Kind::Csv => match PoseTrajectory::parse_csv(&text(bytes)) {
            Err(e) => refused(&e),
            Ok(t) => {
                PoseTrajectory::parse_csv(&t.to_csv())
                    .map_err(|e| format!("rewritten CSV refused: {e}"))?;
                Ok(Outcome::Accepted)
            }
        },
        Kind::Grid => match grid_to_world(&text(bytes), origin, 0.1) {
            Err(e) => refused(&e),
            Ok(w) => {
                parse_world(&world_to_ron(&w), "rewritten")
                    .map_err(|e| format!("the world of a grid refused: {e}"))?;
                explore_within_budget(&w)?;
                Ok(Outcome::Accepted)
            }
        },
        Kind::Mcap => {
            let mut outcome = Outcome::Accepted;
            for topic in ["/pose", "/ros"] {
                match read_pose_stream(bytes, topic) {
                    Err(ImportError::Mcap(m)) if m.contains("mcap reader failed") => {
                        return Err(format!("the mcap crate panicked: {m}"));
                    }
                    Err(e) => outcome = refused(&e)?,
                    Ok(s) => {
                        if s.trajectory.validate(3).is_err() {
                            return Err("an imported stream is not a valid trajectory".into());
                        }
                    }
                }
            }
            Ok(outcome)
        }
    }
}

/// `check` under `catch_unwind`: a panic becomes a failure with its message, and so does a
/// case that takes longer than [`STAGE2_WALL_S`] (a reader or a run past any budget).
fn check_caught(kind: Kind, bytes: &[u8]) -> Result<Outcome, String> {
    let t = std::time::Instant::now();
    let r = catch_unwind(AssertUnwindSafe(|| check(kind, bytes)));
    let wall_s = t.elapsed().as_secs_f64();
    if wall_s > STAGE2_WALL_S {
        return Err(format!(
            "the case took {wall_s:.1} s of wall time (expected at most {STAGE2_WALL_S} s)"
        ));
    }
    match r {
        Ok(r) => r,
        Err(p) => Err(format!(
            "panic: {}",
            p.downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_default()
        )),
    }
}

/// Counts of one kind's run.
#[derive(Debug, Default)]
struct Counts {
    cases: usize,
    accepted: usize,
    refused: usize,
    /// The slowest case: its wall time in s and its input.
    slowest: (f64, Vec<u8>),
}

fn fuzz(kind: Kind, cases: u32) -> Counts {
    let seeds = corpus(kind);
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    let counts = std::cell::RefCell::new(Counts::default());
    let strategy = (0..seeds.len(), proptest::collection::vec(op(), 1..5));
    let last = std::env::var_os("CONTEX_FUZZ_LAST");
    let result = runner.run(&strategy, |(s, ops)| {
        let mut bytes = seeds[s].clone();
        for o in &ops {
            apply(&mut bytes, o);
        }
        if let Some(path) = &last {
            std::fs::write(path, &bytes).expect("CONTEX_FUZZ_LAST is a writable file");
        }
        let t = std::time::Instant::now();
        let checked = check_caught(kind, &bytes);
        let wall_s = t.elapsed().as_secs_f64();
        match checked {
            Ok(out) => {
                let mut c = counts.borrow_mut();
                c.cases += 1;
                if wall_s > c.slowest.0 {
                    c.slowest = (wall_s, bytes.clone());
                }
                match out {
                    Outcome::Accepted => c.accepted += 1,
                    Outcome::Refused => c.refused += 1,
                }
                Ok(())
            }
            Err(e) => Err(TestCaseError::fail(format!(
                "{kind:?}: {e}\ninput ({} bytes): {:?}",
                bytes.len(),
                text(&bytes)
            ))),
        }
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    counts.into_inner()
}

/// A short round for every `cargo test`: a few seconds in all.
#[test]
fn mutated_inputs_of_every_kind_are_refused_or_read_without_a_panic() {
    for kind in KINDS {
        let cases = match kind {
            Kind::Graph => 60,
            Kind::World => 150,
            _ => 300,
        };
        let c = fuzz(kind, cases);
        assert!(c.refused > 0, "{kind:?}: no mutant was refused: {c:?}");
    }
}

/// The long run: ≥ 100 000 cases per kind (`CONTEX_FUZZ_CASES` to change), with counts.
#[test]
#[ignore = "long: about 100 000 cases per file kind"]
fn long_fuzz_run_of_every_kind() {
    let cases: u32 = std::env::var("CONTEX_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    let only = std::env::var("CONTEX_FUZZ_KINDS").unwrap_or_default();
    for kind in KINDS {
        if !only.is_empty()
            && !only
                .split(',')
                .any(|k| k.eq_ignore_ascii_case(&format!("{kind:?}")))
        {
            continue;
        }
        let t = std::time::Instant::now();
        let c = fuzz(kind, cases);
        eprintln!(
            "{kind:?}: {} cases, {} accepted, {} refused, 0 panics, 0 past their budget, {:.1} s; slowest case {:.3} s",
            c.cases,
            c.accepted,
            c.refused,
            t.elapsed().as_secs_f64(),
            c.slowest.0
        );
        // The slowest input, to look at (`CONTEX_FUZZ_SLOWEST=DIR`).
        if let Some(dir) = std::env::var_os("CONTEX_FUZZ_SLOWEST") {
            let path = std::path::Path::new(&dir).join(format!("{kind:?}-slowest"));
            std::fs::write(&path, &c.slowest.1).expect("CONTEX_FUZZ_SLOWEST is a directory");
        }
    }
}

/// Inputs that once panicked or broke a promise, kept as files named `KIND-what.EXT`.
#[test]
fn fuzz_regressions_are_refused_without_a_panic() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
    let entries = std::fs::read_dir(&dir).expect("tests/data/fuzz holds the regressions");
    for entry in entries {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let kind = KINDS
            .into_iter()
            .find(|k| {
                name.to_lowercase()
                    .starts_with(&format!("{k:?}-").to_lowercase())
            })
            .unwrap_or_else(|| panic!("{name}: expected a name starting with a kind, e.g. world-"));
        let bytes = std::fs::read(&path).unwrap();
        let r = check_caught(kind, &bytes);
        assert!(r.is_ok(), "{name}: {r:?}");
    }
}
