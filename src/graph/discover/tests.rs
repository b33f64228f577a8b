//! Unit tests of discovery's geometry against hand-checked values: places centred between
//! the walls felt across them, cut paths moved onto the line between their nodes and led in
//! from the tail, and the heading a pass arrived with.

use super::{arrival_heading, centre_path, centred_position, lead_in, turned_back_at};
use crate::control::PathSample;
use crate::math::{Pose, Vec3};

fn at(x: f64, y: f64, z: f64) -> Pose {
    Pose {
        position_m: Vec3::new(x, y, z),
        ..Pose::IDENTITY
    }
}

/// The gearbox's 1/2 crossing: the gear lane along y (x ∈ [−0.044, −0.036]) meets the
/// neutral lane along x (y ∈ [−0.004, 0.004]). Samples moving along y pressed on the lane's
/// walls (0.5 mm into them) and samples moving along x pressed on the neutral lane's walls
/// put the place at the crossing's centre, (−0.040, 0); z, where no wall was felt, stays.
#[test]
fn a_place_is_centred_between_the_walls_felt_across_it() {
    let place = Vec3::new(-0.0356, 0.0013, 0.0002);
    let along_y = Vec3::y();
    let along_x = Vec3::x();
    let samples = vec![
        // Gear lane, high wall (x = −0.036): the wall pushes towards −x (with the 2 N
        // centring spring towards +x).
        (
            Vec3::new(-0.0355, 0.006, 0.0),
            along_y,
            Vec3::new(-7.0, 0.0, 0.0),
        ),
        (
            Vec3::new(-0.0355, -0.006, 0.0),
            -along_y,
            Vec3::new(-7.0, 0.0, 0.0),
        ),
        // Gear lane, low wall (x = −0.044): pushes towards +x.
        (
            Vec3::new(-0.0445, 0.004, 0.0),
            along_y,
            Vec3::new(9.0, 0.0, 0.0),
        ),
        // Neutral lane, both walls (y = ±0.004).
        (
            Vec3::new(-0.030, 0.0045, 0.0),
            -along_x,
            Vec3::new(2.0, -7.0, 0.0),
        ),
        (
            Vec3::new(-0.030, -0.0045, 0.0),
            -along_x,
            Vec3::new(2.0, 7.0, 0.0),
        ),
        // Free in the crossing: only the centring spring's 2 N, below half the 7 N probe.
        (
            Vec3::new(-0.039, 0.0, 0.0),
            along_y,
            Vec3::new(2.0, 0.0, 0.0),
        ),
        // Too far away (beyond the 12 mm radius): another lane's wall.
        (
            Vec3::new(-0.0555, 0.0, 0.0),
            along_y,
            Vec3::new(7.0, 0.0, 0.0),
        ),
        // Head-on into a wall along x (its tangent along x): no side wall of x.
        (
            Vec3::new(-0.0447, 0.0, 0.0),
            -along_x,
            Vec3::new(7.0, 0.0, 0.0),
        ),
    ];
    let (c, centred) = centred_position(&place, samples.into_iter(), 0.012, 3.5);
    assert_eq!(centred, [true, true, false]);
    // x: mean of the high wall −0.0355 and the low wall −0.0445.
    assert!((c.x - (-0.040)).abs() < 1e-12, "{c:?}");
    assert!(c.y.abs() < 1e-12, "{c:?}");
    assert_eq!(c.z, place.z);
}

/// One wall only (a dead end's end wall, a floor), or a midpoint farther than the radius:
/// the coordinate stays.
#[test]
fn a_place_with_one_wall_felt_stays() {
    let place = Vec3::new(0.0, 0.0, 0.0);
    let one_wall = vec![(
        Vec3::new(0.002, 0.005, 0.0),
        Vec3::y(),
        Vec3::new(-7.0, 0.0, 0.0),
    )];
    assert_eq!(
        centred_position(&place, one_wall.into_iter(), 0.012, 3.5),
        (place, [false; 3])
    );
    let far = vec![
        (
            Vec3::new(0.011, 0.0, 0.0),
            Vec3::y(),
            Vec3::new(-7.0, 0.0, 0.0),
        ),
        (
            Vec3::new(0.010, 0.0, 0.0),
            Vec3::y(),
            Vec3::new(7.0, 0.0, 0.0),
        ),
    ];
    // Midpoint 0.0105 < 0.012: taken; within 10.5 mm only the low wall is felt.
    assert!(
        (centred_position(&place, far.clone().into_iter(), 0.012, 3.5)
            .0
            .x
            - 0.0105)
            .abs()
            < 1e-12
    );
    assert_eq!(
        centred_position(&place, far.into_iter(), 0.0105, 3.5),
        (place, [false; 3])
    );
}

/// A lane pressed against its wall 4.5 mm beside the line of its nodes: every sample moves
/// 4.5 mm across, none along.
#[test]
fn a_cut_path_is_moved_onto_the_line_of_its_nodes() {
    let mut poses: Vec<Pose> = (0..=100)
        .map(|k| at(-0.0355, 0.0047 + 0.0005 * k as f64, 0.0))
        .collect();
    let tail = at(-0.040, 0.0, 0.0);
    let head = at(-0.040, 0.0547, 0.0);
    centre_path(&mut poses, (&tail, [true; 3]), (&head, [true; 3]));
    for (k, p) in poses.iter().enumerate() {
        assert!((p.position_m.x - (-0.040)).abs() < 1e-12, "{k}: {p:?}");
        assert!((p.position_m.y - (0.0047 + 0.0005 * k as f64)).abs() < 1e-12);
    }
}

/// A node not centred across the path (a corner's stall point in a branch's mouth) does not
/// move it: only the centred head does, at the end.
#[test]
fn a_cut_path_moves_only_towards_centred_coordinates() {
    let mut poses: Vec<Pose> = (0..=10)
        .map(|k| at(-0.001 * k as f64, 0.0015, 0.0))
        .collect();
    let tail = at(0.0, 0.0034, 0.0);
    let head = at(-0.010, 0.0, 0.0);
    centre_path(
        &mut poses,
        (&tail, [true, false, false]),
        (&head, [true, true, false]),
    );
    assert!((poses[0].position_m.y - 0.0015).abs() < 1e-12);
    assert!((poses[5].position_m.y - 0.00075).abs() < 1e-12);
    assert!(poses[10].position_m.y.abs() < 1e-12);
}

/// Different offsets at the two ends blend along the arc length: 4 mm across at the start,
/// none at the end, 2 mm half-way.
#[test]
fn a_cut_path_blends_its_end_offsets_along_its_length() {
    let mut poses: Vec<Pose> = (0..=10).map(|k| at(0.0, 0.001 * k as f64, 0.0)).collect();
    let tail = at(-0.004, 0.0, 0.0);
    let head = at(0.0, 0.012, 0.0); // 2 mm beyond the last sample, along the path: no offset
    centre_path(&mut poses, (&tail, [true; 3]), (&head, [true; 3]));
    assert!((poses[0].position_m.x - (-0.004)).abs() < 1e-12);
    assert!((poses[5].position_m.x - (-0.002)).abs() < 1e-12);
    assert!(poses[10].position_m.x.abs() < 1e-12);
    assert!((poses[10].position_m.y - 0.010).abs() < 1e-12);
}

/// A path 4.7 mm from its tail, recorded at 0.05 m/s in 10 ms samples: the lead-in takes
/// 4.7 mm / 0.05 m/s = 94 ms, in ⌈94 / 10⌉ = 10 samples 9.4 ms apart, and the recorded
/// samples follow, 94 ms later.
#[test]
fn a_cut_path_is_led_in_from_its_tail() {
    let mut times: Vec<f64> = (0..=100).map(|k| 0.5 + 0.01 * k as f64).collect();
    let mut poses: Vec<Pose> = (0..=100)
        .map(|k| at(0.0, 0.0047 + 0.0005 * k as f64, 0.0))
        .collect();
    let tail = at(0.0, 0.0, 0.0);
    lead_in(&mut times, &mut poses, &tail, 0.05);
    assert_eq!(times.len(), 111);
    assert_eq!(poses.len(), 111);
    assert_eq!(times[0], 0.0);
    assert_eq!(poses[0], tail);
    assert!((times[1] - 0.0094).abs() < 1e-12);
    assert!((poses[1].position_m.y - 0.00047).abs() < 1e-12);
    assert!((times[10] - 0.094).abs() < 1e-12);
    assert!((poses[10].position_m.y - 0.0047).abs() < 1e-12);
    assert!((times[110] - (0.094 + 1.0)).abs() < 1e-12);
    // Strictly increasing, as the DMP fit needs.
    assert!(times.windows(2).all(|w| w[1] > w[0]));
}

/// A path that starts at its tail (within 1 mm) is left as it is.
#[test]
fn a_path_that_starts_at_its_tail_has_no_lead_in() {
    let mut times = vec![0.0, 0.01, 0.02];
    let mut poses = vec![
        at(0.0005, 0.0, 0.0),
        at(0.0, 0.001, 0.0),
        at(0.0, 0.002, 0.0),
    ];
    let before = (times.clone(), poses.clone());
    lead_in(&mut times, &mut poses, &at(0.0, 0.0, 0.0), 0.05);
    assert_eq!((times, poses), before);
}

fn sample_at(x: f64, y: f64) -> PathSample {
    let mut s = PathSample::default();
    s.pose.position_m = Vec3::new(x, y, 0.0);
    s
}

/// A pass along −x, 1 mm a sample, whose last step turns towards +y (43° off −x, as a
/// pass that stops at a crossing while its probe pushes it into the side opening): over
/// a 20 mm span its arrival is the chord from the last sample at least 20 mm back,
/// (0.369, 0.25), to (0.3485, 0.2514): (−0.0205, 0.0014) / 0.020548 =
/// (−0.99767, 0.06813), 3.9° off −x.
#[test]
fn arrival_heading_is_the_chord_over_the_span_not_the_last_step() {
    let mut path: Vec<PathSample> = (0..=40)
        .map(|k| sample_at(0.39 - 0.001 * k as f64, 0.25))
        .collect();
    path.push(sample_at(0.3485, 0.2514));
    let h = arrival_heading(&path, 0.02).unwrap();
    assert!(
        (h.x + 0.99767).abs() < 1e-5 && (h.y - 0.06813).abs() < 1e-5,
        "{h:?}"
    );
    let last = path[41].pose.position_m - path[40].pose.position_m;
    assert!(
        last.y / last.norm() > 0.68,
        "the last step is 43° off −x: {last:?}"
    );
}

/// A pass shorter than the span arrives along its whole chord; one that did not move has
/// no arrival heading.
#[test]
fn arrival_heading_of_short_and_still_passes() {
    let path = [
        sample_at(0.0, 0.0),
        sample_at(0.0, 0.003),
        sample_at(0.004, 0.003),
    ];
    let h = arrival_heading(&path, 0.02).unwrap();
    assert!(
        (h.x - 0.8).abs() < 1e-12 && (h.y - 0.6).abs() < 1e-12,
        "{h:?}"
    );
    assert_eq!(
        arrival_heading(&[sample_at(0.1, 0.1), sample_at(0.1, 0.1)], 0.02),
        None
    );
    assert_eq!(arrival_heading(&[], 0.02), None);
}

/// A pass that crept down a corridor (x = 3.5472, 0.5 mm a sample, from y = 1.1 to 1.049),
/// bounced off the far wall of the corner there to (3.5527, 1.05) and came back up along the
/// corridor's other wall (x = 3.5491) to y = 1.0575, where it met its own path (as in the 40x40
/// perfect maze of seed 1): it turned back at the sample farthest from its last one, the
/// corner's (3.5472, 1.049), 8.71 mm away (the bounce at (3.5527, 1.05) is 8.32 mm away).
#[test]
fn a_pass_that_comes_back_along_its_corridor_turned_back_at_the_corner() {
    let mut path: Vec<PathSample> = (0..=102)
        .map(|k| sample_at(3.5472, 1.1 - 0.0005 * k as f64))
        .collect();
    path.push(sample_at(3.5527, 1.05));
    path.extend((1..=15).map(|k| sample_at(3.5491, 1.05 + 0.0005 * k as f64)));
    assert_eq!(turned_back_at(&path, 0.02, 0.006, 0.05), Some(102));
}

/// A pass that went round a square loop of 0.1 m (1 mm a sample) and came back within 1.5 mm
/// of where it started did not turn back: it left a node tolerance of its last sample.
#[test]
fn a_pass_round_a_loop_did_not_turn_back() {
    let mut path = Vec::new();
    path.extend((0..100).map(|k| sample_at(0.001 * k as f64, 0.0)));
    path.extend((0..100).map(|k| sample_at(0.1, 0.001 * k as f64)));
    path.extend((0..100).map(|k| sample_at(0.1 - 0.001 * k as f64, 0.1)));
    path.extend((0..=97).map(|k| sample_at(0.0015, 0.1 - 0.001 * k as f64)));
    assert_eq!(turned_back_at(&path, 0.02, 0.006, 0.05), None);
    assert_eq!(turned_back_at(&path[..1], 0.02, 0.006, 0.05), None);
}
