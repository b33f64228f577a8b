//! Recording from code that cannot pass a `&mut` recorder down: learning and skill training
//! build their plants inside, one per run or trial, and report episodes through callbacks.
//!
//! A [`Tap`] is a cheap, clonable handle on one recorder together with its timeline. The
//! plant wrapper [`TappedPlant`] records the plant it wraps at the CSF controller's sample
//! rate (TCP pose, measured and commanded wrench) and every reset; whoever reports episodes records
//! through another clone of the same tap ([`Tap::event`], [`Tap::scalar`],
//! [`Tap::set_episode`]). All clones share one timeline: robot time advances by the control
//! period of every step of every tapped plant and never goes back, across resets and runs.
//!
//! [`Tap::off`] records nothing; a [`TappedPlant`] on it costs one branch per step and
//! allocates nothing. The tap is single-threaded (`Rc`), like the control loop.

use std::cell::RefCell;
use std::rc::Rc;

use super::{Event, RecordError, Recorder, Stamp};
use crate::control::PathSample;
use crate::graph::TaskGraph;
use crate::math::Wrench;
use crate::world::schema::WorldDef;
use crate::world::{Measurement, Plant, PlantError};

struct Inner {
    recorder: Box<dyn Recorder>,
    stamp: Stamp,
    samples: bool,
    sample_period_s: f64,
}

/// The sample period of a tap unless set otherwise: the CSF controller's default
/// (`tangent.sample_period_s`), so plant-level samples come at the rate discovery records.
pub const DEFAULT_SAMPLE_PERIOD_S: f64 = 0.01;

/// A shared handle on one recorder and its timeline (see the [module](self) documentation).
#[derive(Clone, Default)]
pub struct Tap(Option<Rc<RefCell<Inner>>>);

impl std::fmt::Debug for Tap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tap")
            .field("on", &self.is_on())
            .field("now", &self.now())
            .finish()
    }
}

impl Tap {
    /// A tap that records nothing.
    pub fn off() -> Tap {
        Tap(None)
    }

    /// A tap into `recorder`, whose timeline continues from `start` (e.g. where the
    /// discovery recorded before it ended).
    pub fn new(recorder: Box<dyn Recorder>, start: Stamp) -> Tap {
        let samples = recorder.wants_samples();
        Tap(Some(Rc::new(RefCell::new(Inner {
            recorder,
            stamp: start,
            samples,
            sample_period_s: DEFAULT_SAMPLE_PERIOD_S,
        }))))
    }

    /// Tapped plants record one sample per `period_s` of robot time (at least one per
    /// control period); the timeline advances every control period regardless.
    pub fn with_sample_period(self, period_s: f64) -> Tap {
        if let Some(i) = &self.0 {
            i.borrow_mut().sample_period_s = period_s.max(0.0);
        }
        self
    }

    /// Control periods of `control_period_s` per recorded sample.
    fn steps_per_sample(&self, control_period_s: f64) -> u32 {
        self.0.as_ref().map_or(1, |i| {
            let r = (i.borrow().sample_period_s / control_period_s).round();
            if r.is_finite() && r >= 1.0 {
                r.min(f64::from(u32::MAX)) as u32
            } else {
                1
            }
        })
    }

    /// Whether anything is recorded.
    pub fn is_on(&self) -> bool {
        self.0.is_some()
    }

    /// The latest stamp (the default stamp when off).
    pub fn now(&self) -> Stamp {
        self.0
            .as_ref()
            .map_or(Stamp::default(), |i| i.borrow().stamp)
    }

    /// Stamps from now on carry `episode` (a learning episode or skill update).
    pub fn set_episode(&self, episode: Option<u64>) {
        if let Some(i) = &self.0 {
            i.borrow_mut().stamp.episode = episode;
        }
    }

    /// Record `event` now.
    pub fn event(&self, event: &Event<'_>) {
        if let Some(i) = &self.0 {
            let mut i = i.borrow_mut();
            let stamp = i.stamp;
            i.recorder.event(stamp, event);
        }
    }

    /// Record a scalar now.
    pub fn scalar(&self, name: &'static str, value: f64) {
        if let Some(i) = &self.0 {
            let mut i = i.borrow_mut();
            let stamp = i.stamp;
            i.recorder.scalar(stamp, name, value);
        }
    }

    /// Record the task graph now, if the recorder wants graphs.
    pub fn graph(&self, graph: &TaskGraph) {
        if let Some(i) = &self.0 {
            let mut i = i.borrow_mut();
            if i.recorder.wants_graph() {
                let stamp = i.stamp;
                i.recorder.graph(stamp, graph);
            }
        }
    }

    /// Record the world's geometry.
    pub fn world(&self, world: &WorldDef) {
        if let Some(i) = &self.0 {
            i.borrow_mut().recorder.world(world);
        }
    }

    /// Finish the recorder (once; later calls and an off tap do nothing). Clones still held
    /// elsewhere keep recording into a finished recorder, which sinks ignore.
    pub fn finish(&self) -> Result<(), RecordError> {
        match &self.0 {
            Some(i) => i.borrow_mut().recorder.finish(),
            None => Ok(()),
        }
    }

    /// One control period of `period_s` elapsed on a tapped plant: advance the timeline and,
    /// if `take`, record the sample that `fill` builds (called only when samples are wanted).
    /// `step` counts recorded samples, as in discovery's timeline.
    fn step(&self, period_s: f64, take: bool, fill: impl FnOnce(&mut PathSample)) {
        if let Some(i) = &self.0 {
            let mut i = i.borrow_mut();
            i.stamp.time_s += period_s;
            if take {
                i.stamp.step += 1;
            }
            if take && i.samples {
                let mut s = PathSample::default();
                fill(&mut s);
                let stamp = i.stamp;
                i.recorder.sample(stamp, &s);
            }
        }
    }
}

/// A [`Plant`] that records what it does into a [`Tap`]: one sample per sample period of
/// the tap ([`Tap::with_sample_period`], 10 ms by default) with the measured TCP pose and
/// wrench and the commanded wrench (the FS frame and probing wrench are the controller's
/// and stay zero; the set-point is shown at the measured pose), and [`Event::PlantReset`]
/// at every reset. The plant's behaviour is unchanged.
#[derive(Debug)]
pub struct TappedPlant<P> {
    plant: P,
    tap: Tap,
    every: u32,
    count: u32,
}

impl<P: Plant> TappedPlant<P> {
    /// Wrap `plant`.
    pub fn new(plant: P, tap: Tap) -> TappedPlant<P> {
        let every = tap.steps_per_sample(plant.control_period_s());
        TappedPlant {
            plant,
            tap,
            every,
            count: 0,
        }
    }

    /// The wrapped plant.
    pub fn inner(&self) -> &P {
        &self.plant
    }

    /// The wrapped plant, mutably.
    pub fn inner_mut(&mut self) -> &mut P {
        &mut self.plant
    }

    /// Unwrap.
    pub fn into_inner(self) -> P {
        self.plant
    }
}

impl<P: Plant> Plant for TappedPlant<P> {
    fn step(&mut self, command: &Wrench) -> Result<Measurement, PlantError> {
        let m = self.plant.step(command)?;
        self.count += 1;
        let take = self.count >= self.every;
        if take {
            self.count = 0;
        }
        self.tap.step(self.plant.control_period_s(), take, |s| {
            s.time_s = m.time_s;
            s.pose = m.pose;
            s.wrench = m.wrench;
            s.command = *command;
            s.setpoint = m.pose;
        });
        Ok(m)
    }

    fn measurement(&self) -> Measurement {
        self.plant.measurement()
    }

    fn control_period_s(&self) -> f64 {
        self.plant.control_period_s()
    }

    fn reset(&mut self) -> Result<Measurement, PlantError> {
        let m = self.plant.reset()?;
        self.count = 0;
        self.tap.event(&Event::PlantReset);
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::PathSample;

    /// Counts what it is told.
    #[derive(Default)]
    struct Log {
        samples: Vec<(Stamp, PathSample)>,
        events: Vec<String>,
    }
    struct Shared(Rc<RefCell<Log>>);
    impl Recorder for Shared {
        fn wants_samples(&self) -> bool {
            true
        }
        fn sample(&mut self, stamp: Stamp, sample: &PathSample) {
            self.0.borrow_mut().samples.push((stamp, *sample));
        }
        fn event(&mut self, stamp: Stamp, event: &Event<'_>) {
            self.0
                .borrow_mut()
                .events
                .push(format!("{:.3} {}", stamp.time_s, event.text()));
        }
    }

    /// A plant that moves 1 mm along x per step and is back at 0 after a reset.
    struct Slide(Measurement);
    impl Plant for Slide {
        fn step(&mut self, _: &Wrench) -> Result<Measurement, PlantError> {
            self.0.time_s += 0.002;
            self.0.pose.position_m.x += 0.001;
            Ok(self.0)
        }
        fn measurement(&self) -> Measurement {
            self.0
        }
        fn control_period_s(&self) -> f64 {
            0.002
        }
        fn reset(&mut self) -> Result<Measurement, PlantError> {
            self.0 = Measurement::default();
            Ok(self.0)
        }
    }

    #[test]
    fn timeline_runs_on_across_resets_and_plants() {
        let log = Rc::new(RefCell::new(Log::default()));
        let start = Stamp {
            time_s: 10.0,
            step: 100,
            episode: None,
        };
        // A sample every control period (2 ms).
        let tap = Tap::new(Box::new(Shared(log.clone())), start).with_sample_period(0.0);
        let mut a = TappedPlant::new(Slide(Measurement::default()), tap.clone());
        let mut b = TappedPlant::new(Slide(Measurement::default()), tap.clone());
        let push = Wrench {
            force_n: crate::math::Vec3::new(1.0, 0.0, 0.0),
            ..Wrench::ZERO
        };
        for _ in 0..3 {
            a.step(&push).unwrap();
        }
        a.reset().unwrap();
        tap.set_episode(Some(1));
        b.step(&push).unwrap();
        tap.event(&Event::Message("done"));

        let log = log.borrow();
        let times: Vec<f64> = log.samples.iter().map(|s| s.0.time_s).collect();
        let expect = [10.002, 10.004, 10.006, 10.008];
        assert_eq!(times.len(), 4);
        for (t, e) in times.iter().zip(expect) {
            assert!((t - e).abs() < 1e-12, "{times:?}");
        }
        let steps: Vec<u64> = log.samples.iter().map(|s| s.0.step).collect();
        assert_eq!(steps, [101, 102, 103, 104]);
        assert_eq!(log.samples[3].0.episode, Some(1));
        // The sample carries what the plant measured and what was commanded.
        assert!((log.samples[2].1.pose.position_m.x - 0.003).abs() < 1e-12);
        assert_eq!(log.samples[2].1.command, push);
        assert_eq!(
            log.events,
            ["10.006 plant reset: back at the start", "10.008 done"]
        );
    }

    #[test]
    fn samples_come_once_per_sample_period_and_time_every_step() {
        let log = Rc::new(RefCell::new(Log::default()));
        // 10 ms at a 2 ms control period: one sample in five steps.
        let tap = Tap::new(Box::new(Shared(log.clone())), Stamp::default());
        let mut p = TappedPlant::new(Slide(Measurement::default()), tap.clone());
        for _ in 0..12 {
            p.step(&Wrench::ZERO).unwrap();
        }
        let log = log.borrow();
        let xs: Vec<f64> = log.samples.iter().map(|s| s.1.pose.position_m.x).collect();
        assert_eq!(xs.len(), 2, "{xs:?}");
        assert!(
            (xs[0] - 0.005).abs() < 1e-12 && (xs[1] - 0.010).abs() < 1e-12,
            "{xs:?}"
        );
        assert!((tap.now().time_s - 0.024).abs() < 1e-12);
        assert_eq!(tap.now().step, 2);
    }

    #[test]
    fn an_off_tap_changes_nothing() {
        let tap = Tap::off();
        let mut p = TappedPlant::new(Slide(Measurement::default()), tap.clone());
        let m = p.step(&Wrench::ZERO).unwrap();
        assert!((m.pose.position_m.x - 0.001).abs() < 1e-12);
        assert_eq!(tap.now(), Stamp::default());
        assert!(!tap.is_on());
        tap.finish().unwrap();
    }
}
