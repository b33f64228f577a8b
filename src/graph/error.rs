//! The one error type of the graph level.

use super::ids::{EdgeId, NodeId};

/// What went wrong reading, validating or editing a task graph.
///
/// A file error is one line naming the file, the line and column where known, the field,
/// and what would be valid, in the format of the world files:
///
/// ```text
/// maze.graph.ron:40:19: field `edges[2].to`: node 9 does not exist (the graph has nodes 0, 1, 2, 3)
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GraphError {
    /// The file could not be read.
    #[error("{origin}: cannot read the graph file: {message}")]
    Io {
        /// File path.
        origin: String,
        /// The operating system's reason.
        message: String,
    },
    /// The text is not RON, or does not fit the format (unknown, missing or mistyped field,
    /// a file that ends early).
    #[error("{origin}:{line}:{col}: {}{message}", field.as_ref().map(|f| format!("field `{f}`: ")).unwrap_or_default())]
    Syntax {
        /// File path.
        origin: String,
        /// Line, from 1.
        line: usize,
        /// Column in bytes, from 1.
        col: usize,
        /// Path of the field being read when the error occurred, if known.
        field: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// Neither a built-in graph nor an existing file.
    #[error("`{name}` is neither a built-in graph ({builtins}) nor an existing file")]
    UnknownGraph {
        /// The name or path given.
        name: String,
        /// The built-in names, comma-separated.
        builtins: String,
    },
    /// The file has no `version` field.
    #[error("{origin}:1:1: field `version`: missing (expected `version: {supported}` for this version of contex)")]
    MissingVersion {
        /// File path.
        origin: String,
        /// The version this build reads.
        supported: u32,
    },
    /// The file has a version this build does not read.
    #[error("{origin}:{line}:{col}: field `version`: unsupported version {found} (this version of contex reads version {supported})")]
    UnsupportedVersion {
        /// File path.
        origin: String,
        /// Line, from 1.
        line: usize,
        /// Column in bytes, from 1.
        col: usize,
        /// The version in the file.
        found: u64,
        /// The version this build reads.
        supported: u32,
    },
    /// A value is out of range or inconsistent with the rest of the graph.
    #[error("{origin}:{line}:{col}: field `{field}`: {message}")]
    Invalid {
        /// File path.
        origin: String,
        /// Line, from 1 (0 if the field could not be located).
        line: usize,
        /// Column in bytes, from 1 (0 if the field could not be located).
        col: usize,
        /// Path of the field, e.g. `edges[2].to`.
        field: String,
        /// What is wrong and what would be valid.
        message: String,
    },
    /// An edit names a node that does not exist.
    #[error("node {node} does not exist")]
    UnknownNode {
        /// The node.
        node: NodeId,
    },
    /// An edit names an edge that does not exist.
    #[error("edge {edge} does not exist")]
    UnknownEdge {
        /// The edge.
        edge: EdgeId,
    },
    /// The start node cannot be removed.
    #[error("node {node} is the start and cannot be removed")]
    StartRemoval {
        /// The start node.
        node: NodeId,
    },
    /// A node state's history does not have κ entries.
    #[error("a node state has {found} history poses; the graph has κ = {expected}")]
    HistoryLength {
        /// κ.
        expected: usize,
        /// Entries given.
        found: usize,
    },
    /// A number is NaN or infinite, or out of its range.
    #[error("{what} is {value}; expected {valid}")]
    OutOfRange {
        /// What the number is.
        what: &'static str,
        /// The value given.
        value: f64,
        /// What would be valid.
        valid: &'static str,
    },
}
