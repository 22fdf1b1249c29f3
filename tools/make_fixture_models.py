#!/usr/bin/env python3
"""Tiny ONNX fixture models with the learned backends' contracts (docs/models.md).

The fixtures have the input and output names and shapes of the real exports, but their outputs
encode known geometry, so a test knows what a correct adapter must produce:

- pi3_fixture.onnx / vggt_fixture.onnx read the depth code of the simulator's RGB views
  (R = high byte, G = low byte of the depth in millimetres) and output the back-projected
  points / depths with the baked intrinsics of the 518 x 518 model input, and the baked
  chunk-relative camera poses (from the simulator's truth.json);
- geocalib_fixture.onnx outputs GeoCalib's perspective fields of a baked roll, pitch and
  vertical field of view, at whatever size it is fed;
- encoder_fixture.onnx is a seeded 16 x 16 stride-16 convolution and a LayerNorm.

Each model gets its manifest (X.onnx.manifest.json, "fixture": true) and reference data: every
input as X.<input>.npy and X.reference.npz holding the inputs and the outputs of Python
onnxruntime on them (keys = tensor names).

    python tools/make_fixture_models.py --out DIR --truth SIM/truth.json

Graphs are built with onnx.helper, opset 17. Only onnx and numpy are needed to build;
onnxruntime to write the reference outputs (--no-reference skips them).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import pathlib
import subprocess
import sys

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

OPSET = 17
IR_VERSION = 8
MANIFEST_FORMAT = "floorplan_localizer-model/1"
SIDE = 518
ENCODER_SIDE = 512
ENCODER_CHANNELS = 64
ENCODER_PATCH = 16
# Rows of rotation_raw are scaled by these (not orthonormal on purpose).
ROW_SCALES = (0.7, 1.3, 2.0)
# VGGT's quaternion is scaled by this (not normalised on purpose).
QUATERNION_SCALE = 1.7
# Depth codes above this many metres (white padding decodes to 65.535 m) are not a surface.
MAX_VALID_Z_M = 60.0
CONF_LOGIT = 4.0
UP_CONFIDENCE = 0.9
LATITUDE_CONFIDENCE = 0.8
NMF_SHAPE = (1, 8, 16)
LATITUDE_EPS = 1e-6


# ---------------------------------------------------------------------------------------------
# Geometry shared with the tests
# ---------------------------------------------------------------------------------------------


def decode_depth(images: np.ndarray) -> np.ndarray:
    """z (metres) of RGB in [0, 1] (..., 3, H, W): round(R*255)*256 + round(G*255), / 1000."""
    r = np.round(images[..., 0, :, :].astype(np.float32) * np.float32(255))
    g = np.round(images[..., 1, :, :].astype(np.float32) * np.float32(255))
    return ((r * np.float32(256) + g) / np.float32(1000)).astype(np.float32)


def valid_depth(z: np.ndarray) -> np.ndarray:
    return (z > 0) & (z <= MAX_VALID_Z_M)


def rotation_raw_of(r: np.ndarray) -> np.ndarray:
    """The 9 head values of rotation R: row i of M is ROW_SCALES[i] * row i of R."""
    return (np.asarray(ROW_SCALES)[:, None] * r).reshape(9)


def rotation_from_raw(raw: np.ndarray) -> np.ndarray:
    """pi3's decoding (docs/models.md): rows of M normalised, A = M^T = U S V^T,
    R = V diag(1, 1, det(V U^T)) U^T."""
    m = np.asarray(raw, dtype=np.float64).reshape(3, 3)
    m = m / np.linalg.norm(m, axis=1, keepdims=True)
    u, _, vt = np.linalg.svd(m.T)
    v = vt.T
    d = np.sign(np.linalg.det(v @ u.T))
    return v @ np.diag([1.0, 1.0, d]) @ u.T


def conf_logit_map() -> np.ndarray:
    """Logits of valid pixels: CONF_LOGIT plus a fixed wobble in [0, 1) that does not depend
    on the geometry, so the density map's confidence percentile keeps a spread of pixels
    (a constant confidence would leave nothing strictly above its own percentile)."""
    u = np.arange(SIDE)[None, :]
    v = np.arange(SIDE)[:, None]
    return (CONF_LOGIT + ((u * 7919 + v * 104729) % 1000) / 1000.0).astype(np.float32)


def quaternion_xyzw(r: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w), w >= 0, of rotation matrix r."""
    m = np.asarray(r, dtype=np.float64)
    t = np.trace(m)
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    q = np.asarray(q)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def rotation_of_quaternion(q: np.ndarray) -> np.ndarray:
    x, y, z, w = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def up_vector(roll: float, pitch: float) -> np.ndarray:
    """GeoCalib's gravity (Gravity.from_rp): the up direction in the camera frame."""
    sr, cr, sp, cp = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
    return np.array([-sr * cp, -cr * cp, sp])


def perspective_fields(h: int, w: int, roll: float, pitch: float, vfov: float):
    """GeoCalib's get_up_field and get_latitude_field for a pinhole camera (float64)."""
    f = (h / 2) / math.tan(vfov / 2)
    cx, cy = w / 2, h / 2
    u = (np.arange(w)[None, :] - cx) / f + np.zeros((h, 1))
    v = (np.arange(h)[:, None] - cy) / f + np.zeros((1, w))
    g = up_vector(roll, pitch)
    px, py = g[0] - g[2] * u, g[1] - g[2] * v
    n = np.hypot(px, py)
    up = np.stack([px / n, py / n])
    dot = (g[0] * u + g[1] * v + g[2]) / np.sqrt(u * u + v * v + 1)
    lat = np.arcsin(np.clip(dot, -1 + LATITUDE_EPS, 1 - LATITUDE_EPS))
    return up, lat


# ---------------------------------------------------------------------------------------------
# The truth the models bake in
# ---------------------------------------------------------------------------------------------


def load_truth(path: pathlib.Path) -> dict:
    truth = json.loads(path.read_text())
    if truth.get("format") != "floorplan_localizer-sim-truth/1":
        raise SystemExit(f"{path}: not a floorplan_localizer simulate truth file")
    return truth


def poses_of_truth(truth: dict) -> np.ndarray:
    return np.array([np.asarray(m, dtype=np.float64).reshape(4, 4) for m in truth["cam0_from_ci"]])


def default_poses(n: int) -> np.ndarray:
    """A spin without a truth file: camera i turned by i * 360 / n degrees about its y axis
    (down), its centre on a 0.1 m circle, as the simulator's robot mount turns."""
    poses = []
    for i in range(n):
        a = 2 * math.pi * i / n
        r = np.array([[math.cos(a), 0, -math.sin(a)], [0, 1, 0], [math.sin(a), 0, math.cos(a)]])
        p = np.eye(4)
        p[:3, :3] = r
        p[:3, 3] = [0.1 * math.sin(a), 0.0, 0.1 * (math.cos(a) - 1)]
        poses.append(p)
    return np.array(poses)


# ---------------------------------------------------------------------------------------------
# Graph building
# ---------------------------------------------------------------------------------------------


class Graph:
    def __init__(self, name: str):
        self.name = name
        self.nodes: list = []
        self.initializers: list = []
        self.count = 0

    def const(self, value, dtype=np.float32, name: str | None = None) -> str:
        self.count += 1
        name = name or f"c{self.count}"
        self.initializers.append(numpy_helper.from_array(np.asarray(value, dtype=dtype), name))
        return name

    def op(self, op_type: str, *inputs: str, out: str | None = None, **attrs) -> str:
        self.count += 1
        out = out or f"t{self.count}"
        self.nodes.append(helper.make_node(op_type, list(inputs), [out], **attrs))
        return out

    def model(self, inputs, outputs) -> onnx.ModelProto:
        graph = helper.make_graph(self.nodes, self.name, inputs, outputs, self.initializers)
        model = helper.make_model(
            graph,
            opset_imports=[helper.make_opsetid("", OPSET)],
            producer_name="floorplan_localizer tools/make_fixture_models.py",
        )
        model.ir_version = IR_VERSION
        onnx.checker.check_model(model, full_check=True)
        return model


def decoded_depth(g: Graph, images: str) -> tuple[str, str]:
    """z (masked to 0 where invalid) [1, N, H, W] and the validity mask of `images`."""
    r = g.op("Gather", images, g.const(0, np.int64), axis=2)
    gr = g.op("Gather", images, g.const(1, np.int64), axis=2)
    k255 = g.const(255.0)
    code = g.op(
        "Add",
        g.op("Mul", g.op("Round", g.op("Mul", r, k255)), g.const(256.0)),
        g.op("Round", g.op("Mul", gr, k255)),
    )
    z = g.op("Div", code, g.const(1000.0))
    valid = g.op(
        "And",
        g.op("Greater", z, g.const(0.0)),
        g.op("LessOrEqual", z, g.const(MAX_VALID_Z_M)),
    )
    return g.op("Where", valid, z, g.const(0.0)), valid


def baked_per_view(g: Graph, images: str, values: np.ndarray, out: str) -> str:
    """`values` [1, N, ...] as an output that needs the input to have exactly N views: zeros of
    the input's view count are reshaped to the baked N (a runtime error otherwise)."""
    n = values.shape[1]
    width = int(np.prod(values.shape[2:]))
    zero = g.op("Mul", g.op("ReduceMean", images, axes=[2, 3, 4], keepdims=0), g.const(0.0))
    zero = g.op("Expand", g.op("Unsqueeze", zero, g.const([2], np.int64)),
                g.const([1, 1, width], np.int64))
    zero = g.op("Reshape", zero, g.const(list(values.shape), np.int64))
    assert values.shape[0] == 1 and n >= 1
    return g.op("Add", zero, g.const(values.astype(np.float32)), out=out)


def images_input(name: str, label: str):
    return helper.make_tensor_value_info(name, TensorProto.FLOAT, [1, label, 3, SIDE, SIDE])


def build_pi3(poses: np.ndarray, fx, fy, cx, cy, camera_poses: bool) -> onnx.ModelProto:
    g = Graph("pi3_fixture")
    z, valid = decoded_depth(g, "images")
    ax = g.const((np.arange(SIDE) - cx) / fx)  # [W]
    ay = g.const(((np.arange(SIDE) - cy) / fy)[:, None])  # [H, 1]
    last = g.const([-1], np.int64)
    x = g.op("Unsqueeze", g.op("Mul", z, ax), last)
    y = g.op("Unsqueeze", g.op("Mul", z, ay), last)
    g.op("Concat", x, y, g.op("Unsqueeze", z, last), axis=-1, out="local_points")
    logits = g.op("Where", valid, g.const(conf_logit_map()), g.const(-CONF_LOGIT))
    g.op("Unsqueeze", logits, last, out="conf")
    n = len(poses)
    f = TensorProto.FLOAT
    outputs = [
        helper.make_tensor_value_info("local_points", f, [1, "N", SIDE, SIDE, 3]),
        helper.make_tensor_value_info("conf", f, [1, "N", SIDE, SIDE, 1]),
    ]
    if camera_poses:
        baked_per_view(g, "images", poses[None], "camera_poses")
        outputs.append(helper.make_tensor_value_info("camera_poses", f, [1, n, 4, 4]))
    else:
        raw = np.array([rotation_raw_of(p[:3, :3]) for p in poses])[None]
        baked_per_view(g, "images", raw, "rotation_raw")
        baked_per_view(g, "images", poses[None, :, :3, 3], "translation")
        outputs.append(helper.make_tensor_value_info("rotation_raw", f, [1, n, 9]))
        outputs.append(helper.make_tensor_value_info("translation", f, [1, n, 3]))
    return g.model([images_input("images", "N")], outputs)


def pose_encodings(poses: np.ndarray, fx: float, fy: float) -> np.ndarray:
    """VGGT pose_enc of camera-to-world `poses`: camera-from-world T, quaternion XYZW scaled by
    QUATERNION_SCALE, fov_h, fov_w of the SIDE x SIDE input."""
    out = []
    for p in poses:
        cw = np.linalg.inv(p)
        q = quaternion_xyzw(cw[:3, :3]) * QUATERNION_SCALE
        fov_h = 2 * math.atan((SIDE / 2) / fy)
        fov_w = 2 * math.atan((SIDE / 2) / fx)
        out.append([*cw[:3, 3], *q, fov_h, fov_w])
    return np.array(out)


def build_vggt(poses: np.ndarray, fx, fy) -> onnx.ModelProto:
    g = Graph("vggt_fixture")
    z, valid = decoded_depth(g, "images")
    g.op("Unsqueeze", z, g.const([-1], np.int64), out="depth")
    g.op("Where", valid, g.const((1 + np.exp(conf_logit_map().astype(np.float64))).astype(np.float32)),
         g.const(1 + math.exp(-CONF_LOGIT)), out="depth_conf")
    baked_per_view(g, "images", pose_encodings(poses, fx, fy)[None], "pose_enc")
    f = TensorProto.FLOAT
    n = len(poses)
    outputs = [
        helper.make_tensor_value_info("pose_enc", f, [1, n, 9]),
        helper.make_tensor_value_info("depth", f, [1, "S", SIDE, SIDE, 1]),
        helper.make_tensor_value_info("depth_conf", f, [1, "S", SIDE, SIDE]),
    ]
    return g.model([images_input("images", "S")], outputs)


def build_geocalib(roll: float, pitch: float, vfov: float,
                   nmf_shape: tuple[int, ...] = NMF_SHAPE) -> onnx.ModelProto:
    g = Graph("geocalib_fixture")
    shape = g.op("Shape", "image")
    h = g.op("Cast", g.op("Gather", shape, g.const(2, np.int64)), to=TensorProto.FLOAT)
    w = g.op("Cast", g.op("Gather", shape, g.const(3, np.int64)), to=TensorProto.FLOAT)
    zero, one, half = g.const(0.0), g.const(1.0), g.const(0.5)
    xs = g.op("Range", zero, w, one)  # [w]: 0 .. w-1
    ys = g.op("Range", zero, h, one)  # [h]
    f = g.op("Mul", h, g.const(0.5 / math.tan(vfov / 2)))
    u = g.op("Div", g.op("Sub", xs, g.op("Mul", w, half)), f)  # [w]
    v = g.op("Unsqueeze", g.op("Div", g.op("Sub", ys, g.op("Mul", h, half)), f),
             g.const([1], np.int64))  # [h, 1]
    gx, gy, gz = (g.const(c) for c in up_vector(roll, pitch))
    grid_zero = g.op("Mul", g.op("Add", u, v), zero)  # [h, w]
    px = g.op("Add", g.op("Sub", gx, g.op("Mul", gz, u)), grid_zero)
    py = g.op("Add", g.op("Sub", gy, g.op("Mul", gz, v)), grid_zero)
    norm = g.op("Sqrt", g.op("Add", g.op("Mul", px, px), g.op("Mul", py, py)))
    first = g.const([0], np.int64)
    upx = g.op("Unsqueeze", g.op("Div", px, norm), first)
    upy = g.op("Unsqueeze", g.op("Div", py, norm), first)
    g.op("Unsqueeze", g.op("Concat", upx, upy, axis=0), first, out="up_field")
    ray = g.op("Sqrt", g.op("Add", g.op("Add", g.op("Mul", u, u), g.op("Mul", v, v)), one))
    dot = g.op("Div", g.op("Add", g.op("Add", g.op("Mul", gx, u), g.op("Mul", gy, v)), gz), ray)
    dot = g.op("Clip", dot, g.const(-1 + LATITUDE_EPS), g.const(1 - LATITUDE_EPS))
    lat = g.op("Asin", dot)
    g.op("Unsqueeze", lat, g.const([0, 1], np.int64), out="latitude_field")
    # nmf_bases is consumed (its sum times 0), so a caller must feed it.
    nmf = g.op("Mul", g.op("ReduceSum", "nmf_bases", keepdims=0), zero)
    lat3 = g.op("Unsqueeze", g.op("Mul", lat, zero), first)  # [1, h, w] zeros
    g.op("Add", lat3, g.op("Add", nmf, g.const(UP_CONFIDENCE)), out="up_confidence")
    g.op("Add", lat3, g.op("Add", nmf, g.const(LATITUDE_CONFIDENCE)), out="latitude_confidence")
    t = TensorProto.FLOAT
    inputs = [
        helper.make_tensor_value_info("image", t, [1, 3, "h", "w"]),
        helper.make_tensor_value_info("nmf_bases", t, list(nmf_shape)),
    ]
    outputs = [
        helper.make_tensor_value_info("up_field", t, [1, 2, "h", "w"]),
        helper.make_tensor_value_info("up_confidence", t, [1, "h", "w"]),
        helper.make_tensor_value_info("latitude_field", t, [1, 1, "h", "w"]),
        helper.make_tensor_value_info("latitude_confidence", t, [1, "h", "w"]),
    ]
    return g.model(inputs, outputs)


def encoder_weights() -> np.ndarray:
    """[C, 3, 16, 16]: standard normal from numpy's default_rng(0), divided by sqrt(768)."""
    rng = np.random.default_rng(0)
    shape = (ENCODER_CHANNELS, 3, ENCODER_PATCH, ENCODER_PATCH)
    return (rng.standard_normal(shape) / math.sqrt(3 * ENCODER_PATCH**2)).astype(np.float32)


def build_encoder() -> onnx.ModelProto:
    g = Graph("encoder_fixture")
    conv = g.op("Conv", "image", g.const(encoder_weights()),
                kernel_shape=[ENCODER_PATCH, ENCODER_PATCH], strides=[ENCODER_PATCH] * 2)
    patches = (ENCODER_SIDE // ENCODER_PATCH) ** 2
    flat = g.op("Reshape", conv, g.const([0, ENCODER_CHANNELS, patches], np.int64))
    tokens = g.op("Transpose", flat, perm=[0, 2, 1])
    g.op("LayerNormalization", tokens, g.const(np.ones(ENCODER_CHANNELS)),
         g.const(np.zeros(ENCODER_CHANNELS)), axis=-1, epsilon=1e-6, out="patch_tokens")
    t = TensorProto.FLOAT
    return g.model(
        [helper.make_tensor_value_info("image", t, ["B", 3, ENCODER_SIDE, ENCODER_SIDE])],
        [helper.make_tensor_value_info("patch_tokens", t, ["B", patches, ENCODER_CHANNELS])],
    )


# ---------------------------------------------------------------------------------------------
# Deterministic reference inputs
# ---------------------------------------------------------------------------------------------


def depth_coded_views(n: int, pad_top: int = 63) -> np.ndarray:
    """[1, n, 3, SIDE, SIDE]: depth-coded views of tilted planes (z from 0.8 m to about 9 m),
    a hole of no return in each, white padding rows above and below (as method.md §1.1 pads a
    518 x 392 photo)."""
    v, u = np.mgrid[0:SIDE, 0:SIDE]
    out = np.ones((1, n, 3, SIDE, SIDE), dtype=np.float32)
    for i in range(n):
        z = 0.8 + 0.01 * u + 0.004 * v + 0.3 * i
        code = np.round(z * 1000).astype(np.int64)
        code[100 + 10 * i:140 + 10 * i, 200:260] = 0
        shade = (u * 7 + v * 3 + 50 * i) % 256
        rgb = np.stack([code // 256, code % 256, shade]).astype(np.float32) / 255
        rows = slice(pad_top, SIDE - pad_top)
        out[0, i, :, rows] = rgb[:, rows]
    return out


def reference_inputs(kind: str, n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(1)
    if kind in ("pi3", "vggt"):
        return {"images": depth_coded_views(n)}
    if kind == "geocalib":
        return {
            "image": rng.random((1, 3, 320, 416), dtype=np.float32),
            "nmf_bases": rng.random(NMF_SHAPE, dtype=np.float32),
        }
    return {"image": rng.random((2, 3, ENCODER_SIDE, ENCODER_SIDE), dtype=np.float32)}


# ---------------------------------------------------------------------------------------------
# Files
# ---------------------------------------------------------------------------------------------


def sha256(path: pathlib.Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def git_commit() -> str:
    try:
        return subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=pathlib.Path(__file__).resolve().parent,
            capture_output=True, text=True, check=True, timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def write_model(out: pathlib.Path, name: str, kind: str, model: onnx.ModelProto,
                normalization: str, input_size, notes: str, reference: bool, n: int) -> pathlib.Path:
    path = out / f"{name}.onnx"
    onnx.save(model, path)
    manifest = {
        "format": MANIFEST_FORMAT,
        "kind": kind,
        "source": "fixture: tools/make_fixture_models.py (no trained weights)",
        "commit": git_commit(),
        "opset": OPSET,
        "normalization": normalization,
        "input_size": input_size,
        "sha256": sha256(path),
        "external_data": [],
        "fixture": True,
        "notes": notes,
    }
    (out / f"{name}.onnx.manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    if reference:
        import onnxruntime as ort

        inputs = reference_inputs(kind, n)
        session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        names = [o.name for o in session.get_outputs()]
        outputs = dict(zip(names, session.run(names, inputs)))
        for key, value in inputs.items():
            np.save(out / f"{name}.{key}.npy", value)
        np.savez(out / f"{name}.reference.npz", **inputs, **outputs)
    return path


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=pathlib.Path, required=True, help="output folder")
    p.add_argument("--truth", type=pathlib.Path,
                   help="truth.json of `floorplan_localizer simulate --truth` (poses, intrinsics, "
                        "GeoCalib defaults)")
    p.add_argument("--models", default="pi3,vggt,geocalib,encoder",
                   help="comma-separated subset of pi3, vggt, geocalib, encoder")
    p.add_argument("--views", type=int, default=10,
                   help="baked views without --truth (a synthetic spin)")
    p.add_argument("--intrinsics", type=float, nargs=4, metavar=("FX", "FY", "CX", "CY"),
                   help="model-input intrinsics (default: truth.json model_input, else "
                        "fx = fy = 323.75, cx = cy = 259)")
    p.add_argument("--camera-poses", action="store_true",
                   help="pi3: output camera_poses [1, N, 4, 4] instead of rotation_raw + translation")
    p.add_argument("--roll-deg", type=float, help="geocalib roll (default: truth view 0, else 0)")
    p.add_argument("--pitch-deg", type=float, help="geocalib pitch (default: truth view 0, else 0)")
    p.add_argument("--vfov-deg", type=float,
                   help="geocalib vertical field of view (default: truth camera, else 60)")
    p.add_argument("--nmf-shape", default=",".join(map(str, NMF_SHAPE)),
                   help="geocalib: the declared shape of its nmf_bases input (a hostile "
                        "declaration such as 1,30000,30000 tests the node's memory budget)")
    p.add_argument("--no-reference", action="store_true",
                   help="skip the reference inputs and onnxruntime outputs")
    args = p.parse_args(argv)

    truth = load_truth(args.truth) if args.truth else None
    poses = poses_of_truth(truth) if truth else default_poses(args.views)
    if len(poses) == 0:
        raise SystemExit("no poses to bake (truth.json has no cam0_from_ci)")
    if args.intrinsics:
        fx, fy, cx, cy = args.intrinsics
    elif truth:
        m = truth["model_input"]
        fx, fy, cx, cy = m["fx"], m["fy"], m["cx"], m["cy"]
    else:
        fx, fy, cx, cy = 323.75, 323.75, SIDE / 2, SIDE / 2
    view0 = truth["views"][0] if truth else {}
    roll = math.radians(args.roll_deg) if args.roll_deg is not None else view0.get("roll_rad", 0.0)
    pitch = (math.radians(args.pitch_deg) if args.pitch_deg is not None
             else view0.get("pitch_rad", 0.0))
    vfov = (math.radians(args.vfov_deg) if args.vfov_deg is not None
            else truth["camera"]["vfov_rad"] if truth else math.radians(60.0))

    args.out.mkdir(parents=True, exist_ok=True)
    wanted = [m.strip() for m in args.models.split(",") if m.strip()]
    unknown = set(wanted) - {"pi3", "vggt", "geocalib", "encoder"}
    if unknown:
        raise SystemExit(f"unknown models {sorted(unknown)}")
    n = len(poses)
    reference = not args.no_reference
    written = []
    if "pi3" in wanted:
        head = "camera_poses" if args.camera_poses else "rotation_raw (rows scaled 0.7, 1.3, 2.0) + translation"
        written.append(write_model(
            args.out, "pi3_fixture", "pi3", build_pi3(poses, fx, fy, cx, cy, args.camera_poses),
            "inside", [SIDE, SIDE],
            f"depth-code decoder; N = {n} baked views ({head}); intrinsics fx {fx} fy {fy} "
            f"cx {cx} cy {cy}; another view count fails in Reshape", reference, n))
    if "vggt" in wanted:
        if abs(cx - SIDE / 2) > 1e-9 or abs(cy - SIDE / 2) > 1e-9:
            print(f"warning: vggt assumes the principal point at ({SIDE / 2}, {SIDE / 2}), "
                  f"the baked camera has ({cx}, {cy})", file=sys.stderr)
        written.append(write_model(
            args.out, "vggt_fixture", "vggt", build_vggt(poses, fx, fy), "inside", [SIDE, SIDE],
            f"depth-code decoder; S = {n} baked views; fx {fx} fy {fy}; another view count "
            "fails in Reshape", reference, n))
    if "geocalib" in wanted:
        written.append(write_model(
            args.out, "geocalib_fixture", "geocalib",
            build_geocalib(roll, pitch, vfov, tuple(int(d) for d in args.nmf_shape.split(","))),
            "none",
            None, f"perspective fields of roll {roll} rad, pitch {pitch} rad, vfov {vfov} rad",
            reference, n))
    if "encoder" in wanted:
        written.append(write_model(
            args.out, "encoder_fixture", "encoder", build_encoder(), "imagenet",
            [ENCODER_SIDE, ENCODER_SIDE],
            "16x16 stride-16 convolution (numpy default_rng(0) weights / sqrt(768)), LayerNorm",
            reference, n))
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
