//! Plant + CSF controller steps per second: the built-in maze, the shared 10x10 benchmark maze
//! (the workload MuJoCo steps at about 211 000 steps/s), and generated 50x50 and 100x100 mazes
//! whose contact queries go through the slot's grid index. One iteration is one control period:
//! one controller command and one plant step (with its substeps and sensor noise).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use contex::bench::csf_steps;
use contex::world::{generate_maze, resolve_world, MazeSpec, Sim};

const STEPS: u64 = 10_000;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant+csf");
    g.throughput(Throughput::Elements(STEPS));
    let worlds = [
        ("maze", resolve_world("maze").unwrap().0),
        ("maze10x10", resolve_world("maze10x10").unwrap().0),
        (
            "maze50x50",
            generate_maze(&MazeSpec {
                cols: 50,
                rows: 50,
                seed: 1,
                ..MazeSpec::default()
            })
            .unwrap(),
        ),
        (
            "maze100x100",
            generate_maze(&MazeSpec {
                cols: 100,
                rows: 100,
                seed: 1,
                ..MazeSpec::default()
            })
            .unwrap(),
        ),
    ];
    for (name, def) in &worlds {
        let sim = Sim::new(def, 1);
        g.bench_function(*name, |b| b.iter(|| csf_steps(&sim, STEPS)));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
