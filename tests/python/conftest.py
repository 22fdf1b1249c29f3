"""Shared fixtures for the parity tests against independent references (numpy, OpenCV).

The tests run the real `floorplan_localizer` binary. `FPL_BIN` names it; by default the
debug build under `target/` is used (`scripts/test.sh` builds it first).
"""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def binary_path() -> pathlib.Path:
    env = os.environ.get("FPL_BIN")
    if env:
        return pathlib.Path(env)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "debug" / "floorplan_localizer"


@pytest.fixture(scope="session")
def fpl_bin() -> pathlib.Path:
    path = binary_path()
    if not path.exists():
        pytest.fail(f"{path} does not exist: run `cargo build` first (scripts/test.sh does)")
    return path


def _runner(fpl_bin: pathlib.Path):
    def run(*args, check=True):
        proc = subprocess.run(
            [str(fpl_bin), *map(str, args)], capture_output=True, text=True, timeout=300
        )
        if check and proc.returncode != 0:
            raise AssertionError(
                f"floorplan_localizer {' '.join(map(str, args))} failed "
                f"({proc.returncode}):\n{proc.stderr}"
            )
        return proc

    return run


@pytest.fixture
def run_fpl(fpl_bin):
    """Runs the binary with arguments; returns the CompletedProcess (text mode)."""
    return _runner(fpl_bin)


@pytest.fixture(scope="session")
def run_fpl_shared(fpl_bin):
    """`run_fpl` for module- and session-scoped fixtures (one replay shared by many tests)."""
    return _runner(fpl_bin)
