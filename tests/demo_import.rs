//! Demonstrations from MCAP: pose streams written by the test itself — a ROS 2
//! `geometry_msgs/msg/PoseStamped` stream in hand-encoded CDR (as `ros2 bag` records it) and a
//! Foxglove `PoseInFrame` JSON stream, both through the `mcap` crate's writer, not contex's
//! recorder — are imported, fitted and replayed; damaged and foreign files give clear errors.

#[path = "common/cli.rs"]
mod cli;
use cli::*;

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::PathBuf;

use contex::record::{read_pose_stream, ImportError, PoseStreamEncoding};

/// The ROS 2 message definition `ros2 bag` stores as the schema (`ros2msg`).
const POSE_STAMPED_MSG: &str = "std_msgs/Header header\ngeometry_msgs/Pose pose\n\
================================================================================\n\
MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
================================================================================\n\
MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n\
================================================================================\n\
MSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n\
================================================================================\n\
MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n\
================================================================================\n\
MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";

/// The demonstration: 2 s at 100 Hz from the maze's start (0.05, 0.05) along its first
/// corridor to (0.15, 0.05), turning slowly about z, with a minimum-jerk profile.
fn demo_pose(k: usize) -> ([f64; 3], [f64; 4]) {
    let s = k as f64 / 200.0;
    let h = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    let angle: f64 = 0.1 * h;
    (
        [0.05 + 0.1 * h, 0.05, 0.0],
        [0.0, 0.0, (angle / 2.0).sin(), (angle / 2.0).cos()],
    )
}

const STAMP0_S: i32 = 1_700_000_000;

/// One PoseStamped in CDR, by hand: encapsulation header (CDR_LE 00 01 or CDR_BE 00 00, two
/// option bytes), stamp (int32, uint32), frame_id (uint32 length with the NUL, bytes), then
/// seven float64 aligned to 8 counted from the end of the header.
fn pose_stamped_cdr(k: usize, little: bool) -> Vec<u8> {
    let (p, q) = demo_pose(k);
    let mut b = vec![0x00, if little { 0x01 } else { 0x00 }, 0x00, 0x00];
    let ns = k as u64 * 10_000_000;
    let u = |x: u32| {
        if little {
            x.to_le_bytes()
        } else {
            x.to_be_bytes()
        }
    };
    b.extend(u(STAMP0_S as u32 + (ns / 1_000_000_000) as u32));
    b.extend(u((ns % 1_000_000_000) as u32));
    // frame "world": 6 bytes with its NUL, body offset 12 + 6 = 18, padded to 24.
    b.extend(u(6));
    b.extend(b"world\0");
    b.extend([0u8; 6]);
    assert_eq!((b.len() - 4) % 8, 0);
    for x in p.iter().chain(q.iter()) {
        b.extend(if little {
            x.to_le_bytes()
        } else {
            x.to_be_bytes()
        });
    }
    b
}

fn pose_in_frame_json(k: usize) -> Vec<u8> {
    let (p, q) = demo_pose(k);
    let ns = k as u64 * 10_000_000;
    serde_json::json!({
        "timestamp": {"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000},
        "frame_id": "world",
        "pose": {
            "position": {"x": p[0], "y": p[1], "z": p[2]},
            "orientation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]},
        },
    })
    .to_string()
    .into_bytes()
}

/// An MCAP file with the pose stream on `/demo/pose` and a log message on `/rosout`.
fn mcap_file(ros2: bool) -> Vec<u8> {
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let none = BTreeMap::new();
    let (schema, channel) = if ros2 {
        let s = w
            .add_schema(
                "geometry_msgs/msg/PoseStamped",
                "ros2msg",
                POSE_STAMPED_MSG.as_bytes(),
            )
            .unwrap();
        (s, w.add_channel(s, "/demo/pose", "cdr", &none).unwrap())
    } else {
        let s = w
            .add_schema(
                "foxglove.PoseInFrame",
                "jsonschema",
                br#"{"type":"object"}"#,
            )
            .unwrap();
        (s, w.add_channel(s, "/demo/pose", "json", &none).unwrap())
    };
    let _ = schema;
    let log_schema = w
        .add_schema("foxglove.Log", "jsonschema", br#"{"type":"object"}"#)
        .unwrap();
    let log = w.add_channel(log_schema, "/rosout", "json", &none).unwrap();
    for k in 0..=200 {
        let data = if ros2 {
            // Alternate byte orders: each message carries its own.
            pose_stamped_cdr(k, k % 2 == 0)
        } else {
            pose_in_frame_json(k)
        };
        let t = 5_000_000_000 + k as u64 * 10_000_000;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: k as u32,
            log_time: t,
            publish_time: t,
        };
        w.write_to_known_channel(&header, &data).unwrap();
        if k % 50 == 0 {
            let header = mcap::records::MessageHeader {
                channel_id: log,
                ..header
            };
            w.write_to_known_channel(&header, br#"{"message":"hi"}"#)
                .unwrap();
        }
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

fn check_stream(bytes: &[u8], encoding: PoseStreamEncoding) {
    let s = read_pose_stream(bytes, "/demo/pose").unwrap();
    assert_eq!(s.encoding, encoding);
    assert_eq!(s.frame_id, "world");
    assert_eq!(s.dropped, 0);
    let t = &s.trajectory;
    assert_eq!(t.len(), 201);
    for (k, (time, pose)) in t.times_s.iter().zip(&t.poses).enumerate() {
        assert!((time - k as f64 * 0.01).abs() < 1e-6, "{k}: {time}");
        let (p, q) = demo_pose(k);
        assert!((pose.position_m - contex::math::Vec3::from(p)).norm() < 1e-12);
        let qq = pose.orientation.quaternion();
        assert!(
            (qq.k - q[2]).abs() < 1e-12 && (qq.w - q[3]).abs() < 1e-12,
            "{k}"
        );
    }
}

#[test]
fn a_ros2_pose_stamped_cdr_stream_is_read_in_both_byte_orders() {
    check_stream(&mcap_file(true), PoseStreamEncoding::Ros2PoseStampedCdr);
}

#[test]
fn a_foxglove_pose_in_frame_json_stream_is_read() {
    check_stream(
        &mcap_file(false),
        PoseStreamEncoding::FoxglovePoseInFrameJson,
    );
}

#[test]
fn foreign_and_damaged_files_are_clear_errors() {
    let bytes = mcap_file(true);
    match read_pose_stream(&bytes, "/nope") {
        Err(ImportError::NoTopic { available, .. }) => {
            assert_eq!(available, ["/demo/pose", "/rosout"]);
        }
        other => panic!("{other:?}"),
    }
    let e = read_pose_stream(&bytes, "/rosout").unwrap_err();
    assert!(e.to_string().contains("schema `foxglove.Log`"), "{e}");
    let e = read_pose_stream(&bytes[..bytes.len() * 2 / 3], "/demo/pose").unwrap_err();
    assert!(matches!(e, ImportError::Mcap(_)), "{e:?}");
    assert!(e.to_string().contains("truncated"), "{e}");
    let e = read_pose_stream(b"t,x,y,z\n0,0,0,0\n", "/demo/pose").unwrap_err();
    assert!(e.to_string().contains("MCAP magic"), "{e}");
}

fn scratch(name: &str) -> PathBuf {
    cli::scratch("demo", name)
}

#[test]
fn demo_import_then_replay_in_the_maze_ends_at_the_demonstrated_goal() {
    let file = scratch("ros2.mcap");
    std::fs::write(&file, mcap_file(true)).unwrap();
    let ron = scratch("demo.ron");
    let _ = std::fs::remove_file(&ron);
    let f = file.to_str().unwrap();
    let o = contex(&[
        "demo",
        "import",
        f,
        "--topic",
        "/demo/pose",
        "-o",
        ron.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["samples"], 201);
    assert_eq!(v["encoding"], "cdr");
    assert_eq!(v["schema"], "geometry_msgs/msg/PoseStamped");
    assert!(v["rms_position_m"].as_f64().unwrap() < 1e-3, "{v}");
    assert!(
        (v["goal_m"][0].as_f64().unwrap() - 0.15).abs() < 1e-6,
        "{v}"
    );

    let o = contex(&["demo", "replay", ron.to_str().unwrap(), "maze", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let end = &v["final_position_m"];
    // Along the corridor, in it: x reaches 0.15 within a few mm, y stays in the 2 mm play.
    assert!((end[0].as_f64().unwrap() - 0.15).abs() < 0.005, "{v}");
    assert!((end[1].as_f64().unwrap() - 0.05).abs() < 0.003, "{v}");
    assert!(v["distance_to_goal_m"].as_f64().unwrap() < 0.005, "{v}");
}

#[test]
fn demo_import_of_a_truncated_file_fails_cleanly_and_writes_nothing() {
    let bytes = mcap_file(false);
    let file = scratch("truncated.mcap");
    std::fs::write(&file, &bytes[..bytes.len() / 2]).unwrap();
    let ron = scratch("never.ron");
    let _ = std::fs::remove_file(&ron);
    let o = contex(&[
        "demo",
        "import",
        file.to_str().unwrap(),
        "--topic",
        "/demo/pose",
        "-o",
        ron.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("truncated.mcap") && err.contains("truncated"),
        "{err}"
    );
    assert!(!ron.exists());
    let o = contex(&["demo", "import", file.to_str().unwrap(), "--topic", "/x"]);
    assert!(!o.status.success());
}

/// A minimal MCAP file on which the `mcap` crate (0.26) panics: the magic, then a Header
/// record whose length field is 2⁶⁴ − 1, which overflows an index in the crate's linear
/// reader ("range start index 9 out of range"). `record::read_pose_stream` checks record
/// lengths before the crate reads them and catches a panic of the crate besides; once the
/// crate checks its lengths itself, `the_mcap_crate_still_panics_on_an_overflowing_record_length`
/// fails and both guards can go.
const RECORD_LENGTH_OVERFLOW: &[u8] = include_bytes!("data/mcap_record_length_overflow.mcap");

#[test]
fn an_overflowing_record_length_is_a_clear_error_not_a_panic() {
    let e = read_pose_stream(RECORD_LENGTH_OVERFLOW, "/demo/pose").unwrap_err();
    assert!(matches!(e, ImportError::Mcap(_)), "{e:?}");
    assert!(
        e.to_string().contains("claims 18446744073709551615 bytes"),
        "{e}"
    );
    // The same eight bytes set in a real recording: every record's length field.
    let good = mcap_file(true);
    let mut pos = 8;
    let mut damaged = 0;
    while pos + 9 <= good.len() - 8 {
        let len = u64::from_le_bytes(good[pos + 1..pos + 9].try_into().unwrap()) as usize;
        let mut bad = good.clone();
        bad[pos + 1..pos + 9].copy_from_slice(&u64::MAX.to_le_bytes());
        let r = std::panic::catch_unwind(|| read_pose_stream(&bad, "/demo/pose"));
        let e = r.unwrap_or_else(|_| panic!("a panic with the length at byte {pos}"));
        assert!(e.is_err(), "length at byte {pos}");
        damaged += 1;
        pos += 9 + len;
    }
    assert!(damaged > 3, "{damaged} records");
}

#[test]
fn the_mcap_crate_still_panics_on_an_overflowing_record_length() {
    let r = std::panic::catch_unwind(|| {
        let stream = mcap::MessageStream::new(RECORD_LENGTH_OVERFLOW);
        stream.map(|s| s.count()).ok()
    });
    assert!(
        r.is_err(),
        "the mcap crate reads the file without panicking now: the length check and catch_unwind in record/import.rs can go"
    );
}

#[test]
fn demo_import_of_an_overflowing_record_length_fails_with_one_line() {
    let file = scratch("overflow.mcap");
    std::fs::write(&file, RECORD_LENGTH_OVERFLOW).unwrap();
    let o = contex(&[
        "demo",
        "import",
        file.to_str().unwrap(),
        "--topic",
        "/demo/pose",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("overflow.mcap") && err.contains("claims"),
        "{err}"
    );
}

/// A pose stream whose stamps jump (one PoseStamped 21 years off) gave a DMP with a τ of 21
/// years, and `demo replay` of it never ended. The jump is refused on import, naming the
/// sample, and a DMP of such a τ is refused by `demo replay`.
#[test]
fn a_stream_whose_stamps_jump_is_refused_and_so_is_replaying_a_dmp_of_years() {
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let s = w
        .add_schema(
            "geometry_msgs/msg/PoseStamped",
            "ros2msg",
            POSE_STAMPED_MSG.as_bytes(),
        )
        .unwrap();
    let ch = w
        .add_channel(s, "/demo/pose", "cdr", &BTreeMap::new())
        .unwrap();
    for k in 0..=200 {
        let mut data = pose_stamped_cdr(k, true);
        if k == 200 {
            // 21 years earlier.
            let sec = STAMP0_S - 21 * 365 * 86_400;
            data[4..8].copy_from_slice(&sec.to_le_bytes());
        }
        let t = 5_000_000_000 + k as u64 * 10_000_000;
        let header = mcap::records::MessageHeader {
            channel_id: ch,
            sequence: k as u32,
            log_time: t,
            publish_time: t,
        };
        w.write_to_known_channel(&header, &data).unwrap();
    }
    w.finish().unwrap();
    let bytes = w.into_inner().into_inner();
    let e = read_pose_stream(&bytes, "/demo/pose").unwrap_err();
    assert!(matches!(e, ImportError::TimeJump { .. }), "{e:?}");
    assert!(
        e.to_string().contains("from message 200 to message 0"),
        "{e}"
    );

    // A DMP of a year, as an older import could write it, is not replayed.
    let year = contex::dmp::CartesianDmp::fit(
        &contex::dmp::PoseTrajectory {
            times_s: vec![0.0, 1.0, 3.2e7],
            poses: vec![contex::math::Pose::IDENTITY; 3],
        },
        &contex::dmp::DmpConfig::with_basis(5),
    )
    .unwrap();
    let file = scratch("year.ron");
    std::fs::write(&file, ron::to_string(&year).unwrap()).unwrap();
    let o = contex(&["demo", "replay", file.to_str().unwrap(), "maze"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("tau_secs") && err.contains("at most 3600 s"),
        "{err}"
    );
}
