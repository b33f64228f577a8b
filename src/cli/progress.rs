//! Progress bars on stderr for long work (explore passes, learning runs, skill episodes).
//!
//! Bars are drawn only when stderr is a terminal and `--quiet` was not given; otherwise they
//! are hidden and cost next to nothing, so callers create them unconditionally. Summaries go
//! to stdout, so `contex … --json | jq` never sees a bar.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use contex::record::{Event, Recorder, Stamp};

/// Set once from the global `--quiet` flag before a command runs.
static QUIET: AtomicBool = AtomicBool::new(false);

/// Hide every bar from now on (the global `--quiet` flag).
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

/// Whether bars are drawn: stderr is a terminal and `--quiet` is off.
pub fn visible() -> bool {
    !QUIET.load(Ordering::Relaxed) && std::io::stderr().is_terminal()
}

fn target() -> ProgressDrawTarget {
    if visible() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    }
}

/// A bar of `len` steps: `label [####----] 3/10 message (elapsed)`. For learning runs and
/// skill episodes, where the count is known up front.
#[allow(dead_code)] // for the learning and skill commands
pub fn bar(len: u64, label: &str) -> ProgressBar {
    let b = ProgressBar::with_draw_target(Some(len), target());
    if let Ok(style) =
        ProgressStyle::with_template("{prefix:>8} [{bar:30}] {pos}/{len} {msg} ({elapsed})")
    {
        b.set_style(style.progress_chars("#>-"));
    }
    b.set_prefix(label.to_string());
    b
}

/// A spinner for work whose length is not known up front: `label ⠋ 12 message (elapsed)`.
pub fn spinner(label: &str) -> ProgressBar {
    let b = ProgressBar::with_draw_target(None, target());
    if let Ok(style) = ProgressStyle::with_template("{prefix:>8} {spinner} {pos} {msg} ({elapsed})")
    {
        b.set_style(style);
    }
    b.set_prefix(label.to_string());
    b.enable_steady_tick(Duration::from_millis(120));
    b
}

/// Discovery progress as a [`Recorder`]: one tick per pass, with the nodes found and the
/// robot time so far. It takes no samples.
pub struct PassProgress {
    bar: ProgressBar,
    nodes: usize,
}

impl PassProgress {
    /// A spinner labelled `label` (e.g. `explore`).
    pub fn new(label: &str) -> PassProgress {
        let bar = spinner(label);
        bar.set_message("passes");
        PassProgress { bar, nodes: 0 }
    }
}

impl Recorder for PassProgress {
    fn event(&mut self, stamp: Stamp, event: &Event<'_>) {
        match event {
            Event::PassEnded { .. } => {
                self.bar.inc(1);
                self.bar.set_message(format!(
                    "passes, {} nodes, {:.1} s of robot time",
                    self.nodes, stamp.time_s
                ));
            }
            Event::NodeCreated { .. } => self.nodes += 1,
            _ => {}
        }
    }

    fn finish(&mut self) -> Result<(), contex::record::RecordError> {
        self.bar.finish_and_clear();
        Ok(())
    }
}

impl Drop for PassProgress {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
