#!/usr/bin/env python3
"""Density-map speed: the numpy reference vs the Rust binary on the same cloud, same run.

Generates a seeded cloud of 10 x 518 x 518 = 2,683,240 points (a chunk of ten pi3 views:
walls, floor, ceiling, clutter, outliers, confidences; tilted gravity), writes it as binary
PLY, times `tests/python/density_reference.density_map` (median of a few runs) and the
binary's `--bench-repeat` (in-memory computation, ground frame through rendering, on the
default thread count of `DensityWorkspace`: 2, or 1 on a single-threaded machine), and prints
`density: numpy X ms, rust Y ms, ratio Z x`.

It also prints the memory-bandwidth bound: the bytes the computation must read at least once
(3 x f64 coordinates + 1 x f32 confidence per point, the layout the binary holds in memory)
divided by the single-threaded streaming read bandwidth measured here in numpy (the best of
several `ndarray.max()` over a float64 buffer the size of the input; see
`streaming_bandwidth`), as `rust X ms, bound Y ms`.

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
import time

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


BYTES_PER_POINT = 3 * 8 + 4
BANDWIDTH_REPEATS = int(os.environ.get("DENSITY_BANDWIDTH_REPEATS", "15"))


def streaming_bandwidth(nbytes, repeats=BANDWIDTH_REPEATS):
    """Single-threaded read bandwidth in bytes/s: the best of `repeats` `ndarray.max()` over
    a float64 buffer of `nbytes` (a numpy ufunc reduction: one thread, SIMD, one compare per
    element, so bound by reading the buffer). Same size as the input, so it sees the same
    caches as the computation it bounds."""
    buf = np.random.default_rng(1).random(max(1, nbytes // 8))
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        buf.max()
        best = min(best, time.perf_counter() - start)
    return buf.nbytes / best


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
    input_bytes = N_POINTS * BYTES_PER_POINT
    bandwidth = streaming_bandwidth(input_bytes)
    bound_ms = input_bytes / bandwidth * 1e3
    result = {
        "points": N_POINTS,
        "input_bytes": input_bytes,
        "bandwidth_gb_s": bandwidth / 1e9,
        "bound_ms": bound_ms,
        "numpy_ms": numpy_ms["median"],
        "numpy_min_ms": numpy_ms["min"],
        "rust_ms": rust_ms["median"],
        "rust_min_ms": rust_ms["min"],
        "ratio": numpy_ms["median"] / rust_ms["median"],
        "ratio_best": numpy_ms["min"] / rust_ms["min"],
        "rust_over_bound": rust_ms["median"] / bound_ms,
    }
    print(f"density: numpy {result['numpy_ms']:.1f} ms (best {result['numpy_min_ms']:.1f}), "
          f"rust {result['rust_ms']:.1f} ms (best {result['rust_min_ms']:.1f}), "
          f"ratio {result['ratio']:.1f} x (best-of ratio {result['ratio_best']:.1f} x); "
          f"rust {result['rust_ms']:.1f} ms, bound {bound_ms:.1f} ms "
          f"({input_bytes / 1e6:.1f} MB at {bandwidth / 1e9:.1f} GB/s numpy max() read bandwidth, 1 thread; "
          f"rust = {result['rust_over_bound']:.1f} x bound)")
    return result


if __name__ == "__main__":
    main()
