"""The two real DDS peers of the interoperability tests and the load benchmark.

- `RosPeer`: a ROS 2 Jazzy rclpy node (Fast DDS) that publishes a simulated scene as a robot
  driver would (floorplan latched = reliable + transient local; depth, CameraInfo best effort;
  ground truth; /clock), an RViz-style /initialpose (reliable, volatile), and subscribes to the
  node's outputs with the QoS of method.md §3.2 (~/hypotheses and its markers included) and
  to /rosout.
- `CyclonePeer`: a Cyclone DDS participant with the IDL types of dds_types.py that publishes
  /tf and /tf_static (tf2_msgs has no wheel) and reads ~/alignment, ~/hypotheses and /tf.
Messages are built from tests/python/sim_bag.py's numpy world, so the truth is known.
Call these only inside the loopback-only namespace (conftest.loopback_only).
"""

from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, PoseStamped, PoseWithCovarianceStamped
from rcl_interfaces.msg import Log
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image
from visualization_msgs.msg import MarkerArray

import dds_types as dt
import sim_bag

NS_PER_S = 1_000_000_000


def qos(reliable: bool, transient_local: bool, depth: int) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient_local
                    else DurabilityPolicy.VOLATILE))


LATCHED = qos(True, True, 1)
SENSOR = qos(False, False, 5)
RELIABLE = qos(True, False, 10)


def ros_time(stamp_ns: int) -> Time:
    return Time(sec=stamp_ns // NS_PER_S, nanosec=stamp_ns % NS_PER_S)


def stamp_ns(t) -> int:
    return int(t.sec) * NS_PER_S + int(t.nanosec)


def image(stamp: int, frame_id: str, encoding: str, pixels: np.ndarray) -> Image:
    msg = Image()
    msg.header.stamp = ros_time(stamp)
    msg.header.frame_id = frame_id
    msg.height, msg.width = int(pixels.shape[0]), int(pixels.shape[1])
    msg.encoding = encoding
    msg.is_bigendian = 0
    raw = np.ascontiguousarray(pixels).view(np.uint8).reshape(-1)
    msg.step = len(raw) // msg.height
    msg.data = raw.tobytes()
    return msg


def depth_image(stamp: int, depth_m: np.ndarray, encoding: str) -> Image:
    if encoding == "16UC1":
        pixels = np.clip(np.round(depth_m * 1000.0), 0, 65535).astype("<u2")
    else:
        pixels = np.where(depth_m > 0, depth_m, np.nan).astype("<f4")
    return image(stamp, sim_bag.OPTICAL_FRAME, encoding, pixels)


def camera_info(stamp: int, k: dict[str, float], width: int, height: int) -> CameraInfo:
    msg = CameraInfo()
    msg.header.stamp = ros_time(stamp)
    msg.header.frame_id = sim_bag.OPTICAL_FRAME
    msg.width, msg.height = width, height
    msg.distortion_model = "plumb_bob"
    msg.d = [0.0] * 5
    msg.k = [k["fx"], 0.0, k["cx"], 0.0, k["fy"], k["cy"], 0.0, 0.0, 1.0]
    msg.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.p = [k["fx"], 0.0, k["cx"], 0.0, 0.0, k["fy"], k["cy"], 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg


def pose_stamped(stamp: int, frame_id: str, pose: np.ndarray) -> PoseStamped:
    q = sim_bag.quat_from_matrix(pose[:3, :3])
    msg = PoseStamped()
    msg.header.stamp = ros_time(stamp)
    msg.header.frame_id = frame_id
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = map(float, pose[:3, 3])
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = map(float, q)
    return msg


def matrix_from_pose(position, orientation) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = sim_bag.matrix_from_quat(orientation.x, orientation.y, orientation.z,
                                           orientation.w)
    out[:3, 3] = [position.x, position.y, position.z]
    return out


class Collector:
    """Thread-safe list of messages in receive order, with their wall-clock receive times."""

    def __init__(self):
        self.items: list = []
        self.receive_ns: list[int] = []
        self.lock = threading.Lock()

    def __call__(self, msg):
        with self.lock:
            self.items.append(msg)
            self.receive_ns.append(time.time_ns())

    def snapshot(self) -> list:
        with self.lock:
            return list(self.items)


class RosPeer:
    """The rclpy side: scene publisher and output subscriber (one rclpy node)."""

    def __init__(self, name: str = "scene_peer", namespace: str = "/"):
        if not rclpy.ok():
            rclpy.init()
        self.node = rclpy.create_node(name, namespace=namespace)
        n = self.node
        self.floorplan = n.create_publisher(Image, "floorplan", LATCHED)
        self.depth = n.create_publisher(Image, "camera/depth/image_raw", SENSOR)
        self.info = n.create_publisher(CameraInfo, "camera/camera_info", SENSOR)
        self.truth = n.create_publisher(PoseStamped, "ground_truth/camera_pose", RELIABLE)
        self.clock = n.create_publisher(Clock, "/clock", qos(False, False, 1))
        self.initial_pose = n.create_publisher(PoseWithCovarianceStamped, "/initialpose",
                                               RELIABLE)
        self.poses = Collector()
        self.density = Collector()
        self.diagnostics = Collector()
        self.hypotheses = Collector()
        self.markers = Collector()
        self.rosout = Collector()
        self.subscriptions = []

    def subscribe_outputs(self, node_fqn: str = "/floorplan_localizer") -> None:
        n = self.node
        self.subscriptions += [
            n.create_subscription(PoseWithCovarianceStamped, "floorplan_pose", self.poses,
                                  LATCHED),
            n.create_subscription(Image, f"{node_fqn}/density_map", self.density,
                                  qos(True, False, 50)),
            n.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics,
                                  qos(True, False, 50)),
            n.create_subscription(PoseArray, f"{node_fqn}/hypotheses", self.hypotheses,
                                  qos(True, False, 50)),
            n.create_subscription(MarkerArray, f"{node_fqn}/hypotheses_markers", self.markers,
                                  qos(True, False, 50)),
            n.create_subscription(Log, "/rosout", self.rosout, qos(True, False, 1000)),
        ]

    def poses_matched(self) -> int:
        """Publishers of floorplan_pose seen (the node is discovered)."""
        return self.node.count_publishers("floorplan_pose")

    def spin(self, timeout_s: float = 0.02) -> None:
        rclpy.spin_once(self.node, timeout_sec=timeout_s)

    def publish_clock(self, stamp: int) -> None:
        msg = Clock()
        msg.clock = ros_time(stamp)
        self.clock.publish(msg)

    def close(self) -> None:
        self.node.destroy_node()


def _qos_cyclone(reliable: bool, transient_local: bool, depth: int) -> Qos:
    return Qos(
        Policy.Reliability.Reliable(duration(seconds=1)) if reliable
        else Policy.Reliability.BestEffort,
        Policy.Durability.TransientLocal if transient_local else Policy.Durability.Volatile,
        Policy.History.KeepLast(depth))


def transform(stamp: int, parent: str, child: str, parent_from_child: np.ndarray):
    q = sim_bag.quat_from_matrix(parent_from_child[:3, :3])
    t = parent_from_child[:3, 3]
    return dt.TransformStamped_(
        header=dt.Header_(stamp=dt.Time_(stamp // NS_PER_S, stamp % NS_PER_S), frame_id=parent),
        child_frame_id=child,
        transform=dt.Transform_(translation=dt.Vector3_(*map(float, t)),
                                rotation=dt.Quaternion_(*map(float, q))))


class CyclonePeer:
    """The Cyclone DDS side: /tf and /tf_static out, ~/alignment and /tf in."""

    def __init__(self, domain_id: int, node_fqn: str = "/floorplan_localizer"):
        self.participant = DomainParticipant(domain_id)
        p = self.participant
        tf_topic = Topic(p, "rt/tf", dt.TFMessage_)
        static_topic = Topic(p, "rt/tf_static", dt.TFMessage_)
        self.tf_writer = DataWriter(p, tf_topic, qos=_qos_cyclone(True, False, 100))
        self.static_writer = DataWriter(p, static_topic, qos=_qos_cyclone(True, True, 1))
        self.tf_reader = DataReader(p, tf_topic, qos=_qos_cyclone(True, False, 100))
        align_topic = Topic(p, f"rt{node_fqn}/alignment", dt.ChunkAlignment_)
        self.alignment_reader = DataReader(p, align_topic, qos=_qos_cyclone(True, False, 1000))
        hypotheses_topic = Topic(p, f"rt{node_fqn}/hypotheses", dt.PoseArray_)
        self.hypotheses_reader = DataReader(p, hypotheses_topic,
                                            qos=_qos_cyclone(True, False, 1000))
        self.alignments: list[dt.ChunkAlignment_] = []
        self.alignment_receive_ns: list[int] = []  # when poll() took each alignment
        self.hypotheses: list[dt.PoseArray_] = []
        self.tf_out: list[dt.TFMessage_] = []

    def publish_static(self, stamp: int, transforms: list) -> None:
        self.static_writer.write(dt.TFMessage_(transforms=transforms))

    def publish_tf(self, transforms: list) -> None:
        self.tf_writer.write(dt.TFMessage_(transforms=transforms))

    def close(self) -> None:
        """Deletes the participant and its readers and writers."""
        self.participant = None
        self.tf_writer = self.static_writer = self.tf_reader = self.alignment_reader = None
        self.hypotheses_reader = None

    def poll(self) -> None:
        taken = list(self.alignment_reader.take(N=100))
        self.alignments += taken
        self.alignment_receive_ns += [time.time_ns()] * len(taken)
        self.hypotheses += list(self.hypotheses_reader.take(N=100))
        self.tf_out += list(self.tf_reader.take(N=100))


@dataclasses.dataclass
class Scene:
    """A simulated drive (sim_bag's world) and its messages, ready to publish."""

    config: sim_bag.SimConfig
    world: sim_bag.World
    plan: sim_bag.Floorplan
    views: list[sim_bag.View]

    @classmethod
    def make(cls, **config) -> "Scene":
        cfg = sim_bag.SimConfig(**config)
        world, plan, views = sim_bag.simulate(cfg)
        return cls(cfg, world, plan, views)

    @property
    def first_stamp(self) -> int:
        return self.config.start_ns - 100_000_000

    def floorplan_msg(self) -> Image:
        return image(self.first_stamp, "map", "rgb8", self.plan.image)

    def static_transforms(self) -> list:
        c = self.config
        base_from_link = sim_bag.rigid(np.eye(3), (sim_bag.CAMERA_FORWARD_M, 0.0,
                                                   c.camera_height_m))
        link_from_optical = sim_bag.rigid(sim_bag.LINK_FROM_OPTICAL, (0.0, 0.0, 0.0))
        return [transform(self.first_stamp, sim_bag.BASE_FRAME, sim_bag.CAMERA_LINK,
                          base_from_link),
                transform(self.first_stamp, sim_bag.CAMERA_LINK, sim_bag.OPTICAL_FRAME,
                          link_from_optical)]

    def odom_transform(self, view: sim_bag.View):
        odom_from_map = sim_bag.inverse(sim_bag.planar_pose(*self.config.map_from_odom))
        return transform(view.stamp_ns, "odom", sim_bag.BASE_FRAME,
                         odom_from_map @ view.map_from_base)

    def camera_info_msg(self, view: sim_bag.View) -> CameraInfo:
        return camera_info(view.stamp_ns, sim_bag.intrinsics(self.config),
                           self.config.width_px, self.config.height_px)

    def depth_msg(self, view: sim_bag.View) -> Image:
        return depth_image(view.stamp_ns, view.depth_m, self.config.depth_encoding)

    def truth_msg(self, view: sim_bag.View) -> PoseStamped:
        return pose_stamped(view.stamp_ns, "map", view.map_from_optical)

    def params_yaml(self) -> str:
        return sim_bag.params_yaml(self.config, self.plan)
