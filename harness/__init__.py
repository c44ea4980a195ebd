"""shader-harness: grades students' GLSL shader pairs for Assignment 3 "Going 3D".

The subpackages are the pipeline's stages, in the order a submission meets them. A stage
imports only from the stages it is allowed to (``tests/test_layers.py`` checks it):

    base         result, status, errors, atomic, imagefile, cachedir   what every stage shares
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

__version__ = "0.1.0"
