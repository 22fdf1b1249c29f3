"""The torch-free parts of the export tools: the benchmark ViT generator (checked against a
numpy forward pass of its own weights), the manifest digests, external-data re-saving and the
benchmark's PNG writer."""

import importlib.util
import json
import pathlib
import sys

import cv2
import numpy as np
import onnx
import onnxruntime as ort
import pytest
from onnx import numpy_helper

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tools"))

import export_common  # noqa: E402
import make_vit_b16  # noqa: E402


def load_script(name: str, path: pathlib.Path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run(path_or_model, x: np.ndarray) -> np.ndarray:
    if isinstance(path_or_model, pathlib.Path):
        src = str(path_or_model)
    else:
        src = path_or_model.SerializeToString()
    sess = ort.InferenceSession(src, providers=["CPUExecutionProvider"])
    return sess.run(["patch_tokens"], {"image": x})[0]


def numpy_vit(model: onnx.ModelProto, x: np.ndarray, depth: int, heads: int, patch: int, prefix: int) -> np.ndarray:
    """Independent forward pass of the generated graph's weights."""
    from math import erf

    w = {t.name: numpy_helper.to_array(t).astype(np.float64) for t in model.graph.initializer}
    x = x.astype(np.float64)
    _, _, s, _ = x.shape
    g = s // patch
    # Conv with stride = kernel = patch is a matmul over non-overlapping patches.
    patches = x[0].reshape(3, g, patch, g, patch).transpose(1, 3, 0, 2, 4).reshape(g * g, -1)
    kernel = w["patch_embed.weight"].reshape(w["patch_embed.weight"].shape[0], -1)
    t = patches @ kernel.T + w["patch_embed.bias"]
    t = np.concatenate([w["prefix_tokens"][0], t], axis=0) + w["pos_embed"][0]
    dim = t.shape[1]
    hd = dim // heads
    verf = np.vectorize(erf)

    def ln(v, name):
        mu = v.mean(-1, keepdims=True)
        var = ((v - mu) ** 2).mean(-1, keepdims=True)
        return (v - mu) / np.sqrt(var + 1e-5) * w[name + ".weight"] + w[name + ".bias"]

    for i in range(depth):
        p = f"blocks.{i}"
        h = ln(t, f"{p}.norm1")
        qkv = h @ w[f"{p}.attn.qkv.weight"] + w[f"{p}.attn.qkv.bias"]
        q, k, v = (qkv[:, j * dim : (j + 1) * dim].reshape(-1, heads, hd).transpose(1, 0, 2) for j in range(3))
        a = q @ k.transpose(0, 2, 1) / np.sqrt(hd)
        a = np.exp(a - a.max(-1, keepdims=True))
        a /= a.sum(-1, keepdims=True)
        o = (a @ v).transpose(1, 0, 2).reshape(-1, dim)
        o = o @ w[f"{p}.attn.proj.weight"] + w[f"{p}.attn.proj.bias"]
        t = t + w[f"{p}.gamma_1"] * o
        h = ln(t, f"{p}.norm2")
        h = h @ w[f"{p}.mlp.fc1.weight"] + w[f"{p}.mlp.fc1.bias"]
        h = 0.5 * h * (1.0 + verf(h / np.sqrt(2.0)))
        h = h @ w[f"{p}.mlp.fc2.weight"] + w[f"{p}.mlp.fc2.bias"]
        t = t + w[f"{p}.gamma_2"] * h
    return ln(t, "norm")[prefix:][None]


def test_vit_generator_matches_a_numpy_forward_pass():
    model = make_vit_b16.build(size=64, depth=2, seed=3)
    x = np.random.default_rng(0).standard_normal((1, 3, 64, 64)).astype(np.float32)
    got = run(model, x)
    assert got.shape == (1, 16, 768)
    want = numpy_vit(model, x, depth=2, heads=12, patch=16, prefix=5)
    assert np.abs(got - want).max() < 1e-3
    # The output is not trivially constant across tokens (the test would pass on a broken
    # attention that returned the same row everywhere otherwise).
    assert np.std(got[0, :, 0]) > 0.1


def test_vit_generator_is_seeded_and_has_the_encoder_contract():
    a = make_vit_b16.build(size=32, depth=1, seed=1).SerializeToString()
    b = make_vit_b16.build(size=32, depth=1, seed=1).SerializeToString()
    c = make_vit_b16.build(size=32, depth=1, seed=2).SerializeToString()
    assert a == b
    assert a != c
    model = make_vit_b16.build(size=512, depth=1, seed=0)
    [inp], [out] = model.graph.input, model.graph.output
    assert (inp.name, [d.dim_value for d in inp.type.tensor_type.shape.dim]) == ("image", [1, 3, 512, 512])
    assert (out.name, [d.dim_value for d in out.type.tensor_type.shape.dim]) == ("patch_tokens", [1, 1024, 768])
    assert model.opset_import[0].version == 17


def test_manifest_digests_and_external_data(tmp_path):
    path = tmp_path / "enc.onnx"
    onnx.save_model(make_vit_b16.build(size=32, depth=1, seed=0), str(path))
    x = np.random.default_rng(1).standard_normal((1, 3, 32, 32)).astype(np.float32)
    before = run(path, x)

    files = export_common.finalize_onnx(path, force_external=True)
    assert [f.name for f in files] == ["enc.onnx.data"]
    assert path.stat().st_size < 100_000  # the weights moved out
    np.testing.assert_array_equal(run(path, x), before)

    manifest_path = export_common.write_manifest(
        path, kind="encoder", source="test", commit=None, opset=17,
        normalization="imagenet", input_size=[32, 32],
    )
    manifest = json.loads(manifest_path.read_text())
    assert manifest["format"] == "floorplan_localizer-model/1"
    assert manifest["external_data"][0]["file"] == "enc.onnx.data"
    assert manifest["external_data"][0]["sha256"] == export_common.sha256_file(files[0])
    assert export_common.check_manifest(path)["sha256"] == export_common.sha256_file(path)

    data = bytearray(files[0].read_bytes())
    data[100] ^= 0xFF
    files[0].write_bytes(bytes(data))
    with pytest.raises(export_common.ExportError, match="enc.onnx.data"):
        export_common.check_manifest(path)

    # Back to one file: the side file goes away and the manifest lists none.
    files[0].write_bytes(bytes(data))
    assert export_common.finalize_onnx(path) == []
    assert not (tmp_path / "enc.onnx.data").exists()


def test_manifest_rejects_unknown_kind_and_normalization(tmp_path):
    path = tmp_path / "m.onnx"
    path.write_bytes(b"x")
    with pytest.raises(export_common.ExportError):
        export_common.write_manifest(path, kind="dino", source="", commit=None, opset=17,
                                     normalization="imagenet", input_size=[1, 1])
    with pytest.raises(export_common.ExportError):
        export_common.write_manifest(path, kind="encoder", source="", commit=None, opset=17,
                                     normalization="zscore", input_size=[1, 1])


def test_bench_png_writer_round_trips(tmp_path):
    bench = load_script("bench_encoder", REPO / "scripts" / "bench_encoder.py")
    rgb = bench.picture(40, seed=5)
    rgb[3, 7] = [255, 0, 17]
    path = tmp_path / "p.png"
    bench.write_png(path, rgb)
    back = cv2.cvtColor(cv2.imread(str(path), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    np.testing.assert_array_equal(back, rgb)
