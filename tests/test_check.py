"""End to end on llvmpipe: the reference and every correct variant pass with full marks;
every planted mistake fails with its own diagnosis as the top one."""

from __future__ import annotations

import tomllib

import pytest
from helpers import SHADERS, pair

VARIANTS = sorted(p for p in (SHADERS / "variants").iterdir() if p.is_dir())
MUTANTS = sorted(p for p in (SHADERS / "mutants").iterdir() if p.is_dir())


def test_reference_solution_passes_every_case(checker, checked):
    result = checked(SHADERS / "reference")
    assert result.passed and result.status == "passed", [c.failures for c in result.cases if not c.passed]
    assert len(result.cases) == len(checker.suite.cases) >= 30
    assert result.score == result.max_score == 20
    assert "llvmpipe" in result.renderer or "NVIDIA" in result.renderer or result.renderer
    # the harness set c_d and E_L through uniforms, so brightness is judged absolutely
    assert result.expected_scale is not None
    assert result.fitted_scale == pytest.approx(result.expected_scale, rel=1e-3)


@pytest.mark.parametrize("folder", VARIANTS, ids=[p.name for p in VARIANTS])
def test_correct_variant_gets_full_marks(checked, folder):
    result = checked(folder)
    failing = {c.id: c.failures for c in result.cases if not c.passed}
    assert result.passed, (failing, [e.message for e in result.errors], result.interpretation)
    assert result.score == result.max_score
    # full marks: 20, less only the radiometry point a TA judges where colours are constants
    assert result.max_score == (20 if result.expected_scale is not None else 19)


@pytest.mark.parametrize("folder", MUTANTS, ids=[p.name for p in MUTANTS])
def test_mutant_fails_with_its_diagnosis(checked, folder):
    meta = tomllib.loads((folder / "meta.toml").read_text())
    result = checked(folder)
    assert not result.passed and result.status == "failed"
    assert result.score < result.max_score
    diagnosis = result.main_diagnosis
    assert diagnosis is not None
    assert diagnosis.code == meta["code"], (diagnosis, [(c.id, c.passed) for c in result.checks])
    assert diagnosis.hint and diagnosis.message
    if "line" in meta:  # compile errors name the student's own file and line
        error = result.errors[0]
        assert error.file.endswith(f"task3.{meta['stage'][:4]}") and error.line == meta["line"]


COMPOUND = sorted(p for p in (SHADERS / "compound").iterdir() if (p / "meta.toml").is_file())


def _labels(folder):
    """The TA's label per check: meta.toml [expected] for compound pairs; for a mutant, its
    code's check fails and the others pass, with benchmarks/compound.py's listed exceptions."""
    import sys

    from helpers import ROOT

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from compound import compound_labels, mutant_labels, rubric_checks

    ids, owner = rubric_checks()
    meta = tomllib.loads((folder / "meta.toml").read_text(encoding="utf-8"))
    if folder.parent.name == "compound":
        return compound_labels(meta, ids)
    return mutant_labels(folder.name, meta, ids, owner)


@pytest.mark.parametrize("folder", COMPOUND + MUTANTS, ids=[f"{p.parent.name}/{p.name}" for p in COMPOUND + MUTANTS])
def test_every_labelled_check_is_judged_as_labelled(checked, folder):
    """Each check on its own, as a TA judges it: two or three mistakes in different stages or
    terms each cost their own check; correct pairs with unusual interfaces pass every check;
    `unexplained` is the main diagnosis only where nothing catalogued applies."""
    result = checked(folder)
    got = {c.id: "not-assessed" if not c.assessed else "pass" if c.passed else "fail" for c in result.checks}
    labels = _labels(folder)
    wrong = {k: (v, got.get(k)) for k, v in labels.items() if got.get(k) != v}
    assert not wrong, (wrong, [(c.id, c.diagnosis.code if c.diagnosis else None) for c in result.checks])
    for c in result.checks:  # every failing check carries the evidence of the stage that judged it
        if got["builds"] == "fail":  # the gate: nothing else was judged, every check scores 0
            assert result.checks[0].diagnosis is not None
        elif not c.passed and c.assessed:
            assert c.diagnosis is not None and c.diagnosis.evidence, c
    meta = tomllib.loads((folder / "meta.toml").read_text(encoding="utf-8"))
    named = set(meta.get("mistakes", [meta.get("code")]))
    if result.main_diagnosis is not None and result.main_diagnosis.code == "unexplained":
        assert named == {"unexplained"}, result.main_diagnosis


def test_one_mistake_costs_one_check(checked):
    result = checked(SHADERS / "mutants" / "normal-matrix")
    failed = [c.id for c in result.checks if not c.passed]
    assert failed == ["normals"]
    assert result.score == result.max_score - 4
    normals = next(c for c in result.checks if c.id == "normals")
    assert set(normals.cases) <= {"nonuniform-scale-cube", "nonuniform-scale-icosahedron", "trs-composition"}


def test_ambiguous_bindings_are_calibrated_and_reported(checked):
    world = checked(SHADERS / "variants" / "normal-matrix-mat3-world")
    assert world.interpretation == {"normalMatrix": "world", "lightPos": "world"}
    view = checked(SHADERS / "variants" / "modelview-viewspace-lightpos")
    assert view.interpretation == {"lightPos": "view"}
    text = {b.name: b.interpretation for b in view.bindings}
    assert "view coordinates" in text["lightPos"] and "calibration" in text["lightPos"]


def test_constant_colours_fit_one_scale_for_the_whole_submission(checked):
    result = checked(SHADERS / "mutants" / "normalization")
    # the brightness changes with the model's scale, so cases differ from the one global fit
    ratios = {c.id: c.metrics["brightness_ratio"] for c in result.cases}
    assert ratios["uniform-scale-small"] > 1.5 * ratios["cube-basic"]
    assert not next(c for c in result.cases if c.id == "uniform-scale-small").passed


def test_thresholds_sit_inside_the_measured_margins(checker, checked):
    """benchmarks/thresholds.py's figures: every threshold between correct pairs and mistakes."""
    import sys

    from helpers import ROOT

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from thresholds import collect, margins

    from harness.judge.checker import Checker

    images = Checker(checker.suite, checker.renderer, exact_inputs=False)  # the lighting hypotheses' margin
    _, by_images = collect(lambda folder: images.check(*pair(folder)), variants=False)
    rows = margins(checker.suite, *collect(checked), by_images)
    names = {m.name for m in rows}
    for check in ("transform", "normals", "lambert", "point-light"):
        assert any(n.startswith(check + "/") for n in names), f"no measured margin for check {check}"
    assert {"shading_tolerance", "radiometry", "explain_shading"} <= names
    outside = [m for m in rows if not m.inside]
    assert not outside, outside


def test_a_broken_harness_matrix_is_a_harness_error_not_a_verdict(renderer, suite, tmp_path, monkeypatch):
    """Break eq. (4) in the harness (aspect ratio inverted): the student's render and the
    analytic reference both use it, pyrender (its own camera, its own process) does not."""
    import dataclasses

    from harness.judge.checker import Checker
    from harness.scene import transforms

    monkeypatch.setenv("HARNESS_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("HARNESS_NO_BUNDLE", "1")  # the shipped references were made by the unbroken code
    good = transforms.perspective
    monkeypatch.setattr(transforms, "perspective", lambda fov, aspect, n, f: good(fov, 1 / aspect, n, f))
    # fresh copies of the cases: a case makes its matrices once, so the session's predate the patch
    cases = [dataclasses.replace(suite.case(c)) for c in ("landscape-320x240", *suite.calibration)]
    small = dataclasses.replace(suite, cases=cases)
    result = Checker(small, renderer).check(*pair(SHADERS / "reference"))
    assert result.status == "error" and not result.passed
    harness_errors = [e for e in result.errors if e.kind == "harness"]
    assert harness_errors and "landscape-320x240" in harness_errors[0].message
    assert "references disagree" in harness_errors[0].message


ALL = [SHADERS / "reference", *VARIANTS, *MUTANTS, *COMPOUND]


@pytest.mark.parametrize("folder", ALL, ids=[f"{p.parent.name}/{p.name}" for p in ALL])
def test_a_check_whose_cases_fail_passes_only_where_a_finding_accounts_for_them(checked, suite, folder):
    """Issue 24's re-synthesis rule, over every bundled pair: the stages may excuse a check whose
    cases fail only as the consequence of a mistake charged elsewhere. A silhouette or depth that
    differs needs a failing geometry check; a shading that differs, any other failing check or a
    minor deviation (its note). Before, gl_ClipDistance[0] = -1.0 passed 20/20 with 0 of 40 cases."""
    import math

    from harness.judge.rubric import cases_of, load_rubric

    result = checked(folder)
    if result.status == "error" or any(e.kind in ("compile-error", "link-error", "binding") for e in result.errors):
        return
    rubric = load_rubric(suite)
    specs = {c.id: c for c in rubric.checks}
    limits = {k: t.value for k, t in suite.thresholds.items()}
    silhouette = sorted({m for c in rubric.of_family("geometry") for m in c.metrics})

    def ok(case, keys):
        return any(all(m.get(k, math.inf) <= limits[k] for k in keys) for m in [case.metrics, *case.by_source.values()])

    failing = [c for c in result.checks if not c.passed and c.assessed]
    geometry_fails = any(specs[c.id].family == "geometry" for c in failing)
    minor = any(c.notes and "deducted" in " ".join(c.notes) for c in result.checks)
    for check in result.checks:
        spec = specs[check.id]
        if not (check.passed and check.assessed and spec.metrics):
            continue
        bad = [c for c in cases_of(spec, result) if not ok(c, list(spec.metrics))]
        lost = [c.id for c in bad if not ok(c, silhouette)]
        if lost:
            assert geometry_fails, (check.id, lost, [(c.id, c.diagnosis) for c in failing])
        elif bad:
            assert failing or minor, (check.id, [c.id for c in bad])


def _reproduced(result) -> bool:
    """Whether the result's own record holds an explanation that re-synthesizes its renders
    (issue 25): a lighting fit on the images (under the student's vertex stage or the plain
    diagnosis), or every vertex output identified and the fragment response fitted exactly on
    exact inputs with every deviation named by a catalogued mistake or minor deviation."""
    vertex = result.stages.get("vertex") or {}
    if (vertex.get("shading") or {}).get("explained"):
        return True
    checks = {c.id: c for c in result.checks}
    if not checks["transform"].passed and checks["transform"].diagnosis is not None:
        if checks["transform"].diagnosis.code != "unexplained":
            return True  # gl_Position identified as a known mistake: the renders are its consequence
    fragment = result.stages.get("fragment") or {}
    outputs = [vertex.get("position") or {}, *vertex.get("outputs", [])]
    # an unidentified output fed as its use allows (issue 25, item 3) is charged once, to the
    # failing check that owns its meaning, which names it in its evidence
    charged = {
        name
        for name in vertex.get("fed_as", {})
        if any(not c.passed and c.diagnosis and any(name in e for e in c.diagnosis.evidence) for c in result.checks)
    }
    identified = bool(vertex.get("position")) and all(o.get("identified") or o["name"] in charged for o in outputs)
    terms = fragment.get("terms", [])
    uncatalogued = [
        t for t in terms if not t["code"] and not t["minor"] and t["correct"] is not True and t["term"] != "diffuse"
    ]
    catalogued = fragment.get("exact") and not uncatalogued and not any(t["term"] == "residual" for t in terms)
    # fed the outputs as identified, the feeder's renders are the student's own pipeline: a
    # response no entry names is accounted for where a fragment check fails with what was measured
    measured = any(
        not checks[k].passed and checks[k].diagnosis is not None and checks[k].diagnosis.code == "unexplained"
        for k in ("lambert", "point-light")
    )
    # the colour split into its summands, each drawn alone on exact inputs (judge/summands.py): the
    # sum of the summands is the response itself; the light term is fitted exactly and every other
    # summand is charged (its code) to a check that fails naming it
    split = fragment.get("summands") or {}
    parts = split.get("summands") or []
    named = [e for c in result.checks if not c.passed and c.diagnosis is not None for e in c.diagnosis.evidence]
    summed = any(p["kind"] == "light" and p["exact"] for p in parts) and all(
        p["kind"] == "light" or (p["code"] and any(f"`{p['text']}`" in e for e in named)) for p in parts
    )
    return identified and bool(fragment.get("fed")) and bool(catalogued or measured or summed)


FALSE_PASS = SHADERS / "compound" / "vx-objectspace-outputs-inverse-square"


@pytest.mark.parametrize("folder", ALL, ids=[f"{p.parent.name}/{p.name}" for p in ALL])
def test_no_check_passes_whose_cases_fail_without_a_reproduced_explanation(checked, suite, folder):
    """Issue 25, item 1: the images stay the ground truth. A check passes with failing cases only
    where the harness's explanation reproduces the renders and holds only catalogued deviations;
    else it fails with what was measured. Before, vx-objectspace-outputs-inverse-square (object-space
    outputs, a world light, 1/r²) passed 20/20 with 0 of 40 cases (clamp left out) by "each stage
    right on its own" and "an object-space normal is transform's mistake"."""
    import math

    from harness.judge.rubric import cases_of, load_rubric

    result = checked(folder)
    if result.status == "error" or result.checks[0].passed is False:
        return
    specs = {c.id: c for c in load_rubric(suite).checks}
    limits = {k: t.value for k, t in suite.thresholds.items()}

    def fails(case, keys):
        return not any(
            all(m.get(k, math.inf) <= limits[k] for k in keys) for m in [case.metrics, *case.by_source.values()]
        )

    excused = [
        c.id
        for c in result.checks
        if c.passed
        and c.assessed
        and specs[c.id].metrics
        and any(fails(k, list(specs[c.id].metrics)) for k in cases_of(specs[c.id], result))
    ]
    if excused:
        assert _reproduced(result), (excused, result.stages.get("fragment", {}).get("terms"))
    if folder == FALSE_PASS:  # the false pass itself: each failing check carries what was measured
        failed = {c.id: c.diagnosis.code for c in result.checks if not c.passed}
        assert failed == {"normals": "normals-untransformed", "radiometry": "falloff", "point-light": "mixed-spaces"}
        radiometry = next(c for c in result.checks if c.id == "radiometry")
        assert any("1/r²" in e for e in radiometry.diagnosis.evidence), radiometry.diagnosis


@pytest.mark.parametrize("folder", ALL, ids=[f"{p.parent.name}/{p.name}" for p in ALL])
def test_every_bundled_brightness_lies_within_the_measured_bounds(checked, suite, folder):
    """reference_scenes/task3.toml's brightness_min/max, against what they were measured on: every
    pair's fitted c_d E_L / pi is 0 (nothing lit) or within them, but the planted negative one."""
    from harness.judge.brightness import unphysical

    result = checked(folder)
    found = unphysical(result.fitted_scale, suite)
    if folder.name == "unphysical-brightness":
        assert found is not None and found.kind == "negative"
    else:
        assert found is None, (result.fitted_scale, found)
        if result.fitted_scale and max(result.fitted_scale) > 0:
            top = max(result.fitted_scale)
            assert 10 * suite.threshold("brightness_min") < top < suite.threshold("brightness_max") / 5


def test_a_named_matrix_is_read_as_the_vertex_outputs_read_it(checker, checked):
    """Issue 25, item 5: u_To_camera_space (V M by its use) bound as the view matrix by its name
    lost M (4/20 before); read as model-view every output is right, and the result says so. A
    bindings file's reading is the course's word: kept, whatever the outputs say."""
    folder = SHADERS / "compound" / "vx-composite-camera-matrix"
    result = checked(folder)
    assert result.passed and result.score == 20
    bound = {b.name: b for b in result.bindings}
    assert bound["u_To_camera_space"].role == "modelview"
    assert "read it as modelview" in bound["u_To_camera_space"].interpretation
    assert any("u_To_camera_space read as the modelview matrix" in n for n in result.stages["vertex"]["notes"])
    told = checker.check(*pair(folder), bindings={"u_To_camera_space": "view"})
    assert not told.passed and {b.name: b.role for b in told.bindings}["u_To_camera_space"] == "view"


def test_an_unidentified_output_is_fed_as_its_use_allows_and_charged_once(checked):
    """Issue 25, item 3: the normal through M twice is none of the catalogued normals; fed the
    world-space normal in its place the fragment shader computes eq. (7), so only normals is
    charged (9/20 before: lambert, point light and radiometry too), naming the output."""
    result = checked(SHADERS / "compound" / "vx-normal-through-model-twice")
    failed = {c.id: c for c in result.checks if not c.passed}
    assert set(failed) == {"normals"} and result.score == 16
    assert result.stages["vertex"]["fed_as"] == {"worldNormal": "normal.world"}
    assert any("worldNormal" in e for e in failed["normals"].diagnosis.evidence)
    shown = {o["name"]: o for o in result.stages["vertex"]["outputs"]}
    assert not shown["worldNormal"]["identified"]  # the record says what was captured, not what was fed
    lambert = next(c for c in result.checks if c.id == "lambert")
    assert not any("each stage on its own" in n for n in lambert.notes), lambert.notes
