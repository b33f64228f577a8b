//! The error type of the `dmp` boundary.

use thiserror::Error;

/// What can go wrong when parsing, fitting, configuring or rolling out a Cartesian DMP.
///
/// Every variant carries the numbers that explain it. CSV problems name the 1-based line
/// (the header is line 1) and, where it applies, the 1-based column; problems in a
/// trajectory given in memory name the 0-based sample index.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DmpError {
    /// The CSV input has no header line.
    #[error("CSV is empty: expected the header line `{expected}`")]
    CsvEmpty {
        /// The header that would be valid.
        expected: &'static str,
    },
    /// The first line is not the expected header.
    #[error("CSV line {line}: header is `{found}`, expected it to begin with `{expected}`")]
    CsvHeader {
        /// 1-based line number.
        line: usize,
        /// The header as found (trimmed).
        found: String,
        /// The header that would be valid.
        expected: &'static str,
    },
    /// A data line has the wrong number of fields.
    #[error("CSV line {line}: {found} fields, expected {expected}, one per header column")]
    CsvFieldCount {
        /// 1-based line number.
        line: usize,
        /// Number of comma-separated fields found.
        found: usize,
        /// Number of fields expected.
        expected: usize,
    },
    /// A field is not a finite decimal number.
    #[error("CSV line {line}, column {column} ({field}): `{text}` is not a finite number")]
    CsvNumber {
        /// 1-based line number.
        line: usize,
        /// 1-based column number.
        column: usize,
        /// Name of the column from the header.
        field: &'static str,
        /// The offending text (trimmed).
        text: String,
    },
    /// Time does not increase strictly from one CSV line to the next.
    #[error("CSV line {line}: time {time_s} s is not after the previous time {previous_s} s")]
    CsvNonMonotonicTime {
        /// 1-based line number.
        line: usize,
        /// Time on the previous data line, in s.
        previous_s: f64,
        /// Time on this line, in s.
        time_s: f64,
    },
    /// The quaternion on a CSV line is not of unit norm (within the tolerance).
    #[error("CSV line {line}: quaternion norm {norm} is not 1 (tolerance {tolerance})")]
    CsvNonUnitQuaternion {
        /// 1-based line number.
        line: usize,
        /// Euclidean norm of (qw, qx, qy, qz).
        norm: f64,
        /// Accepted deviation of the norm from 1.
        tolerance: f64,
    },
    /// A trajectory has too few samples to be fitted or resampled.
    #[error("trajectory has {samples} samples, at least {min} are needed")]
    TooShort {
        /// Number of samples given.
        samples: usize,
        /// Minimum number of samples.
        min: usize,
    },
    /// Times and poses of a trajectory differ in length.
    #[error("trajectory has {times} times but {poses} poses")]
    LengthMismatch {
        /// Number of time stamps.
        times: usize,
        /// Number of poses.
        poses: usize,
    },
    /// Time does not increase strictly at a sample of an in-memory trajectory.
    #[error("sample {sample}: time {time_s} s is not after the previous time {previous_s} s")]
    NonMonotonicTime {
        /// 0-based sample index.
        sample: usize,
        /// Time of the previous sample, in s.
        previous_s: f64,
        /// Time of this sample, in s.
        time_s: f64,
    },
    /// A sample of an in-memory trajectory is not finite (NaN or infinite).
    #[error("sample {sample} is not finite")]
    NonFiniteSample {
        /// 0-based sample index.
        sample: usize,
    },
    /// A configuration value or argument is out of its valid range.
    #[error("invalid DMP parameter: {field} = {value} ({valid})")]
    InvalidParameter {
        /// Name of the configuration field.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What would be valid.
        valid: &'static str,
    },
    /// A weight vector has the wrong length.
    #[error("weight vector has {found} entries, expected {expected} (6 per basis function)")]
    WeightCount {
        /// Number of weights given.
        found: usize,
        /// Number expected: 6 × number of basis functions.
        expected: usize,
    },
    /// A speed profile is malformed.
    #[error("speed profile sample {sample}: {reason}")]
    InvalidSpeedProfile {
        /// 0-based index of the offending sample.
        sample: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// The regularised normal equations of the fit are not positive definite.
    #[error(
        "least-squares fit failed: normal equations of {n_basis} basis functions are singular"
    )]
    SingularFit {
        /// Number of basis functions.
        n_basis: usize,
    },
}
