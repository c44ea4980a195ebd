"""The package's layer contract (stated in harness/__init__.py), checked on the source itself.

Every import counts, function-level ones included: a stage imports only the stages below it,
no modules import each other in a circle, and no module uses another module's private names.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "harness"
TESTS = Path(__file__).resolve().parent

BASE = {
    "harness",
    "harness.result",
    "harness.status",
    "harness.errors",
    "harness.atomic",
    "harness.imagefile",
    "harness.cachedir",
    "harness.allocator",
    "harness.safefile",
}
# stage -> the stages it may import (base is always allowed)
ALLOWED = {
    "base": set(),
    "scene": set(),
    "submission": set(),
    "program": {"scene", "submission"},
    "reference": {"scene"},
    "host": {"scene", "submission", "program"},
    "judge": {"scene", "submission", "program", "reference", "host"},
    "report": {"submission"},
    "batch": {"scene", "submission", "program", "reference", "host", "judge", "report"},
    "top": {"scene", "submission", "program", "reference", "host", "judge", "report", "batch", "top"},
}
# third-party packages a stage must not touch: a scene knows no GL, a report no moderngl
FORBIDDEN = {
    "base": {"moderngl", "OpenGL", "pyrender"},
    "scene": {"moderngl", "OpenGL", "pyrender", "cv2", "OpenImageIO"},
    "submission": {"moderngl", "OpenGL", "pyrender", "cv2", "numpy"},
    "report": {"moderngl", "OpenGL", "pyrender"},
    "reference": {"moderngl"},
}


def module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def stage_of(module: str) -> str:
    if module in BASE:
        return "base"
    second = module.split(".")[1]
    if second in ALLOWED and second not in ("base", "top"):
        return second
    return "top"  # cli, __main__, commands


def imports_of(path: Path) -> list[tuple[str, str, int]]:
    """(imported module, name or "", line) for every import in the file, at any depth."""
    module = module_name(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [(a.name, "", node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parent + ([node.module] if node.module else []))
            for a in node.names:
                sub = f"{base}.{a.name}"
                found.append((sub, "", node.lineno) if sub in MODULES else (base, a.name, node.lineno))
    return found


def harness_edges() -> dict[str, set[str]]:
    return {m: {imp for imp, _, _ in imports_of(p) if imp in MODULES and imp != m} for m, p in MODULES.items()}


def test_every_stage_imports_only_the_stages_below_it():
    wrong = []
    for m, p in MODULES.items():
        stage = stage_of(m)
        for imp, _, line in imports_of(p):
            top = imp.split(".")[0]
            if imp in MODULES and imp != m:
                other = stage_of(imp)
                if other != "base" and other != stage and other not in ALLOWED[stage]:
                    wrong.append(f"{p.relative_to(PACKAGE.parent)}:{line}: {stage} imports {imp} ({other})")
            elif top in FORBIDDEN.get(stage, ()):
                wrong.append(f"{p.relative_to(PACKAGE.parent)}:{line}: {stage} imports {top}")
    assert not wrong, "\n".join(wrong)


def test_no_import_circle():
    edges = harness_edges()
    circles, state = [], {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = "open"
        for n in sorted(edges[m]):
            if state.get(n) == "open":
                circles.append(" -> ".join(path[path.index(n) :] + [n]))
            elif n not in state:
                visit(n, path + [n])
        state[m] = "done"

    for m in sorted(edges):
        if m not in state:
            visit(m, [m])
    assert not circles, "\n".join(circles)


def _private_uses(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    aliases = {}  # local name -> harness module it stands for
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            for a in node.names:
                if a.name.startswith("_") and not a.name.startswith("__"):
                    found.append(f"{path.name}:{node.lineno}: imports {node.module}.{a.name}")
                if node.module and f"{node.module}.{a.name}" in MODULES:
                    aliases[a.asname or a.name] = f"{node.module}.{a.name}"
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name in MODULES and a.asname:
                    aliases[a.asname] = a.name
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in aliases
            and node.attr.startswith("_")
            and not node.attr.startswith("__")
        ):
            found.append(f"{path.name}:{node.lineno}: uses {aliases[node.value.id]}.{node.attr}")
    return found


@pytest.mark.parametrize("folder", [PACKAGE, PACKAGE.parent / "benchmarks"], ids=["harness", "benchmarks"])
def test_no_private_name_crosses_a_module(folder):
    found = [f for p in sorted(folder.rglob("*.py")) for f in _private_uses(p)]
    assert not found, "\n".join(found)


def test_tests_share_helpers_through_fixtures_not_conftest_imports():
    found = [
        f"{p.name}:{n.lineno}"
        for p in sorted(TESTS.glob("*.py"))
        for n in ast.walk(ast.parse(p.read_text()))
        if isinstance(n, ast.ImportFrom) and (n.module or "").startswith("conftest")
    ]
    assert not found, found
