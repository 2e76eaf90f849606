#!/usr/bin/env bash
# libFuzzer targets for the parsers that take outside bytes (tools/fuzz/*_fuzz.cpp), built with
# Debian's clang (ASan + UBSan, the project's libraries instrumented for coverage) in a CMake
# build of their own, $FUZZ_DIR (build-fuzz), and run for FUZZ_SECONDS each (60), seeded from the
# shared data, the shipped files and samples the project's own code makes. Prints, per target:
# executions, coverage (libFuzzer's "cov" edges and "ft" features) and whether it crashed; a
# crash leaves its input in $FUZZ_DIR/crashes/<target>/ (make it a regression test). Exit 1 when
# any target crashed.
#   tools/fuzz.sh [TARGET...]          build, seed and run (default: all targets)
#   tools/fuzz.sh --smoke [TARGET...]  no build: run the built targets FUZZ_SECONDS (5) over their
#                                      seeds only; exit 77 (skipped) when $FUZZ_DIR holds no fuzz
#                                      build. (The `fuzz` ctests need no clang: they run each
#                                      target's corpus in the ordinary build, tools/fuzz/CMakeLists.txt.)
#   tools/fuzz.sh --build-only [TARGET...]
# Targets: pcd serial_line config scene cdr replay.
set -euo pipefail
cd "$(dirname "$0")/.."
ALL_TARGETS=(pcd serial_line config scene cdr replay)
FUZZ_DIR="${FUZZ_DIR:-build-fuzz}"
DATA="${PROXFUSION_SHARED_DATA:-$(cd .. && pwd)/shared/data}"

mode=run
case "${1:-}" in
  --smoke) mode=smoke; shift ;;
  --build-only) mode=build; shift ;;
esac
if [ "$mode" = smoke ]; then FUZZ_SECONDS="${FUZZ_SECONDS:-5}"; else FUZZ_SECONDS="${FUZZ_SECONDS:-60}"; fi
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then targets=("${ALL_TARGETS[@]}"); fi
for target in "${targets[@]}"; do
  case " ${ALL_TARGETS[*]} " in
    *" $target "*) ;;
    *) echo "fuzz: unknown target '$target' (${ALL_TARGETS[*]})" >&2; exit 2 ;;
  esac
done

if [ "$mode" = smoke ]; then
  for target in "${targets[@]}"; do
    if [ ! -x "$FUZZ_DIR/bin/${target}_fuzz" ] || [ ! -d "$FUZZ_DIR/seeds/$target" ]; then
      echo "fuzz: skipped: no fuzz build of $target in $FUZZ_DIR (tools/fuzz.sh --build-only makes one)"
      exit 77
    fi
  done
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  if ! command -v clang++-14 >/dev/null 2>&1 || ! ls /usr/lib/llvm-14/lib/clang/14*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
    echo "fuzz: installing clang-14 and libclang-rt-14-dev"
    $SUDO apt-get update
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends clang-14 libclang-rt-14-dev
  fi
  if [ ! -f "$FUZZ_DIR/CMakeCache.txt" ]; then
    generator=()
    if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
    # Debug: assertions (the project's and Eigen's) stay on; -O1 keeps it fast enough.
    cmake -S . -B "$FUZZ_DIR" "${generator[@]}" -DCMAKE_BUILD_TYPE=Debug \
      -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
      "-DCMAKE_C_FLAGS=-O1 -fno-omit-frame-pointer -fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined" \
      "-DCMAKE_CXX_FLAGS=-O1 -fno-omit-frame-pointer -fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined" \
      -DPROXFUSION_BUILD_FUZZERS=ON -DPROXFUSION_BUILD_TESTS=OFF -DPROXFUSION_BUILD_BENCHMARKS=OFF \
      "-DPROXFUSION_SHARED_DATA_DIR=$DATA" >"$FUZZ_DIR.configure.log" 2>&1 ||
      { cat "$FUZZ_DIR.configure.log"; exit 1; }
  fi
  echo "fuzz: building ${targets[*]} in $FUZZ_DIR"
  cmake --build "$FUZZ_DIR" --parallel "$(nproc)" --target $(printf '%s_fuzz ' "${targets[@]}")

  # Seeds: the shared data, the shipped files, and samples the targets make with the project's code.
  for target in "${targets[@]}"; do
    seeds="$FUZZ_DIR/seeds/$target"
    rm -rf "$seeds"
    mkdir -p "$seeds"
    case "$target" in
      pcd)
        # The committed corpus (small clouds of every encoding, so that mutations reach the data
        # checks, and the inputs of the crashes found) and the shared data's clouds.
        cp tools/fuzz/corpus/pcd/* "$seeds/"
        cp "$DATA"/pcl/*.pcd "$seeds/" 2>/dev/null || true
        ;;
      serial_line)
        cp tools/fuzz/corpus/serial_line/* "$seeds/"
        ;;
      config)
        cp deploy/config/*.textproto deploy/launch/*.textproto "$seeds/"
        # One with an override file after the "#---" line (see config_fuzz.cpp).
        { cat deploy/config/perception.textproto; printf '#---\nservice { log_level: "debug" }\n'; } \
          >"$seeds/perception_with_override.textproto"
        ;;
      scene)
        cp deploy/scenes/*.textproto "$seeds/"
        # A mesh given inline after "#--- obj" (see scene_fuzz.cpp).
        { sed 's|mesh { path: "[^"]*"|mesh { path: "inline.obj"|' deploy/scenes/mug.textproto
          printf '#--- obj\nv 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 0.05\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n'
        } >"$seeds/inline_mesh.textproto"
        ;;
      cdr | replay)
        PROXFUSION_FUZZ_WRITE_SEEDS="$seeds" "$FUZZ_DIR/bin/${target}_fuzz"
        ;;
    esac
  done
  if [ "$mode" = build ]; then exit 0; fi
fi

failed=0
for target in "${targets[@]}"; do
  crashes="$FUZZ_DIR/crashes/$target"
  mkdir -p "$crashes"
  if [ "$mode" = smoke ]; then
    # A corpus of its own that is thrown away: the smoke does not grow the real corpus.
    corpus=$(mktemp -d)
    log="$corpus/$target.log"
  else
    corpus="$FUZZ_DIR/corpus/$target"
    log="$FUZZ_DIR/$target.log"
    mkdir -p "$corpus"
  fi
  before=$(ls "$crashes" | wc -l)
  started=$(date +%s)
  status=0
  PROXFUSION_SHARED_DATA="$DATA" "$FUZZ_DIR/bin/${target}_fuzz" "$corpus" "$FUZZ_DIR/seeds/$target" \
    -max_total_time="$FUZZ_SECONDS" -timeout=10 -print_final_stats=1 -artifact_prefix="$crashes/" \
    -rss_limit_mb=2048 -max_len=65536 >"$log" 2>&1 || status=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -oE 'cov: [0-9]+ ft: [0-9]+' "$log" | tail -1 || true)
  found=$(($(ls "$crashes" | wc -l) - before))
  echo "fuzz: $target: $execs executions in $(($(date +%s) - started)) s, ${cov:-cov: ?}, exit $status, $found new crash input(s) in $crashes"
  if [ "$status" -ne 0 ] || [ "$found" -ne 0 ]; then
    failed=1
    grep -E -m 5 'ERROR|SUMMARY|runtime error|cdr_fuzz:|config_fuzz:|deadly|timeout' "$log" || true
    echo "fuzz: log: $log"
  fi
  if [ "$mode" = smoke ] && [ "$failed" -eq 0 ]; then rm -rf "$corpus"; fi
done
exit $failed
