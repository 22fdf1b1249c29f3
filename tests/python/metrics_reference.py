"""Independent numpy implementation of the evaluation metrics of method.md §4.

Written from method.md §4 and the paper (Sec. 4.1-4.2), not from the Rust code. Conventions,
which `crates/core/src/metrics` documents and mirrors:
- a threshold is met when error <= threshold;
- a view without a prediction is a miss in every recall; coverage = posed / views;
- angular error = atan2(|a x b|, a . b) of the unit viewing directions, in degrees [0, 180];
- positional error = centre distance / (max(W, H) * sqrt(2)), the diagonal taken in metres
  (times the resolution) when positions are in metres;
- metric recalls only for scenes with a known resolution (> 0), PCK / RMSE (errors / 512 px)
  only for scenes with correspondences; overall = mean over the scenes that have the value.
"""

import numpy as np

ANGULAR_DEG = [5.0, 10.0, 20.0, 30.0]
POSITIONAL = [0.05, 0.10, 0.20]
COMBINED = (30.0, 0.20)
METRIC_M = [0.1, 0.5, 1.0]
COMBINED_METRIC = (30.0, 1.0)
PCK = [0.01, 0.03, 0.05, 0.10, 0.15, 0.30]
PCK_NORMALISER_PX = 512.0


def _headings(poses):
    """(n, 2) unit viewing directions from poses with yaw_rad or direction."""
    out = np.empty((len(poses), 2))
    for i, p in enumerate(poses):
        if p.get("yaw_rad") is not None:
            out[i] = [np.cos(p["yaw_rad"]), np.sin(p["yaw_rad"])]
        else:
            d = np.asarray(p["direction"], dtype=float)
            out[i] = d / np.hypot(d[0], d[1])
    return out


def _recalls(errors, thresholds):
    """errors: (n,) with NaN for a missing prediction (NaN <= t is False: a miss)."""
    return [
        {"threshold": t, "recall": float(np.mean(errors <= t)) if errors.size else 0.0}
        for t in thresholds
    ]


def _view_errors(scene):
    views = scene["views"]
    n = len(views)
    resolution = scene.get("resolution_m_per_px") or 0.0
    metric = resolution > 0.0
    diag_px = max(scene["plan_width_px"], scene["plan_height_px"]) * np.sqrt(2.0)
    in_metres = scene.get("position_units", "plan_px") == "map_m"
    diag = diag_px * resolution if in_metres else diag_px
    metres_per_unit = 1.0 if in_metres else resolution

    posed = np.array([v.get("predicted") is not None for v in views], dtype=bool)
    angular = np.full(n, np.nan)
    positional = np.full(n, np.nan)
    metres = np.full(n, np.nan)
    idx = np.flatnonzero(posed)
    if idx.size:
        truth = [views[i]["truth"] for i in idx]
        pred = [views[i]["predicted"] for i in idx]
        ht, hp = _headings(truth), _headings(pred)
        cross = hp[:, 0] * ht[:, 1] - hp[:, 1] * ht[:, 0]
        dot = hp[:, 0] * ht[:, 0] + hp[:, 1] * ht[:, 1]
        angular[idx] = np.degrees(np.arctan2(np.abs(cross), dot))
        pt = np.array([t["position"] for t in truth], dtype=float)
        pp = np.array([p["position"] for p in pred], dtype=float)
        dist = np.hypot(pp[:, 0] - pt[:, 0], pp[:, 1] - pt[:, 1])
        positional[idx] = dist / diag
        if metric:
            metres[idx] = dist * metres_per_unit
    return posed, angular, positional, metres, metric


def scene_metrics(scene):
    """The per-scene values, per-view errors included, in the layout of the Rust output."""
    posed, angular, positional, metres, metric = _view_errors(scene)
    corr = scene.get("correspondences") or []
    summary = {
        "coverage": float(np.mean(posed)),
        "angular_recall": _recalls(angular, ANGULAR_DEG),
        "positional_recall": _recalls(positional, POSITIONAL),
        "combined_recall": float(
            np.mean((angular <= COMBINED[0]) & (positional <= COMBINED[1]))
        ),
        "metric_recall": _recalls(metres, METRIC_M) if metric else None,
        "combined_metric_recall": float(
            np.mean((angular <= COMBINED_METRIC[0]) & (metres <= COMBINED_METRIC[1]))
        )
        if metric
        else None,
        "pck": None,
        "rmse": None,
    }
    if corr:
        pred = np.array([c["predicted_px"] for c in corr], dtype=float)
        truth = np.array([c["truth_px"] for c in corr], dtype=float)
        err = np.hypot(pred[:, 0] - truth[:, 0], pred[:, 1] - truth[:, 1]) / PCK_NORMALISER_PX
        summary["pck"] = _recalls(err, PCK)
        summary["rmse"] = float(np.sqrt(np.mean(err**2)))

    def opt(x):
        return None if np.isnan(x) else float(x)

    views = [
        {
            "name": v.get("name", ""),
            "angular_error_deg": opt(angular[i]),
            "positional_error": opt(positional[i]),
            "position_error_m": opt(metres[i]),
        }
        for i, v in enumerate(scene["views"])
    ]
    return {
        "name": scene.get("name", ""),
        "num_views": len(scene["views"]),
        "num_posed_views": int(posed.sum()),
        "num_correspondences": len(corr),
        "resolution_m_per_px": scene.get("resolution_m_per_px") or None,
        "summary": summary,
        "views": views,
    }


def _mean_recall_lists(lists, thresholds):
    lists = [l for l in lists if l is not None]
    if not lists:
        return None
    values = np.array([[r["recall"] for r in l] for l in lists])
    return [{"threshold": t, "recall": float(m)} for t, m in zip(thresholds, values.mean(axis=0))]


def _mean_optional(values):
    values = [v for v in values if v is not None]
    return float(np.mean(values)) if values else None


def metrics(data):
    """The whole output: per-scene values and their means over scenes."""
    scenes = [scene_metrics(s) for s in data["scenes"]]
    sums = [s["summary"] for s in scenes]
    overall = {
        "coverage": float(np.mean([s["coverage"] for s in sums])),
        "angular_recall": _mean_recall_lists([s["angular_recall"] for s in sums], ANGULAR_DEG),
        "positional_recall": _mean_recall_lists(
            [s["positional_recall"] for s in sums], POSITIONAL
        ),
        "combined_recall": float(np.mean([s["combined_recall"] for s in sums])),
        "metric_recall": _mean_recall_lists([s["metric_recall"] for s in sums], METRIC_M),
        "combined_metric_recall": _mean_optional([s["combined_metric_recall"] for s in sums]),
        "pck": _mean_recall_lists([s["pck"] for s in sums], PCK),
        "rmse": _mean_optional([s["rmse"] for s in sums]),
    }
    num_views = sum(s["num_views"] for s in scenes)
    num_posed = sum(s["num_posed_views"] for s in scenes)
    return {
        "num_scenes": len(scenes),
        "num_views": num_views,
        "num_posed_views": num_posed,
        "pooled_coverage": num_posed / num_views,
        "overall": overall,
        "scenes": scenes,
    }
