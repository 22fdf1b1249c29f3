"""Fixtures for the interoperability tests against real ROS 2 Jazzy (rclpy on Fast DDS) and
Cyclone DDS peers.

Safety (method.md §5): every test that opens a DDS participant runs inside a network namespace that
holds only `lo` (scripts/test_dds.sh enters one with `unshare -n`); `loopback_only` refuses to
start a participant anywhere else. The DDS environment (loopback discovery for Fast DDS and
Cyclone, a test domain id) is set here, before rclpy or cyclonedds load.

The node under test is `target/debug/floorplan_localizer` (`FPL_BIN` overrides); each node is
started by `start_node`, logs to a file under the test's tmp dir, and is ended by its pid
(SIGINT, then SIGKILL after 5 s) when the test ends.
"""

from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "python"))  # sim_bag: the shared numpy scene
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from dds_env import DDS_ENV  # noqa: E402

os.environ.update(DDS_ENV)


def interfaces() -> list[str]:
    """This process's network interfaces (/proc/net/dev is per network namespace; /sys/class/net
    is not: it shows the namespace that mounted sysfs)."""
    lines = pathlib.Path("/proc/net/dev").read_text().splitlines()[2:]
    return sorted(line.split(":", 1)[0].strip() for line in lines)


def in_loopback_namespace() -> bool:
    return interfaces() == ["lo"]


@pytest.fixture(scope="session")
def loopback_only():
    """Fails (never skips) DDS tests outside a loopback-only network namespace."""
    if not in_loopback_namespace():
        pytest.fail(
            f"network interfaces {interfaces()}: DDS tests run only in a namespace with just "
            "`lo`; use scripts/test_dds.sh", pytrace=False)


def binary_path() -> pathlib.Path:
    env = os.environ.get("FPL_BIN")
    if env:
        return pathlib.Path(env)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "debug" / "floorplan_localizer"


class NodeProcess:
    """A running node: its pid, its log, and a clean stop."""

    def __init__(self, args: list[str], log_path: pathlib.Path, env: dict[str, str]):
        self.args = args
        self.log_path = log_path
        self._log = open(log_path, "w")
        self.proc = subprocess.Popen(args, stdout=self._log, stderr=subprocess.STDOUT, env=env)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def log(self) -> str:
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors="replace")

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, timeout_s: float = 5.0) -> int:
        if self.alive():
            os.kill(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                os.kill(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        self._log.close()
        return self.proc.returncode


def _node_starter(folder: pathlib.Path):
    binary = binary_path()
    if not binary.exists():
        pytest.fail(f"{binary} does not exist: run `cargo build` first (scripts/test.sh does)")
    started: list[NodeProcess] = []

    def start(*ros_args, env: dict[str, str] | None = None) -> NodeProcess:
        full_env = {**os.environ, **DDS_ENV, "RUST_BACKTRACE": "1", **(env or {})}
        args = [str(binary), "--ros-args", *map(str, ros_args)]
        node = NodeProcess(args, folder / f"node{len(started)}.log", full_env)
        started.append(node)
        return node

    def stop_all() -> None:
        for node in started:
            code = node.stop()
            print(f"--- {' '.join(node.args)} (exit {code}) ---\n{node.log()[-4000:]}")

    return start, stop_all


@pytest.fixture
def start_node(loopback_only, tmp_path):
    """`start_node(*ros_args, env=None)` starts the node with `--ros-args ...`; every node
    started is stopped by its pid when the test ends."""
    start, stop_all = _node_starter(tmp_path)
    yield start
    stop_all()


@pytest.fixture(scope="module")
def start_node_module(loopback_only, tmp_path_factory):
    """`start_node` for module-scoped fixtures (one node run shared by a module's tests)."""
    start, stop_all = _node_starter(tmp_path_factory.mktemp("nodes"))
    yield start
    stop_all()


def wait_until(predicate, timeout_s: float, spin=None, step_s: float = 0.05) -> bool:
    """Polls `predicate` (calling `spin()` between polls) until true or the time is up."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if spin is not None:
            spin()
        else:
            time.sleep(step_s)
        if predicate():
            return True
    return predicate()
