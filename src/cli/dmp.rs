//! `contex dmp fit`: fit a Cartesian DMP to a recorded pose CSV and report how well it
//! reproduces it.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use serde::Serialize;

use contex::dmp::{rms_errors, CartesianDmp, DmpConfig, PoseTrajectory};

use super::output::{json, print, write_atomic, written_and_next, Next};

#[derive(Debug, Subcommand)]
pub enum DmpCommand {
    /// Fit a DMP to a pose CSV: a header line whose first columns are t,x,y,z,qw,qx,qy,qz
    /// (further columns are ignored, so `contex follow -o` writes a demonstration).
    Fit(FitArgs),
}

#[derive(Debug, Args)]
pub struct FitArgs {
    /// The demonstration.
    demo: PathBuf,
    /// Gaussian basis functions per dimension.
    #[arg(long, default_value_t = 50)]
    basis: usize,
    /// Write the DMP parameters a = {w, g, τ} as RON.
    #[arg(short, long, value_name = "FILE.ron")]
    output: Option<PathBuf>,
    /// Write the roll-out at the demonstration's sample period as CSV.
    #[arg(long, value_name = "FILE.csv")]
    rollout: Option<PathBuf>,
    /// Print machine-readable JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct FitSummary {
    samples: usize,
    basis: usize,
    fit_ms: f64,
    rollout_ms: f64,
    rms_position_m: f64,
    rms_angle_rad: f64,
    max_position_m: f64,
    max_angle_rad: f64,
}

pub fn run(cmd: DmpCommand) -> Result<()> {
    let DmpCommand::Fit(a) = cmd;
    let name = a.demo.display().to_string();
    let text = std::fs::read_to_string(&a.demo).with_context(|| format!("cannot read {name}"))?;
    let demo = PoseTrajectory::parse_csv(&text).with_context(|| name.clone())?;
    let config = DmpConfig::with_basis(a.basis);
    let t0 = Instant::now();
    let dmp = CartesianDmp::fit(&demo, &config).with_context(|| format!("fitting {name}"))?;
    let fit_ms = t0.elapsed().as_secs_f64() * 1e3;
    let dt = demo.duration_s() / (demo.len().max(2) - 1) as f64;
    let t1 = Instant::now();
    let rollout = dmp.rollout(dt, demo.duration_s())?;
    let rollout_ms = t1.elapsed().as_secs_f64() * 1e3;
    let err = rms_errors(&demo, &rollout)?;
    if let Some(path) = &a.output {
        let ron = ron::ser::to_string_pretty(&dmp, ron::ser::PrettyConfig::default())
            .context("cannot serialise the DMP")?;
        write_atomic(path, ron.as_bytes())?;
    }
    if let Some(path) = &a.rollout {
        write_atomic(path, rollout.to_csv().as_bytes())?;
    }
    let s = FitSummary {
        samples: demo.len(),
        basis: a.basis,
        fit_ms,
        rollout_ms,
        rms_position_m: err.rms_position_m,
        rms_angle_rad: err.rms_angle_rad,
        max_position_m: err.max_position_m,
        max_angle_rad: err.max_angle_rad,
    };
    let then = match &a.output {
        Some(p) => vec![Next::new(
            format!("contex demo replay {} WORLD", p.display()),
            "execute the DMP in a world through the impedance controller",
        )],
        None => Vec::new(),
    };
    let guide = written_and_next([&a.output, &a.rollout].into_iter().flatten(), then);
    if a.json {
        print(&json(&s)?);
        eprint!("{guide}");
    } else {
        print(&(format!(
            "{name}: {} samples, {} basis functions\nfit      {:.3} ms\nroll-out {:.3} ms\nRMS error {:.3e} m, {:.3e} rad (max {:.3e} m, {:.3e} rad)\n",
            s.samples, s.basis, s.fit_ms, s.rollout_ms, s.rms_position_m, s.rms_angle_rad, s.max_position_m, s.max_angle_rad
        ) + &guide));
    }
    Ok(())
}
