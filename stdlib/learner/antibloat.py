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

**Free removals.**  The engine is deterministic, so some removals provably leave every episode
unchanged and need no evaluation (:func:`prune_unused`).  Given the *usage* of the tree — the
statuses every node returned on the ticks of its episodes, on every level, recorded by playing
it once per level (as the reference interpreter records them) — a child ``S`` of a sequence
(fallback) can be dropped when, on every tick, ``S`` was either not ticked, or returned SUCCESS
(FAILURE) and no action inside it was ticked.  On such a tick the parent goes on to its next
child exactly as if ``S`` were not there, ``S`` pressed nothing and conditions only read the
world, so every tick of every episode is the same (by induction over the ticks).  A never-ticked
subtree is the special case.  Several such removals at once stay exact, because each keeps the
statuses of all other nodes on all ticks (the parent is never emptied: when all its children
qualify, the first one stays).  The fitness is therefore equal, never lower.

Candidates are evaluated in chunks of a fixed size (not the number of workers) and the first
one in breadth-first order that does not lower the fitness is taken — exactly the tree a
one-at-a-time pass would keep, whatever the chunking.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence

from btc import ast
from btc.ast import Control, Fallback, Node, Parallel
from btc.ast import Sequence as Seq

__all__ = [
    "SUCCESS_BIT",
    "FAILURE_BIT",
    "RUNNING_BIT",
    "Usage",
    "removals",
    "simplify",
    "prune_unused",
    "plays_like",
    "anti_bloat",
]

#: Candidates evaluated per batch: fixed, so the result and the counts never depend on the
#: workers.  One, because every candidate after the accepted one in its batch is a wasted
#: episode (8 cost testbed 3 about half again as many anti-bloat episodes as 2; 1 saves 5 of
#: testbed 2's 55 over 2, bench/README.md).  The workers still share a candidate's episodes
#: when there are several levels.
CHUNK = 1

#: Bits of a usage entry: the statuses a node returned on the ticks it was ticked.
SUCCESS_BIT, FAILURE_BIT, RUNNING_BIT = 1, 2, 4

#: Node address (child indices from the root, as :func:`btc.ast.breadth_first` gives them) ->
#: the statuses it returned over all recorded ticks; a node that was never ticked is absent.
Usage = Mapping[tuple[int, ...], int]


def memoized(
    walk: Callable[[Node], Node], memo: dict[int, tuple[Node, Node]] | None
) -> Callable[[Node], Node]:
    """``walk`` (a rewrite of one node, which rewrites its children through the returned
    function) with each subtree that has children rewritten once per ``memo``: by identity,
    ``id(subtree) -> (subtree, result)``, the subtree kept so that its id is not reused.  The
    learner's candidates share T's subtrees, so a memo kept across candidates makes the
    rewrites incremental (issue 22)."""
    if memo is None:
        return walk

    def visit(n: Node) -> Node:
        if not n.children:
            return walk(n)
        hit = memo.get(id(n))
        if hit is not None and hit[0] is n:
            return hit[1]
        out = walk(n)
        memo[id(n)] = (n, out)
        return out

    return visit


def simplify(node: Node, memo: dict[int, tuple[Node, Node]] | None = None) -> Node:
    """Collapse single-child reactive controls and flatten nested reactive controls of the same
    kind (behaviour-preserving).

    ``memo`` (``id(subtree) -> (subtree, its simplified form)``, kept by the caller) makes the
    work incremental: the learner's candidates share all of T's subtrees, which are then
    simplified once, not once per candidate (issue 22)."""

    def walk(n: Node) -> Node:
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

    visit = memoized(walk, memo)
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


def prune_unused(tree: Node, usage: Usage, effectful: Callable[[Node], bool]) -> Node:
    """``tree`` without the children that provably changed nothing on the recorded ticks.

    A child of a ``sequence`` (``fallback``, reactive or memory) goes when its usage holds no
    status but SUCCESS (FAILURE) and no node of its subtree for which ``effectful(node)`` is
    true (an action, anything not known to be side-effect free) was ever ticked — in
    particular when it was never ticked at all.  The module docstring gives the argument; the
    result is not simplified (addresses stay those of ``usage`` until the end).  Children of a
    ``parallel`` always count towards its threshold and are kept.
    """

    def quiet(node: Node, address: tuple[int, ...], neutral: int) -> bool:
        if usage.get(address, 0) & ~neutral:
            return False
        return not any(
            effectful(n) and usage.get(address + rel, 0) for rel, n in ast.breadth_first(node)
        )

    def visit(node: Node, address: tuple[int, ...]) -> Node:
        if not node.children:
            return node
        indices: Sequence[int] = range(len(node.children))
        if isinstance(node, Seq | Fallback):
            neutral = SUCCESS_BIT if isinstance(node, Seq) else FAILURE_BIT
            indices = [
                i for i, c in enumerate(node.children) if not quiet(c, (*address, i), neutral)
            ] or [0]
        children = [visit(node.children[i], (*address, i)) for i in indices]
        if len(children) == len(node.children) and all(
            a is b for a, b in zip(children, node.children, strict=True)
        ):
            return node
        return node.with_children(children)

    return visit(tree, ())


def plays_like(
    candidate: Node,
    recorded: Node,
    usage: Usage,
    effectful: Callable[[Node], bool],
    memo: dict[int, tuple] | None = None,
) -> bool:
    """Whether ``candidate`` is ``recorded`` with some of the children that
    :func:`prune_unused` may drop (given ``recorded``'s usage) removed and then simplified — so
    that it provably plays every episode exactly as ``recorded`` does.

    A matcher, conservative: children are matched in order (a kept subsequence of a control's
    children, the skipped ones quiet), a control left with one child may collapse onto it; any
    other shape answers False (the candidate is then simply evaluated).

    ``memo`` (a dict the caller keeps for a series of calls, e.g. one anti-bloat pass) keeps
    what is known of each recorded tree between calls: which of its subtrees are quiet, and
    which candidate subtrees (by identity: candidates are removals from one tree, sharing its
    subtrees) match which of its subtrees (issue 22).
    """
    if ast.size(candidate) > ast.size(recorded):
        return False
    memo = {} if memo is None else memo
    kept = memo.get(id(usage))
    if kept is None or kept[0] is not usage or kept[1] is not recorded or kept[2] != effectful:
        kept = memo[id(usage)] = (usage, recorded, effectful, {}, {}, {}, [None])
    # A quick necessary condition first (see below), before any of the matcher is built.
    required = kept[6][0]
    if required and _lacks(_leaf_counts(candidate, memo), required):
        return False
    quiet_memo = kept[3]
    kids_memo: dict[tuple[int, ...], tuple[list[bool], list[int]]] = kept[5]
    # (address in recorded, id(candidate subtree)) -> (that subtree, whether it matches):
    # candidates are removals from one tree and share its subtrees, so most are asked again.
    matched: dict[tuple[tuple[int, ...], int], tuple[Node, bool]] = kept[4]

    def quiet(node: Node, address: tuple[int, ...], neutral: int) -> bool:
        known = quiet_memo.get((address, neutral))
        if known is None:
            known = quiet_memo[(address, neutral)] = _quiet(node, address, neutral)
        return known

    def _quiet(node: Node, address: tuple[int, ...], neutral: int) -> bool:
        if usage.get(address, 0) & ~neutral:
            return False
        return not any(
            effectful(n) and usage.get(address + rel, 0) for rel, n in ast.breadth_first(node)
        )

    def kids_quiet(c: Node, address: tuple[int, ...], neutral: int) -> tuple[list[bool], list[int]]:
        """Whether each child of ``c`` is quiet, and the indices of those that are not."""
        known = kids_memo.get(address)
        if known is None:
            q = [quiet(k, (*address, i), neutral) for i, k in enumerate(c.children)]
            known = kids_memo[address] = (q, [i for i, x in enumerate(q) if not x])
        return known

    def match(c: Node, address: tuple[int, ...], d: Node) -> bool:
        known = matched.get((address, id(d)))
        if known is not None and known[0] is d:
            return known[1]
        if len(matched) > 200_000:
            matched.clear()
        result = _match(c, address, d)
        matched[(address, id(d))] = (d, result)
        return result

    def _match(c: Node, address: tuple[int, ...], d: Node) -> bool:
        if c == d:
            return True
        if isinstance(c, Seq | Fallback):
            neutral = SUCCESS_BIT if isinstance(c, Seq) else FAILURE_BIT
            kids = c.children
            q, loud = kids_quiet(c, address, neutral)
            # The control collapses: one child kept (reactive only), every other one quiet
            # (so the kept one is the only loud one, or any when all are quiet).
            if not c.memory and len(loud) <= 1:
                for j in loud or range(len(kids)):
                    if match(kids[j], (*address, j), d):
                        return True
            if type(d) is not type(c) or d.memory != c.memory:
                return False
            # The control stays: d's children are a subsequence of c's, the skipped ones quiet
            # (so every loud child is matched: no more of them than d has children).
            want = d.children
            if len(loud) > len(want) or len(want) > len(kids):
                return False
            ok = [[False] * (len(want) + 1) for _ in range(len(kids) + 1)]
            ok[len(kids)][len(want)] = True
            for i in range(len(kids) - 1, -1, -1):
                ok[i][len(want)] = q[i] and ok[i + 1][len(want)]
                for j in range(len(want) - 1, -1, -1):
                    ok[i][j] = (q[i] and ok[i + 1][j]) or (
                        ok[i + 1][j + 1] and match(kids[i], (*address, i), want[j])
                    )
            return ok[0][0]
        if type(c) is not type(d) or len(c.children) != len(d.children) or not c.children:
            return False
        if c._key != d._key:  # the node itself (name, args, threshold, memory) differs
            return False
        return all(
            match(k, (*address, i), dk)
            for i, (k, dk) in enumerate(zip(c.children, d.children, strict=True))
        )

    # A quick necessary condition first: every leaf the match must keep (those reached
    # through loud children only) is in the candidate, as often.  Most recorded trees are
    # older ones with leaves that later removals took away, and fail here, without the
    # matching (issue 22: 38,000 matches for 44 found in one pass on a real level).
    if required is None:
        required = kept[6][0] = _required_leaves(recorded, quiet)
        if required and _lacks(_leaf_counts(candidate, memo), required):
            return False
    return match(recorded, (), candidate)


def _lacks(have: dict[Node, int], required: dict[Node, int]) -> bool:
    return any(have.get(leaf, 0) < n for leaf, n in required.items())


def _required_leaves(
    recorded: Node, quiet: Callable[[Node, tuple[int, ...], int], bool]
) -> dict[Node, int]:
    """The leaves of ``recorded`` that :func:`plays_like`'s matcher keeps in any match, with
    how many times: from the root through every child of a decorator or other node matched
    child by child, and through the loud (not quiet) children of a ``sequence``/``fallback``
    (a quiet one may be skipped, and one with no loud child may collapse onto any).  A match
    maps distinct subtrees of ``recorded`` to distinct subtrees of the candidate, so the
    candidate has each of these at least as often."""
    counts: dict[Node, int] = {}
    stack: list[tuple[Node, tuple[int, ...]]] = [(recorded, ())]
    while stack:
        node, address = stack.pop()
        kids = node.children
        if not kids:
            counts[node] = counts.get(node, 0) + 1
        elif isinstance(node, Seq | Fallback):
            neutral = SUCCESS_BIT if isinstance(node, Seq) else FAILURE_BIT
            for i, k in enumerate(kids):
                if not quiet(k, (*address, i), neutral):
                    stack.append((k, (*address, i)))
        else:
            stack.extend((k, (*address, i)) for i, k in enumerate(kids))
    return counts


def _leaf_counts(node: Node, memo: dict) -> dict[Node, int]:
    """How many times each leaf occurs in ``node`` (kept in ``memo`` by identity for the
    candidates of one pass)."""
    leaves = memo.get(-1)
    if leaves is None or len(leaves) > 4096:
        leaves = memo[-1] = {}
    known = leaves.get(id(node))
    if known is not None and known[0] is node:
        return known[1]
    counts: dict[Node, int] = {}
    for n in ast.walk(node):
        if not n.children:
            counts[n] = counts.get(n, 0) + 1
    leaves[id(node)] = (node, counts)
    return counts


def anti_bloat(
    tree: Node,
    fitness_of: Callable[[Sequence[Node]], list[float]],
    *,
    fitness: float | None = None,
    usage_of: Callable[[Node], Usage] | None = None,
    effectful: Callable[[Node], bool] | None = None,
    recorded: Callable[[], Iterable[tuple[Node, Usage]]] | None = None,
    same_as: Callable[[Node, Node], None] | None = None,
    on_step: Callable[[Node, float], None] | None = None,
    at_least: Callable[[Node, float], float] | None = None,
) -> tuple[Node, float]:
    """Prune ``tree``; return the pruned tree and its fitness (never below the original's).

    ``fitness_of`` evaluates a batch of trees; ``fitness`` is the tree's known fitness.
    ``at_least(candidate, f)``, when given, evaluates a candidate that only needs to be
    compared with ``f``: its fitness if it is at least ``f``, else any value below ``f``
    (:meth:`~.fitness.Evaluator.fitness_at_least` stops playing levels once the candidate
    cannot reach ``f``) — the pass only ever asks whether a removal lowers the fitness.  With
    ``usage_of`` (the recorded usage of a tree over all levels, simulating if need be) and
    ``effectful``, the free removals of :func:`prune_unused` are made without evaluation —
    first, and again after every accepted evaluated removal.  With ``recorded`` (the trees whose
    usage is known, newest first) a candidate that :func:`plays_like` one of them gets its
    fitness without a simulation.  ``same_as(new, old)`` is told of every tree that provably
    plays exactly like one already evaluated, so the caller can reuse ``old``'s outcomes.
    """
    current = tree
    memo: dict[int, tuple] = {}  # plays_like's, for the pass
    best = fitness if fitness is not None else fitness_of([tree])[0]
    free = usage_of is not None and effectful is not None
    fresh = True  # ``current`` came from an evaluation (or is the input): prune it for free

    def become(candidate: Node) -> None:
        nonlocal current
        if candidate != current:
            if same_as is not None:
                same_as(candidate, current)
            current = candidate
            if on_step is not None:
                on_step(current, best)

    def score(chunk: list[Node]) -> list[float]:
        """Fitness of each candidate; the ones that play like a recorded tree for free."""
        like: dict[int, Node] = {}
        if free and recorded is not None:
            assert effectful is not None
            known = list(recorded())
            for i, candidate in enumerate(chunk):
                for tree_, usage in known:
                    if plays_like(candidate, tree_, usage, effectful, memo):
                        like[i] = tree_
                        break
        for i, tree_ in like.items():
            if same_as is not None:
                same_as(chunk[i], tree_)
        rest = [c for i, c in enumerate(chunk) if i not in like]
        if at_least is not None:
            scores = iter([at_least(c, best) for c in rest])
        else:
            scores = iter(fitness_of(rest) if rest else [])
        known_scores = fitness_of(list(like.values())) if like else []
        by_like = dict(zip(like, known_scores, strict=True))
        return [by_like[i] if i in by_like else next(scores) for i in range(len(chunk))]

    restart = True
    while restart:
        restart = False
        if fresh and free:
            assert usage_of is not None and effectful is not None
            become(simplify(prune_unused(current, usage_of(current), effectful)))
        else:
            become(simplify(current))
        fresh = False
        candidates = removals(current)
        for start in range(0, len(candidates), CHUNK):
            chunk = candidates[start : start + CHUNK]
            for candidate, value in zip(chunk, score(chunk), strict=True):
                if value >= best:
                    current, best = candidate, value
                    restart = fresh = True
                    break
            if restart:
                if on_step is not None:
                    on_step(current, best)
                break
    return current, best
