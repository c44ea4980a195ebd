"""Which statement of a student's shader writes an output, read from the front end's parse of its text.

A finding a TA can act on names a line: "vert.glsl:18 ``vNormal = ...``". The narrow API here
(:func:`writer_of`, :func:`reader_of`, :func:`colour_writer`, :func:`expression_tree`) is all the
judge asks of the shader's text; the tree is the front end's (:func:`harness.submission.glsl.raw_tree`).
Lines are mapped back to the student's own file and line through :meth:`ShaderSource.origin`
(includes expanded).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from tree_sitter import Node

from harness.submission.glsl import parse, raw_tree
from harness.submission.source import ShaderSource

EXCERPT = 100  # characters of a statement shown beside its line


@dataclass(frozen=True)
class Span:
    """Where a finding sits in the student's source."""

    file: str
    line: int
    excerpt: str  # the statement, on one line

    @property
    def where(self) -> str:
        return f"{self.file}:{self.line}"

    def to_json(self) -> dict[str, object]:
        return {"file": self.file, "line": self.line, "excerpt": self.excerpt}


@dataclass
class Expr:
    """A sub-expression of a statement, with the statement it is evaluated before."""

    text: str
    anchor: int  # byte offset of the statement it belongs to (the capture is inserted before it)
    children: list[Expr] = field(default_factory=list)
    matrix_operand: str = ""  # a ``X * (...)`` whose X is a matrix: X
    span: Span | None = None


_parse = raw_tree  # one parse of the student's text, shared with the front end (harness.submission.glsl)


def _text(data: bytes, node: Node) -> str:
    return data[node.start_byte : node.end_byte].decode("utf-8", "replace")


def _one_line(s: str) -> str:
    s = " ".join(s.split())
    return s if len(s) <= EXCERPT else s[: EXCERPT - 1] + "…"


def _span(source: ShaderSource, data: bytes, node: Node) -> Span:
    file, line = source.origin(node.start_point[0] + 1)
    return Span(file, line, _one_line(_text(data, node)))


def _walk(node: Node):
    stack = [node]
    while stack:
        n = stack.pop()
        yield n
        stack.extend(reversed(n.children))


def _target(data: bytes, lhs: Node) -> tuple[str, str]:
    """(root identifier, last field) of an assignment's left side: ``v.n.xyz`` -> ("v", "xyz")."""
    n, last = lhs, ""
    while n.type in ("field_expression", "subscript_expression", "parenthesized_expression"):
        if n.type == "field_expression":
            f = n.child_by_field_name("field")
            last = last or (_text(data, f) if f is not None else "")
            n = n.child_by_field_name("argument") or n.children[0]
        else:
            n = n.children[0] if n.type == "subscript_expression" else n.children[1]
    return _text(data, n), last


def _field_names(data: bytes, lhs: Node) -> list[str]:
    names = []
    n = lhs
    while n.type == "field_expression":
        f = n.child_by_field_name("field")
        if f is not None:
            names.append(_text(data, f))
        n = n.child_by_field_name("argument") or n.children[0]
    return names


def _writes(data: bytes, node: Node, name: str) -> Node | None:
    """The right side where ``node`` (an assignment or a declaration's initializer) writes
    ``name`` (``Block.member``: a member of an interface block, through its instance or not)."""
    if node.type == "assignment_expression":
        lhs, rhs = node.child_by_field_name("left"), node.child_by_field_name("right")
    elif node.type == "init_declarator":
        lhs, rhs = node.child_by_field_name("declarator"), node.child_by_field_name("value")
    else:
        return None
    if lhs is None or rhs is None:
        return None
    root, _ = _target(data, lhs)
    block, _, member = name.rpartition(".")
    if not block:
        return rhs if root == name else None
    return rhs if root == member or member in _field_names(data, lhs) else None


def _statement(node: Node) -> Node:
    """The statement holding ``node``: an expression statement or a declaration in a function."""
    n = node
    while n.parent is not None and n.type not in ("expression_statement", "declaration"):
        n = n.parent
    return n


def _in_function(node: Node) -> bool:
    n = node.parent
    while n is not None:
        if n.type == "compound_statement":
            return True
        n = n.parent
    return False


def _last_write(tree, data: bytes, name: str, before: int | None = None) -> tuple[Node, Node] | None:
    """(statement, right side) of the last write of ``name`` in the text (before byte ``before``)."""
    found = None
    for n in _walk(tree.root_node):
        if before is not None and n.start_byte >= before:
            continue
        rhs = _writes(data, n, name)
        if rhs is not None and _in_function(n):
            found = (_statement(n), rhs)
    return found


def writer_of(source: ShaderSource | None, name: str) -> Span | None:
    """The statement that last writes output ``name`` (``gl_Position``, ``vNormal``,
    ``Block.member``) in the text, or None where no statement does (or the source is absent)."""
    if source is None or not name:
        return None
    data = source.text.encode("utf-8")
    found = _last_write(_parse(source.text), data, name)
    return None if found is None else _span(source, data, found[0])


def reader_of(source: ShaderSource | None, name: str) -> Span | None:
    """The first statement in a function that reads ``name`` (a uniform, an input), or None."""
    if source is None or not name:
        return None
    data = source.text.encode("utf-8")
    short = name.rpartition(".")[2]
    for n in _walk(_parse(source.text).root_node):
        if n.type == "identifier" and _text(data, n) == short and _in_function(n):
            parent = n.parent
            if parent is not None and parent.type in ("init_declarator", "declaration") and parent.children[0] == n:
                continue
            return _span(source, data, _statement(n))
    return None


def colour_outputs(source: ShaderSource) -> list[str]:
    """The fragment shader's colour outputs: its ``out`` variables as the front end reads them
    (``#define VARYING out`` included), else ``gl_FragColor`` / ``gl_FragData``."""
    names = [v.name for v in parse(source, "fragment").outputs if not v.block]
    return names or ["gl_FragColor", "gl_FragData"]


def colour_writer(source: ShaderSource | None) -> Span | None:
    """The statement that last writes the fragment shader's colour."""
    if source is None:
        return None
    spans = [s for s in (writer_of(source, n) for n in colour_outputs(source)) if s is not None]
    return max(spans, key=lambda s: s.line) if spans else None


# ------------------------------------------------------------------ sub-expressions of a writer
_LEAVES = ("number_literal", "true", "false")
_DEPTH = 6  # locals followed back at most this far


def _declared_matrices(data: bytes, tree) -> set[str]:
    out = set()
    for n in _walk(tree.root_node):
        if n.type == "declaration":
            kind = next((c for c in n.children if c.type in ("type_identifier", "primitive_type")), None)
            if kind is not None and _text(data, kind).startswith(("mat", "dmat")):
                for c in _walk(n):
                    if (
                        c.type == "identifier"
                        and c.parent is not None
                        and c.parent.type in ("declaration", "init_declarator")
                    ):
                        out.add(_text(data, c))
    return out


def _locals(data: bytes, tree) -> set[str]:
    out = set()
    for n in _walk(tree.root_node):
        if n.type == "init_declarator" and _in_function(n):
            d = n.child_by_field_name("declarator")
            if d is not None:
                out.add(_text(data, d))
    return out


def _chain(data: bytes, node: Node) -> list[Node]:
    """The operands of a chain of ``*`` (left-associated as parsed)."""
    if node.type == "binary_expression" and _text(data, node.child_by_field_name("operator")) == "*":
        return _chain(data, node.child_by_field_name("left")) + _chain(data, node.child_by_field_name("right"))
    if node.type == "parenthesized_expression" and node.named_child_count == 1:
        inner = node.named_children[0]
        if inner.type == "binary_expression" and _text(data, inner.child_by_field_name("operator")) == "*":
            return _chain(data, inner)
    return [node]


def expression_tree(source: ShaderSource, name: str) -> Expr | None:
    """The right side of the statement that writes ``name``, as a tree of sub-expressions: a
    chain ``A * B * v`` as ``A * (B * v)`` (the vector's path through the matrices, as a TA
    reads it), a local followed back to the statement that sets it. None where nothing writes it."""
    data = source.text.encode("utf-8")
    tree = _parse(source.text)
    found = _last_write(tree, data, name)
    if found is None:
        return None
    matrices, local = _declared_matrices(data, tree), _locals(data, tree)

    def is_matrix(node: Node) -> bool:
        """A matrix by its declaration or its making: ``M``, ``mat3(M)``, ``transpose(inverse(M))``."""
        if node.type == "parenthesized_expression" and node.named_child_count == 1:
            return is_matrix(node.named_children[0])
        if node.type == "identifier":
            return _text(data, node) in matrices
        if node.type == "call_expression":
            fn = _text(data, node.child_by_field_name("function") or node.children[0])
            args = node.child_by_field_name("arguments")
            first = args.named_children[0] if args is not None and args.named_child_count else None
            return fn.startswith(("mat", "dmat")) or (
                fn in ("transpose", "inverse") and first is not None and is_matrix(first)
            )
        if node.type == "binary_expression" and _text(data, node.child_by_field_name("operator")) == "*":
            return is_matrix(node.child_by_field_name("left")) and is_matrix(node.child_by_field_name("right"))
        return False

    def build(node: Node, anchor: int, depth: int) -> Expr | None:
        if node.type in _LEAVES or node.type == "comment":
            return None
        if node.type == "parenthesized_expression" and node.named_child_count == 1:
            return build(node.named_children[0], anchor, depth)
        text = _text(data, node)
        expr = Expr(text, anchor)
        if node.type == "identifier":
            if text in local and depth < _DEPTH:
                back = _last_write(tree, data, text, anchor)
                if back is not None:
                    child = build(back[1], back[0].start_byte, depth + 1)
                    if child is not None:
                        child.span = _span(source, data, back[0])
                        expr.children.append(child)
            return expr
        ops = _chain(data, node)
        if len(ops) > 2 and not is_matrix(ops[-1]):
            # A * B * v read as A * (B * v): each suffix a sub-expression of its own
            left, right = build(ops[0], anchor, depth), _suffix(ops[1:], anchor, depth)
            expr.children = [c for c in (left, right) if c is not None]
            if is_matrix(ops[0]):
                expr.matrix_operand = _text(data, ops[0])
            return expr
        for c in node.named_children:
            if c.type in ("argument_list",):
                for a in c.named_children:
                    sub = build(a, anchor, depth)
                    if sub is not None:
                        expr.children.append(sub)
            elif (
                c.type not in ("identifier", "field_identifier", "primitive_type", "type_identifier")
                or node.type == "binary_expression"
            ):
                sub = build(c, anchor, depth)
                if sub is not None:
                    expr.children.append(sub)
        if node.type == "binary_expression" and len(ops) == 2 and is_matrix(ops[0]):
            expr.matrix_operand = _text(data, ops[0])
        return expr

    def _suffix(ops: list[Node], anchor: int, depth: int) -> Expr | None:
        if len(ops) == 1:
            return build(ops[0], anchor, depth)
        e = Expr(" * ".join(_text(data, o) for o in ops), anchor)
        e.children = [c for c in (build(ops[0], anchor, depth), _suffix(ops[1:], anchor, depth)) if c is not None]
        if is_matrix(ops[0]):
            e.matrix_operand = _text(data, ops[0])
        return e

    root = build(found[1], found[0].start_byte, 0)
    if root is not None:
        root.span = _span(source, data, found[0])
    return root


def inserted_before(source: ShaderSource, inserts: list[tuple[int, str]], header: str) -> str:
    """``source.text`` with each ``(byte offset, text)`` inserted there and ``header`` before the
    function that holds the first of them (declarations must precede their use)."""
    data = source.text.encode("utf-8")
    tree = _parse(source.text)
    first = min(o for o, _ in inserts)
    top = next((n for n in tree.root_node.children if n.start_byte <= first < n.end_byte), None)
    at = top.start_byte if top is not None else 0
    pieces = sorted([*inserts, (at, header)], key=lambda p: p[0], reverse=True)
    out = data
    for offset, text in pieces:
        out = out[:offset] + text.encode("utf-8") + out[offset:]
    return out.decode("utf-8", "replace")


def uses_legacy_io(source: ShaderSource) -> bool:
    """A shader that hands on with ``varying`` (GLSL 1.10/1.20, ES 1.00): extra outputs are ``varying``."""
    data = source.text.encode("utf-8")
    return any(
        _text(data, n) in ("varying", "attribute") for n in _walk(_parse(source.text).root_node) if not n.children
    )


def colour_overwritten(source: ShaderSource | None) -> bool:
    """Whether the last write of the colour is a plain ``=`` of the whole output that does not
    read it, after another write of it: what came before is thrown away (``color = vec4(0.3);``
    after the shading)."""
    if source is None:
        return False
    data, tree = source.text.encode("utf-8"), _parse(source.text)
    for name in colour_outputs(source):
        writes = [n for n in _walk(tree.root_node) if _writes(data, n, name) is not None and _in_function(n)]
        if not writes:
            continue
        last = writes[-1]
        lhs, rhs = last.child_by_field_name("left"), last.child_by_field_name("right")
        if len(writes) < 2 or last.type != "assignment_expression" or lhs is None or rhs is None:
            return False
        operator = data[lhs.end_byte : rhs.start_byte].decode("utf-8", "replace").strip()
        reads = any(n.type == "identifier" and _text(data, n) == name for n in _walk(rhs))
        return operator == "=" and lhs.type == "identifier" and not reads
    return False


# ------------------------------------------------------------------ the colour as a sum of terms
MAX_SUMMANDS = 4  # a colour split into more top-level summands is not split (one probe render each)


@dataclass(frozen=True)
class ColourSum:
    """The sum the colour output is, read back through the locals that carry it: ``tmp = a + b
    + c`` behind ``fragColor = tmp``. ``start``/``end``: the sum's bytes in the student's text."""

    span: Span  # the statement the sum is in
    start: int
    end: int
    summands: tuple[str, ...]  # each as the student wrote it ("- b" written as "-(b)")
    gl_type: str  # the type of what the sum is assigned to (vec4, vec3, float)
    calls: tuple[frozenset[str], ...] = ()  # the functions each summand calls, its locals followed back


def _unparen(node: Node) -> Node:
    while node.type == "parenthesized_expression" and node.named_child_count == 1:
        node = node.named_children[0]
    return node


def _summands(data: bytes, node: Node) -> list[tuple[str, Node]]:
    """The top-level summands of ``a + b - c`` (left-associated as parsed)."""
    node = _unparen(node)
    op = node.child_by_field_name("operator")
    if node.type == "binary_expression" and op is not None and _text(data, op) in ("+", "-"):
        left, right = node.child_by_field_name("left"), node.child_by_field_name("right")
        r = _text(data, right)
        return _summands(data, left) + [(r if _text(data, op) == "+" else f"-({r})", right)]
    return [(_text(data, node), node)]


def _calls(data: bytes, tree, node: Node, before: int, local: set[str], depth: int = 0) -> set[str]:
    """The functions ``node`` calls, the locals it reads followed back to what sets them."""
    out: set[str] = set()
    for n in _walk(node):
        if n.type == "call_expression":
            out.add(_text(data, n.child_by_field_name("function") or n.children[0]))
        elif n.type == "identifier" and _text(data, n) in local and depth < _DEPTH:
            for m in _walk(tree.root_node):  # every write of the local before the use
                if m.start_byte < before and _in_function(m) and (rhs := _writes(data, m, _text(data, n))) is not None:
                    out |= _calls(data, tree, rhs, m.start_byte, local, depth + 1)
    return out


def _carried(data: bytes, node: Node) -> Node:
    """The local a vector constructor hands on with constants beside it (``vec4(colour, 1.0)``:
    ``colour``), else ``node``."""
    if node.type != "call_expression":
        return node
    fn = _text(data, node.child_by_field_name("function") or node.children[0])
    args = node.child_by_field_name("arguments")
    if not fn.startswith("vec") or args is None:
        return node
    named = [_unparen(a) for a in args.named_children if a.type != "comment"]
    variables = [a for a in named if a.type not in _LEAVES]
    return variables[0] if len(variables) == 1 and variables[0].type == "identifier" else node


def _declared_type(data: bytes, tree, name: str, before: int) -> str:
    """The type ``name`` is declared with (the last declaration before byte ``before``), or ""."""
    found = ""
    for n in _walk(tree.root_node):
        if n.type != "declaration" or n.start_byte >= before:
            continue
        kind = next((c for c in n.children if c.type in ("type_identifier", "primitive_type")), None)
        names = [c for c in n.children if c.type == "identifier"]
        names += [c.child_by_field_name("declarator") for c in n.children if c.type == "init_declarator"]
        if kind is not None and any(c is not None and _text(data, c) == name for c in names):
            found = _text(data, kind)
    return found


def colour_sum(source: ShaderSource | None) -> ColourSum | None:
    """The colour as a sum of 2 to MAX_SUMMANDS terms, found by following the last write of the
    colour back through plain locals (``fragColor = tmp;`` -> ``vec4 tmp = a + b + c;``); None
    where the colour is not such a sum (or is written through a swizzle or ``+=``)."""
    if source is None:
        return None
    data, tree = source.text.encode("utf-8"), _parse(source.text)
    writes = [(w, n) for n in colour_outputs(source) if (w := _last_write(tree, data, n)) is not None]
    if not writes:
        return None
    (stmt, rhs), name = max(writes, key=lambda p: p[0][0].start_byte)
    local = _locals(data, tree)
    for _ in range(_DEPTH):
        node = _carried(data, _unparen(rhs))
        if node.type != "identifier" or _text(data, node) not in local:
            break
        back = _last_write(tree, data, _text(data, node), stmt.start_byte)
        if back is None:
            return None
        (stmt, rhs), name = back, _text(data, node)
    parent = rhs.parent
    if parent is not None and parent.type == "assignment_expression":
        lhs = parent.child_by_field_name("left")
        operator = data[lhs.end_byte : rhs.start_byte].decode("utf-8", "replace").strip() if lhs is not None else ""
        if lhs is None or lhs.type != "identifier" or operator != "=":
            return None  # a swizzle, a member or a compound assignment: the sum is not the whole value
    parts = _summands(data, rhs)
    gl_type = _declared_type(data, tree, name, stmt.end_byte)
    if not 2 <= len(parts) <= MAX_SUMMANDS or not gl_type:
        return None
    node = _unparen(rhs)
    calls = tuple(frozenset(_calls(data, tree, n, stmt.start_byte, local)) for _, n in parts)
    return ColourSum(
        _span(source, data, stmt), node.start_byte, node.end_byte, tuple(t for t, _ in parts), gl_type, calls
    )


def with_one_summand(source: ShaderSource, found: ColourSum, selector: str) -> str:
    """``source.text`` with the sum replaced by the summand the int uniform ``selector`` picks
    (0, 1, ...), each converted to the sum's type: one program renders every summand alone."""
    data = source.text.encode("utf-8")
    tree = _parse(source.text)
    pick = (
        " : ".join(f"{selector} == {k} ? {found.gl_type}({s})" for k, s in enumerate(found.summands[:-1]))
        + f" : {found.gl_type}({found.summands[-1]})"
    )
    top = next((n for n in tree.root_node.children if n.start_byte <= found.start < n.end_byte), None)
    at = top.start_byte if top is not None else 0
    header = f"\nuniform int {selector};\n".encode()
    out = data[:at] + header + data[at : found.start] + f"({pick})".encode() + data[found.end :]
    return out.decode("utf-8", "replace")
