"""The ROS 2 package as colcon installs it (scripts/build_ros_package.sh, run by
scripts/test_dds.sh before it enters the loopback-only namespace, with the install prefix's
setup.sh sourced), used the way a ROS user does:
- the install layout, found through ament_index_python: the package in the ament index, the
  executable at lib/floorplan_localizer/floorplan_localizer (what `ros2 run` starts), launch
  files and params files under share/floorplan_localizer/, the C and C++ headers, the Python
  module and typesupport libraries rosidl generated for ChunkAlignment;
- the generated Python type has the fields of msg/ChunkAlignment.msg;
- the installed executable, started from its ament prefix, drives a simulated robot
  (test_node_interop's scene, 16UC1 depth): an rclpy subscriber with the GENERATED
  `floorplan_localizer.msg.ChunkAlignment` reads every chunk on `~/alignment`, and the stock
  geometry_msgs type reads `floorplan_pose`; both agree with the truth, and with what the Cyclone
  peer decodes with tests/ros/dds_types.py; with `publish.overlay:=true` the stock
  sensor_msgs type reads one rgb8 `~/overlay` per chunk, the floorplan's size, with the
  density drawn in its colour and the cameras on their true pixels."""

from __future__ import annotations

import os
import pathlib
import stat

import numpy as np
import pytest
import rclpy
from ament_index_python.packages import (
    PackageNotFoundError,
    get_package_prefix,
    get_package_share_directory,
)
from ament_index_python.resources import get_resource

from sensor_msgs.msg import Image

import peers
from conftest import NodeProcess, wait_until
from dds_env import DDS_ENV
from dds_types import CHUNK_ALIGNMENT_FIELDS
from test_node_interop import (
    DISCOVERY_TIMEOUT_S,
    LiveRun,
    drive,
    initial_pose,
    rotation_error_deg,
    views_by_stamp,
    yaw_of,
)

PACKAGE = "floorplan_localizer"
REPO = pathlib.Path(__file__).resolve().parents[2]
NODE = "/floorplan_localizer"
NUM_VIEWS = 15
MAX_VIEWS = 5
CHUNKS = NUM_VIEWS // MAX_VIEWS


def prefix() -> pathlib.Path:
    try:
        return pathlib.Path(get_package_prefix(PACKAGE))
    except (PackageNotFoundError, EnvironmentError) as e:
        pytest.fail(f"{PACKAGE} is not in AMENT_PREFIX_PATH ({e}): build it with "
                    "scripts/build_ros_package.sh and source its setup.sh (scripts/test_dds.sh "
                    "does both)", pytrace=False)


def executable() -> pathlib.Path:
    return prefix() / "lib" / PACKAGE / PACKAGE


def test_the_ament_index_holds_the_package_and_its_interfaces():
    content, path = get_resource("packages", PACKAGE)
    assert pathlib.Path(path) == prefix()
    interfaces, _ = get_resource("rosidl_interfaces", PACKAGE)
    assert "msg/ChunkAlignment.msg" in interfaces.split()
    assert "msg/ChunkAlignment.idl" in interfaces.split()
    # Installed by ament_cmake from the root's package.xml.
    share = pathlib.Path(get_package_share_directory(PACKAGE))
    assert (share / "package.xml").read_text() == (REPO / "package.xml").read_text()


def test_the_executable_is_where_ros2_run_looks():
    exe = executable()
    assert exe.is_file()
    assert exe.stat().st_mode & stat.S_IXUSR
    # Not a launcher script: the cargo-built node itself.
    assert exe.read_bytes()[:4] == b"\x7fELF"


def test_launch_and_params_files_are_in_the_share_directory():
    share = pathlib.Path(get_package_share_directory(PACKAGE))
    for name in ["floorplan_localizer.launch.py", "floorplan_localizer.launch.xml",
                 "floorplan_localizer_bag.launch.xml", "floorplan_localizer_nav2.launch.xml",
                 "floorplan_localizer.rviz"]:
        installed = share / "launch" / name
        assert installed.read_text() == (REPO / "launch_examples" / name).read_text(), name
    # The path-based launch files (no colcon) are not installed.
    assert not list((share / "launch").glob("*_path.launch.*"))
    for source in sorted((REPO / "config").glob("*.yaml")) + sorted(
            (REPO / "launch_examples").glob("*.yaml")):
        installed = share / "config" / source.name
        assert installed.read_text() == source.read_text(), source.name


def test_generated_c_cpp_and_python_interfaces_are_installed():
    root = prefix()
    include = root / "include" / PACKAGE / PACKAGE / "msg"
    assert (include / "chunk_alignment.h").is_file()
    assert (include / "chunk_alignment.hpp").is_file()
    for kind in ["rosidl_generator_c", "rosidl_typesupport_c", "rosidl_typesupport_cpp",
                 "rosidl_typesupport_fastrtps_c", "rosidl_typesupport_introspection_c",
                 "rosidl_generator_py"]:
        assert (root / "lib" / f"lib{PACKAGE}__{kind}.so").is_file(), kind
    import floorplan_localizer.msg

    module = pathlib.Path(floorplan_localizer.msg.__file__).resolve()
    assert module.is_relative_to(root.resolve()), module
    python = module.parent.parent
    assert list(python.glob(f"{PACKAGE}_s__rosidl_typesupport_c*.so")), python


def test_the_generated_python_type_has_the_msg_fields():
    from floorplan_localizer.msg import ChunkAlignment

    fields = ChunkAlignment.get_fields_and_field_types()
    # rosidl's Python names: `double` for float64, `sequence<geometry_msgs/PoseStamped>` for
    # `PoseStamped[]`; the order is the .msg's.
    expected = {}
    for type_name, name in CHUNK_ALIGNMENT_FIELDS:
        if type_name.endswith("[]"):
            type_name = f"sequence<{type_name[:-2]}>"
        expected[name] = {"float64": "double"}.get(type_name, type_name)
    assert list(fields.items()) == list(expected.items())
    msg = ChunkAlignment(chunk_id=3, status="ok")
    assert (msg.chunk_id, msg.status, list(msg.view_poses)) == (3, "ok", [])


@pytest.fixture(scope="module")
def installed_run(loopback_only, tmp_path_factory):
    """The installed executable drives test_node_interop's scene (16UC1 depth); rclpy reads
    `~/alignment` with the generated type."""
    from floorplan_localizer.msg import ChunkAlignment

    tmp = tmp_path_factory.mktemp("installed")
    scene = peers.Scene.make(num_views=NUM_VIEWS, max_views=MAX_VIEWS, depth_encoding="16UC1",
                             tracker=True)
    params_file = tmp / "live.params.yaml"
    params_file.write_text(scene.params_yaml())
    ros = peers.RosPeer("installed_peer")
    cyc = peers.CyclonePeer(int(os.environ["ROS_DOMAIN_ID"]))
    ros.subscribe_outputs(NODE)
    alignments = peers.Collector()
    overlays = peers.Collector()
    ros.subscriptions.append(ros.node.create_subscription(
        ChunkAlignment, f"{NODE}/alignment", alignments, peers.qos(True, False, 1000)))
    ros.subscriptions.append(ros.node.create_subscription(
        Image, f"{NODE}/overlay", overlays, peers.qos(True, False, 50)))
    ros.publish_clock(scene.first_stamp)
    ros.floorplan.publish(scene.floorplan_msg())
    cyc.publish_static(scene.first_stamp, scene.static_transforms())
    env = {**os.environ, **DDS_ENV, "RUST_BACKTRACE": "1"}
    node = NodeProcess([str(executable()), "--ros-args", "--params-file", str(params_file),
                        "-p", "use_sim_time:=true", "-p", "matcher.backend:=ground_truth",
                        "-p", "publish.overlay:=true", "-p", "publish.walls:=true"],
                       tmp / "node.log", env)
    run = LiveRun(scene, ros, cyc, node, params_file)
    try:
        discovered = wait_until(
            lambda: ros.depth.get_subscription_count() > 0 and ros.poses_matched() > 0
            and ros.node.count_publishers(f"{NODE}/alignment") > 0
            and ros.node.count_publishers(f"{NODE}/overlay") > 0
            and len(cyc.alignment_reader.get_matched_publications()) > 0,
            DISCOVERY_TIMEOUT_S, spin=run.spin)
        assert discovered, f"installed node not discovered\n{node.log()}"
        assert wait_until(lambda: "floorplan from topic" in node.log(), DISCOVERY_TIMEOUT_S,
                          spin=run.spin), node.log()
        wait_until(lambda: False, 1.0, spin=run.spin)
        assert wait_until(lambda: ros.initial_pose.get_subscription_count() >= 1,
                          DISCOVERY_TIMEOUT_S, spin=run.spin), node.log()
        first = scene.views[0]
        ros.initial_pose.publish(initial_pose(first.stamp_ns, float(first.map_from_base[0, 3]),
                                              float(first.map_from_base[1, 3]),
                                              yaw_of(first.map_from_base)))
        assert wait_until(lambda: "initial pose kept until odometry arrives" in node.log(),
                          10.0, spin=run.spin), node.log()
        drive(run)
        done = wait_until(lambda: len(alignments.items) >= CHUNKS
                          and len(cyc.alignments) >= CHUNKS
                          and len(ros.poses.items) >= CHUNKS
                          and len(overlays.items) >= CHUNKS, 60.0, spin=run.spin)
        assert done, (f"rclpy alignments {len(alignments.items)}, cyclone "
                      f"{len(cyc.alignments)}, poses {len(ros.poses.items)}, overlays "
                      f"{len(overlays.items)}\n{node.log()}")
        run.overlays = overlays.snapshot()  # type: ignore[attr-defined]
        # ~/walls is latched: a subscriber that joins after the drive still gets the mask.
        walls = peers.Collector()
        ros.subscriptions.append(ros.node.create_subscription(
            Image, f"{NODE}/walls", walls, peers.LATCHED))
        assert wait_until(lambda: len(walls.items) >= 1, DISCOVERY_TIMEOUT_S, spin=run.spin), (
            f"no ~/walls for a late subscriber\n{node.log()}")
        wait_until(lambda: False, 1.0, spin=run.spin)
        run.walls = walls.snapshot()  # type: ignore[attr-defined]
        yield run, alignments.snapshot()
        code = node.stop()
        assert code == 0, f"SIGINT should end the node cleanly, exit {code}\n{node.log()}"
    finally:
        if node.alive():
            node.stop()
        print(f"--- installed node ---\n{node.log()[-4000:]}")
        ros.close()
        cyc.close()


def test_rclpy_reads_every_chunk_with_the_generated_type(installed_run):
    run, alignments = installed_run
    from floorplan_localizer.msg import ChunkAlignment

    assert all(isinstance(a, ChunkAlignment) for a in alignments)
    assert [a.chunk_id for a in alignments] == list(range(CHUNKS))
    truth = views_by_stamp(run.scene)
    stamps = [v.stamp_ns for v in run.scene.views]
    for k, a in enumerate(alignments):
        assert a.status == "ok", a.status
        assert a.num_views == MAX_VIEWS and a.header.frame_id == "map"
        assert a.matcher == "ground_truth" and a.gravity_source == "odom"
        assert a.state == "LOCALIZED" and 0.0 < a.probability <= 1.0
        chunk = stamps[k * MAX_VIEWS:(k + 1) * MAX_VIEWS]
        assert [peers.stamp_ns(p.header.stamp) for p in a.view_poses] == chunk
        for p in a.view_poses:
            estimate = peers.matrix_from_pose(p.pose.position, p.pose.orientation)
            true = truth[peers.stamp_ns(p.header.stamp)].map_from_optical
            assert np.linalg.norm(estimate[:3, 3] - true[:3, 3]) < 0.1
            assert rotation_error_deg(estimate, true) < 3.0


def test_generated_and_hand_written_types_decode_the_same_chunks(installed_run):
    run, alignments = installed_run
    for ours, generated in zip(run.cyclone.alignments, alignments, strict=True):
        assert ours.chunk_id == generated.chunk_id and ours.status == generated.status
        assert (ours.scale, ours.yaw, ours.tx, ours.ty, ours.score) == (
            generated.scale, generated.yaw, generated.tx, generated.ty, generated.score)
        assert (ours.num_inliers, ours.num_correspondences, ours.num_hypotheses) == (
            generated.num_inliers, generated.num_correspondences, generated.num_hypotheses)
        assert [p.pose.position.x for p in ours.view_poses] == [
            p.pose.position.x for p in generated.view_poses]


def test_floorplan_pose_reaches_rclpy_with_the_stock_type(installed_run):
    run, alignments = installed_run
    from geometry_msgs.msg import PoseWithCovarianceStamped

    truth = views_by_stamp(run.scene)
    poses = run.ros.poses.snapshot()
    assert len(poses) == CHUNKS
    for pose, alignment in zip(poses, alignments, strict=True):
        assert isinstance(pose, PoseWithCovarianceStamped)
        stamp = peers.stamp_ns(pose.header.stamp)
        assert stamp == peers.stamp_ns(alignment.header.stamp)
        estimate = peers.matrix_from_pose(pose.pose.pose.position, pose.pose.pose.orientation)
        true = truth[stamp].map_from_base
        assert np.linalg.norm(estimate[:2, 3] - true[:2, 3]) < 0.1
    assert rclpy.ok()


def test_overlay_reaches_rclpy_with_the_stock_image_type(installed_run):
    run, alignments = installed_run
    overlays = run.overlays
    assert len(overlays) == CHUNKS
    plan = run.scene.plan
    height, width = plan.image.shape[:2]
    truth = views_by_stamp(run.scene)
    for overlay, alignment in zip(overlays, alignments, strict=True):
        assert overlay.encoding == "rgb8"
        assert (overlay.height, overlay.width, overlay.step) == (height, width, 3 * width)
        assert peers.stamp_ns(overlay.header.stamp) == peers.stamp_ns(alignment.header.stamp)
        pixels = np.frombuffer(bytes(overlay.data), np.uint8).reshape(height, width, 3)
        # The density colour (crimson, crates/report/src/overlay.rs, alpha >= 0.55 over the lightened
        # plan) covers the chunk's walls: red well above green and blue.
        rgb = pixels.astype(int)
        crimson = (rgb[..., 0] - rgb[..., 1] > 100) & (rgb[..., 0] - rgb[..., 2] > 80)
        assert crimson.sum() > 100, crimson.sum()
        # Each camera is a blue dot (crates/report/src/overlay.rs) within 3 px of its true plan pixel.
        blue = np.all(pixels == [0, 90, 255], axis=-1)
        for pose in alignment.view_poses:
            view = truth[peers.stamp_ns(pose.header.stamp)]
            u, v = plan_pixel(plan, view.map_from_optical[:2, 3])
            rows, cols = slice(int(v) - 3, int(v) + 4), slice(int(u) - 3, int(u) + 4)
            assert blue[rows, cols].any(), (u, v)


def test_walls_reach_a_late_subscriber_once_and_mark_the_drawings_walls(installed_run):
    run, _ = installed_run
    assert len(run.walls) == 1, "one ~/walls per drawing"
    walls = run.walls[0]
    plan = run.scene.plan.image
    height, width = plan.shape[:2]
    assert walls.encoding == "mono8" and walls.header.frame_id == "map"
    assert max(walls.width, walls.height) <= 1024 and walls.step == walls.width
    k = int(np.ceil(max(width, height) / 1024))
    assert (walls.width, walls.height) == (-(-width // k), -(-height // k))
    mask = np.frombuffer(bytes(walls.data), np.uint8).reshape(walls.height, walls.width) == 255
    # The drawing's ink (dark pixels on its white paper), per mask pixel.
    dark = np.zeros((walls.height * k, walls.width * k), bool)
    dark[:height, :width] = plan.astype(int).max(axis=-1) < 128
    inked = dark.reshape(walls.height, k, walls.width, k).any(axis=(1, 3))
    assert mask.sum() > 100
    assert (mask & inked).sum() >= 0.95 * mask.sum()
    assert (mask & inked).sum() >= 0.8 * inked.sum()


def plan_pixel(plan, xy) -> tuple[float, float]:
    """Map (x, y) to plan pixel (u, v): the inverse of method.md §3.3's pixel -> map."""
    ox, oy, oyaw = plan.origin
    dx, dy = xy[0] - ox, xy[1] - oy
    c, s = np.cos(oyaw), np.sin(oyaw)
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    return lx / plan.resolution_m, plan.image.shape[0] - ly / plan.resolution_m


def test_a_normal_run_logs_no_error(installed_run):
    """Errors are for faults (crates/engine/src/rejection.rs): a drive that localizes logs none on
    /rosout, and its chunks are reported at INFO."""
    from rcl_interfaces.msg import Log

    run, _ = installed_run
    lines = [m for m in run.ros.rosout.snapshot() if m.name == "floorplan_localizer"]
    assert lines, "the node logs to /rosout"
    errors = [m.msg for m in lines if m.level >= Log.ERROR]
    assert errors == []
    warnings = [m.msg for m in lines if m.level == Log.WARN]
    assert not [w for w in warnings if "chunk" in w], warnings
