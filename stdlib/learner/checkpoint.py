"""Checkpoints of a learning run: written atomically, resumed by deterministic replay.

The learner is a deterministic function of its settings and of the episodes' outcomes, and the
engine is deterministic.  So a checkpoint need not freeze the learner's call stack: it stores
the settings and every outcome simulated so far (the fitness cache).  ``--resume`` restarts the
learner from the beginning with that cache preloaded; every decision comes out the same, the
episodes already played cost nothing, and the run continues past the checkpoint exactly as the
uninterrupted run would have (only trace replays, one per rule, are simulated again).

Trees are stored as plain JSON structure (not source text), so a checkpoint never depends on
the parser.  A damaged or foreign file is a :class:`CheckpointError` naming the file.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from typing import Any

from btc import jsontext
from btc.ast import Decorator, Fallback, Leaf, Node, Parallel, Sequence, walk
from btc.errors import BTError
from btc.files import read_text, write_atomic
from btc.names import is_name

from .fitness import Outcome

__all__ = ["CheckpointError", "node_to_data", "node_from_data", "save", "load"]

FORMAT = "btc-learn-checkpoint"
VERSION = 1


class CheckpointError(BTError):
    """A checkpoint file that cannot be used."""


def node_to_data(node: Node | None) -> Any:
    """A JSON-ready structure for a tree body (``None`` for the empty tree)."""
    return _node_data(node)[0]


def _node_data(node: Node | None) -> tuple[Any, int]:
    """:func:`node_to_data`'s structure and how deeply its lists nest.  Iterative (issue 13):
    children are converted before their parents."""
    if node is None:
        return None, 0
    done: dict[int, tuple[Any, int]] = {}
    for n in reversed(list(walk(node))):  # breadth first, reversed: children before parents
        kids = [done[id(c)] for c in n.children]
        inner = max((d for _, d in kids), default=0)
        if isinstance(n, Leaf):
            data: Any = ["leaf", n.name, list(n.args)]
            nesting = 3  # a {ref} argument is a list in the args
        elif isinstance(n, Decorator):
            data, nesting = ["decorator", n.name, list(n.args), kids[0][0]], max(3, 1 + inner)
        elif isinstance(n, Parallel):
            data, nesting = ["parallel", n.threshold, [k for k, _ in kids]], 2 + inner
        elif isinstance(n, Sequence | Fallback):
            kind = "sequence" if isinstance(n, Sequence) else "fallback"
            data, nesting = [kind, n.memory, [k for k, _ in kids]], 2 + inner
        else:
            raise TypeError(f"cannot store a {type(n).__name__} in a checkpoint")
        done[id(n)] = (data, nesting)
    return done[id(node)]


_CONTROLS = ("sequence", "fallback", "parallel")


def node_from_data(data: Any) -> Node | None:
    """The inverse of :func:`node_to_data` (``ValueError`` / ``TypeError`` on bad data).
    Iterative: a damaged checkpoint may nest as deep as it likes."""
    if data is None:
        return None
    order = []
    stack = [data]
    while stack:
        item = stack.pop()
        kind = item[0]
        if kind in ("leaf", "decorator") and not (isinstance(item[1], str) and is_name(item[1])):
            raise ValueError(f"{item[1]!r} is not a name")
        if kind == "decorator":
            if item[3] is None:
                raise ValueError("a decorator needs a child")
            stack.append(item[3])
        elif kind in _CONTROLS:
            children = item[2]
            if any(c is None for c in children):
                raise ValueError("a control node's children must be trees")
            stack.extend(children)
        elif kind != "leaf":
            raise ValueError(f"unknown node kind {kind!r}")
        order.append(item)
    built: dict[int, Node] = {}
    for item in reversed(order):
        kind = item[0]
        if kind == "leaf":
            node: Node = Leaf(item[1], item[2])
        elif kind == "decorator":
            node = Decorator(item[1], item[2], built[id(item[3])])
        elif kind == "parallel":
            node = Parallel(item[1], [built[id(c)] for c in item[2]])
        else:
            cls = Sequence if kind == "sequence" else Fallback
            node = cls([built[id(c)] for c in item[2]], bool(item[1]))
        built[id(item)] = node
    return built[id(data)]


def save(
    path: str | os.PathLike,
    *,
    settings: dict[str, Any],
    entries: Iterable[tuple[Node | None, int, Outcome]],
    elapsed: float,
) -> None:
    """Write a checkpoint atomically."""
    rows = []
    deepest = 0
    for node, level, o in entries:
        tree, nesting = _node_data(node)
        deepest = max(deepest, nesting)
        row = [tree, level, o.fitness, o.won, o.ticks, o.status, o.distance, o.simulated]
        rows.append(row)
    data = {
        "format": FORMAT,
        "version": VERSION,
        "settings": settings,
        "elapsed": elapsed,
        "entries": rows,
    }
    # json.dumps's text at any depth (btc.jsontext): the trees nest under the object, the
    # entries and an entry; the settings under the object.
    nesting = max(deepest + 3, jsontext.depth(settings) + 1)
    text = jsontext.dumps(data, separators=(",", ":"), depth=nesting)
    write_atomic(path, text + "\n")


def load(
    path: str | os.PathLike,
) -> tuple[dict[str, Any], list[tuple[Node | None, int, Outcome]], float]:
    """``(settings, entries, elapsed)`` from a checkpoint file."""
    name = os.fspath(path)
    text = read_text(path)
    # nesting follows the trees: any depth
    data = jsontext.decode(
        text, error=CheckpointError, filename=name, what="not a checkpoint: bad JSON"
    )
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise CheckpointError("not a btc learn checkpoint", filename=name)
    if data.get("version") != VERSION:
        raise CheckpointError(
            f"unsupported checkpoint version {data.get('version')!r}", filename=name
        )
    try:
        settings = dict(data["settings"])
        elapsed = float(data["elapsed"])
        entries = []
        for i, row in enumerate(data["entries"]):
            node, level, fitness, won, ticks, status, distance, *rest = row
            node = node_from_data(node)
            simulated = int(rest[0]) if rest else -1
            if not isinstance(level, int) or isinstance(level, bool):
                raise ValueError(f"entry {i}: bad level index")
            entries.append(
                (
                    node,
                    level,
                    Outcome(
                        float(fitness),
                        bool(won),
                        int(ticks),
                        str(status),
                        float(distance),
                        simulated,
                    ),
                )
            )
    except (KeyError, TypeError, ValueError, IndexError, AttributeError, OverflowError) as e:
        raise CheckpointError(f"damaged checkpoint: {e}", filename=name) from None
    return settings, entries, elapsed
