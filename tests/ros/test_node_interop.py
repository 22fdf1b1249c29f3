"""The live node against real ROS 2 peers, inside a loopback-only namespace.

One run of a simulated drive (tests/python/sim_bag.py's three-room world, 15 depth views,
chunks of 5) is shared by the tests below:
- an rclpy (ROS 2 Jazzy, Fast DDS) peer publishes the floorplan latched *before the node
  starts* (the node joins late and must still get it), /clock, CameraInfo, depth and
  ground truth, and subscribes to `floorplan_pose`, `~/density_map`, `/diagnostics`,
  `~/hypotheses` and `/rosout`;
- a Cyclone DDS peer publishes /tf_static and /tf (odom -> base_link per view) and reads
  `~/alignment` (ChunkAlignment), `~/hypotheses` and the node's map -> odom on /tf.
Both depth encodings (16UC1 mm, 32FC1 m with NaN holes) get a run. The node runs with `use_sim_time` (time from the peer's /clock) and the ground-truth matcher.
Checks: poses within 0.1 m / 3 deg of the truth (the replay tests' tolerances), the density
maps equal those of `floorplan_localizer replay` on the same scene written as a bag, a
late-joining subscriber gets the latched pose, rclpy's parameter client gets and sets
parameters, `~/reinitialize_global_localization` (std_srvs/srv/Empty) answers an rclpy client and
stops the map -> odom republish, and an RViz-style /initialpose reaches the engine (its log line
on /rosout). These last tests change the node's state, so they come last.
"""

from __future__ import annotations

import dataclasses
import math
import os
import pathlib
import time

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseWithCovarianceStamped
from rcl_interfaces.msg import Log
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from std_srvs.srv import Empty

import peers
import sim_bag
from conftest import wait_until

NODE = "/floorplan_localizer"
NUM_VIEWS = 15
MAX_VIEWS = 5
CHUNKS = NUM_VIEWS // MAX_VIEWS
POSITION_TOLERANCE_M = 0.1
ANGLE_TOLERANCE_DEG = 3.0
DISCOVERY_TIMEOUT_S = 30.0


@dataclasses.dataclass
class LiveRun:
    scene: peers.Scene
    ros: peers.RosPeer
    cyclone: peers.CyclonePeer
    node: object  # conftest.NodeProcess
    params_file: pathlib.Path

    def spin(self) -> None:
        self.ros.spin(0.01)
        self.cyclone.poll()


def yaw_of(m: np.ndarray) -> float:
    return math.atan2(m[1, 0], m[0, 0])


def angle_deg(a: float, b: float) -> float:
    return abs(math.degrees(math.remainder(a - b, 2 * math.pi)))


def rotation_error_deg(a: np.ndarray, b: np.ndarray) -> float:
    cos = (np.trace(a[:3, :3].T @ b[:3, :3]) - 1.0) / 2.0
    return math.degrees(math.acos(float(np.clip(cos, -1.0, 1.0))))


def drive(run: LiveRun) -> None:
    """Publishes every view: clock, TF (Cyclone), then CameraInfo, depth and ground truth."""
    scene, ros, cyc = run.scene, run.ros, run.cyclone
    for view in scene.views:
        ros.publish_clock(view.stamp_ns)
        cyc.publish_tf([scene.odom_transform(view)])
        time.sleep(0.03)
        ros.info.publish(scene.camera_info_msg(view))
        ros.depth.publish(scene.depth_msg(view))
        ros.truth.publish(scene.truth_msg(view))
        end = time.monotonic() + 0.15
        while time.monotonic() < end:
            run.spin()
    # Time moves on past the last view so that waits on sim time end.
    last = scene.views[-1].stamp_ns
    for k in range(1, 11):
        ros.publish_clock(last + k * scene.config.period_ns)
        run.spin()


@pytest.fixture(scope="module", params=["16UC1", "32FC1"])
def live(tmp_path_factory, request):
    """One live run per depth encoding (millimetres as uint16, metres as float32)."""
    request.getfixturevalue("loopback_only")
    start_node = request.getfixturevalue("start_node_module")
    tmp = tmp_path_factory.mktemp("live")
    scene = peers.Scene.make(num_views=NUM_VIEWS, max_views=MAX_VIEWS,
                             depth_encoding=request.param, tracker=True)
    params_file = tmp / "live.params.yaml"
    params_file.write_text(scene.params_yaml())
    ros = peers.RosPeer()
    cyc = peers.CyclonePeer(int(os.environ["ROS_DOMAIN_ID"]))
    ros.subscribe_outputs(NODE)
    # Latched inputs exist before the node does: it must get them as a late joiner.
    ros.publish_clock(scene.first_stamp)
    ros.floorplan.publish(scene.floorplan_msg())
    cyc.publish_static(scene.first_stamp, scene.static_transforms())
    node = start_node("--params-file", params_file, "-p", "use_sim_time:=true",
                      "-p", "matcher.backend:=ground_truth")
    run = LiveRun(scene, ros, cyc, node, params_file)
    # Both peers matched the node: rclpy's depth and pose endpoints, Cyclone's alignment reader
    # (a chunk published before that match would never reach it).
    discovered = wait_until(
        lambda: ros.depth.get_subscription_count() > 0 and ros.poses_matched() > 0
        and len(cyc.alignment_reader.get_matched_publications()) > 0,
        DISCOVERY_TIMEOUT_S, spin=run.spin)
    assert discovered, f"node not discovered in {DISCOVERY_TIMEOUT_S} s\n{node.log()}"
    assert node.alive(), node.log()
    # The node joined after the floorplan was published: transient local must deliver it.
    got_plan = wait_until(lambda: "floorplan from topic" in node.log(), DISCOVERY_TIMEOUT_S,
                          spin=run.spin)
    assert got_plan, f"the late-joining node never got the latched floorplan\n{node.log()}"
    wait_until(lambda: False, 1.0, spin=run.spin)  # let every reader/writer pair match
    # The robot mode (the tracker) publishes a chunk only once localized: an operator's
    # "2D Pose Estimate" at the true base pose lets the first chunk localize, so every chunk
    # of the drive is published (the node keeps the prior until odometry arrives).
    assert wait_until(lambda: ros.initial_pose.get_subscription_count() >= 1,
                      DISCOVERY_TIMEOUT_S, spin=run.spin), "the node does not read /initialpose"
    first = scene.views[0]
    ros.initial_pose.publish(initial_pose(first.stamp_ns, float(first.map_from_base[0, 3]),
                                          float(first.map_from_base[1, 3]),
                                          yaw_of(first.map_from_base)))
    assert wait_until(lambda: "initial pose kept until odometry arrives" in node.log(),
                      10.0, spin=run.spin), node.log()
    drive(run)
    done = wait_until(lambda: len(cyc.alignments) >= CHUNKS and len(ros.poses.items) >= CHUNKS
                      and len(ros.density.items) >= CHUNKS, 60.0, spin=run.spin)
    assert done, (f"alignments {len(cyc.alignments)}, poses {len(ros.poses.items)}, "
                  f"density maps {len(ros.density.items)}\n{node.log()}")
    wait_until(lambda: False, 1.0, spin=run.spin)  # the trailing /tf and diagnostics
    yield run
    code = node.stop()  # before the next encoding's node starts under the same name
    assert code == 0, f"SIGINT should end the node cleanly, exit {code}\n{node.log()}"
    ros.close()
    cyc.close()


def views_by_stamp(scene: peers.Scene) -> dict[int, sim_bag.View]:
    return {view.stamp_ns: view for view in scene.views}


def test_chunk_alignments_reach_the_cyclone_peer(live):
    alignments = live.cyclone.alignments
    assert [a.chunk_id for a in alignments] == list(range(CHUNKS))
    stamps = [v.stamp_ns for v in live.scene.views]
    for k, a in enumerate(alignments):
        assert a.status == "ok", a.status
        assert a.num_views == MAX_VIEWS
        assert a.header.frame_id == "map"
        chunk = stamps[k * MAX_VIEWS:(k + 1) * MAX_VIEWS]
        assert [peers.stamp_ns(p.header.stamp) for p in a.view_poses] == chunk
        assert peers.stamp_ns(a.header.stamp) == chunk[-1]
        assert a.matcher == "ground_truth" and a.gravity_source == "odom"
        # Robot mode: the chunk is scored on the belief, not aligned alone (no RANSAC); its
        # score is the leading place's probability.
        assert (a.num_inliers, a.num_correspondences) == (0, 0)
        assert a.state == "LOCALIZED" and a.score == a.probability and a.probability >= 0.95
        assert abs(a.scale - 1.0) < 0.02  # known scale: metric depth, resolution given


def test_view_poses_match_the_truth(live):
    truth = views_by_stamp(live.scene)
    for a in live.cyclone.alignments:
        for p in a.view_poses:
            estimate = peers.matrix_from_pose(p.pose.position, p.pose.orientation)
            true = truth[peers.stamp_ns(p.header.stamp)].map_from_optical
            assert np.linalg.norm(estimate[:3, 3] - true[:3, 3]) < POSITION_TOLERANCE_M
            assert rotation_error_deg(estimate, true) < ANGLE_TOLERANCE_DEG


def test_floorplan_pose_reaches_rclpy(live):
    truth = views_by_stamp(live.scene)
    poses = live.ros.poses.snapshot()
    assert len(poses) == CHUNKS
    for pose, alignment in zip(poses, live.cyclone.alignments):
        stamp = peers.stamp_ns(pose.header.stamp)
        assert stamp == peers.stamp_ns(alignment.header.stamp)
        assert pose.header.frame_id == "map"
        estimate = peers.matrix_from_pose(pose.pose.pose.position, pose.pose.pose.orientation)
        true = truth[stamp].map_from_base
        assert np.linalg.norm(estimate[:2, 3] - true[:2, 3]) < POSITION_TOLERANCE_M
        assert angle_deg(yaw_of(estimate), yaw_of(true)) < ANGLE_TOLERANCE_DEG
        cov = np.asarray(pose.pose.covariance).reshape(6, 6)
        assert np.all(np.isfinite(cov)) and np.allclose(cov, cov.T)


def test_map_to_odom_reaches_the_cyclone_peer(live):
    x, y, yaw = live.scene.config.map_from_odom
    ours = [t for msg in live.cyclone.tf_out for t in msg.transforms
            if (t.header.frame_id, t.child_frame_id) == ("map", "odom")]
    assert len(ours) >= CHUNKS
    for t in ours:
        m = peers.matrix_from_pose(t.transform.translation, t.transform.rotation)
        assert math.hypot(m[0, 3] - x, m[1, 3] - y) < POSITION_TOLERANCE_M
        assert angle_deg(yaw_of(m), yaw) < ANGLE_TOLERANCE_DEG


def replay_density_maps(scene: peers.Scene, folder: pathlib.Path) -> list[np.ndarray]:
    """The same scene as a rosbag2 through `floorplan_localizer replay`."""
    import subprocess

    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from conftest import binary_path

    sim = sim_bag.write_bag(folder, "mcap", scene.config)
    out = folder / "out"
    proc = subprocess.run([str(binary_path()), "replay", str(sim.bag), "--params",
                           str(sim.params), "--output", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    maps = []
    with AnyReader([out], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        conns = [c for c in reader.connections if c.topic == f"{NODE}/density_map"]
        for connection, _, data in reader.messages(connections=conns):
            msg = reader.deserialize(data, connection.msgtype)
            maps.append(np.asarray(msg.data, dtype=np.uint8).reshape(msg.height, msg.width))
    return maps


def test_density_maps_equal_the_replay(live, tmp_path):
    images = live.ros.density.snapshot()
    assert len(images) == CHUNKS
    live_maps = []
    for img, a in zip(images, live.cyclone.alignments):
        assert (img.encoding, img.width, img.height, img.step) == ("mono8", 512, 512, 512)
        assert peers.stamp_ns(img.header.stamp) == peers.stamp_ns(a.header.stamp)
        pixels = np.frombuffer(bytes(img.data), dtype=np.uint8).reshape(512, 512)
        assert pixels.min() == 0 and (pixels < 255).sum() > 300
        live_maps.append(pixels)
    replayed = replay_density_maps(live.scene, tmp_path)
    assert len(replayed) == CHUNKS
    for k, (a, b) in enumerate(zip(live_maps, replayed)):
        assert np.array_equal(a, b), f"chunk {k}: {(a != b).sum()} pixels differ"


def test_diagnostics_reach_rclpy(live):
    diagnostics = live.ros.diagnostics.snapshot()
    assert diagnostics, "no /diagnostics"
    summary = [(s.name, int.from_bytes(bytes(s.level), "little") if isinstance(s.level, bytes)
                else s.level, s.message, [(kv.key, kv.value) for kv in s.values])
               for s in diagnostics[-1].status]
    assert any(level == 0 for _, level, _, _ in summary), summary


def test_late_joining_subscriber_gets_the_latched_pose(live):
    late = rclpy.create_node("late_joiner")
    got = peers.Collector()
    try:
        late.create_subscription(PoseWithCovarianceStamped, "floorplan_pose", got, peers.LATCHED)
        assert wait_until(lambda: len(got.items) >= 1, DISCOVERY_TIMEOUT_S,
                          spin=lambda: rclpy.spin_once(late, timeout_sec=0.05))
        wait_until(lambda: False, 0.5, spin=lambda: rclpy.spin_once(late, timeout_sec=0.05))
        assert len(got.items) == 1  # depth 1: only the newest
        newest = live.ros.poses.snapshot()[-1]
        assert got.items[0].header.stamp == newest.header.stamp
        assert got.items[0].pose.pose == newest.pose.pose
    finally:
        late.destroy_node()


def _await(node, future, timeout_s: float = 10.0):
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout_s)
    assert future.done(), "parameter service did not answer"
    return future.result()


def test_parameters_get_and_set_from_rclpy(live):
    caller = rclpy.create_node("param_caller")
    try:
        client = AsyncParameterClient(caller, NODE)
        assert client.wait_for_services(timeout_sec=DISCOVERY_TIMEOUT_S), "no parameter services"
        names = _await(caller, client.list_parameters()).result.names
        for name in ("chunk.max_views", "random_seed", "use_sim_time", "matcher.backend"):
            assert name in names, names
        values = _await(caller, client.get_parameters(["chunk.max_views", "matcher.backend"]))
        assert values.values[0].integer_value == MAX_VIEWS
        assert values.values[1].string_value == "ground_truth"
        # A parameter the engine applies per chunk: accepted, then read back.
        ok = _await(caller, client.set_parameters([Parameter("alignment.min_inliers", value=12)]))
        assert ok.results[0].successful, ok.results[0].reason
        after = _await(caller, client.get_parameters(["alignment.min_inliers"]))
        assert after.values[0].integer_value == 12
        # An invalid value (gamma must be > 0) is refused and the old one kept.
        bad = _await(caller, client.set_parameters([Parameter("density.gamma", value=-1.0)]))
        assert not bad.results[0].successful
        kept = _await(caller, client.get_parameters(["density.gamma"]))
        assert kept.values[0].double_value == 0.5
        # Structure parameters need a restart: refused with the reason, value unchanged.
        fixed = _await(caller, client.set_parameters([Parameter("chunk.max_views", value=7)]))
        assert not fixed.results[0].successful
        assert "read-only" in fixed.results[0].reason
        same = _await(caller, client.get_parameters(["chunk.max_views"]))
        assert same.values[0].integer_value == MAX_VIEWS
    finally:
        caller.destroy_node()
    assert live.node.alive(), live.node.log()


def test_initial_pose_localized_the_first_chunk(live):
    """The fixture's /initialpose reached the tracker: chunk 0 is LOCALIZED and published,
    which one chunk alone never is."""
    a = live.cyclone.alignments[0]
    assert (a.status, a.state) == ("ok", "LOCALIZED"), (a.status, a.state)
    assert a.probability >= 0.9 and a.num_hypotheses >= 1
    assert "accepted as a prior of the tracker" in live.node.log(), live.node.log()


def test_hypotheses_reach_rclpy_and_cyclone_per_chunk(live):
    """One geometry_msgs/PoseArray per chunk on ~/hypotheses, in the map frame, best first:
    the best is the true base pose at the chunk's newest view."""
    truth = views_by_stamp(live.scene)
    assert wait_until(lambda: len(live.ros.hypotheses.items) >= CHUNKS
                      and len(live.cyclone.hypotheses) >= CHUNKS, 10.0, spin=live.spin)
    rclpy_msgs = live.ros.hypotheses.snapshot()
    for msgs in (rclpy_msgs, live.cyclone.hypotheses):
        assert len(msgs) == CHUNKS
        for msg in msgs:
            assert msg.header.frame_id == "map" and len(msg.poses) >= 1
            best = peers.matrix_from_pose(msg.poses[0].position, msg.poses[0].orientation)
            true = truth[peers.stamp_ns(msg.header.stamp)].map_from_base
            assert np.linalg.norm(best[:2, 3] - true[:2, 3]) < POSITION_TOLERANCE_M


def test_hypothesis_markers_draw_each_hypothesis_with_its_mass(live):
    """visualization_msgs/MarkerArray on ~/hypotheses_markers, read by rclpy's own type: one
    per chunk, DELETEALL first, then an arrow at each ~/hypotheses pose (same order) and its
    mass as text; the leader's arrow is the longest and its text the chunk's probability."""
    assert wait_until(lambda: len(live.ros.markers.items) >= CHUNKS
                      and len(live.ros.hypotheses.items) >= CHUNKS, 10.0, spin=live.spin)
    by_stamp = {peers.stamp_ns(h.header.stamp): h for h in live.ros.hypotheses.snapshot()}
    probabilities = {peers.stamp_ns(a.header.stamp): a.probability
                     for a in live.cyclone.alignments}
    markers = live.ros.markers.snapshot()
    assert len(markers) == CHUNKS
    for array in markers:
        stamp = peers.stamp_ns(array.markers[0].header.stamp)
        poses = by_stamp[stamp].poses
        assert array.markers[0].action == 3  # DELETEALL
        arrows, texts = array.markers[1::2], array.markers[2::2]
        assert len(arrows) == len(texts) == len(poses) >= 1
        for arrow, text, pose in zip(arrows, texts, poses):
            assert (arrow.type, text.type) == (0, 9)  # ARROW, TEXT_VIEW_FACING
            assert arrow.header.frame_id == "map"
            assert (arrow.pose.position.x, arrow.pose.position.y) == (pose.position.x,
                                                                       pose.position.y)
            assert text.text.endswith("%")
        assert arrows[0].scale.x == max(a.scale.x for a in arrows)
        leader = probabilities.get(stamp)
        if leader is not None:
            assert texts[0].text == f"{100 * leader:.0f}%"


def test_hypotheses_publisher_is_matched_by_rclpy_and_cyclone(live):
    """The node offers geometry_msgs/PoseArray on ~/hypotheses and both peers' readers match
    it (type and QoS)."""
    topic = f"{NODE}/hypotheses"
    pubs = live.ros.node.get_publishers_info_by_topic(topic)
    ours = [p for p in pubs if p.node_name == "floorplan_localizer"]
    assert [p.topic_type for p in ours] == ["geometry_msgs/msg/PoseArray"], pubs
    assert live.ros.node.count_publishers(topic) >= 1
    # Cyclone's reader matched the node's writer (an incompatible type or QoS would not).
    assert wait_until(lambda: len(live.cyclone.hypotheses_reader.get_matched_publications()) >= 1,
                      DISCOVERY_TIMEOUT_S, spin=live.spin)


def map_odom_stamps(run: LiveRun) -> list[int]:
    return [peers.stamp_ns(t.header.stamp) for msg in run.cyclone.tf_out for t in msg.transforms
            if (t.header.frame_id, t.child_frame_id) == ("map", "odom")]


def depth_images_seen(run: LiveRun) -> int:
    """The engine's `depth_images` count in the newest /diagnostics."""
    for array in reversed(run.ros.diagnostics.snapshot()):
        for status in array.status:
            for kv in status.values:
                if kv.key == "depth_images":
                    return int(kv.value)
    return -1


def publish_depth_at(run: LiveRun, stamp: int) -> None:
    """One more depth image (the last view's pixels) stamped `stamp`, until the engine counted
    it (best effort may lose one)."""
    seen = depth_images_seen(run)
    view = run.scene.views[-1]
    msg = peers.depth_image(stamp, view.depth_m, run.scene.config.depth_encoding)
    for _ in range(5):
        run.ros.publish_clock(stamp)
        run.ros.depth.publish(msg)
        if wait_until(lambda: depth_images_seen(run) > seen, 3.0, spin=run.spin):
            return
    pytest.fail(f"the depth image at {stamp} never reached the engine\n{run.node.log()}")


def test_reinitialize_global_localization_answers_and_stops_the_map_odom_republish(live):
    run = live
    period = run.scene.config.period_ns
    later = run.scene.views[-1].stamp_ns + 20 * period
    # Baseline: a newer sensor stamp makes the node republish the latest map -> odom.
    before = max(map_odom_stamps(run))
    publish_depth_at(run, later)
    assert wait_until(lambda: max(map_odom_stamps(run)) > before, 5.0, spin=run.spin), (
        f"no map -> odom republish after a newer depth stamp\n{run.node.log()}")

    client = run.ros.node.create_client(Empty, f"{NODE}/reinitialize_global_localization")
    try:
        assert client.wait_for_service(timeout_sec=DISCOVERY_TIMEOUT_S), "service not offered"
        assert client.service_is_ready()
        future = client.call_async(Empty.Request())
        rclpy.spin_until_future_complete(run.ros.node, future, timeout_sec=10.0)
        assert future.done(), f"no response\n{run.node.log()}"
        assert isinstance(future.result(), Empty.Response)
        # A second call is answered too (the server keeps serving).
        again = client.call_async(Empty.Request())
        rclpy.spin_until_future_complete(run.ros.node, again, timeout_sec=10.0)
        assert again.done() and isinstance(again.result(), Empty.Response)
    finally:
        run.ros.node.destroy_client(client)
    assert "global localization reinitialized" in run.node.log(), run.node.log()

    # The response comes after the worker forgot map -> odom: newer sensor stamps no longer
    # republish it (the timer runs at tf_publish_rate 10 Hz).
    after = max(map_odom_stamps(run))
    publish_depth_at(run, later + 20 * period)
    wait_until(lambda: False, 1.0, spin=run.spin)
    assert max(map_odom_stamps(run)) == after, (
        f"map -> odom republished after reinitialization\n{run.node.log()}")
    assert run.node.alive(), run.node.log()


def initial_pose(stamp: int, x: float, y: float, yaw: float) -> PoseWithCovarianceStamped:
    msg = PoseWithCovarianceStamped()
    msg.header.stamp = peers.ros_time(stamp)
    msg.header.frame_id = "map"
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    cov = [0.0] * 36
    cov[0] = cov[7] = 0.25
    cov[35] = 0.07
    msg.pose.covariance = cov
    return msg


def test_initial_pose_from_rclpy_reaches_the_engine(live):
    """An RViz "2D Pose Estimate": reliable, volatile /initialpose; the engine's line about it
    is on the node's log and on /rosout (INFO)."""
    run = live
    assert wait_until(lambda: run.ros.initial_pose.get_subscription_count() >= 1,
                      DISCOVERY_TIMEOUT_S, spin=run.spin), "the node does not read /initialpose"
    subs = run.ros.node.get_subscriptions_info_by_topic("/initialpose")
    ours = [s for s in subs if s.node_name == "floorplan_localizer"]
    assert [s.topic_type for s in ours] == ["geometry_msgs/msg/PoseWithCovarianceStamped"], subs

    def logged() -> list:
        return [m for m in run.ros.rosout.snapshot()
                if m.name.endswith("floorplan_localizer") and "initial pose" in m.msg.lower()]

    before = len(logged())
    x, y, yaw = (float(v) for v in run.scene.config.map_from_odom)
    run.ros.initial_pose.publish(initial_pose(run.scene.views[-1].stamp_ns, x, y, yaw))
    assert wait_until(lambda: len(logged()) > before, 10.0, spin=run.spin), (
        [m.msg for m in run.ros.rosout.snapshot()][-20:], run.node.log())
    assert "initial pose" in run.node.log().lower()
    level = logged()[-1].level
    level = int.from_bytes(level, "little") if isinstance(level, bytes) else int(level)
    assert level == Log.INFO, level
    assert run.node.alive(), run.node.log()
