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
    },
    key=len,
    reverse=True,
)
_DROP = {"u", "a", "in", "i", "uni", "uniform", "attr", "attrib", "g", "s", "the", "my", "m_", "o"}
_CAMEL = re.compile(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z]+|[A-Z]+|\d+")


def _segment(word: str) -> list[str]:
    """Split a lowercase compound into vocabulary words, or keep it whole if it won't split."""
    out, i = [], 0
    while i < len(word):
        for v in VOCABULARY:
            if word.startswith(v, i):
                out.append(v)
                i += len(v)
                break
        else:
            return [word]
    return out


_WORDS = set(VOCABULARY)


def _stem(word: str) -> str:
    """lighting -> light, lights -> light, matrices -> matrix, colors -> color."""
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
