//! A clone stands alone: nothing in the repository reads files from outside it (the real
//! drawings are vendored in `data/mlstructfp`).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use std::path::{Path, PathBuf};

/// Text files under `dir`, skipping build outputs and virtual environments.
fn text_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if path.is_dir() {
            if !matches!(name, "target" | ".git" | ".venv" | ".venv-ros" | "demo_out") {
                text_files(&path, out);
            }
        } else if matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("rs" | "py" | "sh" | "toml" | "yaml" | "yml" | "xml" | "md" | "txt" | "json")
        ) || name == "run"
        {
            out.push(path);
        }
    }
}

#[test]
fn nothing_reads_outside_the_repository() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    text_files(root, &mut files);
    assert!(files.len() > 100, "{} files", files.len());
    let needle = ["..", "shared"].join("/");
    let offenders: Vec<_> = files
        .iter()
        .filter(|f| std::fs::read_to_string(f).is_ok_and(|t| t.contains(&needle)))
        .collect();
    assert!(
        offenders.is_empty(),
        "files pointing outside the repository: {offenders:?}"
    );
    assert!(root.join("data/mlstructfp/fp.json").is_file());
    assert!(root.join("data/mlstructfp/LICENSE").is_file());
}
