"""Parity of `fit-sim2` with OpenCV's `estimateAffinePartial2D`, the reference implementation's
Sim(2) RANSAC (method.md §1.6), on seeded synthetic scenes with known truth.

Accuracy measure: the RMS distance, over a 33 x 33 grid covering the 512 x 512 source frame,
between the points mapped by the true Sim(2) and by the estimate (target-frame pixels). Ours must
be at least as accurate as OpenCV's over the suite, and per scene within 5 % or 0.05 px.
"""

import json
import subprocess

import cv2
import numpy as np
import pytest

THRESHOLD_PX = 0.04 * 512
FRAME_PX = 512.0
SCENE_SEEDS = list(range(24))


def sim2_matrix(scale, rotation_rad, translation):
    c, s = np.cos(rotation_rad), np.sin(rotation_rad)
    return np.array([[scale * c, -scale * s, translation[0]], [scale * s, scale * c, translation[1]]])


def apply(m, pts):
    return pts @ m[:, :2].T + m[:, 2]


def make_scene(seed):
    """Random Sim(2) truth (scale 0.1..10 log-uniform, any rotation), 50..2000 matches in the
    512 px source frame, gaussian target noise of 1..4 px, 20..70 % outliers uniform over the
    truth-mapped frame's bounding box widened to at least 512 px."""
    rng = np.random.default_rng(1000 + seed)
    n = int(rng.integers(50, 2001))
    outlier_ratio = rng.uniform(0.2, 0.7)
    noise_px = rng.uniform(1.0, 4.0)
    scale = float(np.exp(rng.uniform(np.log(0.1), np.log(10.0))))
    rotation = rng.uniform(-np.pi, np.pi)
    linear = sim2_matrix(scale, rotation, (0.0, 0.0))[:, :2]
    centre_target = rng.uniform(0.0, FRAME_PX, 2)
    translation = centre_target - linear @ np.array([FRAME_PX / 2, FRAME_PX / 2])
    truth = sim2_matrix(scale, rotation, translation)
    src = rng.uniform(0.0, FRAME_PX, (n, 2))
    dst = apply(truth, src) + rng.normal(0.0, noise_px, (n, 2))
    corners = apply(truth, np.array([[0, 0], [FRAME_PX, 0], [0, FRAME_PX], [FRAME_PX, FRAME_PX]]))
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    half = np.maximum(hi - lo, FRAME_PX) / 2
    k = int(round(n * outlier_ratio))
    dst[:k] = (lo + hi) / 2 + rng.uniform(-1.0, 1.0, (k, 2)) * half
    is_inlier = np.arange(n) >= k
    return truth, src, dst, is_inlier


def grid_rms_error(estimate, truth):
    g = np.linspace(0.0, FRAME_PX, 33)
    grid = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    return float(np.sqrt(np.mean(np.sum((apply(estimate, grid) - apply(truth, grid)) ** 2, axis=1))))


def write_matches(path, src, dst, confidence=None):
    cols = [src[:, 0], src[:, 1], dst[:, 0], dst[:, 1]]
    header = "src_u,src_v,dst_u,dst_v"
    if confidence is not None:
        cols.append(confidence)
        header += ",confidence"
    np.savetxt(path, np.column_stack(cols), delimiter=",", header=header, comments="", fmt="%.17g")


def fit_ours(run_fpl, path, *extra):
    proc = run_fpl("fit-sim2", "--matches", path, *extra)
    return json.loads(proc.stdout)


def fit_opencv(src, dst, seed):
    cv2.setNumThreads(1)
    cv2.setRNGSeed(seed)
    m, mask = cv2.estimateAffinePartial2D(
        src.reshape(-1, 1, 2),
        dst.reshape(-1, 1, 2),
        method=cv2.RANSAC,
        ransacReprojThreshold=THRESHOLD_PX,
    )
    return m, mask


@pytest.fixture(scope="module")
def parity_results(tmp_path_factory, fpl_bin):
    # Module-scoped (run_fpl is per test): every scene is fitted once, then checked thrice.
    rows = []
    tmp = tmp_path_factory.mktemp("sim2")
    for seed in SCENE_SEEDS:
        truth, src, dst, is_inlier = make_scene(seed)
        path = tmp / f"scene{seed}.csv"
        write_matches(path, src, dst)
        proc = subprocess.run(
            [str(fpl_bin), "fit-sim2", "--matches", str(path), "--seed", str(seed)],
            capture_output=True,
            text=True,
            check=True,
        )
        ours = json.loads(proc.stdout)
        cv_m, cv_mask = fit_opencv(src, dst, seed)
        rows.append(
            {
                "seed": seed,
                "n": len(src),
                "truth": truth,
                "is_inlier": is_inlier,
                "ours": ours,
                "ours_err": grid_rms_error(np.array(ours["matrix"]), truth),
                "cv_err": grid_rms_error(cv_m, truth) if cv_m is not None else float("inf"),
                "cv_inliers": int(cv_mask.sum()) if cv_mask is not None else 0,
            }
        )
    return rows


def test_suite_at_least_as_accurate_as_opencv(parity_results):
    ours = np.array([r["ours_err"] for r in parity_results])
    cv = np.array([r["cv_err"] for r in parity_results])
    assert len(parity_results) >= 20
    assert np.all(np.isfinite(cv)), "OpenCV failed on a scene: the suite is too hard"
    report = ", ".join(f"{r['seed']}: {r['ours_err']:.3f}/{r['cv_err']:.3f}" for r in parity_results)
    assert ours.mean() <= cv.mean(), f"mean {ours.mean():.4f} > opencv {cv.mean():.4f} ({report})"
    assert np.median(ours) <= np.median(cv) * 1.01, report


@pytest.mark.parametrize("index", range(len(SCENE_SEEDS)))
def test_each_scene_within_tolerance_of_opencv(parity_results, index):
    r = parity_results[index]
    allowed = max(r["cv_err"] * 1.05, r["cv_err"] + 0.05)
    assert r["ours_err"] <= allowed, (
        f"seed {r['seed']} (n={r['n']}): ours {r['ours_err']:.4f} px, opencv {r['cv_err']:.4f} px"
    )


@pytest.mark.parametrize("index", range(len(SCENE_SEEDS)))
def test_inlier_mask_matches_truth(parity_results, index):
    r = parity_results[index]
    mask = np.array(r["ours"]["inlier_mask"], dtype=bool)
    truth = r["is_inlier"]
    assert r["ours"]["inlier_count"] == int(mask.sum())
    assert r["ours"]["num_correspondences"] == len(truth)
    recall = (mask & truth).sum() / truth.sum()
    precision = (mask & truth).sum() / max(mask.sum(), 1)
    assert recall >= 0.99 and precision >= 0.9, (recall, precision)


def test_json_is_consistent_and_reproducible(run_fpl, tmp_path):
    truth, src, dst, _ = make_scene(3)
    path = tmp_path / "m.csv"
    write_matches(path, src, dst)
    a = fit_ours(run_fpl, path, "--seed", "5")
    b = fit_ours(run_fpl, path, "--seed", "5")
    assert a == b
    m = sim2_matrix(a["scale"], a["rotation_rad"], a["translation"])
    np.testing.assert_allclose(m, np.array(a["matrix"]), atol=1e-9)
    assert 0 < a["score"] <= a["inlier_count"]
    assert 1 <= a["iterations"] <= 2000


def test_fixed_scale_keeps_the_known_scale(run_fpl, tmp_path):
    truth, src, dst, _ = make_scene(7)
    known = float(np.hypot(truth[0, 0], truth[1, 0]))
    path = tmp_path / "m.csv"
    write_matches(path, src, dst)
    out = fit_ours(run_fpl, path, "--fixed-scale", repr(known))
    assert out["scale"] == pytest.approx(known, rel=1e-12)
    assert grid_rms_error(np.array(out["matrix"]), truth) < 2.0


def test_bench_repeat_reports_timing(run_fpl, tmp_path):
    _, src, dst, _ = make_scene(1)
    path = tmp_path / "m.csv"
    write_matches(path, src, dst, confidence=np.full(len(src), 0.5))
    out = fit_ours(run_fpl, path, "--bench-repeat", "3", "--weighted")
    t = out["timing_ms"]
    assert t["repeats"] == 3 and 0 < t["min"] <= t["median"]


def test_coincident_rows_fail_cleanly(run_fpl, tmp_path):
    path = tmp_path / "m.csv"
    path.write_text("src_u,src_v,dst_u,dst_v\n10,20,30,40\n10,20,30,40\n")
    proc = run_fpl("fit-sim2", "--matches", path, check=False)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "no Sim(2) model found" in lines[0], proc.stderr
    assert "panicked" not in proc.stderr


@pytest.mark.parametrize(
    "content, message",
    [
        (None, "cannot read"),
        ("src_u,src_v,dst_u,dst_v\n1,2,3,4\n", "at least 2 are needed"),
        ("src_u,src_v,dst_u,dst_v\n1,2,3,4\n5,6,x,8\n", "line 3"),
        ("src_u,src_v,dst_u,dst_v\n1,2,3,4\n5,6,7\n", "line 3: expected 4 or 5"),
    ],
)
def test_bad_inputs_give_one_line_errors(run_fpl, tmp_path, content, message):
    path = tmp_path / "m.csv"
    if content is not None:
        path.write_text(content)
    proc = run_fpl("fit-sim2", "--matches", path, check=False)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
