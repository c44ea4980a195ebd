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
    arg_lines: tuple[int, ...] = ()  # each argument's first line
    target: str = ""  # what the call's value is assigned to or initializes ("projection_matrix")


@dataclass(frozen=True)
class Definition:
    """``T name = value;``, ``T name(args);`` or ``name = value;``: where a name gets its value."""

    site: Site
    name: str
    value: str
    type: str = ""  # the declared type's text ("" for an assignment)
    args: tuple[str, ...] = ()  # a construction's arguments (``Window window("...", 800, 600, 24, 8)``)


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
        self.definitions: list[Definition] = []
        self.functions: list[tuple[str, Site, int]] = []  # (last identifier of the name, header, last line)
        self.lines: dict[str, list[str]] = {}
        parser = Parser(_LANGUAGE)
        order = sorted((f for f in files if f.lower().endswith(_CPP)), key=lambda f: (f.lower().endswith(".h"), f))
        for name in order:
            self.lines[name] = files[name].splitlines()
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
                named = [a for a in (args.named_children if args else []) if a.type != "comment"]
                texts = tuple(_text(a) for a in named)
                site = Site(file, n.start_point[0] + 1, _shown(_text(n)))
                lines = tuple(a.start_point[0] + 1 for a in named)
                self.calls.append(Call(site, _callee(n), texts, lines, _target(n)))
            elif n.type in ("init_declarator", "assignment_expression"):
                self._definition(file, n)
            elif n.type == "declaration":
                self._construction(file, n)
            elif n.type == "function_definition":
                d = n.child_by_field_name("declarator")
                name = _declared_name(d) if d is not None else ""
                if name:
                    header = _text(n).split("{", 1)[0]
                    self.functions.append((name, Site(file, n.start_point[0] + 1, _shown(header)), n.end_point[0] + 1))
            elif n.type == "binary_expression" and n.child_by_field_name("operator").type == "/":
                shown = _enclosing(n)
                self.divisions.append(
                    (Site(file, shown.start_point[0] + 1, _shown(shown.text.decode("utf-8", "replace"))), n)
                )
            stack.extend(reversed(n.children))

    # ------------------------------------------------------------------ finders
    def called(self, *names: str) -> list[Call]:
        return [c for c in self.calls if c.name in names]

    def _aspect_division(self) -> Site | None:
        for site, node in self.divisions:
            left, right = node.child_by_field_name("left"), node.child_by_field_name("right")
            if left is not None and right is not None:
                lt, rt = (x.text.decode("utf-8", "replace") for x in (left, right))
                if "sizeof" in lt or "sizeof" in rt:  # sizeof(indices) / sizeof(indices[0]) is a count
                    continue
                if _SIZE_WORDS.search(lt) and _SIZE_WORDS.search(rt):
                    return site
        return None

    def aspect(self) -> Site | None:
        """Where the aspect (eq. 3) is computed: the definition of a name that says aspect, else
        a division both sides of which name a size (width, height, w, h)."""
        named = [d for d in self.definitions if "aspect" in d.name.lower() and d.value]
        with_division = [d for d in named if "/" in d.value]
        division = self._aspect_division()
        if (with_division or named) and division is not None:
            d = (with_division or named)[0].site
            if (division.file, division.line) == (d.file, d.line):
                return division  # the expression itself, as the message quotes it
        if with_division or named:
            return (with_division or named)[0].site
        return division

    def fov(self) -> Site | None:
        """The tan of eq. (4)."""
        calls = self.called("tan", "tanf", "tanl")
        return calls[0].site if calls else None

    def fov_value(self) -> Site | None:
        """Where the angle the tan of eq. (4) takes gets its value (``const float fov = 60.0f;``:
        where a degrees-for-radians mistake is made and mended), else the tan itself."""
        calls = self.called("tan", "tanf", "tanl")
        if not calls:
            return None
        c = calls[0]
        for name in _identifiers(c.args[0] if c.args else ""):
            d = self.definition(name, c.site)
            if d is not None:
                return d.site
        return c.site

    def projection_entry(self, row: int, col: int) -> Site | None:
        """The argument for P's entry (row, col) in the 16-argument construction of P (the math
        library's row-major constructor: ``_11, _12, ..., _44``), else the tan of eq. (4)."""
        sixteen = [c for c in self.calls if len(c.args) == 16]
        named = [c for c in sixteen if any(w in c.target.lower() for w in ("proj", "persp"))]
        tan = self.fov()
        after = [c for c in sixteen if tan is not None and c.site.file == tan.file and c.site.line >= tan.line]
        pick = (named or after or [None])[0]
        if pick is None or len(pick.arg_lines) != 16:
            return tan
        i = 4 * row + col
        line = pick.arg_lines[i]
        return Site(pick.site.file, line, _shown(self._line(pick.site.file, line)))

    def cross(self) -> Site | None:
        """The cross product of eq. (5) with the up vector, else the first one."""
        calls = self.called("cross", "Cross", "crossProduct")
        up = [c for c in calls if any("up" in a.lower() for a in c.args)]
        return (up or calls)[0].site if calls else None

    def view_w(self) -> Site | None:
        """Where w of eq. (5) gets its value: the operand of the cross product with the up vector
        that is not the up vector, defined before it (else the cross product)."""
        calls = self.called("cross", "Cross", "crossProduct")
        up = [c for c in calls if any("up" in a.lower() for a in c.args)]
        if not up:
            return self.cross()
        c = up[0]
        for a in c.args:
            if "up" in a.lower():
                continue
            for name in _identifiers(a)[:1]:
                d = self.definition(name, c.site)
                if d is not None:
                    return d.site
        return c.site

    def definition(self, name: str, before: Site) -> Definition | None:
        """The last definition of ``name`` in ``before``'s file above its line."""
        found = [
            d for d in self.definitions if d.name == name and d.site.file == before.file and d.site.line <= before.line
        ]
        return found[-1] if found else None

    def model_source(self, upload: Site | None) -> Site | None:
        """Why a model matrix does not change, as the code says it: the matrix the upload sends,
        traced to its definition, and from it to a constant it is made of (``const float angle
        = 0.6f;``) where one is; else the definition, else the upload."""
        call = next((c for c in self.calls if upload is not None and c.site == upload), None)
        if call is None or len(call.args) < 4:
            return upload
        d = next((self.definition(n, call.site) for n in _identifiers(call.args[3])[:1]), None)
        if d is None:
            return upload
        for name in _identifiers(d.value):
            k = self.definition(name, d.site)
            if k is not None and _NUMBER.fullmatch(k.value.strip()):
                return k.site
        return d.site

    def construction(self, type_name: str) -> Definition | None:
        """The first object of a type whose name ends with ``type_name`` made with arguments
        (``GL::platform::Window window("...", 800, 600, 24, 8, false);``)."""
        return next((d for d in self.definitions if d.args and d.type.split("::")[-1].strip() == type_name), None)

    def function(self, name: str) -> Site | None:
        """The definition's header of the function (or method) ``name`` (``void Renderer::render()``)."""
        return next((s for n, s, _ in self.functions if n == name), None)

    def _enclosing_function(self, site: Site) -> tuple[str, Site, int] | None:
        return next((f for f in self.functions if f[1].file == site.file and f[1].line <= site.line <= f[2]), None)

    def per_frame_call(self, prefixes: tuple[str, ...], frame_function: str = "render") -> Site | None:
        """Where objects made by a call starting with one of ``prefixes`` (glGenBuffers) are made
        every frame: the call in ``frame_function`` (render()) of the function that makes them
        (``createGeometry();``), or the call itself where render() makes them; else None."""
        render = next((f for f in self.functions if f[0] == frame_function), None)
        if render is None:
            return None
        inside = [c for c in self.calls if c.site.file == render[1].file and render[1].line <= c.site.line <= render[2]]
        for c in self.calls:
            if not c.name.startswith(prefixes):
                continue
            if any(c is i for i in inside):
                return c.site
            maker = self._enclosing_function(c.site)
            if maker is not None:
                call = next((i for i in inside if i.name == maker[0]), None)
                if call is not None:
                    return call.site
        return None

    def draw_call(self, count: int) -> Site | None:
        """The glDraw* call that passes ``count`` literally."""
        calls = [c for c in self.calls if c.name.startswith("glDraw") and str(count) in c.args]
        return calls[0].site if calls else None

    def literal(self, text: str) -> Site | None:
        """The first line whose C++ holds ``text`` as written in a string literal (backslashes
        doubled), else its folder's part."""
        wanted = text.replace("\\", "\\\\")
        for probe in (wanted, wanted.rsplit("\\\\", 1)[0] + "\\\\" if "\\" in text else wanted):
            for file, lines in self.lines.items():
                for i, line in enumerate(lines, 1):
                    if probe in line:
                        return Site(file, i, _shown(line))
        return None

    def _line(self, file: str, line: int) -> str:
        lines = self.lines.get(file, [])
        return lines[line - 1] if 0 < line <= len(lines) else ""

    def _definition(self, file: str, n: Node) -> None:
        if n.type == "init_declarator":
            d, v = n.child_by_field_name("declarator"), n.child_by_field_name("value")
        else:
            d, v = n.child_by_field_name("left"), n.child_by_field_name("right")
        if d is None or v is None:
            return
        name = _declared_name(d)
        if not name:
            return
        decl = n.parent if n.type == "init_declarator" else None
        typ = decl.child_by_field_name("type") if decl is not None and decl.type == "declaration" else None
        args = tuple(_text(a) for a in v.named_children) if v.type in ("argument_list", "initializer_list") else ()
        self.definitions.append(
            Definition(
                Site(file, n.start_point[0] + 1, _shown(_text(n.parent if decl is not None else n))),
                name,
                _text(v),
                _text(typ) if typ is not None else "",
                args,
            )
        )

    def _construction(self, file: str, n: Node) -> None:
        """``T name(args);`` is a declaration whose declarator is a function declarator in
        tree-sitter's reading when the arguments are literals; count it as a construction."""
        typ = n.child_by_field_name("type")
        for d in n.children_by_field_name("declarator"):
            if d.type == "function_declarator":
                params = d.child_by_field_name("parameters")
                inner = d.child_by_field_name("declarator")
                name = _declared_name(inner) if inner is not None else ""
                if name and params is not None and params.named_child_count:
                    self.definitions.append(
                        Definition(
                            Site(file, n.start_point[0] + 1, _shown(_text(n))),
                            name,
                            _text(params),
                            _text(typ) if typ is not None else "",
                            tuple(_text(a) for a in params.named_children),
                        )
                    )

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

    def uploads(self, transpose: bool | None = None) -> list[Site]:
        """Every glUniformMatrix*fv call (with the literal transpose argument ``transpose``)."""
        calls = [c for c in self.calls if c.name.startswith(("glUniformMatrix", "glProgramUniformMatrix"))]
        return [c.site for c in calls if transpose is None or _transpose_arg(c) == transpose]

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


_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?[fFlL]?")
_IDENT = re.compile(r"(?<![\w.])([A-Za-z_]\w*)")


def _text(n: Node) -> str:
    return n.text.decode("utf-8", "replace")


def _identifiers(text: str) -> list[str]:
    """The names in an expression, in order, without members (``model_matrix._m`` -> model_matrix)."""
    return [m for m in _IDENT.findall(text) if m not in ("float", "double", "int", "const", "static_cast")]


def _declared_name(d: Node) -> str:
    """The last identifier of a declarator (``Renderer::render()`` -> render, ``*p`` -> p)."""
    while d is not None and d.type not in ("identifier", "field_identifier", "destructor_name", "operator_name"):
        nxt = d.child_by_field_name("declarator") or d.child_by_field_name("name") or d.child_by_field_name("field")
        if nxt is None:
            return ""
        d = nxt
    return _text(d) if d is not None else ""


def _target(call: Node) -> str:
    """What a call's value is assigned to or initializes, one level up (through a cast)."""
    p = call.parent
    if p is not None and p.type in ("parenthesized_expression", "cast_expression"):
        p = p.parent
    if p is None:
        return ""
    if p.type == "init_declarator":
        d = p.child_by_field_name("declarator")
        return _text(d) if d is not None else ""
    if p.type == "assignment_expression":
        left = p.child_by_field_name("left")
        return _text(left) if left is not None else ""
    return ""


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
