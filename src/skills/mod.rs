//! Leaf skills: force policies and their learners, and the task-frame controller they run in.
//!
//! * task-frame specifications ([`TaskSpec`]) executed by the [`TffController`] on any
//!   [`crate::world::Plant`];
//! * cutting force policies (Padalkar et al. 2020, Eqs. 9–14) and their reward (Eq. 8);
//! * the optimisers [`Power`] (Eq. 7), [`Reinforce`] (the per-step-noise baseline) and
//!   [`Pi2`] (Kalakrishnan et al. 2011; DMP-weights variant of Hazara & Kyrki 2016);
//! * force-profile skills ([`ForceProfileSkill`]: a demonstrated path with low stiffness and
//!   learned feed-forward forces) and the door cost ([`DoorCost`]);
//! * the edge-primitive trait [`Primitive`] (CDMP replay, TFF task, force profile);
//! * skill files ([`SkillFile`]) and their training loops ([`train`]).
//!
//! **Separation** (after dmpbbo): the optimisers see only a parameter vector (through
//! [`Parameterized`]) and the costs or returns of roll-outs; the task (cost or reward) is
//! computed from a trace that the caller records while executing (a [`StepObserver`]); the
//! execution is the controller's. The learners are pure computation: all randomness comes from
//! a caller's `&mut impl Rng`, so the same seed gives the same result.

mod cutting;
mod error;
mod force_profile;
mod pi2;
mod policy;
mod power;
mod primitive;
mod reinforce;
mod skill_file;
mod tff;

pub use cutting::{
    CuttingGeometry, CuttingInput, CuttingReward, CuttingStep, CuttingTrace, GaussianCuttingPolicy,
    LinearCuttingPolicy, GAUSSIAN_COUNT, GAUSSIAN_SIGMA,
};
pub use error::SkillError;
pub use force_profile::{
    DoorCost, DoorCostTrace, ForceProfileSkill, ProfileError, ProfileObserver, ProfileOutcome,
    ProfileStep, Waypoint,
};
pub use pi2::{
    difference_matrix, kernel_time_average, probabilities, projection_matrix, Boundary,
    ControlCost, ControlCostMatrices, CostWeighting, Pi2, Pi2AxisSpec, Pi2Config, Pi2Rollout,
    Pi2Update,
};
pub use policy::{AxisPolicy, DifferentiablePolicy, Parameterized, TaskState, TrajectoryPolicy};
pub use power::{Power, PowerConfig, PowerTrial, PowerUpdate, ReturnTransform, StdAdaptation};
pub use primitive::{
    BuiltPolicy, CdmpReplay, PolicySpec, Primitive, PrimitiveError, PrimitiveOutcome, TffPrimitive,
};
pub use reinforce::{
    Baseline, Eligibility, NoisyPolicy, Reinforce, ReinforceConfig, ReinforceUpdate,
};
pub use skill_file::{
    builtin_skill, builtin_skill_names, cutting_rollout, door_rollout, run_skill, train, train_on,
    train_recorded, EpisodeReport, LearnerSpec, SkillCost, SkillFile, SkillFileError, SkillPlant,
    SkillTask, TrainError, TrainResult, WorldSource, MAX_EVALUATIONS, MAX_ROLLOUTS_PER_UPDATE,
    MAX_ROLLOUT_S, MAX_UPDATES,
};
pub use tff::{
    Condition, ForceProfile, SafetyLimits, SafetyViolation, SetPoint, SpecError, StepObserver,
    StopReason, TaskSpec, TffConfig, TffController, TffError, TffOutcome, TffStep, Until,
    VelocityProfile, Workspace,
};
