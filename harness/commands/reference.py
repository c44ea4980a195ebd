"""`harness reference --case ID -o ref.exr [--source analytic|pyrender]`: a reference image.

The format follows the file extension, through OpenImageIO: ``.exr`` is float32 with channels
shade, depth, coverage and the case's identity in the header (the cache's own format); any
other extension (``.png``, ``.tif``, ...) gets the shade as an 8-bit grey image.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from harness.cli import EXIT_PASS
from harness.commands import add_case_image_arguments
from harness.errors import UsageError, check_output_path, unwritten
from harness.report.sanitize import for_terminal as t


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_case_image_arguments(p, ".exr, .png, ...")
    p.add_argument(
        "--source",
        choices=("analytic", "pyrender"),
        default="analytic",
        help="analytic ray cast (default) or the pyrender rasterizer",
    )
    p.add_argument("--no-cache", action="store_true", help="compute afresh in a private cache")


def run(args) -> int:
    import tempfile

    from harness.reference.cache import get_references
    from harness.reference.exr import write_reference_exr
    from harness.scene.suite import DEFAULT_SUITE, load_suite

    suite = load_suite(DEFAULT_SUITE if args.suite is None else args.suite)  # checked whole before anything is rendered
    try:
        case = suite.case(args.case)
    except KeyError as e:
        raise UsageError(e.args[0]) from None
    out = Path(args.output)
    if not out.suffix:
        raise UsageError(f"{out}: give a file extension (.exr for float, .png for 8-bit grey)")
    check_output_path(out, "-o")  # a folder, under a file, unwritable or too long: before the work
    if args.no_cache:
        with tempfile.TemporaryDirectory(prefix="harness-ref-") as tmp:
            ref = get_references([case], args.source, tmp)[case.id]
    else:
        ref = get_references([case], args.source)[case.id]
    try:
        if out.suffix.lower() == ".exr":
            write_reference_exr(out, ref, case, args.source)
        else:
            from harness.imagefile import write_image

            write_image(out, ref.shade, {"harness:case_id": case.id, "harness:source": args.source})
    except OSError as e:
        raise unwritten("-o", out, e) from None  # a full disk: exit 3, "no space left on DIR"
    print(f"{t(out)}: {t(args.source)} reference of {t(case.id)} ({case.width}x{case.height})")
    return EXIT_PASS
