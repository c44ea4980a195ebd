#!/usr/bin/env bash
# Gradescope autograder setup (runs once, as root, while the image is built; network available).
# The autograder zip holds setup.sh, run_autograder and the harness source under source/.
# Gradescope unpacks it to /autograder/source.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive

apt-get update -q
# Python, and Mesa's software OpenGL (llvmpipe) through EGL: no GPU, no display.
apt-get install -y -q --no-install-recommends \
  python3 python3-venv python3-pip libegl1 libgl1 libgl1-mesa-dri libegl-mesa0

python3 -m venv /autograder/venv
/autograder/venv/bin/pip install -q --upgrade pip
/autograder/venv/bin/pip install -q /autograder/source/source

# Fail the image build now rather than every submission later: the harness must start and
# find a renderer.
PYOPENGL_PLATFORM=egl /autograder/venv/bin/harness --version
