//! The Rerun sink: [`RerunRecorder`] saves everything a [`Recorder`] is told as an `.rrd`
//! file that the Rerun viewer opens (`rerun FILE.rrd`), on the timelines `sim_time` (robot
//! time, a duration), `step` (sample counter) and `episode` (when there is one).
//!
//! Entity paths (the README's "Recording" section has the same table):
//!
//! | path | archetype | what |
//! | --- | --- | --- |
//! | `world` | `ViewCoordinates` | right-handed, z up (static) |
//! | `world/walls` | `LineStrips3D` | outline of a slot's free region (static) |
//! | `world/slot/centre_lines` | `LineStrips3D` | a slot's tube centre lines (static) |
//! | `world/joints` | `Points3D` + `Arrows3D` at `world/joints/axes`, links at `world/joints/links` | a chain, schematically, at its initial joint values (static) |
//! | `world/start`, `world/goal` | `Points3D` with label | start pose, goal region of a `Near` goal (static) |
//! | `world/tcp` | `Points3D` | measured TCP position, every sample |
//! | `world/tcp/setpoint` | `Points3D` | impedance set-point, every sample |
//! | `world/tcp/fs_frame` | `Arrows3D` | FS frame t, n, b (red, green, blue), every sample |
//! | `world/tcp/force/{measured,commanded,probe}` | `Arrows3D` | wrenches' forces, scaled |
//! | `world/path/pass_NNNN/chunk_NNNNN` | `LineStrips3D` | the TCP path, one strip per chunk of samples (chunks numbered over the recording) |
//! | `world/fs_frames/pass_NNNN/chunk_NNNNN` | `Arrows3D` | FS frames along the path, decimated |
//! | `world/nodes` | `Points3D` with labels | nodes, coloured by kind (Simonič 2024, Fig. 1) |
//! | `world/edges` | `LineStrips3D` | task-graph edges (recorded paths, else straight) |
//! | `graph` | `GraphNodes` + `GraphEdges` | the task graph for Rerun's graph view |
//! | `events` | `TextLog` | pass started/ended, node created, edge fitted, episodes, updates |
//! | `scalars/tcp/speed_m_s`, `scalars/tcp/force_n` | `Scalars` | from the samples |
//! | `scalars/NAME` | `Scalars` | every [`Recorder::scalar`] series |
//!
//! The path is never re-logged whole: each chunk of [`RerunOptions::chunk_samples`] samples
//! is logged once, as its own entity, when it is full (or its pass ends), so the file and the
//! work grow linearly with the samples.
//!
//! The environment variable `RERUN=off` would make the SDK silently drop everything; a file
//! asked for by name is always written (the stream is built with `enabled(true)`).

// Without the SDK only the stub uses this module; the geometry stays compiled and tested.
#![cfg_attr(not(feature = "rerun"), allow(dead_code))]

use crate::math::{Quat, Vec3};
use crate::spec::NodeKind;
use crate::world::pose_from_def;
use crate::world::schema::{ChainDef, CornerStyle, JointKind, SlotDef};
use nalgebra::{Isometry3, Translation3, Unit};

#[cfg(feature = "rerun")]
pub use self::sdk::RerunRecorder;
#[cfg(not(feature = "rerun"))]
pub use self::stub::RerunRecorder;

/// What the Rerun sink draws and how often.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RerunOptions {
    /// Samples per logged path chunk (≥ 2).
    pub chunk_samples: usize,
    /// Keep one FS frame in this many samples along the path (≥ 1).
    pub frame_every: u64,
    /// Length of the FS frame's arrows, in m.
    pub frame_length_m: f64,
    /// Force arrows' length per newton, in m/N.
    pub force_scale_m_per_n: f64,
    /// Graph view: pixels per metre of node position.
    pub graph_px_per_m: f64,
}

impl Default for RerunOptions {
    fn default() -> Self {
        Self {
            chunk_samples: 32,
            frame_every: 25,
            frame_length_m: 0.012,
            force_scale_m_per_n: 0.004,
            graph_px_per_m: 2000.0,
        }
    }
}

/// RGB of the colour names [`NodeKind::colour`] gives (CSS colours, as in the SVG and DOT).
pub(crate) fn kind_rgb(kind: NodeKind) -> [u8; 3] {
    match kind.colour() {
        "yellow" => [255, 255, 0],
        "orange" => [255, 165, 0],
        "lightblue" => [173, 216, 230],
        "green" => [0, 128, 0],
        // Fig. 1's white, as a light grey that stays visible on the graph view's white
        // background.
        _ => [190, 190, 190],
    }
}

#[cfg(feature = "rerun")]
mod sdk {
    use std::path::{Path, PathBuf};

    use rerun::archetypes::{
        Arrows3D, GraphEdges, GraphNodes, LineStrips3D, Points3D, Scalars, TextLog, ViewCoordinates,
    };
    use rerun::blueprint::{
        components::{PanelState, PlayState},
        Blueprint, BlueprintPanel, ContainerLike, GraphView, Horizontal, SelectionPanel,
        Spatial3DView, TextLogView, TimePanel, TimeSeriesView, Vertical,
    };
    use rerun::components::{Color, Radius, TextLogLevel};
    use rerun::datatypes::Rgba32;
    use rerun::{RecordingStream, RecordingStreamBuilder};

    use super::{chain_frames, kind_rgb, slot_point_in_world, wall_outline, RerunOptions};
    use crate::control::PathSample;
    use crate::graph::{NodeId, TaskGraph};
    use crate::math::Vec3;
    use crate::record::{Event, RecordError, Recorder, Stamp};
    use crate::spec::NodeKind;
    use crate::world::schema::{ConditionDef, MechanismDef, WorldDef};

    /// A [`Recorder`] that saves an `.rrd` file for the Rerun viewer.
    ///
    /// The file is written under a temporary name beside `path` and renamed into place by
    /// [`Recorder::finish`]; a recorder dropped without `finish` removes it, so a run that fails
    /// leaves no half-written recording.
    pub struct RerunRecorder {
        rec: Option<RecordingStream>,
        path: PathBuf,
        tmp: PathBuf,
        opts: RerunOptions,
        pass: usize,
        chunk: usize,
        strip: Vec<[f32; 3]>,
        frame_origins: Vec<[f32; 3]>,
        frame_vectors: Vec<[f32; 3]>,
        frame_colors: Vec<Color>,
        samples_in_pass: u64,
        last: Option<(f64, Vec3)>,
        nodes: Vec<(NodeId, NodeKind, [f32; 3])>,
    }

    impl std::fmt::Debug for RerunRecorder {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.debug_struct("RerunRecorder")
                .field("path", &self.path)
                .field("opts", &self.opts)
                .finish_non_exhaustive()
        }
    }

    const RED: Color = Color(Rgba32::from_rgb(230, 60, 50));
    const GREEN: Color = Color(Rgba32::from_rgb(60, 190, 70));
    const BLUE: Color = Color(Rgba32::from_rgb(60, 110, 240));

    fn v3(v: &Vec3) -> [f32; 3] {
        [v.x as f32, v.y as f32, v.z as f32]
    }

    impl RerunRecorder {
        /// Start a recording that [`Recorder::finish`] saves to `path`, with Rerun application
        /// id `app_id` (the viewer groups recordings by it).
        pub fn create(path: &Path, app_id: &str) -> Result<Self, RecordError> {
            Self::with_options(path, app_id, RerunOptions::default())
        }

        /// [`RerunRecorder::create`] with explicit options.
        pub fn with_options(
            path: &Path,
            app_id: &str,
            opts: RerunOptions,
        ) -> Result<Self, RecordError> {
            let err = |message: String| RecordError::Write {
                path: path.display().to_string(),
                message,
            };
            let name = path
                .file_name()
                .ok_or_else(|| err("not a file name".into()))?
                .to_string_lossy()
                .into_owned();
            let app = rerun::ApplicationId::try_new(app_id)
                .map_err(|e| err(format!("application id {app_id:?}: {e}")))?;
            let tmp = path.with_file_name(format!(".{name}.{}.partial", std::process::id()));
            // Probe that the directory takes files, so a bad path fails here with the OS's word
            // rather than on the SDK's writer thread.
            std::fs::File::create(&tmp).map_err(|e| err(e.to_string()))?;
            // The world large on the left, the scalars under it; the task graph and the
            // event log on the right.
            let blueprint = Blueprint::new(
                Horizontal::new([
                    ContainerLike::from(
                        Vertical::new([
                            Spatial3DView::new("world").with_origin("world").into(),
                            TimeSeriesView::new("scalars").with_origin("scalars").into(),
                        ])
                        .with_row_shares([3.0, 1.0]),
                    ),
                    ContainerLike::from(Vertical::new([
                        GraphView::new("task graph").with_origin("graph").into(),
                        TextLogView::new("events").with_origin("events").into(),
                    ])),
                ])
                .with_column_shares([2.0, 1.0]),
            )
            .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
            .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
            .with_time_panel(
                TimePanel::new()
                    .with_timeline("sim_time")
                    .with_play_state(PlayState::Following),
            );
            // `RERUN=off` would silently write nothing: `enabled(true)` overrides it for the
            // recording, but the SDK builds the blueprint's messages on a stream of its own that
            // stays off, so under `RERUN=off` the recording keeps the viewer's default layout.
            let env_off = std::env::var("RERUN").is_ok_and(|v| {
                matches!(
                    v.to_ascii_lowercase().as_str(),
                    "0" | "off" | "false" | "no"
                )
            });
            let builder = RecordingStreamBuilder::new(app).enabled(true);
            let builder = if env_off {
                builder
            } else {
                // Active, not only default: a viewer that opens the file lays it out this way
                // at once (a default blueprint loses to the layout the viewer guessed while
                // the first data streamed in).
                builder.with_blueprint(blueprint)
            };
            let rec = builder.save(&tmp).map_err(|e| {
                let _ = std::fs::remove_file(&tmp);
                err(e.to_string())
            })?;
            rec.log_static("world", &ViewCoordinates::RIGHT_HAND_Z_UP())
                .map_err(|e| {
                    let _ = std::fs::remove_file(&tmp);
                    err(e.to_string())
                })?;
            let chunk = opts.chunk_samples.max(2);
            Ok(Self {
                rec: Some(rec),
                path: path.to_path_buf(),
                tmp,
                opts: RerunOptions {
                    chunk_samples: chunk,
                    frame_every: opts.frame_every.max(1),
                    ..opts
                },
                pass: 0,
                chunk: 0,
                strip: Vec::with_capacity(chunk),
                frame_origins: Vec::new(),
                frame_vectors: Vec::new(),
                frame_colors: Vec::new(),
                samples_in_pass: 0,
                last: None,
                nodes: Vec::new(),
            })
        }

        /// Where [`Recorder::finish`] puts the file.
        pub fn path(&self) -> &Path {
            &self.path
        }

        fn set_time(rec: &RecordingStream, stamp: Stamp) {
            rec.set_duration_secs("sim_time", stamp.time_s.max(0.0));
            rec.set_time_sequence("step", stamp.step as i64);
            match stamp.episode {
                Some(e) => rec.set_time_sequence("episode", e as i64),
                None => rec.disable_timeline("episode"),
            }
        }

        /// Log the current path chunk and its frames; the next chunk starts where this one ended.
        fn flush_chunk(&mut self) {
            let Some(rec) = &self.rec else { return };
            let logged = self.strip.len() >= 2 || !self.frame_origins.is_empty();
            if self.strip.len() >= 2 {
                let path = format!("world/path/pass_{:04}/chunk_{:05}", self.pass, self.chunk);
                let _ = rec.log(
                    path,
                    &LineStrips3D::new([self.strip.iter().copied()])
                        .with_colors([Color::from_rgb(250, 200, 60)])
                        .with_radii([Radius::new_ui_points(2.0)]),
                );
            }
            if !self.frame_origins.is_empty() {
                let path = format!(
                    "world/fs_frames/pass_{:04}/chunk_{:05}",
                    self.pass, self.chunk
                );
                let _ = rec.log(
                    path,
                    &Arrows3D::from_vectors(self.frame_vectors.iter().copied())
                        .with_origins(self.frame_origins.iter().copied())
                        .with_colors(self.frame_colors.iter().copied()),
                );
            }
            let last = self.strip.last().copied();
            self.strip.clear();
            self.strip.extend(last);
            self.frame_origins.clear();
            self.frame_vectors.clear();
            self.frame_colors.clear();
            if logged {
                self.chunk += 1;
            }
        }

        fn log_nodes(&self) {
            let Some(rec) = &self.rec else { return };
            let _ = rec.log(
                "world/nodes",
                &Points3D::new(self.nodes.iter().map(|n| n.2))
                    .with_colors(self.nodes.iter().map(|n| {
                        let [r, g, b] = kind_rgb(n.1);
                        Color::from_rgb(r, g, b)
                    }))
                    .with_labels(self.nodes.iter().map(|n| format!("{} {:?}", n.0, n.1)))
                    .with_radii([Radius::new_ui_points(7.0)]),
            );
        }
    }

    impl Drop for RerunRecorder {
        fn drop(&mut self) {
            if self.rec.take().is_some() {
                // Not finished: the run failed; leave nothing half-written behind.
                let _ = std::fs::remove_file(&self.tmp);
            }
        }
    }

    impl Recorder for RerunRecorder {
        fn wants_samples(&self) -> bool {
            true
        }

        fn world(&mut self, world: &WorldDef) {
            let Some(rec) = &self.rec else { return };
            let start = world.start.position_m;
            let _ = rec.log_static(
                "world/start",
                &Points3D::new([[start[0] as f32, start[1] as f32, start[2] as f32]])
                    .with_labels(["start"])
                    .with_colors([Color::from_rgb(255, 255, 0)])
                    .with_radii([Radius::new_ui_points(5.0)]),
            );
            match &world.mechanism {
                MechanismDef::Slot(slot) => {
                    let to_world = |p: [f64; 2]| slot_point_in_world(slot, &start, p);
                    let walls = wall_outline(slot);
                    let _ = rec.log_static(
                        "world/walls",
                        &LineStrips3D::new(walls.iter().map(|[a, b]| [to_world(*a), to_world(*b)]))
                            .with_colors([Color::from_rgb(120, 120, 130)])
                            .with_radii([Radius::new_ui_points(1.5)]),
                    );
                    let plane = |p: &[f64]| {
                        [
                            p.first().copied().unwrap_or(0.0) * slot.scale_m(0),
                            p.get(1).copied().unwrap_or(0.0) * slot.scale_m(1),
                        ]
                    };
                    let centres: Vec<[[f32; 3]; 2]> = slot
                        .tubes
                        .iter()
                        .filter_map(|&(a, b)| Some((slot.points.get(a)?, slot.points.get(b)?)))
                        .map(|(a, b)| [to_world(plane(a)), to_world(plane(b))])
                        .collect();
                    let _ = rec.log_static(
                        "world/slot/centre_lines",
                        &LineStrips3D::new(centres)
                            .with_colors([Color::from_rgb(120, 120, 120)])
                            .with_radii([Radius::new_ui_points(0.5)]),
                    );
                    if let ConditionDef::Near { point, radius_m } = &world.goal {
                        let _ = rec.log_static(
                            "world/goal",
                            &Points3D::new([to_world(plane(point))])
                                .with_labels(["goal"])
                                .with_colors([Color::from_unmultiplied_rgba(0, 200, 0, 120)])
                                .with_radii([(*radius_m).max(0.002) as f32]),
                        );
                    }
                }
                MechanismDef::Chain(def) => {
                    let (origins, axes, grip) = chain_frames(def);
                    let mut links: Vec<[f32; 3]> = origins.iter().map(v3).collect();
                    links.push(v3(&grip));
                    let _ = rec.log_static(
                        "world/joints",
                        &Points3D::new(origins.iter().map(v3))
                            .with_labels(def.joints.iter().map(|j| j.name.clone()))
                            .with_colors([Color::from_rgb(200, 200, 255)])
                            .with_radii([Radius::new_ui_points(6.0)]),
                    );
                    let _ = rec.log_static(
                        "world/joints/axes",
                        &Arrows3D::from_vectors(axes.iter().map(|a| v3(&(a * 0.1))))
                            .with_origins(origins.iter().map(v3))
                            .with_colors([Color::from_rgb(200, 200, 255)]),
                    );
                    let _ = rec.log_static(
                        "world/joints/links",
                        &LineStrips3D::new([links]).with_colors([Color::from_rgb(120, 120, 130)]),
                    );
                }
            }
        }

        fn sample(&mut self, stamp: Stamp, s: &PathSample) {
            let Some(rec) = &self.rec else { return };
            Self::set_time(rec, stamp);
            let p = s.pose.position_m;
            let o = v3(&p);
            let _ = rec.log(
                "world/tcp",
                &Points3D::new([o])
                    .with_colors([Color::from_rgb(250, 200, 60)])
                    .with_radii([Radius::new_ui_points(5.0)]),
            );
            let _ = rec.log(
                "world/tcp/setpoint",
                &Points3D::new([v3(&s.setpoint.position_m)])
                    .with_colors([Color::from_rgb(200, 80, 220)])
                    .with_radii([Radius::new_ui_points(3.0)]),
            );
            let l = self.opts.frame_length_m;
            let f = &s.frame;
            let frame = [v3(&(f.t * l)), v3(&(f.n * l)), v3(&(f.b * l))];
            let _ = rec.log(
                "world/tcp/fs_frame",
                &Arrows3D::from_vectors(frame)
                    .with_origins([o; 3])
                    .with_colors([RED, GREEN, BLUE]),
            );
            let k = self.opts.force_scale_m_per_n;
            for (path, w, c) in [
                (
                    "world/tcp/force/measured",
                    &s.wrench,
                    Color::from_rgb(240, 240, 240),
                ),
                (
                    "world/tcp/force/commanded",
                    &s.command,
                    Color::from_rgb(255, 140, 0),
                ),
                (
                    "world/tcp/force/probe",
                    &s.probe,
                    Color::from_rgb(0, 200, 220),
                ),
            ] {
                let _ = rec.log(
                    path,
                    &Arrows3D::from_vectors([v3(&(w.force_n * k))])
                        .with_origins([o])
                        .with_colors([c]),
                );
            }
            let _ = rec.log(
                "scalars/tcp/force_n",
                &Scalars::single(s.wrench.force_n.norm()),
            );
            if let Some((t0, p0)) = self.last {
                let dt = s.time_s - t0;
                if dt > 0.0 {
                    let _ = rec.log(
                        "scalars/tcp/speed_m_s",
                        &Scalars::single((p - p0).norm() / dt),
                    );
                }
            }
            self.last = Some((s.time_s, p));
            if self.samples_in_pass % self.opts.frame_every == 0 {
                self.frame_origins.extend([o; 3]);
                self.frame_vectors.extend(frame);
                self.frame_colors.extend([RED, GREEN, BLUE]);
            }
            self.samples_in_pass += 1;
            self.strip.push(o);
            if self.strip.len() >= self.opts.chunk_samples {
                self.flush_chunk();
            }
        }

        fn event(&mut self, stamp: Stamp, event: &Event<'_>) {
            if let Event::PassStarted { .. } | Event::PlantReset = event {
                // A new pass may start elsewhere (discovery resets the plant), and a reset
                // jumps back to the start: do not join the path to the last one.
                self.flush_chunk();
                self.strip.clear();
                // Chunks are numbered over the whole recording, so a pass number that comes
                // again (passes of the next episode) does not overwrite earlier chunks.
                if let Event::PassStarted { pass, .. } = event {
                    self.pass = *pass;
                }
                self.samples_in_pass = 0;
                self.last = None;
            }
            if let Event::PassEnded { .. } = event {
                self.flush_chunk();
            }
            let Some(rec) = &self.rec else { return };
            Self::set_time(rec, stamp);
            let level = if event.is_warning() {
                TextLogLevel::WARN
            } else {
                TextLogLevel::INFO
            };
            let text = event.text();
            let _ = rec.log("events", &TextLog::new(text).with_level(level));
            if let Event::NodeCreated { node, kind, pose } = event {
                match self.nodes.iter_mut().find(|n| n.0 == *node) {
                    Some(n) => *n = (*node, *kind, v3(&pose.position_m)),
                    None => self.nodes.push((*node, *kind, v3(&pose.position_m))),
                }
                self.log_nodes();
            }
        }

        fn graph(&mut self, stamp: Stamp, graph: &TaskGraph) {
            self.nodes = graph
                .nodes()
                .map(|(id, n)| (id, n.kind(), v3(&n.pose().position_m)))
                .collect();
            let Some(rec) = &self.rec else { return };
            Self::set_time(rec, stamp);
            self.log_nodes();
            let strips: Vec<Vec<[f32; 3]>> = graph
                .edges()
                .filter_map(|(_, a, b, e)| match &e.path {
                    Some(p) if p.poses.len() >= 2 => {
                        Some(p.poses.iter().map(|q| v3(&q.position_m)).collect())
                    }
                    _ => Some(vec![
                        v3(&graph.node(a)?.pose().position_m),
                        v3(&graph.node(b)?.pose().position_m),
                    ]),
                })
                .collect();
            let _ = rec.log(
                "world/edges",
                &LineStrips3D::new(strips)
                    .with_colors([Color::from_rgb(120, 200, 255)])
                    .with_radii([Radius::new_ui_points(1.0)]),
            );
            let px = self.opts.graph_px_per_m as f32;
            let _ = rec.log(
                "graph",
                &GraphNodes::new(self.nodes.iter().map(|n| n.0.to_string()))
                    // Screen points, y down: the world's y axis up.
                    .with_positions(self.nodes.iter().map(|n| [n.2[0] * px, -n.2[1] * px]))
                    .with_colors(self.nodes.iter().map(|n| {
                        let [r, g, b] = kind_rgb(n.1);
                        Color::from_rgb(r, g, b)
                    }))
                    .with_labels(self.nodes.iter().map(|n| format!("{} {:?}", n.0, n.1))),
            );
            let _ = rec.log(
                "graph",
                &GraphEdges::new(
                    graph
                        .edges()
                        .map(|(_, a, b, _)| (a.to_string(), b.to_string())),
                )
                .with_directed_edges(),
            );
        }

        fn scalar(&mut self, stamp: Stamp, name: &'static str, value: f64) {
            let Some(rec) = &self.rec else { return };
            Self::set_time(rec, stamp);
            let _ = rec.log(format!("scalars/{name}"), &Scalars::single(value));
        }

        fn finish(&mut self) -> Result<(), RecordError> {
            self.flush_chunk();
            let Some(rec) = self.rec.take() else {
                return Ok(());
            };
            let err = |message: String| RecordError::Write {
                path: self.path.display().to_string(),
                message,
            };
            let flushed = rec.flush_blocking();
            // Dropping the last handle closes the file (the SDK writes its footer then).
            drop(rec);
            if let Err(e) = flushed {
                let _ = std::fs::remove_file(&self.tmp);
                return Err(err(e.to_string()));
            }
            std::fs::rename(&self.tmp, &self.path).map_err(|e| {
                let _ = std::fs::remove_file(&self.tmp);
                err(e.to_string())
            })
        }
    }
}

/// Without the `rerun` feature: a recorder that cannot be created.
#[cfg(not(feature = "rerun"))]
mod stub {
    use super::RerunOptions;
    use crate::record::{RecordError, Recorder};
    use std::path::Path;

    /// The Rerun sink; this build has no Rerun SDK, so [`RerunRecorder::create`] fails.
    #[derive(Debug)]
    pub struct RerunRecorder(());

    impl RerunRecorder {
        /// Fails: this build of contex has no Rerun support.
        pub fn create(path: &Path, app_id: &str) -> Result<Self, RecordError> {
            Self::with_options(path, app_id, RerunOptions::default())
        }

        /// Fails: this build of contex has no Rerun support.
        pub fn with_options(
            path: &Path,
            _app_id: &str,
            _opts: RerunOptions,
        ) -> Result<Self, RecordError> {
            Err(unsupported(path))
        }
    }

    impl Recorder for RerunRecorder {}

    pub(super) fn unsupported(path: &Path) -> RecordError {
        RecordError::Unsupported(format!(
            "{}: this contex was built without Rerun support; rebuild with --features rerun (on by default) to write .rrd files",
            path.display()
        ))
    }
}

/// Joint origins and axes (world frame) and the grip position of a chain at its initial
/// joint values: forward kinematics as in the simulator, for the schematic drawing.
fn chain_frames(def: &ChainDef) -> (Vec<Vec3>, Vec<Vec3>, Vec3) {
    let mut t = Isometry3::identity();
    let mut origins = Vec::with_capacity(def.joints.len());
    let mut axes = Vec::with_capacity(def.joints.len());
    let iso = |p: &crate::math::Pose| {
        Isometry3::from_parts(Translation3::from(p.position_m), p.orientation)
    };
    for j in &def.joints {
        t *= iso(&pose_from_def(&j.origin));
        let axis = Unit::try_new(Vec3::from(j.axis), 1e-12).unwrap_or(Vec3::z_axis());
        origins.push(t.translation.vector);
        axes.push(t.rotation * axis.into_inner());
        t *= match j.kind {
            JointKind::Revolute => Isometry3::from_parts(
                Translation3::identity(),
                Quat::from_axis_angle(&axis, j.initial),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(axis.into_inner() * j.initial),
                Quat::identity(),
            ),
        };
    }
    let g = t * iso(&pose_from_def(&def.grip_in_last));
    (origins, axes, g.translation.vector)
}

/// A point of a slot's drawing plane (its first two coordinates, in m; rotations as arc
/// length on the lever) in the world: translational coordinates go to their own axis,
/// rotational ones to a world axis the slot does not use; the other axes keep the start's
/// values.
fn slot_point_in_world(slot: &SlotDef, start: &[f64; 3], p: [f64; 2]) -> [f32; 3] {
    let mut used = [false; 3];
    let mut axis = [None; 2];
    for (k, a) in axis.iter_mut().enumerate() {
        if let Some(c) = slot.coords.get(k).filter(|c| !c.is_rotation()) {
            *a = Some(c.index());
            used[c.index()] = true;
        }
    }
    let mut w = *start;
    for (k, a) in axis.iter().enumerate() {
        let i = match a {
            Some(i) => *i,
            None => {
                let Some(i) = (0..3).find(|&i| !used[i]) else {
                    continue;
                };
                used[i] = true;
                i
            }
        };
        w[i] = if slot.coords.get(k).is_some() {
            p[k]
        } else {
            start[i] + p[k]
        };
    }
    [w[0] as f32, w[1] as f32, w[2] as f32]
}

/// The outline of a slot's free region in its drawing plane (first two coordinates, in m;
/// rotations as arc length on the lever): every tube is the rectangle (square corners) or
/// capsule (round corners) of half-width `clearance_m` about its centre line, and the outline
/// is every tube's border less the parts inside another tube. Borders two tubes share are
/// drawn once.
pub(crate) fn wall_outline(slot: &SlotDef) -> Vec<[[f64; 2]; 2]> {
    let plane = |p: &[f64]| {
        [
            p.first().copied().unwrap_or(0.0) * slot.scale_m(0),
            p.get(1).copied().unwrap_or(0.0) * slot.scale_m(1),
        ]
    };
    let round = slot.corners == CornerStyle::Round;
    let polys: Vec<Vec<[f64; 2]>> = slot
        .tubes
        .iter()
        .filter_map(|&(a, b)| Some((plane(slot.points.get(a)?), plane(slot.points.get(b)?))))
        .map(|(a, b)| tube_polygon(a, b, slot.clearance_m, round))
        .collect();
    let mut out = Vec::new();
    for (i, poly) in polys.iter().enumerate() {
        for k in 0..poly.len() {
            let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
            let mut keep = vec![(0.0, 1.0)];
            for (j, other) in polys.iter().enumerate() {
                if j == i {
                    continue;
                }
                // Closed interiors for earlier tubes, open for later ones: a border two tubes
                // share survives in the earlier one only.
                if let Some((t0, t1)) = clip_to_convex(p, q, other, j < i) {
                    keep = subtract(&keep, t0, t1);
                }
            }
            for (t0, t1) in keep {
                if t1 - t0 > 1e-9 {
                    let at = |t: f64| [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])];
                    out.push([at(t0), at(t1)]);
                }
            }
        }
    }
    out
}

/// The counter-clockwise border of one tube from `a` to `b` of half-width `c`.
fn tube_polygon(a: [f64; 2], b: [f64; 2], c: f64, round: bool) -> Vec<[f64; 2]> {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = (dx * dx + dy * dy).sqrt();
    let (ux, uy) = if len > 1e-12 {
        (dx / len, dy / len)
    } else {
        (1.0, 0.0)
    };
    let (vx, vy) = (-uy, ux);
    if round {
        // Semicircles of 8 segments at both ends.
        let mut poly = Vec::with_capacity(18);
        for (centre, base) in [
            (b, -std::f64::consts::FRAC_PI_2),
            (a, std::f64::consts::FRAC_PI_2),
        ] {
            for s in 0..=8 {
                let ang = base + std::f64::consts::PI * s as f64 / 8.0;
                let (cs, sn) = (ang.cos(), ang.sin());
                poly.push([
                    centre[0] + c * (cs * ux + sn * vx),
                    centre[1] + c * (cs * uy + sn * vy),
                ]);
            }
        }
        poly
    } else {
        let corner = |p: [f64; 2], su: f64, sv: f64| {
            [
                p[0] + c * (su * ux + sv * vx),
                p[1] + c * (su * uy + sv * vy),
            ]
        };
        vec![
            corner(a, -1.0, -1.0),
            corner(b, 1.0, -1.0),
            corner(b, 1.0, 1.0),
            corner(a, -1.0, 1.0),
        ]
    }
}

/// The parameter interval of segment `p`–`q` inside the counter-clockwise convex polygon
/// `poly` (Cyrus–Beck), closed or open (boundary excluded, to 1e-12 m).
fn clip_to_convex(p: [f64; 2], q: [f64; 2], poly: &[[f64; 2]], closed: bool) -> Option<(f64, f64)> {
    let eps = if closed { -1e-12 } else { 1e-12 };
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..poly.len() {
        let (v, w) = (poly[k], poly[(k + 1) % poly.len()]);
        let (ex, ey) = (w[0] - v[0], w[1] - v[1]);
        let el = (ex * ex + ey * ey).sqrt();
        if el < 1e-15 {
            continue;
        }
        // Signed distance to the edge's line (positive inside): f(t) = f0 + t (f1 − f0).
        let f = |x: [f64; 2]| (ex * (x[1] - v[1]) - ey * (x[0] - v[0])) / el;
        let (f0, f1) = (f(p) - eps, f(q) - eps);
        if f0 < 0.0 && f1 < 0.0 {
            return None;
        }
        if f0 < 0.0 || f1 < 0.0 {
            let t = f0 / (f0 - f1);
            if f0 < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        } else if !closed && f0 <= 0.0 && f1 <= 0.0 {
            return None;
        }
        if t0 >= t1 {
            return None;
        }
    }
    Some((t0, t1))
}

/// `intervals` less `[t0, t1]`.
fn subtract(intervals: &[(f64, f64)], t0: f64, t1: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(intervals.len() + 1);
    for &(a, b) in intervals {
        if t1 <= a || t0 >= b {
            out.push((a, b));
            continue;
        }
        if t0 > a {
            out.push((a, t0));
        }
        if t1 < b {
            out.push((t1, b));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    #[cfg(not(feature = "rerun"))]
    use crate::record::RecordError;
    use crate::spec::Coord;

    fn slot(points: Vec<Vec<f64>>, tubes: Vec<(usize, usize)>, corners: CornerStyle) -> SlotDef {
        let text = "(coords: [X, Y], clearance_m: 0.1, points: [[0.0, 0.0]], tubes: [])";
        let mut s: SlotDef = ron::from_str(text).unwrap();
        s.coords = vec![Coord::X, Coord::Y];
        s.points = points;
        s.tubes = tubes;
        s.corners = corners;
        s
    }

    fn length(segs: &[[[f64; 2]; 2]]) -> f64 {
        segs.iter()
            .map(|[a, b]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
            .sum()
    }

    #[test]
    fn one_square_tube_is_its_rectangle() {
        // 1 m long, clearance 0.1: a 1.2 × 0.2 rectangle, perimeter 2.8 m.
        let s = slot(
            vec![vec![0.0, 0.0], vec![1.0, 0.0]],
            vec![(0, 1)],
            CornerStyle::Square,
        );
        let w = wall_outline(&s);
        assert_eq!(w.len(), 4);
        assert!((length(&w) - 2.8).abs() < 1e-9, "{}", length(&w));
    }

    #[test]
    fn an_l_of_two_tubes_is_outlined_once() {
        // Union of [-0.1, 1.1] × [-0.1, 0.1] and [0.9, 1.1] × [-0.1, 1.1]: an L whose
        // bounding box is 1.2 × 1.2, so its perimeter is 4.8 m; shared borders count once.
        let s = slot(
            vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 1.0]],
            vec![(0, 1), (1, 2)],
            CornerStyle::Square,
        );
        let w = wall_outline(&s);
        assert!((length(&w) - 4.8).abs() < 1e-9, "{}", length(&w));
        // No piece lies inside the free region.
        for [a, b] in &w {
            let m = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            let inside1 = m[0] > -0.1 + 1e-9 && m[0] < 1.1 - 1e-9 && m[1].abs() < 0.1 - 1e-9;
            let inside2 =
                (m[0] - 1.0).abs() < 0.1 - 1e-9 && m[1] > -0.1 + 1e-9 && m[1] < 1.1 - 1e-9;
            assert!(!inside1 && !inside2, "{m:?}");
        }
    }

    #[test]
    fn a_round_tube_is_a_capsule() {
        // Two straight sides of 1 m and a full circle of radius 0.1 (as a 16-gon).
        let s = slot(
            vec![vec![0.0, 0.0], vec![1.0, 0.0]],
            vec![(0, 1)],
            CornerStyle::Round,
        );
        let l = length(&wall_outline(&s));
        let polygon_circle = 16.0 * 2.0 * 0.1 * (std::f64::consts::PI / 16.0).sin();
        assert!((l - (2.0 + polygon_circle)).abs() < 1e-9, "{l}");
    }

    #[test]
    fn the_maze_outline_is_closed() {
        let (world, _) = crate::world::resolve_world("maze").unwrap();
        let crate::world::schema::MechanismDef::Slot(s) = &world.mechanism else {
            panic!("maze is a slot")
        };
        let w = wall_outline(s);
        // Every end point is shared by an even number of segment ends (a closed outline).
        let key = |p: [f64; 2]| ((p[0] * 1e6).round() as i64, (p[1] * 1e6).round() as i64);
        let mut count = std::collections::BTreeMap::new();
        for [a, b] in &w {
            *count.entry(key(*a)).or_insert(0) += 1;
            *count.entry(key(*b)).or_insert(0) += 1;
        }
        let odd: Vec<_> = count.iter().filter(|(_, n)| **n % 2 == 1).collect();
        assert!(odd.is_empty(), "open ends at {odd:?}");
        assert!(!w.is_empty());
    }

    #[test]
    fn slot_points_land_on_their_world_axes() {
        let mut s = slot(vec![vec![0.0, 0.0]], vec![], CornerStyle::Square);
        assert_eq!(
            slot_point_in_world(&s, &[9.0, 9.0, 0.5], [0.1, 0.2]),
            [0.1, 0.2, 0.5]
        );
        s.coords = vec![Coord::Z, Coord::RotZ];
        // z from the slot; the rotation as arc length on x, the first free axis.
        assert_eq!(
            slot_point_in_world(&s, &[9.0, 8.0, 0.5], [0.25, 0.5]),
            [0.5, 8.0, 0.25]
        );
    }

    #[cfg(not(feature = "rerun"))]
    #[test]
    fn without_the_feature_the_recorder_says_how_to_get_it() {
        let e = RerunRecorder::create(std::path::Path::new("run.rrd"), "contex").unwrap_err();
        let text = e.to_string();
        assert!(matches!(e, RecordError::Unsupported(_)), "{e:?}");
        assert!(
            text.starts_with("run.rrd: ") && text.contains("--features rerun"),
            "{text}"
        );
    }

    #[test]
    fn node_colours_follow_fig_1() {
        assert_eq!(kind_rgb(NodeKind::Start), [255, 255, 0]);
        assert_eq!(kind_rgb(NodeKind::Target), [0, 128, 0]);
        assert_eq!(kind_rgb(NodeKind::Degree0), [190, 190, 190]);
    }
}
