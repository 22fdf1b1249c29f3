//! The pure method in `src/core` must not depend on ROS, DDS, async runtimes, ONNX or file and
//! network I/O (STYLE.md: "the algorithm is a pure library; ROS is a thin adapter"), and the
//! message-driven engine in `src/engine` (shared by the live node and bag replay) must not
//! depend on DDS, async runtimes or the wall clock. The crate dependencies are enforced by
//! the compiler (`layering/` builds those layers without the adapter crates); this test adds
//! what the compiler cannot see, the use of the standard library's files, network and clock,
//! by reading every source file under those folders.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use std::fs;
use std::path::{Path, PathBuf};

/// Paths and keywords that must not appear in the code (comments excluded) of `src/core`.
const FORBIDDEN: &[(&str, &str)] = &[
    ("ros2_client", "ROS 2 client library"),
    ("rustdds", "DDS implementation"),
    ("tokio", "async runtime"),
    ("futures", "async runtime"),
    ("async_std", "async runtime"),
    ("ort::", "ONNX Runtime"),
    ("use ort", "ONNX Runtime"),
    ("ndarray", "ONNX tensor type"),
    ("async ", "async code"),
    (".await", "async code"),
    ("std::fs", "file I/O"),
    ("std::net", "network I/O"),
    ("fpl_io", "an adapter module"),
    ("crate::cli", "an adapter module"),
    ("std::time::SystemTime", "wall-clock time"),
    ("Instant::now", "wall-clock time"),
];

/// What the engine must not use: it is fed messages with their stamps and returns outputs.
const FORBIDDEN_IN_ENGINE: &[(&str, &str)] = &[
    ("ros2_client", "ROS 2 client library"),
    ("rustdds", "DDS implementation"),
    ("tokio", "async runtime"),
    ("futures", "async runtime"),
    ("async ", "async code"),
    (".await", "async code"),
    ("std::net", "network I/O"),
    ("std::time::SystemTime", "wall-clock time"),
    ("Instant::now", "wall-clock time"),
    ("crate::cli", "an adapter module"),
];

/// Strips `//` comments (doc comments included) and string literals' contents are kept: a
/// forbidden name inside a string is still suspicious in core code.
fn code_of(line: &str) -> &str {
    match line.find("//") {
        Some(pos) => &line[..pos],
        None => line,
    }
}

/// Returns `file:line: reason (text)` for every forbidden use in `source`.
fn violations(file: &str, source: &str, forbidden: &[(&str, &str)]) -> Vec<String> {
    let mut found = Vec::new();
    for (number, line) in source.lines().enumerate() {
        let code = code_of(line);
        for (needle, reason) in forbidden {
            if code.contains(needle) {
                found.push(format!(
                    "{file}:{}: {reason} (`{needle}`): {}",
                    number + 1,
                    line.trim()
                ));
            }
        }
    }
    found
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = fs::read_dir(dir).unwrap_or_else(|e| panic!("cannot read {dir:?}: {e}"));
    for entry in entries {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn check_folder(folder: &str, min_files: usize, forbidden: &[(&str, &str)]) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(folder);
    let mut files = Vec::new();
    rust_files(&dir, &mut files);
    assert!(
        files.len() >= min_files,
        "expected the modules under {dir:?}, found {files:?}"
    );
    let mut all = Vec::new();
    for file in &files {
        let source = fs::read_to_string(file).expect("readable source");
        all.extend(violations(&file.display().to_string(), &source, forbidden));
    }
    assert!(
        all.is_empty(),
        "{folder} must stay pure:\n{}",
        all.join("\n")
    );
}

#[test]
fn core_has_no_ros_dds_async_onnx_or_io() {
    check_folder("src/core", 20, FORBIDDEN);
}

#[test]
fn engine_has_no_dds_async_or_wall_clock() {
    check_folder("src/engine", 3, FORBIDDEN_IN_ENGINE);
}

#[test]
fn backends_without_models_are_pure_too() {
    // The depth reconstruction and the weight-free matchers take typed inputs, like the core.
    check_folder("src/reconstruction", 3, FORBIDDEN);
    check_folder("src/matcher", 3, FORBIDDEN);
}

#[test]
fn the_checker_catches_forbidden_uses_and_ignores_comments() {
    let bad =
        "use rustdds::DomainParticipant;\nasync fn f() { g().await }\nlet x = std::fs::read(p);";
    let found = violations("bad.rs", bad, FORBIDDEN);
    assert!(found.iter().any(|v| v.contains("DDS")), "{found:?}");
    assert!(found.iter().any(|v| v.contains("async code")), "{found:?}");
    assert!(found.iter().any(|v| v.contains("file I/O")), "{found:?}");
    let fine = "//! Unlike tokio, this is pure.\nlet sorted = values; // no ort:: here";
    assert!(violations("fine.rs", fine, FORBIDDEN).is_empty());
}
