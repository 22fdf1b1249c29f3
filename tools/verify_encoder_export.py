#!/usr/bin/env python3
"""Checks tools/export_dinov3_lora.py on the real DINOv3 ViT-B/16 architecture, offline.

1. builds timm `vit_base_patch16_dinov3` with random weights (seeded; layer scales, norms and
   tokens are randomised too, so every block matters) and saves them in timm's layout and in
   Meta's layout (renamed here independently of the exporter);
2. writes a synthetic PEFT LoRA adapter (r=16, lora_alpha=16 unless told otherwise) on every
   module named qkv / proj / fc1 / fc2 (PEFT's own save_pretrained when peft is installed,
   else the same key names by hand), with random A and B;
3. runs export_dinov3_lora.py on it (once per weights layout);
4. runs the reference in torch: the base model with the adapter applied by PEFT (unmerged
   forward; without peft: merged here module by module), on one 512 x 512 picture with
   ImageNet normalisation, and compares it with Python onnxruntime (2 threads): max / mean
   absolute difference, cosine (global and worst token);
5. with --rust-cmd "target/release/floorplan_localizer encode --model {model} --image {png}
   --out {npy}" runs that command on the same picture and compares its .npy too.

Prints a JSON summary (also written to --json). Needs torch, timm, safetensors, onnx,
onnxruntime, numpy, pillow (peft optional): see docs/export.md for the venv.
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from export_common import IMAGENET_MEAN, IMAGENET_STD, ort_session  # noqa: E402

MODEL = "vit_base_patch16_dinov3"
TARGETS = ["qkv", "proj", "fc1", "fc2"]
N_PREFIX = 5


def stats(got, ref) -> dict:
    import numpy as np

    got = np.asarray(got, dtype=np.float64)
    ref = np.asarray(ref, dtype=np.float64)
    if got.shape != ref.shape:
        return {"shape_mismatch": [list(got.shape), list(ref.shape)]}
    a, b = got.reshape(-1), ref.reshape(-1)
    g2 = got.reshape(-1, got.shape[-1])
    r2 = ref.reshape(-1, ref.shape[-1])
    tok = (g2 * r2).sum(1) / (np.linalg.norm(g2, axis=1) * np.linalg.norm(r2, axis=1) + 1e-30)
    return {
        "max_abs": float(np.abs(a - b).max()),
        "mean_abs": float(np.abs(a - b).mean()),
        "ref_max_abs": float(np.abs(b).max()),
        "cosine": float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b) + 1e-30)),
        "min_token_cosine": float(tok.min()),
    }


def randomize(model, seed: int) -> None:
    import torch

    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for name, p in model.named_parameters():
            if name.endswith("gamma_1") or name.endswith("gamma_2"):
                p.copy_(0.05 + 0.3 * torch.rand(p.shape, generator=g))
            elif ".norm" in name or name.startswith("norm."):
                if name.endswith("weight"):
                    p.copy_(1.0 + 0.1 * torch.randn(p.shape, generator=g))
                else:
                    p.copy_(0.05 * torch.randn(p.shape, generator=g))
            elif name in ("cls_token", "reg_token"):
                p.copy_(0.5 * torch.randn(p.shape, generator=g))
            elif name.endswith("bias"):
                p.copy_(0.02 * torch.randn(p.shape, generator=g))
            else:
                p.copy_(0.02 * torch.randn(p.shape, generator=g))


def bf16_periods(model) -> None:
    import torch

    with torch.no_grad():
        model.rope.periods.copy_(model.rope.periods.to(torch.bfloat16).to(torch.float32))


def to_meta_layout(sd: dict, periods) -> dict:
    """timm -> Meta names, written here on purpose without the exporter's converter."""
    import math

    import torch

    out = {}
    for k, v in sd.items():
        k2 = k.replace("reg_token", "storage_tokens").replace(".gamma_1", ".ls1.gamma").replace(".gamma_2", ".ls2.gamma")
        out[k2] = v.clone()
        if k.endswith("attn.qkv.weight"):
            base = k[: -len(".weight")]
            dim = v.shape[1]
            # Meta's qkv has a bias whose K third is masked: give the K third garbage to check
            # the mask is honoured, and zero Q/V parts (timm's non-qkvb model has no bias).
            bias = torch.zeros(3 * dim)
            bias[dim : 2 * dim] = 7.0
            out[base + ".bias"] = bias
            mask = torch.ones(3 * dim)
            mask[dim : 2 * dim] = 0.0
            out[base + ".bias_mask"] = mask
    out["mask_token"] = torch.zeros(1, sd["cls_token"].shape[-1])
    out["rope_embed.periods"] = periods.clone()
    assert not any(math.isnan(float(v.float().sum())) for v in out.values())
    return out


def make_adapter(model, folder: Path, r: int, alpha: float, seed: int) -> tuple[str, list[str]]:
    """Writes adapter_config.json + adapter_model.safetensors; returns (how, module names)."""
    import torch

    g = torch.Generator().manual_seed(seed)
    names = [n for n, m in model.named_modules() if n.split(".")[-1] in TARGETS]
    try:
        import copy

        from peft import LoraConfig, get_peft_model

        peft_model = get_peft_model(
            copy.deepcopy(model),
            LoraConfig(r=r, lora_alpha=alpha, lora_dropout=0.1, target_modules=list(TARGETS)),
        )
        with torch.no_grad():
            for n, p in peft_model.named_parameters():
                if ".lora_A." in n or ".lora_B." in n:
                    p.copy_(0.05 * torch.randn(p.shape, generator=g))
        peft_model.save_pretrained(str(folder))
        return "peft " + __import__("peft").__version__, names
    except ImportError:
        pass
    from safetensors.torch import save_file

    tensors = {}
    for n in names:
        m = dict(model.named_modules())[n]
        if isinstance(m, torch.nn.Conv2d):
            a = 0.05 * torch.randn(r, m.in_channels, *m.kernel_size, generator=g)
            b = 0.05 * torch.randn(m.out_channels, r, 1, 1, generator=g)
        else:
            a = 0.05 * torch.randn(r, m.in_features, generator=g)
            b = 0.05 * torch.randn(m.out_features, r, generator=g)
        tensors[f"base_model.model.{n}.lora_A.weight"] = a
        tensors[f"base_model.model.{n}.lora_B.weight"] = b
    folder.mkdir(parents=True, exist_ok=True)
    save_file(tensors, str(folder / "adapter_model.safetensors"))
    (folder / "adapter_config.json").write_text(
        json.dumps(
            {"peft_type": "LORA", "r": r, "lora_alpha": alpha, "lora_dropout": 0.1,
             "target_modules": list(TARGETS), "bias": "none", "use_rslora": False,
             "use_dora": False, "fan_in_fan_out": False, "task_type": None}, indent=2)
    )
    return "by hand (peft not installed)", names


def reference_model(base_sd: dict, adapter: Path, how: str):
    """The base model with the adapter applied, independently of the exporter's merge."""
    import timm
    import torch

    model = timm.create_model(MODEL, pretrained=False, num_classes=0, img_size=512)
    model.load_state_dict(base_sd, strict=True)
    bf16_periods(model)
    model.eval()
    if how.startswith("peft"):
        from peft import PeftModel

        peft_model = PeftModel.from_pretrained(model, str(adapter)).eval()
        return peft_model.base_model.model
    from safetensors.torch import load_file

    cfg = json.loads((adapter / "adapter_config.json").read_text())
    scale = cfg["lora_alpha"] / cfg["r"]
    t = load_file(str(adapter / "adapter_model.safetensors"))
    mods = dict(model.named_modules())
    with torch.no_grad():
        for key in t:
            if key.endswith(".lora_A.weight"):
                n = key[len("base_model.model.") : -len(".lora_A.weight")]
                a, b = t[key], t[key.replace("lora_A", "lora_B")]
                w = mods[n].weight
                w += scale * (b.flatten(1) @ a.flatten(1)).view(w.shape)
    return model


def picture(size: int, seed: int):
    """A deterministic RGB test picture: smooth colour ramps, a few rectangles, noise."""
    import numpy as np

    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:size, 0:size].astype(np.float32) / size
    img = np.stack([x, y, 0.5 + 0.5 * np.sin(6.28 * (x + y))], axis=-1)
    for _ in range(12):
        x0, y0 = rng.integers(0, size - 64, 2)
        w, h = rng.integers(16, 128, 2)
        img[y0 : y0 + h, x0 : x0 + w] = rng.random(3)
    img += 0.05 * rng.standard_normal(img.shape).astype(np.float32)
    return (np.clip(img, 0, 1) * 255).round().astype(np.uint8)


def normalized(rgb_u8):
    import numpy as np

    x = rgb_u8.astype(np.float32) / 255.0
    x = (x - np.array(IMAGENET_MEAN, np.float32)) / np.array(IMAGENET_STD, np.float32)
    return np.ascontiguousarray(x.transpose(2, 0, 1)[None])


def median_ms(fn, runs: int) -> float:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1000.0)
    times.sort()
    return times[len(times) // 2]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog=__doc__.split("\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--workdir", type=Path, help="where the weights, adapter and exports go (default: a temporary folder)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--r", type=int, default=16)
    ap.add_argument("--lora-alpha", type=float, default=16.0)
    ap.add_argument("--threads", type=int, default=2, help="onnxruntime / torch intra-op threads")
    ap.add_argument("--runs", type=int, default=3, help="timed runs per engine")
    ap.add_argument("--layouts", default="timm,meta", help="weights layouts to export from (timm,meta)")
    ap.add_argument("--rust-cmd", help='command with {model} {image}/{png} {npy}/{out}, e.g. "target/release/floorplan_localizer encode --model {model} --image {png} --out {npy}"')
    ap.add_argument("--json", type=Path, help="also write the summary here")
    ap.add_argument("--tolerance", type=float, default=1e-3, help="max abs difference accepted (exit 1 above)")
    args = ap.parse_args(argv)

    import numpy as np
    import timm
    import torch
    from PIL import Image
    from safetensors.torch import save_file

    torch.set_grad_enabled(False)
    torch.set_num_threads(args.threads)
    work = args.workdir or Path(tempfile.mkdtemp(prefix="verify_encoder_"))
    work.mkdir(parents=True, exist_ok=True)
    summary: dict = {"workdir": str(work), "torch": torch.__version__, "timm": timm.__version__}

    torch.manual_seed(args.seed)
    base = timm.create_model(MODEL, pretrained=False, num_classes=0, img_size=512).eval()
    randomize(base, args.seed)
    base_sd = {k: v.contiguous() for k, v in base.state_dict().items()}
    periods = base.rope.periods.to(torch.bfloat16).to(torch.float32)
    weights = {"timm": work / "base_timm.safetensors", "meta": work / "base_meta.pth"}
    save_file(base_sd, str(weights["timm"]))
    torch.save(to_meta_layout(base_sd, periods), str(weights["meta"]))

    adapter = work / "lora"
    how, names = make_adapter(base, adapter, args.r, args.lora_alpha, args.seed + 1)
    summary["adapter"] = {"written_by": how, "modules": len(names),
                          "r": args.r, "lora_alpha": args.lora_alpha,
                          "kinds": sorted({n.split(".")[-1] for n in names}),
                          "includes_patch_embed_conv": "patch_embed.proj" in names}

    rgb = picture(512, args.seed)
    png = work / "picture.png"
    Image.fromarray(rgb).save(png)
    x = normalized(rgb)

    ref_model = reference_model(base_sd, adapter, how)
    xt = torch.from_numpy(x)
    ref = ref_model.forward_features(xt)[:, N_PREFIX:].numpy()
    summary["torch_ms"] = median_ms(lambda: ref_model.forward_features(xt), 1)
    plain = base
    bf16_periods(plain)
    summary["lora_effect_vs_plain_backbone"] = stats(plain.forward_features(xt)[:, N_PREFIX:].numpy(), ref)

    ok = True
    summary["exports"] = {}
    for layout in [s for s in args.layouts.split(",") if s]:
        out = work / f"encoder_{layout}.onnx"
        cmd = [sys.executable, str(HERE / "export_dinov3_lora.py"), "--weights", str(weights[layout]),
               "--lora", str(adapter), "--out", str(out)]
        t = time.time()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        entry: dict = {"command": " ".join(shlex.quote(c) for c in cmd), "export_s": round(time.time() - t, 1)}
        if proc.returncode != 0:
            entry["error"] = proc.stderr[-3000:]
            summary["exports"][layout] = entry
            ok = False
            continue
        entry["log"] = proc.stdout.strip().splitlines()
        sess = ort_session(out, threads=args.threads)
        got = sess.run(["patch_tokens"], {"image": x})[0]
        entry["ort_vs_torch"] = stats(got, ref)
        entry["ort_ms"] = median_ms(lambda: sess.run(["patch_tokens"], {"image": x}), args.runs)
        entry["onnx_bytes"] = out.stat().st_size
        entry["manifest"] = json.loads(out.with_name(out.name + ".manifest.json").read_text())
        ok &= entry["ort_vs_torch"].get("max_abs", 1e9) <= args.tolerance
        if args.rust_cmd:
            npy = work / f"rust_{layout}.npy"
            rcmd = args.rust_cmd.format(model=out, image=png, png=png, npy=npy, out=npy)
            t = time.time()
            rp = subprocess.run(rcmd, shell=True, capture_output=True, text=True)
            entry["rust"] = {"command": rcmd, "rc": rp.returncode, "s": round(time.time() - t, 2)}
            if rp.returncode == 0 and npy.exists():
                arr = np.load(npy)
                entry["rust"]["vs_torch"] = stats(arr.reshape(ref.shape) if arr.size == ref.size else arr, ref)
                entry["rust"]["vs_ort"] = stats(arr.reshape(got.shape) if arr.size == got.size else arr, got)
                ok &= entry["rust"]["vs_torch"].get("max_abs", 1e9) <= args.tolerance
            else:
                entry["rust"]["stderr"] = rp.stderr[-2000:]
                ok = False
        summary["exports"][layout] = entry

    summary["passed"] = bool(ok)
    text = json.dumps(summary, indent=2)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
