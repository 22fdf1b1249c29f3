#!/usr/bin/env bash
# Builds this repository as the ROS 2 package floorplan_localizer with colcon, the way a ROS
# user does: a workspace whose src/ holds the repository (here a symbolic link), `colcon build`
# in it. Prints the install prefix (source PREFIX/setup.bash to use it).
#   scripts/build_ros_package.sh [WORKSPACE]   (default target/ros_ws; build/ install/ log/ in it)
# FPL_CARGO_PROFILE (default release) is the cargo profile of the node; the crate builds in the
# repository's target/ like `cargo build`, so a profile cargo already built is not rebuilt
# (scripts/test_dds.sh uses `test`, the profile of the tests' own build). The workspace is kept:
# a second run rebuilds only what changed. The tools come from .venv-ros
# (scripts/setup_ros_build.sh); needs the package registry only if cargo must fetch crates.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
ws=${1:-target/ros_ws}
venv=$repo/.venv-ros
scripts/setup_ros_build.sh
mkdir -p "$ws/src"
ln -sfn "$repo" "$ws/src/floorplan_localizer"
ws=$(cd "$ws" && pwd)
export PATH="$venv/bin:$PATH" AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv"
unset COLCON_PREFIX_PATH
packages=$(cd "$ws" && colcon list --names-only)
if [ "$packages" != "floorplan_localizer" ]; then
  echo "error: colcon finds [$packages] in $ws/src, expected exactly floorplan_localizer" >&2
  exit 1
fi
start=$(date +%s)
(cd "$ws" && colcon build --event-handlers console_cohesion+ \
    --cmake-args -G Ninja -DFPL_CARGO_PROFILE="${FPL_CARGO_PROFILE:-release}" >&2)
echo "colcon build: $(( $(date +%s) - start )) s (cargo profile ${FPL_CARGO_PROFILE:-release})" >&2
echo "$ws/install"
