#!/usr/bin/env bash
# The main job of the README's quick start: installs what is needed, builds, and runs the whole
# system on the simulated robot with proxfusion-launch: Table I (scene calibration), then Table II
# (handle search) with the merged 360-degree cloud, then the occluded search (objects in a
# basket, Fig. 7); the coordinator prints the tables and writes them to ./reports/. Interrupted
# (Ctrl-C) and run again, it resumes where it was.
#   --trials N          Table II trials per seed (default 32, deploy/config/coordinator.textproto)
#   --handle-seeds L    Table II seeds, comma-separated (default 1), e.g. --handle-seeds 1,2,3
#   --handle-scene S    Table II's scene (default mug; mug_dark: the dark mug)
#   --table2-only       only Table II (each Table II seed still calibrates on the cubes first)
#   --occluded-only     only the occluded search (it calibrates on the cubes once first)
#   --occluded-seeds L  the occluded search's seeds for every one of its scenes: numbers and
#                       ranges, e.g. 1-20 or 1,2,5-7 (default: the config's, a few per scene)
#   --occluded-scenes L only these occluded scenes, e.g. basket,basket_empty (default: the
#                       config's: basket, basket_empty, basket_two, basket_soup_can, basket_on_table)
#   --no-occluded       skip the occluded search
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
    --table2-only) export PROXFUSION_TABLE1=off PROXFUSION_OCCLUDED=off; shift ;;
    --occluded-only) export PROXFUSION_TABLE1=off PROXFUSION_TABLE2=off PROXFUSION_OCCLUDED=on; shift ;;
    --occluded-seeds)
      [ $# -ge 2 ] || { echo "demo: --occluded-seeds needs a list such as 1-20 or 1,2,3" >&2; exit 2; }
      export PROXFUSION_OCCLUDED_SEEDS="$2"; shift 2 ;;
    --occluded-scenes)
      [ $# -ge 2 ] || { echo "demo: --occluded-scenes needs a list such as basket,basket_empty" >&2; exit 2; }
      export PROXFUSION_OCCLUDED_SCENES="$2"; shift 2 ;;
    --no-occluded) export PROXFUSION_OCCLUDED=off; shift ;;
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
