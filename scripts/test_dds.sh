#!/usr/bin/env bash
# The tests that open DDS participants (the live node against real ROS 2 Jazzy rclpy and
# Cyclone DDS peers, tests/ros), run only inside a private network namespace that holds just
# `lo` (SPEC 5: no DDS traffic may leave this machine's loopback). Needs root for `unshare -n`.
# Builds and installs first (cargo and pip need the registries), then enters the namespace.
# Multicast is enabled on that namespace's `lo` only, so SPDP multicast stays on loopback too.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*" >&2; }

# in_namespace CMD: runs CMD with sh inside a new loopback-only network namespace.
in_namespace() {
  unshare -n sh -c 'set -e; ip link set lo up; ip link set lo multicast on;
    ip route add 224.0.0.0/4 dev lo; exec "$@"' sh "$@"
}

step "ROS 2 peers (.venv-ros)"
scripts/setup_ros_python.sh

step "build the node (target/debug/floorplan_localizer)"
cargo build --profile test --bins

step "interoperability with rclpy (Fast DDS) and Cyclone DDS, loopback-only namespace (tests/ros)"
in_namespace .venv-ros/bin/python -m pytest -q tests/ros
