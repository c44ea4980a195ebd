"""A colour that no model explains, split into the summands of the statement that writes it
(issue 25, item 7, the fragment side).

``tmp = ils * vec4(1, 1, 0, 1) + 0.15 * acouleur + 0.85 * ild * couleur``: a right Lambert term
beside an ambient constant and a specular lobe of a kind the term fit does not know. The fit of
the whole is not exact, so every shading check would fail "unexplained", though a TA charges
only Lambert (terms added) and passes the point light (the light term is right). Here the
fragment shader is rewritten so that one int uniform picks which summand the sum is replaced by
(one program), and each summand is drawn alone at the probe on exact inputs (the same feeder)
and fitted alone: the summand that is the diffuse cosine towards the light (any constant scale)
decides the point light and Lambert's per-fragment cosine; every other summand is a term added
to it, charged to Lambert under its catalogued code (``ambient`` for a constant, ``specular``
for a lobe) with the statement and the sub-expression named. Runs only where the fit of the
whole is not exact: one compile and one probe render per summand (at most
statements.MAX_SUMMANDS).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from harness.submission.source import ShaderSource
from harness.submission.statements import ColourSum, Span, colour_sum, with_one_summand

if TYPE_CHECKING:
    from harness.program.binding import Binding
    from harness.program.feeder import FeedOutput
    from harness.program.render import Renderer

SELECTOR = "harness_sm_which"  # the int uniform that picks the summand drawn
# a summand "is there" where some probe sample is brighter than this fraction of the brightest
# colour of all summands: one fed 0 (a uniform strength) is exactly 0, the smallest real term of
# the fixtures (an ambient 0.045 = 0.15 * 0.3 of a brightest 0.9) is 50 times above it
PRESENT_MIN = 1e-3
# summand kind -> (the diagnosis code charged, its words after the excerpt)
KINDS = {
    "light": (None, "the diffuse cosine towards the light"),
    "ambient": ("ambient", "an ambient term"),
    "specular": ("specular", "a specular lobe"),
    "other": ("unexplained", "a term no catalogued mistake names"),
}


@dataclass(frozen=True)
class Summand:
    text: str  # as the student wrote it
    kind: str  # light / ambient / specular / other (KINDS)
    fitted: str  # what the term fit makes of it alone, in words
    exact: bool
    radiometry_ok: bool | None = None  # a light term's size against c_d E_L / π (None: not judged)

    @property
    def code(self) -> str | None:
        return KINDS[self.kind][0]


@dataclass(frozen=True)
class SummandSplit:
    span: Span  # the statement the sum is in
    summands: tuple[Summand, ...]

    @property
    def light(self) -> Summand | None:
        return next((s for s in self.summands if s.kind == "light"), None)

    @property
    def added(self) -> list[Summand]:
        return [s for s in self.summands if s.kind != "light"]

    @property
    def codes(self) -> list[str]:
        """The codes of the terms added to the light term, in the order they are written."""
        return list(dict.fromkeys(s.code for s in self.added if s.code))

    def light_words(self) -> str:
        s = self.light
        return "" if s is None else f"{self.span.where} `{s.text}` is the diffuse cosine towards the light ({s.fitted})"

    def added_words(self) -> str:
        """ "hello.fs:21 `0.15 * acouleur` is an ambient term; `ils * vec4(…)` a specular lobe" """
        parts = [f"`{s.text}` {'is ' if k == 0 else ''}{KINDS[s.kind][1]}" for k, s in enumerate(self.added)]
        return f"{self.span.where} " + "; ".join(parts) if parts else ""

    def to_json(self) -> dict[str, Any]:
        return {
            "source": self.span.to_json(),
            "summands": [
                {
                    "text": s.text,
                    "kind": s.kind,
                    "code": s.code,
                    "fitted": s.fitted,
                    "exact": s.exact,
                    "radiometry_ok": s.radiometry_ok,
                }
                for s in self.summands
            ],
        }


def _kind(r, calls: frozenset[str]) -> str:
    """A summand's kind by its fit alone (a ProbeResponse) and the functions it calls: a lobe the
    fit knows (Blinn-Phong, Phong towards the light at the camera), or one it does not (``r``
    against a fixed view vector) that its statement makes with ``pow`` of a ``dot`` or ``reflect``."""
    if r.exact and r.light == "diffuse" and not (r.ambient or r.lobe or r.gamma):
        return "light"
    if r.exact and r.light is None and r.ambient and not (r.lobe or r.gamma):
        return "ambient"
    if (r.exact and r.lobe is not None) or ("pow" in calls and calls & {"dot", "reflect"}):
        return "specular"
    return "other"


def split(
    renderer: Renderer,
    vertex: ShaderSource,
    fragment: ShaderSource,
    feeds: list[FeedOutput],
    binding: Binding,
    radiometry_tol: float = 0.0,
) -> SummandSplit | None:
    """The colour's summands, each drawn alone at the probe on exact inputs and fitted alone;
    None where the colour is not a sum, the rewrite does not build, or no summand is the light
    term (then nothing changes). Never raises: a surprise costs the finding, not the check."""
    found = colour_sum(fragment)
    if found is None:
        return None
    try:
        return _split(renderer, vertex, fragment, feeds, binding, found, radiometry_tol)
    except Exception:  # a driver or rewrite surprise: the images decide as before
        return None


def _split(renderer, vertex, fragment, feeds, binding, found: ColourSum, tol: float) -> SummandSplit | None:
    from harness.judge.fragment_stage import probe_response
    from harness.program.feeder import build_feeder, make_probe

    text = with_one_summand(fragment, found, SELECTOR)
    feeder, _ = build_feeder(renderer, vertex, ShaderSource(text, fragment.path, fragment.line_map), feeds, binding)
    if feeder is None:
        return None
    probe = make_probe()
    try:
        colours = [
            feeder.render_probe(probe, {SELECTOR: k}).colour.astype(np.float64) for k in range(len(found.summands))
        ]
    finally:
        feeder.release()
    top = max(max(float(np.max(np.abs(c))) for c in colours), 1e-6)
    summands = []
    for k, (text, colour) in enumerate(zip(found.summands, colours)):
        if not float(np.max(np.abs(colour))) > PRESENT_MIN * top:
            continue  # nothing there on exact inputs (a strength fed 0): neither a term nor a mistake
        r = probe_response(colour, probe, binding.expected_scale, tol)
        calls = found.calls[k] if k < len(found.calls) else frozenset()
        summands.append(Summand(" ".join(text.split()), _kind(r, calls), r.words, r.exact, r.radiometry_ok))
    out = SummandSplit(found.span, tuple(summands))
    if out.light is None or len(summands) < 2:
        return None
    return out
