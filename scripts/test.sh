#!/usr/bin/env bash
# Every check CI runs, in order: formatting, lints, Rust tests (unit, integration, doc), then
# the parity tests that compare the binary against independent numpy / OpenCV references.
# Fails on the first failing step.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*" >&2; }

step "python references (.venv)"
scripts/setup_python.sh

step "ONNX Runtime for the learned backends' tests (.onnxruntime/, from the PyPI wheel)"
scripts/setup_onnxruntime.sh

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy --workspace --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

step "cargo test --workspace (every crate's unit tests, the integration tests, doc tests)"
cargo test --workspace

step "DDS tests in a loopback-only network namespace (scripts/test_dds.sh)"
scripts/test_dds.sh

step "parity tests against numpy / OpenCV (tests/python)"
# The test profile (optimised, see Cargo.toml) shares its build with `cargo test` above.
cargo build --profile test --bins --examples
.venv/bin/python -m pytest -q tests/python
