//! Measures of a batch of learning runs that can be compared with Simonič 2024, and the
//! greedy walk's cost curve beside the executed one.
//!
//! The paper reads its numbers off Figs. 7, 9 and 11: the mean cost per episode over 20
//! runs with a 70 % band. "Five or fewer episodes to discover an optimal sequence on average"
//! (Sec. 4.1) is where that mean curve reaches the optimum. Three measures are kept apart
//! here, each defined once, at its function:
//!
//! - [`episodes_to_mean_optimum`]: the first episode whose mean cost over runs lies within
//!   [`mean_optimum_tolerance`] of the optimum — the number comparable with the paper. On
//!   the executed cost ([`LearningCurve`]), which includes ε-exploration, and on the greedy
//!   walk's cost ([`GreedyCurve`]), which does not;
//! - [`RunRecord::first_optimal_episode`], averaged over runs
//!   ([`LearningMetrics::first_optimal_mean`]): the first episode whose executed walk was
//!   optimal;
//! - "optimal and stays so" ([`RunRecord::converged_after`], [`Runs::convergence`]): the
//!   first episode after which the greedy policy is optimal to the end of the run. Stricter
//!   than the paper, ours, kept as a robustness measure.
//!
//! All three are in edges ([`CostKind::Edges`]), the unit of the paper's figures.
//!
//! ```
//! use contex::learn::{episodes_to_mean_optimum, mean_optimum_tolerance};
//! // Optimum 3 edges: within max(1, 0.3) = 1 edge, so a mean of 4.0 counts, 4.2 does not.
//! assert_eq!(mean_optimum_tolerance(3.0), 1.0);
//! assert_eq!(episodes_to_mean_optimum([(1, 9.0), (2, 4.2), (3, 4.0), (4, 5.0)], 3.0), Some(3));
//! ```
//!
//! # References
//! - M. Simonič, A. Ude, B. Nemec (2024). Hierarchical learning of robotic contact policies.
//!   Robotics and Computer-Integrated Manufacturing 86, 102657.

use serde::{Deserialize, Serialize};

use super::curve::{Band, BandConfig, ConvergenceSummary, LearningCurve, RunRecord, Runs};
use super::env::CostKind;
use super::error::ConfigError;

/// An executed walk of at most the optimal cost plus this many edges counts as optimal
/// (rounding in an expected cost).
const OPTIMAL_SLACK: f64 = 1e-6;

/// How close to the optimum the mean cost per episode must come to count as "at the
/// optimum on average": max(1 edge, 10 % of the optimum). One edge, because a mean over 20
/// runs in which one run took a single detour of two edges is already 0.1 edges above the
/// optimum, and the paper's curves (Simonič 2024, Figs. 7, 9, 11) are read by eye at the
/// scale of one edge; 10 % for long walks (the gearbox's 12 edges), where one edge is less
/// than the spread of the band.
pub fn mean_optimum_tolerance(optimal: f64) -> f64 {
    (0.1 * optimal).max(1.0)
}

/// Episodes to the optimum on average: the first episode n (from 1) whose mean cost over
/// runs is at most optimal + [`mean_optimum_tolerance`]`(optimal)`; `None` if no episode's
/// is. `means` are (episode, mean cost) in episode order. The first such episode, not one
/// from which the mean stays there: this is how "within five episodes on average" is read
/// off a mean curve (Simonič 2024, Sec. 4.1, Fig. 7).
pub fn episodes_to_mean_optimum(
    means: impl IntoIterator<Item = (u32, f64)>,
    optimal: f64,
) -> Option<u32> {
    let limit = optimal + mean_optimum_tolerance(optimal);
    means
        .into_iter()
        .find(|&(_, mean)| mean <= limit)
        .map(|(n, _)| n)
}

impl RunRecord {
    /// The first episode (from 1) whose executed walk reached the goal at no more than
    /// `optimal` edges (plus 1e-6 for an expected optimum); `None` if none did. An episode
    /// includes its exploratory choices, so a lucky early episode counts: this is the
    /// per-run reading of "an optimal sequence was discovered".
    pub fn first_optimal_episode(&self, optimal: f64) -> Option<u32> {
        self.episodes
            .iter()
            .position(|e| {
                e.goal_reached() && e.cost.get(CostKind::Edges) <= optimal + OPTIMAL_SLACK
            })
            .map(|i| i as u32 + 1)
    }
}

/// The greedy walk's cost after one episode, over runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GreedyStats {
    /// Episode number, from 1: the greedy policy after this episode's update.
    pub episode: u32,
    /// Its cost in edges, mean and band over the runs judged; a policy that may never
    /// complete the task counts as the learner's step limit per episode (see
    /// [`Runs::greedy_curve`]).
    pub cost: Band,
    /// Fraction of the judged runs whose greedy policy completes the task.
    pub success_rate: f64,
}

/// The greedy walk's cost per episode, with no exploration, beside the executed cost of a
/// [`LearningCurve`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GreedyCurve {
    /// The percentiles of the band.
    pub band: BandConfig,
    /// One entry per episode that some run's oracle costed, in order.
    pub episodes: Vec<GreedyStats>,
}

impl GreedyCurve {
    /// (episode, band) points, for [`plot_bands_svg`](super::plot_bands_svg).
    pub fn points(&self) -> Vec<(u32, Band)> {
        self.episodes.iter().map(|e| (e.episode, e.cost)).collect()
    }
}

impl Runs {
    /// The greedy walk's cost after each episode, from the oracle's
    /// [`Verdict::cost`](super::Verdict::cost) (`None` if no oracle gave one). A greedy
    /// policy that may never complete the task is counted at
    /// [`QLambdaConfig::max_steps_per_episode`](super::QLambdaConfig::max_steps_per_episode)
    /// edges, what an episode that does not reach the goal costs on the executed curve, so
    /// that the mean stays finite and the two curves share one scale.
    pub fn greedy_curve(&self, band: &BandConfig) -> Result<Option<GreedyCurve>, ConfigError> {
        self.curve(band)?; // validates the band
        let failure = f64::from(self.learner.max_steps_per_episode);
        let n = self
            .runs
            .iter()
            .map(|r| r.greedy_cost.len())
            .max()
            .unwrap_or(0);
        let mut episodes = Vec::with_capacity(n);
        for i in 0..n {
            let costs: Vec<f64> = self
                .runs
                .iter()
                .filter_map(|r| r.greedy_cost.get(i).copied().flatten())
                .collect();
            let succeeded = costs.iter().filter(|c| c.is_finite()).count();
            let capped: Vec<f64> = costs
                .iter()
                .map(|&c| if c.is_finite() { c } else { failure })
                .collect();
            let Some(cost) = Band::of(&capped, band) else {
                continue;
            };
            episodes.push(GreedyStats {
                episode: i as u32 + 1,
                cost,
                success_rate: succeeded as f64 / costs.len() as f64,
            });
        }
        Ok((!episodes.is_empty()).then_some(GreedyCurve {
            band: *band,
            episodes,
        }))
    }

    /// The three measures of the module docs against an optimum of `optimal` edges.
    pub fn metrics(&self, optimal: f64, band: &BandConfig) -> Result<LearningMetrics, ConfigError> {
        let curve = self.curve(band)?;
        let greedy = self.greedy_curve(band)?;
        let firsts: Vec<f64> = self
            .runs
            .iter()
            .filter_map(|r| r.first_optimal_episode(optimal))
            .map(f64::from)
            .collect();
        Ok(LearningMetrics {
            optimal,
            tolerance: mean_optimum_tolerance(optimal),
            to_mean_optimum: executed_to_mean_optimum(&curve, optimal),
            greedy_to_mean_optimum: greedy.as_ref().and_then(|g| {
                episodes_to_mean_optimum(
                    g.episodes.iter().map(|e| (e.episode, e.cost.mean)),
                    optimal,
                )
            }),
            first_optimal_mean: (!firsts.is_empty())
                .then(|| firsts.iter().sum::<f64>() / firsts.len() as f64),
            first_optimal_runs: firsts.len() as u32,
            runs: self.runs.len() as u32,
            stays_optimal: self.convergence(band)?,
        })
    }
}

fn executed_to_mean_optimum(curve: &LearningCurve, optimal: f64) -> Option<u32> {
    episodes_to_mean_optimum(
        curve.episodes.iter().map(|e| (e.episode, e.edges.mean)),
        optimal,
    )
}

/// The measures of one batch side by side (see the module docs for each definition).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearningMetrics {
    /// The optimum measured against, in edges (on average where outcomes are random).
    pub optimal: f64,
    /// [`mean_optimum_tolerance`] of it, in edges.
    pub tolerance: f64,
    /// Episodes to the optimum on average, on the executed cost
    /// ([`episodes_to_mean_optimum`]); comparable with the paper.
    pub to_mean_optimum: Option<u32>,
    /// The same on the greedy walk's cost ([`Runs::greedy_curve`]), which has no
    /// exploration in it; `None` also when no oracle costed the greedy policy.
    pub greedy_to_mean_optimum: Option<u32>,
    /// Mean first-optimal episode ([`RunRecord::first_optimal_episode`]) over the runs that
    /// had one; `None` if none had.
    pub first_optimal_mean: Option<f64>,
    /// Runs that had an optimal executed episode.
    pub first_optimal_runs: u32,
    /// Runs in the batch.
    pub runs: u32,
    /// Optimal and stays so ([`Runs::convergence`]).
    pub stays_optimal: ConvergenceSummary,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::{EpisodeEnd, EpisodeRecord, QLambdaConfig, QTable, RunId, StepCost};

    fn episode(edges: u32, goal: bool) -> EpisodeRecord {
        EpisodeRecord {
            steps: edges,
            cost: StepCost {
                edges,
                ..StepCost::ZERO
            },
            end: if goal {
                EpisodeEnd::Goal
            } else {
                EpisodeEnd::StepLimit
            },
            explore_probability: 0.2,
        }
    }

    fn run(episodes: &[(u32, bool)], greedy: &[Option<f64>]) -> RunRecord {
        RunRecord {
            run: RunId(0),
            seed: 0,
            episodes: episodes.iter().map(|&(e, g)| episode(e, g)).collect(),
            greedy_optimal: greedy.iter().map(|c| c.map(|c| c <= 3.0)).collect(),
            greedy_cost: greedy.to_vec(),
            table: QTable::new(0.0),
        }
    }

    #[test]
    fn the_tolerance_is_one_edge_or_ten_percent() {
        assert_eq!(mean_optimum_tolerance(3.0), 1.0);
        assert_eq!(mean_optimum_tolerance(10.0), 1.0);
        assert!((mean_optimum_tolerance(12.0) - 1.2).abs() < 1e-12);
        assert_eq!(mean_optimum_tolerance(0.0), 1.0);
    }

    #[test]
    fn the_first_episode_within_the_tolerance_counts_even_if_the_mean_rises_again() {
        let m = [(1, 20.0), (2, 13.3), (3, 13.1), (4, 15.0)];
        // Optimum 12: limit 13.2.
        assert_eq!(episodes_to_mean_optimum(m, 12.0), Some(3));
        assert_eq!(episodes_to_mean_optimum(m, 10.0), None);
        assert_eq!(episodes_to_mean_optimum([], 3.0), None);
    }

    #[test]
    fn first_optimal_episode_needs_the_goal_at_the_optimal_cost() {
        // Episode 1: 3 edges but the step limit (cannot happen with a limit of 3, but the
        // goal must be reached); 2: 5 edges; 3: 3 edges at the goal.
        let r = run(&[(3, false), (5, true), (3, true), (3, true)], &[]);
        assert_eq!(r.first_optimal_episode(3.0), Some(3));
        assert_eq!(r.first_optimal_episode(2.0), None);
        // An expected optimum of 3.54 (the door): the 4-edge walk is not, a lucky 2-edge
        // walk is.
        let d = run(&[(4, true), (2, true)], &[]);
        assert_eq!(d.first_optimal_episode(3.54), Some(2));
    }

    /// Two runs, optimum 3, step limit 10. By hand:
    /// executed means: (9 + 7)/2 = 8, (4 + 5)/2 = 4.5, (3 + 4)/2 = 3.5 → episode 3;
    /// greedy: ep 1 run 0 never completes (counted 10), run 1 costs 5: mean 7.5, success ½;
    /// ep 2: (4 + 3)/2 = 3.5 → episode 2; first optimal: run 0 episode 3, run 1 none (4 > 3)
    /// → mean 3 over 1 run; stays optimal: run 0's verdicts (no, no, yes) → 3, run 1's
    /// (no, yes, yes) → 2.
    #[test]
    fn metrics_of_a_batch_by_hand() {
        let runs = Runs {
            learner: QLambdaConfig {
                max_steps_per_episode: 10,
                ..QLambdaConfig::default()
            },
            runs: vec![
                run(
                    &[(9, true), (4, true), (3, true)],
                    &[Some(f64::INFINITY), Some(4.0), Some(3.0)],
                ),
                run(
                    &[(7, true), (5, true), (4, true)],
                    &[Some(5.0), Some(3.0), Some(3.0)],
                ),
            ],
        };
        let band = BandConfig::default();
        let g = runs.greedy_curve(&band).unwrap().unwrap();
        assert_eq!(g.episodes.len(), 3);
        assert_eq!(g.episodes[0].cost.mean, 7.5);
        assert_eq!(g.episodes[0].success_rate, 0.5);
        assert_eq!(g.episodes[1].cost.mean, 3.5);
        assert_eq!(g.episodes[2].success_rate, 1.0);
        let m = runs.metrics(3.0, &band).unwrap();
        assert_eq!(m.tolerance, 1.0);
        assert_eq!(m.to_mean_optimum, Some(3));
        assert_eq!(m.greedy_to_mean_optimum, Some(2));
        assert_eq!(m.first_optimal_mean, Some(3.0));
        assert_eq!(m.first_optimal_runs, 1);
        assert_eq!(m.runs, 2);
        assert_eq!(m.stays_optimal.converged, 2);
        assert_eq!(m.stays_optimal.median, Some(2.5));
    }

    /// Split by a per-episode draw, by hand: run 0 drew (locked, open, open), run 1 (open,
    /// locked, open). Locked episodes: episode 1 of run 0 (5 edges), episode 2 of run 1 (6);
    /// open: episode 1 of run 1 (2), episode 2 of run 0 (4), episode 3 of both (2, 3 → 2.5).
    #[test]
    fn a_curve_over_the_episodes_of_one_draw() {
        let runs = Runs {
            learner: QLambdaConfig::default(),
            runs: vec![
                run(&[(5, true), (4, true), (2, true)], &[]),
                run(&[(2, true), (6, true), (3, true)], &[]),
            ],
        };
        let locked = [[true, false, false], [false, true, false]];
        let band = BandConfig::default();
        let l = runs.curve_where(&band, |r, e| locked[r][e]).unwrap();
        let means: Vec<(u32, f64)> = l
            .episodes
            .iter()
            .map(|e| (e.episode, e.edges.mean))
            .collect();
        assert_eq!(means, vec![(1, 5.0), (2, 6.0)]);
        let o = runs.curve_where(&band, |r, e| !locked[r][e]).unwrap();
        let means: Vec<(u32, f64)> = o
            .episodes
            .iter()
            .map(|e| (e.episode, e.edges.mean))
            .collect();
        assert_eq!(means, vec![(1, 2.0), (2, 4.0), (3, 2.5)]);
        // Against the open optimum of 2 edges: within 1 edge from episode 1.
        assert_eq!(episodes_to_mean_optimum(means, 2.0), Some(1));
        assert_eq!(
            runs.curve_where(&band, |_, _| false).unwrap().episodes,
            vec![]
        );
    }

    #[test]
    fn no_costs_no_greedy_curve() {
        let runs = Runs {
            learner: QLambdaConfig::default(),
            runs: vec![run(&[(3, true)], &[None])],
        };
        assert_eq!(runs.greedy_curve(&BandConfig::default()).unwrap(), None);
        let m = runs.metrics(3.0, &BandConfig::default()).unwrap();
        assert_eq!(m.greedy_to_mean_optimum, None);
        assert_eq!(m.to_mean_optimum, Some(1));
    }
}
