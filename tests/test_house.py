"""The house rules (issue 25): no import circle between modules, no module over 1,000 lines.

The module graph is read from the source with `ast`, not from ``sys.modules``, so an import
that runs late counts like one that runs at once:

* every ``import`` and ``from … import`` statement anywhere in a module (at the top, inside a
  function, under ``if TYPE_CHECKING:``) is an edge from that module to the module it names;
  relative imports are resolved against the importing module's package;
* ``from auvform.pkg import name`` is an edge to the submodule ``auvform.pkg.name`` when that
  is a module, else to the package ``auvform.pkg`` (its ``__init__``);
* ``import auvform.a.b`` is an edge to ``auvform.a.b`` only: the parent packages Python
  initialises on the way are not counted (a module uses no name of its package's
  ``__init__`` unless it imports one);
* a dynamic import target named by a string constant (``importlib.import_module("auvform.x")``,
  the name tables of the PEP 562 facades) is an edge too.

A circle is a strongly connected component of that graph with more than one module.

`ALLOWED_EDGES` and `ALLOWED_LARGE` list the offenders of modules that other work owned when
this test was written (they cannot be changed without colliding with it). The lists may only
shrink: an entry without which the graph has no circle either, or a module that is back under
the limit, is itself a failure, so whoever fixes one removes it.
"""

from __future__ import annotations

import ast
import functools
from collections.abc import Iterable, Mapping
from pathlib import Path

from .conftest import ROOT

PACKAGE = "auvform"
MAX_LINES = 1000

# Edges (importer, imported) that still close circles, each needing a change in a module other
# work owned when this test was written; the graph without them must have no circle.
ALLOWED_EDGES: frozenset[tuple[str, str]] = frozenset()

# Modules over MAX_LINES lines that other work owned when this test was written.
ALLOWED_LARGE: frozenset[str] = frozenset()


def modules(root: Path = ROOT) -> dict[str, Path]:
    """Every module of the package: dotted name → file (a package is its ``__init__.py``)."""
    out = {}
    for path in sorted((root / PACKAGE).rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _owner(name: str, known: Mapping[str, Path]) -> str | None:
    """The module ``name`` denotes: itself or its longest prefix that is a module, if any."""
    parts = name.split(".")
    while parts:
        if ".".join(parts) in known:
            return ".".join(parts)
        parts.pop()
    return None


def imports(module: str, path: Path, known: Mapping[str, Path]) -> dict[str, int]:
    """The modules of the package that ``module`` imports → line of the first such import."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    found: dict[str, int] = {}
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                source = ".".join([*base, *([node.module] if node.module else [])])
            else:
                source = node.module or ""
            for a in node.names:
                sub = f"{source}.{a.name}"
                names.append(sub if sub in known else source)
        elif (
            isinstance(node, ast.Constant)
            and isinstance(node.value, str)
            and node.value.startswith(PACKAGE + ".")
            and node.value in known
        ):
            names = [node.value]
        for name in names:
            target = _owner(name, known)
            if target is not None and target != module:
                found.setdefault(target, node.lineno)
    return found


def graph(root: Path = ROOT) -> dict[str, dict[str, int]]:
    """The import graph: module → {imported module: line}."""
    known = modules(root)
    return {m: imports(m, p, known) for m, p in known.items()}


def circles(
    edges: Mapping[str, Iterable[str]], drop: frozenset[tuple[str, str]] = frozenset()
) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    succ = {v: [w for w in sorted(edges[v]) if (v, w) not in drop] for v in edges}
    for start in sorted(edges):
        if start in index:
            continue
        work = [(start, 0)]
        while work:
            v, i = work.pop()
            if i == 0:
                index[v] = low[v] = len(index)
                stack.append(v)
                on.add(v)
            if i < len(succ[v]):
                work.append((v, i + 1))
                w = succ[v][i]
                if w not in index:
                    work.append((w, 0))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            for w in succ[v]:
                if w in on:
                    low[v] = min(low[v], low[w])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return sorted(out)


def describe(edges: Mapping[str, Mapping[str, int]], comps: list[list[str]]) -> str:
    """Each circle with its edges inside and the line of each import (for the failure text)."""
    lines = []
    for comp in comps:
        inside = set(comp)
        lines.append(f"circle of {len(comp)}: {', '.join(comp)}")
        for a in comp:
            for b, line in sorted(edges[a].items()):
                if b in inside:
                    lines.append(f"  {a} -> {b} (line {line})")
    return "\n".join(lines)


def line_counts(root: Path = ROOT) -> dict[str, int]:
    return {m: len(p.read_text(encoding="utf-8").splitlines()) for m, p in modules(root).items()}


def test_graph_reads_every_kind_of_import(tmp_path):
    # a planted package: a top-level, a relative, a lazy (in a function), a type-only and a
    # dynamic import, and a submodule named through its package
    pkg = tmp_path / PACKAGE
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from auvform import b\n")
    (pkg / "b.py").write_text("def f():\n    from .sub import c\n")
    (pkg / "sub" / "c.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ..d import X\n"
    )
    (pkg / "d.py").write_text("import importlib\nimportlib.import_module('auvform.e')\n")
    (pkg / "e.py").write_text("import auvform.sub.c\nimport os\n")
    g = graph(tmp_path)
    assert g["auvform.a"] == {"auvform.b": 1}
    assert g["auvform.b"] == {"auvform.sub.c": 2}
    assert g["auvform.sub.c"] == {"auvform.d": 3}
    assert g["auvform.d"] == {"auvform.e": 2}
    assert g["auvform.e"] == {"auvform.sub.c": 1}
    assert circles(g) == [["auvform.d", "auvform.e", "auvform.sub.c"]]
    assert circles(g, frozenset({("auvform.e", "auvform.sub.c")})) == []
    (pkg / "e.py").write_text("import os\n")
    assert circles(graph(tmp_path)) == []


@functools.cache
def package_graph() -> dict[str, dict[str, int]]:
    """`graph` of this checkout, read once for the tests below."""
    return graph()


def test_no_import_circles():
    g = package_graph()
    left = circles(g, ALLOWED_EDGES)
    assert not left, "import circles:\n" + describe(g, left)


def test_allowed_edges_still_close_circles():
    # the allow-list only shrinks: an entry goes once the graph has no circle without it
    # (the import is gone, or the circle it closed is broken elsewhere)
    g = package_graph()
    stale = sorted(
        (a, b)
        for a, b in ALLOWED_EDGES
        if b not in g.get(a, {}) or not circles(g, ALLOWED_EDGES - {(a, b)})
    )
    assert not stale, f"remove from ALLOWED_EDGES (closes no circle any more): {stale}"


def test_no_module_over_the_limit():
    counts = line_counts()
    big = {m: n for m, n in sorted(counts.items()) if n > MAX_LINES and m not in ALLOWED_LARGE}
    assert not big, f"modules over {MAX_LINES} lines: {big}"
    stale = sorted(m for m in ALLOWED_LARGE if counts.get(m, 0) <= MAX_LINES)
    assert not stale, f"remove from ALLOWED_LARGE (no longer over {MAX_LINES} lines): {stale}"
