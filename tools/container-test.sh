#!/usr/bin/env bash
# The container test (ctest: container_test, label "container"; .ci/run runs it through
# tools/test.sh). Exit 77 (ctest: skipped) when there is no Docker engine or no Compose tool, or
# when the base image is missing and cannot be built (no debootstrap, no mirror).
#   1. the base image (reused when current: tools/docker-base.sh; about 3 min when it is built)
#      and the service images from the release binaries in $BUILD_DIR (tools/docker-images.sh);
#   2. robot_sim, camera_capture, artag_extrinsics, perception and calibration up with compose
#      (depends_on waits on the health checks), profile lan, on a private domain;
#   3. a subscriber outside the system's namespaces (a container of its own on the project's
#      network: another machine on the LAN, multicast discovery) reads camera info, extrinsics and
#      objects; the internal network needs multicast let through first (tools/docker-multicast.sh:
#      Docker's isolation rule drops it where br_netfilter is loaded; README "Containers");
#   4. kill -9 of calibration's process: the restart policy brings it back and it is healthy again;
#   5. the system is taken down (volume included). The experiment itself is not run (see
#      tools/compose-demo.sh and tools/compose-kill-test.sh: minutes).
# Costs about 1.5 min with the images present.
set -euo pipefail
cd "$(dirname "$0")/.."
export BUILD_DIR="${BUILD_DIR:-build}"
skip() { echo "container-test: skipped: $*"; exit 77; }

command -v docker >/dev/null 2>&1 || skip "no docker command"
docker info >/dev/null 2>&1 || skip "no Docker engine"
command -v docker-compose >/dev/null 2>&1 || skip "no docker-compose"
if ! ./tools/docker-base.sh --check; then
  [ "$(id -u)" = 0 ] || sudo -n true 2>/dev/null || skip "the base image is missing and building it needs root"
  ./tools/docker-base.sh || skip "the base image is missing and cannot be built here"
fi
./tools/docker-images.sh >/dev/null

export COMPOSE_PROJECT_NAME="pfci$$"
export PROXFUSION_DOMAIN_ID="${PROXFUSION_CONTAINER_TEST_DOMAIN:-31}"
export PROXFUSION_DDS_PROFILE=lan
COMPOSE=(docker-compose -f deploy/docker-compose.yml)
network="${COMPOSE_PROJECT_NAME}_dds"
tag="${PROXFUSION_IMAGE_TAG:-latest}"
failed=0
fail() { echo "container-test: FAILED: $*"; failed=1; }
down() {
  ./tools/docker-multicast.sh remove "$network" >/dev/null 2>&1 || true  # before the network goes
  "${COMPOSE[@]}" down -v --remove-orphans >/dev/null 2>&1 || true
}
trap down EXIT

started=$(date +%s)
services=(robot_sim camera_capture artag_extrinsics perception calibration)
"${COMPOSE[@]}" up -d "${services[@]}" >/dev/null 2>&1 || fail "compose up (depends_on on health)"
for service in "${services[@]}"; do
  container=$("${COMPOSE[@]}" ps -q "$service")
  for _ in $(seq 1 90); do
    [ "$(docker inspect -f '{{.State.Health.Status}}' "$container" 2>/dev/null)" = healthy ] && break
    sleep 1
  done
  [ "$(docker inspect -f '{{.State.Health.Status}}' "$container" 2>/dev/null)" = healthy ] || fail "$service not healthy"
done
echo "container-test: ${services[*]} healthy after $(( $(date +%s) - started )) s"

# Another machine on the LAN: its own container (own network and IPC namespaces) on the network,
# multicast discovery (SPDP to 239.255.0.1), then unicast inside the subnet.
./tools/docker-multicast.sh allow "$network" || fail "cannot let multicast through on $network"
for topic in rt/camera/color/camera_info rt/artag/extrinsics rt/perception/objects; do
  # The extrinsics are published once the wrist tag is seen: show it to the camera first (the
  # coordinator's tag pose), from that container too (its commands reach robot_sim).
  # The extrinsics read below is the check: once (of three runs, load average ~17) `arm` did not
  # hear the end of the motion within 40 s although the arm had moved (the extrinsics came).
  if [ "$topic" = rt/artag/extrinsics ] &&
     ! docker run --rm --network "$network" --entrypoint timeout "proxfusion/cli:$tag" 90 proxfusion arm 0.55,0,0.25,0 \
         --profile lan --domain "$PROXFUSION_DOMAIN_ID" --timeout 40 > "/tmp/container-test-$$.out" 2>&1; then
    echo "container-test: note: arm move from $network: $(tail -n 1 "/tmp/container-test-$$.out")"
  fi
  if docker run --rm --network "$network" --entrypoint timeout "proxfusion/cli:$tag" 60 proxfusion echo "$topic" \
       --count 1 --profile lan --domain "$PROXFUSION_DOMAIN_ID" --timeout 30 > "/tmp/container-test-$$.out" 2>&1 &&
     grep -q "^--- $topic " "/tmp/container-test-$$.out"; then
    echo "container-test: a subscriber on $network read $topic ($(wc -c < "/tmp/container-test-$$.out") bytes of text)"
  else
    fail "a subscriber on $network did not read $topic: $(tail -n 1 "/tmp/container-test-$$.out")"
  fi
done
rm -f "/tmp/container-test-$$.out"

# kill -9 (the engine's restart policy applies; `docker kill` would count as a manual stop).
container=$("${COMPOSE[@]}" ps -q calibration)
restarts=$(docker inspect -f '{{.RestartCount}}' "$container")
t0=$(date +%s)
kill -9 "$(docker inspect -f '{{.State.Pid}}' "$container")"
# The killed process's last heartbeat is up to 2 s old when it dies and the monitor keeps it: wait
# until it is older than --max-age, or a check right after the restart passes on the dead one's
# heartbeat (seen: the check passed at once, and failed a second later, before the new process
# had sent its first).
sleep 3
back=0
for _ in $(seq 1 60); do
  if [ "$(docker inspect -f '{{.RestartCount}} {{.State.Status}}' "$container")" = "$((restarts + 1)) running" ] &&
     docker exec "$container" proxfusion-probe health calibration --max-age 2 --timeout 1 >/dev/null 2>&1; then
    back=1
    break
  fi
  sleep 1
done
if [ "$back" = 1 ]; then
  echo "container-test: calibration back and healthy $(( $(date +%s) - t0 )) s after kill -9"
else
  fail "calibration not healthy again after kill -9"
fi

echo "container-test: $(( $(date +%s) - started )) s"
exit $failed
