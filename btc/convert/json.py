"""The JSON form of a module, both ways (documented in docs/formats.md).

    {"format": "btc", "version": 1,
     "imports": [{"vocabulary": "platformer"}, {"file": "lib.bt"}],
     "trees": [{"name": "main", "root": NODE}, {"name": "sub", "params": ["place"], ...}]}

    NODE = {"type": "sequence", "memory": false, "children": [NODE, ...]}
         | {"type": "fallback", "memory": false, "children": [NODE, ...]}
         | {"type": "parallel", "threshold": 2, "memory": false, "children": [NODE, ...]}
         | {"type": "decorator", "name": "repeat", "args": [3], "child": NODE}
         | {"type": "leaf", "name": "enemy", "args": [1, 0]}

Arguments keep their JSON types exactly: ``1`` is an int, ``1.0`` a float, ``true`` a bool;
a blackboard port ``{goal}`` is ``{"ref": "goal"}``.
Reading is strict: an unknown key, a missing key or a value of the wrong type is a
:class:`BTError` naming its JSON path (``trees[0].root.children[2].args[1]``).

Both ways are iterative at any depth (issue 13): the tree walks use explicit stacks, and the
text is written and read by :mod:`btc.jsontext` (the bytes and values of Python's ``json``,
which recurses once per level, without recursion).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from typing import Any

from btc.ast import (
    Decorator,
    Fallback,
    Import,
    Leaf,
    Module,
    Node,
    Parallel,
    Ref,
    Sequence,
    TreeDef,
    depth,
)
from btc.errors import BTError
from btc.jsontext import decode, dumps
from btc.names import is_name
from btc.parser import as_module

__all__ = ["FORMAT", "VERSION", "to_json", "from_json", "module_to_data", "data_to_module"]

FORMAT = "btc"
VERSION = 1


class BTJSONError(BTError):
    """A JSON file that is not JSON, or not the shape of a btc module."""


# ---------------------------------------------------------------------------------------------
# Writing


def _args_data(args: tuple) -> list[Any]:
    return [{"ref": a.key} if isinstance(a, Ref) else a for a in args]


def _node_data(node: Node) -> dict[str, Any]:
    # Iterative: learnt trees can be thousands of levels deep.
    root: dict[str, Any] = {}
    stack: list[tuple[Node, dict[str, Any]]] = [(node, root)]
    while stack:
        n, out = stack.pop()
        if isinstance(n, Sequence | Fallback):
            out.update(type=n.keyword, memory=n.memory, children=[])
        elif isinstance(n, Parallel):
            out.update(type="parallel", threshold=n.threshold, children=[])
            if n.memory:  # parallel* (the key is left out otherwise, as version 1 wrote it)
                out.update(memory=True)
        elif isinstance(n, Decorator):
            child: dict[str, Any] = {}
            out.update(type="decorator", name=n.name, args=_args_data(n.args), child=child)
            stack.append((n.child, child))
            continue
        elif isinstance(n, Leaf):
            out.update(type="leaf", name=n.name, args=_args_data(n.args))
            continue
        else:
            raise TypeError(f"a {type(n).__name__} cannot stand inside a tree")
        for c in n.children:
            slot: dict[str, Any] = {}
            out["children"].append(slot)
            stack.append((c, slot))
    return root


def module_to_data(module: Module) -> dict[str, Any]:
    """The JSON-ready dict of ``module``."""
    imports = [
        {"file": i.target} if i.is_file else {"vocabulary": i.target} for i in module.imports
    ]
    trees = [
        {
            "name": t.name,
            **({"params": list(t.params)} if t.params else {}),
            "root": _node_data(t.body),
        }
        for t in module.trees
    ]
    return {"format": FORMAT, "version": VERSION, "imports": imports, "trees": trees}


#: Trees deeper than this are written on one line (indentation is quadratic in depth).
MAX_INDENTED_DEPTH = 100


def to_json(module: Module | Node, *, indent: int | None = 2) -> str:
    """The JSON text of a module (anything :func:`btc.parser.as_module` takes: a lone tree or
    node is wrapped as a one-tree module)."""
    module = as_module(module)
    data = module_to_data(module)
    deepest = max((depth(t.body) for t in module.trees), default=0)
    if indent is not None and deepest > MAX_INDENTED_DEPTH:
        # Indentation grows with depth: a 10,000-deep tree would be ~100 MB of spaces.
        indent = None
    # json.dumps's bytes at any depth, without recursion (btc.jsontext): a tree level is at
    # most two levels of JSON (a node object and its children array), under the module's
    # object, the trees array and a tree's object; the leaves' args and {"ref"} two more.
    return dumps(data, indent=indent, depth=2 * deepest + 5) + "\n"


# ---------------------------------------------------------------------------------------------
# Reading


class _Reader:
    def __init__(self, filename: str | None) -> None:
        self.filename = filename

    def fail(self, path: _Path | str, message: str) -> BTJSONError:
        return BTJSONError(message, filename=self.filename, key=str(path) or "(top)")

    def obj(self, value: Any, path: str, required: set[str], optional: Iterable[str] = ()) -> dict:
        optional = set(optional)
        if not isinstance(value, dict):
            raise self.fail(path, f"expected an object, found {_json_type(value)}")
        missing = sorted(required - set(value))
        if missing:
            raise self.fail(path, f"missing key {missing[0]!r}")
        unknown = sorted(set(value) - required - optional)
        if unknown:
            allowed = ", ".join(sorted(required | optional))
            raise self.fail(_join(path, unknown[0]), f"unknown key (expected {allowed})")
        return value

    def string(self, value: Any, path: str) -> str:
        if not isinstance(value, str):
            raise self.fail(path, f"expected a string, found {_json_type(value)}")
        try:
            value.encode("utf-8")
        except UnicodeEncodeError:  # a lone surrogate (\\ud800): no file can hold it
            raise self.fail(path, "the string holds a lone surrogate (not Unicode text)") from None
        return value

    def name(self, value: Any, path: str) -> str:
        text = self.string(value, path)
        if not is_name(text):
            shown = text if len(text) <= 60 else text[:60] + "..."
            raise self.fail(
                path,
                f"{shown!r} is not a valid name (letters A-Z, digits and _, not a keyword)",
            )
        return text

    def boolean(self, value: Any, path: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(path, f"expected true or false, found {_json_type(value)}")
        return value

    def integer(self, value: Any, path: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(path, f"expected an integer, found {_json_type(value)}")
        return value

    def array(self, value: Any, path: str) -> list:
        if not isinstance(value, list):
            raise self.fail(path, f"expected an array, found {_json_type(value)}")
        return value

    def args(self, value: Any, path: str) -> tuple:
        out = []
        for i, a in enumerate(self.array(value, path)):
            if isinstance(a, dict):
                key = self.name(
                    self.obj(a, _Path(path, f"[{i}]"), {"ref"})["ref"],
                    _Path(_Path(path, f"[{i}]"), ".ref"),
                )
                out.append(Ref(key))
                continue
            if isinstance(a, float) and not math.isfinite(a):
                raise self.fail(_Path(path, f"[{i}]"), "arguments must be finite numbers")
            if not isinstance(a, bool | int | float | str):
                raise self.fail(
                    _Path(path, f"[{i}]"),
                    f"an argument must be a number, string or boolean, found {_json_type(a)}",
                )
            if isinstance(a, str):
                self.string(a, _Path(path, f"[{i}]"))
            out.append(a)
        return tuple(out)

    def node(self, value: Any, path: str) -> Node:
        # Iterative, children built before parents.
        order: list[tuple[dict, str]] = []
        stack = [(value, path)]
        while stack:
            data, p = stack.pop()
            if not isinstance(data, dict):
                raise self.fail(p, f"expected a node object, found {_json_type(data)}")
            kind = data.get("type")
            if kind not in _NODE_KEYS:
                if "type" not in data:
                    raise self.fail(p, "missing key 'type'")
                raise self.fail(
                    _join(p, "type"),
                    f"unknown node type {kind!r} (expected {', '.join(_NODE_KEYS)})",
                )
            required, optional = _NODE_KEYS[kind]
            self.obj(data, p, required, optional)
            order.append((data, p))
            if "children" in required:
                children = self.array(data["children"], _join(p, "children"))
                for i, c in enumerate(children):
                    stack.append((c, _Path(_join(p, "children"), f"[{i}]")))
            elif "child" in required:
                stack.append((data["child"], _join(p, "child")))
        built: dict[int, Node] = {}
        for data, p in reversed(order):
            kind = data["type"]
            if kind in ("sequence", "fallback"):
                memory = self.boolean(data.get("memory", False), _join(p, "memory"))
                cls = Sequence if kind == "sequence" else Fallback
                node: Node = cls([built[id(c)] for c in data["children"]], memory)
            elif kind == "parallel":
                threshold = self.integer(data["threshold"], _join(p, "threshold"))
                memory = self.boolean(data.get("memory", False), _join(p, "memory"))
                node = Parallel(threshold, [built[id(c)] for c in data["children"]], memory)
            elif kind == "decorator":
                name = self.name(data["name"], _join(p, "name"))
                args = self.args(data.get("args", []), _join(p, "args"))
                node = Decorator(name, args, built[id(data["child"])])
            else:
                name = self.name(data["name"], _join(p, "name"))
                node = Leaf(name, self.args(data.get("args", []), _join(p, "args")))
            built[id(data)] = node
        return built[id(value)]

    def module(self, data: Any) -> Module:
        self.obj(data, "", {"format", "trees"}, {"version", "imports"})
        if data["format"] != FORMAT:
            raise self.fail("format", f'expected "btc", found {json.dumps(data["format"])}')
        version = self.integer(data.get("version", VERSION), "version")
        if version != VERSION:
            raise self.fail("version", f"version {version} is not supported (expected {VERSION})")
        imports = []
        for i, item in enumerate(self.array(data.get("imports", []), "imports")):
            p = f"imports[{i}]"
            self.obj(item, p, set(), {"vocabulary", "file"})
            if len(item) != 1:
                raise self.fail(p, 'an import has exactly one of "vocabulary" or "file"')
            if "file" in item:
                imports.append(Import(self.string(item["file"], _join(p, "file")), True))
            else:
                imports.append(Import(self.name(item["vocabulary"], _join(p, "vocabulary"))))
        trees = []
        seen: set[str] = set()
        for i, item in enumerate(self.array(data["trees"], "trees")):
            p = f"trees[{i}]"
            self.obj(item, p, {"name", "root"}, {"params"})
            name = self.name(item["name"], _join(p, "name"))
            params = tuple(
                self.name(x, _Path(_join(p, "params"), f"[{j}]"))
                for j, x in enumerate(self.array(item.get("params", []), _join(p, "params")))
            )
            if name in seen:
                raise self.fail(_join(p, "name"), f"a second tree named {name!r}")
            seen.add(name)
            trees.append(TreeDef(name, self.node(item["root"], _join(p, "root")), params))
        return Module(imports, trees, filename=self.filename)


_NODE_KEYS: dict[str, tuple[set[str], set[str]]] = {
    "sequence": ({"type", "children"}, {"memory"}),
    "fallback": ({"type", "children"}, {"memory"}),
    "parallel": ({"type", "threshold", "children"}, {"memory"}),
    "decorator": ({"type", "name", "child"}, {"args"}),
    "leaf": ({"type", "name"}, {"args"}),
}


class _Path:
    """A JSON path as a linked list, written out only for an error: building the string of
    every node's path costs the sum of all depths (a 10,000-deep tree: 580 MB, issue 13)."""

    __slots__ = ("parent", "segment")

    def __init__(self, parent: _Path | str, segment: str) -> None:
        self.parent = parent
        self.segment = segment

    def __str__(self) -> str:
        parts = []
        p: _Path | str = self
        while isinstance(p, _Path):
            parts.append(p.segment)
            p = p.parent
        parts.append(p)
        return "".join(reversed(parts))

    def __bool__(self) -> bool:
        return True


def _join(path: _Path | str, key: str) -> _Path | str:
    # Always a _Path under a non-empty path: a chain of 10,000 decorators joins ".child" to
    # its parent's path 10,000 times, which as strings cost 330 MB (issue 21).
    return _Path(path, "." + key) if path else key


def _json_type(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "an array"
    return "an object"


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def data_to_module(data: Any, filename: str | None = None) -> Module:
    """The module described by already-parsed JSON ``data``."""
    return _Reader(filename).module(data)


def from_json(text: str, filename: str | None = None) -> Module:
    """The module of a JSON text; malformed JSON and wrong shapes are :class:`BTError`\\ s."""
    # json.loads's values at any depth, without recursion (btc.jsontext).
    data = decode(
        text,
        error=BTJSONError,
        filename=filename,
        source=text,
        what="not valid JSON",
        parse_constant=_reject_constant,
    )
    return data_to_module(data, filename)
