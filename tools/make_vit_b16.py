#!/usr/bin/env python3
"""Writes a random-weight ViT-B/16-shaped encoder ONNX model for benchmarks (no torch needed).

Same contract and cost as the exported DINOv3 encoder at 512 x 512: input `image`
[1, 3, 512, 512], output `patch_tokens` [1, 1024, 768]; patch embedding (16 x 16 conv, stride
16), 1 class + 4 register tokens prepended (and dropped at the output), a learned absolute
position embedding, 12 pre-norm blocks (LayerNorm, 12-head attention, MLP 3072 with exact
GELU, layer scale) and a final LayerNorm. 1029 tokens: about 213.8 GFLOP per image.

Built with onnx.helper from numpy arrays, opset 17, weights from a seeded generator (same
seed => same bytes). Writes X.onnx and X.onnx.manifest.json (kind encoder, fixture true).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from export_common import write_manifest  # noqa: E402


def build(
    size: int = 512,
    dim: int = 768,
    depth: int = 12,
    heads: int = 12,
    mlp: int = 3072,
    patch: int = 16,
    registers: int = 4,
    seed: int = 0,
    opset: int = 17,
):
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    if size % patch:
        raise ValueError(f"size {size} is not a multiple of the patch {patch}")
    rng = np.random.default_rng(seed)
    grid = size // patch
    n_patches = grid * grid
    prefix = 1 + registers
    n_tokens = prefix + n_patches
    head_dim = dim // heads

    inits = []
    nodes = []

    def const(name: str, array) -> str:
        inits.append(numpy_helper.from_array(np.asarray(array), name))
        return name

    def randn(name: str, shape, std: float = 0.02) -> str:
        return const(name, (std * rng.standard_normal(shape)).astype(np.float32))

    def node(op: str, inputs, output: str, **attrs) -> str:
        nodes.append(helper.make_node(op, list(inputs), [output], name=output, **attrs))
        return output

    def layer_norm(x: str, name: str) -> str:
        w = const(f"{name}.weight", np.ones(dim, np.float32))
        b = const(f"{name}.bias", np.zeros(dim, np.float32))
        return node("LayerNormalization", [x, w, b], f"{name}.out", axis=-1, epsilon=1e-5)

    def linear(x: str, name: str, d_in: int, d_out: int) -> str:
        w = randn(f"{name}.weight", (d_in, d_out), std=1.0 / math.sqrt(d_in))
        b = const(f"{name}.bias", np.zeros(d_out, np.float32))
        y = node("MatMul", [x, w], f"{name}.mm")
        return node("Add", [y, b], f"{name}.out")

    # Patch embedding: [1, 3, S, S] -> [1, dim, g, g] -> [1, g*g, dim].
    w = randn("patch_embed.weight", (dim, 3, patch, patch), std=1.0 / math.sqrt(3 * patch * patch))
    b = const("patch_embed.bias", np.zeros(dim, np.float32))
    x = node("Conv", ["image", w, b], "patch_embed.conv", kernel_shape=[patch, patch], strides=[patch, patch])
    x = node("Reshape", [x, const("shape.flat", np.array([1, dim, n_patches], np.int64))], "patch_embed.flat")
    x = node("Transpose", [x], "patch_embed.out", perm=[0, 2, 1])
    tokens = randn("prefix_tokens", (1, prefix, dim), std=0.5)
    x = node("Concat", [tokens, x], "tokens", axis=1)
    x = node("Add", [x, randn("pos_embed", (1, n_tokens, dim))], "tokens.pos")

    scale = const("attn.scale", np.array(1.0 / math.sqrt(head_dim), np.float32))
    half = const("gelu.half", np.array(0.5, np.float32))
    one = const("gelu.one", np.array(1.0, np.float32))
    inv_sqrt2 = const("gelu.inv_sqrt2", np.array(1.0 / math.sqrt(2.0), np.float32))
    qkv_shape = const("shape.qkv", np.array([1, n_tokens, 3, heads, head_dim], np.int64))
    tok_shape = const("shape.tokens", np.array([1, n_tokens, dim], np.int64))
    for i in range(depth):
        p = f"blocks.{i}"
        h = layer_norm(x, f"{p}.norm1")
        qkv = linear(h, f"{p}.attn.qkv", dim, 3 * dim)
        qkv = node("Reshape", [qkv, qkv_shape], f"{p}.attn.qkv5")
        qkv = node("Transpose", [qkv], f"{p}.attn.qkvT", perm=[2, 0, 3, 1, 4])  # [3, 1, H, N, hd]
        q = node("Gather", [qkv, const(f"{p}.i0", np.array(0, np.int64))], f"{p}.attn.q", axis=0)
        k = node("Gather", [qkv, const(f"{p}.i1", np.array(1, np.int64))], f"{p}.attn.k", axis=0)
        v = node("Gather", [qkv, const(f"{p}.i2", np.array(2, np.int64))], f"{p}.attn.v", axis=0)
        q = node("Mul", [q, scale], f"{p}.attn.qs")
        kt = node("Transpose", [k], f"{p}.attn.kT", perm=[0, 1, 3, 2])
        a = node("MatMul", [q, kt], f"{p}.attn.logits")
        a = node("Softmax", [a], f"{p}.attn.prob", axis=-1)
        o = node("MatMul", [a, v], f"{p}.attn.ctx")
        o = node("Transpose", [o], f"{p}.attn.ctxT", perm=[0, 2, 1, 3])
        o = node("Reshape", [o, tok_shape], f"{p}.attn.merged")
        o = linear(o, f"{p}.attn.proj", dim, dim)
        o = node("Mul", [o, const(f"{p}.gamma_1", np.full(dim, 0.1, np.float32))], f"{p}.ls1")
        x = node("Add", [x, o], f"{p}.res1")
        h = layer_norm(x, f"{p}.norm2")
        h = linear(h, f"{p}.mlp.fc1", dim, mlp)
        # Exact GELU: 0.5 x (1 + erf(x / sqrt 2)) (the Gelu operator needs opset 20).
        e = node("Mul", [h, inv_sqrt2], f"{p}.gelu.scaled")
        e = node("Erf", [e], f"{p}.gelu.erf")
        e = node("Add", [e, one], f"{p}.gelu.plus1")
        e = node("Mul", [h, e], f"{p}.gelu.xmul")
        h = node("Mul", [e, half], f"{p}.gelu.out")
        h = linear(h, f"{p}.mlp.fc2", mlp, dim)
        h = node("Mul", [h, const(f"{p}.gamma_2", np.full(dim, 0.1, np.float32))], f"{p}.ls2")
        x = node("Add", [x, h], f"{p}.res2")
    x = layer_norm(x, "norm")
    starts = const("slice.starts", np.array([prefix], np.int64))
    ends = const("slice.ends", np.array([n_tokens], np.int64))
    axes = const("slice.axes", np.array([1], np.int64))
    nodes.append(helper.make_node("Slice", [x, starts, ends, axes], ["patch_tokens"], name="patch_tokens"))

    graph = helper.make_graph(
        nodes,
        "vit_b16_random",
        [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, size, size])],
        [helper.make_tensor_value_info("patch_tokens", TensorProto.FLOAT, [1, n_patches, dim])],
        initializer=inits,
    )
    model = helper.make_model(
        graph,
        opset_imports=[helper.make_opsetid("", opset)],
        producer_name="floorplan_localizer tools/make_vit_b16.py",
    )
    model.ir_version = 8
    onnx.checker.check_model(model)
    return model


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog=__doc__.split("\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--out", type=Path, default=Path("out/bench/vit_b16_512.onnx"))
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--depth", type=int, default=12)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--opset", type=int, default=17)
    args = ap.parse_args(argv)

    import onnx

    model = build(size=args.size, depth=args.depth, seed=args.seed, opset=args.opset)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    onnx.save_model(model, str(args.out))
    manifest = write_manifest(
        args.out,
        kind="encoder",
        source=f"tools/make_vit_b16.py --seed {args.seed} (random weights)",
        commit=None,
        opset=args.opset,
        normalization="imagenet",
        input_size=[args.size, args.size],
        notes=f"benchmark model: ViT-B/16 shape, {args.depth} blocks, random weights; not a trained encoder",
        fixture=True,
    )
    print(f"wrote {args.out} ({args.out.stat().st_size / 1e6:.1f} MB) and {manifest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
