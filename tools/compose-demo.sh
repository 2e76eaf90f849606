#!/usr/bin/env bash
# The README's demo through Docker Compose, from a fresh machine to Table I: installs what the
# build needs (tools/setup.sh), builds the release binaries (tools/build.sh), builds the images
# (tools/docker-images.sh: the Debian base image with debootstrap, then one image per service),
# starts the whole system with deploy/docker-compose.yml, waits for the coordinator to finish,
# prints its table, copies the reports out of the state volume into reports-compose/ and takes
# the system down (volume included).
#
# The compose demo runs seeds 1-3 by default, to keep it short (the process demo runs 1-5):
# PROXFUSION_DEMO_SEEDS="1, 2, 3, 4, 5" runs all. PROXFUSION_DDS_PROFILE picks the DDS profile
# (default lan; loopback and local work too). PROXFUSION_DEMO_TIMEOUT_S bounds the wait (900 s).
# Needs a Docker engine and docker-compose (1.29 or newer).
set -euo pipefail
cd "$(dirname "$0")/.."
started=$(date +%s)
BUILD_DIR="${BUILD_DIR:-build}"
SEEDS="${PROXFUSION_DEMO_SEEDS:-1, 2, 3}"
TIMEOUT_S="${PROXFUSION_DEMO_TIMEOUT_S:-900}"
OUT="${PROXFUSION_DEMO_REPORTS:-reports-compose}"
export COMPOSE_PROJECT_NAME="${COMPOSE_PROJECT_NAME:-proxfusion}"

stamp() { echo "compose-demo: [$(( $(date +%s) - started )) s] $*"; }

if [ "${PROXFUSION_DEMO_SKIP_BUILD:-0}" != 1 ]; then
  ./tools/setup.sh
  ./tools/build.sh
fi
stamp "binaries built"
./tools/docker-images.sh >/dev/null
stamp "images built"

# The coordinator's config with the demo's seeds, mounted over the shipped one.
demo_dir="$BUILD_DIR/compose-demo"
mkdir -p "$demo_dir"
sed -E "s/^([[:space:]]*)seeds:.*/\\1seeds: [$SEEDS]/" deploy/config/coordinator.textproto > "$demo_dir/coordinator.textproto"
cat > "$demo_dir/docker-compose.demo.yml" <<EOF
# Written by tools/compose-demo.sh: the coordinator runs seeds [$SEEDS].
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
stamp "system up (profile ${PROXFUSION_DDS_PROFILE:-lan}, seeds [$SEEDS])"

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

docker logs "$coordinator" 2>/dev/null | sed -n '/^Table I/,/objects disturbed/p'
rm -rf "$OUT"
docker cp "$coordinator:/var/lib/proxfusion/reports" "$OUT"
stamp "reports in $OUT/: $(ls "$OUT" | tr '\n' ' ')"
