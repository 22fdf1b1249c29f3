//! The `.msg` definition texts of every message type this crate speaks, kept in one place, and
//! the complete `ros2msg` schema text built from them.
//!
//! rosbag2 stores a "complete message definition" with every MCAP schema (rosbag2
//! `docs/message_definition_encoding.md`; method.md §5): the type's own `.msg` text first,
//! then each type it depends on (recursively, each once, depth first in field order) after a
//! line of 80 `=` and a line `MSG: pkg/msg/Type`. Tools without the type installed (rosbags,
//! Foxglove) decode the bag from that text alone.
//!
//! The standard texts under `definitions/` are written for this crate (field names, types and
//! constants as in ROS 2 Jazzy, short comments); our own `ChunkAlignment` is included from
//! `msg/ChunkAlignment.msg`, the file the ROS package installs, so the two cannot drift.

use thiserror::Error;

/// Errors while building a complete definition.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum DefinitionError {
    /// A type (the requested one, or a dependency) has no definition text here.
    #[error("no .msg definition for `{missing}` (needed by `{needed_by}`)")]
    UnknownType {
        /// The type without a definition, as `pkg/msg/Type`.
        missing: String,
        /// The type whose definition names it (itself when it was the one requested).
        needed_by: String,
    },
    /// A definition line could not be read as `type name [default]`.
    #[error("`{type_name}` line {line}: cannot read a field or constant from `{text}`")]
    BadLine {
        /// The type whose definition holds the line.
        type_name: String,
        /// 1-based line number.
        line: usize,
        /// The line, comments stripped.
        text: String,
    },
}

/// The line that separates definitions in a `ros2msg` schema: exactly 80 `=`.
pub const SEPARATOR: &str =
    "================================================================================";

/// Every type with a definition here, as (`pkg/msg/Type`, `.msg` text).
pub const DEFINITIONS: &[(&str, &str)] = &[
    (
        "builtin_interfaces/msg/Time",
        include_str!("definitions/builtin_interfaces__Time.msg"),
    ),
    (
        "builtin_interfaces/msg/Duration",
        include_str!("definitions/builtin_interfaces__Duration.msg"),
    ),
    (
        "std_msgs/msg/Header",
        include_str!("definitions/std_msgs__Header.msg"),
    ),
    (
        "sensor_msgs/msg/Image",
        include_str!("definitions/sensor_msgs__Image.msg"),
    ),
    (
        "sensor_msgs/msg/CompressedImage",
        include_str!("definitions/sensor_msgs__CompressedImage.msg"),
    ),
    (
        "sensor_msgs/msg/CameraInfo",
        include_str!("definitions/sensor_msgs__CameraInfo.msg"),
    ),
    (
        "sensor_msgs/msg/RegionOfInterest",
        include_str!("definitions/sensor_msgs__RegionOfInterest.msg"),
    ),
    (
        "sensor_msgs/msg/Imu",
        include_str!("definitions/sensor_msgs__Imu.msg"),
    ),
    (
        "sensor_msgs/msg/PointCloud2",
        include_str!("definitions/sensor_msgs__PointCloud2.msg"),
    ),
    (
        "sensor_msgs/msg/PointField",
        include_str!("definitions/sensor_msgs__PointField.msg"),
    ),
    (
        "geometry_msgs/msg/Point",
        include_str!("definitions/geometry_msgs__Point.msg"),
    ),
    (
        "geometry_msgs/msg/Quaternion",
        include_str!("definitions/geometry_msgs__Quaternion.msg"),
    ),
    (
        "geometry_msgs/msg/Vector3",
        include_str!("definitions/geometry_msgs__Vector3.msg"),
    ),
    (
        "geometry_msgs/msg/Pose",
        include_str!("definitions/geometry_msgs__Pose.msg"),
    ),
    (
        "geometry_msgs/msg/PoseStamped",
        include_str!("definitions/geometry_msgs__PoseStamped.msg"),
    ),
    (
        "geometry_msgs/msg/PoseArray",
        include_str!("definitions/geometry_msgs__PoseArray.msg"),
    ),
    (
        "geometry_msgs/msg/PoseWithCovariance",
        include_str!("definitions/geometry_msgs__PoseWithCovariance.msg"),
    ),
    (
        "geometry_msgs/msg/PoseWithCovarianceStamped",
        include_str!("definitions/geometry_msgs__PoseWithCovarianceStamped.msg"),
    ),
    (
        "geometry_msgs/msg/Transform",
        include_str!("definitions/geometry_msgs__Transform.msg"),
    ),
    (
        "geometry_msgs/msg/TransformStamped",
        include_str!("definitions/geometry_msgs__TransformStamped.msg"),
    ),
    (
        "tf2_msgs/msg/TFMessage",
        include_str!("definitions/tf2_msgs__TFMessage.msg"),
    ),
    (
        "std_msgs/msg/ColorRGBA",
        include_str!("definitions/std_msgs__ColorRGBA.msg"),
    ),
    (
        "lifecycle_msgs/msg/State",
        include_str!("definitions/lifecycle_msgs__State.msg"),
    ),
    (
        "lifecycle_msgs/msg/Transition",
        include_str!("definitions/lifecycle_msgs__Transition.msg"),
    ),
    (
        "lifecycle_msgs/msg/TransitionDescription",
        include_str!("definitions/lifecycle_msgs__TransitionDescription.msg"),
    ),
    (
        "lifecycle_msgs/msg/TransitionEvent",
        include_str!("definitions/lifecycle_msgs__TransitionEvent.msg"),
    ),
    (
        "visualization_msgs/msg/UVCoordinate",
        include_str!("definitions/visualization_msgs__UVCoordinate.msg"),
    ),
    (
        "visualization_msgs/msg/MeshFile",
        include_str!("definitions/visualization_msgs__MeshFile.msg"),
    ),
    (
        "visualization_msgs/msg/Marker",
        include_str!("definitions/visualization_msgs__Marker.msg"),
    ),
    (
        "visualization_msgs/msg/MarkerArray",
        include_str!("definitions/visualization_msgs__MarkerArray.msg"),
    ),
    (
        "nav_msgs/msg/OccupancyGrid",
        include_str!("definitions/nav_msgs__OccupancyGrid.msg"),
    ),
    (
        "nav_msgs/msg/MapMetaData",
        include_str!("definitions/nav_msgs__MapMetaData.msg"),
    ),
    (
        "rosgraph_msgs/msg/Clock",
        include_str!("definitions/rosgraph_msgs__Clock.msg"),
    ),
    (
        "diagnostic_msgs/msg/DiagnosticArray",
        include_str!("definitions/diagnostic_msgs__DiagnosticArray.msg"),
    ),
    (
        "diagnostic_msgs/msg/DiagnosticStatus",
        include_str!("definitions/diagnostic_msgs__DiagnosticStatus.msg"),
    ),
    (
        "diagnostic_msgs/msg/KeyValue",
        include_str!("definitions/diagnostic_msgs__KeyValue.msg"),
    ),
    (
        "floorplan_localizer/msg/ChunkAlignment",
        include_str!("../../../msg/ChunkAlignment.msg"),
    ),
];

/// Field types that are not messages (ROS 2 .msg primitives).
const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64",
    "uint64", "float32", "float64", "string", "wstring",
];

/// The `.msg` text of `ros_name` (`pkg/msg/Type`), if this crate has it.
pub fn definition_text(ros_name: &str) -> Option<&'static str> {
    DEFINITIONS
        .iter()
        .find(|(name, _)| *name == ros_name)
        .map(|(_, text)| *text)
}

/// The message types one definition names in its fields, as `pkg/msg/Type`, in field order.
pub fn dependencies(ros_name: &str, text: &str) -> Result<Vec<String>, DefinitionError> {
    let package = ros_name.split('/').next().unwrap_or_default();
    let mut found = Vec::new();
    for (index, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or_default().trim();
        if line.is_empty() {
            continue;
        }
        let mut tokens = line.split_whitespace();
        let (Some(type_token), Some(_name)) = (tokens.next(), tokens.next()) else {
            return Err(DefinitionError::BadLine {
                type_name: ros_name.to_string(),
                line: index + 1,
                text: line.to_string(),
            });
        };
        let base = base_type(type_token);
        if PRIMITIVES.contains(&base) {
            continue;
        }
        let full = qualify(package, base);
        if !found.contains(&full) {
            found.push(full);
        }
    }
    Ok(found)
}

/// The complete `ros2msg` schema text of `ros_name`, as rosbag2 writes it into MCAP schemas.
pub fn schema_text(ros_name: &str) -> Result<String, DefinitionError> {
    let own = definition_text(ros_name).ok_or_else(|| DefinitionError::UnknownType {
        missing: ros_name.to_string(),
        needed_by: ros_name.to_string(),
    })?;
    let mut order = Vec::new();
    collect_dependencies(ros_name, own, &mut order)?;
    let mut schema = own.trim_end().to_string();
    for dependency in &order {
        let text = definition_text(dependency).unwrap_or_default();
        schema.push('\n');
        schema.push_str(SEPARATOR);
        schema.push_str("\nMSG: ");
        schema.push_str(dependency);
        schema.push('\n');
        schema.push_str(text.trim_end());
    }
    schema.push('\n');
    Ok(schema)
}

/// Depth-first, each type once, in field order (rosbag2's order).
fn collect_dependencies(
    ros_name: &str,
    text: &str,
    order: &mut Vec<String>,
) -> Result<(), DefinitionError> {
    for dependency in dependencies(ros_name, text)? {
        if order.contains(&dependency) {
            continue;
        }
        let dependency_text =
            definition_text(&dependency).ok_or_else(|| DefinitionError::UnknownType {
                missing: dependency.clone(),
                needed_by: ros_name.to_string(),
            })?;
        order.push(dependency.clone());
        collect_dependencies(&dependency, dependency_text, order)?;
    }
    Ok(())
}

/// `geometry_msgs/PoseStamped[<=4]` -> `geometry_msgs/PoseStamped`; `string<=10` -> `string`.
fn base_type(type_token: &str) -> &str {
    let without_array = type_token.split('[').next().unwrap_or(type_token);
    without_array.split("<=").next().unwrap_or(without_array)
}

/// `std_msgs/Header` -> `std_msgs/msg/Header`; a bare `Type` belongs to `package`.
fn qualify(package: &str, base: &str) -> String {
    let parts: Vec<&str> = base.split('/').collect();
    match parts.as_slice() {
        [pkg, name] => format!("{pkg}/msg/{name}"),
        [pkg, "msg", name] => format!("{pkg}/msg/{name}"),
        _ => format!("{package}/msg/{base}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_definition_resolves_all_of_its_dependencies() {
        for (name, _) in DEFINITIONS {
            let schema = schema_text(name).unwrap();
            assert!(schema.ends_with('\n'), "{name}");
        }
    }

    #[test]
    fn names_are_unique_and_qualified() {
        for (i, (name, _)) in DEFINITIONS.iter().enumerate() {
            assert_eq!(name.split('/').nth(1), Some("msg"), "{name}");
            assert!(
                DEFINITIONS[i + 1..].iter().all(|(other, _)| other != name),
                "{name}"
            );
        }
    }

    #[test]
    fn schema_lists_dependencies_depth_first_once() {
        let schema = schema_text("geometry_msgs/msg/PoseWithCovarianceStamped").unwrap();
        let headers: Vec<&str> = schema
            .lines()
            .filter_map(|line| line.strip_prefix("MSG: "))
            .collect();
        assert_eq!(
            headers,
            [
                "std_msgs/msg/Header",
                "builtin_interfaces/msg/Time",
                "geometry_msgs/msg/PoseWithCovariance",
                "geometry_msgs/msg/Pose",
                "geometry_msgs/msg/Point",
                "geometry_msgs/msg/Quaternion",
            ]
        );
        assert!(schema.starts_with("std_msgs/Header header\n"));
        let separators = schema.lines().filter(|line| *line == SEPARATOR).count();
        assert_eq!(separators, headers.len());
        assert_eq!(SEPARATOR.len(), 80);
    }

    #[test]
    fn chunk_alignment_comes_from_the_package_file() {
        let schema = schema_text("floorplan_localizer/msg/ChunkAlignment").unwrap();
        assert!(schema.contains("geometry_msgs/PoseStamped[] view_poses"));
        assert!(schema.contains("MSG: geometry_msgs/msg/PoseStamped\n"));
        assert!(schema.contains("MSG: std_msgs/msg/Header\n"));
    }

    #[test]
    fn unknown_dependency_is_named() {
        let err = collect_dependencies("a/msg/B", "c/D field\n", &mut Vec::new()).unwrap_err();
        assert_eq!(
            err,
            DefinitionError::UnknownType {
                missing: "c/msg/D".into(),
                needed_by: "a/msg/B".into()
            }
        );
        assert!(matches!(
            schema_text("nope/msg/Nope"),
            Err(DefinitionError::UnknownType { .. })
        ));
        assert!(matches!(
            dependencies("a/msg/B", "lonely\n"),
            Err(DefinitionError::BadLine { line: 1, .. })
        ));
    }

    #[test]
    fn array_and_bounded_types_are_stripped() {
        let deps = dependencies(
            "p/msg/T",
            "uint8[] data\nstring<=5 s\nPointField[<=3] f\nfloat64[9] k",
        )
        .unwrap();
        assert_eq!(deps, ["p/msg/PointField"]);
    }
}
