#!/usr/bin/env bash
# Two camera chains in containers: deploy/docker-compose.yml with deploy/docker-compose.second-camera.yml,
# robot_sim and both chains (camera_capture, artag_extrinsics, perception as "camera"/"default"
# and as "cam1"). Checks that every container is healthy, moves the arm to the tag pose, reads
# cam1's camera info, extrinsics and objects from a subscriber in the system's namespace, and
# compares cam1's extrinsics and objects with the first chain's (on the simulated robot both
# chains see the same frames, so they must agree). Prints what it read; exit 1 on a failed check.
#   tools/compose-cameras-test.sh [PROFILE]     PROFILE: lan (default), loopback, local
# Uses docker-compose project "proxfusion-cameras" (domain 9) and takes it down at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
PROFILE="${1:-lan}"
export COMPOSE_PROJECT_NAME="${COMPOSE_PROJECT_NAME:-proxfusion-cameras}"
export PROXFUSION_DDS_PROFILE="$PROFILE"
export PROXFUSION_DOMAIN_ID="${PROXFUSION_DOMAIN_ID:-9}"
tag="${PROXFUSION_IMAGE_TAG:-latest}"
COMPOSE=(docker-compose -f deploy/docker-compose.yml -f deploy/docker-compose.second-camera.yml)
out="$(mktemp -d)"
down() { "${COMPOSE[@]}" down -v --remove-orphans >/dev/null 2>&1 || true; rm -rf "$out"; }
trap down EXIT
"${COMPOSE[@]}" down -v --remove-orphans >/dev/null 2>&1 || true
failed=0
fail() { echo "compose-cameras-test: FAILED: $*"; failed=1; }

started=$(date +%s)
services=(robot_sim camera_capture artag_extrinsics perception camera_capture_cam1 artag_extrinsics_cam1 perception_cam1)
"${COMPOSE[@]}" up -d "${services[@]}" >/dev/null 2>&1 || fail "compose up (depends_on on health)"
for service in "${services[@]}"; do
  container=$("${COMPOSE[@]}" ps -q "$service")
  for _ in $(seq 1 120); do
    [ "$(docker inspect -f '{{.State.Health.Status}}' "$container" 2>/dev/null)" = healthy ] && break
    sleep 1
  done
  [ "$(docker inspect -f '{{.State.Health.Status}}' "$container" 2>/dev/null)" = healthy ] || fail "$service not healthy"
done
echo "compose-cameras-test: ${services[*]} healthy after $(( $(date +%s) - started )) s"

# A tool in the system's network and IPC namespaces (those of the `dds` container).
dds=$("${COMPOSE[@]}" ps -q dds)
cli() {
  docker run --rm --network "container:$dds" --ipc "container:$dds" --entrypoint timeout "proxfusion/cli:$tag" 90 \
    proxfusion "$@" --profile "$PROFILE" --domain "$PROXFUSION_DOMAIN_ID"
}
# Both chains' extrinsics need the wrist tag in view: the coordinator's tag pose.
cli arm 0.55,0,0.25,0 --timeout 40 > "$out/arm" 2>&1 || echo "compose-cameras-test: note: arm: $(tail -n 1 "$out/arm")"
read_topic() {  # topic file
  if cli echo "$1" --count 1 --timeout 40 > "$out/$2" 2> "$out/$2.err" && [ -s "$out/$2" ]; then
    echo "compose-cameras-test: read $1 ($(wc -c < "$out/$2") bytes of text)"
  else
    fail "did not read $1: $(tail -n 1 "$out/$2.err")"
  fi
}
read_topic rt/cam1/color/camera_info cam1_info
read_topic rt/cam1/artag/extrinsics cam1_extrinsics
read_topic rt/artag/extrinsics camera_extrinsics
read_topic rt/cam1/perception/objects cam1_objects
read_topic rt/perception/objects camera_objects

# The two chains' results, side by side; they must agree (the same simulated frames).
python3 - "$out" <<'PY' || fail "the two chains disagree"
import math, re, sys
out = sys.argv[1]
def text(name):
    with open(f"{out}/{name}") as f:
        return f.read()
def translation(name):  # the TransformStamped's translation, as `proxfusion echo` prints it
    block = text(name).split("translation:", 1)[1]
    return [float(re.search(rf"^\s*{axis}: (\S+)$", block, re.M).group(1)) for axis in "xyz"]
def labels(name):  # each object's label, in the order printed
    return re.findall(r'^\s*- track_id: \d+\n\s*label: "([^"]*)"', text(name), re.M)
frame = re.search(r'frame_id: "([^"]*)"', text("cam1_info")).group(1)
size = re.search(r"^height: (\d+)\nwidth: (\d+)", text("cam1_info"), re.M).groups()
print(f"cam1 camera info: frame {frame}, {size[1]} x {size[0]}")
a, b = translation("camera_extrinsics"), translation("cam1_extrinsics")
gap_mm = 1000 * math.dist(a, b)
print("extrinsics (base -> camera, m): camera " + " ".join(f"{v:.4f}" for v in a) +
      ", cam1 " + " ".join(f"{v:.4f}" for v in b) + f"; {gap_mm:.1f} mm apart")
first, second = labels("camera_objects"), labels("cam1_objects")
print(f"objects: camera {len(first)} ({', '.join(sorted(first))}), cam1 {len(second)} ({', '.join(sorted(second))})")
# Object counts: each chain segments a frame of its own, so one object more or less is allowed.
ok = frame == "cam1_color_optical_frame" and gap_mm < 5.0 and len(second) > 0 and abs(len(first) - len(second)) <= 1
sys.exit(0 if ok else 1)
PY
echo "compose-cameras-test: $(( $(date +%s) - started )) s"
exit $failed
