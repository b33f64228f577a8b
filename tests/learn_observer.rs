//! `run_many_observed`: the observer sees every episode of every run, in order, with the
//! reward the learner was paid, and watching changes nothing that is learned.

use contex::learn::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// 0 → 1 → 2 (goal), and a dead loop 0 ⇄ 3.
fn line() -> GraphEnv {
    let g = EdgeList::new(
        4,
        vec![
            Edge::unit(NodeId(0), NodeId(1)),
            Edge::unit(NodeId(1), NodeId(2)),
            Edge::unit(NodeId(0), NodeId(3)),
            Edge::unit(NodeId(3), NodeId(0)),
        ],
    )
    .unwrap();
    GraphEnv::new(g, NodeId(0), NodeId(2)).unwrap()
}

#[derive(Default)]
struct Seen {
    started: Vec<(u32, u32)>,
    finished: Vec<(u32, u32, u32, bool, f64)>,
}

impl EpisodeObserver for Seen {
    fn episode_started(&mut self, run: RunId, episode: u32) {
        self.started.push((run.0, episode));
    }
    fn episode_finished(&mut self, run: RunId, episode: u32, r: &EpisodeRecord, reward: f64) {
        self.finished
            .push((run.0, episode, r.steps, r.goal_reached(), reward));
    }
}

#[test]
fn the_observer_sees_every_episode_with_its_reward() {
    let cfg = RunsConfig {
        runs: 3,
        episodes: 4,
    };
    let learner = QLambdaConfig::default();
    let mut seen = Seen::default();
    let (watched, _) = run_many_observed(
        &learner,
        &cfg,
        |_| Ok(line()),
        &mut (),
        &mut seen,
        &mut ChaCha8Rng::seed_from_u64(5),
    )
    .unwrap();
    let (plain, _) = run_many(
        &learner,
        &cfg,
        |_| Ok(line()),
        &mut (),
        &mut ChaCha8Rng::seed_from_u64(5),
    )
    .unwrap();
    assert_eq!(watched, plain, "watching changed what was learned");

    let order: Vec<(u32, u32)> = (0..3).flat_map(|r| (0..4).map(move |e| (r, e))).collect();
    assert_eq!(seen.started, order);
    assert_eq!(seen.finished.len(), 12);
    for ((run, ep, steps, goal, reward), record) in seen
        .finished
        .iter()
        .zip(plain.runs.iter().flat_map(|r| r.episodes.iter()))
    {
        assert_eq!(
            (*steps, *goal),
            (record.steps, record.goal_reached()),
            "run {run} episode {ep}"
        );
        // The paper's reward: 20/k on reaching the goal after k steps, nothing otherwise.
        let expect = if *goal { 20.0 / f64::from(*steps) } else { 0.0 };
        assert!((reward - expect).abs() < 1e-12, "{reward} vs {expect}");
    }
    // The shortest walk is 2 edges: some episode reaches it and is paid 20/2 = 10.
    assert!(seen
        .finished
        .iter()
        .any(|f| f.3 && f.2 == 2 && (f.4 - 10.0).abs() < 1e-12));
}
