//! PoWER: Policy learning by Weighting Exploration with the Returns (Kober & Peters), as used
//! for cutting by Padalkar et al. 2020 (Eq. 7).
//!
//! Each trial executes θ + ε with ε ~ N(0, Σ), Σ diagonal, drawn once per trial (parameter-space
//! exploration: the policy is deterministic within a trial). The update is the return-weighted
//! average of the explorations
//!
//! θ ← θ + Σ_k ε_k R_k / Σ_k R_k,  ε_k = θ_k − θ  (Padalkar et al. 2020, Eq. 7)
//!
//! over the best `kept_rollouts` trials seen so far (the importance sampling of Kober & Peters:
//! earlier trials stay in the average as long as they are among the best; their ε is taken
//! relative to the current θ).
//!
//! **Returns must be positive** for the weights R_k / Σ R_k to be a distribution.
//! [`ReturnTransform::Raw`] uses them as they are and rejects a negative one;
//! [`ReturnTransform::Exponential`] maps them to exp(h (R − max R)/(max R − min R)) ∈ (0, 1]
//! first (the min–max exponential transform also used by PI²), which accepts any sign.
//!
//! PoWER sees only θ and returns, never the task:
//!
//! ```
//! use contex::skills::{Power, PowerConfig, PowerTrial};
//! use rand::SeedableRng;
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
//! let mut power = Power::new(vec![0.0; 2], vec![0.5; 2], PowerConfig::default()).unwrap();
//! for _ in 0..30 {
//!     let trials: Vec<PowerTrial> = (0..10)
//!         .map(|_| {
//!             let theta = power.sample(&mut rng);
//!             let ret = -((theta[0] - 1.0).powi(2) + (theta[1] + 1.0).powi(2));
//!             PowerTrial { parameters: theta, ret }
//!         })
//!         .collect();
//!     power.update(&trials).unwrap();
//! }
//! assert!((power.parameters()[0] - 1.0).abs() < 0.2);
//! ```
//!
//! # References
//! - J. Kober, J. Peters (2009/2011). Policy search for motor primitives in robotics. NIPS 2008;
//!   Machine Learning 84.
//! - A. Padalkar et al. (2020). Learning to close the gap: combining task frame formalism and
//!   reinforcement learning for compliant vegetable cutting. ICINCO.

use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::error::SkillError;

/// How returns are made positive before weighting.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ReturnTransform {
    /// Use the returns as they are; a negative return is an error.
    Raw,
    /// R' = exp(h (R − max R)/(max R − min R)) over the kept trials; all 1 if they are equal.
    /// h (dimensionless, typical 5–10) sets how greedy the average is.
    Exponential {
        /// The sharpness h.
        h: f64,
    },
}

/// How the exploration standard deviations change after an update.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum StdAdaptation {
    /// Σ stays as given (Padalkar et al. 2020, Eq. 7 updates only θ).
    Fixed,
    /// σ ← max(factor · σ, min_std) per parameter.
    Decay {
        /// Factor per update, in (0, 1].
        factor: f64,
        /// Lower bound per parameter, in parameter units.
        min_std: f64,
    },
    /// Return-weighted variance (Kober & Peters 2011, Sec. 4): σ_j² ← Σ_k ε_kj² R_k / Σ_k R_k over
    /// the kept trials, bounded below by `min_std`.
    ReturnWeighted {
        /// Lower bound per parameter, in parameter units.
        min_std: f64,
    },
}

/// PoWER settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PowerConfig {
    /// How many of the best trials so far enter the average (importance sampling); default 10.
    pub kept_rollouts: usize,
    /// Return transform; default `Exponential { h: 10 }`.
    pub transform: ReturnTransform,
    /// Exploration adaptation; default `Fixed`.
    pub adaptation: StdAdaptation,
    /// Kept trials older than this many updates leave the memory (0: only the current
    /// batch is averaged). Default none: Kober & Peters' importance sampling over the whole
    /// run, which suits a deterministic task; where every trial meets a different world (a
    /// new vegetable), an old high return is partly luck that no later trial re-tests.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_age: Option<usize>,
}

impl Default for PowerConfig {
    fn default() -> Self {
        Self {
            kept_rollouts: 10,
            transform: ReturnTransform::Exponential { h: 10.0 },
            adaptation: StdAdaptation::Fixed,
            max_age: None,
        }
    }
}

/// One executed trial: the parameters θ + ε that were run and the return they earned.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PowerTrial {
    /// The executed parameters θ_k = θ + ε_k.
    pub parameters: Vec<f64>,
    /// The return R_k (higher is better).
    pub ret: f64,
}

/// What an update did.
#[derive(Clone, Debug, PartialEq)]
pub struct PowerUpdate {
    /// The change of θ.
    pub delta: Vec<f64>,
    /// Best raw return among the kept trials.
    pub best_return: f64,
    /// Mean raw return of the trials passed to this update.
    pub mean_return: f64,
}

/// The PoWER optimiser: θ, Σ and the memory of the best trials.
#[derive(Clone, Debug, PartialEq)]
pub struct Power {
    theta: Vec<f64>,
    std: Vec<f64>,
    config: PowerConfig,
    kept: Vec<PowerTrial>,
    /// The update each kept trial was run before (its index from 0), parallel to `kept`.
    kept_born: Vec<usize>,
    updates: usize,
}

impl Power {
    /// Start from `theta` with exploration standard deviations `std` (same length, ≥ 0).
    pub fn new(theta: Vec<f64>, std: Vec<f64>, config: PowerConfig) -> Result<Self, SkillError> {
        super::policy::check_parameters(theta.len(), &theta)?;
        if std.len() != theta.len() {
            return Err(SkillError::WrongParameterCount {
                expected: theta.len(),
                got: std.len(),
            });
        }
        if let Some(&s) = std.iter().find(|s| !(s.is_finite() && **s >= 0.0)) {
            return Err(SkillError::BadConfig {
                what: "exploration std",
                value: s,
                expected: "a finite value >= 0",
            });
        }
        if config.kept_rollouts == 0 {
            return Err(SkillError::BadConfig {
                what: "kept_rollouts",
                value: 0.0,
                expected: "at least 1",
            });
        }
        if let ReturnTransform::Exponential { h } = config.transform {
            if !(h.is_finite() && h > 0.0) {
                return Err(SkillError::BadConfig {
                    what: "transform.h",
                    value: h,
                    expected: "a finite value > 0",
                });
            }
        }
        Ok(Self {
            theta,
            std,
            config,
            kept: Vec::new(),
            kept_born: Vec::new(),
            updates: 0,
        })
    }

    /// The current mean parameters θ.
    pub fn parameters(&self) -> &[f64] {
        &self.theta
    }

    /// The current exploration standard deviations (diagonal of Σ^½).
    pub fn exploration_std(&self) -> &[f64] {
        &self.std
    }

    /// The trials currently kept for importance sampling, best first.
    pub fn kept_trials(&self) -> &[PowerTrial] {
        &self.kept
    }

    /// Draw the parameters of one trial, θ + ε with ε ~ N(0, Σ), into `out`.
    pub fn sample_into<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) {
        for ((o, t), s) in out.iter_mut().zip(&self.theta).zip(&self.std) {
            let z: f64 = rng.sample(StandardNormal);
            *o = t + s * z;
        }
    }

    /// Draw the parameters of one trial, θ + ε with ε ~ N(0, Σ).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f64> {
        let mut out = vec![0.0; self.theta.len()];
        self.sample_into(rng, &mut out);
        out
    }

    /// Add `trials` to the memory, keep the best `kept_rollouts`, and apply Eq. 7.
    pub fn update(&mut self, trials: &[PowerTrial]) -> Result<PowerUpdate, SkillError> {
        if trials.is_empty() {
            return Err(SkillError::NoRollouts);
        }
        for t in trials {
            super::policy::check_parameters(self.theta.len(), &t.parameters)?;
            if !t.ret.is_finite() {
                return Err(SkillError::NotFinite {
                    what: "a PoWER return",
                    value: t.ret,
                });
            }
        }
        let mean_return = trials.iter().map(|t| t.ret).sum::<f64>() / trials.len() as f64;
        let now = self.updates;
        let young = |born: usize| self.config.max_age.is_none_or(|age| now - born <= age);
        let mut pool: Vec<(PowerTrial, usize)> = self
            .kept
            .iter()
            .cloned()
            .zip(self.kept_born.iter().copied())
            .filter(|(_, born)| young(*born))
            .chain(trials.iter().cloned().map(|t| (t, now)))
            .collect();
        // Stable sort, best first; ties keep their order so the result is deterministic.
        pool.sort_by(|a, b| b.0.ret.total_cmp(&a.0.ret));
        pool.truncate(self.config.kept_rollouts);
        let (pool, born): (Vec<PowerTrial>, Vec<usize>) = pool.into_iter().unzip();
        let weights = transformed_returns(&pool, self.config.transform)?;
        let sum: f64 = weights.iter().sum();
        if sum <= 0.0 {
            return Err(SkillError::ZeroReturnSum { count: pool.len() });
        }
        let n = self.theta.len();
        let mut delta = vec![0.0; n];
        let mut var = vec![0.0; n];
        for (t, w) in pool.iter().zip(&weights) {
            for j in 0..n {
                let eps = t.parameters[j] - self.theta[j];
                delta[j] += eps * w / sum; // Eq. (7)
                var[j] += eps * eps * w / sum;
            }
        }
        for (t, d) in self.theta.iter_mut().zip(&delta) {
            *t += d;
        }
        match self.config.adaptation {
            StdAdaptation::Fixed => {}
            StdAdaptation::Decay { factor, min_std } => {
                for s in &mut self.std {
                    *s = (*s * factor).max(min_std);
                }
            }
            StdAdaptation::ReturnWeighted { min_std } => {
                for (s, v) in self.std.iter_mut().zip(&var) {
                    *s = v.sqrt().max(min_std);
                }
            }
        }
        let best_return = pool[0].ret;
        self.kept = pool;
        self.kept_born = born;
        self.updates += 1;
        Ok(PowerUpdate {
            delta,
            best_return,
            mean_return,
        })
    }
}

/// The positive weights R'_k of the kept trials (see [`ReturnTransform`]).
fn transformed_returns(
    pool: &[PowerTrial],
    transform: ReturnTransform,
) -> Result<Vec<f64>, SkillError> {
    match transform {
        ReturnTransform::Raw => pool
            .iter()
            .enumerate()
            .map(|(index, t)| {
                if t.ret < 0.0 {
                    Err(SkillError::NegativeReturn {
                        index,
                        value: t.ret,
                    })
                } else {
                    Ok(t.ret)
                }
            })
            .collect(),
        ReturnTransform::Exponential { h } => {
            let max = pool.iter().map(|t| t.ret).fold(f64::NEG_INFINITY, f64::max);
            let min = pool.iter().map(|t| t.ret).fold(f64::INFINITY, f64::min);
            let range = max - min;
            Ok(pool
                .iter()
                .map(|t| {
                    if range > 0.0 {
                        (h * (t.ret - max) / range).exp()
                    } else {
                        1.0
                    }
                })
                .collect())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw() -> PowerConfig {
        PowerConfig {
            kept_rollouts: 10,
            transform: ReturnTransform::Raw,
            adaptation: StdAdaptation::Fixed,
            max_age: None,
        }
    }

    #[test]
    fn max_age_drops_old_trials_from_the_average() {
        // Update 1: θ = 0, one trial at 4 with R = 3 → θ = 4 (it is the whole pool).
        // Update 2: one trial at 2 (ε = −2) with R = 1. With memory the pool is {4: R 3,
        // 2: R 1}: δθ = (0·3 − 2·1)/4 = −0.5 → θ = 3.5. With max_age 0 the old trial is gone:
        // δθ = −2 → θ = 2.
        let trial = |x: f64, ret: f64| PowerTrial {
            parameters: vec![x],
            ret,
        };
        let mut with_memory = Power::new(vec![0.0], vec![1.0], raw()).unwrap();
        let mut fresh = Power::new(
            vec![0.0],
            vec![1.0],
            PowerConfig {
                max_age: Some(0),
                ..raw()
            },
        )
        .unwrap();
        for p in [&mut with_memory, &mut fresh] {
            p.update(&[trial(4.0, 3.0)]).unwrap();
            assert!((p.parameters()[0] - 4.0).abs() < 1e-12);
            p.update(&[trial(2.0, 1.0)]).unwrap();
        }
        assert!((with_memory.parameters()[0] - 3.5).abs() < 1e-12);
        assert!((fresh.parameters()[0] - 2.0).abs() < 1e-12);
        assert_eq!(fresh.kept_trials().len(), 1);
    }

    #[test]
    fn eq_7_update_by_hand() {
        // θ = 0; ε₁ = (1, 0), R₁ = 1; ε₂ = (0, 2), R₂ = 3:
        // δθ = (1·1 + 0·3, 0·1 + 2·3) / 4 = (0.25, 1.5).
        let mut p = Power::new(vec![0.0, 0.0], vec![1.0, 1.0], raw()).unwrap();
        let u = p
            .update(&[
                PowerTrial {
                    parameters: vec![1.0, 0.0],
                    ret: 1.0,
                },
                PowerTrial {
                    parameters: vec![0.0, 2.0],
                    ret: 3.0,
                },
            ])
            .unwrap();
        assert_eq!(u.delta, vec![0.25, 1.5]);
        assert_eq!(p.parameters(), &[0.25, 1.5]);
        // Second update: the kept trials are re-expressed relative to the new θ.
        // Pool (best first): (0,2) R 3, (1,0) R 1, (1,1) R 0 →
        // δθ = [(−0.25, 0.5)·3 + (0.75, −1.5)·1 + (0.75, −0.5)·0] / 4 = (0, 0).
        let u = p
            .update(&[PowerTrial {
                parameters: vec![1.0, 1.0],
                ret: 0.0,
            }])
            .unwrap();
        assert!(u.delta.iter().all(|d| d.abs() < 1e-15), "{:?}", u.delta);
    }

    #[test]
    fn importance_sampling_keeps_only_the_best_n() {
        let mut cfg = raw();
        cfg.kept_rollouts = 1;
        let mut p = Power::new(vec![0.0], vec![1.0], cfg).unwrap();
        p.update(&[
            PowerTrial {
                parameters: vec![2.0],
                ret: 5.0,
            },
            PowerTrial {
                parameters: vec![-7.0],
                ret: 4.0,
            },
        ])
        .unwrap();
        assert_eq!(p.parameters(), &[2.0]);
        assert_eq!(p.kept_trials().len(), 1);
    }

    #[test]
    fn exponential_transform_by_hand() {
        // Returns −1 and −3 (negative: Raw would reject them). h = ln 3:
        // R' = exp(ln3·0) = 1 and exp(ln3·(−1)) = 1/3 → weights 3/4, 1/4.
        let cfg = PowerConfig {
            kept_rollouts: 10,
            transform: ReturnTransform::Exponential { h: 3f64.ln() },
            adaptation: StdAdaptation::Fixed,
            max_age: None,
        };
        let mut p = Power::new(vec![0.0], vec![1.0], cfg).unwrap();
        let trials = [
            PowerTrial {
                parameters: vec![4.0],
                ret: -1.0,
            },
            PowerTrial {
                parameters: vec![-4.0],
                ret: -3.0,
            },
        ];
        p.update(&trials).unwrap();
        assert!((p.parameters()[0] - 2.0).abs() < 1e-12);
        let mut q = Power::new(vec![0.0], vec![1.0], raw()).unwrap();
        assert!(matches!(
            q.update(&trials),
            Err(SkillError::NegativeReturn { .. })
        ));
    }

    #[test]
    fn return_weighted_std_by_hand() {
        // ε = ±2 with equal returns: σ² = (4 + 4)/2 = 4 → σ = 2.
        let cfg = PowerConfig {
            kept_rollouts: 10,
            transform: ReturnTransform::Raw,
            adaptation: StdAdaptation::ReturnWeighted { min_std: 0.1 },
            max_age: None,
        };
        let mut p = Power::new(vec![0.0], vec![1.0], cfg).unwrap();
        p.update(&[
            PowerTrial {
                parameters: vec![2.0],
                ret: 1.0,
            },
            PowerTrial {
                parameters: vec![-2.0],
                ret: 1.0,
            },
        ])
        .unwrap();
        assert!((p.exploration_std()[0] - 2.0).abs() < 1e-12);
    }

    #[test]
    fn same_seed_same_samples() {
        use rand::SeedableRng;
        let p = Power::new(vec![1.0, 2.0], vec![0.3, 0.3], raw()).unwrap();
        let a = p.sample(&mut rand_chacha::ChaCha8Rng::seed_from_u64(7));
        let b = p.sample(&mut rand_chacha::ChaCha8Rng::seed_from_u64(7));
        assert_eq!(a, b);
    }
}
