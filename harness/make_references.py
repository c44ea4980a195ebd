"""`python -m harness.make_references` (`make references`): the bundled references made afresh.

Renders every source's references of the default suite in a private temporary cache (with the
bundle turned off, so nothing comes from it or from the user's cache), cross-checks them as a
check does (:meth:`harness.judge.checker.Checker.disagreements`, which keeps its verdict as a
note), and writes both into ``harness/data/references/`` (:mod:`harness.reference.bundle`).
Run it after changing the suite or the code that makes references; ``tests/test_bundle.py``
fails until then. It refuses to ship references that disagree: fix the harness first.

It sits at the top of the package, beside the command line, because it needs the judge (the
cross-check), which the reference stage may not import.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> int:
    from harness.reference import bundle

    p = argparse.ArgumentParser(prog="python -m harness.make_references", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=bundle.BUNDLE_DIR, help=f"folder to write (default {bundle.BUNDLE_DIR})")
    args = p.parse_args(argv)
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    tmp = tempfile.mkdtemp(prefix="harness-make-references-")
    saved = {k: os.environ.get(k) for k in ("HARNESS_CACHE_DIR", "HARNESS_NO_BUNDLE")}
    os.environ.update(HARNESS_CACHE_DIR=tmp, HARNESS_NO_BUNDLE="1")
    try:
        from harness.judge.checker import Checker
        from harness.scene.suite import load_suite

        suite = load_suite()
        checker = Checker(suite)
        t0 = time.perf_counter()
        verdict = checker.disagreements()  # renders every source at once, as a cold check does
        print(
            f"rendered {len(checker.reference_sources)} x {len(suite.cases)} references and cross-checked them in "
            f"{time.perf_counter() - t0:.1f} s"
        )
        if verdict:
            for cid, why in verdict.items():
                print(f"  {cid}: {'; '.join(why)}", file=sys.stderr)
            print("the references disagree: the harness is wrong there; nothing written", file=sys.stderr)
            return 1
        (note,) = Path(tmp, "notes").glob("*.json")  # the checker's note, named by its key
        assert json.loads(note.read_text(encoding="utf-8")) == verdict
        refs = {s: checker.references(s) for s in checker.reference_sources}
        args.out.mkdir(parents=True, exist_ok=True)
        for source, by_case in refs.items():
            path = bundle.write(args.out, source, suite.cases, by_case)
            back = bundle.references(suite.cases, source, args.out)  # read back: exactly what was rendered
            assert list(back) == [c.id for c in suite.cases]
            for cid, r in by_case.items():
                for f in ("shade", "depth", "coverage"):
                    assert np.array_equal(getattr(back[cid], f), getattr(r, f)), (source, cid, f)
            print(f"{path}: {path.stat().st_size} bytes")
        path = bundle.write_note(args.out, note.stem, verdict)
        print(f"{path}: the cross-check's verdict (no disagreement); code hash {bundle.code_hash()}")
        return 0
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    raise SystemExit(main())
