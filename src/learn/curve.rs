//! Independent learning runs and their learning curves, as in the paper's Figs. 7, 9 and 11:
//! the cost of each episode, as mean and a 70 % band (15th to 85th percentile) over 20
//! runs, and the number of episodes until the greedy policy is optimal for good.
//!
//! See [`run_many`], [`Runs::curve`], [`Runs::convergence`] and [`quantile_sorted`].

use std::ops::ControlFlow;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::env::{CostKind, Environment};
use super::error::{ConfigError, LearnError};
use super::qlambda::{EpisodeRecord, QLambda, QLambdaConfig};
use super::table::QTable;
use super::walk::Oracle;

/// Index of a run in a batch, from 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct RunId(pub u32);

/// How many runs of how many episodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunsConfig {
    /// Independent runs, each from an empty table. Default 20 (Simonič 2024, Figs. 7, 9, 11).
    pub runs: u32,
    /// Episodes per run. Default 30.
    pub episodes: u32,
}

impl Default for RunsConfig {
    fn default() -> Self {
        RunsConfig {
            runs: 20,
            episodes: 30,
        }
    }
}

/// Most independent runs in a batch (`RunsConfig::runs`): every run keeps its table and
/// every episode's record.
pub const MAX_RUNS: u32 = 1_000;

/// Most episodes per run (`RunsConfig::episodes`).
pub const MAX_EPISODES: u32 = 10_000;

/// One run: its seed, every episode, and the oracle's verdict after every episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The run's index.
    pub run: RunId,
    /// The seed drawn for it.
    pub seed: u64,
    /// Its episodes in order.
    pub episodes: Vec<EpisodeRecord>,
    /// The oracle's verdict on the greedy policy after each episode.
    pub greedy_optimal: Vec<Option<bool>>,
    /// The greedy policy's cost in edges after each episode, as the oracle gave it
    /// ([`Verdict::cost`](super::Verdict::cost): ∞ if it may never complete the task,
    /// `None` if the oracle did not say).
    #[serde(default)]
    pub greedy_cost: Vec<Option<f64>>,
    /// The table at the end of the run.
    pub table: QTable,
}

impl RunRecord {
    /// The first episode (1-based) after which the greedy policy was optimal and stayed so
    /// to the end of the run; `None` if it never was, or if the oracle did not judge.
    pub fn converged_after(&self) -> Option<u32> {
        let last_bad = self.greedy_optimal.iter().rposition(|v| *v != Some(true));
        let first_good = match last_bad {
            None => 0,
            Some(i) => i + 1,
        };
        (first_good < self.greedy_optimal.len()).then(|| first_good as u32 + 1)
    }
}

/// A batch of independent runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Runs {
    /// The learner's configuration.
    pub learner: QLambdaConfig,
    /// The runs in order.
    pub runs: Vec<RunRecord>,
}

/// Run `config.runs` independent learners for `config.episodes` episodes each.
///
/// `make_env(run)` builds a fresh environment per run, so no run sees another's discovered
/// states; `oracle` judges the greedy policy after every episode (pass `&mut ()` to skip).
/// **Seeding.** [`run_many`] draws one `u64` seed per run from the caller's RNG, in run
/// order, before any run starts; run r learns with `ChaCha8Rng::seed_from_u64(seed_r)` and
/// its oracle evaluates with the same seed on ChaCha stream 1, so judging convergence does
/// not change what is learned, and the first runs of a larger batch equal a smaller batch.
///
/// **Convergence.** After each episode the [`Oracle`] judges the greedy policy. A run has
/// converged after episode n (1-based) if the policy is optimal after n and after every
/// later episode of the run ("stays so" can only be checked up to the last episode run).
/// Runs that never converge count as +∞ in the median and band, which are then `None` if
/// they land among those runs.
///
/// Returns the runs and each run's environment, in run order: in an environment that
/// numbers states as it discovers them, a run's table is meaningful only together with its
/// own environment (for a later [`greedy_walk`](super::greedy_walk) or state lookup).
pub fn run_many<E, F, O>(
    learner: &QLambdaConfig,
    config: &RunsConfig,
    make_env: F,
    oracle: &mut O,
    rng: &mut impl Rng,
) -> Result<(Runs, Vec<E>), LearnError<E::Error>>
where
    E: Environment,
    F: FnMut(RunId) -> Result<E, E::Error>,
    O: Oracle<E>,
{
    run_many_observed(learner, config, make_env, oracle, &mut (), rng)
}

/// Watches a batch of learning runs episode by episode (a progress bar, a recording, a
/// budget). It receives, and what is learned does not depend on it, except that
/// [`EpisodeObserver::proceed`] may end the batch after an episode. `()` watches nothing.
pub trait EpisodeObserver {
    /// Episode `episode` (from 0) of run `run` begins.
    fn episode_started(&mut self, _run: RunId, _episode: u32) {}
    /// Episode `episode` of run `run` ended as `record` says, and the learner was paid
    /// `reward` at its end (the goal reward, or 0 when the goal was not reached).
    fn episode_finished(
        &mut self,
        _run: RunId,
        _episode: u32,
        _record: &EpisodeRecord,
        _reward: f64,
    ) {
    }
    /// Asked after every episode (after [`EpisodeObserver::episode_finished`]):
    /// `Break` ends the batch there with [`LearnError::Stopped`], which keeps every
    /// episode run so far. Default `Continue`.
    fn proceed(&mut self) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

impl EpisodeObserver for () {}

/// [`run_many`], telling `observer` about every episode.
pub fn run_many_observed<E, F, O>(
    learner: &QLambdaConfig,
    config: &RunsConfig,
    mut make_env: F,
    oracle: &mut O,
    observer: &mut dyn EpisodeObserver,
    rng: &mut impl Rng,
) -> Result<(Runs, Vec<E>), LearnError<E::Error>>
where
    E: Environment,
    F: FnMut(RunId) -> Result<E, E::Error>,
    O: Oracle<E>,
{
    learner.validate()?;
    if !(1..=MAX_RUNS).contains(&config.runs) {
        return Err(ConfigError {
            field: "runs",
            value: f64::from(config.runs),
            expected: "1 to 1000 (MAX_RUNS)",
        }
        .into());
    }
    if !(1..=MAX_EPISODES).contains(&config.episodes) {
        return Err(ConfigError {
            field: "episodes",
            value: f64::from(config.episodes),
            expected: "1 to 10 000 (MAX_EPISODES)",
        }
        .into());
    }
    let seeds: Vec<u64> = (0..config.runs).map(|_| rng.random()).collect();
    let mut runs = Vec::with_capacity(seeds.len());
    let mut envs = Vec::with_capacity(seeds.len());
    for (r, &seed) in seeds.iter().enumerate() {
        let run = RunId(r as u32);
        let mut env = make_env(run).map_err(LearnError::Environment)?;
        let mut learn_rng = ChaCha8Rng::seed_from_u64(seed);
        let mut judge_rng = ChaCha8Rng::seed_from_u64(seed);
        judge_rng.set_stream(1);
        let mut q = QLambda::new(*learner)?;
        let mut episodes = Vec::with_capacity(config.episodes as usize);
        let mut greedy_optimal = Vec::with_capacity(config.episodes as usize);
        let mut greedy_cost = Vec::with_capacity(config.episodes as usize);
        for e in 0..config.episodes {
            observer.episode_started(run, e);
            let record = q.run_episode(&mut env, &mut learn_rng)?;
            let reward = if record.goal_reached() {
                learner.reward.on_goal(record.steps)
            } else {
                0.0
            };
            observer.episode_finished(run, e, &record, reward);
            episodes.push(record);
            let verdict = oracle
                .judge(&mut env, q.table(), &mut judge_rng)
                .map_err(LearnError::Environment)?;
            greedy_optimal.push(verdict.optimal);
            greedy_cost.push(verdict.cost);
            if observer.proceed().is_break() {
                runs.push(RunRecord {
                    run,
                    seed,
                    episodes,
                    greedy_optimal,
                    greedy_cost,
                    table: q.into_table(),
                });
                return Err(LearnError::Stopped {
                    runs: Box::new(Runs {
                        learner: *learner,
                        runs,
                    }),
                });
            }
        }
        runs.push(RunRecord {
            run,
            seed,
            episodes,
            greedy_optimal,
            greedy_cost,
            table: q.into_table(),
        });
        envs.push(env);
    }
    Ok((
        Runs {
            learner: *learner,
            runs,
        },
        envs,
    ))
}

/// Which percentiles bound the band. Default 15th and 85th (a 70 % band, as in the paper).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BandConfig {
    /// Lower quantile in [0, 1]. Default 0.15.
    pub lower: f64,
    /// Upper quantile in [0, 1], ≥ `lower`. Default 0.85.
    pub upper: f64,
}

impl Default for BandConfig {
    fn default() -> Self {
        BandConfig {
            lower: 0.15,
            upper: 0.85,
        }
    }
}

impl BandConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        let unit = |x: f64| (0.0..=1.0).contains(&x);
        if !unit(self.lower) {
            return Err(ConfigError {
                field: "band.lower",
                value: self.lower,
                expected: "a quantile in [0, 1]",
            });
        }
        if !unit(self.upper) || self.upper < self.lower {
            return Err(ConfigError {
                field: "band.upper",
                value: self.upper,
                expected: "a quantile in [band.lower, 1]",
            });
        }
        Ok(())
    }
}

/// The quantile `q` ∈ [0, 1] of ascending `sorted` samples, linearly interpolated between
/// order statistics (Hyndman & Fan 1996, type 7): h = (n − 1) q,
/// Q = x_⌊h⌋ + (h − ⌊h⌋)(x_⌊h⌋+1 − x_⌊h⌋). `None` for no samples. Infinite samples are
/// allowed; a quantile that falls exactly on a finite one stays finite.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let frac = h - lo as f64;
    if frac == 0.0 || lo + 1 >= n || sorted[lo] == sorted[lo + 1] {
        return Some(sorted[lo.min(n - 1)]);
    }
    Some(sorted[lo] + frac * (sorted[lo + 1] - sorted[lo])) // type-7 interpolation
}

/// Summary of one quantity over runs.
///
/// **Percentiles** are linearly interpolated between order statistics (Hyndman & Fan 1996,
/// type 7, numpy's default): for sorted samples x₀ ≤ … ≤ x_{n−1} and quantile q,
/// h = (n − 1) q, Q(q) = x_⌊h⌋ + (h − ⌊h⌋)(x_⌊h⌋+1 − x_⌊h⌋).
///
/// # References
/// - R. J. Hyndman, Y. Fan (1996). Sample quantiles in statistical packages. The American
///   Statistician 50(4), 361–365.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// Arithmetic mean.
    pub mean: f64,
    /// Lower percentile ([`BandConfig::lower`]).
    pub lower: f64,
    /// Upper percentile ([`BandConfig::upper`]).
    pub upper: f64,
    /// Smallest sample.
    pub min: f64,
    /// Largest sample.
    pub max: f64,
}

impl Band {
    /// The band of `samples` (in any order); `None` if empty.
    pub fn of(samples: &[f64], band: &BandConfig) -> Option<Band> {
        let mut v = samples.to_vec();
        v.sort_by(f64::total_cmp);
        Some(Band {
            mean: v.iter().sum::<f64>() / v.len() as f64,
            lower: quantile_sorted(&v, band.lower)?,
            upper: quantile_sorted(&v, band.upper)?,
            min: *v.first()?,
            max: *v.last()?,
        })
    }
}

/// Statistics of one episode index over all runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStats {
    /// Episode number, from 1.
    pub episode: u32,
    /// Edges executed.
    pub edges: Band,
    /// Path length in m.
    pub length_m: Band,
    /// Robot time in s.
    pub robot_time_s: Band,
    /// Fraction of runs whose episode reached the goal.
    pub success_rate: f64,
}

impl EpisodeStats {
    /// The band of one cost component.
    pub fn band(&self, kind: CostKind) -> &Band {
        match kind {
            CostKind::Edges => &self.edges,
            CostKind::LengthM => &self.length_m,
            CostKind::RobotTimeS => &self.robot_time_s,
        }
    }
}

/// A learning curve: cost per episode over runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearningCurve {
    /// The percentiles of the band.
    pub band: BandConfig,
    /// One entry per episode, in order.
    pub episodes: Vec<EpisodeStats>,
}

/// Episodes to converge over runs.
///
/// **Convergence.** After each episode the [`Oracle`] judges the greedy policy. A run has
/// converged after episode n (1-based) if the policy is optimal after n and after every
/// later episode of the run ("stays so" can only be checked up to the last episode run).
/// Runs that never converge count as +∞ in the median and band, which are then `None` if
/// they land among those runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConvergenceSummary {
    /// Runs in the batch.
    pub runs: u32,
    /// Runs that converged.
    pub converged: u32,
    /// Median episodes to converge, `None` if the median run did not converge.
    pub median: Option<f64>,
    /// Lower percentile, `None` if it falls among runs that did not converge.
    pub lower: Option<f64>,
    /// Upper percentile, `None` if it falls among runs that did not converge.
    pub upper: Option<f64>,
}

impl Runs {
    /// The learning curve of the batch (episode n over every run that has an episode n).
    pub fn curve(&self, band: &BandConfig) -> Result<LearningCurve, ConfigError> {
        self.curve_where(band, |_, _| true)
    }

    /// The learning curve over the episodes for which `keep(run index, episode index)` (both
    /// from 0) holds: episode n's band is over the runs whose episode n is kept, and an
    /// episode kept in no run is left out. For a curve split by hidden state drawn per
    /// episode (Simonič 2024, Fig. 9: the door locked or not).
    pub fn curve_where(
        &self,
        band: &BandConfig,
        keep: impl Fn(usize, usize) -> bool,
    ) -> Result<LearningCurve, ConfigError> {
        band.validate()?;
        let n = self
            .runs
            .iter()
            .map(|r| r.episodes.len())
            .max()
            .unwrap_or(0);
        let mut episodes = Vec::with_capacity(n);
        let mut samples: [Vec<f64>; 3] = Default::default();
        for i in 0..n {
            let records: Vec<&EpisodeRecord> = self
                .runs
                .iter()
                .enumerate()
                .filter(|&(r, _)| keep(r, i))
                .filter_map(|(_, r)| r.episodes.get(i))
                .collect();
            if records.is_empty() {
                continue;
            }
            for (k, kind) in CostKind::ALL.iter().enumerate() {
                samples[k].clear();
                samples[k].extend(records.iter().map(|e| e.cost.get(*kind)));
            }
            let successes = records.iter().filter(|e| e.goal_reached()).count();
            // Every episode index below n has at least one record.
            let of = |k: usize| Band::of(&samples[k], band);
            let (Some(edges), Some(length_m), Some(robot_time_s)) = (of(0), of(1), of(2)) else {
                continue;
            };
            episodes.push(EpisodeStats {
                episode: i as u32 + 1,
                edges,
                length_m,
                robot_time_s,
                success_rate: successes as f64 / records.len() as f64,
            });
        }
        Ok(LearningCurve {
            band: *band,
            episodes,
        })
    }

    /// Episodes to converge: median and band over runs.
    pub fn convergence(&self, band: &BandConfig) -> Result<ConvergenceSummary, ConfigError> {
        band.validate()?;
        let mut v: Vec<f64> = self
            .runs
            .iter()
            .map(|r| r.converged_after().map_or(f64::INFINITY, f64::from))
            .collect();
        v.sort_by(f64::total_cmp);
        let finite = |x: Option<f64>| x.filter(|x| x.is_finite());
        Ok(ConvergenceSummary {
            runs: self.runs.len() as u32,
            converged: v.iter().filter(|x| x.is_finite()).count() as u32,
            median: finite(quantile_sorted(&v, 0.5)),
            lower: finite(quantile_sorted(&v, band.lower)),
            upper: finite(quantile_sorted(&v, band.upper)),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Type 7 by hand: n = 5, q = 0.15 → h = 0.6 → 1 + 0.6 (2 − 1) = 1.6;
    /// q = 0.85 → h = 3.4 → 4 + 0.4 (10 − 4) = 6.4.
    #[test]
    fn type7_quantiles_by_hand() {
        let x = [1.0, 2.0, 3.0, 4.0, 10.0];
        assert!((quantile_sorted(&x, 0.15).unwrap() - 1.6).abs() < 1e-12);
        assert!((quantile_sorted(&x, 0.85).unwrap() - 6.4).abs() < 1e-12);
        assert_eq!(quantile_sorted(&x, 0.5), Some(3.0));
        assert_eq!(quantile_sorted(&x, 0.0), Some(1.0));
        assert_eq!(quantile_sorted(&x, 1.0), Some(10.0));
        assert_eq!(quantile_sorted(&[7.0], 0.3), Some(7.0));
        assert_eq!(quantile_sorted(&[], 0.3), None);
        // 20 runs: q = 0.15 → h = 2.85 → x₂ + 0.85 (x₃ − x₂).
        let y: Vec<f64> = (0..20).map(f64::from).collect();
        assert!((quantile_sorted(&y, 0.15).unwrap() - 2.85).abs() < 1e-12);
    }

    #[test]
    fn quantile_on_a_finite_sample_next_to_infinity_stays_finite() {
        let x = [1.0, 2.0, f64::INFINITY];
        assert_eq!(quantile_sorted(&x, 0.5), Some(2.0));
        assert_eq!(quantile_sorted(&x, 0.75), Some(f64::INFINITY));
        let y = [1.0, f64::INFINITY, f64::INFINITY];
        assert_eq!(quantile_sorted(&y, 0.8), Some(f64::INFINITY));
    }

    fn record(verdicts: &[Option<bool>]) -> RunRecord {
        RunRecord {
            run: RunId(0),
            seed: 0,
            episodes: Vec::new(),
            greedy_optimal: verdicts.to_vec(),
            greedy_cost: Vec::new(),
            table: QTable::new(0.0),
        }
    }

    #[test]
    fn converged_after_is_the_start_of_the_final_optimal_stretch() {
        let (t, f) = (Some(true), Some(false));
        assert_eq!(record(&[f, t, f, t, t]).converged_after(), Some(4));
        assert_eq!(record(&[t, t]).converged_after(), Some(1));
        assert_eq!(record(&[t, f]).converged_after(), None);
        assert_eq!(record(&[None, None]).converged_after(), None);
        assert_eq!(record(&[]).converged_after(), None);
    }
}
