#!/usr/bin/env python3
"""Density-map speed: the numpy reference vs the Rust binary on the same cloud, same run.

Generates a seeded cloud of 10 x 518 x 518 = 2,683,240 points (a chunk of ten pi3 views:
walls, floor, ceiling, clutter, outliers, confidences; tilted gravity), writes it as binary
PLY, times `tests/python/density_reference.density_map` (median of a few runs) and the
binary's `--bench-repeat` (in-memory computation, ground frame through rendering,
single-threaded), and prints `density: numpy X ms, rust Y ms, ratio Z x`.

Build first: `cargo build --release`, then
`FPL_BIN=target/release/floorplan_localizer python3 scripts/bench/density.py`.
`main()` returns the numbers as a dict for wrappers.
"""

import json
import os
import pathlib
import subprocess
import sys
import tempfile

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "python"))
import density_reference as ref  # noqa: E402

N_POINTS = 10 * 518 * 518
NUMPY_REPEATS = int(os.environ.get("DENSITY_NUMPY_REPEATS", "3"))
RUST_REPEATS = int(os.environ.get("DENSITY_RUST_REPEATS", "15"))


def make_cloud(seed=0, n=N_POINTS):
    rng = np.random.default_rng(seed)
    kind = rng.random(n)
    x = rng.uniform(0.0, 8.0, n)
    z = rng.uniform(0.0, 5.0, n)
    y = rng.uniform(-1.0, 1.5, n)
    wall = kind < 0.55
    side = rng.integers(0, 4, n)
    x = np.where(wall & (side == 0), 0.0, np.where(wall & (side == 1), 8.0, x))
    z = np.where(wall & (side == 2), 0.0, np.where(wall & (side == 3), 5.0, z))
    y = np.where((kind >= 0.55) & (kind < 0.75), 1.5, np.where((kind >= 0.75) & (kind < 0.85), -1.0, y))
    pts = np.stack([x, y, z], axis=1) + rng.normal(0, 0.01, (n, 3))
    out = kind > 0.97
    pts[out] = rng.uniform([-10, -5, -10], [18, 5, 15], (int(out.sum()), 3))
    conf = np.where(out, rng.beta(1, 5, n), rng.beta(4, 2, n)).astype(np.float32)
    c, s = np.cos(0.15), np.sin(0.15)
    tilt = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    gravity = tilt @ np.array([0.0, 1.0, 0.0])
    return pts @ tilt.T, conf, gravity


def binary_path():
    env = os.environ.get("FPL_BIN")
    return pathlib.Path(env) if env else REPO / "target" / "release" / "floorplan_localizer"


def main() -> dict:
    points, conf, gravity = make_cloud()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        ply = tmp / "bench.ply"
        ref.write_ply(ply, points, conf)
        numpy_ms = ref.time_density_map(points, conf, gravity, repeats=NUMPY_REPEATS)
        meta = tmp / "m.json"
        cmd = [str(binary_path()), "density", "--points", str(ply),
               "--gravity", ",".join(repr(float(g)) for g in gravity),
               "--out", str(tmp / "d.png"), "--meta", str(meta), "--bench-repeat", str(RUST_REPEATS)]
        subprocess.run(cmd, check=True, capture_output=True, text=True)
        rust_ms = json.loads(meta.read_text())["timing_ms"]
    result = {
        "points": N_POINTS,
        "numpy_ms": numpy_ms["median"],
        "numpy_min_ms": numpy_ms["min"],
        "rust_ms": rust_ms["median"],
        "rust_min_ms": rust_ms["min"],
        "ratio": numpy_ms["median"] / rust_ms["median"],
    }
    print(f"density: numpy {result['numpy_ms']:.1f} ms, rust {result['rust_ms']:.1f} ms, "
          f"ratio {result['ratio']:.1f} x")
    return result


if __name__ == "__main__":
    main()
