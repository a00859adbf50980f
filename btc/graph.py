"""Trees as networkx graphs, and the figures of ``btc stats`` (its command: btc.cli.stats).

:func:`to_networkx` gives a :class:`networkx.DiGraph` with one node per AST node, ids as in
:mod:`btc.render` (``main:`` for the body of ``main``, ``main:0.1`` below it, ``main:~N`` more
than ``btc.names.MAX_ADDRESS`` levels down: :mod:`btc.names`), and edges from
parent to child carrying ``order`` (the child's index), so ``children(graph, node)`` recovers the
order.  Node attributes: ``kind`` (``sequence``, ``fallback``, ``parallel``, ``decorator``,
``action``, ``condition``, ``tree`` for a reference), ``name``, ``args``, ``label`` (the glyph
or text the picture shows), ``tree``, ``address`` (the child indices below the tree's body;
None more than ``MAX_ADDRESS`` levels down, where ``number`` is the node's preorder number),
and ``memory`` / ``threshold`` / ``target`` (the referenced tree's body id) where they apply.
``graph.graph["root"]`` is the root tree's body id and ``graph.graph["trees"]`` maps tree names
to body ids.

    btc stats mario.bt          # node counts by kind, depth, leaves used, subtree reuse
    btc stats mario.bt --json
"""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Iterable
from typing import Any

import networkx as nx

from btc import names
from btc.ast import (
    Control,
    Decorator,
    Fallback,
    Leaf,
    Module,
    Node,
    Numbering,
    Parallel,
    Sequence,
    depth,
)
from btc.kinds import leaf_kinds
from btc.names import child_id, node_id
from btc.parser import as_module
from btc.render import control_label, leaf_label
from btc.vocabulary import Vocabulary

__all__ = ["to_networkx", "children", "stats", "format_stats"]


def _kind_of(node: Node, kind, unknown: str = "action") -> str:
    if isinstance(node, Sequence):
        return "sequence"
    if isinstance(node, Fallback):
        return "fallback"
    if isinstance(node, Parallel):
        return "parallel"
    if isinstance(node, Decorator):
        return "decorator"
    if isinstance(node, Leaf):
        k = kind(node.name)
        if k in ("condition", "tree"):
            return k
        return "action" if k == "action" else unknown
    raise TypeError(f"a {type(node).__name__} cannot stand inside a tree")


def to_networkx(
    obj: Any,
    vocabularies: Iterable[Vocabulary] = (),
    *,
    base_path: str | os.PathLike | None = None,
) -> nx.DiGraph:
    """A DiGraph of every tree of a module (or of one node, as the tree ``main``)."""
    module = as_module(obj)
    kind = leaf_kinds(module, vocabularies, base_path)
    graph = nx.DiGraph()
    tree_names = {t.name for t in module.trees}
    max_address = names.MAX_ADDRESS  # read at each call (tests lower it)
    graph.graph["trees"] = {t.name: node_id(t.name, ()) for t in module.trees}
    graph.graph["root"] = node_id(module.root.name, ()) if module.trees else None
    numbering = Numbering()
    for t in module.trees:
        # (node, address or None past MAX_ADDRESS, depth below the body, index in its parent,
        # its id, its preorder number, the parent's id): no tuple grows past MAX_ADDRESS, so a
        # 10,000-deep tree costs memory linear in its size, as its ids do.
        top = node_id(t.name, ())
        stack: list[tuple[Node, tuple[int, ...] | None, int, int, str, int, str | None]] = [
            (t.body, (), 0, 0, top, 0, None)
        ]
        while stack:
            node, address, depth, index, nid, number, up = stack.pop()
            k = _kind_of(node, kind)
            attrs: dict[str, Any] = {"kind": k, "tree": t.name, "address": address}
            if address is None:
                attrs["number"] = number
            if isinstance(node, Control):
                attrs.update(name=node.keyword, args=(), label=control_label(node))
                if isinstance(node, Parallel):
                    attrs["threshold"] = node.threshold
                attrs["memory"] = node.memory
            else:
                attrs.update(name=node.name, args=node.args, label=leaf_label(node.name, node.args))
                if k == "tree" and node.name in tree_names:
                    attrs["target"] = node_id(node.name, ())
            graph.add_node(nid, **attrs)
            if up is not None:
                graph.add_edge(up, nid, order=index)
            kids = node.children
            offsets = numbering.offsets(node) if kids else ()
            for i in range(len(kids) - 1, -1, -1):
                at = number + offsets[i]
                kid = child_id(t.name, nid, i, depth + 1, at)
                below = address + (i,) if address is not None and depth < max_address else None
                stack.append((kids[i], below, depth + 1, i, kid, at, nid))
    return graph


def children(graph: nx.DiGraph, node: str) -> list[str]:
    """The children of ``node`` in their left-to-right order."""
    return sorted(graph.successors(node), key=lambda c: graph.edges[node, c]["order"])


# ---------------------------------------------------------------------------------------------
# Statistics


def _compact(node: Node) -> str:
    from btc.formatter import format as format_source

    return format_source(node, width=10**9)


def _walk_module(module: Module, kind, unknown: str = "action") -> dict[str, Any]:
    """One iterative pass over every tree: nodes as integers (parent, child index, tree), so a
    10,000-deep tree costs 10,000 steps and no address strings are built (docstring of
    :func:`stats`)."""
    nodes: list[Node] = []
    parent: list[int] = []
    index: list[int] = []
    tree_of: list[str] = []
    kinds: list[str] = []
    for t in module.trees:
        stack: list[tuple[Node, int, int]] = [(t.body, -1, 0)]
        while stack:
            node, up, i = stack.pop()
            nodes.append(node)
            parent.append(up)
            index.append(i)
            tree_of.append(t.name)
            kinds.append(_kind_of(node, kind, unknown))
            me = len(nodes) - 1
            kids = node.children
            for j in range(len(kids) - 1, -1, -1):
                stack.append((kids[j], me, j))
    return {"nodes": nodes, "parent": parent, "index": index, "tree": tree_of, "kind": kinds}


def _address_id(walk: dict[str, Any], i: int) -> str:
    """The render id (``main:0.1``, or ``main:~N`` deeper than btc.names.MAX_ADDRESS) of node
    ``i``: built only for the nodes a report names.  The walk is in preorder, tree by tree,
    so a node's preorder number in its tree is its distance from the tree's body."""
    path = []
    parent, index = walk["parent"], walk["index"]
    node = i
    while parent[i] >= 0:
        path.append(index[i])
        i = parent[i]
    if len(path) > names.MAX_ADDRESS:
        return names.numbered_id(walk["tree"][i], node - i)
    return node_id(walk["tree"][i], reversed(path))


def _expanded_depth(module: Module, kind, root: str) -> int | None:
    """Depth of ``root`` with references replaced by the trees they name (a reference counts as
    its tree's depth); None if references are recursive.  Each tree is measured once."""
    trees = {t.name: t for t in module.trees}
    memo: dict[str, int | None] = {}
    on_path: set[str] = set()
    # Iterative depth-first search over the reference graph, post-order.
    stack: list[tuple[str, list[str]]] = []

    def refs(name: str) -> list[str]:
        return [
            n.name
            for n in walk_nodes(trees[name].body)
            if isinstance(n, Leaf) and n.name in trees and kind(n.name) == "tree"
        ]

    stack.append((root, refs(root)))
    on_path.add(root)
    while stack:
        name, todo = stack[-1]
        if todo:
            target = todo.pop()
            if target in memo:
                continue
            if target in on_path:
                return None
            on_path.add(target)
            stack.append((target, refs(target)))
            continue
        stack.pop()
        on_path.discard(name)
        best = 0
        work = [(trees[name].body, 1)]
        while work:
            node, d = work.pop()
            if isinstance(node, Leaf) and node.name in memo and kind(node.name) == "tree":
                inner = memo[node.name]
                if inner is None:
                    best = None
                    break
                best = max(best, d - 1 + inner)
                continue
            best = max(best, d)
            work.extend((c, d + 1) for c in node.children)
        memo[name] = best
    return memo[root]


def walk_nodes(node: Node) -> Iterable[Node]:
    stack = [node]
    while stack:
        n = stack.pop()
        yield n
        stack.extend(n.children)


def stats(obj: Any, vocabularies: Iterable[Vocabulary] = (), *, base_path=None) -> dict[str, Any]:
    """Node counts by kind, depths, leaves used, repeated subtrees and tree references.

    A leaf whose kind neither the vocabularies, the module's imports nor its ``# xml`` lines
    give is counted as ``"unknown"`` in ``by_kind`` (not as an action) and listed in
    ``unknown_leaves`` (name, line and column of its first use, uses), issue 24.

    Linear in the size of the module: nodes are numbered in one iterative pass and ids are
    written only for the nodes the report names (issue 13: address strings per node made a
    10,000-deep tree cost 23 s and 788 MB)."""
    module = as_module(obj)
    known = leaf_kinds(module, vocabularies, base_path)
    directives = _directive_kinds(module)

    def kind(name: str) -> str | None:
        return known(name) or directives.get(name)

    # A leaf nobody describes is counted as "unknown", not as an action (issue 24), and
    # listed under "unknown_leaves" with its first use, so btc stats can say so.
    walk = _walk_module(module, kind, "unknown")
    nodes, kinds = walk["nodes"], walk["kind"]
    by_kind = Counter(kinds)
    leaves: Counter = Counter()
    leaf_names: Counter = Counter()
    unknown: dict[str, dict[str, Any]] = {}
    for node, k in zip(nodes, kinds, strict=True):
        if k in ("action", "condition", "unknown"):
            leaves[leaf_label(node.name, node.args)] += 1
            leaf_names[node.name] += 1
        if k == "unknown":
            found = unknown.get(node.name)
            if found is None:
                span = node.span
                unknown[node.name] = {
                    "name": node.name,
                    "line": span.line if span is not None else None,
                    "column": span.column if span is not None else None,
                    "uses": 1,
                }
            else:
                found["uses"] += 1
    depths = {t.name: depth(t.body) for t in module.trees}
    root = module.root.name if module.trees else None
    expanded = _expanded_depth(module, kind, root) if root is not None else None

    # Sizes in post-order: children are numbered after their parent.
    sizes = [1] * len(nodes)
    parent = walk["parent"]
    for i in range(len(nodes) - 1, -1, -1):
        if parent[i] >= 0:
            sizes[parent[i]] += sizes[i]
    kids_of: dict[int, list[int]] = {}
    for i, up in enumerate(parent):
        if up >= 0:
            kids_of.setdefault(up, []).append(i)

    # Identical subtrees (two nodes or more) that occur more than once; only the largest ones,
    # not the pieces of a repeated subtree that repeat only because it does.
    occurrences: dict[Node, list[int]] = {}
    for i, node in enumerate(nodes):
        if node.children:
            occurrences.setdefault(node, []).append(i)
    groups = [(n, ids) for n, ids in occurrences.items() if len(ids) > 1]
    named = {i: _address_id(walk, i) for _, ids in groups for i in ids}
    repeated = sorted(
        ((n, sorted(ids, key=named.__getitem__)) for n, ids in groups),
        key=lambda item: (-sizes[item[1][0]], [named[i] for i in item[1]]),
    )
    covered = [False] * len(nodes)
    reuse = []
    for node, ids in repeated:
        free = [i for i in ids if not covered[i]]
        if len(free) > 1:
            reuse.append(
                {
                    "subtree": _compact(node),
                    "nodes": sizes[ids[0]],
                    "count": len(ids),
                    "at": [named[i] for i in ids],
                }
            )
            for i in free:  # cover the subtree: each node is marked once in all
                todo = [i]
                while todo:
                    j = todo.pop()
                    if covered[j]:
                        continue
                    covered[j] = True
                    todo.extend(kids_of.get(j, ()))

    references: dict[str, list[str]] = {t.name: [] for t in module.trees}
    calls: dict[str, list[str]] = {t.name: [] for t in module.trees}
    for i, (node, k) in enumerate(zip(nodes, kinds, strict=True)):
        if k == "tree":
            references.setdefault(node.name, []).append(_address_id(walk, i))
            calls[walk["tree"][i]].append(node.name)
    reached = set()
    if root is not None:
        todo = [root]
        while todo:
            name = todo.pop()
            if name in reached or name not in calls:
                continue
            reached.add(name)
            todo.extend(calls[name])
    return {
        "file": module.filename,
        "trees": len(module.trees),
        "root": root,
        "nodes": len(nodes),
        "by_kind": dict(sorted(by_kind.items())),
        "depth": depths,
        "expanded_depth": expanded,
        "leaves": dict(sorted(leaves.items(), key=lambda kv: (-kv[1], kv[0]))),
        "leaf_names": dict(sorted(leaf_names.items(), key=lambda kv: (-kv[1], kv[0]))),
        "reuse": reuse,
        "references": {name: sorted(ids) for name, ids in sorted(references.items())},
        "unused_trees": [t.name for t in module.trees if t.name not in reached],
        "unknown_leaves": list(unknown.values()),
    }


def _directive_kinds(module: Module) -> dict[str, str]:
    """The kinds the ``# xml NAME: KIND(...)`` lines of ``module`` give leaves."""
    if not module.comments:
        return {}
    from btc.convert.xml.directives import parse_directives

    return {
        name: "tree" if model.kind == "subtree" else model.kind
        for name, model in parse_directives(module.comments).items()
        if model.kind in ("action", "condition", "subtree")
    }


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
