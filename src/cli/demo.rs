//! `contex demo`: demonstrations from MCAP. `import` reads a pose stream (Foxglove
//! `PoseInFrame` JSON or ROS 2 `PoseStamped` CDR) and fits a Cartesian DMP to it; `replay`
//! executes a DMP through an impedance controller in a simulated world.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use serde::Serialize;

use contex::control::{impedance_wrench, FsFrame, ImpedanceConfig, ImpedanceGains};
use contex::dmp::{rms_errors, CartesianDmp, DmpConfig};
use contex::record::{read_pose_stream, PoseStreamEncoding, MAX_DEMO_DURATION_S};
use contex::world::{resolve_world, Plant, Sim};

use super::output::{json, print, write_atomic, written_and_next, Next};

#[derive(Debug, Subcommand)]
pub enum DemoCommand {
    /// Fit a Cartesian DMP to a pose stream in an MCAP file (foxglove.PoseInFrame JSON or
    /// ROS 2 geometry_msgs/msg/PoseStamped CDR).
    Import(ImportArgs),
    /// Execute a DMP (from `demo import` or `dmp fit`) in a world through an impedance
    /// controller, from the world's start, and report where it ended.
    Replay(ReplayArgs),
}

#[derive(Debug, Args)]
pub struct ImportArgs {
    /// The MCAP file.
    file: PathBuf,
    /// The topic with the poses.
    #[arg(long, short)]
    topic: String,
    /// Write the DMP as RON (the format of `contex dmp fit -o`).
    #[arg(short, long, value_name = "DEMO.ron")]
    output: Option<PathBuf>,
    /// Gaussian basis functions per dimension.
    #[arg(long, default_value_t = 50)]
    basis: usize,
    /// Print machine-readable JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The DMP (RON).
    dmp: PathBuf,
    /// A built-in world name or a world file.
    world: String,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Robot time after the DMP's duration τ to let the robot settle, in s.
    #[arg(long, default_value_t = 1.0, value_name = "S")]
    settle: f64,
    /// Print machine-readable JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct ImportSummary {
    file: String,
    topic: String,
    schema: String,
    encoding: &'static str,
    frame_id: String,
    samples: usize,
    dropped_duplicate_times: usize,
    duration_s: f64,
    basis: usize,
    rms_position_m: f64,
    rms_angle_rad: f64,
    start_m: [f64; 3],
    goal_m: [f64; 3],
}

#[derive(Serialize)]
struct ReplaySummary {
    world: String,
    tau_s: f64,
    robot_time_s: f64,
    final_position_m: [f64; 3],
    goal_position_m: [f64; 3],
    distance_to_goal_m: f64,
    angle_to_goal_rad: f64,
    max_tracking_error_m: f64,
    max_contact_force_n: f64,
    goal_reached: bool,
}

pub fn run(cmd: DemoCommand) -> Result<()> {
    match cmd {
        DemoCommand::Import(a) => import(a),
        DemoCommand::Replay(a) => replay(a),
    }
}

fn import(a: ImportArgs) -> Result<()> {
    let name = a.file.display().to_string();
    let bytes = std::fs::read(&a.file).with_context(|| format!("cannot read {name}"))?;
    let stream = read_pose_stream(&bytes, &a.topic).with_context(|| name.clone())?;
    let demo = &stream.trajectory;
    let dmp = CartesianDmp::fit(demo, &DmpConfig::with_basis(a.basis))
        .with_context(|| format!("{name}: fitting topic `{}`", a.topic))?;
    let dt = demo.duration_s() / (demo.len().max(2) - 1) as f64;
    let rollout = dmp.rollout(dt, demo.duration_s())?;
    let err = rms_errors(demo, &rollout)?;
    if let Some(path) = &a.output {
        let ron = ron::ser::to_string_pretty(&dmp, ron::ser::PrettyConfig::default())
            .context("cannot serialise the DMP")?;
        write_atomic(path, ron.as_bytes())?;
    }
    let p = |v: &contex::math::Vec3| [v.x, v.y, v.z];
    let s = ImportSummary {
        file: name.clone(),
        topic: stream.topic.clone(),
        schema: stream.schema.clone(),
        encoding: match stream.encoding {
            PoseStreamEncoding::FoxglovePoseInFrameJson => "json",
            PoseStreamEncoding::Ros2PoseStampedCdr => "cdr",
            _ => "other",
        },
        frame_id: stream.frame_id.clone(),
        samples: demo.len(),
        dropped_duplicate_times: stream.dropped,
        duration_s: demo.duration_s(),
        basis: a.basis,
        rms_position_m: err.rms_position_m,
        rms_angle_rad: err.rms_angle_rad,
        start_m: p(&dmp.start().position_m),
        goal_m: p(&dmp.goal().position_m),
    };
    let then = match &a.output {
        Some(p) => vec![Next::new(
            format!("contex demo replay {} WORLD", p.display()),
            "execute the DMP in a world through the impedance controller",
        )],
        None => Vec::new(),
    };
    let guide = written_and_next(&a.output, then);
    if a.json {
        print(&json(&s)?);
        eprint!("{guide}");
    } else {
        let mut text = format!(
            "{name} {}: {} poses of {} ({}, frame `{}`) over {:.3} s; DMP with {} basis functions reproduces it to {:.3e} m, {:.3e} rad RMS\n",
            s.topic, s.samples, s.schema, s.encoding, s.frame_id, s.duration_s, s.basis, s.rms_position_m, s.rms_angle_rad
        );
        if s.dropped_duplicate_times > 0 {
            text.push_str(&format!(
                "dropped {} message(s) with a repeated time\n",
                s.dropped_duplicate_times
            ));
        }
        text.push_str(&guide);
        print(&text);
    }
    Ok(())
}

/// Isotropic gains: the paper's tangent stiffness (2000 N/m, 60 Nm/rad) in every direction,
/// with Eq. 9 damping, so the robot tracks the DMP and yields to walls only through its
/// compliance.
fn replay_gains() -> ImpedanceGains {
    let c = ImpedanceConfig::default();
    ImpedanceGains::isotropic(
        c.stiffness_n_per_m.x,
        c.desired_inertia_n_per_m.x,
        c.stiffness_nm_per_rad.x,
        c.desired_inertia_nm_per_rad.x,
    )
}

fn replay(a: ReplayArgs) -> Result<()> {
    let name = a.dmp.display().to_string();
    let text = std::fs::read_to_string(&a.dmp).with_context(|| format!("cannot read {name}"))?;
    let dmp: CartesianDmp = ron::from_str(&text).map_err(|e| {
        anyhow::anyhow!(
            "{name}:{}:{}: {} (expected a DMP written by `contex demo import` or `contex dmp fit`)",
            e.position.line,
            e.position.col,
            e.code
        )
    })?;
    if !(a.settle.is_finite() && (0.0..=MAX_DEMO_DURATION_S).contains(&a.settle)) {
        anyhow::bail!(
            "--settle {}: expected a time from 0 to {MAX_DEMO_DURATION_S} s",
            a.settle
        );
    }
    // A replay runs for τ of robot time; a DMP fitted to a stream with a wrong stamp can have
    // a τ of years.
    if dmp.tau_secs() > MAX_DEMO_DURATION_S {
        anyhow::bail!(
            "{name}: field `tau_secs`: is {} s (expected a DMP of at most {MAX_DEMO_DURATION_S} s to replay)",
            dmp.tau_secs()
        );
    }
    let (world, _) = resolve_world(&a.world)?;
    let mut sim = Sim::new(&world, a.seed);
    let mut m = sim.reset()?;
    let dt = sim.control_period_s();
    // The DMP starts where the robot is and ends at its own goal.
    let mut state = dmp.state_at(&m.pose);
    let gains = replay_gains();
    let frame = FsFrame::default();
    let steps = ((dmp.tau_secs() + a.settle) / dt).ceil() as u64;
    let (mut max_err, mut max_force, mut goal_reached) = (0.0f64, 0.0f64, m.goal_reached);
    for _ in 0..steps {
        dmp.step(&mut state, dt, 1.0);
        let desired = state.pose();
        max_err = max_err.max((desired.position_m - m.pose.position_m).norm());
        let w = impedance_wrench(&frame, &frame, &gains, &m.pose, &m.twist, &desired);
        m = sim
            .step(&w)
            .with_context(|| format!("replaying {name} in `{}`", world.name))?;
        max_force = max_force.max(m.wrench.force_n.norm());
        goal_reached |= m.goal_reached;
    }
    let goal = dmp.goal();
    let p = m.pose.position_m;
    let s = ReplaySummary {
        world: world.name.clone(),
        tau_s: dmp.tau_secs(),
        robot_time_s: m.time_s,
        final_position_m: [p.x, p.y, p.z],
        goal_position_m: [goal.position_m.x, goal.position_m.y, goal.position_m.z],
        distance_to_goal_m: (p - goal.position_m).norm(),
        angle_to_goal_rad: m.pose.orientation.angle_to(&goal.orientation),
        max_tracking_error_m: max_err,
        max_contact_force_n: max_force,
        goal_reached,
    };
    if a.json {
        print(&json(&s)?);
    } else {
        print(&format!(
            "{name} in {}: ended at ({:.4}, {:.4}, {:.4}) m after {:.3} s, {:.4} m and {:.4} rad from the DMP's goal; largest tracking error {:.4} m, largest contact force {:.2} N; world goal {}\n",
            s.world, p.x, p.y, p.z, s.robot_time_s, s.distance_to_goal_m, s.angle_to_goal_rad, s.max_tracking_error_m, s.max_contact_force_n,
            if s.goal_reached { "reached" } else { "not reached" }
        ));
    }
    Ok(())
}
