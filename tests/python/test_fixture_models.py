"""The fixture models of tools/make_fixture_models.py follow the contracts of docs/models.md and
encode the geometry they claim: pi3's camera head decodes (rows normalised, transposed, SVD)
to the simulator's true chunk-relative poses, its local points are the back-projection of the
simulated depth image read from the RGB view's depth code, VGGT's pose encoding and depth
decode to the same truth, GeoCalib's fields are the perspective fields of the baked camera,
and the encoder's tokens are LayerNorm-ed patch projections. Reference .npz files reproduce
under onnxruntime.
"""

import importlib.util
import json
import math
import pathlib
import subprocess
import sys

import cv2
import numpy as np
import onnx
import onnxruntime as ort
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

REPO = pathlib.Path(__file__).resolve().parents[2]
TOOL = REPO / "tools" / "make_fixture_models.py"
SPIN_VIEWS = 2
SPOTS = 2
WIDTH, HEIGHT, FOCAL = 518, 392, 300.0
PAD_TOP = (518 - HEIGHT) // 2

_spec = importlib.util.spec_from_file_location("make_fixture_models", TOOL)
fm = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fm)

# docs/models.md contracts: name -> (rank, fixed dims by axis).
CONTRACT = {
    "pi3": {
        "inputs": {"images": (5, {0: 1, 2: 3, 3: 518, 4: 518})},
        "outputs": {
            "local_points": (5, {0: 1, 2: 518, 3: 518, 4: 3}),
            "conf": (5, {0: 1, 2: 518, 3: 518, 4: 1}),
            "rotation_raw": (3, {0: 1, 2: 9}),
            "translation": (3, {0: 1, 2: 3}),
        },
    },
    "vggt": {
        "inputs": {"images": (5, {0: 1, 2: 3, 3: 518, 4: 518})},
        "outputs": {
            "pose_enc": (3, {0: 1, 2: 9}),
            "depth": (5, {0: 1, 2: 518, 3: 518, 4: 1}),
            "depth_conf": (4, {0: 1, 2: 518, 3: 518}),
        },
    },
    "geocalib": {
        "inputs": {"image": (4, {0: 1, 1: 3}), "nmf_bases": (3, {})},
        "outputs": {
            "up_field": (4, {0: 1, 1: 2}),
            "up_confidence": (3, {0: 1}),
            "latitude_field": (4, {0: 1, 1: 1}),
            "latitude_confidence": (3, {0: 1}),
        },
    },
    "encoder": {
        "inputs": {"image": (4, {1: 3, 2: 512, 3: 512})},
        "outputs": {"patch_tokens": (3, {1: 1024})},
    },
}


def build(out: pathlib.Path, *args) -> None:
    subprocess.run([sys.executable, str(TOOL), "--out", str(out), *map(str, args)], check=True,
                   timeout=300)


def session(path: pathlib.Path) -> ort.InferenceSession:
    return ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])


def run(path: pathlib.Path, **inputs) -> dict:
    s = session(path)
    names = [o.name for o in s.get_outputs()]
    return dict(zip(names, s.run(names, inputs)))


@pytest.fixture(scope="module")
def sim(tmp_path_factory, run_fpl_shared):
    """Photo spins (2 spots x 2 views) with raw RGB views, default depth noise, and the truth."""
    out = tmp_path_factory.mktemp("sim") / "spins"
    run_fpl_shared("simulate", "--world", "rooms", "--trajectory", "spins", "--spin-views",
                   SPIN_VIEWS, "--views", SPIN_VIEWS * SPOTS, "--camera", f"{WIDTH}x{HEIGHT}",
                   "--focal", FOCAL, "--rgb", "raw", "--truth", "--seed", 2, "--out", out)
    return out


@pytest.fixture(scope="module")
def truth(sim):
    return json.loads((sim / "truth.json").read_text())


@pytest.fixture(scope="module")
def models(tmp_path_factory, sim):
    out = tmp_path_factory.mktemp("models")
    build(out, "--truth", sim / "truth.json")
    return out


@pytest.fixture(scope="module")
def views(sim):
    """(rgb uint8 [H, W, 3], depth f32 [H, W]) per view, in stamp order."""
    rgb, depth = {}, {}
    with AnyReader([sim / "bag"], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic not in ("/camera/image_raw", "/camera/depth/image_raw"):
                continue
            msg = reader.deserialize(raw, conn.msgtype)
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            data = np.frombuffer(bytes(msg.data), dtype=np.uint8)
            if conn.topic == "/camera/image_raw":
                assert msg.encoding == "rgb8"
                rgb[stamp] = data.reshape(msg.height, msg.width, 3)
            else:
                depth[stamp] = data.view("<f4").reshape(msg.height, msg.width)
    assert sorted(rgb) == sorted(depth)
    return [(rgb[s], depth[s]) for s in sorted(rgb)]


def model_input(rgb: np.ndarray) -> np.ndarray:
    """method.md §1.1 for a 518 x 392 view: no resize, white rows above and below."""
    image = np.ones((3, 518, 518), dtype=np.float32)
    image[:, PAD_TOP:PAD_TOP + rgb.shape[0]] = rgb.transpose(2, 0, 1).astype(np.float32) / 255
    return image


def pose(m) -> np.ndarray:
    return np.asarray(m, dtype=np.float64).reshape(4, 4)


def test_the_rgb_depth_code_is_the_depth_image_in_millimetres(views):
    for rgb, depth in views:
        code = rgb[..., 0].astype(np.int64) * 256 + rgb[..., 1]
        assert np.array_equal(code, np.round(depth.astype(np.float64) * 1000).astype(np.int64))
        assert (depth == 0).any() and (depth > 0).mean() > 0.8


def test_png_views_decode_to_the_depth_code_and_set_the_image_topic(tmp_path, run_fpl):
    out = tmp_path / "png"
    run_fpl("simulate", "--world", "hall", "--trajectory", "spins", "--spin-views", 3,
            "--views", 3, "--camera", "64x48", "--rgb", "compressed", "--seed", 1,
            "--param", "reconstruction.backend=pi3", "--out", out)
    params = (out / "params.yaml").read_text()
    assert "      image: camera/image_raw/compressed\n" in params
    assert "    reconstruction.backend: pi3\n" in params
    png, depth = {}, {}
    with AnyReader([out / "bag"], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types["/camera/image_raw/compressed"] == "sensor_msgs/msg/CompressedImage"
        assert "/camera/image_raw" not in types
        for conn, _, raw in reader.messages():
            if conn.topic in ("/camera/image_raw/compressed", "/camera/depth/image_raw"):
                msg = reader.deserialize(raw, conn.msgtype)
                stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                if conn.topic == "/camera/depth/image_raw":
                    depth[stamp] = np.frombuffer(bytes(msg.data), "<f4").reshape(48, 64)
                else:
                    assert msg.format == "png"
                    bgr = cv2.imdecode(np.frombuffer(bytes(msg.data), np.uint8), cv2.IMREAD_COLOR)
                    png[stamp] = bgr[..., ::-1]
    assert sorted(png) == sorted(depth) and len(png) == 3
    for stamp, rgb in png.items():
        code = rgb[..., 0].astype(np.int64) * 256 + rgb[..., 1]
        want = np.round(depth[stamp].astype(np.float64) * 1000).astype(np.int64)
        assert np.array_equal(code, want)


def test_truth_spins_have_the_same_relative_poses_at_every_spot(truth):
    assert truth["group_views"] == SPIN_VIEWS
    assert len(truth["views"]) == SPIN_VIEWS * SPOTS
    assert truth["camera"] == {"width": WIDTH, "height": HEIGHT, "fx": FOCAL, "fy": FOCAL,
                               "cx": 259.0, "cy": 196.0,
                               "vfov_rad": pytest.approx(2 * math.atan(196 / FOCAL))}
    m = truth["model_input"]
    assert (m["pad_top"], m["pad_left"], m["cx"], m["cy"]) == (PAD_TOP, 0, 259.0, 259.0)
    rel = [pose(p) for p in truth["cam0_from_ci"]]
    assert np.allclose(rel[0], np.eye(4), atol=1e-12)
    cams = [pose(v["map_from_camera"]) for v in truth["views"]]
    for spot in range(SPOTS):
        c0 = cams[spot * SPIN_VIEWS]
        for i in range(SPIN_VIEWS):
            got = np.linalg.inv(c0) @ cams[spot * SPIN_VIEWS + i]
            assert np.allclose(got, rel[i], atol=1e-9)
    # A 180-degree step about gravity (the map's z, the camera's -y up to the mount's pitch).
    angle = math.acos(np.clip((np.trace(rel[1][:3, :3]) - 1) / 2, -1, 1))
    assert abs(angle - math.pi) < 1e-9


def test_models_follow_the_contracts_and_manifests(models):
    for kind, contract in CONTRACT.items():
        path = models / f"{kind}_fixture.onnx"
        model = onnx.load(path)
        assert model.opset_import[0].version == 17
        for group, ports in (("inputs", model.graph.input), ("outputs", model.graph.output)):
            declared = {p.name: p.type.tensor_type.shape.dim for p in ports}
            expected = dict(contract[group])
            if kind == "pi3" and group == "outputs":
                assert "camera_poses" not in declared
            assert set(declared) == set(expected), (kind, group, sorted(declared))
            for name, (rank, fixed) in expected.items():
                dims = declared[name]
                assert len(dims) == rank, (kind, name)
                for axis, value in fixed.items():
                    assert dims[axis].dim_value == value, (kind, name, axis)
        manifest = json.loads((models / f"{kind}_fixture.onnx.manifest.json").read_text())
        assert manifest["format"] == "floorplan_localizer-model/1"
        assert manifest["kind"] == kind and manifest["fixture"] is True
        assert manifest["opset"] == 17 and manifest["external_data"] == []
        assert manifest["sha256"] == fm.sha256(path)
        assert manifest["normalization"] == {"pi3": "inside", "vggt": "inside",
                                             "geocalib": "none", "encoder": "imagenet"}[kind]
        assert manifest["input_size"] == {"pi3": [518, 518], "vggt": [518, 518],
                                          "geocalib": None, "encoder": [512, 512]}[kind]


def test_reference_outputs_reproduce(models):
    for kind in CONTRACT:
        path = models / f"{kind}_fixture.onnx"
        ref = np.load(models / f"{kind}_fixture.reference.npz")
        s = session(path)
        inputs = {i.name: np.load(models / f"{kind}_fixture.{i.name}.npy") for i in s.get_inputs()}
        for name, value in inputs.items():
            assert np.array_equal(ref[name], value)
        names = [o.name for o in s.get_outputs()]
        for name, value in zip(names, s.run(names, inputs)):
            assert np.array_equal(ref[name], value), (kind, name)


def test_pi3_camera_head_decodes_to_the_true_relative_poses(models, truth):
    images = np.load(models / "pi3_fixture.images.npy")
    out = run(models / "pi3_fixture.onnx", images=images)
    raw, t = out["rotation_raw"][0], out["translation"][0]
    assert raw.shape == (SPIN_VIEWS, 9)
    for i, want in enumerate(truth["cam0_from_ci"]):
        want = pose(want)
        m = raw[i].reshape(3, 3).astype(np.float64)
        # Not a rotation as it comes: only the documented decoding recovers one.
        assert np.allclose(np.linalg.norm(m, axis=1), fm.ROW_SCALES, atol=1e-6)
        assert not np.allclose(m, want[:3, :3], atol=1e-2)
        assert not np.allclose(m.T, want[:3, :3], atol=1e-2)
        assert np.allclose(fm.rotation_from_raw(raw[i]), want[:3, :3], atol=1e-6)
        assert np.allclose(t[i], want[:3, 3], atol=1e-6)


def test_pi3_camera_poses_variant(tmp_path, truth, sim):
    build(tmp_path, "--truth", sim / "truth.json", "--models", "pi3", "--camera-poses",
          "--no-reference")
    path = tmp_path / "pi3_fixture.onnx"
    outputs = {o.name for o in onnx.load(path).graph.output}
    assert outputs == {"local_points", "conf", "camera_poses"}
    images = np.ones((1, SPIN_VIEWS, 3, 518, 518), dtype=np.float32)
    poses = run(path, images=images)["camera_poses"][0]
    for i, want in enumerate(truth["cam0_from_ci"]):
        assert np.allclose(poses[i], pose(want), atol=1e-6)


def test_pi3_refuses_another_number_of_views(models):
    s = session(models / "pi3_fixture.onnx")
    assert s.get_inputs()[0].shape[1] == "N"
    for n in (1, SPIN_VIEWS + 1):
        with pytest.raises(Exception, match="(?i)reshape"):
            s.run(None, {"images": np.zeros((1, n, 3, 518, 518), dtype=np.float32)})


def test_pi3_local_points_back_project_the_simulated_depth(models, views, truth):
    images = np.stack([model_input(rgb) for rgb, _ in views[:SPIN_VIEWS]])[None]
    out = run(models / "pi3_fixture.onnx", images=images)
    points, conf = out["local_points"][0], out["conf"][0, ..., 0]
    cam = truth["camera"]
    v, u = np.mgrid[0:HEIGHT, 0:WIDTH]
    for i, (_, depth) in enumerate(views[:SPIN_VIEWS]):
        rows = slice(PAD_TOP, PAD_TOP + HEIGHT)
        z = np.round(depth.astype(np.float64) * 1000) / 1000
        want = np.stack([(u - cam["cx"]) / cam["fx"] * z, (v - cam["cy"]) / cam["fy"] * z, z],
                        axis=-1)
        assert np.allclose(points[i, rows], want, rtol=1e-6, atol=1e-6)
        assert np.array_equal(conf[i, rows] > 0, depth > 0)
        # The white padding is no surface.
        assert (conf[i, :PAD_TOP] < 0).all() and (conf[i, PAD_TOP + HEIGHT:] < 0).all()
        assert (points[i, :PAD_TOP] == 0).all()


def test_vggt_decodes_to_the_same_truth(models, views, truth):
    images = np.stack([model_input(rgb) for rgb, _ in views[:SPIN_VIEWS]])[None]
    out = run(models / "vggt_fixture.onnx", images=images)
    enc = out["pose_enc"][0].astype(np.float64)
    m = truth["model_input"]
    for i, want in enumerate(truth["cam0_from_ci"]):
        q = enc[i, 3:7]
        assert abs(np.linalg.norm(q) - fm.QUATERNION_SCALE) < 1e-5
        cam_from_world = np.eye(4)
        cam_from_world[:3, :3] = fm.rotation_of_quaternion(q)
        cam_from_world[:3, 3] = enc[i, :3]
        assert np.allclose(np.linalg.inv(cam_from_world), pose(want), atol=1e-5)
        fov_h, fov_w = enc[i, 7], enc[i, 8]
        assert abs((518 / 2) / math.tan(fov_h / 2) - m["fy"]) < 1e-3
        assert abs((518 / 2) / math.tan(fov_w / 2) - m["fx"]) < 1e-3
    pi3 = run(models / "pi3_fixture.onnx", images=images)
    assert np.array_equal(out["depth"], pi3["local_points"][..., 2:3])
    assert np.allclose(out["depth_conf"], 1 + np.exp(pi3["conf"][..., 0]), rtol=1e-6)
    assert (out["depth_conf"] >= 1).all()


def geocalib_outputs(path, h, w):
    rng = np.random.default_rng(3)
    return run(path, image=rng.random((1, 3, h, w), dtype=np.float32),
               nmf_bases=rng.random(fm.NMF_SHAPE, dtype=np.float32))


def test_geocalib_fields_are_the_perspective_fields_of_the_baked_camera(tmp_path):
    roll, pitch, vfov = math.radians(7.0), math.radians(-12.0), math.radians(55.0)
    build(tmp_path, "--models", "geocalib", "--roll-deg", 7, "--pitch-deg", -12, "--vfov-deg", 55,
          "--no-reference")
    path = tmp_path / "geocalib_fixture.onnx"
    for h, w in ((320, 416), (96, 64)):
        out = geocalib_outputs(path, h, w)
        up, lat = out["up_field"][0].astype(np.float64), out["latitude_field"][0, 0]
        assert up.shape == (2, h, w) and lat.shape == (h, w)
        assert out["up_confidence"].shape == (1, h, w)
        assert out["latitude_confidence"].shape == (1, h, w)
        assert np.allclose(np.hypot(up[0], up[1]), 1, atol=1e-5)
        # Independently: the image direction of a small step up from each pixel's 3D point,
        # and the ray's elevation above the horizontal plane.
        f = (h / 2) / math.tan(vfov / 2)
        y, x = np.mgrid[0:h, 0:w].astype(np.float64)
        ray = np.stack([(x - w / 2) / f, (y - h / 2) / f, np.ones_like(x)])
        g = fm.up_vector(roll, pitch)
        step = ray + 1e-5 * g[:, None, None]
        moved = np.stack([f * step[0] / step[2] + w / 2, f * step[1] / step[2] + h / 2])
        direction = moved - np.stack([x, y])
        direction /= np.linalg.norm(direction, axis=0)
        assert np.allclose(up, direction, atol=1e-4)
        along = np.tensordot(g, ray, axes=1)
        across = np.linalg.norm(ray - g[:, None, None] * along, axis=0)
        assert np.allclose(lat, np.arctan2(along, across), atol=1e-5)
        ref_up, ref_lat = fm.perspective_fields(h, w, roll, pitch, vfov)
        assert np.allclose(up, ref_up, atol=1e-5) and np.allclose(lat, ref_lat, atol=1e-5)
    # Looking down (GeoCalib pitch < 0): the centre ray points below the horizon.
    assert lat[h // 2, w // 2] < 0
    with pytest.raises(Exception):
        session(path).run(None, {"image": np.zeros((1, 3, 32, 32), dtype=np.float32)})


def test_geocalib_level_camera_points_up_everywhere(tmp_path):
    build(tmp_path, "--models", "geocalib", "--roll-deg", 0, "--pitch-deg", 0, "--no-reference")
    out = geocalib_outputs(tmp_path / "geocalib_fixture.onnx", 64, 96)
    up = out["up_field"][0]
    assert np.allclose(up[0], 0, atol=1e-6) and np.allclose(up[1], -1, atol=1e-6)
    lat = out["latitude_field"][0, 0]
    assert abs(lat[32, 48]) < 1e-6 and lat[0, 48] > 0 > lat[63, 48]


def test_geocalib_defaults_come_from_the_truth(models, truth):
    view = truth["views"][0]
    assert np.allclose(fm.up_vector(view["roll_rad"], view["pitch_rad"]), view["up_in_camera"],
                       atol=1e-12)
    # The robot mount looks 0.05 rad down: GeoCalib's pitch is -0.05, no roll.
    assert abs(view["pitch_rad"] + 0.05) < 1e-9 and abs(view["roll_rad"]) < 1e-9
    out = geocalib_outputs(models / "geocalib_fixture.onnx", 320, 416)
    ref_up, ref_lat = fm.perspective_fields(320, 416, view["roll_rad"], view["pitch_rad"],
                                            truth["camera"]["vfov_rad"])
    assert np.allclose(out["up_field"][0], ref_up, atol=1e-5)
    assert np.allclose(out["latitude_field"][0, 0], ref_lat, atol=1e-5)


def test_encoder_tokens_are_layer_normed_patch_projections(models):
    image = np.load(models / "encoder_fixture.image.npy")
    tokens = run(models / "encoder_fixture.onnx", image=image)["patch_tokens"]
    assert tokens.shape == (2, 1024, 64)
    w = fm.encoder_weights().reshape(64, -1).astype(np.float64)
    for b, k in ((0, 0), (0, 33), (1, 1023), (1, 517)):
        row, col = divmod(k, 32)
        patch = image[b, :, 16 * row:16 * row + 16, 16 * col:16 * col + 16].reshape(-1)
        x = w @ patch
        want = (x - x.mean()) / np.sqrt(x.var() + 1e-6)
        assert np.allclose(tokens[b, k], want, atol=1e-4)
    assert np.allclose(tokens.mean(-1), 0, atol=1e-5)
    assert np.allclose(tokens.var(-1), 1, atol=1e-3)
