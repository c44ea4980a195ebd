"""Extra terms behind uniforms (issue 25, item 9): an ambient, specular or emissive term whose
strength is a uniform the harness feeds 0 is invisible in every render, yet reviewers deduct
for it. On exact inputs (the feeder, the probe) those uniforms are fed non-zero values: where
the colour changes, the term is there, named by the term fit and priced as the ``[[minor]]``
entry MINOR of rubric.toml. Costs nothing where the binding feeds no such uniform 0; else a
feeder and two probe renders (the fit on the probe's 2,048 samples).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from harness.judge.colour_write import ColourWrite
    from harness.judge.stages import VertexEvidence
    from harness.program.binding import Binding
    from harness.program.render import Renderer
    from harness.submission.source import ShaderSource

MINOR = "extra-term-behind-uniform"
# values the zero-fed uniforms take on exact inputs: a scalar 8 (a strength of 8 c_d E_L, or an
# exponent of 8 that the lobe fit tells from the diffuse cosine), a vector 0.5 per component
SCALAR, VECTOR = 8.0, 0.5


@dataclass
class ExtraTerms:
    uniforms: list[str]  # the zero-fed uniforms that change the colour when fed non-zero
    words: str  # what the fit names, "an ambient term of 8 c_d∘E_L; a Blinn-Phong lobe ..."
    where: list[ColourWrite] = field(default_factory=list)  # the first statement using each uniform
    codes: list[str] = field(default_factory=list)  # the catalogue's codes of the terms found (ambient, specular)

    def detail(self) -> str:
        values = f"fed {SCALAR:g} (a scalar) or {VECTOR:g} per component instead of 0"
        lines = f" ({'; '.join(w.where() for w in self.where)})" if self.where else ""
        return f"Found on exact inputs with {', '.join(self.uniforms)} {values}: {self.words}{lines}."

    def to_json(self) -> dict:
        """``result.stages["extra_terms"]``: what was found, and where."""
        return {
            "minor": MINOR,
            "uniforms": list(self.uniforms),
            "found": self.words,
            "codes": list(self.codes),
            "where": [{"file": w.file, "line": w.line, "excerpt": w.excerpt} for w in self.where],
        }


def _candidates(binding: Binding) -> list[str]:
    """Uniforms fed 0 as not part of eq. (7): named ambient, specular, shininess, emissive
    (binding._vector_role). A factor whose name says nothing, calibrated to 0, is left alone: an
    offset the application sets to 0 (shaders/variants/unnamed-factor-switch-offset's bias) is
    as likely as a term, and its name does not say which."""
    out = []
    for inp in binding.inputs:
        if inp.kind not in ("uniform", "block-member") or inp.gl_type not in ("float", "vec3", "vec4"):
            continue
        role = binding.roles[inp.name]
        if role.role == "zero" and role.note.startswith("not part of eq. (7)"):
            out.append(inp.name)
    return out


def extra_terms(
    renderer: Renderer, vertex: ShaderSource, fragment: ShaderSource, binding: Binding, stages: VertexEvidence
) -> ExtraTerms | None:
    """The terms behind zero-fed uniforms of the fragment shader, or None where there is none
    (or the fragment shader cannot be fed exact inputs: then nothing is said)."""
    names = _candidates(binding)
    if not names or not stages.ok or stages.capture is None or stages.capture.cases is None:
        return None
    # imported only here: a passing check without such uniforms never loads the fragment stage
    from harness.judge.colour_write import first_use
    from harness.judge.fragment_stage import CHANGE_MIN, feed_outputs, probe_terms
    from harness.program.feeder import build_feeder, make_probe

    try:
        feeder, _ = build_feeder(renderer, vertex, fragment, feed_outputs(stages.capture, stages.stage), binding)
    except Exception:  # a driver or binding surprise: the finding is not made, the grade stands
        return None
    if feeder is None:
        return None
    try:
        own = {i.name: i for i in feeder.binding.inputs}
        read = [n for n in names if n in own and own[n].kind == "uniform"]  # the fragment shader's
        if not read:
            return None
        probe = make_probe()
        base = feeder.render_probe(probe).colour.astype(np.float64)
        extra = {n: SCALAR if own[n].gl_type == "float" else (VECTOR,) * own[n].components for n in read}
        fed = feeder.render_probe(probe, extra).colour.astype(np.float64)
    finally:
        feeder.release()
    top = max(float(np.max(np.abs(base))), 1e-6)
    if not np.max(np.abs(fed - base)) > CHANGE_MIN * top:
        return None
    changed = [n for n in read]  # fed together: the term is behind one or more of them
    where = [w for n in changed if (w := first_use(fragment, n))]
    words, codes = probe_terms(fed, probe)
    return ExtraTerms(changed, words, list(dict.fromkeys(where)), codes)
