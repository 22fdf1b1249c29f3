#!/usr/bin/env python3
"""Fits the log-likelihood ratios of the belief's evidence (crates/tracking/src/evidence.rs)
from score-volume calibration data, and evaluates them on held-out data.

The data (`floorplan_localizer calibration-data --kind volume --split train|heldout`, rows of
`fpl_suite::volume_calibration`) hold per chunk the score of the cell and yaw bin where the
truth puts the belief's anchor (right) and scores of cells far from it (wrong). The fit, on
the TRAIN side only:

  LLR(s) = log p(s | right) - log p(s | wrong)

on a grid of scores `lo, lo + step, ..., hi`: each row counts for the two grid points around
its score with linear weights (the same interpolation the Rust table uses), Laplace-smoothed
(ALPHA per point), then made non-decreasing by weighted pool-adjacent-violators (a higher score
never argues less for a place); above the last rising step the table keeps that step's slope
(`extend_top`: where the wrong cells run out, a better fit still argues more). The table is written between the markers of the Rust file;
held-out numbers (the AUC of right against wrong, and the mean LLR of each class) are printed
and, with --doc, written into docs/calibration.md.

Usage: scripts/fit_volume_calibration.py --backend classical --train T.csv[.gz]
       [--heldout H.csv[.gz]] [--rust crates/tracking/src/evidence.rs] [--doc docs/calibration.md]
       [--check]
"""

from __future__ import annotations

import argparse
import csv
import gzip
import io
import math
import pathlib
import re
import subprocess
import sys

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
RUST_FILE = REPO / "crates" / "tracking" / "src" / "evidence.rs"
DOC_FILE = REPO / "docs" / "calibration.md"
TRAIN_CSV = REPO / "data" / "calibration" / "volume_train.csv.gz"
HELDOUT_CSV = REPO / "data" / "calibration" / "volume_heldout.csv.gz"
POINTS = 16
# The raw score range of each backend's table (the classical score is a mean wall proximity
# minus the exterior penalty; the learned one a share of votes).
RANGES = {"classical": (-0.5, 1.0), "learned": (0.0, 1.0)}
LO, HI = RANGES["classical"]
ALPHA = 0.5
BEGIN, END = "// BEGIN FITTED VOLUME CALIBRATION", "// END FITTED VOLUME CALIBRATION"
DOC_BEGIN, DOC_END = "<!-- volume-calibration:begin -->", "<!-- volume-calibration:end -->"


def read_rows(path: pathlib.Path) -> dict[str, np.ndarray]:
    """The columns of a calibration CSV (plain or gzip)."""
    raw = path.read_bytes()
    if raw[:2] == b"\x1f\x8b":
        raw = gzip.decompress(raw)
    rows = list(csv.DictReader(io.StringIO(raw.decode())))
    return {
        "split": np.array([r["split"] for r in rows]),
        "world": np.array([r["world"] for r in rows]),
        "score": np.array([float(r["score"]) for r in rows]),
        "right": np.array([r["right"] == "1" for r in rows]),
    }


def grid() -> np.ndarray:
    return np.linspace(LO, HI, POINTS)


def soft_counts(scores: np.ndarray) -> np.ndarray:
    """Counts per grid point, each score split linearly between its two grid points."""
    g = grid()
    x = (np.clip(scores, LO, HI) - LO) / (HI - LO) * (POINTS - 1)
    a = np.floor(x).astype(int).clip(0, POINTS - 1)
    t = x - a
    counts = np.zeros(POINTS)
    np.add.at(counts, a, 1.0 - t)
    np.add.at(counts, np.minimum(a + 1, POINTS - 1), t)
    assert counts.size == g.size
    return counts


def pav(values: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Weighted non-decreasing fit (pool adjacent violators)."""
    blocks = [[float(v), float(w), 1] for v, w in zip(values, weights)]
    out: list[list[float]] = []
    for b in blocks:
        out.append(b)
        while len(out) > 1 and out[-2][0] > out[-1][0]:
            v2, w2, n2 = out.pop()
            v1, w1, n1 = out.pop()
            w = w1 + w2
            out.append([(v1 * w1 + v2 * w2) / w if w > 0 else (v1 + v2) / 2, w, n1 + n2])
    fitted = []
    for v, _, n in out:
        fitted.extend([v] * int(n))
    return np.array(fitted)


def fit(rows: dict[str, np.ndarray]) -> np.ndarray:
    """The LLR table of the train rows."""
    s, y = rows["score"], rows["right"]
    r, w = soft_counts(s[y]), soft_counts(s[~y])
    pr = (r + ALPHA) / (r.sum() + ALPHA * POINTS)
    pw = (w + ALPHA) / (w.sum() + ALPHA * POINTS)
    llr = np.log(pr) - np.log(pw)
    return extend_top(pav(llr, r + w))


def extend_top(table: np.ndarray) -> np.ndarray:
    """Above the last score where the fitted ratio still rises, the wrong cells have run out:
    the smoothed ratio falls only because right cells thin out too, and pool-adjacent-violators
    flattens it. Held flat, a good fit and a better one would argue alike for their places (a
    twin and the truth both at the top would never separate), so the top continues the slope of
    the last rising step instead."""
    out = table.copy()
    rising = [k for k in range(1, len(out)) if out[k] > out[k - 1] + 1e-9]
    if not rising:
        return out
    k = rising[-1]
    slope = out[k] - out[k - 1]
    for i in range(k + 1, len(out)):
        out[i] = out[k] + (i - k) * slope
    return out


def llr_of(table: np.ndarray, scores: np.ndarray) -> np.ndarray:
    """The Rust table's linear interpolation, constant beyond the ends."""
    return np.interp(scores, grid(), table)


def auc(pos: np.ndarray, neg: np.ndarray) -> float:
    """P(a right score > a wrong one), ties half."""
    allv = np.concatenate([pos, neg])
    order = allv.argsort(kind="mergesort")
    ranks = np.empty(allv.size)
    ranks[order] = np.arange(1, allv.size + 1)
    # Average ranks of ties.
    _, inv, counts = np.unique(allv, return_inverse=True, return_counts=True)
    sums = np.zeros(counts.size)
    np.add.at(sums, inv, ranks)
    ranks = (sums / counts)[inv]
    rp = ranks[: pos.size].sum()
    return float((rp - pos.size * (pos.size + 1) / 2) / (pos.size * neg.size))


def evaluate(rows: dict[str, np.ndarray], table: np.ndarray) -> dict[str, float]:
    s, y = rows["score"], rows["right"]
    l = llr_of(table, s)
    return {
        "rights": int(y.sum()),
        "wrongs": int((~y).sum()),
        "auc": auc(s[y], s[~y]),
        "mean_llr_right": float(l[y].mean()),
        "mean_llr_wrong": float(l[~y].mean()),
        # E_wrong[exp(LLR)] is 1 for a calibrated ratio (the null then has no drift).
        "mean_lr_wrong": float(np.exp(l[~y]).mean()),
    }


def rust_constants(backend: str, table: np.ndarray) -> str:
    name = backend.upper()
    lo, hi = RANGES[backend]
    values = ", ".join(f"{v:.4f}" for v in table)
    return (
        f"/// Raw score of the {backend} table's first entry.\n"
        f"pub const {name}_LO: f32 = {lo:.1f};\n"
        f"/// Raw score of its last entry.\n"
        f"pub const {name}_HI: f32 = {hi:.1f};\n"
        f"/// Log-likelihood ratios of the {backend} matcher's scores.\n"
        f"pub const {name}_LLR: [f32; {table.size}] = [{values}];\n"
    )


def write_rust(path: pathlib.Path, backend: str, table: np.ndarray) -> None:
    """Rewrites the marker block: `table` for `backend`, the other backends as committed."""
    text = path.read_text()
    a = text.index(BEGIN) + len(BEGIN) + 1
    b = text.index(END)
    block = ""
    for name in RANGES:
        block += rust_constants(name, table if name == backend else read_table(path, name))
    path.write_text(text[:a] + block + text[b:])
    # The committed file is rustfmt's layout (CI checks it).
    subprocess.run(["rustfmt", "--edition", "2024", str(path)], check=False)


def read_table(path: pathlib.Path, backend: str) -> np.ndarray:
    text = path.read_text()
    m = re.search(rf"pub const {backend.upper()}_LLR: \[f32; \d+\] = \[([^\]]*)\];", text)
    if not m:
        raise SystemExit(f"no {backend.upper()}_LLR in {path}")
    return np.array([float(v) for v in m.group(1).split(",") if v.strip()])


def doc_block(backend: str, table: np.ndarray, train: dict, heldout: dict | None) -> str:
    lines = [
        DOC_BEGIN,
        f"Fitted by `scripts/fit_volume_calibration.py --backend {backend}` on "
        f"`data/calibration/volume_train.csv.gz` (train side only: {train['rights']} right and "
        f"{train['wrongs']} wrong cells).",
        "",
        "| score | " + " | ".join(f"{g:.1f}" for g in grid()) + " |",
        "|---|" + "---|" * POINTS,
        "| LLR | " + " | ".join(f"{v:.2f}" for v in table) + " |",
        "",
        "| data | right / wrong cells | AUC right vs wrong | mean LLR right | mean LLR wrong | "
        "mean LR of wrong (1 = calibrated) |",
        "|---|---|---|---|---|---|",
    ]
    for name, e in [("train", train), ("held-out", heldout)]:
        if e is None:
            continue
        lines.append(
            f"| {name} | {e['rights']} / {e['wrongs']} | {e['auc']:.3f} | "
            f"{e['mean_llr_right']:.2f} | {e['mean_llr_wrong']:.2f} | {e['mean_lr_wrong']:.2f} |"
        )
    lines.append(DOC_END)
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--backend", default="classical", choices=["classical", "learned"])
    p.add_argument("--train", type=pathlib.Path, default=TRAIN_CSV)
    p.add_argument("--heldout", type=pathlib.Path, default=HELDOUT_CSV)
    p.add_argument("--rust", type=pathlib.Path, default=RUST_FILE)
    p.add_argument("--doc", type=pathlib.Path)
    p.add_argument("--check", action="store_true", help="fail when the committed table differs")
    args = p.parse_args(argv)
    global LO, HI
    LO, HI = RANGES[args.backend]
    train = read_rows(args.train)
    if set(train["split"]) != {"train"}:
        raise SystemExit("the fit takes train rows only")
    table = fit(train)
    ev_train = evaluate(train, table)
    ev_held = evaluate(read_rows(args.heldout), table) if args.heldout.is_file() else None
    print("table:", " ".join(f"{v:.2f}" for v in table))
    print("train:", ev_train)
    print("held-out:", ev_held)
    if args.check:
        committed = read_table(args.rust, args.backend)
        if committed.size != table.size or np.abs(committed - table).max() > 1e-3:
            print("the committed table differs from the fit", file=sys.stderr)
            return 1
        return 0
    write_rust(args.rust, args.backend, table)
    if args.doc:
        text = args.doc.read_text()
        block = doc_block(args.backend, table, ev_train, ev_held)
        if DOC_BEGIN in text:
            a = text.index(DOC_BEGIN)
            b = text.index(DOC_END) + len(DOC_END) + 1
            text = text[:a] + block + text[b:]
        else:
            text = text.rstrip() + "\n\n## The belief's evidence (score volumes)\n\n" + block
        args.doc.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
