"""Second, independent reference: the same scene rendered by pyrender (a rasterizer).

The analytic reference (:mod:`harness.reference.analytic`) is built from the harness's own matrices
(``harness.scene.transforms.look_at``/``perspective``). This one is built only from the scene
description, in pyrender's conventions: a :class:`pyrender.PerspectiveCamera` (yfov in
radians, aspect ratio, znear, zfar) whose pose (camera-to-world) is derived here from
eye/target/up, and the instances' model matrices as mesh node poses. Where the two references
disagree, the harness's matrices (or this module) are wrong: a harness error, never a student's
failure (:mod:`harness.judge.crosscheck`).

Shading: pyrender's default program is PBR with a gamma curve, so it is replaced through the
renderer's shader program cache by a plain Lambert program, ``max(n.l, 0)`` with the point
light at the camera. pyrender reads colour back as 8 bit, so the shade is written as 24-bit
fixed point in R, G, B (``q = round(s * (2^24 - 1))``, high byte in R) and decoded here:
quantization 6e-8 instead of 1/255.

Anti-aliasing: pyrender renders into a 4x multisample framebuffer, resolves colour with LINEAR
and depth with NEAREST. Averaged samples would garble the packed shade at silhouettes and the
nearest-resolved depth is a sample's depth, not the pixel centre's. Its segmentation mode
(``RenderFlags.SEG``) draws with ``glDisable(GL_MULTISAMPLE)``: every sample then gets the
pixel-centre fragment, the resolve is exact, and coverage, depth and shade are pixel-centre
values like the analytic ray cast. ``msaa=True`` keeps pyrender's normal multisampled path
(with a plain 8-bit shade, since packed bytes cannot be averaged), for measuring what MSAA does.

Run it in its own process (``python -m harness.reference.pyrender_child``): pyrender's renderer teardown
calls ``eglTerminate`` on the shared EGL display, which would kill a moderngl context living in
the same process. :mod:`harness.reference.cache` does exactly that, so a warm check never imports
pyrender.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np

from harness.reference.image import RefImage

FIXED24 = float(2**24 - 1)

_VERT = """#version 330 core
layout(location = 0) in vec3 position;
layout(location = NORMAL_LOC) in vec3 normal;
layout(location = INST_M_LOC) in mat4 inst_m;
uniform mat4 M;
uniform mat4 V;
uniform mat4 P;
out vec3 world_pos;
out vec3 world_normal;
void main()
{
    mat4 model = M * inst_m;
    vec4 w = model * vec4(position, 1.0);
    world_pos = w.xyz / w.w;
    world_normal = transpose(inverse(mat3(model))) * normal;
    gl_Position = P * V * w;
}
"""

_FRAG = """#version 330 core
in vec3 world_pos;
in vec3 world_normal;
uniform vec3 cam_pos;  // pyrender sets it from the camera node's pose; the light sits there
out vec4 frag_color;
void main()
{
    vec3 n = normalize(world_normal);
    vec3 l = normalize(cam_pos - world_pos);
    float s = clamp(dot(n, l), 0.0, 1.0);
#if ENCODING_FIXED24
    uint q = uint(s * 16777215.0 + 0.5);
    frag_color = vec4(float(q >> 16u), float((q >> 8u) & 255u), float(q & 255u), 255.0) / 255.0;
#else
    frag_color = vec4(s, s, s, 1.0);
#endif
}
"""


def camera_pose(eye, target, up) -> np.ndarray:
    """Camera-to-world pose in pyrender's (OpenGL) convention: the camera looks along its -z,
    +y is up in the image, +x to the right. Columns: right, true up, backward, eye."""
    eye = np.asarray(eye, dtype=np.float64)
    forward = np.asarray(target, dtype=np.float64) - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, np.asarray(up, dtype=np.float64))
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, true_up, -forward, eye
    return pose


def window_depth(linear: np.ndarray, near: float, far: float) -> np.ndarray:
    """pyrender's linear depth (distance along the view axis, 0 = background) to GL window
    depth with the default depth range [0, 1]: z_w = f / (f - n) * (1 - n / z), 1 where 0."""
    z = np.asarray(linear, dtype=np.float64)
    covered = z > 0
    d = np.ones_like(z)
    d[covered] = far / (far - near) * (1.0 - near / z[covered])
    return d


def _program_cache_class():
    import OpenGL.contextdata
    from pyrender.shader_program import ShaderProgram, ShaderProgramCache

    class LambertProgram(ShaderProgram):
        """Program from source strings; only the attribute-location defines are substituted."""

        def _load(self, source):
            for key in ("NORMAL_LOC", "INST_M_LOC", "ENCODING_FIXED24"):
                source = source.replace(key, str(self.defines[key]))
            return source

    class LambertProgramCache(ShaderProgramCache):
        """Answers every mesh-drawing request with the Lambert program."""

        def __init__(self, fixed24: bool):
            super().__init__()
            self.fixed24 = fixed24

        def get_program(self, vertex_shader, fragment_shader, geometry_shader=None, defines=None):
            defines = dict(defines or {})
            if vertex_shader not in ("segmentation.vert", "mesh.vert") or geometry_shader:
                raise RuntimeError(f"pyrender_ref: unexpected program request {vertex_shader}")
            if "NORMAL_LOC" not in defines:
                raise RuntimeError("pyrender_ref: mesh without normals")
            ours = {
                "NORMAL_LOC": defines["NORMAL_LOC"],
                "INST_M_LOC": defines["INST_M_LOC"],
                "ENCODING_FIXED24": int(self.fixed24),
            }
            key = (OpenGL.contextdata.getContext(), tuple(sorted(ours.items())))
            if key not in self._program_cache:
                self._program_cache[key] = LambertProgram(_VERT, _FRAG, defines=ours)
            return self._program_cache[key]

    return LambertProgramCache


class PyrenderReference:
    """One EGL offscreen renderer for many cases (viewport resized per case)."""

    def __init__(self, msaa: bool = False):
        import pyrender  # noqa: F401  (heavy; only ever imported here)

        self.msaa = msaa
        self._pyrender = pyrender
        self._renderer = pyrender.OffscreenRenderer(64, 64)
        self._renderer._renderer._program_cache = _program_cache_class()(fixed24=not msaa)
        self._meshes = {}

    def _mesh(self, name: str):
        if name not in self._meshes:
            from harness.scene.solids import solid

            s = solid(name)
            prim = self._pyrender.Primitive(
                positions=s.positions, normals=s.normals, mode=self._pyrender.constants.GLTF.TRIANGLES
            )
            self._meshes[name] = self._pyrender.Mesh([prim], name=name)
        return self._meshes[name]

    def render(self, case) -> RefImage:
        pr = self._pyrender
        cam = case.camera
        scene = pr.Scene(bg_color=np.zeros(4), ambient_light=np.zeros(3))
        camera = pr.PerspectiveCamera(
            yfov=math.radians(cam.fov_y), znear=cam.near, zfar=cam.far, aspectRatio=case.width / case.height
        )
        scene.add(camera, pose=camera_pose(cam.eye, cam.target, cam.up))
        nodes = [
            scene.add(self._mesh(inst.solid), pose=np.asarray(inst.model, dtype=np.float64)) for inst in case.instances
        ]
        self._renderer.viewport_width, self._renderer.viewport_height = case.width, case.height
        flags = pr.RenderFlags.RGBA
        if self.msaa:
            colour, linear = self._renderer.render(scene, flags)
        else:  # SEG: pyrender disables GL_MULTISAMPLE for this pass; our program ignores `color`
            colour, linear = self._renderer.render(
                scene, flags | pr.RenderFlags.SEG, seg_node_map={n: 255 for n in nodes}
            )
        c = colour.astype(np.uint32)
        if self.msaa:
            shade = c[..., 0] / 255.0
        else:
            shade = ((c[..., 0] << 16) | (c[..., 1] << 8) | c[..., 2]) / FIXED24
        coverage = linear > 0
        depth = window_depth(linear, cam.near, cam.far)
        return RefImage(np.where(coverage, shade, 0.0).astype(np.float32), depth.astype(np.float32), coverage)

    def close(self):
        self._renderer.delete()


# ------------------------------------------------------------------ child-process protocol
def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m harness.reference.pyrender_child", description=__doc__.splitlines()[0])
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--suite", help="scene suite TOML: render all its cases")
    src.add_argument("--cases", help="JSON list of cases (as written by harness.reference.cache)")
    p.add_argument(
        "--out", required=True, help="folder for one EXR per case: <case id>.exr with --suite, <index>.exr with --cases"
    )
    p.add_argument("--msaa", action="store_true", help="keep pyrender's 4x MSAA (8-bit shade)")
    args = p.parse_args(argv)
    from harness.reference.exr import exr_name, write_reference_exr
    from harness.scene.suite import case_from_json

    if args.suite:
        from harness.scene.suite import load_suite

        cases = load_suite(args.suite).cases
    else:
        cases = [case_from_json(d) for d in json.loads(Path(args.cases).read_text())]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    r = PyrenderReference(msaa=args.msaa)
    try:
        for i, case in enumerate(cases):
            ref = r.render(case)
            name = f"{i}.exr" if args.cases else exr_name(case)
            write_reference_exr(out / name, ref, case, "pyrender-msaa" if args.msaa else "pyrender")
    finally:
        r.close()
    print(f"pyrender_ref: {len(cases)} references in {time.perf_counter() - t0:.2f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
