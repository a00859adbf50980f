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

import json
import os
from collections.abc import Iterable
from typing import Any

from btc.ast import Decorator, Fallback, Leaf, Node, Parallel, Sequence
from btc.errors import BTError
from btc.files import read_text, write_atomic
from btc.names import is_name
from btc.recursion import deep_call

from .fitness import Outcome

__all__ = ["CheckpointError", "node_to_data", "node_from_data", "save", "load"]

FORMAT = "btc-learn-checkpoint"
VERSION = 1


class CheckpointError(BTError):
    """A checkpoint file that cannot be used."""


def node_to_data(node: Node | None) -> Any:
    """A JSON-ready structure for a tree body (``None`` for the empty tree)."""
    if node is None:
        return None
    if isinstance(node, Leaf):
        return ["leaf", node.name, list(node.args)]
    if isinstance(node, Decorator):
        return ["decorator", node.name, list(node.args), node_to_data(node.child)]
    if isinstance(node, Parallel):
        return ["parallel", node.threshold, [node_to_data(c) for c in node.children]]
    if isinstance(node, Sequence | Fallback):
        kind = "sequence" if isinstance(node, Sequence) else "fallback"
        return [kind, node.memory, [node_to_data(c) for c in node.children]]
    raise TypeError(f"cannot store a {type(node).__name__} in a checkpoint")


def node_from_data(data: Any) -> Node | None:
    """The inverse of :func:`node_to_data` (``ValueError`` / ``TypeError`` on bad data)."""
    if data is None:
        return None
    kind = data[0]
    if kind in ("leaf", "decorator") and not (isinstance(data[1], str) and is_name(data[1])):
        raise ValueError(f"{data[1]!r} is not a name")
    if kind == "leaf":
        return Leaf(data[1], data[2])
    if kind == "decorator":
        child = node_from_data(data[3])
        if child is None:
            raise ValueError("a decorator needs a child")
        return Decorator(data[1], data[2], child)
    if kind in ("sequence", "fallback", "parallel"):
        children = [node_from_data(c) for c in data[2]]
        if any(c is None for c in children):
            raise ValueError("a control node's children must be trees")
        if kind == "parallel":
            return Parallel(data[1], children)
        cls = Sequence if kind == "sequence" else Fallback
        return cls(children, bool(data[1]))
    raise ValueError(f"unknown node kind {kind!r}")


def save(
    path: str | os.PathLike,
    *,
    settings: dict[str, Any],
    entries: Iterable[tuple[Node | None, int, Outcome]],
    elapsed: float,
) -> None:
    """Write a checkpoint atomically."""
    data = {
        "format": FORMAT,
        "version": VERSION,
        "settings": settings,
        "elapsed": elapsed,
        "entries": [
            [
                node_to_data(node),
                level,
                o.fitness,
                o.won,
                o.ticks,
                o.status,
                o.distance,
                o.simulated,
            ]
            for node, level, o in entries
        ],
    }
    write_atomic(path, json.dumps(data, separators=(",", ":")) + "\n")


def load(
    path: str | os.PathLike,
) -> tuple[dict[str, Any], list[tuple[Node | None, int, Outcome]], float]:
    """``(settings, entries, elapsed)`` from a checkpoint file."""
    name = os.fspath(path)
    text = read_text(path)
    try:
        data = deep_call(json.loads, text)  # nesting follows the trees: a big stack
    except RecursionError:
        raise CheckpointError("not a checkpoint (nested too deeply)", filename=name) from None
    except json.JSONDecodeError as e:
        raise CheckpointError(
            f"not a checkpoint (bad JSON: {e.msg})", filename=name, line=e.lineno, column=e.colno
        ) from None
    except ValueError as e:  # an integer beyond Python's 4,300-digit limit
        raise CheckpointError(f"not a checkpoint ({e})", filename=name) from None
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
            node = deep_call(node_from_data, node) if node is not None else None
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
    except RecursionError:
        raise CheckpointError(
            "damaged checkpoint: a tree nested too deeply", filename=name
        ) from None
    return settings, entries, elapsed
