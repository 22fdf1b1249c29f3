"""`floorplan_localizer align` on a generated floorplan and point cloud with a known pose.

The plan is drawn with OpenCV (black walls on white, plus a text label); the cloud holds the
same walls inside a window, extruded 0.1-2.5 m, turned by a known yaw and shifted, in camera
axes (gravity +Y). `alignment.json` must give back the known plan_from_density, computed here
from the density projection the tool reports.
"""

import json
import math

import cv2
import numpy as np
import pytest

RES = 0.05  # m per plan pixel
WALLS = [  # plan metres, y down
    ((1, 1), (24, 1)), ((1, 24), (24, 24)), ((1, 1), (1, 24)), ((24, 1), (24, 24)),
    ((1, 11), (6, 11)), ((7, 11), (15, 11)), ((16, 11), (24, 11)),
    ((1, 13), (10, 13)), ((11, 13), (24, 13)),
    ((8, 1), (8, 11)), ((17, 1), (17, 11)), ((6, 13), (6, 24)), ((14, 13), (14, 24)),
    ((14, 18), (24, 18)),
]
YAW = 0.9
SHIFT = np.array([2.0, -3.0])


def draw_plan(path):
    img = np.full((512, 512, 3), 255, np.uint8)
    for (x0, y0), (x1, y1) in WALLS:
        cv2.line(img, (round(x0 / RES), round(y0 / RES)), (round(x1 / RES), round(y1 / RES)), (0, 0, 0), 2)
    cv2.putText(img, "OFFICE 12", (60, 120), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    cv2.imwrite(str(path), img)


def write_cloud(path):
    c, s = math.cos(YAW), math.sin(YAW)
    pts = []
    for (x0, y0), (x1, y1) in WALLS:
        n = int(math.hypot(x1 - x0, y1 - y0) / 0.03)
        t = np.linspace(0, 1, n + 1)
        xy = np.stack([x0 + t * (x1 - x0), y0 + t * (y1 - y0)], 1)
        keep = (xy[:, 0] >= 3) & (xy[:, 0] <= 16) & (xy[:, 1] >= 3) & (xy[:, 1] <= 16)
        for p in xy[keep]:
            g = np.array([c * p[0] - s * p[1], s * p[0] + c * p[1]]) + SHIFT  # ground (x, -z)
            for h in np.arange(0.1, 2.6, 0.25):
                pts.append((g[0], -h, -g[1]))
    pts = np.array(pts)
    with open(path, "w") as f:
        f.write(f"ply\nformat ascii 1.0\nelement vertex {len(pts)}\n")
        f.write("property float x\nproperty float y\nproperty float z\nend_header\n")
        np.savetxt(f, pts, fmt="%.5f")


def sim2(d):
    return d["scale"], d["rotation_rad"], np.array(d["translation"], float)


def apply(t, p):
    s, r, tr = t
    c, sn = math.cos(r), math.sin(r)
    return s * np.array([c * p[0] - sn * p[1], sn * p[0] + c * p[1]]) + tr


def expected_plan_from_density(alignment, p):
    """Plan px of density px p: density -> ground (x, -z) -> plan metres -> plan px."""
    s, r, t = sim2(alignment["density_from_ground_flipped"])
    g = (np.array(p) - t) / s  # r is 0
    q = g - SHIFT
    c, sn = math.cos(-YAW), math.sin(-YAW)
    m = np.array([c * q[0] - sn * q[1], sn * q[0] + c * q[1]])
    return m / RES


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    d = tmp_path_factory.mktemp("align")
    draw_plan(d / "plan.png")
    write_cloud(d / "cloud.ply")
    return d


@pytest.mark.parametrize("known", [True, False])
def test_align_recovers_the_known_pose(run_fpl, scene, known):
    out = scene / ("out_known" if known else "out_free")
    args = ["align", "--points", scene / "cloud.ply", "--gravity", "0,1,0",
            "--floorplan", scene / "plan.png", "--out", out, "--seed", "4"]
    if known:
        args += ["--resolution", RES, "--known-scale"]
    run_fpl(*args)
    alignment = json.loads((out / "alignment.json").read_text())
    for name in ("density.png", "overlay.png"):
        assert (out / name).stat().st_size > 1000
    got = sim2(alignment["plan_from_density"])
    for p in [(128, 128), (256, 256), (384, 300)]:
        err = np.linalg.norm(apply(got, p) - expected_plan_from_density(alignment, p))
        assert err < 4.0, f"density px {p}: {err:.2f} plan px off"
    assert 0.5 < alignment["score"] <= 1.0
    assert alignment["inliers"] > 0.5 * alignment["correspondences"] > 100
    overlay = cv2.imread(str(out / "overlay.png"))
    assert overlay.shape[:2] == (512, 512)


def test_bad_inputs_give_one_error_line(run_fpl, scene, tmp_path):
    base = ["align", "--points", scene / "cloud.ply", "--gravity", "0,1,0",
            "--floorplan", scene / "plan.png", "--out", tmp_path / "o"]
    cases = [
        base + ["--known-scale"],
        ["align", "--points", tmp_path / "missing.ply", "--gravity", "0,1,0",
         "--floorplan", scene / "plan.png", "--out", tmp_path / "o"],
        base[:5] + ["--floorplan", tmp_path / "missing.png", "--out", tmp_path / "o"],
        ["align", "--points", scene / "cloud.ply", "--gravity", "0,0,0",
         "--floorplan", scene / "plan.png", "--out", tmp_path / "o"],
    ]
    for args in cases:
        proc = run_fpl(*args, check=False)
        assert proc.returncode != 0
        lines = [line for line in proc.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and lines[0].startswith("error:"), proc.stderr
        assert "panicked" not in proc.stderr


def test_a_rejected_alignment_is_reported_not_published(run_fpl, scene, tmp_path):
    """The node's rule: below `matcher.min_confidence` there is no pose, only the reason."""
    out = tmp_path / "rejected"
    proc = run_fpl("align", "--points", scene / "cloud.ply", "--gravity", "0,1,0",
                   "--floorplan", scene / "plan.png", "--out", out, "--seed", "4",
                   "--min-confidence", "1.0", check=False)
    assert proc.returncode == 1, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "rejected: matcher confidence below minimum" in lines[0], proc.stderr
    alignment = json.loads((out / "alignment.json").read_text())
    assert alignment["status"].startswith("matcher confidence below minimum")
    assert alignment["plan_from_density"] is None
    assert alignment["min_confidence"] == 1.0 and alignment["score"] < 1.0
    assert (out / "density.png").stat().st_size > 1000
    assert not (out / "overlay.png").exists()
