//! The ROS users' examples in `launch_examples/` work with this node: every params
//! file there loads and validates with `Params` (as tests/config_files.rs does for config/),
//! and the node command of every XML launch file, with its arguments' defaults substituted,
//! is accepted by the node's own `--ros-args` parser and yields valid parameters (the params
//! file it names exists, remaps and the namespace are valid ROS names). XML comments must not
//! contain `--` (the XML rule `ros2 launch` enforces). The Python launch file is evaluated
//! with stand-in launch classes by tests/ros/test_launch_examples.py.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use floorplan_localizer::params::ros_args::parse_command_line;
use floorplan_localizer::params::{DEFAULT_NODE_NAME, Params};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn files_ending(suffix: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("launch_examples"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_str().unwrap().ends_with(suffix))
        .collect();
    files.sort();
    files
}

/// The value of `attribute="..."` inside one tag's text.
fn attribute(tag: &str, attribute: &str) -> Option<String> {
    let key = format!(" {attribute}=\"");
    let start = tag.find(&key)? + key.len();
    let end = start + tag[start..].find('"')?;
    Some(tag[start..end].to_string())
}

/// Every `<name ...>` tag's text (attributes included), in order.
fn tags<'a>(xml: &'a str, name: &str) -> Vec<&'a str> {
    let open = format!("<{name} ");
    let mut out = Vec::new();
    let mut rest = xml;
    while let Some(start) = rest.find(&open) {
        let end = start + rest[start..].find('>').unwrap();
        out.push(&rest[start..=end]);
        rest = &rest[end..];
    }
    out
}

/// `$(var name)` replaced by each argument's default (no default: `REQUIRED_<name>`).
fn substitute(cmd: &str, defaults: &BTreeMap<String, String>) -> String {
    let mut out = cmd.to_string();
    while let Some(start) = out.find("$(var ") {
        let end = start + out[start..].find(')').unwrap();
        let name = out[start + 6..end].trim().to_string();
        let value = defaults
            .get(&name)
            .cloned()
            .unwrap_or(format!("REQUIRED_{name}"));
        out.replace_range(start..=end, &value);
    }
    out
}

fn xml_comments(xml: &str) -> Vec<&str> {
    xml.split("<!--")
        .skip(1)
        .map(|c| c.split("-->").next().unwrap())
        .collect()
}

#[test]
fn every_launch_params_file_loads_and_validates() {
    let files = files_ending(".yaml");
    assert!(files.len() >= 2, "robot and bag params files: {files:?}");
    for path in files {
        let params = Params::from_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        params
            .validate()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}

#[test]
fn robot_and_bag_params_say_what_their_comments_say() {
    let dir = root().join("launch_examples");
    let robot = Params::from_file(&dir.join("robot_rgbd.yaml")).unwrap();
    assert!(!robot.use_sim_time);
    assert!(robot.alignment.known_scale);
    assert_eq!(robot.reconstruction.backend.as_str(), "depth");
    assert_eq!(robot.reconstruction.depth_stride_px, 4);
    let bag = Params::from_file(&dir.join("bag_replay_sim_time.yaml")).unwrap();
    assert!(bag.use_sim_time, "bag replay runs on /clock");
    assert_eq!(bag.chunk.min_translation_m, 0.0);
    assert_ne!(robot, Params::default());
}

#[test]
fn xml_launch_files_have_no_double_dash_in_comments() {
    let files = files_ending(".launch.xml");
    assert!(files.len() >= 2, "{files:?}");
    for path in files.iter().chain([root().join("msg/package.xml")].iter()) {
        let xml = std::fs::read_to_string(path).unwrap();
        for comment in xml_comments(&xml) {
            assert!(
                !comment.contains("--"),
                "{}: `--` in a comment",
                path.display()
            );
        }
    }
}

#[test]
fn xml_launch_node_commands_parse_as_ros_args() {
    for path in files_ending(".launch.xml") {
        let xml = std::fs::read_to_string(&path).unwrap();
        assert!(xml.contains("<launch>") && xml.contains("</launch>"));
        let defaults: BTreeMap<String, String> = tags(&xml, "arg")
            .into_iter()
            .filter_map(|t| Some((attribute(t, "name")?, attribute(t, "default")?)))
            .collect();
        let node_cmds: Vec<String> = tags(&xml, "executable")
            .into_iter()
            .filter_map(|t| attribute(t, "cmd"))
            .filter(|c| c.starts_with("$(var executable)"))
            .collect();
        assert_eq!(node_cmds.len(), 1, "{}: one node command", path.display());
        let cmd = substitute(&node_cmds[0], &defaults);
        let words: Vec<&str> = cmd.split_whitespace().collect();
        assert!(words[0].ends_with("floorplan_localizer"), "{cmd}");
        let line = parse_command_line(&words[1..])
            .unwrap_or_else(|e| panic!("{}: {e}: {cmd}", path.display()));
        assert!(line.other_args.is_empty(), "{cmd}");
        let node = line
            .ros_args
            .node_identity(DEFAULT_NODE_NAME.trim_start_matches('/'), "/")
            .unwrap();
        let params = Params::from_ros_args(&line.ros_args, &node)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        params.validate().unwrap();
        for topic in ["camera/depth/image_raw", "camera/camera_info", "floorplan"] {
            line.ros_args.resolve_topic(topic, &node).unwrap();
        }
        if path.ends_with("floorplan_localizer_bag.launch.xml") {
            assert!(params.use_sim_time);
            assert!(
                xml.contains("ros2 bag play --clock"),
                "the bag publishes /clock"
            );
        } else {
            let depth = line
                .ros_args
                .resolve_topic("camera/depth/image_raw", &node)
                .unwrap();
            assert_eq!(depth, "/camera/aligned_depth_to_color/image_raw");
            assert!(!params.use_sim_time);
        }
    }
}

#[test]
fn launch_files_name_params_files_that_exist() {
    for path in files_ending(".launch.xml")
        .into_iter()
        .chain(files_ending(".launch.py"))
    {
        let text = std::fs::read_to_string(&path).unwrap();
        let named: Vec<&str> = text
            .split('"')
            .filter(|s| s.starts_with("launch_examples/") && s.ends_with(".yaml"))
            .collect();
        assert!(
            !named.is_empty(),
            "{}: names no params file",
            path.display()
        );
        for file in named {
            assert!(Path::new(&root().join(file)).is_file(), "{file}");
        }
    }
}
