#!/usr/bin/env bash
# Installs every Debian 12 package proxfusion needs to build, test and run. Idempotent: when all
# are installed it changes nothing (and does not touch the network); otherwise it runs
# `apt-get update` first, then installs only what is missing. Uses sudo when not root.
# It also raises the kernel's cap on socket buffers to 4 MiB when it is lower (see below).
set -euo pipefail

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

# The `loopback` DDS profile (tests, the demo) carries 4.9 MB point clouds over UDP on 127.0.0.1
# in 64 KB fragments; with the kernel's default cap on socket buffers (208 KB) a cloud's
# fragments overflow the receiver and whole clouds are lost. Raise the cap (until the next boot;
# this script runs before every build, test and demo) when it is lower than 4 MiB.
for key in rmem_max wmem_max; do
  file="/proc/sys/net/core/$key"
  current=$(cat "$file" 2>/dev/null || echo 0)
  if [ "$current" -lt 4194304 ]; then
    if echo 4194304 | $SUDO tee "$file" >/dev/null 2>&1; then
      echo "setup: net.core.$key raised from $current to 4194304"
    else
      echo "setup: warning: could not raise net.core.$key ($current); large clouds over UDP may be lost" >&2
    fi
  fi
done

PACKAGES=(
  build-essential cmake ninja-build pkg-config ccache
  libfastrtps-dev libfastcdr-dev fastddsgen
  libeigen3-dev libpcl-dev libopencv-dev libapriltag-dev libopenni2-dev
  libprotobuf-dev protobuf-compiler
  libgtest-dev libgmock-dev libbenchmark-dev
)

missing=()
for package in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages are installed"
  exit 0
fi

echo "setup: installing ${missing[*]}"
$SUDO apt-get update
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
echo "setup: done"
