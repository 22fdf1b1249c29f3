"""msg/ChunkAlignment.msg read by the real ROS 2 rosidl tool chain (rosidl_adapter from the
Jazzy wheels): it parses, converts to the IDL that rosidl_generate_interfaces would build from
the package CMakeLists.txt, and matches the Cyclone type the interop tests decode ~/alignment with.
(No DDS here: runs anywhere .venv-ros exists.)"""

from __future__ import annotations

import dataclasses
import pathlib

from rosidl_adapter.msg import convert_msg_to_idl
from rosidl_adapter.parser import parse_message_string

import conftest  # noqa: F401  (puts tests/python on sys.path)
from dds_types import CHUNK_ALIGNMENT_FIELDS, ChunkAlignment_

ROOT = pathlib.Path(__file__).resolve().parents[2]
MSG_DIR = ROOT / "msg"


def test_rosidl_parses_every_msg_file():
    files = sorted(MSG_DIR.glob("*.msg"))
    assert [f.stem for f in files] == ["ChunkAlignment"]
    for path in files:
        spec = parse_message_string("floorplan_localizer", path.stem, path.read_text())
        assert spec.base_type.pkg_name == "floorplan_localizer"
        assert spec.base_type.type == path.stem


def test_chunk_alignment_fields_match_the_dds_type():
    text = (MSG_DIR / "ChunkAlignment.msg").read_text()
    spec = parse_message_string("floorplan_localizer", "ChunkAlignment", text)
    parsed = [(str(f.type), f.name) for f in spec.fields]
    assert parsed == CHUNK_ALIGNMENT_FIELDS
    assert [f.name for f in dataclasses.fields(ChunkAlignment_)] == [n for _, n in parsed]
    assert spec.constants == []


def test_rosidl_adapter_writes_the_idl(tmp_path):
    out = convert_msg_to_idl(MSG_DIR, "floorplan_localizer",
                             pathlib.Path("ChunkAlignment.msg"), tmp_path / "msg")
    idl = out.read_text(encoding="iso-8859-1")
    assert out.name == "ChunkAlignment.idl"
    assert "module floorplan_localizer {" in idl and "module msg {" in idl
    assert '#include "std_msgs/msg/Header.idl"' in idl
    assert '#include "geometry_msgs/msg/PoseStamped.idl"' in idl
    assert "sequence<geometry_msgs::msg::PoseStamped> view_poses;" in idl
    assert "double scale;" in idl and "uint32 num_inliers;" in idl


def test_cyclone_type_decodes_the_nodes_cdr(tmp_path):
    """The node's ChunkAlignment bytes (from a replay's output bag, the same encoder the live
    node uses) decode with the Cyclone IDL type as rosbags decodes them from the .msg text."""
    import subprocess

    import sim_bag
    from conftest import binary_path
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    sim = sim_bag.write_bag(tmp_path, "mcap", sim_bag.SimConfig(num_views=10, max_views=5))
    out = tmp_path / "out"
    proc = subprocess.run([str(binary_path()), "replay", str(sim.bag), "--params", str(sim.params),
                           "--output", str(out)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    pairs = []
    with AnyReader([out], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        conns = [c for c in reader.connections
                 if c.msgtype == "floorplan_localizer/msg/ChunkAlignment"]
        for connection, _, data in reader.messages(connections=conns):
            pairs.append((bytes(data), reader.deserialize(data, connection.msgtype)))
    assert len(pairs) == 2
    for raw, reference in pairs:
        ours = ChunkAlignment_.deserialize(raw)
        assert ours.chunk_id == reference.chunk_id and ours.status == reference.status
        assert ours.header.frame_id == reference.header.frame_id
        assert (ours.scale, ours.yaw, ours.tx, ours.ty) == (
            reference.scale, reference.yaw, reference.tx, reference.ty)
        assert ours.matcher == reference.matcher
        assert len(ours.view_poses) == len(reference.view_poses) == 5
        for a, b in zip(ours.view_poses, reference.view_poses):
            assert a.header.stamp.nanosec == b.header.stamp.nanosec
            assert a.pose.position.x == b.pose.position.x
            assert a.pose.orientation.w == b.pose.orientation.w
