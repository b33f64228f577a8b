//! Writing results: atomically (temp file + rename, so nothing is ever half-written),
//! quietly when stdout is closed early (`contex … | head` is not an error), and followed by
//! what was written and how to look at it.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// Write `bytes` to `path` through a temporary file in the same directory and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .with_context(|| format!("{} is not a file path", path.display()))?;
    let tmp = dir.join(format!(
        ".{}.tmp{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> Result<()> {
        let mut f = std::fs::File::create(&tmp)
            .with_context(|| format!("cannot create {}", tmp.display()))?;
        f.write_all(bytes)
            .with_context(|| format!("cannot write {}", tmp.display()))?;
        f.sync_all().ok();
        std::fs::rename(&tmp, path)
            .with_context(|| format!("cannot move the result into {}", path.display()))?;
        Ok(())
    })();
    if result.is_err() {
        std::fs::remove_file(&tmp).ok();
    }
    result
}

/// [`write_atomic`] for a file that keeps a cut run's results: its directory is made first
/// (a command makes its output directory only once it writes into it).
pub fn write_kept(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the directory {}", dir.display()))?;
    }
    write_atomic(path, bytes)
}

/// Print to stdout; a closed pipe ends the program quietly with success.
pub fn print(text: &str) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("contex: cannot write to stdout: {e}");
        std::process::exit(1);
    }
}

/// Serialise `value` as pretty JSON followed by a newline.
pub fn json<T: serde::Serialize>(value: &T) -> Result<String> {
    let mut s =
        serde_json::to_string_pretty(value).context("cannot serialise the result as JSON")?;
    s.push('\n');
    Ok(s)
}

/// The version of the Rerun viewer that reads contex's `.rrd` files: the `rerun` crate's,
/// pinned in Cargo.toml (`tests/readme_commands.rs` checks that the two agree).
pub const RERUN_SDK_VERSION: &str = "0.36.3";

/// A suggestion printed after a command: what to run, and why.
pub struct Next {
    command: String,
    why: String,
}

impl Next {
    /// Run `command` to get `why`.
    pub fn new(command: impl Into<String>, why: impl Into<String>) -> Next {
        Next {
            command: command.into(),
            why: why.into(),
        }
    }
}

/// How to look at `path`, by its kind; `None` for data files (CSV, RON, JSON).
fn look_at(path: &Path) -> Option<Next> {
    let p = path.display();
    match path.extension().and_then(|e| e.to_str()) {
        Some("svg") => Some(Next::new(format!("open {p}"), "in a web browser")),
        Some("dot") => Some(Next::new(
            format!("dot -Tsvg {p} -o {}", path.with_extension("svg").display()),
            "the graph as a picture (Graphviz)",
        )),
        Some("rrd") => Some(Next::new(
            format!("rerun {p}"),
            format!("the recording (viewer: pip install rerun-sdk=={RERUN_SDK_VERSION})"),
        )),
        Some("mcap") => Some(Next::new(
            format!("open {p}"),
            "in Foxglove (Open local file); its topics are listed in docs/mcap.md",
        )),
        _ => None,
    }
}

/// The lines that end a command which wrote `files`: `wrote FILE` for each, then under
/// `next:` how to look at each picture or recording, then the command's own suggestions.
pub fn written_and_next<'a>(
    files: impl IntoIterator<Item = &'a PathBuf>,
    then: Vec<Next>,
) -> String {
    let files: Vec<&PathBuf> = files.into_iter().collect();
    let mut s = String::new();
    for f in &files {
        s.push_str(&format!("wrote {}\n", f.display()));
    }
    let next: Vec<Next> = files
        .iter()
        .filter_map(|f| look_at(f))
        .chain(then)
        .collect();
    if !next.is_empty() {
        let width = next
            .iter()
            .map(|n| n.command.chars().count())
            .max()
            .unwrap_or(0);
        s.push_str("next:\n");
        for n in next {
            let pad = width - n.command.chars().count();
            s.push_str(&format!(
                "  {}{}   # {}\n",
                n.command,
                " ".repeat(pad),
                n.why
            ));
        }
    }
    s
}
