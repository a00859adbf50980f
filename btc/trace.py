"""Tracing: what every node of a tree returned on each tick, which nodes were halted, a recorder
that writes replay files, and a text view of a tree's statuses.

Observers are called once per tick, after the tick, with a :class:`TickRecord`::

    tree = btc.compile(source, [vocab], trace=True)     # or btc.Interpreter(source, [vocab])
    tree.observe(lambda record: print(record.tick, record.status, record.halted))
    with btc.trace.Recorder("run.jsonl") as recorder:   # a replay file, one JSON line a tick
        tree.observe(recorder)
        for ctx in frames:
            tree.tick(ctx)
    print(btc.trace.status_text(tree))                  # the last tick, as text

Node ids are ``"<tree>:<i>.<j>..."``: the tree's name and the path of child indices inside its
body (``"main:"`` is the root's body), or ``"<tree>:~<n>"`` for a node more than
``btc.names.MAX_ADDRESS`` (100) levels deep, its preorder number in the body (:mod:`btc.names`);
a referenced tree's nodes are under its own name.  In the
manner of BehaviorTree.CPP's ``StdCoutLogger`` / ``FileLogger2`` (status changes of every node)
and py_trees' ``display.unicode_tree(show_status=True)``; btc records the status of every node
ticked on a tick instead of status changes, which is what ``btc render --highlight`` colours.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Iterable, Mapping
from typing import Any, NamedTuple

from btc import ast
from btc.names import child_id, node_id
from btc.parser import as_module
from btc.status import Status

__all__ = ["TickRecord", "Recorder", "status_text", "read_replay", "node_label"]


class TickRecord(NamedTuple):
    """One tick: its number (1 for the first tick after creation or ``reset``), the root's
    status, the status of every node ticked (in the order they completed: children before
    parents), and the nodes halted on this tick (stateful actions and decorators whose halt
    ran, in halting order) — ``tree.halt()`` gives a record with ``status`` None."""

    tick: int
    status: Status | None
    statuses: dict[str, Status]
    halted: list[str]

    def to_json(self) -> dict[str, Any]:
        return {
            "tick": self.tick,
            "status": self.status.value if self.status is not None else None,
            "nodes": {k: v.value for k, v in self.statuses.items()},
            "halted": list(self.halted),
        }


Observer = Callable[[TickRecord], Any]


class Recorder:
    """An observer writing a replay file: one JSON object per line and tick
    (``{"tick", "status", "nodes", "halted"}``), readable by :func:`read_replay` and
    ``btc render --highlight``.  The file appears complete, atomically, on :meth:`close`
    (or at the end of a ``with`` block); until then it is written next to it."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = os.fspath(path)
        folder = os.path.dirname(os.path.abspath(self.path))
        fd, self._tmp = tempfile.mkstemp(prefix=".btc-trace-", suffix=".jsonl", dir=folder)
        self._file = os.fdopen(fd, "w", encoding="utf-8")
        self.ticks = 0

    def __call__(self, record: TickRecord) -> None:
        self._file.write(json.dumps(record.to_json(), ensure_ascii=False) + "\n")
        self.ticks += 1

    def close(self) -> None:
        if self._file.closed:
            return
        self._file.close()
        os.replace(self._tmp, self.path)

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: Any) -> None:
        if exc[0] is not None and not self._file.closed:
            self._file.close()
            os.unlink(self._tmp)
            return
        self.close()


def read_replay(text: str, *, filename: str | None = None) -> list[dict[str, Any]]:
    """The tick records of a replay file (JSON lines), or of a ``btc run --json --trace``
    result (one JSON object with a ``"trace"`` list).  Raises :class:`btc.BTError`."""
    from btc.errors import BTError
    from btc.jsontext import decode  # json.loads at any depth, without recursion

    try:
        data = decode(text, error=BTError, filename=filename)
    except BTError:  # not one JSON document: JSON lines (an error is found on its line below)
        data = None
    if isinstance(data, Mapping) and "trace" not in data and "nodes" in data:
        return [data]  # a replay file of one tick: its one line is the whole text
    if isinstance(data, Mapping):
        trace = data.get("trace")
        if not isinstance(trace, list):
            raise BTError(
                "expected a replay file (JSON lines) or the output of 'btc run --json --trace'"
                ' (an object with a "trace" list)',
                filename=filename,
                key="trace",
            )
        return list(trace)
    records = []
    for number, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        record = decode(line, error=BTError, filename=filename, line=number)
        if not isinstance(record, Mapping):
            raise BTError("each line must be a JSON object", filename=filename, line=number)
        records.append(record)
    return records


# ---------------------------------------------------------------------------------------------
# The text view


_MARK = {"success": "✓", "failure": "✕", "running": "*"}


def node_label(node: ast.Node) -> str:
    """A node as one line of source: ``sequence*``, ``parallel(2)``, ``move_to("bin")``."""
    if isinstance(node, ast.Sequence | ast.Fallback):
        return node.keyword + ("*" if node.memory else "")
    if isinstance(node, ast.Parallel):
        return f"parallel({node.threshold})"
    if isinstance(node, ast.Leaf | ast.Decorator):
        if not node.args:
            return node.name
        from btc.formatter import format_value

        return f"{node.name}({', '.join(format_value(a) for a in node.args)})"
    return type(node).__name__


def status_text(
    obj: Any,
    statuses: Mapping[str, Any] | None = None,
    halted: Iterable[str] = (),
) -> str:
    """The tree as indented text with the status every node returned, like py_trees'
    ``unicode_tree(show_status=True)``: ``✓`` success, ``✕`` failure, ``*`` running, ``-``
    not ticked, ``(halted)`` halted.  ``obj`` is a traced tree or a recording interpreter (its
    last tick, unless ``statuses`` is given), or a module or node; referenced trees are shown
    in place."""
    program = getattr(obj, "program", None)
    if statuses is None:
        last = getattr(obj, "last_record", None)
        if last is not None:
            statuses, halted = last.statuses, last.halted
    names = {k: _status_value(v) for k, v in (statuses or {}).items()}
    stopped = set(halted)
    if program is not None:
        trees = program.trees
        root = program.root
    else:
        module = as_module(obj)
        trees = {t.name: t for t in module.trees}
        root = module.root
    lines = [f"tree {root.name}"]
    numbering = ast.Numbering()
    # (node, its id, tree name, depth and preorder number in that tree's body, prefix, last
    # child?) — iterative, so deep trees print; ids as btc.names (one rule for all).
    stack = [(root.body, node_id(root.name, ()), root.name, 0, 0, "", True)]
    while stack:
        node, nid, tree, depth, number, prefix, last = stack.pop()
        mark = _MARK.get(names.get(nid, ""), "-")
        note = " (halted)" if nid in stopped else ""
        lines.append(f"{prefix}{'└─ ' if last else '├─ '}{node_label(node)}  {mark}{note}")
        inner = prefix + ("   " if last else "│  ")
        if isinstance(node, ast.Leaf) and node.name in trees:
            top = node_id(node.name, ())
            stack.append((trees[node.name].body, top, node.name, 0, 0, inner, True))
            continue
        children = node.children
        offsets = numbering.offsets(node) if children else ()
        for i in range(len(children) - 1, -1, -1):
            at = number + offsets[i]
            kid = child_id(tree, nid, i, depth + 1, at)
            stack.append((children[i], kid, tree, depth + 1, at, inner, i == len(children) - 1))
    return "\n".join(lines) + "\n"


def _status_value(value: Any) -> str:
    if isinstance(value, Status):
        return value.value
    return str(value).lower()
