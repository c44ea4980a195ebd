#!/usr/bin/env bash
# Installs the system packages the harness needs and a fresh Debian/Ubuntu machine lacks:
# Mesa's EGL and llvmpipe driver (headless rendering), Python's venv module, and Chromium
# (the report tests open reports in a real browser). As root it installs them with apt; as
# anyone else it stops at once and prints the exact command. Nothing is done when all is there.
#
#   scripts/system-packages.sh          # what `make run` needs
#   scripts/system-packages.sh --test   # and what `make test` needs (Chromium, and --host's)
#   scripts/system-packages.sh --host   # and what grading a hand-in's C++ needs (--framework):
#                                       # g++, EGL/GL and X11 key headers, bubblewrap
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
  # tests/test_handin_labels.py compiles the test hand-ins against the framework's own x11 layer
  [ -e /usr/include/X11/Xlib.h ] || need+=(libx11-dev)
  [ -e /usr/include/GL/glx.h ] || need+=(libgl-dev)
fi
if [ "${1:-}" = "--test" ] || [ "${1:-}" = "--host" ]; then
  # harness/host: g++ builds the hand-in; libegl-dev (EGL headers and libEGL.so to link), the
  # framework's GL/gl.h needs no system GL header but libopengl-dev gives the recorder-less test
  # build its libOpenGL.so; x11proto-dev holds X11/keysym.h (the framework's input header);
  # binutils' addr2line names a crash's lines; bubblewrap is the sandbox.
  command -v g++ >/dev/null || need+=(g++)
  [ -e /usr/include/EGL/egl.h ] || need+=(libegl-dev)
  ldconfig -p 2>/dev/null | grep -q 'libOpenGL.so ' || [ -e /usr/lib/x86_64-linux-gnu/libOpenGL.so ] \
    || compgen -G '/usr/lib/*/libOpenGL.so' >/dev/null || need+=(libopengl-dev)
  [ -e /usr/include/X11/keysym.h ] || need+=(x11proto-dev)
  command -v addr2line >/dev/null || need+=(binutils)
  command -v bwrap >/dev/null || need+=(bubblewrap)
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
