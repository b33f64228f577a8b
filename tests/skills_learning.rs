//! Leaf skills learned on their worlds through `Plant` only: PoWER on the cutting worlds
//! (Padalkar et al. 2020), REINFORCE as the per-step-noise baseline, PI² on the lever door
//! (Kalakrishnan et al. 2011); skill files read, rejected when malformed, written back.
//!
//! The long measurements (20 seeds) are `#[ignore]`d; run them with
//! `cargo test --release --test skills_learning -- --ignored --nocapture`.

use contex::skills::{
    run_skill, train, ForceProfileSkill, Primitive, SkillFile, SkillTask, TrainResult, WorldSource,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// `skill` with PoWER settings from the environment, for calibration runs: `CONTEX_STD`
/// (comma-separated), `CONTEX_H`, `CONTEX_KEPT`, `CONTEX_DECAY` (`factor,min_std`), `CONTEX_AGE`,
/// `CONTEX_EPISODES`.
fn with_overrides(mut s: SkillFile) -> SkillFile {
    use contex::skills::{LearnerSpec, ReturnTransform, StdAdaptation};
    let var = |k: &str| std::env::var(k).ok();
    if let LearnerSpec::Power {
        std,
        config,
        episodes,
        ..
    } = &mut s.learner
    {
        if let Some(v) = var("CONTEX_STD") {
            *std = v.split(',').map(|x| x.parse().unwrap()).collect();
        }
        if let Some(v) = var("CONTEX_H") {
            config.transform = ReturnTransform::Exponential {
                h: v.parse().unwrap(),
            };
        }
        if let Some(v) = var("CONTEX_KEPT") {
            config.kept_rollouts = v.parse().unwrap();
        }
        if let Some(v) = var("CONTEX_DECAY") {
            let f: Vec<f64> = v.split(',').map(|x| x.parse().unwrap()).collect();
            config.adaptation = StdAdaptation::Decay {
                factor: f[0],
                min_std: f[1],
            };
        }
        if let Some(v) = var("CONTEX_AGE") {
            config.max_age = Some(v.parse().unwrap());
        }
        if let Some(v) = var("CONTEX_EPISODES") {
            *episodes = v.parse().unwrap();
        }
    }
    s
}

fn skill(name: &str) -> SkillFile {
    let path = format!("{}/skills/{name}.skill.ron", env!("CARGO_MANIFEST_DIR"));
    SkillFile::load(std::path::Path::new(&path)).unwrap_or_else(|e| panic!("{e}"))
}

fn run(skill: &SkillFile, seed: u64, verbose: bool) -> TrainResult {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    train(skill, &mut rng, &mut |r| {
        if verbose {
            eprintln!(
                "  ep {:>2} trials {:>3}: mean {:>9.2} [{:>9.2}, {:>9.2}] ok {:.1} | greedy {:>9.2} {} θ {:.2?}",
                r.episode, r.trials, r.mean, r.min, r.max, r.success_rate, r.greedy, r.greedy_success, r.parameters
            )
        }
        std::ops::ControlFlow::Continue(())
    })
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Over `seeds` seeds: how many succeed (noiseless policy cuts/opens on every evaluation)
/// after the last update, and the distribution of the first such update.
fn sweep(name: &str, seeds: u64, verbose: bool) -> (usize, Vec<Option<usize>>) {
    let s = with_overrides(skill(name));
    let mut ok = 0;
    let mut first = Vec::new();
    for seed in 0..seeds {
        let r = run(&s, seed, verbose);
        let last = r.episodes.last().unwrap();
        eprintln!(
            "{name} seed {seed}: success after {:?} (first {:?}), final greedy {:.2}, θ {:.2?}",
            r.success_after(),
            r.first_success(),
            last.greedy,
            last.parameters
        );
        ok += usize::from(last.greedy_success);
        first.push(r.first_success());
    }
    eprintln!("{name}: {ok}/{seeds} seeds succeed at the end; first success {first:?}");
    (ok, first)
}

#[test]
fn power_linear_cuts_the_cucumber_within_the_paper_budget() {
    // One seed in the suite (the 20-seed sweep is ignored below): 6 episodes of 10 trials.
    let r = run(&skill("cucumber-linear"), 3, true);
    let first = r.first_success();
    assert!(first.is_some_and(|e| e <= 6), "{first:?}");
    // Learning improved the return of the roll-outs.
    assert!(
        r.episodes[5].mean > r.episodes[0].mean + 30.0,
        "{:?}",
        r.episodes
    );
}

#[test]
fn the_initial_cutting_policy_does_not_cut() {
    let s = skill("cucumber-linear");
    let out = run_skill(&s, 1).unwrap();
    assert!(
        !out.goal_reached,
        "3 N of pressure must not cut through: {out:?}"
    );
}

#[test]
fn plain_replay_of_the_demonstration_does_not_open_the_lever_door() {
    let s = skill("lever-door");
    let out = run_skill(&s, 1).unwrap();
    assert!(!out.goal_reached, "{out:?}");
}

#[test]
fn pi2_opens_the_lever_door_within_110_trials() {
    let r = run(&skill("lever-door"), 1, true);
    let last = r.episodes.last().unwrap();
    assert_eq!(last.trials, 110);
    assert!(last.greedy_success, "{last:?}");
    assert!(last.greedy < r.episodes[0].mean, "cost fell");
}

#[test]
fn malformed_or_unsafe_skill_files_are_rejected_with_file_line_and_field() {
    let path = format!(
        "{}/skills/cucumber-linear.skill.ron",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(path).unwrap();
    let line_of = |needle: &str| text.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let cases = [
        (
            text.replace("rz: Position(0.0),", ""),
            "axes.rz",
            line_of("axes: ("),
        ),
        (
            text.replace("max_force_n: 40.0,", ""),
            "limits.max_force_n",
            line_of("limits: ("),
        ),
        (
            text.replace("max_force_n: 40.0", "max_force_n: NaN"),
            "limits.max_force_n",
            line_of("max_force_n"),
        ),
        (
            text.replace("theta: (0.0, 0.0, 3.0)", "theta: (0.0, NaN, 3.0)"),
            "task.policy.theta",
            line_of("theta:"),
        ),
        (
            text.replace("std: [120.0, 50.0, 6.0]", "std: [120.0, 50.0]"),
            "learner.std",
            line_of("std:"),
        ),
        (
            text.replace("episodes: 6,", "episodes: 0,"),
            "learner.episodes",
            line_of("episodes:"),
        ),
        (
            text.replace("std: [120.0, 50.0, 6.0]", "std: [120.0, -50.0, 6.0]"),
            "learner.std",
            line_of("std:"),
        ),
    ];
    for (bad, field, line) in cases {
        let e = SkillFile::from_ron_str(&bad, "cut.skill.ron")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(&format!("cut.skill.ron:{line}:")),
            "{field}: {e}"
        );
        assert!(e.contains(field), "{field}: {e}");
    }
    let door = std::fs::read_to_string(format!(
        "{}/skills/lever-door.skill.ron",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let door_line = |needle: &str| door.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let cases = [
        (
            door.replace("max_force_n: 80.0", "max_force_n: -1.0"),
            "task.max_force_n",
            None,
        ),
        (
            door.replace("rollouts: 10,", "rollouts: 0,"),
            "learner.rollouts",
            Some(door_line("rollouts: 10,")),
        ),
        (
            door.replace("exploration_variance: 100.0", "exploration_variance: NaN"),
            "learner.config.exploration_variance",
            Some(door_line("exploration_variance")),
        ),
    ];
    for (bad, field, line) in cases {
        let e = SkillFile::from_ron_str(&bad, "door.ron")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("door.ron:") && e.contains(field),
            "{field}: {e}"
        );
        if let Some(line) = line {
            assert!(e.starts_with(&format!("door.ron:{line}:")), "{field}: {e}");
        }
    }
}

/// Budgets beyond the documented caps would abort allocating (`trials: 4294967295` asked for
/// 137 GB) or run for days; they are refused with file, line and field, and the cap.
#[test]
fn skill_budgets_beyond_their_caps_are_refused_with_file_line_and_field() {
    let cut = include_str!("../skills/cucumber-linear.skill.ron");
    let door = include_str!("../skills/lever-door.skill.ron");
    let line_in =
        |text: &str, needle: &str| text.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let last_t = door
        .lines()
        .rfind(|l| l.contains("(t_s: "))
        .unwrap()
        .trim()
        .to_string();
    let cases = [
        (
            cut.replace("trials: 10,", "trials: 4294967295,"),
            "learner.trials",
            "expected 1 to 10000",
            line_in(cut, "trials: 10,"),
        ),
        (
            cut.replace("episodes: 6,", "episodes: 10001,"),
            "learner.episodes",
            "expected 1 to 10000",
            line_in(cut, "episodes: 6,"),
        ),
        (
            cut.replace("evaluations: 3,", "evaluations: 1000000,"),
            "evaluations",
            "expected 1 to 1000",
            line_in(cut, "evaluations: 3,"),
        ),
        (
            cut.replace("max_duration_s: 10.0,", "max_duration_s: 1e9,"),
            "task.spec.max_duration_s",
            "at most 3600 s",
            line_in(cut, "max_duration_s"),
        ),
        (
            door.replace("rollouts: 10,", "rollouts: 4294967295,"),
            "learner.rollouts",
            "expected 1 to 10000",
            line_in(door, "rollouts: 10,"),
        ),
    ];
    for (bad, field, words, line) in cases {
        let e = SkillFile::from_ron_str(&bad, "s.skill.ron")
            .unwrap_err()
            .to_string();
        assert!(!e.contains('\n'), "{e}");
        assert!(
            e.starts_with(&format!("s.skill.ron:{line}:")),
            "{field}: {e}"
        );
        assert!(e.contains(&format!("field `{field}`")), "{field}: {e}");
        assert!(e.contains(words), "{field}: {e}");
    }
    // A force profile of days: its last waypoint's time.
    let t_last = last_t
        .split("t_s: ")
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap();
    let long = door.replacen(
        &last_t,
        &last_t.replacen(&format!("t_s: {t_last}"), "t_s: 1e7", 1),
        1,
    );
    let e = SkillFile::from_ron_str(&long, "s.skill.ron")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("field `task.path[") && e.contains("at most 3600 s"),
        "{e}"
    );
}

#[test]
fn learned_skills_write_back_and_run() {
    let r = run(&skill("lever-door"), 2, false);
    let text = r.learned.to_ron();
    let again =
        SkillFile::from_ron_str(&text, "learned.ron").unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(again, r.learned);
    let SkillTask::ForceProfile(f) = &again.task else {
        panic!("a force-profile skill")
    };
    let _: &ForceProfileSkill = f;
    let world = WorldSource::resolve(&again.world).unwrap();
    let mut plant = world.plant(9);
    let out = f.execute(&mut plant).unwrap();
    assert_eq!(out.goal_reached, r.episodes.last().unwrap().greedy_success);
}

#[test]
#[ignore = "long: 20 seeds of PoWER on the cucumber (linear policy)"]
fn sweep_power_linear_cucumber() {
    // Paper: 6 episodes of 10 trials. Success: the noiseless policy cuts through on every
    // evaluation vegetable after at most 6 updates.
    let (_, first) = sweep("cucumber-linear", 20, false);
    let within = first.iter().filter(|f| f.is_some_and(|e| e <= 6)).count();
    assert!(within >= 18, "{within}/20");
}

#[test]
#[ignore = "long: 20 seeds of PoWER on the cucumber (Gaussian policy)"]
fn sweep_power_gaussian_cucumber() {
    // Paper: 20 episodes of 15 trials.
    let (_, first) = sweep("cucumber-gaussian", 20, false);
    let within = first.iter().filter(|f| f.is_some_and(|e| e <= 20)).count();
    assert!(within >= 18, "{within}/20");
}

#[test]
#[ignore = "long: 20 seeds of PoWER on the banana"]
fn sweep_power_linear_banana() {
    // Paper: 9 episodes for the banana.
    let (_, first) = sweep("banana-linear", 20, false);
    let within = first.iter().filter(|f| f.is_some_and(|e| e <= 9)).count();
    assert!(within >= 18, "{within}/20");
}

#[test]
#[ignore = "long: 20 seeds of REINFORCE on the cucumber (reported, not asserted to fail)"]
fn sweep_reinforce_cucumber() {
    sweep("cucumber-reinforce", 20, true);
}

#[test]
#[ignore = "long: 20 seeds of PI² on the lever door"]
fn sweep_pi2_lever_door() {
    // Acceptance: the noiseless profile opens the door at 100 % of roll-outs after at most
    // 110 trials (paper: 110), in every seed. Besides the 3 evaluations after every update,
    // the final profile of each seed is executed on 20 fresh plants (new sensor-noise
    // streams); the mean noiseless cost per update over the seeds is the cost curve.
    let s = skill("lever-door");
    let mut curve = vec![0.0; 11];
    let mut after = Vec::new();
    for seed in 0..20u64 {
        let r = run(&s, seed, false);
        assert!(r.episodes.last().unwrap().trials <= 110);
        for (c, e) in curve.iter_mut().zip(&r.episodes) {
            *c += e.greedy / 20.0;
        }
        let opened = (0..20)
            .filter(|k| {
                run_skill(&r.learned, 1000 + 20 * seed + k)
                    .unwrap()
                    .goal_reached
            })
            .count();
        let trials = r
            .success_after()
            .and_then(|u| r.episodes.iter().find(|e| e.episode == u))
            .map(|e| e.trials);
        eprintln!("lever-door seed {seed}: success from {trials:?} trials on; final profile opens {opened}/20 fresh doors");
        assert_eq!(opened, 20, "seed {seed}");
        after.push(trials);
    }
    let trials: Vec<usize> = after
        .iter()
        .map(|t| t.expect("succeeds by 110 trials"))
        .collect();
    eprintln!(
        "lever-door: 20/20 seeds; success from {}–{} trials on (median {}); mean noiseless cost per update {:.1?}",
        trials.iter().min().unwrap(),
        trials.iter().max().unwrap(),
        { let mut t = trials.clone(); t.sort_unstable(); t[t.len() / 2] },
        curve
    );
    assert!(trials.iter().all(|t| *t <= 110));
}

#[test]
#[ignore = "calibration: the return and cut of fixed linear policies"]
fn scan_fixed_policies() {
    use contex::skills::{cutting_rollout, CuttingReward, CuttingTrace, PolicySpec};
    for name in ["cucumber-linear", "banana-linear"] {
        let s = skill(name);
        let SkillTask::Tff(t) = &s.task else { panic!() };
        let world = WorldSource::resolve(&s.world).unwrap();
        for theta in [
            [0.0, 0.0, 8.0],
            [0.0, 0.0, 12.0],
            [0.0, 0.0, 16.0],
            [0.0, 0.0, 20.0],
            [0.0, 0.0, 25.0],
            [200.0, 0.0, 8.0],
            [200.0, 40.0, 8.0],
            [0.0, 60.0, 10.0],
        ] {
            let mut p = t.policy.clone();
            p.set_parameters(&theta);
            let PolicySpec::LinearCutting { geometry, .. } = p else {
                panic!()
            };
            let mut built = p.build().unwrap();
            let mut plant = world.plant(5);
            let mut trace = CuttingTrace::with_capacity(geometry, 40_000);
            let mut line = String::new();
            for _ in 0..4 {
                let (r, cut) = cutting_rollout(
                    &t.spec,
                    &mut plant,
                    &mut built,
                    &mut trace,
                    &CuttingReward::default(),
                )
                .unwrap();
                line += &format!(
                    " {r:7.1} {} d{:.2}",
                    if cut { "CUT" } else { "   " },
                    trace.depth_phase()
                );
            }
            eprintln!("{name} θ {theta:?}:{line}");
        }
    }
}

#[test]
#[ignore = "calibration: PoWER exploration settings from CONTEX_SKILL / CONTEX_STD / CONTEX_H"]
fn scan_power_settings() {
    let name = std::env::var("CONTEX_SKILL").unwrap_or_else(|_| "cucumber-linear".into());
    let s = with_overrides(skill(&name));
    let seeds: u64 = std::env::var("CONTEX_SEEDS")
        .map(|v| v.parse().unwrap())
        .unwrap_or(10);
    let mut ok = 0;
    let mut firsts = Vec::new();
    for seed in 0..seeds {
        let r = run(&s, seed, false);
        ok += usize::from(r.episodes.last().unwrap().greedy_success);
        firsts.push(r.first_success());
        eprintln!(
            "seed {seed}: first {:?} final θ {:.1?} greedy {:.1}",
            r.first_success(),
            r.episodes.last().unwrap().parameters,
            r.episodes.last().unwrap().greedy
        );
    }
    eprintln!("{name}: {ok}/{seeds}; first success {firsts:?}");
}

#[test]
#[ignore = "analysis: how much of per-step force noise reaches the knife, and what REINFORCE sees"]
fn per_step_noise_is_low_passed_by_knife_and_vegetable() {
    use contex::skills::{
        cutting_rollout, BuiltPolicy, CuttingReward, CuttingTrace, NoisyPolicy, PolicySpec,
        Reinforce, ReinforceConfig,
    };
    let s = skill("cucumber-linear");
    let SkillTask::Tff(t) = &s.task else { panic!() };
    let world = WorldSource::resolve(&s.world).unwrap();
    let reward = CuttingReward::default();
    let theta = [150.0, 40.0, 8.0];
    let mut spec = t.policy.clone();
    spec.set_parameters(&theta);
    let PolicySpec::LinearCutting { geometry, .. } = spec else {
        panic!()
    };
    let BuiltPolicy::Linear(mut policy) = spec.build().unwrap() else {
        panic!()
    };
    let mut trace = CuttingTrace::with_capacity(geometry, 40_000);
    let std_of = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    // 1. The same vegetable (same plant seed, same sensor noise) with and without 3 N of
    //    white set-point noise: how much of it shows in the measured cutting force during
    //    the first second of contact, before the runs can part ways at a layer.
    let mut quiet = world.plant(11);
    cutting_rollout(&t.spec, &mut quiet, &mut policy, &mut trace, &reward).unwrap();
    let f0: Vec<f64> = trace.steps().iter().map(|s| s.force_n).collect();
    let mut loud = world.plant(11);
    let mut noisy = NoisyPolicy::new(&mut policy, 3.0, &mut rng);
    cutting_rollout(&t.spec, &mut loud, &mut noisy, &mut trace, &reward).unwrap();
    let diff: Vec<f64> = trace
        .steps()
        .iter()
        .zip(&f0)
        .skip(400)
        .take(1000)
        .map(|(a, b)| a.force_n - b)
        .collect();
    eprintln!(
        "3 N white set-point noise shows as {:.3} N (std) in the measured cutting force",
        std_of(&diff)
    );
    // 2. REINFORCE's gradient estimate from 5 batches of 10 roll-outs at the same θ.
    for batch in 0..5 {
        let mut plant = world.plant(100 + batch);
        let episodes: Vec<_> = (0..10)
            .map(|_| {
                let mut noisy = NoisyPolicy::new(&mut policy, 3.0, &mut rng);
                let r = cutting_rollout(&t.spec, &mut plant, &mut noisy, &mut trace, &reward)
                    .unwrap()
                    .0;
                (noisy.into_eligibility(), r)
            })
            .collect();
        let mut learner = Reinforce::new(theta.to_vec(), ReinforceConfig::default()).unwrap();
        let u = learner.update(&episodes).unwrap();
        let e: Vec<f64> = episodes.iter().map(|(e, _)| e.value()[2]).collect();
        eprintln!(
            "batch {batch}: gradient estimate {:.2?}, eligibility of C std {:.1}",
            u.gradient,
            std_of(&e)
        );
    }
}

#[test]
#[ignore = "analysis: the learned cutting policies at first success and at the end, on fresh vegetables"]
fn cutting_policies_on_fresh_vegetables() {
    // Each policy is executed once on each of 20 fresh plants (a fresh vegetable: no slice
    // of an earlier incomplete cut hanging on), so the count measures the policy, not a
    // chain of evaluations in which one miss makes the next vegetable harder.
    let name = std::env::var("CONTEX_SKILL").unwrap_or_else(|_| "cucumber-linear".into());
    let s = with_overrides(skill(&name));
    let fresh = |learned: &SkillFile, seed: u64| {
        (0..20)
            .filter(|k| {
                run_skill(learned, 5000 + 20 * seed + k)
                    .unwrap()
                    .goal_reached
            })
            .count()
    };
    let (mut all_first, mut all_best, mut all_last) = (0, 0, 0);
    for seed in 0..20u64 {
        let r = run(&s, seed, false);
        let last = fresh(&r.learned, seed);
        let first = r.first_success().map(|u| {
            let mut p = r.learned.clone();
            if let SkillTask::Tff(t) = &mut p.task {
                t.policy.set_parameters(&r.episodes[u - 1].parameters);
            }
            fresh(&p, seed)
        });
        // The best-evaluated update (highest noiseless return among those that cut on
        // every evaluation), as a keep-the-best rule would return it.
        let best = r
            .episodes
            .iter()
            .filter(|e| e.greedy_success)
            .max_by(|a, b| a.greedy.total_cmp(&b.greedy))
            .map(|e| {
                let mut p = r.learned.clone();
                if let SkillTask::Tff(t) = &mut p.task {
                    t.policy.set_parameters(&e.parameters);
                }
                fresh(&p, seed)
            });
        all_first += usize::from(first == Some(20));
        all_last += usize::from(last == 20);
        all_best += usize::from(best == Some(20));
        eprintln!(
            "{name} seed {seed}: first success {:?} cuts {first:?}/20 fresh; best-evaluated {best:?}/20; final θ {:.1?} cuts {last}/20 fresh",
            r.first_success(),
            r.episodes.last().unwrap().parameters
        );
    }
    eprintln!("{name}: policy at first success cuts 20/20 fresh in {all_first} seeds; best-evaluated in {all_best}; final policy in {all_last}");
}

#[test]
#[ignore = "analysis: mean return and cut rate of fixed linear policies over 20 fresh vegetables"]
fn return_landscape_of_fixed_policies() {
    use contex::skills::{cutting_rollout, CuttingReward, CuttingTrace, PolicySpec};
    let name = std::env::var("CONTEX_SKILL").unwrap_or_else(|_| "cucumber-linear".into());
    let terminal: f64 = std::env::var("CONTEX_TERMINAL")
        .map(|v| v.parse().unwrap())
        .unwrap_or(50.0);
    let s = skill(&name);
    let SkillTask::Tff(t) = &s.task else { panic!() };
    let world = WorldSource::resolve(&s.world).unwrap();
    let reward = CuttingReward {
        cut_through_reward: terminal,
        ..CuttingReward::default()
    };
    for a in [0.0, 150.0, 300.0] {
        for b in [0.0, 50.0, 100.0] {
            let mut line = String::new();
            for c in [0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0] {
                let mut p = t.policy.clone();
                p.set_parameters(&[a, b, c]);
                let PolicySpec::LinearCutting { geometry, .. } = p else {
                    panic!()
                };
                let mut built = p.build().unwrap();
                let mut trace = CuttingTrace::with_capacity(geometry, 40_000);
                let (mut sum, mut cuts) = (0.0, 0);
                for k in 0..20 {
                    let mut plant = world.plant(9000 + k);
                    let (r, cut) =
                        cutting_rollout(&t.spec, &mut plant, &mut built, &mut trace, &reward)
                            .unwrap();
                    sum += r;
                    cuts += usize::from(cut);
                }
                line += &format!(" C{c:>4}: {:>6.1} {:>2}/20 |", sum / 20.0, cuts);
            }
            eprintln!("A {a:>5} B {b:>5}:{line}");
        }
    }
}
