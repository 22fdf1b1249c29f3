"""Shared helpers of the export tools: ONNX writing (external data past 2 GB), the manifest of
docs/models.md, file digests, and the git commit of the model code.

Import-light on purpose: torch is imported only inside the functions that need it, so the
manifest helpers also work in an environment with onnx alone.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

MANIFEST_FORMAT = "floorplan_localizer-model/1"
KINDS = ("encoder", "pi3", "vggt", "geocalib")
NORMALIZATIONS = ("imagenet", "inside", "none")
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
# protobuf's hard limit on one serialized message; past it the weights go to a side file.
PROTOBUF_LIMIT = 2**31 - 1
# Margin under that limit: graph structure, names and shapes also take room.
EXTERNAL_DATA_THRESHOLD = 1_800_000_000


class ExportError(RuntimeError):
    """An export that cannot be made as asked (wrong inputs, unsupported model variant...)."""


def sha256_file(path: Path | str, chunk: int = 1 << 22) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while True:
            block = f.read(chunk)
            if not block:
                break
            h.update(block)
    return h.hexdigest()


def git_commit(path: Path | str | None) -> str | None:
    """The HEAD commit of the git checkout holding `path` (a file or folder), else None."""
    if path is None:
        return None
    p = Path(path).resolve()
    folder = p if p.is_dir() else p.parent
    try:
        out = subprocess.run(
            ["git", "-C", str(folder), "rev-parse", "HEAD"],
            check=True,
            capture_output=True,
            text=True,
        )
    except (OSError, subprocess.CalledProcessError):
        return None
    commit = out.stdout.strip()
    if not commit:
        return None
    dirty = subprocess.run(
        ["git", "-C", str(folder), "status", "--porcelain", "--untracked-files=no"],
        capture_output=True,
        text=True,
    )
    if dirty.returncode == 0 and dirty.stdout.strip():
        return commit + "-dirty"
    return commit


def package_version(name: str) -> str | None:
    try:
        from importlib.metadata import version

        return version(name)
    except Exception:  # noqa: BLE001 - any lookup failure means "unknown"
        return None


def external_data_files(onnx_path: Path) -> list[Path]:
    """Side files that `onnx_path` references for its tensors (external data), in first-use order."""
    import onnx

    model = onnx.load(str(onnx_path), load_external_data=False)
    seen: list[str] = []
    tensors = list(model.graph.initializer)
    for node in _all_nodes(model.graph):
        for attr in node.attribute:
            if attr.HasField("t"):
                tensors.append(attr.t)
            tensors.extend(attr.tensors)
    for t in tensors:
        if t.data_location == onnx.TensorProto.EXTERNAL:
            for entry in t.external_data:
                if entry.key == "location" and entry.value not in seen:
                    seen.append(entry.value)
    return [onnx_path.parent / name for name in seen]


def _all_nodes(graph) -> Iterable[Any]:
    for node in graph.node:
        yield node
        for attr in node.attribute:
            if attr.HasField("g"):
                yield from _all_nodes(attr.g)
            for g in attr.graphs:
                yield from _all_nodes(g)


def finalize_onnx(
    path: Path,
    force_external: bool = False,
    io_dims: Mapping[str, Sequence[int | str]] | None = None,
) -> list[Path]:
    """Re-save an exported model as one file, or as `path` + `path.data` when the tensors do not
    fit in one protobuf message (> 2 GB) or when asked. Removes other side files the exporter
    left. `io_dims` overwrites the declared shapes of graph inputs/outputs (int = fixed size,
    str = named dynamic axis), e.g. to name a size the exporter left anonymous. Runs the ONNX
    checker. Returns the external data files (possibly empty)."""
    import onnx

    path = Path(path)
    before = external_data_files(path)
    model = onnx.load(str(path), load_external_data=True)
    for vi in list(model.graph.input) + list(model.graph.output):
        if io_dims and vi.name in io_dims:
            dims = vi.type.tensor_type.shape.dim
            want = list(io_dims[vi.name])
            if len(dims) != len(want):
                raise ExportError(f"{vi.name}: rank {len(dims)} != {len(want)}")
            for d, w in zip(dims, want):
                if isinstance(w, str):
                    d.ClearField("dim_value")
                    d.dim_param = w
                else:
                    d.ClearField("dim_param")
                    d.dim_value = int(w)
    total = sum(t.ByteSize() for t in model.graph.initializer)
    data_name = path.name + ".data"
    external = force_external or total > EXTERNAL_DATA_THRESHOLD
    # Everything is in memory now: remove the old side files first (onnx appends to an
    # existing data file instead of replacing it).
    for old in before + [path.with_name(data_name)]:
        if old.exists():
            old.unlink()
    tmp = path.with_name(path.name + ".tmp")
    if external:
        onnx.save_model(
            model,
            str(tmp),
            save_as_external_data=True,
            all_tensors_to_one_file=True,
            location=data_name,
            size_threshold=1024,
        )
    else:
        onnx.save_model(model, str(tmp))
    os.replace(tmp, path)
    onnx.checker.check_model(str(path))
    return external_data_files(path)


def write_manifest(
    onnx_path: Path,
    *,
    kind: str,
    source: str,
    commit: str | None,
    opset: int,
    normalization: str,
    input_size: Sequence[int],
    notes: str = "",
    fixture: bool = False,
) -> Path:
    """Writes `X.onnx.manifest.json` beside `X.onnx` (format of docs/models.md)."""
    if kind not in KINDS:
        raise ExportError(f"kind {kind!r} is not one of {KINDS}")
    if normalization not in NORMALIZATIONS:
        raise ExportError(f"normalization {normalization!r} is not one of {NORMALIZATIONS}")
    onnx_path = Path(onnx_path)
    manifest = {
        "format": MANIFEST_FORMAT,
        "kind": kind,
        "source": source,
        "commit": commit or "unknown",
        "opset": int(opset),
        "normalization": normalization,
        "input_size": [int(v) for v in input_size],
        "sha256": sha256_file(onnx_path),
        "external_data": [
            {"file": f.name, "sha256": sha256_file(f)} for f in external_data_files(onnx_path)
        ],
        "fixture": bool(fixture),
        "notes": notes,
    }
    out = onnx_path.with_name(onnx_path.name + ".manifest.json")
    out.write_text(json.dumps(manifest, indent=2) + "\n")
    return out


def check_manifest(onnx_path: Path) -> dict:
    """Reads the manifest beside `onnx_path` and checks its digests; returns it. Raises
    ExportError on a mismatch (what the node does at load)."""
    onnx_path = Path(onnx_path)
    mpath = onnx_path.with_name(onnx_path.name + ".manifest.json")
    manifest = json.loads(mpath.read_text())
    if manifest.get("format") != MANIFEST_FORMAT:
        raise ExportError(f"{mpath}: format {manifest.get('format')!r} != {MANIFEST_FORMAT!r}")
    if sha256_file(onnx_path) != manifest["sha256"]:
        raise ExportError(f"{onnx_path}: sha256 differs from the manifest")
    for entry in manifest.get("external_data", []):
        f = onnx_path.parent / entry["file"]
        if sha256_file(f) != entry["sha256"]:
            raise ExportError(f"{f}: sha256 differs from the manifest")
    return manifest


def torch_onnx_export(
    module,
    args: tuple,
    path: Path,
    *,
    input_names: Sequence[str],
    output_names: Sequence[str],
    dynamic_axes: Mapping[str, Mapping[int, str]] | None,
    opset: int,
    exporter: str = "torchscript",
) -> None:
    """torch.onnx.export with the TorchScript (tracing) exporter by default: it handles the
    data-dependent shapes of these models (RoPE tables, head reshapes) by tracing one
    resolution. `exporter="dynamo"` uses torch.export instead (needs onnxscript)."""
    import torch

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    kwargs: dict[str, Any] = dict(
        input_names=list(input_names),
        output_names=list(output_names),
        opset_version=opset,
    )
    if exporter == "torchscript":
        kwargs["dynamo"] = False
        kwargs["dynamic_axes"] = dict(dynamic_axes or {})
        kwargs["do_constant_folding"] = True
    elif exporter == "dynamo":
        kwargs["dynamo"] = True
        kwargs["external_data"] = True
        if dynamic_axes:
            kwargs["dynamic_axes"] = dict(dynamic_axes)
    else:
        raise ExportError(f"unknown exporter {exporter!r} (torchscript | dynamo)")
    import warnings

    with torch.no_grad(), warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        warnings.filterwarnings("ignore", category=torch.jit.TracerWarning)
        out = torch.onnx.export(module, args, str(path), **kwargs)
    if out is not None and hasattr(out, "save") and not path.exists():
        out.save(str(path), external_data=True)


def ort_session(path: Path, threads: int = 2):
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    opts.intra_op_num_threads = threads
    opts.inter_op_num_threads = 1
    return ort.InferenceSession(str(path), sess_options=opts, providers=["CPUExecutionProvider"])


def print_io(path: Path) -> None:
    import onnx

    model = onnx.load(str(path), load_external_data=False)

    def dims(vi) -> str:
        out = []
        for d in vi.type.tensor_type.shape.dim:
            out.append(d.dim_param if d.dim_param else str(d.dim_value))
        return "[" + ", ".join(out) + "]"

    for vi in model.graph.input:
        print(f"  input  {vi.name} {dims(vi)}")
    for vi in model.graph.output:
        print(f"  output {vi.name} {dims(vi)}")


def eprint(*a: Any) -> None:
    print(*a, file=sys.stderr)
