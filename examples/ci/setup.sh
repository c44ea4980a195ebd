#!/usr/bin/env bash
# Gradescope autograder setup (runs once, as root, while the image is built; network available).
# The autograder zip holds setup.sh, run_autograder and the harness source under source/.
# Gradescope unpacks it to /autograder/source. AUTOGRADER (default /autograder) moves all of it,
# as the harness's own test of this script does.
set -euo pipefail
AUTOGRADER=${AUTOGRADER:-/autograder}
SOURCE=${HARNESS_SOURCE:-$AUTOGRADER/source/source}

# Mesa's software OpenGL (llvmpipe) through EGL, Python's venv: installed with apt where missing.
"$SOURCE/scripts/system-packages.sh"

python3 -m venv "$AUTOGRADER/venv"
"$AUTOGRADER/venv/bin/pip" install -q --upgrade pip
# a plain (non-editable) install, as users get it: the wheel carries the scenes, rubric and templates
"$AUTOGRADER/venv/bin/pip" install -q "$SOURCE"

# Fail the image build now rather than every submission later: the harness must start, find its
# data and grade the reference solution with full marks.
cd "$AUTOGRADER"
PYOPENGL_PLATFORM=egl "$AUTOGRADER/venv/bin/harness" --version
PYOPENGL_PLATFORM=egl "$AUTOGRADER/venv/bin/harness" check \
  "$SOURCE/shaders/reference/task3.vert" "$SOURCE/shaders/reference/task3.frag" >/dev/null
