#!/usr/bin/env bash
# Fills .onnxruntime/ (repository root) with the ONNX Runtime shared library taken from the
# PyPI wheel, for the `ort` crate's load-dynamic mode:
#   .onnxruntime/libonnxruntime.so.<version>     (from onnxruntime/capi/ in the wheel)
#   .onnxruntime/libonnxruntime.so -> libonnxruntime.so.<version>
#   .onnxruntime/libonnxruntime_providers_*.so   (shared; with --gpu also cuda, tensorrt)
#
# Usage: scripts/setup_onnxruntime.sh [--gpu] [--version V] [--dest DIR] [--force]
#   --gpu       take `onnxruntime-gpu` instead of `onnxruntime` (CUDA execution provider)
#   --version   wheel version (default 1.32.0, the version the crate's `api-24` feature expects)
#   --dest      target folder (default <repo>/.onnxruntime)
#   --force     download and extract again even when the stamp says it is done
# Environment:
#   PYTHON            python with pip (default: <repo>/.venv/bin/python, python3)
#   ORT_WHEEL_CACHE   where wheels are downloaded (default ~/.cache/floorplan_localizer/wheels)
#
# Idempotent: a stamp file records the package and version; a rerun with the same arguments
# only prints where the library is. Prints the line `ORT_DYLIB_PATH=...` at the end.
set -euo pipefail

repo=$(cd "$(dirname "$0")/.." && pwd)
version=1.32.0
package=onnxruntime
dest="$repo/.onnxruntime"
force=0
while [ $# -gt 0 ]; do
  case "$1" in
    --gpu) package=onnxruntime-gpu ;;
    --version) version=${2:?--version needs a value}; shift ;;
    --version=*) version=${1#--version=} ;;
    --dest) dest=${2:?--dest needs a value}; shift ;;
    --dest=*) dest=${1#--dest=} ;;
    --force) force=1 ;;
    -h|--help) sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "setup_onnxruntime.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done

mkdir -p "$dest"
dest=$(cd "$dest" && pwd)
lib="$dest/libonnxruntime.so.$version"
stamp="$dest/.stamp"
want="$package==$version"

report() {
  echo "ONNX Runtime $version ($package) in $dest"
  for f in "$dest"/libonnxruntime*.so*; do
    [ -e "$f" ] && echo "  $(basename "$f")"
  done
  if [ -f "$dest/libonnxruntime_providers_cuda.so" ] && command -v ldd >/dev/null 2>&1; then
    missing=$(ldd "$dest/libonnxruntime_providers_cuda.so" 2>/dev/null | awk '/not found/ {print $1}' | sort -u | tr '\n' ' ')
    if [ -n "$missing" ]; then
      echo "  note: the CUDA provider needs libraries not on the loader path: $missing"
      echo "        (CUDA runtime/cuBLAS/cuFFT/cuDNN; e.g. the nvidia-* PyPI wheels, added to LD_LIBRARY_PATH)"
    fi
  fi
  echo "ORT_DYLIB_PATH=$dest/libonnxruntime.so"
}

if [ "$force" = 0 ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && [ -f "$lib" ] \
   && [ -L "$dest/libonnxruntime.so" ]; then
  report
  exit 0
fi

pick_python() {
  for p in "${PYTHON:-}" "$repo/.venv/bin/python" python3; do
    [ -n "$p" ] || continue
    if command -v "$p" >/dev/null 2>&1 && "$p" -m pip --version >/dev/null 2>&1; then
      echo "$p"
      return 0
    fi
  done
  return 1
}
py=$(pick_python) || { echo "setup_onnxruntime.sh: no python with pip found (set PYTHON=...)" >&2; exit 1; }

cache=${ORT_WHEEL_CACHE:-$HOME/.cache/floorplan_localizer/wheels}
mkdir -p "$cache"
wheel_glob="${package//-/_}-$version-*.whl"
find_wheel() { find "$cache" -maxdepth 1 -name "$wheel_glob" | sort | head -n 1; }
wheel=$(find_wheel)
if [ -z "$wheel" ]; then
  echo "downloading $want into $cache" >&2
  # The shared library does not depend on the Python version; when no wheel matches this
  # interpreter, ask for the CPython 3.11 manylinux wheel of this machine's architecture.
  if ! "$py" -m pip download --quiet --no-deps --only-binary=:all: -d "$cache" "$want"; then
    arch=$(uname -m)
    echo "retrying with --python-version 3.11 --platform manylinux_2_28_$arch" >&2
    "$py" -m pip download --quiet --no-deps --only-binary=:all: --python-version 3.11 \
      --platform "manylinux_2_28_$arch" --platform "manylinux_2_27_$arch" -d "$cache" "$want"
  fi
  wheel=$(find_wheel)
fi
[ -n "$wheel" ] || { echo "setup_onnxruntime.sh: no wheel $wheel_glob in $cache after download" >&2; exit 1; }

# A previous install of another package or version is replaced entirely.
rm -f "$dest"/libonnxruntime*.so* "$stamp"
"$py" - "$wheel" "$dest" <<'EOF'
import fnmatch
import os
import shutil
import sys
import zipfile

wheel, dest = sys.argv[1], sys.argv[2]
count = 0
with zipfile.ZipFile(wheel) as z:
    for name in z.namelist():
        if not fnmatch.fnmatch(name, "onnxruntime/capi/libonnxruntime*.so*"):
            continue
        target = os.path.join(dest, os.path.basename(name))
        with z.open(name) as src, open(target, "wb") as out:
            shutil.copyfileobj(src, out)
        os.chmod(target, 0o755)
        count += 1
if count == 0:
    sys.exit(f"no onnxruntime/capi/libonnxruntime*.so* in {wheel}")
EOF
[ -f "$lib" ] || { echo "setup_onnxruntime.sh: $wheel has no libonnxruntime.so.$version" >&2; exit 1; }
ln -sf "libonnxruntime.so.$version" "$dest/libonnxruntime.so"
echo "$want" > "$stamp"
report
