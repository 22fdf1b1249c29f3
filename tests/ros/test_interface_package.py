"""msg/ChunkAlignment.msg read by the real ROS 2 rosidl tool chain (rosidl_adapter from the
Jazzy wheels): it parses, converts to the IDL that rosidl_generate_interfaces would build from
msg/CMakeLists.txt, and matches the Cyclone type the interop tests decode ~/alignment with.
(No DDS here: runs anywhere .venv-ros exists.)"""

from __future__ import annotations

import dataclasses
import pathlib

from rosidl_adapter.msg import convert_msg_to_idl
from rosidl_adapter.parser import parse_message_string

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
