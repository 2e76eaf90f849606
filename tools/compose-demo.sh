#!/usr/bin/env bash
# The README's demo through Docker Compose, from a fresh machine to Table I and Table II: installs
# what the build needs (tools/setup.sh), builds the release binaries (tools/build.sh), builds the
# images (tools/docker-images.sh: the Debian base image with debootstrap, then one image per
# service), starts the whole system with deploy/docker-compose.yml, waits for the coordinator to
# finish, prints its tables, copies the reports (table1.json, table2.json, the PNGs,
# merged_cloud.pcd) out of the state volume into reports-compose/ and takes the system down
# (volume included).
#   --trials N          Table II trials per seed (default 32: deploy/config/coordinator.textproto)
#   --handle-seeds L    Table II seeds, comma-separated (default 1)
#   --handle-scene S    Table II's scene (default mug; mug_dark)
#   --table2-only       only Table II (each Table II seed still calibrates on the cubes first)
#   --occluded-only     only the occluded search (it calibrates on the cubes once first)
#   --occluded-seeds L  the occluded search's seeds for each of its scenes (e.g. 1-20)
#   --occluded-scenes L only these occluded scenes (e.g. basket,basket_empty)
#   --no-occluded       skip the occluded search
#   --seeds L           Table I seeds, comma-separated (default 1,2,3)
# (the same as PROXFUSION_HANDLE_TRIALS, PROXFUSION_HANDLE_SEEDS, PROXFUSION_HANDLE_SCENE,
# PROXFUSION_TABLE1=off, PROXFUSION_TABLE2=off, PROXFUSION_OCCLUDED=on|off,
# PROXFUSION_OCCLUDED_SEEDS, PROXFUSION_OCCLUDED_SCENES and PROXFUSION_DEMO_SEEDS in the
# environment).
#
# The compose demo runs Table I on seeds 1-3 by default, to keep it short (the process demo runs
# 1-5). PROXFUSION_DDS_PROFILE picks the DDS profile (default lan; loopback and local work too),
# PROXFUSION_DOMAIN_ID the domain, COMPOSE_PROJECT_NAME the project (default proxfusion),
# PROXFUSION_IMAGE_TAG the images' tag (default latest). PROXFUSION_DEMO_TIMEOUT_S bounds the
# wait (default 3600 s). PROXFUSION_DEMO_SKIP_BUILD=1 skips setup and build,
# PROXFUSION_DEMO_SKIP_IMAGES=1 the images (already built with the same tag).
# The shared data (the YCB mug's mesh for Table II) is mounted read-only, not copied into the
# images: PROXFUSION_SHARED_DATA_DIR, default ../shared/data beside the checkout.
# Needs a Docker engine and docker-compose (1.29 or newer).
set -euo pipefail
cd "$(dirname "$0")/.."
need() { [ $# -ge 2 ] || { echo "compose-demo: $1 needs a value" >&2; exit 2; }; }
while [ $# -gt 0 ]; do
  case "$1" in
    --trials) need "$@"; export PROXFUSION_HANDLE_TRIALS="$2"; shift 2 ;;
    --handle-seeds) need "$@"; export PROXFUSION_HANDLE_SEEDS="$2"; shift 2 ;;
    --handle-scene) need "$@"; export PROXFUSION_HANDLE_SCENE="$2"; shift 2 ;;
    --table2-only) export PROXFUSION_TABLE1=off PROXFUSION_OCCLUDED=off; shift ;;
    --occluded-only) export PROXFUSION_TABLE1=off PROXFUSION_TABLE2=off PROXFUSION_OCCLUDED=on; shift ;;
    --occluded-seeds) need "$@"; export PROXFUSION_OCCLUDED_SEEDS="$2"; shift 2 ;;
    --occluded-scenes) need "$@"; export PROXFUSION_OCCLUDED_SCENES="$2"; shift 2 ;;
    --no-occluded) export PROXFUSION_OCCLUDED=off; shift ;;
    --seeds) need "$@"; export PROXFUSION_DEMO_SEEDS="$2"; shift 2 ;;
    *) echo "compose-demo: unknown argument $1 (see the head of $0)" >&2; exit 2 ;;
  esac
done
case "${PROXFUSION_HANDLE_TRIALS:-1}" in '' | *[!0-9]* | 0) echo "compose-demo: --trials wants a positive number" >&2; exit 2 ;; esac
started=$(date +%s)
BUILD_DIR="${BUILD_DIR:-build}"
SEEDS="$(echo "${PROXFUSION_DEMO_SEEDS:-1, 2, 3}" | sed 's/,[[:space:]]*/, /g')"
TIMEOUT_S="${PROXFUSION_DEMO_TIMEOUT_S:-3600}"
# The compose file mounts it relative to deploy/; here it is checked relative to the checkout.
SHARED="${PROXFUSION_SHARED_DATA_DIR:-../shared/data}"
case "$SHARED" in /*) ;; *) [ -n "${PROXFUSION_SHARED_DATA_DIR:-}" ] && SHARED="deploy/$SHARED" ;; esac
[ -f "$SHARED/ycb/025_mug/mug_visual.obj" ] || {
  echo "compose-demo: no $SHARED/ycb/025_mug/mug_visual.obj (Table II's mug; set PROXFUSION_SHARED_DATA_DIR)" >&2
  exit 1
}
OUT="${PROXFUSION_DEMO_REPORTS:-reports-compose}"
export COMPOSE_PROJECT_NAME="${COMPOSE_PROJECT_NAME:-proxfusion}"

stamp() { echo "compose-demo: [$(( $(date +%s) - started )) s] $*"; }

if [ "${PROXFUSION_DEMO_SKIP_BUILD:-0}" != 1 ]; then
  ./tools/setup.sh
  ./tools/build.sh
fi
stamp "binaries built"
if [ "${PROXFUSION_DEMO_SKIP_IMAGES:-0}" != 1 ]; then
  ./tools/docker-images.sh >/dev/null
  stamp "images built"
fi

# The coordinator's config with the demo's Table I seeds (scene_calibration's seeds only; Table
# II's come from --handle-seeds), mounted over the shipped one.
demo_dir="$BUILD_DIR/compose-demo"
mkdir -p "$demo_dir"
sed -E "/^scene_calibration \{/,/^\}/s/^([[:space:]]*)seeds:.*/\\1seeds: [$SEEDS]/" deploy/config/coordinator.textproto > "$demo_dir/coordinator.textproto"
cat > "$demo_dir/docker-compose.demo.yml" <<EOF
# Written by tools/compose-demo.sh: the coordinator runs Table I on seeds [$SEEDS].
services:
  coordinator:
    volumes:
      - "$PWD/$demo_dir/coordinator.textproto:/opt/proxfusion/deploy/config/coordinator.textproto:ro"
EOF
COMPOSE=(docker-compose -f deploy/docker-compose.yml -f "$demo_dir/docker-compose.demo.yml")

down() { "${COMPOSE[@]}" down -v --remove-orphans >/dev/null 2>&1 || true; }
trap 'stamp "stopping"; down' EXIT
down  # a fresh experiment: no state from an earlier run
"${COMPOSE[@]}" up -d
stamp "system up (profile ${PROXFUSION_DDS_PROFILE:-lan}; Table I seeds [$SEEDS]$([ "${PROXFUSION_TABLE1:-on}" = off ] && echo ", skipped"); Table II trials ${PROXFUSION_HANDLE_TRIALS:-32} per seed, seeds ${PROXFUSION_HANDLE_SEEDS:-1})"

coordinator=$("${COMPOSE[@]}" ps -q coordinator)
deadline=$(( $(date +%s) + TIMEOUT_S ))
while :; do
  state=$(docker inspect -f '{{.State.Status}} {{.State.ExitCode}} {{.RestartCount}}' "$coordinator")
  case "$state" in
    "exited 0 "*) break ;;
    exited*) if [ "$(docker inspect -f '{{.State.Restarting}}' "$coordinator")" = false ] &&
                [ "${state##* }" -ge 5 ]; then echo "compose-demo: the coordinator keeps failing ($state)" >&2; exit 1; fi ;;
  esac
  if [ "$(date +%s)" -gt "$deadline" ]; then
    echo "compose-demo: no result within $TIMEOUT_S s; the coordinator's log:" >&2
    docker logs --tail 40 "$coordinator" >&2
    exit 1
  fi
  sleep 2
done
stamp "coordinator finished"

# The tables as the coordinator printed them (each ends with its "report:" line).
docker logs "$coordinator" 2>/dev/null | sed -n -E '/^(Table I|Occluded search)/,/^  report:/p'
rm -rf "$OUT"
docker cp "$coordinator:/var/lib/proxfusion/reports" "$OUT"
stamp "reports in $OUT/: $(ls "$OUT" | tr '\n' ' ')"
for report in table1.json table2.json occluded_search.json; do
  if [ "${PROXFUSION_TABLE1:-on}" = off ] && [ "$report" = table1.json ]; then continue; fi
  if [ "${PROXFUSION_TABLE2:-on}" = off ] && [ "$report" = table2.json ]; then continue; fi
  if [ "${PROXFUSION_OCCLUDED:-on}" = off ] && [ "$report" = occluded_search.json ]; then continue; fi
  [ -s "$OUT/$report" ] || { echo "compose-demo: no $report in the reports" >&2; exit 1; }
done
# The compose coordinator exits 0 either way (its restart policy would rerun a non-zero exit);
# a seed, trial or search that failed every try is in the reports, and makes this exit 5, as the
# main job does.
if grep -qE '"failed_seeds": \[($|[^]])|"failed_(trials|searches)": [1-9]' "$OUT"/*.json 2>/dev/null; then
  echo "compose-demo: some seeds, trials or searches failed every try (see failed_* in $OUT/*.json)" >&2
  exit 5
fi
