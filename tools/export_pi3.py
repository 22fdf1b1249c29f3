#!/usr/bin/env python3
"""Export pi3 (yyfz/Pi3) to ONNX (model kind `pi3`), up to just before the camera head's SVD.

Input `images` [1, N, 3, H, W], RGB in [0, 1] (pi3 normalises inside), N dynamic, H and W
fixed at export (518 x 518 by default; multiples of 14). Outputs:
  local_points  [1, N, H, W, 3]  camera-frame points (OpenCV axes)
  conf          [1, N, H, W, 1]  confidence logits (apply a sigmoid)
  rotation_raw  [1, N, 9]        the camera head's fc_rot output, read as a row-major 3x3 M
  translation   [1, N, 3]        the camera head's fc_t output
ONNX has no SVD: pi3's CameraHead.convert_pose_to_4x4 (normalise the rows of M, transpose,
SVD, fix the determinant) is replaced by a hook that returns fc_rot / fc_t as they are; the
runtime does the orthogonalisation (docs/models.md).

pi3 is not on PyPI: pass --pi3-repo (a git clone of https://github.com/yyfz/Pi3) or install it
so that `import pi3` works. Weights: --ckpt model.safetensors (from
https://huggingface.co/yyfz233/Pi3) or --hf-id yyfz233/Pi3 (downloads through
huggingface_hub). pi3 weights are CC BY-NC 4.0: never redistribute the export.

RoPE: pi3's RoPE2D builds its cos/sin table from the largest position seen in the batch (a
data-dependent size a trace would freeze, and cuRoPE2D is a CUDA kernel ONNX cannot hold).
Every `rope` of the model is replaced by an equivalent table of fixed length
max(H, W) / 14 + 1 for the exported resolution (same base frequency and formula as pi3's
PyTorch RoPE2D).

The model is about 4 GB in float32: the weights go to X.onnx.data (external data). Writes
X.onnx, X.onnx.data and X.onnx.manifest.json.
"""

from __future__ import annotations

import argparse
import json
import os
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

PATCH = 14
OUTPUTS = ["local_points", "conf", "rotation_raw", "translation"]


def import_pi3(repo: Path | None):
    # xformers kernels cannot be traced to ONNX: pi3's modules fall back to PyTorch attention.
    os.environ.setdefault("XFORMERS_DISABLED", "1")
    if repo is not None:
        sys.path.insert(0, str(Path(repo).resolve()))
    try:
        from pi3.models.pi3 import Pi3
    except ImportError as e:
        raise ExportError(
            f"cannot import pi3 ({e}): pass --pi3-repo <clone of github.com/yyfz/Pi3> "
            "or install it (pip install -e <clone>)"
        ) from e
    import pi3

    return Pi3, Path(pi3.__file__).resolve().parent


def make_fixed_rope(base: float, f0: float, table_len: int):
    import torch
    from torch import nn

    class FixedRoPE2D(nn.Module):
        """pi3's 2D RoPE (y half, x half; rotate-half pairs) with a cos/sin table of fixed
        length, so the traced graph holds constant tables indexed by the positions."""

        def __init__(self):
            super().__init__()
            self.base = base
            self.F0 = f0
            self.table_len = table_len
            self._tables: dict = {}

        def tables(self, d: int, device, dtype):
            key = (d, str(device), dtype)
            if key not in self._tables:
                inv_freq = 1.0 / (self.base ** (torch.arange(0, d, 2).float().to(device) / d))
                t = torch.arange(self.table_len, device=device, dtype=inv_freq.dtype)
                freqs = torch.einsum("i,j->ij", t, inv_freq).to(dtype)
                freqs = torch.cat((freqs, freqs), dim=-1)
                self._tables[key] = (freqs.cos(), freqs.sin())
            return self._tables[key]

        @staticmethod
        def rotate_half(x):
            x1, x2 = x[..., : x.shape[-1] // 2], x[..., x.shape[-1] // 2 :]
            return torch.cat((-x2, x1), dim=-1)

        def rope1d(self, tokens, pos1d, cos, sin):
            cos = torch.nn.functional.embedding(pos1d, cos)[:, None, :, :]
            sin = torch.nn.functional.embedding(pos1d, sin)[:, None, :, :]
            return tokens * cos + self.rotate_half(tokens) * sin

        def forward(self, tokens, positions):
            d = tokens.size(3) // 2
            cos, sin = self.tables(d, tokens.device, tokens.dtype)
            y, x = tokens.chunk(2, dim=-1)
            y = self.rope1d(y, positions[:, :, 0], cos, sin)
            x = self.rope1d(x, positions[:, :, 1], cos, sin)
            return torch.cat((y, x), dim=-1)

    return FixedRoPE2D()


def replace_ropes(model, height: int, width: int) -> int:
    """Points every `rope` attribute of the model (and of its submodules) at one fixed-table
    RoPE. Returns how many attributes were replaced."""
    old = getattr(model, "rope", None)
    if old is None:
        raise ExportError("this Pi3 has no `rope` (pos_type other than rope*): not supported")
    base = float(getattr(old, "base", 100.0))
    f0 = float(getattr(old, "F0", 1.0))
    # Patch positions are shifted by one (0 is the special tokens' position).
    table_len = max(height, width) // PATCH + 1
    new = make_fixed_rope(base, f0, table_len)
    count = 0
    for module in list(model.modules()):
        if getattr(module, "rope", None) is not None and module is not new:
            rope = module.rope
            if type(rope).__name__ not in ("RoPE2D", "cuRoPE2D", "FixedRoPE2D"):
                raise ExportError(f"unexpected rope type {type(rope).__name__} in {type(module).__name__}")
            module.rope = new
            count += 1
    return count


def hook_camera_head(model) -> dict:
    """Replaces CameraHead.convert_pose_to_4x4 (which runs the SVD) by a hook that keeps the
    raw fc_rot (9) and fc_t (3) outputs; returns the dict the hook fills."""
    import torch

    head = getattr(model, "camera_head", None)
    if head is None or not hasattr(head, "convert_pose_to_4x4"):
        raise ExportError("Pi3.camera_head.convert_pose_to_4x4 not found: unsupported pi3 version")
    captured: dict = {}

    def raw_pose(batch, out_r, out_t, device=None):
        captured["rotation_raw"] = out_r
        captured["translation"] = out_t
        # A [BN, 4, 4] stand-in built from the raw values (pi3 multiplies the points by it to
        # make `points`, an output this export does not keep, so it is pruned from the graph).
        flat = torch.cat([out_r.reshape(-1, 9), out_t.reshape(-1, 3), out_t.new_zeros(out_t.shape[0], 4)], dim=-1)
        return flat.reshape(-1, 4, 4)

    head.convert_pose_to_4x4 = raw_pose
    return captured


def make_wrapper(model, captured: dict):
    from torch import nn

    class Pi3Raw(nn.Module):
        def __init__(self):
            super().__init__()
            self.model = model

        def forward(self, images):
            b, n = images.shape[0], images.shape[1]
            out = self.model(images)
            rot = captured["rotation_raw"].reshape(b, n, 9)
            trans = captured["translation"].reshape(b, n, 3)
            return out["local_points"], out["conf"], rot, trans

    return Pi3Raw().eval()


def load_model(pi3_cls, ckpt: Path | None, hf_id: str | None):
    import torch

    if ckpt is not None:
        model = pi3_cls()
        if ckpt.suffix == ".safetensors":
            from safetensors.torch import load_file

            sd = load_file(str(ckpt))
        else:
            sd = torch.load(str(ckpt), map_location="cpu", weights_only=True)
        model.load_state_dict(sd, strict=True)
        return model, f"{ckpt.name} (sha256 {sha256_file(ckpt)})"
    if hf_id:
        return pi3_cls.from_pretrained(hf_id), f"huggingface {hf_id}"
    raise ExportError("give --ckpt model.safetensors or --hf-id yyfz233/Pi3")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog=__doc__.split("\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--pi3-repo", type=Path, help="git clone of github.com/yyfz/Pi3 (else `import pi3` must work)")
    ap.add_argument("--ckpt", type=Path, help="pi3 weights (model.safetensors or .pth)")
    ap.add_argument("--hf-id", help="Hugging Face id to download instead (e.g. yyfz233/Pi3)")
    ap.add_argument("--out", type=Path, required=True, help="output .onnx path")
    ap.add_argument("--height", type=int, default=518)
    ap.add_argument("--width", type=int, default=518)
    ap.add_argument("--trace-views", type=int, default=2, help="N used to trace (N stays dynamic)")
    ap.add_argument("--opset", type=int, default=17)
    ap.add_argument("--device", default="cpu", help="torch device for the trace and the check (cpu | cuda)")
    ap.add_argument("--exporter", choices=("torchscript", "dynamo"), default="torchscript")
    ap.add_argument("--source", help="where the weights came from (URL), recorded in the manifest")
    ap.add_argument("--check-views", default="", help="comma list of N to compare torch and onnxruntime on (e.g. 2,3; slow on CPU)")
    args = ap.parse_args(argv)

    import torch

    torch.set_grad_enabled(False)
    if args.height % PATCH or args.width % PATCH:
        raise ExportError(f"--height/--width must be multiples of {PATCH}")
    t0 = time.time()
    pi3_cls, pkg_dir = import_pi3(args.pi3_repo)
    model, weights_note = load_model(pi3_cls, args.ckpt, args.hf_id)
    model = model.to(args.device).float().eval()
    n_ropes = replace_ropes(model, args.height, args.width)
    captured = hook_camera_head(model)
    wrapper = make_wrapper(model, captured)

    dummy = torch.rand(1, args.trace_views, 3, args.height, args.width, device=args.device)
    outs = wrapper(dummy)
    n, h, w = args.trace_views, args.height, args.width
    want = [(1, n, h, w, 3), (1, n, h, w, 1), (1, n, 9), (1, n, 3)]
    for name, o, s in zip(OUTPUTS, outs, want):
        if tuple(o.shape) != s:
            raise ExportError(f"{name}: torch shape {tuple(o.shape)} != {s}")
    dyn = {"images": {1: "views"}}
    dyn.update({name: {1: "views"} for name in OUTPUTS})
    torch_onnx_export(
        wrapper,
        (dummy,),
        args.out,
        input_names=["images"],
        output_names=OUTPUTS,
        dynamic_axes=dyn,
        opset=args.opset,
        exporter=args.exporter,
    )
    finalize_onnx(
        args.out,
        io_dims={
            "images": [1, "views", 3, h, w],
            "local_points": [1, "views", h, w, 3],
            "conf": [1, "views", h, w, 1],
            "rotation_raw": [1, "views", 9],
            "translation": [1, "views", 3],
        },
    )
    sources = [weights_note]
    if args.source:
        sources.insert(0, args.source)
    manifest = write_manifest(
        args.out,
        kind="pi3",
        source="; ".join(sources),
        commit=git_commit(pkg_dir),
        opset=args.opset,
        normalization="inside",
        input_size=[args.height, args.width],
        notes=(
            f"pi3 up to before the camera head's SVD: rotation_raw = fc_rot (row-major 3x3), "
            f"translation = fc_t; RoPE2D replaced by a fixed table ({n_ropes} references, "
            f"length {max(h, w) // PATCH + 1}); torch {torch.__version__}, {args.exporter} exporter"
        ),
    )
    print(f"wrote {args.out} and {manifest} in {time.time() - t0:.1f} s")
    print_io(args.out)

    if args.check_views:
        import numpy as np

        sess = ort_session(args.out, threads=os.cpu_count() or 2)
        for nv in [int(v) for v in args.check_views.split(",") if v]:
            x = torch.rand(1, nv, 3, h, w, generator=torch.Generator().manual_seed(nv))
            ref = [o.cpu().numpy() for o in wrapper(x.to(args.device))]
            got = sess.run(OUTPUTS, {"images": x.numpy()})
            for name, g, r in zip(OUTPUTS, got, ref):
                d = np.abs(g.astype(np.float64) - r)
                print(f"check N={nv} {name}: max abs {d.max():.3g} (ref max {np.abs(r).max():.3g})")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ExportError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(1)
