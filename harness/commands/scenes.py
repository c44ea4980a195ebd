"""`harness scenes [--suite FILE]`: the suite's cases, one line each."""

from __future__ import annotations

import argparse
import json
import sys

from harness.cli import EXIT_PASS
from harness.errors import given
from harness.report.sanitize import for_terminal as t


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--suite", type=given(), default=None, help="scene suite TOML (default: reference_scenes/task3.toml)"
    )
    p.add_argument("--json", action="store_true", help="print the cases as a JSON list")


def _solids(case) -> str:
    names = [i.solid for i in case.instances]
    out = []
    for n in dict.fromkeys(names):
        k = names.count(n)
        out.append(n if k == 1 else f"{k}x {n}")
    return "+".join(out)


def run(args) -> int:
    from harness.scene.suite import DEFAULT_SUITE, load_suite

    suite = load_suite(DEFAULT_SUITE if args.suite is None else args.suite)
    rows = [
        {"id": c.id, "solids": _solids(c), "viewport": f"{c.width}x{c.height}", "purpose": c.purpose}
        for c in suite.cases
    ]
    if args.json:
        json.dump(rows, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return EXIT_PASS
    rows = [{k: t(v) for k, v in r.items()} for r in rows]  # a suite file's text, escaped for the terminal
    wid = max(len(r["id"]) for r in rows)
    wso = max(len(r["solids"]) for r in rows)
    print(f"suite {t(suite.name)} ({t(suite.path)}): {len(rows)} renders")
    print(f"{'ID':<{wid}}  {'SOLID(S)':<{wso}}  {'VIEWPORT':<8}  PURPOSE")
    for r in rows:
        print(f"{r['id']:<{wid}}  {r['solids']:<{wso}}  {r['viewport']:<8}  {r['purpose']}")
    return EXIT_PASS
