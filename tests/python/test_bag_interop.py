"""rosbag2 interoperability against the independent `rosbags` package (method.md §5).

- rosbags writes MCAP and sqlite3 bags (version 9); our reader (examples/bag_dump) must decode
  every message to exactly the values Python wrote, in log-time order.
- our writer (examples/bag_write_sample) writes a bag; rosbags opens it with types registered
  from the embedded schemas only, and finds the topics, counts, stamps, QoS and values.
- truncated and corrupt bags: the good records come first, then an error naming the file and
  the offset (MCAP) or message index (sqlite3).
"""

import json
import pathlib
import subprocess

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

import bag_helpers as bh

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session", autouse=True)
def examples_built():
    bh.build_examples()


def expected_records(messages):
    ordered = sorted(enumerate(messages), key=lambda item: (item[1][2], item[0]))
    return [
        {"topic": topic, "type": msgtype, "log_time_ns": stamp, "message": bh.to_plain(msg)}
        for _, (topic, msgtype, stamp, msg) in ordered
    ]


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_rust_reads_rosbags_bags_exactly(tmp_path, storage):
    bag = tmp_path / f"ref_{storage}"
    messages = bh.write_rosbags_bag(bag, storage)
    expected = expected_records(messages)
    for path in (bag, bh.storage_file(bag)):  # the directory and the bare storage file
        records = bh.dump_records(path)
        assert [r["topic"] for r in records] == [e["topic"] for e in expected]
        assert [r["log_time_ns"] for r in records] == sorted(e["log_time_ns"] for e in expected)
        for got, want in zip(records, expected):
            assert got == want, (got["topic"], got["log_time_ns"])
    depth = [r for r in records if r["topic"] == "/camera/depth/image_raw"][0]["message"]
    pixels = np.array(depth["data"], dtype=np.uint8).view("<u2").reshape(3, 4)
    assert pixels.max() < 5000 and depth["encoding"] == "16UC1"


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_rust_lists_topics_up_front(tmp_path, storage):
    bag = tmp_path / f"topics_{storage}"
    messages = bh.write_rosbags_bag(bag, storage)
    counts = {}
    for topic, msgtype, _, _ in messages:
        counts[(topic, msgtype)] = counts.get((topic, msgtype), 0) + 1
    for path in (bag, bh.storage_file(bag)):
        proc = bh.dump(path, "--topics")
        assert proc.returncode == 0, proc.stderr
        topics = [json.loads(line) for line in proc.stdout.splitlines()]
        assert {(t["name"], t["type"]): t["message_count"] for t in topics} == counts
        assert all(t["serialization_format"] == "cdr" for t in topics)


def test_rust_orders_interleaved_writes_by_log_time(tmp_path):
    messages = bh.sample_messages()
    shuffled = list(reversed(messages))  # written out of log-time order
    bag = tmp_path / "reversed"
    bh.write_rosbags_bag(bag, "mcap", shuffled)
    records = bh.dump_records(bag)
    times = [r["log_time_ns"] for r in records]
    assert times == sorted(times) and len(records) == len(messages)


@pytest.fixture(scope="module")
def our_bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("ours") / "sample"
    proc = subprocess.run(
        [str(bh.example("bag_write_sample")), str(out)], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    return out


def test_rosbags_opens_our_bag_from_embedded_schemas(our_bag):
    empty = get_typestore(Stores.EMPTY)
    with AnyReader([our_bag], default_typestore=empty) as reader:
        by_topic = {c.topic: c for c in reader.connections}
        assert {t: (c.msgtype, c.msgcount) for t, c in by_topic.items()} == {
            "/floorplan_localizer/alignment": ("floorplan_localizer/msg/ChunkAlignment", 3),
            "/floorplan_pose": ("geometry_msgs/msg/PoseWithCovarianceStamped", 3),
            "/tf": ("tf2_msgs/msg/TFMessage", 3),
            "/tf_static": ("tf2_msgs/msg/TFMessage", 1),
            "/floorplan_localizer/density_map": ("sensor_msgs/msg/Image", 1),
        }
        for latched in ("/floorplan_pose", "/tf_static"):
            (qos,) = by_topic[latched].ext.offered_qos_profiles
            assert qos.reliability == QosReliability.RELIABLE
            assert qos.durability == QosDurability.TRANSIENT_LOCAL
            assert qos.depth == 1
        (qos,) = by_topic["/tf"].ext.offered_qos_profiles
        assert qos.durability == QosDurability.VOLATILE
        assert reader.message_count == 11
        assert reader.start_time == bh.START_NS
        assert reader.duration == 200_000_000 + 1  # rosbags: end - start + 1

        seen = {}
        for connection, stamp, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            seen.setdefault(connection.topic, []).append((stamp, msg))

    chunks = seen["/floorplan_localizer/alignment"]
    assert [m.chunk_id for _, m in chunks] == [0, 1, 2]
    assert [m.status for _, m in chunks] == ["ok", "too few inliers", "ok"]
    for k, (stamp, chunk) in enumerate(chunks):
        assert stamp == bh.START_NS + k * 100_000_000
        assert chunk.header.stamp.sec == 1_700_000_000
        assert chunk.header.stamp.nanosec == k * 100_000_000
        assert chunk.header.frame_id == "map"
        assert chunk.scale == pytest.approx(0.05 + 0.01 * k, abs=0)
        assert chunk.yaw == -0.3 * k and chunk.tx == 12.5 + k and chunk.ty == -3.25
        assert (chunk.num_inliers, chunk.num_correspondences) == (40 + k, 100 + k)
        assert (chunk.matcher, chunk.gravity_source) == ("classical", "upright")
        assert len(chunk.view_poses) == 2
        assert chunk.state == ("NOT_LOCALIZED" if k == 1 else "LOCALIZED")
        assert chunk.probability == pytest.approx(0.5 + 0.1 * k, abs=1e-12)
        assert chunk.num_hypotheses == 1 + k
        assert chunk.view_poses[1].pose.position.x == 2.0 + k
        assert chunk.view_poses[0].header.stamp == chunk.header.stamp
    poses = seen["/floorplan_pose"]
    cov = poses[2][1].pose.covariance
    assert cov.shape == (36,) and cov[0] == pytest.approx(0.03) and cov[35] == 0.003
    assert poses[1][1].pose.pose.orientation.z == pytest.approx(np.sin(0.1))
    (tf_static,) = seen["/tf_static"]
    (transform,) = tf_static[1].transforms
    assert (transform.header.frame_id, transform.child_frame_id) == ("base_link", "camera_optical")
    assert transform.transform.translation.z == 1.2
    assert [m.transforms[0].transform.translation.x for _, m in seen["/tf"]] == [0.0, 1.0, 2.0]
    ((_, image),) = seen["/floorplan_localizer/density_map"]
    assert (image.encoding, image.height, image.width, image.step) == ("mono8", 3, 4, 4)
    assert image.data.reshape(3, 4).tolist() == [[10 * r + c for c in range(4)] for r in range(3)]


def test_our_schemas_match_rosbags_definitions(our_bag):
    """Field lists parsed from our embedded schemas equal rosbags' Jazzy store; ChunkAlignment
    parsed from msg/ChunkAlignment.msg with get_types_from_msg equals the embedded one."""
    jazzy = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([our_bag], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        embedded = reader.typestore.fielddefs
    for name in ("geometry_msgs/msg/PoseWithCovarianceStamped", "tf2_msgs/msg/TFMessage",
                 "sensor_msgs/msg/Image", "std_msgs/msg/Header", "geometry_msgs/msg/Pose"):
        assert embedded[name][1] == jazzy.fielddefs[name][1], name
    text = (REPO / "msg" / "ChunkAlignment.msg").read_text()
    own = get_types_from_msg(text, "floorplan_localizer/msg/ChunkAlignment")
    assert own["floorplan_localizer/msg/ChunkAlignment"][1] == \
        embedded["floorplan_localizer/msg/ChunkAlignment"][1]


def test_same_messages_give_identical_files(tmp_path):
    outs = []
    for name in ("a", "b"):
        out = tmp_path / name / "bag"
        proc = subprocess.run([str(bh.example("bag_write_sample")), str(out)])
        assert proc.returncode == 0
        outs.append(out)
    assert (outs[0] / "bag_0.mcap").read_bytes() == (outs[1] / "bag_0.mcap").read_bytes()
    assert (outs[0] / "metadata.yaml").read_text() == (outs[1] / "metadata.yaml").read_text()


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_truncated_bags_give_good_records_then_an_error(tmp_path, storage):
    # Enough payload that the cut lands after many complete records.
    T = bh.TYPESTORE.types
    messages = []
    for k in range(60):
        stamp = bh.START_NS + k * 1000
        messages.append((
            "/camera/image_raw", "sensor_msgs/msg/Image", stamp,
            T["sensor_msgs/msg/Image"](
                header=bh._header(stamp, "cam"), height=16, width=64, encoding="mono8",
                is_bigendian=0, step=64, data=np.full(1024, k, dtype=np.uint8)),
        ))
    bag = tmp_path / f"cut_{storage}"
    bh.write_rosbags_bag(bag, storage, messages)
    source = bh.storage_file(bag)
    cut = tmp_path / f"cut{source.suffix}"
    data = source.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    proc = bh.dump(cut)
    assert proc.returncode != 0
    lines = [json.loads(line) for line in proc.stdout.splitlines()]
    assert str(cut) in proc.stderr
    if storage == "mcap":
        assert "byte offset" in proc.stderr
    else:
        assert "message index" in proc.stderr
    assert len(lines) >= 10, proc.stderr  # the good records before the cut came out
    assert all(line["message"]["data"] == [i] * 1024 for i, line in enumerate(lines))
    assert f"after {len(lines)} messages" in proc.stderr or f"index {len(lines)}" in proc.stderr


def test_flipped_bytes_in_our_mcap_are_reported(our_bag, tmp_path):
    damaged = tmp_path / "damaged.mcap"
    data = bytearray((our_bag / "sample_0.mcap").read_bytes())
    middle = len(data) // 2
    for i in range(middle, middle + 8):
        data[i] ^= 0xFF
    damaged.write_bytes(bytes(data))
    proc = bh.dump(damaged)
    assert proc.returncode != 0
    assert str(damaged) in proc.stderr and "byte offset" in proc.stderr, proc.stderr
