"""`harness render VERT FRAG --case ID -o out.png`: the student's image of one case.

Bindings are found and calibrated exactly as `harness check` does. The format follows the
extension (OpenImageIO): ``.png`` 8 bit by a plain clamp, ``.exr`` float.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from harness.cli import EXIT_FAIL, EXIT_PASS
from harness.commands import add_case_image_arguments
from harness.errors import ConfigurationError, UsageError, check_output_path, given, unwritten
from harness.report.sanitize import for_terminal as t


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("vertex", type=given(optional=False), metavar="VERT", help="vertex shader file")
    p.add_argument("fragment", type=given(optional=False), metavar="FRAG", help="fragment shader file")
    add_case_image_arguments(p, ".png, .exr, ...")
    p.add_argument("--bindings", type=given(), default=None, help="TOML file mapping input names to roles")


def run(args) -> int:
    from harness.scene.suite import DEFAULT_SUITE, load_suite
    from harness.submission.source import ShaderSource

    for f in (args.vertex, args.fragment):
        if not Path(f).is_file():
            raise UsageError(f"{f}: no such file")
        if not os.access(f, os.R_OK):
            raise UsageError(f"{f}: cannot be read (permission denied)")
    out = Path(args.output)
    if not out.suffix:
        raise UsageError(f"{out}: give a file extension (.png for 8 bit, .exr for float)")
    check_output_path(out, "-o")
    suite = load_suite(DEFAULT_SUITE if args.suite is None else args.suite)  # checked whole before anything is rendered
    try:
        suite.case(args.case)
    except KeyError as e:
        raise UsageError(e.args[0]) from None
    bindings = None
    if args.bindings is not None:
        from harness.program.binding import load_bindings_file

        bindings = load_bindings_file(args.bindings)
    from harness.imagefile import write_image
    from harness.judge.checker import Checker
    from harness.program.compile import BuildError

    try:
        image = Checker(suite).render_case(
            ShaderSource.from_file(args.vertex), ShaderSource.from_file(args.fragment), args.case, bindings
        )
    except ConfigurationError as e:  # the bindings file does not fit this program, or one is needed
        raise UsageError(f"{args.bindings}: {e}" if args.bindings is not None else str(e)) from None
    except BuildError as e:
        from harness.report.text import error_lines

        for err in e.errors:  # the student's file names and the driver's messages, escaped
            for line in error_lines(err):
                print(f"harness render: {line}", file=sys.stderr)
        return EXIT_FAIL
    try:
        write_image(out, image, {"harness:case_id": args.case})
    except OSError as e:
        raise unwritten("-o", out, e) from None  # a full disk: exit 3, "no space left on DIR"
    print(f"{t(out)}: {t(args.case)} ({image.shape[1]}x{image.shape[0]})")
    return EXIT_PASS
