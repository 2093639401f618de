#!/usr/bin/env bash
# Install the system libraries the course needs when they are missing (Debian).
#   - EGL + Mesa: VTK (PyVista) segfaults headless without an OpenGL provider.
#   - bubblewrap: the hardened grader runs student code in its own namespaces.
#   - fonts-noto-cjk: Chinese key terms in figures (animlib/data/matplotlibrc falls back to it).
# Usage: tools/system-deps.sh [--browser]   (--browser adds Debian's chromium)
set -euo pipefail

need=()
have_lib() { ldconfig -p 2>/dev/null | grep -q "$1"; }
have_lib 'libEGL.so.1' || need+=(libegl1)
have_lib 'libEGL_mesa.so.0' || need+=(libegl-mesa0)
[ -e /usr/lib/x86_64-linux-gnu/dri/swrast_dri.so ] || [ -n "$(ls /usr/lib/*/dri/*swrast* 2>/dev/null)" ] || need+=(libgl1-mesa-dri)
command -v bwrap >/dev/null 2>&1 || need+=(bubblewrap)
[ -n "$(ls /usr/share/fonts/opentype/noto/NotoSansCJK-Regular.ttc 2>/dev/null)" ] || need+=(fonts-noto-cjk)
if [ "${1:-}" = "--browser" ]; then
  command -v chromium >/dev/null 2>&1 || need+=(chromium)
fi

if [ ${#need[@]} -eq 0 ]; then
  exit 0
fi
echo "system-deps: installing ${need[*]}"
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO=sudo; else
    echo "system-deps: need root to install ${need[*]}; install them with your package manager" >&2
    exit 1
  fi
else
  SUDO=
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${need[@]}"
