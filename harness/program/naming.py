"""Name tokens: how the harness reads what a student called a variable.

``u_ModelInvTr`` -> [model, inv, tr]; ``vertexPosition_modelspace`` -> [vertex, position,
model, space]; ``modelviewmatrix`` -> [model, view, matrix]; ``PVM`` -> [pvm]. Prefixes such
as ``u_``/``a_``/``in_`` are dropped. Pure functions, no GL.
"""

from __future__ import annotations

import re

# words a compound like "modelviewprojection" or "lightpos" is split into (longest first)
VOCABULARY = sorted(
    {
        "model",
        "view",
        "projection",
        "proj",
        "perspective",
        "persp",
        "world",
        "object",
        "obj",
        "local",
        "camera",
        "cam",
        "eye",
        "clip",
        "screen",
        "ndc",
        "normal",
        "normals",
        "matrix",
        "mat",
        "light",
        "lamp",
        "pos",
        "position",
        "positions",
        "dir",
        "direction",
        "color",
        "colour",
        "col",
        "rgb",
        "diffuse",
        "albedo",
        "base",
        "inverse",
        "inv",
        "transpose",
        "trans",
        "vertex",
        "vert",
        "space",
        "to",
        "from",
        "intensity",
        "irradiance",
        "radiance",
        "power",
        "time",
        "resolution",
        "viewport",
        "size",
        "aspect",
        "near",
        "far",
        "fov",
        "material",
        "surface",
        "reflectance",
        "brdf",
        "look",
        "at",
        "lookat",
        "origin",
        "center",
        "centre",
        "coord",
        "coords",
        "tex",
        "uv",
        "in",
        "out",
        "it",
        # German and Spanish, as courses in those languages name their matrices and lights
        "modell",
        "welt",
        "ansicht",
        "kamera",
        "projektion",
        "perspektive",
        "licht",
        "farbe",
        "modelo",
        "mundo",
        "objeto",
        "vista",
        "camara",
        "proyeccion",
        "perspectiva",
        "matriz",
        "luz",
        "posicion",
        # German compounds join with an s: Projektionsmatrix, Ansichtsmatrix (see _LINKED)
        "projektions",
        "ansichts",
    },
    key=len,
    reverse=True,
)
_DROP = {"u", "a", "in", "i", "uni", "uniform", "attr", "attrib", "g", "s", "the", "my", "m_", "o"}
_CAMEL = re.compile(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z]+|[A-Z]+|\d+")


_BY_LETTER: dict[str, list[str]] = {}
for _v in VOCABULARY:  # longest first, as VOCABULARY
    _BY_LETTER.setdefault(_v[0], []).append(_v)


def _segment(word: str) -> list[str]:
    """Split a lowercase compound into vocabulary words, or keep it whole if it won't split.

    Longest words first, backing off where the rest will not split: "modellocation" is
    model + location although "modell" (German) matches first."""
    n = len(word)
    first: list[str | None] = [None] * n + [""]  # the word a split of word[i:] starts with
    for i in range(n - 1, -1, -1):  # from the end: linear in the length, no recursion
        words = _BY_LETTER.get(word[i], ())
        first[i] = next((v for v in words if word.startswith(v, i) and first[i + len(v)] is not None), None)
    if first[0] is None:
        return [word]
    out, i = [], 0
    while i < n:
        out.append(first[i])
        i += len(first[i])
    return out


_WORDS = set(VOCABULARY)


_LINKED = {"projektions": "projektion", "ansichts": "ansicht"}


def _stem(word: str) -> str:
    """lighting -> light, lights -> light, matrices -> matrix, colors -> color."""
    if word in _LINKED:
        return _LINKED[word]
    if word in _WORDS:
        return word
    if word == "matrices":
        return "matrix"
    for suffix in ("ing", "es", "s"):
        if word.endswith(suffix) and word[: -len(suffix)] in _WORDS:
            return word[: -len(suffix)]
    return word


def tokens(name: str) -> list[str]:
    """Lowercase tokens of one name component (no dots)."""
    raw = [t.lower() for part in re.split(r"[^A-Za-z0-9]+", name) for t in _CAMEL.findall(part)]
    words = [_stem(w) for t in raw for w in (_segment(t) if len(t) > 3 else [t])]
    while len(words) > 1 and words[0] in _DROP:
        words = words[1:]
    return words


def path_tokens(name: str) -> list[list[str]]:
    """Tokens per component of a dotted GL name: 'Scene.camera.V' -> [[scene],[camera],[v]]."""
    return [tokens(re.sub(r"\[\d+\]", "", part)) for part in name.split(".") if part]
