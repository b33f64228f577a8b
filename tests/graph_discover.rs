//! Discovery (Simonič 2024, Algorithm 1) on the simulated worlds against their ground truth:
//! the discovered task graph has the truth's nodes (matched by position), kinds and adjacency.

use std::collections::BTreeSet;

use proptest::prelude::*;

use contex::dmp::DmpConfig;
use contex::graph::{
    assert_task_graph_consistent, Discoverer, DiscoveryConfig, TaskGraph, WorldHash, WorldId,
};
use contex::world::schema::WorldDef;
use contex::world::truth::ground_truth;
use contex::world::{generate_maze, resolve_world, MazeSpec, Sim};

fn config_for(world: &WorldDef) -> DiscoveryConfig {
    DiscoveryConfig::for_world(world)
}

/// Discover `world` and compare with its ground truth; `Err` says what differs.
/// Discover `world` with `cfg` at sensor-noise `seed`, and its task graph (10 basis
/// functions), checked for consistency; `Err` if discovery or fitting failed.
fn discover_graph(
    world: &WorldDef,
    cfg: DiscoveryConfig,
    seed: u64,
) -> Result<(contex::graph::Discovery, TaskGraph), String> {
    let mut sim = Sim::new(world, seed);
    let d = Discoverer::new(cfg)
        .unwrap()
        .run(&mut sim)
        .map_err(|e| e.to_string())?;
    let id = WorldId {
        name: world.name.clone(),
        hash: WorldHash::of_ron_text(""),
    };
    let g = d
        .to_task_graph(id, &DmpConfig::with_basis(10), false)
        .map_err(|e| e.to_string())?;
    assert_task_graph_consistent(&g);
    Ok((d, g))
}

fn discover_and_compare(world: &WorldDef, seed: u64) -> Result<(usize, f64), String> {
    discover_and_compare_with(world, config_for(world), seed)
        .map(|d| (d.stats.passes, d.stats.robot_time_s))
}

/// The tour's configuration for `world`.
fn tour_config(world: &WorldDef) -> DiscoveryConfig {
    DiscoveryConfig {
        strategy: contex::graph::Strategy::Tour,
        ..config_for(world)
    }
}

/// Discover `world` with `cfg` and compare with its ground truth.
fn discover_and_compare_with(
    world: &WorldDef,
    cfg: DiscoveryConfig,
    seed: u64,
) -> Result<contex::graph::Discovery, String> {
    let (d, g) = discover_graph(world, cfg, seed)?;
    let truth = ground_truth(world);
    let tol = world.explore.node_tolerance_m;
    let s = g.summary();
    // Match every discovered node to exactly one truth node and back.
    let dist = |a: [f64; 3], b: [f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let mut map = std::collections::BTreeMap::new();
    for n in &s.nodes {
        let near: Vec<usize> = (0..truth.nodes.len())
            .filter(|&t| dist(truth.nodes[t].position_m, n.position_m) < tol)
            .collect();
        match near.as_slice() {
            [t] => {
                if truth.nodes[*t].kind != n.kind {
                    return Err(format!(
                        "node at {:?} is {:?}, truth says {:?}",
                        n.position_m, n.kind, truth.nodes[*t].kind
                    ));
                }
                if map.insert(n.id, *t).is_some() {
                    return Err(format!("node {} matched twice", n.id));
                }
            }
            _ => {
                return Err(format!(
                    "discovered node at {:?} matches truth nodes {near:?}",
                    n.position_m
                ))
            }
        }
    }
    let matched: BTreeSet<usize> = map.values().copied().collect();
    if matched.len() != truth.nodes.len() || map.len() != s.nodes.len() {
        let missing: Vec<_> = (0..truth.nodes.len())
            .filter(|t| !matched.contains(t))
            .map(|t| truth.nodes[t].position_m)
            .collect();
        return Err(format!(
            "{} discovered nodes for {} truth nodes; missing {missing:?}",
            s.nodes.len(),
            truth.nodes.len()
        ));
    }
    let found: BTreeSet<(usize, usize)> =
        s.edges.iter().map(|e| (map[&e.from], map[&e.to])).collect();
    let expected: BTreeSet<(usize, usize)> = truth.edges.iter().map(|e| (e.from, e.to)).collect();
    if found != expected {
        return Err(format!(
            "edges differ: extra {:?}, missing {:?}",
            found.difference(&expected).collect::<Vec<_>>(),
            expected.difference(&found).collect::<Vec<_>>()
        ));
    }
    Ok(d)
}

/// The robot time of one hand-on-wall tour of a slot world at the controller's speed: every
/// corridor of the ground truth travelled once each way.
fn tour_bound_s(world: &WorldDef) -> f64 {
    let metres: f64 = ground_truth(world).edges.iter().map(|e| e.length_m).sum();
    metres / DiscoveryConfig::default().csf.setpoint.speed_m_per_s
}

/// The tour (Algorithm 1 as iterations) finds the built-in maze exactly in one iteration, a
/// hand on the wall all the way round, in less robot time than two such tours.
#[test]
fn the_tour_finds_the_built_in_maze_in_one_iteration() {
    let (world, _) = resolve_world("maze").unwrap();
    let bound = tour_bound_s(&world);
    for seed in [0, 1, 2] {
        let d = discover_and_compare_with(&world, tour_config(&world), seed)
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert_eq!(d.stats.iterations, 1, "seed {seed}");
        assert!(
            d.stats.robot_time_s < 2.0 * bound,
            "seed {seed}: {:.1} s against a tour of {bound:.1} s",
            d.stats.robot_time_s
        );
    }
}

/// The tour's thresholds scale with the play it measures: the built-in maze is found exactly
/// with one and a half and two and a half times its clearance as well.
#[test]
fn the_tour_finds_the_built_in_maze_with_more_play() {
    let (mut world, _) = resolve_world("maze").unwrap();
    for clearance in [0.003, 0.005] {
        if let contex::world::schema::MechanismDef::Slot(slot) = &mut world.mechanism {
            slot.clearance_m = clearance;
        }
        for seed in [0, 1] {
            let d = discover_and_compare_with(&world, tour_config(&world), seed)
                .unwrap_or_else(|e| panic!("clearance {clearance} m, seed {seed}: {e}"));
            assert!(d.stats.play_m > 2.0 * clearance, "{}", d.stats.play_m);
        }
    }
}

/// With wall friction 0.3 a pass stalls at every corner instead of sliding round it, often in
/// the mouth of the corridor it turned from; the stall's node probes every way at rest, the
/// one it arrived along included, so the corridor that goes on is not taken for a wall.
#[test]
fn the_tour_finds_the_built_in_maze_with_sticky_walls() {
    let (mut world, _) = resolve_world("maze").unwrap();
    if let contex::world::schema::MechanismDef::Slot(slot) = &mut world.mechanism {
        slot.wall.friction = 0.3;
    }
    for seed in [1, 2] {
        discover_and_compare_with(&world, tour_config(&world), seed)
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
    }
}

/// The tour's tolerances follow the play it measures, so a groove wider than the built-in
/// maze's 2 mm clearance (a play of 2.3 and 4.5 times as much) is found as exactly: where a
/// pass left or met an earlier path, and where it turned, lie farther from the crossing of
/// the corridors, and a pass that runs on past the end of an earlier one is no junction.
#[test]
fn the_tour_finds_the_built_in_maze_in_wider_grooves() {
    for clearance in [0.003, 0.005] {
        let (mut world, _) = resolve_world("maze").unwrap();
        if let contex::world::schema::MechanismDef::Slot(slot) = &mut world.mechanism {
            slot.clearance_m = clearance;
        }
        for seed in 0..6 {
            discover_and_compare_with(&world, tour_config(&world), seed)
                .unwrap_or_else(|e| panic!("clearance {clearance} m, seed {seed}: {e}"));
        }
    }
}

/// A groove wider than the play the tour guesses before it has measured one: the probes at
/// rest at the start reach far enough to meet its walls, and the play measured is the free
/// width between them (twice the clearance, plus the walls' give under the probing force).
#[test]
fn the_tour_measures_a_play_wider_than_its_guess() {
    let clearance = 0.010;
    let (mut world, _) = resolve_world("maze").unwrap();
    if let contex::world::schema::MechanismDef::Slot(slot) = &mut world.mechanism {
        slot.clearance_m = clearance;
    }
    let cfg = tour_config(&world);
    let guess = cfg.rules.initial_play_per_start_progress * cfg.csf.stop.start_progress_m;
    assert!(guess < clearance, "the guess {guess} m must be too small");
    for seed in 0..3 {
        let mut sim = Sim::new(&world, seed);
        let (d, _) = Discoverer::new(cfg.clone())
            .unwrap()
            .run_keeping(&mut sim, &mut ());
        let play = d.stats.play_m;
        assert!(
            play > 2.0 * clearance && play < 2.2 * clearance,
            "seed {seed}: play {play} m for a clearance of {clearance} m"
        );
    }
}

/// A square loop whose start and goal are corners: no two opposite walls at the start, so
/// the tour measures the play in the first corridor, and the goal's node is centred on the
/// walls its probes meet, so the corridor down from it opens.
#[test]
fn a_square_loop_with_corner_start_and_goal_is_discovered_exactly() {
    let world = generate_maze(&MazeSpec {
        cols: 2,
        rows: 2,
        seed: 0,
        loops: 0.5,
        ..MazeSpec::default()
    })
    .unwrap();
    assert_eq!(
        ground_truth(&world).edges.len(),
        8,
        "a loop of four corridors"
    );
    for seed in [0, 1] {
        let d = discover_and_compare_with(&world, tour_config(&world), seed)
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert!(d.stats.play_m > 0.0);
    }
}

/// Prints the robot time of stop-and-probe with `STEP` m steps (default 0.01) against the
/// tour's on the built-in maze and the generated 5x5 and 10x10 perfect mazes of seed 7,
/// with whether each result is exact.
#[test]
#[ignore = "a measurement: stop-and-probe with 10 mm steps takes minutes of wall time"]
fn stop_and_probe_against_the_tour() {
    let step = env_f64("STEP").unwrap_or(0.01);
    let maze = |cols, rows| {
        generate_maze(&MazeSpec {
            cols,
            rows,
            seed: 7,
            ..MazeSpec::default()
        })
        .unwrap()
    };
    let worlds = [
        ("maze", resolve_world("maze").unwrap().0),
        ("5x5", maze(5, 5)),
        ("10x10", maze(10, 10)),
    ];
    for (name, world) in worlds {
        let tour = discover_and_compare_with(&world, tour_config(&world), 0);
        let probe_cfg = DiscoveryConfig {
            strategy: contex::graph::Strategy::ProbeAtRest,
            probe_step_m: step,
            ..config_for(&world)
        };
        let probe = discover_and_compare_with(&world, probe_cfg, 0);
        let show = |r: &Result<contex::graph::Discovery, String>| match r {
            Ok(d) => format!("exact, {:.1} s", d.stats.robot_time_s),
            Err(e) => format!("not exact ({e})"),
        };
        let ratio = match (&tour, &probe) {
            (Ok(t), Ok(p)) => p.stats.robot_time_s / t.stats.robot_time_s,
            _ => f64::NAN,
        };
        println!(
            "{name}: tour {}; stop-and-probe ({step} m steps) {}; ratio {ratio:.1}",
            show(&tour),
            show(&probe)
        );
    }
}

/// A goal in the middle of a corridor becomes a target node there: the tour passes through
/// the goal, and its node splits the corridor in two edges each way, as the ground truth's.
#[test]
fn the_tour_makes_a_goal_in_the_middle_of_a_corridor_a_target_node() {
    let (mut world, _) = resolve_world("maze").unwrap();
    world.goal = contex::world::schema::ConditionDef::Near {
        point: vec![0.35, 0.15],
        radius_m: 0.01,
    };
    let truth = ground_truth(&world);
    assert_eq!((truth.nodes.len(), truth.edges.len()), (11, 20));
    for seed in [0, 1] {
        discover_and_compare_with(&world, tour_config(&world), seed)
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
    }
}

/// A wall-clock budget ends discovery with its own error and keeps what was found: the start
/// node at least, for either strategy.
#[test]
fn a_spent_wall_time_budget_ends_discovery_and_keeps_the_start() {
    let (world, _) = resolve_world("maze").unwrap();
    for cfg in [config_for(&world), tour_config(&world)] {
        let cfg = DiscoveryConfig {
            max_wall_time_s: Some(1e-9),
            ..cfg
        };
        let mut sim = Sim::new(&world, 0);
        let (d, e) = Discoverer::new(cfg).unwrap().run_keeping(&mut sim, &mut ());
        assert!(
            matches!(
                e,
                Some(contex::graph::DiscoveryError::WallTimeBudget { .. })
            ),
            "{e:?}"
        );
        assert!(!d.nodes.is_empty());
    }
}

/// The number in environment variable `key`, if set and a number (for the measurements).
fn env_f64(key: &str) -> Option<f64> {
    std::env::var(key).ok().and_then(|s| s.parse().ok())
}

/// The world named by `WORLD` (a built-in name or a file; `default` if unset), with a slot's
/// `CLEARANCE` and wall `FRICTION` replaced where given: for the measurements and diagnoses.
fn world_from_env(default: &str) -> WorldDef {
    let name = std::env::var("WORLD").unwrap_or(default.into());
    let (mut world, _) = resolve_world(&name).unwrap();
    let env = env_f64;
    if let contex::world::schema::MechanismDef::Slot(slot) = &mut world.mechanism {
        if let Some(c) = env("CLEARANCE") {
            slot.clearance_m = c;
        }
        if let Some(f) = env("FRICTION") {
            slot.wall.friction = f;
        }
    }
    world
}

/// Prints the tour's result on a world (`WORLD`, default the built-in maze; `SEEDS` seeds
/// from 0, default 5; a slot's `CLEARANCE` and wall `FRICTION` if given).
#[test]
#[ignore = "a measurement"]
fn tour_measure_maze() {
    let world = world_from_env("maze");
    let env = env_f64;
    let seeds = env("SEEDS").unwrap_or(5.0) as u64;
    for seed in 0..seeds {
        match discover_and_compare_with(&world, tour_config(&world), seed) {
            Ok(d) => println!(
                "seed {seed}: exact, {} iterations, {} passes, {} rest probes, {:.1} s robot time, play {:.4} m",
                d.stats.iterations, d.stats.passes, d.stats.rest_probes, d.stats.robot_time_s, d.stats.play_m
            ),
            Err(e) => println!("seed {seed}: {e}"),
        }
    }
}

#[test]
fn the_built_in_maze_is_discovered_exactly() {
    let (world, _) = resolve_world("maze").unwrap();
    for seed in [1, 2, 3] {
        discover_and_compare(&world, seed).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
    }
}

#[test]
fn wall_following_takes_less_robot_time_than_stop_and_probe() {
    let (world, _) = resolve_world("maze").unwrap();
    let run = |strategy| {
        let mut cfg = config_for(&world);
        cfg.strategy = strategy;
        let mut sim = Sim::new(&world, 4);
        Discoverer::new(cfg)
            .unwrap()
            .run(&mut sim)
            .unwrap()
            .stats
            .robot_time_s
    };
    let wall = run(contex::graph::Strategy::WallFollow);
    let probe = run(contex::graph::Strategy::StopAndProbe);
    // About 1.8-1.9× on the built-in and on generated mazes; the paper reports ≈ 10× against
    // its stop-and-probe, whose steps probe at rest (`Strategy::ProbeAtRest`).
    assert!(
        probe > 1.5 * wall,
        "stop-and-probe {probe:.0} s vs wall-following {wall:.0} s"
    );
}

/// Stop-and-probe on generated perfect mazes reaches the goal (a target node) and covers the
/// maze: a place within the node tolerance of every ground-truth node, and every corridor gone
/// along (each point of every ground-truth edge within a path tolerance of a recorded pass).
/// A step that ends a few mm short of a corner must not count the turn as examined when it
/// slides along its own corridor, and a step that stalls short of a corridor's end gets a
/// place of its own rather than being merged with the place it set off from.
#[test]
fn stop_and_probe_reaches_the_goal_and_covers_generated_perfect_mazes() {
    for (size, seed) in [(4, 1), (4, 7), (6, 1), (6, 7)] {
        let world = generate_maze(&MazeSpec {
            cols: size,
            rows: size,
            seed,
            loops: 0.0,
            ..MazeSpec::default()
        })
        .unwrap();
        let mut cfg = config_for(&world);
        cfg.strategy = contex::graph::Strategy::StopAndProbe;
        let (tol, path_tol) = (cfg.node_tolerance_m, cfg.path_tolerance_m);
        let (d, g) = discover_graph(&world, cfg, seed)
            .unwrap_or_else(|e| panic!("{size}x{size} seed {seed}: {e}"));
        let targets = g
            .summary()
            .nodes
            .iter()
            .filter(|n| n.kind == contex::spec::NodeKind::Target)
            .count();
        assert!(
            targets > 0,
            "{size}x{size} seed {seed}: no target among {} nodes",
            d.nodes.len()
        );
        let truth = ground_truth(&world);
        let at = |p: [f64; 3]| contex::math::Vec3::new(p[0], p[1], p[2]);
        for n in &truth.nodes {
            let p = at(n.position_m);
            let near = d
                .places
                .iter()
                .any(|q| (q.pose.position_m - p).norm() < tol);
            assert!(
                near,
                "{size}x{size} seed {seed}: no place at truth node {p:?}"
            );
        }
        let mut missed = Vec::new();
        for e in &truth.edges {
            // Ground-truth edges of a grid maze are straight: its corners are nodes.
            let (a, b) = (
                at(truth.nodes[e.from].position_m),
                at(truth.nodes[e.to].position_m),
            );
            for k in 0..=20 {
                let p = a + (b - a) * (k as f64 / 20.0);
                let covered = d
                    .passes
                    .iter()
                    .flat_map(|pass| &pass.poses)
                    .any(|(_, q)| (q.position_m - p).norm() < path_tol);
                if !covered {
                    missed.push(p);
                }
            }
        }
        assert!(
            missed.is_empty(),
            "{size}x{size} seed {seed}: {} points of the truth's edges never visited, e.g. {:?}",
            missed.len(),
            missed.first()
        );
    }
}

#[test]
fn discovery_is_deterministic_in_the_seed() {
    let (world, _) = resolve_world("maze").unwrap();
    let run = || {
        let mut sim = Sim::new(&world, 5);
        Discoverer::new(config_for(&world))
            .unwrap()
            .run(&mut sim)
            .unwrap()
    };
    let (mut a, mut b) = (run(), run());
    a.stats.wall_time_ms = 0.0;
    b.stats.wall_time_ms = 0.0;
    assert_eq!(a, b);
}

/// Cases per maze property test: 12, or `PROPTEST_CASES` from the environment for a longer
/// run (as proptest's own default configuration reads it).
fn maze_cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(12)
}

proptest! {
    // A fixed generator seed: the same mazes on every run (a run that passes or fails by the
    // draw is no check). 12 cases each: a maze of up to 8x8 takes about 0.5 s to discover,
    // and the file also runs the 49-maze sweeps below, so 12 keeps the file at about 75 s of
    // CPU time (measured: 67 s on two cores that other work shared), about a minute; the
    // sweeps cover every size deterministically, the draw adds variety.
    #![proptest_config(ProptestConfig {
        cases: maze_cases(),
        rng_seed: proptest::test_runner::RngSeed::Fixed(0),
        ..ProptestConfig::default()
    })]

    /// Random perfect mazes from 2x2 to 8x8, sensor noise on: discovery terminates and finds
    /// the ground-truth topology (nodes matched by position, kinds, adjacency).
    #[test]
    fn random_perfect_mazes_are_discovered_exactly(cols in 2usize..=8, rows in 2usize..=8, seed in 0u64..1000) {
        let world = generate_maze(&MazeSpec { cols, rows, seed, loops: 0.0, ..MazeSpec::default() }).unwrap();
        if let Err(e) = discover_and_compare(&world, seed) {
            return Err(TestCaseError::fail(e));
        }
    }

    /// The same for mazes with loops (half the standing interior walls removed).
    #[test]
    fn random_mazes_with_loops_are_discovered_exactly(cols in 2usize..=8, rows in 2usize..=8, seed in 0u64..1000) {
        let world = generate_maze(&MazeSpec { cols, rows, seed, loops: 0.5, ..MazeSpec::default() }).unwrap();
        if let Err(e) = discover_and_compare(&world, seed) {
            return Err(TestCaseError::fail(e));
        }
    }
}

/// A perfect maze of the sweep's size that proptest found: one of the -y passes from the
/// corner at (0.65, 0.35), whose place is 4 mm beside the -y corridor's opening, slid into the
/// -x corridor, and the edge down to (0.65, 0.05) was missed (21 nodes, 39 of 40 edges).
#[test]
fn perfect_maze_7x5_seed_987_is_discovered_exactly() {
    maze_is_discovered_exactly(7, 5, 987, 0.0);
}

/// A perfect maze whose junction place at (0.05, 0.25) was found 8 mm below the +x corridor's
/// opening (a pass pressed into the far wall crept along it before it stalled): both +x
/// passes slid into the ±y corridors, and the edge to (0.15, 0.25) was missed.
#[test]
fn perfect_maze_5x6_seed_509_is_discovered_exactly() {
    maze_is_discovered_exactly(5, 6, 509, 0.0);
}

/// The 40x40 perfect maze of generator seed 1 (sensor-noise seed 1), which `contex bench`
/// found 902 of 1106 nodes of: a pass crept down the corridor into the corner at (3.55, 1.05)
/// with its tangent stuck against the side wall, bounced off the corner's far wall and came
/// back up onto its own path, and the place went where that loop closed, 8 mm above the
/// corner, beside the -x corridor's opening; every pass into it met the side wall and the
/// 202 nodes behind it were never found. The place is now where the pass turned back.
#[test]
#[ignore = "slow: a 40x40 discovery takes about 40 s (measured: 38 s, 13237 passes); no \
            smaller maze is known to show the fault"]
fn perfect_maze_40x40_seed_1_is_discovered_exactly() {
    maze_is_discovered_exactly(40, 40, 1, 0.0);
}

/// The perfect maze of the size sweep (case 31, 5x6) whose route replay got lost.
#[test]
fn perfect_maze_5x6_seed_31_is_discovered_exactly() {
    maze_is_discovered_exactly(5, 6, 31, 0.0);
}

/// The generated maze of this size and seed (`loops` 0: perfect; the property tests use 0.5
/// for mazes with loops) is discovered exactly, with sensor noise of the same seed.
fn maze_is_discovered_exactly(cols: usize, rows: usize, seed: u64, loops: f64) {
    let world = generate_maze(&MazeSpec {
        cols,
        rows,
        seed,
        loops,
        ..MazeSpec::default()
    })
    .unwrap();
    discover_and_compare(&world, seed).unwrap_or_else(|e| panic!("{e}"));
}

/// How often discovery reproduces the ground truth on random small mazes (run with
/// `cargo test --release --test graph_discover -- --ignored --nocapture random_maze_sweep`).
#[test]
#[ignore = "a measurement, not a check: prints the success rate"]
fn random_maze_sweep() {
    let mut ok = 0;
    let mut failures = Vec::new();
    let n = 40;
    for k in 0..n {
        let (cols, rows, loops) = (
            2 + k % 3,
            2 + (k / 3) % 3,
            if k % 2 == 0 { 0.0 } else { 0.5 },
        );
        let world = generate_maze(&MazeSpec {
            cols,
            rows,
            seed: k as u64,
            loops,
            ..MazeSpec::default()
        })
        .unwrap();
        match discover_and_compare(&world, k as u64) {
            Ok(_) => ok += 1,
            Err(e) => failures.push(format!("{cols}x{rows} seed {k} loops {loops}: {e}")),
        }
    }
    eprintln!("{ok}/{n} random mazes discovered exactly");
    for f in &failures {
        eprintln!("  {f}");
    }
}

/// Mazes with loops of every size from 2x2 to 8x8 (`k` in 0..49: `2 + k % 7` columns,
/// `2 + k / 7 % 7` rows, generator and noise seed `k + SEED0`), for a success rate over sizes
/// (`SEED0`, `N` and `LOOPS` from the environment; defaults 0, 49 and 0.5).
#[test]
#[ignore = "a measurement, not a check: prints the success rate"]
fn loops_size_sweep() {
    let env = |k: &str, d: f64| env_f64(k).unwrap_or(d);
    let (seed0, n, loops) = (
        env("SEED0", 0.0) as u64,
        env("N", 49.0) as usize,
        env("LOOPS", 0.5),
    );
    let (ok, failures) = size_sweep(seed0, n, loops);
    eprintln!("{ok}/{n} mazes (loops {loops}) discovered exactly");
    for f in &failures {
        eprintln!("  {f}");
    }
}

/// Mazes of every size from 2x2 to 8x8 (case `k`: `2 + k % 7` columns, `2 + k / 7 % 7` rows,
/// generator and noise seed `k + seed0`): how many are discovered exactly, and the others.
/// Case `k` of a size sweep from `seed0`: sizes 2x2 to 8x8, one seed each, and its maze.
fn sweep_case(k: usize, seed0: u64, loops: f64) -> (usize, usize, u64, WorldDef) {
    let (cols, rows, seed) = (2 + k % 7, 2 + (k / 7) % 7, seed0 + k as u64);
    let world = generate_maze(&MazeSpec {
        cols,
        rows,
        seed,
        loops,
        ..MazeSpec::default()
    })
    .unwrap();
    (cols, rows, seed, world)
}

fn size_sweep(seed0: u64, n: usize, loops: f64) -> (usize, Vec<String>) {
    let mut ok = 0;
    let mut failures = Vec::new();
    for k in 0..n {
        let (cols, rows, seed, world) = sweep_case(k, seed0, loops);
        match discover_and_compare(&world, seed) {
            Ok(_) => ok += 1,
            Err(e) => failures.push(format!("{cols}x{rows} seed {seed}: {e}")),
        }
    }
    (ok, failures)
}

/// Perfect mazes of every size from 2x2 to 8x8, sensor noise on, 49 in all: every one is
/// discovered exactly.
#[test]
fn perfect_mazes_of_every_size_are_discovered() {
    let (ok, failures) = size_sweep(0, 49, 0.0);
    assert!(
        ok == 49,
        "{ok}/49 exact; failures:\n{}",
        failures.join("\n")
    );
}

/// Mazes with loops (half the standing interior walls removed) of every size from 2x2 to
/// 8x8, sensor noise on, 49 in all: every one is discovered exactly (49 of 49 from seed 100
/// too; 47 and 49 before a switch between followed passes was seen through a turn that
/// followed none, 38 and 39 before sideways starts, replay restarts, starts beside the place
/// and crossings). The two cases that failed last are regression tests of their own
/// (`maze_with_loops_7x5_seed_26_is_discovered_exactly`, `…_5x7_seed_38_…`).
#[test]
fn mazes_with_loops_of_every_size_are_discovered() {
    let (ok, failures) = size_sweep(0, 49, 0.5);
    assert!(
        ok == 49,
        "{ok}/49 exact; failures:\n{}",
        failures.join("\n")
    );
}

/// Mazes with loops that were missed before, each by another cause: 4x4 seed 16 (both ends
/// of a corridor no pass had gone along were blocked by its opening's rim), 4x6 seed 30 and
/// 7x8 seed 47 (a route replay blocked at its pass's start got lost), 8x7 seed 173 (a
/// crossing where every pass turned) and 8x7 seed 178 (a route replay that slid sideways out
/// of a start beside its place).
#[test]
fn mazes_with_loops_that_were_missed_are_discovered_exactly() {
    for (cols, rows, seed) in [(4, 4, 16), (4, 6, 30), (7, 8, 47), (8, 7, 173), (8, 7, 178)] {
        let world = generate_maze(&MazeSpec {
            cols,
            rows,
            seed,
            loops: 0.5,
            ..MazeSpec::default()
        })
        .unwrap();
        discover_and_compare(&world, seed)
            .unwrap_or_else(|e| panic!("{cols}x{rows} seed {seed}: {e}"));
    }
}

/// A maze with loops of the size sweep (case 38) whose crossing at (0.35, 0.55) was missed:
/// every pass turned there, and the first two turned at diagonally opposite corners of the
/// crossing, 5.7 mm apart, too far to count as crossing each other's paths. A later pass
/// along the corridor of one of them turned into the corridor of the other, but its tangent
/// pointed into the crossing's far corner for six samples, more than 40° off every earlier
/// pass there, so the switch between the passes it followed went through an empty set and
/// was not seen: it ran on to the next node, and the corner at (0.35, 0.45) was joined to
/// three nodes (a decision, truth says degree 1).
#[test]
fn maze_with_loops_5x7_seed_38_is_discovered_exactly() {
    maze_is_discovered_exactly(5, 7, 38, 0.5);
}

/// A maze with loops of the size sweep (case 26) with a late junction at (0.45, 0.25): the
/// first pass up its −y corridor that turned left across it switched from following the
/// passes down that corridor to following one along −x, but with two samples that followed
/// none between (as in 5x7 seed 38), so it was not stopped there. The junction was placed
/// later by a pass whose tangent flipped 8.6 mm down the −y corridor, farther than the
/// cutting's radius from a pass that had turned into +y at the crossing, so that pass's
/// edge from the corner at (0.35, 0.25) skipped the junction.
#[test]
fn maze_with_loops_7x5_seed_26_is_discovered_exactly() {
    maze_is_discovered_exactly(7, 5, 26, 0.5);
}

/// The first case the property test over mazes with loops found: the crossing at
/// (0.35, 0.25) was placed 3.9 mm above its +x corridor (a rejoin of a pass down its +y
/// corridor with one that had turned there), where the opening's rim blocked +x from the
/// place and from a groove's play to either side, before any pass had gone along that
/// corridor. Two passes later arrived at the crossing along it from (0.45, 0.25), which
/// re-opens +x from inside the corridor: the first ran on the corridor's far wall, more than
/// a path tolerance from the place's line, so it gave no corridor start; the second did, but
/// it ended already turning into the side opening its probe pushed it towards (its last
/// tangent 35° off −x, its last 20 mm within 12°), and the edge (0.35, 0.25) → (0.45, 0.25)
/// was missed.
#[test]
fn maze_with_loops_7x7_seed_291_is_discovered_exactly() {
    maze_is_discovered_exactly(7, 7, 291, 0.5);
}

/// A maze with loops (the size sweep from seed 200, case 37) whose first pass from the
/// junction at (0.15, 0.25) followed the earlier pass that had gone round the loop
/// (0.15, 0.25) → (0.25, 0.25) → (0.25, 0.35) → (0.15, 0.35) and closed it there: on that
/// path all along, it never rejoined one and went round the loop until its 60 s time limit,
/// which left a place in the middle of a corridor.
#[test]
fn maze_with_loops_4x7_seed_237_is_discovered_exactly() {
    maze_is_discovered_exactly(4, 7, 237, 0.5);
}

/// A maze with loops that the property test found with 200 cases: the junction at
/// (0.15, 0.15) was placed in the crossing's corner, 3 mm beside its −y corridor and 3.6 mm
/// above its +x one; a route replay of the pass down −y from there crept 2 mm towards the +x
/// opening and stalled, which was not taken for blocked at its start (only no motion or a
/// sideways slide were), so it was not restarted inside the corridor, and after three
/// attempts discovery gave up on reaching the dead end at (0.15, 0.05).
#[test]
fn maze_with_loops_4x4_seed_483_is_discovered_exactly() {
    maze_is_discovered_exactly(4, 4, 483, 0.5);
}

/// The passes of one sweep case, for diagnosis (`CASE=k`; `COLS`, `ROWS`, `LOOPS` override the
/// case's size and loop fraction; `PASS=i` prints every fifth sample of pass i).
#[test]
#[ignore = "a diagnosis aid: prints the passes of one sweep case"]
fn diagnose_sweep_case() {
    let k: usize = std::env::var("CASE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2);
    let env = env_f64;
    let (cols, rows, loops) = (
        env("COLS").map_or(2 + k % 3, |v| v as usize),
        env("ROWS").map_or(2 + (k / 3) % 3, |v| v as usize),
        env("LOOPS").unwrap_or(if k % 2 == 0 { 0.0 } else { 0.5 }),
    );
    let world = generate_maze(&MazeSpec {
        cols,
        rows,
        seed: k as u64,
        loops,
        ..MazeSpec::default()
    })
    .unwrap();
    let truth = ground_truth(&world);
    for (i, n) in truth.nodes.iter().enumerate() {
        eprintln!("truth {i}: {:?} {:?}", n.position_m, n.kind);
    }
    for e in &truth.edges {
        eprintln!("truth edge {} -> {}", e.from, e.to);
    }
    eprintln!("compared: {:?}", discover_and_compare(&world, k as u64));
    let mut sim = Sim::new(&world, k as u64);
    let d = Discoverer::new(config_for(&world))
        .unwrap()
        .run(&mut sim)
        .unwrap();
    for (i, p) in d.places.iter().enumerate() {
        let v = p.pose.position_m;
        let t = truth.nodes.iter().position(|n| {
            ((n.position_m[0] - v.x).powi(2) + (n.position_m[1] - v.y).powi(2)).sqrt()
                < world.explore.node_tolerance_m
        });
        eprintln!(
            "place {i}: [{:.4} {:.4}] goal {} truth {t:?}",
            v.x, v.y, p.goal
        );
    }
    for (i, n) in d.nodes.iter().enumerate() {
        eprintln!(
            "node {i}: place {} route {:?} pairs {:?}",
            n.place, n.route, n.pairs
        );
    }
    for (i, p) in d.passes.iter().enumerate() {
        let a = p.poses.first().unwrap().1.position_m;
        let b = p.poses.last().unwrap().1.position_m;
        eprintln!(
            "pass {i}: {} -> {} {:?} {:?} {:?} [{:.4} {:.4}] -> [{:.4} {:.4}] n {}",
            p.from,
            p.to,
            p.direction,
            p.probe,
            p.reason,
            a.x,
            a.y,
            b.x,
            b.y,
            p.poses.len()
        );
    }
    for e in &d.edges {
        eprintln!("edge {} -> {} (pass {})", e.from, e.to, e.pass);
    }
    if let Some(k) = std::env::var("PASS")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
    {
        for (t, pose) in d.passes[k].poses.iter().step_by(5) {
            let v = pose.position_m;
            eprintln!("  pass {k} t {t:.2} [{:.4} {:.4}]", v.x, v.y);
        }
    }
}

/// The door with its multi-point lock (Simonič 2024, Sec. 4.2), κ = 1: the lock is engaged in
/// half of the episodes and the explorer cannot see it. Pressing from the start works only
/// sometimes; after the handle has been lifted (the hook turned up) it always works. With κ = 1
/// the rest pose after lifting is a state of its own, distinct from the start, and from it the
/// press leads on to the open door.
#[test]
fn door_with_kappa_1_separates_the_hidden_lock_state() {
    let (world, _) = resolve_world("door").unwrap();
    assert_eq!(world.explore.kappa, 1);
    let cfg = config_for(&world);
    let tol = cfg.node_tolerance_m;
    let mut sim = Sim::new(&world, 2);
    let d = Discoverer::new(cfg).unwrap().run(&mut sim).unwrap();
    let truth = ground_truth(&world);
    let place_of = |name: &str| {
        let t = truth
            .nodes
            .iter()
            .find(|n| n.name == name)
            .unwrap()
            .position_m;
        d.places.iter().position(|p| {
            let q = p.pose.position_m;
            ((q[0] - t[0]).powi(2) + (q[1] - t[1]).powi(2) + (q[2] - t[2]).powi(2)).sqrt() < tol
        })
    };
    let rest = place_of("rest").expect("rest place");
    let up = place_of("handle-up").expect("the handle was lifted");
    let down = place_of("handle-down").expect("the handle was pressed");
    // The truth's open pose has the handle at its lower limit; the pull holds it pressed with
    // the 7 N probe only, so the open place is found by the goal signal.
    let open = d
        .places
        .iter()
        .position(|p| p.goal)
        .expect("the door was opened");
    assert!(
        d.places[open].pose.position_m[1] > 0.5,
        "swung open towards the robot"
    );
    // Two states at the rest pose: the start (no history) and rest after lifting.
    let start = &d.nodes[0];
    assert_eq!((start.place, start.history.as_slice()), (rest, &[][..]));
    let after_up = d
        .nodes
        .iter()
        .position(|n| n.place == rest && n.history == [up])
        .expect("rest after lifting is its own state");
    // From rest-after-lifting the press reaches the pressed handle, and from there the door opens.
    let pressed: Vec<usize> = d
        .edges
        .iter()
        .filter(|e| e.from == after_up && d.nodes[e.to].place == down)
        .map(|e| e.to)
        .collect();
    assert!(!pressed.is_empty(), "press after lifting: {:?}", d.edges);
    assert!(
        d.edges
            .iter()
            .any(|e| pressed.contains(&e.from) && d.nodes[e.to].place == open),
        "pull open after pressing"
    );
}

/// Places of `world`'s truth nodes named in `names` that discovery did not find.
fn missing_truth_places(world: &WorldDef, seed: u64, names: &[&str]) -> Vec<String> {
    let cfg = config_for(world);
    let tol = cfg.node_tolerance_m;
    let mut sim = Sim::new(world, seed);
    let d = Discoverer::new(cfg).unwrap().run(&mut sim).unwrap();
    let truth = ground_truth(world);
    names
        .iter()
        .filter(|name| {
            let t = truth
                .nodes
                .iter()
                .find(|n| n.name == **name)
                .unwrap()
                .position_m;
            !d.places.iter().any(|p| {
                let q = p.pose.position_m;
                ((q[0] - t[0]).powi(2) + (q[1] - t[1]).powi(2) + (q[2] - t[2]).powi(2)).sqrt() < tol
            })
        })
        .map(|s| s.to_string())
        .collect()
}

/// The H-pattern gearbox (Simonič 2024, Sec. 4.3), its whole graph against its truth, nodes
/// matched by position: every gear, the push-down and reverse behind it (11 nodes, 20
/// edges), for four sensor-noise seeds.
///
/// Regression: reverse was never found. The first pass along the lane behind the push-down
/// rose against the return spring to the lane's ceiling and met it 27° off its plane; the
/// contact counted as head-on, which froze the tangent into the ceiling, and the pass
/// ground along it and stalled 9 mm short of the reverse lane. Now a contact at a slant
/// does not block a moving robot (`tangent.blocked_while_advancing_angle_rad`), a tangent
/// near the H's plane is kept in it (`frame.plane_snap_rad`), the centring spring acts in the
/// upper plane only, and a spring helping the motion is no contact.
#[test]
fn gearbox_graph_matches_its_truth() {
    let (world, _) = resolve_world("gearbox").unwrap();
    for seed in 0..4 {
        exact_slot_world(&world, seed);
    }
}

/// Without the push-down probe (only ±n), the lane behind the push-down is not followed to
/// its end and reverse is not found: the push-down probing wrench is what finds it.
#[test]
fn gearbox_reverse_needs_the_push_down_probe() {
    let (mut world, _) = resolve_world("gearbox").unwrap();
    world.explore.probes.retain(|p| p.to_string() != "-z");
    assert_eq!(world.explore.probes.len(), 2);
    let missing = missing_truth_places(&world, 1, &["p10"]);
    assert_eq!(missing, ["p10"], "reverse found without the -z probe");
}

/// How often the whole gearbox graph is found exactly, over 48 sensor-noise seeds: 46 of 48
/// when measured (seed 25: a route replay into the reverse lane is lost; seed 28: a pass
/// turned back in the neutral lane and left a place there).
#[test]
#[ignore = "a measurement: 48 discoveries of the gearbox, about 30 s"]
fn gearbox_is_discovered_exactly_for_most_seeds() {
    let (world, _) = resolve_world("gearbox").unwrap();
    let mut failures = Vec::new();
    for seed in 0..48 {
        let mut sim = Sim::new(&world, seed);
        if let Err(e) = Discoverer::new(config_for(&world)).unwrap().run(&mut sim) {
            failures.push(format!("seed {seed}: {e}"));
            continue;
        }
        let c = compare_slot_world(&world, seed);
        if !(c.node_errors.is_empty() && c.missing.is_empty() && c.extra.is_empty()) {
            failures.push(format!(
                "seed {seed}: {:?}, edges missing {:?}, extra {:?}",
                c.node_errors, c.missing, c.extra
            ));
        }
    }
    eprintln!("{} of 48 exact; {failures:#?}", 48 - failures.len());
    assert!(failures.len() <= 2, "{failures:#?}");
}

/// The passes of discovery on one built-in world, with rotations (`WORLD=bayonet`, `SEED=1`),
/// for diagnosis.
#[test]
#[ignore = "a diagnosis aid: prints the places, nodes and passes of one world"]
fn diagnose_world() {
    let seed = std::env::var("SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let world = world_from_env("bayonet");
    let truth = ground_truth(&world);
    for (i, n) in truth.nodes.iter().enumerate() {
        eprintln!("truth {i} {}: slot {:?} {:?}", n.name, n.slot, n.kind);
    }
    let mut sim = Sim::new(&world, seed);
    let cfg = match std::env::var("STRATEGY").as_deref() {
        Ok("tour") => tour_config(&world),
        Ok("probe-at-rest") => DiscoveryConfig {
            strategy: contex::graph::Strategy::ProbeAtRest,
            probe_step_m: 0.01,
            ..config_for(&world)
        },
        _ => config_for(&world),
    };
    let (d, error) = Discoverer::new(cfg).unwrap().run_keeping(&mut sim, &mut ());
    eprintln!("error: {error:?}");
    let show = |p: &contex::math::Pose| {
        let v = p.position_m;
        let r = contex::math::rotation_vector(&p.orientation);
        format!("[{:.4} {:.4} {:.4} | rz {:.3}]", v.x, v.y, v.z, r.z)
    };
    for (i, p) in d.places.iter().enumerate() {
        eprintln!("place {i}: {} goal {}", show(&p.pose), p.goal);
    }
    for (i, n) in d.nodes.iter().enumerate() {
        eprintln!(
            "node {i}: place {} route {:?} pairs {:?}",
            n.place, n.route, n.pairs
        );
    }
    for (i, p) in d.passes.iter().enumerate() {
        eprintln!(
            "pass {i}: {} -> {} {} {} {:?} {} -> {} n {}",
            p.from,
            p.to,
            p.direction,
            p.probe,
            p.reason,
            show(&p.poses.first().unwrap().1),
            show(&p.poses.last().unwrap().1),
            p.poses.len()
        );
    }
    for e in &d.edges {
        eprintln!("edge {} -> {} (pass {})", e.from, e.to, e.pass);
    }
    if let Some(k) = std::env::var("PASS")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
    {
        for (t, pose) in d.passes[k].poses.iter().step_by(5) {
            eprintln!("  pass {k} t {t:.2} {}", show(pose));
        }
    }
    eprintln!("stats {:?}", d.stats);
}

/// Slot coordinates of a pose in slot metres (rotations as arc length on `lever_m`), in the
/// order of the slot's `coords`.
fn slot_point(world: &WorldDef, pose: &contex::math::Pose) -> Vec<f64> {
    let contex::world::schema::MechanismDef::Slot(slot) = &world.mechanism else {
        panic!("{} is not a slot world", world.name);
    };
    let r = contex::math::rotation_vector(&pose.orientation);
    slot.coords
        .iter()
        .map(|c| {
            let k = c.index();
            if k < 3 {
                pose.position_m[k]
            } else {
                r[k - 3] * slot.lever_m
            }
        })
        .collect()
}

/// A truth node's slot coordinates (rotations in rad, as the world file writes them) in slot
/// metres.
fn truth_slot_m(world: &WorldDef, slot_values: &[f64]) -> Vec<f64> {
    let contex::world::schema::MechanismDef::Slot(slot) = &world.mechanism else {
        panic!("{} is not a slot world", world.name);
    };
    slot_values
        .iter()
        .enumerate()
        .map(|(i, v)| v * slot.scale_m(i))
        .collect()
}

/// What a discovery of a slot world found against its ground truth, nodes matched by their
/// slot coordinates (so rotations count) within the world's node tolerance.
struct SlotComparison {
    /// Discovered node → truth node, for the nodes that matched exactly one.
    map: std::collections::BTreeMap<usize, usize>,
    /// Problems with the nodes (unmatched, matched twice, wrong kind).
    node_errors: Vec<String>,
    /// Truth edges (as truth node pairs) not found.
    missing: Vec<(usize, usize)>,
    /// Found edges (as truth node pairs) the truth does not have.
    extra: Vec<(usize, usize)>,
    passes: usize,
    robot_time_s: f64,
    target_found: bool,
}

/// [`compare_slot_world`], asserting that the graph is the truth: every node, no edge missing
/// or extra.
fn exact_slot_world(world: &WorldDef, seed: u64) -> SlotComparison {
    let c = compare_slot_world(world, seed);
    assert!(c.node_errors.is_empty(), "seed {seed}: {:?}", c.node_errors);
    assert!(
        c.missing.is_empty() && c.extra.is_empty(),
        "seed {seed}: edges missing {:?}, extra {:?}",
        c.missing,
        c.extra
    );
    c
}

fn compare_slot_world(world: &WorldDef, seed: u64) -> SlotComparison {
    let (d, g) = discover_graph(world, config_for(world), seed).unwrap();
    let summary = g.summary();
    let truth = ground_truth(world);
    let tol = world.explore.node_tolerance_m;
    let dist = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let mut map = std::collections::BTreeMap::new();
    let mut node_errors = Vec::new();
    for (i, n) in d.nodes.iter().enumerate() {
        let here = slot_point(world, &d.places[n.place].pose);
        // The nearest truth node within the tolerance: the bayonet's nodes are 4 mm apart,
        // closer than twice its 3.5 mm tolerance.
        let near: Vec<usize> = (0..truth.nodes.len())
            .map(|t| (t, dist(&truth_slot_m(world, &truth.nodes[t].slot), &here)))
            .filter(|(_, d)| *d < tol)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(t, _)| t)
            .into_iter()
            .collect();
        match near.as_slice() {
            [t] => {
                let kind = summary.nodes.get(i).map(|n| n.kind);
                if kind != Some(truth.nodes[*t].kind) {
                    node_errors.push(format!(
                        "node {i} at {here:?} is {kind:?}, truth {} is {:?}",
                        truth.nodes[*t].name, truth.nodes[*t].kind
                    ));
                }
                if map.values().any(|v| v == t) {
                    node_errors.push(format!("truth {} matched twice", truth.nodes[*t].name));
                }
                map.insert(i, *t);
            }
            _ => node_errors.push(format!("node {i} at {here:?} matches truth nodes {near:?}")),
        }
    }
    for (t, n) in truth.nodes.iter().enumerate() {
        if !map.values().any(|v| *v == t) {
            node_errors.push(format!("truth {} at {:?} not found", n.name, n.slot));
        }
    }
    let found: BTreeSet<(usize, usize)> = d
        .edges
        .iter()
        .filter_map(|e| Some((*map.get(&e.from)?, *map.get(&e.to)?)))
        .collect();
    let expected: BTreeSet<(usize, usize)> = truth.edges.iter().map(|e| (e.from, e.to)).collect();
    SlotComparison {
        map,
        node_errors,
        missing: expected.difference(&found).copied().collect(),
        extra: found.difference(&expected).copied().collect(),
        passes: d.stats.passes,
        robot_time_s: d.stats.robot_time_s,
        target_found: d.places.iter().any(|p| p.goal),
    }
}

/// Prints the comparison of a slot world's discovery with its truth (`WORLD`, seeds 1-3).
#[test]
#[ignore = "a diagnosis aid: prints how one slot world's discovery compares with its truth"]
fn diagnose_slot_world_against_truth() {
    let name = std::env::var("WORLD").unwrap_or_else(|_| "bayonet".into());
    let (world, _) = resolve_world(&name).unwrap();
    for seed in 1..=3 {
        let c = compare_slot_world(&world, seed);
        eprintln!(
            "seed {seed}: {} passes, {:.1} s; target {}; map {:?}; node errors {:?}; missing {:?}; extra {:?}",
            c.passes, c.robot_time_s, c.target_found, c.map, c.node_errors, c.missing, c.extra
        );
    }
}

/// The bayonet (Simonič 2024, Sec. 4.4), a slot in (z, rotation about z): discovery finds the
/// start, the turn junction, the dead end beyond it, the corner after the turn and the notch
/// with the goal signal on, and the edges of push, turn and pull, nodes matched by their slot
/// coordinates (the turn is 18 mm of arc on the 0.03 m lever), for seeds 1–3.
#[test]
fn bayonet_push_turn_pull_and_the_dead_end_are_found() {
    let (world, _) = resolve_world("bayonet").unwrap();
    for seed in [1, 2, 3] {
        let c = exact_slot_world(&world, seed);
        assert!(c.target_found, "seed {seed}: the goal signal was not seen");
        assert_eq!(c.map.len(), 5);
    }
}

/// The tour on generated mazes (`N` cases of sizes 2x2-8x8 from seed `SEED0`, `LOOPS` of
/// the walls removed, corridor clearance `CLEARANCE` in m if given): how many are exact,
/// iterations, and robot time per metre of corridor.
#[test]
#[ignore = "a measurement: prints the tour's success rate on generated mazes"]
fn tour_sweep() {
    let env = |k: &str, d: f64| env_f64(k).unwrap_or(d);
    let (n, seed0, loops) = (
        env("N", 49.0) as usize,
        env("SEED0", 0.0) as u64,
        env("LOOPS", 0.0),
    );
    let clearance = env_f64("CLEARANCE");
    let (mut ok, mut per_m) = (0, Vec::new());
    for k in 0..n {
        let (cols, rows, seed, mut world) = sweep_case(k, seed0, loops);
        if let (Some(c), contex::world::schema::MechanismDef::Slot(slot)) =
            (clearance, &mut world.mechanism)
        {
            slot.clearance_m = c;
        }
        let corridor_m: f64 = ground_truth(&world)
            .edges
            .iter()
            .map(|e| e.length_m)
            .sum::<f64>()
            / 2.0;
        match discover_and_compare_with(&world, tour_config(&world), seed) {
            Ok(d) => {
                ok += 1;
                per_m.push(d.stats.robot_time_s / corridor_m);
                println!(
                    "{cols}x{rows} seed {seed}: exact, {} iterations, {:.1} s, {:.1} s/m",
                    d.stats.iterations,
                    d.stats.robot_time_s,
                    d.stats.robot_time_s / corridor_m
                );
            }
            Err(e) => println!("{cols}x{rows} seed {seed}: {e}"),
        }
    }
    let mean = per_m.iter().sum::<f64>() / per_m.len().max(1) as f64;
    println!("{ok}/{n} exact; mean robot time {mean:.1} s per metre of corridor");
}

/// A perfect maze is one hand-on-wall tour: the tour's first iteration goes down every
/// corridor and back. A junction that the way out passed on the side away from the probe is
/// found on the way back; the ways the earlier pass left it along are examined already, so no
/// further iteration goes back there to try them.
#[test]
fn a_perfect_maze_is_discovered_in_one_iteration_of_the_tour() {
    for (size, seed) in [(10, 1), (12, 2), (15, 3)] {
        let world = generate_maze(&MazeSpec {
            cols: size,
            rows: size,
            seed,
            ..MazeSpec::default()
        })
        .unwrap();
        let d = discover_and_compare_with(&world, tour_config(&world), seed)
            .unwrap_or_else(|e| panic!("{size}x{size} seed {seed}: {e}"));
        assert_eq!(d.stats.iterations, 1, "{size}x{size} seed {seed}");
    }
}
