"""The anti-bloat pass (DESIGN.md §7 step 5; the paper's final pruning step).

Visit the subtrees of the learned tree breadth-first; drop any subtree whose removal does not
lower the fitness; after each removal start again from the root.  A subtree is removable when
its parent is a control node with other children (a control node is never left empty; a
decorator's only child goes with the decorator, which is visited first).

After a removal, the tree is simplified without changing its behaviour: a reactive
``sequence``/``fallback`` with one child is replaced by that child, and a reactive node nested
in one of the same kind is flattened into its parent (both are the paper's semantics: a reactive
sequence of one child returns the child's status, ``fallback(fallback(a, b), c)`` ticks a, b, c
in order and returns the first SUCCESS or RUNNING).

Candidates are evaluated in chunks of a fixed size (not the number of workers) and the first
one in breadth-first order that does not lower the fitness is taken — exactly the tree a
one-at-a-time pass would keep, whatever the chunking.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from btc import ast
from btc.ast import Control, Fallback, Node, Parallel
from btc.ast import Sequence as Seq

__all__ = ["removals", "simplify", "anti_bloat"]

#: Candidates evaluated per batch (fixed, so the result never depends on the workers).
CHUNK = 8


def simplify(node: Node) -> Node:
    """Collapse single-child reactive controls and flatten nested reactive controls of the same
    kind (behaviour-preserving)."""

    def visit(n: Node) -> Node:
        if not n.children:
            return n
        children = [visit(c) for c in n.children]
        if isinstance(n, Seq | Fallback) and not n.memory:
            flat: list[Node] = []
            for c in children:
                if type(c) is type(n) and not c.memory:
                    flat.extend(c.children)
                else:
                    flat.append(c)
            if len(flat) == 1:
                return flat[0]
            children = flat
        if all(a is b for a, b in zip(children, n.children, strict=False)) and len(children) == len(
            n.children
        ):
            return n
        return n.with_children(children)

    return visit(node)


def removals(tree: Node) -> list[Node]:
    """Every tree obtained by dropping one subtree, in breadth-first order of the subtree."""
    out: list[Node] = []
    for address, _ in ast.breadth_first(tree):
        if not address:
            continue
        parent = ast.get(tree, address[:-1])
        if not isinstance(parent, Control) or len(parent.children) < 2:
            continue
        if isinstance(parent, Parallel):
            # Keep the threshold meaningful: m ≤ N − 1 after the removal.
            if parent.threshold > len(parent.children) - 1:
                continue
        reduced = ast.replace(tree, address, None)
        assert reduced is not None
        out.append(simplify(reduced))
    return out


def anti_bloat(
    tree: Node,
    fitness_of: Callable[[Sequence[Node]], list[float]],
    *,
    fitness: float | None = None,
    on_step: Callable[[Node, float], None] | None = None,
) -> tuple[Node, float]:
    """Prune ``tree``; return the pruned tree and its fitness (never below the original's).

    ``fitness_of`` evaluates a batch of trees; ``fitness`` is the tree's known fitness.
    """
    current = tree
    best = fitness if fitness is not None else fitness_of([tree])[0]
    simpler = simplify(current)
    if simpler != current and fitness_of([simpler])[0] >= best:
        current = simpler
    restart = True
    while restart:
        restart = False
        candidates = removals(current)
        for start in range(0, len(candidates), CHUNK):
            chunk = candidates[start : start + CHUNK]
            scores = fitness_of(chunk)
            for candidate, score in zip(chunk, scores, strict=True):
                if score >= best:
                    current, best = candidate, score
                    restart = True
                    break
            if restart:
                if on_step is not None:
                    on_step(current, best)
                break
    return current, best
