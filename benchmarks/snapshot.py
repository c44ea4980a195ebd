"""Every result of the reference, the variants and the mutants, to compare before and after a change.

A refactor must not change a grade. This writes what `harness check --json` says of each pair
(status, score, every check and its diagnosis, every case's metrics, calibration choices, the
fitted scale, the error kinds), reduced to what must stay the same, and compares two such files:
discrete fields exactly, metrics within 1e-6 (float32 rounding of a reordered sum).

    python benchmarks/snapshot.py -o before.json
    python benchmarks/snapshot.py -o after.json --compare before.json     # exit 1 on a difference

It runs the installed command (`python -m harness`), so it works on any version of the layout.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TOLERANCE = 1e-6


def pairs(shaders: Path = ROOT / "shaders") -> dict[str, Path]:
    folders = [shaders / "reference"]
    for group in ("variants", "mutants", "compound"):
        if (shaders / group).is_dir():
            folders += sorted(p for p in (shaders / group).iterdir() if p.is_dir())
    return {f"{p.parent.name}/{p.name}": p for p in folders}


def _flat_metrics(metrics: dict) -> dict[str, float]:
    """Metrics per source, whether nested ({"pyrender": {...}}) or suffixed ("name@pyrender")."""
    out = {}
    for key, value in metrics.items():
        if isinstance(value, dict):
            out.update({f"{k}@{key}": v for k, v in value.items()})
        else:
            out[key] = value
    return out


def essentials(doc: dict) -> dict:
    cases = {c["id"]: {"passed": c["passed"], "metrics": _flat_metrics(c["metrics"])} for c in doc["cases"]}
    for c in doc["cases"]:  # per-source metrics kept beside the case
        cases[c["id"]]["metrics"].update(_flat_metrics({k: v for k, v in c.get("by_source", {}).items()}))
    return {
        "status": doc["status"],
        "passed": doc["passed"],
        "score": doc["score"],
        "max_score": doc["max_score"],
        "checks": [
            {
                "id": c["id"],
                "passed": c["passed"],
                "points": c["points"],
                "assessed": c["assessed"],
                "diagnosis": (c.get("diagnosis") or {}).get("code"),
            }
            for c in doc["checks"]
        ],
        "interpretation": doc.get("interpretation", {}),
        "fitted_scale": doc.get("fitted_scale"),
        "expected_scale": doc.get("expected_scale"),
        "errors": sorted(e["kind"] for e in doc.get("errors", [])),
        "not_assessed": doc.get("not_assessed", []),
        "cases": cases,
    }


def snapshot() -> dict[str, dict]:
    env = dict(os.environ, PYOPENGL_PLATFORM="egl")
    out = {}
    for name, folder in pairs().items():
        vert, frag = next(folder.glob("*.vert")), next(folder.glob("*.frag"))
        proc = subprocess.run(
            [sys.executable, "-m", "harness", "check", str(vert), str(frag), "--json"],
            capture_output=True,
            text=True,
            env=env,
            cwd=ROOT,
        )
        if proc.returncode not in (0, 1):
            raise SystemExit(f"{name}: exit {proc.returncode}\n{proc.stderr[-2000:]}")
        out[name] = essentials(json.loads(proc.stdout))
    return out


def differences(a, b, where: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        found = [f"{where}/{k}: only in {'before' if k in a else 'after'}" for k in sorted(set(a) ^ set(b))]
        for k in sorted(set(a) & set(b)):
            found += differences(a[k], b[k], f"{where}/{k}")
        return found
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{where}[{i}]")]
    if isinstance(a, float) and isinstance(b, float) and not isinstance(a, bool):
        same = (math.isnan(a) and math.isnan(b)) or abs(a - b) <= TOLERANCE
        return [] if same else [f"{where}: {a} -> {b}"]
    return [] if a == b else [f"{where}: {a!r} -> {b!r}"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", type=Path, required=True)
    ap.add_argument("--compare", type=Path, help="an earlier snapshot: report every difference")
    args = ap.parse_args()
    now = snapshot()
    args.output.write_text(json.dumps(now, indent=1, sort_keys=True))
    print(f"{len(now)} pairs -> {args.output}")
    if args.compare:
        before = json.loads(args.compare.read_text())
        new = sorted(set(now) - set(before))  # pairs added since (new fixtures) are not differences
        if new:
            print(f"{len(new)} pairs new since {args.compare}, not compared: {', '.join(new)}")
        diffs = differences(before, {k: v for k, v in now.items() if k in before})
        print("\n".join(diffs[:200]) or "identical")
        return 1 if diffs else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
