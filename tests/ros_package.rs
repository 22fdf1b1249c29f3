//! The repository root is one ROS 2 package, `floorplan_localizer` (ament_cmake): it generates
//! the interfaces in `msg/` with rosidl and builds and installs the node with cargo. This test
//! checks what colcon + rosidl would reject or get wrong without running them (CI builds the
//! package with colcon: scripts/test_dds.sh, tests/ros/test_installed_package.py):
//! `package.xml` is format 3 with the rosidl build/exec dependencies and the
//! `rosidl_interface_packages` group, `CMakeLists.txt` lists every `.msg` file (and only those)
//! in `rosidl_generate_interfaces`, every package a message depends on is declared in both
//! files, the node binary is installed to `lib/floorplan_localizer`, no other folder of the
//! repository holds a package manifest colcon would pick up, and names follow the rosidl rules
//! (REP-144 package names, CamelCase types, lower_snake_case fields, see
//! `rosidl_adapter/parser.py`). `tests/ros/test_interface_package.py` additionally runs the
//! real `rosidl_adapter` from the ROS venv on the same files.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_msgs::definitions::dependencies;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

const PACKAGE: &str = "floorplan_localizer";

fn msg_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("msg")
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

/// A file of the package root (package.xml, CMakeLists.txt).
fn read_root(name: &str) -> String {
    std::fs::read_to_string(root().join(name)).unwrap()
}

/// A file of msg/.
fn read(name: &str) -> String {
    std::fs::read_to_string(msg_dir().join(name)).unwrap()
}

/// Text between `<tag>` and `</tag>` for every occurrence (the file is flat, no attributes).
fn xml_values(xml: &str, tag: &str) -> Vec<String> {
    let open = format!("<{tag}>");
    let close = format!("</{tag}>");
    let mut out = Vec::new();
    let mut rest = xml;
    while let Some(start) = rest.find(&open) {
        let after = &rest[start + open.len()..];
        let end = after.find(&close).unwrap();
        out.push(after[..end].trim().to_string());
        rest = &after[end + close.len()..];
    }
    out
}

/// `.msg` file stems in `msg/`.
fn msg_files() -> BTreeSet<String> {
    std::fs::read_dir(msg_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("msg"))
        .map(|p| p.file_stem().unwrap().to_str().unwrap().to_string())
        .collect()
}

/// The arguments of the first `command(` ... `)` in the CMake file, comments dropped.
fn cmake_args(cmake: &str, command: &str) -> Vec<String> {
    let text: String = cmake
        .lines()
        .map(|l| l.split('#').next().unwrap())
        .collect::<Vec<_>>()
        .join("\n");
    let start = text.find(&format!("{command}(")).unwrap() + command.len() + 1;
    let end = start + text[start..].find(')').unwrap();
    text[start..end]
        .split_whitespace()
        .map(|s| s.trim_matches('"').to_string())
        .collect()
}

fn all_cmake_calls(cmake: &str, command: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = cmake.to_string();
    while rest.contains(&format!("{command}(")) {
        out.push(cmake_args(&rest, command));
        let at = rest.find(&format!("{command}(")).unwrap() + command.len();
        rest = rest[at..].to_string();
    }
    out
}

/// Packages the message definitions refer to (`pkg/Type` fields), other than this one.
fn referenced_packages() -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for stem in msg_files() {
        let text = read(&format!("{stem}.msg"));
        let ros_name = format!("{PACKAGE}/msg/{stem}");
        for dep in dependencies(&ros_name, &text).unwrap() {
            let pkg = dep.split('/').next().unwrap().to_string();
            if pkg != PACKAGE {
                out.insert(pkg);
            }
        }
    }
    out
}

fn is_package_name(s: &str) -> bool {
    // REP-144: lower case letters, digits, underscores; starts with a letter; no "__".
    s.starts_with(|c: char| c.is_ascii_lowercase())
        && s.chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        && !s.contains("__")
        && !s.ends_with('_')
}

fn is_type_name(s: &str) -> bool {
    s.starts_with(|c: char| c.is_ascii_uppercase()) && s.chars().all(|c| c.is_ascii_alphanumeric())
}

#[test]
fn package_xml_is_a_format_3_interface_package() {
    let xml = read_root("package.xml");
    assert!(xml.contains("<package format=\"3\">"), "format 3");
    assert_eq!(xml_values(&xml, "name"), vec![PACKAGE]);
    assert!(is_package_name(PACKAGE));
    let buildtool = xml_values(&xml, "buildtool_depend");
    assert!(buildtool.contains(&"ament_cmake".to_string()));
    assert!(buildtool.contains(&"rosidl_default_generators".to_string()));
    assert!(xml_values(&xml, "exec_depend").contains(&"rosidl_default_runtime".to_string()));
    assert_eq!(
        xml_values(&xml, "member_of_group"),
        vec!["rosidl_interface_packages"]
    );
    assert_eq!(xml_values(&xml, "build_type"), vec!["ament_cmake"]);
    for required in ["version", "description", "license"] {
        let values = xml_values(&xml, required);
        assert!(
            values.len() == 1 && !values[0].is_empty(),
            "<{required}> missing"
        );
    }
    let version = &xml_values(&xml, "version")[0];
    assert_eq!(
        version.split('.').count(),
        3,
        "version {version} is not X.Y.Z"
    );
    assert!(
        xml.contains("<maintainer email=\""),
        "a maintainer with an email"
    );
}

#[test]
fn cmake_generates_every_msg_file_and_only_those() {
    let cmake = read_root("CMakeLists.txt");
    assert_eq!(cmake_args(&cmake, "project")[0], PACKAGE);
    let args = cmake_args(&cmake, "rosidl_generate_interfaces");
    assert_eq!(args[0], "${PROJECT_NAME}");
    let split = args.iter().position(|a| a == "DEPENDENCIES").unwrap();
    let listed: BTreeSet<String> = args[1..split]
        .iter()
        .map(|f| {
            let stem = f
                .strip_prefix("msg/")
                .unwrap_or_else(|| panic!("{f} not in msg/"));
            stem.strip_suffix(".msg").unwrap().to_string()
        })
        .collect();
    assert_eq!(listed, msg_files());
    assert!(msg_files().contains("ChunkAlignment"));
    assert!(cmake.contains("ament_package()"));
    assert!(cmake.contains("ament_export_dependencies(rosidl_default_runtime)"));
}

#[test]
fn every_referenced_package_is_declared_in_both_files() {
    let used = referenced_packages();
    assert_eq!(
        used,
        BTreeSet::from(["geometry_msgs".to_string(), "std_msgs".to_string()])
    );
    let xml = read_root("package.xml");
    let declared: BTreeSet<String> = xml_values(&xml, "depend").into_iter().collect();
    assert_eq!(declared, used, "<depend> in package.xml");
    let cmake = read_root("CMakeLists.txt");
    let args = cmake_args(&cmake, "rosidl_generate_interfaces");
    let split = args.iter().position(|a| a == "DEPENDENCIES").unwrap();
    let deps: BTreeSet<String> = args[split + 1..].iter().cloned().collect();
    assert_eq!(deps, used, "DEPENDENCIES of rosidl_generate_interfaces");
    let found: BTreeSet<String> = all_cmake_calls(&cmake, "find_package")
        .into_iter()
        .map(|a| a[0].clone())
        .collect();
    for pkg in used.iter().chain(
        [
            "ament_cmake".to_string(),
            "rosidl_default_generators".to_string(),
        ]
        .iter(),
    ) {
        assert!(found.contains(pkg), "find_package({pkg} REQUIRED) missing");
    }
}

#[test]
fn cmake_builds_and_installs_the_node_with_cargo() {
    let cmake = read_root("CMakeLists.txt");
    assert!(cmake.contains("add_custom_target(floorplan_localizer_node ALL"));
    assert!(cmake.contains("--bin floorplan_localizer"));
    assert!(cmake.contains("--manifest-path"));
    let install = cmake_args(&cmake, "install");
    assert_eq!(install[0], "PROGRAMS");
    assert_eq!(&install[2..], ["DESTINATION", "lib/${PROJECT_NAME}"]);
    let cargo = std::fs::read_to_string(root().join("Cargo.toml")).unwrap();
    assert!(cargo.contains("[[bin]]\nname = \"floorplan_localizer\""));
}

/// Folders below `dir` (not the build outputs) holding `package.xml`, `setup.py` or
/// `COLCON_IGNORE`.
fn manifests_below(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_str().unwrap().to_string();
        if !path.is_dir() || name.starts_with('.') {
            continue;
        }
        if ["target", "build", "install", "log", "data", "__pycache__"].contains(&name.as_str()) {
            continue;
        }
        for manifest in ["package.xml", "setup.py", "COLCON_IGNORE"] {
            if path.join(manifest).exists() {
                out.push(path.join(manifest));
            }
        }
        manifests_below(&path, out);
    }
}

#[test]
fn the_root_is_the_only_package() {
    // colcon identifies the root (package.xml: ros.ament_cmake) and does not descend into a
    // package; the root Cargo.toml and the crates' Cargo.toml files are therefore not packages
    // of their own. No other manifest may appear below (a second floorplan_localizer would
    // make colcon fail on the duplicate name). colcon-cargo's workspace identification fails
    // on a `"."` workspace member, so the root package is a member only implicitly.
    assert!(root().join("package.xml").is_file());
    assert!(root().join("CMakeLists.txt").is_file());
    let mut found = Vec::new();
    manifests_below(&root(), &mut found);
    // crates/ holds the members of the cargo workspace, which colcon-cargo (when installed)
    // would list as packages of their own: COLCON_IGNORE keeps them out.
    assert_eq!(found, vec![root().join("crates/COLCON_IGNORE")]);
    let cargo = std::fs::read_to_string(root().join("Cargo.toml")).unwrap();
    assert!(
        cargo.contains("members = [\"crates/*\"]"),
        "no \".\" member"
    );
}

#[test]
fn message_and_field_names_are_valid_rosidl_names() {
    for stem in msg_files() {
        assert!(is_type_name(&stem), "type name {stem}");
        let text = read(&format!("{stem}.msg"));
        let mut names = BTreeSet::new();
        for line in text.lines() {
            let code = line.split('#').next().unwrap().trim();
            if code.is_empty() {
                continue;
            }
            let mut parts = code.split_whitespace();
            let field_type = parts.next().unwrap();
            let name = parts
                .next()
                .unwrap_or_else(|| panic!("no field name: {line}"));
            let base = field_type.split('[').next().unwrap();
            if let Some((pkg, ty)) = base.split_once('/') {
                assert!(
                    is_package_name(pkg) && is_type_name(ty),
                    "type {field_type}"
                );
            }
            // Field names: lower_snake_case, letter first, no "__", no trailing "_".
            assert!(is_package_name(name), "field name {name} in {stem}");
            assert!(
                names.insert(name.to_string()),
                "field {name} twice in {stem}"
            );
        }
    }
}

#[test]
fn chunk_alignment_has_the_spec_fields_in_order() {
    let text = read("ChunkAlignment.msg");
    let fields: Vec<(String, String)> = text
        .lines()
        .map(|l| l.split('#').next().unwrap().trim())
        .filter(|l| !l.is_empty())
        .map(|l| {
            let mut p = l.split_whitespace();
            (p.next().unwrap().to_string(), p.next().unwrap().to_string())
        })
        .collect();
    // method.md §3.2 minimum, in this relative order.
    let spec = [
        ("std_msgs/Header", "header"),
        ("uint32", "chunk_id"),
        ("uint32", "num_views"),
        ("string", "status"),
        ("float64", "scale"),
        ("float64", "yaw"),
        ("float64", "tx"),
        ("float64", "ty"),
        ("float64", "score"),
        ("uint32", "num_inliers"),
        ("geometry_msgs/PoseStamped[]", "view_poses"),
    ];
    let mut at = 0;
    for (ty, name) in spec {
        let found = fields[at..]
            .iter()
            .position(|(t, n)| t == ty && n == name)
            .unwrap_or_else(|| panic!("{ty} {name} missing or out of order"));
        at += found + 1;
    }
}
