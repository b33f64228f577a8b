//! PI²: the fast update against a plain reference implementation, the structure of R, R⁻¹,
//! M and the exploration noise, and learning on toy problems.

use contex::skills::{
    kernel_time_average, probabilities, projection_matrix, Boundary, ControlCost, CostWeighting,
    Pi2, Pi2AxisSpec, Pi2Config, Pi2Rollout,
};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The update written out with explicit matrices M_i, for one axis. `g` is N × F (row i =
/// g_i over the free parameters, zero rows for time steps without a free parameter), `w` the
/// N × F time weights. Returns δθ over the free parameters.
#[allow(clippy::too_many_arguments)]
fn reference_delta(
    theta: &DVector<f64>,
    r: &DMatrix<f64>,
    r_inv: &DMatrix<f64>,
    g: &DMatrix<f64>,
    w: &DMatrix<f64>,
    eps: &[DVector<f64>],
    q_to_go: &[Vec<f64>],
    cfg: &Pi2Config,
) -> DVector<f64> {
    let n = g.nrows();
    let f = theta.len();
    let k = eps.len();
    let active: Vec<usize> = (0..n).filter(|&i| g.row(i).amax() > 0.0).collect();
    let ms: Vec<DMatrix<f64>> = active
        .iter()
        .map(|&i| projection_matrix(r_inv, &g.row(i).transpose()))
        .collect();
    let mut updates = DMatrix::zeros(n, f);
    for (a, &i) in active.iter().enumerate() {
        let s: Vec<f64> = (0..k)
            .map(|kk| {
                let control: f64 = (a..active.len())
                    .map(|b| {
                        let v = theta + &ms[b] * &eps[kk];
                        0.5 * cfg.control_cost_weight * v.dot(&(r * &v))
                    })
                    .sum();
                q_to_go[kk][i] + control
            })
            .collect();
        let mut p = vec![0.0; k];
        probabilities(&s, cfg.weighting, &mut p);
        let mut d = DVector::zeros(f);
        for kk in 0..k {
            d += &ms[a] * &eps[kk] * p[kk];
        }
        updates.set_row(i, &d.transpose());
    }
    let mut out = DVector::zeros(f);
    for j in 0..f {
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..n {
            num += w[(i, j)] * updates[(i, j)];
            den += w[(i, j)];
        }
        out[j] = num / den;
    }
    out
}

fn q_to_go(r: &Pi2Rollout) -> Vec<f64> {
    let n = r.state_costs.len();
    let mut out = vec![0.0; n];
    let mut acc = r.terminal_cost;
    for t in (0..n).rev() {
        acc += r.state_costs[t];
        out[t] = acc;
    }
    out
}

fn random_rollouts(pi2: &Pi2, k: usize, rng: &mut ChaCha8Rng) -> Vec<Pi2Rollout> {
    use rand::Rng;
    (0..k)
        .map(|_| Pi2Rollout {
            parameters: pi2.sample(rng),
            state_costs: (0..pi2.n_steps()).map(|_| rng.random::<f64>()).collect(),
            terminal_cost: rng.random::<f64>() * 3.0,
        })
        .collect()
}

#[test]
fn trajectory_update_matches_the_reference_with_reuse_re_evaluated() {
    let n = 16;
    let cost = ControlCost::default();
    let cfg = Pi2Config {
        reused_rollouts: 3,
        exploration_variance: 0.5,
        control_cost_weight: 0.7,
        ..Pi2Config::default()
    };
    let initial: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
    let mut pi2 = Pi2::new(
        vec![Pi2AxisSpec::Trajectory {
            initial: initial.clone(),
            cost,
        }],
        n,
        cfg,
    )
    .unwrap();
    let m = cost.matrices(n).unwrap();
    let f = m.free.len();
    let mut g = DMatrix::zeros(n, f);
    let mut w = DMatrix::zeros(n, f);
    for (r, &t) in m.free.iter().enumerate() {
        g[(t, r)] = 1.0;
        for j in 0..f {
            w[(t, j)] = (n - t) as f64;
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for round in 0..3 {
        let new = random_rollouts(&pi2, 6, &mut rng);
        let pool: Vec<Pi2Rollout> = new.iter().chain(pi2.reused()).cloned().collect();
        assert_eq!(pool.len(), 6 + if round == 0 { 0 } else { 3 });
        let theta_full = pi2.parameters(0).to_vec();
        let theta = DVector::from_iterator(f, m.free.iter().map(|&i| theta_full[i]));
        // Re-evaluation: the kept roll-outs' ε is θ̃ − θ about the current θ.
        let eps: Vec<DVector<f64>> = pool
            .iter()
            .map(|r| DVector::from_iterator(f, m.free.iter().map(|&i| r.parameters[0][i])) - &theta)
            .collect();
        let qs: Vec<Vec<f64>> = pool.iter().map(q_to_go).collect();
        let expected = reference_delta(&theta, &m.r, &m.r_inv, &g, &w, &eps, &qs, &cfg);
        let u = pi2.update(new).unwrap();
        assert_eq!(u.rollouts_used, pool.len());
        let after = pi2.parameters(0);
        for (r, &i) in m.free.iter().enumerate() {
            assert!(
                (after[i] - theta_full[i] - expected[r]).abs() < 1e-9,
                "round {round} sample {i}: {} vs {}",
                after[i] - theta_full[i],
                expected[r]
            );
        }
        assert_eq!(after[0], initial[0]);
        assert_eq!(after[n - 1], initial[n - 1]);
        assert_eq!(pi2.reused().len(), 3);
    }
}

#[test]
fn dmp_weight_update_matches_the_reference_and_eq_10() {
    // N = 12 time steps, J = 4 Gaussian kernels over the phase, R = identity.
    let n = 12;
    let j = 4;
    let psi = DMatrix::from_fn(n, j, |i, c| {
        let x = i as f64 / (n - 1) as f64;
        let centre = c as f64 / (j - 1) as f64;
        (-(x - centre).powi(2) / (2.0 * 0.2f64.powi(2))).exp()
    });
    let cfg = Pi2Config {
        reused_rollouts: 0,
        weighting: CostWeighting::Temperature { lambda: 0.8 },
        ..Pi2Config::default()
    };
    let initial = vec![0.1, -0.2, 0.3, 0.0];
    let mut pi2 = Pi2::new(
        vec![Pi2AxisSpec::BasisWeights {
            initial: initial.clone(),
            activations: psi.clone(),
            control_cost: None,
        }],
        n,
        cfg,
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let new = random_rollouts(&pi2, 5, &mut rng);
    let theta = DVector::from_column_slice(&initial);
    let eps: Vec<DVector<f64>> = new
        .iter()
        .map(|r| DVector::from_column_slice(&r.parameters[0]) - &theta)
        .collect();
    let qs: Vec<Vec<f64>> = new.iter().map(q_to_go).collect();
    let r = DMatrix::identity(j, j);
    let w = DMatrix::from_fn(n, j, |i, c| (n - i) as f64 * psi[(i, c)]);
    let expected = reference_delta(&theta, &r, &r, &psi, &w, &eps, &qs, &cfg);
    pi2.update(new.clone()).unwrap();
    for c in 0..j {
        assert!((pi2.parameters(0)[c] - initial[c] - expected[c]).abs() < 1e-10);
    }
    // The same numbers through Eq. 10 directly: per-step updates, then kernel_time_average.
    let mut per_step = DMatrix::zeros(n, j);
    #[allow(clippy::needless_range_loop)]
    for i in 0..n {
        let g = psi.row(i).transpose();
        let m = projection_matrix(&r, &g);
        let s: Vec<f64> = (0..eps.len())
            .map(|k| {
                qs[k][i]
                    + (i..n)
                        .map(|b| {
                            let mb = projection_matrix(&r, &psi.row(b).transpose());
                            let v = &theta + mb * &eps[k];
                            0.5 * v.dot(&v)
                        })
                        .sum::<f64>()
            })
            .collect();
        let mut p = vec![0.0; eps.len()];
        probabilities(&s, cfg.weighting, &mut p);
        let d = eps
            .iter()
            .zip(&p)
            .fold(DVector::zeros(j), |acc, (e, pk)| acc + &m * e * *pk);
        per_step.set_row(i, &d.transpose());
    }
    let via_eq10 = kernel_time_average(&per_step, &psi);
    assert!((via_eq10 - expected).amax() < 1e-10);
}

#[test]
fn exploration_noise_is_smooth_and_pinned() {
    let n = 100;
    let pi2 = Pi2::new(
        vec![Pi2AxisSpec::Trajectory {
            initial: vec![0.0; n],
            cost: ControlCost::default(),
        }],
        n,
        Pi2Config {
            exploration_variance: 4.0,
            ..Pi2Config::default()
        },
    )
    .unwrap();
    let m = ControlCost::default().matrices(n).unwrap();
    let mean_var = 4.0 * m.r_inv.diagonal().mean();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let trials = 400;
    let (mut sq2, mut sq) = (0.0, 0.0);
    for _ in 0..trials {
        let e = &pi2.sample(&mut rng)[0];
        assert_eq!(e[0], 0.0);
        assert_eq!(e[n - 1], 0.0);
        for i in 1..n - 1 {
            sq2 += (e[i - 1] - 2.0 * e[i] + e[i + 1]).powi(2);
        }
        sq += e.iter().map(|v| v * v).sum::<f64>();
    }
    let smooth = sq2 / (trials * (n - 2)) as f64;
    // White noise of variance σ²: E[(x_{i−1} − 2x_i + x_{i+1})²] = 6σ².
    let white = 6.0 * mean_var;
    assert!(smooth < 1e-3 * white, "smooth {smooth} vs white {white}");
    // The sample variance matches γ R⁻¹ on average (within 15 %).
    let var = sq / (trials * (n - 2)) as f64;
    assert!((var / mean_var - 1.0).abs() < 0.15, "{var} vs {mean_var}");
}

#[test]
fn virtual_ends_noise_fades_towards_the_ends() {
    let m = ControlCost {
        boundary: Boundary::VirtualEnds,
        ..ControlCost::default()
    }
    .matrices(50)
    .unwrap();
    let d = m.r_inv.diagonal();
    assert!(
        d[0] < 1e-2 * d[25] && d[49] < 1e-2 * d[25],
        "{} {} {}",
        d[0],
        d[25],
        d[49]
    );
}

/// Roll-outs of the via-point task: every axis should pass `target[d]` at step 25.
fn via_point_cost(params: &[Vec<f64>], targets: &[f64], n: usize) -> Pi2Rollout {
    let mut q = vec![0.0; n];
    q[25] = params
        .iter()
        .zip(targets)
        .map(|(p, t)| 100.0 * (p[25] - t).powi(2))
        .sum();
    Pi2Rollout {
        parameters: params.to_vec(),
        state_costs: q,
        terminal_cost: 0.0,
    }
}

#[test]
fn pi2_reaches_a_via_point_on_six_axes() {
    let n = 50;
    let targets = [1.0, -0.5, 0.8, 0.2, -1.0, 0.4];
    let axes = (0..6)
        .map(|_| Pi2AxisSpec::Trajectory {
            initial: vec![0.0; n],
            cost: ControlCost::default(),
        })
        .collect();
    let mut pi2 = Pi2::new(
        axes,
        n,
        Pi2Config {
            exploration_variance: 0.25,
            exploration_decay: 0.95,
            control_cost_weight: 0.01,
            ..Pi2Config::default()
        },
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let eval = |pi2: &Pi2| {
        let p: Vec<Vec<f64>> = (0..6).map(|d| pi2.parameters(d).to_vec()).collect();
        via_point_cost(&p, &targets, n).state_costs[25]
    };
    let initial = eval(&pi2);
    for _ in 0..100 {
        let batch = (0..10)
            .map(|_| via_point_cost(&pi2.sample(&mut rng), &targets, n))
            .collect();
        pi2.update(batch).unwrap();
    }
    let last = eval(&pi2);
    // PI² must remove at least 97 % of the via-point cost in 100 updates.
    assert!(last < 0.03 * initial, "cost {initial} → {last}");
    // Smooth result: still pinned, and no sample-to-sample jumps.
    for d in 0..6 {
        let p = pi2.parameters(d);
        assert_eq!(p[0], 0.0);
        assert_eq!(p[n - 1], 0.0);
        let jerk = p
            .windows(3)
            .map(|w| (w[0] - 2.0 * w[1] + w[2]).abs())
            .fold(0.0, f64::max);
        assert!(jerk < 0.1, "axis {d}: {jerk}");
    }
}

#[test]
fn same_seed_same_learning() {
    let run = || {
        let n = 20;
        let mut pi2 = Pi2::new(
            vec![Pi2AxisSpec::Trajectory {
                initial: vec![0.0; n],
                cost: ControlCost::default(),
            }],
            n,
            Pi2Config::default(),
        )
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for _ in 0..5 {
            let b = (0..10)
                .map(|_| {
                    let p = pi2.sample(&mut rng);
                    let mut q = vec![0.0; n];
                    q[10] = (p[0][10] - 1.0).powi(2);
                    Pi2Rollout {
                        parameters: p,
                        state_costs: q,
                        terminal_cost: 0.0,
                    }
                })
                .collect();
            pi2.update(b).unwrap();
        }
        pi2.parameters(0).to_vec()
    };
    assert_eq!(run(), run());
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let mut pi2 = Pi2::new(
        vec![Pi2AxisSpec::Trajectory {
            initial: vec![0.0; 10],
            cost: ControlCost::default(),
        }],
        10,
        Pi2Config::default(),
    )
    .unwrap();
    assert!(pi2.update(vec![]).is_err());
    let bad = Pi2Rollout {
        parameters: vec![vec![0.0; 10]],
        state_costs: vec![0.0; 9],
        terminal_cost: 0.0,
    };
    assert!(pi2.update(vec![bad]).is_err());
    let nan = Pi2Rollout {
        parameters: vec![vec![0.0; 10]],
        state_costs: vec![f64::NAN; 10],
        terminal_cost: 0.0,
    };
    assert!(pi2.update(vec![nan]).is_err());
    assert!(Pi2::new(
        vec![Pi2AxisSpec::Trajectory {
            initial: vec![0.0; 2],
            cost: ControlCost::default(),
        }],
        2,
        Pi2Config::default(),
    )
    .is_err());
}

proptest! {
    #[test]
    fn probabilities_sum_to_one(costs in prop::collection::vec(-1e6f64..1e6, 1..30), h in 0.1f64..50.0) {
        let mut p = vec![0.0; costs.len()];
        probabilities(&costs, CostWeighting::MinMax { h }, &mut p);
        prop_assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        prop_assert!(p.iter().all(|v| *v >= 0.0 && v.is_finite()));
        // The cheapest roll-out has the largest probability.
        let best = costs.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).unwrap().0;
        prop_assert!(p.iter().all(|v| *v <= p[best] + 1e-15));
    }

    #[test]
    fn control_cost_is_spd_and_inverts(n in 3usize..60, wa in 0.01f64..10.0, wv in 0.0f64..10.0, pinned in any::<bool>()) {
        let cost = ControlCost {
            acceleration_weight: wa,
            velocity_weight: wv,
            boundary: if pinned { Boundary::PinnedEnds } else { Boundary::VirtualEnds },
            normalise: true,
        };
        let m = cost.matrices(n).unwrap();
        let f = m.free.len();
        prop_assert!((&m.r - m.r.transpose()).amax() < 1e-9 * m.r.amax());
        prop_assert!(m.r.clone().cholesky().is_some());
        prop_assert!((&m.r * &m.r_inv - DMatrix::identity(f, f)).amax() < 1e-6);
    }

    #[test]
    fn projection_is_idempotent_and_preserves_g_output(n in 4usize..30, seed in any::<u64>()) {
        use rand::Rng;
        let m = ControlCost::default().matrices(n).unwrap();
        let f = m.free.len();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let g = DVector::from_fn(f, |_, _| rng.random::<f64>() + 0.01);
        let e = DVector::from_fn(f, |_, _| rng.random::<f64>() - 0.5);
        let mm = projection_matrix(&m.r_inv, &g);
        prop_assert!((&mm * &mm - &mm).amax() < 1e-8 * mm.amax().max(1.0));
        prop_assert!((g.dot(&(&mm * &e)) - g.dot(&e)).abs() < 1e-8);
    }
}
