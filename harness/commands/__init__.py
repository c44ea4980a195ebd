"""One module per `harness` subcommand: add_arguments(parser) and run(args) -> exit code."""

from __future__ import annotations

import argparse

from harness.errors import given


def add_case_image_arguments(p: argparse.ArgumentParser, formats: str) -> None:
    """``--case``, ``-o/--output`` and ``--suite``: the options of a command that writes one case's image."""
    p.add_argument(
        "--case",
        type=given("a case id", optional=False),
        required=True,
        metavar="ID",
        help="case id (see `harness scenes`)",
    )
    p.add_argument(
        "-o",
        "--output",
        type=given(optional=False),
        required=True,
        metavar="FILE",
        help=f"output image ({formats})",
    )
    p.add_argument(
        "--suite", type=given(), default=None, help="scene suite TOML (default: reference_scenes/task3.toml)"
    )
