//! The Cartesian impedance law in the Frenet–Serret frame (Simonič 2024, Eqs. 7–9).
//!
//! f_c = −R D_p Rᵀ ṗ + R K_p Rᵀ e_p,   e_p = p_d − p                       (Eq. 7)
//! m_c = −R_q D_q R_qᵀ ω + R_q K_q R_qᵀ e_q,   e_q = 2 log(q_d ⊗ q̄)         (Eq. 8)
//! D = 2 √(B_θ + K)   elementwise, B_θ and K diagonal in the FS frame      (Eq. 9)
//!
//! R = [t n b] is the translational FS frame and R_q the rotational one; K and D are diagonal
//! in those frames. With the paper's gains (2000 N/m and 60 Nm/rad along the tangent, 0 across)
//! the robot is stiff only along its direction of motion and compliant across it, so the
//! constraint, not the controller, decides where it goes.
//!
//! **Sign conventions.** Everything is in the world frame: ṗ and ω are the measured world-frame
//! twist, and e_q = 2 log(q_d ⊗ q̄) is the world-frame rotation vector that turns the measured
//! orientation q into the desired q_d (see [`rotation_from_to`]). The result is the wrench the
//! controller commands on the TCP; positive stiffness pulls the TCP toward the set-point.
//!
//! **Eq. 9 and units.** 2√(B_θ + K) is the critical damping 2√(mK) of a unit mass with the
//! inertia term folded into the stiffness; B_θ therefore carries the unit of K (N/m or Nm/rad)
//! and the result is read as N s/m (N m s/rad). Directions with K = 0 keep the damping 2√B_θ.
//!
//! ```
//! use contex::control::{damping_from_stiffness, impedance_wrench, FsFrame, ImpedanceConfig};
//! use contex::math::{Pose, Twist, Vec3};
//! let gains = ImpedanceConfig::default().gains();
//! let frame = FsFrame::default();
//! let desired = Pose::from_position(Vec3::new(0.001, 0.0, 0.0));
//! let w = impedance_wrench(&frame, &frame, &gains, &Pose::IDENTITY, &Twist::default(), &desired);
//! assert!((w.force_n.x - 2.0).abs() < 1e-12); // 2000 N/m · 1 mm along t
//! ```
//!
//! # References
//! - M. Simonič, A. Ude, B. Nemec (2024). Hierarchical learning of robotic contact policies.
//!   Robotics and Computer-Integrated Manufacturing 86, 102657.

use serde::{Deserialize, Serialize};

use super::frame::FsFrame;
use super::space::rotation_from_to;
use crate::math::{Pose, Twist, Vec3, Wrench};

/// Stiffness and desired inertia of the impedance law; damping follows from Eq. 9.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ImpedanceConfig {
    /// Translational stiffness K_p along (t, n, b), in N/m, each ≥ 0. Paper and default:
    /// (2000, 0, 0): stiff along the tangent only.
    pub stiffness_n_per_m: Vec3,
    /// Rotational stiffness K_q along (t, n, b) of the rotational frame, in Nm/rad, each ≥ 0.
    /// Paper and default: (60, 0, 0).
    pub stiffness_nm_per_rad: Vec3,
    /// Desired inertia term B_θ of Eq. 9 for translation along (t, n, b), in N/m (it adds to K;
    /// see the module docs), each ≥ 0. Default (2000, 30 000, 30 000).
    ///
    /// Along t, 2000 makes the simulator's 2 kg TCP critically damped:
    /// 2√(2000 + 2000) = 126 N s/m = 2√(2 kg · 2000 N/m). Across t it sets how fast the probing
    /// force drifts the robot sideways where no wall stops it: 2√30 000 = 346 N s/m, so 7 N
    /// drifts at 0.02 m/s, 22° off a 0.05 m/s tangent. The tangent is estimated from the motion
    /// the probe causes, so a sideways drift as fast as the forward motion (2√2000 = 89 N s/m
    /// gives 0.08 m/s, 58°) turns the tangent and with it the probe backwards, and the robot
    /// circles before it reaches a wall. Keep the n and b entries equal for Lemma 1.
    pub desired_inertia_n_per_m: Vec3,
    /// Desired inertia term B_θ of Eq. 9 for rotation along (t, n, b), in Nm/rad, each ≥ 0.
    /// Default 0.25 each: the compliant rotational directions get 2√0.25 = 1 N m s/rad, a 20 ms
    /// time constant for the simulator's 0.02 kg m², under which a 0.1 Nm probing torque turns at
    /// 0.1 rad/s. (Along the tangent Eq. 9 gives 2√60.25 = 15.5 N m s/rad whatever B_θ, strongly
    /// overdamped at 0.02 kg m²: Eq. 9 has no term for a small inertia.)
    pub desired_inertia_nm_per_rad: Vec3,
    /// Take the rotational gains from the translational ones on the controller's lever L:
    /// K_q = L² K_p and D_q = L² D_p (D_p from Eq. 9), so that a rotation by φ meets the same
    /// impedance as a translation by L·φ and one 6-D law acts in the lever metric. The two
    /// rotational fields above are then unused. Default `false` (the paper's 60 Nm/rad). For a
    /// mechanism turned on a short lever: a bayonet on a 0.03 m lever would see the paper's
    /// 60 Nm/rad as 67 kN/m at its pin, stiffer than its walls, and the set-point's lead as a
    /// 10 Nm (330 N) push, while Eq. 9's 15.5 N m s/rad would let a 0.1 Nm probe turn it at
    /// only 0.2 mm/s of arc.
    pub lever_scaled_rotation: bool,
}

impl Default for ImpedanceConfig {
    fn default() -> Self {
        Self {
            stiffness_n_per_m: Vec3::new(2000.0, 0.0, 0.0),
            stiffness_nm_per_rad: Vec3::new(60.0, 0.0, 0.0),
            desired_inertia_n_per_m: Vec3::new(2000.0, 30_000.0, 30_000.0),
            desired_inertia_nm_per_rad: Vec3::repeat(0.25),
            lever_scaled_rotation: false,
        }
    }
}

impl ImpedanceConfig {
    /// The gains for a controller whose lever metric uses `lever_m_per_rad`: [`Self::gains`],
    /// with the rotational part scaled from the translational one if `lever_scaled_rotation`.
    pub fn gains_on_lever(&self, lever_m_per_rad: f64) -> ImpedanceGains {
        let mut g = self.gains();
        if self.lever_scaled_rotation {
            let l2 = lever_m_per_rad * lever_m_per_rad;
            g.stiffness_nm_per_rad = g.stiffness_n_per_m * l2;
            g.damping_nm_s_per_rad = g.damping_n_s_per_m * l2;
        }
        g
    }

    /// The gains, with damping from Eq. 9.
    pub fn gains(&self) -> ImpedanceGains {
        ImpedanceGains {
            stiffness_n_per_m: self.stiffness_n_per_m,
            damping_n_s_per_m: damping_from_stiffness(
                &self.stiffness_n_per_m,
                &self.desired_inertia_n_per_m,
            ),
            stiffness_nm_per_rad: self.stiffness_nm_per_rad,
            damping_nm_s_per_rad: damping_from_stiffness(
                &self.stiffness_nm_per_rad,
                &self.desired_inertia_nm_per_rad,
            ),
        }
    }
}

/// Diagonal gains of Eqs. 7–8, each along (t, n, b) of its FS frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ImpedanceGains {
    /// K_p in N/m.
    pub stiffness_n_per_m: Vec3,
    /// D_p in N s/m.
    pub damping_n_s_per_m: Vec3,
    /// K_q in Nm/rad.
    pub stiffness_nm_per_rad: Vec3,
    /// D_q in N m s/rad.
    pub damping_nm_s_per_rad: Vec3,
}

impl ImpedanceGains {
    /// Isotropic gains (the same along every axis, so independent of the frame) with damping
    /// from Eq. 9: used to hold the part of the pose a pass does not follow.
    pub fn isotropic(
        stiffness_n_per_m: f64,
        desired_inertia_n_per_m: f64,
        stiffness_nm_per_rad: f64,
        desired_inertia_nm_per_rad: f64,
    ) -> ImpedanceGains {
        let kp = Vec3::repeat(stiffness_n_per_m);
        let kq = Vec3::repeat(stiffness_nm_per_rad);
        ImpedanceGains {
            stiffness_n_per_m: kp,
            damping_n_s_per_m: damping_from_stiffness(&kp, &Vec3::repeat(desired_inertia_n_per_m)),
            stiffness_nm_per_rad: kq,
            damping_nm_s_per_rad: damping_from_stiffness(
                &kq,
                &Vec3::repeat(desired_inertia_nm_per_rad),
            ),
        }
    }
}

/// Damping from stiffness, D = 2 √(B_θ + K) elementwise (Simonič 2024, Eq. 9), both along
/// (t, n, b). Negative sums are treated as zero.
pub fn damping_from_stiffness(stiffness: &Vec3, desired_inertia: &Vec3) -> Vec3 {
    stiffness.zip_map(desired_inertia, |k, b| 2.0 * (b + k).max(0.0).sqrt()) // Eq. (9)
}

/// One spring–damper diagonal in a frame: −R D Rᵀ v + R K Rᵀ e, the common form of
/// Simonič 2024, Eq. 7 (v = ṗ, e = e_p) and Eq. 8 (v = ω, e = e_q).
///
/// It is evaluated as Σᵢ rᵢ (Kᵢ (rᵢ·e) − Dᵢ (rᵢ·v)) over the frame axes rᵢ, which is the same
/// product without forming matrices.
pub fn frame_spring_damper(
    frame: &FsFrame,
    stiffness: &Vec3,
    damping: &Vec3,
    rate: &Vec3,
    error: &Vec3,
) -> Vec3 {
    let mut out = Vec3::zeros();
    for (i, axis) in [frame.t, frame.n, frame.b].iter().enumerate() {
        out += axis * (stiffness[i] * axis.dot(error) - damping[i] * axis.dot(rate));
        // Eq. (7), Eq. (8)
    }
    out
}

/// The impedance wrench of Simonič 2024, Eqs. 7–8, for the measured `pose` and `twist` and the
/// set-point `desired`: force in the translational frame `linear`, torque in the rotational
/// frame `angular`. This is the whole law; [`super::CsfController`] only chooses the frames and
/// the set-point, so a replay of a recorded path can call it with its own.
pub fn impedance_wrench(
    linear: &FsFrame,
    angular: &FsFrame,
    gains: &ImpedanceGains,
    pose: &Pose,
    twist: &Twist,
    desired: &Pose,
) -> Wrench {
    let e_p = desired.position_m - pose.position_m; // Eq. (7): e_p = p_d − p
    let e_q = rotation_from_to(&pose.orientation, &desired.orientation); // Eq. (8): e_q = 2 log(q_d ⊗ q̄)
    Wrench {
        force_n: frame_spring_damper(
            linear,
            &gains.stiffness_n_per_m,
            &gains.damping_n_s_per_m,
            &twist.linear_m_per_s,
            &e_p,
        ),
        torque_nm: frame_spring_damper(
            angular,
            &gains.stiffness_nm_per_rad,
            &gains.damping_nm_s_per_rad,
            &twist.angular_rad_per_s,
            &e_q,
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Mat3, Quat};

    #[test]
    fn lever_scaled_rotation_is_the_translation_times_the_lever_squared() {
        let cfg = ImpedanceConfig {
            lever_scaled_rotation: true,
            ..ImpedanceConfig::default()
        };
        let g = cfg.gains_on_lever(0.03);
        // K_q = 2000 · 0.03² = 1.8 Nm/rad; D_q = 2√(2000 + 2000) · 0.03² = 0.113842 N m s/rad
        // along t, 2√30 000 · 0.03² = 0.311769 across.
        assert!((g.stiffness_nm_per_rad - Vec3::new(1.8, 0.0, 0.0)).norm() < 1e-12);
        assert!((g.damping_nm_s_per_rad.x - 0.113842).abs() < 1e-6, "{g:?}");
        assert!((g.damping_nm_s_per_rad.y - 0.311769).abs() < 1e-6, "{g:?}");
        // Off (the default), the lever changes nothing.
        assert_eq!(
            ImpedanceConfig::default().gains_on_lever(0.03),
            ImpedanceConfig::default().gains()
        );
    }
    use proptest::prelude::*;

    #[test]
    fn eq9_damping_by_hand() {
        // K = (2000, 0, 0) N/m, B = 2000: D = (2√4000, 2√2000, 2√2000) = (126.49, 89.44, 89.44).
        let d = damping_from_stiffness(&Vec3::new(2000.0, 0.0, 0.0), &Vec3::repeat(2000.0));
        assert!((d.x - 126.491_106_406_735_17).abs() < 1e-9);
        assert!((d.y - 89.442_719_099_991_59).abs() < 1e-9);
        assert_eq!(d.y, d.z);
        // K = 60 Nm/rad, B = 0.25: 2√60.25 = 15.524; across 2√0.25 = 1.
        let d = damping_from_stiffness(&Vec3::new(60.0, 0.0, 0.0), &Vec3::repeat(0.25));
        assert!((d.x - 15.524_174_696_260_024).abs() < 1e-9);
        assert!((d.y - 1.0).abs() < 1e-12);
        // The defaults: across the tangent 2√30 000 = 346.41 N s/m.
        let g = ImpedanceConfig::default().gains();
        assert!((g.damping_n_s_per_m.y - 346.410_161_513_775_4).abs() < 1e-9);
    }

    #[test]
    fn eq7_force_by_hand_in_the_world_frame() {
        // R = I, K = (2000, 0, 0), D = (100, 50, 50), ṗ = (0.1, 0.2, 0), e = (1, 3, 0) mm:
        // f = −(100·0.1, 50·0.2, 0) + (2000·0.001, 0, 0) = (−8, −10, 0) N.
        let f = frame_spring_damper(
            &FsFrame::default(),
            &Vec3::new(2000.0, 0.0, 0.0),
            &Vec3::new(100.0, 50.0, 50.0),
            &Vec3::new(0.1, 0.2, 0.0),
            &Vec3::new(0.001, 0.003, 0.0),
        );
        assert!((f - Vec3::new(-8.0, -10.0, 0.0)).norm() < 1e-12, "{f:?}");
    }

    #[test]
    fn eq7_force_by_hand_in_a_rotated_frame() {
        // t = (1, 1, 0)/√2, stiffness only along t, e = (2, 0, 0) mm: e·t = √2 mm, so
        // f = 2000 · √2 mm · t = (2, 2, 0) N; the error across t is ignored.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let frame = FsFrame {
            t: Vec3::new(s, s, 0.0),
            n: Vec3::new(-s, s, 0.0),
            b: Vec3::z(),
        };
        let f = frame_spring_damper(
            &frame,
            &Vec3::new(2000.0, 0.0, 0.0),
            &Vec3::zeros(),
            &Vec3::zeros(),
            &Vec3::new(0.002, 0.0, 0.0),
        );
        assert!((f - Vec3::new(2.0, 2.0, 0.0)).norm() < 1e-12, "{f:?}");
    }

    #[test]
    fn eq8_torque_by_hand_and_its_sign() {
        // q = 90° about x; q_d = (0.1 rad about world z) ⊗ q. e_q = (0, 0, 0.1) in the world;
        // with t_q = z and K = 60 Nm/rad the torque is +6 Nm about z, toward q_d.
        let q = Quat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::FRAC_PI_2);
        let desired = Pose {
            position_m: Vec3::zeros(),
            orientation: Quat::from_axis_angle(&Vec3::z_axis(), 0.1) * q,
        };
        let pose = Pose {
            position_m: Vec3::zeros(),
            orientation: q,
        };
        let angular = FsFrame::initial(&Vec3::z(), None);
        let gains = ImpedanceGains {
            stiffness_nm_per_rad: Vec3::new(60.0, 0.0, 0.0),
            ..ImpedanceGains::default()
        };
        let w = impedance_wrench(
            &FsFrame::default(),
            &angular,
            &gains,
            &pose,
            &Twist::default(),
            &desired,
        );
        assert!(
            (w.torque_nm - Vec3::new(0.0, 0.0, 6.0)).norm() < 1e-12,
            "{w:?}"
        );
        assert_eq!(w.force_n, Vec3::zeros());
    }

    fn vec3(scale: f64) -> impl Strategy<Value = Vec3> {
        (-scale..scale, -scale..scale, -scale..scale).prop_map(|(x, y, z)| Vec3::new(x, y, z))
    }

    fn frame() -> impl Strategy<Value = FsFrame> {
        (vec3(1.0), vec3(1.0))
            .prop_filter("non-degenerate", |(t, n)| {
                t.norm() > 0.1 && t.cross(n).norm() > 0.1
            })
            .prop_map(|(t, n)| FsFrame::initial(&t, None).advanced(&t, Some(&t.cross(&n))))
    }

    proptest! {
        /// Simonič 2024, Lemma 1: with equal normal and binormal gains, the commanded wrench does
        /// not depend on how n and b are chosen about t.
        #[test]
        fn lemma1_wrench_is_independent_of_n_and_b(
            lin in frame(), ang in frame(), angle in -3.2..3.2f64,
            k in (0.0..5000.0f64, 0.0..5000.0f64, 0.0..100.0f64, 0.0..100.0f64),
            d in (0.0..200.0f64, 0.0..200.0f64, 0.0..20.0f64, 0.0..20.0f64),
            v in vec3(0.3), w in vec3(2.0), dp in vec3(0.01), dr in vec3(0.5),
        ) {
            let gains = ImpedanceGains {
                stiffness_n_per_m: Vec3::new(k.0, k.1, k.1),
                damping_n_s_per_m: Vec3::new(d.0, d.1, d.1),
                stiffness_nm_per_rad: Vec3::new(k.2, k.3, k.3),
                damping_nm_s_per_rad: Vec3::new(d.2, d.3, d.3),
            };
            let pose = Pose { position_m: Vec3::new(0.1, -0.2, 0.3), orientation: crate::math::quat_exp(&Vec3::new(0.3, 0.1, -0.2)) };
            let desired = Pose { position_m: pose.position_m + dp, orientation: crate::math::quat_exp(&dr) * pose.orientation };
            let twist = Twist { linear_m_per_s: v, angular_rad_per_s: w };
            let spin = |f: &FsFrame| {
                let r = Quat::from_axis_angle(&nalgebra::Unit::new_normalize(f.t), angle);
                FsFrame { t: f.t, n: r * f.n, b: r * f.b }
            };
            let a = impedance_wrench(&lin, &ang, &gains, &pose, &twist, &desired);
            let b = impedance_wrench(&spin(&lin), &spin(&ang), &gains, &pose, &twist, &desired);
            prop_assert!((a.force_n - b.force_n).norm() < 1e-9, "{:?} vs {:?}", a, b);
            prop_assert!((a.torque_nm - b.torque_nm).norm() < 1e-9, "{:?} vs {:?}", a, b);
        }

        /// The axis-sum evaluation equals the matrix form −R D Rᵀ v + R K Rᵀ e of Eq. 7.
        #[test]
        fn axis_sum_matches_the_matrix_form(
            f in frame(), k in vec3(3000.0), d in vec3(150.0), v in vec3(1.0), e in vec3(0.01),
        ) {
            let r = f.rotation();
            let reference: Vec3 = -r * Mat3::from_diagonal(&d) * r.transpose() * v
                + r * Mat3::from_diagonal(&k) * r.transpose() * e;
            let fast = frame_spring_damper(&f, &k, &d, &v, &e);
            prop_assert!((fast - reference).norm() < 1e-9);
        }
    }
}
