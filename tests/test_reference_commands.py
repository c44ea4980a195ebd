"""`harness scenes`, `harness reference` and `harness render`, through the real CLI entry."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest
from helpers import assert_same_reference

from harness.cli import main
from harness.judge.compare import dilate
from harness.reference import cache as refcache
from harness.reference import exr
from harness.scene.suite import load_suite

ROOT = Path(__file__).resolve().parent.parent
REF_VERT = ROOT / "shaders" / "reference" / "task3.vert"
REF_FRAG = ROOT / "shaders" / "reference" / "task3.frag"
SUITE = load_suite()


@pytest.fixture
def cache(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv("HARNESS_CACHE_DIR", str(d))
    return d


def _read(path):
    buf = oiio.ImageBuf(str(path))
    assert not buf.has_error, buf.geterror()
    return buf.spec(), np.asarray(buf.get_pixels(oiio.FLOAT))


def test_scenes_lists_every_case(capsys):
    assert main(["scenes"]) == 0
    out = capsys.readouterr().out.splitlines()
    body = out[2:]
    assert [line.split()[0] for line in body] == [c.id for c in SUITE.cases]
    mixed = next(line for line in body if line.startswith("mixed-instances"))
    assert "tetrahedron+icosahedron+dodecahedron" in mixed and "256x256" in mixed
    assert any(line.startswith("landscape-320x240") and "320x240" in line for line in body)
    assert any("2x cube" in line for line in body if line.startswith("two-cubes-occlusion"))


def test_scenes_json_and_bad_suite(capsys, tmp_path):
    assert main(["scenes", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows[0] == {"id": "cube-basic", "solids": "cube", "viewport": "256x256", "purpose": SUITE.cases[0].purpose}
    bad = tmp_path / "bad.toml"
    bad.write_text("[[case]\n")
    assert main(["scenes", "--suite", str(bad)]) == 2
    assert "not valid TOML" in capsys.readouterr().err


@pytest.mark.parametrize("source", ["analytic", pytest.param("pyrender", marks=pytest.mark.pyrender)])
def test_reference_exr(cache, tmp_path, source):
    out = tmp_path / "ref.exr"
    assert main(["reference", "--case", "landscape-320x240", "-o", str(out), "--source", source]) == 0
    ref, meta = exr.read_reference_exr(out)
    case = SUITE.case("landscape-320x240")
    assert meta["harness:source"] == source and meta["harness:case_hash"] == case.content_hash()
    assert ref.shade.shape == (240, 320)
    # rendered afresh here, where the command read the bundle made on another machine
    cached = refcache.get_references([case], source, cache)[case.id]
    assert_same_reference(cached, ref, f"{source} {case.id}")


def test_reference_png_is_8_bit_grey_shade(cache, tmp_path):
    out = tmp_path / "ref.png"
    assert main(["reference", "--case", "seed-example", "-o", str(out)]) == 0
    spec, px = _read(out)
    assert (spec.nchannels, spec.format) == (1, oiio.TypeDesc("uint8"))
    ref = refcache.get_references([SUITE.case("seed-example")], "analytic", cache)["seed-example"]
    np.testing.assert_array_equal(np.round(px[..., 0] * 255), np.round(ref.shade * 255))


def test_reference_usage_errors(cache, tmp_path, capsys):
    assert main(["reference", "--case", "no-such", "-o", str(tmp_path / "r.png")]) == 2
    assert "harness scenes" in capsys.readouterr().err
    assert main(["reference", "--case", "cube-basic", "-o", str(tmp_path / "noext")]) == 2
    assert main(["reference", "--case", "cube-basic"]) == 2  # -o missing (argparse)


def test_render_reference_shaders(cache, tmp_path):
    out = tmp_path / "stu.png"
    assert main(["render", str(REF_VERT), str(REF_FRAG), "--case", "portrait-240x320", "-o", str(out)]) == 0
    spec, px = _read(out)
    assert (spec.width, spec.height, spec.nchannels) == (240, 320, 3)
    ref = refcache.get_references([SUITE.case("portrait-240x320")], "analytic", cache)["portrait-240x320"]
    lit = px.max(axis=-1) > 0
    assert lit.sum() > 0.9 * ref.coverage.sum()
    assert not (lit & ~dilate(ref.coverage)).any()  # the student's image is the same geometry


def test_render_compile_error_exits_1(cache, tmp_path, capsys):
    bad = tmp_path / "bad.frag"
    bad.write_text("#version 330 core\nout vec4 c;\nvoid main() { c = vec4(1.0) }\n")
    assert main(["render", str(REF_VERT), str(bad), "--case", "cube-basic", "-o", str(tmp_path / "x.png")]) == 1
    err = capsys.readouterr().err
    assert "bad.frag:3" in err and "error" in err
    assert not (tmp_path / "x.png").exists()
    assert (
        main(["render", str(tmp_path / "none.vert"), str(bad), "--case", "cube-basic", "-o", str(tmp_path / "x.png")])
        == 2
    )
