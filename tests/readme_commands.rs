//! The README's command reference, run as a user would: line by line, top to bottom, in an
//! empty directory, with the built `contex` first on the PATH. Every command must succeed
//! and must leave every file an earlier command wrote as it was, so that the reference never
//! silently overwrites a result it told the reader to look at.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

const README: &str = include_str!("../README.md");

/// The shell lines between the README's `<!-- commands -->` markers, without comments and
/// blank lines.
fn reference_commands() -> Vec<&'static str> {
    let start = README
        .find("<!-- commands -->")
        .expect("README.md marks its command reference with <!-- commands -->");
    let end = README[start..]
        .find("<!-- /commands -->")
        .expect("README.md ends its command reference with <!-- /commands -->");
    README[start..start + end]
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#') && !l.starts_with("```"))
        .filter(|l| !l.starts_with("<!--"))
        .collect()
}

/// Every file under `dir` with its length and modification time.
fn files_under(dir: &Path) -> BTreeMap<PathBuf, (u64, SystemTime)> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let entry = entry.unwrap();
            let meta = entry.metadata().unwrap();
            if meta.is_dir() {
                stack.push(entry.path());
            } else {
                out.insert(
                    entry.path().strip_prefix(dir).unwrap().to_path_buf(),
                    (meta.len(), meta.modified().unwrap()),
                );
            }
        }
    }
    out
}

#[test]
fn the_readme_command_reference_runs_top_to_bottom_in_an_empty_directory() {
    let commands = reference_commands();
    assert!(commands.len() > 20, "{commands:?}");
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("readme_commands");
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    std::fs::create_dir_all(&dir).unwrap();
    let bin = Path::new(env!("CARGO_BIN_EXE_contex")).parent().unwrap();
    let path = std::env::join_paths(std::iter::once(bin.to_path_buf()).chain(
        std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()),
    ))
    .unwrap();
    for line in commands {
        let before = files_under(&dir);
        let out = Command::new("sh")
            .arg("-c")
            .arg(line)
            .current_dir(&dir)
            .env("PATH", &path)
            .output()
            .expect("sh runs");
        assert!(
            out.status.success(),
            "`{line}` failed ({}):\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        let after = files_under(&dir);
        for (file, stamp) in &before {
            assert_eq!(
                after.get(file),
                Some(stamp),
                "`{line}` overwrote or removed {}, which an earlier command wrote",
                file.display()
            );
        }
    }
}

/// The Rerun viewer version the README tells users to install, and the one the CLI prints
/// after writing a `.rrd`, is the version of the `rerun` crate contex is built with: a
/// viewer of another version may refuse the file.
#[test]
fn the_rerun_viewer_version_named_is_the_crates() {
    let manifest = include_str!("../Cargo.toml");
    let version = manifest
        .lines()
        .filter(|l| l.starts_with("rerun = "))
        .find_map(|l| l.split("version = \"=").nth(1))
        .and_then(|v| v.split('"').next())
        .expect("Cargo.toml pins the rerun crate as `version = \"=X.Y.Z\"`");
    let wanted = format!("rerun-sdk=={version}");
    assert!(README.contains(&wanted), "README.md should name {wanted}");
    let recording = include_str!("../docs/recording.md");
    assert!(
        recording.contains(&wanted),
        "docs/recording.md should name {wanted}"
    );
    let cli = include_str!("../src/cli/output.rs");
    assert!(
        cli.contains(&format!("RERUN_SDK_VERSION: &str = \"{version}\"")),
        "src/cli/output.rs should set RERUN_SDK_VERSION to {version}"
    );
}
