"""The host checks (issue 23, item 5): what the student's C++ program really did, judged from
its :class:`~harness.host.recording.Recording`.

Each check returns :class:`Finding` s; a finding's code belongs to exactly one check
(rubric.toml's ``[handin]`` checks own them), so one mistake costs one check. The dynamic
evidence decides; :class:`~harness.judge.host.source.Sources` only names the line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from harness.host.recording import Draw, Recording, gl_dtype
from harness.judge.host import matrices as mx
from harness.judge.host.frames import GL_DEPTH_BUFFER_BIT, FrameRenderer, compare
from harness.judge.host.limits import Limits
from harness.judge.host.source import Site, Sources
from harness.program.binding import assign_roles
from harness.program.introspect import Input
from harness.submission.glsl import parse
from harness.submission.source import ShaderSource

GL_TYPES = {
    0x1406: "float",
    0x8B50: "vec2",
    0x8B51: "vec3",
    0x8B52: "vec4",
    0x1404: "int",
    0x8B5A: "mat2",
    0x8B5B: "mat3",
    0x8B5C: "mat4",
}
MATRIX_SIZES = {0x8B5A: 2, 0x8B5B: 3, 0x8B5C: 4}
# the matrix roles a camera is read from, and the kind of matrix each is (matrices.orientation)
CAMERA_ROLES = {
    "projection": "projection",
    "view": "affine",
    "model": "affine",
    "modelview": "affine",
    "viewprojection": "projective",
    "mvp": "projective",
}
ROLE_WORDS = {
    "projection": ("proj", "persp"),
    "view": ("view", "cam"),
    "model": ("model", "world"),
    "modelview": ("modelview", "mv"),
    "viewprojection": ("viewproj", "vp"),
    "mvp": ("mvp", "pvm", "wvp"),
}


@dataclass
class Finding:
    """One mistake the recording shows: its diagnosis code, the words the student reads (the
    C++ line first where one is found), what shows it."""

    code: str
    message: str
    evidence: list[str] = field(default_factory=list)
    site: Site | None = None

    def to_json(self) -> dict:
        return {
            "code": self.code,
            "message": self.message,
            "evidence": list(self.evidence),
            "file": self.site.file if self.site else None,
            "line": self.site.line if self.site else None,
        }


def _at(site: Site | None, words: str) -> str:
    return f"{site}: {words}" if site is not None else words


# ------------------------------------------------------------------ what each draw holds


@dataclass
class DrawReading:
    """One draw, read: the roles of its uniforms and attributes, its matrices as GLSL sees them
    and as the math library means them (a missing transpose undone), and its camera."""

    draw: Draw
    roles: dict[str, str]  # uniform or attribute name -> role
    seen: dict[str, np.ndarray]  # role -> matrix as GLSL sees it
    meant: dict[str, np.ndarray]  # role -> matrix as the math library means it
    transposed: list[str]  # uniform names GLSL sees transposed
    unset: list[str]  # matrix uniforms the program never uploaded
    position: str | None
    camera: mx.CameraReading
    seen_camera: mx.CameraReading


def _vertex_declarations(rec: Recording, program: int) -> dict[str, str]:
    """The types of the inputs of the vertex shader the program linked (for the attribute types),
    from the front end's parse of the source the application handed GL."""
    prog = next((p for p in rec.programs if p.id == program), None)
    shaders = {s.id: s for s in rec.shaders}
    out: dict[str, str] = {}
    for sid in prog.shaders if prog else ():
        s = shaders.get(sid)
        if s is not None and s.stage == "vertex":
            for v in parse(ShaderSource(s.source, f"shader {sid}"), "vertex").inputs:
                out[v.declarator] = v.gl_type
    return out


def read_draw(rec: Recording, draw: Draw, limits: Limits) -> DrawReading:
    decl = _vertex_declarations(rec, draw.program)
    inputs = [
        Input(u.name, "uniform", GL_TYPES.get(u.gl_type, "other"), u.location)
        for u in draw.uniforms.values()
        if u.gl_type in GL_TYPES
    ]
    inputs += [
        Input(a.name, "attribute", decl.get(a.name, f"vec{a.components}" if a.components > 1 else "float"), a.location)
        for a in draw.attributes
        if a.name
    ]
    binding = assign_roles(inputs)
    roles = {name: r.role for name, r in binding.roles.items()}
    uploaded = {(u.program, u.location) for u in rec.uploads}
    seen, meant, transposed, unset = {}, {}, [], []
    for u in draw.uniforms.values():
        n = MATRIX_SIZES.get(u.gl_type)
        if n is None:
            continue
        if (draw.program, u.location) not in uploaded:
            unset.append(u.name)
            continue
        role = roles.get(u.name)
        if role is None and n == 4:  # unnamed: eq. (4)'s shape says a projection
            g = mx.glsl_matrix(u.value)
            if mx.orientation(g, "projection", limits.matrix_zero) != "unknown":
                role = roles[u.name] = "projection"
        if role not in CAMERA_ROLES or n != 4:
            continue
        g = mx.glsl_matrix(u.value)
        seen[role] = g
        o = mx.orientation(g, CAMERA_ROLES[role], limits.matrix_zero)
        if o == "transposed":
            transposed.append(u.name)
            meant[role] = g.T.copy()
        else:
            meant[role] = g
    position = next((n for n, r in roles.items() if r == "position"), None)
    if position is None:
        position = next((a.name for a in draw.attributes if a.name and a.components >= 3), None)
    return DrawReading(
        draw, roles, seen, meant, transposed, unset, position, mx.read_camera(meant), mx.read_camera(seen)
    )


class Context:
    """The recording read once for every check."""

    def __init__(self, rec: Recording, sources: Sources, limits: Limits):
        self.rec, self.src, self.limits = rec, sources, limits
        self.readings = [read_draw(rec, d, limits) for d in rec.draws]
        # matrices that never reached the shader: their checks cannot see them (uniforms owns it)
        self.unset = sorted({n for r in self.readings for n in r.unset})

    def per_frame(self) -> list[DrawReading]:
        """The first draw of each frame that has one."""
        out, seen = [], set()
        for r in self.readings:
            if r.draw.frame not in seen:
                seen.add(r.draw.frame)
                out.append(r)
        return out

    def solid_centre(self, r: DrawReading) -> np.ndarray | None:
        """The object's centre in world space: its vertices' mean mapped by M."""
        if r.position is None:
            return None
        p = r.draw.vertices(r.position)
        if not len(p):
            return None
        c = np.ones(4)
        c[:3] = p[:, :3].mean(axis=0) if p.shape[1] >= 3 else np.r_[p.mean(axis=0), np.zeros(3 - p.shape[1])]
        m = r.camera.model if r.camera.model is not None else np.eye(4)
        return (m @ c)[:3]


# ------------------------------------------------------------------ buffers


def check_buffers(ctx: Context) -> list[Finding]:
    found: list[Finding] = []
    client = [(r, a) for r in ctx.readings for a in r.draw.attributes if a.name and a.enabled and not a.buffer]
    client_indices = [r for r in ctx.readings if r.draw.call.startswith("glDrawElements") and not r.draw.element_buffer]
    if client or client_indices:
        what = sorted({a.name for _, a in client} | ({"the indices"} if client_indices else set()))
        site = ctx.src.first_call("glVertexAttribPointer") or ctx.src.first_call("glDrawElements")
        found.append(
            Finding(
                "client-memory",
                _at(site, f"{', '.join(what)} read from client memory, not from a buffer object"),
                [
                    f"frame {r.draw.frame} draw {r.draw.index}: attribute {a.name} has no buffer bound"
                    for r, a in client[:3]
                ],
                site,
            )
        )
    for r in ctx.readings:
        if r.position is None or any(a.name == r.position and not a.buffer for a in r.draw.attributes):
            continue
        p = r.draw.vertices(r.position)[:, :3]
        if len(p) >= 4 and np.all(np.isfinite(p)):
            s = np.linalg.svd(p - p.mean(axis=0), compute_uv=False)
            extent = float(s[-1] / s[0]) if len(s) == 3 and s[0] > 0 else 0.0
        else:
            extent = 0.0
        if extent <= ctx.limits.solid_extent:
            site = ctx.src.first_call("glBufferData")
            found.append(
                Finding(
                    "geometry-flat",
                    _at(site, f"the positions `{r.position}` the draw reads span no three-dimensional object"),
                    [f"frame {r.draw.frame}: {len(p)} vertices, extent ratio {extent:.2g}"],
                    site,
                )
            )
            break
    return found


def leaks(ctx: Context) -> Finding | None:
    """GL objects created every frame: each frame's draws read buffers or VAOs no earlier frame
    had, names growing (a minor finding of ``buffers``)."""
    # buffers and vertex arrays have names of their own (VAO 2 and buffer 2 are two objects)
    by_frame: dict[int, set[tuple[str, int]]] = {}
    for r in ctx.readings:
        names = {("buffer", a.buffer) for a in r.draw.attributes if a.buffer}
        names |= {("vao", r.draw.vao), ("buffer", r.draw.element_buffer)}
        by_frame.setdefault(r.draw.frame, set()).update(n for n in names if n[1])
    frames = [by_frame[f] for f in sorted(by_frame)]
    if len(frames) < 3 or not all(frames):
        return None

    def newer(a: set[tuple[str, int]], b: set[tuple[str, int]]) -> bool:
        kinds = {k for k, _ in b}
        return not (a & b) and all(
            min(n for k2, n in b if k2 == k) > max((n for k2, n in a if k2 == k), default=0) for k in kinds
        )

    if all(newer(a, b) for a, b in zip(frames, frames[1:])):
        site = (
            ctx.src.per_frame_call(("glGenBuffers", "glGenVertexArrays"))
            or ctx.src.first_call("glGenBuffers")
            or ctx.src.first_call("glGenVertexArrays")
        )
        return Finding(
            "per-frame-objects",
            _at(site, "new buffer and vertex array objects are created in every frame"),
            [f"frame {f}: objects {sorted(n)[:4]}" for f, n in zip(sorted(by_frame), frames)][:3],
            site,
        )
    return None


# ------------------------------------------------------------------ vao


def check_vao(ctx: Context) -> list[Finding]:
    found: list[Finding] = []
    if any(not r.draw.vao for r in ctx.readings):
        site = ctx.src.first_call("glDraw")
        found.append(Finding("no-vao", _at(site, "drawn with no vertex array object bound"), [], site))
    layout: list[str] = []
    beyond: list[str] = []
    for r in ctx.readings:
        decl = _vertex_declarations(ctx.rec, r.draw.program)
        for a in r.draw.attributes:
            if not a.name:
                continue
            if not a.enabled:
                layout.append(f"the shader's attribute `{a.name}` is not enabled (glEnableVertexAttribArray)")
                continue
            if not a.buffer:
                continue  # the buffers check's
            want = decl.get(a.name, "")
            need = int(want[-1]) if want[-1:].isdigit() else 1
            if a.components < min(need, 3) or gl_dtype(a.gl_type) is None:
                layout.append(
                    f"`{a.name}` is a {want or 'vector'} in the shader but set up with {a.components} components"
                )
                continue
            size = a.components * gl_dtype(a.gl_type).itemsize
            ids = r.draw.vertex_ids()
            have = ctx.rec.buffer_sizes.get(a.buffer, len(r.draw.buffer(a.buffer)))
            if len(ids):
                end = a.offset + int(ids.max()) * (a.stride or size) + size
                if end > have:
                    beyond.append(f"`{a.name}` read to byte {end} of a {have}-byte buffer")
    if layout:
        site = ctx.src.first_call("glVertexAttribPointer")
        found.append(Finding("attribute-layout", _at(site, sorted(set(layout))[0]), sorted(set(layout))[1:4], site))
    if beyond:
        site = ctx.src.first_call("glDraw")
        found.append(
            Finding(
                "vertex-count", _at(site, f"the draw reads past the end of its vertex buffer: {beyond[0]}"), [], site
            )
        )
    return found


# ------------------------------------------------------------------ uniforms


def check_uniforms(ctx: Context) -> list[Finding]:
    found: list[Finding] = []
    if ctx.unset:
        asked = sorted({name for prog, name, loc in ctx.rec.uniform_locations if loc == -1})
        if asked:
            site = ctx.src.uniform_location(asked[0])
            shader = ", ".join(f"`{n}`" for n in ctx.unset)
            found.append(
                Finding(
                    "uniform-location",
                    _at(
                        site,
                        f'glGetUniformLocation("{asked[0]}") returned -1: host uniform names differ from the '
                        f"shader's ({shader}), so they are never set",
                    ),
                    [f"names asked that the program lacks: {', '.join(asked)}"],
                    site,
                )
            )
        else:
            site = ctx.src.first_call("glUniformMatrix")
            found.append(
                Finding(
                    "uniform-missing",
                    _at(site, f"the shader's {', '.join(f'`{n}`' for n in ctx.unset)} never uploaded"),
                    [],
                    site,
                )
            )
    transposed = sorted({n for r in ctx.readings for n in r.transposed})
    if transposed:
        roles = {r.roles.get(n) for r in ctx.readings for n in r.transposed}
        words = tuple(w for role in roles if role for w in (*ROLE_WORDS.get(role, ()), role)) + tuple(transposed)
        site = ctx.src.uniform_matrix(words, transpose=False)
        # every upload of the same library's matrices with GL_FALSE makes the same mistake
        every = ctx.src.uploads(transpose=False)
        also = [s for s in every if s != site]
        found.append(
            Finding(
                "missing-transpose",
                _at(
                    site,
                    f"GLSL receives {', '.join(f'`{n}`' for n in transposed)} transposed: the math library's "
                    "row-major matrix uploaded without transpose = GL_TRUE"
                    + (f" (also {', '.join(f'{s.file}:{s.line}' for s in also)})" if also else ""),
                ),
                [f"`{n}` as GLSL sees it has its translation (or P's -1) in the bottom row" for n in transposed[:2]]
                + [f"{s}: transpose = GL_FALSE" for s in every],
                site,
            )
        )
    return found


# ------------------------------------------------------------------ projection


def _aspect_of(d: Draw) -> tuple[int, int]:
    return int(d.viewport[2]), int(d.viewport[3])


def check_projection(ctx: Context) -> tuple[list[Finding], list[dict]]:
    lim = ctx.limits
    found: dict[str, Finding] = {}
    table: list[dict] = []
    right_before = False
    for r in ctx.per_frame():
        p = r.camera.projection
        if p is None:
            continue
        w, h = _aspect_of(r.draw)
        pr = mx.recover_projection(p)
        row = {"frame": r.draw.frame, "viewport": [w, h], "how": r.camera.how, **pr.to_json()}
        table.append(row)
        codes: list[tuple[str, str, Site | None, str]] = []
        if not math.isfinite(pr.shape_error) or pr.shape_error > lim.matrix_zero:
            # a viewport taller than wide divided in integers: aspect 0, P[0][0] = 1 / 0
            zero = h > w and not math.isfinite(p[0, 0])
            codes.append(
                (
                    "integer-aspect" if zero else "projection-shape",
                    f"integer division, aspect 0 for a {w}x{h} viewport (eq. 3)"
                    if zero
                    else "P is not of eq. (4)'s form (an entry eq. (4) has as 0 is not)",
                    ctx.src.aspect() if zero else ctx.src.fov(),
                    f"largest entry off eq. (4)'s zeros: {pr.shape_error:.3g} of P's largest",
                )
            )
        else:
            p11 = p[1, 1] / abs(p[3, 2]) if p[3, 2] else math.nan
            deg = mx.degrees_as_radians(p11, lim.degrees_match)
            signs = set(pr.signs)
            if deg is not None and not mx.nice_degrees(pr.fov, lim.fov_whole_degree):
                codes.append(
                    (
                        "fov-degrees",
                        f"a field of view of {deg:g} degrees passed where eq. (4) takes radians: tan({deg:g} / 2) "
                        f"gives a vertical field of view of {math.degrees(pr.fov):.1f} degrees",
                        ctx.src.fov_value(),
                        f"1 / P[1][1] = {1 / p11:.6g} = tan({deg:g} rad / 2)",
                    )
                )
                signs -= {mx.P_SIGNS[(0, 0)][1], mx.P_SIGNS[(1, 1)][1]} if p11 < 0 else set()
            if signs:
                codes.append(
                    (
                        "projection-sign",
                        f"a wrong sign in P: {'; '.join(sorted(signs))} in eq. (4)",
                        ctx.src.projection_entry(*_first_entry(signs)),
                        "signs of P against eq. (4): "
                        + ", ".join(f"{x:.4g}" for x in (p[0, 0], p[1, 1], p[2, 2], p[2, 3], p[3, 2])),
                    )
                )
            ratio = pr.aspect / (w / h) if w > 0 and h > 0 else math.nan
            aspect_ok = math.isfinite(ratio) and abs(ratio - 1) <= lim.aspect
            if mx.integer_aspect(pr.aspect, w, h, lim.aspect):
                codes.append(
                    (
                        "integer-aspect",
                        f"integer division, aspect {pr.aspect:g} for an {w}x{h} viewport (eq. 3)",
                        ctx.src.aspect(),
                        f"P's aspect {pr.aspect:.6g}, the viewport's {w / h:.6g}",
                    )
                )
            elif not aspect_ok:
                stale = right_before
                codes.append(
                    (
                        "projection-not-resized" if stale else "aspect-mismatch",
                        (
                            f"P keeps its aspect {pr.aspect:.4g} after the window is resized to {w}x{h} "
                            f"(aspect {w / h:.4g}): eq. (3) takes the current viewport's aspect"
                        )
                        if stale
                        else f"P's aspect {pr.aspect:.4g} is not the {w}x{h} viewport's {w / h:.4g} (eq. 3)",
                        ctx.src.aspect(),
                        f"frame {r.draw.frame}",
                    )
                )
            right_before = right_before or aspect_ok
            if not codes:
                rebuilt = mx.rebuild_projection(pr, w / h)
                norm = p / abs(p[3, 2])
                diff = mx.relative_difference(norm, rebuilt) if rebuilt is not None else math.inf
                row["rebuild_difference"] = mx.number(diff)
                if diff > lim.projection_rebuild:
                    codes.append(
                        (
                            "projection-shape",
                            "P differs from eq. (4) rebuilt from its own field of view, near and far planes",
                            ctx.src.fov(),
                            f"largest difference {diff:.3g} of P's largest entry",
                        )
                    )
        for code, words, site, evidence in codes:
            if code not in found:
                found[code] = Finding(code, _at(site, words), [f"frame {r.draw.frame}: {evidence}"], site)
    return list(found.values()), table


# ------------------------------------------------------------------ view


def _first_entry(signs: set[str]) -> tuple[int, int]:
    """The (row, column) of the first entry of eq. (4) named in ``signs``."""
    by_words = {what: ij for ij, (_, what) in mx.P_SIGNS.items()}
    return min(by_words[s] for s in signs if s in by_words)


def check_view(ctx: Context) -> tuple[list[Finding], list[dict]]:
    lim = ctx.limits
    found: dict[str, Finding] = {}
    table: list[dict] = []
    for r in ctx.per_frame():
        v = r.camera.view
        if v is None:
            continue
        view = mx.recover_view(v)
        row = {"frame": r.draw.frame, **view.to_json()}
        table.append(row)
        codes: list[tuple[str, str, Site | None, str]] = []
        norms = np.asarray(view.row_norms)
        if view.affine_error > lim.matrix_zero:
            codes.append(("view-shape", "V's bottom row is not [0 0 0 1] (eq. 6)", None, f"{v[3].round(4).tolist()}"))
        elif view.orthogonality > lim.orthonormal or abs(norms[0] - 1) > lim.orthonormal:
            codes.append(
                (
                    "view-not-orthonormal",
                    "the rows u, v, w of V are not orthonormal (eqs. 5-6)",
                    ctx.src.cross(),
                    f"row lengths {norms.round(4).tolist()}, largest cosine between rows {view.orthogonality:.3g}",
                )
            )
        elif abs(norms[2] - 1) > lim.orthonormal:
            codes.append(
                (
                    "view-unnormalized",
                    f"w is not normalized: V's row w is {norms[2]:.4g} long (eq. 5 divides by ||p_camera - p_lookat||)",
                    ctx.src.view_w(),
                    f"row lengths {norms.round(4).tolist()}",
                )
            )
        elif view.det < 0:
            codes.append(
                (
                    "cross-swapped",
                    "a swapped cross product: V's axes are left-handed (det -1), the image is mirrored "
                    "(eq. 5: u = v_up x w, v = w x u)",
                    ctx.src.cross(),
                    f"det R = {view.det:.4g}",
                )
            )
        else:
            up = mx.upright_axis(view.w)
            if float(view.v @ up) < 0:
                codes.append(
                    (
                        "cross-swapped",
                        "a swapped cross product: the camera is upside down (v points down for an upright up "
                        "vector; eq. 5: u = v_up x w, v = w x u)",
                        ctx.src.cross(),
                        f"v = {view.v.round(4).tolist()}",
                    )
                )
        centre = ctx.solid_centre(r)
        if centre is not None and np.all(np.isfinite(view.camera)):
            unit = v[:3, :3] / np.where(norms > 0, norms, 1)[:, None]
            z = float(unit[2] @ (centre - view.camera))
            row["object_view_z"] = mx.number(z)
            rebuilt = mx.rebuild_view(view, centre, mx.upright_axis(view.w))
            if rebuilt is not None:
                row["rebuild_difference"] = mx.number(mx.relative_difference(v, rebuilt))
            if z >= 0 and not codes:
                codes.append(
                    (
                        "object-behind",
                        "the object is behind the camera: the camera looks away from it (eq. 5: w points from the "
                        "look-at point to the camera)",
                        ctx.src.cross(),
                        f"object centre at view-space z = {z:.3g}, in front is z < 0",
                    )
                )
        for code, words, site, evidence in codes:
            if code not in found:
                found[code] = Finding(code, _at(site, words), [f"frame {r.draw.frame}: {evidence}"], site)
    return list(found.values()), table


# ------------------------------------------------------------------ animation


def check_animation(ctx: Context) -> list[Finding]:
    lim = ctx.limits
    mats = []
    for r in ctx.readings:
        m = next((r.meant[k] for k in ("model", "modelview", "mvp") if k in r.meant), None)
        if m is not None:
            mats.append(m)
    distinct: list[np.ndarray] = []
    for m in mats:
        if all(mx.relative_difference(m, d) > lim.model_change for d in distinct):
            distinct.append(m)
    if len(distinct) >= 2 or (not mats and ctx.unset):
        return []  # animated, or its matrix never reached the shader (the uniforms check's)
    site = ctx.src.model_source(ctx.src.uniform_matrix(ROLE_WORDS["model"]))
    frames = len({r.draw.frame for r in ctx.readings})
    words = (
        f"the model matrix is the same in all {frames} frames and {len(ctx.readings)} draws: the object neither "
        "moves nor is drawn several times"
        if mats
        else "no model matrix reaches the shader"
    )
    return [Finding("static-model", _at(site, words), [], site)]


# ------------------------------------------------------------------ draw


def _index_overflow(ctx: Context) -> list[Finding]:
    """A draw call asking for more indices than its element buffer holds (the draw's own count:
    the VAO's layout is right). llvmpipe draws the garbage beyond it without a complaint."""
    for r in ctx.readings:
        d = r.draw
        if d.element_buffer and d.index_type is not None and gl_dtype(d.index_type) is not None:
            have = ctx.rec.buffer_sizes.get(d.element_buffer, len(d.buffer(d.element_buffer)))
            need_bytes = d.index_offset + d.count * gl_dtype(d.index_type).itemsize
            if need_bytes > have:
                site = ctx.src.draw_call(d.count) or ctx.src.first_call("glDrawElements")
                n = (have - d.index_offset) // gl_dtype(d.index_type).itemsize
                return [
                    Finding(
                        "index-overflow",
                        _at(site, f"draws {d.count} indices from an element buffer that holds {max(n, 0)}"),
                        [f"frame {d.frame}: {need_bytes} bytes of indices read, {have} in the buffer"],
                        site,
                    )
                ]
    return []


def check_draw(ctx: Context, renderer: FrameRenderer | None) -> tuple[list[Finding], list[dict], list[Finding]]:
    """Depth test, depth bits, depth cleared, swapBuffers, and each frame against the harness's
    render. Returns the draw check's findings, the frames' metrics, and findings of other checks
    the frames show (a missing transpose the uniforms check had not seen)."""
    rec, lim = ctx.rec, ctx.limits
    found: list[Finding] = []
    others: list[Finding] = []
    depth_on = [r for r in ctx.readings if r.draw.depth_test]
    if len(depth_on) < len(ctx.readings):
        site = ctx.src.depth_test()
        words = "the depth test is off at the draw"
        if site is None:  # never enabled: the draw made without it
            site = ctx.src.first_call("glDraw")
            words = "drawn with the depth test off: glEnable(GL_DEPTH_TEST) is never called"
        found.append(
            Finding(
                "no-depth-test",
                _at(site, words),
                [f"{len(ctx.readings) - len(depth_on)} of {len(ctx.readings)} draws without the depth test"],
                site,
            )
        )
    elif rec.depth_bits <= 0:
        window = ctx.src.construction("Window")  # where the depth bits are asked for
        site = window.site if window is not None else ctx.src.depth_test()
        found.append(
            Finding(
                "no-depth-buffer",
                _at(site, "the depth test is on but the window has 0 depth bits: no Z-buffer to test against"),
                ["the context was created with a depth buffer of 0 bits"],
                site,
            )
        )
    else:
        uncleared = [f.index for f in rec.frames if f.draws and not any(c & GL_DEPTH_BUFFER_BIT for c in f.clears)]
        if uncleared:
            site = ctx.src.first_call("glClear")
            found.append(
                Finding(
                    "depth-not-cleared",
                    _at(site, "the depth buffer is not cleared each frame (GL_DEPTH_BUFFER_BIT)"),
                    [f"frames {uncleared[:4]}"],
                    site,
                )
            )
    found += _index_overflow(ctx)
    unpresented = [f.index for f in rec.frames if not f.presented]
    if unpresented:
        site = ctx.src.swap()
        words = "swapBuffers() is not called every frame"
        if site is None:  # never called: the function that renders a frame should end with it
            site = ctx.src.function("render")
            words = "swapBuffers() is never called at the end of a frame: the rendered image is never displayed"
        found.append(
            Finding(
                "no-swap",
                _at(site, words),
                [f"frames never presented: {unpresented[:4]}"],
                site,
            )
        )
    table: list[dict] = []
    if renderer is None:
        return found, table, others
    from_depth = rec.depth_bits > 0 and bool(depth_on) and not any(f.code == "depth-not-cleared" for f in found)
    by_frame: dict[int, list[DrawReading]] = {}
    for r in ctx.readings:
        by_frame.setdefault(r.draw.frame, []).append(r)
    bad, transposed_fits = [], []
    for frame in rec.frames:
        rs = by_frame.get(frame.index, [])
        meant = [(r.draw, r.camera.clip, r.position) for r in rs if r.camera.clip is not None and r.position]
        if not meant or len(meant) < len(rs):
            continue
        m = compare(frame, renderer.render(frame, meant), from_depth)
        row = {"frame": frame.index, "coverage_mismatch": mx.number(m.coverage_mismatch), "depth_p99": m.depth_p99}
        if not m.within(lim.frame_coverage, lim.frame_depth_p99):
            bad.append(frame.index)
            seen = [(r.draw, r.seen_camera.clip, r.position) for r in rs if r.seen_camera.clip is not None]
            if len(seen) == len(rs):
                s = compare(frame, renderer.render(frame, seen), from_depth)
                row["as_glsl_receives"] = {
                    "coverage_mismatch": mx.number(s.coverage_mismatch),
                    "depth_p99": s.depth_p99,
                }
                if s.within(lim.frame_coverage, lim.frame_depth_p99):
                    transposed_fits.append(frame.index)
        table.append(row)
    if bad and len(transposed_fits) == len(bad):
        if not any(r.transposed for r in ctx.readings):
            site = ctx.src.uniform_matrix(transpose=False)
            others.append(
                Finding(
                    "missing-transpose",
                    _at(site, "your frames are drawn with the matrices transposed: upload with transpose = GL_TRUE"),
                    [f"frames {bad[:4]} match the harness's render with the matrices as GLSL receives them"],
                    site,
                )
            )
    elif bad:
        site = ctx.src.first_call("glDraw")
        found.append(
            Finding(
                "frame-differs",
                _at(site, "your frames differ from the harness's render of your own geometry with your own matrices"),
                [f"frames {bad[:4]}: " + ", ".join(f"{k} {v}" for k, v in table[-1].items() if k != "frame")],
                site,
            )
        )
    return found, table, others
