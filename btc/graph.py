"""Trees as networkx graphs, and ``btc stats``.

:func:`to_networkx` gives a :class:`networkx.DiGraph` with one node per AST node, ids as in
:mod:`btc.render` (``main:`` for the body of ``main``, ``main:0.1`` below it), and edges from
parent to child carrying ``order`` (the child's index), so ``children(graph, node)`` recovers the
order.  Node attributes: ``kind`` (``sequence``, ``fallback``, ``parallel``, ``decorator``,
``action``, ``condition``, ``tree`` for a reference), ``name``, ``args``, ``label`` (the glyph
or text the picture shows), ``tree``, ``address``, and ``memory`` / ``threshold`` / ``target``
(the referenced tree's body id) where they apply.  ``graph.graph["root"]`` is the root tree's
body id and ``graph.graph["trees"]`` maps tree names to body ids.

    btc stats mario.bt          # node counts by kind, depth, leaves used, subtree reuse
    btc stats mario.bt --json
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections import Counter
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import networkx as nx

from btc.ast import (
    Control,
    Decorator,
    Fallback,
    Leaf,
    Module,
    Node,
    Parallel,
    Sequence,
    TreeDef,
    depth,
    size,
)
from btc.kinds import leaf_kinds
from btc.render import control_label, leaf_label, node_id
from btc.vocabulary import Vocabulary, add_vocab_option, vocabularies_from

__all__ = ["to_networkx", "children", "stats", "format_stats", "configure", "execute"]


def _as_module(obj: Any) -> Module:
    if isinstance(obj, Module):
        return obj
    if isinstance(obj, TreeDef):
        return Module((), (obj,))
    if isinstance(obj, Node):
        return Module((), (TreeDef("main", obj),))
    module = getattr(obj, "module", None)
    if isinstance(module, Module):
        return module
    raise TypeError(f"expected a btc node, module or compiled tree, not {type(obj).__name__}")


def _kind_of(node: Node, kind) -> str:
    if isinstance(node, Sequence):
        return "sequence"
    if isinstance(node, Fallback):
        return "fallback"
    if isinstance(node, Parallel):
        return "parallel"
    if isinstance(node, Decorator):
        return "decorator"
    if isinstance(node, Leaf):
        return kind(node.name) if kind(node.name) in ("condition", "tree") else "action"
    raise TypeError(f"a {type(node).__name__} cannot stand inside a tree")


def to_networkx(
    obj: Any,
    vocabularies: Iterable[Vocabulary] = (),
    *,
    base_path: str | os.PathLike | None = None,
) -> nx.DiGraph:
    """A DiGraph of every tree of a module (or of one node, as the tree ``main``)."""
    module = _as_module(obj)
    kind = leaf_kinds(module, vocabularies, base_path)
    graph = nx.DiGraph()
    names = {t.name for t in module.trees}
    graph.graph["trees"] = {t.name: node_id(t.name, ()) for t in module.trees}
    graph.graph["root"] = node_id(module.root.name, ()) if module.trees else None
    for t in module.trees:
        stack: list[tuple[Node, tuple[int, ...]]] = [(t.body, ())]
        while stack:
            node, address = stack.pop()
            nid = node_id(t.name, address)
            k = _kind_of(node, kind)
            attrs: dict[str, Any] = {"kind": k, "tree": t.name, "address": address}
            if isinstance(node, Control):
                attrs.update(name=node.keyword, args=(), label=control_label(node))
                if isinstance(node, Parallel):
                    attrs["threshold"] = node.threshold
                attrs["memory"] = node.memory
            else:
                attrs.update(name=node.name, args=node.args, label=leaf_label(node.name, node.args))
                if k == "tree" and node.name in names:
                    attrs["target"] = node_id(node.name, ())
            graph.add_node(nid, **attrs)
            if address:
                graph.add_edge(node_id(t.name, address[:-1]), nid, order=address[-1])
            for i in range(len(node.children) - 1, -1, -1):
                stack.append((node.children[i], address + (i,)))
    return graph


def children(graph: nx.DiGraph, node: str) -> list[str]:
    """The children of ``node`` in their left-to-right order."""
    return sorted(graph.successors(node), key=lambda c: graph.edges[node, c]["order"])


# ---------------------------------------------------------------------------------------------
# Statistics


def _compact(node: Node) -> str:
    from btc.formatter import format as format_source

    return format_source(node, width=10**9)


def _expanded_depth(graph: nx.DiGraph, start: str) -> int | None:
    """Depth of ``start`` with references replaced by the trees they name; None if recursive."""
    memo: dict[str, int | None] = {}
    on_path: set[str] = set()

    def body_depth(top: str) -> int | None:
        if top in memo:
            return memo[top]
        if top in on_path:
            return None
        on_path.add(top)
        # depth of each node = 1 + max over children; references add their tree's depth - 1
        order = list(nx.dfs_preorder_nodes(graph, top))
        depth_of: dict[str, int | None] = {}
        for n in reversed(order):
            target = graph.nodes[n].get("target")
            if target is not None:
                inner = body_depth(target)
                depth_of[n] = None if inner is None else inner
                continue
            kids = list(graph.successors(n))
            values = [depth_of[c] for c in kids]
            depth_of[n] = None if any(v is None for v in values) else 1 + max(values, default=0)
        best = depth_of[top]
        on_path.discard(top)
        memo[top] = best
        return best

    return body_depth(start)


def stats(obj: Any, vocabularies: Iterable[Vocabulary] = (), *, base_path=None) -> dict[str, Any]:
    """Node counts by kind, depths, leaves used, repeated subtrees and tree references."""
    module = _as_module(obj)
    graph = to_networkx(module, vocabularies, base_path=base_path)
    by_kind = Counter(d["kind"] for _, d in graph.nodes(data=True))
    leaves = Counter(
        d["label"] for _, d in graph.nodes(data=True) if d["kind"] in ("action", "condition")
    )
    leaf_names = Counter(
        d["name"] for _, d in graph.nodes(data=True) if d["kind"] in ("action", "condition")
    )
    depths = {t.name: depth(t.body) for t in module.trees}
    root = module.root.name if module.trees else None
    expanded = _expanded_depth(graph, node_id(root, ())) if root is not None else None

    # Identical subtrees (two nodes or more) that occur more than once; only the largest ones,
    # not the pieces of a repeated subtree that repeat only because it does.
    occurrences: dict[Node, list[str]] = {}
    for t in module.trees:
        stack: list[tuple[Node, tuple[int, ...]]] = [(t.body, ())]
        while stack:
            node, address = stack.pop()
            if node.children:
                occurrences.setdefault(node, []).append(node_id(t.name, address))
            for i, c in enumerate(node.children):
                stack.append((c, address + (i,)))
    repeated = sorted(
        ((n, sorted(ids)) for n, ids in occurrences.items() if len(ids) > 1),
        key=lambda item: (-size(item[0]), item[1]),
    )
    covered: set[str] = set()
    reuse = []
    for node, ids in repeated:
        free = [i for i in ids if not _inside(i, covered)]
        if len(free) > 1:
            reuse.append(
                {"subtree": _compact(node), "nodes": size(node), "count": len(ids), "at": ids}
            )
            covered.update(free)

    references: dict[str, list[str]] = {t.name: [] for t in module.trees}
    for n, d in graph.nodes(data=True):
        if d["kind"] == "tree":
            references.setdefault(d["name"], []).append(n)
    reached = set()
    if root is not None:
        todo = [root]
        while todo:
            name = todo.pop()
            if name in reached or name not in graph.graph["trees"]:
                continue
            reached.add(name)
            top = graph.graph["trees"][name]
            todo.extend(
                graph.nodes[n]["name"]
                for n in nx.dfs_preorder_nodes(graph, top)
                if graph.nodes[n]["kind"] == "tree"
            )
    return {
        "file": module.filename,
        "trees": len(module.trees),
        "root": root,
        "nodes": graph.number_of_nodes(),
        "by_kind": dict(sorted(by_kind.items())),
        "depth": depths,
        "expanded_depth": expanded,
        "leaves": dict(sorted(leaves.items(), key=lambda kv: (-kv[1], kv[0]))),
        "leaf_names": dict(sorted(leaf_names.items(), key=lambda kv: (-kv[1], kv[0]))),
        "reuse": reuse,
        "references": {name: sorted(ids) for name, ids in sorted(references.items())},
        "unused_trees": [t.name for t in module.trees if t.name not in reached],
    }


def _inside(node: str, covered: set[str]) -> bool:
    tree, _, address = node.partition(":")
    parts = address.split(".") if address else []
    for k in range(len(parts), -1, -1):
        if f"{tree}:{'.'.join(parts[:k])}" in covered:
            return True
    return False


def format_stats(s: dict[str, Any]) -> str:
    """The human-readable report of :func:`stats`."""
    lines = [
        f"{s['file'] or '<module>'}: {s['trees']} tree{'s' if s['trees'] != 1 else ''},"
        f" {s['nodes']} nodes, root {s['root']}"
    ]
    lines.append("nodes by kind:")
    width = max((len(k) for k in s["by_kind"]), default=0)
    lines += [f"  {k:<{width}}  {v}" for k, v in s["by_kind"].items()]
    depth_text = ", ".join(f"{name} {d}" for name, d in s["depth"].items())
    expanded = s["expanded_depth"]
    lines.append(
        f"depth: {depth_text}; with references expanded: "
        + (str(expanded) if expanded is not None else "unbounded (recursive)")
    )
    total = sum(s["leaves"].values())
    lines.append(f"leaves used: {len(s['leaves'])} distinct, {total} uses")
    width = max((len(k) for k in s["leaves"]), default=0)
    lines += [f"  {k:<{width}}  {v}" for k, v in s["leaves"].items()]
    if s["reuse"]:
        lines.append("repeated subtrees:")
        for r in s["reuse"]:
            lines.append(
                f"  {r['count']}x  {r['subtree']}  ({r['nodes']} nodes; at {', '.join(r['at'])})"
            )
    else:
        lines.append("repeated subtrees: none")
    refs = {name: ids for name, ids in s["references"].items() if ids}
    if refs:
        lines.append("tree references:")
        for name, ids in refs.items():
            lines.append(f"  {name}  {len(ids)}  (from {', '.join(ids)})")
    else:
        lines.append("tree references: none")
    if s["unused_trees"]:
        lines.append(f"trees the root never uses: {', '.join(s['unused_trees'])}")
    return "\n".join(lines) + "\n"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="a .bt file (or BehaviorTree.CPP .xml, btc .json)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_vocab_option(parser)


def execute(args: argparse.Namespace) -> int:
    from btc.convert import load

    module = load(args.file)
    result = stats(module, vocabularies_from(args), base_path=Path(args.file).parent)
    result["file"] = os.fspath(args.file)
    if args.json:
        sys.stdout.write(json.dumps(result, indent=2, ensure_ascii=False) + "\n")
    else:
        sys.stdout.write(format_stats(result))
    return 0
