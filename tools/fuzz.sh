#!/usr/bin/env bash
# libFuzzer targets for the parsers that take outside bytes (tools/fuzz/*_fuzz.cpp), built with
# Debian's clang (ASan + UBSan) into $FUZZ_DIR (build-fuzz) and run for FUZZ_SECONDS each (60),
# seeded from the shared data and the tests. Prints, per target: executions, coverage (libFuzzer's
# "cov" edges and "ft" features) and whether it crashed; a crash leaves its input in
# $FUZZ_DIR/crashes/<target>/ (make it a regression test). Exit 1 when any target crashed.
#   tools/fuzz.sh [TARGET...]       targets: pcd serial_line (default: all)
set -euo pipefail
cd "$(dirname "$0")/.."
FUZZ_DIR="${FUZZ_DIR:-build-fuzz}"
FUZZ_SECONDS="${FUZZ_SECONDS:-60}"
DATA="${PROXFUSION_SHARED_DATA:-../shared/data}"

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
if ! command -v clang++-14 >/dev/null 2>&1 || ! ls /usr/lib/llvm-14/lib/clang/14*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
  echo "fuzz: installing clang-14 and libclang-rt-14-dev"
  $SUDO apt-get update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends clang-14 libclang-rt-14-dev
fi

CXX=clang++-14
FLAGS=(-std=c++17 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
       -I common/include -I services/perception/core/include -I services/finger_sensing/core/include
       -isystem /usr/include/eigen3)
mkdir -p "$FUZZ_DIR"

build() {
  local target=$1
  case "$target" in
    pcd)
      $CXX "${FLAGS[@]}" -isystem /usr/include/pcl-1.13 tools/fuzz/pcd_fuzz.cpp common/src/pcd_header.cpp \
        services/perception/core/src/pcd_io.cpp -lpcl_io -lpcl_common -o "$FUZZ_DIR/pcd_fuzz"
      mkdir -p "$FUZZ_DIR/seeds/pcd"
      cp "$DATA"/pcl/*.pcd "$FUZZ_DIR/seeds/pcd/" 2>/dev/null || true
      # Small clouds of every encoding, so that mutations reach the data checks.
      local header="VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\n"
      printf "${header}DATA ascii\n0 0 1 255\n0.1 0 1 0\n" > "$FUZZ_DIR/seeds/pcd/ascii.pcd"
      { printf "${header}DATA binary\n"; head -c 32 /dev/zero; } > "$FUZZ_DIR/seeds/pcd/binary.pcd"
      ;;
    serial_line)
      $CXX "${FLAGS[@]}" tools/fuzz/serial_line_fuzz.cpp services/finger_sensing/core/src/serial_link.cpp services/finger_sensing/core/src/link.cpp \
        common/src/log.cpp common/src/diagnostics.cpp common/src/executor.cpp -lpthread -o "$FUZZ_DIR/serial_line_fuzz"
      mkdir -p "$FUZZ_DIR/seeds/serial_line"
      printf '# finger board v2\r\n17 41000 40990 100 200 300 400 500 600 700 800 900 1000 1100 1200 1300 1400\r\n' \
        > "$FUZZ_DIR/seeds/serial_line/frames.txt"
      printf '4294967295,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,65535\n\n1 2 3\n' > "$FUZZ_DIR/seeds/serial_line/edges.txt"
      ;;
    *) echo "fuzz: unknown target '$target' (pcd, serial_line)" >&2; exit 2 ;;
  esac
}

targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then targets=(pcd serial_line); fi
failed=0
for target in "${targets[@]}"; do
  echo "fuzz: building $target"
  build "$target"
  corpus="$FUZZ_DIR/corpus/$target"
  crashes="$FUZZ_DIR/crashes/$target"
  mkdir -p "$corpus" "$crashes"
  log="$FUZZ_DIR/$target.log"
  status=0
  "$FUZZ_DIR/${target}_fuzz" "$corpus" "$FUZZ_DIR/seeds/$target" -max_total_time="$FUZZ_SECONDS" \
    -print_final_stats=1 -artifact_prefix="$crashes/" -rss_limit_mb=2048 -max_len=65536 >"$log" 2>&1 || status=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -oE 'cov: [0-9]+ ft: [0-9]+' "$log" | tail -1 || echo "cov: ?")
  found=$(ls "$crashes" | wc -l)
  echo "fuzz: $target: $execs executions in ${FUZZ_SECONDS} s, $cov, exit $status, $found crash input(s) in $crashes (log $log)"
  if [ "$status" -ne 0 ] || [ "$found" -ne 0 ]; then failed=1; fi
done
exit $failed
