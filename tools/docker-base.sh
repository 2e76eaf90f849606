#!/usr/bin/env bash
# Builds the Debian 12 base image of the proxfusion containers without a registry: debootstrap
# (minbase) from the package mirror this host's apt uses, the runtime libraries of the services
# installed at bootstrap time (docker/base-packages.txt), apt lists and caches removed, then
# `docker import` as proxfusion/base:bookworm. The image carries a label with the hash of the
# package list and of this recipe; when an image with that label exists, the script does nothing.
#
#   tools/docker-base.sh            build the base image unless it is current
#   tools/docker-base.sh --force    build it again
#   tools/docker-base.sh --check    exit 0 when it is current, 1 when not (builds nothing)
#   tools/docker-base.sh --derive   print the runtime packages the binaries in build/bin link
#                                   (ldd + dpkg -S), to refresh docker/base-packages.txt
#
# Environment: PROXFUSION_BASE_IMAGE (default proxfusion/base:bookworm), DEBIAN_MIRROR and
# DEBIAN_SECURITY_MIRROR (default: the URIs of this host's apt sources), BUILD_DIR (default build).
# Needs root (sudo when not root), debootstrap (installed when missing) and a Docker engine.
# Nothing runs inside a container: the engine needs no network access.
set -euo pipefail
cd "$(dirname "$0")/.."

IMAGE="${PROXFUSION_BASE_IMAGE:-proxfusion/base:bookworm}"
PACKAGES_FILE=docker/base-packages.txt
SUITE=bookworm
# Bump when the recipe below changes in a way that changes the image.
RECIPE_VERSION=1

SUDO=()
if [ "$(id -u)" != 0 ]; then SUDO=(sudo); fi

packages() { sed -e 's/#.*//' -e 's/[[:space:]]\+/\n/g' "$PACKAGES_FILE" | sed '/^$/d' | sort -u; }

# The mirror URIs apt uses on this host, from deb822 .sources or one-line .list files.
host_uri() {  # $1: a suite to look for (bookworm, bookworm-security)
  local suite=$1 file
  for file in /etc/apt/sources.list.d/*.sources; do
    [ -f "$file" ] || continue
    awk -v suite="$suite" '
      /^[[:space:]]*$/ { if (uri != "" && hit) { print uri; exit } uri = ""; hit = 0; next }
      /^URIs:/ { uri = $2 }
      /^Suites:/ { for (i = 2; i <= NF; i++) if ($i == suite) hit = 1 }
      END { if (uri != "" && hit) print uri }' "$file"
  done
  for file in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [ -f "$file" ] || continue
    awk -v suite="$suite" '$1 == "deb" { for (i = 2; i < NF; i++) if ($i !~ /^\[/ && $(i+1) == suite) { print $i; exit } }' "$file"
  done
}

derive() {
  local bin_dir="${BUILD_DIR:-build}/bin"
  [ -d "$bin_dir" ] || { echo "docker-base: no $bin_dir; run tools/build.sh first" >&2; exit 1; }
  # The libraries the shipped executables link directly (ELF NEEDED), found where ldd finds
  # them, then the package that owns each file (through the -dev packages' symlinks); apt adds
  # what those need. libc, libstdc++ and libgcc come with minbase.
  local exe
  for exe in proxfusion robot_sim camera_capture artag_extrinsics perception finger_sensing calibration \
             exploration coordinator; do
    [ -x "$bin_dir/$exe" ] || { echo "docker-base: no $bin_dir/$exe" >&2; exit 1; }
    ldd "$bin_dir/$exe" | awk '$2 == "=>" && $3 ~ /^\// { print $1, $3 }' > "/tmp/docker-base-ldd.$$"
    objdump -p "$bin_dir/$exe" | awk '$1 == "NEEDED" { print $2 }' | while read -r soname; do
      awk -v s="$soname" '$1 == s { print $2 }' "/tmp/docker-base-ldd.$$"
    done
  done | sort -u | while read -r lib; do
    dpkg -S "$(readlink -f "$lib")" 2>/dev/null || dpkg -S "$lib" 2>/dev/null || echo "unowned: $lib" >&2
  done | cut -d: -f1 | sort -u | grep -v -E '^(libc6|libgcc-s1|libstdc\+\+6)$' || true
  rm -f "/tmp/docker-base-ldd.$$"
}

hash_of_recipe() {
  { echo "recipe $RECIPE_VERSION suite $SUITE"; packages; } | sha256sum | cut -c1-16
}

current_hash() {
  docker image inspect -f '{{ index .Config.Labels "org.proxfusion.base.hash" }}' "$IMAGE" 2>/dev/null || true
}

mode=build
case "${1:-}" in
  --force) mode=force ;;
  --check) mode=check ;;
  --derive) derive; exit 0 ;;
  "") ;;
  *) sed -n '2,17p' "$0" >&2; exit 2 ;;
esac

want=$(hash_of_recipe)
have=$(current_hash)
if [ "$mode" = check ]; then [ "$have" = "$want" ]; exit; fi
if [ "$mode" = build ] && [ "$have" = "$want" ]; then
  echo "docker-base: $IMAGE is current (hash $want)"
  exit 0
fi

MIRROR="${DEBIAN_MIRROR:-$(host_uri "$SUITE" | head -n1)}"
SECURITY="${DEBIAN_SECURITY_MIRROR:-$(host_uri "$SUITE-security" | head -n1)}"
MIRROR="${MIRROR:-http://deb.debian.org/debian}"
SECURITY="${SECURITY:-http://deb.debian.org/debian-security}"
echo "docker-base: building $IMAGE (hash $want) from $MIRROR"

command -v debootstrap >/dev/null 2>&1 || {
  "${SUDO[@]}" apt-get update -qq
  "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends debootstrap
}

# apt options of this host that the mirror may need (a snapshot mirror's Release files expire).
APT_OPTS=()
if apt-config dump 2>/dev/null | grep -q '^Acquire::Check-Valid-Until "false"'; then
  APT_OPTS+=(-o Acquire::Check-Valid-Until=false -o Acquire::Check-Date=false)
fi

root=$(mktemp -d /var/tmp/proxfusion-base.XXXXXX)
chmod 755 "$root"  # apt inside downloads as _apt
cleanup() {
  "${SUDO[@]}" umount "$root/proc" 2>/dev/null || true
  "${SUDO[@]}" rm -rf "$root"
}
trap cleanup EXIT

started=$(date +%s)
"${SUDO[@]}" debootstrap --variant=minbase "$SUITE" "$root" "$MIRROR" >"$root.log" 2>&1 || {
  tail -n 30 "$root.log" >&2; exit 1; }
rm -f "$root.log"

# Leave documentation and translations out of every package installed from here on.
"${SUDO[@]}" tee "$root/etc/dpkg/dpkg.cfg.d/01-proxfusion-nodoc" >/dev/null <<'EOF'
path-exclude=/usr/share/doc/*
path-include=/usr/share/doc/*/copyright
path-exclude=/usr/share/man/*
path-exclude=/usr/share/info/*
path-exclude=/usr/share/locale/*
path-exclude=/usr/share/lintian/*
EOF
# The image's apt sources: the same mirror, bookworm with its updates and security suites.
"${SUDO[@]}" rm -f "$root/etc/apt/sources.list"
"${SUDO[@]}" tee "$root/etc/apt/sources.list.d/debian.sources" >/dev/null <<EOF
Types: deb
URIs: $MIRROR
Suites: $SUITE $SUITE-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: $SECURITY
Suites: $SUITE-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
# No daemon starts inside the chroot.
printf '#!/bin/sh\nexit 101\n' | "${SUDO[@]}" tee "$root/usr/sbin/policy-rc.d" >/dev/null
"${SUDO[@]}" chmod 755 "$root/usr/sbin/policy-rc.d"
"${SUDO[@]}" mount -t proc proc "$root/proc"
"${SUDO[@]}" chroot "$root" apt-get "${APT_OPTS[@]}" update -qq
# shellcheck disable=SC2046
"${SUDO[@]}" chroot "$root" env DEBIAN_FRONTEND=noninteractive \
  apt-get "${APT_OPTS[@]}" install -y -qq --no-install-recommends $(packages) >/dev/null
"${SUDO[@]}" chroot "$root" apt-get clean
"${SUDO[@]}" umount "$root/proc"
"${SUDO[@]}" rm -rf "$root"/var/lib/apt/lists/* "$root"/var/cache/apt/* "$root"/var/cache/debconf/*-old \
  "$root"/var/log/* "$root"/usr/sbin/policy-rc.d "$root"/tmp/* "$root"/root/.cache
"${SUDO[@]}" mkdir -p "$root/var/lib/apt/lists/partial"

labels=(--change "LABEL org.proxfusion.base.hash=$want"
        --change "LABEL org.proxfusion.base.suite=$SUITE"
        --change "LABEL org.proxfusion.base.built=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
        --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8'
        --change 'CMD ["/bin/bash"]')
"${SUDO[@]}" tar -C "$root" --numeric-owner -c . | docker import "${labels[@]}" - "$IMAGE" >/dev/null
echo "docker-base: $IMAGE built in $(( $(date +%s) - started )) s," \
  "$(docker image inspect -f '{{ .Size }}' "$IMAGE" | awk '{ printf "%.0f MB", $1 / 1e6 }')"
