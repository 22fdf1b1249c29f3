"""End-to-end `floorplan_localizer replay` on bags written by Python `rosbags` (method.md §3.4).

The bags come from `sim_bag.py` (numpy ray casting, `rosbags` writer: independent of our bag
writer and of any Rust simulator); the output is read back with `rosbags` (`AnyReader`, types
from the embedded schemas; ChunkAlignment also decoded with the definition parsed from
`msg/ChunkAlignment.msg` by `get_types_from_msg`). Checked, for MCAP and sqlite3 inputs:
- the topics and types of method.md §3.2, latched `floorplan_pose`;
- one ChunkAlignment per chunk, status ok, view_poses stamped with the image stamps, each pose
  within 0.1 m and 3 deg of the generated truth (the ground-truth matcher is nearly exact);
- floorplan_pose (base_link in map) and map -> odom against the known truth;
- the report's JSON metrics (coverage 1.0, recalls 1.0) and its per-view errors against
  errors computed here with numpy from the published poses;
- two replays give byte-identical output files;
- broken inputs (no CameraInfo, no floorplan, wrong depth encoding, truncated storage) never
  panic, and the reason shows in stderr or in the output bag.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import subprocess

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

import sim_bag as sb

REPO = pathlib.Path(__file__).resolve().parents[2]
ALIGNMENT_TYPE = "floorplan_localizer/msg/ChunkAlignment"
EXPECTED_TOPICS = {
    "/floorplan_pose": "geometry_msgs/msg/PoseWithCovarianceStamped",
    "/floorplan_localizer/alignment": ALIGNMENT_TYPE,
    "/floorplan_localizer/density_map": "sensor_msgs/msg/Image",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}
POSITION_TOLERANCE_M = 0.1
ANGLE_TOLERANCE_DEG = 3.0
PANIC_EXIT = 101  # Rust's exit status after a panic


@dataclasses.dataclass
class Replayed:
    """One replay: the process, and the output bag as rosbags reads it."""

    sim: sb.SimBag
    out: pathlib.Path
    report: pathlib.Path | None
    proc: subprocess.CompletedProcess
    types: dict[str, str]  # topic -> type
    qos: dict[str, list]  # topic -> offered QoS profiles
    messages: dict[str, list]  # topic -> [(log time ns, message)]
    raw_alignments: list[bytes]

    def of(self, topic: str) -> list:
        return [msg for _, msg in self.messages.get(topic, [])]

    @property
    def alignments(self) -> list:
        return self.of("/floorplan_localizer/alignment")


def replay(run, sim: sb.SimBag, out: pathlib.Path, report: pathlib.Path | None = None,
           check: bool = True) -> Replayed:
    args = ["replay", sim.bag, "--params", sim.params, "--output", out]
    if report is not None:
        args += ["--report", report]
    proc = run(*args, check=check)
    assert proc.returncode != PANIC_EXIT and "panicked" not in proc.stderr, proc.stderr
    return read_output(sim, out, report, proc)


def read_output(sim, out, report, proc) -> Replayed:
    types, qos, messages, raw = {}, {}, {}, []
    if out.exists():
        with AnyReader([out], default_typestore=get_typestore(Stores.EMPTY)) as reader:
            for c in reader.connections:
                types[c.topic] = c.msgtype
                qos[c.topic] = c.ext.offered_qos_profiles
            for connection, log_time, data in reader.messages():
                msg = reader.deserialize(data, connection.msgtype)
                messages.setdefault(connection.topic, []).append((log_time, msg))
                if connection.msgtype == ALIGNMENT_TYPE:
                    raw.append(bytes(data))
    return Replayed(sim, out, report, proc, types, qos, messages, raw)


# ---------------------------------------------------------------------------------------------
# Helpers


def stamp_ns(stamp) -> int:
    return stamp.sec * sb.NS_PER_S + stamp.nanosec


def pose_matrix(pose) -> np.ndarray:
    q, p = pose.orientation, pose.position
    return sb.rigid(sb.matrix_from_quat(q.x, q.y, q.z, q.w), (p.x, p.y, p.z))


def transform_matrix(transform) -> np.ndarray:
    q, t = transform.rotation, transform.translation
    return sb.rigid(sb.matrix_from_quat(q.x, q.y, q.z, q.w), (t.x, t.y, t.z))


def rotation_error_deg(a: np.ndarray, b: np.ndarray) -> float:
    cos = (np.trace(a[:3, :3].T @ b[:3, :3]) - 1.0) / 2.0
    return math.degrees(math.acos(float(np.clip(cos, -1.0, 1.0))))


def heading_error_deg(a: np.ndarray, b: np.ndarray) -> float:
    """method.md §4 angular error: optical z axes projected on the floor plane, wrapped to [0, 180]."""
    ya = math.atan2(a[1, 2], a[0, 2])
    yb = math.atan2(b[1, 2], b[0, 2])
    return abs(math.degrees(math.remainder(ya - yb, 2 * math.pi)))


def strings_in(value):
    """Every string inside a deserialized message (nested messages and arrays included)."""
    if isinstance(value, str):
        yield value
    elif dataclasses.is_dataclass(value):
        for field in dataclasses.fields(value):
            if field.name != "__msgtype__":
                yield from strings_in(getattr(value, field.name))
    elif isinstance(value, (list, tuple)):
        for item in value:
            yield from strings_in(item)


def texts(run: Replayed) -> set[str]:
    """stderr lines and every string published in the output bag."""
    out = {line.strip() for line in run.proc.stderr.splitlines() if line.strip()}
    for records in run.messages.values():
        for _, msg in records:
            out.update(strings_in(msg))
    return out


def squeeze(text: str) -> str:
    """Lowercase without `_`, `/` and spaces: "CameraInfo", "camera_info" and "camera info"
    all read "camerainfo"."""
    return "".join(c for c in text.lower() if c not in "_/ ")


def assert_reason(bad: Replayed, good: Replayed, *markers: str) -> None:
    """Some line of the bad run that the good run does not have names every marker."""
    new = texts(bad) - texts(good)
    hits = [s for s in new if all(squeeze(m) in squeeze(s) for m in markers)]
    assert hits, f"no stderr line or output string names {markers}; new: {sorted(new)[:30]}"


def views_by_stamp(sim: sb.SimBag) -> dict[int, sb.View]:
    return {view.stamp_ns: view for view in sim.views}


def posed_views(run: Replayed) -> list[tuple[int, np.ndarray]]:
    """(image stamp, map_from_optical) of every published view pose, in publication order."""
    out = []
    for alignment in run.alignments:
        for pose in alignment.view_poses:
            out.append((stamp_ns(pose.header.stamp), pose_matrix(pose.pose)))
    return out


def assert_no_pose_published(run: Replayed) -> None:
    assert not run.of("/floorplan_pose"), "a broken input still gave a floorplan_pose"
    assert all(a.status != "ok" for a in run.alignments)


# ---------------------------------------------------------------------------------------------
# The good runs (one replay per storage, shared by the tests below)


@pytest.fixture(scope="module", params=["mcap", "sqlite3"])
def good(request, tmp_path_factory, run_fpl_shared) -> Replayed:
    folder = tmp_path_factory.mktemp(f"good_{request.param}")
    sim = sb.write_bag(folder, request.param)
    return replay(run_fpl_shared, sim, folder / "out", folder / "report")


@pytest.fixture(scope="module")
def baseline(tmp_path_factory, run_fpl_shared) -> Replayed:
    """A good MCAP run without report: what a healthy replay says, to diff bad runs against."""
    folder = tmp_path_factory.mktemp("baseline")
    return replay(run_fpl_shared, sb.write_bag(folder, "mcap"), folder / "out")


def test_generator_is_deterministic_and_sane(tmp_path):
    first = sb.write_bag(tmp_path / "a", "mcap")
    second = sb.write_bag(tmp_path / "b", "mcap")
    assert first.storage_file.read_bytes() == second.storage_file.read_bytes()
    assert first.params.read_text() == second.params.read_text()
    plan = first.floorplan
    dark = plan.image[..., 0] == 0
    assert 0.02 < dark.mean() < 0.3  # walls drawn, most of the drawing white
    for view in first.views:
        valid = view.depth_m[view.depth_m > 0]
        assert valid.size > 0.9 * view.depth_m.size
        assert 0.1 < valid.min() and valid.max() < 15.0
        centre = view.map_from_optical[:3, 3]
        assert abs(centre[2] - first.config.camera_height_m) < 0.05
        u, v = sb.plan_px_from_map(plan, centre[:2])
        assert plan.image[int(v), int(u), 0] == 255  # the camera stands in free space
        assert abs(view.map_from_optical[2, 2]) < 0.05  # looks horizontally
    with AnyReader([first.bag], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        latched = {c.topic: c.ext.offered_qos_profiles[0] for c in reader.connections}
    n = first.config.num_views
    assert counts == {"/floorplan": 1, "/tf_static": 1, "/tf": n, "/camera/camera_info": n,
                      "/camera/depth/image_raw": n, "/ground_truth/camera_pose": n}
    assert latched["/floorplan"].durability == QosDurability.TRANSIENT_LOCAL
    assert latched["/camera/depth/image_raw"].reliability == QosReliability.BEST_EFFORT


def distance_to_surfaces(world: sb.World, points: np.ndarray) -> np.ndarray:
    """Distance of each map point to the nearest box face, floor or ceiling."""
    best = np.minimum(np.abs(points[:, 2]), np.abs(points[:, 2] - sb.CEILING_M))
    for box in world.solids:
        lo, hi = np.array(box.lo), np.array(box.hi)
        outside = np.linalg.norm(np.maximum(np.maximum(lo - points, points - hi), 0.0), axis=1)
        inside = np.min(np.minimum(points - lo, hi - points), axis=1)
        best = np.minimum(best, np.where(outside > 0, outside, np.abs(inside)))
    return best


def test_depth_back_projects_onto_the_world(tmp_path):
    """The bag's depth, CameraInfo and TF chain put every valid pixel on a surface."""
    sim = sb.write_bag(tmp_path, "mcap")
    store = get_typestore(Stores.EMPTY)
    with AnyReader([sim.bag], default_typestore=store) as reader:
        records = [(c.topic, reader.deserialize(d, c.msgtype)) for c, _, d in reader.messages()]
    (static,) = [m for t, m in records if t == "/tf_static"]
    chain = {t.child_frame_id: (t.header.frame_id, transform_matrix(t.transform))
             for t in static.transforms}
    parent, link_from_optical = chain[sb.OPTICAL_FRAME]
    base, base_from_link = chain[parent]
    assert base == sb.BASE_FRAME
    odom = [m.transforms[0] for t, m in records if t == "/tf"]
    infos = [m for t, m in records if t == "/camera/camera_info"]
    depths = [m for t, m in records if t == "/camera/depth/image_raw"]
    truths = [m for t, m in records if t == "/ground_truth/camera_pose"]
    for tf, info, depth, truth in zip(odom, infos, depths, truths, strict=True):
        assert stamp_ns(tf.header.stamp) == stamp_ns(depth.header.stamp)
        assert stamp_ns(truth.header.stamp) == stamp_ns(depth.header.stamp)
        map_from_optical = (sim.map_from_odom @ transform_matrix(tf.transform)
                            @ base_from_link @ link_from_optical)
        assert np.allclose(map_from_optical, pose_matrix(truth.pose), atol=1e-9)
        k = np.asarray(info.k).reshape(3, 3)
        mm = np.frombuffer(depth.data.tobytes(), dtype="<u2").reshape(depth.height, depth.width)
        v, u = np.nonzero(mm)
        z = mm[v, u] / 1000.0
        rays = np.stack([(u - k[0, 2]) / k[0, 0] * z, (v - k[1, 2]) / k[1, 1] * z, z], axis=1)
        points = rays @ map_from_optical[:3, :3].T + map_from_optical[:3, 3]
        tolerance = 4 * sim.config.depth_noise_fraction * z + 0.002
        assert np.mean(distance_to_surfaces(sim.world, points) < tolerance) > 0.99


def test_output_has_the_spec_topics(good):
    for topic, msgtype in EXPECTED_TOPICS.items():
        assert good.types.get(topic) == msgtype, (topic, good.types)
    (profile,) = good.qos["/floorplan_pose"]
    assert profile.reliability == QosReliability.RELIABLE
    assert profile.durability == QosDurability.TRANSIENT_LOCAL
    assert profile.depth == 1
    metadata = (good.out / "metadata.yaml").read_text()
    assert "storage_identifier: mcap" in metadata


def test_one_ok_alignment_per_chunk_with_the_image_stamps(good):
    sim = good.sim
    max_views = sim.config.max_views
    expected_chunks = math.ceil(sim.config.num_views / max_views)
    alignments = good.alignments
    assert [a.chunk_id for a in alignments] == list(range(expected_chunks))
    assert [a.status for a in alignments] == ["ok"] * expected_chunks
    stamps = sim.image_stamps
    for k, alignment in enumerate(alignments):
        chunk_stamps = stamps[k * max_views:(k + 1) * max_views]
        assert alignment.num_views == len(chunk_stamps) == len(alignment.view_poses)
        assert [stamp_ns(p.header.stamp) for p in alignment.view_poses] == chunk_stamps
        assert stamp_ns(alignment.header.stamp) == chunk_stamps[-1]
        assert alignment.header.frame_id == "map"
        assert all(p.header.frame_id == "map" for p in alignment.view_poses)
        assert alignment.scale == pytest.approx(1.0, abs=1e-6)  # known scale, metric depth
        assert alignment.num_inliers >= 10
        assert alignment.matcher == "ground_truth"
        assert alignment.gravity_source == "odom"
    assert [stamp for stamp, _ in posed_views(good)] == stamps


def test_alignment_decodes_the_same_with_the_msg_file_definition(good):
    store = get_typestore(Stores.ROS2_JAZZY)
    text = (REPO / "msg" / "ChunkAlignment.msg").read_text()
    store.register(get_types_from_msg(text, ALIGNMENT_TYPE))
    assert len(good.raw_alignments) == len(good.alignments) > 0
    for raw, embedded in zip(good.raw_alignments, good.alignments):
        own = store.deserialize_cdr(raw, ALIGNMENT_TYPE)
        for field in ("chunk_id", "num_views", "status", "scale", "yaw", "tx", "ty", "score",
                      "num_inliers", "num_correspondences", "matcher", "gravity_source"):
            assert getattr(own, field) == getattr(embedded, field), field
        assert len(own.view_poses) == len(embedded.view_poses)


def test_view_poses_match_the_truth_on_the_plan(good):
    truth = views_by_stamp(good.sim)
    for stamp, estimate in posed_views(good):
        true = truth[stamp].map_from_optical
        error_m = np.linalg.norm(estimate[:2, 3] - true[:2, 3])
        assert error_m < POSITION_TOLERANCE_M, (stamp, error_m)
        assert heading_error_deg(estimate, true) < ANGLE_TOLERANCE_DEG, stamp


def test_view_orientations_match_the_truth_in_3d(good):
    truth = views_by_stamp(good.sim)
    for stamp, estimate in posed_views(good):
        error_deg = rotation_error_deg(estimate, truth[stamp].map_from_optical)
        assert error_deg < ANGLE_TOLERANCE_DEG, (stamp, error_deg)


def test_view_positions_match_the_truth_in_3d(good):
    truth = views_by_stamp(good.sim)
    for stamp, estimate in posed_views(good):
        true = truth[stamp].map_from_optical
        error_m = np.linalg.norm(estimate[:3, 3] - true[:3, 3])
        assert error_m < POSITION_TOLERANCE_M, (stamp, estimate[:3, 3], true[:3, 3])


def test_floorplan_pose_is_base_link_at_the_newest_view(good):
    sim = good.sim
    truth = views_by_stamp(sim)
    poses = good.of("/floorplan_pose")
    assert len(poses) == len(good.alignments)
    for pose, alignment in zip(poses, good.alignments):
        stamp = stamp_ns(pose.header.stamp)
        assert stamp == stamp_ns(alignment.header.stamp)
        assert pose.header.frame_id == "map"
        estimate = pose_matrix(pose.pose.pose)
        true = truth[stamp].map_from_base
        assert np.linalg.norm(estimate[:2, 3] - true[:2, 3]) < POSITION_TOLERANCE_M
        yaw_error = math.remainder(math.atan2(estimate[1, 0], estimate[0, 0])
                                   - math.atan2(true[1, 0], true[0, 0]), 2 * math.pi)
        assert abs(math.degrees(yaw_error)) < ANGLE_TOLERANCE_DEG
        covariance = np.asarray(pose.pose.covariance).reshape(6, 6)
        assert np.all(np.isfinite(covariance)) and np.all(np.diag(covariance) >= 0)
        assert np.allclose(covariance, covariance.T)


def test_map_to_odom_is_the_known_offset(good):
    x, y, yaw = good.sim.config.map_from_odom
    transforms = [t for msg in good.of("/tf") for t in msg.transforms]
    assert len(transforms) == len(good.alignments)
    chunk_stamps = {stamp_ns(a.header.stamp) for a in good.alignments}
    for t in transforms:
        assert (t.header.frame_id, t.child_frame_id) == ("map", "odom")
        assert stamp_ns(t.header.stamp) in chunk_stamps
        m = transform_matrix(t.transform)
        assert math.hypot(m[0, 3] - x, m[1, 3] - y) < POSITION_TOLERANCE_M
        assert m[2, 3] == 0.0  # planar (method.md §3.2, REP-105)
        assert abs(m[2, 2] - 1.0) < 1e-9
        got_yaw = math.atan2(m[1, 0], m[0, 0])
        assert abs(math.degrees(math.remainder(got_yaw - yaw, 2 * math.pi))) < ANGLE_TOLERANCE_DEG


def test_density_maps_and_diagnostics(good):
    maps = good.of("/floorplan_localizer/density_map")
    assert len(maps) == len(good.alignments)
    for image, alignment in zip(maps, good.alignments):
        assert (image.encoding, image.width, image.height, image.step) == ("mono8", 512, 512, 512)
        assert stamp_ns(image.header.stamp) == stamp_ns(alignment.header.stamp)
        pixels = np.asarray(image.data).reshape(512, 512)
        assert pixels.min() == 0  # the densest pixel is black (method.md §1.3 normalisation)
        assert (pixels < 255).sum() > 300  # the walls were seen (5 views of 40 x 30 points)
        assert (pixels == 255).mean() > 0.9  # and most of the map is empty
    diagnostics = good.of("/diagnostics")
    assert len(diagnostics) >= len(good.alignments)
    last = diagnostics[-1]
    assert last.status and all(s.level == 0 for s in last.status), last  # all OK


def test_report_metrics(good):
    report = json.loads((good.report / "report.json").read_text())
    overall = report["metrics"]["overall"]
    assert overall["coverage"] == 1.0
    assert all(r["recall"] == 1.0 for r in overall["angular_recall"])
    assert all(r["recall"] == 1.0 for r in overall["positional_recall"])
    assert overall["combined_recall"] == 1.0
    metric = {r["threshold"]: r["recall"] for r in overall["metric_recall"]}
    assert metric[0.1] >= 0.9 and metric[0.5] == 1.0 and metric[1.0] == 1.0
    assert overall["combined_metric_recall"] == 1.0
    assert (good.report / "report.md").exists()


def test_report_view_errors_equal_numpy(good):
    """The report's per-view errors against method.md §4 computed here from the published poses."""
    report = json.loads((good.report / "report.json").read_text())
    truth = views_by_stamp(good.sim)
    estimates = dict(posed_views(good))
    rows = {row["stamp_ns"]: row for row in report["views"]}
    assert sorted(rows) == good.sim.image_stamps
    for stamp, row in rows.items():
        assert row["posed"]
        true, estimate = truth[stamp].map_from_optical, estimates[stamp]
        assert row["angular_error_deg"] == pytest.approx(heading_error_deg(estimate, true),
                                                         abs=1e-6)
        planar_m = float(np.linalg.norm(estimate[:2, 3] - true[:2, 3]))
        assert row["position_error_m"] == pytest.approx(planar_m, abs=1e-6)
        height, width = good.sim.floorplan.image.shape[:2]
        diagonal_m = max(width, height) * math.sqrt(2) * good.sim.floorplan.resolution_m
        assert row["positional_error"] == pytest.approx(planar_m / diagonal_m, abs=1e-9)


def test_32fc1_depth_gives_the_same_accuracy(tmp_path, run_fpl):
    sim = sb.write_bag(tmp_path, "mcap", sb.SimConfig(depth_encoding="32FC1"))
    run = replay(run_fpl, sim, tmp_path / "out")
    assert [a.status for a in run.alignments] == ["ok"] * 3
    truth = views_by_stamp(sim)
    for stamp, estimate in posed_views(run):
        assert np.linalg.norm(estimate[:2, 3] - truth[stamp].map_from_optical[:2, 3]) < 0.1


# ---------------------------------------------------------------------------------------------
# Reproducibility


def test_two_replays_write_identical_bytes(tmp_path, run_fpl):
    sim = sb.write_bag(tmp_path, "mcap")
    outs = []
    for name in ("first", "second"):
        out = tmp_path / name / "out"  # same basename: metadata.yaml names the files
        out.parent.mkdir()
        replay(run_fpl, sim, out)
        outs.append(out)
    files = [sorted(p.name for p in out.iterdir()) for out in outs]
    assert files[0] == files[1] and any(name.endswith(".mcap") for name in files[0])
    for name in files[0]:
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name


# ---------------------------------------------------------------------------------------------
# Broken inputs


def test_missing_camera_info_is_reported(tmp_path, run_fpl, baseline):
    sim = sb.write_bag(tmp_path, "mcap", sb.SimConfig(camera_info=False))
    run = replay(run_fpl, sim, tmp_path / "out", check=False)
    assert not posed_views(run)
    assert_no_pose_published(run)
    assert_reason(run, baseline, "camera info")


def test_missing_floorplan_rejects_every_chunk(tmp_path, run_fpl, baseline):
    sim = sb.write_bag(tmp_path, "mcap", sb.SimConfig(floorplan=False))
    run = replay(run_fpl, sim, tmp_path / "out", check=False)
    assert len(run.alignments) == 3  # every chunk still gives one ChunkAlignment
    assert_no_pose_published(run)
    assert all("floorplan" in a.status.lower() for a in run.alignments), \
        [a.status for a in run.alignments]
    assert not [t for msg in run.of("/tf") for t in msg.transforms]  # no map -> odom


def test_wrong_depth_encoding_skips_those_views(tmp_path, run_fpl, baseline):
    bad = tuple(range(5))  # the first chunk's worth of views arrive as rgb8
    sim = sb.write_bag(tmp_path, "mcap", sb.SimConfig(wrong_encoding_views=bad))
    run = replay(run_fpl, sim, tmp_path / "out", check=False)
    assert_reason(run, baseline, "rgb8")
    stamps = [stamp for stamp, _ in posed_views(run)]
    assert stamps == sim.image_stamps[len(bad):]  # the good views still go through
    assert all(a.status == "ok" for a in run.alignments)


def test_all_views_with_wrong_encoding_publish_no_pose(tmp_path, run_fpl, baseline):
    sim = sb.write_bag(tmp_path, "mcap", sb.SimConfig(wrong_encoding_views=tuple(range(15))))
    run = replay(run_fpl, sim, tmp_path / "out", check=False)
    assert not posed_views(run)
    assert_no_pose_published(run)
    assert_reason(run, baseline, "rgb8")


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_truncated_bag_fails_after_processing_what_was_read(tmp_path, run_fpl, storage):
    sim = sb.write_bag(tmp_path, storage, sb.SimConfig(truncate_fraction=0.8))
    run = replay(run_fpl, sim, tmp_path / "out", check=False)
    assert run.proc.returncode != 0
    errors = [line for line in run.proc.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and sim.storage_file.name in errors[0], run.proc.stderr
    stamps = [stamp for stamp, _ in posed_views(run)]
    assert run.alignments and run.alignments[0].status == "ok"
    assert 5 <= len(stamps) < sim.config.num_views
    assert stamps == sim.image_stamps[:len(stamps)]  # the views before the cut, in order
