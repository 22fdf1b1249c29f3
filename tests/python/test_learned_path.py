"""The learned path from camera photos alone, through `replay`, with the fixture ONNX models
of tools/make_fixture_models.py run by ONNX Runtime.

A simulated spin recording (10 photos turning in place at each of 3 spots, 518 x 392 RGB
whose R and G channels carry the depth code) is cut down by `rosbags` to its photos and its
floorplan: no depth, CameraInfo, TF or IMU reach the node. The pi3 (or VGGT) fixture turns
the photos into the scene's true geometry in its output layout; the node must batch, decode
(SVD of the raw camera head, VGGT's pose encoding), level, match and publish poses that
match the truth. A missing model or runtime must fail with a message that says what to do.
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Writer
from rosbags.typesys import Stores, get_typestore

REPO = pathlib.Path(__file__).resolve().parents[2]
KEEP_TOPICS = {"/camera/image_raw", "/floorplan", "/ground_truth/camera_pose"}
ALIGNMENT = "/floorplan_localizer/alignment"


def photos_only(src: pathlib.Path, dst: pathlib.Path) -> set[str]:
    """Copies the photo, floorplan and ground-truth topics of `src` into a new bag."""
    with AnyReader([src], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = [c for c in reader.connections if c.topic in KEEP_TOPICS]
        with Writer(dst, version=9) as writer:
            out = {
                c.id: writer.add_connection(c.topic, c.msgtype, typestore=get_typestore(
                    Stores.ROS2_JAZZY), offered_qos_profiles=c.ext.offered_qos_profiles)
                for c in conns
            }
            for c, t, data in reader.messages(connections=conns):
                writer.write(out[c.id], t, data)
        return {c.topic for c in conns}


@pytest.fixture(scope="module")
def scene(tmp_path_factory, run_fpl_shared):
    root = tmp_path_factory.mktemp("learned")
    sim = root / "sim"
    run_fpl_shared("simulate", "--world", "rooms", "--trajectory", "spins", "--spin-views", "10",
                   "--views", "30", "--camera", "518x392", "--focal", "300", "--rgb", "raw",
                   "--truth", "--seed", "1", "--out", sim)
    models = root / "models"
    subprocess.run([sys.executable, REPO / "tools" / "make_fixture_models.py", "--out", models,
                    "--truth", sim / "truth.json", "--no-reference"], check=True, timeout=300)
    photos = root / "photos"
    topics = photos_only(sim / "bag", photos)
    assert topics == KEEP_TOPICS
    truth = json.loads((sim / "truth.json").read_text())
    return {"root": root, "sim": sim, "models": models, "photos": photos, "truth": truth}


def replay(run, scene, name: str, overrides: list[str], check=True, env=None):
    out = scene["root"] / name
    args = ["replay", scene["photos"], "--params", scene["sim"] / "params.yaml", "--output", out]
    for o in overrides:
        args += ["-p", o]
    proc = subprocess.run([str(run), *map(str, args)], capture_output=True, text=True,
                          timeout=600, cwd=REPO, env=env)
    if check:
        assert proc.returncode == 0, proc.stderr
    return out, proc


def alignments(out: pathlib.Path) -> list:
    with AnyReader([out], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        conns = [c for c in reader.connections if c.topic == ALIGNMENT]
        return [reader.deserialize(d, c.msgtype) for c, _, d in reader.messages(connections=conns)]


def pose_matrix(p) -> np.ndarray:
    q = p.orientation
    x, y, z, w = q.x, q.y, q.z, q.w
    r = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = [p.position.x, p.position.y, p.position.z]
    return m


def check_poses(scene, msgs, tol_m=0.3, tol_deg=5.0) -> int:
    truth = {v["stamp_ns"]: np.array(v["map_from_camera"]).reshape(4, 4)
             for v in scene["truth"]["views"]}
    assert len(msgs) == 3, [m.status for m in msgs]
    posed = 0
    for m in msgs:
        if m.status != "ok":
            continue
        for ps in m.view_poses:
            stamp = ps.header.stamp.sec * 1_000_000_000 + ps.header.stamp.nanosec
            got, want = pose_matrix(ps.pose), truth[stamp]
            assert np.linalg.norm(got[:2, 3] - want[:2, 3]) < tol_m, (m.chunk_id, got, want)
            # The optical axis' heading on the floorplan.
            heading = np.degrees(np.arctan2(got[1, 2], got[0, 2]) - np.arctan2(want[1, 2], want[0, 2]))
            assert abs((heading + 180) % 360 - 180) < tol_deg, (m.chunk_id, heading)
            posed += 1
    return posed


COMMON = ["gravity.source:=upright", "alignment.known_scale:=false", "tracker.enabled:=false",
          "topics.image:=camera/image_raw"]


@pytest.mark.parametrize("backend", ["pi3", "vggt"])
def test_photo_geometry_through_fixture_models_is_exact(scene, fpl_bin, backend):
    """With the ground-truth matcher (the test instrument: correspondences from the true
    poses), every chunk's poses come out of the photos alone to millimetres: the model's
    outputs are decoded, put in camera 0's frame, levelled and scaled correctly."""
    model = scene["models"] / f"{backend}_fixture.onnx"
    env = {k: v for k, v in os.environ.items() if k != "ORT_DYLIB_PATH"}
    args = COMMON + [f"reconstruction.backend:={backend}", f"reconstruction.model_path:={model}",
                     "matcher.backend:=ground_truth"]
    out, proc = replay(fpl_bin, scene, f"out_{backend}", args, env=env)
    msgs = alignments(out)
    assert [m.status for m in msgs] == ["ok"] * 3
    assert check_poses(scene, msgs, tol_m=0.05, tol_deg=1.0) == 30
    assert all(m.gravity_source == "upright" for m in msgs)
    # Same input, same seed: the same poses again.
    out2, _ = replay(fpl_bin, scene, f"out_{backend}_again", args, env=env)
    flat = lambda ms: [pose_matrix(p.pose).tolist() for m in ms for p in m.view_poses]
    assert flat(alignments(out2)) == flat(msgs)


def rotation_error_deg(scene, msgs) -> float:
    truth = {v["stamp_ns"]: np.array(v["map_from_camera"]).reshape(4, 4)
             for v in scene["truth"]["views"]}
    worst = 0.0
    for m in msgs:
        for ps in m.view_poses:
            stamp = ps.header.stamp.sec * 1_000_000_000 + ps.header.stamp.nanosec
            r = pose_matrix(ps.pose)[:3, :3].T @ truth[stamp][:3, :3]
            worst = max(worst, np.degrees(np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1))))
    return worst


def test_geocalib_gravity_from_its_network(scene, fpl_bin):
    """gravity.source geocalib: the fixture network's perspective fields (the truth camera's
    roll, pitch and field of view), the Rust Levenberg-Marquardt solve per photo and the
    medoid give the true gravity; a network that claims a wrong pitch tilts the cameras."""
    model = scene["models"] / "pi3_fixture.onnx"
    base = [o for o in COMMON if not o.startswith("gravity.source")] + [
        "reconstruction.backend:=pi3", f"reconstruction.model_path:={model}",
        "matcher.backend:=ground_truth", "gravity.source:=geocalib"]
    out, proc = replay(fpl_bin, scene, "out_geocalib",
                       base + [f"gravity.model_path:={scene['models'] / 'geocalib_fixture.onnx'}"])
    msgs = alignments(out)
    assert [m.status for m in msgs] == ["ok"] * 3
    assert all(m.gravity_source == "geocalib" for m in msgs)
    assert check_poses(scene, msgs, tol_m=0.05, tol_deg=1.0) == 30
    assert rotation_error_deg(scene, msgs) < 1.0

    wrong = scene["root"] / "geocalib_wrong"
    subprocess.run([sys.executable, REPO / "tools" / "make_fixture_models.py", "--out", wrong,
                    "--truth", scene["sim"] / "truth.json", "--no-reference", "--models",
                    "geocalib", "--pitch-deg", "12"], check=True, timeout=300)
    out, _ = replay(fpl_bin, scene, "out_geocalib_wrong",
                    base + [f"gravity.model_path:={wrong / 'geocalib_fixture.onnx'}"])
    tilted = alignments(out)
    assert rotation_error_deg(scene, [m for m in tilted if m.status == "ok"]) > 5.0


def test_a_model_declaring_a_huge_input_is_refused_before_allocating(scene, fpl_bin):
    """A GeoCalib export whose `nmf_bases` input is declared [1, 30000, 30000] (3.6 GB of
    random bases to feed) is refused at load with the budget it breaks, in seconds."""
    huge = scene["root"] / "geocalib_huge"
    subprocess.run([sys.executable, REPO / "tools" / "make_fixture_models.py", "--out", huge,
                    "--truth", scene["sim"] / "truth.json", "--no-reference", "--models",
                    "geocalib", "--nmf-shape", "1,30000,30000"], check=True, timeout=300)
    model = scene["models"] / "pi3_fixture.onnx"
    base = [o for o in COMMON if not o.startswith("gravity.source")] + [
        "reconstruction.backend:=pi3", f"reconstruction.model_path:={model}",
        "gravity.source:=geocalib", f"gravity.model_path:={huge / 'geocalib_fixture.onnx'}"]
    _, proc = replay(fpl_bin, scene, "out_geocalib_huge", base, check=False)
    assert proc.returncode != 0
    assert "nmf_bases" in proc.stderr and "onnx.max_memory_mb" in proc.stderr, proc.stderr
    assert "panicked" not in proc.stderr


def test_photos_with_the_weight_free_matcher_publish_only_right_poses(scene, fpl_bin):
    """The default matcher on photos (unknown scale): what it publishes is right."""
    model = scene["models"] / "pi3_fixture.onnx"
    out, _ = replay(fpl_bin, scene, "out_classical",
                    COMMON + ["reconstruction.backend:=pi3", f"reconstruction.model_path:={model}"])
    msgs = alignments(out)
    assert check_poses(scene, msgs) >= 10, [m.status for m in msgs]


def test_missing_model_and_runtime_fail_with_what_to_do(scene, fpl_bin, tmp_path):
    missing = tmp_path / "nope.onnx"
    _, proc = replay(fpl_bin, scene, "out_missing_model",
                     COMMON + ["reconstruction.backend:=pi3",
                               f"reconstruction.model_path:={missing}"], check=False)
    assert proc.returncode != 0
    assert "reconstruction.model_path" in proc.stderr and str(missing) in proc.stderr, proc.stderr
    assert "panicked" not in proc.stderr

    model = scene["models"] / "pi3_fixture.onnx"
    env = {k: v for k, v in os.environ.items() if k != "ORT_DYLIB_PATH"}
    # A link to the binary outside the repository: no .onnxruntime/ above it or the cwd.
    lonely = tmp_path / "bin" / "floorplan_localizer"
    lonely.parent.mkdir()
    try:
        os.link(fpl_bin, lonely)
    except OSError:
        import shutil
        shutil.copy2(fpl_bin, lonely)
    proc = subprocess.run(
        [str(lonely), "replay", scene["photos"], "--params", scene["sim"] / "params.yaml",
         "--output", tmp_path / "out", "-p", "reconstruction.backend:=pi3",
         "-p", f"reconstruction.model_path:={model}",
         "-p", f"onnx.runtime_path:={tmp_path / 'libonnxruntime.so'}", *sum(
             (["-p", o] for o in COMMON), [])],
        capture_output=True, text=True, timeout=120, cwd=tmp_path, env=env)
    assert proc.returncode != 0
    assert "ONNX Runtime not found" in proc.stderr, proc.stderr
    assert "scripts/setup_onnxruntime.sh" in proc.stderr, proc.stderr
    assert f"onnx.runtime_path={tmp_path / 'libonnxruntime.so'}" in proc.stderr, proc.stderr

    # A model of the wrong kind is refused by its manifest.
    _, proc = replay(fpl_bin, scene, "out_wrong_kind",
                     COMMON + ["reconstruction.backend:=vggt",
                               f"reconstruction.model_path:={model}"], check=False)
    assert proc.returncode != 0
    assert "wants a vggt model" in proc.stderr, proc.stderr


def test_rust_encoder_path_matches_python_onnxruntime(scene, fpl_bin, tmp_path):
    """The encoder as the matcher runs it (`encode`) against Python onnxruntime, same input."""
    import cv2
    import onnxruntime as ort

    model = scene["models"] / "encoder_fixture.onnx"
    rng = np.random.default_rng(3)
    image = rng.integers(0, 256, (512, 512, 3), dtype=np.uint8)
    png = tmp_path / "in.png"
    cv2.imwrite(str(png), image[:, :, ::-1])
    out = tmp_path / "tokens.npy"
    proc = subprocess.run([str(fpl_bin), "encode", "--model", model, "--image", png, "--out", out],
                          capture_output=True, text=True, timeout=120, cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    rust = np.load(out)
    x = image.astype(np.float32) / 255.0
    x = (x - np.array([0.485, 0.456, 0.406], np.float32)) / np.array([0.229, 0.224, 0.225], np.float32)
    x = x.transpose(2, 0, 1)[None].astype(np.float32)
    session = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    (python,) = session.run(["patch_tokens"], {"image": x})
    assert rust.shape == python.shape == (1, 1024, 64)
    assert np.abs(rust - python).max() < 1e-4
