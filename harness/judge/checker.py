"""Check one shader pair against a scene suite: build, bind, calibrate, render, compare.

A :class:`Checker` keeps its GL context, meshes and references (and each reference's
comparison data, :class:`~harness.judge.compare.PreparedReference`) between submissions, so a
batch worker pays for them once.
"""

from __future__ import annotations

import hashlib
import json
import time
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from harness import __version__
from harness.errors import CONFIGURATION, ConfigurationError
from harness.judge.calibration import calibrate, uncalibrated_note, undecided_matrices
from harness.judge.compare import Comparison, PreparedReferences, StudentImage, case_metrics, fit_scale
from harness.program.binding import HARNESS_SCALE, Binding, assign_roles, describe
from harness.program.budget import VERTEX, RenderTooSlow
from harness.program.capture import unread_outputs
from harness.program.compile import BuildError, build_program, standard_notes, version_notes
from harness.program.introspect import inputs_of
from harness.program.render import Image, Renderer
from harness.reference.cache import RefCacheError
from harness.reference.image import RefImage
from harness.result import ERROR, FAILED, PASSED, BindingInfo, CaseImages, CaseResult, CheckResult, ErrorInfo
from harness.scene.suite import Suite
from harness.submission.source import ShaderSource

if TYPE_CHECKING:
    from harness.judge.stages import VertexEvidence


def _failure_text(metric: str, value: float, limit: float) -> str:
    """A failed metric in words a student can act on."""
    if metric == "coverage_mismatch":
        return f"silhouette differs: {value:.1%} of the object's pixels are missing or extra (allowed {limit:.1%})"
    if metric == "depth_p99":
        return f"depth differs by up to {value:.3g} (allowed {limit:.3g}): check the projection, eq. (4)"
    return f"{value:.1%} of the object's pixels are shaded differently from eq. (7) (allowed {limit:.1%})"


def _student(im: Image) -> StudentImage:
    return StudentImage(im.colour, im.depth, im.coverage)


class Checker:
    def __init__(
        self,
        suite: Suite,
        renderer: Renderer | None = None,
        reference_sources=("analytic", "pyrender"),
        exact_inputs: bool = True,
    ):
        """``exact_inputs`` False: the fragment stage is not judged on exact inputs, so the images
        and their lighting hypotheses decide its checks, as where no feeder can be written (to
        measure those hypotheses: benchmarks/thresholds.py)."""
        self.suite = suite
        self.exact_inputs = exact_inputs
        self.renderer = renderer or Renderer()
        self.reference_sources = tuple(reference_sources)
        self._refs: dict[str, dict[str, RefImage]] = {}
        self._prepared: dict[str, PreparedReferences] = {}  # per source, over self._refs[source]
        self._disagreements: dict[str, list[str]] | None = None

    # ---------------------------------------------------------------- references
    def references(self, source: str = "analytic") -> dict[str, RefImage]:
        if source not in self._refs:
            from harness.reference.cache import get_all_references, get_references, load_note

            if not self._refs and not _is_disagreements(load_note(self._crosscheck_key())):
                # not cross-checked yet (a cold cache): every source is needed now, made at once
                self._refs.update(get_all_references(self.suite.cases, self.reference_sources, pack=True))
            if source not in self._refs:
                self._refs[source] = get_references(self.suite.cases, source, pack=True)
        return self._refs[source]

    def prepared(self, source: str = "analytic") -> PreparedReferences:
        """The references of ``source`` prepared for comparison, each case when first compared."""
        if source not in self._prepared:
            self._prepared[source] = PreparedReferences(self.references(source))
        return self._prepared[source]

    def _crosscheck_key(self) -> str:
        """The cross-check's verdict follows from the references and the thresholds: kept with them."""
        doc = [
            __version__,
            self.reference_sources,
            [c.content_hash() for c in self.suite.cases],
            {k: t.value for k, t in sorted(self.suite.thresholds.items()) if k.startswith("xref_")},
        ]
        return "crosscheck-" + hashlib.sha256(json.dumps(doc).encode()).hexdigest()[:16]

    def disagreements(self) -> dict[str, list[str]]:
        """Cases whose independent references disagree: the harness is wrong there, not the student."""
        if self._disagreements is None:
            from harness.judge.crosscheck import disagreements
            from harness.reference.cache import load_note, save_note

            key = self._crosscheck_key()
            found = load_note(key)
            if not _is_disagreements(found):  # absent, or a damaged note that still parsed (b"7 " is JSON)
                refs = [self.prepared(s) for s in self.reference_sources]
                found = {}
                for other in refs[1:]:
                    for cid, why in disagreements(refs[0], other, self.suite.thresholds).items():
                        found.setdefault(cid, []).extend(why)
                save_note(key, found)
            self._disagreements = found
        return self._disagreements

    # ---------------------------------------------------------------- steps
    def _bind(self, prog, bindings: dict[str, str] | None, class_bindings: bool = False) -> Binding:
        return assign_roles(inputs_of(prog), bindings, "ignore" if class_bindings else "error")

    def _needs_bindings(self, binding: Binding) -> list[str]:
        """What only a bindings file can settle (unnamed matrices calibration cannot tell apart)."""
        return binding.needs_bindings + undecided_matrices(binding, self.suite.threshold("coverage_mismatch"))

    def _calibrate(self, prog, binding: Binding) -> None:
        calibrate(
            lambda case, chosen: _student(self.renderer.render(prog, binding, case, chosen)),
            binding,
            [self.suite.case(c) for c in self.suite.calibration],
            self.prepared("analytic"),
        )

    def render_case(
        self, vertex: ShaderSource, fragment: ShaderSource, case_id: str, bindings: dict[str, str] | None = None
    ) -> np.ndarray:
        """The student's colour image of one case, bindings calibrated as in a check."""
        prog = build_program(self.renderer.ctx, vertex, fragment)
        try:
            binding = self._bind(prog, bindings)
            if binding.problems:
                raise BuildError([ErrorInfo("binding", p) for p in binding.problems])
            self._calibrate(prog, binding)
            needs = self._needs_bindings(binding)
            if needs:
                raise ConfigurationError("\n".join(needs))
            return self.renderer.render(prog, binding, self.suite.case(case_id)).colour
        finally:
            prog.release()

    # ---------------------------------------------------------------- the check
    def check(
        self,
        vertex: ShaderSource,
        fragment: ShaderSource,
        bindings: dict[str, str] | None = None,
        keep_images: bool = False,
        class_bindings: bool = False,
    ) -> CheckResult:
        """One verdict. ``bindings``: a bindings file's name -> role; an input it names that the
        program lacks, or a role of the wrong shape, is a configuration problem (status error,
        kind "configuration"), unless ``class_bindings`` (one file for a whole class): then
        names a program lacks are skipped and said."""
        t0 = time.perf_counter()
        result = CheckResult(
            passed=False,
            status=FAILED,
            renderer=self.renderer.renderer,
            harness_version=__version__,
            suite={
                "name": self.suite.name,
                "hash": self.suite.content_hash(),
                "path": str(self.suite.path),
                "thresholds": {k: t.value for k, t in self.suite.thresholds.items()},
            },
            sources={"vertex": vertex.path, "fragment": fragment.path},
        )
        self.renderer.make_current()
        try:
            prog = build_program(self.renderer.ctx, vertex, fragment)
        except BuildError as e:
            result.errors = e.errors
            self._grade_unbuilt(result)
            result.timings["total"] = time.perf_counter() - t0
            return result
        supplied = version_notes(vertex, fragment)
        if supplied:  # a file without #version compiled at a version above the default
            result.interpretation["version"] = "; ".join(supplied)
        standard = standard_notes(vertex, fragment)
        if standard:  # what glslang refuses and Mesa built, at no cost (harness/program/compile.py)
            result.interpretation["standard"] = "; ".join(standard)
        self.renderer.budget = self.budget  # every draw of the student's shaders is timed
        try:
            self._check_program(prog, result, bindings, keep_images, vertex, fragment, class_bindings)
        except RenderTooSlow as e:  # an endless loop: a GPU would hang; no more draws
            self._too_slow(result, e, vertex, fragment)
        except ConfigurationError as e:  # the course's bindings do not fit: never the student's failure
            self._configuration_problem(result, [str(e)])
        except RefCacheError as e:  # references could not be made: never the student's fault
            result.errors.append(ErrorInfo("harness", f"reference images unavailable: {e}"))
            result.status, result.passed = ERROR, False
        finally:
            self.renderer.budget = None
            prog.release()
        result.timings["total"] = time.perf_counter() - t0
        return result

    @cached_property
    def budget(self):
        from harness.judge.budget import render_budget

        return render_budget(self.renderer)

    def _too_slow(self, result: CheckResult, e: RenderTooSlow, vertex: ShaderSource, fragment: ShaderSource) -> None:
        """The gate's failure "too-slow": nothing else is judged (the program never finishes on a GPU)."""
        stage, src = ("vertex", vertex) if e.kind == VERTEX else ("fragment", fragment)
        result.cases, result.checks = [], []
        result.errors = [ErrorInfo("too-slow", str(e), src.path, None, stage)]
        self._grade_unbuilt(result)

    @staticmethod
    def _configuration_problem(result: CheckResult, messages: list[str]) -> None:
        """Neither a pass nor the student's failure: status error, for the TA to settle."""
        result.errors = [ErrorInfo(CONFIGURATION, m) for m in messages]
        result.status, result.passed = ERROR, False

    def _check_program(
        self,
        prog,
        result: CheckResult,
        bindings,
        keep_images: bool,
        vertex: ShaderSource,
        fragment: ShaderSource,
        class_bindings: bool = False,
    ) -> None:
        t = time.perf_counter()
        binding = self._bind(prog, bindings, class_bindings)
        result.bindings = [
            BindingInfo(binding.roles[i.name].role, i.name, i.kind, i.gl_type, "") for i in binding.inputs
        ]
        if binding.notes:
            result.interpretation["bindings"] = "; ".join(binding.notes)
        if binding.problems:
            result.errors = [ErrorInfo("binding", p) for p in binding.problems]
            self._grade_unbuilt(result)
            return
        if binding.needs_bindings:
            self._configuration_problem(result, binding.needs_bindings)
            return
        binding.unread = unread_outputs(vertex, fragment)  # the vertex stage judges what is read
        self.references("analytic")  # the others are loaded where a case needs them
        broken = self.disagreements()
        result.timings["references"] = time.perf_counter() - t
        t = time.perf_counter()
        self._calibrate(prog, binding)
        self._describe_bindings(result, binding)
        result.timings["calibration"] = time.perf_counter() - t
        needs = self._needs_bindings(binding)
        if needs:
            self._configuration_problem(result, needs)
            return
        t = time.perf_counter()
        from harness.judge.stages import settle_readings, vertex_evidence  # what the vertex shader hands on

        stages = vertex_evidence(self.renderer, vertex, binding, self.suite, result)
        calibrated = {b.name: binding.interpretation(b.name) for b in result.bindings}
        settled = settle_readings(self.renderer, vertex, binding, self.suite, stages, result)
        if settled is not stages:
            stages = settled
            overridden = {n: c for n, c in calibrated.items() if binding.interpretation(n) != c}
            self._describe_bindings(result, binding, overridden)
        result.timings["vertex_stage"] = time.perf_counter() - t
        t = time.perf_counter()
        images = {c.id: self.renderer.render(prog, binding, c) for c in self.suite.cases}
        result.timings["render"] = time.perf_counter() - t
        t = time.perf_counter()
        self._judge(result, binding, images, keep_images)
        result.timings["compare"] = time.perf_counter() - t
        t = time.perf_counter()
        self._grade(result, binding, images, vertex, fragment, stages)
        result.timings["diagnosis"] = time.perf_counter() - t - result.timings.get("fragment_stage", 0.0)
        self._pin(result, binding, vertex, fragment, stages)
        if broken:
            for cid, why in broken.items():
                result.errors.append(ErrorInfo("harness", f"case {cid}: {'; '.join(why)}"))
            result.status, result.passed = ERROR, False

    def _pin(
        self,
        result: CheckResult,
        binding: Binding,
        vertex: ShaderSource,
        fragment: ShaderSource,
        stages: VertexEvidence | None,
    ) -> None:
        """Every finding named by its statement; a wrong output no catalogue entry names is
        explained by its sub-expressions, captured (only where a check fails and one is unnamed)."""
        from harness.judge.pinpoint import departures, pin
        from harness.judge.rubric_data import load_rubric

        found = []
        unnamed = stages is not None and stages.ok and any(not v.identified for v in stages.stage.verdicts)
        if unnamed and not result.passed:
            t = time.perf_counter()
            found = departures(self.renderer, vertex, binding, self.suite, stages)
            result.timings["subexpressions"] = time.perf_counter() - t
        pin(result, vertex, fragment, found, load_rubric(self.suite).codes("geometry"))

    @staticmethod
    def _describe_bindings(result: CheckResult, binding: Binding, overridden: dict[str, str] | None = None) -> None:
        """Each input's interpretation in words, as calibration (or the vertex outputs) chose it;
        ``overridden``: the inputs the vertex outputs read otherwise, with calibration's choice."""
        for b in result.bindings:
            role = binding.roles[b.name]
            interp = binding.interpretation(b.name)
            b.interpretation = describe(role, interp)
            if overridden and b.name in overridden:  # never "chosen by calibration" beside "overrode it"
                said = f" (read from the vertex outputs; calibration chose {overridden[b.name]})"
                b.interpretation = b.interpretation.replace(" (chosen by calibration)", "") + said
            # a calibrated guess shows what it was taken as; a named matrix the vertex outputs
            # read otherwise (stages.settle_readings) its new role
            b.role = interp.replace("/", ":") if role.role == "matrix" else role.role
            if len(role.interpretations) > 1:
                result.interpretation[b.name] = interp
        note = uncalibrated_note(result.bindings)  # calibration is bounded: say what it left out
        if note:
            result.interpretation["calibration"] = note

    def _grade_unbuilt(self, result: CheckResult) -> None:
        from harness.judge.diagnosis import gate_diagnosis
        from harness.judge.rubric import grade

        grade(result, self.suite, gate_diagnosis(self.diagnoser.catalogue, result.errors, self.diagnoser.rubric), True)

    @cached_property
    def diagnoser(self):
        from harness.judge.diagnosis import Diagnoser

        return Diagnoser(self.renderer, self.suite)

    def _grade(
        self,
        result: CheckResult,
        binding: Binding,
        images: dict[str, Image],
        vertex: ShaderSource,
        fragment: ShaderSource,
        stages: VertexEvidence | None = None,
    ) -> None:
        """Grade by the images and the vertex stage; where that fails, judge the fragment stage on
        exact inputs, and diagnose the images only for what the stages leave unnamed."""
        from harness.judge.rubric import grade

        extra = None
        if stages is not None and self.exact_inputs:
            from harness.judge.extra_terms import extra_terms  # costs nothing where no uniform is fed 0

            t = time.perf_counter()
            extra = extra_terms(self.renderer, vertex, fragment, binding, stages)
            result.timings["extra_terms"] = time.perf_counter() - t
            if extra is not None:
                result.stages["extra_terms"] = extra.to_json()
        grade(result, self.suite, stages=stages, extra=extra)
        if all(c.passed for c in result.checks if c.assessed) and not any(
            e.kind == "radiometry" for e in result.errors
        ):
            return  # every case and check passes end to end: the stages cannot change that
        from harness.judge.diagnosis import diagnose  # a failing check's only: 55 ms of imports
        from harness.judge.fragment_evidence import fragment_evidence, needed

        evidence = None
        if stages is not None and self.exact_inputs:
            if needed(result, stages.rubric):
                t = time.perf_counter()
                evidence = fragment_evidence(
                    self.renderer, vertex, fragment, binding, stages, self.suite, self.prepared("analytic")
                )
                if evidence is not None and not evidence.stage.fed:
                    stages, evidence = self._by_use(stages, evidence, vertex, fragment, binding)
                result.timings["fragment_stage"] = time.perf_counter() - t
                if evidence is not None:
                    grade(result, self.suite, stages=stages, fragment=evidence, extra=extra)
            if all(c.passed or not c.assessed or c.diagnosis is not None for c in result.checks):
                return  # every failing check is named by the stage that owns it
        how = diagnose if stages is None else stages.diagnose  # also under the student's own vertex stage
        diagnosis, explained = how(self.diagnoser, result, binding, images, vertex)
        grade(result, self.suite, diagnosis, explained, stages=stages, fragment=evidence, extra=extra)

    def _by_use(self, stages: VertexEvidence, evidence, vertex: ShaderSource, fragment: ShaderSource, binding):
        """No cascade from an unidentified output (issue 25): the fragment shader fed, in its
        place, each quantity its use allows (normal, position, direction to the light; world or
        view space); the first under which it computes eq. (7) is adopted (the output is then
        charged once, to its meaning's check: stages.VertexEvidence.fed_as), else nothing changes."""
        from harness.judge.fragment_evidence import fragment_evidence

        best = None  # an exact fit with catalogued mistakes of its own (a 1/r² falloff), the fewest
        for taken, name, key in stages.meanings():
            with np.errstate(invalid="ignore"):  # a meaning that is not it can leave NaNs in the fit
                found = fragment_evidence(  # only an exact fit is adopted: no summands split
                    self.renderer, vertex, fragment, binding, taken, self.suite, self.prepared("analytic"), False
                )
            if found is None or not found.decides or not found.stage.exact:
                continue
            if not found.stage.codes and found.stage.radiometry_ok is not False:
                taken.note(f"{name} is unidentified; fed as {key} in its place, your fragment shader computes eq. (7)")
                return taken, found
            if best is None or len(found.stage.codes) < len(best[1].stage.codes):
                best = (taken, found, name, key)
        if best is None:
            return stages, evidence
        taken, found, name, key = best
        said = ", ".join(found.stage.codes) or "the brightness"
        taken.note(
            f"{name} is unidentified; fed as {key} in its place, your fragment shader computes eq. (7) but for {said}"
        )
        return taken, found

    def _judge(self, result: CheckResult, binding: Binding, images: dict[str, Image], keep_images: bool) -> None:
        suite = self.suite
        primary = self.references("analytic")
        prepared = self.prepared("analytic")
        students = {c.id: _student(images[c.id]) for c in suite.cases}  # shared by every reference
        against = {c.id: Comparison(students[c.id], prepared[c.id]) for c in suite.cases}
        # one scale for the whole submission: its constants are the same in every case
        k = fit_scale(list(against.values()))
        result.fitted_scale = [round(float(x), 6) for x in k]
        expected = binding.expected_scale
        result.expected_scale = None if expected is None else [round(float(x), 6) for x in expected]
        tol = suite.threshold("shading_tolerance")
        limits = {
            "coverage_mismatch": suite.threshold("coverage_mismatch"),
            "depth_p99": suite.threshold("depth_p99"),
            "shading_bad_fraction": suite.threshold("shading_bad_fraction"),
        }
        all_ok = True
        drawn_at = k if expected is None else expected  # the brightness the pictures show
        if expected is None:
            from harness.judge.brightness import unphysical

            if unphysical(k, suite) is not None:
                # the student's own brightness is black, negative or white: references drawn at it
                # would be black beside "100% shaded differently"; the harness's own c_d E_L / pi instead
                drawn_at = np.asarray(HARNESS_SCALE, float)
                if keep_images:
                    result.interpretation["reference pictures"] = (
                        f"drawn at the harness's own c_d E_L / pi {np.round(drawn_at, 3).tolist()}: the brightness "
                        f"found in your images, {[float(f'{x:.2g}') for x in k]}, shows nothing on a screen"
                    )
        for c in suite.cases:
            im = images[c.id]
            per_source = {}
            for source in self.reference_sources:
                cmp = against[c.id] if source == "analytic" else Comparison(students[c.id], self.prepared(source)[c.id])
                m = case_metrics(cmp, k, tol)
                per_source[source] = (
                    m,
                    [_failure_text(key, m[key], lim) for key, lim in limits.items() if m[key] > lim],
                )
                if not per_source[source][1]:
                    break  # a case fails only where the student disagrees with every reference
            metrics, failures = per_source["analytic"]
            passed = any(not f for _, f in per_source.values())
            others = {source: m for source, (m, _) in per_source.items() if source != "analytic"}
            result.cases.append(
                CaseResult(c.id, c.purpose, passed, metrics, [] if passed else failures, c.group, others)
            )
            all_ok &= passed
            if keep_images:
                result.images[c.id] = CaseImages(
                    im.colour,
                    primary[c.id].expected_colour(drawn_at),
                    self.references("pyrender")[c.id].expected_colour(drawn_at)
                    if "pyrender" in self.reference_sources
                    else None,
                    im.coverage,
                    primary[c.id].coverage,
                )
        radiometry_ok = True
        if expected is not None:
            from harness.judge.brightness import magnitude_error, unphysical

            # in size: a negative sign is the shading's mistake (judge/brightness.py), charged there
            radiometry_ok = magnitude_error(k, expected) <= suite.threshold("radiometry")
            if not radiometry_ok:
                wrong = unphysical(k, suite)
                result.errors.append(
                    ErrorInfo(
                        "radiometry",
                        f"brightness is {np.round(np.abs(k) / expected, 3).tolist()} times c_d/pi * E_L "
                        "(eq. 7) for the c_d and E_L the harness set"
                        if wrong is None
                        else f"brightness is not c_d/pi * E_L (eq. 7) for the harness's c_d and E_L: {wrong.words}",
                    )
                )
        result.passed = all_ok and radiometry_ok
        result.status = PASSED if result.passed else FAILED


def _is_disagreements(note) -> bool:
    """Whether a cross-check note read from the cache has its shape: case id -> list of reasons."""
    return isinstance(note, dict) and all(
        isinstance(k, str) and isinstance(v, list) and all(isinstance(w, str) for w in v) for k, v in note.items()
    )
