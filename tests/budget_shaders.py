"""Shader pairs for the draw budget (harness/judge/budget.py): correct ones that work hard, and
loops that never end, in every form. benchmarks/render_budget.py measures them; the tests check
the correct ones pass and the loops fail as "too-slow"."""

from __future__ import annotations

from pathlib import Path

_REF = Path(__file__).resolve().parent.parent / "shaders" / "reference"
REF_VERT = (_REF / "task3.vert").read_text()
REF_FRAG = (_REF / "task3.frag").read_text()
_FRAG_END = "    fragColor = vec4(L_o, 1.0);"
_VERT_END = "    gl_Position = projection * view * p_world;"


def frag_with(code: str) -> str:
    """The reference fragment shader with ``code`` before its output (it may change L_o)."""
    assert _FRAG_END in REF_FRAG
    return REF_FRAG.replace(_FRAG_END, code + "\n" + _FRAG_END)


def vert_with(code: str) -> str:
    """The reference vertex shader with ``code`` before gl_Position (it may change p_world)."""
    assert _VERT_END in REF_VERT
    return REF_VERT.replace(_VERT_END, code + "\n" + _VERT_END)


# correct, and as slow as a student's correct pair gets: a loop over 16 lights (only the first
# one lit) per fragment; four 4x4 inverses per vertex
HEAVY_FRAG = REF_FRAG.replace(
    _FRAG_END,
    """    vec3 sum = vec3(0.0);
    for (int i = 0; i < 16; i++) {
        vec3 Li = (i == 0) ? lightColor : vec3(0.0);
        vec3 li = normalize(lightPosition - worldPosition);
        sum += f_r * Li * max(dot(n, li), 0.0);
    }
    fragColor = vec4(sum, 1.0);""",
)
HEAVY_VERT = vert_with(
    """    mat4 a = inverse(inverse(model));
    mat4 b = inverse(inverse(view));
    p_world = a * vec4(position, 1.0);
    gl_Position = projection * b * p_world;
    return;"""
)

# loops whose exit never comes; the compiler cannot drop them (their result is used), so
# llvmpipe runs each to its 65535-iteration cap
ENDLESS_FRAG = {
    "for-ever-frag": "    float s = 0.0;\n    for (;;) { s += abs(n.x) + 1.0; if (s < 0.0) break; }\n"
    "    L_o += s * 1e-30;",
    "while-true-frag": "    float s = 1.0;\n    while (true) { s = s * 1.0001 + 1.0; if (s < 0.0) break; }\n"
    "    L_o *= min(s, 1.0);",
    "while-cond-frag": "    float s = 1.0;\n    while (s > 0.0) { s = s * 1.0001 + 1.0; }\n    L_o *= min(s, 1.0);",
    "do-while-frag": "    int k = 0;\n    do { k += 1; } while (k != 0 && k > -5);\n    L_o += float(k) * 1e-30;",
    "for-wrong-step-frag": "    float s = 0.0;\n    for (int i = 0; i < 10; i--) { s += n.y; }\n    L_o += s * 1e-30;",
    "nested-frag": "    float s = 0.0;\n"
    "    for (int i = 0; i < 100000; i++) { for (int j = 0; j < 1000; j++) { s += n.z; } }\n"
    "    L_o += s * 1e-30;",
    "uniform-bound-frag": "    float s = 0.0;\n"
    "    for (int i = 0; i < 1000000; i++) { s += n.x; if (lightPosition.x > 1e30) break; }\n"
    "    L_o += s * 1e-30;",
}
ENDLESS_VERT = {
    "for-ever-vert": "    float s = 0.0;\n    for (;;) { s += abs(normal.x) + 1.0; if (s < 0.0) break; }\n"
    "    p_world.x += s * 1e-30;",
    "while-true-vert": "    float s = 1.0;\n    while (true) { s = s * 1.0001 + 1.0; if (s < 0.0) break; }\n"
    "    p_world.x += min(s, 1.0) * 1e-30;",
    "do-while-vert": "    int k = 0;\n    do { k += 1; } while (k != 0 && k > -5);\n    p_world.x += float(k) * 1e-30;",
}

PAIRS: dict[str, tuple[str, str]] = {"heavy-correct": (HEAVY_VERT, HEAVY_FRAG)}
PAIRS.update({name: (REF_VERT, frag_with(code)) for name, code in ENDLESS_FRAG.items()})
PAIRS.update({name: (vert_with(code), REF_FRAG) for name, code in ENDLESS_VERT.items()})
