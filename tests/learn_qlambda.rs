//! Q(λ) against hand-computed values, and on small hand-made graphs where the optimal walk
//! is known.

use contex::learn::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn edge(a: u32, b: u32) -> Edge {
    Edge::unit(NodeId(a), NodeId(b))
}

fn graph_env(n: u32, edges: &[(u32, u32)], start: u32, goal: u32) -> GraphEnv {
    let g = EdgeList::new(n, edges.iter().map(|&(a, b)| edge(a, b)).collect()).unwrap();
    GraphEnv::new(g, NodeId(start), NodeId(goal)).unwrap()
}

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn q(l: &QLambda, s: u32, a: u32) -> f64 {
    l.table().q(StateId(s), ActionId(a)).unwrap()
}

/// The 3-state chain 0 → 1 → 2 (goal), one action per state, so ε plays no part.
/// α = 0.9, γ = 0.92, λ = 0.9 (γλ = 0.828), R = 20, goal after k = 2 steps → r = 10.
///
/// Episode 1: step 0→1: δ = 0 + 0.92·0 − 0 = 0; e(0) = 1 → 0.828.
///            step 1→2: δ = 10 − 0 = 10; Q(1) = 0.9·10 = 9; Q(0) = 0.9·10·0.828 = 7.452.
/// Episode 2: step 0→1: δ = 0.92·9 − 7.452 = 0.828; Q(0) = 7.452 + 0.9·0.828 = 8.1972.
///            step 1→2: δ = 10 − 9 = 1; Q(1) = 9.9; Q(0) = 8.1972 + 0.9·1·0.828 = 8.9424.
#[test]
fn three_state_chain_matches_hand_computed_q_lambda() {
    let mut env = graph_env(3, &[(0, 1), (1, 2)], 0, 2);
    let mut l = QLambda::new(QLambdaConfig::default()).unwrap();
    let mut r = rng(0);
    let ep = l.run_episode(&mut env, &mut r).unwrap();
    assert_eq!(ep.end, EpisodeEnd::Goal);
    assert_eq!(ep.steps, 2);
    assert_eq!(
        ep.cost,
        StepCost {
            edges: 2,
            length_m: 2.0,
            robot_time_s: 2.0
        }
    );
    assert!((q(&l, 0, 0) - 7.452).abs() < 1e-12);
    assert!((q(&l, 1, 1) - 9.0).abs() < 1e-12);
    l.run_episode(&mut env, &mut r).unwrap();
    assert!((q(&l, 0, 0) - 8.9424).abs() < 1e-12);
    assert!((q(&l, 1, 1) - 9.9).abs() < 1e-12);
    // The goal state was never entered as a decision state; it has no row.
    assert!(!l.table().is_known(StateId(2)));
}

/// The same chain with plain Q-learning (λ = 0), Eq. 13 alone.
/// Episode 1: Q(0) = 0 (δ = 0), Q(1) = 0.9·10 = 9.
/// Episode 2: Q(0) = 0.9·(0.92·9 − 0) = 7.452; Q(1) = 9 + 0.9·(10 − 9) = 9.9.
#[test]
fn three_state_chain_matches_hand_computed_q_learning() {
    let mut env = graph_env(3, &[(0, 1), (1, 2)], 0, 2);
    let mut l = QLambda::new(QLambdaConfig::q_learning()).unwrap();
    let mut r = rng(0);
    l.run_episode(&mut env, &mut r).unwrap();
    assert_eq!(q(&l, 0, 0), 0.0);
    assert!((q(&l, 1, 1) - 9.0).abs() < 1e-12);
    l.run_episode(&mut env, &mut r).unwrap();
    assert!((q(&l, 0, 0) - 7.452).abs() < 1e-12);
    assert!((q(&l, 1, 1) - 9.9).abs() < 1e-12);
}

/// Reward 20/k: a 4-state chain reaches the goal after k = 3 steps, r = 20/3;
/// Q(2) = 0.9·20/3 = 6, Q(1) = 6·0.828 = 4.968, Q(0) = 6·0.828² = 4.113504.
#[test]
fn reward_is_twenty_over_steps() {
    let mut env = graph_env(4, &[(0, 1), (1, 2), (2, 3)], 0, 3);
    let mut l = QLambda::new(QLambdaConfig::default()).unwrap();
    l.run_episode(&mut env, &mut rng(0)).unwrap();
    assert!((q(&l, 2, 2) - 6.0).abs() < 1e-12);
    assert!((q(&l, 1, 1) - 4.968).abs() < 1e-12);
    assert!((q(&l, 0, 0) - 4.113_504).abs() < 1e-12);
}

/// Learn on `env` and check that every run's greedy walk is the BFS path.
fn assert_learns_shortest(
    make: impl Fn() -> GraphEnv,
    episodes: u32,
    config: &QLambdaConfig,
) -> ConvergenceSummary {
    let env = make();
    let bfs = bfs_path(env.graph(), env.start(), env.goal())
        .unwrap()
        .unwrap();
    let (runs, _) = run_many(
        config,
        &RunsConfig { runs: 20, episodes },
        |_| Ok(make()),
        &mut OptimalCost::edges(bfs.edges.len() as u32),
        &mut rng(42),
    )
    .unwrap();
    for r in &runs.runs {
        let mut env = make();
        let w = greedy_walk(&mut env, &r.table, &WalkConfig::default(), &mut rng(0)).unwrap();
        assert_eq!(w.end, WalkEnd::Goal, "run {}", r.run.0);
        assert_eq!(w.actions(), bfs.actions(), "run {}", r.run.0);
    }
    let c = runs.convergence(&BandConfig::default()).unwrap();
    assert_eq!(c.converged, 20);
    c
}

/// A diamond: the short branch 0 → 1 → 3 and the long branch 0 → 2 → 4 → 5 → 3.
#[test]
fn diamond_learns_the_short_branch() {
    let edges = [(0, 2), (2, 4), (4, 5), (5, 3), (0, 1), (1, 3)];
    let c = assert_learns_shortest(|| graph_env(6, &edges, 0, 3), 30, &QLambdaConfig::default());
    assert!(c.median.unwrap() <= 10.0, "{c:?}");
}

/// A dead-end corridor (3 ↔ 6), a node without exits (7), a one-way loop 1 → 3 → 4 → 1 and
/// the way back to the start: the optimal walk is 0 → 1 → 3 → 4 → 5.
///
/// With the paper's 20/k reward the greedy policy keeps flipping here (the reward is not
/// Markov, see `learn::Reward`); the constant goal reward settles it within a few episodes.
#[test]
fn graph_with_dead_end_and_loop_learns_the_optimal_walk() {
    let constant_reward = QLambdaConfig {
        reward: Reward::Constant { goal_reward: 20.0 },
        ..QLambdaConfig::default()
    };
    let c = assert_learns_shortest(
        || graph_env(8, &DEAD_END_AND_LOOP, 0, 5),
        40,
        &constant_reward,
    );
    assert!(c.median.unwrap() <= 5.0, "{c:?}");
}

/// The model-based learner (`Planning::ValueIteration`) on the same graph: every run learns
/// the shortest walk, and its greedy policy, once optimal, does not flip back (the counted
/// outcomes of an exploratory detour cannot lower the value of the short walk), so that
/// "optimal and stays so" comes within a few episodes where the paper's reward flips for
/// tens (the test above).
#[test]
fn the_model_based_learner_stays_optimal_on_dead_ends_and_loops() {
    let model = QLambdaConfig {
        planning: Planning::ValueIteration,
        reward: Reward::Constant { goal_reward: 20.0 },
        ..QLambdaConfig::default()
    };
    let c = assert_learns_shortest(|| graph_env(8, &DEAD_END_AND_LOOP, 0, 5), 40, &model);
    assert!(c.median.unwrap() <= 3.0, "{c:?}");
}

/// With the paper's reward and constant ε most runs still end optimal, but the policy flips:
/// convergence ("optimal and stays so") comes late. Pins the behaviour the docs describe.
#[test]
fn paper_reward_with_constant_epsilon_converges_late_on_dead_ends() {
    let make = || graph_env(8, &DEAD_END_AND_LOOP, 0, 5);
    let (runs, _) = run_many(
        &QLambdaConfig::default(),
        &RunsConfig {
            runs: 20,
            episodes: 40,
        },
        |_| Ok(make()),
        &mut OptimalCost::edges(4),
        &mut rng(42),
    )
    .unwrap();
    let flips: usize = runs
        .runs
        .iter()
        .map(|r| {
            let v = &r.greedy_optimal;
            v.windows(2)
                .filter(|w| w[0] == Some(true) && w[1] == Some(false))
                .count()
        })
        .sum();
    let final_optimal = runs
        .runs
        .iter()
        .filter(|r| r.greedy_optimal.last() == Some(&Some(true)))
        .count();
    assert!(flips > 10, "{flips} flips");
    assert!(final_optimal >= 15, "{final_optimal}/20 optimal at the end");
}

const DEAD_END_AND_LOOP: [(u32, u32); 9] = [
    (0, 7),
    (0, 1),
    (1, 0),
    (1, 3),
    (3, 6),
    (6, 3),
    (3, 4),
    (4, 1),
    (4, 5),
];

#[test]
fn a_node_without_exits_ends_the_episode() {
    let mut env = graph_env(3, &[(0, 1)], 0, 2);
    let mut l = QLambda::new(QLambdaConfig::default()).unwrap();
    let ep = l.run_episode(&mut env, &mut rng(0)).unwrap();
    assert_eq!(ep.end, EpisodeEnd::DeadEnd { state: StateId(1) });
    assert_eq!(ep.steps, 1);
}

#[test]
fn the_step_limit_ends_an_episode() {
    let mut env = graph_env(3, &[(0, 1), (1, 0)], 0, 2);
    let config = QLambdaConfig {
        max_steps_per_episode: 7,
        ..QLambdaConfig::default()
    };
    let mut l = QLambda::new(config).unwrap();
    let ep = l.run_episode(&mut env, &mut rng(0)).unwrap();
    assert_eq!(ep.end, EpisodeEnd::StepLimit);
    assert_eq!((ep.steps, ep.cost.edges), (7, 7));
}

/// Traces carry the goal reward back along a long corridor in one episode, so Q(λ)
/// converges in fewer episodes than one-step Q-learning (the paper's reason for traces).
#[test]
fn traces_converge_faster_than_one_step_q_learning_on_a_corridor() {
    let n = 10;
    let mut edges = Vec::new();
    for i in 0..n - 1 {
        edges.push((i, i + 1));
        edges.push((i + 1, i));
    }
    let make = || graph_env(n, &edges, 0, n - 1);
    let mean_convergence = |config: QLambdaConfig| {
        let (runs, _) = run_many(
            &config,
            &RunsConfig {
                runs: 20,
                episodes: 60,
            },
            |_| Ok(make()),
            &mut OptimalCost::edges(n - 1),
            &mut rng(3),
        )
        .unwrap();
        let c: Vec<u32> = runs
            .runs
            .iter()
            .map(|r| r.converged_after().unwrap_or(61))
            .collect();
        f64::from(c.iter().sum::<u32>()) / c.len() as f64
    };
    let with_traces = mean_convergence(QLambdaConfig::default());
    let without = mean_convergence(QLambdaConfig::q_learning());
    assert!(with_traces < without, "Q(λ) {with_traces} vs Q {without}");
}

/// An environment that fails on its third step.
struct Failing(u32);

#[derive(Debug, thiserror::Error)]
#[error("plant diverged at step {0}")]
struct Diverged(u32);

impl Environment for Failing {
    type Error = Diverged;
    fn reset(&mut self, _: &mut dyn rand::RngCore) -> Result<StateId, Diverged> {
        Ok(StateId(0))
    }
    fn actions(&self, _: StateId, out: &mut Vec<ActionId>) -> Result<(), Diverged> {
        out.push(ActionId(0));
        Ok(())
    }
    fn step(
        &mut self,
        s: StateId,
        _: ActionId,
        _: &mut dyn rand::RngCore,
    ) -> Result<Transition, Diverged> {
        self.0 += 1;
        if self.0 == 3 {
            return Err(Diverged(self.0));
        }
        Ok(Transition {
            next: StateId(s.0 + 1),
            cost: StepCost::edge(1.0, 1.0),
            goal_reached: false,
        })
    }
}

#[test]
fn environment_errors_propagate() {
    let mut l = QLambda::new(QLambdaConfig::default()).unwrap();
    let err = l.run_episode(&mut Failing(0), &mut rng(0)).unwrap_err();
    assert!(matches!(err, LearnError::Environment(Diverged(3))), "{err}");
    let source = std::error::Error::source(&err).unwrap().to_string();
    assert_eq!(source, "plant diverged at step 3");
}

#[test]
fn a_sparse_state_id_is_an_error_not_an_allocation() {
    struct Sparse;
    impl Environment for Sparse {
        type Error = std::convert::Infallible;
        fn reset(&mut self, _: &mut dyn rand::RngCore) -> Result<StateId, Self::Error> {
            Ok(StateId(u32::MAX))
        }
        fn actions(&self, _: StateId, _: &mut Vec<ActionId>) -> Result<(), Self::Error> {
            Ok(())
        }
        fn step(
            &mut self,
            _: StateId,
            _: ActionId,
            _: &mut dyn rand::RngCore,
        ) -> Result<Transition, Self::Error> {
            unreachable!()
        }
    }
    let mut l = QLambda::new(QLambdaConfig::default()).unwrap();
    let err = l.run_episode(&mut Sparse, &mut rng(0)).unwrap_err();
    assert!(
        matches!(
            err,
            LearnError::TooManyStates {
                limit: 1_000_000,
                ..
            }
        ),
        "{err}"
    );
}

/// Without any reward every Q value is 0: the walk stops as undecided at the first tie,
/// or, with ties allowed, detects the loop 0 → 1 → 0 instead of cycling forever.
#[test]
fn untrained_table_gives_an_undecided_walk_or_a_detected_loop() {
    let edges = [(0, 1), (0, 2), (1, 0), (2, 0)];
    let mut env = graph_env(4, &edges, 0, 3);
    let w = greedy_walk(
        &mut env,
        &QTable::new(0.0),
        &WalkConfig::default(),
        &mut rng(0),
    )
    .unwrap();
    assert_eq!(w.end, WalkEnd::Unknown { state: StateId(0) });
    let config = QLambdaConfig {
        max_steps_per_episode: 20,
        ..QLambdaConfig::default()
    };
    let mut l = QLambda::new(config).unwrap();
    let ep = l.run_episode(&mut env, &mut rng(5)).unwrap();
    assert_eq!(ep.end, EpisodeEnd::StepLimit);
    let w = greedy_walk(&mut env, l.table(), &WalkConfig::default(), &mut rng(0)).unwrap();
    assert_eq!(w.end, WalkEnd::Undecided { state: StateId(0) });
    let ties_allowed = WalkConfig {
        stop_at_ties: false,
        ..WalkConfig::default()
    };
    let w = greedy_walk(&mut env, l.table(), &ties_allowed, &mut rng(0)).unwrap();
    assert_eq!(w.end, WalkEnd::Loop { state: StateId(0) });
    assert_eq!(w.states(), vec![StateId(0), StateId(1), StateId(0)]);
}
