"""`floorplan_localizer simulate` writes ordinary rosbag2 bags: the independent
`rosbags` reader opens one with only the embedded schemas and finds the method.md §3.1 topics,
types and counts, a floorplan of the size and encoding the params file's geometry assumes,
and one ground-truth camera pose per depth image stamp, inside the floorplan's extent.
"""

import math
import pathlib

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

VIEWS = 6

EXPECTED_TYPES = {
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/floorplan": "sensor_msgs/msg/Image",
    "/camera/camera_info": "sensor_msgs/msg/CameraInfo",
    "/camera/depth/image_raw": "sensor_msgs/msg/Image",
    "/ground_truth/camera_pose": "geometry_msgs/msg/PoseStamped",
    "/imu/data": "sensor_msgs/msg/Imu",
}


def params_value(text: str, key: str) -> str:
    for line in text.splitlines():
        if line.strip().startswith(f"{key}:"):
            return line.split(":", 1)[1].strip()
    raise AssertionError(f"{key} missing from params file:\n{text}")


def test_rosbags_reads_a_simulated_bag(tmp_path, run_fpl):
    out = tmp_path / "sim"
    run_fpl("simulate", "--world", "hall", "--style", "rotated", "--trajectory", "handheld",
            "--seed", "5", "--views", VIEWS, "--camera", "40x30", "--out", out)
    bag = out / "bag"
    params = (out / "params.yaml").read_text()
    resolution = float(params_value(params, "resolution"))
    origin = [float(x) for x in params_value(params, "origin").strip("[]").split(",")]
    assert resolution == 0.04
    assert abs(origin[2] - math.radians(27.0)) < 1e-12

    counts, floorplan, truth_stamps, depth_stamps, truth_xy = {}, None, [], [], []
    with AnyReader([bag], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types == EXPECTED_TYPES
        for conn, _, raw in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/floorplan":
                floorplan = msg
            elif conn.topic == "/ground_truth/camera_pose":
                truth_stamps.append(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)
                truth_xy.append((msg.pose.position.x, msg.pose.position.y))
                assert msg.header.frame_id == "map"
            elif conn.topic == "/imu/data":
                a = msg.linear_acceleration
                assert abs(math.sqrt(a.x**2 + a.y**2 + a.z**2) - 9.80665) < 1e-9
                assert a.z > 9.0  # handheld tilt is a few degrees
            elif conn.topic == "/camera/depth/image_raw":
                assert (msg.width, msg.height, msg.encoding) == (40, 30, "32FC1")
                depth = np.frombuffer(bytes(msg.data), dtype="<f4")
                assert depth.size == 40 * 30 and np.count_nonzero(depth) > 0.8 * depth.size
                depth_stamps.append(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)
    assert counts == {
        "/tf_static": 1, "/tf": VIEWS, "/floorplan": 1, "/camera/camera_info": VIEWS,
        "/camera/depth/image_raw": VIEWS, "/ground_truth/camera_pose": VIEWS, "/imu/data": VIEWS,
    }
    assert truth_stamps == depth_stamps
    png = (out / "floorplan.png")
    assert png.is_file()
    assert floorplan.encoding == "rgb8" and floorplan.step == 3 * floorplan.width
    width, height = floorplan.width, floorplan.height
    # Every true camera centre lies on the sheet (method.md §3.3 mapping inverted).
    c, s = math.cos(origin[2]), math.sin(origin[2])
    for x, y in truth_xy:
        dx, dy = x - origin[0], y - origin[1]
        u = (c * dx + s * dy) / resolution
        v = height - (-s * dx + c * dy) / resolution
        assert 0 <= u < width and 0 <= v < height, (u, v, width, height)


def test_unknown_world_is_one_line_error(tmp_path, run_fpl):
    proc = run_fpl("simulate", "--world", "castle", "--out", tmp_path / "x", check=False)
    assert proc.returncode != 0
    assert "unknown world 'castle'" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
