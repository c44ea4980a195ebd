"""shader-harness: grades students' GLSL shader pairs for Assignment 3 "Going 3D".

The subpackages are the pipeline's stages, in the order a submission meets them. A stage
imports only from the stages it is allowed to (``tests/test_layers.py`` checks it):

    base         result, status, errors, atomic, imagefile, cachedir, allocator   what every stage shares
    scene        transforms, solids, suite                  pure mathematics and scene data, no GL
    submission   source, unpack, discovery, cpp, includes   files of a hand-in, no GL
    program      compile, introspect, naming, binding, render  the student's program on GL
    reference    image, exr, analytic, pyrender_child, cache   what the images should be
    judge        compare, crosscheck, calibration, checker, rubric, diagnosis  verdicts
    report       text, html, class_index, junit, gradescope, images  output, no GL
    batch        task, worker, process, run, store          a class, isolated per student
    commands, cli                                            the command line

    scene, submission  <- base
    program            <- base, scene, submission
    reference          <- base, scene
    judge              <- base, scene, submission, program, reference
    report             <- base, submission
    batch              <- everything above
    commands, cli      <- everything
"""

import os as _os

__version__ = "0.1.0"

# One BLAS thread, set before numpy is first imported (a value the user set is kept; a child the
# harness starts inherits it). The harness's products are small (3-vectors, dot products over a
# few 100,000 pixels), and on 2 cores OpenBLAS's threads only contend with llvmpipe's and with the
# other worker: measured on the 2-core CI machine, a 383,000-long dot product took 7.9 ms threaded
# and 0.4 ms on one thread; the first check of a process 1.3-1.4 s, and 0.75-0.86 s on one thread.
# One thread also sums in one order, whatever the machine's core count.
_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

# llvmpipe (Mesa's CPU driver, the CI's and most students' GL) on its calling thread, and LLVM
# without its optimization passes: the harness draws some 150 small images per check, where
# handing each 256x256 draw to rasterizer threads costs more than it gains, and every program a
# check builds (the student's, the vertex capture, the fragment probes) is compiled at its first
# draw. Measured on the 2-core CI machine: a check 188 -> 172 ms (threads), a first check of a new
# program 196 -> 151 ms (LLVM passes; 6-8 programs per check), the 40 renders no slower. Every
# image of the 77 bundled pairs is bit-identical either way (benchmarks/README.md (7)). A value
# the user set is kept; other drivers ignore both.
_os.environ.setdefault("LP_NUM_THREADS", "0")
_os.environ.setdefault("GALLIVM_PERF", "nopt")

# The C allocator keeps what the process frees (harness/allocator.py): before any image is made.
from harness.allocator import keep_freed_memory as _keep_freed_memory  # noqa: E402

_keep_freed_memory()
