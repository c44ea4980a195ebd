#!/usr/bin/env bash
# Installs the system packages the harness needs and a fresh Debian/Ubuntu machine lacks:
# Mesa's EGL and llvmpipe driver (headless rendering), Python's venv module, and Chromium
# (the report tests open reports in a real browser). As root it installs them with apt; as
# anyone else it stops at once and prints the exact command. Nothing is done when all is there.
#
#   scripts/system-packages.sh          # what `make run` needs
#   scripts/system-packages.sh --test   # and what `make test` needs (Chromium)
set -euo pipefail
PYTHON=${PYTHON:-python3}

need=()
ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1' || need+=(libegl1)
ldconfig -p 2>/dev/null | grep -q 'libGL.so.1' || need+=(libgl1)
compgen -G '/usr/lib/*/dri/swrast_dri.so' >/dev/null || compgen -G '/usr/lib/*/libgallium*.so' >/dev/null \
  || need+=(libgl1-mesa-dri libegl-mesa0)
"$PYTHON" -c 'import ensurepip, venv' 2>/dev/null || need+=(python3-venv)
if [ "${1:-}" = "--test" ]; then
  command -v chromium >/dev/null || command -v chromium-browser >/dev/null || need+=(chromium)
fi
[ ${#need[@]} -eq 0 ] && exit 0

cmd="apt-get update && apt-get install -y --no-install-recommends ${need[*]}"
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
  echo "shader-harness needs system packages that are missing: ${need[*]}" >&2
  if command -v apt-get >/dev/null; then
    echo "install them as root, then run this again:  sudo sh -c '$cmd'" >&2
  else
    echo "this is not a Debian/Ubuntu machine: install the equivalents of ${need[*]} with its package manager" >&2
  fi
  exit 1
fi
echo "installing ${need[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -q
apt-get install -y -q --no-install-recommends "${need[@]}"
