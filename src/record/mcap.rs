//! An MCAP recording for Foxglove: [`McapRecorder`].
//!
//! Messages are JSON (`message_encoding = "json"`, `schema encoding = "jsonschema"`) under
//! Foxglove's well-known schema names, so Foxglove's 3-D, plot and log panels understand them
//! with no extension, plus two small schemas of ours for wrenches and scalars
//! (`docs/mcap.md` documents every topic and field). Every message is stamped in simulated
//! time: `log_time = publish_time =` [`Stamp::time_s`] in ns. The file is chunked and indexed
//! (the `mcap` writer's defaults, uncompressed chunks of 1 MiB) so viewers seek in it.
//!
//! | topic | schema | when |
//! |---|---|---|
//! | `/world` | `foxglove.SceneUpdate` | once: the slot's free region (cubes), centre lines, start, goal |
//! | `/tcp` | `foxglove.PoseInFrame` | every sample: the measured TCP pose in `world` |
//! | `/setpoint` | `foxglove.PoseInFrame` | every sample: the impedance set-point |
//! | `/tf` | `foxglove.FrameTransform` | every sample: `world → tcp`, `world → fs` (the FS frame [t n b] at the TCP) |
//! | `/forces` | `foxglove.SceneUpdate` | every sample: measured (red) and probing (cyan) force arrows at the TCP |
//! | `/wrench` | `contex.Wrenches` | every sample: measured, commanded and probing wrench, phase |
//! | `/path` | `foxglove.SceneUpdate` | at the end of every pass: its TCP path as a line strip (`pass/N`) |
//! | `/graph` | `foxglove.SceneUpdate` | when the task graph grows: nodes (spheres coloured as Fig. 1), edges (line strips), labels |
//! | `/events` | `foxglove.Log` | every event: passes, nodes, edges, episodes, updates |
//! | `/scalar/NAME` | `contex.Scalar` | every scalar |
//!
//! The file is written to a temporary file beside the target and renamed into place by
//! [`Recorder::finish`]; a recording that is dropped unfinished leaves nothing behind.
//!
//! Why hand-written JSON on the `mcap` crate rather than Foxglove's SDK crate `foxglove`:
//! - *Compile cost.* The SDK (protobuf with the official descriptors) is ≈ 60 crates and
//!   about 1.5 min to build. The `mcap` crate without its compression codecs is 35 crates,
//!   61 s cold on a loaded 2-core machine; its default zstd and lz4 codecs build C code and
//!   took that to 264 s (lz4 alone 172 s), so contex writes uncompressed chunks.
//! - *Correctness.* Foxglove recognises a message by its schema name and reads JSON
//!   natively; the field names here follow Foxglove's published JSON schemas, and the reader
//!   tests (`tests/record_mcap.rs`) check every message written against the fields its
//!   schema requires, with the `mcap` crate's reader and the Python `mcap` package. Six
//!   small schemas do not need a code generator.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::{Event, RecordError, Recorder, Stamp};
use crate::control::{PathSample, Phase};
use crate::graph::TaskGraph;
use crate::math::{Pose, Quat, Vec3, Wrench};
use crate::spec::NodeKind;
use crate::world::schema::{ConditionDef, MechanismDef, WorldDef};

/// Schema of `/wrench` messages (ours; see `docs/mcap.md`).
pub const WRENCHES_SCHEMA: &str = "contex.Wrenches";
/// Schema of `/scalar/NAME` messages (ours; see `docs/mcap.md`).
pub const SCALAR_SCHEMA: &str = "contex.Scalar";

/// The JSON schemas written into the file, by name. Foxglove's are the subset of the
/// published schemas that contex fills (same titles and field names).
pub const SCHEMAS: [(&str, &str); 6] = [
    ("foxglove.PoseInFrame", POSE_IN_FRAME),
    ("foxglove.FrameTransform", FRAME_TRANSFORM),
    ("foxglove.SceneUpdate", SCENE_UPDATE),
    ("foxglove.Log", LOG),
    (WRENCHES_SCHEMA, WRENCHES),
    (SCALAR_SCHEMA, SCALAR),
];

// `concat!` takes literals only, so the shared parts are spelled out through a macro.
macro_rules! time {
    () => {
        r#"{"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}},"required":["sec","nsec"]}"#
    };
}
macro_rules! vec3 {
    () => {
        r#"{"type":"object","title":"foxglove.Vector3","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}},"required":["x","y","z"]}"#
    };
}
macro_rules! quat {
    () => {
        r#"{"type":"object","title":"foxglove.Quaternion","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}},"required":["x","y","z","w"]}"#
    };
}
macro_rules! color {
    () => {
        r#"{"type":"object","title":"foxglove.Color","properties":{"r":{"type":"number"},"g":{"type":"number"},"b":{"type":"number"},"a":{"type":"number"}},"required":["r","g","b","a"]}"#
    };
}
macro_rules! pose {
    () => {
        concat!(
            r#"{"type":"object","title":"foxglove.Pose","properties":{"position":"#,
            vec3!(),
            r#","orientation":"#,
            quat!(),
            r#"},"required":["position","orientation"]}"#
        )
    };
}
macro_rules! wrench {
    () => {
        concat!(
            r#"{"type":"object","properties":{"force_n":"#,
            vec3!(),
            r#","torque_nm":"#,
            vec3!(),
            r#"},"required":["force_n","torque_nm"]}"#
        )
    };
}

const POSE_IN_FRAME: &str = concat!(
    r#"{"title":"foxglove.PoseInFrame","description":"A timestamped pose for an object or reference frame in 3D space","type":"object","properties":{"timestamp":"#,
    time!(),
    r#","frame_id":{"type":"string"},"pose":"#,
    pose!(),
    r#"},"required":["timestamp","frame_id","pose"]}"#
);

const FRAME_TRANSFORM: &str = concat!(
    r#"{"title":"foxglove.FrameTransform","description":"A transform between two reference frames in 3D space","type":"object","properties":{"timestamp":"#,
    time!(),
    r#","parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":"#,
    vec3!(),
    r#","rotation":"#,
    quat!(),
    r#"},"required":["timestamp","parent_frame_id","child_frame_id","translation","rotation"]}"#
);

const SCENE_UPDATE: &str = concat!(
    r#"{"title":"foxglove.SceneUpdate","description":"An update to the entities displayed in a 3D scene","type":"object","properties":{"deletions":{"type":"array","items":{"title":"foxglove.SceneEntityDeletion","type":"object","properties":{"timestamp":"#,
    time!(),
    r#","type":{"type":"integer","description":"0 MATCHING_ID, 1 ALL"},"id":{"type":"string"}},"required":["timestamp","type","id"]}},"entities":{"type":"array","items":{"title":"foxglove.SceneEntity","type":"object","properties":{"timestamp":"#,
    time!(),
    r#","frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":{"type":"object","title":"duration","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer","minimum":0,"maximum":999999999}},"required":["sec","nsec"]},"frame_locked":{"type":"boolean"},"metadata":{"type":"array","items":{"title":"foxglove.KeyValuePair","type":"object","properties":{"key":{"type":"string"},"value":{"type":"string"}},"required":["key","value"]}},"arrows":{"type":"array","items":{"title":"foxglove.ArrowPrimitive","type":"object","properties":{"pose":"#,
    pose!(),
    r#","shaft_length":{"type":"number"},"shaft_diameter":{"type":"number"},"head_length":{"type":"number"},"head_diameter":{"type":"number"},"color":"#,
    color!(),
    r#"},"required":["pose","shaft_length","shaft_diameter","head_length","head_diameter","color"]}},"cubes":{"type":"array","items":{"title":"foxglove.CubePrimitive","type":"object","properties":{"pose":"#,
    pose!(),
    r#","size":"#,
    vec3!(),
    r#","color":"#,
    color!(),
    r#"},"required":["pose","size","color"]}},"spheres":{"type":"array","items":{"title":"foxglove.SpherePrimitive","type":"object","properties":{"pose":"#,
    pose!(),
    r#","size":"#,
    vec3!(),
    r#","color":"#,
    color!(),
    r#"},"required":["pose","size","color"]}},"cylinders":{"type":"array","items":{"title":"foxglove.CylinderPrimitive","type":"object"}},"lines":{"type":"array","items":{"title":"foxglove.LinePrimitive","type":"object","properties":{"type":{"type":"integer","description":"0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST"},"pose":"#,
    pose!(),
    r#","thickness":{"type":"number"},"scale_invariant":{"type":"boolean"},"points":{"type":"array","items":{"title":"foxglove.Point3","type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}},"required":["x","y","z"]}},"color":"#,
    color!(),
    r#","colors":{"type":"array","items":"#,
    color!(),
    r#"},"indices":{"type":"array","items":{"type":"integer","minimum":0}}},"required":["type","pose","thickness","scale_invariant","points","color","colors","indices"]}},"triangles":{"type":"array","items":{"title":"foxglove.TriangleListPrimitive","type":"object"}},"texts":{"type":"array","items":{"title":"foxglove.TextPrimitive","type":"object","properties":{"pose":"#,
    pose!(),
    r#","billboard":{"type":"boolean"},"font_size":{"type":"number"},"scale_invariant":{"type":"boolean"},"color":"#,
    color!(),
    r#","text":{"type":"string"}},"required":["pose","billboard","font_size","scale_invariant","color","text"]}},"models":{"type":"array","items":{"title":"foxglove.ModelPrimitive","type":"object"}}},"required":["timestamp","frame_id","id","lifetime","frame_locked","metadata","arrows","cubes","spheres","cylinders","lines","triangles","texts","models"]}}},"required":["deletions","entities"]}"#
);

const LOG: &str = concat!(
    r#"{"title":"foxglove.Log","description":"A log message","type":"object","properties":{"timestamp":"#,
    time!(),
    r#","level":{"type":"integer","description":"0 UNKNOWN, 1 DEBUG, 2 INFO, 3 WARNING, 4 ERROR, 5 FATAL"},"message":{"type":"string"},"name":{"type":"string"},"file":{"type":"string"},"line":{"type":"integer","minimum":0}},"required":["timestamp","level","message","name","file","line"]}"#
);

const WRENCHES: &str = concat!(
    r#"{"title":"contex.Wrenches","description":"The wrenches of one CSF controller sample, world frame: measured (environment on the TCP, from the F/T sensor), commanded (impedance law plus probing wrench, Simonič 2024 Eqs. 7-8) and probing; forces in N, torques in Nm","type":"object","properties":{"timestamp":"#,
    time!(),
    r#","measured":"#,
    wrench!(),
    r#","commanded":"#,
    wrench!(),
    r#","probing":"#,
    wrench!(),
    r#","following":{"type":"boolean","description":"false while the pass is still starting (no probing), true while following"}},"required":["timestamp","measured","commanded","probing","following"]}"#
);

const SCALAR: &str = concat!(
    r#"{"title":"contex.Scalar","description":"One value of a named time series (the topic is /scalar/NAME; units are in the name, e.g. speed_m_s)","type":"object","properties":{"timestamp":"#,
    time!(),
    r#","name":{"type":"string"},"value":{"type":"number"}},"required":["timestamp","name","value"]}"#
);

/// Channel ids of the fixed topics.
#[derive(Debug, Clone, Copy)]
struct Channels {
    world: u16,
    tcp: u16,
    setpoint: u16,
    tf: u16,
    forces: u16,
    wrench: u16,
    path: u16,
    graph: u16,
    events: u16,
}

/// An MCAP recording (see the module docs for its topics).
pub struct McapRecorder {
    path: PathBuf,
    tmp: PathBuf,
    writer: Option<::mcap::Writer<BufWriter<File>>>,
    channels: Channels,
    scalar_schema: u16,
    scalars: BTreeMap<&'static str, u16>,
    /// First write error; later writes are skipped and `finish` reports it.
    error: Option<String>,
    /// JSON text of the message being built (reused).
    buf: String,
    /// TCP positions of the current pass, for its line strip on `/path`.
    pass_points: Vec<[f64; 3]>,
    passes: usize,
    sequence: u32,
    last_time_s: f64,
}

impl std::fmt::Debug for McapRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapRecorder")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

fn write_error(path: &Path, e: impl std::fmt::Display) -> RecordError {
    RecordError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

impl McapRecorder {
    /// Start a recording that [`Recorder::finish`] moves to `path`.
    pub fn create(path: &Path) -> Result<McapRecorder, RecordError> {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let name = path
            .file_name()
            .ok_or_else(|| write_error(path, "not a file path"))?;
        let tmp = dir.join(format!(
            ".{}.tmp{}",
            name.to_string_lossy(),
            std::process::id()
        ));
        let file =
            File::create(&tmp).map_err(|e| write_error(path, format!("cannot create: {e}")))?;
        let result = Self::start(path, &tmp, file);
        if result.is_err() {
            std::fs::remove_file(&tmp).ok();
        }
        result
    }

    fn start(path: &Path, tmp: &Path, file: File) -> Result<McapRecorder, RecordError> {
        let e = |e: ::mcap::McapError| write_error(path, e);
        let options = ::mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .library(concat!("contex ", env!("CARGO_PKG_VERSION")));
        let mut w = options.create(BufWriter::new(file)).map_err(e)?;
        let mut ids = BTreeMap::new();
        for (name, text) in SCHEMAS {
            ids.insert(
                name,
                w.add_schema(name, "jsonschema", text.as_bytes())
                    .map_err(e)?,
            );
        }
        let none = BTreeMap::new();
        let mut channel =
            |topic: &str, schema: &str| w.add_channel(ids[schema], topic, "json", &none);
        let channels = Channels {
            world: channel("/world", "foxglove.SceneUpdate").map_err(e)?,
            tcp: channel("/tcp", "foxglove.PoseInFrame").map_err(e)?,
            setpoint: channel("/setpoint", "foxglove.PoseInFrame").map_err(e)?,
            tf: channel("/tf", "foxglove.FrameTransform").map_err(e)?,
            forces: channel("/forces", "foxglove.SceneUpdate").map_err(e)?,
            wrench: channel("/wrench", WRENCHES_SCHEMA).map_err(e)?,
            path: channel("/path", "foxglove.SceneUpdate").map_err(e)?,
            graph: channel("/graph", "foxglove.SceneUpdate").map_err(e)?,
            events: channel("/events", "foxglove.Log").map_err(e)?,
        };
        Ok(McapRecorder {
            path: path.to_path_buf(),
            tmp: tmp.to_path_buf(),
            writer: Some(w),
            channels,
            scalar_schema: ids[SCALAR_SCHEMA],
            scalars: BTreeMap::new(),
            error: None,
            buf: String::with_capacity(4096),
            pass_points: Vec::new(),
            passes: 0,
            sequence: 0,
            last_time_s: 0.0,
        })
    }

    /// The file the recording is moved to when it finishes.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Write `self.buf` as one message on `channel` at `time_s`.
    fn emit(&mut self, channel: u16, time_s: f64) {
        let (Some(w), None) = (self.writer.as_mut(), &self.error) else {
            return;
        };
        let ns = nanos(time_s);
        self.sequence = self.sequence.wrapping_add(1);
        let header = ::mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: ns,
            publish_time: ns,
        };
        if let Err(e) = w.write_to_known_channel(&header, self.buf.as_bytes()) {
            self.error = Some(e.to_string());
        }
        self.last_time_s = self.last_time_s.max(time_s);
    }

    fn emit_value(&mut self, channel: u16, time_s: f64, value: &Value) {
        self.buf.clear();
        self.buf.push_str(&value.to_string());
        self.emit(channel, time_s);
    }

    /// The TCP path of the pass that just ended (or of what was recorded since the last one).
    fn flush_pass(&mut self, time_s: f64, replay: bool) {
        if self.pass_points.len() < 2 {
            self.pass_points.clear();
            return;
        }
        let colour = if replay {
            [0.6, 0.6, 0.6, 0.5]
        } else {
            [0.95, 0.75, 0.1, 1.0]
        };
        let line = json!({
            "type": 0,
            "pose": pose_json(&Pose::IDENTITY),
            "thickness": 2.0,
            "scale_invariant": true,
            "points": self.pass_points.iter().map(|p| json!({"x": p[0], "y": p[1], "z": p[2]})).collect::<Vec<_>>(),
            "color": colour_json(colour),
            "colors": [],
            "indices": [],
        });
        let id = format!("pass/{}", self.passes);
        let value = scene_update(
            time_s,
            vec![entity(
                time_s,
                &id,
                Entity {
                    lines: vec![line],
                    metadata: vec![("replay", replay.to_string())],
                    ..Entity::default()
                },
            )],
        );
        self.pass_points.clear();
        self.emit_value(self.channels.path, time_s, &value);
    }
}

impl Drop for McapRecorder {
    fn drop(&mut self) {
        if let Some(w) = self.writer.take() {
            // Unfinished: close the writer (which completes the temporary file), then remove it.
            drop(w);
            std::fs::remove_file(&self.tmp).ok();
        }
    }
}

/// Seconds to whole nanoseconds (negative or non-finite times clamp to 0).
fn nanos(time_s: f64) -> u64 {
    if time_s.is_finite() && time_s > 0.0 {
        (time_s * 1e9).round() as u64
    } else {
        0
    }
}

/// Decimals of the numbers in per-sample messages: 1 µm, 1 µN, 1e-6 of a quaternion
/// component — far below the sensor noise, and half the size of round-trip precision.
const SAMPLE_DECIMALS: usize = 6;

/// A number as JSON with [`SAMPLE_DECIMALS`] decimals, trailing zeros trimmed (non-finite
/// values, which JSON cannot hold, as `null`). Formatted through integers: fixed-precision
/// float formatting would be the larger part of a sample's cost.
fn num(s: &mut String, x: f64) {
    const SCALE: f64 = 1e6;
    const _: () = assert!(SAMPLE_DECIMALS == 6);
    if !x.is_finite() {
        s.push_str("null");
        return;
    }
    let scaled = (x * SCALE).round();
    if scaled.abs() >= 9e15 {
        // Beyond i64's exact range: the shortest round-trip form.
        let _ = write!(s, "{x}");
        return;
    }
    let v = scaled as i64;
    if v < 0 {
        s.push('-');
    }
    let a = v.unsigned_abs();
    let _ = write!(s, "{}", a / 1_000_000);
    let mut frac = a % 1_000_000;
    if frac != 0 {
        let mut digits = [b'0'; SAMPLE_DECIMALS];
        for d in digits.iter_mut().rev() {
            *d = b'0' + (frac % 10) as u8;
            frac /= 10;
        }
        let len = digits.iter().rposition(|d| *d != b'0').map_or(0, |i| i + 1);
        s.push('.');
        for d in &digits[..len] {
            s.push(*d as char);
        }
    }
}

fn time_into(s: &mut String, time_s: f64) {
    let ns = nanos(time_s);
    let _ = write!(
        s,
        r#"{{"sec":{},"nsec":{}}}"#,
        ns / 1_000_000_000,
        ns % 1_000_000_000
    );
}

fn vec3_into(s: &mut String, v: &Vec3) {
    s.push_str(r#"{"x":"#);
    num(s, v.x);
    s.push_str(r#","y":"#);
    num(s, v.y);
    s.push_str(r#","z":"#);
    num(s, v.z);
    s.push('}');
}

fn quat_into(s: &mut String, q: &Quat) {
    let q = q.quaternion();
    s.push_str(r#"{"x":"#);
    num(s, q.i);
    s.push_str(r#","y":"#);
    num(s, q.j);
    s.push_str(r#","z":"#);
    num(s, q.k);
    s.push_str(r#","w":"#);
    num(s, q.w);
    s.push('}');
}

fn pose_into(s: &mut String, p: &Pose) {
    s.push_str(r#"{"position":"#);
    vec3_into(s, &p.position_m);
    s.push_str(r#","orientation":"#);
    quat_into(s, &p.orientation);
    s.push('}');
}

fn wrench_into(s: &mut String, w: &Wrench) {
    s.push_str(r#"{"force_n":"#);
    vec3_into(s, &w.force_n);
    s.push_str(r#","torque_nm":"#);
    vec3_into(s, &w.torque_nm);
    s.push('}');
}

fn pose_in_frame_into(s: &mut String, time_s: f64, p: &Pose) {
    s.clear();
    s.push_str(r#"{"timestamp":"#);
    time_into(s, time_s);
    s.push_str(r#","frame_id":"world","pose":"#);
    pose_into(s, p);
    s.push('}');
}

fn transform_into(s: &mut String, time_s: f64, child: &str, p: &Pose) {
    s.clear();
    s.push_str(r#"{"timestamp":"#);
    time_into(s, time_s);
    let _ = write!(
        s,
        r#","parent_frame_id":"world","child_frame_id":"{child}","translation":"#
    );
    vec3_into(s, &p.position_m);
    s.push_str(r#","rotation":"#);
    quat_into(s, &p.orientation);
    s.push('}');
}

/// One force as an arrow primitive at `at`, `m_per_n` long per newton.
fn arrow_into(s: &mut String, at: &Vec3, f: &Vec3, m_per_n: f64, colour: [f64; 4]) {
    let n = f.norm();
    let q = if n > 1e-12 {
        Quat::rotation_between(&Vec3::x(), f)
            .unwrap_or_else(|| Quat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::PI))
    } else {
        Quat::identity()
    };
    let len = n * m_per_n;
    s.push_str(r#"{"pose":"#);
    pose_into(
        s,
        &Pose {
            position_m: *at,
            orientation: q,
        },
    );
    s.push_str(r#","shaft_length":"#);
    num(s, len * 0.75);
    s.push_str(r#","shaft_diameter":0.001,"head_length":"#);
    num(s, len * 0.25);
    let _ = write!(
        s,
        r#","head_diameter":0.003,"color":{{"r":{},"g":{},"b":{},"a":{}}}}}"#,
        colour[0], colour[1], colour[2], colour[3]
    );
}

fn time_json(time_s: f64) -> Value {
    let ns = nanos(time_s);
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn vec3_json(v: &Vec3) -> Value {
    json!({"x": finite(v.x), "y": finite(v.y), "z": finite(v.z)})
}

fn finite(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

fn pose_json(p: &Pose) -> Value {
    let q = p.orientation.quaternion();
    json!({
        "position": vec3_json(&p.position_m),
        "orientation": {"x": q.i, "y": q.j, "z": q.k, "w": q.w},
    })
}

fn colour_json(c: [f64; 4]) -> Value {
    json!({"r": c[0], "g": c[1], "b": c[2], "a": c[3]})
}

/// RGBA of a node kind, as the names of [`NodeKind::colour`] (Simonič 2024, Fig. 1).
fn kind_rgba(kind: NodeKind) -> [f64; 4] {
    match kind {
        NodeKind::Start => [1.0, 0.9, 0.0, 1.0],
        NodeKind::Decision => [1.0, 0.55, 0.0, 1.0],
        NodeKind::Degree1 => [0.55, 0.8, 1.0, 1.0],
        NodeKind::Degree0 => [1.0, 1.0, 1.0, 1.0],
        NodeKind::Target => [0.15, 0.75, 0.25, 1.0],
    }
}

/// The primitives of one scene entity.
#[derive(Default)]
struct Entity {
    arrows: Vec<Value>,
    cubes: Vec<Value>,
    spheres: Vec<Value>,
    lines: Vec<Value>,
    texts: Vec<Value>,
    metadata: Vec<(&'static str, String)>,
}

fn entity(time_s: f64, id: &str, e: Entity) -> Value {
    json!({
        "timestamp": time_json(time_s),
        "frame_id": "world",
        "id": id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": false,
        "metadata": e.metadata.iter().map(|(k, v)| json!({"key": k, "value": v})).collect::<Vec<_>>(),
        "arrows": e.arrows,
        "cubes": e.cubes,
        "spheres": e.spheres,
        "cylinders": [],
        "lines": e.lines,
        "triangles": [],
        "texts": e.texts,
        "models": [],
    })
}

fn scene_update(_time_s: f64, entities: Vec<Value>) -> Value {
    json!({"deletions": [], "entities": entities})
}

fn sphere(at: &Vec3, diameter_m: f64, colour: [f64; 4]) -> Value {
    json!({
        "pose": pose_json(&Pose::from_position(*at)),
        "size": {"x": diameter_m, "y": diameter_m, "z": diameter_m},
        "color": colour_json(colour),
    })
}

fn text(at: &Vec3, s: &str) -> Value {
    json!({
        "pose": pose_json(&Pose::from_position(*at + Vec3::new(0.0, 0.0, 0.01))),
        "billboard": true,
        "font_size": 14.0,
        "scale_invariant": true,
        "color": colour_json([1.0, 1.0, 1.0, 1.0]),
        "text": s,
    })
}

fn line(kind: u8, points: &[Vec3], thickness_px: f64, colour: [f64; 4]) -> Value {
    json!({
        "type": kind,
        "pose": pose_json(&Pose::IDENTITY),
        "thickness": thickness_px,
        "scale_invariant": true,
        "points": points.iter().map(vec3_json).collect::<Vec<_>>(),
        "color": colour_json(colour),
        "colors": [],
        "indices": [],
    })
}

/// A slot point (slot coordinates) in the world: its translation coordinates along their
/// axes, everything else at the start pose (rotation coordinates are not drawn).
fn slot_point(world: &WorldDef, coords: &[crate::spec::Coord], p: &[f64]) -> Vec3 {
    let mut v = Vec3::from(world.start.position_m);
    for (c, x) in coords.iter().zip(p) {
        if !c.is_rotation() {
            v[c.index()] = *x;
        }
    }
    v
}

/// The world's geometry as one scene update.
fn world_scene(world: &WorldDef) -> Value {
    let mut e = Entity::default();
    let start = Vec3::from(world.start.position_m);
    e.spheres
        .push(sphere(&start, 0.006, kind_rgba(NodeKind::Start)));
    e.texts.push(text(&start, "start"));
    e.metadata.push(("world", world.name.clone()));
    match &world.mechanism {
        MechanismDef::Slot(slot) => {
            let c = slot.clearance_m;
            let mut centre = Vec::new();
            for &(a, b) in &slot.tubes {
                let (Some(pa), Some(pb)) = (slot.points.get(a), slot.points.get(b)) else {
                    continue;
                };
                let (pa, pb) = (
                    slot_point(world, &slot.coords, pa),
                    slot_point(world, &slot.coords, pb),
                );
                centre.push(pa);
                centre.push(pb);
                let d = pb - pa;
                let len = d.norm();
                let q = if len > 1e-12 {
                    Quat::rotation_between(&Vec3::x(), &d).unwrap_or_else(|| {
                        Quat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::PI)
                    })
                } else {
                    Quat::identity()
                };
                // The free region of the tube: as long as the segment plus its square ends,
                // as wide and as high as the free play.
                e.cubes.push(json!({
                    "pose": pose_json(&Pose { position_m: (pa + pb) * 0.5, orientation: q }),
                    "size": {"x": len + 2.0 * c, "y": 2.0 * c, "z": 2.0 * c},
                    "color": colour_json([0.96, 0.94, 0.9, 0.35]),
                }));
            }
            e.lines.push(line(2, &centre, 1.0, [0.5, 0.5, 0.5, 1.0]));
            if let ConditionDef::Near { point, radius_m } = &world.goal {
                let g = slot_point(world, &slot.coords, point);
                e.spheres.push(sphere(
                    &g,
                    2.0 * radius_m.max(0.003),
                    [0.15, 0.75, 0.25, 0.4],
                ));
                e.texts.push(text(&g, "goal"));
            }
        }
        MechanismDef::Chain(_) => {
            // A joint chain's links are not drawn; the TCP path shows where it moves.
            e.metadata.push(("mechanism", "joint chain".into()));
        }
    }
    scene_update(0.0, vec![entity(0.0, "world", e)])
}

/// Most points drawn per edge on `/graph`.
const GRAPH_EDGE_POINTS: usize = 40;

fn graph_scene(time_s: f64, g: &TaskGraph) -> Value {
    let mut e = Entity::default();
    for (id, n) in g.nodes() {
        let p = n.pose().position_m;
        e.spheres.push(sphere(&p, 0.008, kind_rgba(n.kind())));
        e.texts.push(text(&p, &format!("{id} {:?}", n.kind())));
    }
    for (_, from, to, edge) in g.edges() {
        let points: Vec<Vec3> = match &edge.path {
            // At most `GRAPH_EDGE_POINTS` per edge: the graph is re-sent as it grows, and
            // full-rate paths would make that quadratic in the robot time.
            Some(path) => {
                let n = path.poses.len();
                let every = n.div_ceil(GRAPH_EDGE_POINTS).max(1);
                let mut pts: Vec<Vec3> = path
                    .poses
                    .iter()
                    .step_by(every)
                    .map(|p| p.position_m)
                    .collect();
                if let Some(last) = path.poses.last() {
                    if n > 1 && (n - 1) % every != 0 {
                        pts.push(last.position_m);
                    }
                }
                pts
            }
            None => [from, to]
                .iter()
                .filter_map(|n| g.node(*n).map(|n| n.pose().position_m))
                .collect(),
        };
        e.lines.push(line(0, &points, 3.0, [0.3, 0.6, 1.0, 0.9]));
    }
    e.metadata.push(("nodes", g.node_count().to_string()));
    e.metadata.push(("edges", g.edge_count().to_string()));
    scene_update(time_s, vec![entity(time_s, "graph", e)])
}

impl Recorder for McapRecorder {
    fn wants_samples(&self) -> bool {
        true
    }

    fn world(&mut self, world: &WorldDef) {
        if let (Some(w), None) = (self.writer.as_mut(), &self.error) {
            let metadata = ::mcap::records::Metadata {
                name: "contex".into(),
                metadata: BTreeMap::from([
                    ("world".to_string(), world.name.clone()),
                    ("version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
                ]),
            };
            if let Err(e) = w.write_metadata(&metadata) {
                self.error = Some(e.to_string());
            }
        }
        let value = world_scene(world);
        let t = self.last_time_s;
        self.emit_value(self.channels.world, t, &value);
    }

    fn sample(&mut self, stamp: Stamp, s: &PathSample) {
        let t = stamp.time_s;
        let mut buf = std::mem::take(&mut self.buf);
        pose_in_frame_into(&mut buf, t, &s.pose);
        self.buf = buf;
        self.emit(self.channels.tcp, t);

        let mut buf = std::mem::take(&mut self.buf);
        pose_in_frame_into(&mut buf, t, &s.setpoint);
        self.buf = buf;
        self.emit(self.channels.setpoint, t);

        let mut buf = std::mem::take(&mut self.buf);
        transform_into(&mut buf, t, "tcp", &s.pose);
        self.buf = buf;
        self.emit(self.channels.tf, t);

        // The FS frame [t n b] as a rotation, placed at the TCP.
        let f = &s.frame;
        let m = crate::math::Mat3::from_columns(&[f.t, f.n, f.b]);
        // The frame is orthonormal by construction (Gram–Schmidt); only a degenerate one
        // needs the (iterative, much slower) nearest rotation.
        let orthonormal = (m.transpose() * m - crate::math::Mat3::identity()).norm() < 1e-9
            && m.determinant() > 0.0;
        let rot = if orthonormal {
            nalgebra::Rotation3::from_matrix_unchecked(m)
        } else {
            nalgebra::Rotation3::from_matrix(&m)
        };
        let fs = Pose {
            position_m: s.pose.position_m,
            orientation: Quat::from_rotation_matrix(&rot),
        };
        let mut buf = std::mem::take(&mut self.buf);
        transform_into(&mut buf, t, "fs", &fs);
        self.buf = buf;
        self.emit(self.channels.tf, t);

        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        buf.push_str(r#"{"deletions":[],"entities":[{"timestamp":"#);
        time_into(&mut buf, t);
        buf.push_str(r#","frame_id":"world","id":"forces","lifetime":{"sec":0,"nsec":0},"frame_locked":false,"metadata":[],"arrows":["#);
        arrow_into(
            &mut buf,
            &s.pose.position_m,
            &s.wrench.force_n,
            0.002,
            [0.9, 0.2, 0.2, 1.0],
        );
        buf.push(',');
        arrow_into(
            &mut buf,
            &s.pose.position_m,
            &s.probe.force_n,
            0.002,
            [0.2, 0.85, 0.9, 1.0],
        );
        buf.push_str(r#"],"cubes":[],"spheres":[],"cylinders":[],"lines":[],"triangles":[],"texts":[],"models":[]}]}"#);
        self.buf = buf;
        self.emit(self.channels.forces, t);

        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        buf.push_str(r#"{"timestamp":"#);
        time_into(&mut buf, t);
        buf.push_str(r#","measured":"#);
        wrench_into(&mut buf, &s.wrench);
        buf.push_str(r#","commanded":"#);
        wrench_into(&mut buf, &s.command);
        buf.push_str(r#","probing":"#);
        wrench_into(&mut buf, &s.probe);
        let _ = write!(buf, r#","following":{}}}"#, s.phase == Phase::Following);
        self.buf = buf;
        self.emit(self.channels.wrench, t);

        let p = s.pose.position_m;
        self.pass_points.push([p.x, p.y, p.z]);
    }

    fn event(&mut self, stamp: Stamp, event: &Event<'_>) {
        match event {
            Event::PassEnded { note, .. } => {
                self.flush_pass(stamp.time_s, note.starts_with("route replay"));
                self.passes += 1;
            }
            // The robot jumps back to the start: end the path drawn so far.
            Event::PlantReset => {
                self.flush_pass(stamp.time_s, false);
                self.passes += 1;
            }
            _ => {}
        }
        let value = json!({
            "timestamp": time_json(stamp.time_s),
            // foxglove.Log levels: 2 INFO, 3 WARNING.
            "level": if event.is_warning() { 3 } else { 2 },
            "message": event.text(),
            "name": "contex",
            "file": "",
            "line": 0,
        });
        self.emit_value(self.channels.events, stamp.time_s, &value);
    }

    fn graph(&mut self, stamp: Stamp, graph: &TaskGraph) {
        let value = graph_scene(stamp.time_s, graph);
        self.emit_value(self.channels.graph, stamp.time_s, &value);
    }

    fn scalar(&mut self, stamp: Stamp, name: &'static str, value: f64) {
        let channel = match self.scalars.get(name) {
            Some(c) => *c,
            None => {
                let Some(w) = self.writer.as_mut() else {
                    return;
                };
                match w.add_channel(
                    self.scalar_schema,
                    &format!("/scalar/{name}"),
                    "json",
                    &BTreeMap::new(),
                ) {
                    Ok(c) => {
                        self.scalars.insert(name, c);
                        c
                    }
                    Err(e) => {
                        self.error.get_or_insert(e.to_string());
                        return;
                    }
                }
            }
        };
        let v = json!({"timestamp": time_json(stamp.time_s), "name": name, "value": finite(value)});
        self.emit_value(channel, stamp.time_s, &v);
    }

    fn finish(&mut self) -> Result<(), RecordError> {
        let t = self.last_time_s;
        self.flush_pass(t, false);
        let Some(mut w) = self.writer.take() else {
            return Ok(());
        };
        let result = (|| {
            if let Some(e) = self.error.take() {
                return Err(e);
            }
            w.finish().map_err(|e| e.to_string())?;
            let file = w
                .into_inner()
                .into_inner()
                .map_err(|e| e.error().to_string())?;
            file.sync_all().ok();
            drop(file);
            std::fs::rename(&self.tmp, &self.path)
                .map_err(|e| format!("cannot move the recording into place: {e}"))
        })();
        if result.is_err() {
            std::fs::remove_file(&self.tmp).ok();
        }
        result.map_err(|m| write_error(&self.path, m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_schema_is_json_with_its_name_as_title() {
        for (name, text) in SCHEMAS {
            let v: Value = serde_json::from_str(text).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(v["title"], name);
        }
    }

    #[test]
    fn times_split_into_seconds_and_nanoseconds() {
        let mut s = String::new();
        time_into(&mut s, 12.000_000_5);
        assert_eq!(s, r#"{"sec":12,"nsec":500}"#);
        assert_eq!(nanos(-1.0), 0);
        assert_eq!(nanos(f64::NAN), 0);
        assert_eq!(nanos(1.5), 1_500_000_000);
    }

    #[test]
    fn hand_built_messages_are_valid_json() {
        let s = PathSample::default();
        let mut buf = String::new();
        pose_in_frame_into(&mut buf, 1.25, &s.pose);
        let v: Value = serde_json::from_str(&buf).unwrap();
        assert_eq!(v["pose"]["orientation"]["w"], 1.0);
        assert_eq!(v["timestamp"]["nsec"], 250_000_000);
        transform_into(&mut buf, 0.0, "tcp", &s.pose);
        let v: Value = serde_json::from_str(&buf).unwrap();
        assert_eq!(v["child_frame_id"], "tcp");
        buf.clear();
        num(&mut buf, f64::NAN);
        assert_eq!(buf, "null");
        for (x, text) in [
            (0.05, "0.05"),
            (-1e-9, "0"),
            (2.0, "2"),
            (-0.1234567, "-0.123457"),
            (1e7, "10000000"),
            (-3.000001, "-3.000001"),
            (0.0000005, "0.000001"),
            (-0.0000004, "0"),
            (1e16, "10000000000000000"),
        ] {
            buf.clear();
            num(&mut buf, x);
            assert_eq!(buf, text);
        }
    }
}
