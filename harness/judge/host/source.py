"""Where in the student's C++ a finding is: the line a message names, found by tree-sitter-cpp.

The recording decides what the program did; this only says where: the expression that computes
the aspect (eq. 3), the ``tan`` of the field of view (eq. 4), the cross products (eq. 5), each
``glUniformMatrix*`` call with its transpose argument, ``glEnable(GL_DEPTH_TEST)``,
``swapBuffers()``, ``glGetUniformLocation`` with the name it asks for.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import tree_sitter_cpp
from tree_sitter import Language, Node, Parser

from harness.submission.cpp import FILE_STEPS

_LANGUAGE = Language(tree_sitter_cpp.language())
_CPP = (".cpp", ".cc", ".cxx", ".c++", ".h", ".hpp", ".hh", ".hxx", ".inl")
_SIZE_WORDS = re.compile(r"width|height|(?<![a-z])[wh](?![a-z])|size|res", re.IGNORECASE)
MAX_SHOWN = 80


@dataclass(frozen=True)
class Site:
    """A place in the student's sources: file as in the hand-in, 1-based line, the code there."""

    file: str
    line: int
    text: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line} `{self.text}`"


@dataclass(frozen=True)
class Call:
    site: Site
    name: str  # the callee's last identifier: "glUniformMatrix4fv", "swapBuffers", "tan"
    args: tuple[str, ...]  # each argument's text


def _shown(text: str) -> str:
    one = " ".join(text.split())
    return one if len(one) <= MAX_SHOWN else one[: MAX_SHOWN - 3] + "..."


def _callee(node: Node) -> str:
    f = node.child_by_field_name("function")
    if f is None:
        return ""
    while f.type in ("qualified_identifier", "field_expression", "template_function"):
        nxt = f.child_by_field_name("name") or f.child_by_field_name("field")
        if nxt is None:
            break
        f = nxt
    return f.text.decode("utf-8", "replace") if f.type in ("identifier", "field_identifier") else ""


class Sources:
    """The hand-in's C++ files (name -> text), parsed once; the finders return Sites in file
    order (.cpp before headers, then by name) and line order."""

    def __init__(self, files: dict[str, str]):
        self.calls: list[Call] = []
        self.divisions: list[tuple[Site, Node]] = []
        parser = Parser(_LANGUAGE)
        order = sorted((f for f in files if f.lower().endswith(_CPP)), key=lambda f: (f.lower().endswith(".h"), f))
        for name in order:
            tree = self._parse(parser, files[name].encode("utf-8", "replace"))
            if tree is not None:
                self._walk(name, tree.root_node)

    @staticmethod
    def _parse(parser: Parser, data: bytes):
        left = [FILE_STEPS]

        def progress(*_):
            left[0] -= 1
            return left[0] < 0

        try:
            return parser.parse(lambda off, _pt: data[off : off + 65536], progress_callback=progress)
        except ValueError:  # out of steps: a hostile file names no line
            parser.reset()
            return None

    def _walk(self, file: str, root: Node) -> None:
        stack = [root]
        while stack:
            n = stack.pop()
            if n.type == "call_expression":
                args = n.child_by_field_name("arguments")
                texts = tuple(
                    a.text.decode("utf-8", "replace")
                    for a in (args.named_children if args else [])
                    if a.type != "comment"
                )
                site = Site(file, n.start_point[0] + 1, _shown(n.text.decode("utf-8", "replace")))
                self.calls.append(Call(site, _callee(n), texts))
            elif n.type == "binary_expression" and n.child_by_field_name("operator").type == "/":
                shown = _enclosing(n)
                self.divisions.append(
                    (Site(file, shown.start_point[0] + 1, _shown(shown.text.decode("utf-8", "replace"))), n)
                )
            stack.extend(reversed(n.children))

    # ------------------------------------------------------------------ finders
    def called(self, *names: str) -> list[Call]:
        return [c for c in self.calls if c.name in names]

    def aspect(self) -> Site | None:
        """The division that computes the aspect: both sides name a size (width, height, w, h)."""
        for site, node in self.divisions:
            left, right = node.child_by_field_name("left"), node.child_by_field_name("right")
            if left is not None and right is not None:
                lt, rt = (x.text.decode("utf-8", "replace") for x in (left, right))
                if _SIZE_WORDS.search(lt) and _SIZE_WORDS.search(rt):
                    return site
        return None

    def fov(self) -> Site | None:
        """The tan of eq. (4)."""
        calls = self.called("tan", "tanf", "tanl")
        return calls[0].site if calls else None

    def cross(self) -> Site | None:
        """The cross product of eq. (5) with the up vector, else the first one."""
        calls = self.called("cross", "Cross", "crossProduct")
        up = [c for c in calls if any("up" in a.lower() for a in c.args)]
        return (up or calls)[0].site if calls else None

    def uniform_matrix(self, words: tuple[str, ...] = (), transpose: bool | None = None) -> Site | None:
        """A glUniformMatrix*fv call (its transpose argument false where ``transpose`` is False),
        the one whose text names one of ``words`` first."""
        calls = [
            c for c in self.calls if c.name.startswith("glUniformMatrix") or c.name.startswith("glProgramUniformMatrix")
        ]
        if transpose is not None:
            calls = [c for c in calls if _transpose_arg(c) is not None and _transpose_arg(c) == transpose] or calls
        named = [c for c in calls if any(w.lower() in c.site.text.lower() for w in words)]
        return (named or calls)[0].site if calls else None

    def depth_test(self) -> Site | None:
        calls = [c for c in self.called("glEnable") if any("GL_DEPTH_TEST" in a for a in c.args)]
        return calls[0].site if calls else None

    def swap(self) -> Site | None:
        calls = self.called("swapBuffers")
        return calls[0].site if calls else None

    def uniform_location(self, name: str | None = None) -> Site | None:
        """glGetUniformLocation asking for ``name`` (any, where None)."""
        calls = self.called("glGetUniformLocation")
        if name is not None:
            calls = [c for c in calls if len(c.args) > 1 and c.args[1].strip().strip('"') == name] or []
        return calls[0].site if calls else None

    def first_call(self, prefix: str) -> Site | None:
        calls = [c for c in self.calls if c.name.startswith(prefix)]
        return calls[0].site if calls else None


def _enclosing(node: Node) -> Node:
    """The division as a reader sees it: with the cast or conversion around it
    (``float(w / h)``, ``static_cast<float>(w / h)``), one level up at most."""
    p = node.parent
    if p is not None and p.type == "parenthesized_expression":
        node, p = p, p.parent
    if p is not None and p.type == "argument_list" and p.named_child_count == 1 and p.parent is not None:
        return p.parent
    if p is not None and p.type == "cast_expression":
        return p
    return node


def _transpose_arg(call: Call) -> bool | None:
    """The transpose argument's value where it is a literal (GL_TRUE, true, 1, ...)."""
    if len(call.args) < 3:
        return None
    a = call.args[2].strip()
    if a in ("GL_TRUE", "true", "1", "TRUE"):
        return True
    if a in ("GL_FALSE", "false", "0", "FALSE"):
        return False
    return None
