#!/usr/bin/env bash
# Install the Debian packages the project needs when they are missing (only as root with apt).
# Usage: tools/sysdeps.sh [xvfb]
set -u
pkgs=""
have_lib() { ldconfig -p 2>/dev/null | grep -q "$1"; }
have_lib libEGL.so.1 || pkgs="$pkgs libegl1"
have_lib libGL.so.1 || pkgs="$pkgs libgl1"
have_lib libxkbcommon.so.0 || pkgs="$pkgs libxkbcommon0"
have_lib libfontconfig.so.1 || pkgs="$pkgs libfontconfig1"
have_lib libdbus-1.so.3 || pkgs="$pkgs libdbus-1-3"
have_lib libglib-2.0.so.0 || pkgs="$pkgs libglib2.0-0"
python3 -c "import venv, ensurepip" 2>/dev/null || pkgs="$pkgs python3-venv"
if [ "${1:-}" = "xvfb" ]; then
  command -v xvfb-run >/dev/null || pkgs="$pkgs xvfb xauth"
  for l in libxcb-cursor.so.0 libxcb-icccm.so.4 libxcb-keysyms.so.1 libxcb-shape.so.0 libxkbcommon-x11.so.0 libxcb-render-util.so.0 libxcb-image.so.0; do
    have_lib "$l" || pkgs="$pkgs $(echo "$l" | sed -E 's/\.so\.([0-9]+)$/\1/; s/^lib//; s/^/lib/')"
  done
fi
[ -z "$pkgs" ] && exit 0
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  echo "Installing Debian packages:$pkgs"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null 2>&1 || true
  apt-get install -y -qq $pkgs >/dev/null 2>&1 || echo "warning: could not install:$pkgs"
else
  echo "warning: missing Debian packages:$pkgs (install them with apt as root)"
fi
exit 0
