//! The simulator's and the controller's numbers pinned bit for bit: every measurement of a
//! long controlled run in each kind of world (planar mazes with wall contact, a slot with a
//! rotational coordinate, joint chains with gates and detents) hashed into one FNV-1a value.
//! A speed-up of the step must leave these unchanged; one that changes them changes what
//! discovery finds and must say why. Where a change is meant, run with `CONTEX_PRINT=1` to see
//! the new values.

use contex::control::CsfController;
use contex::graph::csf_config_for_world;
use contex::math::{Vec3, Wrench};
use contex::world::schema::WorldDef;
use contex::world::{generate_maze, resolve_world, MazeSpec, Measurement, Plant, Sim};

struct Fnv(u64);

impl Fnv {
    fn add(&mut self, x: f64) {
        for b in x.to_bits().to_le_bytes() {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }

    fn measurement(&mut self, m: &Measurement) {
        let p = &m.pose;
        for v in [
            p.position_m,
            m.twist.linear_m_per_s,
            m.twist.angular_rad_per_s,
        ] {
            v.iter().for_each(|&x| self.add(x));
        }
        p.orientation.coords.iter().for_each(|&x| self.add(x));
        for v in [m.wrench.force_n, m.wrench.torque_nm] {
            v.iter().for_each(|&x| self.add(x));
        }
        self.add(f64::from(u8::from(m.goal_reached)));
    }
}

/// The CSF controller of the world's explore hints along `direction` with `probe`, for
/// `steps` control periods, restarting after a stall every 4000 steps with the next of the
/// world's search directions.
fn csf_run(def: &WorldDef, seed: u64, steps: u32) -> u64 {
    let mut sim = Sim::new(def, seed);
    let cfg = csf_config_for_world(def);
    let mut ctl = CsfController::new(&cfg, sim.control_period_s()).unwrap();
    let dirs = &def.explore.directions;
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    let mut m = sim.measurement();
    for k in 0..steps {
        if k % 4000 == 0 {
            let d = dirs[(k / 4000) as usize % dirs.len()];
            ctl.reset(&m, d).unwrap();
            let probe = def.explore.probes[(k / 4000) as usize % def.explore.probes.len()];
            ctl.set_probe(probe);
            ctl.begin_following();
        }
        let w = ctl.command(&m);
        match sim.step(&w) {
            Ok(next) => m = next,
            Err(e) => panic!("{} diverged at step {k}: {e}", def.name),
        }
        h.measurement(&m);
    }
    h.0
}

/// A slowly turning push of `force_n` N and `torque_nm` N m for `steps` control periods.
fn push_run(def: &WorldDef, seed: u64, steps: u32, force_n: f64, torque_nm: f64) -> u64 {
    let mut sim = Sim::new(def, seed);
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    for k in 0..steps {
        let a = f64::from(k) * 1e-3;
        let w = Wrench {
            force_n: Vec3::new(a.cos(), (0.7 * a).sin(), (0.3 * a).sin()) * force_n,
            torque_nm: Vec3::new((0.5 * a).sin(), (0.2 * a).cos(), (0.9 * a).sin()) * torque_nm,
        };
        match sim.step(&w) {
            Ok(m) => h.measurement(&m),
            Err(_) => {
                sim.reset().unwrap();
            }
        }
    }
    h.0
}

/// Compare every run's hash with its pinned value, all printed first with `CONTEX_PRINT=1`.
fn check(runs: &[(&str, u64, u64)]) {
    if std::env::var_os("CONTEX_PRINT").is_some() {
        for (name, got, _) in runs {
            eprintln!("{name}: {got:#018x}");
        }
    }
    for &(name, got, expected) in runs {
        assert_eq!(
            got, expected,
            "{name}: the step's numbers changed ({got:#018x})"
        );
    }
}

#[test]
fn controlled_runs_give_the_same_bits() {
    let mut runs = Vec::new();
    for (name, expected) in [
        ("maze", 0x249d_aeb3_110c_5a40_u64),
        ("maze10x10", 0xf2d9_3446_9f14_a31a),
        ("maze-locked", 0x249d_aeb3_110c_5a40),
        ("bayonet", 0x79cc_c45e_9974_2366),
        ("gearbox", 0x6bb9_423b_92cc_6986),
    ] {
        let (def, _) = resolve_world(name).unwrap();
        runs.push((name, csf_run(&def, 3, 20_000), expected));
    }
    let big = generate_maze(&MazeSpec {
        cols: 30,
        rows: 30,
        seed: 2,
        ..MazeSpec::default()
    })
    .unwrap();
    runs.push(("maze30x30", csf_run(&big, 5, 20_000), 0xaeee_5e52_71f3_93aa));
    check(&runs);
}

#[test]
fn pushed_runs_give_the_same_bits() {
    let mut runs = Vec::new();
    for (name, force_n, torque_nm, expected) in [
        ("door", 20.0, 1.0, 0x50a7_3644_8d52_c207_u64),
        ("lever-door", 20.0, 1.0, 0xf046_de28_957a_46cd),
        ("maze", 8.0, 0.1, 0x5c2a_ff22_9b07_8de6),
    ] {
        let (def, _) = resolve_world(name).unwrap();
        runs.push((
            name,
            push_run(&def, 9, 20_000, force_n, torque_nm),
            expected,
        ));
    }
    check(&runs);
}
