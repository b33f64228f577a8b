//! Cartesian dynamic movement primitives: a position DMP and a unit-quaternion orientation
//! DMP driven by one canonical phase, fitted from a sampled pose trajectory, rolled out with
//! a fixed step or stepped inside a control loop, with temporal and non-uniform speed
//! scaling. These encode the edges a = {w, g, τ} of the task graph (Simonič et al. 2024,
//! Eq. 11).
//!
//! The equations (Ude et al. 2014), in normalised time σ with dσ/dt = ν(x) / τ:
//!
//! - canonical phase: τẋ = −α_x x (Eq. 3), solved exactly, x = exp(−α_x σ);
//! - position: τż = α_z (β_z (g − y) − z) + f(x), τẏ = z (Eqs. 1–2);
//! - orientation: τη̇ = α_z (β_z 2 log(g_o ⊗ q̄) − η) + f_o(x), τq̇ = ½ η ⊗ q (Eqs. 16–17),
//!   integrated with the exponential map (Eq. 20) so q stays unit, and with the logarithm
//!   on S³ (Eq. 19, [`quat_log_s3`]) so turns through 180° stay continuous;
//! - forcing terms: f(x) = Σ w_i Ψ_i(x) / Σ Ψ_i(x) · x, Ψ_i = exp(−h_i (x − c_i)²)
//!   (Eqs. 4–5), centres evenly spaced in time, widths from the neighbour spacing;
//! - speed scaling: τ_eff = τ / ν(x) ([`SpeedProfile`]; Nemec et al. 2013).
//!
//! Pure computation: no I/O beyond parsing and formatting strings, no global state, and
//! [`CartesianDmp::step`] allocates nothing.
//!
//! ```
//! use contex::dmp::{rms_errors, CartesianDmp, DmpConfig, PoseTrajectory};
//! let csv = "t,x,y,z,qw,qx,qy,qz\n\
//!            0.0,0.0,0,0,1,0,0,0\n\
//!            0.5,0.05,0,0,1,0,0,0\n\
//!            1.0,0.1,0,0,1,0,0,0\n";
//! let demo = PoseTrajectory::parse_csv(csv)?;
//! let dmp = CartesianDmp::fit(&demo, &DmpConfig::with_basis(10))?;
//! let rollout = dmp.rollout(0.001, 1.0)?;
//! let errors = rms_errors(&demo, &rollout)?;
//! assert!(errors.rms_position_m < 0.01);
//! let text = rollout.to_csv();
//! assert!(text.starts_with("t,x,y,z,qw,qx,qy,qz\n"));
//! # Ok::<(), contex::dmp::DmpError>(())
//! ```
//!
//! # References
//! - A. Ude, B. Nemec, T. Petrič, J. Morimoto (2014). Orientation in Cartesian space dynamic
//!   movement primitives. IEEE ICRA, pp. 2997–3004. doi:10.1109/ICRA.2014.6907291
//! - B. Nemec, A. Gams, A. Ude (2013). Velocity adaptation for self-improvement of skills
//!   learned from user demonstrations. IEEE-RAS Humanoids, pp. 423–428.
//! - M. Simonič, A. Ude, B. Nemec (2024). Hierarchical learning of robotic contact policies.
//!   Robotics and Computer-Integrated Manufacturing 86, 102657.

mod basis;
mod cartesian;
mod config;
mod error;
mod fit;
mod quat;
mod speed;
mod trajectory;

pub use basis::phase_at;
pub use cartesian::{CartesianDmp, DmpState, MAX_ROLLOUT_STEPS, MAX_SUBSTEPS};
pub use config::{DmpConfig, Integrator, Regression, MAX_BASIS, MIN_BASIS};
pub use error::DmpError;
pub use fit::MIN_FIT_SAMPLES;
pub use quat::{align_hemisphere, orientation_error, quat_log_s3};
pub use speed::{SampledSpeedProfile, SpeedProfile, UniformSpeed};
pub use trajectory::{
    rms_errors, PoseTrajectory, RmsErrors, POSE_CSV_HEADER, QUATERNION_NORM_TOLERANCE,
};
