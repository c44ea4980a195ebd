"""Findings pinned to the student's statements (issue 25, item 7): which statement writes an
output (tree-sitter-glsl), and, for an output no catalogue entry names, the first sub-expression
of that statement that departs from the assignment (captured by transform feedback on llvmpipe)."""

from __future__ import annotations

import json

from helpers import SHADERS, pair

from harness.submission.source import ShaderSource
from harness.submission.statements import colour_writer, expression_tree, reader_of, writer_of

TWICE = SHADERS / "compound" / "lines-normal-through-m-twice"

BLOCK_VERT = """#version 410 core
in vec3 position;
in vec3 normal;
uniform mat4 model, view, projection;
out VS_OUT {
    vec3 pos;
    vec3 nrm;
} vs_out;

void main() {
    vec3 n = transpose(inverse(mat3(model))) * normal;
    vs_out.nrm = n;
    vs_out.pos = (model * vec4(position, 1.0)).xyz;
    gl_Position = projection * view * model * vec4(position, 1.0);
}
"""

OVERWRITE_FRAG = """#version 330 core
in vec3 n;
uniform vec3 lightPosition;
out vec4 color;
void main() {
    float c = max(dot(normalize(n), normalize(lightPosition)), 0.0);
    color = vec4(vec3(c), 1.0);
    color = vec4(0.3, 0.3, 0.3, 1.0);
}
"""


def test_the_writer_of_each_output_is_its_last_assignment():
    src = ShaderSource(BLOCK_VERT, "v.glsl")
    assert writer_of(src, "gl_Position").line == 14
    assert writer_of(src, "VS_OUT.nrm").line == 12 and writer_of(src, "VS_OUT.nrm").excerpt == "vs_out.nrm = n;"
    assert writer_of(src, "VS_OUT.pos").line == 13
    assert writer_of(src, "nothing") is None and writer_of(None, "gl_Position") is None
    # a colour overwritten after the shading: the constant is the statement that counts
    frag = ShaderSource(OVERWRITE_FRAG, "f.glsl")
    assert colour_writer(frag).line == 8 and "0.3" in colour_writer(frag).excerpt
    assert reader_of(frag, "lightPosition").line == 6


def test_lines_are_the_students_own_through_the_line_map():
    """Text assembled from includes: each line reported at the file and line it came from."""
    lines = BLOCK_VERT.split("\n")
    line_map = [("main.vert", i + 1) for i in range(10)] + [("normals.glsl", 40 + i) for i in range(len(lines) - 10)]
    src = ShaderSource(BLOCK_VERT, "main.vert", line_map)
    assert (writer_of(src, "VS_OUT.nrm").file, writer_of(src, "VS_OUT.nrm").line) == ("normals.glsl", 41)
    assert writer_of(src, "gl_Position").where == "normals.glsl:43"


def test_a_product_chain_is_read_as_the_vector_through_each_matrix():
    """``A * B * v`` parses as ``(A * B) * v``; the sub-expressions a TA reads are ``B * v`` and
    ``A * (B * v)``, and a local is followed back to the statement that sets it."""
    vertex, _ = pair(TWICE)
    root = expression_tree(vertex, "vNormal")
    chain = root.children[0]
    assert chain.text == "normalMat * model * vec4(normal, 0.0)" and chain.matrix_operand == "normalMat"
    assert [c.text for c in chain.children] == ["normalMat", "model * vec4(normal, 0.0)"]
    gl = expression_tree(vertex, "gl_Position")
    world = gl.children[1].children[1]
    assert world.text == "world" and world.children[0].text == "model * vec4(position, 1.0)"
    assert world.children[0].span.line == 15


def test_an_unnamed_normal_is_explained_by_its_first_departing_subexpression(checked):
    result = checked(TWICE)
    normals = next(c for c in result.checks if c.id == "normals")
    d = normals.diagnosis
    assert not normals.passed and d.code == "unexplained"
    assert (d.file, d.line) == (str(TWICE / "task3.vert"), 18) and d.excerpt.startswith("vNormal = vec3(")
    first = d.evidence[0]
    assert "`model * vec4(normal, 0.0)` is the normal through M itself" in first
    assert "`normalMat * (…)` applies a further matrix, normalMat" in first
    assert not any("closest known mistake" in e for e in d.evidence)
    assert "Compare your image" not in d.hint and "task3.vert:18" in d.hint
    doc = json.loads(json.dumps(result.to_json()))
    out = {o["name"]: o for o in doc["stages"]["vertex"]["outputs"]}
    assert out["vNormal"]["source"]["line"] == 18 and "departure" in out["vNormal"]
    assert doc["checks"][2]["diagnosis"]["line"] == 18
    assert result.timings["subexpressions"] > 0  # measured apart: only a wrong, unnamed output pays it


def test_a_passing_check_captures_no_subexpressions(checked):
    result = checked(SHADERS / "reference")
    assert result.passed and "subexpressions" not in result.timings
    assert all(o["source"]["line"] for o in result.stages["vertex"]["outputs"])


def test_the_html_report_shows_each_findings_line(checked, tmp_path):
    from harness.report.html import write_submission_report

    result = checked(TWICE)
    html = write_submission_report(result, tmp_path / "report").read_text(encoding="utf-8")
    assert 'class="where"><span class="mono loc">' in html and "task3.vert:18</span>" in html
    assert "<code>vNormal = vec3(normalMat * model * vec4(normal, 0.0));</code>" in html
