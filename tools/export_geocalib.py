#!/usr/bin/env python3
"""Export GeoCalib's network (cvg/GeoCalib) to ONNX (model kind `geocalib`), without its solver.

Inputs:
  image      [1, 3, h, w]  RGB in [0, 1] (GeoCalib converts to its own input inside); h, w
                           dynamic multiples of 32 (the runtime resizes the short side to 320
                           and centre-crops, as GeoCalib's ImagePreprocessor does)
  nmf_bases  [K, 1, 512, 64]  the initial bases of the K NMF2D blocks (K = 2: up head then
                           latitude head), uniform [0, 1) values; the graph L2-normalises them
                           over the 512 axis exactly as NMF2D does with its torch.rand draw, so
                           a runtime feeding seeded values gets repeatable outputs.
Outputs: up_field [1, 2, h, w] (unit vectors), up_confidence [1, h, w], latitude_field
[1, 1, h, w] (radians), latitude_confidence [1, h, w]. The Levenberg-Marquardt optimisation
over roll, pitch and focal (GeoCalib's LMOptimizer) is not part of the graph: it runs in Rust.

GeoCalib is not on PyPI: pass --geocalib-repo (a git clone of https://github.com/cvg/GeoCalib)
or install it (pip install -e <clone>). Weights: --weights pinhole | distorted (downloaded by
GeoCalib from its GitHub release) or a path to a checkpoint (.tar with a "model" entry).

Writes X.onnx and X.onnx.manifest.json.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from export_common import (  # noqa: E402
    ExportError,
    finalize_onnx,
    git_commit,
    ort_session,
    print_io,
    sha256_file,
    torch_onnx_export,
    write_manifest,
)

OUTPUTS = ["up_field", "up_confidence", "latitude_field", "latitude_confidence"]


def import_geocalib(repo: Path | None):
    if repo is not None:
        sys.path.insert(0, str(Path(repo).resolve()))
    try:
        import geocalib
        from geocalib.geocalib import GeoCalib as Network
        from geocalib.modules import NMF2D
    except ImportError as e:
        raise ExportError(
            f"cannot import geocalib ({e}): pass --geocalib-repo <clone of github.com/cvg/GeoCalib> "
            "or install it (pip install -e <clone>)"
        ) from e
    return geocalib, Network, NMF2D, Path(geocalib.__file__).resolve().parent


def load_network(geocalib, network_cls, weights: str):
    import torch

    path = Path(weights)
    if path.exists():
        ckpt = torch.load(str(path), map_location="cpu", weights_only=False)
        net = network_cls()
        net.flexible_load(ckpt.get("model", ckpt))
        return net.eval(), f"{path.name} (sha256 {sha256_file(path)})"
    if weights not in ("pinhole", "distorted"):
        raise ExportError(f"--weights {weights!r}: not a file, nor pinhole / distorted")
    extractor = geocalib.GeoCalib(weights=weights)
    url = f"https://github.com/cvg/GeoCalib/releases/download/v1.0/geocalib-{weights}.tar"
    return extractor.model.eval(), url


def attach_bases(net, nmf_cls) -> list:
    """Makes every NMF2D block of the decoder take its initial bases from the wrapper instead
    of torch.rand. Returns the blocks in the order of `nmf_bases`."""
    import torch.nn.functional as F

    blocks = [m for m in net.perspective_decoder.modules() if isinstance(m, nmf_cls)]
    if not blocks:
        raise ExportError("no NMF2D block in GeoCalib's perspective decoder")
    for block in blocks:
        if not hasattr(block, "_build_bases"):
            raise ExportError("NMF2D has no _build_bases: unsupported GeoCalib version")

        def build(*_args, _block=block, **_kwargs):
            bases = getattr(_block, "_graph_bases", None)
            if bases is None:
                raise ExportError("NMF2D bases requested outside the export wrapper")
            return F.normalize(bases, dim=1)

        block._build_bases = build
    return blocks


def make_wrapper(net, blocks):
    from torch import nn

    class GeoCalibFields(nn.Module):
        def __init__(self):
            super().__init__()
            self.net = net

        def forward(self, image, nmf_bases):
            for i, block in enumerate(blocks):
                block._graph_bases = nmf_bases[i]
            if hasattr(self.net, "predict_fields"):
                out = self.net.predict_fields(image)
            else:
                data = {"image": image}
                features = {
                    "hl": self.net.backbone(data)["features"],
                    "ll": self.net.ll_enc(data)["features"],
                }
                out = self.net.perspective_decoder({"features": features})
            for block in blocks:
                block._graph_bases = None
            return (
                out["up_field"],
                out["up_confidence"],
                out["latitude_field"],
                out["latitude_confidence"],
            )

    return GeoCalibFields().eval()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog=__doc__.split("\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--geocalib-repo", type=Path, help="git clone of github.com/cvg/GeoCalib (else `import geocalib` must work)")
    ap.add_argument("--weights", default="pinhole", help="pinhole | distorted | path to a checkpoint")
    ap.add_argument("--out", type=Path, required=True, help="output .onnx path")
    ap.add_argument("--trace-size", default="320x448", help="h x w used to trace (both stay dynamic)")
    ap.add_argument("--opset", type=int, default=17)
    ap.add_argument("--exporter", choices=("torchscript", "dynamo"), default="torchscript")
    ap.add_argument("--source", help="where the weights came from, recorded in the manifest")
    ap.add_argument("--check", default="320x320,320x480", help="sizes to compare torch and onnxruntime on ('' to skip)")
    args = ap.parse_args(argv)

    import numpy as np
    import torch

    torch.set_grad_enabled(False)
    t0 = time.time()
    geocalib, network_cls, nmf_cls, pkg_dir = import_geocalib(args.geocalib_repo)
    net, source = load_network(geocalib, network_cls, args.weights)
    blocks = attach_bases(net, nmf_cls)
    wrapper = make_wrapper(net, blocks)
    d = int(getattr(blocks[0], "D", 512))
    r = int(getattr(blocks[0], "R", 64))
    s = int(getattr(blocks[0], "S", 1))
    bases_shape = (len(blocks), s, d, r)

    h, w = (int(v) for v in args.trace_size.lower().split("x"))
    if h % 32 or w % 32:
        raise ExportError("--trace-size: h and w must be multiples of 32")
    image = torch.rand(1, 3, h, w)
    bases = torch.rand(bases_shape)
    outs = wrapper(image, bases)
    want = [(1, 2, h, w), (1, h, w), (1, 1, h, w), (1, h, w)]
    for name, o, shape in zip(OUTPUTS, outs, want):
        if tuple(o.shape) != shape:
            raise ExportError(f"{name}: torch shape {tuple(o.shape)} != {shape}")
    dyn = {"image": {2: "height", 3: "width"}}
    dyn.update({"up_field": {2: "height", 3: "width"}, "latitude_field": {2: "height", 3: "width"}})
    dyn.update({"up_confidence": {1: "height", 2: "width"}, "latitude_confidence": {1: "height", 2: "width"}})
    torch_onnx_export(
        wrapper,
        (image, bases),
        args.out,
        input_names=["image", "nmf_bases"],
        output_names=OUTPUTS,
        dynamic_axes=dyn,
        opset=args.opset,
        exporter=args.exporter,
    )
    finalize_onnx(
        args.out,
        io_dims={
            "image": [1, 3, "height", "width"],
            "nmf_bases": list(bases_shape),
            "up_field": [1, 2, "height", "width"],
            "up_confidence": [1, "height", "width"],
            "latitude_field": [1, 1, "height", "width"],
            "latitude_confidence": [1, "height", "width"],
        },
    )

    import onnx

    inputs = [i.name for i in onnx.load(str(args.out), load_external_data=False).graph.input]
    if "nmf_bases" not in inputs:
        raise ExportError(
            "the exported graph does not read nmf_bases: this GeoCalib's NMF2D does not draw its "
            "bases through _build_bases"
        )
    sources = [source] + ([args.source] if args.source else [])
    manifest = write_manifest(
        args.out,
        kind="geocalib",
        source="; ".join(sources),
        commit=git_commit(pkg_dir),
        opset=args.opset,
        normalization="inside",
        input_size=[320, 320],
        notes=(
            f"GeoCalib network only (no LM solver); image h, w dynamic (short side 320, multiples "
            f"of 32); nmf_bases {list(bases_shape)} uniform [0, 1), normalised inside; "
            f"torch {torch.__version__}, {args.exporter} exporter"
        ),
    )
    print(f"wrote {args.out} and {manifest} in {time.time() - t0:.1f} s")
    print_io(args.out)

    if args.check:
        sess = ort_session(args.out)
        for size in [v for v in args.check.split(",") if v]:
            ch, cw = (int(v) for v in size.lower().split("x"))
            g = torch.Generator().manual_seed(ch * 1000 + cw)
            x = torch.rand(1, 3, ch, cw, generator=g)
            b = torch.rand(bases_shape, generator=g)
            ref = [o.numpy() for o in wrapper(x, b)]
            got = sess.run(OUTPUTS, {"image": x.numpy(), "nmf_bases": b.numpy()})
            for name, gv, rv in zip(OUTPUTS, got, ref):
                diff = np.abs(gv.astype(np.float64) - rv)
                print(f"check {ch}x{cw} {name}: max abs {diff.max():.3g}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ExportError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(1)
