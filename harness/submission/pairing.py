"""Choosing the vertex/fragment pair among the candidates: by the TA's preference, then own shader
files, one folder, the shortest path; ties are an error, not a guess."""

from __future__ import annotations

import bisect
import heapq
import itertools
from pathlib import Path

from harness.submission.candidates import FRAGMENT, VERTEX, Candidate, DiscoveryError, Found

DEFAULT_PREFERENCE = ("task3",)


def _pref_key(path: str, preference: tuple[str, ...]) -> tuple:
    low = path.lower()
    return tuple(0 if p.lower() in low else 1 for p in preference)


def _bucket(path: str, together: int) -> tuple:
    """What two paths share when their pair is ``together`` (0: folder and stem, the same file
    among them; 1: folder; 2: nothing)."""
    folder = path.rpartition("/")[0]
    return (folder, Path(path).stem) if together == 0 else (folder,) if together == 1 else ()


def _stream(lst: list[tuple[str, int, int]], at, vi: int):
    for k in at:
        path, line, fi = lst[k]
        yield path, line, vi, fi


def _best_pairs(
    verts: list[Candidate], frags: list[Candidate], preference: tuple[str, ...], want: int = 5
) -> tuple[tuple[Candidate, Candidate], list[tuple[Candidate, Candidate]]]:
    """The first of all vertex x fragment pairs in the order of (key, v.path, v.first_line,
    f.path, f.first_line, then the lists' order), and the first ``want`` pairs after it with the
    same key and other files (the ambiguity), found without building every pair (sorting every
    pair took minutes for 400 C++ files of 16 shaders). The key, smaller first: (the preference
    vectors' sum, the larger kind_rank, together: 0 same folder and stem (the same file among
    them), 1 same folder, 2 otherwise, the sum of the paths' lengths).

    The key's first two parts depend on each candidate's class only (preference vector, kind):
    the class pairs with the smallest of them are kept. The rest, (together, length sum), is
    smallest for the lowest ``together`` any kept class pair reaches: with 0, some vertex and
    fragment share folder and stem, the length sum is smallest per (folder, stem); without, no
    pair shares them and 1 is reached by sharing the folder; else every pair is 2. The pairs of
    the smallest key are then, for each vertex, the fragments of a partner class in its bucket
    with the one length that completes the sum, read in order, vertex by vertex, skipping in one
    step (bisect) the fragments of the file that would make a pair of the same files as the best.
    """
    Cls = tuple  # (preference vector, kind_rank)

    def classes(cands: list[Candidate]) -> dict[Cls, list[int]]:
        out: dict[Cls, list[int]] = {}
        for i, c in enumerate(cands):
            out.setdefault((_pref_key(c.path, preference), c.kind_rank), []).append(i)
        return out

    vcls, fcls = classes(verts), classes(frags)
    head = {(gv, gf): (tuple(a + b for a, b in zip(gv[0], gf[0])), max(gv[1], gf[1])) for gv in vcls for gf in fcls}
    smallest = min(head.values())
    kept = [pair for pair, h in head.items() if h == smallest]
    partners: dict[Cls, list[Cls]] = {}
    for gv, gf in kept:
        partners.setdefault(gv, []).append(gf)

    def shortest(cands: list[Candidate], members: list[int], together: int) -> dict[tuple, int]:
        out: dict[tuple, int] = {}
        for i in members:
            b, n = _bucket(cands[i].path, together), len(cands[i].path)
            if n < out.get(b, n + 1):
                out[b] = n
        return out

    for together in (0, 1, 2):
        vmin = {gv: shortest(verts, vcls[gv], together) for gv in partners}
        fmin = {gf: shortest(frags, fcls[gf], together) for gf in {gf for _, gf in kept}}
        sums = [vmin[gv][b] + fmin[gf][b] for gv, gf in kept for b in vmin[gv].keys() & fmin[gf].keys()]
        if sums:
            length = min(sums)
            break

    # fragments by (class, bucket, length), each list in the order (path, first line, index)
    index: dict[tuple, list[tuple[str, int, int]]] = {}
    for gf in fmin:
        for i in fcls[gf]:
            c = frags[i]
            index.setdefault((gf, _bucket(c.path, together), len(c.path)), []).append((c.path, c.first_line, i))
    for lst in index.values():
        lst.sort()

    def streams(vi: int, exclude: str | None) -> list:
        """Pairs of vertex ``vi`` with the smallest key, as (f.path, f.first_line, vi, fi) in order,
        one sorted stream per partner class, without the fragments in file ``exclude``."""
        v = verts[vi]
        b, need = _bucket(v.path, together), length - len(v.path)
        out = []
        for gf in partners[(_pref_key(v.path, preference), v.kind_rank)]:
            lst = index.get((gf, b, need))
            if not lst:
                continue
            lo = hi = len(lst)
            if exclude is not None:
                lo = bisect.bisect_left(lst, exclude, key=lambda e: e[0])
                hi = bisect.bisect_right(lst, exclude, lo, key=lambda e: e[0])
            at = itertools.chain(range(lo), range(hi, len(lst))) if exclude is not None else range(len(lst))
            out.append(_stream(lst, at, vi))
        return out

    order = sorted((i for gv in partners for i in vcls[gv]), key=lambda i: (verts[i].path, verts[i].first_line, i))
    best: tuple[Candidate, Candidate] | None = None
    ties: list[tuple[Candidate, Candidate]] = []
    for _, group in itertools.groupby(order, key=lambda i: (verts[i].path, verts[i].first_line)):
        group = list(group)
        vpath = verts[group[0]].path
        if best is None:
            firsts = [next(s, None) for vi in group for s in streams(vi, None)]
            firsts = [x for x in firsts if x is not None]
            if not firsts:
                continue
            _, _, bvi, bfi = min(firsts)
            best = (verts[bvi], frags[bfi])
        same = {best[0].path, best[1].path}
        # the fragment file that would make a pair of the best pair's files with this vertex
        exclude = (best[1].path if vpath == best[0].path else best[0].path) if vpath in same else None
        for _, _, tvi, tfi in heapq.merge(*(s for vi in group for s in streams(vi, exclude))):
            ties.append((verts[tvi], frags[tfi]))
            if len(ties) >= want:
                return best, ties
    assert best is not None  # a vertex and a fragment exist, so some pair is smallest
    return best, ties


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
        extra = [
            n for n in found.notes if "nested archive" in n or "is not a regular file" in n or " read as C++, " in n
        ]
        raise DiscoveryError(
            f"no {missing} shader in the submission ({what}). Hand in the vertex and fragment shader "
            "as files ending in .vert and .frag (e.g. rtg/assets/shaders/task3/task3.vert and "
            "task3.frag)" + (". " + "; ".join(extra) if extra else ""),
            listing,
        )
    best, ties = _best_pairs(verts, frags, preference)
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
        if c.condition:
            msg += (
                f"; it is compiled only in {c.condition}, which depends on macros the hand-in does not "
                "decide (the build's -D options, another header): a shader outside such a branch would "
                "have been preferred"
            )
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
