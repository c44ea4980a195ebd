"""Numbers, points and durations as the reports print them (one spelling in every page)."""

from __future__ import annotations

import math

from harness.report.sanitize import clean
from harness.result import CheckResult


def fmt_num(v: object, digits: int = 4) -> str:
    """A metric value: integers as they are, others to ``digits`` significant digits."""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    try:
        f = float(v)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return clean(v)
    if math.isnan(f):
        return "NaN"
    if math.isinf(f):
        return "∞" if f > 0 else "−∞"
    if f == int(f) and abs(f) < 1e9:
        return str(int(f))
    return f"{f:.{digits}g}"


def fmt_points(v: float) -> str:
    """Rubric points, rounded to hundredths (6 / 6, 2.5 / 4)."""
    return fmt_num(round(float(v), 2), 6)


def fmt_seconds(s: float) -> str:
    """A duration a person reads at a glance: 21 ms, 2.6 s, 3 min 5 s."""
    s = float(s)
    if s < 1:
        return f"{s * 1000:.0f} ms"
    if s < 120:
        return f"{s:.1f} s"
    return f"{int(s // 60)} min {s % 60:.0f} s"


def total_time(result: CheckResult) -> float:
    """The run's total time: its ``total`` timing, else the sum of its steps."""
    t = result.timings or {}
    if "total" in t:
        return float(t["total"])
    return float(sum(float(v) for v in t.values() if isinstance(v, (int, float))))


def listed(value: object) -> list:
    """A recorded list as a list; anything else (missing, a string, a number) as an empty one."""
    return list(value) if isinstance(value, (list, tuple)) else []


def _count(value: object) -> int | None:
    return value if isinstance(value, int) and not isinstance(value, bool) else None


def charged_to(term: dict) -> str:
    """The rubric check a fragment term is charged to: it has a code and a check, is not
    correct and not minor (a harmless deviation is not charged); "" otherwise."""
    check = term.get("check")
    if term.get("minor") is True or not term.get("code") or not check or term.get("correct") is True:
        return ""
    return str(check)


def term_tail(term: dict) -> str:
    """What follows a fragment term's words in every report: ``(minor)``, ``→ check`` or ""."""
    if term.get("minor") is True:
        return "(minor)"
    check = charged_to(term)
    return f"→ {check}" if check else ""


def exact_cases_line(stage: dict) -> str:
    """``N of M cases match eq. (7) on exact inputs`` from a fragment stage's ``cases``; "" where
    it records no such counts."""
    cases = stage.get("cases")
    if not isinstance(cases, dict):
        return ""
    total, passed = _count(cases.get("total")), _count(cases.get("passed"))
    if total is None or passed is None:
        return ""
    return f"{passed} of {total} cases match eq. (7) on exact inputs"


def source_where(source: object) -> str:
    """``file:line`` of a finding's ``source`` ({file, line, excerpt}), "" where it has none."""
    if isinstance(source, dict) and source.get("file") and source.get("line"):
        return f"{source['file']}:{source['line']}"
    return ""


def exact_brightness(result) -> list | None:
    """c_d E_L / pi per channel of the fragment shader on exact inputs, where the fragment stage
    measured it and the harness set c_d and E_L (the report's one brightness factor), else None."""
    stage = (getattr(result, "stages", None) or {}).get("fragment")
    found = stage.get("brightness") if isinstance(stage, dict) else None
    if not isinstance(found, list) or getattr(result, "expected_scale", None) is None:
        return None
    return found
