"""Score a checked submission against the rubric data (``reference_scenes/rubric.toml``).

Checks are judged by their cases' metrics; a diagnosis that explains the images moves the
deduction to the check its mistake belongs to, so one mistake costs one check's points.

Where the vertex stage was captured (:mod:`harness.judge.stages`), the checks it owns are
decided there (by family: geometry, normals, and a shading check that owns no mistake), and
where it has a mistake of its own the shading checks are charged only for what is left under
it (:class:`~harness.judge.stages.ShadingUnderVertex`): a vertex-stage mistake costs its own
check, not the shading it spoils.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from harness.judge.brightness import CODE as UNPHYSICAL
from harness.judge.brightness import magnitude_error, times, unphysical
from harness.judge.rubric_data import (
    SHADED_FAMILIES,
    MinorDeviation,
    Rubric,
    RubricCheck,
    RubricError,
    load_catalogue,
    load_rubric,
    rubric_path,
)
from harness.result import CaseResult, CheckItem, CheckResult, Diagnosis
from harness.scene.suite import Suite

if TYPE_CHECKING:
    from harness.judge.extra_terms import ExtraTerms
    from harness.judge.fragment_evidence import FragmentEvidence
    from harness.judge.stages import Decision, ShadingUnderVertex, VertexEvidence

__all__ = ["RubricError", "cases_of", "grade", "load_rubric", "rubric_path"]


def _case_ok(case: CaseResult, keys: list[str], limits: dict[str, float]) -> bool:
    """A case passes a check's metrics against some reference (analytic or pyrender)."""
    return any(all(m.get(k, math.inf) <= limits[k] for k in keys) for m in [case.metrics, *case.by_source.values()])


def cases_of(check: RubricCheck, result: CheckResult) -> list[CaseResult]:
    """The result's cases a check judges, in the result's order."""
    return [c for c in result.cases if check.selects(c.id, c.group)]


def grade(
    result: CheckResult,
    suite: Suite,
    diagnosis: Diagnosis | None = None,
    explained: bool = False,
    stages: VertexEvidence | None = None,
    fragment: FragmentEvidence | None = None,
    extra: ExtraTerms | None = None,
) -> None:
    """``extra``: the terms behind zero-fed uniforms found on exact inputs (judge.extra_terms),
    priced as their [[minor]] entry whatever the images say."""
    rubric = load_rubric(suite)
    result.not_assessed = list(rubric.not_assessed)
    gate_error = next((e for e in result.errors if e.kind in rubric.gate_codes), None)
    items: list[CheckItem] = []
    limits = {k: t.value for k, t in suite.thresholds.items()}
    for spec in rubric.checks:
        item = CheckItem(spec.id, spec.title, True, spec.points, spec.points)
        if gate_error is not None:  # nothing else can be judged: every check scores 0
            item.passed = False
            if spec.gate:
                item.diagnosis = diagnosis
        elif spec.requires == "expected_scale":
            if result.expected_scale is None:
                # the shader's colours are its own constants: the TA judges this by reading it
                item.assessed = False
                result.not_assessed.append(
                    f"{spec.title}: your shader's colours are constants, "
                    "so the harness cannot see c_d, E_L and the 1/pi"
                )
            else:
                item.passed = not any(e.kind == "radiometry" for e in result.errors)
        elif spec.metrics:
            cases = cases_of(spec, result)
            item.cases = [c.id for c in cases]
            failing = [c.id for c in cases if not _case_ok(c, list(spec.metrics), limits)]
            item.passed = not failing
            item.cases = failing or item.cases
        items.append(item)
    decided: dict[str, Decision] = {}
    if gate_error is None and stages is not None:
        decided = _decide(items, rubric, stages, result)
    if gate_error is None and diagnosis is not None:
        under = stages.shading if stages is not None else None
        _attribute(items, rubric, diagnosis, explained, decided, under)
        if under is not None:
            _under_vertex(items, rubric, under, decided, result, suite)
        _radiometry(items, rubric, diagnosis if explained and under is None else None, result, suite)
    if stages is not None:
        result.stages["vertex"] = stages.to_json(decided)
    minor = _minor_of(rubric, stages, fragment) if gate_error is None and fragment is not None else {}
    seen_minor = bool(minor)  # a term behind a zero-fed uniform is not in the images: it explains none of them
    if gate_error is None and extra is not None:
        _extra_minor(rubric, extra, minor)
    if gate_error is None and fragment is not None:
        decided_f = _decide_fragment(items, rubric, fragment, stages, result, set(minor))
        result.stages["fragment"] = fragment.to_json(decided_f)
    if gate_error is None:
        _brightness(items, rubric, result, suite)
        explaining = diagnosis if explained else None
        lost = _unexplained(items, rubric, result, suite, stages, explaining, seen_minor, fragment)
        if diagnosis is not None:  # the last grading of a check: what is still unexplained says so
            _name_unexplained([i for i in items if i.id in lost], rubric, result, suite, stages)
    for item in items:
        if not item.passed or not item.assessed:
            item.points = 0.0
        for m in minor.get(item.id, []):
            cost = ""
            if item.passed and item.assessed and m.cost >= 1.0:
                _whole_check(item, m, extra)
                continue
            if item.passed and item.assessed:
                item.points = round(item.max_points * (1.0 - m.cost), 6)
                cost = f" ({item.max_points - item.points:g} points deducted)" if m.cost else " (no points deducted)"
            item.notes.append(m.note + cost)
    result.checks = items
    # checks the harness cannot judge are left to the TA: out of the automatic total
    result.max_score = float(sum(i.max_points for i in items if i.assessed))
    result.score = float(sum(i.points for i in items))
    result.passed = gate_error is None and all(i.passed for i in items if i.assessed)
    if result.status != "error":
        result.status = "passed" if result.passed else "failed"


def _decide(items: list[CheckItem], rubric: Rubric, stages: VertexEvidence, result: CheckResult) -> dict[str, Decision]:
    """The checks the vertex stage decides, decided: its verdict replaces the images'."""
    decided = {}
    for spec, item in zip(rubric.checks, items):
        d = stages.decision(spec)
        if d is None:
            continue
        decided[spec.id] = d
        if d.open and not item.passed:
            continue  # failing in the images: the diagnosis says whether that is the normal's
        if d.passed and not item.passed and spec.family == "geometry":
            stages.note(
                f"gl_Position is right at every vertex, yet the silhouettes or depth differ in {len(item.cases)} "
                f"cases: {_LOST_FRAGMENTS}"
            )
        item.passed = d.passed
        if d.passed:
            item.cases = [c.id for c in cases_of(spec, result)]
        else:
            item.diagnosis = d.diagnosis
    return decided


def _decide_fragment(
    items: list[CheckItem],
    rubric: Rubric,
    fragment: FragmentEvidence,
    stages: VertexEvidence | None,
    result: CheckResult,
    explained: set[str],
) -> dict[str, Decision]:
    """The checks the fragment stage decides on exact inputs: its verdict replaces whatever the
    images (and the lighting hypotheses) said, since a vertex-stage mistake cannot reach it."""
    decided = {}
    vertex_codes = stages.codes if stages is not None else ()
    for spec, item in zip(rubric.checks, items):
        d = fragment.decision(spec, result)
        if d is None:
            continue
        v = stages.decision(spec) if stages is not None else None
        if v is not None and not v.passed:
            continue  # the vertex stage's mistake (a normal, a position without M): its diagnosis stays
        if spec.family == "normals" and v is None and d.passed:
            continue  # no normal handed on and nothing wrong on exact inputs: the images decide
        if d.passed and spec.metrics:
            d = _uncatalogued(spec, fragment, result) or d
        decided[spec.id] = d
        images_failed = not item.passed
        item.passed, item.assessed = d.passed, True
        item.diagnosis = None if d.passed else d.diagnosis
        result.not_assessed = [n for n in result.not_assessed if not n.startswith(f"{spec.title}:")]
        if d.passed:
            item.cases = [c.id for c in cases_of(spec, result)]
            if spec.family == "radiometry":
                result.errors = [e for e in result.errors if e.kind != "radiometry"]
            if images_failed and spec.metrics and spec.id not in explained:
                off = [c.id for c in cases_of(spec, result) if not c.passed]
                elsewhere = fragment.elsewhere(spec.id)  # its own mistakes charged to other checks
                owed = list(dict.fromkeys([*vertex_codes, *elsewhere]))
                whose = "its" if len(owed) == 1 else "their"
                fed_as = list(stages.fed_as) if stages is not None else []
                why = (
                    f"because of {', '.join(owed)} (charged to {whose} own check)"
                    if owed
                    else f"because of {', '.join(fed_as)}, which is none of the quantities the harness knows "
                    "(charged to its own check)"
                    if fed_as
                    else "though each stage on its own computes what the assignment asks"
                )
                said = "your fragment shader is right here"
                if elsewhere:
                    said = "your fragment shader's part of this check is right"
                if off:
                    item.notes.append(
                        f"Judged on exact inputs: {said}. The end-to-end renders "
                        f"differ in {len(off)} of this check's cases {why}."
                    )
    return decided


def uncharged_terms(fragment: FragmentEvidence | None) -> list[str]:
    """The fragment stage's deviations from eq. (7) that no catalogue entry names (no code, not
    minor, not eq. 7's own term), in words: a 1/r² falloff, say. Measured, charged to no check."""
    if fragment is None or not fragment.decides:
        return []
    return [
        t.words
        for t in fragment.stage.terms
        if t.code is None and not t.minor and t.correct is not True and t.term != "diffuse"
    ]


def _uncatalogued(spec: RubricCheck, fragment: FragmentEvidence, result: CheckResult) -> Decision | None:
    """A check the fragment stage would pass though its own cases fail on exact inputs, where the
    response holds a term no catalogued mistake names: the explanation does not account for those
    cases, so the check fails with what was measured (issue 25: no false pass)."""
    from harness.judge.stages import Decision

    terms = uncharged_terms(fragment)
    if not terms:
        return None
    fs = fragment.stage
    off = [c.id for c in cases_of(spec, result) if c.id in fs.cases and not fs.cases[c.id].passed]
    if not off:
        return None
    entry = load_catalogue().get("unexplained")
    message = (
        f"On exact inputs your fragment shader computes {'; '.join(terms)}: not eq. (7), and no known mistake; "
        f"{len(off)} of this check's cases differ from eq. (7) on exact inputs."
    )
    evidence = [f"your fragment shader on exact inputs: {w}" for w in terms] + [
        f"failing on exact inputs: {', '.join(off[:6])}{' ...' if len(off) > 6 else ''}"
    ]
    return Decision(False, message, Diagnosis("unexplained", message, entry.hint, evidence))


def _minor_of(
    rubric: Rubric, stages: VertexEvidence | None, fragment: FragmentEvidence | None
) -> dict[str, list[MinorDeviation]]:
    """Check id -> the minor deviations the stages show that rubric.toml prices for it."""
    from harness.judge.fragment_evidence import minor_deviations

    out: dict[str, list[MinorDeviation]] = {}
    for deviation in minor_deviations(stages, fragment):
        m = rubric.minor_deviation(deviation)
        if m is not None:
            out.setdefault(m.check, []).append(m)
    return out


def _whole_check(item: CheckItem, m: MinorDeviation, extra: ExtraTerms | None) -> None:
    """A ``[[minor]]`` the course prices at the whole check is that check's mistake: it fails,
    with the catalogue's diagnosis of what was found (an extra term behind a uniform: ``ambient``,
    ``specular``) where the term fit names it, else the deviation's own id and note."""
    from harness.judge.extra_terms import MINOR

    item.passed, item.points = False, 0.0
    if extra is None or m.id != MINOR:
        item.diagnosis = Diagnosis(m.id, m.note, "", [f"the course prices {m.id} at the whole check"])
        return
    detail = extra.detail()  # the note ends with it (_extra_minor): said once, as the evidence
    entry = load_catalogue().get(extra.codes[0]) if extra.codes else None
    code, hint = (extra.codes[0], entry.hint) if entry is not None else (m.id, _EXTRA_HINT)
    item.diagnosis = Diagnosis(code, m.note.removesuffix(f" {detail}"), hint, [detail])
    if extra.where:  # the first statement that uses the uniforms: what the student changes
        w = extra.where[0]
        item.diagnosis.file, item.diagnosis.line, item.diagnosis.excerpt = w.file, w.line, w.excerpt


_EXTRA_HINT = "Eq. (7) has one term, L_o = c_d / pi * E_L * max(n . l, 0): remove the others, not only their strength."


def _extra_minor(rubric: Rubric, extra: ExtraTerms, minor: dict[str, list[MinorDeviation]]) -> None:
    from dataclasses import replace

    from harness.judge.extra_terms import MINOR

    m = rubric.minor_deviation(MINOR)
    if m is not None:
        minor.setdefault(m.check, []).append(replace(m, note=f"{m.note} {extra.detail()}"))


def _attribute(
    items: list[CheckItem],
    rubric: Rubric,
    diagnosis: Diagnosis,
    explained: bool,
    decided: dict[str, Decision] | None = None,
    under: ShadingUnderVertex | None = None,
) -> None:
    owner_check = rubric.owner(diagnosis.code)
    owner = owner_check.id if owner_check is not None else None
    shaded = rubric.ids(*SHADED_FAMILIES)
    decided = decided or {}
    # shading checks failing in the images beside the ones the vertex stage decided
    others = any(not i.passed for i in items if i.id in shaded and i.id not in decided)
    for item in items:
        d = decided.get(item.id)
        if d is not None and d.open and not item.passed:
            # a right normal handed on unnormalized, and the images fail the check: charged
            # where the images are explained by its own mistake (normalization), excused where
            # by another's, where the vertex stage errs (its images are spoiled) or where other
            # shading checks fail too (a mistake of theirs, not seen to be the normal's); where
            # it alone fails, unexplained, it stays failed
            if explained and item.id == owner:
                item.diagnosis = diagnosis
            elif explained or others or under is not None:
                item.passed = True
            else:
                item.diagnosis = diagnosis
            continue
        if d is not None:
            # the vertex stage decided it; an explained mistake it cannot see still costs it,
            # and a failure it cannot name (no known product) takes the images' diagnosis
            if item.id == owner and explained and item.passed:
                item.passed, item.diagnosis = False, diagnosis
            elif not item.passed and item.diagnosis is None:
                item.diagnosis = diagnosis
            continue
        if under is not None:
            continue  # judged under the student's vertex stage: _under_vertex
        if item.id == owner and explained:
            item.passed = False
        if item.passed:
            continue
        if explained and owner in shaded and item.id in shaded and item.id != owner:
            # only shading differs, and the diagnosed mistake accounts for it
            item.passed = True
            continue
        item.diagnosis = diagnosis


def _under_vertex(
    items: list[CheckItem],
    rubric: Rubric,
    under: ShadingUnderVertex,
    decided: dict[str, Decision],
    result: CheckResult,
    suite: Suite,
) -> None:
    """The checks the vertex stage does not decide, charged for what is left of the images'
    differences under the student's own vertex stage: nothing (they failed only as its
    consequence: they pass), one known mistake (its own check fails, the others pass), or no
    known mistake (they keep the images' verdict). Where nothing of the shading is visible under
    it they cannot be judged: left to the TA."""
    shaded = rubric.ids(*SHADED_FAMILIES)
    radiometry = rubric.ids("radiometry")
    specs = {c.id: c for c in rubric.checks}
    code = under.diagnosis.code if under.diagnosis is not None and under.explained else None
    owner_check = rubric.owner(code) if code else None
    owner = owner_check.id if owner_check is not None else None
    for item in items:
        if under.normalization and under.explained and specs[item.id].family == "normals":
            # the shading is explained only with the normal left unnormalized: the fragment
            # shader's part of the normals check
            item.passed = False
            item.diagnosis = _normalization(under)
            continue
        if item.id in decided:
            continue
        if item.id == owner:
            item.passed, item.diagnosis = False, under.diagnosis
            continue
        if item.passed:
            continue
        if item.id not in shaded:
            continue
        if not under.visible:
            item.assessed = False
            result.not_assessed.append(
                f"{specs[item.id].title}: not judged from the images: {under.unseen}; your TA grades it"
            )
            continue
        if under.explained:
            if item.id in radiometry:
                wrong = _brightness_off(under.scale, result, suite)
                if wrong is not None:
                    item.diagnosis = wrong
                    continue
            item.passed = True
            continue
        item.diagnosis = under.diagnosis


def _normalization(under: ShadingUnderVertex) -> Diagnosis:
    entry = load_catalogue().get("normalization")
    what = under.diagnosis.code if under.diagnosis is not None else "eq. (7) as written"
    evidence = [f"the images are explained by {what} only with {under.given}"]
    return Diagnosis("normalization", entry.message, entry.hint, evidence)


def _radiometry(
    items: list[CheckItem], rubric: Rubric, diagnosis: Diagnosis | None, result: CheckResult, suite: Suite
) -> None:
    """A radiometry check excused by an explained lighting mistake is charged after all where
    that mistake's own fit shows the brightness off too (a missing 1/pi besides)."""
    if diagnosis is None or diagnosis.scale is None:
        return
    for item in items:
        if item.id in rubric.ids("radiometry") and item.passed and item.assessed:
            if any(e.kind == "radiometry" for e in result.errors):
                wrong = _brightness_off(diagnosis.scale, result, suite)
                if wrong is not None:
                    item.passed, item.diagnosis = False, wrong


def _brightness_off(scale: list[float] | None, result: CheckResult, suite: Suite) -> Diagnosis | None:
    """The brightness-scale diagnosis where a fitted c_d E_L / pi is off the harness-set one, else None."""
    if scale is None or result.expected_scale is None:
        return None
    if magnitude_error(scale, result.expected_scale) <= suite.threshold("radiometry"):
        return None
    ratio = np.abs(np.asarray(scale, float)) / np.asarray(result.expected_scale, float)
    r = float(np.median(ratio))
    known = {"missing 1/pi": np.pi, "divided by pi twice": 1 / np.pi}
    what = next((k for k, v in known.items() if abs(r / v - 1) < 0.03), None)
    entry = load_catalogue().get("brightness-scale")
    words = times(scale, result.expected_scale, suite)  # never a nonsense factor
    message = entry.message + f" {words[0].upper()}{words[1:]}" + (f": {what}." if what else ".")
    fitted = np.round(scale, 4).tolist()
    evidence = [f"eq. (7) fitted to your images (with the mistake found) gives c_d E_L / pi = {fitted}"]
    return Diagnosis("brightness-scale", message, entry.hint, evidence, float(abs(r - 1)))


# ------------------------------------------------------------------ what no finding accounts for
_LOST_FRAGMENTS = (
    "fragments are lost or moved after the vertex transform (a discard or gl_FragDepth in the fragment "
    "shader, or a gl_ClipDistance or gl_CullDistance the vertex shader writes)"
)


def _brightness(items: list[CheckItem], rubric: Rubric, result: CheckResult, suite: Suite) -> None:
    """A brightness no light gives (:mod:`harness.judge.brightness`: negative, black or white on a
    screen) fails the check that owns it, whatever the stages say of the shading's shape. A
    negative brightness of the right size costs that check only: radiometry judges the size."""
    found = unphysical(result.fitted_scale, suite)
    owner = rubric.owner(UNPHYSICAL)
    if found is None or owner is None:
        return
    entry = load_catalogue().get(UNPHYSICAL)
    diagnosis = Diagnosis(UNPHYSICAL, f"{entry.message} {found.words[0].upper()}{found.words[1:]}.", entry.hint)
    right_size = result.expected_scale is not None and result.fitted_scale is not None
    right_size = right_size and magnitude_error(result.fitted_scale, result.expected_scale) <= suite.threshold(
        "radiometry"
    )
    specs = {c.id: c for c in rubric.checks}
    for item in items:
        if item.id == owner.id:
            if item.passed or not item.assessed or item.diagnosis is None:
                item.passed, item.assessed, item.diagnosis = False, True, diagnosis
                result.not_assessed = [n for n in result.not_assessed if not n.startswith(f"{owner.title}:")]
            elif item.diagnosis.code != UNPHYSICAL:  # failing for a mistake of its own: the finding besides
                item.notes.append(found.words[0].upper() + found.words[1:] + ".")
        elif specs[item.id].family == "radiometry" and found.kind == "negative" and right_size and item.assessed:
            item.passed, item.diagnosis = True, None  # the sign is charged above; the size is right
            result.errors = [e for e in result.errors if e.kind != "radiometry"]


def _geometric_metrics(rubric: Rubric) -> list[str]:
    return sorted({m for c in rubric.of_family("geometry") for m in c.metrics})


def _unexplained(
    items: list[CheckItem],
    rubric: Rubric,
    result: CheckResult,
    suite: Suite,
    stages: VertexEvidence | None,
    explaining: Diagnosis | None,
    minor: bool,
    fragment: FragmentEvidence | None = None,
) -> set[str]:
    """The re-synthesis rule (issues 24 and 25): a check passes only where its cases pass end to
    end, or where a finding accounts for the cases that fail. A silhouette or depth that differs
    is accounted for by a mistake of the geometry family only (the vertex stage's, a failing
    geometry check, an explaining geometry hypothesis); a shading that differs also by any other
    mistake charged to a check, a minor deviation, a brightness no light gives, or a lighting
    hypothesis that explains the images. Where the stages say each is right and the images still
    differ (a gl_ClipDistance, a discard), the stages cannot overrule the cases: the check fails.
    Returns the checks it failed."""
    limits = {k: t.value for k, t in suite.thresholds.items()}
    specs = {c.id: c for c in rubric.checks}
    geometry_codes = rubric.codes("geometry")
    vertex_codes = set(stages.codes) if stages is not None else set()
    failing = [i for i in items if not i.passed and i.assessed and not specs[i.id].gate]
    geometric = (
        bool(vertex_codes & geometry_codes)
        or any(specs[i.id].family == "geometry" for i in failing)
        or (explaining is not None and explaining.code in geometry_codes)
    )
    under = stages.shading if stages is not None else None
    refitted = explaining is not None or (under is not None and under.explained)  # fits that redraw the images
    if fragment is not None and fragment.decides:
        # the explanation is the vertex outputs as identified and the response fitted on exact
        # inputs: it re-synthesizes the renders only where every output is identified (then the
        # feeder handing them on is the student's own vertex stage, vertex for vertex) and every
        # deviation it holds is charged to a check or a catalogued minor one
        shading = geometric or refitted or (_identified(stages) and _charged(fragment) and (bool(failing) or minor))
    else:  # the fragment stage not judged on exact inputs: the stages' findings as before
        shading = (
            geometric
            or bool(vertex_codes)
            or bool(failing)
            or minor
            or refitted
            or unphysical(result.fitted_scale, suite) is not None
        )
    silhouette = _geometric_metrics(rubric)
    overruled = set()
    for item in items:
        spec = specs[item.id]
        if not (item.passed and item.assessed and spec.metrics):
            continue
        bad = [c for c in cases_of(spec, result) if not _case_ok(c, list(spec.metrics), limits)]
        lost = [c for c in bad if not _case_ok(c, silhouette, limits)]
        if (lost and not geometric) or (bad and not lost and not shading):
            item.passed, item.diagnosis = False, None
            item.cases = [c.id for c in bad]
            overruled.add(item.id)
    return overruled


def _identified(stages: VertexEvidence | None) -> bool:
    """Every output of the vertex stage (gl_Position too) identified at every vertex captured."""
    if stages is None or not stages.ok:
        return False
    # an unidentified output fed as its use allows is charged to its meaning's check: accounted for
    return all(o.identified or o.name in stages.fed_as for o in [stages.stage.position, *stages.stage.outputs])


def _charged(fragment: FragmentEvidence) -> bool:
    """Every deviation the fragment stage measured is named by a catalogued mistake or minor
    deviation (a term no entry names fails the checks whose exact-input cases it spoils:
    :func:`_uncatalogued`), and no residual is left."""
    return fragment.stage.exact and not any(t.term == "residual" for t in fragment.stage.terms)


def _name_unexplained(
    items: list[CheckItem], rubric: Rubric, result: CheckResult, suite: Suite, stages: VertexEvidence | None
) -> None:
    """A check failed by :func:`_unexplained` (no diagnosis) named in words: what differs, and
    what the stages found right."""
    entry = load_catalogue().get("unexplained")
    position_right = stages is not None and stages.ok and bool(stages.stage.position.correct)
    limits = {k: t.value for k, t in suite.thresholds.items()}
    silhouette = _geometric_metrics(rubric)
    for item in items:
        cases = [c for c in result.cases if c.id in item.cases]
        n = len(cases)
        if position_right and any(not _case_ok(c, silhouette, limits) for c in cases):
            message = (
                f"Your images have missing or extra pixels in {n} of this check's cases, though your gl_Position is "
                f"right at every vertex: {_LOST_FRAGMENTS}."
            )
        else:
            message = (
                f"{entry.message} {n} of this check's cases differ, and nothing the harness found in your "
                "vertex or fragment shader accounts for it."
            )
        evidence = [f"failing cases: {', '.join(c.id for c in cases[:6])}{' ...' if n > 6 else ''}"]
        item.diagnosis = Diagnosis("unexplained", message, entry.hint, evidence)
