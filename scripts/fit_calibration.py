#!/usr/bin/env python3
"""Fits the score calibration of crates/tracking/src/calibration.rs and evaluates it.

Reads the per-candidate CSVs of `floorplan_localizer calibration-data` (train and held-out
sides of crates/suite/src/split.rs), fits `p = 1 / (1 + exp(-(a + b score)))` by maximum likelihood
(Newton / IRLS) per rank group (rank 0: the RANSAC-fitted best, scored by the matcher's
confidence; rank >= 1: the matcher's alternatives, scored by their fit quality) on TRAIN only,
writes the constants between the marker comments of crates/tracking/src/calibration.rs, and evaluates
on HELD-OUT: log-loss, Brier score, expected calibration error (10 equal-width bins),
reliability table and diagram, and for the single-chunk path (rank 0 published when
p >= threshold) precision against recall, the threshold that reaches the target precision on
train, and what it gives on held-out.

Fitting and evaluation need numpy only; the reliability diagram is drawn with OpenCV (already
in the test venv, tests/python/requirements.txt), imported only when the image is written.

    .venv/bin/python scripts/fit_calibration.py \
        [--train data/calibration/train.csv.gz] [--heldout data/calibration/heldout.csv.gz] \
        [--rust crates/tracking/src/calibration.rs] [--doc docs/calibration.md] \
        [--image docs/calibration_reliability.png] [--no-write]
"""

from __future__ import annotations

import argparse
import csv
import gzip
import io
import math
import pathlib
import re
import sys

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
TRAIN_CSV = REPO / "data" / "calibration" / "train.csv.gz"
HELDOUT_CSV = REPO / "data" / "calibration" / "heldout.csv.gz"
RUST_FILE = REPO / "crates" / "tracking" / "src" / "calibration.rs"
DOC_FILE = REPO / "docs" / "calibration.md"
IMAGE_FILE = REPO / "docs" / "calibration_reliability.png"

BEGIN_MARKER = "// BEGIN FITTED CONSTANTS (scripts/fit_calibration.py writes this block)"
END_MARKER = "// END FITTED CONSTANTS"
GROUPS = (("BEST", "rank 0 (fitted best)"), ("ALTERNATIVE", "rank >= 1 (alternatives)"))
BINS = 10
TARGET_PRECISION = 0.95
# The default `matcher.min_confidence` (crates/matcher/src/params.rs), reported for comparison.
DEFAULT_MIN_CONFIDENCE = 0.6

NUMERIC = ("scene", "chunk_id", "chunk_views", "rank", "score", "best_score", "num_candidates",
           "position_error_m", "yaw_error_deg", "median_angular_error_deg",
           "median_positional_error", "right")


def read_rows(path: pathlib.Path) -> dict[str, np.ndarray]:
    """The CSV (plain or gzip) as columns: numeric ones as float arrays, the rest as str."""
    raw = path.read_bytes()
    if path.suffix == ".gz":
        raw = gzip.decompress(raw)
    reader = csv.DictReader(io.StringIO(raw.decode("utf-8")))
    rows = list(reader)
    if not rows:
        raise SystemExit(f"{path}: no rows")
    cols = {}
    for name in reader.fieldnames or []:
        values = [r[name] for r in rows]
        cols[name] = np.array([float(v) for v in values]) if name in NUMERIC else np.array(values)
    return cols


def group_mask(cols: dict[str, np.ndarray], group: str) -> np.ndarray:
    return cols["rank"] == 0 if group == "BEST" else cols["rank"] >= 1


def sigmoid(z: np.ndarray) -> np.ndarray:
    return np.where(z >= 0, 1.0 / (1.0 + np.exp(-np.abs(z))), np.exp(-np.abs(z)) / (1.0 + np.exp(-np.abs(z))))


def neg_log_likelihood(theta: np.ndarray, x: np.ndarray, y: np.ndarray) -> float:
    z = theta[0] + theta[1] * x
    # log(1 + exp(z)) - y z, stable.
    return float(np.sum(np.logaddexp(0.0, z) - y * z))


def fit_logistic(x: np.ndarray, y: np.ndarray, max_iter: int = 100) -> tuple[float, float, int]:
    """Maximum-likelihood (intercept, slope) of y ~ sigmoid(a + b x) by Newton's method (IRLS)
    with step halving; returns them and the number of iterations. Fails when the groups are
    separable (no finite maximum) or the Hessian is singular."""
    if y.min() == y.max():
        raise SystemExit("a rank group has only one outcome: the logistic has no finite MLE")
    design = np.column_stack([np.ones_like(x), x])
    theta = np.array([math.log(y.mean() / (1.0 - y.mean())), 0.0])
    nll = neg_log_likelihood(theta, x, y)
    for it in range(1, max_iter + 1):
        p = sigmoid(design @ theta)
        grad = design.T @ (p - y)
        w = p * (1.0 - p)
        hess = design.T @ (design * w[:, None])
        step = np.linalg.solve(hess, grad)
        t = 1.0
        while True:
            candidate = theta - t * step
            new_nll = neg_log_likelihood(candidate, x, y)
            if new_nll <= nll + 1e-12 or t < 1e-10:
                break
            t *= 0.5
        theta, nll = candidate, new_nll
        if np.max(np.abs(t * step)) < 1e-12:
            break
        if np.max(np.abs(theta)) > 1e6:
            raise SystemExit("the logistic diverges: the rank group is separable by its score")
    else:
        raise SystemExit("Newton did not converge")
    return float(theta[0]), float(theta[1]), it


def probability(model: tuple[float, float], score: np.ndarray) -> np.ndarray:
    a, b = model
    p = sigmoid(a + b * np.where(np.isfinite(score), score, 0.0))
    return np.where(np.isfinite(score), p, 0.0)


def model_probabilities(cols: dict[str, np.ndarray], models: dict[str, tuple[float, float]]) -> np.ndarray:
    best = group_mask(cols, "BEST")
    return np.where(best, probability(models["BEST"], cols["score"]),
                    probability(models["ALTERNATIVE"], cols["score"]))


def log_loss(p: np.ndarray, y: np.ndarray) -> float:
    q = np.clip(p, 1e-12, 1.0 - 1e-12)
    return float(-np.mean(y * np.log(q) + (1.0 - y) * np.log(1.0 - q)))


def brier(p: np.ndarray, y: np.ndarray) -> float:
    return float(np.mean((p - y) ** 2))


def reliability(p: np.ndarray, y: np.ndarray, bins: int = BINS) -> list[tuple[float, float, int, float, float]]:
    """(low, high, count, mean predicted, observed frequency) per equal-width bin of p
    (the last bin includes 1)."""
    index = np.minimum((p * bins).astype(int), bins - 1)
    out = []
    for k in range(bins):
        m = index == k
        n = int(m.sum())
        out.append((k / bins, (k + 1) / bins, n,
                    float(p[m].mean()) if n else math.nan,
                    float(y[m].mean()) if n else math.nan))
    return out


def ece(p: np.ndarray, y: np.ndarray, bins: int = BINS) -> float:
    """Expected calibration error: sum over bins of (count / N) |mean p - frequency|."""
    total = len(p)
    return float(sum(n / total * abs(mp - fr) for _, _, n, mp, fr in reliability(p, y, bins) if n))


def precision_recall(p: np.ndarray, y: np.ndarray, threshold: float) -> tuple[float, float, int]:
    """Precision and recall (over the right ones) of publishing p >= threshold; the count."""
    published = p >= threshold
    n = int(published.sum())
    tp = float((published & (y == 1)).sum())
    precision = tp / n if n else math.nan
    recall = tp / max(float(y.sum()), 1.0)
    return precision, recall, n


def threshold_for_precision(p: np.ndarray, y: np.ndarray, target: float) -> float | None:
    """The lowest threshold among the probabilities whose published precision is >= target,
    or None when none reaches it."""
    for t in np.unique(p):
        precision, _, n = precision_recall(p, y, t)
        if n and precision >= target:
            return float(t)
    return None


def score_of(model: tuple[float, float], p: float) -> float:
    """The score whose probability is p (the model is monotonic for a positive slope)."""
    a, b = model
    return (math.log(p / (1.0 - p)) - a) / b


def fit(train: dict[str, np.ndarray]) -> dict[str, dict]:
    fits = {}
    for group, _ in GROUPS:
        m = group_mask(train, group)
        x, y = train["score"][m], train["right"][m]
        a, b, iterations = fit_logistic(x, y)
        fits[group] = {"intercept": a, "slope": b, "n": int(m.sum()), "right": int(y.sum()),
                       "iterations": iterations}
    return fits


def constants_block(fits: dict[str, dict]) -> str:
    lines = [BEGIN_MARKER]
    docs = {"BEST": "The matcher's best hypothesis, fitted by RANSAC (its score is the matcher's confidence)",
            "ALTERNATIVE": "The matcher's alternatives (their score is the fit quality)"}
    for group, _ in GROUPS:
        f = fits[group]
        lines += [
            f"/// {docs[group]}: fitted on {f['n']} training candidates, {f['right']} right.",
            f"pub const {group}: Logistic = Logistic {{",
            f"    intercept: {f['intercept']!r},",
            f"    slope: {f['slope']!r},",
            "};",
        ]
    lines.append(END_MARKER)
    return "\n".join(lines)


def write_constants(path: pathlib.Path, fits: dict[str, dict]) -> None:
    text = path.read_text()
    pattern = re.compile(re.escape(BEGIN_MARKER) + r".*?" + re.escape(END_MARKER), re.S)
    if not pattern.search(text):
        raise SystemExit(f"{path}: the marker comments are missing")
    path.write_text(pattern.sub(lambda _: constants_block(fits), text, count=1))


def read_constants(path: pathlib.Path) -> dict[str, tuple[float, float]]:
    """The (intercept, slope) of each group as written in the Rust file."""
    text = path.read_text()
    out = {}
    for group, _ in GROUPS:
        m = re.search(rf"pub const {group}: Logistic = Logistic \{{\s*intercept:\s*([-+0-9.eE]+),"
                      rf"\s*slope:\s*([-+0-9.eE]+),", text)
        if not m:
            raise SystemExit(f"{path}: no constant {group}")
        out[group] = (float(m.group(1)), float(m.group(2)))
    return out


def fmt(v: float, digits: int = 3) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def evaluate(cols: dict[str, np.ndarray], models: dict[str, tuple[float, float]]) -> dict:
    p = model_probabilities(cols, models)
    y = cols["right"]
    out = {"all": (p, y)}
    for group, _ in GROUPS:
        m = group_mask(cols, group)
        out[group] = (p[m], y[m])
    return out


def metrics_rows(evaluated: dict) -> list[str]:
    rows = []
    for key, label in (("all", "all candidates"),) + GROUPS:
        p, y = evaluated[key]
        rows.append(f"| {label} | {len(p)} | {int(y.sum())} | {fmt(float(y.mean()))} | "
                    f"{fmt(float(p.mean()))} | {fmt(log_loss(p, y))} | {fmt(brier(p, y))} | "
                    f"{fmt(ece(p, y))} |")
    return rows


def draw_reliability(path: pathlib.Path, curves: list[tuple[str, np.ndarray, np.ndarray, tuple[int, int, int]]]) -> None:
    import cv2  # only for the image

    size, margin = 560, 70
    img = np.full((size + 2 * margin, size + 2 * margin, 3), 255, np.uint8)

    def pt(px: float, py: float) -> tuple[int, int]:
        return int(round(margin + px * size)), int(round(margin + (1.0 - py) * size))

    for k in range(BINS + 1):
        v = k / BINS
        cv2.line(img, pt(v, 0), pt(v, 1), (230, 230, 230), 1)
        cv2.line(img, pt(0, v), pt(1, v), (230, 230, 230), 1)
        cv2.putText(img, f"{v:.1f}", (pt(v, 0)[0] - 12, pt(v, 0)[1] + 20), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
        cv2.putText(img, f"{v:.1f}", (pt(0, v)[0] - 34, pt(0, v)[1] + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.rectangle(img, pt(0, 1), pt(1, 0), (0, 0, 0), 1)
    cv2.line(img, pt(0, 0), pt(1, 1), (128, 128, 128), 1, cv2.LINE_AA)
    for i, (label, p, y, colour) in enumerate(curves):
        points = [(mp, fr, n) for _, _, n, mp, fr in reliability(p, y) if n]
        width = 1 if i == len(curves) - 1 else 2
        for (x0, y0, _), (x1, y1, _) in zip(points, points[1:]):
            cv2.line(img, pt(x0, y0), pt(x1, y1), colour, width, cv2.LINE_AA)
        for mp, fr, n in points:
            r = int(3 + 2 * math.sqrt(n))
            cv2.circle(img, pt(mp, fr), min(r, 14), colour, width, cv2.LINE_AA)
        cv2.putText(img, label, (margin + 10, margin + 22 + 22 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv2.LINE_AA)
    cv2.putText(img, "held-out reliability: predicted p (x) vs observed fraction right (y)",
                (margin - 40, margin - 25), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, "circle area ~ candidates in the bin (10 equal-width bins)",
                (margin, size + 2 * margin - 15), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (80, 80, 80), 1, cv2.LINE_AA)
    ok, png = cv2.imencode(".png", img)
    if not ok:
        raise SystemExit("could not encode the PNG")
    path.write_bytes(png.tobytes())


def report(train: dict[str, np.ndarray], heldout: dict[str, np.ndarray], fits: dict[str, dict],
           train_path: pathlib.Path, heldout_path: pathlib.Path) -> tuple[str, dict]:
    models = {g: (fits[g]["intercept"], fits[g]["slope"]) for g, _ in GROUPS}
    ev_train, ev_held = evaluate(train, models), evaluate(heldout, models)
    summary = {"ece_heldout": ece(*ev_held["all"]), "ece_heldout_best": ece(*ev_held["BEST"])}
    rel = lambda p: p.relative_to(REPO) if p.is_relative_to(REPO) else p  # noqa: E731
    L = ["# Score calibration", "",
         "The probability that a chunk's candidate is right (its implied `map <- odom` within "
         "`RIGHT_WITHIN_M` = 1 m and `RIGHT_WITHIN_DEG` = 20 deg of the truth), as "
         "`p = 1 / (1 + exp(-(intercept + slope * score)))` per rank group "
         "(crates/tracking/src/calibration.rs). Fitted by maximum likelihood (Newton / IRLS) on the "
         "TRAIN side of crates/suite/src/split.rs only; every number below marked held-out is on "
         "buildings, drawing styles, depth cameras and seeds never fitted on.", "",
         "## Reproduce", "", "```sh",
         "cargo build --release",
         "target/release/floorplan_localizer calibration-data --split train --scenes 120 --out /tmp/train.csv",
         "target/release/floorplan_localizer calibration-data --split heldout --scenes 120 --out /tmp/heldout.csv",
         "gzip -n -9 -c /tmp/train.csv > data/calibration/train.csv.gz",
         "gzip -n -9 -c /tmp/heldout.csv > data/calibration/heldout.csv.gz",
         ".venv/bin/python scripts/fit_calibration.py   # rewrites the constants, this file and the PNG",
         "```", "",
         f"Data: `{rel(train_path)}` ({len(train['rank'])} candidates), "
         f"`{rel(heldout_path)}` ({len(heldout['rank'])} candidates); scenes of 20-40 views, "
         "robot and handheld walks, 10-view chunks, known scale, `matcher.min_confidence: 0` "
         "(every chunk fitted). A run can be cut into parts with `--seed-offset K --scenes N` "
         "(scenes K .. K + N; the same rows as in one run) and the parts' rows concatenated.", "",
         "## Fitted constants (train)", "",
         "| group | candidates | right | intercept | slope | Newton iterations |",
         "| --- | --- | --- | --- | --- | --- |"]
    for g, label in GROUPS:
        f = fits[g]
        L.append(f"| {label} | {f['n']} | {f['right']} | {f['intercept']:.6f} | {f['slope']:.6f} | {f['iterations']} |")
    alt = group_mask(train, "ALTERNATIVE")
    saturated = float(np.mean(train["score"][alt] >= 1.0))
    L += ["", f"The alternatives' score (the fit quality) is clamped at 1: {saturated:.0%} of the "
          "training alternatives score exactly 1, so their probability is nearly one constant, "
          "and the score separates right from wrong alternatives only weakly."]
    head = ["| candidates | n | right | fraction right | mean p | log-loss | Brier | ECE (10 bins) |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    L += ["", "## Calibration", "", "Held-out:", "", *head, *metrics_rows(ev_held), "",
          "Train (fitted on; for comparison):", "", *head, *metrics_rows(ev_train), ""]
    L += ["### Reliability (held-out, 10 equal-width bins of p)", "",
          "![reliability diagram](calibration_reliability.png)", "",
          "| bin | all: n | mean p | fraction right | rank 0: n | mean p | fraction right | rank >= 1: n | mean p | fraction right |",
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    tables = [reliability(*ev_held[k]) for k in ("all", "BEST", "ALTERNATIVE")]
    for k in range(BINS):
        cells = [f"{tables[0][k][0]:.1f}-{tables[0][k][1]:.1f}"]
        for t in tables:
            _, _, n, mp, fr = t[k]
            cells += [str(n), fmt(mp), fmt(fr)]
        L.append("| " + " | ".join(cells) + " |")
    # Single-chunk path: rank 0 published when p >= threshold.
    pb_train, yb_train = ev_train["BEST"]
    pb_held, yb_held = ev_held["BEST"]
    t95 = threshold_for_precision(pb_train, yb_train, TARGET_PRECISION)
    L += ["", "## Single-chunk path: publishing the fitted best when p >= threshold", "",
          "Precision = fraction right among published rank-0 candidates; recall = fraction of "
          "the right rank-0 candidates that are published (chunks the matcher or RANSAC could "
          "not fit have no rank-0 candidate and are never published). The score column is the "
          "raw matcher confidence at that p (`matcher.min_confidence`; the model is monotonic).", "",
          "| p threshold | score | train precision | train recall | train published | held-out precision | held-out recall | held-out published |",
          "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    thresholds = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95]
    for t in thresholds:
        a = precision_recall(pb_train, yb_train, t)
        b = precision_recall(pb_held, yb_held, t)
        L.append(f"| {t:.2f} | {score_of(models['BEST'], t):.3f} | {fmt(a[0])} | {fmt(a[1])} | {a[2]} | {fmt(b[0])} | {fmt(b[1])} | {b[2]} |")
    p_default = float(probability(models["BEST"], np.array([DEFAULT_MIN_CONFIDENCE]))[0])
    a = precision_recall(pb_train, yb_train, p_default)
    b = precision_recall(pb_held, yb_held, p_default)
    L += ["", f"At the current default `matcher.min_confidence` = {DEFAULT_MIN_CONFIDENCE} "
          f"(p = {p_default:.3f}): train precision {fmt(a[0])}, recall {fmt(a[1])} ({a[2]} published); "
          f"held-out precision {fmt(b[0])}, recall {fmt(b[1])} ({b[2]} published)."]
    if t95 is None:
        L += ["", f"No threshold reaches {TARGET_PRECISION:.0%} precision on train."]
        summary["threshold"] = None
    else:
        s95 = score_of(models["BEST"], t95)
        a = precision_recall(pb_train, yb_train, t95)
        b = precision_recall(pb_held, yb_held, t95)
        summary.update(threshold=t95, score=s95, train=a, heldout=b)
        L += ["", f"The lowest threshold with >= {TARGET_PRECISION:.0%} published precision on "
              f"TRAIN: p >= {t95:.4f}, i.e. `matcher.min_confidence` = {s95:.4f} (raw score): "
              f"train precision {fmt(a[0])}, recall {fmt(a[1])} ({a[2]} published); on HELD-OUT "
              f"it gives precision {fmt(b[0])}, recall {fmt(b[1])} ({b[2]} published)."]
    L.append("")
    return "\n".join(L), summary


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--train", type=pathlib.Path, default=TRAIN_CSV)
    ap.add_argument("--heldout", type=pathlib.Path, default=HELDOUT_CSV)
    ap.add_argument("--rust", type=pathlib.Path, default=RUST_FILE)
    ap.add_argument("--doc", type=pathlib.Path, default=DOC_FILE)
    ap.add_argument("--image", type=pathlib.Path, default=IMAGE_FILE)
    ap.add_argument("--no-write", action="store_true", help="print the constants and the report only")
    args = ap.parse_args(argv)
    train, heldout = read_rows(args.train), read_rows(args.heldout)
    if set(train["split"]) != {"train"} or set(heldout["split"]) != {"heldout"}:
        raise SystemExit("the train CSV must hold only train rows and the held-out CSV only heldout rows")
    fits = fit(train)
    text, summary = report(train, heldout, fits, args.train.resolve(), args.heldout.resolve())
    print(constants_block(fits))
    print(f"held-out ECE {summary['ece_heldout']:.4f} (rank 0: {summary['ece_heldout_best']:.4f})")
    if summary.get("threshold") is not None:
        print(f"p >= {summary['threshold']:.4f} (score >= {summary['score']:.4f}): train precision "
              f"{summary['train'][0]:.3f}, held-out precision {summary['heldout'][0]:.3f}")
    if args.no_write:
        print(text)
        return 0
    write_constants(args.rust, fits)
    args.doc.write_text(text)
    models = {g: (fits[g]["intercept"], fits[g]["slope"]) for g, _ in GROUPS}
    ev = evaluate(heldout, models)
    # OpenCV colours are BGR; the pooled curve goes last, thin, on top of the groups.
    draw_reliability(args.image, [("rank 0 (fitted best)", *ev["BEST"], (200, 60, 0)),
                                  ("rank >= 1 (alternatives)", *ev["ALTERNATIVE"], (0, 110, 220)),
                                  ("all candidates", *ev["all"], (0, 0, 0))])
    return 0


if __name__ == "__main__":
    sys.exit(main())
