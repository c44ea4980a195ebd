"""The fragment stage's part of the grade (issue 12): the checks it decides, and the minor
deviations the two stages recognise.

The fragment shader rendered on exact inputs (:mod:`harness.judge.fragment_stage`) decides the
checks of its families where its response is explained exactly by catalogued terms: a
``shading`` check that owns codes (lambert, point light) fails with the codes its terms are
charged to and passes without; ``radiometry`` (where the harness sets c_d and E_L) with the
brightness term; and ``normals`` fails where the fragment shader uses the normal unnormalized.
A mistake of the vertex stage is corrected by the feeder, so it never costs these checks; where
no feeder could be written, or no model fits exactly, the images decide them as before and the
result says so (``fallback``).

Minor deviations (``[[minor]]`` of rubric.toml) are recognised here, from both stages: a
direction to the light normalized per vertex, a missing clamp that no case of the suite can
show. Each adds its note to its check and costs the configured fraction of its points.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from harness.judge.fragment_stage import CHANGE_MIN, FragmentStage, judge_fragment
from harness.judge.rubric_data import Rubric, RubricCheck, load_catalogue
from harness.judge.stages import Decision
from harness.result import CheckResult, Diagnosis

if TYPE_CHECKING:
    from collections.abc import Mapping

    from harness.judge.compare import PreparedReference
    from harness.judge.stages import VertexEvidence
    from harness.program.binding import Binding
    from harness.program.render import Renderer
    from harness.scene.suite import Suite
    from harness.submission.source import ShaderSource

# the fragment stage's terms that are minor deviations ([[minor]] ids of rubric.toml)
# what a shading check's credit needs the colour to depend on -> (a code of the check that needs
# it, the code charged where the colour does not depend on it): the light is the point light's
# (the check owning light-position), the normal Lambert's (owning unlit); both are charged as
# unlit, "no light term", with the finding in words
INDEPENDENT = {"light": ("light-position", "unlit"), "normal": ("unlit", "unlit")}
MINOR_TERMS = {"unnormalized": "direction-normalized-per-vertex", "unclamped": "unclamped"}


@dataclass
class FragmentEvidence:
    """The fragment stage as the rubric reads it."""

    stage: FragmentStage
    rubric: Rubric

    @property
    def decides(self) -> bool:
        return self.stage.fed and self.stage.exact

    @property
    def fallback(self) -> str:
        """Why the images decide the fragment stage's checks, or "" where it decides them."""
        fs = self.stage
        if not fs.fed:
            return (
                f"your fragment shader could not be fed exact inputs ({fs.reason}): its checks are judged by the images"
            )
        if not fs.exact:
            whole = (
                f"no combination of known terms explains your fragment shader's output exactly (off by up to "
                f"{fs.residual:.2g} of the brightest colour)"
            )
            split = fs.summands
            if split is not None and split.light is not None:
                return (
                    f"{whole}; split into its summands on exact inputs, {split.light_words()}: the light checks are "
                    "judged by it, the other summands are terms added to it"
                )
            return f"{whole}: its checks are judged by the images"
        return ""

    def decision(self, check: RubricCheck, result: CheckResult) -> Decision | None:
        """The fragment stage's decision of a check, by its family; None: not its to decide.
        Dependence before credit: a colour that does not change on exact inputs when the light
        moves (the normal turns) fails the check that owns light-independent (unlit), fitted
        or not, unless a mistake of its own is charged to it."""
        if self.stage.fed and owns(check) and not self.stage.charged.get(check.id):
            independent = self._independence(check)
            if independent is not None:
                return independent
        if not self.decides:
            return self._by_summands(check, result)
        if check.family == "radiometry" and result.expected_scale is None:
            return None  # the shader's colours are its own constants: not assessed
        if check.family != "normals" and not owns(check):
            return None
        charged = self.stage.charged.get(check.id, [])
        if charged:
            return Decision(False, self._why(charged), self._diagnosis(charged))
        if check.family == "normals":  # only the fragment shader's part: normalizing what it is given
            return Decision(True, "on exact inputs your fragment shader uses the normal it is given as eq. (7) asks")
        return Decision(True, self._why([]))

    def _by_summands(self, check: RubricCheck, result: CheckResult) -> Decision | None:
        """Where no model explains the whole response but one summand of the colour is the diffuse
        cosine towards the light (judge.summands): the point light passes, and the check that owns
        the per-fragment cosine fails for the terms added to it, each named with its statement."""
        split = self.stage.summands
        if split is None or split.light is None or not self.stage.fed:
            return None
        light, cosine = self.rubric.owner("light-position"), self.rubric.owner("unlit")
        if light is not None and light.id == check.id:
            return Decision(True, f"on exact inputs {split.light_words()}: the light is where eq. (7) puts it")
        if check.family == "radiometry":
            ok = split.light.radiometry_ok
            if result.expected_scale is None or ok is None:
                return None
            if ok:
                return Decision(True, f"on exact inputs {split.light_words()}: c_d/π E_L as eq. (7) asks")
            entry = load_catalogue().get("brightness-scale")
            d = Diagnosis("brightness-scale", entry.message, entry.hint, [split.light_words()])
            d.file, d.line, d.excerpt = split.span.file, split.span.line, split.span.excerpt
            return Decision(False, f"on exact inputs {split.light_words()}: not c_d/π E_L", d)
        codes = split.codes
        owners = {c: (self.rubric.owner(c) if c != "unexplained" else None) or cosine for c in codes}
        mine = [c for c in codes if owners[c] is not None and owners[c].id == check.id]
        if not mine:
            return None
        catalogue = load_catalogue()
        entries = [catalogue.get(c) for c in mine]
        evidence = [
            split.added_words(),
            f"{split.light_words()}: the cosine per fragment is right",
            "each summand drawn alone on exact inputs and fitted alone; the whole is fitted by no model "
            f"(off by up to {self.stage.residual:.2g} of the brightest colour)",
        ]
        if len(entries) == 1:
            message = entries[0].message
        else:
            message = f"{len(entries)} mistakes in this check: " + " ".join(
                f"({i + 1}) {e.message}" for i, e in enumerate(entries)
            )
        hint = " ".join(dict.fromkeys(e.hint for e in entries))
        d = Diagnosis(mine[0], message, hint, evidence)
        d.file, d.line, d.excerpt = split.span.file, split.span.line, split.span.excerpt
        return Decision(False, "on exact inputs " + split.added_words(), d)

    def _independence(self, check: RubricCheck) -> Decision | None:
        fs = self.stage
        for what, (needs, code) in INDEPENDENT.items():
            owner = self.rubric.owner(needs)
            if fs.depends.get(what, True) or owner is None or owner.id != check.id:
                continue
            entry = load_catalogue().get(code)
            moved = "the light moves" if what == "light" else "the normal turns"
            words = f"your colour does not depend on the {what}"
            w = fs.writer
            if w is not None:
                words += f": {w.where()} {'overwrites' if w.overwrites else 'writes'} it"
            evidence = [
                f"on exact inputs the colour of every probe sample stays the same when {moved} "
                f"(changes of at most {CHANGE_MIN:g} of the brightest colour)",
                *(f"your fragment shader on exact inputs: {t.words}" for t in fs.terms if fs.exact),
            ]
            message = f"{words[0].upper()}{words[1:]}: on exact inputs it stays the same when {moved}."
            hint = entry.hint + (" Make it the value the colour output holds last." if w and w.overwrites else "")
            return Decision(False, "on exact inputs " + words, Diagnosis(code, message, hint, evidence))
        return None

    def elsewhere(self, check_id: str) -> list[str]:
        """The codes the fragment stage charges to checks other than ``check_id`` (its terms'
        and the dependence findings'): what a passing check's failing renders are owed to."""
        codes = [c for chk, cs in self.stage.charged.items() if chk != check_id for c in cs]
        split = self.stage.summands
        if split is not None and not self.decides:
            codes += split.codes
        for what, (needs, code) in INDEPENDENT.items():
            owner = self.rubric.owner(needs)
            if not self.stage.depends.get(what, True) and owner is not None and owner.id != check_id:
                codes.append(code)
        return list(dict.fromkeys(codes))

    def _terms_of(self, codes: list[str]) -> list[str]:
        return [t.words for t in self.stage.terms if t.code in codes and not t.minor and t.correct is not True]

    def _why(self, codes: list[str]) -> str:
        fs = self.stage
        if codes:
            return "on exact inputs your fragment shader computes " + "; ".join(self._terms_of(codes))
        right = [t.words for t in fs.terms if t.correct is True] or [t.words for t in fs.terms if not t.code]
        return "on exact inputs your fragment shader computes " + ("; ".join(right) or "what eq. (7) asks")

    def _diagnosis(self, codes: list[str]) -> Diagnosis:
        """One diagnosis for a check charged with one or more codes: each named, in term order."""
        catalogue = load_catalogue()
        entries = [catalogue.get(c) for c in codes]
        fs = self.stage
        passed = sum(v.passed for v in fs.cases.values())
        evidence = [
            *(f"your fragment shader on exact inputs: {w}" for w in self._terms_of(codes)),
            f"fitted to {fs.samples} samples of {len(fs.cases)} cases and the probe, off by at most {fs.residual:.1e}; "
            f"{passed} of {len(fs.cases)} cases match eq. (7) on exact inputs",
        ]
        if fs.writer is not None and set(codes) & {c for _, c in INDEPENDENT.values()}:
            verb = "overwrites the colour output" if fs.writer.overwrites else "writes the colour output last"
            evidence.append(f"{fs.writer.where()} {verb}")
        if len(entries) == 1:
            return Diagnosis(codes[0], entries[0].message, entries[0].hint, evidence)
        message = " ".join(f"({i + 1}) {e.message}" for i, e in enumerate(entries))
        hint = " ".join(dict.fromkeys(e.hint for e in entries))
        return Diagnosis(codes[0], f"{len(codes)} mistakes in this check: {message}", hint, evidence)

    def to_json(self, decided: Mapping[str, Decision] | None = None) -> dict[str, Any]:
        out = self.stage.to_json()
        out["fallback"] = self.fallback
        if decided:
            out["decides"] = {k: {"passed": d.passed, "why": d.why} for k, d in decided.items()}
        return out


def owns(check: RubricCheck) -> bool:
    """The checks the fragment stage decides whole: a shading check with mistakes of its own
    (lambert, point light) and radiometry; of normals, only the fragment shader's part."""
    return check.family == "radiometry" or (check.family == "shading" and bool(check.codes))


def needed(result: CheckResult, rubric: Rubric) -> bool:
    """Whether the fragment stage can change the grade: a check it decides fails by the images (a
    normals check only where the vertex stage named no mistake of its own). Where they all pass
    end to end, it would pass them too: a vertex-stage mistake alone costs no render."""
    specs = {c.id: c for c in rubric.checks}
    for item in result.checks:
        spec = specs.get(item.id)
        if spec is None or item.passed or not item.assessed:
            continue
        if owns(spec):
            return True
        if spec.family == "normals" and item.diagnosis is None:
            return True
    return False


def minor_deviations(vertex: VertexEvidence | None, fragment: FragmentEvidence | None) -> list[str]:
    """The [[minor]] ids the stages show, in a stable order."""
    found = []
    if fragment is not None and fragment.decides:
        found += [MINOR_TERMS[t.term] for t in fragment.stage.terms if t.minor and t.term in MINOR_TERMS]
        if vertex is not None and vertex.ok:
            lights = [o for o in vertex.stage.outputs if (o.quantity or "").startswith("light.")]
            if any(o.normalized and o.correct is not False for o in lights):
                found.append("direction-normalized-per-vertex")
    return list(dict.fromkeys(found))


def fragment_evidence(
    renderer: Renderer,
    vertex: ShaderSource,
    fragment: ShaderSource,
    binding: Binding,
    stages: VertexEvidence,
    suite: Suite,
    references: Mapping[str, PreparedReference],
    summands: bool = True,
) -> FragmentEvidence | None:
    """The fragment stage judged on exact inputs, where the vertex stage was captured; where no
    model explains its response (and ``summands``), the colour's summands fitted one by one."""
    if not stages.ok or stages.capture is None:
        return None
    fs = judge_fragment(renderer, vertex, fragment, binding, stages.capture, stages.stage, suite, references)
    if fs.fed and not fs.exact and summands:
        from harness.judge.fragment_stage import feed_outputs
        from harness.judge.summands import split

        t = time.perf_counter()
        feeds = feed_outputs(stages.capture, stages.stage)
        fs.summands = split(renderer, vertex, fragment, feeds, binding, suite.threshold("radiometry"))
        fs.timings["summands"] = time.perf_counter() - t
        if fs.summands is not None:
            fs.notes.append(
                "split into its summands, each fitted alone on exact inputs: "
                + "; ".join(f"`{s.text}`: {s.fitted}" for s in fs.summands.summands)
            )
    return FragmentEvidence(fs, stages.rubric)
