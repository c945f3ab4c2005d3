#!/usr/bin/env bash
# Builds the message packages in interfaces/ into a venv (its prefix: lib/, share/ and its
# site-packages), from their message definitions, as colcon would on a ROS install.
#
# Why: the PyPI ROS packages have no tf2_msgs, so rclpy cannot publish /tf; with this
# `kinematic_robot` and `mujoco_robot` publish /tf and /tf_static live.  The message definition
# is tf2_msgs/TFMessage's own, so its type hash is the same and a ROS install's tf2 reads it.
# Only the message is built (no FrameGraph service, no LookupTransform action).  On a ROS
# install the real tf2_msgs is there, and colcon, which looks for no package inside another,
# builds only whole_body_control (test_colcon_build_installs_executables_that_start).
#
# usage: interfaces/build.sh VENV
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="$(cd "${1:?usage: interfaces/build.sh VENV}" && pwd)"
for tool in cmake c++ cc; do
  command -v "$tool" > /dev/null || {
    echo "interfaces/build.sh: no $tool on PATH: install CMake and a C/C++ compiler" \
         "(Debian: apt install cmake g++) to build tf2_msgs for a live /tf" >&2
    exit 2
  }
done
"$venv/bin/python" -m pip install --quiet -r "$here/../requirements-interfaces.txt"
build="$venv/build/interfaces"
for pkg in tf2_msgs; do
  rm -rf "$build/$pkg"
  mkdir -p "$build"
  # The generators run in the venv's Python and load its ROS libraries.
  env PATH="$venv/bin:$PATH" LD_LIBRARY_PATH="$venv/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" \
      AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv" PYTHONPATH= \
      sh -c 'cmake -S "$1" -B "$2" -DCMAKE_INSTALL_PREFIX="$3" -DPython3_EXECUTABLE="$3/bin/python" \
               -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=Release > "$2.log" 2>&1 &&
             cmake --build "$2" >> "$2.log" 2>&1 && cmake --install "$2" >> "$2.log" 2>&1' \
      _ "$here/$pkg" "$build/$pkg" "$venv" || {
    echo "interfaces/build.sh: building $pkg failed; see $build/$pkg.log" >&2
    tail -20 "$build/$pkg.log" >&2
    exit 1
  }
done
"$venv/bin/python" -c "from tf2_msgs.msg import TFMessage" || {
  echo "interfaces/build.sh: tf2_msgs was built but does not import" >&2
  exit 1
}
