"""The Cyclone IDL types of dds_types.py against the CDR that rclpy's own type support writes
for the same ROS 2 types (geometry_msgs/PoseArray of ~/hypotheses, std_srvs/srv/Empty of
~/reinitialize_global_localization). No DDS here: serialization only."""

from __future__ import annotations

from geometry_msgs.msg import Pose, PoseArray
from rclpy.serialization import deserialize_message, serialize_message
from std_srvs.srv import Empty

import conftest  # noqa: F401  (puts tests/ros on sys.path)
import dds_types as dt


def test_pose_array_matches_rclpy_both_ways():
    msg = PoseArray()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1_700_000_000, 123_456_789
    msg.header.frame_id = "map"
    for k in range(3):
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = 1.5 * k, -2.0 + k, 0.0
        pose.orientation.z, pose.orientation.w = 0.6, 0.8
        msg.poses.append(pose)
    ours = dt.PoseArray_.deserialize(serialize_message(msg))
    assert ours.header.frame_id == "map"
    assert (ours.header.stamp.sec, ours.header.stamp.nanosec) == (1_700_000_000, 123_456_789)
    assert [(p.position.x, p.position.y, p.orientation.z, p.orientation.w) for p in ours.poses] \
        == [(1.5 * k, -2.0 + k, 0.6, 0.8) for k in range(3)]
    back = deserialize_message(ours.serialize(), PoseArray)
    assert back == msg


def test_empty_service_types_are_rclpys_one_byte_structs():
    for ours, theirs in ((dt.Empty_Request_(), Empty.Request()),
                         (dt.Empty_Response_(), Empty.Response())):
        # Encapsulation header + one uint8; rclpy pads its buffer to 8 bytes.
        assert ours.serialize() == b"\x00\x01\x00\x00\x00"
        assert serialize_message(theirs)[:5] == ours.serialize()
        assert type(ours).deserialize(serialize_message(theirs)) == ours
        assert deserialize_message(ours.serialize(), type(theirs)) == theirs
    assert dt.Empty_Request_.__idl_typename__ == "std_srvs::srv::dds_::Empty_Request_"
    assert dt.Empty_Response_.__idl_typename__ == "std_srvs::srv::dds_::Empty_Response_"
