"""What a hand-in's C++ program did, for every report (issue 23, item 6): the host checks with
their findings, each at its C++ file:line with the code there; the student's P and V against
eqs. (3)-(6) frame by frame; whether M changes; each frame beside the harness's render of the
student's own geometry with the student's own matrices.

Read from ``result.stages["host"]`` (the host judge's ``to_json()``) and the result's checks;
the pictures from ``result.host_images`` (in memory, :class:`harness.result.FrameImages`).
Where the result holds no host stage (a shader pair, a hand-in graded without a framework),
:func:`host_view` is None and every report is as before. Plain text only; the templates escape.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from harness.report import images as imaging
from harness.report.excerpt import SourceRow
from harness.report.format import fmt_num, listed
from harness.report.sanitize import clean
from harness.result import CheckItem, CheckResult, FrameImages

Save = Callable[[np.ndarray, str], str]
FRAME_LONG_SIDE = 240  # a frame's pictures: big enough to see the object, three fit a row
STATES = {"passed": ("pass", "✓", "PASS"), "failed": ("fail", "✗", "FAIL"), "not assessed": ("na", "·", "N/A")}
_FRAMES_NAMED = re.compile(r"^frames?\s*\[?([\d,\s]+)\]?\s*:")


@dataclass
class HostFinding:
    """One finding as a student reads it: where (file:line), the code there, what is wrong."""

    code: str
    check: str  # the rubric check it costs ("" where the result names none)
    file: str | None
    line: int | None
    excerpt: str  # the code at that line as the judge quoted it ("" where none)
    words: str  # the message without its "file:line `code`: " prefix
    message: str  # the message whole
    evidence: list[str] = field(default_factory=list)
    minor: bool = False
    rows: list[SourceRow] = field(default_factory=list)  # the student's lines around it, where given

    @property
    def where(self) -> str:
        if not self.file:
            return ""
        return f"{self.file}:{self.line}" if self.line else str(self.file)


@dataclass
class HostCheck:
    id: str
    title: str
    css: str  # pass / fail / na
    mark: str
    label: str
    points: str
    findings: list[HostFinding]


@dataclass
class Cell:
    text: str
    bad: bool = False


@dataclass
class TableRow:
    cells: list[Cell]
    bad: bool = False


@dataclass
class MatrixTable:
    id: str  # "projection" / "view"
    title: str
    explain: str  # what the columns mean, in the assignment's words
    verdict: str  # the check's verdict, in words
    css: str  # pass / fail / na
    headers: list[str]
    rows: list[TableRow]


@dataclass
class Picture:
    caption: str
    src: str | None
    missing: str = ""


@dataclass
class FrameBlock:
    frame: int
    size: str  # "800 × 600" ("" where unknown)
    metrics: list[tuple[str, str]]  # (what, value)
    bad: bool
    pictures: list[Picture] | None  # None: no pictures kept for this frame


@dataclass
class HostView:
    checks: list[HostCheck]
    findings: list[HostFinding]
    projection: MatrixTable | None
    view: MatrixTable | None
    model: tuple[str, str]  # (css, words): does M change
    frames: list[FrameBlock]
    notes: list[str]
    legend_src: str = ""  # the difference pictures' colour scale, where any is shown


def stage_of(result: CheckResult) -> dict | None:
    stage = (result.stages or {}).get("host")
    return stage if isinstance(stage, dict) else None


def host_view(
    result: CheckResult, sources: dict[str, tuple[str, str]] | None = None, save: Save | None = None
) -> HostView | None:
    """The host section of ``result``; None where it has none. ``sources`` (any key -> (path,
    text)): the student's C++ files, shown around each finding's line where one's name is the
    finding's file; ``save`` writes a picture and returns its URL (no pictures without it)."""
    stage = stage_of(result)
    if stage is None:
        return None
    states = stage.get("checks") if isinstance(stage.get("checks"), dict) else {}
    items = {c.id: c for c in result.checks if c.id in states}
    findings = [
        _finding(f, items, minor, sources)
        for key, minor in (("findings", False), ("minor", True))
        for f in listed(stage.get(key))
        if isinstance(f, dict)
    ]
    checks = []
    for cid, state in states.items():
        css, mark, label = STATES.get(str(state), STATES["not assessed"])
        item = items.get(cid)
        points = f"{fmt_num(item.points)} / {fmt_num(item.max_points)}" if item is not None else "—"
        title = (item.title if item is not None else "") or str(cid)
        checks.append(HostCheck(str(cid), title, css, mark, label, points, [f for f in findings if f.check == cid]))
    by_check = {c.id: c for c in checks}
    frames = _frames(stage, by_check.get("draw"), result.host_images, save)
    legend = ""
    if save is not None and any(p.src for f in frames for p in f.pictures or []):
        legend = save(imaging.heatmap_legend(), "legend")
    return HostView(
        checks,
        findings,
        _projection_table(stage, by_check.get("projection")),
        _view_table(stage, by_check.get("view")),
        _model_line(by_check.get("animation")),
        frames,
        [str(n) for n in listed(stage.get("notes"))],
        legend,
    )


# ------------------------------------------------------------------ findings


def _owner(code: str, message: str, items: dict[str, CheckItem]) -> str:
    """The check a finding costs: the one whose diagnosis is it, or names it among its notes."""
    for cid, item in items.items():
        if item.diagnosis is not None and item.diagnosis.code == code and item.diagnosis.message.startswith(message):
            return cid
    for cid, item in items.items():
        if any(n.startswith(message) or n.endswith(f"({code})") for n in listed(item.notes)):
            return cid
    for cid, item in items.items():
        if item.diagnosis is not None and item.diagnosis.code == code:
            return cid
    return ""


def split_message(message: str, file: str | None, line: int | None) -> tuple[str, str]:
    """(the code the message quotes at its file:line, the rest): the judge writes a finding at a
    site as ``file:line `code`: words``."""
    head = f"{file}:{line} `" if file and line else None
    if head and message.startswith(head):
        code, sep, rest = message[len(head) :].partition("`: ")
        if sep:
            return code, rest
    return "", message


def _finding(f: dict, items: dict[str, CheckItem], minor: bool, sources) -> HostFinding:
    code, message = str(f.get("code") or ""), str(f.get("message") or "")
    file = str(f["file"]) if f.get("file") else None
    line = f.get("line") if isinstance(f.get("line"), int) and not isinstance(f.get("line"), bool) else None
    excerpt, words = split_message(message, file, line)
    rows = _source_rows(file, line, words, sources) if file and line else []
    return HostFinding(
        code,
        _owner(code, message, items),
        file,
        line,
        excerpt,
        words,
        message,
        [str(e) for e in listed(f.get("evidence"))],
        minor,
        rows,
    )


SOURCE_SHOWN = 2  # lines either side of a finding's line


def _source_rows(file: str, line: int, words: str, sources) -> list[SourceRow]:
    """The student's lines around ``file:line``, the finding under its line, where ``sources``
    holds a file of that name."""
    for path, text in (sources or {}).values():
        if str(path) == file or os.path.basename(str(path)) == os.path.basename(file):
            lines = clean(text).expandtabs(4).splitlines()
            if not 1 <= line <= len(lines):
                return []
            lo, hi = max(1, line - SOURCE_SHOWN), min(len(lines), line + SOURCE_SHOWN)
            rows = [SourceRow("gap")] if lo > 1 else []
            for n in range(lo, hi + 1):
                rows.append(SourceRow("line", n, lines[n - 1], n == line))
                if n == line:
                    rows.append(SourceRow("note", n, words))
            return rows + ([SourceRow("gap")] if hi < len(lines) else [])
    return []


# ------------------------------------------------------------------ the matrices


def _num(v: object, digits: int = 4) -> str:
    if v is None:
        return "—"
    return fmt_num(v, digits)


def _named_frames(check: HostCheck | None) -> set[int]:
    """The frames the check's findings name in their evidence ("frame 2: ...", "frames [0, 1]: ...")."""
    out: set[int] = set()
    for f in check.findings if check else []:
        for e in f.evidence:
            m = _FRAMES_NAMED.match(e)
            if m:
                out.update(int(x) for x in re.findall(r"\d+", m.group(1)))
    return out


def _verdict(check: HostCheck | None, right: str) -> tuple[str, str]:
    if check is None:
        return "na", "not judged"
    if check.css == "pass":
        return "pass", right
    if check.css == "fail":
        first = next((f for f in check.findings if not f.minor), None)
        return "fail", (
            f"{first.where}: {first.words}" if first and first.where else (first.words if first else "failed")
        )
    return "na", "not judged"


def _projection_table(stage: dict, check: HostCheck | None) -> MatrixTable | None:
    rows_in = [r for r in listed(stage.get("projection")) if isinstance(r, dict)]
    if not rows_in:
        return None
    failed = check is not None and check.css == "fail"
    named = _named_frames(check)
    rows = []
    for r in rows_in:
        vp = listed(r.get("viewport"))
        w, h = (vp + [None, None])[:2]
        va = (w / h) if isinstance(w, (int, float)) and isinstance(h, (int, float)) and h else None
        rebuilt = r.get("rebuild_difference")
        bad = failed and ("rebuild_difference" not in r or r.get("frame") in named)
        signs = [str(s) for s in listed(r.get("wrong_signs"))]
        aspect = _num(r.get("aspect")) + (f" (viewport {fmt_num(va)})" if va is not None else "")
        rows.append(
            TableRow(
                [
                    Cell(_num(r.get("frame"))),
                    Cell(f"{w} × {h}" if w is not None else "—"),
                    Cell(_num(r.get("fov_deg")) + "°" if r.get("fov_deg") is not None else "—"),
                    Cell(aspect, bad and va is not None and _differs(r.get("aspect"), va)),
                    Cell(_num(r.get("near"))),
                    Cell(_num(r.get("far"))),
                    Cell("as eq. (4)" if not signs else "wrong: " + "; ".join(signs), bool(signs)),
                    Cell(_num(rebuilt) if "rebuild_difference" in r else "not rebuilt: see the finding", bad),
                ],
                bad,
            )
        )
    css, words = _verdict(check, "P is eq. (4) in every frame, with the viewport's aspect a = w / h (eq. 3)")
    return MatrixTable(
        "projection",
        "Your projection matrix P against eq. (4)",
        "Read back from your P as the shader received it: the vertical field of view β = 2 atan(1 / P[1][1]), "
        "the aspect a = P[1][1] / P[0][0] beside the viewport's width / height (eq. 3), the near and far planes "
        "z_n and z_f; then P rebuilt by eq. (4) from your own β, z_n, z_f and the viewport's aspect, and the "
        "largest entry of the difference (relative to P's largest; 0 is exact).",
        words,
        css,
        ["Frame", "Viewport", "Field of view β", "Aspect a (eq. 3)", "Near z_n", "Far z_f", "Signs", "Eq. (4) rebuilt"],
        rows,
    )


def _differs(a: object, b: float) -> bool:
    """The aspect printed is not the viewport's as printed (what the student sees differ)."""
    try:
        return fmt_num(float(a)) != fmt_num(b)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return True


def _view_table(stage: dict, check: HostCheck | None) -> MatrixTable | None:
    rows_in = [r for r in listed(stage.get("view")) if isinstance(r, dict)]
    if not rows_in:
        return None
    failed = check is not None and check.css == "fail"
    named = _named_frames(check)
    # the judge names the first frame a mistake shows in; the frames whose V reads the same share it
    same = [_view_key(r) for r in rows_in if r.get("frame") in named]
    rows = []
    for r in rows_in:
        bad = failed and (not named or r.get("frame") in named or _view_key(r) in same)
        det, z = r.get("det"), r.get("object_view_z")
        cam = listed(r.get("camera"))
        lengths = listed(r.get("row_lengths"))
        rows.append(
            TableRow(
                [
                    Cell(_num(r.get("frame"))),
                    Cell("(" + ", ".join(_num(x) for x in cam) + ")" if cam else "—"),
                    Cell(", ".join(_num(x) for x in lengths) if lengths else "—", bad and _not_ones(lengths)),
                    Cell(_num(r.get("orthogonality"), 3), bad and not _small(r.get("orthogonality"))),
                    Cell(_num(det), isinstance(det, (int, float)) and det < 0),
                    Cell(
                        _num(z) + (" (in front)" if isinstance(z, (int, float)) and z < 0 else " (behind)")
                        if z is not None
                        else "—",
                        isinstance(z, (int, float)) and z >= 0,
                    ),
                    Cell(_num(r.get("rebuild_difference")) if r.get("rebuild_difference") is not None else "—", bad),
                ],
                bad,
            )
        )
    css, words = _verdict(
        check, "V is eqs. (5)-(6): orthonormal rows u, v, w, det +1, the object in front of the camera"
    )
    return MatrixTable(
        "view",
        "Your view matrix V against eqs. (5)-(6)",
        "Read back from your V: the camera position p_camera (eq. 6's last column is -<p_camera, u>, ...), "
        "the lengths of the rows u, v, w (eq. 5 normalizes each: 1), how far the rows are from right angles "
        "(the largest cosine between two rows: 0), det of the rotation part (+1; -1 is a mirrored, left-handed "
        "camera), the object's centre in view space (the camera looks along -w: in front is z < 0), and V "
        "rebuilt by eqs. (5)-(6) from your camera position looking at the object with an upright up vector "
        "(the largest difference; it differs where you look at another point, and is shown for reference).",
        words,
        css,
        ["Frame", "Camera p_camera", "Row lengths |u|, |v|, |w|", "Largest cosine", "det", "Object's z", "Rebuilt"],
        rows,
    )


def _view_key(r: dict) -> tuple:
    return tuple(repr(r.get(k)) for k in ("camera", "row_lengths", "orthogonality", "det", "object_view_z"))


def _not_ones(values: list) -> bool:
    return any(not isinstance(v, (int, float)) or fmt_num(v) != "1" for v in values)


def _small(v: object) -> bool:
    return isinstance(v, (int, float)) and fmt_num(v, 3) == "0"


def _model_line(check: HostCheck | None) -> tuple[str, str]:
    css, words = _verdict(
        check, "M changes between frames or draws: the object moves, or several instances are drawn (sec. 3.1.3)"
    )
    return css, "Model matrix M: " + words


# ------------------------------------------------------------------ frames


def _frames(
    stage: dict, check: HostCheck | None, images: dict[int, FrameImages], save: Save | None
) -> list[FrameBlock]:
    metrics = {r.get("frame"): r for r in listed(stage.get("frames")) if isinstance(r, dict)}
    failed = check is not None and check.css == "fail"
    named = _named_frames(check)
    size = {r.get("frame"): listed(r.get("viewport")) for r in listed(stage.get("projection")) if isinstance(r, dict)}
    out = []
    for n in sorted({k for k in metrics if isinstance(k, int)} | set(images or {})):
        m = metrics.get(n, {})
        rows = []
        if "coverage_mismatch" in m:
            rows.append(("silhouette mismatch", _num(m["coverage_mismatch"])))
        if "depth_p99" in m:
            rows.append(("depth difference (99th percentile)", _num(m["depth_p99"])))
        seen = m.get("as_glsl_receives")
        if isinstance(seen, dict):
            rows.append(
                (
                    "drawn with your matrices as GLSL receives them",
                    f"silhouette {_num(seen.get('coverage_mismatch'))}, depth {_num(seen.get('depth_p99'))}",
                )
            )
        if not rows:
            rows.append(("not compared", "the harness could not redraw this frame's draws"))
        ims = (images or {}).get(n)
        shown = size.get(n) or ([ims.student.shape[1], ims.student.shape[0]] if ims is not None else [])
        out.append(
            FrameBlock(
                n,
                f"{shown[0]} × {shown[1]}" if len(shown) >= 2 else "",
                rows,
                (failed and n in named) or isinstance(seen, dict),  # the judge redraws only a frame out of its limits
                None if ims is None or save is None else _pictures(ims, n, save),
            )
        )
    return out


def harness_picture(depth: np.ndarray) -> np.ndarray:
    """The harness's render as a picture: its silhouette shaded by depth (nearer is brighter),
    the background black."""
    d = np.asarray(depth, np.float32)
    drawn = d < 1.0
    out = np.zeros(d.shape + (3,), np.float32)
    if drawn.any():
        lo, hi = float(d[drawn].min()), float(d[drawn].max())
        shade = 1.0 - (d - lo) / max(hi - lo, 1e-6)
        out[drawn] = (0.35 + 0.65 * np.clip(shade[drawn], 0, 1))[:, None]
    return out


def _pictures(ims: FrameImages, n: int, save: Save) -> list[Picture]:
    def one(img: np.ndarray | None, kind: str, caption: str, missing: str, make=lambda a: a) -> Picture:
        if img is None:
            return Picture(caption, None, missing)
        try:
            return Picture(caption, save(imaging.thumbnail(make(img), FRAME_LONG_SIDE), f"frame{n}-{kind}"))
        except Exception as ex:  # a broken image must not lose the whole report
            return Picture(caption, None, f"image unavailable ({type(ex).__name__})")

    return [
        one(ims.student, "yours", "Your frame", "no image", lambda a: imaging.to_rgb(np.asarray(a)[..., :3])),
        one(ims.harness, "harness", "The harness's render of your scene", "not rendered", harness_picture),
        one(ims.difference, "diff", "Difference", "not compared", lambda a: imaging.colormap(a, 1.0)),
    ]


# ------------------------------------------------------------------ text (terminal, JUnit, Gradescope)


def table_lines(table: MatrixTable | None) -> list[str]:
    """A matrix table as aligned plain lines (a ✗ before a row that fails)."""
    if table is None:
        return []
    grid = [table.headers] + [[c.text for c in r.cells] for r in table.rows]
    widths = [max(len(row[i]) for row in grid) for i in range(len(table.headers))]
    marks = [" "] + ["✗" if r.bad else " " for r in table.rows]
    return [
        f"{m} " + "  ".join(x.ljust(w) for x, w in zip(row, widths, strict=True)).rstrip()
        for m, row in zip(marks, grid, strict=True)
    ]


def frame_lines(frames: list[FrameBlock]) -> list[str]:
    return [
        f"{'✗' if f.bad else ' '} frame {f.frame}"
        + (f" ({f.size})" if f.size else "")
        + ": "
        + "; ".join(f"{k} {v}" for k, v in f.metrics)
        for f in frames
    ]


def finding_lines(f: HostFinding) -> list[str]:
    """``Renderer.cpp:18 `code`: words`` then the evidence."""
    head = f.where + (f" `{f.excerpt}`" if f.excerpt else "")
    lines = [(f"{head}: " if head else "") + f.words + (" (minor)" if f.minor else "")]
    return lines + [f"  evidence: {e}" for e in f.evidence[:3]]


def check_lines(view: HostView, check_id: str) -> list[str]:
    """What a host check's own output adds in JUnit and Gradescope: its findings at their lines,
    and its part of the matrices table (P for projection, V for view, M for animation, the
    frames for draw)."""
    check = next((c for c in view.checks if c.id == check_id), None)
    if check is None:
        return []
    lines = [x for f in check.findings for x in finding_lines(f)]
    if check_id == "projection" and view.projection is not None:
        lines += ["", view.projection.title + ":", *table_lines(view.projection)]
    elif check_id == "view" and view.view is not None:
        lines += ["", view.view.title + ":", *table_lines(view.view)]
    elif check_id == "animation":
        lines += [view.model[1]]
    elif check_id == "draw" and view.frames:
        lines += ["", "Your frames against the harness's render of your geometry with your matrices:"]
        lines += frame_lines(view.frames)
    return lines


def host_lines(view: HostView | None) -> list[str]:
    """The terminal's section "What your program did": each host check with ✓/✗ and its
    findings at their C++ lines, the P and V tables, M, the frames (plain, not yet escaped)."""
    if view is None:
        return []
    lines = ["", "What your program did (C++, eqs. (3)-(6))"]
    for c in view.checks:
        lines.append(f"  {c.mark} {c.id}: {c.title}")
        lines += [f"      {x}" for f in c.findings for x in finding_lines(f)]
    loose = [f for f in view.findings if not f.check]
    lines += [f"      {x}" for f in loose for x in finding_lines(f)]
    for table in (view.projection, view.view):
        if table is not None:
            lines += ["", f"  {table.title}: {table.verdict}", *(f"  {x}" for x in table_lines(table))]
    lines += ["", f"  {view.model[1]}"]
    if view.frames:
        lines += ["", "  Your frames against the harness's render of your geometry with your matrices:"]
        lines += [f"  {x}" for x in frame_lines(view.frames)]
    lines += [f"  note: {n}" for n in view.notes]
    return lines
