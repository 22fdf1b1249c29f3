"""Independent numpy implementation of the SceneAligner density map (method.md §1.3).

Written from the text of docs/method.md, not from the Rust code, so that the parity tests compare two
implementations. Arithmetic order is spelled out where bit-exactness depends on it:

- The ground-frame rotation and the point rotation use explicit element-wise products and
  sums, evaluated left to right (`r0 * x + r1 * y + r2 * z`). `points @ R.T` would go through
  BLAS, whose fused multiply-adds and blocking change the last bits, and a last-bit change
  can move a point across a percentile threshold.
- Percentiles are `np.percentile` (method "linear") with a Python float `q`: for float32
  confidences numpy then interpolates in float32, for float64 coordinates in float64.
- Rendering: u and v in float64, rounded to float32, truncated toward zero; counts per pixel;
  then in float32 `d = counts ** gamma`, `d = d / d.max() * 255`, `255 - d`, clip, truncate.

Also holds small PLY writers (ascii and binary little endian) used by the tests and the
benchmark script.
"""

from __future__ import annotations

import math
import pathlib
import time
from dataclasses import dataclass, field

import numpy as np

DEFAULTS = {
    "size": 512,
    "margin": 0.1,
    "confidence_percentile": 45.0,
    "height_low_percentile": 5.0,
    "height_high_percentile": 80.0,
    "horizontal_percentile": 2.5,
    "gamma": 0.5,
}


def _normalize(v):
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return [v[0] / n, v[1] / n, v[2] / n]


def _cross(a, b):
    return [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]


def ground_rotation(gravity_down) -> np.ndarray:
    """Rows x, y, z of the ground frame (method.md §1.3 Gram-Schmidt), +Y along gravity."""
    g = [float(c) for c in gravity_down]
    y = _normalize(g)
    x_ref = [1.0, 0.0, 0.0]
    if abs(y[0] * x_ref[0] + y[1] * x_ref[1] + y[2] * x_ref[2]) > 0.9999:
        x_ref = [0.0, 0.0, 1.0]
    z = _normalize(_cross(x_ref, y))
    x = _normalize(_cross(y, z))
    z = _normalize(_cross(x, y))
    return np.array([x, y, z], dtype=np.float64)


@dataclass
class DensityResult:
    image: np.ndarray  # (size, size) uint8
    rotation: np.ndarray
    scale: float
    min_x: float
    min_z: float
    cx: float
    cz: float
    kept: dict = field(default_factory=dict)
    height_band: tuple = (0.0, 0.0)


def density_map(points, confidence, gravity_down, **params) -> DensityResult:
    """method.md §1.3 on float64 points (N, 3) in the reference frame; confidence float32 or None."""
    p = {**DEFAULTS, **params}
    size = int(p["size"])
    points = np.asarray(points, dtype=np.float64)
    finite = np.isfinite(points).all(axis=1)
    if confidence is not None:
        confidence = np.asarray(confidence, dtype=np.float32)
        finite &= np.isfinite(confidence)
    kept = {"input": int(points.shape[0]), "non_finite": int((~finite).sum())}
    points = points[finite]
    if confidence is not None:
        confidence = confidence[finite]

    rot = ground_rotation(gravity_down)
    px, py, pz = points[:, 0], points[:, 1], points[:, 2]
    gx = rot[0, 0] * px + rot[0, 1] * py + rot[0, 2] * pz
    gy = rot[1, 0] * px + rot[1, 1] * py + rot[1, 2] * pz
    gz = rot[2, 0] * px + rot[2, 1] * py + rot[2, 2] * pz

    if confidence is not None:
        threshold = np.percentile(confidence, float(p["confidence_percentile"]))
        mask = confidence > threshold
        gx, gy, gz = gx[mask], gy[mask], gz[mask]
    kept["confidence"] = int(gx.size)

    y_low = np.percentile(gy, float(p["height_low_percentile"]))
    y_high = np.percentile(gy, float(p["height_high_percentile"]))
    mask = (gy >= y_low) & (gy <= y_high)
    gx, gz = gx[mask], gz[mask]
    kept["height"] = int(gx.size)

    q = float(p["horizontal_percentile"])
    x_low, x_high = np.percentile(gx, q), np.percentile(gx, 100.0 - q)
    z_low, z_high = np.percentile(gz, q), np.percentile(gz, 100.0 - q)
    mask = (gx >= x_low) & (gx <= x_high) & (gz >= z_low) & (gz <= z_high)
    gx, gz = gx[mask], gz[mask]
    kept["horizontal"] = int(gx.size)

    min_x, max_x = float(gx.min()), float(gx.max())
    min_z, max_z = float(gz.min()), float(gz.max())
    width_m, height_m = max_x - min_x, max_z - min_z
    scale = size * (1.0 - 2.0 * float(p["margin"])) / max(width_m, height_m)
    cx = (size - width_m * scale) / 2.0
    cz = (size - height_m * scale) / 2.0
    u = (gx - min_x) * scale + cx
    v = (size - 1) - ((gz - min_z) * scale + cz)
    iu = u.astype(np.float32).astype(np.int64)
    iv = v.astype(np.float32).astype(np.int64)
    inside = (iu >= 0) & (iu < size) & (iv >= 0) & (iv < size)
    kept["rendered"] = int(inside.sum())
    counts = np.bincount(iv[inside] * size + iu[inside], minlength=size * size)
    d = counts.reshape(size, size).astype(np.float32) ** float(p["gamma"])
    d = d / d.max() * 255
    image = np.clip(255 - d, 0, 255).astype(np.uint8)
    return DensityResult(image, rot, scale, min_x, min_z, cx, cz, kept, (float(y_low), float(y_high)))


def time_density_map(points, confidence, gravity_down, repeats: int = 3, **params) -> dict:
    """Times `density_map` (ground frame through rendering); returns median and min in ms."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        density_map(points, confidence, gravity_down, **params)
        times.append((time.perf_counter() - start) * 1e3)
    times.sort()
    return {"median": times[len(times) // 2], "min": times[0], "repeats": repeats}


_PLY_TYPES = {np.dtype("<f4"): "float", np.dtype("<f8"): "double"}


def write_ply(path, points, confidence=None, *, ascii=False, coord_dtype="<f8", extra=False):
    """Writes a PLY vertex cloud (x y z [confidence float]); `extra` adds an unused uchar
    property per vertex and a face element with a list property, which readers must skip."""
    path = pathlib.Path(path)
    points = np.asarray(points)
    n = points.shape[0]
    coord_dtype = np.dtype(coord_dtype)
    fields = [("x", coord_dtype), ("y", coord_dtype), ("z", coord_dtype)]
    if extra:
        fields.append(("red", np.dtype("u1")))
    if confidence is not None:
        fields.append(("confidence", np.dtype("<f4")))
    names = {"u1": "uchar"}
    header = ["ply", f"format {'ascii' if ascii else 'binary_little_endian'} 1.0",
              "comment written by density_reference.py", f"element vertex {n}"]
    for name, dt in fields:
        header.append(f"property {_PLY_TYPES.get(dt, names.get(dt.str[1:], 'uchar'))} {name}")
    faces = [(0, 1, 2), (1, 2, 3)] if extra and n >= 4 else []
    if extra:
        header += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
    header.append("end_header")
    rec = np.zeros(n, dtype=fields)
    rec["x"], rec["y"], rec["z"] = points[:, 0], points[:, 1], points[:, 2]
    if extra:
        rec["red"] = 7
    if confidence is not None:
        rec["confidence"] = confidence
    with open(path, "wb") as f:
        f.write(("\n".join(header) + "\n").encode())
        if ascii:
            lines = []
            for row in rec:
                lines.append(" ".join(repr(row[name].item()) if dt.kind == "f" and dt.itemsize == 8
                                      else str(row[name]) for name, dt in fields))
            for face in faces:
                lines.append("3 " + " ".join(map(str, face)))
            f.write(("\n".join(lines) + "\n").encode())
        else:
            f.write(rec.tobytes())
            for face in faces:
                f.write(np.array([3], dtype="u1").tobytes() + np.array(face, dtype="<i4").tobytes())
