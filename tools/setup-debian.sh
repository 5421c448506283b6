#!/usr/bin/env bash
# Installs everything sae needs to build and test on Debian 12 (run as root, or with sudo present).
set -euo pipefail
packages=(cmake ninja-build g++ clang clang-14 libclang-rt-14-dev libeigen3-dev libopencv-dev zlib1g-dev catch2
  python3-yaml) # python3-yaml: the scale-out test reads the Kubernetes manifest (tests/scale_out)
# --cross-aarch64: also the aarch64 cross compiler and qemu-user, for the cross-aarch64 preset.
if [ "${1:-}" = "--cross-aarch64" ]; then
  packages+=(g++-aarch64-linux-gnu qemu-user)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  as_root=()
  [ "$(id -u)" -ne 0 ] && as_root=(sudo)
  "${as_root[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
