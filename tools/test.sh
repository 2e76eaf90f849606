#!/usr/bin/env bash
# The test command of the README's quick start: installs what is needed, builds, and runs every
# test through ctest (unit, contract and integration tests; integration tests start the real
# services over loopback DDS).
set -euo pipefail
cd "$(dirname "$0")/.."
./tools/setup.sh
./tools/build.sh
BUILD_DIR="${BUILD_DIR:-build}"
ctest --test-dir "$BUILD_DIR" --output-on-failure --timeout 600 "$@"
