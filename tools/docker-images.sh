#!/usr/bin/env bash
# Builds the service images of deploy/docker-compose.yml from the release binaries built on this
# host (tools/build.sh builds them into ./build; this script does not build C++):
#   1. the base image (tools/docker-base.sh: nothing to do when it is current);
#   2. the build context build/docker-context: the executables (stripped), the model library,
#      deploy/, idl/ and docker/Dockerfile; small, and no network access is needed to build;
#   3. `docker-compose build` (Docker's layer cache makes a rebuild of unchanged files free).
# Extra arguments go to `docker-compose build` (e.g. a service name). The images are tagged
# PROXFUSION_IMAGE_TAG (default latest), as deploy/docker-compose.yml names them.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${BUILD_DIR:-build}"
CONTEXT="$BUILD_DIR/docker-context"
COMPOSE=(docker-compose -f deploy/docker-compose.yml)
EXECUTABLES=(proxfusion proxfusion-probe robot_sim camera_capture artag_extrinsics perception finger_sensing calibration
             exploration coordinator)

./tools/docker-base.sh

for exe in "${EXECUTABLES[@]}"; do
  [ -x "$BUILD_DIR/bin/$exe" ] || { echo "docker-images: no $BUILD_DIR/bin/$exe (run tools/build.sh)" >&2; exit 1; }
done
[ -f "$BUILD_DIR/share/proxfusion/perception_models.pb" ] ||
  { echo "docker-images: no $BUILD_DIR/share/proxfusion/perception_models.pb (run tools/build.sh)" >&2; exit 1; }

# Stage only what changed, so that the files keep their content and Docker's cache hits.
mkdir -p "$CONTEXT/bin" "$CONTEXT/share"
for exe in "${EXECUTABLES[@]}"; do
  if [ ! -f "$CONTEXT/bin/$exe" ] || [ "$BUILD_DIR/bin/$exe" -nt "$CONTEXT/bin/$exe" ]; then
    strip --strip-unneeded -o "$CONTEXT/bin/$exe" "$BUILD_DIR/bin/$exe"
  fi
done
rsync_like() {  # copy a tree, deleting what is gone (cp + a fresh folder: simple and small)
  rm -rf "$2.new" && cp -a "$1" "$2.new" && rm -rf "$2" && mv "$2.new" "$2"
}
rsync_like "$BUILD_DIR/share/proxfusion" "$CONTEXT/share/proxfusion"
rsync_like deploy "$CONTEXT/deploy"
rsync_like idl "$CONTEXT/idl"
cp docker/Dockerfile "$CONTEXT/Dockerfile"
# Fast DDS's discovery server (deploy/docker-compose.discovery.yml): the one executable of
# Debian's fastdds-tools (the rest is a Python front end the image does not need), fetched once
# from the host's apt mirror.
# Optional: without it (no mirror), the discovery_server image is not built.
discovery=1
if [ ! -x "$CONTEXT/bin/fast-discovery-server" ]; then
  debs="$BUILD_DIR/docker-debs"
  mkdir -p "$debs"
  if (cd "$debs" && { ls fastdds-tools_*.deb >/dev/null 2>&1 || apt-get download fastdds-tools >/dev/null 2>&1; }); then
    rm -rf "$debs/x" && dpkg-deb -x "$(ls "$debs"/fastdds-tools_*.deb | head -n1)" "$debs/x"
    cp "$(readlink -f "$debs/x/usr/bin/fast-discovery-server")" "$CONTEXT/bin/fast-discovery-server"
  else
    echo "docker-images: cannot fetch fastdds-tools: no discovery_server image" >&2
    discovery=0
  fi
fi
echo "docker-images: context $CONTEXT ($(du -sh "$CONTEXT" | cut -f1))"

log="$BUILD_DIR/docker-images.log"
if ! "${COMPOSE[@]}" build "$@" >"$log" 2>&1; then
  tail -n 40 "$log" >&2
  echo "docker-images: docker-compose build failed (log: $log)" >&2
  exit 1
fi
# Not a service of the compose file: the discovery server (docker-compose.discovery.yml).
if [ "$discovery" = 1 ]; then
  docker build -q --target discovery_server -t "proxfusion/discovery_server:${PROXFUSION_IMAGE_TAG:-latest}" "$CONTEXT" >/dev/null 2>>"$log"
fi
docker image ls --format '{{.Repository}}:{{.Tag}} {{.Size}}' | grep "^proxfusion/.*:\(${PROXFUSION_IMAGE_TAG:-latest}\|bookworm\) " | sort
