#!/usr/bin/env python3
"""Export DINOv3 ViT-B/16 with a merged PEFT LoRA adapter to ONNX (model kind `encoder`).

Input `image` [B, 3, S, S] (S = 512 by default; RGB, ImageNet-normalised by the caller unless
--normalize-inside), output `patch_tokens` [B, (S/16)^2, 768]: DINOv3's `x_norm_patchtokens`,
the final LayerNorm output without the class token and the 4 register tokens, row-major.

The backbone comes from either
  --backend timm  timm's `vit_base_patch16_dinov3` (pip install timm), or
  --backend meta  Meta's own code: --meta-repo DIR is a local clone of facebookresearch/dinov3,
                  loaded with torch.hub (source="local", entry point `dinov3_vitb16`).
--weights takes a state dict in Meta's layout (the released `dinov3_vitb16_pretrain_*.pth`),
timm's layout (`model.safetensors` of timm/vit_base_patch16_dinov3.lvd1689m) or Hugging Face
transformers' layout (facebook/dinov3-vitb16-pretrain-lvd1689m); it is converted to the backend.

--lora DIR is a PEFT LoRA adapter folder (adapter_config.json + adapter_model.safetensors).
Its target modules, rank r, lora_alpha, rank/alpha patterns and rsLoRA flag are read from the
config and every adapted weight is merged before export: W += scale * B @ A with
scale = lora_alpha / r (lora_alpha / sqrt(r) with use_rslora). Adapters written against the
timm/Meta module names (attn.qkv, attn.proj, mlp.fc1, mlp.fc2) and against the transformers
names (attention.q_proj/k_proj/v_proj/o_proj, mlp.up_proj/down_proj) are both accepted.

RoPE periods: Meta's checkpoints hold the periods rounded to bfloat16; the export uses
base ** (2 i / (D/2)) rounded to bfloat16 and back to float32 (--rope-periods fp32 keeps the
unrounded float32 periods timm computes). Everything else runs in float32.

Writes X.onnx (+ X.onnx.data past 2 GB) and X.onnx.manifest.json (docs/models.md).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from export_common import (  # noqa: E402
    IMAGENET_MEAN,
    IMAGENET_STD,
    ExportError,
    finalize_onnx,
    git_commit,
    ort_session,
    package_version,
    print_io,
    sha256_file,
    torch_onnx_export,
    write_manifest,
)

EMBED_DIM = 768
DEPTH = 12
NUM_HEADS = 12
PATCH = 16
N_REGISTERS = 4
N_PREFIX = 1 + N_REGISTERS
ROPE_BASE = 100.0

# ---------------------------------------------------------------------------------------------
# State dicts: loading and layout conversion. The canonical layout is Meta's
# (storage_tokens, ls1.gamma / ls2.gamma, fused qkv with a 3C bias whose K third is masked).
# ---------------------------------------------------------------------------------------------


def load_state_dict(path: Path) -> dict:
    import torch

    path = Path(path)
    if path.suffix == ".safetensors":
        from safetensors.torch import load_file

        sd = load_file(str(path))
    else:
        sd = torch.load(str(path), map_location="cpu", weights_only=True)
    for key in ("model_ema", "model", "state_dict", "teacher", "module"):
        if isinstance(sd, dict) and key in sd and isinstance(sd[key], dict):
            sd = sd[key]
    if not isinstance(sd, dict):
        raise ExportError(f"{path}: not a state dict")
    sd = {k: v for k, v in sd.items() if hasattr(v, "shape")}
    if any(k.startswith("backbone.") for k in sd):
        sd = {k[len("backbone.") :]: v for k, v in sd.items() if k.startswith("backbone.")}
    return sd


def detect_layout(sd: dict) -> str:
    if "storage_tokens" in sd:
        return "meta"
    if "reg_token" in sd:
        return "timm"
    if any(k.endswith("embeddings.register_tokens") for k in sd):
        return "hf"
    raise ExportError(
        "cannot tell the weights' layout (no storage_tokens / reg_token / "
        "embeddings.register_tokens key): is this a DINOv3 ViT state dict?"
    )


def qkv_bias_mask(dim: int):
    import torch

    mask = torch.ones(3 * dim)
    mask[dim : 2 * dim] = 0.0
    return mask


def timm_to_meta(sd: dict) -> dict:
    import torch

    out = {}
    for k, v in sd.items():
        if k.endswith(".q_bias") or k.endswith(".v_bias") or k.endswith(".k_bias"):
            continue
        nk = k.replace("reg_token", "storage_tokens")
        nk = re.sub(r"\.gamma_1$", ".ls1.gamma", nk)
        nk = re.sub(r"\.gamma_2$", ".ls2.gamma", nk)
        out[nk] = v
    for k in sd:
        m = re.match(r"^(blocks\.\d+\.attn)\.q_bias$", k)
        if m:
            q = sd[k]
            v = sd[m.group(1) + ".v_bias"]
            out[m.group(1) + ".qkv.bias"] = torch.cat([q, torch.zeros_like(q), v])
    for i in range(_depth(out)):
        out.setdefault(f"blocks.{i}.attn.qkv.bias", torch.zeros(3 * EMBED_DIM))
    return out


def hf_to_meta(sd: dict) -> dict:
    import torch

    out = {}
    groups: dict[int, dict[str, object]] = {}
    for k, v in sd.items():
        m = re.match(r"^(?:.*\.)?layer\.(\d+)\.(.+)$", k)
        if m:
            i, rest = int(m.group(1)), m.group(2)
            m2 = re.match(r"^attention\.([qkv])_proj\.(weight|bias)$", rest)
            if m2:
                groups.setdefault(i, {})[m2.group(1) + "_" + m2.group(2)] = v
                continue
            rest = (
                rest.replace("attention.o_proj.", "attn.proj.")
                .replace("layer_scale1.lambda1", "ls1.gamma")
                .replace("layer_scale2.lambda1", "ls2.gamma")
                .replace("mlp.up_proj.", "mlp.fc1.")
                .replace("mlp.down_proj.", "mlp.fc2.")
            )
            if "gate_proj" in rest:
                raise ExportError("gated-MLP (SwiGLU) DINOv3 variants are not ViT-B/16")
            out[f"blocks.{i}.{rest}"] = v
            continue
        nk = re.sub(r"^(?:.*?\.)?embeddings\.", "", k)
        nk = {
            "register_tokens": "storage_tokens",
            "patch_embeddings.weight": "patch_embed.proj.weight",
            "patch_embeddings.bias": "patch_embed.proj.bias",
        }.get(nk, nk)
        if nk.endswith("inv_freq"):
            continue
        if nk == "mask_token":
            v = v.reshape(1, -1)
        out[nk] = v
    for i, g in groups.items():
        q, k, v = g["q_weight"], g["k_weight"], g["v_weight"]
        out[f"blocks.{i}.attn.qkv.weight"] = torch.cat([q, k, v], dim=0)
        zeros = torch.zeros(q.shape[0])
        out[f"blocks.{i}.attn.qkv.bias"] = torch.cat(
            [g.get("q_bias", zeros), zeros, g.get("v_bias", zeros)]
        )
    return out


def to_canonical(sd: dict) -> dict:
    layout = detect_layout(sd)
    if layout == "timm":
        sd = timm_to_meta(sd)
    elif layout == "hf":
        sd = hf_to_meta(sd)
    else:
        sd = dict(sd)
    # Meta keeps the K third of the qkv bias but multiplies it by a zero mask: apply it.
    for i in range(_depth(sd)):
        key = f"blocks.{i}.attn.qkv.bias"
        if key in sd:
            dim = sd[key].shape[0] // 3
            sd[key] = sd[key].float() * qkv_bias_mask(dim)
    sd.pop("rope_embed.periods", None)
    for k in [k for k in sd if k.endswith(".bias_mask")]:
        sd.pop(k)
    return {k: v.float() for k, v in sd.items()}


def _depth(sd: dict) -> int:
    ids = {int(m.group(1)) for k in sd for m in [re.match(r"^blocks\.(\d+)\.", k)] if m}
    return max(ids) + 1 if ids else 0


def meta_to_timm(sd: dict, with_qkv_bias: bool) -> dict:
    out = {}
    for k, v in sd.items():
        if k in ("mask_token",) or k.startswith("local_cls_norm") or k.startswith("cls_norm"):
            continue
        m = re.match(r"^(blocks\.\d+\.attn)\.qkv\.bias$", k)
        if m:
            if with_qkv_bias:
                q, _, vv = v.chunk(3)
                out[m.group(1) + ".q_bias"] = q
                out[m.group(1) + ".v_bias"] = vv
            continue
        nk = k.replace("storage_tokens", "reg_token")
        nk = re.sub(r"\.ls1\.gamma$", ".gamma_1", nk)
        nk = re.sub(r"\.ls2\.gamma$", ".gamma_2", nk)
        out[nk] = v
    return out


def has_nonzero_qkv_bias(sd: dict) -> bool:
    return any(
        float(v.abs().max()) > 0.0 for k, v in sd.items() if k.endswith(".attn.qkv.bias")
    )


def rope_periods(head_dim: int, rounding: str):
    """base ** (2 i / (D/2)), i < D/4, in float32; rounded through bfloat16 when asked."""
    import torch

    i = torch.arange(head_dim // 4, dtype=torch.float32)
    periods = ROPE_BASE ** (2.0 * i / (head_dim // 2))
    if rounding == "bf16":
        periods = periods.to(torch.bfloat16).to(torch.float32)
    return periods


# ---------------------------------------------------------------------------------------------
# PEFT LoRA adapter: read, map to canonical weights, merge.
# ---------------------------------------------------------------------------------------------

_MODULE_MAP = [
    (r"(?:^|\.)patch_embed\.proj$", "patch_embed.proj", None),
    (r"(?:^|\.)embeddings\.patch_embeddings$", "patch_embed.proj", None),
    (r"(?:^|\.)blocks\.(\d+)\.attn\.qkv$", "blocks.{i}.attn.qkv", None),
    (r"(?:^|\.)blocks\.(\d+)\.attn\.proj$", "blocks.{i}.attn.proj", None),
    (r"(?:^|\.)blocks\.(\d+)\.mlp\.fc1$", "blocks.{i}.mlp.fc1", None),
    (r"(?:^|\.)blocks\.(\d+)\.mlp\.fc2$", "blocks.{i}.mlp.fc2", None),
    (r"(?:^|\.)layer\.(\d+)\.attention\.q_proj$", "blocks.{i}.attn.qkv", 0),
    (r"(?:^|\.)layer\.(\d+)\.attention\.k_proj$", "blocks.{i}.attn.qkv", 1),
    (r"(?:^|\.)layer\.(\d+)\.attention\.v_proj$", "blocks.{i}.attn.qkv", 2),
    (r"(?:^|\.)layer\.(\d+)\.attention\.o_proj$", "blocks.{i}.attn.proj", None),
    (r"(?:^|\.)layer\.(\d+)\.mlp\.up_proj$", "blocks.{i}.mlp.fc1", None),
    (r"(?:^|\.)layer\.(\d+)\.mlp\.down_proj$", "blocks.{i}.mlp.fc2", None),
]


def _matches_target(name: str, targets) -> bool:
    """PEFT's rule: a list matches a module whose name equals an entry or ends with
    '.' + entry; a string is a regular expression that must match the whole name."""
    if targets is None:
        return False
    if isinstance(targets, str):
        return re.fullmatch(targets, name) is not None
    return any(name == t or name.endswith("." + t) for t in targets)


def _pattern_value(patterns: dict, name: str, default):
    for key, value in (patterns or {}).items():
        if re.match(rf"(.*\.)?({key})$", name):
            return value
    return default


def read_lora(adapter_dir: Path) -> tuple[dict, list[dict], list[str]]:
    """Returns (config, modules, ignored keys). Each module: {name, target, part, A, B,
    B_bias, r, alpha, scale}."""
    from safetensors.torch import load_file

    adapter_dir = Path(adapter_dir)
    cfg_path = adapter_dir / "adapter_config.json"
    if not cfg_path.exists():
        raise ExportError(f"{cfg_path} not found")
    cfg = json.loads(cfg_path.read_text())
    peft_type = str(cfg.get("peft_type", "LORA")).upper()
    if peft_type != "LORA":
        raise ExportError(f"adapter peft_type {peft_type!r}: only LORA can be merged here")
    if cfg.get("use_dora"):
        raise ExportError("DoRA adapters (use_dora) are not supported by this merge")
    if cfg.get("fan_in_fan_out"):
        raise ExportError("fan_in_fan_out adapters (Conv1D layers) do not apply to DINOv3")
    if "r" not in cfg or "lora_alpha" not in cfg:
        raise ExportError(f"{cfg_path}: needs r and lora_alpha")
    r_default = int(cfg["r"])
    alpha_default = float(cfg["lora_alpha"])
    rslora = bool(cfg.get("use_rslora", False))
    targets = cfg.get("target_modules")

    weights_path = adapter_dir / "adapter_model.safetensors"
    if weights_path.exists():
        tensors = load_file(str(weights_path))
    else:
        import torch

        bin_path = adapter_dir / "adapter_model.bin"
        if not bin_path.exists():
            raise ExportError(f"no adapter_model.safetensors (or .bin) in {adapter_dir}")
        tensors = torch.load(str(bin_path), map_location="cpu", weights_only=True)

    parts: dict[str, dict] = {}
    ignored = []
    for key, t in tensors.items():
        m = re.match(r"^(.*)\.lora_([AB])(?:\.[^.]+)?\.(weight|bias)$", key)
        if not m:
            ignored.append(key)
            continue
        name = m.group(1)
        if name.startswith("base_model.model."):
            name = name[len("base_model.model.") :]
        parts.setdefault(name, {})[m.group(2) + ("_bias" if m.group(3) == "bias" else "")] = t
    modules = []
    for name, p in sorted(parts.items()):
        if "A" not in p or "B" not in p:
            raise ExportError(f"LoRA module {name}: needs both lora_A and lora_B")
        if targets is not None and not _matches_target(name, targets):
            raise ExportError(
                f"LoRA module {name} is not among the config's target_modules {targets!r}"
            )
        for pattern, target, part in _MODULE_MAP:
            mm = re.search(pattern, name)
            if mm:
                break
        else:
            raise ExportError(
                f"LoRA module {name}: not a DINOv3 ViT linear this tool knows "
                "(patch_embed.proj, attn.qkv, attn.proj, mlp.fc1, mlp.fc2 or the transformers names)"
            )
        r = int(_pattern_value(cfg.get("rank_pattern"), name, r_default))
        alpha = float(_pattern_value(cfg.get("alpha_pattern"), name, alpha_default))
        A, B = p["A"].float(), p["B"].float()
        if A.ndim not in (2, 4) or B.ndim != A.ndim or A.shape[0] != r or B.shape[1] != r:
            raise ExportError(
                f"LoRA module {name}: A {tuple(A.shape)}, B {tuple(B.shape)} do not match r={r}"
            )
        scale = alpha / (math.sqrt(r) if rslora else r)
        modules.append(
            {
                "name": name,
                "target": target.format(i=int(mm.group(1))) if mm.groups() else target,
                "part": part,
                "A": A,
                "B": B,
                "B_bias": p.get("B_bias"),
                "r": r,
                "alpha": alpha,
                "scale": scale,
            }
        )
    if not modules:
        raise ExportError(f"{weights_path}: no lora_A / lora_B tensors")
    return cfg, modules, ignored


def merge_lora(sd: dict, modules: list[dict]) -> dict:
    """W += scale * B @ A on the canonical state dict (rows of the fused qkv for q/k/v)."""
    sd = dict(sd)
    for mod in modules:
        wkey = mod["target"] + ".weight"
        bkey = mod["target"] + ".bias"
        if wkey not in sd:
            raise ExportError(f"LoRA module {mod['name']}: the weights have no {wkey}")
        w = sd[wkey].clone()
        # Linear: B [out, r] @ A [r, in]. Conv2d (the patch embedding): A [r, 3, k, k] and
        # B [out, r, 1, 1] compose into one [out, 3, k, k] kernel.
        delta = mod["scale"] * (mod["B"].flatten(1) @ mod["A"].flatten(1))
        if w.ndim == 4 and delta.numel() == w.numel():
            delta = delta.view(w.shape)
        if mod["part"] is None:
            rows = slice(0, w.shape[0])
        else:
            c = w.shape[0] // 3
            rows = slice(mod["part"] * c, (mod["part"] + 1) * c)
        if tuple(w[rows].shape) != tuple(delta.shape):
            raise ExportError(
                f"LoRA module {mod['name']}: delta {tuple(delta.shape)} does not fit "
                f"{wkey}[{rows.start}:{rows.stop}] {tuple(w[rows].shape)}"
            )
        w[rows] += delta
        sd[wkey] = w
        if mod["B_bias"] is not None:
            if mod["part"] == 1:
                raise ExportError(f"LoRA module {mod['name']}: a K bias is masked in DINOv3")
            b = sd[bkey].clone()
            b[rows] += mod["scale"] * mod["B_bias"].float()
            sd[bkey] = b
    return sd


# ---------------------------------------------------------------------------------------------
# Backbones and the exported wrapper.
# ---------------------------------------------------------------------------------------------


def build_timm(sd: dict, model_name: str | None, size: int, periods: str):
    import timm
    import torch

    bias = has_nonzero_qkv_bias(sd)
    name = model_name or ("vit_base_patch16_dinov3_qkvb" if bias else "vit_base_patch16_dinov3")
    model = timm.create_model(name, pretrained=False, num_classes=0, img_size=size)
    with_bias = any(n.endswith("attn.q_bias") for n, _ in model.named_parameters())
    if bias and not with_bias:
        raise ExportError(f"the weights have a non-zero qkv bias but {name} has none: use *_qkvb")
    missing, unexpected = model.load_state_dict(meta_to_timm(sd, with_bias), strict=False)
    if missing or unexpected:
        raise ExportError(f"timm {name}: missing {missing}, unexpected {unexpected}")
    head_dim = model.embed_dim // model.blocks[0].attn.num_heads
    with torch.no_grad():
        model.rope.periods.copy_(rope_periods(head_dim, periods))
    if model.num_prefix_tokens != N_PREFIX:
        raise ExportError(f"{name}: {model.num_prefix_tokens} prefix tokens, expected {N_PREFIX}")
    return model.eval(), f"timm {package_version('timm')} {name}"


def build_meta(sd: dict, repo: Path, entry: str, periods: str):
    import torch

    model = torch.hub.load(str(repo), entry, source="local", pretrained=False)
    full = dict(sd)
    own = model.state_dict()
    head_dim = model.embed_dim // model.num_heads
    full["rope_embed.periods"] = rope_periods(head_dim, periods)
    for k, v in own.items():
        if k.endswith(".bias_mask"):
            full[k] = qkv_bias_mask(v.shape[0] // 3)
        elif k == "mask_token" and k not in full:
            full[k] = torch.zeros_like(v)
    missing, unexpected = model.load_state_dict(full, strict=False)
    if missing or unexpected:
        raise ExportError(f"Meta {entry}: missing {missing}, unexpected {unexpected}")
    if getattr(model, "n_storage_tokens", N_REGISTERS) != N_REGISTERS:
        raise ExportError(f"Meta {entry}: {model.n_storage_tokens} storage tokens, expected 4")
    return model.eval(), f"facebookresearch/dinov3 {entry}"


class PatchTokens:
    """Factory of the exported module (torch imported lazily)."""

    @staticmethod
    def make(backbone, backend: str, normalize_inside: bool):
        import torch
        from torch import nn

        class _Encoder(nn.Module):
            def __init__(self):
                super().__init__()
                self.backbone = backbone
                self.normalize_inside = normalize_inside
                self.register_buffer("mean", torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1))
                self.register_buffer("std", torch.tensor(IMAGENET_STD).view(1, 3, 1, 1))

            def forward(self, image):
                x = image
                if self.normalize_inside:
                    x = (x - self.mean) / self.std
                if backend == "timm":
                    tokens = self.backbone.forward_features(x)
                    return tokens[:, N_PREFIX:]
                return self.backbone.forward_features(x)["x_norm_patchtokens"]

        return _Encoder().eval()


def compare(a, b) -> dict:
    import numpy as np

    a = np.asarray(a, dtype=np.float64).ravel()
    b = np.asarray(b, dtype=np.float64).ravel()
    cos = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b) + 1e-30))
    return {
        "max_abs": float(np.max(np.abs(a - b))),
        "mean_abs": float(np.mean(np.abs(a - b))),
        "cosine": cos,
        "ref_max_abs": float(np.max(np.abs(b))),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog=__doc__.split("\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--weights", type=Path, required=True, help="DINOv3 ViT-B/16 state dict (.pth / .safetensors)")
    ap.add_argument("--lora", type=Path, help="PEFT LoRA adapter folder (omit to export the plain backbone)")
    ap.add_argument("--out", type=Path, required=True, help="output .onnx path")
    ap.add_argument("--backend", choices=("timm", "meta"), default="timm")
    ap.add_argument("--meta-repo", type=Path, help="local clone of facebookresearch/dinov3 (--backend meta)")
    ap.add_argument("--meta-entry", default="dinov3_vitb16", help="torch.hub entry point (default dinov3_vitb16)")
    ap.add_argument("--timm-model", help="timm model name (default: vit_base_patch16_dinov3, or *_qkvb when the weights have a qkv bias)")
    ap.add_argument("--size", type=int, default=512, help="input height = width (multiple of 16; default 512)")
    ap.add_argument("--opset", type=int, default=17)
    ap.add_argument("--normalize-inside", action="store_true", help="the graph subtracts the ImageNet mean / divides by the std (manifest: inside)")
    ap.add_argument("--rope-periods", choices=("bf16", "fp32"), default="bf16", help="RoPE periods rounded through bfloat16 as in Meta's checkpoints (default) or float32")
    ap.add_argument("--fixed-batch", action="store_true", help="batch dimension fixed to 1 instead of dynamic")
    ap.add_argument("--exporter", choices=("torchscript", "dynamo"), default="torchscript")
    ap.add_argument("--source", help="where the weights came from (URL), recorded in the manifest")
    ap.add_argument("--check", action="store_true", help="after export, run torch and onnxruntime on one random image and print the differences")
    args = ap.parse_args(argv)

    import torch

    torch.set_grad_enabled(False)
    if args.size % PATCH:
        raise ExportError(f"--size {args.size} is not a multiple of {PATCH}")
    t0 = time.time()
    raw = load_state_dict(args.weights)
    layout = detect_layout(raw)
    sd = to_canonical(raw)
    print(f"weights: {args.weights} ({layout} layout, {len(raw)} tensors)")

    lora_note = "no LoRA"
    if args.lora:
        cfg, modules, ignored = read_lora(args.lora)
        sd = merge_lora(sd, modules)
        ranks = sorted({m["r"] for m in modules})
        alphas = sorted({m["alpha"] for m in modules})
        kinds = sorted({m["name"].rsplit(".", 1)[-1] for m in modules})
        lora_note = (
            f"LoRA merged: {len(modules)} modules ({', '.join(kinds)}), r={ranks}, "
            f"lora_alpha={alphas}, rslora={bool(cfg.get('use_rslora', False))}, "
            f"target_modules={cfg.get('target_modules')!r}"
        )
        print(lora_note)
        for key in ignored:
            print(f"  ignored adapter tensor (not lora_A/lora_B): {key}")

    if args.backend == "timm":
        backbone, code = build_timm(sd, args.timm_model, args.size, args.rope_periods)
        commit = f"timm=={package_version('timm')}"
    else:
        if not args.meta_repo:
            raise ExportError("--backend meta needs --meta-repo (local clone of facebookresearch/dinov3)")
        backbone, code = build_meta(sd, args.meta_repo, args.meta_entry, args.rope_periods)
        commit = git_commit(args.meta_repo)
    model = PatchTokens.make(backbone, args.backend, args.normalize_inside)

    n = (args.size // PATCH) ** 2
    dummy = torch.rand(1, 3, args.size, args.size)
    out = model(dummy)
    if tuple(out.shape) != (1, n, EMBED_DIM):
        raise ExportError(f"torch output {tuple(out.shape)} != (1, {n}, {EMBED_DIM})")
    dyn = None if args.fixed_batch else {"image": {0: "batch"}, "patch_tokens": {0: "batch"}}
    torch_onnx_export(
        model,
        (dummy,),
        args.out,
        input_names=["image"],
        output_names=["patch_tokens"],
        dynamic_axes=dyn,
        opset=args.opset,
        exporter=args.exporter,
    )
    batch = 1 if args.fixed_batch else "batch"
    finalize_onnx(
        args.out,
        io_dims={"image": [batch, 3, args.size, args.size], "patch_tokens": [batch, n, EMBED_DIM]},
    )

    sources = [f"{args.weights.name} (sha256 {sha256_file(args.weights)})"]
    if args.source:
        sources.insert(0, args.source)
    if args.lora:
        for f in ("adapter_model.safetensors", "adapter_model.bin"):
            if (args.lora / f).exists():
                sources.append(f"LoRA {args.lora.name}/{f} (sha256 {sha256_file(args.lora / f)})")
                break
    notes = (
        f"DINOv3 ViT-B/16 via {code}; {lora_note}; RoPE periods {args.rope_periods}; "
        f"output x_norm_patchtokens (class + {N_REGISTERS} register tokens dropped); "
        f"torch {torch.__version__}, {args.exporter} exporter"
    )
    manifest = write_manifest(
        args.out,
        kind="encoder",
        source="; ".join(sources),
        commit=commit,
        opset=args.opset,
        normalization="inside" if args.normalize_inside else "imagenet",
        input_size=[args.size, args.size],
        notes=notes,
    )
    print(f"wrote {args.out} and {manifest} in {time.time() - t0:.1f} s")
    print_io(args.out)

    if args.check:
        x = torch.rand(1, 3, args.size, args.size, generator=torch.Generator().manual_seed(0))
        if not args.normalize_inside:
            x = (x - torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1)) / torch.tensor(IMAGENET_STD).view(1, 3, 1, 1)
        ref = model(x).numpy()
        got = ort_session(args.out).run(["patch_tokens"], {"image": x.numpy()})[0]
        print("check torch vs onnxruntime:", json.dumps(compare(got, ref)))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ExportError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(1)
