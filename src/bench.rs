//! Workloads and timing helpers shared by the criterion benchmarks in `benches/` and by
//! `contex bench`, so that both measure the same thing: plant + controller steps, a CDMP fit
//! and roll-out, discovery on generated mazes, and Q(λ) on a large graph.
//!
//! Nothing here is used by the controller, discovery or learning themselves.

use std::f64::consts::PI;
use std::hint::black_box;

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::control::{CsfConfig, CsfController};
use crate::dmp::PoseTrajectory;
use crate::learn::{Edge, EdgeList, GraphEnv, NodeId, QLambdaConfig, RunsConfig};
use crate::math::{Pose, Quat, Vec3};
use crate::world::{Plant, Sim};

/// Runs `steps` control periods of the CSF controller following `+x` with the `+n` probe
/// (binormal pinned to `+z`: a planar maze) in a clone of `prototype`: one controller command
/// and one plant step (with its substeps and sensor noise) per period. Returns the final x,
/// so that the work cannot be optimised away.
///
/// # Panics
/// If `prototype` is not a planar world the controller can follow in (a benchmark set-up
/// error, not user input).
pub fn csf_steps(prototype: &Sim, steps: u64) -> f64 {
    let mut sim = prototype.clone();
    let mut cfg = CsfConfig::default();
    cfg.frame.pin_binormal = Some("+z".parse().expect("valid axis"));
    let mut ctl = CsfController::new(&cfg, sim.control_period_s()).expect("default gains");
    let mut m = sim.measurement();
    ctl.reset(&m, "+x".parse().expect("valid direction"))
        .expect("a planar start");
    ctl.set_probe("+n".parse().expect("valid probe"));
    ctl.begin_following();
    for _ in 0..steps {
        let w = ctl.command(&m);
        m = sim.step(&w).expect("the benchmark worlds do not diverge");
    }
    m.pose.position_m.x
}

/// Minimum-jerk profile s³(10 − 15 s + 6 s²) on s ∈ [0, 1].
fn min_jerk(s: f64) -> f64 {
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// A demonstration of `n` ≥ 2 samples over `duration_s`: minimum jerk from (0.4, −0.1, 0.3)
/// to (0.6, 0.2, 0.15) m plus a sine bump, and an orientation that turns `turn_deg` about a
/// tilted axis with a 20° roll bump on the way. With `flips`, every seventh quaternion is
/// stored with the opposite sign (the same rotation), as recorded data may have it.
///
/// # Panics
/// If `n < 2` or `duration_s` is not positive.
pub fn synthetic_demo(n: usize, duration_s: f64, turn_deg: f64, flips: bool) -> PoseTrajectory {
    assert!(
        n >= 2 && duration_s > 0.0,
        "a demo needs 2 samples over a positive time"
    );
    let axis = nalgebra::Unit::new_normalize(Vec3::new(0.2, -0.3, 1.0));
    let (p0, p1) = (Vec3::new(0.4, -0.1, 0.3), Vec3::new(0.6, 0.2, 0.15));
    let mut times = Vec::with_capacity(n);
    let mut poses = Vec::with_capacity(n);
    for k in 0..n {
        let t = duration_s * k as f64 / (n - 1) as f64;
        let m = min_jerk(t / duration_s);
        let position_m = p0 + (p1 - p0) * m + Vec3::new(0.0, 0.03, 0.05) * (2.0 * PI * m).sin();
        let q = Quat::from_axis_angle(&axis, turn_deg.to_radians() * m)
            * Quat::from_axis_angle(&Vec3::x_axis(), 0.35 * (PI * m).sin());
        let orientation = if flips && k % 7 == 3 {
            Quat::new_unchecked(-q.into_inner())
        } else {
            q
        };
        times.push(t);
        poses.push(Pose {
            position_m,
            orientation,
        });
    }
    PoseTrajectory::new(times, poses).expect("synthetic demo is valid")
}

/// A perfect maze as a learner's graph: a random spanning tree (randomised Kruskal with a
/// union-find) of the `side` × `side` grid, both directions of every passage, cells
/// `cell_m` apart and `cell_s` of robot time per move, from the corner (0, 0) to the
/// opposite corner.
///
/// # Panics
/// If `side` is 0 or so large that `side²` overflows a `u32`.
pub fn spanning_tree_maze(side: u32, seed: u64, cell_m: f64, cell_s: f64) -> GraphEnv {
    let cells = side.checked_mul(side).filter(|&c| c > 0).expect("a grid");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let id = |x: u32, y: u32| y * side + x;
    let mut walls = Vec::new();
    for y in 0..side {
        for x in 0..side {
            if x + 1 < side {
                walls.push((id(x, y), id(x + 1, y)));
            }
            if y + 1 < side {
                walls.push((id(x, y), id(x, y + 1)));
            }
        }
    }
    walls.shuffle(&mut rng);
    let mut parent: Vec<u32> = (0..cells).collect();
    fn find(p: &mut [u32], mut a: u32) -> u32 {
        while p[a as usize] != a {
            p[a as usize] = p[p[a as usize] as usize];
            a = p[a as usize];
        }
        a
    }
    let mut edges = Vec::new();
    for (a, b) in walls {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        if ra != rb {
            parent[ra as usize] = rb;
            for (f, t) in [(a, b), (b, a)] {
                edges.push(Edge {
                    from: NodeId(f),
                    to: NodeId(t),
                    length_m: cell_m,
                    robot_time_s: cell_s,
                });
            }
        }
    }
    let graph = EdgeList::new(cells, edges).expect("valid grid");
    GraphEnv::new(graph, NodeId(0), NodeId(cells - 1)).expect("valid corners")
}

/// The Q(λ) benchmark: the graph of a 40 × 40 perfect maze (generator seed 1, cells 0.02 m
/// and 0.4 s apart), the paper's learner with an episode limit of 10 000 steps (an untrained
/// agent random-walks through the tree), and 20 runs × 50 episodes.
pub fn maze_learning_workload() -> (GraphEnv, QLambdaConfig, RunsConfig) {
    let learner = QLambdaConfig {
        max_steps_per_episode: 10_000,
        ..QLambdaConfig::default()
    };
    let runs = RunsConfig {
        runs: 20,
        episodes: 50,
    };
    (spanning_tree_maze(40, 1, 0.02, 0.4), learner, runs)
}

/// CPU time of this thread in ns (Linux `/proc/thread-self/schedstat`), which unlike wall
/// time does not grow when other processes share the cores; `None` where the platform does
/// not report it, or reports a counter that does not advance (some kernels show 0).
pub fn thread_cpu_ns() -> Option<u64> {
    let read = || -> Option<u64> {
        let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
        text.split_whitespace().next()?.parse().ok()
    };
    read().filter(|&ns| ns > 0)
}

/// The clock a timing was taken with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Clock {
    /// This thread's CPU time ([`thread_cpu_ns`]).
    ThreadCpu,
    /// Wall-clock time, where thread CPU time is not available.
    Wall,
}

/// Time per call of `f` in ms: the smallest mean over `batches` batches (the least
/// disturbed by other load), each of at least `n` calls and at least 50 ms long (thread CPU
/// time advances in scheduler ticks of a few ms), in thread CPU time where the platform
/// reports it, else in wall time; with the clock used.
pub fn ms_per_call<R>(batches: u32, n: u32, mut f: impl FnMut() -> R) -> (f64, Clock) {
    let t = std::time::Instant::now();
    black_box(f());
    let once_s = t.elapsed().as_secs_f64().max(1e-9);
    let n = n.max(1).max((0.05 / once_s).ceil().min(1e6) as u32);
    let cpu = thread_cpu_ns().is_some();
    let wall0 = std::time::Instant::now();
    let now = || -> f64 {
        match thread_cpu_ns() {
            Some(ns) if cpu => ns as f64 / 1e6,
            _ => wall0.elapsed().as_secs_f64() * 1e3,
        }
    };
    let mut best = f64::INFINITY;
    for _ in 0..batches.max(1) {
        let t0 = now();
        for _ in 0..n {
            black_box(f());
        }
        best = best.min((now() - t0) / f64::from(n));
    }
    (best, if cpu { Clock::ThreadCpu } else { Clock::Wall })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::bfs_path;

    #[test]
    fn min_jerk_runs_from_zero_to_one_with_its_midpoint_half() {
        assert_eq!(min_jerk(0.0), 0.0);
        assert_eq!(min_jerk(1.0), 1.0);
        assert!((min_jerk(0.5) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn a_spanning_tree_has_two_directed_edges_per_passage_and_connects_the_corners() {
        let env = spanning_tree_maze(6, 3, 0.02, 0.4);
        // A spanning tree of 36 cells has 35 passages.
        assert_eq!(env.graph().edges().len(), 70);
        let path = bfs_path(env.graph(), env.start(), env.goal()).unwrap();
        assert!(
            path.is_some_and(|p| p.edges.len() >= 10),
            "at least the Manhattan distance"
        );
    }

    #[test]
    fn the_synthetic_demo_starts_and_ends_where_it_says() {
        let d = synthetic_demo(101, 2.0, 90.0, false);
        assert_eq!(d.len(), 101);
        assert!((d.duration_s() - 2.0).abs() < 1e-12);
        assert!((d.poses[0].position_m - Vec3::new(0.4, -0.1, 0.3)).norm() < 1e-12);
        assert!((d.poses[100].position_m - Vec3::new(0.6, 0.2, 0.15)).norm() < 1e-12);
        let turned = d.poses[0].orientation.angle_to(&d.poses[100].orientation);
        assert!((turned - 90f64.to_radians()).abs() < 1e-9, "{turned}");
    }
}
