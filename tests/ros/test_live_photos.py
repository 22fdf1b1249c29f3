"""The live node on photos alone, with the pi3 fixture model, against real ROS 2 peers
inside a loopback-only namespace.

A simulated spin recording (3 spots x 10 photos, 518 x 392, PNG on
`camera/image_raw/compressed`) is read with `rosbags`; an rclpy (ROS 2 Jazzy) peer publishes
the floorplan (latched), the ground truth and the compressed photos as the recorded CDR
bytes. No depth, CameraInfo or TF is published. The node runs `reconstruction.backend: pi3`
with tools/make_fixture_models.py's model through ONNX Runtime and the ground-truth matcher
(the test instrument), so every chunk must be published with the true poses: Cyclone reads
`~/alignment`, rclpy reads `floorplan_pose`.
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import time

import numpy as np
import pytest
from rclpy.qos import QoSProfile
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import CompressedImage

import peers
from conftest import REPO, binary_path, wait_until

NODE = "/floorplan_localizer"
CHUNKS = 3
DISCOVERY_TIMEOUT_S = 30.0


def recorded(bag: pathlib.Path) -> dict[str, list[tuple[int, bytes]]]:
    """Raw CDR messages of the bag by topic, in log-time order."""
    out: dict[str, list[tuple[int, bytes]]] = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for c, t, data in reader.messages():
            out.setdefault(c.topic, []).append((t, bytes(data)))
    return out


@pytest.fixture(scope="module")
def live(tmp_path_factory, request):
    request.getfixturevalue("loopback_only")
    start_node = request.getfixturevalue("start_node_module")
    tmp = tmp_path_factory.mktemp("live_photos")
    sim = tmp / "sim"
    subprocess.run([str(binary_path()), "simulate", "--world", "rooms", "--trajectory", "spins",
                    "--spin-views", "10", "--views", "30", "--camera", "518x392", "--focal",
                    "300", "--rgb", "compressed", "--truth", "--seed", "1", "--out", str(sim)],
                   check=True, capture_output=True, timeout=300)
    models = tmp / "models"
    subprocess.run([str(REPO / ".venv" / "bin" / "python"), str(REPO / "tools" /
                    "make_fixture_models.py"), "--out", str(models), "--truth",
                    str(sim / "truth.json"), "--no-reference", "--models", "pi3"],
                   check=True, capture_output=True, timeout=300)
    messages = recorded(sim / "bag")
    photos = messages["/camera/image_raw/compressed"]
    assert len(photos) == 30
    truth = json.loads((sim / "truth.json").read_text())

    ros = peers.RosPeer(name="photo_peer")
    cyc = peers.CyclonePeer(int(os.environ["ROS_DOMAIN_ID"]))
    ros.subscribe_outputs(NODE)
    photo_pub = ros.node.create_publisher(CompressedImage, "camera/image_raw/compressed",
                                          peers.RELIABLE)
    (_, plan), = messages["/floorplan"]
    ros.floorplan.publish(plan)
    node = start_node(
        "--params-file", sim / "params.yaml",
        "-p", "reconstruction.backend:=pi3",
        "-p", f"reconstruction.model_path:={models / 'pi3_fixture.onnx'}",
        "-p", f"onnx.runtime_path:={REPO / '.onnxruntime' / 'libonnxruntime.so'}",
        "-p", "gravity.source:=upright", "-p", "alignment.known_scale:=false",
        "-p", "tracker.enabled:=false", "-p", "matcher.backend:=ground_truth")

    def spin():
        ros.spin(0.01)
        cyc.poll()

    discovered = wait_until(
        lambda: photo_pub.get_subscription_count() > 0 and ros.poses_matched() > 0
        and len(cyc.alignment_reader.get_matched_publications()) > 0,
        DISCOVERY_TIMEOUT_S, spin=spin)
    assert discovered, f"node not discovered\n{node.log()}"
    assert wait_until(lambda: "floorplan from topic" in node.log(), DISCOVERY_TIMEOUT_S,
                      spin=spin), node.log()
    assert "TEST FIXTURE" in node.log(), node.log()
    wait_until(lambda: False, 1.0, spin=spin)
    truth_msgs = dict(messages["/ground_truth/camera_pose"])
    for t, data in photos:
        ros.truth.publish(truth_msgs[t])
        time.sleep(0.02)
        photo_pub.publish(data)
        end = time.monotonic() + 0.25
        while time.monotonic() < end:
            spin()
    done = wait_until(lambda: len(cyc.alignments) >= CHUNKS and len(ros.poses.items) >= CHUNKS,
                      90.0, spin=spin)
    assert done, f"alignments {len(cyc.alignments)}, poses {len(ros.poses.items)}\n{node.log()}"
    yield {"ros": ros, "cyc": cyc, "node": node, "truth": truth}
    code = node.stop()
    assert code == 0, node.log()
    ros.close()
    cyc.close()


def truth_by_stamp(truth) -> dict[int, np.ndarray]:
    return {v["stamp_ns"]: np.array(v["map_from_camera"]).reshape(4, 4) for v in truth["views"]}


def test_every_chunk_of_photos_is_published_with_the_true_poses(live):
    by_stamp = truth_by_stamp(live["truth"])
    alignments = live["cyc"].alignments
    assert [a.status for a in alignments] == ["ok"] * CHUNKS, [a.status for a in alignments]
    posed = 0
    for a in alignments:
        assert a.num_views == 10
        for ps in a.view_poses:
            stamp = ps.header.stamp.sec * 1_000_000_000 + ps.header.stamp.nanosec
            got = peers.matrix_from_pose(ps.pose.position, ps.pose.orientation)
            assert np.linalg.norm(got[:2, 3] - by_stamp[stamp][:2, 3]) < 0.05
            posed += 1
    assert posed == 30


def test_floorplan_pose_of_photos_reaches_rclpy(live):
    by_stamp = truth_by_stamp(live["truth"])
    poses = live["ros"].poses.snapshot()
    assert len(poses) >= CHUNKS
    for msg in poses:
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        got = peers.matrix_from_pose(msg.pose.pose.position, msg.pose.pose.orientation)
        assert msg.header.frame_id == "map"
        assert np.linalg.norm(got[:2, 3] - by_stamp[stamp][:2, 3]) < 0.05
