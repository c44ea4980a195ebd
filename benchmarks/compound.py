"""How often today's harness judges a check as a TA would: `python benchmarks/compound.py`.

Runs `python -m harness check VERT FRAG --json` (a subprocess per pair, cwd the repository root,
PYOPENGL_PLATFORM=egl) on every pair of `shaders/compound/` and, unless `--no-mutants`, of
`shaders/mutants/`, and compares each labelled rubric check with the result:

* compound pairs: `meta.toml` `[expected]` gives per check id "pass", "fail" or "not-assessed";
* mutants: their `code` implies the labels: the check of rubric.toml that owns the code fails,
  every other check passes (the single planted mistake costs its own check only), with the
  exceptions listed in MUTANT_LABELS below (the build gate, `unexplained`, `unlit`, and mutants
  whose fragment shader hard-codes c_d or E_L, where radiometry is not assessed).

What the harness said is read from `checks[]`: "not-assessed" where `assessed` is false, else
"pass" or "fail" from `passed`; "error" where the harness gave no JSON. It prints a table
(pair, check, expected, got, agree, the diagnosis the harness charged the check with) and, at
the end, how many labels agree: 73.1 % before the vertex stage was judged on its own, 93.8 %
with it, 100 % (341 of 341) since the fragment stage is judged on exact inputs (2026-12-16);
tests/test_check.py asserts each label. Exit status 0 always: this is a measurement.

Options: `--no-mutants`, `--only NAME` (substring of a pair's folder name, repeatable),
`--jobs N` (pairs checked at once, default 1), `--failing` (print only disagreeing rows),
`--json FILE` (write every row and the summary).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
COMPOUND = ROOT / "shaders" / "compound"
MUTANTS = ROOT / "shaders" / "mutants"
RUBRIC = ROOT / "reference_scenes" / "rubric.toml"
VALUES = ("pass", "fail", "not-assessed")
TIMEOUT_S = 600

# Mutants whose labels are not simply "own check fails, the rest pass". Each entry replaces or
# removes labels after the rule is applied (None: not labelled, nothing to compare).
GATE = {"builds": "fail"}  # the build gate fails: nothing else is judged, so nothing else is labelled
MUTANT_LABELS: dict[str, dict[str, str | None]] = {
    "compile-error": "gate",
    "link-error": "gate",
    "binding": "gate",
    "core-profile": "gate",
    "too-slow": "gate",
    # debug output abs(n): not Lambert, and no light at all; the vertex stage is right
    "unexplained": {
        "builds": "pass",
        "transform": "pass",
        "normals": "pass",
        "lambert": "fail",
        "point-light": "fail",  # abs(n) does not change when the light moves: no point light (issue 25)
        "model-matrix": None,
        "radiometry": None,
    },
    # flat u_color: no light, so no point light earns its check (dependence before credit,
    # issue 25) and there is no c_d E_L / pi product to judge
    "unlit": {"point-light": "fail", "radiometry": None},
    # c_d or E_L hard-coded in the fragment (or vertex) shader: radiometry is not assessed
    "light-directional": {"radiometry": "not-assessed"},
    "matrix-transposed": {"radiometry": "not-assessed"},
    "normals-untransformed": {"radiometry": "not-assessed"},
    "per-vertex": {"radiometry": "not-assessed"},
}


def rubric_checks() -> tuple[list[str], dict[str, str]]:
    """Check ids in rubric order, and diagnosis code -> owning check id."""
    doc = tomllib.loads(RUBRIC.read_text(encoding="utf-8"))
    ids = [c["id"] for c in doc["check"]]
    owner = {code: c["id"] for c in doc["check"] for code in c.get("codes", [])}
    return ids, owner


def compound_labels(meta: dict, ids: list[str]) -> dict[str, str]:
    exp = meta.get("expected", {})
    bad = {k: v for k, v in exp.items() if k not in ids or v not in VALUES}
    if bad:
        raise SystemExit(f"bad [expected] entries {bad}")
    return {c: exp[c] for c in ids if c in exp}


def mutant_labels(name: str, meta: dict, ids: list[str], owner: dict[str, str]) -> dict[str, str]:
    special = MUTANT_LABELS.get(name, {})
    if special == "gate":
        return dict(GATE)
    code = meta.get("code", name)
    labels = {c: "pass" for c in ids}
    if code in owner:
        labels[owner[code]] = "fail"
    for check, value in special.items():
        if value is None:
            labels.pop(check, None)
        else:
            labels[check] = value
    return labels


def find_pairs(args, ids, owner) -> list[dict]:
    pairs = []
    sets = [("compound", COMPOUND)] + ([] if args.no_mutants else [("mutant", MUTANTS)])
    for kind, base in sets:
        for d in sorted(p for p in base.iterdir() if (p / "meta.toml").is_file()):
            if args.only and not any(s in d.name for s in args.only):
                continue
            meta = tomllib.loads((d / "meta.toml").read_text(encoding="utf-8"))
            if kind == "compound":
                labels = compound_labels(meta, ids)
            else:
                labels = mutant_labels(d.name, meta, ids, owner)
            pairs.append(
                {
                    "kind": kind,
                    "name": d.name,
                    "dir": d,
                    "labels": labels,
                    "mistakes": meta.get("mistakes", [meta["code"]] if "code" in meta else []),
                }
            )
    return pairs


def run_check(pair: dict) -> dict:
    d = pair["dir"]
    cmd = [
        sys.executable,
        "-m",
        "harness",
        "check",
        str((d / "task3.vert").relative_to(ROOT)),
        str((d / "task3.frag").relative_to(ROOT)),
        "--json",
    ]
    env = {**os.environ, "PYOPENGL_PLATFORM": "egl"}
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=TIMEOUT_S)
        out, err = p.stdout, p.stderr
    except subprocess.TimeoutExpired:
        out, err = "", f"timed out after {TIMEOUT_S} s"
    wall = time.perf_counter() - t0
    try:
        result = json.loads(out)
    except json.JSONDecodeError:
        tail = (err or out).strip().splitlines()[-1:] or ["no output"]
        return {"error": tail[0][:200], "wall_s": wall}
    return {"result": result, "wall_s": wall}


def got_of(check: dict) -> str:
    if check.get("assessed") is False:
        return "not-assessed"
    return "pass" if check.get("passed") else "fail"


def compare(pair: dict, outcome: dict) -> list[dict]:
    rows = []
    checks = {}
    if "result" in outcome:
        checks = {c["id"]: c for c in outcome["result"].get("checks", [])}
    for check, expected in pair["labels"].items():
        c = checks.get(check)
        if c is None:
            got, diag = "error", outcome.get("error", "check missing from the result")
        else:
            got = got_of(c)
            diag = (c.get("diagnosis") or {}).get("code") or ""
        rows.append(
            {
                "kind": pair["kind"],
                "pair": pair["name"],
                "check": check,
                "expected": expected,
                "got": got,
                "agree": got == expected,
                "diagnosis": diag,
            }
        )
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--no-mutants", action="store_true", help="only shaders/compound/")
    ap.add_argument("--only", action="append", default=[], metavar="NAME", help="pairs whose folder name contains NAME")
    ap.add_argument("--jobs", type=int, default=1, help="pairs checked at once (default 1)")
    ap.add_argument("--failing", action="store_true", help="print only the rows that disagree")
    ap.add_argument("--json", metavar="FILE", help="write every row and the summary as JSON")
    args = ap.parse_args()

    ids, owner = rubric_checks()
    pairs = find_pairs(args, ids, owner)
    if not pairs:
        print("no pairs found")
        return 0
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max(1, args.jobs)) as pool:
        outcomes = list(pool.map(run_check, pairs))

    rows: list[dict] = []
    w_pair = max(len(p["name"]) for p in pairs) + 2
    header = f"{'pair':<{w_pair}}{'check':<14}{'expected':<14}{'got':<14}{'agree':<7}harness diagnosis"
    print(header)
    print("-" * len(header))
    for pair, outcome in zip(pairs, outcomes):
        pr = compare(pair, outcome)
        rows += pr
        shown = [r for r in pr if not (args.failing and r["agree"])]
        for r in shown:
            name = r["pair"] if r["kind"] == "compound" else f"mutant/{r['pair']}"
            print(
                f"{name:<{w_pair}}{r['check']:<14}{r['expected']:<14}{r['got']:<14}"
                f"{'yes' if r['agree'] else 'NO':<7}{r['diagnosis']}"
            )
        if shown:
            print()

    def figure(sel: list[dict]) -> str:
        n = len(sel)
        k = sum(r["agree"] for r in sel)
        return f"{k}/{n} = {100.0 * k / n:.1f} %" if n else "none"

    summary: dict = {"labels": len(rows), "agree": sum(r["agree"] for r in rows)}
    print("summary")
    for kind in ("compound", "mutant"):
        sel = [r for r in rows if r["kind"] == kind]
        if not sel:
            continue
        names = {r["pair"] for r in sel}
        whole = {n for n in names if all(r["agree"] for r in sel if r["pair"] == n)}
        print(f"  {kind + ' labels':<22}{figure(sel)}   pairs judged entirely as labelled: {len(whole)}/{len(names)}")
        summary[kind] = {
            "labels": len(sel),
            "agree": sum(r["agree"] for r in sel),
            "pairs": len(names),
            "pairs_all_agree": len(whole),
        }
    print("  by check (all pairs):")
    for check in ids:
        sel = [r for r in rows if r["check"] == check]
        if sel:
            exp_fail = [r for r in sel if r["expected"] == "fail"]
            exp_pass = [r for r in sel if r["expected"] == "pass"]
            print(
                f"    {check:<14}{figure(sel):<20}  expected fail judged fail {figure(exp_fail):<18}"
                f"expected pass judged pass {figure(exp_pass)}"
            )
    errors = sorted({r["pair"] for r in rows if r["got"] == "error"})
    if errors:
        print(f"  harness gave no result for: {', '.join(errors)}")
    print(f"  ALL LABELS AGREE: {figure(rows)}   ({len(pairs)} pairs, {time.perf_counter() - t0:.0f} s)")
    summary["percent"] = 100.0 * summary["agree"] / max(1, summary["labels"])
    if args.json:
        Path(args.json).write_text(json.dumps({"rows": rows, "summary": summary}, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    try:
        main()
    except SystemExit as e:  # a bad meta.toml: say so, still exit 0 (a measurement, not a test)
        if e.code not in (None, 0):
            print(e.code, file=sys.stderr)
    sys.exit(0)
