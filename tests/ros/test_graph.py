"""What `ros2 node list` / `ros2 topic list -t` / `ros2 service list -t` show of the node, read from
the ROS graph by rclpy (the ros_discovery_info and endpoint discovery rclpy's CLI uses), with
`-r __ns:=` and `-r __node:=` remaps and an input remap applied (method.md §3, 3.4)."""

from __future__ import annotations

import rclpy

from conftest import wait_until
from peers import RosPeer

EXPECTED_TOPICS = {
    "/robot1/floorplan_pose": "geometry_msgs/msg/PoseWithCovarianceStamped",
    "/robot1/loc/alignment": "floorplan_localizer/msg/ChunkAlignment",
    "/robot1/loc/density_map": "sensor_msgs/msg/Image",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "/robot1/loc/hypotheses": "geometry_msgs/msg/PoseArray",
    "/robot1/loc/overlay": "sensor_msgs/msg/Image",  # publish.overlay
    "/robot1/loc/hypotheses_markers": "visualization_msgs/msg/MarkerArray",
    "/robot1/loc/transition_event": "lifecycle_msgs/msg/TransitionEvent",
    "/robot1/map": "nav_msgs/msg/OccupancyGrid",  # relative, as map_server's
    "/initialpose": "geometry_msgs/msg/PoseWithCovarianceStamped",  # absolute by default
    "/robot1/rgbd/depth": "sensor_msgs/msg/Image",  # remapped input
    "/robot1/floorplan": "sensor_msgs/msg/Image",
}
EXPECTED_SERVICES = {
    "/robot1/loc/reinitialize_global_localization": "std_srvs/srv/Empty",
    "/robot1/loc/get_parameters": "rcl_interfaces/srv/GetParameters",
    "/robot1/loc/describe_parameters": "rcl_interfaces/srv/DescribeParameters",
    "/robot1/loc/set_parameters_atomically": "rcl_interfaces/srv/SetParametersAtomically",
    "/robot1/loc/change_state": "lifecycle_msgs/srv/ChangeState",
    "/robot1/loc/get_state": "lifecycle_msgs/srv/GetState",
    "/robot1/loc/get_available_states": "lifecycle_msgs/srv/GetAvailableStates",
    "/robot1/loc/get_available_transitions": "lifecycle_msgs/srv/GetAvailableTransitions",
    "/robot1/loc/get_transition_graph": "lifecycle_msgs/srv/GetAvailableTransitions",
}


def test_remapped_node_appears_in_the_ros_graph(start_node):
    peer = RosPeer("graph_peer")
    try:
        node = start_node("-r", "__ns:=/robot1", "-r", "__node:=loc",
                          "-r", "camera/depth/image_raw:=rgbd/depth",
                          "-p", "matcher.backend:=ground_truth", "-p", "use_sim_time:=true",
                          "-p", "publish.overlay:=true")

        def topics() -> dict[str, list[str]]:
            return dict(peer.node.get_topic_names_and_types())

        def services() -> dict[str, list[str]]:
            return dict(peer.node.get_service_names_and_types())

        def seen() -> bool:
            names = peer.node.get_node_names_and_namespaces()
            have, served = topics(), services()
            return (("loc", "/robot1") in names and all(t in have for t in EXPECTED_TOPICS)
                    and all(s in served for s in EXPECTED_SERVICES))

        assert wait_until(seen, 30.0, spin=lambda: peer.spin(0.05)), (
            peer.node.get_node_names_and_namespaces(), sorted(topics()), sorted(services()),
            node.log())
        have = topics()
        for name, msgtype in EXPECTED_TOPICS.items():
            assert msgtype in have[name], (name, have[name])
        served = services()
        for name, srvtype in EXPECTED_SERVICES.items():
            assert served[name] == [srvtype], (name, served[name])
        # The default depth name is remapped away: no subscription of the node there.
        subs = peer.node.get_subscriptions_info_by_topic("/camera/depth/image_raw")
        assert not [s for s in subs if s.node_name == "loc"], subs
        # With use_sim_time, /clock is read as rosgraph_msgs/Clock (method.md §5: ros2-client's own
        # clock reader uses builtin_interfaces/Time and cannot match a real /clock).
        clock = {s.topic_type for s in peer.node.get_subscriptions_info_by_topic("/clock")}
        assert "rosgraph_msgs/msg/Clock" in clock, clock
        # `ros2 topic info -v` names the node behind its endpoints.
        # The node's entities are announced on ros_discovery_info as configure makes them,
        # which may reach the peer a moment after the endpoints themselves.
        def owners():
            pubs = peer.node.get_publishers_info_by_topic("/robot1/loc/alignment")
            return [(s.node_name, s.node_namespace) for s in pubs]
        assert wait_until(lambda: owners() == [("loc", "/robot1")], 10.0,
                          spin=lambda: peer.spin(0.05)), owners()
        assert node.alive(), node.log()
    finally:
        peer.close()
