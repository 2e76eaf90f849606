#!/usr/bin/env bash
# Kill and restart in containers: starts the compose system (images from tools/docker-images.sh),
# and while the coordinator runs Table I, kills the process of each service in turn with
# SIGKILL (kill -9 of the container's main process, from the host); the restart policy brings
# the container back. For each kill it measures the time until the restarted service is healthy
# again (a fresh heartbeat: `proxfusion-probe health SERVICE --max-age 2`, polled every 0.5 s), then
# waits for the experiment to go on, and at the end compares the table with a reference run
# (tools/compare-table1.py). Prints one line per kill:
#   kill <service> <profile> recovered_s=<s> restarts=<n>
#
#   tools/compose-kill-test.sh [PROFILE] [SERVICE...]
# PROFILE: lan (default), loopback, local. SERVICES: default all eight, the coordinator last.
# Environment: PROXFUSION_KILL_SEEDS (default "1, 2, 3"), PROXFUSION_KILL_FIRST_S (first
# kill this long after the coordinator is healthy, 15), PROXFUSION_KILL_GAP_S (between the
# recovery of one and the next kill, 8), PROXFUSION_KILL_REFERENCE (a table1.json to compare
# with), PROXFUSION_KILL_OUT (where the reports go, reports-kill-PROFILE).
# Uses docker-compose project "proxfusion-kill" and takes it down at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
PROFILE="${1:-lan}"
shift || true
SERVICES=("$@")
if [ ${#SERVICES[@]} -eq 0 ]; then
  SERVICES=(perception camera_capture artag_extrinsics finger_sensing calibration exploration robot_sim coordinator)
fi
BUILD_DIR="${BUILD_DIR:-build}"
SEEDS="${PROXFUSION_KILL_SEEDS:-1, 2, 3}"
FIRST_S="${PROXFUSION_KILL_FIRST_S:-15}"
GAP_S="${PROXFUSION_KILL_GAP_S:-8}"
OUT="${PROXFUSION_KILL_OUT:-reports-kill-$PROFILE}"
export COMPOSE_PROJECT_NAME="${COMPOSE_PROJECT_NAME:-proxfusion-kill}"
export PROXFUSION_DDS_PROFILE="$PROFILE"
export PROXFUSION_DOMAIN_ID="${PROXFUSION_DOMAIN_ID:-7}"
# The kills are measured on Table I; the occluded search would only lengthen the run.
export PROXFUSION_OCCLUDED="${PROXFUSION_OCCLUDED:-off}"

dir="$BUILD_DIR/compose-kill"
mkdir -p "$dir"
sed -E "s/^([[:space:]]*)seeds:.*/\\1seeds: [$SEEDS]/" deploy/config/coordinator.textproto > "$dir/coordinator.textproto"
cat > "$dir/docker-compose.kill.yml" <<EOF
services:
  coordinator:
    volumes:
      - "$PWD/$dir/coordinator.textproto:/opt/proxfusion/deploy/config/coordinator.textproto:ro"
EOF
COMPOSE=(docker-compose -f deploy/docker-compose.yml -f "$dir/docker-compose.kill.yml")
down() { "${COMPOSE[@]}" down -v --remove-orphans >/dev/null 2>&1 || true; }
trap down EXIT
down
"${COMPOSE[@]}" up -d 2>&1 | grep -v -E '^(Creating|Starting)' || true
cid() { "${COMPOSE[@]}" ps -q "$1"; }
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }

coordinator=$(cid coordinator)
until [ "$(docker inspect -f '{{.State.Health.Status}}' "$coordinator" 2>/dev/null)" = healthy ]; do sleep 1; done
started=$(now)
echo "compose-kill-test: profile $PROFILE, seeds [$SEEDS]; coordinator healthy; first kill in $FIRST_S s"
sleep "$FIRST_S"

for service in "${SERVICES[@]}"; do
  container=$(cid "$service")
  restarts=$(docker inspect -f '{{.RestartCount}}' "$container")
  if [ "$(docker inspect -f '{{.State.Status}}' "$container")" != running ]; then
    echo "kill $service $PROFILE skipped: not running (the experiment may be over)"
    continue
  fi
  pid=$(docker inspect -f '{{.State.Pid}}' "$container")
  t0=$(now)
  kill -9 "$pid"
  # Back: restarted by the engine (a new main process), then a fresh heartbeat over DDS.
  until [ "$(docker inspect -f '{{.RestartCount}} {{.State.Status}}' "$container")" = "$((restarts + 1)) running" ]; do
    sleep 0.2
    if [ "$(elapsed "$t0" "$(now)" | cut -d. -f1)" -gt 120 ]; then break; fi
  done
  t_running=$(now)
  # The dead instance's last heartbeat must have aged out first (--max-age 2), so that a healthy
  # answer is the restarted instance's.
  while [ "$(elapsed "$t0" "$(now)" | cut -d. -f1)" -lt 3 ]; do sleep 0.2; done
  ok=0
  until docker exec "$container" proxfusion-probe health "$service" --max-age 2 --timeout 1 >/dev/null 2>&1; do
    sleep 0.5
    if [ "$(elapsed "$t0" "$(now)" | cut -d. -f1)" -gt 120 ]; then ok=1; break; fi
  done
  t1=$(now)
  if [ $ok = 0 ]; then
    echo "kill $service $PROFILE recovered_s=$(elapsed "$t0" "$t1") (container back after $(elapsed "$t0" "$t_running") s)" \
         "at t=$(elapsed "$started" "$t0") s restarts=$(docker inspect -f '{{.RestartCount}}' "$container")"
  else
    echo "kill $service $PROFILE NOT RECOVERED within 120 s"
  fi
  [ "$service" = coordinator ] || sleep "$GAP_S"
done

# The experiment goes on to the end.
deadline=$(( $(date +%s) + 1200 ))
until [ "$(docker inspect -f '{{.State.Status}} {{.State.ExitCode}}' "$coordinator")" = "exited 0" ]; do
  if [ "$(date +%s)" -gt "$deadline" ]; then
    echo "compose-kill-test: the coordinator did not finish within 1200 s"; docker logs --tail 30 "$coordinator"; exit 1
  fi
  sleep 2
done
echo "compose-kill-test: finished $(elapsed "$started" "$(now)") s after the coordinator became healthy"
docker logs "$coordinator" 2>/dev/null | sed -n '/^Table I/,/objects disturbed/p'
rm -rf "$OUT"
docker cp "$coordinator:/var/lib/proxfusion/reports" "$OUT"
"${COMPOSE[@]}" logs --no-color > "$OUT/compose.log" 2>&1 || true
if [ -n "${PROXFUSION_KILL_REFERENCE:-}" ]; then
  python3 tools/compare-table1.py "$PROXFUSION_KILL_REFERENCE" "$OUT/table1.json"
fi
