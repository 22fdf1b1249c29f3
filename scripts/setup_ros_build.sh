#!/usr/bin/env bash
# Adds the ROS 2 build tools (colcon, CMake, ament_cmake, the rosidl generators; pinned in
# tests/ros/requirements-build.txt, PyPI wheels) to .venv-ros, which scripts/setup_ros_python.sh
# creates with rclpy: the Python types that `colcon build` generates for this package are then
# compiled for the Python and rclpy that load them. Installs only when either requirements file
# changed since the last install. Needs the package registry, so run it outside the
# loopback-only namespace of scripts/test_dds.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup_ros_python.sh
req=tests/ros/requirements-build.txt
stamp=.venv-ros/.requirements-build.sha256
want=$(cat tests/ros/requirements.txt "$req" | sha256sum | cut -d' ' -f1)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  exit 0
fi
echo "adding the ROS 2 build tools of $req to .venv-ros" >&2
.venv-ros/bin/python -m pip install --quiet --disable-pip-version-check -r "$req"
echo "$want" > "$stamp"
