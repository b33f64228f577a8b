//! Edge execution through the controller: every edge of the discovered built-in maze graph,
//! replayed as a CDMP set-point of the compliant impedance law, ends at the edge's head; the
//! door opens by replay, its pull holding the handle down, and a press against its lock leads
//! to the state blocked at the start.

use contex::control::{CsfConfig, FollowSpace};
use contex::dmp::DmpConfig;
use contex::graph::{
    csf_config_for_world, execute_edge, Discoverer, DiscoveryConfig, ExecuteConfig, TaskGraph,
    TransitionOutcome, WorldEnv, WorldHash, WorldId,
};
use contex::learn::{bfs_path, ActionId, EdgeId as LearnEdgeId, Environment};
use contex::math::Wrench;
use contex::world::schema::{ConditionDef, MechanismDef, WorldDef};
use contex::world::{resolve_world, Measurement, Plant, PlantError, Sim};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn csf_for(world: &WorldDef) -> CsfConfig {
    let mut cfg = CsfConfig::default();
    cfg.frame.pin_binormal = world.explore.pinned_binormal;
    if let MechanismDef::Slot(slot) = &world.mechanism {
        let rot = slot.coords.iter().filter(|c| c.is_rotation()).count();
        cfg.space = match (rot, slot.coords.len() - rot) {
            (0, _) => FollowSpace::Translation,
            (_, 0) => FollowSpace::Rotation,
            _ => FollowSpace::Mixed,
        };
        cfg.setpoint.lever_m_per_rad = slot.lever_m;
    }
    cfg
}

fn discover(world: &WorldDef, seed: u64) -> TaskGraph {
    let cfg = DiscoveryConfig {
        directions: world.explore.directions.clone(),
        probes: world.explore.probes.clone(),
        kappa: world.explore.kappa,
        node_tolerance_m: world.explore.node_tolerance_m,
        csf: csf_for(world),
        ..DiscoveryConfig::default()
    };
    let d = Discoverer::new(cfg)
        .unwrap()
        .run(&mut Sim::new(world, seed))
        .unwrap();
    let id = WorldId {
        name: world.name.clone(),
        hash: WorldHash::of_ron_text(""),
    };
    d.to_task_graph(id, &DmpConfig::with_basis(30), false)
        .unwrap()
}

#[test]
fn every_edge_of_the_discovered_maze_ends_at_its_head() {
    let (world, _) = resolve_world("maze").unwrap();
    let graph = discover(&world, 0);
    let view = graph.to_learn();
    let exec = ExecuteConfig::from_csf(&csf_for(&world), world.explore.node_tolerance_m);
    for seed in [11, 12, 13, 14] {
        let mut sim = Sim::new(&world, seed);
        let mut checked = 0;
        for (j, e) in view.edges.edges().iter().enumerate() {
            sim.reset().unwrap();
            // Drive to the edge's tail along the fewest edges, each through the controller.
            let path = bfs_path(&view.edges, view.start, e.from).unwrap().unwrap();
            for &hop in &path.edges {
                let id = view.graph_edge(hop).unwrap();
                let run = execute_edge(&mut sim, &graph, id, &exec).unwrap();
                assert_eq!(
                    run.outcome(),
                    TransitionOutcome::Expected,
                    "hop {id} on the way to edge {j}: {run:?}"
                );
            }
            let id = view.graph_edge(LearnEdgeId(j as u32)).unwrap();
            let run = execute_edge(&mut sim, &graph, id, &exec).unwrap();
            assert_eq!(
                run.reached,
                Some(run.expected),
                "edge {id} ({:?} -> {:?}): {run:?}",
                graph.endpoints(id),
                run.final_pose.position_m
            );
            checked += 1;
        }
        assert_eq!(checked, graph.edge_count());
        assert!(checked >= 18);
    }
}

/// The built-in door with its per-episode lock draw forced: always locked or always unlocked.
fn door(unlocked: bool) -> WorldDef {
    let (mut def, _) = resolve_world("door").unwrap();
    fn force(c: &mut ConditionDef, p: f64) {
        match c {
            ConditionDef::Chance(x) => *x = p,
            ConditionDef::Any(cs) => cs.iter_mut().for_each(|c| force(c, p)),
            _ => {}
        }
    }
    for g in &mut def.gates {
        force(&mut g.open_when, if unlocked { 1.0 } else { 0.0 });
    }
    def
}

fn door_graph() -> (WorldDef, TaskGraph) {
    let (world, graph, _) = world_graph("door", 0, None);
    (world, graph)
}

/// Regression: the door's pull edge did not open the leaf when replayed after a replayed
/// press (the latch released at the very angle the 7 N probe holds the handle at, so the
/// spring closed it again before the leaf cleared it). Press, then pull, by CDMP replay.
#[test]
fn door_press_then_pull_by_replay_opens_the_unlocked_door() {
    let (world, graph) = door_graph();
    let exec = ExecuteConfig::from_csf(
        &csf_config_for_world(&world),
        world.explore.node_tolerance_m,
    );
    let view = graph.to_learn();
    let target = view.targets[0];
    let path = bfs_path(&view.edges, view.start, target).unwrap().unwrap();
    assert_eq!(path.edges.len(), 2, "press and pull");
    let mut sim = Sim::new(&door(true), 5);
    sim.reset().unwrap();
    let mut last = None;
    for &hop in &path.edges {
        let run = execute_edge(&mut sim, &graph, view.graph_edge(hop).unwrap(), &exec).unwrap();
        assert_eq!(run.outcome(), TransitionOutcome::Expected, "{run:?}");
        last = Some(run);
    }
    assert!(last.unwrap().goal_signal, "the door is open");
}

/// A [`Sim`] that records the door handle's highest angle while the leaf is still within the
/// latch's reach (leaf below 0.01 rad).
struct HandleWatch {
    sim: Sim,
    highest_latched_rad: f64,
}

impl Plant for HandleWatch {
    fn step(&mut self, command: &Wrench) -> Result<Measurement, PlantError> {
        let m = self.sim.step(command)?;
        let q = self.sim.true_state().joints;
        if q[0] <= 0.01 {
            self.highest_latched_rad = self.highest_latched_rad.max(q[1]);
        }
        Ok(m)
    }
    fn measurement(&self) -> Measurement {
        self.sim.measurement()
    }
    fn control_period_s(&self) -> f64 {
        self.sim.control_period_s()
    }
    fn reset(&mut self) -> Result<Measurement, PlantError> {
        self.sim.reset()
    }
}

/// The pull is found while the probe holds the handle down (`explore.pairs`: `+y` with
/// `-z`), and replayed so: after the press the handle spring pushes back against the probe,
/// which therefore holds the handle from the pull's first step, not only after the 4.5 mm
/// that confirm a start (as a probe that opens a new way does; `ExecuteConfig::probe_after_m`).
/// Let go for those 4.5 mm, the handle would rise towards the latch's release angle
/// (−0.4 rad) while the leaf is still within the latch's reach. Press, then pull, over 8
/// noise seeds.
#[test]
fn the_door_pull_holds_the_handle_down_from_its_first_step() {
    let (world, graph) = door_graph();
    let exec = ExecuteConfig::from_csf(
        &csf_config_for_world(&world),
        world.explore.node_tolerance_m,
    );
    let view = graph.to_learn();
    let path = bfs_path(&view.edges, view.start, view.targets[0])
        .unwrap()
        .unwrap();
    let [press, pull] = path.edges[..] else {
        panic!("press and pull: {path:?}");
    };
    for seed in 0..8 {
        let mut plant = HandleWatch {
            sim: Sim::new(&door(true), seed),
            highest_latched_rad: f64::NEG_INFINITY,
        };
        plant.reset().unwrap();
        let run = execute_edge(&mut plant, &graph, view.graph_edge(press).unwrap(), &exec).unwrap();
        assert_eq!(run.outcome(), TransitionOutcome::Expected, "{run:?}");
        plant.highest_latched_rad = f64::NEG_INFINITY;
        let run = execute_edge(&mut plant, &graph, view.graph_edge(pull).unwrap(), &exec).unwrap();
        assert!(run.goal_signal, "noise seed {seed}: {run:?}");
        // The 7 N probe holds the handle at −0.495 rad against its spring (door.ron); let go
        // for the first 4.5 mm, it rose to −0.479 rad in every seed (measured).
        assert!(
            plant.highest_latched_rad <= -0.49,
            "noise seed {seed}: the handle rose to {} rad while the latch could close",
            plant.highest_latched_rad
        );
    }
}

/// In a locked episode the press leaves the robot at rest, recognised as the start node
/// again: the world environment hands out the state blocked at the start, with the start's
/// actions, and the lift–rest–press–pull walk opens the door from there.
#[test]
fn a_press_against_the_locked_door_leads_to_the_state_blocked_at_the_start() {
    let (world, graph) = door_graph();
    let exec = ExecuteConfig::from_csf(
        &csf_config_for_world(&world),
        world.explore.node_tolerance_m,
    );
    let mut env = WorldEnv::new(graph.clone(), Sim::new(&door(false), 6), exec);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let start = env.reset(&mut rng).unwrap();
    let view = env.view().clone();
    let press = view.edges.outgoing(view.start).iter().copied().find(|&e| {
        let to = view.edges.edge(e).unwrap().to;
        bfs_path(&view.edges, to, view.targets[0])
            .unwrap()
            .is_some_and(|p| p.edges.len() == 1)
    });
    let press = press.expect("a press edge from the start");
    let tr = env.step(start, ActionId(press.0), &mut rng).unwrap();
    let blocked = env.blocked_state(view.start);
    assert_eq!(tr.next, blocked);
    assert!(!tr.goal_reached);
    assert_eq!(env.counts().blocked, 1);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    env.actions(start, &mut a).unwrap();
    env.actions(blocked, &mut b).unwrap();
    assert_eq!(a, b);
    assert_eq!(env.node_of(blocked), Some(graph.start()));
    // Pressing again fails again; every other route is lift first: take the fewest edges to
    // the target that do not start with the press.
    let tr = env.step(blocked, ActionId(press.0), &mut rng).unwrap();
    assert_eq!(tr.next, blocked);
    let lift = b.iter().copied().find(|&x| x.0 != press.0).unwrap();
    let mut s = env.step(blocked, lift, &mut rng).unwrap();
    let mut steps = 1;
    while !s.goal_reached && steps < 6 {
        let here = env
            .node_of(s.next)
            .and_then(|n| view.learn_node(n))
            .unwrap();
        let p = bfs_path(&view.edges, here, view.targets[0])
            .unwrap()
            .unwrap();
        s = env.step(s.next, ActionId(p.edges[0].0), &mut rng).unwrap();
        steps += 1;
    }
    assert!(
        s.goal_reached,
        "lift, rest, press, pull opens the locked door"
    );
    assert_eq!(steps, 4);
}

/// The gearbox graph discovered with the world's settings (as `contex run gearbox` does).
fn gearbox_graph(seed: u64) -> (WorldDef, TaskGraph, contex::graph::Discovery) {
    world_graph("gearbox", seed, Some(true))
}

/// A built-in world's graph discovered with the world's settings, places centred or not
/// (`None`: as the world's settings say).
fn world_graph(
    name: &str,
    seed: u64,
    centre_places: Option<bool>,
) -> (WorldDef, TaskGraph, contex::graph::Discovery) {
    let (world, _) = resolve_world(name).unwrap();
    let defaults = DiscoveryConfig::for_world(&world);
    let cfg = DiscoveryConfig {
        centre_places: centre_places.unwrap_or(defaults.centre_places),
        ..defaults
    };
    let d = Discoverer::new(cfg)
        .unwrap()
        .run(&mut Sim::new(&world, seed))
        .unwrap();
    let id = WorldId {
        name: world.name.clone(),
        hash: WorldHash::of_ron_text(""),
    };
    let g = d
        .to_task_graph(id, &DmpConfig::with_basis(30), false)
        .unwrap();
    (world, g, d)
}

/// Regression (issue: shift-up never succeeded in the world): the edges from the 1/2 junction
/// into gears 1 and 2 stalled at the lane mouth, because discovery placed the junction where
/// its passes turned, at the mouth's inner corner, 0.5 mm outside the 8 mm lanes, and cut the
/// edges there. With places centred in their crossings and edges moved onto the line between
/// their nodes, every edge of the discovered gearbox graph, replayed through the controller
/// after the fewest replayed edges from the start, ends at its head — for four discovery
/// seeds and four sensor-noise seeds each.
///
/// Also the edges behind the push-down (down it, along the lane behind it, into reverse and
/// back), found with the push-down probe and replayed with it, which holds the lever down
/// against the return spring; the probe joins a replay only after its first 4.5 mm, as in
/// an exploring pass (`ExecuteConfig::probe_after_m`): from the first step, it pressed the
/// lever down the push-down from the 5-lane junction instead of into 5th gear or back
/// along the neutral lane.
#[test]
fn every_edge_of_the_discovered_gearbox_ends_at_its_head() {
    let gear_1 = contex::math::Vec3::new(-0.04, 0.05, 0.0);
    let gear_2 = contex::math::Vec3::new(-0.04, -0.05, 0.0);
    let reverse = contex::math::Vec3::new(0.08, -0.05, -0.02);
    for discovery_seed in 0..4 {
        let (world, graph, _) = gearbox_graph(discovery_seed);
        let view = graph.to_learn();
        let exec = ExecuteConfig::from_csf(
            &csf_config_for_world(&world),
            world.explore.node_tolerance_m,
        );
        let pose = |n| graph.node(n).unwrap().state.pose;
        let near = |n, p: &contex::math::Vec3| (pose(n).position_m - p).norm() < 0.015;
        let checked: Vec<usize> = (0..view.edges.edges().len()).collect();
        // The edges hardest to replay: from the 1/2 junction into gear 1 and into gear 2
        // (their mouths are narrow and the centring spring pushes across them); and the way
        // into reverse.
        for gear in [&gear_1, &gear_2] {
            assert!(
                checked.iter().any(|&j| {
                    let id = view.graph_edge(LearnEdgeId(j as u32)).unwrap();
                    let (a, b) = graph.endpoints(id).unwrap();
                    near(b, gear) && (pose(a).position_m.x + 0.04).abs() < 0.015
                }),
                "discovery seed {discovery_seed}: no edge from the 1/2 junction into {gear:?}"
            );
        }
        assert!(
            graph.edges().any(|(_, _, b, _)| near(b, &reverse)),
            "discovery seed {discovery_seed}: no edge into reverse"
        );
        for seed in 11..15 {
            let mut sim = Sim::new(&world, seed);
            for &j in &checked {
                sim.reset().unwrap();
                let e = view.edges.edges()[j];
                let path = bfs_path(&view.edges, view.start, e.from).unwrap().unwrap();
                for &hop in &path.edges {
                    let id = view.graph_edge(hop).unwrap();
                    let run = execute_edge(&mut sim, &graph, id, &exec).unwrap();
                    assert_eq!(
                        run.outcome(),
                        TransitionOutcome::Expected,
                        "discovery seed {discovery_seed}, sim seed {seed}: hop {id} on the way \
                         to edge {j}: {run:?}"
                    );
                }
                let id = view.graph_edge(LearnEdgeId(j as u32)).unwrap();
                let run = execute_edge(&mut sim, &graph, id, &exec).unwrap();
                assert_eq!(
                    run.reached,
                    Some(run.expected),
                    "discovery seed {discovery_seed}, sim seed {seed}: edge {id} ({:?}) ended \
                     at {:?}: {run:?}",
                    graph.endpoints(id),
                    run.final_pose.position_m
                );
            }
        }
    }
}

#[test]
#[ignore = "a diagnosis aid: replays every edge of a world's graph and prints where it ends"]
fn diagnose_world_edges() {
    // WORLD (default gearbox), SEED (discovery, default 0), CENTRE=0 to keep the places
    // where discovery found them.
    let seed = std::env::var("SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let name = std::env::var("WORLD").unwrap_or_else(|_| "gearbox".into());
    let centre = std::env::var("CENTRE").map_or(true, |v| v != "0");
    let (world, graph, d) = world_graph(&name, seed, Some(centre));
    let show = |p: &contex::math::Pose| {
        let v = p.position_m;
        format!("[{:.4} {:.4} {:.4}]", v.x, v.y, v.z)
    };
    for (i, p) in d.places.iter().enumerate() {
        eprintln!("place {i}: {}", show(&p.pose));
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
        eprintln!(
            "edge {} -> {} pass {} {} {}: {} -> {}",
            e.from,
            e.to,
            e.pass,
            e.direction,
            e.probe,
            show(&e.path.first().unwrap().1),
            show(&e.path.last().unwrap().1)
        );
    }
    if let Some(k) = std::env::var("SHOW")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
    {
        let e = &d.edges[k];
        for (t, p) in e.path.iter().step_by(4) {
            eprintln!("  path t {t:.3} {}", show(p));
        }
        let id = graph.edges().nth(k).unwrap().0;
        if let contex::graph::EdgePrimitive::Cdmp(dmp) = &graph.edge(id).unwrap().primitive {
            let r = dmp.rollout(0.04, dmp.tau_secs()).unwrap();
            for (t, p) in r.times_s.iter().zip(&r.poses) {
                eprintln!("  dmp t {t:.3} {}", show(p));
            }
        }
    }
    let view = graph.to_learn();
    let exec = ExecuteConfig::from_csf(
        &csf_config_for_world(&world),
        world.explore.node_tolerance_m,
    );
    let mut arrived = 0;
    let sims: u64 = std::env::var("SIMS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2);
    for sim_seed in 11..11 + sims {
        let mut sim = Sim::new(&world, sim_seed);
        for (j, _) in view.edges.edges().iter().enumerate() {
            sim.reset().unwrap();
            let e = view.edges.edges()[j];
            let path = bfs_path(&view.edges, view.start, e.from).unwrap().unwrap();
            let mut ok = true;
            for &hop in &path.edges {
                let id = view.graph_edge(hop).unwrap();
                let run = execute_edge(&mut sim, &graph, id, &exec).unwrap();
                ok &= run.outcome() == TransitionOutcome::Expected;
            }
            let id = view.graph_edge(LearnEdgeId(j as u32)).unwrap();
            let run = execute_edge(&mut sim, &graph, id, &exec).unwrap();
            let (a, b) = graph.endpoints(id).unwrap();
            let good = run.reached == Some(run.expected);
            arrived += good as usize;
            eprintln!(
                "sim {sim_seed} edge {id} {a:?}->{b:?} {} -> {}: way {ok} {:?} {:?} at {}",
                show(&graph.node(a).unwrap().state.pose),
                show(&graph.node(b).unwrap().state.pose),
                run.outcome(),
                run.end,
                show(&run.final_pose)
            );
        }
    }
    eprintln!(
        "arrived {arrived} of {}",
        sims as usize * graph.edge_count()
    );
}
