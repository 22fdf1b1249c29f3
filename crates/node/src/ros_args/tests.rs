//! `--ros-args` cases from the ROS 2 docs ("Passing ROS arguments to nodes via the
//! command-line") and rcl's argument tests.

use super::*;

fn ros(args: &[&str]) -> RosArgs {
    parse_command_line(args).unwrap().ros_args
}

#[test]
fn sections_and_other_arguments() {
    let line = parse_command_line(&[
        "replay",
        "--ros-args",
        "-r",
        "a:=b",
        "--",
        "bag",
        "--ros-args",
        "-p",
        "x:=1",
    ])
    .unwrap();
    assert_eq!(line.other_args, vec!["replay", "bag"]);
    assert_eq!(line.ros_args.remaps.len(), 1);
    assert_eq!(line.ros_args.param_sources.len(), 1);
    let none = parse_command_line(&["-p", "x:=1"]).unwrap();
    assert_eq!(none.other_args, vec!["-p", "x:=1"]);
    assert_eq!(none.ros_args, RosArgs::default());
}

#[test]
fn docs_examples() {
    // ros2 run demo_nodes_cpp talker --ros-args --remap __ns:=/demo --remap chatter:=my_topic
    let args = ros(&[
        "--ros-args",
        "--remap",
        "__ns:=/demo",
        "--remap",
        "chatter:=my_topic",
    ]);
    let node = args.node_identity("talker", "/").unwrap();
    assert_eq!(node.fully_qualified_name(), "/demo/talker");
    assert_eq!(
        args.resolve_topic("chatter", &node).unwrap(),
        "/demo/my_topic"
    );
    // ros2 run demo_nodes_cpp talker --ros-args -r __node:=my_talker -r talker:__ns:=/x
    let args = ros(&[
        "--ros-args",
        "-r",
        "__node:=my_talker",
        "-r",
        "talker:__ns:=/x",
    ]);
    let node = args.node_identity("talker", "/").unwrap();
    assert_eq!(node.name, "my_talker");
    assert_eq!(node.namespace, "/x");
    // ros2 run package_name executable_name --ros-args -p param_name:=param_value
    let args = ros(&[
        "--ros-args",
        "-p",
        "param_name:=param_value",
        "--param",
        "n:x.y:=[1, 2]",
    ]);
    assert_eq!(
        args.param_sources,
        vec![
            ParamSource::Override(ParamOverride {
                node: None,
                name: "param_name".into(),
                value: "param_value".into()
            }),
            ParamSource::Override(ParamOverride {
                node: Some("n".into()),
                name: "x.y".into(),
                value: "[1, 2]".into()
            }),
        ]
    );
    // ros2 run demo_nodes_cpp talker --ros-args --params-file demo_params.yaml
    let args = ros(&["--ros-args", "--params-file", "demo_params.yaml"]);
    assert_eq!(
        args.param_sources,
        vec![ParamSource::File(PathBuf::from("demo_params.yaml"))]
    );
    // ros2 run demo_nodes_cpp talker --ros-args --log-level talker:=DEBUG --log-level WARN
    let args = ros(&[
        "--ros-args",
        "--log-level",
        "talker:=DEBUG",
        "--log-level",
        "WARN",
    ]);
    assert_eq!(
        args.log_levels[0],
        LogLevelRule {
            logger: Some("talker".into()),
            level: LogLevel::Debug
        }
    );
    assert_eq!(args.default_log_level(), Some(LogLevel::Warn));
}

#[test]
fn private_and_typed_remaps() {
    let args = ros(&[
        "--ros-args",
        "-r",
        "~/alignment:=/fleet/alignment",
        "-r",
        "rostopic://floorplan:=/shared/floorplan",
        "-r",
        "other:camera/image_raw:=nope",
        "-e",
        "/enclave",
        "--disable-rosout-logs",
        "--log-config-file",
        "log.cfg",
    ]);
    let node = args
        .node_identity("floorplan_localizer", "/robot1")
        .unwrap();
    assert_eq!(
        args.resolve_topic("~/alignment", &node).unwrap(),
        "/fleet/alignment"
    );
    assert_eq!(
        args.resolve_topic("floorplan", &node).unwrap(),
        "/shared/floorplan"
    );
    assert_eq!(
        args.resolve_service("floorplan", &node).unwrap(),
        "/robot1/floorplan"
    );
    assert_eq!(
        args.resolve_topic("camera/image_raw", &node).unwrap(),
        "/robot1/camera/image_raw"
    );
    assert_eq!(args.enclave.as_deref(), Some("/enclave"));
    assert_eq!(args.log_outputs, vec![(LogOutput::Rosout, false)]);
    assert_eq!(args.log_config_file, Some(PathBuf::from("log.cfg")));
}

#[test]
fn clear_errors() {
    let err = |args: &[&str]| parse_command_line(args).unwrap_err();
    assert_eq!(
        err(&["--ros-args", "-r"]),
        RosArgsError::MissingValue { flag: "-r".into() }
    );
    assert!(matches!(
        err(&["--ros-args", "--bogus"]),
        RosArgsError::UnknownArgument { .. }
    ));
    assert!(matches!(
        err(&["--ros-args", "extra"]),
        RosArgsError::UnknownArgument { .. }
    ));
    assert!(matches!(
        err(&["--ros-args", "-r", "a=b"]),
        RosArgsError::BadRemap { .. }
    ));
    let relative_ns = err(&["--ros-args", "-r", "__ns:=demo"]);
    assert!(
        relative_ns.to_string().contains("must start with `/`"),
        "{relative_ns}"
    );
    assert!(matches!(
        err(&["--ros-args", "-r", "__node:=my-node"]),
        RosArgsError::BadRemap { .. }
    ));
    assert!(matches!(
        err(&["--ros-args", "-r", "a:=b//c"]),
        RosArgsError::BadRemap { .. }
    ));
    assert!(matches!(
        err(&["--ros-args", "-p", "x"]),
        RosArgsError::BadParam { .. }
    ));
    assert!(matches!(
        err(&["--ros-args", "-p", "a..b:=1"]),
        RosArgsError::BadParam { .. }
    ));
    assert!(matches!(
        err(&["--ros-args", "-p", "a:=[1, x]"]),
        RosArgsError::BadParam { .. }
    ));
    assert!(matches!(
        err(&["--ros-args", "--log-level", "loud"]),
        RosArgsError::BadLogLevel { .. }
    ));
}

#[test]
fn domain_id() {
    assert_eq!(parse_domain_id(None), Ok(0));
    assert_eq!(parse_domain_id(Some("")), Ok(0));
    assert_eq!(parse_domain_id(Some("42")), Ok(42));
    assert!(parse_domain_id(Some("233")).is_err());
    assert!(parse_domain_id(Some("x")).is_err());
}
