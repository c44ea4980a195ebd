"""C++ source read by a real lexer (tree-sitter-cpp) for the string literals, raw strings and
comments where course frameworks keep shaders, with the standard's rules where tree-sitter-cpp
departs from them.

What the compiler reads, and so what is read here:

* raw strings ``R"d(...)d"`` (prefixes ``u8``/``u``/``U``/``L``) whose delimiter ``d`` is up to 16
  characters of the basic character set but space, ``(``, ``)``, ``\\`` and controls (``""`` is
  legal: ``R\"\"\"(...)\"\"\"``); an illegal delimiter is not a raw string, an unclosed raw string
  runs to the end of the file (as the compiler reads it: the file does not compile);
* ordinary literals (the same prefixes) with their escapes decoded (``\\n``, octal, hex,
  ``\\u``/``\\U``) and line splices removed; trigraphs are not replaced (C++17 removed them, MSVC
  never applied them by default);
* adjacent literals, raw and ordinary mixed, with only spaces, comments and line splices between
  them, concatenated into one string;
* line splices (backslash-newline) removed before lexing (translation phase 2: ``R\\`` newline
  ``"(`` is a raw string) but kept inside raw strings, which revert them (a splice in a delimiter
  makes it illegal); every offset and line is the file's own, before splicing;
* conditional groups: literals under ``#if 0``, ``#if 1 ... #else``, ``#ifdef``/``#ifndef`` of a
  macro the file itself defines or undefines before, are kept or dropped as the compiler would;
  literals in a branch that depends on macros the file does not decide (the build's ``-D``, another
  header) keep their :class:`Guard` s, for discovery to rank them below unconditional ones;
* literals in ``#define`` bodies (``#define VS R"(...)"``); stringizing macros (``#define S(x) #x``)
  are not expanded (the harness runs no preprocessor) but named in a note.

tree-sitter-cpp 0.23 departs from the standard in four places, corrected here (the parse restarts
after a raw string read by the standard): it refuses a delimiter of exactly 16 characters, accepts
``)`` and non-basic characters in one, ends a ``#define`` body at its line even inside a raw
string, and reads an unclosed ``/*`` as code. Its GLR parser is super-linear on some inputs (1 MB
of ``a<`` took 17 s), so each parse runs under a budget of parser steps.
"""

from __future__ import annotations

import bisect
import dataclasses
import re
from collections.abc import Iterator
from dataclasses import dataclass, field

import tree_sitter_cpp
from tree_sitter import Language, Node, Parser

_LANGUAGE = Language(tree_sitter_cpp.language())
_RAW_PREFIXES = frozenset({'R"', 'LR"', 'uR"', 'UR"', 'u8R"'})
# nodes whose children the walk does not visit (a raw string's are read by _raw)
_LEAVES = frozenset(
    {"comment", "string_literal", "raw_string_literal", "char_literal", "system_lib_string", "preproc_arg"}
)

# the basic character set's graphic characters but ( ) \ (C++11 [lex.string]: d-char)
D_CHARS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_{}[]#<>%:;.?*+-/^&|~!=,\"'")
MAX_DELIMITER = 16
# the standard's reading after R": up to the first ( on the line (17 characters: one too many is
# named as such); an illegal delimiter is then named in a note
_RAW_OPEN = re.compile(r'(?:u8|u|U|L)?R"([^(\n]{0,17})\(')
_RAW_DELIM = re.compile(r"([^(\n]{0,17})\(")

# Parser steps (progress callbacks, one per about 100 parser operations) one file may take: the
# course framework's 1.19 MB of C++ took 7,062 (5.9 per kB), 4 MiB of raw-string shaders 1,434;
# so 25,000 reads a real 4 MiB file (the read cap) whole. The costliest steps measured were 170 us
# (1 MB of ``a<``), so a hostile file stops after about 4 s (that one: 2.5 s).
FILE_STEPS = 25_000
# Steps for all C++ files of one hand-in: four hostile files' worth (about 17 s at most).
HANDIN_STEPS = 100_000
# Restarts after a raw string tree-sitter misread, per file (each re-reads the rest of the file).
MAX_RESTARTS = 16


_ESCAPE = re.compile(r"\\(?:([0-7]{1,3})|x([0-9A-Fa-f]+)|u([0-9A-Fa-f]{4})|U([0-9A-Fa-f]{8})|(\n)|(.))", re.DOTALL)


_SIMPLE_ESCAPES = {"n": "\n", "t": "\t", "r": "\r", "a": "\a", "b": "\b", "f": "\f", "v": "\v"}


def unescape(body: str) -> str:
    """A C string literal's characters (escapes decoded; a backslash-newline joins lines)."""

    def one(m: re.Match) -> str:
        octal, hexa, u4, u8, newline, other = m.groups()
        if newline:
            return ""
        if octal or hexa or u4 or u8:
            code = int(octal, 8) if octal else int(hexa or u4 or u8, 16)
            return chr(code) if code <= 0x10FFFF and not 0xD800 <= code <= 0xDFFF else "\ufffd"
        return _SIMPLE_ESCAPES.get(other, other)

    return _ESCAPE.sub(one, body)


@dataclass
class Budget:
    """Parser steps left for one hand-in's C++ files (shared by every file read with it)."""

    left: int = HANDIN_STEPS


@dataclass(frozen=True)
class Guard:
    """A condition a literal is compiled under that the file does not decide: ``expr`` (see
    :func:`evaluate`) must be nonzero (``want``) or zero (not ``want``, an earlier branch)."""

    line: int  # the directive's line
    directive: str  # as written, for notes: ``#ifdef OLD``
    expr: tuple
    want: bool


@dataclass(frozen=True)
class Literal:
    kind: str  # "raw", "string" or "comment"
    start: int  # offsets into the text, characters
    end: int
    body: str  # raw: its characters; string: as written between the quotes (escapes not decoded)
    at: int  # where the body starts
    group: int = 0  # literals of one #define body share a group; the file's own code is group 0
    guards: tuple[Guard, ...] = ()  # conditions the file does not decide (innermost last)


@dataclass
class CppText:
    """What the lexer read in one file: its literals in order, and notes for the user."""

    literals: list[Literal] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    stringizing: list[tuple[str, int]] = field(default_factory=list)  # (macro, line) of #define S(x) #x
    complete: bool = True  # False where the budget ran out before the end
    defines: set[str] = field(default_factory=set)  # macros #defined outside dead groups


class _Offsets:
    """Character offsets of the UTF-8 byte offsets tree-sitter gives (one bisect each; identity
    for ASCII text)."""

    def __init__(self, text: str):
        self.starts: list[int] = []  # byte offset of each non-ASCII character
        self.extra: list[int] = []  # bytes beyond one, up to and including that character
        if not text.isascii():
            extra = 0
            for m in re.finditer(r"[^\x00-\x7f]", text):
                self.starts.append(m.start() + extra)
                extra += len(m.group().encode("utf-8", "surrogatepass")) - 1
                self.extra.append(extra)

    def char(self, b: int) -> int:
        i = bisect.bisect_left(self.starts, b) - 1
        return b - (self.extra[i] if i >= 0 else 0)

    def byte(self, c: int) -> int:
        """The byte offset of character ``c`` (for slicing the source where tree-sitter restarts)."""
        lo, hi = 0, len(self.starts)
        while lo < hi:  # the first non-ASCII character at or after c
            mid = (lo + hi) // 2
            if self.char(self.starts[mid]) < c:
                lo = mid + 1
            else:
                hi = mid
        return c + (self.extra[lo - 1] if lo else 0)


class _Splices:
    """Translation phase 2: the text with every backslash-newline removed (``clean``), and the
    offsets of ``clean`` mapped back to the text (one bisect each; identity without splices)."""

    def __init__(self, text: str):
        self.at = [m.start() for m in re.finditer(r"\\\n", text)]  # in the text
        self.clean_at = [o - 2 * k for k, o in enumerate(self.at)]  # where each was, in clean
        self.clean = text.replace("\\\n", "") if self.at else text

    def orig(self, c: int) -> int:
        """The text's offset of clean character ``c``."""
        return c + 2 * bisect.bisect_right(self.clean_at, c) if self.at else c

    def orig_end(self, c: int) -> int:
        """The text's offset just after clean character ``c - 1`` (an exclusive end)."""
        return self.orig(c - 1) + 1 if self.at and c > 0 else c

    def clean_of(self, o: int) -> int:
        """The clean offset of the text's offset ``o`` (not inside a splice)."""
        return o - 2 * bisect.bisect_left(self.at, o) if self.at else o


class LineCounter:
    """The line of each of a series of increasing offsets into a text, counted on from the last
    (a line count from the start for each would be quadratic in a file of many literals)."""

    def __init__(self, text: str):
        self.text, self.pos, self.line = text, 0, 1

    def __call__(self, offset: int) -> int:
        if offset < self.pos:
            self.pos, self.line = 0, 1
        self.line += self.text.count("\n", self.pos, offset)
        self.pos = offset
        return self.line


class _OutOfSteps(Exception):
    pass


def _parse(parser: Parser, data: bytes, budget: Budget, file_left: list[int]):
    """tree-sitter's tree of ``data``, or None where the steps ran out (the callback is only
    honoured with a reading function, not with bytes)."""

    def progress(*_):
        file_left[0] -= 1
        budget.left -= 1
        return file_left[0] < 0 or budget.left < 0

    try:
        return parser.parse(lambda off, _pt: data[off : off + 65536], progress_callback=progress)
    except ValueError:  # "Parsing failed": halted by the callback
        parser.reset()  # else the next parse resumes this one
        return None


class _Reader:
    def __init__(self, source: str, budget: Budget):
        self.source = source  # the file's text; literals' offsets are into it
        self.sp = _Splices(source)
        self.text = text = self.sp.clean  # what tree-sitter reads: splices removed
        self.data = text.encode("utf-8", "surrogatepass")
        self.offsets = _Offsets(text)
        self.budget = budget
        self.file_left = [FILE_STEPS]
        self.parser = Parser(_LANGUAGE)
        self.out = CppText()
        self.lines = LineCounter(source)
        self.groups = 0

    # -- helpers
    def c(self, b: int) -> int:
        return self.offsets.char(b)

    def line(self, c: int) -> int:
        return self.lines(self.sp.orig(c))

    def note(self, c: int, what: str) -> None:
        self.out.notes.append(f"line {self.line(c)}: {what}")

    # -- the file, from ``start`` (characters) to its end, restarting after misread raw strings
    def read(self) -> CppText:
        start, restarts = 0, 0
        while start is not None:
            base = self.offsets.byte(start) if start else 0
            tree = _parse(self.parser, self.data[base:], self.budget, self.file_left)
            if tree is None:
                self.out.complete = False
                self.note(
                    start, "reading it as C++ took more than the lexer's budget of steps; the rest of it is not read"
                )
                return self.out
            start = self._walk(tree.root_node, base, 0)
            if start is not None:
                restarts += 1
                if restarts > MAX_RESTARTS:
                    self.out.complete = False
                    self.note(
                        start,
                        f"more than {MAX_RESTARTS} raw strings the lexer had to re-read; the rest is not read as C++",
                    )
                    return self.out
        return self.out

    def _walk(self, root: Node, base: int, group: int) -> int | None:
        """Literals under ``root`` (bytes at ``base`` in the file) in order; returns the offset to
        restart at where tree-sitter misread a raw string (None: read to the end). A cursor walk,
        linear in the tree: a query took 5.5 s on 100,000 nested parentheses (quadratic in depth)."""
        cur = root.walk()
        while True:
            node = cur.node
            t = node.type
            restart, leaf = None, t in _LEAVES
            if t == "comment":
                s = self.sp.orig(self.c(base + node.start_byte))
                e = self.sp.orig_end(self.c(base + node.end_byte))
                self.out.literals.append(Literal("comment", s, e, "", s, group))
            elif t == "string_literal":
                self._string(node, base, group)
            elif t == "raw_string_literal":
                restart = self._raw(node, base, group)
            elif t in _RAW_PREFIXES:
                # a raw prefix outside a raw string: tree-sitter did not read the raw string that starts
                # here (a 16-character delimiter, an unclosed one, one in a #define over lines)
                restart = self._raw_by_standard(self.c(base + node.start_byte), group)
            elif t == "/":
                restart = self._unclosed_comment(self.c(base + node.start_byte), group)
            elif t == "preproc_function_def":
                self._stringizing(node, base)
            elif t == "preproc_arg":
                restart = self._define_body(node, base)
            if restart is not None:
                return restart
            if not leaf and cur.goto_first_child():
                continue
            while not cur.goto_next_sibling():
                if not cur.goto_parent():
                    return None

    def _unclosed_comment(self, s: int, group: int) -> int | None:
        """A ``/`` token where the text says ``/*``: tree-sitter found no ``*/``; the comment runs to the end."""
        if not self.text.startswith("/*", s):
            return None
        s0 = self.sp.orig(s)
        self.out.literals.append(Literal("comment", s0, len(self.source), "", s0, group))
        self.note(s, "the comment /* is never closed by */ (the compiler rejects the file)")
        self.out.complete = False
        return len(self.text)

    def _string(self, node: Node, base: int, group: int) -> None:
        kids = node.children
        if len(kids) < 2 or kids[-1].type != '"' or kids[-1].is_missing:
            return  # unterminated (ill-formed): no literal
        o = self.sp
        s, e = o.orig(self.c(base + node.start_byte)), o.orig_end(self.c(base + node.end_byte))
        b0, b1 = o.orig(self.c(base + kids[0].end_byte)), o.orig(self.c(base + kids[-1].start_byte))
        self.out.literals.append(Literal("string", s, e, self.source[b0:b1], b0, group))  # splices in it kept

    def _raw(self, node: Node, base: int, group: int) -> int | None:
        kids = node.children
        s = self.c(base + node.start_byte)
        opened = next((k for k in kids if k.type == "("), None)
        closed = next((k for k in kids if k.type == ")"), None)
        if opened is None or closed is None or kids[-1].type != '"' or kids[-1].is_missing:
            return self._raw_by_standard(s, group)
        quote, end = self.c(base + kids[0].end_byte) - 1, self.c(base + node.end_byte)
        if self.sp.orig_end(end) - self.sp.orig(quote) != end - quote:
            return self._raw_by_standard(s, group)  # a splice inside: the raw string keeps it, read it so
        delim = self.text[self.c(base + kids[0].end_byte) : self.c(base + opened.start_byte)]
        if not _legal(delim):
            self.note(
                s,
                f"the raw string delimiter {delim!r} is not allowed in C++ ({_why(delim)}); "
                "the compiler rejects it, and it is not read as a shader",
            )
            return None
        b0, b1 = self.c(base + opened.end_byte), self.c(base + closed.start_byte)
        o = self.sp
        self.out.literals.append(Literal("raw", o.orig(s), o.orig_end(end), self.text[b0:b1], o.orig(b0), group))
        return None

    def _raw_by_standard(self, s: int, group: int) -> int | None:
        """The raw string at character ``s`` as the standard reads it; where it is one, the offset
        after it (tree-sitter then restarts there)."""
        m = _RAW_OPEN.match(self.text, s)
        if m is None:
            return None  # R" followed by no ( on the line: not a raw string; tree-sitter went on reading
        # from its opening quote on, a raw string is read in the text as written (splices kept)
        quote = self.sp.orig(m.start(1) - 1)
        m = _RAW_DELIM.match(self.source, quote + 1)
        if m is None:
            self.note(
                s,
                "the raw string delimiter holds a line splice (a backslash and a newline are kept inside a "
                "raw string, and neither is allowed in a delimiter); the compiler rejects it",
            )
            return None
        delim = m.group(1)
        if not _legal(delim):
            self.note(
                s, f"the raw string delimiter {delim!r} is not allowed in C++ ({_why(delim)}); the compiler rejects it"
            )
            return None if len(delim) <= MAX_DELIMITER else self._after_line(s)
        close = self.source.find(")" + delim + '"', m.end())
        if close < 0:
            self.out.complete = False
            self.note(
                s,
                f'the raw string R"{delim}( is never closed by ){delim}" (the compiler rejects the file); '
                "the rest of the file is inside it",
            )
            return len(self.text)  # nothing after it is code
        end = close + len(delim) + 2
        self.out.literals.append(Literal("raw", self.sp.orig(s), end, self.source[m.end() : close], m.end(), group))
        return self.sp.clean_of(end)

    def _after_line(self, s: int) -> int | None:
        end = self.text.find("\n", s)
        return None if end < 0 else end + 1

    def _define_body(self, node: Node, base: int) -> int | None:
        """A #define body's literals: tree-sitter keeps the body as text, so it is read again."""
        b0, b1 = base + node.start_byte, base + node.end_byte
        if b'"' not in self.data[b0:b1]:
            return None
        self.groups += 1
        tree = _parse(self.parser, self.data[b0:b1], self.budget, self.file_left)
        return None if tree is None else self._walk(tree.root_node, b0, self.groups)

    def _stringizing(self, node: Node, base: int) -> None:
        name = node.child_by_field_name("name")
        params = node.child_by_field_name("parameters")
        value = node.child_by_field_name("value")
        if name is None or params is None or value is None:
            return
        names = {
            self.data[base + p.start_byte : base + p.end_byte].decode("utf-8", "replace")
            for p in params.children
            if p.type == "identifier"
        }
        if "..." in self.data[base + params.start_byte : base + params.end_byte].decode("utf-8", "replace"):
            names.add("__VA_ARGS__")
        body = self.data[base + value.start_byte : base + value.end_byte].decode("utf-8", "replace")
        if any(re.search(r"(?<!#)#\s*" + re.escape(n) + r"\b", body) for n in names):
            macro = self.data[base + name.start_byte : base + name.end_byte].decode("utf-8", "replace")
            self.out.stringizing.append((macro, self.line(self.c(base + node.start_byte))))


def _legal(delim: str) -> bool:
    return len(delim) <= MAX_DELIMITER and all(ch in D_CHARS for ch in delim)


def _why(delim: str) -> str:
    if len(delim) > MAX_DELIMITER:
        return f"{len(delim)} characters, at most {MAX_DELIMITER}"
    bad = next(ch for ch in delim if ch not in D_CHARS)
    return f"it holds {bad!r}"


def read(text: str, budget: Budget | None = None) -> CppText:
    """Everything the lexer finds in ``text`` (a whole C++ file): literals outside dead
    conditional groups, in order."""
    reader = _Reader(text, budget or Budget())
    out = reader.read()
    out.literals.sort(key=lambda lit: lit.start)  # a #define body's literals come in order already; restarts too
    if "#" in reader.text:
        out.literals = _Conditionals(reader, out).apply(out.literals)
    return out


# ---------------------------------------------------------------- conditional groups

_DIRECTIVE = re.compile(r"^[ \t]*+#[ \t]*+([a-z]++)\b([^\n]*+)", re.M)
_LINE_COMMENT = re.compile(r"/\*.*?\*/|/\*.*|//.*")
_TOKEN = re.compile(r"\s*+(0[xX][0-9a-fA-F]++|\d++|[A-Za-z_]\w*+|&&|\|\||==|!=|<=|>=|<<|>>|\S)")
_BINARY = {"||": 1, "&&": 2, "|": 3, "^": 4, "&": 5, "==": 6, "!=": 6, "<": 7, ">": 7, "<=": 7, ">=": 7}
_BINARY |= {"<<": 8, ">>": 8, "+": 9, "-": 9, "*": 10, "/": 10, "%": 10}
UNKNOWN = ("unk",)
MAX_GUARDS = 8  # conditions kept per literal (nesting beyond is ranked as undecidable all the same)
MAX_EXPR_TOKENS = 200


class _Unparsable(Exception):
    pass


def _expr(text: str, macros: dict[str, tuple]) -> tuple:
    """An ``#if`` expression as a tree, with what the file decides at this point put in: ``defined X``
    and ``X`` of macros it defined or undefined before, ``true``/``false``, integers. Left open:
    ``("def", X)`` and ``("val", X)`` of a macro the file does not decide; anything the harness
    cannot evaluate (function-like macros, ``__has_include``, ``?:``, characters) is UNKNOWN."""
    toks = [m.group(1) for m in _TOKEN.finditer(text)]
    if not toks or len(toks) > MAX_EXPR_TOKENS:
        return UNKNOWN
    pos = 0

    def peek() -> str | None:
        return toks[pos] if pos < len(toks) else None

    def take() -> str:
        nonlocal pos
        if pos >= len(toks):
            raise _Unparsable
        pos += 1
        return toks[pos - 1]

    def name_state(name: str, want_value: bool) -> tuple:
        st = macros.get(name)
        if st is None or st[0] == "free":
            return ("val", name) if want_value else ("def", name)
        if st[0] == "undef":
            return ("int", 0)
        return (("int", st[1]) if st[1] is not None else UNKNOWN) if want_value else ("int", 1)

    def primary() -> tuple:
        t = take()
        if t in ("!", "-", "+", "~"):
            return (t, primary())
        if t == "(":
            e = binary(1)
            if take() != ")":
                raise _Unparsable
            return e
        if t[0].isdigit():
            return ("int", int(t, 16) if t[:2] in ("0x", "0X") else int(t, 8) if t[0] == "0" else int(t))
        if t == "defined":
            paren = peek() == "("
            if paren:
                take()
            name = take()
            if not (name[0].isalpha() or name[0] == "_") or (paren and take() != ")"):
                raise _Unparsable
            return name_state(name, False)
        if t in ("true", "false"):
            return ("int", int(t == "true"))
        if t[0].isalpha() or t[0] == "_":
            if peek() == "(":
                raise _Unparsable  # a function-like macro or __has_include: not evaluated here
            return name_state(t, True)
        raise _Unparsable

    def binary(level: int) -> tuple:
        left = primary()
        while (op := peek()) in _BINARY and _BINARY[op] >= level:
            take()
            left = (op, left, binary(_BINARY[op] + 1))
        return left

    try:
        tree = binary(1)
    except (_Unparsable, ValueError):
        return UNKNOWN
    return tree if pos == len(toks) else UNKNOWN


def _arith(op: str, a: int, b: int) -> int | None:
    if op in ("/", "%") and b == 0:
        return None
    if op in ("<<", ">>") and not 0 <= b < 64:
        return None
    f = {
        "|": a | b, "^": a ^ b, "&": a & b, "==": a == b, "!=": a != b, "<": a < b, ">": a > b, "<=": a <= b,
        ">=": a >= b, "+": a + b, "-": a - b, "*": a * b,
    }  # fmt: skip
    if op in f:
        return int(f[op])
    if op == "/":
        return int(a / b)
    if op == "%":
        return a - b * int(a / b)
    return a << b if op == "<<" else a >> b


def evaluate(expr: tuple, defined: set[str] | frozenset[str] | None = None) -> int | None:
    """``expr``'s value; None where it depends on what is not known. With ``defined`` None only the
    file's own decisions count; with a set, each open macro is assumed defined iff named in it (and
    then of unknown value), as the hand-in's files suggest."""
    op = expr[0]
    if op == "int":
        return expr[1]
    if op == "def":
        return None if defined is None else int(expr[1] in defined)
    if op == "val":
        return None if defined is None or expr[1] in defined else 0
    if op == "unk":
        return None
    if len(expr) == 2:
        a = evaluate(expr[1], defined)
        return None if a is None else {"!": int(not a), "-": -a, "+": a, "~": ~a}[op]
    a, b = evaluate(expr[1], defined), evaluate(expr[2], defined)
    if op == "&&":
        return 0 if a == 0 or b == 0 else None if a is None or b is None else 1
    if op == "||":
        return 1 if a or b else None if a is None or b is None else 0
    if a is None or b is None or max(abs(a), abs(b)) > 2**64:
        return None
    return _arith(op, a, b)


@dataclass
class _Frame:
    """One ``#if`` group being read: what is outside it, and its branches so far."""

    outer_dead: bool
    outer: tuple[Guard, ...]
    taken: bool = False  # an earlier branch is certainly compiled: the rest are dead
    prior: list[Guard] = field(default_factory=list)  # earlier branches that may be compiled
    dead: bool = False
    guards: tuple[Guard, ...] = ()

    def branch(self, expr: tuple | None, line: int, directive: str) -> None:
        v = 1 if expr is None else evaluate(expr)
        self.dead = self.outer_dead or self.taken or v == 0
        if not self.dead:
            own = (Guard(line, directive, expr, True),) if v is None and expr is not None else ()
            self.guards = (self.outer + tuple(self.prior) + own)[:MAX_GUARDS]
        if v:
            self.taken = True
        elif v is None and expr is not None:
            self.prior.append(Guard(line, directive, expr, False))


class _Conditionals:
    """The file's conditional directives (outside literals and comments), applied to its literals."""

    def __init__(self, reader: _Reader, out: CppText):
        self.r, self.out = reader, out

    def _directives(self, literals: list[Literal]) -> Iterator[tuple[int, str, str, str]]:
        """(offset in the file, directive, its argument without comments, the line as written)."""
        starts = [lit.start for lit in literals]
        for m in _DIRECTIVE.finditer(self.r.text):
            word = m.group(1)
            if word not in ("if", "ifdef", "ifndef", "elif", "elifdef", "elifndef", "else", "endif", "define", "undef"):
                continue
            at = self.r.sp.orig(m.start(1))
            i = bisect.bisect_right(starts, at) - 1
            if i >= 0 and at < literals[i].end:
                continue  # a line of a raw string or a comment (GLSL's own #ifdef GL_ES, say)
            written = f"#{word} {' '.join(_LINE_COMMENT.sub(' ', m.group(2)).split())}".rstrip()
            yield at, word, _LINE_COMMENT.sub(" ", m.group(2)), written[:80]

    def apply(self, literals: list[Literal]) -> list[Literal]:
        frames: list[_Frame] = []
        macros: dict[str, tuple] = {}  # name: ("def", int value or None) / ("undef",) / ("free",)
        dead, guards = False, ()
        kept: list[Literal] = []
        events = self._directives(literals)
        nxt = next(events, None)
        lines = LineCounter(self.r.source)
        for lit in [*literals, None]:
            while nxt is not None and (lit is None or nxt[0] < lit.start):
                at, word, arg, written = nxt
                nxt = next(events, None)
                words = arg.split()
                name = words[0].split("(")[0] if words else ""
                if word in ("if", "ifdef", "ifndef"):
                    frames.append(_Frame(dead, guards))
                if word in ("ifdef", "ifndef", "elifdef", "elifndef") and frames:
                    e = _expr(f"defined {name}", macros) if name else UNKNOWN
                    expr = ("!", e) if word.endswith("ndef") else e
                    frames[-1].branch(expr, lines(at), written)
                elif word in ("if", "elif") and frames:
                    frames[-1].branch(_expr(arg, macros) if not frames[-1].outer_dead else UNKNOWN, lines(at), written)
                elif word == "else" and frames:
                    frames[-1].branch(None, lines(at), written)
                elif word == "endif" and frames:
                    frames.pop()
                elif word in ("define", "undef") and name and not dead:
                    if word == "define":
                        self.out.defines.add(name)
                        body = arg.strip()[len(name) :].strip() if "(" not in words[0] else ""
                        value = int(body) if body.isdigit() else None
                        macros[name] = ("free",) if guards else ("def", value)
                    else:
                        macros[name] = ("free",) if guards else ("undef",)
                if word not in ("define", "undef"):
                    dead, guards = (frames[-1].dead, frames[-1].guards) if frames else (False, ())
            if lit is None:
                break
            if not dead:
                kept.append(dataclasses.replace(lit, guards=guards) if guards else lit)
        return kept


def literals(text: str) -> Iterator[tuple[str, int, int, str, int]]:
    """The comments, raw strings and ordinary string literals of C++ source: (kind, start, end,
    body, where the body starts)."""
    for lit in read(text).literals:
        yield lit.kind, lit.start, lit.end, lit.body, lit.at


_SPLICE = re.compile(r"\\\n")


def _gap_is_blank(text: str, start: int, end: int) -> bool:
    return not _SPLICE.sub("", text[start:end]).strip()


def _pieces(lit: Literal, line_of: LineCounter) -> list[tuple[str, int]]:
    """A literal's characters as (text, C++ line) pieces, a new piece where the source line changes."""
    if lit.kind == "raw":
        first = line_of(lit.at)
        return [(part, first + k) for k, part in enumerate(lit.body.splitlines(keepends=True))] or [("", first)]
    first = line_of(lit.at)
    if "\n" not in lit.body:
        return [(unescape(lit.body), first)]
    # phase 2 first: every backslash-newline removed (an escape may span one: "\\<newline>n" is \n),
    # a new piece where a line ends; then escapes decoded, a piece never cut inside one
    text, breaks = [], []
    size = 0
    for part in re.split(r"(\\\n|\n)", lit.body):
        if part == "\\\n":
            breaks.append(size)  # a splice: the text goes on on the next line
        elif part == "\n":
            size += 1
            text.append(part)  # a newline inside an ordinary literal (ill-formed): kept
            breaks.append(size)
        else:
            size += len(part)
            text.append(part)
    spliced = "".join(text)
    escapes = [(m.start(), m.end()) for m in _ESCAPE.finditer(spliced)]
    out, prev = [], 0
    for k, b in enumerate(breaks):
        i = bisect.bisect_left(escapes, (b, b)) - 1
        if i >= 0 and escapes[i][0] < b < escapes[i][1]:
            b = escapes[i][1]  # inside an escape: the piece ends after it
        b = max(b, prev)
        out.append((spliced[prev:b], first + k))
        prev = b
    out.append((spliced[prev:], first + len(breaks)))
    return [(unescape(piece), n) for piece, n in out]


@dataclass
class Run:
    """Adjacent string literals that the compiler joins into one string."""

    pieces: list[tuple[str, int]]  # (decoded characters, C++ line), a new piece where the line changes
    raw_alone: bool  # one raw string and nothing else (its lines are consecutive)
    guards: tuple[Guard, ...] = ()  # the conditions its first literal is compiled under


def runs(text: str, literals: list[Literal]) -> list[Run]:
    """Runs of adjacent string literals, raw and ordinary, with only spaces, comments and line
    splices between them (within one #define body, or in the file's own code)."""
    out: list[Run] = []
    current: Run | None = None
    end, group, line_of = 0, 0, LineCounter(text)
    for lit in literals:
        if (
            lit.group != group
            or lit.guards != (current.guards if current else ())
            or not _gap_is_blank(text, end, lit.start)
        ):
            current = None  # code, a directive's end or another #define between: a new run begins
        end, group = lit.end, lit.group
        if lit.kind == "comment":
            continue
        if current is None:
            current = Run([], lit.kind == "raw", lit.guards)
            out.append(current)
        else:
            current.raw_alone = False
        current.pieces.extend(_pieces(lit, line_of))
    return out


def string_runs(text: str, literals) -> list[list[tuple[str, int]]]:
    """:func:`runs` as lists of pieces; ``literals`` as :func:`literals` gives them or as :class:`Literal`."""
    lits = [lit if isinstance(lit, Literal) else Literal(*lit) for lit in literals]
    return [r.pieces for r in runs(text, lits)]
