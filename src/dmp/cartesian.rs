//! The Cartesian DMP: parameters, state, stepping and roll-out.

use serde::{Deserialize, Serialize};

use super::basis::{phase_at, Basis};
use super::fit::fit;
use super::quat::{align_hemisphere, orientation_error};
use super::{DmpConfig, DmpError, Integrator, PoseTrajectory, SpeedProfile};
use crate::math::{quat_exp, Pose, Quat, Twist, Vec3};

/// Most steps a single [`CartesianDmp::rollout`] may take (guards against a tiny `dt_secs`).
pub const MAX_ROLLOUT_STEPS: usize = 100_000_000;

/// Most substeps one [`CartesianDmp::step`] splits into, i.e. steps up to
/// ν dt / τ = `MAX_SUBSTEPS` / α_z (≈ 20 with the defaults) stay stable.
pub const MAX_SUBSTEPS: usize = 1000;

/// A Cartesian dynamic movement primitive: a position DMP and a unit-quaternion orientation
/// DMP driven by one canonical phase (Ude et al. 2014).
///
/// Canonical system, τẋ = −α_x x (Eq. 3). Position, with z the scaled velocity:
///
/// τż = α_z (β_z (g − y) − z) + f(x),  τẏ = z (Eqs. 1–2).
///
/// Orientation, with η the scaled angular velocity (world frame):
///
/// τη̇ = α_z (β_z 2 log(g_o ⊗ q̄) − η) + f_o(x),  τq̇ = ½ η ⊗ q (Eqs. 16–17),
///
/// and f, f_o the Gaussian-basis forcing terms of Eq. 4 with weights w. Its parameters are
/// a = {w, g, τ} (Simonič et al. 2024, Eq. 11), stored with the start pose and the
/// [`DmpConfig`]; that is what serialises. Non-uniform speed scaling replaces τ by
/// τ / ν(x) in all three systems (see [`SpeedProfile`]). Serialised fields: `config`,
/// `tau_secs`, `start`, `goal` (poses; quaternions as nalgebra writes them, (x, y, z, w)) and
/// `weights` (one `[x, y, z, ω_x, ω_y, ω_z]` row per basis function); loading validates them.
///
/// ```
/// use contex::dmp::{CartesianDmp, DmpConfig, PoseTrajectory};
/// use contex::math::{Pose, Quat, Vec3};
/// let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
/// let poses = times
///     .iter()
///     .map(|&t| {
///         let s = t * t * t * (10.0 - 15.0 * t + 6.0 * t * t); // minimum jerk
///         Pose {
///             position_m: Vec3::new(0.2 * s, 0.0, 0.1),
///             orientation: Quat::from_axis_angle(&Vec3::z_axis(), 1.0 * s),
///         }
///     })
///     .collect();
/// let demo = PoseTrajectory::new(times, poses)?;
/// let dmp = CartesianDmp::fit(&demo, &DmpConfig::with_basis(20))?;
/// let out = dmp.rollout(0.001, 2.0)?;
/// let end = out.poses.last().unwrap();
/// assert!((end.position_m - dmp.goal().position_m).norm() < 1e-3);
/// # Ok::<(), contex::dmp::DmpError>(())
/// ```
///
/// # References
/// - A. Ude, B. Nemec, T. Petrič, J. Morimoto (2014). Orientation in Cartesian space dynamic
///   movement primitives. IEEE ICRA, pp. 2997–3004. doi:10.1109/ICRA.2014.6907291
/// - M. Simonič, A. Ude, B. Nemec (2024). Hierarchical learning of robotic contact policies.
///   Robotics and Computer-Integrated Manufacturing 86, 102657.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CartesianDmpParams", into = "CartesianDmpParams")]
pub struct CartesianDmp {
    config: DmpConfig,
    tau_secs: f64,
    start: Pose,
    goal: Pose,
    weights: Vec<[f64; 6]>,
    basis: Basis,
    /// Fingerprint of everything the forcing term depends on (basis and weights), so a
    /// state can tell whether its cached forcing term came from this DMP.
    forcing_key: u64,
}

/// The serialised form of [`CartesianDmp`]; validated when loaded.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct CartesianDmpParams {
    /// Gains, basis and integrator.
    config: DmpConfig,
    /// τ, the duration of the demonstration, in s.
    tau_secs: f64,
    /// Start pose y_0, q_0.
    start: Pose,
    /// Goal pose g, g_o.
    goal: Pose,
    /// One row per basis function: weights of (x, y, z, ω_x, ω_y, ω_z).
    weights: Vec<[f64; 6]>,
}

impl TryFrom<CartesianDmpParams> for CartesianDmp {
    type Error = DmpError;
    fn try_from(p: CartesianDmpParams) -> Result<Self, DmpError> {
        CartesianDmp::from_parameters(p.config, p.tau_secs, p.start, p.goal, p.weights)
    }
}

impl From<CartesianDmp> for CartesianDmpParams {
    fn from(d: CartesianDmp) -> Self {
        CartesianDmpParams {
            config: d.config,
            tau_secs: d.tau_secs,
            start: d.start,
            goal: d.goal,
            weights: d.weights,
        }
    }
}

/// The state of a running [`CartesianDmp`]: phase, pose and scaled velocities.
///
/// Plain data (`Copy`), so a control loop can keep one on the stack; stepping it allocates
/// nothing. The state caches the forcing term at its current phase, tagged with the DMP it
/// came from, so a state stepped by a different or modified DMP recomputes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DmpState {
    time_s: f64,
    phase: f64,
    position_m: Vec3,
    z_m: Vec3,
    orientation: Quat,
    eta_rad: Vec3,
    /// ν / τ of the last step, in 1/s: turns z and η into velocities.
    rate_per_s: f64,
    cached_phase: f64,
    cached_key: u64,
    cached_forcing: [f64; 6],
}

impl DmpState {
    /// Time since the start of the roll-out, in s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Canonical phase x ∈ (0, 1]; 1 at the start.
    pub fn phase(&self) -> f64 {
        self.phase
    }

    /// Current pose (`tcp_in_world`).
    pub fn pose(&self) -> Pose {
        Pose {
            position_m: self.position_m,
            orientation: self.orientation,
        }
    }

    /// Current velocity: ẏ = ν z / τ and ω = ν η / τ, with ν of the last step.
    pub fn twist(&self) -> Twist {
        Twist {
            linear_m_per_s: self.z_m * self.rate_per_s,
            angular_rad_per_s: self.eta_rad * self.rate_per_s,
        }
    }

    /// Scaled velocities (z in m, η in rad): the DMP's internal velocity states, independent
    /// of the speed scaling.
    pub fn scaled_velocities(&self) -> (Vec3, Vec3) {
        (self.z_m, self.eta_rad)
    }
}

/// FNV-1a over the bits of the words.
fn fingerprint(words: impl Iterator<Item = u64>) -> u64 {
    words.fold(0xcbf2_9ce4_8422_2325, |h, w| {
        (h ^ w).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

impl CartesianDmp {
    /// Fits a DMP to a demonstration (at least 3 samples): τ is the demonstration's duration,
    /// start and goal are its first and last poses, and the weights are fitted by the
    /// configured regression to the target forcing terms computed by finite differences.
    /// Quaternions are first made hemisphere-consistent along the demonstration.
    pub fn fit(demo: &PoseTrajectory, config: &DmpConfig) -> Result<Self, DmpError> {
        let f = fit(demo, config)?;
        Self::from_parameters(*config, f.tau_secs, f.start, f.goal, f.weights)
    }

    /// A DMP from its parameters; `weights` has one row of (x, y, z, ω_x, ω_y, ω_z) weights
    /// per basis function. The goal quaternion's sign is kept: it decides on S³ which way the
    /// orientation turns (see [`crate::dmp::quat_log_s3`]).
    pub fn from_parameters(
        config: DmpConfig,
        tau_secs: f64,
        start: Pose,
        goal: Pose,
        weights: Vec<[f64; 6]>,
    ) -> Result<Self, DmpError> {
        config.validate()?;
        check_tau(tau_secs)?;
        if weights.len() != config.n_basis {
            return Err(DmpError::WeightCount {
                found: weights.len() * 6,
                expected: config.n_basis * 6,
            });
        }
        for (k, p) in [start, goal].iter().enumerate() {
            let finite = p
                .position_m
                .iter()
                .chain(p.orientation.coords.iter())
                .all(|v| v.is_finite());
            if !finite {
                return Err(DmpError::NonFiniteSample { sample: k });
            }
            // Normalising a zero quaternion gives NaN, which would be written out as such.
            let norm = p.orientation.coords.norm();
            if norm < 1e-6 {
                return Err(DmpError::InvalidParameter {
                    field: if k == 0 {
                        "start.orientation"
                    } else {
                        "goal.orientation"
                    },
                    value: norm,
                    valid: "the norm of a rotation quaternion, near 1; (0, 0, 0, 0) is no rotation",
                });
            }
        }
        if !weights.iter().flatten().all(|w| w.is_finite()) {
            return Err(DmpError::InvalidParameter {
                field: "weights",
                value: f64::NAN,
                valid: "finite numbers",
            });
        }
        let mut dmp = Self {
            basis: Basis::new(&config),
            config,
            tau_secs,
            start: Pose {
                position_m: start.position_m,
                orientation: renormalise_visible(&start.orientation),
            },
            goal: Pose {
                position_m: goal.position_m,
                orientation: renormalise_visible(&goal.orientation),
            },
            weights,
            forcing_key: 0,
        };
        dmp.update_key();
        Ok(dmp)
    }

    fn update_key(&mut self) {
        let c = &self.config;
        let head = [
            c.n_basis as u64,
            c.alpha_x.to_bits(),
            c.width_scale.to_bits(),
        ];
        self.forcing_key = fingerprint(
            head.into_iter()
                .chain(self.weights.iter().flatten().map(|w| w.to_bits())),
        );
    }

    /// The configuration.
    pub fn config(&self) -> &DmpConfig {
        &self.config
    }

    /// Time constant τ, in s (the demonstration's duration after a fit).
    pub fn tau_secs(&self) -> f64 {
        self.tau_secs
    }

    /// Changes τ (uniform temporal scaling: τ' = 2τ runs the same path in twice the time).
    pub fn set_tau_secs(&mut self, tau_secs: f64) -> Result<(), DmpError> {
        check_tau(tau_secs)?;
        self.tau_secs = tau_secs;
        Ok(())
    }

    /// Start pose y_0, q_0 used by [`CartesianDmp::initial_state`].
    pub fn start(&self) -> &Pose {
        &self.start
    }

    /// Goal pose g, g_o.
    pub fn goal(&self) -> &Pose {
        &self.goal
    }

    /// Moves the goal. The new goal quaternion is put into the hemisphere of the old one, so
    /// a nearby goal keeps the demonstrated direction of turning.
    pub fn set_goal(&mut self, goal: Pose) {
        self.goal = Pose {
            position_m: goal.position_m,
            orientation: align_hemisphere(&self.goal.orientation, &renormalise(&goal.orientation)),
        };
    }

    /// Moves the start pose (hemisphere-aligned to the old start, for the same reason).
    pub fn set_start(&mut self, start: Pose) {
        self.start = Pose {
            position_m: start.position_m,
            orientation: align_hemisphere(
                &self.start.orientation,
                &renormalise(&start.orientation),
            ),
        };
    }

    /// Number of basis functions per dimension.
    pub fn n_basis(&self) -> usize {
        self.weights.len()
    }

    /// Weights, one row of (x, y, z, ω_x, ω_y, ω_z) per basis function.
    pub fn weights(&self) -> &[[f64; 6]] {
        &self.weights
    }

    /// Weights as one flat parameter vector (row-major, 6 per basis function), for optimisers.
    pub fn weights_flat(&self) -> &[f64] {
        self.weights.as_flattened()
    }

    /// Replaces the weights from a flat vector as returned by [`CartesianDmp::weights_flat`].
    pub fn set_weights_flat(&mut self, weights: &[f64]) -> Result<(), DmpError> {
        let expected = self.weights.len() * 6;
        if weights.len() != expected {
            return Err(DmpError::WeightCount {
                found: weights.len(),
                expected,
            });
        }
        if !weights.iter().all(|w| w.is_finite()) {
            return Err(DmpError::InvalidParameter {
                field: "weights",
                value: f64::NAN,
                valid: "finite numbers",
            });
        }
        self.weights.as_flattened_mut().copy_from_slice(weights);
        self.update_key();
        Ok(())
    }

    /// Forcing terms (f, f_o) at phase x (Ude et al. 2014, Eq. 4).
    pub fn forcing_at_phase(&self, x: f64) -> (Vec3, Vec3) {
        let f = self.basis.forcing(x, &self.weights);
        (Vec3::new(f[0], f[1], f[2]), Vec3::new(f[3], f[4], f[5]))
    }

    /// The state at rest at the start pose, phase 1, time 0.
    pub fn initial_state(&self) -> DmpState {
        self.state_at(&self.start)
    }

    /// The state at rest at another start pose, phase 1, time 0. Its quaternion is put into
    /// the hemisphere of the stored start, so the turn to the goal keeps its direction.
    pub fn state_at(&self, pose: &Pose) -> DmpState {
        DmpState {
            time_s: 0.0,
            phase: 1.0,
            position_m: pose.position_m,
            z_m: Vec3::zeros(),
            orientation: align_hemisphere(&self.start.orientation, &renormalise(&pose.orientation)),
            eta_rad: Vec3::zeros(),
            rate_per_s: 1.0 / self.tau_secs,
            cached_phase: f64::NAN,
            cached_key: 0,
            cached_forcing: [0.0; 6],
        }
    }

    #[inline]
    fn forcing_cached(&self, state: &DmpState) -> [f64; 6] {
        if state.cached_key == self.forcing_key && state.cached_phase == state.phase {
            state.cached_forcing
        } else {
            self.basis.forcing(state.phase, &self.weights)
        }
    }

    /// Advances `state` by `dt_secs` with speed factor `speed` = ν (1 = demonstrated speed;
    /// the effective time constant is τ / ν). ν ≤ 0 or NaN holds the DMP still (phase stop).
    ///
    /// With dσ = ν dt / τ the phase advances exactly, x ← x·exp(−α_x dσ) (Eq. 3), and the
    /// transformation systems by the configured [`Integrator`]; the quaternion is updated by
    /// the exponential map, q ← exp(dσ/2 · η) ⊗ q (Ude et al. 2014, Eq. 20), and renormalised.
    /// A step with α_z dσ > 1 is split into equal substeps (at most [`MAX_SUBSTEPS`]) so the
    /// explicit scheme stays stable. Allocates nothing.
    pub fn step(&self, state: &mut DmpState, dt_secs: f64, speed: f64) {
        let nu = if speed > 0.0 && speed.is_finite() {
            speed
        } else {
            0.0
        };
        let dt = if dt_secs > 0.0 && dt_secs.is_finite() {
            dt_secs
        } else {
            0.0
        };
        let ds = dt * nu / self.tau_secs;
        // Explicit schemes are stable only for α_z dσ below about 2; split long steps into
        // substeps of α_z dσ ≤ 1 (never needed at 1 kHz for τ ≥ 0.05 s).
        let substeps = (ds * self.config.alpha_z)
            .ceil()
            .clamp(1.0, MAX_SUBSTEPS as f64) as usize;
        let ds_sub = ds / substeps as f64;
        for _ in 0..substeps {
            self.substep(state, ds_sub);
        }
        state.time_s += dt;
        state.rate_per_s = nu / self.tau_secs;
    }

    /// One integration step of dσ in normalised time.
    #[inline]
    fn substep(&self, state: &mut DmpState, ds: f64) {
        let (az, bz) = (self.config.alpha_z, self.config.beta_z);
        let (g, go) = (&self.goal.position_m, &self.goal.orientation);

        let f0 = self.forcing_cached(state);
        let x1 = state.phase * (-self.config.alpha_x * ds).exp(); // Eq. (3)
        let (fp0, fo0) = split(&f0);
        let (y, z, q, eta) = (
            state.position_m,
            state.z_m,
            state.orientation,
            state.eta_rad,
        );
        // Right-hand sides of Eqs. (1) and (16) in normalised time.
        let accel_p = |y: &Vec3, z: &Vec3, f: &Vec3| (bz * (g - y) - z) * az + f; // Eq. (1)
        let accel_o =
            |q: &Quat, eta: &Vec3, f: &Vec3| (bz * orientation_error(go, q) - eta) * az + f; // Eq. (16)

        let a0 = accel_p(&y, &z, &fp0);
        let b0 = accel_o(&q, &eta, &fo0);
        let q_euler = quat_exp(&(eta * (0.5 * ds))) * q; // Eq. (20)
        let f1 = self.basis.forcing(x1, &self.weights);
        let (y1, z1, q1, eta1) = match self.config.integrator {
            Integrator::Euler => (y + z * ds, z + a0 * ds, q_euler, eta + b0 * ds),
            Integrator::Heun => {
                let (fp1, fo1) = split(&f1);
                let (y_p, z_p) = (y + z * ds, z + a0 * ds);
                let eta_p = eta + b0 * ds;
                let a1 = accel_p(&y_p, &z_p, &fp1);
                let b1 = accel_o(&q_euler, &eta_p, &fo1);
                let eta1 = eta + (b0 + b1) * (0.5 * ds);
                // Eq. (20) with the mean η of the step: second order, and exactly unit.
                let q1 = quat_exp(&((eta + eta1) * (0.25 * ds))) * q;
                (
                    y + (z + z_p) * (0.5 * ds),
                    z + (a0 + a1) * (0.5 * ds),
                    q1,
                    eta1,
                )
            }
        };
        state.phase = x1;
        state.position_m = y1;
        state.z_m = z1;
        state.orientation = renormalise(&q1);
        state.eta_rad = eta1;
        // The end-of-step forcing term is the next step's start-of-step one.
        state.cached_phase = x1;
        state.cached_key = self.forcing_key;
        state.cached_forcing = f1;
    }

    /// [`CartesianDmp::step`] with ν = `profile.speed_at(x)` at the state's phase x.
    pub fn step_with_profile(
        &self,
        state: &mut DmpState,
        dt_secs: f64,
        profile: &impl SpeedProfile,
    ) {
        let nu = profile.speed_at(state.phase);
        self.step(state, dt_secs, nu);
    }

    /// Rolls out from the start pose with a fixed step for `duration_secs` at the
    /// demonstrated speed: `round(duration / dt) + 1` samples, the first at t = 0.
    pub fn rollout(&self, dt_secs: f64, duration_secs: f64) -> Result<PoseTrajectory, DmpError> {
        self.rollout_with_speed(dt_secs, duration_secs, &super::UniformSpeed(1.0))
    }

    /// [`CartesianDmp::rollout`] with a speed profile ν(x) (non-uniform speed scaling).
    pub fn rollout_with_speed(
        &self,
        dt_secs: f64,
        duration_secs: f64,
        profile: &impl SpeedProfile,
    ) -> Result<PoseTrajectory, DmpError> {
        if !(dt_secs.is_finite() && dt_secs > 0.0) {
            return Err(DmpError::InvalidParameter {
                field: "dt_secs",
                value: dt_secs,
                valid: "a finite number > 0",
            });
        }
        let steps = duration_secs / dt_secs;
        if !(duration_secs >= 0.0 && steps <= MAX_ROLLOUT_STEPS as f64) {
            return Err(DmpError::InvalidParameter {
                field: "duration_secs",
                value: duration_secs,
                valid: "a number >= 0 with duration / dt <= MAX_ROLLOUT_STEPS",
            });
        }
        let steps = steps.round() as usize;
        let mut out = PoseTrajectory::with_capacity(steps + 1);
        let mut state = self.initial_state();
        out.times_s.push(0.0);
        out.poses.push(state.pose());
        for k in 1..=steps {
            self.step_with_profile(&mut state, dt_secs, profile);
            // Times from the step count, so that long roll-outs do not accumulate rounding.
            out.times_s.push(k as f64 * dt_secs);
            out.poses.push(state.pose());
        }
        Ok(out)
    }

    /// Phase the DMP has reached after `secs` at the demonstrated speed (Eq. 3).
    pub fn phase_after(&self, secs: f64) -> f64 {
        phase_at(self.config.alpha_x, secs / self.tau_secs)
    }
}

#[inline]
fn split(f: &[f64; 6]) -> (Vec3, Vec3) {
    (Vec3::new(f[0], f[1], f[2]), Vec3::new(f[3], f[4], f[5]))
}

/// Rescales a quaternion to unit norm, undoing the rounding drift of long products.
#[inline]
/// Renormalise only what is visibly off unit norm: renormalising a unit quaternion can move
/// its last bit, so a DMP written and read back would not give the same bytes again.
fn renormalise_visible(q: &Quat) -> Quat {
    if (q.coords.norm() - 1.0).abs() > 1e-12 {
        renormalise(q)
    } else {
        *q
    }
}

fn renormalise(q: &Quat) -> Quat {
    Quat::new_normalize(q.into_inner())
}

fn check_tau(tau_secs: f64) -> Result<(), DmpError> {
    if tau_secs.is_finite() && tau_secs > 0.0 {
        Ok(())
    } else {
        Err(DmpError::InvalidParameter {
            field: "tau_secs",
            value: tau_secs,
            valid: "a finite number > 0",
        })
    }
}
