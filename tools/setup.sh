#!/usr/bin/env bash
# Installs the Debian packages bendray needs that are missing, then the scene assets
# (tools/fetch_assets.sh; BENDRAY_SKIP_ASSETS=1 skips them). Idempotent; silent when
# everything is already there. Run as root (or with sudo available).
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libembree-dev libtbb-dev libglm-dev
  libopenimageio-dev openimageio-tools libopenexr-dev libpng-dev
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers vulkan-tools glslang-tools
  clang-format libassimp-dev libtomlplusplus-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libglfw3-dev libimgui-dev xvfb xdotool x11-utils x11-apps
  python3-matplotlib python3-numpy python3-openimageio
  gyoto-bin python3-gyoto python3-astropy   # Gyoto.* tests (tools/gyoto_compare.py --emission)
  slurm-wlm munge
  chromium
)
if [ "${BENDRAY_SETUP_EXTRA:-}" != "" ]; then
  # shellcheck disable=SC2206
  packages+=(${BENDRAY_SETUP_EXTRA})
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${#missing[@]} missing package(s): ${missing[*]}"
  sudo_cmd=()
  if [ "$(id -u)" != "0" ]; then sudo_cmd=(sudo); fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# Scene assets (HDR skies, Stanford meshes; docs/backgrounds.md, ASSETS credits in
# docs/gallery.md) into the git-ignored assets/ folder. Optional: scenes that need them
# are skipped by the tests, with the missing file named, when they could not be fetched.
if [ "${BENDRAY_SKIP_ASSETS:-0}" != 1 ]; then
  bash "$(dirname "${BASH_SOURCE[0]}")/fetch_assets.sh" --meshes ||
    echo "setup: warning: scene assets could not be fetched (tools/fetch_assets.sh --meshes);" \
      "scenes that need them are skipped" >&2
fi
