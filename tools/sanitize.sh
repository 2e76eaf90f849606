#!/usr/bin/env bash
# The whole test suite under AddressSanitizer (with LeakSanitizer) and UndefinedBehaviorSanitizer:
# the project built with gcc's -fsanitize=address,undefined in a build of its own ($SANITIZE_DIR,
# default build-sanitize), then every ctest but the container test (its images hold the release
# binaries); the `fuzz` ctests run each fuzz target's corpus under the sanitizers. Any report fails
# the test it happens in: UBSan does not recover, ASan stops at the first error, and a leak at
# exit is an error. The services the integration tests start are the sanitized binaries too.
# Third-party libraries (Fast DDS, PCL, OpenCV, protobuf) are Debian's, not instrumented: ASan
# still sees their reads and writes of memory the project allocated, but not their own bugs.
# Suppressions, each with its reason: tools/sanitize/lsan.supp (leaks at exit inside third-party
# singletons). Timeouts: ctest's are scaled by PROXFUSION_TEST_TIMEOUT_SCALE (6: scene_calibration_test,
# beside another sanitized test, ran past 900 s x 3 in its fifth of six cases, 2026-12-22).
#   tools/sanitize.sh [CTEST ARGS...]   build and run (e.g. -R coordinator to run a few; with -R
#                                       the exploration_core_test cases below are left out)
#   tools/sanitize.sh --build-only
# Exit: ctest's (0 when every test passed).
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"
SANITIZE_DIR="${SANITIZE_DIR:-build-sanitize}"
build_only=0
if [ "${1:-}" = "--build-only" ]; then build_only=1; shift; fi

if [ ! -f "$SANITIZE_DIR/CMakeCache.txt" ]; then
  generator=()
  if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
  # RelWithDebInfo (-O2 -g, NDEBUG): the integration tests' services must keep up with wall-time
  # motions, and ASan checks every access at any -O. Benchmarks are not tests; leaving them out
  # saves a fifth of the build.
  # -Wno-maybe-uninitialized: with the sanitizers gcc 12 reports it from inside libstdc++'s
  # <regex> (std::function moves inlined into two of the project's files that build a
  # std::regex), 28 times; the release build, which keeps the warning on, has none.
  # -DEIGEN_MALLOC_ALREADY_ALIGNED=1: under -fsanitize=address Eigen stops trusting glibc's 16-byte
  # malloc alignment and over-allocates, keeping an offset in front of each block; Debian's PCL
  # (built without ASan) takes plain malloc blocks. A PCL vector that the project's code then
  # freed went through the wrong free: a heap-buffer-overflow report in perception's tests, for a
  # mismatch that the release build, where both sides trust glibc, does not have. This keeps the
  # project's code on PCL's side.
  flags="-fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined -Wno-maybe-uninitialized -DEIGEN_MALLOC_ALREADY_ALIGNED=1"
  cmake -S . -B "$SANITIZE_DIR" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "-DCMAKE_C_FLAGS=$flags" "-DCMAKE_CXX_FLAGS=$flags" \
    "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined" \
    "-DCMAKE_SHARED_LINKER_FLAGS=-fsanitize=address,undefined" \
    -DPROXFUSION_BUILD_BENCHMARKS=OFF -DPROXFUSION_TEST_TIMEOUT_SCALE=6 >"$SANITIZE_DIR.configure.log" 2>&1 ||
    { cat "$SANITIZE_DIR.configure.log"; exit 1; }
fi
cmake --build "$SANITIZE_DIR" --parallel "$(nproc)"
# The shipped perception and exploration configs read the model library from the release tree
# (build/share/proxfusion, deploy/config/perception.textproto). A checkout with only this build
# gets this build's copy there (the same file: the recipe and the meshes make it); without it
# perception does not start and every integration test fails its seeds (2026-12-22).
models="share/proxfusion/perception_models.pb"
if [ ! -f "build/$models" ] && [ -f "$SANITIZE_DIR/$models" ]; then
  mkdir -p "build/share/proxfusion"
  cp "$SANITIZE_DIR/$models" "build/$models"
  echo "sanitize: copied the model library to build/$models, where the shipped configs read it"
fi
[ "$build_only" = 1 ] && exit 0

# detect_leaks: LeakSanitizer at each process's exit. abort_on_error: a core-like exit the
# launcher and the tests see as a crash. detect_stack_use_after_return: a reference to a dead
# function's locals (find_object_centroid once returned an Eigen expression over one).
# check_initialization_order: static constructors reading each other across files.
# alloc_dealloc_mismatch=0: PCL 1.13's libraries allocate Eigen-aligned blocks with malloc
# (Eigen::aligned_malloc) that shared_ptr control blocks instantiated in the project's C++17 code
# free with operator delete (pcl::GeometricConsistencyGrouping, perception_core_test). Both end in
# glibc's free; the mismatch is in Debian's PCL build, not fixable here.
# new_delete_type_mismatch=0: Fast DDS 2.9's RTPSReader destructor deletes its statistics part
# (a 64-byte fastdds::statistics::StatisticsReaderImpl) through a 56-byte type; every DDS reader
# that is deleted reports it, from inside Debian's libfastrtps (allocation and delete both in the
# library; seen in every DDS test's teardown, 2026-12-18). ASan cannot suppress this report by
# library, so the check is off for the whole process.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1:alloc_dealloc_mismatch=0:new_delete_type_mismatch=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# Tests that assert a speed (robot_sim's FAST mode outrunning the wall clock) skip that assertion.
export PROXFUSION_SANITIZED=1
# The goals' wall-time budgets (goal_protocol.h) are sized for the release build; under ASan a
# find_object_centroid ran out of its budget in scene_calibration_test, handle_experiment_test and
# occluded_search_test (2026-12-22), with the machine idle too. With four times the budget,
# two sanitized test systems side by side still ran out in two of their find_object_centroid
# goals; eight here (exploration's motion waits and the tests' waits scale with it too).
export PROXFUSION_TIME_BUDGET_SCALE="${PROXFUSION_TIME_BUDGET_SCALE:-8}"
export LSAN_OPTIONS="suppressions=$root/tools/sanitize/lsan.supp:print_suppressions=0"
# exploration_core_test drives the simulated hand through whole searches (ray casting every
# finger sensor at every step): 2 min in the release build, and under ASan its first case alone
# did not finish in 12 min. Here it runs a case of each behaviour and every parameter check (the
# cases under 7 s in the release build; the others repeat the same code paths on more seeds),
# after the rest of the suite.
EXPLORATION_SANITIZED_CASES="FindObjectCentroid.ReportsNotFoundWhenNothingIsThere:FindObjectCentroidBehaviour.*:\
BehaviourRegistry.*:FindHandle.*:ScanObject.*:FitCircle.*:HandleSearchParameters.*:\
GraspAndTurn.TurnsTheSimulatedMugByTheRequestedAngleAfterFindHandle:GraspAndTurn.AGraspAtAHandlePoint3CmWrongFailsAndCarriesNothing:\
GraspAndTurnBehaviour.*:GraspParameters.*:RegionSearch.TheBehaviourChecksItsRegionAndReportsEveryDescent:RegionSearchParameters.*"
status=0
ctest --test-dir "$SANITIZE_DIR" --output-on-failure --parallel "$(nproc)" -LE 'container' -E '^exploration_core_test$' "$@" ||
  status=$?
if ! printf '%s\n' "$@" | grep -qx -- '-R'; then
  echo "sanitize: exploration_core_test, the cases of $EXPLORATION_SANITIZED_CASES"
  (cd "$SANITIZE_DIR" && PROXFUSION_SOURCE_DIR="$root" PROXFUSION_BIN_DIR="$root/$SANITIZE_DIR/bin" ./bin/exploration_core_test --gtest_filter="$EXPLORATION_SANITIZED_CASES") ||
    status=$?
fi
exit "$status"
