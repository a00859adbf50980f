"""The layers of docs/architecture.md hold: every import of every btc module goes down.

The table of layers is read from the page itself, so the page and this test cannot drift apart.
Every ``import`` and ``from ... import`` statement of every module under ``btc/`` is collected,
at the top of the file and inside functions, classes and ``if`` blocks alike (issue 14: imports
inside functions had knotted ten modules into a cycle).  Each must name a module of the same or
a lower layer, the imports between the table's modules must form no cycle, and no module of
``btc/`` may import ``btc.stdlib``.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "btc"
PAGE = ROOT / "docs" / "architecture.md"


def layers() -> dict[str, tuple[int, str]]:
    """Module -> (layer number, layer name), from the page's table."""
    table: dict[str, tuple[int, str]] = {}
    for line in PAGE.read_text(encoding="utf-8").splitlines():
        m = re.match(r"\|\s*(\d+)\s+(\w+)\s*\|([^|]*)\|", line)
        if m:
            for name in re.findall(r"`([\w.]+)`", m.group(3)):
                table[name] = (int(m.group(1)), m.group(2))
    return table


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def is_module(name: str) -> bool:
    """Whether ``name`` (``btc.x.y``) is a module or package of the source tree."""
    path = ROOT.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def imports(path: Path, name: str | None = None) -> list[tuple[str, int]]:
    """``(imported btc module, line)`` for every import statement of the file, anywhere in it
    (``name``: the module the file is, by default found from its path)."""
    name = name or module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parent + ([base] if base else []))
            # `from btc import ast` imports the module btc.ast; `from btc import BTError` imports
            # from the package btc itself
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                found.append((sub if is_module(sub) else base, node.lineno))
    return [(target, line) for target, line in found if target.split(".")[0] == "btc"]


def unit(name: str, table: dict[str, tuple[int, str]]) -> str | None:
    """The table entry ``name`` belongs to: itself, or the nearest listed package above it (the
    package ``btc`` holds only its own ``__init__``)."""
    parts = name.split(".")
    for i in range(len(parts), 1, -1):
        candidate = ".".join(parts[:i])
        if candidate in table:
            return candidate
    return name if name in table else None


SOURCES = sorted(PACKAGE.rglob("*.py"))


def test_the_page_lists_layers_and_modules():
    table = layers()
    assert len({layer for layer, _ in table.values()}) >= 5
    assert {"btc.ast", "btc.parser", "btc.checker", "btc.compiler", "btc.render", "btc"} <= set(
        table
    )
    stale = [name for name in table if not is_module(name)]
    assert not stale, f"docs/architecture.md lists modules that do not exist: {stale}"


def violations(path: Path, name: str, table: dict[str, tuple[int, str]]) -> list[str]:
    """What is wrong with the imports of ``path``, the module ``name``."""
    own = unit(name, table)
    if own is None:
        return [f"{name} is in no layer: place it in docs/architecture.md's table"]
    layer, layer_name = table[own]
    problems = []
    for target, line in imports(path, name):
        where = f"{path.name}:{line}"
        if target.startswith("btc.stdlib"):
            problems.append(f"{where} imports {target}: btc/ reaches the stdlib by names only")
            continue
        other = unit(target, table)
        if other is None:
            problems.append(f"{where} imports {target}, which is in no layer")
            continue
        their_layer, their_name = table[other]
        if their_layer > layer:
            problems.append(
                f"{where}: {name} (layer {layer} {layer_name}) imports {target} "
                f"(layer {their_layer} {their_name}), above it (docs/architecture.md)"
            )
    return problems


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_import_goes_down_the_layers(path):
    assert violations(path, module_name(path), layers()) == []


def test_the_imports_between_modules_form_no_cycle():
    table = layers()
    graph = nx.DiGraph()
    for path in SOURCES:
        source = unit(module_name(path), table)
        for target, _ in imports(path):
            other = unit(target, table)
            if source and other and other != source:
                graph.add_edge(source, other)
    cycles = list(nx.simple_cycles(graph))
    assert not cycles, f"import cycles (the first five): {cycles[:5]}"


def test_an_upward_import_inside_a_function_is_found(tmp_path):
    # What issue 14 found: btc.ast importing the renderer inside _repr_svg_.
    source = tmp_path / "ast.py"
    source.write_text(
        "from btc.errors import BTError\n\n\nclass Node:\n"
        "    def _repr_svg_(self):\n        from btc.render import to_svg\n"
    )
    problems = violations(source, "btc.ast", layers())
    assert len(problems) == 1 and "ast.py:6" in problems[0] and "btc.render" in problems[0]
    source.write_text("def f():\n    import btc.stdlib.platformer\n")
    assert "stdlib" in violations(source, "btc.ast", layers())[0]
