#!/usr/bin/env bash
# The main job of the README's quick start: installs what is needed, builds, and runs the whole
# system on the simulated robot with proxfusion-launch, which prints the experiment tables and
# writes them to ./reports/. Extra arguments go to the launcher (e.g. --domain 7).
set -euo pipefail
cd "$(dirname "$0")/.."
./tools/setup.sh
./tools/build.sh
BUILD_DIR="${BUILD_DIR:-build}"
exec "$BUILD_DIR/bin/proxfusion-launch" deploy/launch/demo.textproto "$@"
