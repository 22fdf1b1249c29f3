"""Independent test bags for `floorplan_localizer replay`, written with Python `rosbags`.

Why: the replay tests must not trust our own bag writer or our own simulator. This module
builds a seeded indoor world in numpy, renders what a ground robot with a depth camera would
record, and writes it with `rosbags` (MCAP or sqlite3, rosbag2 version 9, Jazzy types), with
topic names, types and QoS of method.md §3.1, plus the params file the replay needs (method.md §3.3).

The world (map frame, REP-103: x forward/east, y left/north, z up, metres):
- a rectangular building split into three rooms by two interior walls, each with a door (a
  gap in the plan, a lintel above it in 3D), walls 0.1 m thick, ceiling at 2.6 m;
- a few clutter boxes on the floor (in 3D only, not in the drawing);
- a floorplan drawing of the full-height walls: rgb8, white background, black walls,
  `resolution_m` metres per pixel, bottom-left corner at `plan_origin` (map_server / method.md §3.3).

The robot drives a polyline through both doors at constant speed; `base_link` sits on the
floor with small roll/pitch noise, the camera (`camera_link`, REP-103 axes) is 0.1 m forward
and `camera_height_m` up, the optical frame (OpenCV axes: x right, y down, z forward) is the
REP-103 -> optical rotation of `camera_link`. Depth images are ray cast against walls, lintels,
boxes, floor and ceiling through a pinhole (`u = fx * x / z + cx`, u the integer column, as
depth_image_proc back-projects), stored as `16UC1` millimetres (or `32FC1` metres), with a
little noise and a few dropouts (0 / NaN).

Topics (root namespace): `/floorplan` (latched Image), `/tf_static`, `/tf` (odom -> base_link
per view; odom is offset from map by the known `map_from_odom`), `/camera/camera_info`,
`/camera/depth/image_raw`, `/ground_truth/camera_pose` (optical frame in map, one per image
stamp). Options break things on purpose: no CameraInfo, no floorplan, views with the wrong
depth encoding, a truncated storage file.

Run as a script to write one bag: `python tests/python/sim_bag.py OUT_DIR [--storage sqlite3]`.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import pathlib
from collections.abc import Sequence

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.interfaces import QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
T = TYPESTORE.types

NS_PER_S = 1_000_000_000
CEILING_M = 2.6
WALL_M = 0.1
DOOR_M = 0.9
LINTEL_M = 2.05
CAMERA_FORWARD_M = 0.1
BASE_FRAME = "base_link"
CAMERA_LINK = "camera_link"
OPTICAL_FRAME = "camera_depth_optical_frame"

# camera_link (REP-103) from optical (x right, y down, z forward): columns are the optical axes.
LINK_FROM_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])

TOPICS = {
    "floorplan": "/floorplan",
    "tf": "/tf",
    "tf_static": "/tf_static",
    "camera_info": "/camera/camera_info",
    "depth": "/camera/depth/image_raw",
    "ground_truth": "/ground_truth/camera_pose",
}


@dataclasses.dataclass(frozen=True)
class SimConfig:
    """What to simulate and how to break it; every random choice derives from `seed`."""

    seed: int = 7
    num_views: int = 15
    period_ns: int = 200_000_000
    start_ns: int = 1_700_000_000_000_000_000
    width_px: int = 80  # 80 x 60 or 160 x 120
    height_px: int = 60
    depth_encoding: str = "16UC1"  # or "32FC1"
    depth_noise_fraction: float = 0.003  # gaussian sigma as a fraction of the depth
    dropout_fraction: float = 0.02
    roll_pitch_noise_deg: float = 0.5
    camera_height_m: float = 1.2
    resolution_m: float = 0.05
    plan_margin_m: float = 0.5
    map_from_odom: tuple[float, float, float] = (1.5, -0.8, 0.35)  # x, y, yaw (rad)
    max_views: int = 5
    random_seed: int = 3  # the replay's `random_seed` parameter
    # Robot mode (the tracker publishes only once localized); off: every chunk's pose chain is
    # checked on its own.
    tracker: bool = False
    # Ways to break the bag:
    camera_info: bool = True
    floorplan: bool = True
    wrong_encoding_views: tuple[int, ...] = ()  # these views publish rgb8 on the depth topic
    truncate_fraction: float | None = None  # keep this fraction of the storage file's bytes


@dataclasses.dataclass(frozen=True)
class Box:
    """An axis-aligned box in the map frame (metres)."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]


@dataclasses.dataclass
class World:
    """The building: boxes for ray casting, the walls that appear in the drawing, the path."""

    width_m: float
    depth_m: float
    walls: list[Box]  # full height: drawn in the floorplan
    lintels: list[Box]
    clutter: list[Box]
    waypoints: np.ndarray  # (K, 2) polyline of the robot in the map frame

    @property
    def solids(self) -> list[Box]:
        return self.walls + self.lintels + self.clutter


@dataclasses.dataclass
class Floorplan:
    """The drawing and where it lies in the map (method.md §3.3 convention)."""

    image: np.ndarray  # (H, W, 3) uint8
    resolution_m: float
    origin: tuple[float, float, float]  # bottom-left corner in map: x, y, yaw


@dataclasses.dataclass
class View:
    """One camera view: its stamp, its true pose and what the sensor saw."""

    stamp_ns: int
    map_from_base: np.ndarray  # 4 x 4
    map_from_optical: np.ndarray  # 4 x 4, the ground truth
    depth_m: np.ndarray  # (H, W) float32, 0 where the sensor dropped the pixel


@dataclasses.dataclass
class SimBag:
    """What was written and the truth behind it."""

    config: SimConfig
    bag: pathlib.Path  # the rosbag2 directory
    storage_file: pathlib.Path
    params: pathlib.Path
    world: World
    floorplan: Floorplan
    views: list[View]
    intrinsics: dict[str, float]

    @property
    def image_stamps(self) -> list[int]:
        return [view.stamp_ns for view in self.views]

    @property
    def map_from_odom(self) -> np.ndarray:
        return planar_pose(*self.config.map_from_odom)


# ---------------------------------------------------------------------------------------------
# Geometry helpers


def rot_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) (REP-103 fixed-axis roll, pitch, yaw)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    return rot_z(yaw) @ ry @ rx


def rigid(rotation: np.ndarray, translation: Sequence[float]) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = translation
    return out


def planar_pose(x: float, y: float, yaw: float) -> np.ndarray:
    return rigid(rot_z(yaw), (x, y, 0.0))


def inverse(pose: np.ndarray) -> np.ndarray:
    rotation = pose[:3, :3].T
    return rigid(rotation, -rotation @ pose[:3, 3])


def quat_from_matrix(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w) with w >= 0 (Shepperd's method)."""
    m = rotation
    trace = np.trace(m)
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4, (m[1, 0] - m[0, 1]) / s]
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def matrix_from_quat(x: float, y: float, z: float, w: float) -> np.ndarray:
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


# ---------------------------------------------------------------------------------------------
# The world


def _wall_x(x: float, y0: float, y1: float) -> Box:
    return Box((x - WALL_M / 2, y0, 0.0), (x + WALL_M / 2, y1, CEILING_M))


def _wall_y(y: float, x0: float, x1: float) -> Box:
    return Box((x0, y - WALL_M / 2, 0.0), (x1, y + WALL_M / 2, CEILING_M))


def make_world(rng: np.random.Generator) -> World:
    """Three rooms: A = [0, a] x [0, D] on the left; B (bottom) and C (top) on the right,
    separated by y = b. Door 1 (A-B) in x = a at y = d1; door 2 (B-C) in y = b at x = d2."""
    width = float(rng.uniform(8.0, 10.0))
    depth = float(rng.uniform(6.0, 7.5))
    a = float(rng.uniform(3.2, 4.0))
    b = float(rng.uniform(2.8, 3.4))
    d1 = float(rng.uniform(1.2, b - 1.0))
    d2 = float(rng.uniform(a + 1.5, width - 1.5))
    h = DOOR_M / 2
    walls = [
        _wall_y(0.0, -WALL_M / 2, width + WALL_M / 2),
        _wall_y(depth, -WALL_M / 2, width + WALL_M / 2),
        _wall_x(0.0, 0.0, depth),
        _wall_x(width, 0.0, depth),
        _wall_x(a, 0.0, d1 - h),
        _wall_x(a, d1 + h, depth),
        _wall_y(b, a, d2 - h),
        _wall_y(b, d2 + h, width),
    ]
    lintels = [
        Box((a - WALL_M / 2, d1 - h, LINTEL_M), (a + WALL_M / 2, d1 + h, CEILING_M)),
        Box((d2 - h, b - WALL_M / 2, LINTEL_M), (d2 + h, b + WALL_M / 2, CEILING_M)),
    ]
    waypoints = np.array([
        [a / 2, depth - 1.2],
        [a / 2, d1],
        [a + 0.9, d1],
        [d2, d1],
        [d2, b + 1.2],
        [min(d2 + 1.5, width - 0.8), depth - 1.0],
    ])
    clutter = _place_clutter(rng, width, depth, waypoints)
    return World(width, depth, walls, lintels, clutter, waypoints)


def _place_clutter(rng, width, depth, waypoints, count=4) -> list[Box]:
    """Boxes on the floor, 0.8 m clear of the path, 0.3 m apart, 0.2 m from the outer walls."""
    path = resample_polyline(waypoints, 200)
    boxes: list[Box] = []
    for _ in range(200):
        if len(boxes) == count:
            break
        sx, sy, sz = rng.uniform(0.4, 1.0), rng.uniform(0.4, 1.0), rng.uniform(0.5, 1.1)
        x0 = rng.uniform(0.2, width - 0.2 - sx)
        y0 = rng.uniform(0.2, depth - 0.2 - sy)
        centre = np.array([x0 + sx / 2, y0 + sy / 2])
        clearance = np.min(np.linalg.norm(path - centre, axis=1)) - max(sx, sy) / 2 * math.sqrt(2)
        apart = all(x0 > b.hi[0] + 0.3 or x0 + sx < b.lo[0] - 0.3 or y0 > b.hi[1] + 0.3
                    or y0 + sy < b.lo[1] - 0.3 for b in boxes)
        if clearance > 0.8 and apart:
            boxes.append(Box((x0, y0, 0.0), (x0 + sx, y0 + sy, sz)))
    return boxes


def resample_polyline(points: np.ndarray, count: int) -> np.ndarray:
    """`count` points evenly spaced by arc length along the polyline (ends included)."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    targets = np.linspace(0.0, arc[-1], count)
    return np.stack([np.interp(targets, arc, points[:, i]) for i in range(2)], axis=1)


# ---------------------------------------------------------------------------------------------
# The drawing


def render_floorplan(world: World, resolution_m: float, margin_m: float) -> Floorplan:
    """Black where a pixel centre lies inside a full-height wall, white elsewhere."""
    origin = (-margin_m, -margin_m, 0.0)
    width_px = int(math.ceil((world.width_m + 2 * margin_m) / resolution_m))
    height_px = int(math.ceil((world.depth_m + 2 * margin_m) / resolution_m))
    u = np.arange(width_px) + 0.5
    v = np.arange(height_px) + 0.5
    x = origin[0] + u * resolution_m
    y = origin[1] + (height_px - v) * resolution_m
    xx, yy = np.meshgrid(x, y)
    wall = np.zeros((height_px, width_px), dtype=bool)
    for box in world.walls:
        wall |= (xx >= box.lo[0]) & (xx <= box.hi[0]) & (yy >= box.lo[1]) & (yy <= box.hi[1])
    image = np.full((height_px, width_px, 3), 255, dtype=np.uint8)
    image[wall] = 0
    return Floorplan(image, resolution_m, origin)


def plan_px_from_map(plan: Floorplan, xy: np.ndarray) -> np.ndarray:
    """Map (x, y) -> floorplan pixel (u, v), inverse of method.md §3.3's pixel -> map."""
    ox, oy, oyaw = plan.origin
    local = (np.asarray(xy) - [ox, oy]) @ rot_z(oyaw)[:2, :2]
    return np.stack([local[..., 0] / plan.resolution_m,
                     plan.image.shape[0] - local[..., 1] / plan.resolution_m], axis=-1)


# ---------------------------------------------------------------------------------------------
# The robot and its camera


def base_from_optical(config: SimConfig) -> np.ndarray:
    base_from_link = rigid(np.eye(3), (CAMERA_FORWARD_M, 0.0, config.camera_height_m))
    return base_from_link @ rigid(LINK_FROM_OPTICAL, (0.0, 0.0, 0.0))


def make_trajectory(world: World, config: SimConfig, rng: np.random.Generator) -> list[np.ndarray]:
    """map_from_base per view: constant speed along the path, heading along the motion plus a
    slow +-25 deg scan (so views see different walls), small roll/pitch noise."""
    positions = resample_polyline(world.waypoints, config.num_views)
    ahead = resample_polyline(world.waypoints, 4 * config.num_views)
    poses = []
    for k, p in enumerate(positions):
        nearest = int(np.argmin(np.linalg.norm(ahead - p, axis=1)))
        nxt = ahead[min(nearest + 1, len(ahead) - 1)] - ahead[max(nearest - 1, 0)]
        heading = math.atan2(nxt[1], nxt[0]) + math.radians(25.0) * math.sin(0.9 * k)
        sigma = math.radians(config.roll_pitch_noise_deg)
        roll, pitch = rng.normal(0.0, sigma, size=2)
        poses.append(rigid(rot_rpy(roll, pitch, heading), (p[0], p[1], 0.0)))
    return poses


def intrinsics(config: SimConfig) -> dict[str, float]:
    fx = 0.75 * config.width_px
    return {"fx": fx, "fy": fx, "cx": (config.width_px - 1) / 2, "cy": (config.height_px - 1) / 2}


def ray_cast_depth(world: World, map_from_optical: np.ndarray, config: SimConfig) -> np.ndarray:
    """Depth (optical z, metres) of the first surface along each pixel's ray."""
    k = intrinsics(config)
    u, v = np.meshgrid(np.arange(config.width_px), np.arange(config.height_px))
    rays_optical = np.stack([(u - k["cx"]) / k["fx"], (v - k["cy"]) / k["fy"],
                             np.ones_like(u, dtype=float)], axis=-1).reshape(-1, 3)
    dirs = rays_optical @ map_from_optical[:3, :3].T  # z_optical = 1, so t is the depth
    origin = map_from_optical[:3, 3]
    t_best = np.full(len(dirs), np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        dz = dirs[:, 2]
        for plane_z in (0.0, CEILING_M):
            t = (plane_z - origin[2]) / dz
            t_best = np.where((t > 1e-6) & (t < t_best), t, t_best)
        safe = np.where(np.abs(dirs) < 1e-12, 1e-12, dirs)
        for box in world.solids:
            t1 = (np.array(box.lo) - origin) / safe
            t2 = (np.array(box.hi) - origin) / safe
            near = np.max(np.minimum(t1, t2), axis=1)
            far = np.min(np.maximum(t1, t2), axis=1)
            hit = (near <= far) & (near > 1e-6)
            t_best = np.where(hit & (near < t_best), near, t_best)
    return t_best.reshape(config.height_px, config.width_px)


def sense(depth: np.ndarray, config: SimConfig, rng: np.random.Generator) -> np.ndarray:
    noisy = depth * (1.0 + rng.normal(0.0, config.depth_noise_fraction, size=depth.shape))
    noisy[rng.random(depth.shape) < config.dropout_fraction] = 0.0
    noisy[~np.isfinite(noisy)] = 0.0
    return noisy.astype(np.float32)


def simulate(config: SimConfig) -> tuple[World, Floorplan, list[View]]:
    """The world, its drawing and the views (no I/O)."""
    rng = np.random.default_rng(config.seed)
    world = make_world(rng)
    plan = render_floorplan(world, config.resolution_m, config.plan_margin_m)
    views = []
    for k, map_from_base in enumerate(make_trajectory(world, config, rng)):
        map_from_optical = map_from_base @ base_from_optical(config)
        depth = sense(ray_cast_depth(world, map_from_optical, config), config, rng)
        stamp = config.start_ns + k * config.period_ns
        views.append(View(stamp, map_from_base, map_from_optical, depth))
    return world, plan, views


# ---------------------------------------------------------------------------------------------
# Messages


def stamp_msg(stamp_ns: int):
    return T["builtin_interfaces/msg/Time"](sec=stamp_ns // NS_PER_S, nanosec=stamp_ns % NS_PER_S)


def header(stamp_ns: int, frame_id: str):
    return T["std_msgs/msg/Header"](stamp=stamp_msg(stamp_ns), frame_id=frame_id)


def transform_msg(stamp_ns: int, parent: str, child: str, parent_from_child: np.ndarray):
    q = quat_from_matrix(parent_from_child[:3, :3])
    t = parent_from_child[:3, 3]
    return T["geometry_msgs/msg/TransformStamped"](
        header=header(stamp_ns, parent), child_frame_id=child,
        transform=T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=t[0], y=t[1], z=t[2]),
            rotation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3])))


def pose_msg(stamp_ns: int, frame_id: str, pose: np.ndarray):
    q = quat_from_matrix(pose[:3, :3])
    t = pose[:3, 3]
    return T["geometry_msgs/msg/PoseStamped"](
        header=header(stamp_ns, frame_id),
        pose=T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=t[0], y=t[1], z=t[2]),
            orientation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3])))


def image_msg(stamp_ns: int, frame_id: str, encoding: str, pixels: np.ndarray):
    height, width = pixels.shape[:2]
    data = np.ascontiguousarray(pixels).view(np.uint8).reshape(-1)
    return T["sensor_msgs/msg/Image"](
        header=header(stamp_ns, frame_id), height=height, width=width, encoding=encoding,
        is_bigendian=0, step=len(data) // height, data=data)


def depth_msg(view: View, config: SimConfig, wrong_encoding: bool):
    if wrong_encoding:  # a colour rendering of the depth, as a misconfigured driver might send
        grey = np.clip(view.depth_m / 10.0 * 255.0, 0, 255).astype(np.uint8)
        return image_msg(view.stamp_ns, OPTICAL_FRAME, "rgb8", np.stack([grey] * 3, axis=-1))
    if config.depth_encoding == "16UC1":
        mm = np.clip(np.round(view.depth_m * 1000.0), 0, 65535).astype("<u2")
        return image_msg(view.stamp_ns, OPTICAL_FRAME, "16UC1", mm)
    if config.depth_encoding == "32FC1":
        metres = np.where(view.depth_m > 0, view.depth_m, np.nan).astype("<f4")
        return image_msg(view.stamp_ns, OPTICAL_FRAME, "32FC1", metres)
    raise ValueError(f"depth_encoding {config.depth_encoding!r}: use 16UC1 or 32FC1")


def camera_info_msg(stamp_ns: int, config: SimConfig):
    k = intrinsics(config)
    fx, fy, cx, cy = k["fx"], k["fy"], k["cx"], k["cy"]
    return T["sensor_msgs/msg/CameraInfo"](
        header=header(stamp_ns, OPTICAL_FRAME), height=config.height_px, width=config.width_px,
        distortion_model="plumb_bob", d=np.zeros(5),
        k=np.array([fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]),
        r=np.eye(3).reshape(-1),
        p=np.array([fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]),
        binning_x=0, binning_y=0,
        roi=T["sensor_msgs/msg/RegionOfInterest"](
            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))


def qos(reliable: bool, transient_local: bool, depth: int) -> Qos:
    zero = QosTime(0, 0)
    return Qos(
        QosHistory.KEEP_LAST, depth,
        QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
        QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
        zero, zero, QosLiveliness.AUTOMATIC, zero, False)


# (topic key) -> (type, QoS as method.md §3.1 and as a recorder would see the publishers)
TOPIC_TYPES = {
    "floorplan": ("sensor_msgs/msg/Image", qos(True, True, 1)),
    "tf_static": ("tf2_msgs/msg/TFMessage", qos(True, True, 1)),
    "tf": ("tf2_msgs/msg/TFMessage", qos(True, False, 100)),
    "camera_info": ("sensor_msgs/msg/CameraInfo", qos(False, False, 5)),
    "depth": ("sensor_msgs/msg/Image", qos(False, False, 5)),
    "ground_truth": ("geometry_msgs/msg/PoseStamped", qos(True, False, 10)),
}


def bag_messages(config: SimConfig, plan: Floorplan, views: list[View]):
    """(topic key, log time ns, message) in log-time order. Per view: TF at the image stamp,
    then CameraInfo (+1 ms), depth (+2 ms) and ground truth (+3 ms), as a recorder sees them."""
    first = config.start_ns - 100_000_000
    out = []
    if config.floorplan:
        out.append(("floorplan", first, image_msg(first, "map", "rgb8", plan.image)))
    static = [
        transform_msg(first, BASE_FRAME, CAMERA_LINK,
                      rigid(np.eye(3), (CAMERA_FORWARD_M, 0.0, config.camera_height_m))),
        transform_msg(first, CAMERA_LINK, OPTICAL_FRAME, rigid(LINK_FROM_OPTICAL, (0, 0, 0))),
    ]
    out.append(("tf_static", first, T["tf2_msgs/msg/TFMessage"](transforms=static)))
    odom_from_map = inverse(planar_pose(*config.map_from_odom))
    for k, view in enumerate(views):
        s = view.stamp_ns
        odom_from_base = odom_from_map @ view.map_from_base
        out.append(("tf", s, T["tf2_msgs/msg/TFMessage"](
            transforms=[transform_msg(s, "odom", BASE_FRAME, odom_from_base)])))
        if config.camera_info:
            out.append(("camera_info", s + 1_000_000, camera_info_msg(s, config)))
        wrong = k in config.wrong_encoding_views
        out.append(("depth", s + 2_000_000, depth_msg(view, config, wrong)))
        out.append(("ground_truth", s + 3_000_000, pose_msg(s, "map", view.map_from_optical)))
    return out


# ---------------------------------------------------------------------------------------------
# Files


def params_yaml(config: SimConfig, plan: Floorplan) -> str:
    ox, oy, oyaw = plan.origin
    return (
        "# Written by tests/python/sim_bag.py next to its bag: the replay's parameters.\n"
        "floorplan_localizer:\n"
        "  ros__parameters:\n"
        "    floorplan:\n"
        f"      resolution: {plan.resolution_m!r}\n"
        f"      origin: [{ox!r}, {oy!r}, {oyaw!r}]\n"
        "    matcher:\n"
        "      backend: ground_truth   # test instrument: the tests check all but the matcher\n"
        "    alignment:\n"
        "      known_scale: true\n"
        "    chunk:\n"
        f"      max_views: {config.max_views}\n"
        "      min_translation_m: 0.0  # keep every view: the tests expect one pose per image\n"
        "      min_rotation_deg: 0.0\n"
        "    tracker:\n"
        f"      enabled: {str(config.tracker).lower()}\n"
        f"    random_seed: {config.random_seed}\n"
    )


def write_bag(directory: pathlib.Path, storage: str = "mcap", config: SimConfig | None = None,
              name: str = "sim") -> SimBag:
    """Writes `directory/name/` (the rosbag2) and `directory/name.params.yaml`."""
    config = config or SimConfig()
    world, plan, views = simulate(config)
    plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}[storage]
    bag = pathlib.Path(directory) / name
    messages = bag_messages(config, plan, views)
    with Writer(bag, version=9, storage_plugin=plugin) as writer:
        connections = {}
        for key, (msgtype, profile) in TOPIC_TYPES.items():
            if any(m[0] == key for m in messages):  # an omitted topic is absent, not empty
                connections[key] = writer.add_connection(
                    TOPICS[key], msgtype, typestore=TYPESTORE, offered_qos_profiles=[profile])
        for key, log_time_ns, message in messages:
            msgtype = TOPIC_TYPES[key][0]
            writer.write(connections[key], log_time_ns, TYPESTORE.serialize_cdr(message, msgtype))
    storage_file = next(p for p in sorted(bag.iterdir()) if p.suffix in {".mcap", ".db3"})
    if config.truncate_fraction is not None:
        data = storage_file.read_bytes()
        storage_file.write_bytes(data[: int(len(data) * config.truncate_fraction)])
    params = pathlib.Path(directory) / f"{name}.params.yaml"
    params.write_text(params_yaml(config, plan))
    return SimBag(config, bag, storage_file, params, world, plan, views, intrinsics(config))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out_dir", type=pathlib.Path, help="folder for the bag and its params")
    parser.add_argument("--storage", choices=["mcap", "sqlite3"], default="mcap",
                        help="rosbag2 storage plugin")
    parser.add_argument("--seed", type=int, default=7, help="world and noise seed")
    parser.add_argument("--views", type=int, default=15, help="number of depth views")
    parser.add_argument("--size", choices=["80x60", "160x120"], default="80x60",
                        help="depth image size")
    parser.add_argument("--encoding", choices=["16UC1", "32FC1"], default="16UC1",
                        help="depth encoding")
    args = parser.parse_args()
    width, height = map(int, args.size.split("x"))
    config = SimConfig(seed=args.seed, num_views=args.views, width_px=width, height_px=height,
                       depth_encoding=args.encoding)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    sim = write_bag(args.out_dir, args.storage, config)
    print(f"wrote {sim.bag} ({len(sim.views)} views) and {sim.params}")


if __name__ == "__main__":
    main()
