//! Level 3: learning which walk through the task reaches the goal.
//!
//! Watkins's Q(λ) with ε-greedy action choice (Simonič 2024, Eqs. 12–13) over a small
//! [`Environment`] interface that the graph level implements (over a discovered task graph,
//! or in the world through the controller); goal sequences as a wrapper environment;
//! independent runs with learning curves and episodes-to-converge; greedy-walk extraction;
//! shortest-path baselines; CSV and SVG output as `String`s.
//!
//! Pure computation: no I/O, no global state; every random draw comes from the RNG the
//! caller passes, so the same seed gives bit-identical curves.
//!
//! ```
//! use contex::learn::*;
//! use rand::SeedableRng;
//! // A diamond: short branch 0 → 1 → 3, long branch 0 → 2 → 4 → 3.
//! let e = |a, b| Edge::unit(NodeId(a), NodeId(b));
//! let graph = EdgeList::new(5, vec![e(0, 1), e(1, 3), e(0, 2), e(2, 4), e(4, 3)]).unwrap();
//! let optimal = bfs_path(&graph, NodeId(0), NodeId(3)).unwrap().unwrap().edges.len() as u32;
//! let (runs, _envs) = run_many(
//!     &QLambdaConfig::default(),
//!     &RunsConfig { runs: 5, episodes: 10 },
//!     |_| GraphEnv::new(graph.clone(), NodeId(0), NodeId(3)),
//!     &mut OptimalCost::edges(optimal),
//!     &mut rand_chacha::ChaCha8Rng::seed_from_u64(1),
//! )
//! .unwrap();
//! let curve = runs.curve(&BandConfig::default()).unwrap();
//! assert!(curve_csv(&curve).starts_with("episode,edges_mean,edges_p15,edges_p85"));
//! assert_eq!(runs.convergence(&BandConfig::default()).unwrap().converged, 5);
//! let svg = plot_svg(&[PlotSeries { label: "Q(λ)", curve: &curve }], &[], &PlotConfig::default());
//! assert!(svg.starts_with("<svg"));
//! ```
//!
//! # References
//! - M. Simonič, A. Ude, B. Nemec (2024). Hierarchical learning of robotic contact policies.
//!   Robotics and Computer-Integrated Manufacturing 86, 102657.
//! - R. S. Sutton, A. G. Barto (2018). Reinforcement Learning: An Introduction, 2nd ed.,
//!   MIT Press, Sec. 12.10.

mod baseline;
mod curve;
mod env;
mod error;
mod graph;
mod metrics;
mod model;
mod output;
mod qlambda;
mod robust;
mod table;
mod task;
mod walk;

pub use baseline::{bfs_path, dijkstra_path, Path};
pub use curve::{
    quantile_sorted, run_many, run_many_observed, Band, BandConfig, ConvergenceSummary,
    EpisodeObserver, EpisodeStats, LearningCurve, RunId, RunRecord, Runs, RunsConfig, MAX_EPISODES,
    MAX_RUNS,
};
pub use env::{ActionId, CostKind, Environment, StateId, StepCost, Transition};
pub use error::{ConfigError, LearnError};
pub use graph::{Edge, EdgeId, EdgeList, GraphEnv, GraphError, NodeId};
pub use metrics::{
    episodes_to_mean_optimum, mean_optimum_tolerance, GreedyCurve, GreedyStats, LearningMetrics,
};
pub use model::Planning;
pub use output::{
    curve_csv, curve_with_greedy_csv, plot_bands_svg, plot_svg, runs_csv, BandSeries, PlotConfig,
    PlotSeries, ReferenceLine,
};
pub use qlambda::{
    EpisodeEnd, EpisodeRecord, EpsilonGreedy, ExploreDecay, QLambda, QLambdaConfig, Reward,
    TraceKind, MAX_STEPS_PER_EPISODE,
};
pub use robust::{KnownOutcomes, OutcomeModel, PolicyCriterion};
pub use table::QTable;
pub use task::{GoalIndex, GoalSequence, SequenceOracle, TaskError};
pub use walk::{
    greedy_walk, replay, ModelOracle, OptimalCost, Oracle, Verdict, Walk, WalkConfig, WalkEnd,
    WalkStep,
};
