//! Runs, learning curves and their text outputs: determinism, seeding, percentile bands,
//! CSV and SVG.

use contex::learn::*;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn diamond() -> GraphEnv {
    let e = |a, b, l: f64| Edge {
        from: NodeId(a),
        to: NodeId(b),
        length_m: l,
        robot_time_s: 2.0 * l,
    };
    let g = EdgeList::new(
        6,
        vec![
            e(0, 2, 0.1),
            e(2, 4, 0.1),
            e(4, 5, 0.1),
            e(5, 3, 0.1),
            e(0, 1, 0.2),
            e(1, 3, 0.2),
            e(1, 0, 0.2),
        ],
    )
    .unwrap();
    GraphEnv::new(g, NodeId(0), NodeId(3)).unwrap()
}

fn batch(runs: u32, seed: u64) -> Runs {
    run_many(
        &QLambdaConfig::default(),
        &RunsConfig { runs, episodes: 15 },
        |_| Ok(diamond()),
        &mut OptimalCost::edges(2),
        &mut ChaCha8Rng::seed_from_u64(seed),
    )
    .unwrap()
    .0
}

#[test]
fn same_seed_gives_identical_curves_and_bytes() {
    let (a, b) = (batch(20, 9), batch(20, 9));
    assert_eq!(a, b);
    let band = BandConfig::default();
    let (ca, cb) = (a.curve(&band).unwrap(), b.curve(&band).unwrap());
    assert_eq!(curve_csv(&ca), curve_csv(&cb));
    assert_eq!(runs_csv(&a), runs_csv(&b));
    let plot = |c: &LearningCurve| {
        plot_svg(
            &[PlotSeries {
                label: "Q(λ)",
                curve: c,
            }],
            &[],
            &PlotConfig::default(),
        )
    };
    assert_eq!(plot(&ca), plot(&cb));
    assert_ne!(runs_csv(&a), runs_csv(&batch(20, 10)));
}

/// Seeds are drawn up front in run order, so a smaller batch is a prefix of a larger one.
#[test]
fn a_smaller_batch_is_a_prefix_of_a_larger_one() {
    let (small, large) = (batch(3, 4), batch(8, 4));
    assert_eq!(small.runs[..], large.runs[..3]);
}

/// The oracle draws from its own stream: judging convergence does not change learning.
#[test]
fn the_oracle_does_not_change_what_is_learned() {
    let judged = batch(5, 2);
    let (unjudged, _) = run_many(
        &QLambdaConfig::default(),
        &RunsConfig {
            runs: 5,
            episodes: 15,
        },
        |_| Ok(diamond()),
        &mut (),
        &mut ChaCha8Rng::seed_from_u64(2),
    )
    .unwrap();
    for (a, b) in judged.runs.iter().zip(&unjudged.runs) {
        assert_eq!(a.episodes, b.episodes);
        assert_eq!(a.table, b.table);
        assert!(b.greedy_optimal.iter().all(Option::is_none));
        assert_eq!(b.converged_after(), None);
    }
}

#[test]
fn curve_statistics_match_the_runs() {
    let runs = batch(20, 1);
    let curve = runs.curve(&BandConfig::default()).unwrap();
    assert_eq!(curve.episodes.len(), 15);
    for (i, e) in curve.episodes.iter().enumerate() {
        assert_eq!(e.episode, i as u32 + 1);
        let edges: Vec<f64> = runs
            .runs
            .iter()
            .map(|r| f64::from(r.episodes[i].cost.edges))
            .collect();
        let mean = edges.iter().sum::<f64>() / 20.0;
        assert!((e.edges.mean - mean).abs() < 1e-12);
        let mut sorted = edges.clone();
        sorted.sort_by(f64::total_cmp);
        assert_eq!(e.edges.lower, quantile_sorted(&sorted, 0.15).unwrap());
        assert_eq!(e.edges.min, sorted[0]);
        let ok = runs
            .runs
            .iter()
            .filter(|r| r.episodes[i].goal_reached())
            .count();
        assert_eq!(e.success_rate, ok as f64 / 20.0);
        // Robot time is twice the length on every edge of this graph.
        assert!((e.robot_time_s.mean - 2.0 * e.length_m.mean).abs() < 1e-9);
    }
    // Learning works: the last episodes cost about the optimal 2 edges.
    assert!(
        curve.episodes[14].edges.mean < 3.5,
        "{:?}",
        curve.episodes[14]
    );
    let c = runs.convergence(&BandConfig::default()).unwrap();
    // The back edge 1 → 0 makes a loop, where the paper's 20/k reward flips the policy now
    // and then: not every run has settled after 15 episodes.
    assert_eq!(c.runs, 20);
    assert!(c.converged >= 10, "{c:?}");
    assert!(c.lower.unwrap() <= c.median.unwrap());
}

#[test]
fn curve_csv_has_a_header_and_one_row_per_episode() {
    let curve = batch(4, 3).curve(&BandConfig::default()).unwrap();
    let csv = curve_csv(&curve);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "episode,edges_mean,edges_p15,edges_p85,length_m_mean,length_m_p15,length_m_p85,\
         robot_time_s_mean,robot_time_s_p15,robot_time_s_p85,success_rate"
    );
    assert_eq!(lines.len(), 16);
    for (i, l) in lines[1..].iter().enumerate() {
        let cols: Vec<&str> = l.split(',').collect();
        assert_eq!(cols.len(), 11);
        assert_eq!(cols[0], (i + 1).to_string());
        assert!(cols.iter().all(|c| c.parse::<f64>().is_ok()), "{l}");
    }
}

#[test]
fn svg_has_axes_bands_lines_title_and_an_escaped_legend() {
    let runs = batch(20, 5);
    let curve = runs.curve(&BandConfig::default()).unwrap();
    let plain = run_many(
        &QLambdaConfig::q_learning(),
        &RunsConfig {
            runs: 20,
            episodes: 15,
        },
        |_| Ok(diamond()),
        &mut (),
        &mut ChaCha8Rng::seed_from_u64(5),
    )
    .unwrap()
    .0
    .curve(&BandConfig::default())
    .unwrap();
    let config = PlotConfig {
        title: "Diamond <short & long>".to_string(),
        ..PlotConfig::default()
    };
    let svg = plot_svg(
        &[
            PlotSeries {
                label: "Q(λ)",
                curve: &curve,
            },
            PlotSeries {
                label: "Q-learning",
                curve: &plain,
            },
        ],
        &[ReferenceLine {
            label: "optimal (BFS)",
            value: 2.0,
        }],
        &config,
    );
    assert!(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
    assert!(svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches("<polygon").count(), 2);
    assert_eq!(svg.matches("<polyline").count(), 2);
    assert!(svg.contains("Diamond &lt;short &amp; long&gt;"));
    assert!(svg.contains(">episode</text>"));
    assert!(svg.contains(">edges per episode</text>"));
    assert!(svg.contains("Q(λ) (mean, 15–85 %)"));
    assert!(svg.contains("optimal (BFS)"));
    assert!(svg.contains("stroke-dasharray"));
    assert!(!svg.contains("NaN") && !svg.contains("inf"));
}

#[test]
fn svg_of_nothing_is_still_a_valid_frame() {
    let svg = plot_svg(&[], &[], &PlotConfig::default());
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(!svg.contains("NaN"));
}

#[test]
fn invalid_band_and_run_count_are_errors() {
    let runs = batch(2, 0);
    let bad = BandConfig {
        lower: 0.9,
        upper: 0.1,
    };
    assert_eq!(runs.curve(&bad).unwrap_err().field, "band.upper");
    let err = run_many(
        &QLambdaConfig::default(),
        &RunsConfig {
            runs: 0,
            episodes: 3,
        },
        |_| Ok(diamond()),
        &mut (),
        &mut ChaCha8Rng::seed_from_u64(0),
    )
    .unwrap_err();
    assert!(
        matches!(err, LearnError::Config(ConfigError { field: "runs", .. })),
        "{err}"
    );
}

proptest! {
    #[test]
    fn band_lies_within_the_samples(
        samples in prop::collection::vec(-1e6f64..1e6, 1..60),
        a in 0.0f64..=1.0,
        b in 0.0f64..=1.0,
    ) {
        let (lower, upper) = if a <= b { (a, b) } else { (b, a) };
        let band = Band::of(&samples, &BandConfig { lower, upper }).unwrap();
        let min = samples.iter().copied().fold(f64::INFINITY, f64::min);
        let max = samples.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        prop_assert!(band.lower <= band.upper);
        prop_assert!(min <= band.lower && band.upper <= max);
        prop_assert_eq!((band.min, band.max), (min, max));
        let slack = 1e-9 * max.abs().max(min.abs()).max(1.0);
        prop_assert!(min - slack <= band.mean && band.mean <= max + slack);
        let p15 = Band::of(&samples, &BandConfig::default()).unwrap();
        prop_assert!(p15.lower <= p15.upper);
    }

    #[test]
    fn quantile_is_monotone_in_q(
        mut samples in prop::collection::vec(-1e3f64..1e3, 1..40),
        a in 0.0f64..=1.0,
        b in 0.0f64..=1.0,
    ) {
        samples.sort_by(f64::total_cmp);
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        prop_assert!(quantile_sorted(&samples, lo).unwrap() <= quantile_sorted(&samples, hi).unwrap());
    }
}

/// The greedy curve is the oracle's walk after each episode: on the diamond a greedy walk
/// that completes the task costs 2 or 4 edges (or the step limit when it does not), and
/// `runs.csv` carries the same costs, so others can compute the measures anew.
#[test]
fn the_greedy_curve_and_runs_csv_carry_the_oracles_costs() {
    let runs = batch(6, 8);
    let band = BandConfig::default();
    let greedy = runs.greedy_curve(&band).unwrap().expect("the oracle costs");
    assert_eq!(greedy.episodes.len(), 15);
    let limit = f64::from(runs.learner.max_steps_per_episode);
    for (i, g) in greedy.episodes.iter().enumerate() {
        let costs: Vec<f64> = runs
            .runs
            .iter()
            .map(|r| r.greedy_cost[i].unwrap())
            .map(|c| if c.is_finite() { c } else { limit })
            .collect();
        assert!(
            costs.iter().all(|&c| c == 2.0 || c == 4.0 || c == limit),
            "{costs:?}"
        );
        assert!((g.cost.mean - costs.iter().sum::<f64>() / 6.0).abs() < 1e-12);
        // Optimal verdicts and costs agree.
        for r in &runs.runs {
            assert_eq!(r.greedy_optimal[i], Some(r.greedy_cost[i] == Some(2.0)));
        }
    }
    let m = runs.metrics(2.0, &band).unwrap();
    let curve = runs.curve(&band).unwrap();
    let within = |x: f64| x <= 3.0;
    assert_eq!(
        m.to_mean_optimum,
        curve
            .episodes
            .iter()
            .find(|e| within(e.edges.mean))
            .map(|e| e.episode)
    );
    assert_eq!(
        m.greedy_to_mean_optimum,
        greedy
            .episodes
            .iter()
            .find(|e| within(e.cost.mean))
            .map(|e| e.episode)
    );
    let csv = curve_with_greedy_csv(&curve, Some(&greedy));
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].ends_with(
        ",success_rate,greedy_edges_mean,greedy_edges_p15,greedy_edges_p85,greedy_success_rate"
    ));
    assert_eq!(lines.len(), 16);
    assert!(lines[1..].iter().all(|l| l.split(',').count() == 15));
    let rows = runs_csv(&runs);
    assert!(rows
        .lines()
        .next()
        .unwrap()
        .ends_with(",greedy_optimal,greedy_edges"));
    let r0 = &runs.runs[0];
    let first = rows.lines().nth(1).unwrap();
    let cost = match r0.greedy_cost[0].unwrap() {
        c if c.is_finite() => c.to_string(),
        _ => "inf".to_string(),
    };
    assert!(first.ends_with(&format!(",{cost}")), "{first}");
    // No costs: the plain CSV columns and empty greedy ones.
    let bare = curve_with_greedy_csv(&curve, None);
    assert!(bare.lines().skip(1).all(|l| l.ends_with(",,,,")));
}
