#!/usr/bin/env python3
"""Times our Sim(2) RANSAC (`fit-sim2 --bench-repeat`) against OpenCV's
`estimateAffinePartial2D` (single thread) on the same seeded input: 5,000 correspondences,
50 % outliers, 2 px noise. Both accuracies are the RMS distance, over a 33 x 33 grid of the
512 x 512 source frame, between truth-mapped and estimate-mapped points.

Run from the repository root after `cargo build --release`:
    FPL_BIN=target/release/floorplan_localizer python scripts/bench/ransac.py
Prints `ransac: opencv X ms, rust Y ms, ratio Z x, err opencv A px, rust B px`;
`main()` returns the numbers as a dict.
"""

import json
import os
import pathlib
import subprocess
import tempfile
import time

import cv2
import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
COUNT = 5000
OUTLIER_RATIO = 0.5
NOISE_PX = 2.0
THRESHOLD_PX = 0.04 * 512
REPEATS = 50
SEED = 7


def sim2_matrix(scale, rotation_rad, tx, ty):
    c, s = np.cos(rotation_rad), np.sin(rotation_rad)
    return np.array([[scale * c, -scale * s, tx], [scale * s, scale * c, ty]])


def apply(m, pts):
    return pts @ m[:, :2].T + m[:, 2]


def make_scene(seed=SEED):
    rng = np.random.default_rng(seed)
    truth = sim2_matrix(0.8, 0.6, 150.0, -20.0)
    src = rng.uniform(0.0, 512.0, (COUNT, 2))
    dst = apply(truth, src) + rng.normal(0.0, NOISE_PX, (COUNT, 2))
    k = int(COUNT * OUTLIER_RATIO)
    dst[:k] = rng.uniform(0.0, 512.0, (k, 2))
    return truth, src, dst


def grid_rms_error(estimate, truth):
    g = np.linspace(0.0, 512.0, 33)
    grid = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    return float(np.sqrt(np.mean(np.sum((apply(estimate, grid) - apply(truth, grid)) ** 2, axis=1))))


def time_opencv(src, dst, repeats=REPEATS):
    cv2.setNumThreads(1)
    src32 = src.reshape(-1, 1, 2)
    dst32 = dst.reshape(-1, 1, 2)
    times, m = [], None
    for _ in range(repeats):
        cv2.setRNGSeed(SEED)
        start = time.perf_counter()
        m, _ = cv2.estimateAffinePartial2D(
            src32, dst32, method=cv2.RANSAC, ransacReprojThreshold=THRESHOLD_PX
        )
        times.append((time.perf_counter() - start) * 1e3)
    return m, float(np.median(times)), float(np.min(times))


def run_ours(src, dst, repeats=REPEATS):
    binary = os.environ.get("FPL_BIN", str(REPO / "target" / "release" / "floorplan_localizer"))
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "matches.csv"
        np.savetxt(
            path,
            np.column_stack([src, dst]),
            delimiter=",",
            header="src_u,src_v,dst_u,dst_v",
            comments="",
            fmt="%.17g",
        )
        proc = subprocess.run(
            [binary, "fit-sim2", "--matches", str(path), "--seed", str(SEED),
             "--bench-repeat", str(repeats)],
            capture_output=True, text=True, check=True,
        )
    return json.loads(proc.stdout)


def main():
    truth, src, dst = make_scene()
    cv_m, cv_median, cv_min = time_opencv(src, dst)
    ours = run_ours(src, dst)
    result = {
        "opencv_ms": cv_median,
        "opencv_min_ms": cv_min,
        "rust_ms": ours["timing_ms"]["median"],
        "rust_min_ms": ours["timing_ms"]["min"],
        "ratio": cv_median / ours["timing_ms"]["median"],
        "err_opencv_px": grid_rms_error(cv_m, truth),
        "err_rust_px": grid_rms_error(np.array(ours["matrix"]), truth),
        "rust_iterations": ours["iterations"],
        "rust_inliers": ours["inlier_count"],
        "count": COUNT,
        "outlier_ratio": OUTLIER_RATIO,
    }
    print(
        f"ransac: opencv {result['opencv_ms']:.3f} ms, rust {result['rust_ms']:.3f} ms, "
        f"ratio {result['ratio']:.2f} x, err opencv {result['err_opencv_px']:.4f} px, "
        f"rust {result['err_rust_px']:.4f} px"
    )
    return result


if __name__ == "__main__":
    main()
