#!/usr/bin/env python3
"""Times the encoder in Python onnxruntime and, optionally, in the Rust binary.

Python: onnxruntime with GraphOptimizationLevel ORT_ENABLE_ALL and --threads intra-op threads
(default 2), --warmup untimed runs then --runs timed runs on one 512 x 512 picture
(ImageNet-normalised); prints the median in ms.

Rust (--rust-cmd): the command is formatted with {model}, {image} (= {png}), {npy} (= {out})
and {runs}, e.g.
  target/release/floorplan_localizer encode --model {model} --image {png} --out {npy} --repeat {runs}
It must print one JSON line per run, {"run": i, "ms": x}; runs with i < --warmup are left out
(the same warm-up as the Python side), the median of the rest is compared with Python's and the
ratio rust / python printed. If the command writes {npy}, its tokens are compared with Python's.

Without --model the benchmark model is made first (tools/make_vit_b16.py, seed 0) at
out/bench/vit_b16_512.onnx. Needs numpy, onnx and onnxruntime only.
"""

from __future__ import annotations

import argparse
import json
import shlex
import statistics
import struct
import subprocess
import sys
import time
import zlib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
MEAN = np.array([0.485, 0.456, 0.406], np.float32)
STD = np.array([0.229, 0.224, 0.225], np.float32)


def write_png(path: Path, rgb: np.ndarray) -> None:
    """Minimal 8-bit RGB PNG writer (no imaging library needed)."""
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[y].tobytes() for y in range(h))

    def chunk(tag: bytes, data: bytes) -> bytes:
        body = tag + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")
    path.write_bytes(png)


def picture(size: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:size, 0:size].astype(np.float32) / size
    img = np.stack([x, y, 0.5 + 0.5 * np.sin(6.28 * (x + y))], axis=-1)
    img += 0.05 * rng.standard_normal(img.shape).astype(np.float32)
    return (np.clip(img, 0, 1) * 255).round().astype(np.uint8)


def session(model: Path, threads: int):
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    opts.intra_op_num_threads = threads
    opts.inter_op_num_threads = 1
    return ort.InferenceSession(str(model), sess_options=opts, providers=["CPUExecutionProvider"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog=__doc__.split("\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--model", type=Path, help="encoder .onnx (default: make out/bench/vit_b16_512.onnx)")
    ap.add_argument("--runs", type=int, default=10, help="timed runs (K)")
    ap.add_argument("--warmup", type=int, default=1, help="untimed runs before the timed ones")
    ap.add_argument("--threads", type=int, default=2, help="intra-op threads")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--rust-cmd", help="Rust command (see below)")
    ap.add_argument("--workdir", type=Path, default=ROOT / "out" / "bench")
    ap.add_argument("--json", type=Path, help="also write the results here")
    args = ap.parse_args(argv)

    args.workdir.mkdir(parents=True, exist_ok=True)
    model = args.model
    if model is None:
        model = args.workdir / f"vit_b16_{args.size}.onnx"
        if not model.exists():
            sys.path.insert(0, str(ROOT / "tools"))
            import make_vit_b16

            make_vit_b16.main(["--out", str(model), "--size", str(args.size)])

    rgb = picture(args.size)
    png = args.workdir / "bench_picture.png"
    write_png(png, rgb)
    x = np.ascontiguousarray((((rgb.astype(np.float32) / 255.0) - MEAN) / STD).transpose(2, 0, 1)[None])

    t = time.perf_counter()
    sess = session(model, args.threads)
    load_ms = (time.perf_counter() - t) * 1000.0
    out_name = sess.get_outputs()[0].name
    in_name = sess.get_inputs()[0].name
    for _ in range(args.warmup):
        ref = sess.run([out_name], {in_name: x})[0]
    times = []
    for _ in range(args.runs):
        t = time.perf_counter()
        ref = sess.run([out_name], {in_name: x})[0]
        times.append((time.perf_counter() - t) * 1000.0)
    py = statistics.median(times)
    result = {
        "model": str(model),
        "threads": args.threads,
        "runs": args.runs,
        "warmup": args.warmup,
        "python_onnxruntime": {"session_ms": round(load_ms, 1), "median_ms": round(py, 1),
                               "min_ms": round(min(times), 1), "max_ms": round(max(times), 1)},
    }
    print(f"python onnxruntime: median {py:.1f} ms over {args.runs} runs ({args.threads} threads; "
          f"min {min(times):.1f}, max {max(times):.1f}; session {load_ms:.0f} ms)")

    rc = 0
    if args.rust_cmd:
        npy = args.workdir / "bench_rust.npy"
        if npy.exists():
            npy.unlink()
        cmd = args.rust_cmd.format(model=model, image=png, png=png, npy=npy, out=npy,
                                   runs=args.runs + args.warmup)
        proc = subprocess.run(cmd, shell=True, capture_output=True, text=True)
        runs = []
        for line in proc.stdout.splitlines():
            line = line.strip()
            if not line.startswith("{"):
                continue
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue
            if "run" in rec and "ms" in rec:
                runs.append(rec)
        timed = [float(r["ms"]) for r in runs if int(r["run"]) >= args.warmup]
        rust: dict = {"command": cmd, "rc": proc.returncode, "reported_runs": len(runs)}
        if proc.returncode != 0 or not timed:
            rust["stderr"] = proc.stderr[-2000:]
            print(f"rust command failed or printed no timed runs (rc {proc.returncode}):\n{proc.stderr[-2000:]}",
                  file=sys.stderr)
            rc = 1
        else:
            med = statistics.median(timed)
            rust.update(median_ms=round(med, 1), min_ms=round(min(timed), 1), max_ms=round(max(timed), 1),
                        ratio_rust_over_python=round(med / py, 3))
            print(f"rust: median {med:.1f} ms over {len(timed)} runs; ratio rust / python = {med / py:.3f}")
            if npy.exists():
                got = np.load(npy).astype(np.float64)
                if got.size == ref.size:
                    d = np.abs(got.reshape(ref.shape) - ref)
                    rust["max_abs_vs_python"] = float(d.max())
                    print(f"rust vs python tokens: max abs {d.max():.3g}")
        result["rust"] = rust
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result))
    return rc


if __name__ == "__main__":
    sys.exit(main())
