"""Two trees graded at the same time, one per core: `python benchmarks/side_by_side.py BEFORE [AFTER]`.

This machine's speed drifts by 10 % and more between minutes, so two gradings one after the
other compare badly (about ±5 %). Graded at once, each `harness grade --jobs 1` pinned to a core
of its own, both see the same machine: an A/A pair agrees to within about 0.5 %. The cores are
swapped between rounds. Each tree gets a harness cache of its own (references, G-buffers),
filled by one grading of each first, and each round a Mesa shader cache of its own, empty (a
first grading) or, with `--rerun`, the one that grading left. BEFORE and AFTER are checkouts
(e.g. `git worktree add /tmp/before <commit>`); AFTER defaults to this tree.

    python benchmarks/side_by_side.py /tmp/before --rounds 4 --no-reports
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from run import DRIVER, ROOT, make_batch  # noqa: E402


def _start(tree: Path, tmp: Path, name: str, core: int, reports: bool) -> subprocess.Popen:
    """``tree``'s grading of the batch in ``tmp``, pinned to ``core``, with caches of its own."""
    out = tmp / f"out-{name}"
    shutil.rmtree(out, ignore_errors=True)
    batch = tmp / "batch"
    env = {
        **os.environ,
        **DRIVER,
        "PYTHONPATH": str(tree),
        "MESA_SHADER_CACHE_DIR": str(tmp / f"mesa-{name}"),
        "HARNESS_CACHE_DIR": str(tmp / f"cache-{name}"),  # the two trees' reference packs apart
    }
    cmd = [sys.executable, "-m", "harness", "grade", str(batch), "--out", str(out), "--jobs", "1"]
    return subprocess.Popen(
        cmd + ([] if reports else ["--no-reports"]),
        cwd=tree,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        preexec_fn=lambda: os.sched_setaffinity(0, {core}),  # its workers inherit the core
    )


def _tasks_cpu(out: Path) -> float:
    with sqlite3.connect(out / "results.sqlite") as db:
        return sum(
            float(json.loads(t).get("cpu_s") or 0.0) for (t,) in db.execute("SELECT timings_json FROM submissions")
        )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path, nargs="?", default=ROOT)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--batch", type=int, default=50, help="submissions (default 50)")
    ap.add_argument("--no-reports", action="store_true")
    ap.add_argument("--rerun", action="store_true", help="keep the Mesa caches the warm-up gradings filled (a rerun)")
    args = ap.parse_args()
    if len(os.sched_getaffinity(0)) < 2:
        raise SystemExit("side_by_side needs 2 cores: one for each tree")
    cores = sorted(os.sched_getaffinity(0))[:2]
    trees = {"before": args.before.resolve(), "after": args.after.resolve()}
    with tempfile.TemporaryDirectory(prefix="side-by-side-") as tmp:
        tmp = Path(tmp)
        make_batch(tmp / "batch", args.batch)
        warm = [_start(t, tmp, k, c, not args.no_reports) for (k, t), c in zip(trees.items(), cores)]
        for p in warm:  # references made, and for --rerun the Mesa caches filled
            p.wait()
        ratios = []
        for r in range(args.rounds):
            order = cores if r % 2 == 0 else cores[::-1]
            if not args.rerun:
                for k in trees:
                    shutil.rmtree(tmp / f"mesa-{k}", ignore_errors=True)
            t0 = time.perf_counter()
            procs = {k: _start(t, tmp, k, c, not args.no_reports) for (k, t), c in zip(trees.items(), order)}
            walls: dict[str, float] = {}
            while len(walls) < len(procs):  # each one's own end, whichever ends first
                for k, p in procs.items():
                    if k not in walls and p.poll() is not None:
                        walls[k] = time.perf_counter() - t0
                        if p.returncode not in (0, 1):  # 1: some submission failed, as the batch's do
                            raise SystemExit(f"the {k} tree's grading exited {p.returncode}")
                time.sleep(0.01)
            cpu = {k: _tasks_cpu(tmp / f"out-{k}") for k in trees}
            ratios.append(walls["after"] / walls["before"])
            print(
                f"round {r + 1}: before {walls['before']:.2f} s (core {order[0]}, tasks' CPU {cpu['before']:.2f} s), "
                f"after {walls['after']:.2f} s (core {order[1]}, tasks' CPU {cpu['after']:.2f} s): "
                f"{100 * (ratios[-1] - 1):+.1f} %"
            )
        print(f"after / before, mean of {len(ratios)} rounds: {100 * (sum(ratios) / len(ratios) - 1):+.1f} % wall")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
