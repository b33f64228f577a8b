//! Q(λ) throughput: 20 runs × 50 episodes on a graph the size of a 40 × 40 maze (1600
//! states), built as a random spanning tree of the grid (a perfect maze) with both edge
//! directions, from the corner (0, 0) to the opposite corner.
//!
//! Also `learn_world/qlambda_world_maze_1x5`: Q(λ) in world mode on the discovered built-in
//! maze, every edge executed through the impedance controller.
//!
//! Run with `cargo bench --bench learn`. The episode step limit is 10 000: an untrained
//! agent random-walks through the tree, so early episodes run to the limit.

use std::hint::black_box;
use std::time::Instant;

use contex::bench::maze_learning_workload;
use contex::learn::{bfs_path, run_many, BandConfig, OptimalCost, QLambdaConfig, RunsConfig};
use criterion::{criterion_group, criterion_main, Criterion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn bench(c: &mut Criterion) {
    let (env, learner, runs) = maze_learning_workload();
    let optimal = bfs_path(env.graph(), env.start(), env.goal())
        .expect("valid nodes")
        .expect("a spanning tree connects the corners");
    let once = |oracle: bool| {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let make = |_| Ok(env.clone());
        if oracle {
            run_many(
                &learner,
                &runs,
                make,
                &mut OptimalCost::edges(optimal.edges.len() as u32),
                &mut rng,
            )
        } else {
            run_many(&learner, &runs, make, &mut (), &mut rng)
        }
        .expect("graph environment does not fail")
        .0
    };

    // One instrumented pass for the numbers a reader wants next to the time.
    let t = Instant::now();
    let result = once(false);
    let secs = t.elapsed().as_secs_f64();
    let steps: u64 = result
        .runs
        .iter()
        .flat_map(|r| r.episodes.iter())
        .map(|e| u64::from(e.steps))
        .sum();
    let curve = result.curve(&BandConfig::default()).expect("default band");
    let last = curve.episodes.last().expect("50 episodes");
    let judged = once(true);
    let conv = judged
        .convergence(&BandConfig::default())
        .expect("default band");
    eprintln!(
        "learn bench: 1600 states, optimal walk {} edges; 20 runs x 50 episodes: {steps} steps in \
         {secs:.3} s ({:.1} M steps/s); last episode: mean {:.0} edges, success {:.0} %; \
         converged runs {}/20, median {:?}",
        optimal.edges.len(),
        steps as f64 / secs / 1e6,
        last.edges.mean,
        100.0 * last.success_rate,
        conv.converged,
        conv.median
    );

    let mut group = c.benchmark_group("learn");
    group.sample_size(10);
    group.bench_function("qlambda_20x50_maze40", |b| {
        b.iter(|| black_box(once(false)))
    });
    group.finish();
}

/// World mode: Q(λ) on the built-in maze's discovered graph, every edge executed by the
/// impedance controller in the simulator (1 run × 5 episodes per iteration).
fn bench_world(c: &mut Criterion) {
    use contex::control::CsfConfig;
    use contex::dmp::DmpConfig;
    use contex::graph::{Discoverer, DiscoveryConfig, ExecuteConfig, WorldEnv, WorldHash, WorldId};
    let (world, _) = contex::world::resolve_world("maze").expect("built-in");
    let mut csf = CsfConfig::default();
    csf.frame.pin_binormal = world.explore.pinned_binormal;
    let cfg = DiscoveryConfig {
        directions: world.explore.directions.clone(),
        probes: world.explore.probes.clone(),
        csf: csf.clone(),
        ..DiscoveryConfig::default()
    };
    let graph = Discoverer::new(cfg)
        .expect("valid config")
        .run(&mut contex::world::Sim::new(&world, 0))
        .expect("the maze is discovered")
        .to_task_graph(
            WorldId {
                name: world.name.clone(),
                hash: WorldHash::of_ron_text(""),
            },
            &DmpConfig::with_basis(30),
            false,
        )
        .expect("edges fit");
    let exec = ExecuteConfig::from_csf(&csf, world.explore.node_tolerance_m);
    let runs = RunsConfig {
        runs: 1,
        episodes: 5,
    };
    let mut group = c.benchmark_group("learn_world");
    group.sample_size(10);
    group.bench_function("qlambda_world_maze_1x5", |b| {
        b.iter(|| {
            let make = |_| {
                Ok(WorldEnv::new(
                    graph.clone(),
                    contex::world::Sim::new(&world, 1),
                    exec.clone(),
                ))
            };
            let (r, _) = run_many(
                &QLambdaConfig::default(),
                &runs,
                make,
                &mut (),
                &mut ChaCha8Rng::seed_from_u64(3),
            )
            .expect("the world runs");
            black_box(r)
        })
    });
    group.finish();
}

criterion_group!(benches, bench, bench_world);
criterion_main!(benches);
