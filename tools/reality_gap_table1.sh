#!/usr/bin/env bash
# Table I alone, on a chosen scene, seeds and protocol: the measurements of the README's
# "The reality gap". Runs the demo's system (deploy/launch/demo.textproto) with a coordinator
# config derived from the shipped one, in a fresh folder (its own state, reports and logs), so
# runs never resume each other.
#   tools/reality_gap_table1.sh --scene cubes_real --order RANDOM --seeds 1-10 --out DIR
#   --scene S    robot_sim's scene (default cubes_real)
#   --order O    RANDOM (the paper's protocol) or SPREAD (default SPREAD)
#   --seeds L    comma-separated seeds, or FIRST-LAST (default 1-10)
#   --out DIR    where the run's reports/, logs/ and state/ go (default /tmp/reality_gap/<scene>_<order>)
#   --touch-centroid C   MEASURED (default) or PAPER_COM (Algorithm 1's COM of P0-P3)
#   --vision-centroid V  COM (default; the paper's) or MODEL_CENTER (the recognised model's centre)
#   --cubes N    cubes verified per seed (default: the shipped config's 5)
#   --camera-scale N the calibration fits the camera scale from N pairs on (0: never, the paper's
#                rigid correction; default: the shipped calibration config's)
#   --finger-base N  readings per base-value measurement before each touch (default: the
#                shipped config's 10; 0: the base values are never measured again in a seed)
#   --only SRC   the ablation: cubes_real with one source only (camera, arm, fingers or objects:
#                the cubes' size tolerance and yaw scatter; none: every source off, cubes_real's
#                bracket on the ideal simulator), written to DIR/scene.textproto; or one part of
#                the camera's errors alone: camera_intrinsics (focal, aspect, principal point),
#                camera_lens (radial distortion), camera_registration (colour to depth),
#                camera_depth (the range-growing and the fixed-pattern depth errors), camera_flying
#   --domain N   DDS domain (default 77, away from the demo's 42)
# Prints the coordinator's table; DIR/reports/table1.json has every seed's rows.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"
scene=cubes_real order=SPREAD seeds=1-10 out="" domain=77 only="" touch=MEASURED vision=COM cubes=5 finger_base="" camera_scale=""
while [ $# -gt 0 ]; do
  case "$1" in
    --scene) scene="$2"; shift 2 ;;
    --order) order="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --domain) domain="$2"; shift 2 ;;
    --only) only="$2"; shift 2 ;;
    --touch-centroid) touch="$2"; shift 2 ;;
    --vision-centroid) vision="$2"; shift 2 ;;
    --cubes) cubes="$2"; shift 2 ;;
    --finger-base) finger_base="$2"; shift 2 ;;
    --camera-scale) camera_scale="$2"; shift 2 ;;
    *) echo "reality_gap_table1: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
case "$order" in RANDOM|SPREAD) ;; *) echo "reality_gap_table1: --order must be RANDOM or SPREAD" >&2; exit 2 ;; esac
if [[ "$seeds" =~ ^([0-9]+)-([0-9]+)$ ]]; then
  seeds="$(seq -s, "${BASH_REMATCH[1]}" "${BASH_REMATCH[2]}")"
fi
[[ -z "$finger_base" || "$finger_base" =~ ^[0-9]+$ ]] || { echo "reality_gap_table1: --finger-base must be a number" >&2; exit 2; }
[[ -z "$camera_scale" || "$camera_scale" =~ ^[0-9]+$ ]] || { echo "reality_gap_table1: --camera-scale must be a number" >&2; exit 2; }
[[ "$seeds" =~ ^[0-9]+(,[0-9]+)*$ ]] || { echo "reality_gap_table1: --seeds must be like 1-10 or 1,2,3" >&2; exit 2; }
case "$touch" in MEASURED|PAPER_COM) ;; *) echo "reality_gap_table1: --touch-centroid must be MEASURED or PAPER_COM" >&2; exit 2 ;; esac
out="${out:-/tmp/reality_gap/${scene}${only:+_only_$only}_${order}_${touch}_${vision}}"
rm -rf "$out"
mkdir -p "$out"
if [ -n "$only" ]; then
  case "$only" in
    camera|arm|fingers|objects|none|camera_intrinsics|camera_lens|camera_registration|camera_depth|camera_flying) ;;
    *) echo "reality_gap_table1: --only must be camera, camera_intrinsics, camera_lens, camera_registration, camera_depth, camera_flying, arm, fingers, objects or none" >&2; exit 2 ;;
  esac
  # cubes_real without the other sources (its tag, camera pose and layout stay).
  python3 - "$root/deploy/scenes/cubes_real.textproto" "$out/scene.textproto" "$only" <<'EOF'
import re, sys
src, dst, only = sys.argv[1:]
text = open(src).read()
text = text.replace('name: "cubes_real"', 'name: "cubes_real_only_%s"' % only)
# A part of the camera: the camera block with every other part's magnitudes at zero.
CAMERA_PARTS = {
    "camera_intrinsics": ("focal_sigma", "aspect_sigma", "principal_point_sigma_px"),
    "camera_lens": ("k1", "k2", "k3"),
    "camera_registration": ("registration_sigma_px",),
    "camera_depth": ("depth_quadratic_sigma", "pattern_sigma_1m"),
    "camera_flying": ("flying_pixel_fraction",),
}
if only in CAMERA_PARTS:
    zeros = [f for part, fields in CAMERA_PARTS.items() if part != only for f in fields]
    text = text.replace("  camera {}\n", "  camera { %s }\n" % " ".join("%s: 0" % f for f in zeros))
    only = "camera"
for source in ("camera", "arm", "fingers"):
    if source != only:
        text = text.replace("  %s {}\n" % source, "")
if only != "objects":
    text = re.sub(r"  yaw_min: .*\n  yaw_max: .*\n  size_tolerance: .*\n", "", text)
open(dst, "w").write(text)
EOF
  scene="$out/scene.textproto"
fi
BUILD_DIR="${BUILD_DIR:-build}"

# The coordinator: Table I only, these seeds, this scene and order.
python3 - "$root/deploy/config/coordinator.textproto" "$out/coordinator.textproto" "$scene" "$order" "$seeds" "$touch" "$vision" "$cubes" "$finger_base" <<'EOF'
import re, sys
src, dst, scene, order, seeds, touch, vision, cubes, finger_base = sys.argv[1:]
text = open(src).read()
start = text.index("scene_calibration {")
end = text.index("\n}", start)
block = text[start:end]
block = re.sub(r"seeds: \[[^\]]*\]", "seeds: [%s]" % seeds, block, count=1)
block = re.sub(r"cubes_to_verify: \d+", "cubes_to_verify: %s" % cubes, block, count=1)
block += '\n  scene: "%s"\n  verify_order: %s\n  touch_centroid: %s\n  vision_centroid: %s' % (scene, order, touch, vision)
if finger_base:
    block += '\n  finger_base_samples: %s' % finger_base
text = text[:start] + block + text[end:]
# Its relative paths are relative to the shipped config's folder.
text = text.replace('dds { participant_profile:', 'dds { profiles_file: "%s/../dds/profiles.xml" participant_profile:' % src.rsplit("/", 1)[0], 1)
open(dst, "w").write(text)
EOF

# The calibration: the shipped config, or with the camera scale from --camera-scale.
calibration_config="$root/deploy/config/calibration.textproto"
if [ -n "$camera_scale" ]; then
  calibration_config="$out/calibration.textproto"
  python3 - "$root/deploy/config/calibration.textproto" "$calibration_config" "$camera_scale" <<'EOF'
import re, sys
src, dst, pairs = sys.argv[1:]
text = open(src).read()
text = re.sub(r"\n  camera_scale_min_pairs: \d+", "", text)
text = text.replace("correction {", "correction {\n  camera_scale_min_pairs: %s" % pairs, 1)
text = text.replace('dds { participant_profile:', 'dds { profiles_file: "%s/../dds/profiles.xml" participant_profile:' % src.rsplit("/", 1)[0], 1)
open(dst, "w").write(text)
EOF
fi

# The demo's system, its configs by absolute path, this run's coordinator, state and reports.
python3 - "$root/deploy/launch/demo.textproto" "$out/system.textproto" "$root/deploy/config" "$out" "$calibration_config" <<'EOF'
import sys
src, dst, config_dir, out, calibration = sys.argv[1:]
text = open(src).read()
text = text.replace('config: "../config/coordinator.textproto"', 'config: "%s/coordinator.textproto"' % out)
text = text.replace('config: "../config/calibration.textproto"', 'config: "%s"' % calibration)
text = text.replace('config: "../config/', 'config: "%s/' % config_dir)
text = text.replace('log_dir: "logs"', 'log_dir: "%s/logs"' % out)
text = text.replace('"PROXFUSION_STATE_DIR=state"', '"PROXFUSION_STATE_DIR=%s/state"' % out)
text = text.replace('"PROXFUSION_REPORT_DIR=reports"', '"PROXFUSION_REPORT_DIR=%s/reports"' % out)
open(dst, "w").write(text)
EOF

exec "$BUILD_DIR/bin/proxfusion-launch" "$out/system.textproto" --domain "$domain" --bin-dir "$root/$BUILD_DIR/bin" \
  --env PROXFUSION_TABLE2=off --env PROXFUSION_OCCLUDED=off
