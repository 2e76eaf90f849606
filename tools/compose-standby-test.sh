#!/usr/bin/env bash
# Active/standby in containers: starts the compose system with two replicas of calibration and
# exploration (`--scale calibration=2 --scale exploration=2`; both services run ACTIVE_STANDBY in
# compose), and while the coordinator runs Table I, kills the active replica's process of each
# (SIGKILL from the host) and measures the handover: the time from the kill until the other
# replica logs that it is now the active one. The killed container is restarted by its policy and
# must rejoin as a standby (it must not take over again). At the end the table is printed and,
# with PROXFUSION_STANDBY_REFERENCE, compared with a reference run (tools/compare-table1.py).
# Prints one line per kill:
#   handover <service> <profile> handover_s=<s> rejoined_as_standby=<yes|no>
#
#   tools/compose-standby-test.sh [PROFILE] [SERVICE...]
# PROFILE: lan (default), loopback, local. SERVICES: default calibration exploration; coordinator
# too (its killed active replica's job is resumed by the standby, which then exits 0).
# Environment: PROXFUSION_STANDBY_SEEDS (default "1, 2"), PROXFUSION_STANDBY_FIRST_S (first kill
# this long after the coordinator is healthy, 15), PROXFUSION_STANDBY_GAP_S (after a handover,
# 10), PROXFUSION_STANDBY_OUT (where the reports go, reports-standby-PROFILE).
# Uses docker-compose project "proxfusion-standby" and takes it down at the end. Exit 1 when a
# replica did not hand over or rejoin as a standby, or when two coordinators both ran the job.
set -euo pipefail
cd "$(dirname "$0")/.."
PROFILE="${1:-lan}"
shift || true
SERVICES=("$@")
if [ ${#SERVICES[@]} -eq 0 ]; then SERVICES=(calibration exploration); fi
BUILD_DIR="${BUILD_DIR:-build}"
SEEDS="${PROXFUSION_STANDBY_SEEDS:-1, 2}"
FIRST_S="${PROXFUSION_STANDBY_FIRST_S:-15}"
GAP_S="${PROXFUSION_STANDBY_GAP_S:-10}"
OUT="${PROXFUSION_STANDBY_OUT:-reports-standby-$PROFILE}"
export COMPOSE_PROJECT_NAME="${COMPOSE_PROJECT_NAME:-proxfusion-standby}"
export PROXFUSION_DDS_PROFILE="$PROFILE"
export PROXFUSION_DOMAIN_ID="${PROXFUSION_DOMAIN_ID:-8}"
export PROXFUSION_OCCLUDED="${PROXFUSION_OCCLUDED:-off}"
export PROXFUSION_TABLE2="${PROXFUSION_TABLE2:-off}"

dir="$BUILD_DIR/compose-standby"
mkdir -p "$dir"
sed -E "s/^([[:space:]]*)seeds:.*/\\1seeds: [$SEEDS]/" deploy/config/coordinator.textproto > "$dir/coordinator.textproto"
cat > "$dir/docker-compose.standby.yml" <<EOF
services:
  coordinator:
    volumes:
      - "$PWD/$dir/coordinator.textproto:/opt/proxfusion/deploy/config/coordinator.textproto:ro"
EOF
COMPOSE=(docker-compose -f deploy/docker-compose.yml -f "$dir/docker-compose.standby.yml")
down() { "${COMPOSE[@]}" down -v --remove-orphans >/dev/null 2>&1 || true; }
trap down EXIT
down
scale=()
for service in "${SERVICES[@]}"; do scale+=(--scale "$service=2"); done
"${COMPOSE[@]}" up -d "${scale[@]}" 2>&1 | grep -v -E '^(Creating|Starting)' || true
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", b - a }'; }
status=0  # the exit code: 1 when a check below failed
# The line a replica logs when it takes over (common/src/leadership.cpp).
ACTIVE_LINE="is now the active replica"

# The coordinator's containers: one, or two when it is among SERVICES (ACTIVE_STANDBY).
mapfile -t coordinators < <("${COMPOSE[@]}" ps -q coordinator)
if [ ${#coordinators[@]} -eq 0 ]; then echo "compose-standby-test: no coordinator container"; exit 1; fi
deadline=$(( $(date +%s) + 300 ))
until [ "$(docker inspect -f '{{.State.Health.Status}}' "${coordinators[0]}" 2>/dev/null)" = healthy ]; do
  if [ "$(date +%s)" -gt "$deadline" ]; then echo "compose-standby-test: the coordinator not healthy within 300 s"; exit 1; fi
  sleep 1
done
started=$(now)
echo "compose-standby-test: profile $PROFILE, seeds [$SEEDS], two replicas of: ${SERVICES[*]}; first kill in $FIRST_S s"
sleep "$FIRST_S"

for service in "${SERVICES[@]}"; do
  mapfile -t replicas < <("${COMPOSE[@]}" ps -q "$service")
  if [ ${#replicas[@]} -ne 2 ]; then echo "handover $service $PROFILE FAILED: ${#replicas[@]} replicas"; exit 1; fi
  # The active replica: the one whose current process logged the take-over.
  active="" standby=""
  for c in "${replicas[@]}"; do
    since=$(docker inspect -f '{{.State.StartedAt}}' "$c")
    log=$(docker logs --since "$since" "$c" 2>&1 || true)  # whole, then grep: no SIGPIPE under pipefail
    if grep -q "$ACTIVE_LINE" <<<"$log"; then active=$c; else standby=$c; fi
  done
  if [ -z "$active" ] || [ -z "$standby" ]; then
    echo "handover $service $PROFILE FAILED: not one active and one standby"; exit 1
  fi
  restarts=$(docker inspect -f '{{.RestartCount}}' "$active")
  pid=$(docker inspect -f '{{.State.Pid}}' "$active")
  t0=$(now)
  t0_iso=$(date -u -d "@${t0%.*}" +%Y-%m-%dT%H:%M:%SZ)
  kill -9 "$pid"
  handed=1
  until grep -q "$ACTIVE_LINE" <<<"$(docker logs --since "$t0_iso" "$standby" 2>&1 || true)"; do
    sleep 0.1
    if [ "$(elapsed "$t0" "$(now)" | cut -d. -f1)" -gt 60 ]; then handed=0; break; fi
  done
  t1=$(now)
  # The killed container comes back (restart policy) and must wait as a standby.
  until [ "$(docker inspect -f '{{.RestartCount}} {{.State.Status}}' "$active")" = "$((restarts + 1)) running" ]; do
    sleep 0.2
    if [ "$(elapsed "$t0" "$(now)" | cut -d. -f1)" -gt 60 ]; then break; fi
  done
  sleep 6  # past its claim delay (4 s)
  since=$(docker inspect -f '{{.State.StartedAt}}' "$active")
  rejoined=no
  log=$(docker logs --since "$since" "$active" 2>&1 || true)
  if grep -q "waits as a standby" <<<"$log" && ! grep -q "$ACTIVE_LINE" <<<"$log"; then rejoined=yes; fi
  if [ $handed = 1 ]; then
    echo "handover $service $PROFILE handover_s=$(elapsed "$t0" "$t1") at t=$(elapsed "$started" "$t0") s" \
         "rejoined_as_standby=$rejoined"
    [ "$rejoined" = yes ] || status=1
  else
    echo "handover $service $PROFILE NOT HANDED OVER within 60 s"
    status=1
  fi
  sleep "$GAP_S"
done

# Done when every coordinator container exited 0: the one that finished the job, and a standby
# that took over from it, found the job's end and ran nothing.
all_exited_0() {
  for c in "${coordinators[@]}"; do
    [ "$(docker inspect -f '{{.State.Status}} {{.State.ExitCode}}' "$c")" = "exited 0" ] || return 1
  done
}
deadline=$(( $(date +%s) + 1200 ))
until all_exited_0; do
  if [ "$(date +%s)" -gt "$deadline" ]; then
    echo "compose-standby-test: the coordinator did not finish within 1200 s"
    for c in "${coordinators[@]}"; do docker logs --tail 30 "$c"; done
    exit 1
  fi
  sleep 2
done
echo "compose-standby-test: finished $(elapsed "$started" "$(now)") s after the coordinator became healthy"
# With two coordinators, exactly one must have printed the table and the other found the job
# done: a standby that ran the job again would print a second table.
coordinator="${coordinators[0]}" printed=0 found_done=0
for c in "${coordinators[@]}"; do
  log=$(docker logs "$c" 2>&1 || true)
  if grep -q "^Table I" <<<"$log"; then coordinator=$c; printed=$((printed + 1)); fi
  if grep -q "nothing to run" <<<"$log"; then found_done=$((found_done + 1)); fi
done
if [ ${#coordinators[@]} -eq 2 ]; then
  if [ $printed -ne 1 ] || [ $found_done -ne 1 ]; then
    echo "compose-standby-test: FAILED: $printed coordinator(s) printed Table I, $found_done found the job done (want 1 and 1)"
    status=1
  else
    echo "compose-standby-test: one coordinator finished the job, the other found it done"
  fi
fi
docker logs "$coordinator" 2>/dev/null | sed -n '/^Table I/,/objects disturbed/p'
rm -rf "$OUT"
docker cp "$coordinator:/var/lib/proxfusion/reports" "$OUT"
"${COMPOSE[@]}" logs --no-color > "$OUT/compose.log" 2>&1 || true
if [ -n "${PROXFUSION_STANDBY_REFERENCE:-}" ]; then
  python3 tools/compare-table1.py "$PROXFUSION_STANDBY_REFERENCE" "$OUT/table1.json"
fi
exit $status
