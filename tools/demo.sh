#!/usr/bin/env bash
# The main job of the README's quick start: installs what is needed, builds, and runs the whole
# system on the simulated robot with proxfusion-launch: Table I (scene calibration), then Table II
# (handle search) with the merged 360-degree cloud; the coordinator prints the tables and writes
# them to ./reports/. Interrupted (Ctrl-C) and run again, it resumes where it was.
#   --trials N          Table II trials per seed (default 32, deploy/config/coordinator.textproto)
#   --handle-seeds L    Table II seeds, comma-separated (default 1), e.g. --handle-seeds 1,2,3
#   --handle-scene S    Table II's scene (default mug; mug_dark: the dark mug)
#   --table2-only       skip Table I (each Table II seed still calibrates on the cubes first)
#   --finger-calibration FILE   the finger sensors' Equation 1 constants (default: the shipped
#                       deploy/config/finger_calibration.textproto, fitted on reflectivity 1)
# Other arguments go to the launcher (e.g. --domain 7).
set -euo pipefail
cd "$(dirname "$0")/.."
launcher_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --trials)
      [ $# -ge 2 ] || { echo "demo: --trials needs a number" >&2; exit 2; }
      export PROXFUSION_HANDLE_TRIALS="$2"; shift 2 ;;
    --handle-seeds)
      [ $# -ge 2 ] || { echo "demo: --handle-seeds needs a list such as 1,2,3" >&2; exit 2; }
      export PROXFUSION_HANDLE_SEEDS="$2"; shift 2 ;;
    --handle-scene)
      [ $# -ge 2 ] || { echo "demo: --handle-scene needs a scene name" >&2; exit 2; }
      export PROXFUSION_HANDLE_SCENE="$2"; shift 2 ;;
    --table2-only) export PROXFUSION_TABLE1=off; shift ;;
    --finger-calibration)
      [ $# -ge 2 ] && [ -f "$2" ] || { echo "demo: --finger-calibration needs a calibration file" >&2; exit 2; }
      export PROXFUSION_FINGER_CALIBRATION="$(realpath "$2")"; shift 2 ;;
    *) launcher_args+=("$1"); shift ;;
  esac
done
./tools/setup.sh
./tools/build.sh
BUILD_DIR="${BUILD_DIR:-build}"
exec "$BUILD_DIR/bin/proxfusion-launch" deploy/launch/demo.textproto "${launcher_args[@]}"
