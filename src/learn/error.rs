//! Errors of the learning level.

use super::env::StateId;

/// A configuration value out of its valid range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("invalid learner configuration: `{field}` = {value}, expected {expected}")]
pub struct ConfigError {
    /// The field, as named in the config struct.
    pub field: &'static str,
    /// The value given.
    pub value: f64,
    /// What would be valid.
    pub expected: &'static str,
}

/// Why learning stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LearnError<E: std::error::Error + 'static> {
    /// The environment failed (a plant error, an unknown state); its error is the source.
    #[error("the environment failed")]
    Environment(#[source] E),
    /// The configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The environment handed out a state id at or beyond the configured table limit
    /// (`QLambdaConfig::max_states`); ids must be dense.
    #[error("the environment returned state {} but the table holds at most {limit} states; state ids must be dense", state.0)]
    TooManyStates {
        /// The offending id.
        state: StateId,
        /// The configured limit.
        limit: u32,
    },
    /// The observer ended the batch ([`EpisodeObserver::proceed`](super::EpisodeObserver::proceed)).
    /// `runs` holds every episode run so far: the runs finished, and the run it ended last,
    /// with its table as it was then.
    #[error("the batch was stopped after {} episodes", runs.runs.iter().map(|r| r.episodes.len()).sum::<usize>())]
    Stopped {
        /// The runs so far.
        runs: Box<super::Runs>,
    },
    /// The table would exceed 2³² state-action pairs.
    #[error("the Q table would exceed 2^32 state-action pairs")]
    TooManyEntries,
}
