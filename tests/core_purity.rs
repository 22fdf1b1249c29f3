//! The layers of the workspace (STYLE.md: "the algorithm is a pure library; ROS is a thin
//! adapter"). Each crate compiles against only the crates its Cargo.toml lists, so the
//! compiler refuses an import against the layering; this test checks the lists themselves
//! (a crate names only lower layers, and the pure crates no adapter dependency), and what the
//! compiler cannot see: the use of the standard library's files, network and clock, by reading
//! every source file of the pure crates (the method, the stages, tracking) and of the engine
//! (shared by the live node and bag replay: no files, DDS, async runtime or wall clock).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use std::fs;
use std::path::{Path, PathBuf};

/// Paths and keywords that must not appear in the code (comments excluded) of `crates/core/src`.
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
    ("std::fs", "file I/O"),
    ("std::net", "network I/O"),
    ("std::time::SystemTime", "wall-clock time"),
    ("Instant::now", "wall-clock time"),
];

/// The workspace's crates, lowest layer first: a crate may depend on crates before it only.
const LAYERS: &[&str] = &[
    "core",
    "msgs",
    "reconstruction",
    "matcher",
    "tracking",
    "engine",
    "io",
    "onnx",
    "report",
    "app",
    "sim",
    "suite",
    "node",
];

/// Crates that hold the method and its stages: no adapter dependency at all.
const PURE: &[&str] = &[
    "core",
    "msgs",
    "reconstruction",
    "matcher",
    "tracking",
    "engine",
];

/// Dependencies of the adapters, which the pure crates must not list.
const ADAPTER_DEPENDENCIES: &[&str] = &[
    "ros2-client",
    "rustdds",
    "tokio",
    "ort",
    "mcap",
    "rusqlite",
    "clap",
    "anyhow",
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
    check_folder("crates/core/src", 20, FORBIDDEN);
}

#[test]
fn engine_has_no_files_dds_async_or_wall_clock() {
    check_folder("crates/engine/src", 20, FORBIDDEN_IN_ENGINE);
}

#[test]
fn stages_messages_and_tracking_are_pure_too() {
    // The depth reconstruction, the weight-free matchers and the tracker take typed inputs,
    // like the core; the messages are plain data and one codec.
    check_folder("crates/msgs/src", 5, FORBIDDEN);
    check_folder("crates/reconstruction/src", 3, FORBIDDEN);
    check_folder("crates/matcher/src", 3, FORBIDDEN);
    check_folder("crates/tracking/src", 3, FORBIDDEN);
}

/// The `[dependencies]` names of `crates/<name>/Cargo.toml` (dev-dependencies excluded).
fn dependencies_of(name: &str) -> Vec<String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("crates")
        .join(name)
        .join("Cargo.toml");
    let text = fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let mut in_deps = false;
    let mut deps = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            in_deps = line == "[dependencies]";
            continue;
        }
        if in_deps && !line.is_empty() && !line.starts_with('#') {
            let name = line.split(['.', '=', ' ']).next().unwrap_or("");
            deps.push(name.to_string());
        }
    }
    deps
}

#[test]
fn every_crate_depends_on_lower_layers_only() {
    let crates_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates");
    let mut on_disk: Vec<String> = fs::read_dir(&crates_dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join("Cargo.toml").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = LAYERS.iter().map(|s| s.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed, "every crate has a place in LAYERS");
    for (level, name) in LAYERS.iter().enumerate() {
        for dep in dependencies_of(name) {
            if let Some(inner) = dep.strip_prefix("fpl_") {
                let dep_level = LAYERS.iter().position(|l| *l == inner);
                assert!(
                    dep_level.is_some_and(|d| d < level),
                    "fpl_{name} depends on {dep}, which is not a lower layer"
                );
            } else if PURE.contains(name) {
                assert!(
                    !ADAPTER_DEPENDENCIES.contains(&dep.as_str()),
                    "the pure crate fpl_{name} lists the adapter dependency {dep}"
                );
            }
        }
    }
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
