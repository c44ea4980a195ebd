"""Measured margins behind the thresholds in reference_scenes/task3.toml.

For every rubric check and metric: the worst figure over the correct pairs (they must pass),
the best figure over the planted mistakes that check must catch (they must fail), the
threshold in use and where it sits between them. Also the per-pixel shading tolerance, the
radiometry tolerance and the diagnosis engine's "explained" thresholds.

    python benchmarks/thresholds.py            # all variants and mutants, under a minute
"""

from __future__ import annotations

import math
import os
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from harness.judge.rubric import cases_of, load_rubric  # noqa: E402
from harness.judge.rubric_data import load_catalogue  # noqa: E402
from harness.submission.source import ShaderSource  # noqa: E402


@dataclass
class Margin:
    name: str  # check/metric or threshold key
    threshold: float
    worst_correct: float
    best_mistake: float
    mistake: str

    @property
    def inside(self) -> bool:
        return self.worst_correct < self.threshold < self.best_mistake


def pair(folder: Path):
    return (ShaderSource.from_file(next(folder.glob("*.vert"))), ShaderSource.from_file(next(folder.glob("*.frag"))))


def collect(check, shaders: Path = ROOT / "shaders", variants: bool = True):
    """check(folder) for every correct pair and labelled mistake: ({name: r}, {name: (code, r)})."""
    folders = [shaders / "reference"] + sorted(p for p in (shaders / "variants").iterdir() if p.is_dir())
    mutants = sorted(p for p in (shaders / "mutants").iterdir() if p.is_dir())
    good = {p.name: check(p) for p in folders} if variants else {}
    bad = {p.name: (tomllib.loads((p / "meta.toml").read_text())["code"], check(p)) for p in mutants}
    return good, bad


def _radiometry_error(r) -> float:
    return float(np.max(np.abs(np.array(r.fitted_scale) / np.array(r.expected_scale) - 1)))


def margins(suite, good: dict, bad: dict, bad_by_images: dict | None = None) -> list[Margin]:
    """``bad_by_images``: the mistakes checked with the images alone deciding the shading checks
    (``Checker(exact_inputs=False)``): the lighting hypotheses' margin (explain_shading) is
    measured there, since on exact inputs the fragment stage names those mistakes itself."""
    limits = {k: t.value for k, t in suite.thresholds.items()}
    rubric = load_rubric(suite)
    geometry = rubric.codes("geometry")  # the silhouette hypotheses: judged by explain_geometry
    brightness = rubric.codes("radiometry")  # explained by the fitted scale, not a hypothesis render
    unattached = load_catalogue().unattached  # no known mistake: the other side of the margin
    rows = []
    for spec in rubric.checks:
        for metric in spec.metrics:

            def worst(result, metric=metric, spec=spec):
                return max((c.metrics.get(metric, 0.0) for c in cases_of(spec, result)), default=0.0)

            caught = [(worst(r), name) for name, (code, r) in bad.items() if code in spec.codes and r.cases]
            shown = [x for x in caught if x[0] > limits[metric]]  # the mistakes this metric catches
            if shown:
                high, name = min(shown)
                rows.append(
                    Margin(f"{spec.id}/{metric}", limits[metric], max(worst(r) for r in good.values()), high, name)
                )
    p99 = max(c.metrics.get("shading_p99", 0.0) for r in good.values() for c in r.cases)
    if "per-vertex" in bad:
        subtle = max(c.metrics.get("shading_p99", 0.0) for c in bad["per-vertex"][1].cases)
        rows.append(Margin("shading_tolerance", limits["shading_tolerance"], p99, subtle, "per-vertex"))
    rad = [_radiometry_error(r) for r in good.values() if r.expected_scale]
    wrong = [(_radiometry_error(r), n) for n, (code, r) in bad.items() if code in brightness]
    if rad and wrong:
        rows.append(Margin("radiometry", limits["radiometry"], max(rad), *min(wrong)))
    by_images = bad_by_images if bad_by_images is not None else bad
    explained = [
        (r.main_diagnosis.score, n, code)
        for n, (code, r) in by_images.items()
        if r.main_diagnosis
        and r.main_diagnosis.code == code
        and r.main_diagnosis.score is not None
        and code not in brightness | unattached
    ]
    unexplained = [
        (r.main_diagnosis.score, n)
        for n, (code, r) in by_images.items()
        if code in unattached and r.main_diagnosis.score is not None
    ]
    mine = [(s, n) for s, n, c in explained if c not in geometry]
    if mine and unexplained:  # a lighting hypothesis that explains, against the closest that does not
        rows.append(Margin("explain_shading", limits["explain_shading"], max(mine)[0], *min(unexplained)))
    return rows


def main() -> int:
    from harness.judge.checker import Checker
    from harness.scene.suite import load_suite

    suite = load_suite()
    checker = Checker(suite)
    good, bad = collect(lambda folder: checker.check(*pair(folder)))
    images = Checker(suite, checker.renderer, exact_inputs=False)
    _, by_images = collect(lambda folder: images.check(*pair(folder)), variants=False)
    print(f"{len(good)} correct pairs, {len(bad)} planted mistakes, renderer {checker.renderer.renderer}\n")
    print(
        f"{'check/metric or threshold':34s} {'worst correct':>13s} {'threshold':>10s} "
        f"{'best mistake':>13s}  closest mistake"
    )
    for m in margins(suite, good, bad, by_images):
        ratio = m.best_mistake / m.threshold if m.threshold else math.inf
        where = "inside the margin" if m.inside else "OUTSIDE THE MARGIN"
        print(
            f"{m.name:34s} {m.worst_correct:13.3g} {m.threshold:10.3g} {m.best_mistake:13.3g}  "
            f"{m.mistake} ({ratio:.3g}x the threshold); {where}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
