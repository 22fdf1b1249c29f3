#!/usr/bin/env python3
"""Runs the core benchmarks against their independent references in one process and prints
the speed ratios:

- density map from 10 x 518 x 518 points: our Rust code vs our numpy reference (method.md §1.3);
- Sim(2) RANSAC on 5,000 correspondences with 50 % outliers: ours vs OpenCV's
  estimateAffinePartial2D, with both accuracies.

Usage (from the repository root; builds the release binary first):
    .venv/bin/python scripts/bench_reference.py [--json OUT.json]
Each part is also runnable alone: scripts/bench/density.py, scripts/bench/ransac.py.
The timings are wall-clock on a shared machine: read the ratios, not the absolute numbers.
"""

import argparse
import importlib.util
import json
import os
import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[1]
PARTS = ("density", "ransac")
TARGETS = {"density": ("rust at least 20x faster than numpy", 20.0),
           "ransac": ("rust no slower than OpenCV", 1.0)}


def load(name):
    path = REPO / "scripts" / "bench" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"bench_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=pathlib.Path, help="also write the results here")
    parser.add_argument("--no-build", action="store_true", help="skip cargo build --release")
    args = parser.parse_args()
    if not args.no_build:
        subprocess.run(["cargo", "build", "--release", "--bin", "floorplan_localizer"],
                       cwd=REPO, check=True)
    os.environ.setdefault("FPL_BIN", str(REPO / "target" / "release" / "floorplan_localizer"))
    results = {}
    for name in PARTS:
        results[name] = load(name).main()
    print("\nsummary (ratio = reference time / rust time):")
    for name in PARTS:
        what, target = TARGETS[name]
        ratio = results[name]["ratio"]
        verdict = "meets" if ratio >= target else "MISSES"
        print(f"  {name:8s} ratio {ratio:7.2f} x  ({verdict} the target: {what})")
        if "bound_ms" in results[name]:
            r = results[name]
            within = "within" if r["rust_over_bound"] <= 3.0 else "NOT within"
            print(f"  {'':8s} rust {r['rust_ms']:.1f} ms, bound {r['bound_ms']:.1f} ms "
                  f"(input bytes / single-threaded numpy max() read bandwidth {r['bandwidth_gb_s']:.1f} GB/s): "
                  f"{r['rust_over_bound']:.1f} x, {within} 3x of the bound")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
