//! Demonstrations from MCAP: a pose stream read from one topic of an MCAP file.
//!
//! Two encodings are understood:
//! - Foxglove `foxglove.PoseInFrame` in JSON (message encoding `json`), as contex and the
//!   Foxglove SDKs write it;
//! - ROS 2 `geometry_msgs/msg/PoseStamped` in CDR (message encoding `cdr`, schema encoding
//!   `ros2msg`), as `ros2 bag record` writes it with the MCAP storage plug-in. The CDR reader
//!   is the few lines that type needs: the 4-byte encapsulation header (representation id
//!   `CDR_BE`/`CDR_LE`, or `CDR2_BE`/`CDR2_LE` of XCDR2), the byte order it names, and
//!   alignment of every primitive to its size counted from the end of the header (capped at
//!   4 bytes in XCDR2).
//!
//! Sample times come from the messages' own stamps (`timestamp`, `header.stamp`); if all of
//! them are zero, from the MCAP log times. Times are made relative to the first sample;
//! messages are ordered by time, and a message with the same time as the one before it is
//! dropped (counted in [`PoseStream::dropped`]). A stream whose stamps jump (a gap more than
//! [`MAX_GAP_PER_MEDIAN_INTERVAL`] median intervals and [`MAX_GAP_FLOOR_S`] long) or that
//! spans more than [`MAX_DEMO_DURATION_S`] is refused. Compressed chunks are refused with a
//! clear error, since contex is built without the compression codecs.

use crate::dmp::PoseTrajectory;
use crate::math::{Pose, Quat, Vec3};

/// Which encoding a pose stream had.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum PoseStreamEncoding {
    /// `foxglove.PoseInFrame` as JSON.
    FoxglovePoseInFrameJson,
    /// ROS 2 `geometry_msgs/msg/PoseStamped` as CDR.
    Ros2PoseStampedCdr,
}

/// A pose stream read from MCAP.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseStream {
    /// The topic.
    pub topic: String,
    /// The schema name of its channel.
    pub schema: String,
    /// The encoding.
    pub encoding: PoseStreamEncoding,
    /// The frame the poses are in (the first message's `frame_id`).
    pub frame_id: String,
    /// The poses with times in s from the first one.
    pub trajectory: PoseTrajectory,
    /// Messages dropped because their time equalled the previous one's.
    pub dropped: usize,
}

/// Why a pose stream could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    /// The bytes are not an MCAP file, or it is damaged (truncated, bad CRC, …).
    #[error("not a readable MCAP file: {0}")]
    Mcap(String),
    /// No channel has the topic.
    #[error("no topic `{topic}` in the file (topics: {})", if available.is_empty() { "none".to_string() } else { available.join(", ") })]
    NoTopic {
        /// The topic asked for.
        topic: String,
        /// The topics there are.
        available: Vec<String>,
    },
    /// The topic's schema or encoding is not a pose stream contex reads.
    #[error("topic `{topic}` has schema `{schema}` ({schema_encoding}) in message encoding `{message_encoding}`; expected foxglove.PoseInFrame in json, or geometry_msgs/msg/PoseStamped (ros2msg) in cdr")]
    Schema {
        /// The topic.
        topic: String,
        /// Its schema name (empty if none).
        schema: String,
        /// Its schema encoding.
        schema_encoding: String,
        /// Its message encoding.
        message_encoding: String,
    },
    /// One message could not be decoded.
    #[error("topic `{topic}`, message {index} (from 0): {message}")]
    Message {
        /// The topic.
        topic: String,
        /// Index of the message on the topic.
        index: usize,
        /// What is wrong.
        message: String,
    },
    /// The time stamps jump: one gap far longer than the others, or an absurd span.
    #[error("topic `{topic}`: {message}")]
    TimeJump {
        /// The topic.
        topic: String,
        /// Where and by how much.
        message: String,
    },
    /// Too few distinct samples for a demonstration.
    #[error("topic `{topic}` has {count} pose sample(s) at distinct times; a demonstration needs at least 3")]
    TooFew {
        /// The topic.
        topic: String,
        /// Samples found.
        count: usize,
    },
}

/// The first bytes of every MCAP file.
const MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// Opcode of an MCAP chunk record.
const OP_CHUNK: u8 = 0x06;
/// Opcode of the MCAP footer record, after which only the closing magic follows.
const OP_FOOTER: u8 = 0x02;

/// Largest gap between two consecutive samples of a demonstration, as a multiple of the
/// median sample interval, before the stream counts as having a jump in its time stamps
/// (and only if that gap is also longer than [`MAX_GAP_FLOOR_S`]).
pub const MAX_GAP_PER_MEDIAN_INTERVAL: f64 = 1000.0;

/// Gaps up to this long, in s, are never a jump (a demonstration paused for a moment).
pub const MAX_GAP_FLOOR_S: f64 = 10.0;

/// Longest demonstration, in s, that a pose stream may span: a DMP is replayed over its
/// whole duration.
pub const MAX_DEMO_DURATION_S: f64 = 3_600.0;

/// Read the poses on `topic` of the MCAP file `bytes`.
///
/// No input makes this panic. The `mcap` crate (0.26) panics on some damaged files — a
/// record whose length field is near 2⁶⁴ overflows an index in its linear reader — so the
/// record lengths are checked first ([`check_record_lengths`]), and the crate's reading is
/// also run under [`std::panic::catch_unwind`], which turns any other panic of the crate into
/// an [`ImportError::Mcap`]. A release of the crate that checks its lengths itself would make
/// both guards unnecessary; `tests/demo_import.rs` keeps a minimal file that panicked it.
pub fn read_pose_stream(bytes: &[u8], topic: &str) -> Result<PoseStream, ImportError> {
    if !bytes.starts_with(MAGIC) {
        return Err(ImportError::Mcap(
            "it does not start with the MCAP magic bytes".into(),
        ));
    }
    check_record_lengths(bytes).map_err(ImportError::Mcap)?;
    // The closure only reads `bytes` and builds owned values, so nothing it touches is left
    // half-changed by an unwind.
    std::panic::catch_unwind(|| read_checked(bytes, topic)).unwrap_or_else(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        Err(ImportError::Mcap(format!(
            "the mcap reader failed on this file ({what}); the file is damaged"
        )))
    })
}

/// Walk the records of an MCAP file and check that every record's length, and inside an
/// uncompressed chunk every inner record's length, fits in the bytes that remain.
pub fn check_record_lengths(bytes: &[u8]) -> Result<(), String> {
    let u64_at = |at: usize| -> Option<u64> {
        bytes
            .get(at..at.checked_add(8)?)
            .map(|b| u64::from_le_bytes(b.try_into().unwrap_or_default()))
    };
    let u32_at = |at: usize| -> Option<u32> {
        bytes
            .get(at..at.checked_add(4)?)
            .map(|b| u32::from_le_bytes(b.try_into().unwrap_or_default()))
    };
    let mut pos = MAGIC.len();
    // (start, end) of the record sequences to walk: the file, then each uncompressed chunk.
    let mut regions = vec![(pos, bytes.len(), false)];
    while let Some((start, end, in_chunk)) = regions.pop() {
        pos = start;
        while pos + 9 <= end {
            let opcode = bytes[pos];
            let Some(len) = u64_at(pos + 1) else { break };
            let body = pos + 9;
            let remaining = (end - body) as u64;
            if len > remaining {
                return Err(format!(
                    "{}: the record at byte {pos} (opcode 0x{opcode:02x}{}) claims {len} bytes, but only {remaining} follow",
                    if in_chunk { "the file is damaged" } else { "the file is truncated or damaged" },
                    if in_chunk { ", inside a chunk" } else { "" }
                ));
            }
            let next = body + len as usize;
            if opcode == OP_CHUNK && !in_chunk {
                // start time, end time, uncompressed size (8 each), uncompressed CRC (4),
                // compression (u32 length + bytes), compressed size (8), records.
                let Some(clen) = u32_at(body + 28) else { break };
                let after_name = (body + 32).saturating_add(clen as usize);
                let Some(records_len) = u64_at(after_name) else {
                    return Err(format!(
                        "the chunk at byte {pos} has a compression name of {clen} bytes, longer than the chunk"
                    ));
                };
                let records = after_name + 8;
                if records > next || records_len > (next - records) as u64 {
                    return Err(format!(
                        "the chunk at byte {pos} claims {records_len} bytes of records, more than its {len} bytes hold"
                    ));
                }
                if clen == 0 {
                    regions.push((records, records + records_len as usize, true));
                }
            }
            if opcode == OP_FOOTER && !in_chunk {
                break;
            }
            pos = next;
        }
    }
    Ok(())
}

/// [`read_pose_stream`] on a file whose record lengths were checked.
fn read_checked(bytes: &[u8], topic: &str) -> Result<PoseStream, ImportError> {
    let stream = ::mcap::MessageStream::new(bytes).map_err(|e| ImportError::Mcap(e.to_string()))?;
    let mut topics: Vec<String> = Vec::new();
    let mut encoding: Option<(PoseStreamEncoding, String)> = None;
    // (time from the message, log time, pose)
    let mut samples: Vec<(f64, f64, Pose)> = Vec::new();
    let mut frame_id = String::new();
    for message in stream {
        let message = message.map_err(|e| ImportError::Mcap(mcap_error_text(&e)))?;
        let ch = &message.channel;
        if ch.topic != topic {
            if !topics.contains(&ch.topic) {
                topics.push(ch.topic.clone());
            }
            continue;
        }
        let enc = match &encoding {
            Some((e, _)) => *e,
            None => {
                let e = channel_encoding(ch)?;
                let name = ch.schema.as_ref().map_or(String::new(), |s| s.name.clone());
                encoding = Some((e, name));
                e
            }
        };
        let index = samples.len();
        let bad = |m: String| ImportError::Message {
            topic: topic.to_string(),
            index,
            message: m,
        };
        let (stamp_s, pose, frame) = match enc {
            PoseStreamEncoding::FoxglovePoseInFrameJson => {
                decode_pose_in_frame(&message.data).map_err(bad)?
            }
            PoseStreamEncoding::Ros2PoseStampedCdr => {
                decode_pose_stamped(&message.data).map_err(bad)?
            }
        };
        if index == 0 {
            frame_id = frame;
        }
        samples.push((stamp_s, message.log_time as f64 * 1e-9, pose));
    }
    let Some((encoding, schema)) = encoding else {
        topics.sort();
        return Err(ImportError::NoTopic {
            topic: topic.to_string(),
            available: topics,
        });
    };
    let use_stamps = samples.iter().any(|s| s.0 != 0.0);
    // (time, pose, index of the message on the topic)
    let mut timed: Vec<(f64, Pose, usize)> = samples
        .iter()
        .enumerate()
        .map(|(i, s)| (if use_stamps { s.0 } else { s.1 }, s.2, i))
        .collect();
    timed.sort_by(|a, b| a.0.total_cmp(&b.0));
    check_times(topic, &timed)?;
    let t0 = timed.first().map_or(0.0, |s| s.0);
    let mut trajectory = PoseTrajectory::with_capacity(timed.len());
    let mut dropped = 0;
    for (t, p, _) in timed {
        let t = t - t0;
        if trajectory.times_s.last().is_some_and(|last| t <= *last) {
            dropped += 1;
            continue;
        }
        trajectory.times_s.push(t);
        trajectory.poses.push(p);
    }
    if trajectory.len() < 3 {
        return Err(ImportError::TooFew {
            topic: topic.to_string(),
            count: trajectory.len(),
        });
    }
    Ok(PoseStream {
        topic: topic.to_string(),
        schema,
        encoding,
        frame_id,
        trajectory,
        dropped,
    })
}

/// Refuse a stream (sorted by time) whose time stamps jump: one gap far longer than the
/// stream's typical sample interval (a stamp years off, a clock reset), or a span longer than
/// [`MAX_DEMO_DURATION_S`]. Replaying such a demonstration would take that long.
fn check_times(topic: &str, timed: &[(f64, Pose, usize)]) -> Result<(), ImportError> {
    if timed.len() < 2 {
        return Ok(());
    }
    let mut gaps: Vec<(f64, usize)> = timed
        .windows(2)
        .enumerate()
        .map(|(i, w)| (w[1].0 - w[0].0, i))
        .collect();
    let span = timed[timed.len() - 1].0 - timed[0].0;
    let (largest, at) = gaps
        .iter()
        .copied()
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((0.0, 0));
    gaps.sort_by(|a, b| a.0.total_cmp(&b.0));
    let median = gaps[gaps.len() / 2].0;
    let limit = (median * MAX_GAP_PER_MEDIAN_INTERVAL).max(MAX_GAP_FLOOR_S);
    let jump = |m: String| ImportError::TimeJump {
        topic: topic.to_string(),
        message: m,
    };
    if largest > limit {
        let (a, b) = (timed[at].2, timed[at + 1].2);
        return Err(jump(format!(
            "the time stamps jump by {largest:.6e} s from message {a} to message {b} (from 0, in time order), while samples are typically {median:.6e} s apart (expected no gap longer than {limit} s: is a time stamp wrong?)"
        )));
    }
    if span.is_nan() || span > MAX_DEMO_DURATION_S {
        return Err(jump(format!(
            "the samples span {span:.6e} s (expected a demonstration of at most {MAX_DEMO_DURATION_S} s)"
        )));
    }
    Ok(())
}

/// Spell out the errors a damaged file gives.
fn mcap_error_text(e: &::mcap::McapError) -> String {
    match e {
        ::mcap::McapError::UnexpectedEof => "the file is truncated (it ends in the middle of a record)".into(),
        ::mcap::McapError::UnsupportedCompression(c) => format!(
            "its chunks are compressed with `{c}`, which this build of contex cannot read (re-record without compression, or convert with `mcap convert --compression none`)"
        ),
        e => e.to_string(),
    }
}

fn channel_encoding(ch: &::mcap::Channel<'_>) -> Result<PoseStreamEncoding, ImportError> {
    let (name, schema_encoding) = ch
        .schema
        .as_ref()
        .map_or((String::new(), String::new()), |s| {
            (s.name.clone(), s.encoding.clone())
        });
    match (
        name.as_str(),
        schema_encoding.as_str(),
        ch.message_encoding.as_str(),
    ) {
        ("foxglove.PoseInFrame", "jsonschema" | "", "json") => {
            Ok(PoseStreamEncoding::FoxglovePoseInFrameJson)
        }
        ("geometry_msgs/msg/PoseStamped", "ros2msg" | "ros2idl", "cdr") => {
            Ok(PoseStreamEncoding::Ros2PoseStampedCdr)
        }
        _ => Err(ImportError::Schema {
            topic: ch.topic.clone(),
            schema: name,
            schema_encoding,
            message_encoding: ch.message_encoding.clone(),
        }),
    }
}

/// A unit quaternion from (x, y, z, w) as stored, normalised; an error if it is not finite
/// or not far from zero.
fn unit_quaternion(x: f64, y: f64, z: f64, w: f64) -> Result<Quat, String> {
    let n = (x * x + y * y + z * z + w * w).sqrt();
    if !(n.is_finite() && n > 1e-6) {
        return Err(format!(
            "orientation ({x}, {y}, {z}, {w}) (x, y, z, w) is not a rotation"
        ));
    }
    Ok(Quat::new_normalize(nalgebra::Quaternion::new(w, x, y, z)))
}

fn pose_from(p: [f64; 3], q: [f64; 4]) -> Result<Pose, String> {
    if !p.iter().all(|v| v.is_finite()) {
        return Err(format!("position {p:?} is not finite"));
    }
    Ok(Pose {
        position_m: Vec3::new(p[0], p[1], p[2]),
        orientation: unit_quaternion(q[0], q[1], q[2], q[3])?,
    })
}

/// `foxglove.PoseInFrame` JSON: (stamp in s, pose, frame id).
fn decode_pose_in_frame(data: &[u8]) -> Result<(f64, Pose, String), String> {
    let v: serde_json::Value =
        serde_json::from_slice(data).map_err(|e| format!("not JSON: {e}"))?;
    let num = |path: &[&str]| -> Result<f64, String> {
        let mut x = &v;
        for k in path {
            x = x
                .get(k)
                .ok_or_else(|| format!("field `{}` is missing", path.join(".")))?;
        }
        x.as_f64()
            .ok_or_else(|| format!("field `{}` is not a number", path.join(".")))
    };
    let stamp = match v.get("timestamp") {
        Some(_) => num(&["timestamp", "sec"])? + num(&["timestamp", "nsec"])? * 1e-9,
        None => 0.0,
    };
    let p = [
        num(&["pose", "position", "x"])?,
        num(&["pose", "position", "y"])?,
        num(&["pose", "position", "z"])?,
    ];
    let q = [
        num(&["pose", "orientation", "x"])?,
        num(&["pose", "orientation", "y"])?,
        num(&["pose", "orientation", "z"])?,
        num(&["pose", "orientation", "w"])?,
    ];
    let frame = v
        .get("frame_id")
        .and_then(|f| f.as_str())
        .unwrap_or("")
        .to_string();
    Ok((stamp, pose_from(p, q)?, frame))
}

/// A reader of CDR-encoded data (OMG DDS-XTypes 1.3, Sec. 7.4): primitives in the byte order
/// of the encapsulation header, each aligned to its size (at most `max_align`) from the end
/// of the header.
#[derive(Debug)]
pub struct CdrReader<'a> {
    body: &'a [u8],
    pos: usize,
    little_endian: bool,
    max_align: usize,
}

impl<'a> CdrReader<'a> {
    /// A reader over one serialised message, header included.
    pub fn new(data: &'a [u8]) -> Result<CdrReader<'a>, String> {
        if data.len() < 4 {
            return Err(format!(
                "{} bytes: too short for the 4-byte CDR encapsulation header",
                data.len()
            ));
        }
        // Representation identifier, big-endian (Sec. 7.6.2.1.2).
        let (little_endian, max_align) = match [data[0], data[1]] {
            [0x00, 0x00] => (false, 8), // CDR_BE
            [0x00, 0x01] => (true, 8),  // CDR_LE
            [0x00, 0x06] => (false, 4), // CDR2_BE
            [0x00, 0x07] => (true, 4),  // CDR2_LE
            [a, b] => {
                return Err(format!(
                    "CDR representation 0x{a:02x}{b:02x} is not plain CDR or CDR2 (0x0000, 0x0001, 0x0006, 0x0007)"
                ))
            }
        };
        Ok(CdrReader {
            body: &data[4..],
            pos: 0,
            little_endian,
            max_align,
        })
    }

    fn take<const N: usize>(&mut self, what: &str) -> Result<[u8; N], String> {
        let align = N.min(self.max_align);
        let start = self.pos.div_ceil(align) * align;
        let end = start + N;
        let bytes = self.body.get(start..end).ok_or_else(|| {
            format!(
                "the message ends at byte {} of its body, in the middle of {what}",
                self.body.len()
            )
        })?;
        self.pos = end;
        let mut out = [0u8; N];
        out.copy_from_slice(bytes);
        if self.little_endian != cfg!(target_endian = "little") {
            out.reverse();
        }
        Ok(out)
    }

    /// An `int32`.
    pub fn i32(&mut self, what: &str) -> Result<i32, String> {
        Ok(i32::from_ne_bytes(self.take::<4>(what)?))
    }

    /// A `uint32`.
    pub fn u32(&mut self, what: &str) -> Result<u32, String> {
        Ok(u32::from_ne_bytes(self.take::<4>(what)?))
    }

    /// A `float64`.
    pub fn f64(&mut self, what: &str) -> Result<f64, String> {
        Ok(f64::from_ne_bytes(self.take::<8>(what)?))
    }

    /// A `string`: its length with the terminating NUL as `uint32`, then the bytes.
    pub fn string(&mut self, what: &str) -> Result<String, String> {
        let n = self.u32(what)? as usize;
        let bytes = self
            .body
            .get(self.pos..self.pos.saturating_add(n))
            .ok_or_else(|| {
                format!("{what}: a string of {n} bytes runs past the end of the message")
            })?;
        self.pos += n;
        let text = bytes.strip_suffix(&[0]).unwrap_or(bytes);
        String::from_utf8(text.to_vec()).map_err(|_| format!("{what} is not UTF-8"))
    }
}

/// ROS 2 `geometry_msgs/msg/PoseStamped` in CDR: (stamp in s, pose, frame id).
fn decode_pose_stamped(data: &[u8]) -> Result<(f64, Pose, String), String> {
    let mut r = CdrReader::new(data)?;
    let sec = r.i32("header.stamp.sec")?;
    let nanosec = r.u32("header.stamp.nanosec")?;
    let frame = r.string("header.frame_id")?;
    let p = [
        r.f64("pose.position.x")?,
        r.f64("pose.position.y")?,
        r.f64("pose.position.z")?,
    ];
    let q = [
        r.f64("pose.orientation.x")?,
        r.f64("pose.orientation.y")?,
        r.f64("pose.orientation.z")?,
        r.f64("pose.orientation.w")?,
    ];
    Ok((
        f64::from(sec) + f64::from(nanosec) * 1e-9,
        pose_from(p, q)?,
        frame,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A PoseStamped by hand: header, stamp 3 s + 0.5 s, frame "base" (5 bytes with NUL at
    /// body offset 12, then 7 bytes of padding to align the first float64 at offset 24).
    fn pose_stamped(little: bool) -> Vec<u8> {
        let mut b = vec![0x00, if little { 0x01 } else { 0x00 }, 0, 0];
        let u32b = |x: u32| {
            if little {
                x.to_le_bytes()
            } else {
                x.to_be_bytes()
            }
        };
        let f64b = |x: f64| {
            if little {
                x.to_le_bytes()
            } else {
                x.to_be_bytes()
            }
        };
        b.extend(u32b(3));
        b.extend(u32b(500_000_000));
        b.extend(u32b(5));
        b.extend(b"base\0");
        b.extend([0; 7]);
        for x in [0.1, -0.2, 0.3, 0.0, 0.0, 0.0, 1.0] {
            b.extend(f64b(x));
        }
        b
    }

    #[test]
    fn cdr_pose_stamped_in_both_byte_orders() {
        for little in [true, false] {
            let (t, p, frame) = decode_pose_stamped(&pose_stamped(little)).unwrap();
            assert_eq!(t, 3.5);
            assert_eq!(frame, "base");
            assert_eq!(p.position_m, Vec3::new(0.1, -0.2, 0.3));
            assert!(p.orientation.angle() < 1e-12);
        }
    }

    #[test]
    fn cdr_alignment_counts_from_the_end_of_the_header() {
        // body: u32 at 0, then a float64 aligned to 8 (CDR) or 4 (CDR2).
        let mut cdr = vec![0x00, 0x01, 0, 0];
        cdr.extend(7u32.to_le_bytes());
        cdr.extend([0xAA; 4]);
        cdr.extend(2.5f64.to_le_bytes());
        let mut r = CdrReader::new(&cdr).unwrap();
        assert_eq!(r.u32("a").unwrap(), 7);
        assert_eq!(r.f64("b").unwrap(), 2.5);
        let mut cdr2 = vec![0x00, 0x07, 0, 0];
        cdr2.extend(7u32.to_le_bytes());
        cdr2.extend(2.5f64.to_le_bytes());
        let mut r = CdrReader::new(&cdr2).unwrap();
        assert_eq!(r.u32("a").unwrap(), 7);
        assert_eq!(r.f64("b").unwrap(), 2.5);
    }

    #[test]
    fn cdr_truncated_and_foreign_messages_are_errors() {
        let b = pose_stamped(true);
        let e = decode_pose_stamped(&b[..b.len() - 3]).unwrap_err();
        assert!(e.contains("pose.orientation.w"), "{e}");
        let e = decode_pose_stamped(&[0x00, 0x03, 0, 0, 1, 2, 3, 4]).unwrap_err();
        assert!(e.contains("0x0003"), "{e}");
        let e = decode_pose_stamped(&[0x00]).unwrap_err();
        assert!(e.contains("too short"), "{e}");
    }

    #[test]
    fn json_pose_in_frame_needs_its_fields() {
        let ok = br#"{"timestamp":{"sec":1,"nsec":250000000},"frame_id":"world","pose":{"position":{"x":1,"y":2,"z":3},"orientation":{"x":0,"y":0,"z":0,"w":2}}}"#;
        let (t, p, f) = decode_pose_in_frame(ok).unwrap();
        assert_eq!((t, f.as_str()), (1.25, "world"));
        assert_eq!(p.position_m, Vec3::new(1.0, 2.0, 3.0));
        let e = decode_pose_in_frame(br#"{"pose":{"position":{"x":1,"y":2}}}"#).unwrap_err();
        assert!(e.contains("pose.position.z"), "{e}");
        let e = decode_pose_in_frame(
            br#"{"pose":{"position":{"x":0,"y":0,"z":0},"orientation":{"x":0,"y":0,"z":0,"w":0}}}"#,
        )
        .unwrap_err();
        assert!(e.contains("not a rotation"), "{e}");
    }
}
