"""Choosing the vertex/fragment pair among the candidates: by the TA's preference, then own shader
files, one folder, the shortest path; ties are an error, not a guess."""

from __future__ import annotations

from pathlib import Path

from harness.submission.candidates import FRAGMENT, VERTEX, Candidate, DiscoveryError, Found

DEFAULT_PREFERENCE = ("task3",)


def _pref_key(path: str, preference: tuple[str, ...]) -> tuple:
    low = path.lower()
    return tuple(0 if p.lower() in low else 1 for p in preference)


def _pair_key(v: Candidate, f: Candidate, preference: tuple[str, ...]) -> tuple:
    pv, pf = _pref_key(v.path, preference), _pref_key(f.path, preference)
    pref = tuple(a + b for a, b in zip(pv, pf))
    vdir, fdir = v.path.rpartition("/")[0], f.path.rpartition("/")[0]
    vstem, fstem = Path(v.path).stem, Path(f.path).stem
    if v.path == f.path:
        together = 0
    elif vdir == fdir and vstem == fstem:
        together = 0
    elif vdir == fdir:
        together = 1
    else:
        together = 2
    return (pref, max(v.kind_rank, f.kind_rank), together, len(v.path) + len(f.path))


def choose_pair(
    found: Found, preference: tuple[str, ...] | str | None = DEFAULT_PREFERENCE
) -> tuple[Candidate, Candidate, list[str]]:
    """The vertex/fragment pair the preference picks; DiscoveryError when missing or ambiguous."""
    if preference is None:
        preference = DEFAULT_PREFERENCE
    if isinstance(preference, str):
        preference = tuple(p for p in preference.split(",") if p)
    preference = tuple(preference)
    verts = [c for c in found.candidates if c.stage == VERTEX]
    frags = [c for c in found.candidates if c.stage == FRAGMENT]
    listing = [c.describe() for c in found.candidates]
    if not verts or not frags:
        missing = " and ".join(s for s, cs in ((VERTEX, verts), (FRAGMENT, frags)) if not cs)
        if found.candidates:
            what = "found only: " + "; ".join(listing)
        elif found.seen_files:
            what = "found shader-like files but none with a main(): " + ", ".join(found.seen_files[:10])
        else:
            what = "found no shader files at all"
        extra = [n for n in found.notes if "nested archive" in n]
        raise DiscoveryError(
            f"no {missing} shader in the submission ({what}). Hand in the vertex and fragment shader "
            "as files ending in .vert and .frag (e.g. rtg/assets/shaders/task3/task3.vert and "
            "task3.frag)" + (". " + "; ".join(extra) if extra else ""),
            listing,
        )
    pairs = sorted(
        ((v, f) for v in verts for f in frags),
        key=lambda p: (_pair_key(p[0], p[1], preference), p[0].path, p[0].first_line, p[1].path, p[1].first_line),
    )
    best = pairs[0]
    key = _pair_key(*best, preference)
    ties = [
        p
        for p in pairs[1:]
        if _pair_key(*p, preference) == key and {p[0].path, p[1].path} != {best[0].path, best[1].path}
    ]
    if ties:
        options = [f"{best[0].path} + {best[1].path}"] + [f"{v.path} + {f.path}" for v, f in ties[:5]]
        raise DiscoveryError(
            "the submission holds several equally likely shader pairs: "
            + "; ".join(options)
            + ". Remove the ones that are not task 3, or grade with --prefer SUBSTRING naming the folder "
            "to use",
            listing,
            reason="ambiguous",
        )
    notes = list(found.notes)
    for c in best:
        others = [x for x in (verts if c.stage == VERTEX else frags) if x is not c]
        how = {
            "extension": "",
            "content": " (stage told by its content)",
            "section": " (a section of a two-stage file)",
            "raw string": " (a raw string literal in C++ source)",
            "string literals": " (string literals in C++ source)",
        }.get(c.how, f" ({c.how})")
        line = f" line {c.first_line}" if c.first_line != 1 else ""
        msg = f"{c.stage} shader: {c.path}{line}{how}"
        if others:
            msg += (
                f"; chosen over {len(others)} other candidate(s) ("
                + ", ".join(o.path + (f" line {o.first_line}" if o.first_line != 1 else "") for o in others[:4])
                + (", ..." if len(others) > 4 else "")
                + f") by preference: path containing {' / '.join(repr(p) for p in preference)}, then "
                "own shader files, then one folder, then the shortest path"
            )
        notes.append(msg)
    return best[0], best[1], notes
