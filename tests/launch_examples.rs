//! The ROS users' examples in `launch_examples/` work with this node: every params
//! file there loads and validates with `Params` (as tests/config_files.rs does for config/),
//! and the node of every XML launch file, with its arguments' defaults substituted, gives a
//! command line that the node's own `--ros-args` parser accepts and that yields valid
//! parameters (the params file it names exists, remaps and the namespace are valid ROS names).
//! Two kinds: `<node pkg="floorplan_localizer">` (the installed package; turned into the
//! arguments launch_ros passes: `-r __node:=`, `-r __ns:=`, `--params-file` per `<param from>`,
//! a params file of the node's fully qualified name for `<param name value>`, `-r` per remap,
//! then `ros_args`) and `<executable cmd="$(var executable) ...">` (`*_path.launch.*`: a
//! binary by its path). `$(find-pkg-share floorplan_localizer)` resolves to the source of what
//! CMakeLists.txt installs there (config/ and the params files of launch_examples/ into
//! share/floorplan_localizer/config). XML comments must not contain `--` (the XML rule
//! `ros2 launch` enforces). The Python launch files are evaluated with stand-in launch classes
//! by tests/ros/test_launch_examples.py.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_engine::params::{DEFAULT_NODE_NAME, Params};
use fpl_node::ros_args::parse_command_line;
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
        let params = fpl_app::setup::load_params_file(&path, &[])
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        params
            .validate()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}

#[test]
fn robot_and_bag_params_say_what_their_comments_say() {
    let dir = root().join("launch_examples");
    let robot = fpl_app::setup::load_params_file(&dir.join("robot_rgbd.yaml"), &[]).unwrap();
    assert!(!robot.use_sim_time);
    assert!(robot.alignment.known_scale);
    assert_eq!(robot.reconstruction.backend.as_str(), "depth");
    assert_eq!(robot.reconstruction.depth_stride_px, 4);
    let bag = fpl_app::setup::load_params_file(&dir.join("bag_replay_sim_time.yaml"), &[]).unwrap();
    assert!(bag.use_sim_time, "bag replay runs on /clock");
    assert_eq!(bag.chunk.min_translation_m, 0.0);
    assert_ne!(robot, Params::default());
}

#[test]
fn xml_launch_files_have_no_double_dash_in_comments() {
    let files = files_ending(".launch.xml");
    assert!(files.len() >= 2, "{files:?}");
    for path in files.iter().chain([root().join("package.xml")].iter()) {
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

/// The source file of `share/floorplan_localizer/<rel>` (CMakeLists.txt's install rules).
fn share_source(rel: &str) -> PathBuf {
    if let Some(name) = rel.strip_prefix("config/") {
        let config = root().join("config").join(name);
        if config.is_file() {
            return config;
        }
        return root().join("launch_examples").join(name);
    }
    if let Some(name) = rel.strip_prefix("launch/") {
        return root().join("launch_examples").join(name);
    }
    panic!("nothing is installed to share/floorplan_localizer/{rel}")
}

/// `$(find-pkg-share floorplan_localizer)/REL` replaced by the file's source path.
fn resolve_share(text: &str) -> String {
    const SHARE: &str = "$(find-pkg-share floorplan_localizer)/";
    match text.strip_prefix(SHARE) {
        Some(rel) => share_source(rel).to_str().unwrap().to_string(),
        None => text.to_string(),
    }
}

/// The command-line arguments launch_ros gives a `<node>` (after the executable), with its
/// `<param>` and `<remap>` children; `<param name value>` go to a params file written in `dir`
/// under the node's fully qualified name, as launch_ros writes them.
fn node_arguments(
    xml: &str,
    defaults: &BTreeMap<String, String>,
    overrides: &BTreeMap<&str, &str>,
    dir: &Path,
) -> Vec<String> {
    let mut values = defaults.clone();
    for (k, v) in overrides {
        values.insert((*k).to_string(), (*v).to_string());
    }
    let body_start = xml.find("<node ").unwrap();
    let body = &xml[body_start..xml.find("</node>").unwrap()];
    let node = tags(body, "node")[0];
    assert_eq!(
        attribute(node, "pkg").as_deref(),
        Some("floorplan_localizer")
    );
    assert_eq!(
        attribute(node, "exec").as_deref(),
        Some("floorplan_localizer")
    );
    let name = substitute(&attribute(node, "name").unwrap(), &values);
    let ns = substitute(&attribute(node, "namespace").unwrap_or_default(), &values);
    let ns = format!("/{}", ns.trim_matches('/'));
    let fqn = if ns == "/" {
        format!("/{name}")
    } else {
        format!("{ns}/{name}")
    };
    let mut args = vec!["--ros-args".to_string()];
    if let Some(ros_args) = attribute(node, "ros_args") {
        args.extend(
            substitute(&ros_args, &values)
                .split_whitespace()
                .map(String::from),
        );
    }
    args.extend(["-r".into(), format!("__node:={name}")]);
    args.extend(["-r".into(), format!("__ns:={ns}")]);
    let mut inline = String::new();
    for param in tags(body, "param") {
        if let Some(from) = attribute(param, "from") {
            args.extend([
                "--params-file".into(),
                resolve_share(&substitute(&from, &values)),
            ]);
        } else {
            let key = attribute(param, "name").unwrap();
            let value = substitute(&attribute(param, "value").unwrap(), &values);
            inline.push_str(&format!("    {key}: {value}\n"));
        }
    }
    if !inline.is_empty() {
        let file = dir.join(format!("launch_params_{}.yaml", args.len()));
        std::fs::write(&file, format!("{fqn}:\n  ros__parameters:\n{inline}")).unwrap();
        args.extend(["--params-file".into(), file.to_str().unwrap().to_string()]);
    }
    for remap in tags(body, "remap") {
        let from = substitute(&attribute(remap, "from").unwrap(), &values);
        let to = substitute(&attribute(remap, "to").unwrap(), &values);
        args.extend(["-r".into(), format!("{from}:={to}")]);
    }
    args
}

/// The node's arguments (after the executable) of an XML launch file, with `overrides` of
/// its launch arguments: a `<node pkg=...>` or the `<executable>` started by path.
fn launch_node_arguments(xml: &str, overrides: &BTreeMap<&str, &str>, dir: &Path) -> Vec<String> {
    let defaults: BTreeMap<String, String> = tags(xml, "arg")
        .into_iter()
        .filter_map(|t| Some((attribute(t, "name")?, attribute(t, "default")?)))
        .collect();
    // Other packages' nodes (nav2's lifecycle manager) are not ours to parse.
    let nodes: Vec<&str> = tags(xml, "node")
        .into_iter()
        .filter(|t| attribute(t, "pkg").as_deref() == Some("floorplan_localizer"))
        .collect();
    let node_cmds: Vec<String> = tags(xml, "executable")
        .into_iter()
        .filter_map(|t| attribute(t, "cmd"))
        .filter(|c| c.starts_with("$(var executable)"))
        .collect();
    assert_eq!(nodes.len() + node_cmds.len(), 1, "one node: {xml}");
    if !nodes.is_empty() {
        return node_arguments(xml, &defaults, overrides, dir);
    }
    let mut values = defaults.clone();
    for (k, v) in overrides {
        values.insert((*k).to_string(), (*v).to_string());
    }
    let cmd = substitute(&node_cmds[0], &values);
    let words: Vec<String> = cmd.split_whitespace().map(String::from).collect();
    assert!(words[0].ends_with("floorplan_localizer"), "{cmd}");
    words[1..].to_vec()
}

#[test]
fn xml_launch_node_commands_parse_as_ros_args() {
    let dir = tempfile::tempdir().unwrap();
    let files = files_ending(".launch.xml");
    assert!(
        files
            .iter()
            .any(|f| f.ends_with("floorplan_localizer.launch.xml"))
            && files
                .iter()
                .any(|f| f.ends_with("floorplan_localizer_path.launch.xml")),
        "{files:?}"
    );
    for path in files {
        let xml = std::fs::read_to_string(&path).unwrap();
        assert!(xml.contains("<launch>") && xml.contains("</launch>"));
        let is_path = path.to_str().unwrap().ends_with("_path.launch.xml");
        assert_eq!(
            !is_path,
            xml.contains("<node pkg=\"floorplan_localizer\""),
            "{}: the package's launch files start the installed node",
            path.display()
        );
        for namespace in ["", "robot1"] {
            let overrides = if namespace.is_empty() || !xml.contains("name=\"namespace\"") {
                BTreeMap::new()
            } else {
                BTreeMap::from([("namespace", namespace)])
            };
            let words = launch_node_arguments(&xml, &overrides, dir.path());
            let cmd = words.join(" ");
            let line = parse_command_line(&words)
                .unwrap_or_else(|e| panic!("{}: {e}: {cmd}", path.display()));
            assert!(line.other_args.is_empty(), "{cmd}");
            let node = line
                .ros_args
                .node_identity(DEFAULT_NODE_NAME.trim_start_matches('/'), "/")
                .unwrap();
            if !overrides.is_empty() {
                assert_eq!(
                    node.fully_qualified_name(),
                    "/robot1/floorplan_localizer",
                    "{cmd}"
                );
            }
            let params = fpl_node::runner::params_from_ros_args(&line.ros_args, &node)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            params.validate().unwrap();
            for topic in ["camera/depth/image_raw", "camera/camera_info", "floorplan"] {
                line.ros_args.resolve_topic(topic, &node).unwrap();
            }
            assert_eq!(
                params.lifecycle.autostart,
                !path.ends_with("floorplan_localizer_nav2.launch.xml"),
                "{cmd}: nav2's lifecycle manager brings the node up"
            );
            if path.ends_with("floorplan_localizer_bag.launch.xml") {
                assert!(params.use_sim_time);
                assert_eq!(params.chunk.min_translation_m, 0.0, "the bag's params file");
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
                // robot_rgbd.yaml applies in any namespace.
                assert!(params.alignment.known_scale, "{cmd}");
                assert_eq!(params.reconstruction.depth_stride_px, 4, "{cmd}");
            }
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
        let is_path = path.to_str().unwrap().contains("_path.launch.");
        let named: Vec<PathBuf> = if is_path {
            text.split('"')
                .filter(|s| s.starts_with("launch_examples/") && s.ends_with(".yaml"))
                .map(|f| root().join(f))
                .collect()
        } else {
            // XML: $(find-pkg-share floorplan_localizer)/config/NAME.yaml; Python:
            // PathJoinSubstitution([FindPackageShare("floorplan_localizer"), "config", "NAME.yaml"]).
            text.split(['"', '/'])
                .filter(|s| s.ends_with(".yaml") && !s.contains(' '))
                .map(|f| share_source(&format!("config/{f}")))
                .collect()
        };
        assert!(
            !named.is_empty(),
            "{}: names no params file",
            path.display()
        );
        for file in named {
            assert!(file.is_file(), "{}: {}", path.display(), file.display());
        }
    }
}

#[test]
fn the_package_installs_the_launch_files_and_params_files() {
    let cmake = std::fs::read_to_string(root().join("CMakeLists.txt")).unwrap();
    assert!(cmake.contains("DESTINATION share/${PROJECT_NAME}/launch"));
    assert!(cmake.contains("PATTERN \"*_path.launch.*\" EXCLUDE"));
    assert!(cmake.contains("install(DIRECTORY config/ DESTINATION share/${PROJECT_NAME}/config"));
    // The params files of launch_examples/ and config/ share one folder: no name twice.
    let config: Vec<String> = std::fs::read_dir(root().join("config"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    for yaml in files_ending(".yaml") {
        let name = yaml.file_name().unwrap().to_str().unwrap().to_string();
        assert!(
            !config.contains(&name),
            "{name} in config/ and launch_examples/"
        );
    }
}

/// The `Value:` under each `Topic:` of an RViz config, with the durability given there.
fn rviz_topics(text: &str) -> Vec<(String, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if line.trim() != "Topic:" {
            continue;
        }
        let indent = line.len() - line.trim_start().len();
        let mut durability = String::new();
        for inner in &lines[i + 1..] {
            if inner.len() - inner.trim_start().len() <= indent {
                break;
            }
            let t = inner.trim();
            if let Some(d) = t.strip_prefix("Durability Policy: ") {
                durability = d.to_string();
            }
            if let Some(v) = t.strip_prefix("Value: ") {
                out.push((v.to_string(), durability.clone()));
            }
        }
    }
    out
}

#[test]
fn the_rviz_config_shows_what_the_node_publishes_with_its_qos() {
    use fpl_engine::params::names::NodeIdentity;
    use fpl_node::runner::Topics;
    let text =
        std::fs::read_to_string(root().join("launch_examples/floorplan_localizer.rviz")).unwrap();
    let mut params = Params::default();
    for name in ["overlay", "belief", "walls", "map", "hypotheses_markers"] {
        params
            .set(
                &format!("publish.{name}"),
                &fpl_engine::params::ParamValue::Bool(true),
            )
            .unwrap();
    }
    let node = NodeIdentity::new("floorplan_localizer", "/").unwrap();
    let t = Topics::resolve(&params, &node, &[]).unwrap();
    let latched = [
        t.outputs.floorplan_pose.clone(),
        t.map.clone().unwrap(),
        t.walls.clone().unwrap(),
    ];
    let volatile = [
        t.outputs.hypotheses.clone(),
        t.outputs.density_map.clone(),
        t.markers.clone().unwrap(),
        t.overlay.clone().unwrap(),
        t.belief.clone().unwrap(),
        t.inputs
            .name(fpl_engine::InputTopic::InitialPose)
            .to_string(),
    ];
    let topics = rviz_topics(&text);
    assert_eq!(topics.len(), latched.len() + volatile.len(), "{topics:?}");
    for (topic, durability) in &topics {
        let expected = if latched.contains(topic) {
            "Transient Local"
        } else {
            assert!(
                volatile.contains(topic),
                "{topic} is not a topic of the node"
            );
            "Volatile"
        };
        assert_eq!(durability, expected, "{topic}");
    }
    assert!(text.contains("Fixed Frame: map"));
    assert!(text.contains("rviz_default_plugins/SetInitialPose"));
}

#[test]
fn the_nav2_bringup_hands_the_node_to_a_lifecycle_manager_without_bond() {
    let xml =
        std::fs::read_to_string(root().join("launch_examples/floorplan_localizer_nav2.launch.xml"))
            .unwrap();
    let manager = tags(&xml, "node")
        .into_iter()
        .find(|t| attribute(t, "pkg").as_deref() == Some("nav2_lifecycle_manager"))
        .unwrap();
    assert_eq!(
        attribute(manager, "exec").as_deref(),
        Some("lifecycle_manager")
    );
    let start = xml.find(manager).unwrap();
    let body = &xml[start..start + xml[start..].find("</node>").unwrap()];
    let param = |name: &str| {
        tags(body, "param")
            .into_iter()
            .find(|p| attribute(p, "name").as_deref() == Some(name))
            .and_then(|p| attribute(p, "value"))
    };
    assert_eq!(
        param("node_names").as_deref(),
        Some("[floorplan_localizer]")
    );
    assert_eq!(param("autostart").as_deref(), Some("true"));
    // The node has no bond heartbeat: a nonzero timeout would make the manager give up on it.
    assert_eq!(param("bond_timeout").as_deref(), Some("0.0"));
}
