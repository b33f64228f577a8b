//! The recording options every long-running command shares (`--mcap`, `--rrd`,
//! `--decimate`), and the one place that opens the recorders they ask for.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use indicatif::ProgressBar;

use contex::control::PathSample;
use contex::graph::TaskGraph;
use contex::learn::{EpisodeObserver, EpisodeRecord, RunId};
use contex::record::{Decimate, Event, McapRecorder, RecordError, Recorder, Stamp, Tap};
use contex::world::schema::WorldDef;

use super::progress;

/// Recording options, flattened into `follow`, `explore`, `learn`, `run` and `skill train`.
#[derive(Debug, Clone, Args)]
pub struct RecordArgs {
    /// Save an MCAP recording for Foxglove (poses, transforms, scene, log; simulated time).
    #[arg(long, value_name = "FILE.mcap")]
    pub mcap: Option<PathBuf>,
    /// Save a Rerun recording.
    #[arg(long, value_name = "FILE.rrd")]
    pub rrd: Option<PathBuf>,
    /// Record one controller sample in N (events and graphs are always recorded).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub decimate: u64,
}

/// Several recorders as one, remembering the latest stamp (so a command can record its
/// final result at the time the run ended).
pub struct Sinks {
    sinks: Vec<(String, Box<dyn Recorder>)>,
    last: Stamp,
}

impl Sinks {
    /// No recorders.
    pub fn empty() -> Sinks {
        Sinks {
            sinks: Vec::new(),
            last: Stamp::default(),
        }
    }

    /// Add a recorder; `name` identifies it in errors.
    pub fn push(&mut self, name: impl Into<String>, sink: Box<dyn Recorder>) {
        self.sinks.push((name.into(), sink));
    }

    /// The latest stamp any record carried.
    pub fn last_stamp(&self) -> Stamp {
        self.last
    }

    /// Finish every recorder (all of them, even after an error); the first error.
    pub fn close(mut self) -> Result<()> {
        let mut first: Option<anyhow::Error> = None;
        for (name, s) in &mut self.sinks {
            if let Err(e) = s.finish() {
                first.get_or_insert(anyhow::Error::new(e).context(format!("{name} recording")));
            }
        }
        first.map_or(Ok(()), Err)
    }
}

impl Recorder for Sinks {
    fn wants_samples(&self) -> bool {
        self.sinks.iter().any(|(_, s)| s.wants_samples())
    }
    fn wants_graph(&self) -> bool {
        self.sinks.iter().any(|(_, s)| s.wants_graph())
    }
    fn world(&mut self, world: &WorldDef) {
        for (_, s) in &mut self.sinks {
            s.world(world);
        }
    }
    fn sample(&mut self, stamp: Stamp, sample: &PathSample) {
        self.last = stamp;
        for (_, s) in &mut self.sinks {
            s.sample(stamp, sample);
        }
    }
    fn event(&mut self, stamp: Stamp, event: &Event<'_>) {
        self.last = stamp;
        for (_, s) in &mut self.sinks {
            s.event(stamp, event);
        }
    }
    fn graph(&mut self, stamp: Stamp, graph: &TaskGraph) {
        self.last = stamp;
        for (_, s) in &mut self.sinks {
            s.graph(stamp, graph);
        }
    }
    fn scalar(&mut self, stamp: Stamp, name: &'static str, value: f64) {
        self.last = stamp;
        for (_, s) in &mut self.sinks {
            s.scalar(stamp, name, value);
        }
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        let mut result = Ok(());
        for (_, s) in &mut self.sinks {
            let r = s.finish();
            if result.is_ok() {
                result = r;
            }
        }
        result
    }
}

impl RecordArgs {
    /// Open the recorders asked for (none if no option was given), each sample-taking one
    /// behind `--decimate`.
    pub fn open(&self) -> Result<Sinks> {
        let mut sinks = Sinks::empty();
        if let Some(path) = &self.rrd {
            // Without the `rerun` feature this returns the error that says how to enable it.
            let rec = contex::record::RerunRecorder::create(path, "contex")
                .with_context(|| format!("cannot start the Rerun recording {}", path.display()))?;
            sinks.push("Rerun", Box::new(Decimate::new(rec, self.decimate)));
        }
        if let Some(path) = &self.mcap {
            let rec = McapRecorder::create(path)
                .with_context(|| format!("cannot start the MCAP recording {}", path.display()))?;
            sinks.push("MCAP", Box::new(Decimate::new(rec, self.decimate)));
        }
        Ok(sinks)
    }
}

impl RecordArgs {
    /// Whether any recording was asked for.
    pub fn is_empty(&self) -> bool {
        self.rrd.is_none() && self.mcap.is_none()
    }

    /// The recorders asked for, as a [`Tap`] whose timeline starts at `start` (off when
    /// nothing was asked for).
    pub fn tap(&self, start: Stamp) -> Result<Tap> {
        if self.is_empty() {
            return Ok(Tap::off());
        }
        Ok(Tap::new(Box::new(self.open()?), start))
    }

    /// The files this will write, for the "wrote …" lines.
    pub fn files(&self) -> impl Iterator<Item = &PathBuf> {
        [&self.rrd, &self.mcap].into_iter().flatten()
    }
}

/// Watches learning: a progress bar over runs × episodes on stderr, and per episode the
/// episode's event and its scalars (`learn/return`, `learn/edges`, `learn/length_m`,
/// `learn/robot_time_s`) into the recording. Stamps carry the episode number.
pub struct LearnWatch {
    tap: Tap,
    bar: ProgressBar,
    goals: u32,
    done: u32,
}

impl LearnWatch {
    /// A watch over `runs` runs of `episodes` episodes, labelled `label`.
    pub fn new(tap: Tap, runs: u32, episodes: u32, label: &str) -> LearnWatch {
        let bar = progress::bar(u64::from(runs) * u64::from(episodes), label);
        bar.set_message("episodes");
        LearnWatch {
            tap,
            bar,
            goals: 0,
            done: 0,
        }
    }
}

impl EpisodeObserver for LearnWatch {
    fn episode_started(&mut self, _run: RunId, episode: u32) {
        self.tap.set_episode(Some(u64::from(episode)));
    }

    fn episode_finished(&mut self, run: RunId, episode: u32, record: &EpisodeRecord, reward: f64) {
        let success = record.goal_reached();
        self.tap.event(&Event::EpisodeFinished {
            run: run.0 as usize,
            episode: episode as usize,
            steps: record.steps as usize,
            success,
            reward,
        });
        self.tap.scalar("learn/return", reward);
        self.tap.scalar("learn/edges", f64::from(record.cost.edges));
        self.tap.scalar("learn/length_m", record.cost.length_m);
        self.tap
            .scalar("learn/robot_time_s", record.cost.robot_time_s);
        self.done += 1;
        self.goals += u32::from(success);
        self.bar.inc(1);
        self.bar.set_message(format!(
            "episodes (run {}), {} of {} reached the goal",
            run.0 + 1,
            self.goals,
            self.done
        ));
    }
}

impl Drop for LearnWatch {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
        self.tap.set_episode(None);
    }
}
