#!/usr/bin/env bash
# The Discovery Server variant (deploy/docker-compose.discovery.yml), for networks without
# multicast: Fast DDS's discovery server in the `dds` container's namespace, every service its
# client (ROS_DISCOVERY_SERVER=127.0.0.1:11811). Checks that
#   1. the services come up healthy (the health monitor hears their heartbeats through the server);
#   2. a subscriber in a container of its own on the project's network, with NO multicast let
#      through (tools/docker-multicast.sh is not used here), reads camera info, extrinsics and
#      objects as a SUPER_CLIENT of the server (profile super_client of deploy/dds/profiles.xml,
#      with the `dds` container's address put in by sed);
# then takes everything down. Not part of ctest (about 2 min); images from tools/docker-images.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
export COMPOSE_PROJECT_NAME="${COMPOSE_PROJECT_NAME:-pfds$$}"
export PROXFUSION_DOMAIN_ID="${PROXFUSION_DOMAIN_ID:-32}"
export PROXFUSION_DDS_PROFILE=lan
tag="${PROXFUSION_IMAGE_TAG:-latest}"
COMPOSE=(docker-compose -f deploy/docker-compose.yml -f deploy/docker-compose.discovery.yml)
work=$(mktemp -d)
failed=0
fail() { echo "compose-discovery-test: FAILED: $*"; failed=1; }
down() {
  "${COMPOSE[@]}" down -v --remove-orphans >/dev/null 2>&1 || true
  rm -rf "$work"
}
trap down EXIT

started=$(date +%s)
services=(robot_sim camera_capture artag_extrinsics perception)
"${COMPOSE[@]}" up -d --no-build discovery_server "${services[@]}" >/dev/null 2>&1 || fail "compose up"
for service in "${services[@]}"; do
  container=$("${COMPOSE[@]}" ps -q "$service")
  for _ in $(seq 1 90); do
    [ "$(docker inspect -f '{{.State.Health.Status}}' "$container" 2>/dev/null)" = healthy ] && break
    sleep 1
  done
  [ "$(docker inspect -f '{{.State.Health.Status}}' "$container" 2>/dev/null)" = healthy ] || fail "$service not healthy"
done
echo "compose-discovery-test: ${services[*]} healthy through the discovery server after $(( $(date +%s) - started )) s"

network="${COMPOSE_PROJECT_NAME}_dds"
dds=$("${COMPOSE[@]}" ps -q dds)
address=$(docker inspect -f "{{(index .NetworkSettings.Networks \"$network\").IPAddress}}" "$dds")
sed "/profile_name=\"super_client\"/,/<\/participant>/s/127\.0\.0\.1/$address/" deploy/dds/profiles.xml > "$work/profiles.xml"
chmod 644 "$work/profiles.xml"
for topic in rt/camera/color/camera_info rt/artag/extrinsics rt/perception/objects; do
  # The extrinsics are published once the wrist tag is seen: show it to the camera first.
  if [ "$topic" = rt/artag/extrinsics ] &&
     ! docker run --rm --network "$network" -v "$work/profiles.xml:/etc/proxfusion-profiles.xml:ro" \
         --entrypoint timeout "proxfusion/cli:$tag" 90 proxfusion arm 0.55,0,0.25,0 \
         --profiles /etc/proxfusion-profiles.xml --profile super_client --domain "$PROXFUSION_DOMAIN_ID" --timeout 40 \
         > "$work/out" 2>&1; then
    fail "the arm did not go to the tag pose from $network: $(tail -n 1 "$work/out")"
  fi
  if docker run --rm --network "$network" -v "$work/profiles.xml:/etc/proxfusion-profiles.xml:ro" \
       --entrypoint timeout "proxfusion/cli:$tag" 60 proxfusion echo "$topic" --count 1 \
       --profiles /etc/proxfusion-profiles.xml --profile super_client --domain "$PROXFUSION_DOMAIN_ID" --timeout 30 \
       > "$work/out" 2>&1 && grep -q "^--- $topic " "$work/out"; then
    echo "compose-discovery-test: a super client on $network (server $address:11811) read $topic"
  else
    fail "a super client on $network did not read $topic: $(tail -n 1 "$work/out")"
  fi
done
echo "compose-discovery-test: $(( $(date +%s) - started )) s"
exit $failed
