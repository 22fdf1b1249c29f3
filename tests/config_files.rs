//! Every params file in `config/` loads and validates (STYLE: "A test loads every file in
//! `config/`"); the directory is iterated, so a new file is covered automatically. The
//! defaults file must equal `Params::default()` and list every parameter.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_engine::params::file::ParamsFile;
use fpl_engine::params::{DEFAULT_NODE_NAME, Params};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn config_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("config")
}

fn config_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(config_dir())
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("yaml" | "yml")))
        .collect();
    files.sort();
    files
}

#[test]
fn every_config_file_loads_and_validates() {
    let files = config_files();
    assert!(
        files.len() >= 2,
        "expected the default and example files, got {files:?}"
    );
    for path in files {
        let params = fpl_app::setup::load_params_file(&path, &[])
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        params
            .validate()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // Namespaced robots load the same file through the wildcard or their own section.
        let text = std::fs::read_to_string(&path).unwrap();
        let file = ParamsFile::parse(&text, &path.display().to_string()).unwrap();
        assert!(!file.sections.is_empty(), "{}", path.display());
    }
}

#[test]
fn defaults_file_equals_the_built_in_defaults() {
    let path = config_dir().join("floorplan_localizer.yaml");
    let loaded = fpl_app::setup::load_params_file(&path, &[]).unwrap();
    assert_eq!(loaded, Params::default());
}

#[test]
fn defaults_file_lists_every_parameter() {
    let path = config_dir().join("floorplan_localizer.yaml");
    let text = std::fs::read_to_string(&path).unwrap();
    let file = ParamsFile::parse(&text, "defaults").unwrap();
    let listed: BTreeSet<String> = file
        .values_for(DEFAULT_NODE_NAME)
        .unwrap()
        .into_iter()
        .map(|(name, _)| name)
        .collect();
    let known: BTreeSet<String> = Params::names().into_iter().collect();
    assert_eq!(listed, known);
}

#[test]
fn examples_differ_from_the_defaults_where_they_say_so() {
    let photos =
        fpl_app::setup::load_params_file(&config_dir().join("photos_pi3.yaml"), &[]).unwrap();
    assert_eq!(photos.reconstruction.backend.as_str(), "pi3");
    assert_eq!(photos.chunk.max_time_span_s, 0.0);
}

/// The README's block between `<!-- NAME:begin -->` and `<!-- NAME:end -->`.
fn readme_block(name: &str) -> String {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let begin = format!("<!-- {name}:begin -->\n");
    let start = readme
        .find(&begin)
        .unwrap_or_else(|| panic!("no {begin} in README.md"))
        + begin.len();
    let end = readme[start..]
        .find(&format!("<!-- {name}:end -->"))
        .unwrap()
        + start;
    readme[start..end].to_string()
}

#[test]
fn the_readme_parameter_table_is_what_the_binary_lists() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_floorplan_localizer"))
        .args(["params", "--format", "markdown"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let listed = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        readme_block("params"),
        listed,
        "README.md's parameter table is stale: regenerate it with `floorplan_localizer params --format markdown`"
    );
    // The table lists every parameter with its built-in default, and so does the defaults file.
    for d in Params::descriptors() {
        assert!(
            listed.contains(&format!(
                "| `{}` | {} | `{}` |",
                d.name, d.type_name, d.default
            )),
            "{}",
            d.name
        );
    }
}
