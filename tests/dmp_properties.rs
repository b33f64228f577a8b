//! Properties of the Cartesian DMP: unit quaternions, convergence to the goal, path
//! invariance under temporal and non-uniform speed scaling, reproduction of a synthetic
//! demonstration (minimum jerk plus a sine, orientation turning 179° with a roll bump and
//! random quaternion sign flips in the data), and serialisation.

use contex::bench::synthetic_demo;
use contex::dmp::{
    rms_errors, CartesianDmp, DmpConfig, DmpError, Integrator, SampledSpeedProfile, UniformSpeed,
};
use contex::math::{quat_exp, Pose, Vec3};
use proptest::prelude::*;

fn random_weights(n: usize, scale: f64, seed: &[f64]) -> Vec<[f64; 6]> {
    (0..n)
        .map(|i| {
            std::array::from_fn(|d| {
                scale * (seed[(i * 6 + d) % seed.len()] + 0.1 * (i as f64 * 1.3 + d as f64).sin())
            })
        })
        .collect()
}

fn pose_strategy() -> impl Strategy<Value = Pose> {
    (
        prop::array::uniform3(-1.0..1.0f64),
        prop::array::uniform3(-3.0..3.0f64),
    )
        .prop_map(|(p, r)| Pose {
            position_m: Vec3::from(p),
            orientation: quat_exp(&(Vec3::from(r) * 0.5)),
        })
}

#[test]
fn reproduces_the_synthetic_demo() {
    let demo = synthetic_demo(2000, 2.0, 179.0, true);
    let dmp = CartesianDmp::fit(&demo, &DmpConfig::default()).unwrap();
    let out = dmp.rollout(0.001, 2.0).unwrap();
    let e = rms_errors(&demo, &out).unwrap();
    eprintln!("synthetic 2000 samples, 179° turn: {e:?}");
    // Stated accuracy: better than 0.05 mm and 0.05 mrad RMS (measured ≈ 1e-3 of that scale).
    assert!(e.rms_position_m < 5e-5, "{e:?}");
    assert!(e.rms_angle_rad < 5e-5, "{e:?}");
    assert!(e.max_position_m < 2e-4 && e.max_angle_rad < 2e-4, "{e:?}");
}

#[test]
fn turns_past_half_a_turn_without_a_jump() {
    // 185° total: the short-way rotation to the goal flips direction halfway; the S³
    // logarithm keeps the attractor continuous, so the fit is as good as for 90°.
    for turn in [90.0, 179.9, 185.0] {
        let demo = synthetic_demo(1000, 1.0, turn, false);
        let dmp = CartesianDmp::fit(&demo, &DmpConfig::default()).unwrap();
        let e = rms_errors(&demo, &dmp.rollout(0.001, 1.0).unwrap()).unwrap();
        eprintln!("turn {turn}°: {e:?}");
        assert!(
            e.rms_angle_rad < 1e-4 && e.rms_position_m < 1e-4,
            "turn {turn}: {e:?}"
        );
    }
}

#[test]
fn sign_flips_in_the_data_do_not_change_the_fit() {
    let clean = CartesianDmp::fit(
        &synthetic_demo(500, 1.0, 120.0, false),
        &DmpConfig::default(),
    )
    .unwrap();
    let flipped = CartesianDmp::fit(
        &synthetic_demo(500, 1.0, 120.0, true),
        &DmpConfig::default(),
    )
    .unwrap();
    for (a, b) in clean.weights_flat().iter().zip(flipped.weights_flat()) {
        assert!((a - b).abs() < 1e-8 * (1.0 + a.abs()), "{a} vs {b}");
    }
}

#[test]
fn fits_ten_thousand_samples() {
    let demo = synthetic_demo(10_001, 10.0, 170.0, true);
    let dmp = CartesianDmp::fit(&demo, &DmpConfig::with_basis(100)).unwrap();
    assert!((dmp.tau_secs() - 10.0).abs() < 1e-12);
    let e = rms_errors(&demo, &dmp.rollout(0.001, 10.0).unwrap()).unwrap();
    eprintln!("10 001 samples, 100 basis: {e:?}");
    assert!(e.rms_position_m < 1e-4 && e.rms_angle_rad < 1e-4, "{e:?}");
}

#[test]
fn lwr_is_worse_than_ridge_on_the_same_demo() {
    // The reason ridge is the default: global least squares fits the normalised mixture.
    let demo = synthetic_demo(1000, 1.0, 90.0, false);
    let err = |regression| {
        let c = DmpConfig {
            regression,
            ..DmpConfig::default()
        };
        let dmp = CartesianDmp::fit(&demo, &c).unwrap();
        rms_errors(&demo, &dmp.rollout(0.001, 1.0).unwrap()).unwrap()
    };
    let ridge = err(contex::dmp::Regression::default());
    let lwr = err(contex::dmp::Regression::Lwr);
    eprintln!("ridge {ridge:?}\nlwr {lwr:?}");
    assert!(ridge.rms_position_m < lwr.rms_position_m);
}

#[test]
fn heun_agrees_with_a_fine_euler_reference() {
    // The plain first-order scheme of Ude et al. (2014, Eq. 20) at a 100× finer step is the
    // reference for the second-order default.
    let demo = synthetic_demo(1000, 1.0, 150.0, false);
    let heun = CartesianDmp::fit(&demo, &DmpConfig::default()).unwrap();
    let euler_cfg = DmpConfig {
        integrator: Integrator::Euler,
        ..DmpConfig::default()
    };
    let euler = CartesianDmp::fit(&demo, &euler_cfg).unwrap();
    let a = heun.rollout(1e-3, 1.0).unwrap();
    let b = euler.rollout(1e-5, 1.0).unwrap();
    let mut worst = (0.0f64, 0.0f64);
    for (k, p) in a.poses.iter().enumerate() {
        let q = &b.poses[k * 100];
        worst.0 = worst.0.max((p.position_m - q.position_m).norm());
        worst.1 = worst.1.max(p.orientation.angle_to(&q.orientation));
    }
    eprintln!("Heun 1 ms vs Euler 10 µs: {worst:?}");
    assert!(worst.0 < 5e-5 && worst.1 < 5e-5, "{worst:?}");
}

#[test]
fn ron_round_trip_keeps_the_parameters() {
    let dmp = CartesianDmp::fit(
        &synthetic_demo(300, 1.0, 60.0, false),
        &DmpConfig::with_basis(12),
    )
    .unwrap();
    let text = ron::ser::to_string_pretty(&dmp, ron::ser::PrettyConfig::default()).unwrap();
    for key in [
        "config", "tau_secs", "start", "goal", "weights", "alpha_z", "n_basis",
    ] {
        assert!(text.contains(key), "missing {key} in\n{text}");
    }
    let back: CartesianDmp = ron::from_str(&text).unwrap();
    assert_eq!(back, dmp);
    // A weight table of the wrong length is rejected on load.
    let broken = text.replacen("n_basis: 12", "n_basis: 13", 1);
    assert!(ron::from_str::<CartesianDmp>(&broken).is_err());
}

#[test]
fn too_short_demos_are_rejected_with_the_count() {
    let demo = synthetic_demo(2, 1.0, 10.0, false);
    assert_eq!(
        CartesianDmp::fit(&demo, &DmpConfig::default()).unwrap_err(),
        DmpError::TooShort { samples: 2, min: 3 }
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn quaternions_stay_unit(
        start in pose_strategy(),
        goal in pose_strategy(),
        seed in prop::collection::vec(-1.0..1.0f64, 6..60),
        n_basis in 2usize..40,
        dt in 1e-4..2e-2f64,
        speed in 0.0..4.0f64,
        euler in any::<bool>(),
    ) {
        let config = DmpConfig {
            n_basis,
            integrator: if euler { Integrator::Euler } else { Integrator::Heun },
            ..DmpConfig::default()
        };
        let dmp = CartesianDmp::from_parameters(config, 1.0, start, goal, random_weights(n_basis, 500.0, &seed)).unwrap();
        let mut s = dmp.initial_state();
        for _ in 0..3000 {
            dmp.step(&mut s, dt, speed);
            let norm = s.pose().orientation.coords.norm();
            prop_assert!((norm - 1.0).abs() < 1e-12, "norm {norm}");
        }
    }

    #[test]
    fn reaches_the_goal(
        start in pose_strategy(),
        goal in pose_strategy(),
        seed in prop::collection::vec(-1.0..1.0f64, 6..60),
        tau in 0.3..2.0f64,
    ) {
        let dmp = CartesianDmp::from_parameters(DmpConfig::with_basis(20), tau, start, goal, random_weights(20, 200.0, &seed)).unwrap();
        let out = dmp.rollout(0.001, 6.0 * tau).unwrap();
        let end = out.poses.last().unwrap();
        prop_assert!((end.position_m - goal.position_m).norm() < 1e-3);
        prop_assert!(end.orientation.angle_to(&goal.orientation) < 1e-3);
    }

    #[test]
    fn doubling_tau_traces_the_same_path(
        start in pose_strategy(),
        goal in pose_strategy(),
        seed in prop::collection::vec(-1.0..1.0f64, 6..60),
        tau in 0.5..2.0f64,
    ) {
        let mut dmp = CartesianDmp::from_parameters(DmpConfig::with_basis(15), tau, start, goal, random_weights(15, 100.0, &seed)).unwrap();
        let a = dmp.rollout(5e-5, 1.5 * tau).unwrap();
        dmp.set_tau_secs(2.0 * tau).unwrap();
        let b = dmp.rollout(5e-5, 3.0 * tau).unwrap();
        // Step k at τ and step 2k at 2τ have the same phase; only the step size in normalised
        // time differs, so the paths differ by the (second-order) discretisation error only,
        // which the fine step keeps small even for a 360° turn started from rest.
        for (p, q) in a.poses.iter().zip(b.poses.iter().step_by(2)) {
            let (ep, ea) = ((p.position_m - q.position_m).norm(), p.orientation.angle_to(&q.orientation));
            prop_assert!(ep < 2e-5 && ea < 2e-5, "{ep} m, {ea} rad");
        }
    }

    #[test]
    fn a_speed_profile_keeps_the_path(
        seed in prop::collection::vec(-1.0..1.0f64, 6..60),
        speeds in prop::array::uniform5(0.3..3.0f64),
    ) {
        let demo = synthetic_demo(400, 1.0, 100.0, false);
        let mut dmp = CartesianDmp::fit(&demo, &DmpConfig::with_basis(15)).unwrap();
        let w: Vec<f64> = dmp.weights_flat().iter().zip(random_weights(15, 20.0, &seed).as_flattened()).map(|(a, b)| a + b).collect();
        dmp.set_weights_flat(&w).unwrap();
        let profile = SampledSpeedProfile::new(&[(1.0, speeds[0]), (0.7, speeds[1]), (0.4, speeds[2]), (0.2, speeds[3]), (0.1, speeds[4])]).unwrap();
        // Reference: the unscaled DMP on a fine grid, looked up at the same phase.
        let dt_ref = 1e-4;
        let reference = dmp.rollout_with_speed(dt_ref, 2.0, &UniformSpeed(1.0)).unwrap();
        let mut s = dmp.initial_state();
        for _ in 0..4000 {
            dmp.step_with_profile(&mut s, 0.0005, &profile);
            let sigma = -s.phase().ln() / dmp.config().alpha_x;
            let j = sigma * dmp.tau_secs() / dt_ref;
            let (j0, frac) = (j.floor() as usize, j - j.floor());
            if j0 + 1 >= reference.len() { break; }
            let p_ref = reference.poses[j0].position_m * (1.0 - frac) + reference.poses[j0 + 1].position_m * frac;
            prop_assert!((s.pose().position_m - p_ref).norm() < 1e-4, "σ = {sigma}");
            let q_ref = reference.poses[j0].orientation;
            prop_assert!(s.pose().orientation.angle_to(&q_ref) < 1e-3);
        }
    }
}
