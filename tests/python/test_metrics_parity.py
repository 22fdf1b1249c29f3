"""Parity of `floorplan_localizer metrics` with the numpy reference of method.md §4.

Random scenes (several seeds) mix views with and without predictions, yaw and direction
inputs, pixel and metre positions, known and unknown resolutions, and errors placed just
either side of every threshold (relative margin 1e-7, far above rounding) and exactly on the
PCK thresholds (exact in binary: error = t * 512 along one axis). Every number of the Rust
output must match numpy to 1e-9.
"""

import json

import numpy as np
import pytest

import metrics_reference as ref

TOL = 1e-9


def _pose(rng, position, yaw):
    if rng.random() < 0.5:
        return {"position": [float(position[0]), float(position[1])], "yaw_rad": float(yaw)}
    scale = rng.uniform(0.1, 10.0)
    return {
        "position": [float(position[0]), float(position[1])],
        "direction": [float(scale * np.cos(yaw)), float(scale * np.sin(yaw))],
    }


def _offset(rng, distance):
    a = rng.uniform(-np.pi, np.pi)
    return distance * np.array([np.cos(a), np.sin(a)])


def _view(rng, w, h, diag, res, in_metres, i):
    unit = res if in_metres else 1.0
    truth_pos = np.array([rng.uniform(0, w), rng.uniform(0, h)]) * unit
    truth_yaw = rng.uniform(-np.pi, np.pi)
    view = {"name": f"v{i}", "truth": _pose(rng, truth_pos, truth_yaw)}
    if rng.random() < 0.25:
        if rng.random() < 0.5:
            view["predicted"] = None  # else the key is absent: also "no prediction"
        return view
    side = rng.choice([1 - 1e-7, 1 + 1e-7])
    kind = rng.integers(0, 5)
    d_yaw = np.radians(rng.uniform(0, 180)) * rng.choice([-1, 1])
    dist = rng.uniform(0, 0.4) * diag
    if kind == 0:  # angular error next to a threshold
        d_yaw = np.radians(rng.choice(ref.ANGULAR_DEG + [COMBINED_DEG]) * side)
    elif kind == 1:  # positional error next to a threshold
        dist = rng.choice(ref.POSITIONAL) * diag * side
    elif kind == 2 and res:  # metric error next to a threshold
        dist = rng.choice(ref.METRIC_M) * side / (1.0 if in_metres else res)
    elif kind == 3:  # perfect
        d_yaw, dist = 0.0, 0.0
    pred_pos = truth_pos + _offset(rng, dist)
    view["predicted"] = _pose(rng, pred_pos, truth_yaw + d_yaw + rng.choice([0, 2 * np.pi]))
    return view


COMBINED_DEG = 30.0


def _correspondences(rng):
    if rng.random() < 0.3:
        return None
    out = []
    for _ in range(rng.integers(1, 40)):
        k = rng.integers(0, 3)
        if k == 0:  # exactly on a PCK threshold: t * 512 along u from u = 0
            t = rng.choice(ref.PCK)
            y = float(rng.uniform(0, 512))
            out.append({"predicted_px": [t * 512.0, y], "truth_px": [0.0, y]})
            continue
        truth = rng.uniform(0, 512, size=2)
        if k == 1:
            e = rng.choice(ref.PCK) * 512.0 * rng.choice([1 - 1e-7, 1 + 1e-7])
        else:
            e = rng.exponential(40.0)
        pred = truth + _offset(rng, e)
        out.append({"predicted_px": pred.tolist(), "truth_px": truth.tolist()})
    return out


def random_input(seed):
    rng = np.random.default_rng(seed)
    scenes = []
    for s in range(rng.integers(1, 6)):
        w, h = int(rng.integers(100, 3000)), int(rng.integers(100, 3000))
        res = [None, 0.0, float(rng.uniform(0.005, 0.1))][rng.integers(0, 3)]
        in_metres = bool(res) and rng.random() < 0.4
        diag_px = max(w, h) * np.sqrt(2.0)
        diag = diag_px * res if in_metres else diag_px
        scene = {
            "name": f"scene{s}",
            "plan_width_px": w,
            "plan_height_px": h,
            "resolution_m_per_px": res,
            "position_units": "map_m" if in_metres else "plan_px",
            "views": [
                _view(rng, w, h, diag, res, in_metres, i) for i in range(rng.integers(1, 26))
            ],
        }
        corr = _correspondences(rng)
        if corr is not None:
            scene["correspondences"] = corr
        scenes.append(scene)
    return {"scenes": scenes}


def assert_close(got, want, path="$"):
    if isinstance(want, dict):
        assert isinstance(got, dict), path
        assert set(got) == set(want), f"{path}: keys {sorted(got)} != {sorted(want)}"
        for k in want:
            assert_close(got[k], want[k], f"{path}.{k}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), path
        for i, (g, w) in enumerate(zip(got, want)):
            assert_close(g, w, f"{path}[{i}]")
    elif want is None or isinstance(want, str):
        assert got == want, f"{path}: {got!r} != {want!r}"
    else:
        assert got is not None, f"{path}: null != {want}"
        assert abs(got - want) <= TOL, f"{path}: {got!r} != {want!r}"


def run_metrics(run_fpl, tmp_path, data):
    views = tmp_path / "views.json"
    out = tmp_path / "metrics.json"
    views.write_text(json.dumps(data))
    proc = run_fpl("metrics", "--input", views, "--out", out)
    return json.loads(out.read_text()), proc


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4, 5, 6, 7, 8, 9])
def test_metrics_match_numpy(run_fpl, tmp_path, seed):
    data = random_input(seed)
    got, _ = run_metrics(run_fpl, tmp_path, data)
    params = got.pop("params")
    assert params["angular_thresholds_deg"] == ref.ANGULAR_DEG
    assert params["positional_thresholds"] == ref.POSITIONAL
    assert params["metric_thresholds_m"] == ref.METRIC_M
    assert params["pck_thresholds"] == ref.PCK
    assert params["pck_normaliser_px"] == ref.PCK_NORMALISER_PX
    assert_close(got, ref.metrics(data))


def test_thresholds_are_inclusive_and_misses_count(run_fpl, tmp_path):
    """PCK errors exactly at t count; an unposed view lowers every recall."""
    data = {
        "scenes": [
            {
                "plan_width_px": 100,
                "plan_height_px": 100,
                "views": [
                    {"truth": {"position": [1, 1], "yaw_rad": 0.0},
                     "predicted": {"position": [1, 1], "direction": [2, 0]}},
                    {"truth": {"position": [1, 1], "yaw_rad": 0.0}, "predicted": None},
                ],
                "correspondences": [
                    {"predicted_px": [25.6, 3.0], "truth_px": [0.0, 3.0]},
                    {"predicted_px": [25.600001, 3.0], "truth_px": [0.0, 3.0]},
                ],
            }
        ]
    }
    got, proc = run_metrics(run_fpl, tmp_path, data)
    o = got["overall"]
    assert o["coverage"] == 0.5
    assert [r["recall"] for r in o["angular_recall"]] == [0.5] * 4
    assert o["combined_recall"] == 0.5
    assert [r["recall"] for r in o["pck"]] == [0.0, 0.0, 0.5, 1.0, 1.0, 1.0]
    assert o["metric_recall"] is None
    assert "coverage 50.00 %" in proc.stderr
    assert_close(got["overall"], ref.metrics(data)["overall"])


def test_stdout_matches_out_file(run_fpl, tmp_path):
    data = random_input(42)
    from_file, _ = run_metrics(run_fpl, tmp_path, data)
    proc = run_fpl("metrics", "--input", tmp_path / "views.json")
    assert json.loads(proc.stdout) == from_file


def test_help_documents_the_schema(run_fpl):
    proc = run_fpl("metrics", "--help")
    for word in ["plan_width_px", "resolution_m_per_px", "predicted", "correspondences", "yaw_rad"]:
        assert word in proc.stdout


BAD_INPUTS = {
    "not_json": "{scenes: ",
    "missing_field": {"scenes": [{"plan_width_px": 10, "views": []}]},
    "unknown_field": {"scenes": [{"plan_width_px": 10, "plan_height_px": 10, "views": [], "fov": 1}]},
    "no_scenes": {"scenes": []},
    "empty_scene": {"scenes": [{"plan_width_px": 10, "plan_height_px": 10, "views": []}]},
    "zero_direction": {"scenes": [{"plan_width_px": 10, "plan_height_px": 10, "views": [
        {"truth": {"position": [0, 0], "direction": [0, 0]}}]}]},
    "both_yaw_and_direction": {"scenes": [{"plan_width_px": 10, "plan_height_px": 10, "views": [
        {"truth": {"position": [0, 0], "yaw_rad": 0, "direction": [1, 0]}}]}]},
    "negative_resolution": {"scenes": [{"plan_width_px": 10, "plan_height_px": 10,
        "resolution_m_per_px": -1, "views": [{"truth": {"position": [0, 0], "yaw_rad": 0}}]}]},
    "metres_without_resolution": {"scenes": [{"plan_width_px": 10, "plan_height_px": 10,
        "position_units": "map_m", "views": [{"truth": {"position": [0, 0], "yaw_rad": 0}}]}]},
    "zero_plan": {"scenes": [{"plan_width_px": 0, "plan_height_px": 10,
        "views": [{"truth": {"position": [0, 0], "yaw_rad": 0}}]}]},
}


@pytest.mark.parametrize("name", sorted(BAD_INPUTS))
def test_malformed_input_is_one_line_error(run_fpl, tmp_path, name):
    bad = BAD_INPUTS[name]
    path = tmp_path / "bad.json"
    path.write_text(bad if isinstance(bad, str) else json.dumps(bad))
    proc = run_fpl("metrics", "--input", path, check=False)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    assert "panicked" not in proc.stderr
