//! Recording: one [`Recorder`] trait that the simulator, the controller, discovery, learning
//! and skills feed, and the sinks that write it out.
//!
//! A recorder is a sink the caller passes down by `&mut`. `()` is the no-op recorder: every
//! method has an empty default body, so code generic over `R: Recorder` compiles the calls
//! away when `R = ()` (the step benchmark measures that). Recording never changes results:
//! a recorder only receives data, it cannot steer.
//!
//! Time: every call carries a [`Stamp`]. `time_s` is *robot time since the recording began*
//! (monotonic across passes and episodes, even when the plant is reset), `step` a
//! monotonic sample counter, and `episode` the learning episode (or skill trial) when there
//! is one. Sinks map these to their own timelines (Rerun: `sim_time`, `step`, `episode`;
//! MCAP: log time from `time_s`).
//!
//! Per-sample calls must not allocate in the caller; a sink may buffer (and decimate, see
//! [`Decimate`]).

mod feed;
mod import;
mod mcap;

pub use self::feed::{Clock, Feed, Recording};
pub use self::import::{
    check_record_lengths, read_pose_stream, ImportError, PoseStream, PoseStreamEncoding,
    MAX_DEMO_DURATION_S, MAX_GAP_FLOOR_S, MAX_GAP_PER_MEDIAN_INTERVAL,
};
pub use self::mcap::{McapRecorder, SCALAR_SCHEMA, SCHEMAS, WRENCHES_SCHEMA};

use crate::control::{PathSample, StopReason};
use crate::graph::{NodeId, TaskGraph};
use crate::math::Pose;
use crate::spec::{Direction, NodeKind, Probe};
use crate::world::schema::WorldDef;

mod rerun;
mod tap;
pub use self::rerun::{RerunOptions, RerunRecorder};
pub use self::tap::{Tap, TappedPlant};

/// When a record happened.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stamp {
    /// Robot time since the recording began, in s (non-decreasing).
    pub time_s: f64,
    /// Sample counter since the recording began (non-decreasing).
    pub step: u64,
    /// Learning episode or skill trial, if any.
    pub episode: Option<u64>,
}

/// Something that happened, for the event log.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Event<'a> {
    /// A CSF pass started.
    PassStarted {
        /// Pass number, from 0.
        pass: usize,
        /// Start direction.
        direction: Direction,
        /// Probing wrench.
        probe: Probe,
    },
    /// A CSF pass ended.
    PassEnded {
        /// Pass number, from 0.
        pass: usize,
        /// Why motion stopped.
        reason: StopReason,
        /// Why discovery cut the pass, if it did (arrived, rejoin, …), for humans.
        note: &'a str,
    },
    /// Discovery created a node.
    NodeCreated {
        /// The node.
        node: NodeId,
        /// Its kind at creation.
        kind: NodeKind,
        /// Its pose.
        pose: Pose,
    },
    /// Discovery fitted an edge.
    EdgeFitted {
        /// Source node.
        from: NodeId,
        /// Target node.
        to: NodeId,
        /// Path length in m.
        length_m: f64,
    },
    /// A learning episode (or skill trial) finished.
    EpisodeFinished {
        /// Run number, from 0.
        run: usize,
        /// Episode number, from 0.
        episode: usize,
        /// Steps (edges) taken.
        steps: usize,
        /// Whether the goal was reached.
        success: bool,
        /// Return of the episode.
        reward: f64,
    },
    /// A policy update of a skill learner.
    PolicyUpdate {
        /// Update number, from 0.
        update: usize,
        /// Mean return or cost of the roll-outs the update used.
        value: f64,
    },
    /// The plant was reset: the robot is back at the start of a new episode or trial (the
    /// path drawn so far ends here and does not join the next one).
    PlantReset,
    /// Free text.
    Message(&'a str),
}

impl Event<'_> {
    /// The event as one line of text, as the sinks' event logs show it.
    pub fn text(&self) -> String {
        match self {
            Event::PassStarted {
                pass,
                direction,
                probe,
            } => format!("pass {pass} started: direction {direction}, probe {probe}"),
            Event::PassEnded { pass, reason, note } => {
                let why = match reason {
                    StopReason::NotPossible => "motion not possible",
                    StopReason::Stalled => "motion cannot continue",
                    StopReason::Goal => "goal reached",
                    StopReason::TimeLimit => "time limit",
                    StopReason::Observer => "stopped by the observer",
                };
                if note.is_empty() {
                    format!("pass {pass} ended: {why}")
                } else {
                    format!("pass {pass} ended: {why} ({note})")
                }
            }
            Event::NodeCreated { node, kind, pose } => {
                let p = pose.position_m;
                format!(
                    "node {node} created ({kind:?}) at ({:.4}, {:.4}, {:.4}) m",
                    p.x, p.y, p.z
                )
            }
            Event::EdgeFitted { from, to, length_m } => {
                format!("edge {from} -> {to} fitted ({length_m:.4} m)")
            }
            Event::EpisodeFinished {
                run,
                episode,
                steps,
                success,
                reward,
            } => format!(
                "run {run} episode {episode} finished: {steps} steps, {}, return {reward:.4}",
                if *success {
                    "goal reached"
                } else {
                    "goal not reached"
                }
            ),
            Event::PolicyUpdate { update, value } => format!("policy update {update}: {value:.4}"),
            Event::PlantReset => "plant reset: back at the start".to_string(),
            Event::Message(m) => (*m).to_string(),
        }
    }

    /// Whether a log should show the event as a warning (an episode that missed its goal,
    /// a pass cut by the time limit).
    pub fn is_warning(&self) -> bool {
        matches!(
            self,
            Event::EpisodeFinished { success: false, .. }
                | Event::PassEnded {
                    reason: StopReason::TimeLimit,
                    ..
                }
        )
    }
}

/// A sink for everything contex can record. Every method has an empty default.
pub trait Recorder {
    /// Whether per-sample data is wanted; callers may skip building it when `false`.
    fn wants_samples(&self) -> bool {
        false
    }
    /// Whether the growing task graph is wanted; callers may skip building snapshots of it
    /// when `false`. Defaults to [`Recorder::wants_samples`], so a sink that takes samples
    /// takes graphs too, and `()` takes neither.
    fn wants_graph(&self) -> bool {
        self.wants_samples()
    }
    /// The world's geometry, once, before anything else.
    fn world(&mut self, _world: &WorldDef) {}
    /// One controller sample (TCP pose, FS frames, commanded, probing and measured wrench,
    /// set-point).
    fn sample(&mut self, _stamp: Stamp, _sample: &PathSample) {}
    /// An event.
    fn event(&mut self, _stamp: Stamp, _event: &Event<'_>) {}
    /// The task graph as it stands now (discovery calls this when it grows).
    fn graph(&mut self, _stamp: Stamp, _graph: &TaskGraph) {}
    /// A named scalar time series (`speed_m_s`, `force_n`, `return`, `cost_edges`, …).
    fn scalar(&mut self, _stamp: Stamp, _name: &'static str, _value: f64) {}
    /// Flush and close. Errors name the file.
    fn finish(&mut self) -> Result<(), RecordError> {
        Ok(())
    }
}

impl Recorder for () {}

impl<R: Recorder + ?Sized> Recorder for &mut R {
    fn wants_samples(&self) -> bool {
        (**self).wants_samples()
    }
    fn wants_graph(&self) -> bool {
        (**self).wants_graph()
    }
    fn world(&mut self, world: &WorldDef) {
        (**self).world(world)
    }
    fn sample(&mut self, stamp: Stamp, sample: &PathSample) {
        (**self).sample(stamp, sample)
    }
    fn event(&mut self, stamp: Stamp, event: &Event<'_>) {
        (**self).event(stamp, event)
    }
    fn graph(&mut self, stamp: Stamp, graph: &TaskGraph) {
        (**self).graph(stamp, graph)
    }
    fn scalar(&mut self, stamp: Stamp, name: &'static str, value: f64) {
        (**self).scalar(stamp, name, value)
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        (**self).finish()
    }
}

/// Pass every `n`-th sample on to the inner recorder; everything else unchanged.
#[derive(Debug)]
pub struct Decimate<R> {
    inner: R,
    every: u64,
    seen: u64,
}

impl<R: Recorder> Decimate<R> {
    /// Keep one sample in `every` (0 and 1 keep all).
    pub fn new(inner: R, every: u64) -> Self {
        Self {
            inner,
            every: every.max(1),
            seen: 0,
        }
    }
    /// The inner recorder.
    pub fn into_inner(self) -> R {
        self.inner
    }
}

impl<R: Recorder> Recorder for Decimate<R> {
    fn wants_samples(&self) -> bool {
        self.inner.wants_samples()
    }
    fn wants_graph(&self) -> bool {
        self.inner.wants_graph()
    }
    fn world(&mut self, world: &WorldDef) {
        self.inner.world(world)
    }
    fn sample(&mut self, stamp: Stamp, sample: &PathSample) {
        if self.seen % self.every == 0 {
            self.inner.sample(stamp, sample);
        }
        self.seen += 1;
    }
    fn event(&mut self, stamp: Stamp, event: &Event<'_>) {
        self.inner.event(stamp, event)
    }
    fn graph(&mut self, stamp: Stamp, graph: &TaskGraph) {
        self.inner.graph(stamp, graph)
    }
    fn scalar(&mut self, stamp: Stamp, name: &'static str, value: f64) {
        self.inner.scalar(stamp, name, value)
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        self.inner.finish()
    }
}

/// Fan out to several recorders (e.g. `--rrd` and `--mcap` together).
impl<A: Recorder, B: Recorder> Recorder for (A, B) {
    fn wants_samples(&self) -> bool {
        self.0.wants_samples() || self.1.wants_samples()
    }
    fn wants_graph(&self) -> bool {
        self.0.wants_graph() || self.1.wants_graph()
    }
    fn world(&mut self, world: &WorldDef) {
        self.0.world(world);
        self.1.world(world);
    }
    fn sample(&mut self, stamp: Stamp, sample: &PathSample) {
        self.0.sample(stamp, sample);
        self.1.sample(stamp, sample);
    }
    fn event(&mut self, stamp: Stamp, event: &Event<'_>) {
        self.0.event(stamp, event);
        self.1.event(stamp, event);
    }
    fn graph(&mut self, stamp: Stamp, graph: &TaskGraph) {
        self.0.graph(stamp, graph);
        self.1.graph(stamp, graph);
    }
    fn scalar(&mut self, stamp: Stamp, name: &'static str, value: f64) {
        self.0.scalar(stamp, name, value);
        self.1.scalar(stamp, name, value);
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        let a = self.0.finish();
        let b = self.1.finish();
        a.and(b)
    }
}

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// Writing the file failed.
    #[error("{path}: {message}")]
    Write {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The sink was built without the support it needs (e.g. the `rerun` feature).
    #[error("{0}")]
    Unsupported(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default)]
    struct Count(u64);
    impl Recorder for Count {
        fn wants_samples(&self) -> bool {
            true
        }
        fn sample(&mut self, _stamp: Stamp, _sample: &PathSample) {
            self.0 += 1;
        }
    }

    #[test]
    fn decimate_keeps_one_in_n() {
        let mut d = Decimate::new(Count::default(), 3);
        let s = crate::control::PathSample::default();
        for _ in 0..10 {
            d.sample(Stamp::default(), &s);
        }
        // Samples 0, 3, 6, 9.
        assert_eq!(d.into_inner().0, 4);
    }
}
