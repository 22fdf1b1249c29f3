"""Cyclone DDS IDL types for the ROS 2 messages the Cyclone peer speaks (tests/ros).

Why: tf2_msgs has no PyPI wheel, so /tf and /tf_static reach the node from a Cyclone DDS peer,
and ChunkAlignment (our own type, no wheel either) is read the same way; ~/hypotheses
(geometry_msgs/PoseArray) too. std_srvs/srv/Empty is here as rosidl maps a service: one request
and one response struct, `pkg::srv::dds_::Type_Request_` / `_Response_`, on the topics
`rq/<name>Request` and `rr/<name>Reply`; an empty IDL struct is not allowed, so each holds one
`uint8 structure_needs_at_least_one_member`. ROS 2 maps
`pkg/msg/Type` to the DDS type `pkg::msg::dds_::Type_` and topic `name` to `rt/name`
(method.md §5; ROS 2 design "Topic and Service name mapping to DDS"); fields keep the .msg order, so
these dataclasses are CDR-compatible with rclpy and the node. test_interface_package.py checks
ChunkAlignment_ against msg/ChunkAlignment.msg as parsed by the real rosidl_adapter.
"""


from dataclasses import dataclass, field

import cyclonedds.idl.annotations as annotate
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float64, int32, sequence, uint8, uint32


@dataclass
@annotate.final
class Time_(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
@annotate.final
class Header_(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time_ = field(default_factory=Time_)
    frame_id: str = ""


@dataclass
@annotate.final
class Vector3_(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
@annotate.final
class Point_(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
@annotate.final
class Quaternion_(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
@annotate.final
class Transform_(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
    translation: Vector3_ = field(default_factory=Vector3_)
    rotation: Quaternion_ = field(default_factory=Quaternion_)


@dataclass
@annotate.final
class TransformStamped_(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
    header: Header_ = field(default_factory=Header_)
    child_frame_id: str = ""
    transform: Transform_ = field(default_factory=Transform_)


@dataclass
@annotate.final
class TFMessage_(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
    transforms: sequence[TransformStamped_] = field(default_factory=list)


@dataclass
@annotate.final
class Pose_(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point_ = field(default_factory=Point_)
    orientation: Quaternion_ = field(default_factory=Quaternion_)


@dataclass
@annotate.final
class PoseStamped_(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header_ = field(default_factory=Header_)
    pose: Pose_ = field(default_factory=Pose_)


@dataclass
@annotate.final
class PoseArray_(IdlStruct, typename="geometry_msgs::msg::dds_::PoseArray_"):
    header: Header_ = field(default_factory=Header_)
    poses: sequence[Pose_] = field(default_factory=list)


@dataclass
@annotate.final
class Empty_Request_(IdlStruct, typename="std_srvs::srv::dds_::Empty_Request_"):
    structure_needs_at_least_one_member: uint8 = 0


@dataclass
@annotate.final
class Empty_Response_(IdlStruct, typename="std_srvs::srv::dds_::Empty_Response_"):
    structure_needs_at_least_one_member: uint8 = 0


@dataclass
@annotate.final
class ChunkAlignment_(IdlStruct, typename="floorplan_localizer::msg::dds_::ChunkAlignment_"):
    header: Header_ = field(default_factory=Header_)
    chunk_id: uint32 = 0
    num_views: uint32 = 0
    status: str = ""
    scale: float64 = 0.0
    yaw: float64 = 0.0
    tx: float64 = 0.0
    ty: float64 = 0.0
    score: float64 = 0.0
    num_inliers: uint32 = 0
    num_correspondences: uint32 = 0
    matcher: str = ""
    gravity_source: str = ""
    view_poses: sequence[PoseStamped_] = field(default_factory=list)
    state: str = ""
    probability: float64 = 0.0
    num_hypotheses: uint32 = 0


# (.msg field type, name) of ChunkAlignment_ as the rosidl parser spells them.
CHUNK_ALIGNMENT_FIELDS = [
    ("std_msgs/Header", "header"), ("uint32", "chunk_id"), ("uint32", "num_views"),
    ("string", "status"), ("float64", "scale"), ("float64", "yaw"), ("float64", "tx"),
    ("float64", "ty"), ("float64", "score"), ("uint32", "num_inliers"),
    ("uint32", "num_correspondences"), ("string", "matcher"), ("string", "gravity_source"),
    ("geometry_msgs/PoseStamped[]", "view_poses"), ("string", "state"),
    ("float64", "probability"), ("uint32", "num_hypotheses"),
]
