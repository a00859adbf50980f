"""Pictures of trees: DOT text, and SVG/PNG/PDF through graphviz's ``dot``.

The glyphs are the paper's (Colledanchise, Parasuraman and Ögren, "Learning of Behavior Trees for
Autonomous Agents", section II, figure 1): a fallback is a box labelled ``?``, a sequence ``→``,
a parallel ``⇉`` with its threshold m, a decorator a rhombus labelled with its policy, an action a
box, a condition an ellipse, and the root ``∅`` on top.  Memory (non-reactive) variants carry a
``*`` (``→*``), as in the source language.  A reference to another tree of the file is a dashed
box linked to that tree's cluster, or, with ``expand=True``, the referenced body drawn in place.

Node ids are ``TREE:ADDRESS`` (the address is the child indices joined by ``.``, empty for the
tree's body), or ``TREE:~N`` for a node more than ``btc.names.MAX_ADDRESS`` (100) levels deep,
``N`` its preorder number in the tree's body (:mod:`btc.names`): the ids ``btc run --json
--trace`` uses, so a trace colours a picture directly, deep nodes included, and the DOT text is
the same on every run (the golden tests rely on it) and linear in the size of the tree.  With
``--expand``, a referenced body drawn in place has DOT ids prefixed by the reference's; past
:data:`MAX_ID` characters (a long chain of expansions) the DOT id is a serial one (``~17``),
and the node is still coloured by its own id.

    btc render mario.bt -o mario.svg --highlight run.json --tick 120
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from btc.ast import (
    Control,
    Decorator,
    Leaf,
    Module,
    Node,
    Numbering,
    Parallel,
    Sequence,
    TreeDef,
    size,
)
from btc.errors import BTError
from btc.files import write_atomic
from btc.formatter import format_value
from btc.kinds import leaf_kinds
from btc.names import child_id, node_id
from btc.parser import as_module
from btc.status import Status
from btc.vocabulary import Vocabulary

__all__ = [
    "to_dot",
    "to_svg",
    "render",
    "run_dot",
    "picture",
    "load_statuses",
    "leaf_label",
    "control_label",
    "node_id",  # btc.names.node_id, re-exported
    "FORMATS",
    "STATUS_COLOURS",
]

#: Output formats by file extension; ``dot`` is written by btc itself, the others by graphviz.
FORMATS = ("dot", "svg", "png", "pdf")

#: Fill colours of ``--highlight``: the status a node returned on the chosen tick.
STATUS_COLOURS: dict[str, str] = {
    "success": "#9be29b",
    "failure": "#f28b82",
    "running": "#fdc35e",
}
#: Nodes that were not ticked on the chosen tick.
NOT_TICKED = "#e6e6e6"

INSTALL_HINT = (
    "graphviz's 'dot' program is needed for this format; install graphviz "
    "(Debian/Ubuntu: apt-get install graphviz; macOS: brew install graphviz; "
    "conda: conda install graphviz), or write a .dot file instead"
)

_FONT = "Helvetica,Arial,sans-serif"
# Compact nodes and tight spacing keep a 200-node tree on a screen; dot's defaults
# (nodesep 0.25 in, ranksep 0.5 in, 0.75 x 0.5 in nodes) are twice as wide.
_HEADER = (
    "digraph btc {\n"
    "  graph [ordering=out, rankdir=TB, nodesep=0.12, ranksep=0.3, compound=true,"
    f' fontname="{_FONT}", fontsize=10];\n'
    f'  node [fontname="{_FONT}", fontsize=10, height=0.3, width=0.3, margin="0.06,0.03"];\n'
    "  edge [arrowhead=none, penwidth=0.8];"
)


# ---------------------------------------------------------------------------------------------
# Labels


def leaf_label(name: str, args: Iterable[Any]) -> str:
    """``enemy(1, 0)``; a leaf without arguments is its bare name."""
    args = tuple(args)
    if not args:
        return name
    return f"{name}({', '.join(format_value(a) for a in args)})"


def control_label(node: Control) -> str:
    """The paper's glyph of a control node: ``?``, ``→``, ``⇉ m``; ``*`` marks memory."""
    if isinstance(node, Parallel):
        return f"⇉{'*' if node.memory else ''} {node.threshold}"
    glyph = "→" if isinstance(node, Sequence) else "?"
    return glyph + ("*" if node.memory else "")


def _quote(text: str) -> str:
    # A DOT quoted string: only '"' needs escaping for the parser, but graphviz then reads
    # backslash escapes (\n, \l, \N, ...) in labels, so a literal backslash is doubled.
    text = text.replace("\\", "\\\\").replace('"', '\\"')
    return '"' + text.replace("\n", "\\n").replace("\r", "\\r") + '"'


#: ``--expand`` draws at most max(EXPAND_FACTOR x the nodes of the file, EXPAND_FLOOR) nodes.
EXPAND_FACTOR = 4
EXPAND_FLOOR = 10_000
#: Nodes whose DOT id (an expansion prefix and the node's id) would be longer than this get a
#: serial DOT id (``~17``); their status id stays theirs.
MAX_ID = 400


# ---------------------------------------------------------------------------------------------
# Statuses (--highlight)


def _status_name(value: Any) -> str | None:
    if isinstance(value, Status):
        return value.value
    if isinstance(value, str) and value.lower() in STATUS_COLOURS:
        return value.lower()
    return None


def load_statuses(
    data: Mapping[str, Any] | str, tick: int | None = None, *, filename: str | None = None
) -> dict[str, str]:
    """Node id -> status name on tick ``tick`` (default: the last tick) of a recorded run: a
    replay file of :class:`btc.trace.Recorder` (JSON lines ``{"tick": k, "nodes": {...}}``) or a
    ``btc run --json --trace`` result ``{"trace": [{"tick": k, "nodes": {"main:": ...}}, ...]}``.

    ``data`` is the parsed object or its text.
    """
    if isinstance(data, str):
        from btc.trace import read_replay

        data = {"trace": read_replay(data, filename=filename)}
    if not isinstance(data, Mapping) or not isinstance(data.get("trace"), list):
        raise BTError(
            "expected the output of 'btc run --json --trace' (an object with a \"trace\" list)",
            filename=filename,
            key="trace",
        )
    trace = data["trace"]
    if not trace:
        raise BTError("the trace has no ticks", filename=filename, key="trace")
    entries: dict[int, Mapping] = {}
    for i, entry in enumerate(trace):
        if not isinstance(entry, Mapping) or not isinstance(entry.get("nodes"), Mapping):
            raise BTError(
                'each tick must be an object with a "nodes" object',
                filename=filename,
                key=f"trace[{i}]",
            )
        k = entry.get("tick", i)
        if isinstance(k, bool) or not isinstance(k, int):
            raise BTError(
                "a tick number must be an integer", filename=filename, key=f"trace[{i}].tick"
            )
        entries[k] = entry
    if tick is None:
        chosen = trace[-1]
    elif tick in entries:
        chosen = entries[tick]
    else:
        raise BTError(
            f"no tick {tick} in the trace (it has ticks {min(entries)}..{max(entries)})",
            filename=filename,
            key="trace",
        )
    statuses: dict[str, str] = {}
    for node, value in chosen["nodes"].items():
        name = _status_name(value)
        if name is None:
            raise BTError(
                f"status {value!r} of node {node!r} is not success, failure or running",
                filename=filename,
                key="trace",
            )
        statuses[str(node)] = name
    return statuses


# ---------------------------------------------------------------------------------------------
# DOT


def _module_of(obj: Any) -> tuple[Module | None, Node | None]:
    """(module, bare node): a module to draw tree by tree (:func:`btc.parser.as_module`), or a
    lone node, drawn under the root without a tree around it."""
    if isinstance(obj, Node) and not isinstance(obj, Module | TreeDef):
        return None, obj
    return as_module(obj), None


def _references(body: Node, kind: Callable[[str], str | None]) -> list[str]:
    names = []
    stack = [body]
    while stack:
        n = stack.pop()
        if isinstance(n, Leaf) and kind(n.name) == "tree":
            names.append(n.name)
        stack.extend(reversed(n.children))
    return names


def _reachable(module: Module, start: str, kind: Callable[[str], str | None]) -> list[str]:
    """Trees reachable from ``start`` by references, ``start`` first, in discovery order."""
    trees = {t.name: t for t in module.trees}
    seen = [start]
    known = {start}
    i = 0
    while i < len(seen):
        for name in _references(trees[seen[i]].body, kind):
            if name in trees and name not in known:
                seen.append(name)
                known.add(name)
        i += 1
    return seen


def _chain(chain: tuple | None) -> Iterable[tuple[str, str]]:
    """The (tree, top DOT id) pairs of an expansion chain, innermost first.  A chain is a linked
    list ``(tree, top, outer)``, so entering a tree costs O(1), not a copy of the chain."""
    while chain is not None:
        yield chain[0], chain[1]
        chain = chain[2]


class _DotWriter:
    """Writes the node and edge statements of one drawing."""

    def __init__(
        self,
        kind: Callable[[str], str | None],
        trees: Mapping[str, TreeDef],
        statuses: Mapping[str, str] | None,
        expand: bool,
        clustered: set[str],
    ) -> None:
        self.kind = kind
        self.trees = trees
        self.statuses = statuses
        self.expand = expand
        self.clustered = clustered  # trees drawn as clusters (reference targets)
        self.links: list[str] = []  # cross-cluster edges, written after all clusters
        self.serial = 0  # serial DOT ids of nodes in long chains of expansions
        self.numbering = Numbering()  # preorder numbers of deep nodes (btc.names)
        self._recursive: set[str] | None = None
        #: most nodes drawn (expanding references can multiply a file's size exponentially)
        self.limit: int | None = None
        self.filename: str | None = None
        self.count = 0
        #: (DOT id, parent's DOT id, label, shape) of every node drawn, in preorder: what
        #: _layout places when a picture is too big for dot's own layout
        self.placed: list[tuple[str, str | None, str, str]] = []
        self._drawn = ("", "box")  # label and shape of the last node statement

    def recursive(self) -> set[str]:
        """Trees on a cycle of references (only those can meet themselves while expanding)."""
        if self._recursive is None:
            import networkx as nx

            graph = nx.DiGraph()
            for name, t in self.trees.items():
                graph.add_node(name)
                for target in _references(t.body, self.kind):
                    if target in self.trees:
                        graph.add_edge(name, target)
            self._recursive = {
                n
                for component in nx.strongly_connected_components(graph)
                for n in component
                if len(component) > 1 or graph.has_edge(n, n)
            }
        return self._recursive

    def _serial(self) -> str:
        self.serial += 1
        return f"~{self.serial}"

    def _style(self, base: str, *ids: str) -> str:
        """Style attributes: ``base`` is the node's own style (``""``, ``"rounded,dashed"``);
        with statuses, ``filled`` is added and the colour is the first of ``ids`` found."""
        if self.statuses is None:
            return f', style="{base}"' if base else ""
        style = "filled" + ("," + base if base else "")
        for i in ids:
            status = self.statuses.get(i)
            if status is not None:
                return f', style="{style}", fillcolor="{STATUS_COLOURS[status]}"'
        return f', style="{style}", fillcolor="{NOT_TICKED}", fontcolor="#7a7a7a"'

    def tree(self, tree_name: str, body: Node, lines: list[str], indent: str) -> str:
        """Draw ``body`` of tree ``tree_name``; return the id of its top node."""
        top = node_id(tree_name, ())
        # Each entry: node, DOT id, status ids (the tree-local id first), depth and preorder
        # number in its own tree's body (btc.names), parent's DOT id, expansion chain ((tree,
        # top DOT id), ...), its own tree.
        stack: list[tuple[Node, str, tuple[str, ...], int, int, str | None, tuple, str]]
        stack = [(body, top, (top,), 0, 0, None, (tree_name, top, None), tree_name)]
        while stack:
            node, nid, sids, depth, number, parent, chain, local_tree = stack.pop()
            if (
                self.expand
                and isinstance(node, Leaf)
                and self.kind(node.name) == "tree"
                and node.name in self.trees
                and not (
                    node.name in self.recursive() and any(n == node.name for n, _ in _chain(chain))
                )
            ):
                # Draw the referenced body in place; its nodes take the referenced tree's
                # local ids for statuses, and a prefix keeps their DOT ids unique.
                inner = node.name
                inner_top = f"{nid}>{node_id(inner, ())}"
                if len(inner_top) > MAX_ID:  # a long chain of expansions: keep ids short
                    inner_top = self._serial()
                stack.append(
                    (
                        self.trees[inner].body,
                        inner_top,
                        # the trace may time the body or only the reference leaf
                        (node_id(inner, ()), *sids),
                        0,
                        0,
                        parent,
                        (inner, inner_top, chain),
                        inner,
                    )
                )
                continue
            self.count += 1
            if self.limit is not None and self.count > self.limit:
                raise BTError(
                    f"--expand would draw more than {self.limit:,} nodes (references expanded "
                    "at every use); draw without --expand, or one tree with --tree",
                    filename=self.filename,
                )
            lines.append(indent + self._node_statement(node, nid, sids, chain))
            self.placed.append((nid, parent, *self._drawn))
            if parent is not None:
                lines.append(f"{indent}{_quote(parent)} -> {_quote(nid)};")
            prefix = nid[: len(nid) - len(sids[0])] if nid.endswith(sids[0]) else None
            children = node.children
            offsets = self.numbering.offsets(node) if children else ()
            for i in range(len(children) - 1, -1, -1):
                at = number + offsets[i]
                # Short ids below MAX_ADDRESS levels (btc.names), so that the picture stays
                # linear in the size of the tree (addresses of a 10,000-deep tree: 100 MB).
                child_sid = child_id(local_tree, sids[0], i, depth + 1, at)
                child_nid = prefix + child_sid if prefix is not None else ""
                if not child_nid or len(child_nid) > MAX_ID:
                    child_nid = self._serial()
                stack.append(
                    (children[i], child_nid, (child_sid,), depth + 1, at, nid, chain, local_tree)
                )
        return top

    def _node_statement(self, node: Node, nid: str, sids: tuple[str, ...], chain: tuple) -> str:
        q = _quote
        if isinstance(node, Control):
            label = control_label(node)
            self._drawn = (label, "box")
            return f"{q(nid)} [label={q(label)}, shape=box{self._style('', *sids)}];"
        if isinstance(node, Decorator):
            label = leaf_label(node.name, node.args)
            self._drawn = (label, "diamond")
            return (
                f'{q(nid)} [label={q(label)}, shape=diamond, margin="0.02,0.02"'
                f"{self._style('', *sids)}];"
            )
        if isinstance(node, Leaf):
            kind = self.kind(node.name)
            label = leaf_label(node.name, node.args)
            self._drawn = (label, "ellipse" if kind == "condition" else "box")
            if kind == "tree":
                self._link(node.name, nid, chain)
                target_top = node_id(node.name, ())
                return (
                    f"{q(nid)} [label={q(label)}, shape=box, tooltip={q('tree ' + node.name)}"
                    f"{self._style('rounded,dashed', *sids, target_top)}];"
                )
            shape = "ellipse" if kind == "condition" else "box"
            return f"{q(nid)} [label={q(label)}, shape={shape}{self._style('', *sids)}];"
        raise TypeError(f"cannot draw a {type(node).__name__} inside a tree")

    def _link(self, name: str, nid: str, chain: tuple) -> None:
        for tree_name, top in _chain(chain) if name in self.recursive() else ():
            if tree_name == name:  # a recursive reference met while expanding: point back
                self.links.append(
                    f"  {_quote(nid)} -> {_quote(top)} [style=dashed, arrowhead=vee,"
                    " constraint=false];"
                )
                return
        if name in self.clustered:
            self.links.append(
                f"  {_quote(nid)} -> {_quote(node_id(name, ()))} [style=dashed, arrowhead=vee,"
                f" constraint=false, lhead={_quote('cluster_' + name)}];"
            )


def _drawing(
    obj: Any,
    *,
    tree: str | None = None,
    expand: bool = False,
    statuses: Mapping[str, Any] | None = None,
    vocabularies: Iterable[Vocabulary] = (),
    base_path: str | os.PathLike | None = None,
    kinds: Callable[[str], str | None] | None = None,
) -> tuple[list[str], _DotWriter]:
    """The DOT lines of :func:`to_dot` (all but the closing brace) and the writer that
    drew them, whose ``placed`` lists the nodes for :func:`_layout`."""
    module, bare = _module_of(obj)
    norm_statuses = None
    if statuses is not None:
        norm_statuses = {}
        for key, value in statuses.items():
            name = _status_name(value)
            if name is None:
                raise ValueError(f"status {value!r} of {key!r} is not a Status")
            norm_statuses[str(key)] = name
    lines = [_HEADER]
    if bare is not None:
        kind = kinds or leaf_kinds(Module(), vocabularies)
        writer = _DotWriter(kind, {}, norm_statuses, expand, set())
        lines.append('  "root" [label="∅", shape=box];')
        writer.placed.append(("root", None, "∅", "box"))
        top = writer.tree("", bare, lines, "  ")
        _adopt(writer.placed, "root")
        lines.append(f'  "root" -> {_quote(top)};')
        return lines, writer

    assert module is not None
    kind = kinds or leaf_kinds(module, vocabularies, base_path)
    trees = {t.name: t for t in module.trees}
    if not trees:
        raise BTError("there is no tree to draw", filename=module.filename)
    if tree is not None and tree not in trees:
        raise BTError(
            f"no tree named {tree!r} (the trees are {', '.join(trees)})", filename=module.filename
        )
    first = tree if tree is not None else module.root.name
    if expand:
        drawn = [first]
        if tree is None:  # trees the root never reaches are drawn on their own
            reached = set(_reachable(module, first, kind))
            drawn += [t.name for t in module.trees if t.name not in reached]
    elif tree is not None:
        drawn = _reachable(module, first, kind)
    else:
        drawn = [first] + [t.name for t in module.trees if t.name != first]
    clustered = set() if expand else set(drawn)
    writer = _DotWriter(kind, trees, norm_statuses, expand, clustered)
    if expand:
        source = sum(size(t.body) for t in module.trees)
        writer.limit = max(EXPAND_FACTOR * source, EXPAND_FLOOR)
        writer.filename = module.filename
    for name in drawn:
        lines.append(f"  subgraph {_quote('cluster_' + name)} {{")
        lines.append(
            f'    label={_quote("tree " + name)}; labeljust=l; style="rounded,dashed";'
            ' color="#9a9a9a"; fontcolor="#5a5a5a";'
        )
        writer.placed.append((f"{name}:caption", None, "tree " + name, "plaintext"))
        if name == first:
            root = f"{name}:root"
            lines.append(f'    {_quote(root)} [label="∅", shape=box];')
            writer.placed.append((root, None, "∅", "box"))
            top = writer.tree(name, trees[name].body, lines, "    ")
            _adopt(writer.placed, root)
            lines.append(f"    {_quote(root)} -> {_quote(top)};")
        else:
            writer.tree(name, trees[name].body, lines, "    ")
        lines.append("  }")
    lines.extend(writer.links)
    return lines, writer


def to_dot(
    obj: Any,
    *,
    tree: str | None = None,
    expand: bool = False,
    statuses: Mapping[str, Any] | None = None,
    vocabularies: Iterable[Vocabulary] = (),
    base_path: str | os.PathLike | None = None,
    kinds: Callable[[str], str | None] | None = None,
) -> str:
    """The DOT text of a node, a module, a tree definition or a compiled tree (``.module``).

    ``tree`` picks one tree of a module (and the trees it references, so the links have
    targets); ``expand`` draws referenced trees in place instead; ``statuses`` maps node ids
    (``main:0.1``) to ``"success"``/``"failure"``/``"running"`` (see :func:`load_statuses`) and
    colours the nodes, grey for nodes not in it.  ``kinds`` overrides how leaf names are
    resolved (default: :func:`btc.kinds.leaf_kinds` with ``vocabularies``).
    """
    lines, _ = _drawing(
        obj,
        tree=tree,
        expand=expand,
        statuses=statuses,
        vocabularies=vocabularies,
        base_path=base_path,
        kinds=kinds,
    )
    return "\n".join(lines) + "\n}\n"


def _adopt(placed: list[tuple[str, str | None, str, str]], root: str) -> None:
    """Make the top of the tree drawn right after ``root`` (it has no parent yet) its child."""
    for i in range(len(placed) - 1, -1, -1):
        nid, parent, label, shape = placed[i]
        if nid == root:
            break
        if parent is None:
            placed[i] = (nid, root, label, shape)


#: Pictures of more nodes than this are laid out by btc (:func:`_layout`, linear time) and
#: drawn by graphviz's ``neato -n2`` with straight edges: dot's own layout (network simplex and
#: spline routing) takes about 30 s for 10,000 nodes and more than 5 minutes for 100,000.
LARGE_DRAWING = 2_000
# The layout's sizes in points (graphviz's unit): 10 pt Helvetica is about 5.6 pt a character;
# nodes are at least 0.3 in (21.6 pt) wide with 0.06 in margins, as in _HEADER.
_CHAR, _MARGIN, _MIN_WIDTH, _GAP, _ROW = 5.6, 9.0, 21.6, 8.6, 43.2
_SHAPE_FACTOR = {"box": 1.0, "plaintext": 1.0, "ellipse": 1.3, "diamond": 1.6}


def _layout(placed: list[tuple[str, str | None, str, str]]) -> list[str]:
    """``pos`` statements for every node: an ordered-tree layout in linear time and without
    recursion (Knuth's simple one: leaves left to right in preorder, a parent centred over its
    first and last child, one row per depth), each drawn tree to the right of the previous one,
    its caption above its root."""
    children: dict[str, list[str]] = {}
    width: dict[str, float] = {}
    roots: list[str] = []
    captions: list[tuple[str, str]] = []  # (caption, the node drawn right after it)
    for i, (nid, parent, label, shape) in enumerate(placed):
        if shape == "plaintext":
            captions.append((nid, placed[i + 1][0]))
            continue
        longest = max(len(part) for part in label.split("\n"))
        width[nid] = max(_MIN_WIDTH, (_CHAR * longest + 2 * _MARGIN) * _SHAPE_FACTOR[shape])
        if parent is None:
            roots.append(nid)
        else:
            children.setdefault(parent, []).append(nid)
    x: dict[str, float] = {}
    depth: dict[str, int] = {}
    cursor = 0.0
    for root in roots:
        depth[root] = 0
        stack = [(root, False)]  # post-order: (node, whether its children are placed)
        while stack:
            nid, placed_kids = stack.pop()
            kids = children.get(nid, ())
            if kids and not placed_kids:
                stack.append((nid, True))
                for kid in reversed(kids):
                    depth[kid] = depth[nid] + 1
                    stack.append((kid, False))
                continue
            half = width[nid] / 2
            x[nid] = (x[kids[0]] + x[kids[-1]]) / 2 if kids else cursor + half
            cursor = max(cursor, x[nid] + half + _GAP)
        cursor += 4 * _GAP  # between drawn trees
    for caption, below in captions:  # "tree NAME", a row above the tree's top
        depth[caption] = depth[below] - 1
        x[caption] = x[below]
    deepest = max(depth.values(), default=0)
    return [
        f'  {_quote(nid)} [pos="{x[nid]:.1f},{(deepest - depth[nid]) * _ROW:.1f}!"];'
        for nid, *_ in placed
    ]


def picture(obj: Any, fmt: str, **options: Any) -> bytes:
    """The picture of ``obj`` in ``fmt`` (``svg``, ``png`` or ``pdf``; options as
    :func:`to_dot`): dot's layout, or, for more than :data:`LARGE_DRAWING` nodes, btc's tree
    layout drawn by ``neato -n2`` with straight edges (neato draws no clusters, so each tree's
    caption is a text node above it)."""
    lines, writer = _drawing(obj, **options)
    if len(writer.placed) <= LARGE_DRAWING:
        return run_dot("\n".join(lines) + "\n}\n", fmt)
    captions = [
        f'  {_quote(nid)} [label={_quote(label)}, shape=plaintext, fontcolor="#5a5a5a"];'
        for nid, _, label, shape in writer.placed
        if shape == "plaintext"
    ]
    text = "\n".join(lines + captions + _layout(writer.placed)) + "\n}\n"
    return run_dot(text, fmt, engine="neato", extra=("-n2", "-Gsplines=line"))


# ---------------------------------------------------------------------------------------------
# graphviz


def run_dot(dot_text: str, fmt: str, *, engine: str = "dot", extra: Iterable[str] = ()) -> bytes:
    """Lay out ``dot_text`` with graphviz's ``dot -T<fmt>`` (or another of its programs,
    ``engine``, with ``extra`` arguments) and return the output bytes."""
    exe = shutil.which(engine)
    if exe is None:
        raise BTError(INSTALL_HINT)
    try:
        done = subprocess.run(
            [exe, f"-T{fmt}", *extra],
            input=dot_text.encode("utf-8"),
            capture_output=True,
            check=False,
        )
    except OSError as e:
        raise BTError(f"cannot run graphviz's {engine}: {e.strerror or e}") from None
    if done.returncode != 0:
        message = done.stderr.decode("utf-8", "replace").strip() or f"exit code {done.returncode}"
        raise BTError(f"graphviz's {engine} failed: {message}")
    return done.stdout


def to_svg(obj: Any, **options: Any) -> str:
    """The SVG picture of ``obj`` (see :func:`to_dot` for the options); needs graphviz."""
    return picture(obj, "svg", **options).decode("utf-8")


def render(obj: Any, path: str | os.PathLike, **options: Any) -> None:
    """Write the picture of ``obj`` to ``path``; the extension picks the format (FORMATS)."""
    fmt = Path(path).suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise BTError(
            f"unknown picture format {('.' + fmt) if fmt else '(no extension)'};"
            f" use one of {', '.join('.' + f for f in FORMATS)}",
            filename=os.fspath(path),
        )
    if fmt == "dot":
        write_atomic(path, to_dot(obj, **options))
    else:
        write_atomic(path, picture(obj, fmt, **options))
