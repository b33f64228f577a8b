//! Sampled pose trajectories: CSV parsing and formatting, resampling, and RMS errors.

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use super::quat::align_hemisphere;
use super::DmpError;
use crate::math::{quat_exp, quat_log, rotation_vector, Pose, Quat, Vec3};

/// The header line of a pose CSV.
pub const POSE_CSV_HEADER: &str = "t,x,y,z,qw,qx,qy,qz";
const FIELDS: [&str; 8] = ["t", "x", "y", "z", "qw", "qx", "qy", "qz"];
/// Accepted deviation of a CSV quaternion's norm from 1; the quaternion is then normalised.
/// Loose enough for six printed decimals, tight enough to catch a wrong column.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// A pose trajectory sampled at strictly increasing times.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseTrajectory {
    /// Sample times in s, strictly increasing.
    pub times_s: Vec<f64>,
    /// Poses (`tcp_in_world`), one per time.
    pub poses: Vec<Pose>,
}

impl PoseTrajectory {
    /// A trajectory from times and poses, validated with [`PoseTrajectory::validate`].
    pub fn new(times_s: Vec<f64>, poses: Vec<Pose>) -> Result<Self, DmpError> {
        let t = Self { times_s, poses };
        t.validate(1)?;
        Ok(t)
    }

    /// An empty trajectory with room for `n` samples.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            times_s: Vec::with_capacity(n),
            poses: Vec::with_capacity(n),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times_s.len()
    }

    /// `true` if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.times_s.is_empty()
    }

    /// Time from the first to the last sample, in s (0 for fewer than two samples).
    pub fn duration_s(&self) -> f64 {
        match (self.times_s.first(), self.times_s.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Checks lengths, sample count (at least `min_samples`), finiteness and strictly
    /// increasing time. Quaternions are unit by construction of [`Quat`].
    pub fn validate(&self, min_samples: usize) -> Result<(), DmpError> {
        if self.times_s.len() != self.poses.len() {
            return Err(DmpError::LengthMismatch {
                times: self.times_s.len(),
                poses: self.poses.len(),
            });
        }
        if self.len() < min_samples {
            return Err(DmpError::TooShort {
                samples: self.len(),
                min: min_samples,
            });
        }
        for (k, (t, p)) in self.times_s.iter().zip(&self.poses).enumerate() {
            let finite = t.is_finite()
                && p.position_m.iter().all(|v| v.is_finite())
                && p.orientation.coords.iter().all(|v| v.is_finite());
            if !finite {
                return Err(DmpError::NonFiniteSample { sample: k });
            }
            if k > 0 && *t <= self.times_s[k - 1] {
                return Err(DmpError::NonMonotonicTime {
                    sample: k,
                    previous_s: self.times_s[k - 1],
                    time_s: *t,
                });
            }
        }
        Ok(())
    }

    /// Parses a pose CSV: a header whose first columns are `t,x,y,z,qw,qx,qy,qz`, then one
    /// sample per line (t in s, position in m, unit quaternion scalar first) with as many
    /// fields as the header has columns; columns after the eighth are ignored. Blank lines
    /// are skipped.
    /// Quaternions whose norm is within [`QUATERNION_NORM_TOLERANCE`] of 1 are normalised.
    /// Errors name the 1-based line (the header is line 1) and column.
    pub fn parse_csv(text: &str) -> Result<Self, DmpError> {
        let mut lines = text.lines().enumerate();
        let header = loop {
            match lines.next() {
                None => {
                    return Err(DmpError::CsvEmpty {
                        expected: POSE_CSV_HEADER,
                    })
                }
                Some((_, l)) if l.trim().is_empty() => continue,
                Some((i, l)) => break (i + 1, l),
            }
        };
        let columns: Vec<&str> = header.1.split(',').map(str::trim).collect();
        // Columns after the pose are ignored, so that a richer recording (the path CSV of
        // `contex follow`, with wrenches and frames) is a demonstration as it stands.
        if columns.len() < FIELDS.len() || columns[..FIELDS.len()] != FIELDS {
            return Err(DmpError::CsvHeader {
                line: header.0,
                found: header.1.trim().to_owned(),
                expected: POSE_CSV_HEADER,
            });
        }
        let mut out = PoseTrajectory::with_capacity(text.len() / 80);
        for (i, l) in lines {
            let line = i + 1;
            if l.trim().is_empty() {
                continue;
            }
            let mut v = [0.0f64; 8];
            let mut n = 0;
            for (c, field) in l.split(',').enumerate() {
                if c < 8 {
                    let text = field.trim();
                    v[c] = match text.parse::<f64>() {
                        Ok(x) if x.is_finite() => x,
                        _ => {
                            return Err(DmpError::CsvNumber {
                                line,
                                column: c + 1,
                                field: FIELDS[c],
                                text: text.to_owned(),
                            })
                        }
                    };
                }
                n += 1;
            }
            if n != columns.len() {
                return Err(DmpError::CsvFieldCount {
                    line,
                    found: n,
                    expected: columns.len(),
                });
            }
            if let Some(&previous_s) = out.times_s.last() {
                if v[0] <= previous_s {
                    return Err(DmpError::CsvNonMonotonicTime {
                        line,
                        previous_s,
                        time_s: v[0],
                    });
                }
            }
            let q = nalgebra::Quaternion::new(v[4], v[5], v[6], v[7]);
            let norm = q.norm();
            if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
                return Err(DmpError::CsvNonUnitQuaternion {
                    line,
                    norm,
                    tolerance: QUATERNION_NORM_TOLERANCE,
                });
            }
            out.times_s.push(v[0]);
            out.poses.push(Pose {
                position_m: Vec3::new(v[1], v[2], v[3]),
                orientation: Quat::new_unchecked(q / norm),
            });
        }
        Ok(out)
    }

    /// Formats the trajectory as a pose CSV that [`PoseTrajectory::parse_csv`] reads back
    /// (header line, then `t,x,y,z,qw,qx,qy,qz` with 9 decimals, `\n` line ends).
    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(16 + self.len() * 100);
        s.push_str(POSE_CSV_HEADER);
        s.push('\n');
        for (t, p) in self.times_s.iter().zip(&self.poses) {
            let (x, q) = (&p.position_m, p.orientation.quaternion());
            // Writing to a String cannot fail.
            let _ = writeln!(
                s,
                "{t:.9},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9}",
                x.x, x.y, x.z, q.w, q.i, q.j, q.k
            );
        }
        s
    }

    /// Pose at each of the sorted times `query_s`, by linear interpolation of position and
    /// geodesic interpolation (slerp) of orientation between neighbouring samples; times
    /// outside the trajectory get its first or last pose. Needs a non-empty trajectory.
    fn resample_sorted<'a>(
        &'a self,
        query_s: impl Iterator<Item = f64> + 'a,
    ) -> impl Iterator<Item = Pose> + 'a {
        let mut k = 0;
        query_s.map(move |t| {
            let n = self.len();
            while k + 1 < n && self.times_s[k + 1] <= t {
                k += 1;
            }
            if k + 1 >= n || t <= self.times_s[k] {
                return self.poses[k];
            }
            let (a, b) = (&self.poses[k], &self.poses[k + 1]);
            let s = (t - self.times_s[k]) / (self.times_s[k + 1] - self.times_s[k]);
            let qb = align_hemisphere(&a.orientation, &b.orientation);
            Pose {
                position_m: a.position_m + (b.position_m - a.position_m) * s,
                orientation: quat_exp(&(quat_log(&(qb * a.orientation.conjugate())) * s))
                    * a.orientation,
            }
        })
    }
}

/// Root-mean-square and maximum errors between a demonstration and a reproduction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RmsErrors {
    /// RMS of the position error ‖p_demo − p_rollout‖, in m.
    pub rms_position_m: f64,
    /// RMS of the rotation angle between the orientations, in rad.
    pub rms_angle_rad: f64,
    /// Largest position error, in m.
    pub max_position_m: f64,
    /// Largest rotation angle between the orientations, in rad.
    pub max_angle_rad: f64,
    /// Number of demonstration samples compared.
    pub samples: usize,
}

/// Compares a roll-out with a demonstration at the demonstration's sample times.
///
/// Both time axes are taken relative to their first sample, so a roll-out that starts at 0
/// compares with a demonstration that starts at any time. The roll-out is resampled at the
/// demonstration's times ([`PoseTrajectory`]'s linear/slerp interpolation; past its end it
/// holds its last pose). The angle error is the rotation angle of q_demo ⊗ q̄_rollout,
/// 2 ‖log‖ ∈ [0, π], so the sign of either quaternion does not matter.
pub fn rms_errors(demo: &PoseTrajectory, rollout: &PoseTrajectory) -> Result<RmsErrors, DmpError> {
    demo.validate(1)?;
    rollout.validate(1)?;
    let (t0_demo, t0_roll) = (demo.times_s[0], rollout.times_s[0]);
    let resampled = rollout.resample_sorted(demo.times_s.iter().map(|t| t - t0_demo + t0_roll));
    let (mut sp, mut sa, mut mp, mut ma) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (d, r) in demo.poses.iter().zip(resampled) {
        let ep = (d.position_m - r.position_m).norm();
        let ea = rotation_vector(&(d.orientation * r.orientation.conjugate())).norm();
        sp += ep * ep;
        sa += ea * ea;
        mp = mp.max(ep);
        ma = ma.max(ea);
    }
    let n = demo.len() as f64;
    Ok(RmsErrors {
        rms_position_m: (sp / n).sqrt(),
        rms_angle_rad: (sa / n).sqrt(),
        max_position_m: mp,
        max_angle_rad: ma,
        samples: demo.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "t,x,y,z,qw,qx,qy,qz\n\
        0.0,0,0,0,1,0,0,0\n\
        0.5,1,2,3,0.7071067812,0,0,0.7071067812\n\
        \n\
        1.0,2,4,6,0,0,0,1\n";

    #[test]
    fn parses_a_small_csv() {
        let t = PoseTrajectory::parse_csv(SMALL).unwrap();
        assert_eq!(t.times_s, vec![0.0, 0.5, 1.0]);
        assert_eq!(t.poses[1].position_m, Vec3::new(1.0, 2.0, 3.0));
        assert!((t.poses[1].orientation.angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }

    #[test]
    fn csv_errors_name_line_and_column() {
        let bad_number = "t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n1,0,abc,0,1,0,0,0\n";
        assert_eq!(
            PoseTrajectory::parse_csv(bad_number),
            Err(DmpError::CsvNumber {
                line: 3,
                column: 3,
                field: "y",
                text: "abc".into()
            })
        );
        let nan = "t,x,y,z,qw,qx,qy,qz\n0,NaN,0,0,1,0,0,0\n";
        assert!(matches!(
            PoseTrajectory::parse_csv(nan),
            Err(DmpError::CsvNumber {
                line: 2,
                column: 2,
                ..
            })
        ));
        let short = "t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0\n";
        assert_eq!(
            PoseTrajectory::parse_csv(short),
            Err(DmpError::CsvFieldCount {
                line: 2,
                found: 7,
                expected: 8
            })
        );
        let backwards = "t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n\n0,0,0,0,1,0,0,0\n";
        assert!(matches!(
            PoseTrajectory::parse_csv(backwards),
            Err(DmpError::CsvNonMonotonicTime { line: 4, .. })
        ));
        let non_unit = "t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n1,0,0,0,1,1,0,0\n";
        match PoseTrajectory::parse_csv(non_unit) {
            Err(DmpError::CsvNonUnitQuaternion { line: 3, norm, .. }) => {
                assert!((norm - 2f64.sqrt()).abs() < 1e-12)
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(matches!(
            PoseTrajectory::parse_csv("time,x\n"),
            Err(DmpError::CsvHeader { line: 1, .. })
        ));
        assert!(matches!(
            PoseTrajectory::parse_csv("\n  \n"),
            Err(DmpError::CsvEmpty { .. })
        ));
    }

    /// A recording with more columns than the pose (as `contex follow -o` writes) is read
    /// by its first eight; a row must still have a field for every header column.
    #[test]
    fn csv_columns_after_the_pose_are_ignored() {
        let wide = "t,x,y,z,qw,qx,qy,qz,fx,fy\n0,0,0,0,1,0,0,0,5,6\n1,1,0,0,1,0,0,0,7,8\n";
        let t = PoseTrajectory::parse_csv(wide).unwrap();
        assert_eq!(t.times_s, vec![0.0, 1.0]);
        assert_eq!(t.poses[1].position_m, Vec3::new(1.0, 0.0, 0.0));
        let ragged = "t,x,y,z,qw,qx,qy,qz,fx\n0,0,0,0,1,0,0,0\n";
        assert_eq!(
            PoseTrajectory::parse_csv(ragged),
            Err(DmpError::CsvFieldCount {
                line: 2,
                found: 8,
                expected: 9
            })
        );
        assert!(matches!(
            PoseTrajectory::parse_csv("t,x,y,z,qw,qx,qy\n"),
            Err(DmpError::CsvHeader { line: 1, .. })
        ));
    }

    #[test]
    fn csv_round_trips() {
        let t = PoseTrajectory::parse_csv(SMALL).unwrap();
        let again = PoseTrajectory::parse_csv(&t.to_csv()).unwrap();
        assert_eq!(again.len(), 3);
        for (a, b) in t.poses.iter().zip(&again.poses) {
            assert!((a.position_m - b.position_m).norm() < 1e-9);
            assert!(a.orientation.angle_to(&b.orientation) < 1e-8);
        }
    }

    #[test]
    fn rms_of_a_constant_offset() {
        let demo = PoseTrajectory::parse_csv(SMALL).unwrap();
        let mut roll = demo.clone();
        // Shift the roll-out by 1 mm in x and 0.01 rad about z, and start its clock at 5 s.
        for (t, p) in roll.times_s.iter_mut().zip(&mut roll.poses) {
            *t += 5.0;
            p.position_m.x += 1e-3;
            p.orientation = Quat::from_axis_angle(&Vec3::z_axis(), 0.01) * p.orientation;
        }
        let e = rms_errors(&demo, &roll).unwrap();
        assert!((e.rms_position_m - 1e-3).abs() < 1e-12);
        assert!((e.rms_angle_rad - 0.01).abs() < 1e-9);
        assert_eq!(e.samples, 3);
    }

    #[test]
    fn resampling_interpolates_between_samples() {
        let demo = PoseTrajectory::parse_csv(SMALL).unwrap();
        let p: Vec<Pose> = demo.resample_sorted([0.25, 2.0].into_iter()).collect();
        assert!((p[0].position_m - Vec3::new(0.5, 1.0, 1.5)).norm() < 1e-12);
        assert!((p[0].orientation.angle() - std::f64::consts::FRAC_PI_4).abs() < 1e-9);
        assert_eq!(p[1], demo.poses[2]);
    }
}
