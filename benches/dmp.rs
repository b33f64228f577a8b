//! CDMP fit and roll-out on the shared 1000-sample demonstration with 50 basis functions,
//! the workload on which movement_primitives 0.9.1 (Cython) takes ~100 ms to fit and ~50 ms
//! to roll out. Run with `cargo bench --bench dmp`. Skips with a message when the shared data
//! directory is missing.

use std::hint::black_box;

use contex::bench::ms_per_call;
use contex::dmp::{CartesianDmp, DmpConfig, PoseTrajectory};
use criterion::{criterion_group, criterion_main, Criterion};

const DEMO: &str = "../shared/data/w1_demo_open.csv";

fn load() -> Option<PoseTrajectory> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(DEMO);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("dmp bench skipped: cannot read {} ({e})", path.display());
            return None;
        }
    };
    match PoseTrajectory::parse_csv(&text) {
        Ok(t) => Some(t),
        Err(e) => {
            eprintln!("dmp bench skipped: {} does not parse: {e}", path.display());
            None
        }
    }
}

fn bench(c: &mut Criterion) {
    let Some(demo) = load() else { return };
    let config = DmpConfig::with_basis(50);
    let dmp = CartesianDmp::fit(&demo, &config).expect("demo fits");
    let rollout = dmp.rollout(0.001, 1.0).expect("rolls out");
    let errors = contex::dmp::rms_errors(&demo, &rollout).expect("comparable");
    let (f, clock) = ms_per_call(20, 50, || CartesianDmp::fit(&demo, &config).expect("fits"));
    let (r, _) = ms_per_call(20, 50, || dmp.rollout(0.001, 1.0).expect("rolls out"));
    eprintln!(
        "dmp w1_demo_open, {clock:?} time: fit_ms {f:.4}, rollout_ms {r:.4}, \
         rms_position_m {:.3e}, rms_angle_rad {:.3e}",
        errors.rms_position_m, errors.rms_angle_rad
    );
    let mut group = c.benchmark_group("dmp_w1_demo_open");
    group.bench_function("fit_1000_samples_50_basis", |b| {
        b.iter(|| CartesianDmp::fit(black_box(&demo), black_box(&config)).expect("fits"))
    });
    group.bench_function("rollout_1000_steps", |b| {
        b.iter(|| black_box(&dmp).rollout(0.001, 1.0).expect("rolls out"))
    });
    group.bench_function("step_1000_no_alloc", |b| {
        b.iter(|| {
            let mut s = dmp.initial_state();
            for _ in 0..1000 {
                dmp.step(&mut s, 0.001, 1.0);
            }
            black_box(s.pose())
        })
    });
    group.bench_function("fit_and_rollout", |b| {
        b.iter(|| {
            let d = CartesianDmp::fit(black_box(&demo), &config).expect("fits");
            d.rollout(0.001, 1.0).expect("rolls out")
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
