"""Every finding pinned to the statement of the student's source that produces it (issue 25).

After grading, :func:`pin` maps each finding (a check's diagnosis, a minor deviation's note, a
stage's verdict on an output) to the output or colour it concerns and names the statement that
writes it (:mod:`harness.submission.statements`): ``file``, ``line`` and ``excerpt`` in the
result. Where a vertex output is wrong and no catalogue entry names it, :func:`departures`
captures the sub-expressions of the statement that writes it (the vertex shader rewritten to
hand each on as an extra output, captured by transform feedback and identified against the
same catalogue) and names the first one that departs from the assignment; that finding
replaces the "closest known mistake" of the checks no mistake explains. It runs only for a
wrong, unnamed output of a failing check.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from harness.result import CheckResult, Diagnosis
from harness.submission.source import ShaderSource
from harness.submission.statements import (
    Expr,
    Span,
    colour_writer,
    expression_tree,
    inserted_before,
    reader_of,
    uses_legacy_io,
    writer_of,
)

if TYPE_CHECKING:
    from harness.judge.stages import VertexEvidence
    from harness.program.binding import Binding
    from harness.program.render import Renderer
    from harness.scene.suite import Suite

MAX_SUBEXPRESSIONS = 16  # 5 components each: with the student's own outputs within the driver's 128
_PREFIX = "harness_ln_"
# overloads that hand any value on as a vec4 and its number of components (a matrix: none shown)
_HELPERS = """
vec4 harness_ln_v(float x) { return vec4(x, 0.0, 0.0, 0.0); }
vec4 harness_ln_v(vec2 x) { return vec4(x, 0.0, 0.0); }
vec4 harness_ln_v(vec3 x) { return vec4(x, 0.0); }
vec4 harness_ln_v(vec4 x) { return x; }
vec4 harness_ln_v(mat3 x) { return vec4(0.0); }
vec4 harness_ln_v(mat4 x) { return vec4(0.0); }
float harness_ln_n(float x) { return 1.0; }
float harness_ln_n(vec2 x) { return 2.0; }
float harness_ln_n(vec3 x) { return 3.0; }
float harness_ln_n(vec4 x) { return 4.0; }
float harness_ln_n(mat3 x) { return 9.0; }
float harness_ln_n(mat4 x) { return 16.0; }
"""
_STEP = "the sub-expressions of the statement, captured at every vertex"


@dataclass
class Departure:
    """The first sub-expression of an output's statement that departs from the assignment."""

    output: str
    span: Span  # the statement it is in
    words: str  # "vert.glsl:18 `model * vec4(normal, 0.0)` is ...; `normalMat * (…)` applies ..."


# ------------------------------------------------------------------ sub-expressions, captured
def _nodes(root: Expr) -> list[Expr]:
    out, stack = [], [root]
    while stack:
        e = stack.pop(0)
        out.append(e)
        stack.extend(e.children)
    return out


def _rewrite(vertex: ShaderSource, nodes: list[Expr]) -> str:
    legacy = uses_legacy_io(vertex)
    io = "varying" if legacy else "out"
    decl = "".join(f"{io} vec4 {_PREFIX}s{k};\n{io} float {_PREFIX}d{k};\n" for k in range(len(nodes)))
    inserts = [
        (e.anchor, f"{_PREFIX}s{k} = {_PREFIX}v({e.text}); {_PREFIX}d{k} = {_PREFIX}n({e.text});\n")
        for k, e in enumerate(nodes)
    ]
    return inserted_before(vertex, inserts, "\n" + decl + _HELPERS)


def _identified(renderer: Renderer, vertex: ShaderSource, binding: Binding, suite: Suite, nodes: list[Expr], cases):
    """Each node's OutputVerdict (None: not a vector, or not captured)."""
    from harness.judge.vertex_stage import identify
    from harness.program.capture import Capture, CaseCapture, InstanceCapture, Output, capture

    text = _rewrite(vertex, nodes)
    cap = capture(renderer, ShaderSource(text, vertex.path, vertex.line_map), binding, cases)
    if not cap.ok:
        return [None] * len(nodes)
    first = next(iter(cap.cases.values())).instances[0].outputs
    dims = {}
    for k in range(len(nodes)):
        d = first.get(f"{_PREFIX}d{k}")
        if d is not None and len(d) and int(round(float(d[0, 0]))) in (1, 2, 3, 4):
            dims[k] = int(round(float(d[0, 0])))
    outputs = {"gl_Position": cap.outputs["gl_Position"]}
    for k, d in dims.items():
        outputs[f"{_PREFIX}s{k}"] = Output(f"{_PREFIX}s{k}", "float" if d == 1 else f"vec{d}", d)
    cases_out = {}
    for cid, cc in cap.cases.items():
        insts = []
        for inst in cc.instances:
            values = {"gl_Position": inst.outputs["gl_Position"]}
            values |= {f"{_PREFIX}s{k}": inst.outputs[f"{_PREFIX}s{k}"][:, :d] for k, d in dims.items()}
            insts.append(InstanceCapture(inst.solid, inst.model, inst.positions, inst.normals, values))
        cases_out[cid] = CaseCapture(cc.case, insts)
    stage = identify(Capture(outputs, cases_out))
    by_name = {v.name: v for v in stage.outputs}
    return [by_name.get(f"{_PREFIX}s{k}") for k in range(len(nodes))]


def _role_words(binding: Binding, name: str) -> str:
    role = binding.roles.get(name)
    if role is None:
        block = next((n for n in binding.roles if n.endswith("." + name)), None)
        role = binding.roles.get(block) if block else None
    return f" (bound as {role.role.replace('_', ' ')})" if role is not None and role.role != "matrix" else ""


def _departure(output: str, root: Expr, verdicts: dict[int, Any], binding: Binding) -> Departure | None:
    node, span = root, root.span
    for _ in range(64):
        vectors = [c for c in node.children if verdicts.get(id(c)) is not None]
        unknown = [c for c in vectors if not verdicts[id(c)].identified]
        if not unknown:
            break
        node = unknown[0]
        span = node.span or span
    if span is None:
        return None
    known = [c for c in node.children if verdicts.get(id(c)) is not None and verdicts[id(c)].identified]
    known = [c for c in known if verdicts[id(c)].quantity != "constant"] or known
    v = verdicts.get(id(node))
    closest = f" (closest: {v.closest})" if v is not None and v.closest else ""
    if known:
        inner = known[-1]
        what = verdicts[id(inner)].meaning
        outer = node.text.replace(inner.text, "(…)", 1) if inner.text != node.text else node.text
        if node.matrix_operand:
            then = f"applies a further matrix, {node.matrix_operand}{_role_words(binding, node.matrix_operand)}"
        else:
            then = f"makes of it no quantity the harness knows{closest}"
        words = f"{span.where} `{inner.text}` is the {what}; `{outer}` {then}"
    else:
        words = f"{span.where} `{node.text}` is no quantity the harness knows{closest}"
    return Departure(output, span, words)


def departures(
    renderer: Renderer, vertex: ShaderSource, binding: Binding, suite: Suite, stages: VertexEvidence | None
) -> list[Departure]:
    """For each vertex output no catalogue entry names (gl_Position included), the first
    sub-expression of its statement that departs from the assignment. Never raises: a statement
    that cannot be rewritten or captured gives no departure."""
    if stages is None or not stages.ok:
        return []
    found = []
    try:
        wrong = [v for v in stages.stage.verdicts if not v.identified]
        cases = [suite.case(c) for c in stages.cases]
        for v in wrong:
            root = expression_tree(vertex, v.name)
            if root is None:
                continue
            nodes = [e for e in _nodes(root) if e is not root][:MAX_SUBEXPRESSIONS]
            if not nodes:
                continue
            verdicts = dict(zip(map(id, nodes), _identified(renderer, vertex, binding, suite, nodes, cases)))
            d = _departure(v.name, root, verdicts, binding)
            if d is not None:
                found.append(d)
    except Exception:  # a surprise in the rewrite costs the finding, never the check
        return found
    return found


# ------------------------------------------------------------------ findings pinned to lines
_LIGHT_CODES = ("light-", "mixed-spaces")


def _output_of(code: str, stage: dict[str, Any]) -> str | None:
    """The vertex output a diagnosis code is about, by the stage's identification."""
    outputs = ([stage["position"]] if isinstance(stage.get("position"), dict) else []) + [
        o for o in stage.get("outputs") or [] if isinstance(o, dict)
    ]
    for o in outputs:
        if code in (o.get("mistakes") or []):
            return o.get("name")
    return None


def _span_of_error(result: CheckResult, sources: dict[str, ShaderSource]) -> Span | None:
    for e in result.errors:
        if e.file and e.line:
            src = sources.get(e.stage or "")
            text = ""
            if src is not None and src.path == e.file:
                lines = src.text.split("\n")
                text = lines[e.line - 1].strip() if 0 < e.line <= len(lines) else ""
            return Span(e.file, e.line, text)
    return None


def _set(d: Diagnosis, span: Span | None) -> None:
    if span is not None and d.file is None:
        d.file, d.line, d.excerpt = span.file, span.line, span.excerpt


def pin(
    result: CheckResult,
    vertex: ShaderSource | None,
    fragment: ShaderSource | None,
    found: list[Departure] | None = None,
    geometry_codes: frozenset[str] = frozenset(),
) -> None:
    """Name the statement of every finding of ``result``: diagnoses, minor notes, stage outputs."""
    one_brightness(result)
    stage = (result.stages or {}).get("vertex") if isinstance((result.stages or {}).get("vertex"), dict) else {}
    sources = {"vertex": vertex, "fragment": fragment}
    light = next((b.name for b in result.bindings if b.role == "light_position"), "")
    colour = colour_writer(fragment)
    by_output = {d.output: d for d in found or []}
    departure = next(iter(found or []), None)
    for o in ([stage.get("position")] if isinstance(stage.get("position"), dict) else []) + list(
        stage.get("outputs") or []
    ):
        if isinstance(o, dict):
            span = writer_of(vertex, str(o.get("name") or ""))
            o["source"] = span.to_json() if span is not None else None
            d = by_output.get(str(o.get("name")))
            if d is not None:
                o["departure"] = d.words
                o["evidence"] = [*(o.get("evidence") or []), d.words]
    frag = (result.stages or {}).get("fragment")
    if isinstance(frag, dict):
        for t in frag.get("terms") or []:
            if isinstance(t, dict):
                t["source"] = colour.to_json() if colour is not None else None
    for item in result.checks:
        d = item.diagnosis
        if d is not None:
            code = d.code
            if code == "unexplained":
                _unexplained(d, departure)
            if d.file is None:
                output = _output_of(code, stage)
                if output is not None:
                    span = writer_of(vertex, output)
                elif code in geometry_codes:
                    span = writer_of(vertex, "gl_Position")
                elif result.errors and any(e.kind == code for e in result.errors):
                    span = _span_of_error(result, sources)
                elif code.startswith(_LIGHT_CODES):
                    span = reader_of(fragment, light) or colour
                else:
                    span = colour
                _set(d, span)
        item.note_sources = [_note_source(n, stage, vertex, colour) for n in item.notes]


def _note_source(note: str, stage: dict[str, Any], vertex: ShaderSource | None, colour: Span | None):
    if ("per vertex" in note or note.startswith("Your vertex shader")) and vertex is not None:
        for o in stage.get("outputs") or []:
            if isinstance(o, dict) and str(o.get("quantity") or "").startswith("light."):
                span = writer_of(vertex, str(o.get("name")))
                if span is not None:
                    return span.to_json()
    return colour.to_json() if colour is not None else None


def _unexplained(d: Diagnosis, departure: Departure | None) -> None:
    """An unexplained check: its "closest known mistake" (never the mistake) replaced by the
    statement's departing sub-expression where one was found, and the hint pointed at it."""
    d.evidence = [e for e in d.evidence if not e.startswith("closest known mistake")]
    if departure is not None and departure.words not in d.evidence:
        d.evidence.insert(0, departure.words)
        _set(d, departure.span)
        d.hint = f"Look at {departure.span.where}: check each factor of that statement against Figure 1 and eq. (7)."


def one_brightness(result: CheckResult) -> None:
    """One brightness factor per report: where the fragment shader, fed exactly, shows its
    brightness term, that is the factor the report gives (the problems line included), not the
    images' fit, which a vertex-stage mistake spoils ([9.3] beside "x 3.14" in one report)."""
    frag = (result.stages or {}).get("fragment")
    if not isinstance(frag, dict) or not (frag.get("fed") and frag.get("exact")) or result.expected_scale is None:
        return
    term = next((t for t in frag.get("terms") or [] if isinstance(t, dict) and t.get("term") == "brightness"), None)
    size = term.get("size") if term is not None else None
    if not size or len(size) != len(result.expected_scale):
        return
    frag["brightness"] = [round(float(f) * float(e), 6) for f, e in zip(size, result.expected_scale)]
    for e in result.errors:
        if e.kind == "radiometry":
            e.message = (
                f"brightness is {[round(float(f), 3) for f in size]} times c_d/pi * E_L (eq. 7) for the c_d and E_L "
                "the harness set, measured on exact inputs"
            )
