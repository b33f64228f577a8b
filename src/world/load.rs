//! Reading world files: RON parsing, validation, and error messages that point at the place.
//!
//! [`parse_world`] deserialises a [`WorldDef`] with `ron` (syntax errors, unknown and missing
//! fields come from there, with a position) and then validates its values. Every problem is
//! reported as one line, `FILE:LINE:COL: field `PATH`: WHAT (expected …)`, for instance
//!
//! ```text
//! maze.ron:14:32: field `mechanism.Slot.wall.stiffness_n_per_m`: must be positive, got -5 (expected a stiffness in N/m > 0)
//! ```
//!
//! Validation works on the parsed value and names the field by its path; a small RON-aware
//! scanner ([`locate_field`]) then finds where that path's value starts in the source text.
//! Columns count bytes from 1, as `ron` does.
//!
//! Built-in worlds are embedded from `worlds/*.ron`, so `contex run maze` needs no files:
//!
//! ```
//! use contex::world::{builtin_names, resolve_world};
//! for name in builtin_names() {
//!     let (world, origin) = resolve_world(name).unwrap();
//!     assert_eq!(origin, format!("builtin:{name}"));
//!     assert_eq!(&world.name, name);
//! }
//! ```
//!
//! What validation checks, and why zero is or is not allowed:
//! - stiffnesses, masses, inertias, periods, clearances, lever, radii, tolerances: `> 0`
//!   (zero would make the plant singular or a region empty);
//! - dampings, friction, noise, spring stiffnesses, detent peaks: `>= 0` (zero is a valid
//!   idealisation: no loss, no noise, no spring);
//! - every number finite (no NaN or infinity anywhere);
//! - slots: 1–3 distinct coordinates, one value per coordinate in every point, tube indices in
//!   range, tubes of non-zero length, no duplicate tubes or points, every point used, the
//!   network connected through shared points (tubes that cross without sharing a point do not
//!   meet), tubes apart except at their shared points (centre lines more than
//!   `2 · clearance_m` apart, and tubes that share a point at an acute angle parting before
//!   either ends), and the start inside the free region;
//! - chains: axes non-zero, `min < max`, `initial` within the limits, the start at the grip;
//! - gates and conditions: indices in range, points of the slot's dimension, probabilities in
//!   [0, 1], blocks that fit the mechanism; `max_substep_s <= control_period_s`;
//! - a slot world's goal and task goals (`Near`, also under `Ever`) reach the free region:
//!   the goal point lies within `clearance_m + radius_m` of a tube's centre line;
//! - exploration hints: search directions, probes and pairs each listed once; in a slot
//!   world every search direction moves along one of the slot's coordinates;
//! - caps on what would make a run's cost absurd (a world passes them or is refused with
//!   the cap in the message): [`MIN_CONTROL_PERIOD_S`], [`MAX_SUBSTEPS`], [`MAX_EXTENT_M`]
//!   for the slot's span, the start and every place, [`MAX_KAPPA`], and tolerances and
//!   clearance no larger than the world: `node_tolerance_m`, `path_tolerance_m` and
//!   `clearance_m` at most the span of a slot's tube network (the diagonal of its centre
//!   lines' bounding box, rotations as arc length), tolerances at most a chain's reach.

use std::path::Path;

use crate::world::schema::{
    BlockDef, ChainDef, ConditionDef, DetentDef, GateDef, JointDef, JointKind, MechanismDef,
    PoseDef, SlotDef, TaskDef, TruthDef, WorldDef,
};

/// Why a world could not be read, validated, generated or imported.
///
/// Every message is one line that names the file (or `builtin:NAME`), the line and column
/// where known, the field, and what would be valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WorldError {
    /// The file could not be read.
    #[error("{origin}: cannot read the world file: {message}")]
    Io {
        /// File path.
        origin: String,
        /// The operating system's reason.
        message: String,
    },
    /// The text is not RON, or does not fit the schema (unknown, missing or mistyped field).
    #[error("{origin}:{line}:{col}: {}{message}", field.as_ref().map(|f| format!("field `{f}`: ")).unwrap_or_default())]
    Syntax {
        /// File path or `builtin:NAME`.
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
    /// A value is out of its valid range or inconsistent with the rest of the world.
    #[error("{}: field `{field}`: {message}", place(origin, *line, *col))]
    Invalid {
        /// File path, `builtin:NAME`, or a generator's name.
        origin: String,
        /// Line, from 1; 0 when the world has no source text.
        line: usize,
        /// Column in bytes, from 1; 0 when the world has no source text.
        col: usize,
        /// Path of the field, e.g. `mechanism.Slot.points[3]`.
        field: String,
        /// What is wrong and what would be valid.
        message: String,
    },
    /// Neither a built-in world nor an existing file.
    #[error("`{name}` is neither a built-in world ({builtins}) nor an existing file")]
    UnknownWorld {
        /// The name or path given.
        name: String,
        /// The built-in names, comma-separated.
        builtins: String,
    },
    /// A text maze grid is malformed.
    #[error("{origin}:{line}:{col}: {message}")]
    Grid {
        /// File path of the grid.
        origin: String,
        /// Line, from 1.
        line: usize,
        /// Column in characters, from 1.
        col: usize,
        /// What is wrong and what would be valid.
        message: String,
    },
    /// A maze generator parameter is out of range.
    #[error("maze parameter `{field}`: {message}")]
    MazeSpec {
        /// The parameter, e.g. `cols`.
        field: &'static str,
        /// What is wrong and what would be valid.
        message: String,
    },
}

fn place(origin: &str, line: usize, col: usize) -> String {
    if line == 0 {
        origin.to_string()
    } else {
        format!("{origin}:{line}:{col}")
    }
}

/// Smallest control period a world may have, in s: at 10 µs a second of robot time is
/// already 10⁵ control steps, and an exploration of minutes takes hours.
pub const MIN_CONTROL_PERIOD_S: f64 = 1e-5;

/// Most integration substeps per control period (`control_period_s / max_substep_s`, default
/// 2): more cost that many times the work per step.
pub const MAX_SUBSTEPS: f64 = 1000.0;

/// Largest extent of a world, in m: a slot's span (rotations as arc length on `lever_m`),
/// `lever_m` itself, the start position, a chain's joint origins and prismatic limits, and
/// the places goals, tasks and barriers name. A robot's workspace is a few metres.
pub const MAX_EXTENT_M: f64 = 100.0;

/// Largest history length κ (`explore.kappa`), the same as the graph file's
/// (`graph::MAX_KAPPA`): the cost of discovery grows steeply with κ.
pub const MAX_KAPPA: usize = 16;

/// The names of the built-in worlds, in the order `contex world list` shows them.
pub fn builtin_names() -> &'static [&'static str] {
    &BUILTIN_NAMES
}

const BUILTIN_NAMES: [&str; 7] = [
    "maze",
    "maze-locked",
    "door",
    "gearbox",
    "bayonet",
    "maze10x10",
    "lever-door",
];

/// The RON text of a built-in world, embedded in the binary, or `None` for an unknown name.
pub fn builtin_world(name: &str) -> Option<&'static str> {
    Some(match name {
        "maze" => include_str!("../../worlds/maze.ron"),
        "maze-locked" => include_str!("../../worlds/maze-locked.ron"),
        "door" => include_str!("../../worlds/door.ron"),
        "gearbox" => include_str!("../../worlds/gearbox.ron"),
        "bayonet" => include_str!("../../worlds/bayonet.ron"),
        "maze10x10" => include_str!("../../worlds/maze10x10.ron"),
        "lever-door" => include_str!("../../worlds/lever-door.ron"),
        _ => return None,
    })
}

/// Parses and validates a world from RON text. `origin` names the text in messages: a file
/// path, or `builtin:NAME`.
pub fn parse_world(text: &str, origin: &str) -> Result<WorldDef, WorldError> {
    // `implicit_some` lets optional sections be written plainly (`truth: (...)`), which is
    // what a hand-written file says; `Some(...)`, as `world_to_ron` writes, is still read.
    let world: WorldDef = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str(text)
        .map_err(|e| syntax_error(text, origin, &e))?;
    if let Err(p) = validate(&world) {
        let (line, col) = locate_field(text, &p.field).unwrap_or((0, 0));
        return Err(WorldError::Invalid {
            origin: origin.to_string(),
            line,
            col,
            field: p.field,
            message: p.message,
        });
    }
    Ok(world)
}

/// Reads, parses and validates a world file.
pub fn load_world(path: &Path) -> Result<WorldDef, WorldError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| WorldError::Io {
        origin: origin.clone(),
        message: e.to_string(),
    })?;
    parse_world(&text, &origin)
}

/// A built-in world by name, else a world file by path; returns the world and its origin
/// (`builtin:NAME` or the path) for messages and summaries.
pub fn resolve_world(name_or_path: &str) -> Result<(WorldDef, String), WorldError> {
    if let Some(text) = builtin_world(name_or_path) {
        let origin = format!("builtin:{name_or_path}");
        return Ok((parse_world(text, &origin)?, origin));
    }
    let path = Path::new(name_or_path);
    if !path.exists() {
        return Err(WorldError::UnknownWorld {
            name: name_or_path.to_string(),
            builtins: builtin_names().join(", "),
        });
    }
    Ok((load_world(path)?, name_or_path.to_string()))
}

/// Validates a world that has no source text (a generated one); errors carry no line.
pub fn validate_world(world: &WorldDef, origin: &str) -> Result<(), WorldError> {
    validate(world).map_err(|p| WorldError::Invalid {
        origin: origin.to_string(),
        line: 0,
        col: 0,
        field: p.field,
        message: p.message,
    })
}

/// Writes a world as pretty RON that [`parse_world`] reads back equal: fields in schema order,
/// four spaces of indent, and lists nested deeper than a point (points, tubes, vectors) kept on
/// one line each. The same world always gives the same bytes.
///
/// # Panics
/// Never for a [`WorldDef`]: every part of it serialises to RON.
pub fn world_to_ron(world: &WorldDef) -> String {
    let config = ron::ser::PrettyConfig::new()
        .depth_limit(3)
        .indentor("    ".to_string())
        .new_line("\n".to_string());
    let mut text =
        ron::ser::to_string_pretty(world, config).expect("a WorldDef always serialises to RON");
    text.push('\n');
    text
}

fn syntax_error(text: &str, origin: &str, e: &ron::error::SpannedError) -> WorldError {
    let d = describe_ron_error(text, e);
    WorldError::Syntax {
        origin: origin.to_string(),
        line: d.line,
        col: d.col,
        field: d.field,
        message: d.message,
    }
}

/// A ron parse error told the way contex reports every file problem: line, column, the field
/// path at that place (from [`path_at`]) and a message in words.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RonErrorPlace {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1 (bytes, as ron counts).
    pub col: usize,
    /// The field path at the error, when there is one.
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
}

/// Describe a ron error in `text`: shared by every RON file contex reads (worlds, graphs).
pub fn describe_ron_error(text: &str, e: &ron::error::SpannedError) -> RonErrorPlace {
    use ron::error::Error as E;
    let (line, col) = (e.position.line, e.position.col);
    let here = path_at(text, line, col);
    let join = |name: &str| {
        if here.is_empty() {
            name.to_string()
        } else {
            format!("{here}.{name}")
        }
    };
    // ron's own texts for these lack spaces and the path; say it the way validation does.
    let (field, message) = match &e.code {
        E::NoSuchStructField {
            expected, found, ..
        } => {
            // ron reports the position after the field name, where `here` already names it.
            let f = if here == *found || here.ends_with(&format!(".{found}")) {
                here.clone()
            } else {
                join(found)
            };
            let valid: Vec<String> = expected.iter().map(|s| format!("`{s}`")).collect();
            (
                Some(f),
                format!("unknown field (expected one of {})", valid.join(", ")),
            )
        }
        E::MissingStructField { field, outer } => (
            Some(join(field)),
            format!(
                "missing{}",
                outer
                    .as_ref()
                    .map(|o| format!(" (required in `{o}`)"))
                    .unwrap_or_default()
            ),
        ),
        E::DuplicateStructField { field, .. } => (Some(join(field)), "given twice".to_string()),
        E::Eof => (
            (!here.is_empty()).then_some(here),
            "the file ends early (truncated?)".to_string(),
        ),
        code => (
            (!here.is_empty()).then_some(here),
            code.to_string().replace('\n', " "),
        ),
    };
    RonErrorPlace {
        line,
        col,
        field,
        message,
    }
}

// ---------------------------------------------------------------------------------------
// The RON-aware scanner: from a field path to its place in the text, and back.

/// Enum variants that carry data in the schema. Their names appear in field paths
/// (`mechanism.Slot.clearance_m`); other names before a parenthesis (struct names such as
/// `WallDef(...)`, or `Some(...)`) are transparent, as they are to serde.
const VARIANTS: [&str; 13] = [
    "Slot",
    "Chain",
    "JointMax",
    "JointMin",
    "Barrier",
    "JointAbove",
    "JointBelow",
    "Near",
    "Ever",
    "Chance",
    "Any",
    "All",
    "Not",
];

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Ident(String),
    Atom,
    Open(u8),
    Close,
    Comma,
    Colon,
}

/// Splits RON text into tokens with their byte offsets. Tolerant: it never fails, so it can
/// also describe a file that `ron` rejected. Comments (line and nested block), attributes
/// (`#![enable(...)]`), strings, raw strings and chars are skipped or kept as one atom.
fn tokens(text: &str) -> Vec<(Tok, usize)> {
    let b = text.as_bytes();
    let n = b.len();
    let mut out = Vec::new();
    let mut i = 0;
    let is_ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    while i < n {
        let c = b[i];
        let start = i;
        match c {
            _ if c.is_ascii_whitespace() => i += 1,
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < n && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                // RON block comments nest.
                let mut depth = 0usize;
                while i < n {
                    if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                        depth += 1;
                        i += 2;
                    } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                        depth -= 1;
                        i += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        i += 1;
                    }
                }
            }
            b'#' => {
                // An attribute: `#![...]`; skip to its closing bracket.
                i += 1;
                if b.get(i) == Some(&b'!') {
                    i += 1;
                }
                if b.get(i) == Some(&b'[') {
                    let mut depth = 0usize;
                    while i < n {
                        match b[i] {
                            b'[' => depth += 1,
                            b']' => {
                                depth -= 1;
                                if depth == 0 {
                                    i += 1;
                                    break;
                                }
                            }
                            _ => {}
                        }
                        i += 1;
                    }
                }
            }
            b'"' => {
                i = skip_quoted(b, i, b'"');
                out.push((Tok::Atom, start));
            }
            b'\'' => {
                i = skip_quoted(b, i, b'\'');
                out.push((Tok::Atom, start));
            }
            b'b' if matches!(b.get(i + 1), Some(b'"') | Some(b'\'')) => {
                i = skip_quoted(b, i + 1, b[i + 1]);
                out.push((Tok::Atom, start));
            }
            b'r' if matches!(b.get(i + 1), Some(b'"') | Some(b'#')) => {
                let mut j = i + 1;
                let mut hashes = 0;
                while j < n && b[j] == b'#' {
                    hashes += 1;
                    j += 1;
                }
                if b.get(j) == Some(&b'"') {
                    // Raw string r#"..."#: ends at a quote followed by as many hashes.
                    j += 1;
                    while j < n {
                        if b[j] == b'"'
                            && b[j + 1..]
                                .iter()
                                .take(hashes)
                                .filter(|&&h| h == b'#')
                                .count()
                                == hashes
                        {
                            j += 1 + hashes;
                            break;
                        }
                        j += 1;
                    }
                    i = j;
                    out.push((Tok::Atom, start));
                } else {
                    // Raw identifier r#name.
                    let s = j;
                    while j < n && is_ident(b[j]) {
                        j += 1;
                    }
                    out.push((Tok::Ident(text[s..j].to_string()), start));
                    i = j.max(i + 1);
                }
            }
            _ if c.is_ascii_alphabetic() || c == b'_' => {
                while i < n && is_ident(b[i]) {
                    i += 1;
                }
                out.push((Tok::Ident(text[start..i].to_string()), start));
            }
            _ if c.is_ascii_digit() || c == b'-' || c == b'+' || c == b'.' => {
                i += 1;
                while i < n && (is_ident(b[i]) || matches!(b[i], b'.' | b'+' | b'-')) {
                    i += 1;
                }
                out.push((Tok::Atom, start));
            }
            b'(' | b'[' | b'{' => {
                i += 1;
                out.push((Tok::Open(c), start));
            }
            b')' | b']' | b'}' => {
                i += 1;
                out.push((Tok::Close, start));
            }
            b',' => {
                i += 1;
                out.push((Tok::Comma, start));
            }
            b':' => {
                i += 1;
                out.push((Tok::Colon, start));
            }
            _ => {
                // Any other character (a stray symbol, the rest of a UTF-8 sequence) is
                // skipped; ron reports it, the scanner only needs the structure around it.
                i += 1;
                while i < n && !b[i].is_ascii() {
                    i += 1;
                }
            }
        }
    }
    out
}

fn skip_quoted(b: &[u8], open: usize, quote: u8) -> usize {
    let mut i = open + 1;
    while i < b.len() {
        match b[i] {
            b'\\' => i += 2,
            c if c == quote => return i + 1,
            _ => i += 1,
        }
    }
    b.len()
}

#[derive(Debug)]
enum FrameKind {
    Root,
    List,
    Group { named: bool },
}

#[derive(Debug)]
struct Frame {
    kind: FrameKind,
    /// Path of the value this frame is (including a variant name, if any).
    base: String,
    /// The field whose value is being read, in a struct.
    field: Option<String>,
    /// Number of positional items read so far.
    index: usize,
}

impl Frame {
    /// The path of the next value read in this frame.
    fn child(&self) -> String {
        let seg = match (&self.field, &self.kind) {
            (Some(f), _) => format!(".{f}"),
            (None, FrameKind::Root) => String::new(),
            (None, FrameKind::List) => format!("[{}]", self.index),
            // A named group with one positional item is a newtype variant: transparent.
            (None, FrameKind::Group { named: true }) if self.index == 0 => String::new(),
            (None, FrameKind::Group { .. }) => format!(".{}", self.index),
        };
        let joined = format!("{}{seg}", self.base);
        joined
            .strip_prefix('.')
            .map(str::to_string)
            .unwrap_or(joined)
    }
}

/// Walks the tokens, calling `visit(path, offset)` at the start of every value; stops early
/// when `visit` returns `false` or at the first token at or after byte offset `stop`.
/// Returns the path that is open at the stopping point.
fn walk(text: &str, stop: usize, mut visit: impl FnMut(&str, usize) -> bool) -> String {
    let toks = tokens(text);
    let mut stack = vec![Frame {
        kind: FrameKind::Root,
        base: String::new(),
        field: None,
        index: 0,
    }];
    let open_path = |stack: &[Frame]| {
        let top = stack.last().expect("the root frame is never popped");
        match &top.field {
            Some(_) => top.child(),
            None => top.base.strip_prefix('.').unwrap_or(&top.base).to_string(),
        }
    };
    // The path of an atom just read, until a separator: an error inside or right after a
    // number belongs to that number.
    let mut atom: Option<String> = None;
    let mut i = 0;
    while i < toks.len() {
        let (tok, at) = &toks[i];
        if *at >= stop {
            return atom.unwrap_or_else(|| open_path(&stack));
        }
        atom = None;
        let top = stack.last_mut().expect("the root frame is never popped");
        let next = toks.get(i + 1).map(|t| &t.0);
        match tok {
            Tok::Ident(name)
                if next == Some(&Tok::Colon) && matches!(top.kind, FrameKind::Group { .. }) =>
            {
                top.field = Some(name.clone());
                i += 2;
                continue;
            }
            Tok::Comma => {
                top.field = None;
            }
            Tok::Colon => {}
            Tok::Close => {
                if stack.len() > 1 {
                    stack.pop();
                    finish_value(stack.last_mut().expect("root remains"));
                }
            }
            Tok::Ident(_) | Tok::Atom | Tok::Open(_) => {
                let path = top.child();
                if !visit(&path, *at) {
                    return open_path(&stack);
                }
                match (tok, next) {
                    (Tok::Ident(name), Some(Tok::Open(b'('))) => {
                        let named = VARIANTS.contains(&name.as_str());
                        let base = if named {
                            format!("{path}.{name}")
                        } else {
                            path
                        };
                        stack.push(Frame {
                            kind: FrameKind::Group { named },
                            base,
                            field: None,
                            index: 0,
                        });
                        i += 2;
                        continue;
                    }
                    (Tok::Open(b'('), _) => stack.push(Frame {
                        kind: FrameKind::Group { named: false },
                        base: path,
                        field: None,
                        index: 0,
                    }),
                    (Tok::Open(_), _) => stack.push(Frame {
                        kind: FrameKind::List,
                        base: path,
                        field: None,
                        index: 0,
                    }),
                    _ => {
                        finish_value(top);
                        atom = Some(path);
                    }
                }
            }
        }
        i += 1;
    }
    atom.unwrap_or_else(|| open_path(&stack))
}

fn finish_value(frame: &mut Frame) {
    if frame.field.is_none() {
        frame.index += 1;
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text.as_bytes()[..offset.min(text.len())];
    let line = before.iter().filter(|&&c| c == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|&c| c == b'\n')
        .map_or(0, |p| p + 1);
    (line, offset - line_start + 1)
}

fn offset_of(text: &str, line: usize, col: usize) -> usize {
    let mut offset = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return offset + col.saturating_sub(1);
        }
        offset += l.len();
    }
    text.len()
}

/// Where the value of field `path` (as validation names it, e.g.
/// `mechanism.Slot.points[3]` or `gates[0].open_when.Ever.Near.radius_m`) starts in RON
/// `text`, as (line, column) from 1. A field that is absent (left at its default) gives the
/// place of its closest present ancestor; `None` only if the text has no value at all.
pub fn locate_field(text: &str, path: &str) -> Option<(usize, usize)> {
    let mut best: Option<(usize, usize)> = None; // (matched length, offset)
    walk(text, usize::MAX, |p, at| {
        let prefix = path.starts_with(p)
            && (p.len() == path.len()
                || p.is_empty()
                || matches!(path.as_bytes()[p.len()], b'.' | b'['));
        if prefix && best.is_none_or(|(len, _)| p.len() > len) {
            best = Some((p.len(), at));
        }
        // The first exact match is the place; nothing deeper can match better.
        !(prefix && p.len() == path.len())
    });
    best.map(|(_, at)| line_col(text, at))
}

/// The field path open at (line, column) of RON `text`: the field being read there.
pub fn path_at(text: &str, line: usize, col: usize) -> String {
    let target = offset_of(text, line, col);
    walk(text, target, |_, _| true)
}

// ---------------------------------------------------------------------------------------
// Validation.

/// A validation failure: the field's path and what is wrong with it.
struct Problem {
    field: String,
    message: String,
}

type Check = Result<(), Problem>;

fn problem(field: impl Into<String>, message: impl Into<String>) -> Problem {
    Problem {
        field: field.into(),
        message: message.into(),
    }
}

fn finite(field: &str, v: f64, what: &str) -> Check {
    if v.is_finite() {
        Ok(())
    } else {
        Err(problem(
            field,
            format!("must be finite, got {v} (expected {what})"),
        ))
    }
}

fn positive(field: &str, v: f64, what: &str) -> Check {
    finite(field, v, what)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(problem(
            field,
            format!("must be positive, got {v} (expected {what} > 0)"),
        ))
    }
}

fn non_negative(field: &str, v: f64, what: &str) -> Check {
    finite(field, v, what)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(problem(
            field,
            format!("must not be negative, got {v} (expected {what} >= 0)"),
        ))
    }
}

fn all_finite(field: &str, vs: &[f64], what: &str) -> Check {
    for (i, v) in vs.iter().enumerate() {
        finite(&format!("{field}.{i}"), *v, what)?;
    }
    Ok(())
}

fn all_positive(field: &str, vs: &[f64], what: &str) -> Check {
    for (i, v) in vs.iter().enumerate() {
        positive(&format!("{field}.{i}"), *v, what)?;
    }
    Ok(())
}

fn validate(w: &WorldDef) -> Check {
    let s = &w.sim;
    positive("sim.control_period_s", s.control_period_s, "a period in s")?;
    positive("sim.max_substep_s", s.max_substep_s, "a period in s")?;
    if s.max_substep_s > s.control_period_s {
        return Err(problem(
            "sim.max_substep_s",
            format!(
                "must not exceed the control period, got {} s (expected <= control_period_s = {} s)",
                s.max_substep_s, s.control_period_s
            ),
        ));
    }
    if s.control_period_s < MIN_CONTROL_PERIOD_S {
        return Err(problem(
            "sim.control_period_s",
            format!(
                "is {} s (expected at least {MIN_CONTROL_PERIOD_S} s; a robot's control period is about 0.001 s)",
                s.control_period_s
            ),
        ));
    }
    let substeps = s.control_period_s / s.max_substep_s;
    if substeps > MAX_SUBSTEPS {
        return Err(problem(
            "sim.max_substep_s",
            format!(
                "is {} s, {substeps:.0} substeps per control period (expected at most {MAX_SUBSTEPS}, max_substep_s >= {} s)",
                s.max_substep_s,
                s.control_period_s / MAX_SUBSTEPS
            ),
        ));
    }
    positive("sim.max_penetration_m", s.max_penetration_m, "a depth in m")?;
    positive(
        "sim.max_speed_m_per_s",
        s.max_speed_m_per_s,
        "a speed in m/s",
    )?;

    let r = &w.robot;
    positive("robot.mass_kg", r.mass_kg, "a mass in kg")?;
    all_positive(
        "robot.inertia_kg_m2",
        &r.inertia_kg_m2,
        "an inertia in kg m²",
    )?;
    non_negative(
        "robot.damping_n_s_per_m",
        r.damping_n_s_per_m,
        "a damping in N s/m",
    )?;
    non_negative(
        "robot.damping_nm_s_per_rad",
        r.damping_nm_s_per_rad,
        "a damping in N m s/rad",
    )?;

    let g = &w.grasp;
    positive(
        "grasp.stiffness_n_per_m",
        g.stiffness_n_per_m,
        "a stiffness in N/m",
    )?;
    positive(
        "grasp.stiffness_nm_per_rad",
        g.stiffness_nm_per_rad,
        "a stiffness in Nm/rad",
    )?;
    non_negative(
        "grasp.damping_n_s_per_m",
        g.damping_n_s_per_m,
        "a damping in N s/m",
    )?;
    non_negative(
        "grasp.damping_nm_s_per_rad",
        g.damping_nm_s_per_rad,
        "a damping in N m s/rad",
    )?;
    positive("grasp.object_mass_kg", g.object_mass_kg, "a mass in kg")?;
    all_positive(
        "grasp.object_inertia_kg_m2",
        &g.object_inertia_kg_m2,
        "an inertia in kg m²",
    )?;

    let n = &w.noise;
    non_negative(
        "noise.position_m",
        n.position_m,
        "a standard deviation in m",
    )?;
    non_negative(
        "noise.orientation_rad",
        n.orientation_rad,
        "a standard deviation in rad",
    )?;
    non_negative("noise.force_n", n.force_n, "a standard deviation in N")?;
    non_negative("noise.torque_nm", n.torque_nm, "a standard deviation in Nm")?;

    pose("start", &w.start)?;
    within_extent("start.position_m", &w.start.position_m)?;

    let dims = match &w.mechanism {
        MechanismDef::Slot(slot) => {
            validate_slot(slot, &w.start)?;
            Dims::Slot(slot)
        }
        MechanismDef::Chain(chain) => {
            validate_chain(chain, &w.start)?;
            Dims::Chain(chain.joints.len())
        }
    };

    let mut names = std::collections::BTreeMap::new();
    for (i, gate) in w.gates.iter().enumerate() {
        validate_gate(&format!("gates[{i}]"), gate, &dims)?;
        if let Some(j) = names.insert(gate.name.as_str(), i) {
            return Err(problem(
                format!("gates[{i}].name"),
                format!(
                    "`{}` is also the name of gate {j} (expected distinct names)",
                    gate.name
                ),
            ));
        }
    }
    condition("goal", &w.goal, &dims)?;
    reaches_free_region("goal", &w.goal, &dims)?;

    let e = &w.explore;
    if e.directions.is_empty() {
        return Err(problem(
            "explore.directions",
            "is empty (expected at least one search direction, e.g. \"+x\")",
        ));
    }
    if e.probes.is_empty() {
        return Err(problem(
            "explore.probes",
            "is empty (expected at least one probe, e.g. \"none\" or \"+n\")",
        ));
    }
    listed_once("explore.directions", &e.directions, |d| format!("\"{d}\""))?;
    listed_once("explore.probes", &e.probes, |p| format!("\"{p}\""))?;
    listed_once("explore.pairs", &e.pairs, |(d, p)| {
        format!("(\"{d}\", \"{p}\")")
    })?;
    if let Dims::Slot(slot) = &dims {
        let named = e
            .directions
            .iter()
            .enumerate()
            .map(|(i, d)| (format!("explore.directions[{i}]"), d))
            .chain(
                e.pairs
                    .iter()
                    .enumerate()
                    .map(|(i, (d, _))| (format!("explore.pairs[{i}].0"), d)),
            );
        for (f, d) in named {
            if !slot.coords.contains(&d.coord) {
                return Err(problem(
                    f,
                    format!(
                        "`{d}` moves along {:?}, which is not a coordinate of the slot (expected a direction along one of {:?})",
                        d.coord, slot.coords
                    ),
                ));
            }
        }
    }
    if e.kappa > MAX_KAPPA {
        return Err(problem(
            "explore.kappa",
            format!(
                "is {} (expected 0 to {MAX_KAPPA}: 0 for mazes and gears, 1 for a locked door)",
                e.kappa
            ),
        ));
    }
    positive(
        "explore.node_tolerance_m",
        e.node_tolerance_m,
        "a distance in m",
    )?;
    let size = world_size_m(w);
    at_most_world("explore.node_tolerance_m", e.node_tolerance_m, size)?;
    if let Some(t) = e.path_tolerance_m {
        positive("explore.path_tolerance_m", t, "a distance in m")?;
        at_most_world("explore.path_tolerance_m", t, size)?;
    }
    if !(1..=1000).contains(&e.attempts) {
        return Err(problem(
            "explore.attempts",
            format!("is {} (expected 1 to 1000 attempts)", e.attempts),
        ));
    }
    let c = &e.controller;
    if let Some(lever) = c.lever_m_per_rad {
        positive(
            "explore.controller.lever_m_per_rad",
            lever,
            "metres per radian",
        )?;
        if lever > 10.0 {
            return Err(problem(
                "explore.controller.lever_m_per_rad",
                format!("is {lever} m (expected a robot's lever, at most 10 m)"),
            ));
        }
    }
    for (field, v) in [
        (
            "explore.controller.blocked_while_advancing_rad",
            c.blocked_while_advancing_rad,
        ),
        ("explore.controller.plane_snap_rad", c.plane_snap_rad),
    ] {
        if !(v.is_finite() && (0.0..std::f64::consts::FRAC_PI_2).contains(&v)) {
            return Err(problem(
                field,
                format!("is {v} (expected an angle from 0 to below pi/2 rad)"),
            ));
        }
    }
    if let Some((a, b)) = c.plane {
        if a.coord == b.coord {
            return Err(problem(
                "explore.controller.plane",
                format!("is (\"{a}\", \"{b}\") (expected two directions along different axes)"),
            ));
        }
    }
    for (i, leaf) in e.leaves.iter().enumerate() {
        if leaf.skill.trim().is_empty() {
            return Err(problem(
                format!("explore.leaves[{i}].skill"),
                "is empty (expected a built-in skill name such as \"lever-door\" or a skill file)",
            ));
        }
    }

    if let Some(truth) = &w.truth {
        validate_truth(truth, w, &names)?;
    }
    validate_tasks(&w.tasks, &dims)
}

/// A value that is at most the world's size (`size`: its span or reach, in m).
fn at_most_world(field: &str, v: f64, (size, what): (f64, &str)) -> Check {
    if v > size {
        return Err(problem(
            field,
            format!("is {v} m, larger than the world (expected at most {what}, {size:.4} m)"),
        ));
    }
    Ok(())
}

/// The size tolerances are compared with, in m, and what it is.
fn world_size_m(w: &WorldDef) -> (f64, &'static str) {
    match &w.mechanism {
        MechanismDef::Slot(slot) => (slot_span_m(slot), "the span of the slot's tubes"),
        MechanismDef::Chain(chain) => {
            let norm = |p: &[f64; 3]| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            let reach = chain
                .joints
                .iter()
                .map(|j| {
                    let stroke = match j.kind {
                        JointKind::Prismatic => j.max - j.min,
                        JointKind::Revolute => 0.0,
                    };
                    norm(&j.origin.position_m) + stroke
                })
                .sum::<f64>()
                + norm(&chain.grip_in_last.position_m);
            // A chain whose links all sit at its first joint has no reach to compare with.
            if reach > 0.0 {
                (reach, "the chain's reach")
            } else {
                (MAX_EXTENT_M, "the largest world extent")
            }
        }
    }
}

/// The diagonal of the bounding box of a slot's points, in m (rotations as arc length).
fn slot_span_m(slot: &SlotDef) -> f64 {
    (0..slot.coords.len())
        .map(|i| {
            let (lo, hi) = slot
                .points
                .iter()
                .filter_map(|p| p.get(i))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(*v), hi.max(*v))
                });
            if lo <= hi {
                ((hi - lo) * slot.scale_m(i)).powi(2)
            } else {
                0.0
            }
        })
        .sum::<f64>()
        .sqrt()
}

/// Every item of a list at most once; `show` writes an item as the file does.
fn listed_once<T: PartialEq>(field: &str, items: &[T], show: impl Fn(&T) -> String) -> Check {
    for (i, x) in items.iter().enumerate() {
        if let Some(j) = items[..i].iter().position(|y| y == x) {
            return Err(problem(
                format!("{field}[{i}]"),
                format!(
                    "{} is also item {j} (expected each item once; it would be explored twice)",
                    show(x)
                ),
            ));
        }
    }
    Ok(())
}

/// Every component of a position within [`MAX_EXTENT_M`] of the origin.
fn within_extent(field: &str, p: &[f64]) -> Check {
    for (i, v) in p.iter().enumerate() {
        if v.abs() > MAX_EXTENT_M {
            return Err(problem(
                format!("{field}.{i}"),
                format!("is {v} m (expected within {MAX_EXTENT_M} m of the origin)"),
            ));
        }
    }
    Ok(())
}

/// A slot world's `Near` goal (also under `Ever`) must reach the free region: a goal point
/// inside a wall is never reached by the robot, and the ground truth would move it.
fn reaches_free_region(field: &str, goal: &ConditionDef, dims: &Dims) -> Check {
    let Dims::Slot(slot) = dims else {
        return Ok(());
    };
    match goal {
        ConditionDef::Ever(inner) => reaches_free_region(&format!("{field}.Ever"), inner, dims),
        ConditionDef::Near { point, radius_m } => {
            let d = (0..slot.tubes.len())
                .filter_map(|t| slot.project_on_tube(t, point).map(|(_, d)| d))
                .fold(f64::INFINITY, f64::min);
            let reach = slot.clearance_m + radius_m;
            if d > reach {
                return Err(problem(
                    format!("{field}.Near.point"),
                    format!(
                        "{point:?} lies {d:.4} m from the nearest tube's centre line, so the goal region is inside the walls (expected within clearance_m + radius_m = {reach:.4} m of a tube)"
                    ),
                ));
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

fn validate_tasks(tasks: &[TaskDef], dims: &Dims) -> Check {
    let mut names = std::collections::BTreeMap::new();
    for (i, t) in tasks.iter().enumerate() {
        let f = format!("tasks[{i}]");
        let valid_name = !t.name.is_empty()
            && t.name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        if !valid_name {
            return Err(problem(
                format!("{f}.name"),
                format!(
                    "`{}` is not a task name (expected letters, digits, `-` and `_`, e.g. \"shift-up\")",
                    t.name
                ),
            ));
        }
        if let Some(j) = names.insert(t.name.as_str(), i) {
            return Err(problem(
                format!("{f}.name"),
                format!(
                    "`{}` is also the name of task {j} (expected distinct names)",
                    t.name
                ),
            ));
        }
        if t.goals.is_empty() {
            return Err(problem(
                format!("{f}.goals"),
                "is empty (expected at least one goal, e.g. Near(point: [0.04, 0.05, 0.0], radius_m: 0.01))",
            ));
        }
        for (k, g) in t.goals.iter().enumerate() {
            let gf = format!("{f}.goals[{k}]");
            if !matches!(g, ConditionDef::Near { .. }) {
                return Err(problem(
                    gf,
                    "a task goal must be Near(point, radius_m): the learner checks it on the pose of the node reached, which knows no joint values or hidden state",
                ));
            }
            condition(&gf, g, dims)?;
            reaches_free_region(&gf, g, dims)?;
        }
    }
    Ok(())
}

fn pose(field: &str, p: &PoseDef) -> Check {
    all_finite(
        &format!("{field}.position_m"),
        &p.position_m,
        "a position in m",
    )?;
    all_finite(&format!("{field}.rpy_rad"), &p.rpy_rad, "an angle in rad")
}

/// What conditions and blocks may refer to.
enum Dims<'a> {
    Slot(&'a SlotDef),
    Chain(usize),
}

const SLOT: &str = "mechanism.Slot";

fn validate_slot(slot: &SlotDef, start: &PoseDef) -> Check {
    let k = slot.coords.len();
    if !(1..=3).contains(&k) {
        return Err(problem(
            format!("{SLOT}.coords"),
            format!("has {k} coordinates (expected 1 to 3, e.g. [X, Y])"),
        ));
    }
    for (i, c) in slot.coords.iter().enumerate() {
        if let Some(j) = slot.coords[..i].iter().position(|d| d == c) {
            return Err(problem(
                format!("{SLOT}.coords[{i}]"),
                format!("{c:?} is also coordinate {j} (expected distinct coordinates)"),
            ));
        }
    }
    positive(&format!("{SLOT}.lever_m"), slot.lever_m, "a lever in m")?;
    if slot.lever_m > MAX_EXTENT_M {
        return Err(problem(
            format!("{SLOT}.lever_m"),
            format!("is {} m (expected at most {MAX_EXTENT_M} m)", slot.lever_m),
        ));
    }
    positive(
        &format!("{SLOT}.clearance_m"),
        slot.clearance_m,
        "a clearance in m",
    )?;

    for (i, p) in slot.points.iter().enumerate() {
        let f = format!("{SLOT}.points[{i}]");
        if p.len() != k {
            return Err(problem(
                f,
                format!(
                    "has {} values (expected one per slot coordinate: {k})",
                    p.len()
                ),
            ));
        }
        for (j, v) in p.iter().enumerate() {
            finite(&format!("{f}[{j}]"), *v, "a slot coordinate in m or rad")?;
        }
    }
    // Two points at the same place would look like a junction but not connect.
    let mut order: Vec<usize> = (0..slot.points.len()).collect();
    order.sort_by(|&a, &b| {
        slot.points[a]
            .partial_cmp(&slot.points[b])
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(a.cmp(&b))
    });
    for w in order.windows(2) {
        if slot.points[w[0]] == slot.points[w[1]] {
            let (a, b) = (w[0].min(w[1]), w[0].max(w[1]));
            return Err(problem(
                format!("{SLOT}.points[{b}]"),
                format!("is at the same place as point {a} (expected distinct points; let tubes share an index to meet)"),
            ));
        }
    }

    for (i, p) in slot.points.iter().enumerate() {
        for (j, v) in p.iter().enumerate() {
            if (v * slot.scale_m(j)).abs() > MAX_EXTENT_M {
                return Err(problem(
                    format!("{SLOT}.points[{i}][{j}]"),
                    format!(
                        "is {v}, {:.4e} m from the origin (expected within {MAX_EXTENT_M} m; rotations count as arc length on lever_m)",
                        (v * slot.scale_m(j)).abs()
                    ),
                ));
            }
        }
    }
    if slot.tubes.is_empty() {
        return Err(problem(
            format!("{SLOT}.tubes"),
            "is empty (expected at least one tube)",
        ));
    }
    let np = slot.points.len();
    let mut seen = std::collections::BTreeMap::new();
    for (t, &(a, b)) in slot.tubes.iter().enumerate() {
        for (end, idx) in [(0, a), (1, b)] {
            if idx >= np {
                return Err(problem(
                    format!("{SLOT}.tubes[{t}].{end}"),
                    format!("point index {idx} is out of range (expected 0 to {}, there are {np} points)", np.saturating_sub(1)),
                ));
            }
        }
        if a == b || slot.distance_m(&slot.points[a], &slot.points[b]) <= 0.0 {
            return Err(problem(
                format!("{SLOT}.tubes[{t}]"),
                format!("tube {t} from point {a} to point {b} has zero length (expected two distinct points)"),
            ));
        }
        if let Some(u) = seen.insert((a.min(b), a.max(b)), t) {
            return Err(problem(
                format!("{SLOT}.tubes[{t}]"),
                format!(
                    "tube {t} joins points {a} and {b}, as tube {u} does (expected each tube once)"
                ),
            ));
        }
    }
    let mut used = vec![false; np];
    for &(a, b) in &slot.tubes {
        used[a] = true;
        used[b] = true;
    }
    if let Some(i) = used.iter().position(|u| !u) {
        return Err(problem(
            format!("{SLOT}.points[{i}]"),
            format!("point {i} belongs to no tube (expected every point to be a tube end)"),
        ));
    }

    let s = slot.slot_of_pose(start);
    let Some(home) = (0..slot.tubes.len()).find(|&t| slot.tube_contains(t, &s)) else {
        let (t, d) = (0..slot.tubes.len())
            .filter_map(|t| slot.project_on_tube(t, &s).map(|(_, d)| (t, d)))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap_or((0, f64::INFINITY));
        let field = if slot.coords.iter().all(|c| !c.is_rotation()) {
            "start.position_m"
        } else {
            "start"
        };
        return Err(problem(
            field,
            format!(
                "the start's slot coordinates {s:?} lie {d:.4} m from tube {t}, outside the free region (expected within clearance_m = {} m of a tube)",
                slot.clearance_m
            ),
        ));
    };
    connected(slot, home)?;
    let span = slot_span_m(slot);
    at_most_world(
        &format!("{SLOT}.clearance_m"),
        slot.clearance_m,
        (span, "the span of the slot's tubes"),
    )?;
    tubes_apart(slot)?;

    let wall = &slot.wall;
    let wf = format!("{SLOT}.wall");
    positive(
        &format!("{wf}.stiffness_n_per_m"),
        wall.stiffness_n_per_m,
        "a stiffness in N/m",
    )?;
    non_negative(
        &format!("{wf}.damping_n_s_per_m"),
        wall.damping_n_s_per_m,
        "a damping in N s/m",
    )?;
    non_negative(
        &format!("{wf}.friction"),
        wall.friction,
        "a friction coefficient",
    )?;
    positive(
        &format!("{wf}.stick_speed_m_per_s"),
        wall.stick_speed_m_per_s,
        "a speed in m/s",
    )?;
    let hold = &slot.hold;
    let hf = format!("{SLOT}.hold");
    positive(
        &format!("{hf}.stiffness_n_per_m"),
        hold.stiffness_n_per_m,
        "a stiffness in N/m",
    )?;
    positive(
        &format!("{hf}.stiffness_nm_per_rad"),
        hold.stiffness_nm_per_rad,
        "a stiffness in Nm/rad",
    )?;
    non_negative(
        &format!("{hf}.damping_n_s_per_m"),
        hold.damping_n_s_per_m,
        "a damping in N s/m",
    )?;
    non_negative(
        &format!("{hf}.damping_nm_s_per_rad"),
        hold.damping_nm_s_per_rad,
        "a damping in N m s/rad",
    )?;

    for (i, sp) in slot.springs.iter().enumerate() {
        let f = format!("{SLOT}.springs[{i}]");
        slot_coord(&format!("{f}.coord"), sp.coord, k)?;
        finite(
            &format!("{f}.rest"),
            sp.rest,
            "a slot coordinate in m or rad",
        )?;
        positive(
            &format!("{f}.stiffness_n_per_m"),
            sp.stiffness_n_per_m,
            "a stiffness in N/m",
        )?;
        band(
            [&f, "band_coord", "band_centre", "band_half_width"],
            (sp.band_coord, sp.band_centre, sp.band_half_width),
            k,
        )?;
        for (j, b) in sp.also_within.iter().enumerate() {
            band(
                [
                    &format!("{f}.also_within[{j}]"),
                    "coord",
                    "centre",
                    "half_width",
                ],
                (b.coord, b.centre, b.half_width),
                k,
            )?;
        }
    }
    Ok(())
}

/// A slot coordinate index below the slot's `k` coordinates.
fn slot_coord(field: &str, c: usize, k: usize) -> Check {
    if c < k {
        return Ok(());
    }
    Err(problem(
        field,
        format!(
            "slot coordinate index {c} is out of range (expected 0 to {})",
            k - 1
        ),
    ))
}

/// A spring's band: `(coord, centre, half_width)` under `[prefix, and the three field names]`.
fn band(names: [&str; 4], (coord, centre, half_width): (usize, f64, f64), k: usize) -> Check {
    let [prefix, c, m, w] = names;
    slot_coord(&format!("{prefix}.{c}"), coord, k)?;
    finite(
        &format!("{prefix}.{m}"),
        centre,
        "a slot coordinate in m or rad",
    )?;
    positive(
        &format!("{prefix}.{w}"),
        half_width,
        "a half-width in m or rad",
    )
}

/// Distance from point `p` to the segment `a–b` of length > 0.
fn point_segment_distance(p: &[f64; 3], a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let r = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let f = ((r[0] * d[0] + r[1] * d[1] + r[2] * d[2]) / dd).clamp(0.0, 1.0);
    let e = [r[0] - f * d[0], r[1] - f * d[1], r[2] - f * d[2]];
    (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt()
}

/// Closest distance between segments `a0–a1` and `b0–b1`, both of length > 0 (Ericson, *Real-Time Collision
/// Detection*, 2005, § 5.1.9).
fn segment_distance(a0: &[f64; 3], a1: &[f64; 3], b0: &[f64; 3], b1: &[f64; 3]) -> f64 {
    let sub = |x: &[f64; 3], y: &[f64; 3]| [x[0] - y[0], x[1] - y[1], x[2] - y[2]];
    let dot = |x: &[f64; 3], y: &[f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let (d1, d2, r) = (sub(a1, a0), sub(b1, b0), sub(a0, b0));
    let (aa, ee, f) = (dot(&d1, &d1), dot(&d2, &d2), dot(&d2, &r));
    let (c, b) = (dot(&d1, &r), dot(&d1, &d2));
    // Both segments have length > 0 (checked before).
    let denom = aa * ee - b * b;
    let mut sa = if denom > 0.0 {
        ((b * f - c * ee) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut tb = (b * sa + f) / ee;
    if tb < 0.0 {
        tb = 0.0;
        sa = (-c / aa).clamp(0.0, 1.0);
    } else if tb > 1.0 {
        tb = 1.0;
        sa = ((b - c) / aa).clamp(0.0, 1.0);
    }
    let p = [a0[0] + d1[0] * sa, a0[1] + d1[1] * sa, a0[2] + d1[2] * sa];
    let q = [b0[0] + d2[0] * tb, b0[1] + d2[1] * tb, b0[2] + d2[2] * tb];
    let d = sub(&p, &q);
    dot(&d, &d).sqrt()
}

/// Tubes stay apart except at their shared points, so that the free region has the network's
/// topology (the ground truth and the robot's graph assume it): two tubes that share no point
/// keep their centre lines more than `2 · clearance_m` apart (else their free regions touch
/// and make a passage no tube lists), and two that share a point and meet at an acute angle
/// part before either ends (each one's far end more than `2 · clearance_m` from the other's
/// centre line; else one runs inside the other). Distances in slot space, rotations as arc
/// length on `lever_m`. The first offending pair found is reported (the same for the same
/// file).
///
/// Candidate pairs come from a uniform grid of cells at least twice that gap wide, each tube
/// entered at points along it no more than half a cell apart: two tubes closer than the gap
/// have such points less than a cell apart, so in the same or neighbouring cells.
fn tubes_apart(slot: &SlotDef) -> Check {
    let gap = 2.0 * slot.clearance_m;
    let at = |p: usize| -> [f64; 3] {
        let mut v = [0.0; 3];
        for (k, x) in slot.points[p].iter().take(3).enumerate() {
            v[k] = x * slot.scale_m(k);
        }
        v
    };
    let segs: Vec<([f64; 3], [f64; 3])> = slot.tubes.iter().map(|&(a, b)| (at(a), at(b))).collect();
    let len = |(a, b): &([f64; 3], [f64; 3])| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let shares = |t: usize, u: usize| {
        let ((a, b), (c, d)) = (slot.tubes[t], slot.tubes[u]);
        a == c || a == d || b == c || b == d
    };
    let report = |t: usize, u: usize, what: String| {
        let ((a, b), (c, d)) = (slot.tubes[t], slot.tubes[u]);
        problem(
            format!("{SLOT}.tubes[{u}]"),
            format!("tube {u} (points {c}–{d}) {what} tube {t} (points {a}–{b}) (expected tubes more than 2 × clearance_m = {gap} m apart except where they share a point; let tubes that meet share a point index)"),
        )
    };
    // Tubes that share a point: at an acute angle, each far end clear of the other tube.
    let mut at_point: Vec<Vec<usize>> = vec![Vec::new(); slot.points.len()];
    for (t, &(a, b)) in slot.tubes.iter().enumerate() {
        at_point[a].push(t);
        at_point[b].push(t);
    }
    let far = |t: usize, p: usize| {
        let (a, b) = slot.tubes[t];
        if a == p {
            b
        } else {
            a
        }
    };
    for (shared, tubes) in at_point.iter().enumerate() {
        for (i, &t) in tubes.iter().enumerate() {
            for &u in &tubes[i + 1..] {
                let (p, pt, pu) = (at(shared), at(far(t, shared)), at(far(u, shared)));
                let along: f64 = (0..3).map(|k| (pt[k] - p[k]) * (pu[k] - p[k])).sum();
                if along <= 0.0 {
                    continue; // at a right angle or wider they part at the shared point
                }
                let d =
                    point_segment_distance(&pu, &p, &pt).min(point_segment_distance(&pt, &p, &pu));
                if d <= gap {
                    let (t, u) = (t.min(u), t.max(u));
                    return Err(report(
                        t,
                        u,
                        format!(
                            "leaves point {shared} at an acute angle to, and within {d:.4} m of,"
                        ),
                    ));
                }
            }
        }
    }
    // Tubes that share no point: candidates from the grid.
    let total: f64 = segs.iter().map(len).sum();
    let cell = (2.0 * gap).max(total / segs.len() as f64);
    let key = |p: &[f64; 3]| -> [i64; 3] {
        let k = |x: f64| (x / cell).floor() as i64;
        [k(p[0]), k(p[1]), k(p[2])]
    };
    let mut entries: Vec<([i64; 3], usize)> = Vec::new();
    for (t, s) in segs.iter().enumerate() {
        let n = (len(s) / (0.5 * cell)).ceil().max(1.0) as usize;
        for i in 0..=n {
            let f = i as f64 / n as f64;
            let p = [
                s.0[0] + (s.1[0] - s.0[0]) * f,
                s.0[1] + (s.1[1] - s.0[1]) * f,
                s.0[2] + (s.1[2] - s.0[2]) * f,
            ];
            entries.push((key(&p), t));
        }
    }
    entries.sort_unstable();
    entries.dedup();
    for &(k, u) in &entries {
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let n = [k[0] + dx, k[1] + dy, k[2] + dz];
                    let from = entries.partition_point(|e| e.0 < n);
                    for &(k2, t) in &entries[from..] {
                        if k2 != n {
                            break;
                        }
                        if t >= u || shares(t, u) {
                            continue;
                        }
                        let (a, b) = &segs[t];
                        let (c, d) = &segs[u];
                        let dist = segment_distance(a, b, c, d);
                        if dist <= gap {
                            return Err(report(
                                t,
                                u,
                                format!("shares no point with, but comes within {dist:.4} m of,"),
                            ));
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

/// Every tube must be reachable from the start's tube through shared points.
fn connected(slot: &SlotDef, home: usize) -> Check {
    let np = slot.points.len();
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); np];
    for (t, &(a, b)) in slot.tubes.iter().enumerate() {
        adj[a].push(t);
        adj[b].push(t);
    }
    let mut reached = vec![false; np];
    let mut stack = vec![slot.tubes[home].0];
    reached[slot.tubes[home].0] = true;
    while let Some(p) = stack.pop() {
        for &t in &adj[p] {
            let (a, b) = slot.tubes[t];
            for q in [a, b] {
                if !reached[q] {
                    reached[q] = true;
                    stack.push(q);
                }
            }
        }
    }
    if let Some(t) = slot.tubes.iter().position(|&(a, _)| !reached[a]) {
        let (a, b) = slot.tubes[t];
        return Err(problem(
            format!("{SLOT}.tubes[{t}]"),
            format!(
                "tube {t} (points {a}–{b}) does not connect to the network around the start (tube {home}); expected a connected network, where tubes meet only at shared point indices"
            ),
        ));
    }
    Ok(())
}

const CHAIN: &str = "mechanism.Chain";

fn validate_chain(chain: &ChainDef, start: &PoseDef) -> Check {
    if chain.joints.is_empty() {
        return Err(problem(
            format!("{CHAIN}.joints"),
            "is empty (expected at least one joint)",
        ));
    }
    for (i, j) in chain.joints.iter().enumerate() {
        validate_joint(&format!("{CHAIN}.joints[{i}]"), j)?;
    }
    pose(&format!("{CHAIN}.grip_in_last"), &chain.grip_in_last)?;
    within_extent(
        &format!("{CHAIN}.grip_in_last.position_m"),
        &chain.grip_in_last.position_m,
    )?;
    // The TCP starts holding the grip; anything else would start with a huge grasp force.
    let initial: Vec<f64> = chain.joints.iter().map(|j| j.initial).collect();
    let grip = chain.grip_position_m(&initial);
    let d = ((grip[0] - start.position_m[0]).powi(2)
        + (grip[1] - start.position_m[1]).powi(2)
        + (grip[2] - start.position_m[2]).powi(2))
    .sqrt();
    const GRIP_TOLERANCE_M: f64 = 0.005;
    if d > GRIP_TOLERANCE_M {
        return Err(problem(
            "start.position_m",
            format!(
                "is {d:.4} m from the grip at the initial joint values (expected the grip position ({:.4}, {:.4}, {:.4}) within {GRIP_TOLERANCE_M} m)",
                grip[0], grip[1], grip[2]
            ),
        ));
    }
    Ok(())
}

fn validate_joint(f: &str, j: &JointDef) -> Check {
    pose(&format!("{f}.origin"), &j.origin)?;
    within_extent(&format!("{f}.origin.position_m"), &j.origin.position_m)?;
    all_finite(&format!("{f}.axis"), &j.axis, "an axis component")?;
    if j.axis.iter().all(|v| *v == 0.0) {
        return Err(problem(
            format!("{f}.axis"),
            "is zero (expected a non-zero axis; it is normalised on load)",
        ));
    }
    finite(&format!("{f}.min"), j.min, "a joint value")?;
    finite(&format!("{f}.max"), j.max, "a joint value")?;
    if j.min >= j.max {
        return Err(problem(
            format!("{f}.max"),
            format!(
                "the limits are not ordered: min = {}, max = {} (expected min < max)",
                j.min, j.max
            ),
        ));
    }
    if matches!(j.kind, JointKind::Prismatic) {
        for (name, v) in [("min", j.min), ("max", j.max)] {
            if v.abs() > MAX_EXTENT_M {
                return Err(problem(
                    format!("{f}.{name}"),
                    format!("is {v} m (expected a prismatic limit within {MAX_EXTENT_M} m)"),
                ));
            }
        }
    }
    finite(&format!("{f}.initial"), j.initial, "a joint value")?;
    if j.initial < j.min || j.initial > j.max {
        return Err(problem(
            format!("{f}.initial"),
            format!(
                "{} is outside the limits (expected {} <= initial <= {})",
                j.initial, j.min, j.max
            ),
        ));
    }
    positive(
        &format!("{f}.inertia"),
        j.inertia,
        "an inertia in kg m² (or a mass in kg)",
    )?;
    non_negative(
        &format!("{f}.spring_stiffness"),
        j.spring_stiffness,
        "a stiffness in Nm/rad (or N/m)",
    )?;
    finite(&format!("{f}.spring_rest"), j.spring_rest, "a joint value")?;
    non_negative(
        &format!("{f}.damping"),
        j.damping,
        "a damping in N m s/rad (or N s/m)",
    )?;
    non_negative(
        &format!("{f}.friction"),
        j.friction,
        "a friction torque in Nm (or force in N)",
    )?;
    positive(
        &format!("{f}.limit_stiffness"),
        j.limit_stiffness,
        "a stiffness in Nm/rad (or N/m)",
    )?;
    for (i, d) in j.detents.iter().enumerate() {
        detent(&format!("{f}.detents[{i}]"), d)?;
    }
    Ok(())
}

fn detent(f: &str, d: &DetentDef) -> Check {
    finite(&format!("{f}.position"), d.position, "a joint value")?;
    non_negative(
        &format!("{f}.peak"),
        d.peak,
        "a torque in Nm (or force in N)",
    )?;
    positive(&format!("{f}.width"), d.width, "a width in rad (or m)")
}

fn validate_gate(f: &str, g: &GateDef, dims: &Dims) -> Check {
    let bf = format!("{f}.block");
    match (&g.block, dims) {
        (BlockDef::JointMax { joint, value }, Dims::Chain(n))
        | (BlockDef::JointMin { joint, value }, Dims::Chain(n)) => {
            let v = if matches!(g.block, BlockDef::JointMax { .. }) {
                "JointMax"
            } else {
                "JointMin"
            };
            joint_index(&format!("{bf}.{v}.joint"), *joint, *n)?;
            finite(&format!("{bf}.{v}.value"), *value, "a joint value")?;
        }
        (
            BlockDef::Barrier {
                at,
                normal,
                radius_m,
            },
            Dims::Slot(slot),
        ) => {
            let k = slot.coords.len();
            slot_point(&format!("{bf}.Barrier.at"), at, k)?;
            in_world(&format!("{bf}.Barrier.at"), at, dims)?;
            slot_point(&format!("{bf}.Barrier.normal"), normal, k)?;
            if normal.iter().all(|v| *v == 0.0) {
                return Err(problem(
                    format!("{bf}.Barrier.normal"),
                    "is zero (expected a non-zero normal)",
                ));
            }
            positive(
                &format!("{bf}.Barrier.radius_m"),
                *radius_m,
                "a radius in m",
            )?;
        }
        (BlockDef::Barrier { .. }, Dims::Chain(_)) => {
            return Err(problem(
                format!("{bf}.Barrier"),
                "a Barrier needs a Slot mechanism (expected JointMax or JointMin for a Chain)",
            ));
        }
        (_, Dims::Slot(_)) => {
            return Err(problem(
                bf,
                "a joint block needs a Chain mechanism (expected Barrier for a Slot)",
            ));
        }
    }
    condition(&format!("{f}.open_when"), &g.open_when, dims)
}

fn joint_index(f: &str, joint: usize, n: usize) -> Check {
    if joint >= n {
        return Err(problem(
            f,
            format!(
                "joint index {joint} is out of range (expected 0 to {}, the chain has {n} joints)",
                n.saturating_sub(1)
            ),
        ));
    }
    Ok(())
}

fn slot_point(f: &str, p: &[f64], k: usize) -> Check {
    if p.len() != k {
        return Err(problem(
            f,
            format!(
                "has {} values (expected one per slot coordinate: {k})",
                p.len()
            ),
        ));
    }
    for (j, v) in p.iter().enumerate() {
        finite(&format!("{f}[{j}]"), *v, "a slot coordinate in m or rad")?;
    }
    Ok(())
}

/// A place (slot coordinates, or a world position in a chain world) within
/// [`MAX_EXTENT_M`] of the origin.
fn in_world(f: &str, p: &[f64], dims: &Dims) -> Check {
    for (j, v) in p.iter().enumerate() {
        let scale = match dims {
            Dims::Slot(slot) => slot.scale_m(j),
            Dims::Chain(_) => 1.0,
        };
        if (v * scale).abs() > MAX_EXTENT_M {
            return Err(problem(
                format!("{f}[{j}]"),
                format!("is {v} (expected within {MAX_EXTENT_M} m of the origin)"),
            ));
        }
    }
    Ok(())
}

fn condition(f: &str, c: &ConditionDef, dims: &Dims) -> Check {
    match c {
        ConditionDef::JointAbove { joint, value } | ConditionDef::JointBelow { joint, value } => {
            let v = if matches!(c, ConditionDef::JointAbove { .. }) {
                "JointAbove"
            } else {
                "JointBelow"
            };
            let Dims::Chain(n) = dims else {
                return Err(problem(
                    format!("{f}.{v}"),
                    "a joint condition needs a Chain mechanism (expected Near for a Slot)",
                ));
            };
            joint_index(&format!("{f}.{v}.joint"), *joint, *n)?;
            finite(&format!("{f}.{v}.value"), *value, "a joint value")
        }
        ConditionDef::Near { point, radius_m } => {
            // In a chain world `Near` is about the grip's world position.
            let k = match dims {
                Dims::Slot(s) => s.coords.len(),
                Dims::Chain(_) => 3,
            };
            slot_point(&format!("{f}.Near.point"), point, k)?;
            in_world(&format!("{f}.Near.point"), point, dims)?;
            positive(&format!("{f}.Near.radius_m"), *radius_m, "a radius in m")
        }
        ConditionDef::Ever(inner) => condition(&format!("{f}.Ever"), inner, dims),
        ConditionDef::Not(inner) => condition(&format!("{f}.Not"), inner, dims),
        ConditionDef::Chance(p) => {
            let pf = format!("{f}.Chance");
            finite(&pf, *p, "a probability in [0, 1]")?;
            if !(0.0..=1.0).contains(p) {
                return Err(problem(
                    pf,
                    format!("must be a probability, got {p} (expected 0 <= p <= 1)"),
                ));
            }
            Ok(())
        }
        ConditionDef::Any(cs) | ConditionDef::All(cs) => {
            let v = if matches!(c, ConditionDef::Any(_)) {
                "Any"
            } else {
                "All"
            };
            if cs.is_empty() {
                return Err(problem(
                    format!("{f}.{v}"),
                    "is empty (expected at least one condition)",
                ));
            }
            for (i, c) in cs.iter().enumerate() {
                condition(&format!("{f}.{v}[{i}]"), c, dims)?;
            }
            Ok(())
        }
    }
}

fn validate_truth(
    t: &TruthDef,
    w: &WorldDef,
    gates: &std::collections::BTreeMap<&str, usize>,
) -> Check {
    let k = match &w.mechanism {
        MechanismDef::Slot(s) => s.coords.len(),
        MechanismDef::Chain(c) => c.joints.len(),
    };
    if t.nodes.is_empty() {
        return Err(problem(
            "truth.nodes",
            "is empty (expected at least the start node)",
        ));
    }
    for (i, n) in t.nodes.iter().enumerate() {
        let f = format!("truth.nodes[{i}].values");
        if n.values.len() != k {
            return Err(problem(
                f,
                format!(
                    "has {} values (expected one per {}: {k})",
                    n.values.len(),
                    if matches!(w.mechanism, MechanismDef::Chain(_)) {
                        "joint"
                    } else {
                        "slot coordinate"
                    }
                ),
            ));
        }
        for (j, v) in n.values.iter().enumerate() {
            finite(&format!("{f}[{j}]"), *v, "a joint value or slot coordinate")?;
        }
        if let Some(j) = t.nodes[..i].iter().position(|m| m.name == n.name) {
            return Err(problem(
                format!("truth.nodes[{i}].name"),
                format!(
                    "`{}` is also the name of node {j} (expected distinct names)",
                    n.name
                ),
            ));
        }
    }
    let nn = t.nodes.len();
    for (i, e) in t.edges.iter().enumerate() {
        for (name, idx) in [("from", e.from), ("to", e.to)] {
            if idx >= nn {
                return Err(problem(
                    format!("truth.edges[{i}].{name}"),
                    format!(
                        "node index {idx} is out of range (expected 0 to {})",
                        nn - 1
                    ),
                ));
            }
        }
        if e.from == e.to {
            return Err(problem(
                format!("truth.edges[{i}].to"),
                format!(
                    "edge {i} leads from node {} to itself (expected two nodes)",
                    e.from
                ),
            ));
        }
        if let Some(g) = &e.gate {
            if !gates.contains_key(g.as_str()) {
                let known: Vec<&str> = gates.keys().copied().collect();
                return Err(problem(
                    format!("truth.edges[{i}].gate"),
                    format!(
                        "no gate is named `{g}` (expected one of: {})",
                        known.join(", ")
                    ),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"// a comment (with a paren
#![enable(implicit_some)]
(
    name: "t", /* block /* nested */ ) */
    mechanism: Slot((
        coords: [X, Y],
        points: [[0.0, 0.0], [0.1, 0.0],
            [0.1, 0.1]],
        tubes: [(0, 1), (1, 2)],
        wall: WallDef(stiffness_n_per_m: -5.0),
    )),
    goal: Ever(Near(point: [0.1, "s)"], radius_m: 0.01)),
    gates: [(name: "g", block: Barrier(at: [0.0, 0.0], normal: [1.0, 0.0], radius_m: 1.0), open_when: Any([Chance(0.5), Ever(JointAbove(joint: 1, value: 0.4))]))],
)"#;

    fn at(path: &str) -> (usize, usize) {
        locate_field(TEXT, path).unwrap()
    }

    #[test]
    fn scanner_finds_nested_fields_list_items_and_tuple_members() {
        assert_eq!(at("name"), (4, 11));
        assert_eq!(at("mechanism"), (5, 16));
        assert_eq!(at("mechanism.Slot.coords[1]"), (6, 21));
        assert_eq!(at("mechanism.Slot.points[2]"), (8, 13));
        assert_eq!(at("mechanism.Slot.points[1][0]"), (7, 31));
        assert_eq!(at("mechanism.Slot.tubes[1].1"), (9, 29));
        // A struct name before the parenthesis is transparent, like in serde.
        assert_eq!(at("mechanism.Slot.wall.stiffness_n_per_m"), (10, 42));
        assert_eq!(at("goal.Ever.Near.radius_m"), (12, 51));
        assert_eq!(
            at("gates[0].open_when.Any[1].Ever.JointAbove.joint"),
            (13, 144)
        );
        assert_eq!(at("gates[0].block.Barrier.radius_m"), (13, 86));
    }

    #[test]
    fn scanner_falls_back_to_the_closest_present_ancestor() {
        // The newtype's inner struct starts at its own parenthesis.
        assert_eq!(at("mechanism.Slot.clearance_m"), (5, 21));
        assert_eq!(
            at("mechanism.Slot.wall.friction"),
            at("mechanism.Slot.wall")
        );
        assert_eq!(at("sim.control_period_s"), (3, 1));
    }

    #[test]
    fn path_at_names_the_field_being_read() {
        assert_eq!(path_at(TEXT, 7, 29), "mechanism.Slot.points");
        assert_eq!(path_at(TEXT, 7, 32), "mechanism.Slot.points[1][0]");
        assert_eq!(path_at(TEXT, 10, 15), "mechanism.Slot.wall");
        assert_eq!(path_at(TEXT, 12, 45), "goal.Ever.Near.radius_m");
    }

    #[test]
    fn column_counts_bytes_like_ron() {
        let t = "(name: \"é\", x: 1)";
        assert_eq!(locate_field(t, "x"), Some((1, 17)));
    }
}
