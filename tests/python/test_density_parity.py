"""Parity of `floorplan_localizer density` with an independent numpy implementation (method.md §1.3).

Seeded random scenes (rooms and corridors as vertical planes, floor, ceiling, clutter, noise,
outliers, confidences) are tilted by a random rotation, written as PLY in several encodings,
run through the binary, and compared with `density_reference.density_map`.
"""

import json

import cv2
import numpy as np
import pytest

import density_reference as ref


def random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def rectangle_walls(rng, x0, z0, x1, z1, n, y_top, y_bottom):
    per = rng.multinomial(n, [0.25] * 4)
    out = []
    for side, m in enumerate(per):
        t = rng.random(m)
        if side == 0:
            x, z = x0 + t * (x1 - x0), np.full(m, z0)
        elif side == 1:
            x, z = x0 + t * (x1 - x0), np.full(m, z1)
        elif side == 2:
            x, z = np.full(m, x0), z0 + t * (z1 - z0)
        else:
            x, z = np.full(m, x1), z0 + t * (z1 - z0)
        out.append(np.stack([x, rng.uniform(y_top, y_bottom, m), z], axis=1))
    return np.concatenate(out)


def make_scene(seed, n=30_000, with_conf=True, quantize=None):
    """Ground-frame scene (+y down), then a random tilt; returns points, conf, gravity."""
    rng = np.random.default_rng(seed)
    floor_y, ceil_y = rng.uniform(1.2, 1.8), rng.uniform(-1.3, -0.8)
    parts = []
    n_rooms = int(rng.integers(1, 4))
    x = 0.0
    for _ in range(n_rooms):
        w, d = rng.uniform(2.5, 7.0), rng.uniform(2.0, 6.0)
        parts.append(rectangle_walls(rng, x, 0.0, x + w, d, int(n * 0.5 / n_rooms), ceil_y, floor_y))
        x += w
    if rng.random() < 0.6:  # a corridor along the rooms
        parts.append(rectangle_walls(rng, 0.0, -1.6, x, 0.0, int(n * 0.1), ceil_y, floor_y))
    lo = np.concatenate(parts).min(axis=0)
    hi = np.concatenate(parts).max(axis=0)
    m_plane = int(n * 0.12)
    for y in (floor_y, ceil_y):
        parts.append(np.stack([rng.uniform(lo[0], hi[0], m_plane), np.full(m_plane, y),
                               rng.uniform(lo[2], hi[2], m_plane)], axis=1))
    m_clutter = int(n * 0.08)
    centre = rng.uniform(lo, hi, (8, 3))
    clutter = centre[rng.integers(0, 8, m_clutter)] + rng.normal(0, 0.3, (m_clutter, 3))
    clutter[:, 1] = rng.uniform(floor_y - 1.0, floor_y, m_clutter)
    parts.append(clutter)
    pts = np.concatenate(parts)
    pts += rng.normal(0, 0.01, pts.shape)
    m_out = max(n - len(pts), 100)
    span = hi - lo
    outliers = rng.uniform(lo - 2 * span, hi + 2 * span, (m_out, 3))
    pts = np.concatenate([pts, outliers])
    conf = np.concatenate([rng.beta(4, 2, len(pts) - m_out), rng.beta(1, 5, m_out)]).astype(np.float32)
    order = rng.permutation(len(pts))
    pts, conf = pts[order], conf[order]
    rot = random_rotation(rng)
    pts_ref = pts @ rot.T  # reference_from_ground: any numeric path is fine here
    gravity = rot @ np.array([0.0, 1.0, 0.0]) * rng.uniform(0.5, 9.81)
    if quantize:
        pts_ref = np.round(pts_ref, quantize)
        conf = np.round(conf, 2).astype(np.float32)
    return pts_ref, (conf if with_conf else None), gravity


SCENES = [
    # seed, encoding, confidences, params, quantize
    (1, "binary_f64", True, {}, None),
    (2, "binary_f32", True, {}, None),
    (3, "ascii", True, {}, None),
    (4, "binary_f64", False, {}, None),
    (5, "ascii", False, {}, None),
    (6, "binary_f64_extra", True, {"gamma": 1.0, "margin": 0.05}, None),
    (7, "binary_f32", True, {"gamma": 0.25, "confidence_percentile": 30.0, "horizontal_percentile": 5.0}, None),
    (8, "ascii_extra", True, {"size": 256, "height_low_percentile": 10.0, "height_high_percentile": 90.0}, 2),
    (9, "binary_f64", True, {"gamma": 0.75, "horizontal_percentile": 0.0}, None),
    (10, "binary_f64", True, {}, 3),
]

FLAG = {
    "size": "--size",
    "margin": "--margin",
    "gamma": "--gamma",
    "confidence_percentile": "--confidence-percentile",
    "height_low_percentile": "--height-low-percentile",
    "height_high_percentile": "--height-high-percentile",
    "horizontal_percentile": "--horizontal-percentile",
}


@pytest.mark.parametrize("seed,encoding,with_conf,params,quantize", SCENES)
def test_density_matches_numpy(tmp_path, run_fpl, seed, encoding, with_conf, params, quantize):
    pts, conf, gravity = make_scene(seed, with_conf=with_conf, quantize=quantize)
    if seed == 3:  # some non-finite points, dropped first by both
        pts[5] = [np.nan, 0, 0]
        pts[17] = [0, np.inf, 0]
    ply = tmp_path / "cloud.ply"
    coord_dtype = "<f4" if "f32" in encoding else "<f8"
    ref.write_ply(ply, pts, conf, ascii=encoding.startswith("ascii"), coord_dtype=coord_dtype,
                  extra="extra" in encoding)
    if coord_dtype == "<f4":
        pts = pts.astype(np.float32).astype(np.float64)
    out, meta_path = tmp_path / "d.png", tmp_path / "d.json"
    gravity_arg = ",".join(repr(float(g)) for g in gravity)
    flags = [x for k, v in params.items() for x in (FLAG[k], v)]
    run_fpl("density", "--points", ply, "--gravity", gravity_arg, "--out", out, "--meta", meta_path, *flags)
    want = ref.density_map(pts, conf, gravity, **params)
    meta = json.loads(meta_path.read_text())
    got = cv2.imread(str(out), cv2.IMREAD_UNCHANGED)
    assert got.dtype == np.uint8 and got.shape == want.image.shape, got.shape

    diff = np.abs(got.astype(int) - want.image.astype(int))
    assert diff.max() == 0, f"{(diff != 0).sum()} pixels differ, by up to {diff.max()} gray levels"

    proj = meta["projection"]
    for key in ("scale", "min_x", "min_z", "cx", "cz"):
        assert proj[key] == pytest.approx(getattr(want, key), rel=1e-6, abs=1e-9), key
    counts = meta["counts"]
    assert counts["non_finite"] == want.kept["non_finite"]
    for stage in ("confidence", "height", "horizontal", "rendered"):
        assert counts[stage] == want.kept[stage], stage
    assert np.allclose(meta["ground_from_reference"], want.rotation, rtol=0, atol=1e-12)
    band = meta["height_band"]
    assert (band["low_m"], band["high_m"]) == pytest.approx(want.height_band, rel=1e-12)

    # The two stored forms of ground (x, z) -> pixel (u, v) agree with the projection formula.
    a = np.array(meta["density_from_ground_xz"])
    sim = meta["density_from_ground_flipped"]
    x, z = 1.25, -0.5
    u = (x - want.min_x) * want.scale + want.cx
    v = (want.image.shape[0] - 1) - ((z - want.min_z) * want.scale + want.cz)
    assert a @ [x, z, 1.0] == pytest.approx([u, v], abs=1e-6)
    s, r, t = sim["scale"], sim["rotation_rad"], sim["translation"]
    uv = s * np.array([[np.cos(r), -np.sin(r)], [np.sin(r), np.cos(r)]]) @ [x, -z] + np.array(t)
    assert uv == pytest.approx([u, v], abs=1e-6)


def _expect_failure(run_fpl, tmp_path, *args, needle):
    proc = run_fpl("density", *args, "--out", tmp_path / "o.png", "--meta", tmp_path / "o.json", check=False)
    assert proc.returncode != 0
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert "panicked" not in proc.stderr
    assert needle in lines[0], lines[0]
    assert not (tmp_path / "o.png").exists()


def test_bad_inputs_fail_with_one_line(tmp_path, run_fpl):
    good = tmp_path / "good.ply"
    pts, conf, gravity = make_scene(11, n=2000)
    ref.write_ply(good, pts, conf)
    _expect_failure(run_fpl, tmp_path, "--points", tmp_path / "missing.ply", "--gravity", "0,1,0",
                    needle="missing.ply")
    not_ply = tmp_path / "not.ply"
    not_ply.write_text("hello world\n")
    _expect_failure(run_fpl, tmp_path, "--points", not_ply, "--gravity", "0,1,0", needle="not a PLY")
    empty = tmp_path / "empty.ply"
    ref.write_ply(empty, np.zeros((0, 3)), None)
    _expect_failure(run_fpl, tmp_path, "--points", empty, "--gravity", "0,1,0", needle="zero vertices")
    big = tmp_path / "big.ply"
    big.write_bytes(b"ply\nformat binary_big_endian 1.0\nelement vertex 1\nend_header\n")
    _expect_failure(run_fpl, tmp_path, "--points", big, "--gravity", "0,1,0", needle="big_endian")
    _expect_failure(run_fpl, tmp_path, "--points", good, "--gravity", "0,nan,0", needle="gravity")
    _expect_failure(run_fpl, tmp_path, "--points", good, "--gravity", "0,0,0", needle="gravity")
    same = tmp_path / "same.ply"
    ref.write_ply(same, pts, np.full(len(pts), 0.5, dtype=np.float32))
    _expect_failure(run_fpl, tmp_path, "--points", same, "--gravity", "0,1,0", needle="confidence filter")
    _expect_failure(run_fpl, tmp_path, "--points", good, "--gravity", "0,1,0", "--gamma", "-1",
                    needle="gamma")


def test_bench_repeat_writes_timing(tmp_path, run_fpl):
    ply = tmp_path / "c.ply"
    pts, conf, gravity = make_scene(12, n=3000)
    ref.write_ply(ply, pts, conf)
    meta = tmp_path / "m.json"
    run_fpl("density", "--points", ply, "--gravity", "0,1,0", "--out", tmp_path / "d.png", "--meta", meta,
            "--bench-repeat", 3)
    timing = json.loads(meta.read_text())["timing_ms"]
    assert timing["repeats"] == 3 and 0 < timing["min"] <= timing["median"]


def test_example_room_looks_like_a_floorplan(tmp_path, run_fpl):
    root = ref.pathlib.Path(__file__).resolve().parents[2]
    out = tmp_path / "d.png"
    run_fpl("density", "--points", root / "tests/data/example_room.ply", "--gravity", "0,1,0", "--out", out,
            "--meta", tmp_path / "d.json")
    img = cv2.imread(str(out), cv2.IMREAD_UNCHANGED)
    dark = img < 200
    assert 0.005 < dark.mean() < 0.2, dark.mean()
    # Long straight walls: some rows and columns are mostly non-white over a long run.
    assert (img < 255).sum(axis=1).max() > 250
    assert (img < 255).sum(axis=0).max() > 120
