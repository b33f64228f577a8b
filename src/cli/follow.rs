//! `contex follow`: one constraint-space-following pass from the world's start.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use serde::Serialize;

use contex::control::{CsfConfig, PathSample};
use contex::math::Vec3;
use contex::record::{Feed, Recorder};
use contex::spec::{Direction, Probe};
use contex::world::schema::WorldDef;
use contex::world::{resolve_world, Sim};

use super::output::{json, print, write_atomic, written_and_next, Next};
use super::record::RecordArgs;

#[derive(Debug, Args)]
pub struct FollowArgs {
    /// A built-in world name (see `contex world list`) or a path to a world file.
    world: String,
    /// Search direction in which motion starts: +x, -x, +y, -y, +z, -z, +rx … -rz.
    #[arg(long, short, allow_hyphen_values = true)]
    direction: Direction,
    /// Probing wrench while following: +n, -n, +b, -b, none, or a world direction such as -z.
    #[arg(long, short, default_value = "none", allow_hyphen_values = true)]
    probe: Probe,
    /// Start here instead of at the world's start (slot worlds), in m.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    from: Option<String>,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Longest pass, in s of robot time.
    #[arg(long, default_value_t = 60.0, value_name = "S")]
    time_limit: f64,
    /// Write the sampled path (time, pose, wrenches, FS frame, set-point) as CSV.
    #[arg(short, long, value_name = "FILE.csv")]
    output: Option<PathBuf>,
    /// Print machine-readable JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    record: RecordArgs,
}

/// The CSF configuration a world suggests ([`contex::graph::csf_config_for_world`]).
pub fn csf_config_for(world: &WorldDef) -> CsfConfig {
    contex::graph::csf_config_for_world(world)
}

fn parse_point(s: &str) -> Result<Vec3> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .ok()
        .filter(|v: &Vec<f64>| v.len() == 3 && v.iter().all(|x| x.is_finite()))
        .with_context(|| format!("--from `{s}`: expected three numbers X,Y,Z in m"))?;
    Ok(Vec3::new(v[0], v[1], v[2]))
}

#[derive(Serialize)]
struct FollowSummary {
    world: String,
    direction: String,
    probe: String,
    reason: String,
    final_position_m: [f64; 3],
    distance_m: f64,
    rotation_rad: f64,
    robot_time_s: f64,
    samples: usize,
}

/// The CSV header of a sampled path.
pub const PATH_CSV_HEADER: &str = "t,x,y,z,qw,qx,qy,qz,fx,fy,fz,mx,my,mz,cfx,cfy,cfz,cmx,cmy,cmz,pfx,pfy,pfz,tx,ty,tz,nx,ny,nz,bx,by,bz,sx,sy,sz";

/// A sampled path as CSV with a header line; fixed precision so that equal paths give equal
/// bytes.
pub fn path_csv(path: &[PathSample]) -> String {
    let mut s = String::with_capacity(64 + path.len() * 400);
    s.push_str(PATH_CSV_HEADER);
    s.push('\n');
    for p in path {
        let q = p.pose.orientation.quaternion();
        let mut vals: Vec<f64> = vec![p.time_s];
        vals.extend(p.pose.position_m.iter());
        vals.extend([q.w, q.i, q.j, q.k]);
        for v in [
            p.wrench.force_n,
            p.wrench.torque_nm,
            p.command.force_n,
            p.command.torque_nm,
            p.probe.force_n,
            p.frame.t,
            p.frame.n,
            p.frame.b,
            p.setpoint.position_m,
        ] {
            vals.extend(v.iter());
        }
        for (i, v) in vals.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            let _ = write!(s, "{v:.9}");
        }
        s.push('\n');
    }
    s
}

pub fn run(a: FollowArgs) -> Result<()> {
    let (world, _origin) = resolve_world(&a.world)?;
    let mut sim = Sim::new(&world, a.seed);
    if let Some(from) = &a.from {
        sim.set_start_position(parse_point(from)?);
    }
    let mut cfg = csf_config_for(&world);
    cfg.stop.max_pass_time_s = a.time_limit;
    let mut path = Vec::with_capacity(4096);
    let mut sinks = a.record.open()?;
    sinks.world(&world);
    let mut feed = Feed::new(&mut sinks);
    let out = feed
        .follow(&mut sim, a.direction, a.probe, &cfg, &mut (), &mut path)
        .with_context(|| {
            format!(
                "following {} from the start of `{}`",
                a.direction, world.name
            )
        })?;
    sinks.close()?;
    if let Some(file) = &a.output {
        write_atomic(file, path_csv(&path).as_bytes())?;
    }
    let p = out.final_pose.position_m;
    let summary = FollowSummary {
        world: world.name.clone(),
        direction: a.direction.to_string(),
        probe: a.probe.to_string(),
        reason: format!("{:?}", out.reason),
        final_position_m: [p.x, p.y, p.z],
        distance_m: out.distance_m,
        rotation_rad: out.rotation_rad,
        robot_time_s: out.robot_time_s,
        samples: out.samples,
    };
    let then = match &a.output {
        Some(p) => vec![Next::new(
            format!(
                "contex dmp fit {} -o {}",
                p.display(),
                p.with_extension("dmp.ron").display()
            ),
            "a Cartesian DMP of the pass (the CSV is a demonstration)",
        )],
        None => Vec::new(),
    };
    let guide = written_and_next(a.output.iter().chain(a.record.files()), then);
    if a.json {
        print(&json(&summary)?);
        eprint!("{guide}");
    } else {
        let why = match summary.reason.as_str() {
            "NotPossible" => "motion not possible",
            "Stalled" => "motion cannot continue",
            "Goal" => "goal reached",
            "TimeLimit" => "time limit",
            _ => "stopped",
        };
        let mut s = format!(
            "{} {} probe {}: stopped ({why}) at ({:.4}, {:.4}, {:.4}) m after {:.4} m",
            world.name, summary.direction, summary.probe, p.x, p.y, p.z, out.distance_m
        );
        if out.rotation_rad > 0.0 {
            let _ = write!(s, " and {:.4} rad", out.rotation_rad);
        }
        let _ = writeln!(
            s,
            " in {:.3} s of robot time ({} samples)",
            out.robot_time_s, out.samples
        );
        s.push_str(&guide);
        print(&s);
    }
    Ok(())
}
