"""Helpers for the rosbag2 interoperability tests: bags written by `rosbags` (the independent
reference), the Rust example binaries that read and write bags, and message-to-dict conversion.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import subprocess

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

REPO = pathlib.Path(__file__).resolve().parents[2]
TARGET = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
START_NS = 1_700_000_000_000_000_000
STEP_NS = 50_000_000

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def build_examples() -> None:
    """Builds the example binaries (a no-op when they are up to date)."""
    subprocess.run(
        ["cargo", "build", "--quiet", "--profile", "test",
         "--example", "bag_dump", "--example", "bag_write_sample"],
        cwd=REPO,
        check=True,
        timeout=900,
    )


def example(name: str) -> pathlib.Path:
    return TARGET / "debug" / "examples" / name


def dump(bag: pathlib.Path, *extra: str) -> subprocess.CompletedProcess:
    """Runs bag_dump on a bag; stdout holds one JSON object per line."""
    return subprocess.run(
        [str(example("bag_dump")), *extra, str(bag)], capture_output=True, text=True, timeout=120
    )


def dump_records(bag: pathlib.Path) -> list[dict]:
    proc = dump(bag)
    assert proc.returncode == 0, proc.stderr
    return [json.loads(line) for line in proc.stdout.splitlines()]


def to_plain(value):
    """A rosbags message as plain Python data, comparable with bag_dump's JSON."""
    if dataclasses.is_dataclass(value):
        return {
            field.name: to_plain(getattr(value, field.name))
            for field in dataclasses.fields(value)
            if field.name != "__msgtype__"
        }
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [to_plain(item) for item in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _t(stamp_ns: int):
    Time = TYPESTORE.types["builtin_interfaces/msg/Time"]
    return Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)


def _header(stamp_ns: int, frame: str):
    return TYPESTORE.types["std_msgs/msg/Header"](stamp=_t(stamp_ns), frame_id=frame)


def sample_messages() -> list[tuple[str, str, int, object]]:
    """(topic, type, log time ns, message): the content every rosbags-written bag holds."""
    T = TYPESTORE.types
    rng = np.random.default_rng(5)
    out = []
    depth = (rng.integers(0, 5000, size=(3, 4), dtype=np.uint16)).astype("<u2")
    for k in range(3):
        stamp = START_NS + k * STEP_NS
        rgb = rng.integers(0, 256, size=(2, 3, 3), dtype=np.uint8)
        out.append((
            "/camera/image_raw", "sensor_msgs/msg/Image", stamp,
            T["sensor_msgs/msg/Image"](
                header=_header(stamp, "camera_optical"), height=2, width=3, encoding="rgb8",
                is_bigendian=0, step=9, data=rgb.reshape(-1)),
        ))
        out.append((
            "/camera/depth/image_raw", "sensor_msgs/msg/Image", stamp + 1,
            T["sensor_msgs/msg/Image"](
                header=_header(stamp, "camera_optical"), height=3, width=4, encoding="16UC1",
                is_bigendian=0, step=8, data=(depth + k).view(np.uint8).reshape(-1)),
        ))
        q = np.array([0.0, 0.0, np.sin(0.1 * k), np.cos(0.1 * k)])
        out.append((
            "/ground_truth/camera_pose", "geometry_msgs/msg/PoseStamped", stamp + 2,
            T["geometry_msgs/msg/PoseStamped"](
                header=_header(stamp, "map"),
                pose=T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=1.5 * k, y=-0.25, z=1.0 / 3.0),
                    orientation=T["geometry_msgs/msg/Quaternion"](*q))),
        ))
        out.append((
            "/tf", "tf2_msgs/msg/TFMessage", stamp + 3,
            T["tf2_msgs/msg/TFMessage"](transforms=[
                T["geometry_msgs/msg/TransformStamped"](
                    header=_header(stamp, "odom"), child_frame_id=child,
                    transform=T["geometry_msgs/msg/Transform"](
                        translation=T["geometry_msgs/msg/Vector3"](x=0.1 * k, y=j, z=0.0),
                        rotation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)))
                for j, child in enumerate(["base_link", "camera_link"])
            ]),
        ))
    for k in range(6):
        stamp = START_NS + k * STEP_NS // 2 + 7
        cov = np.arange(9, dtype=np.float64) * 0.001
        out.append((
            "/imu/data", "sensor_msgs/msg/Imu", stamp,
            T["sensor_msgs/msg/Imu"](
                header=_header(stamp, "imu_link"),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
                orientation_covariance=np.array([-1.0] + [0.0] * 8),
                angular_velocity=T["geometry_msgs/msg/Vector3"](x=0.01 * k, y=0.0, z=-0.02),
                angular_velocity_covariance=cov,
                linear_acceleration=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=9.81),
                linear_acceleration_covariance=cov * 2)),
        )
    info_stamp = START_NS - 1
    out.append((
        "/camera/camera_info", "sensor_msgs/msg/CameraInfo", info_stamp,
        T["sensor_msgs/msg/CameraInfo"](
            header=_header(info_stamp, "camera_optical"), height=480, width=640,
            distortion_model="plumb_bob", d=np.array([0.1, -0.05, 0.001, 0.0, 0.0]),
            k=np.array([525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0]),
            r=np.eye(3).reshape(-1),
            p=np.array([525.0, 0.0, 319.5, 0.0, 0.0, 525.0, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0]),
            binning_x=0, binning_y=0,
            roi=T["sensor_msgs/msg/RegionOfInterest"](
                x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)),
    ))
    return out


def write_rosbags_bag(path: pathlib.Path, storage: str, messages=None) -> list:
    """Writes `messages` (default: sample_messages()) with rosbags, in list order."""
    messages = sample_messages() if messages is None else messages
    plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}[storage]
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        connections = {}
        for topic, msgtype, _, _ in messages:
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, msgtype, typestore=TYPESTORE)
        for topic, msgtype, stamp, message in messages:
            data = TYPESTORE.serialize_cdr(message, msgtype)
            writer.write(connections[topic], stamp, data)
    return messages


def storage_file(bag: pathlib.Path) -> pathlib.Path:
    files = sorted(p for p in bag.iterdir() if p.suffix in {".mcap", ".db3"})
    assert len(files) == 1, files
    return files[0]
