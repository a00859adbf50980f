"""Genetic-programming operators on the btc AST.

Short pure functions over immutable trees, each seeded by an explicit :class:`random.Random`, in
the manner of DEAP's ``gp.py`` (``genGrow``, ``genFull``, ``cxOnePoint``, ``mutNodeReplacement``,
``staticLimit``) and ``tools/selection.py``.  They are composed by the learner
(``btc.stdlib.learner``), never subclassed, and know nothing about the platformer: the leaves
come from any :class:`~btc.vocabulary.Vocabulary` or from a plain list of :class:`~btc.ast.Leaf`.

Every tree these functions return is valid: control nodes have at least one child, leaves come
from the vocabulary with arguments taken from the parameters' domains, ``parallel`` thresholds
lie in ``1..len(children)``, decorator arguments come from their domains.

Selection follows the paper (Colledanchise, Parasuraman, Ögren, "Learning of Behavior Trees for
Autonomous Agents", section on the GP part) which takes its methods from Winston, *Artificial
Intelligence* (3rd ed., ch. 25): the naive (fitness-proportional) method, the rank method with
the constant P_c, and the rank-space (diversity) method.  The formulas are in the docstrings of
:func:`naive_probabilities`, :func:`rank_probabilities` and :func:`select_diversity_rank`.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import wraps
from typing import Any

from btc import ast
from btc.ast import Decorator, Fallback, Leaf, Node, Parallel
from btc.ast import Sequence as Seq
from btc.vocabulary import Vocabulary

__all__ = [
    "CONTROL_KINDS",
    "Primitives",
    "primitives",
    "generate",
    "crossover",
    "mutate",
    "mutate_node",
    "annealed_mutations",
    "naive_probabilities",
    "rank_probabilities",
    "select_naive",
    "select_rank_space",
    "select_diversity_rank",
    "subtree_distance",
    "elite",
    "static_limit",
    "size_limit",
    "depth_limit",
]

#: Control-node kinds the generator and mutation may use.  ``*`` marks the memory variants.
CONTROL_KINDS = ("sequence", "fallback", "sequence*", "fallback*", "parallel")

#: The argument tuples the built-in decorators may take: none for the stateless ones, a count
#: of 2 to 5 for repeat(n) and retry(n).  The starred forms (BehaviorTree.CPP's, which repeat
#: within one tick) are left out; pass them in ``decorators`` to use them.
DEFAULT_DECORATOR_DOMAINS: dict[str, tuple[tuple, ...]] = {
    name: ((),) if not params else tuple((n,) for n in range(2, 6))
    for name, params in ast.BUILTIN_DECORATORS.items()
    if name not in ast.STARRED_DECORATORS
}


@dataclass(frozen=True)
class Primitives:
    """What trees are built from.

    ``leaves`` maps a group name (``"action"``, ``"condition"``, ...) to its leaves; generation
    picks a group uniformly and then a leaf of it uniformly, so 50 conditions do not drown 5
    actions.  ``controls`` are names from :data:`CONTROL_KINDS`; ``decorators`` maps a decorator
    name to the argument tuples it may take.  ``max_children`` bounds a generated control node.
    """

    leaves: Mapping[str, tuple[Leaf, ...]]
    controls: tuple[str, ...] = ("sequence", "fallback")
    decorators: Mapping[str, tuple[tuple, ...]] = field(default_factory=dict)
    max_children: int = 3

    def __post_init__(self) -> None:
        groups = {k: tuple(v) for k, v in self.leaves.items() if v}
        if not groups:
            raise ValueError("primitives need at least one leaf")
        object.__setattr__(self, "leaves", groups)
        unknown = set(self.controls) - set(CONTROL_KINDS)
        if unknown:
            raise ValueError(f"unknown control kinds {sorted(unknown)}; expected {CONTROL_KINDS}")
        if self.max_children < 1:
            raise ValueError("max_children must be at least 1")
        for name, choices in self.decorators.items():
            if not choices:
                raise ValueError(f"decorator {name!r} has no argument choices")

    @property
    def all_leaves(self) -> tuple[Leaf, ...]:
        return tuple(leaf for group in self.leaves.values() for leaf in group)

    @property
    def internal(self) -> tuple[str, ...]:
        """Names of the internal node kinds (controls, then decorators)."""
        return tuple(self.controls) + tuple(self.decorators)


def primitives(
    source: Vocabulary | Iterable[Leaf] | Primitives,
    *,
    kinds: Sequence[str] = ("action", "condition"),
    controls: Sequence[str] = ("sequence", "fallback"),
    decorators: Iterable[str] | Mapping[str, Iterable[tuple]] = (),
    max_children: int = 3,
) -> Primitives:
    """Build :class:`Primitives` from a vocabulary (its enumerable leaves of ``kinds``) or a list
    of leaves.  ``decorators`` names built-in decorators (domains from
    :data:`DEFAULT_DECORATOR_DOMAINS`) or vocabulary decorators with domains, or maps names to
    explicit argument tuples."""
    if isinstance(source, Primitives):
        return source
    if isinstance(source, Vocabulary):
        leaves = {kind: tuple(source.instances(kind)) for kind in kinds}
    else:
        leaves = {"leaf": tuple(source)}
    if isinstance(decorators, Mapping):
        decos = {name: tuple(tuple(a) for a in args) for name, args in decorators.items()}
    else:
        decos = {}
        for name in decorators:
            name = ast.DECORATOR_ALIASES.get(name, name)
            if name in DEFAULT_DECORATOR_DOMAINS:
                decos[name] = DEFAULT_DECORATOR_DOMAINS[name]
            elif isinstance(source, Vocabulary) and name in source:
                decos[name] = tuple(leaf.args for leaf in source[name].instances())
            else:
                raise ValueError(f"no argument domain known for decorator {name!r}")
    return Primitives(leaves, tuple(controls), decos, max_children)


# ---------------------------------------------------------------------------------------------
# Generation (DEAP genGrow / genFull, with a size budget)


def _random_leaf(prims: Primitives, rng: random.Random) -> Leaf:
    group = prims.leaves[rng.choice(sorted(prims.leaves))]
    return rng.choice(group)


def _make_control(kind: str, children: Sequence[Node], rng: random.Random) -> Node:
    if kind == "parallel":
        return Parallel(rng.randint(1, len(children)), children)
    memory = kind.endswith("*")
    cls = Seq if kind.startswith("sequence") else Fallback
    return cls(children, memory)


def _control_kind(node: Node) -> str | None:
    if isinstance(node, Parallel):
        return "parallel"
    if isinstance(node, Seq):
        return "sequence*" if node.memory else "sequence"
    if isinstance(node, Fallback):
        return "fallback*" if node.memory else "fallback"
    return None


def generate(
    source: Vocabulary | Iterable[Leaf] | Primitives,
    rng: random.Random,
    method: str = "grow",
    max_depth: int = 3,
    max_size: int = 15,
    min_depth: int = 1,
) -> Node:
    """A random tree: Koza's *grow* or *full* method (DEAP ``genGrow`` / ``genFull``).

    *full* puts internal nodes everywhere above ``max_depth``; *grow* picks, at each node above
    the depth limit, a leaf with probability ``leaf_groups / (leaf_groups + internal kinds)``
    (DEAP's terminal ratio, counted per leaf group) once ``min_depth`` is reached.  A size budget
    is split among the children so the result never has more than ``max_size`` nodes; a control
    node gets 2..``max_children`` children when the budget allows (at least one always).
    """
    if method not in ("grow", "full"):
        raise ValueError("method must be 'grow' or 'full'")
    if max_depth < 1 or max_size < 1:
        raise ValueError("max_depth and max_size must be at least 1")
    prims = primitives(source)
    internal = prims.internal
    leaf_ratio = len(prims.leaves) / (len(prims.leaves) + len(internal)) if internal else 1.0

    def build(level: int, budget: int) -> Node:
        # level is 1 at the root; a node at level max_depth must be a leaf.
        if not internal or level >= max_depth or budget < 2:
            return _random_leaf(prims, rng)
        if method == "grow" and level >= min_depth and rng.random() < leaf_ratio:
            return _random_leaf(prims, rng)
        kind = rng.choice(internal)
        if kind in prims.decorators:
            args = rng.choice(prims.decorators[kind])
            return Decorator(kind, args, build(level + 1, budget - 1))
        most = min(prims.max_children, budget - 1)
        n = rng.randint(min(2, most), most)
        share, extra = divmod(budget - 1, n)
        children = [build(level + 1, share + (1 if i < extra else 0)) for i in range(n)]
        return _make_control(kind, children, rng)

    return build(1, max_size)


# ---------------------------------------------------------------------------------------------
# Variation


def _addresses(tree: Node) -> list[tuple[int, ...]]:
    return [address for address, _ in ast.breadth_first(tree)]


def crossover(a: Node, b: Node, rng: random.Random) -> tuple[Node, Node]:
    """One-point subtree crossover (DEAP ``cxOnePoint``, Koza 1992): pick a random subtree of
    each parent, at any depth, and swap them.  The roots take part only when a parent is a
    single node, so two offspring differ from plain copies of the parents whenever they can."""
    points_a = _addresses(a)[1:] or [()]
    points_b = _addresses(b)[1:] or [()]
    pa = rng.choice(points_a)
    pb = rng.choice(points_b)
    sub_a, sub_b = ast.get(a, pa), ast.get(b, pb)
    return ast.replace(a, pa, sub_b), ast.replace(b, pb, sub_a)


def mutate_node(node: Node, prims: Primitives, rng: random.Random) -> Node:
    """Point mutation of one node (DEAP ``mutNodeReplacement``): a node of the same kind with the
    same children: control ↔ control (a ``parallel`` gets a fresh valid threshold), decorator ↔
    decorator (arguments from the domains), leaf ↔ leaf (from the vocabulary's instances, of the
    same group when the leaf belongs to one).  A node with no alternative is returned as is."""
    if isinstance(node, Leaf):
        group = next((g for g in prims.leaves.values() if node in g), None)
        pool = group if group is not None and len(group) > 1 else prims.all_leaves
        choices = [leaf for leaf in pool if leaf != node]
        return rng.choice(choices) if choices else node
    if isinstance(node, Decorator):
        options = [
            (name, args)
            for name, domain in sorted(prims.decorators.items())
            for args in domain
            if (name, args) != (node.name, node.args)
        ]
        if not options:
            return node
        name, args = rng.choice(options)
        return Decorator(name, args, node.child)
    kind = _control_kind(node)
    if kind is not None:
        options = [k for k in prims.controls if k != kind or k == "parallel"]
        if not options:
            return node
        return _make_control(rng.choice(options), node.children, rng)
    return node


def mutate(tree: Node, rng: random.Random, n_nodes: int = 1, source: Any = None) -> Node:
    """Replace ``n_nodes`` distinct random nodes of ``tree`` by nodes of the same kind
    (:func:`mutate_node`).  Mutation keeps the tree's shape, so every address stays valid while
    the nodes are replaced one after the other.  ``source`` gives the primitives (a
    :class:`Primitives`, a vocabulary or a leaf list); without it the leaves of the tree itself
    are the alphabet."""
    prims = (
        primitives(source)
        if source is not None
        else primitives(
            [n for n in ast.walk(tree) if isinstance(n, Leaf)], controls=("sequence", "fallback")
        )
    )
    addresses = _addresses(tree)
    chosen = rng.sample(addresses, min(max(n_nodes, 0), len(addresses)))
    for address in chosen:
        old = ast.get(tree, address)
        tree = ast.replace(tree, address, mutate_node(old, prims, rng))
    return tree


def annealed_mutations(generation: int, generations: int, n_max: int) -> int:
    """How many nodes to mutate in ``generation`` (0-based) of ``generations``: the paper's
    simulated-annealing schedule, decreasing linearly from ``n_max`` in the first generation to
    1 in the last (rounded to the nearest integer; a one-generation run mutates ``n_max``)."""
    if n_max < 1:
        raise ValueError("n_max must be at least 1")
    if generations <= 1:
        return n_max
    g = min(max(generation, 0), generations - 1)
    return int(round(n_max - (n_max - 1) * g / (generations - 1)))


# ---------------------------------------------------------------------------------------------
# Selection (Winston ch. 25, as used by the paper)


def naive_probabilities(fitnesses: Sequence[float]) -> list[float]:
    """Fitness-proportional ("naive" / roulette-wheel) probabilities: p_i = f_i / Σ_j f_j.
    Negative fitnesses count as 0; when all are 0 every individual is equally likely."""
    weights = [max(0.0, float(f)) for f in fitnesses]
    total = sum(weights)
    if total <= 0:
        return [1.0 / len(weights)] * len(weights)
    return [w / total for w in weights]


def _ranking(fitnesses: Sequence[float]) -> list[int]:
    # Best first; ties keep population order, so the ranking is deterministic.
    return sorted(range(len(fitnesses)), key=lambda i: (-fitnesses[i], i))


def rank_probabilities(fitnesses: Sequence[float], p_c: float = 0.5) -> list[float]:
    """Rank-method probabilities (Winston): sort by fitness, best first; the individual of rank
    r (1-based) of n is chosen with probability P_c·(1−P_c)^(r−1) for r < n and the last with
    the remainder (1−P_c)^(n−1), so the probabilities sum to 1 and depend only on the ranks."""
    if not 0 < p_c <= 1:
        raise ValueError("p_c must be in (0, 1]")
    n = len(fitnesses)
    probs = [0.0] * n
    for r, i in enumerate(_ranking(fitnesses)):
        probs[i] = p_c * (1 - p_c) ** r if r < n - 1 else (1 - p_c) ** r
    return probs


def _draw(probabilities: Sequence[float], rng: random.Random) -> int:
    x = rng.random()
    acc = 0.0
    for i, p in enumerate(probabilities):
        acc += p
        if x < acc:
            return i
    return max(i for i, p in enumerate(probabilities) if p > 0)


def select_naive(
    population: Sequence[Node], fitnesses: Sequence[float], rng: random.Random, k: int
) -> list[Node]:
    """``k`` individuals drawn with replacement with the :func:`naive_probabilities`."""
    probs = naive_probabilities(fitnesses)
    return [population[_draw(probs, rng)] for _ in range(k)]


def select_rank_space(
    population: Sequence[Node],
    fitnesses: Sequence[float],
    rng: random.Random,
    k: int,
    p_c: float = 0.5,
) -> list[Node]:
    """``k`` individuals drawn with replacement with the rank probabilities
    (:func:`rank_probabilities`: P_c·(1−P_c)^(r−1), the last rank takes the rest)."""
    probs = rank_probabilities(fitnesses, p_c)
    return [population[_draw(probs, rng)] for _ in range(k)]


def _subtrees(tree: Node) -> frozenset[Node]:
    return frozenset(ast.walk(tree))


def subtree_distance(a: Node, b: Node) -> float:
    """Jaccard distance between the sets of subtrees of two trees:
    1 − |S(a) ∩ S(b)| / |S(a) ∪ S(b)|.  0 for equal trees, 1 when no subtree is shared."""
    sa, sb = _subtrees(a), _subtrees(b)
    return 1.0 - len(sa & sb) / len(sa | sb)


def select_diversity_rank(
    population: Sequence[Node],
    fitnesses: Sequence[float],
    rng: random.Random,
    k: int,
    p_c: float = 0.5,
) -> list[Node]:
    """Winston's rank-space (diversity-rank) method.

    For each of the ``k`` picks: the diversity of a candidate is its mean
    :func:`subtree_distance` to the individuals picked so far (1 before the first pick).
    Candidates are ranked by fitness and, separately, by diversity (best first, ties in
    population order); the combined rank is the sum of the two ranks (ties broken by fitness
    rank).  One candidate is drawn with the rank probabilities P_c·(1−P_c)^(r−1) over the
    combined ranking.  Picks may repeat, but a repeated tree has diversity 0 to itself."""
    n = len(population)
    fitness_rank = {i: r for r, i in enumerate(_ranking(fitnesses))}
    sets = [_subtrees(t) for t in population]
    distance_sums = [0.0] * n
    probs_by_rank = rank_probabilities([float(n - r) for r in range(n)], p_c)
    chosen: list[Node] = []
    for pick in range(k):
        diversity = [distance_sums[i] / pick if pick else 1.0 for i in range(n)]
        diversity_rank = {i: r for r, i in enumerate(_ranking(diversity))}
        order = sorted(
            range(n), key=lambda i: (fitness_rank[i] + diversity_rank[i], fitness_rank[i])
        )
        j = order[_draw(probs_by_rank, rng)]
        chosen.append(population[j])
        sj = sets[j]
        for i in range(n):
            union = len(sets[i] | sj)
            distance_sums[i] += 1.0 - len(sets[i] & sj) / union
    return chosen


def elite(population: Sequence[Node], fitnesses: Sequence[float], k: int) -> list[Node]:
    """The ``k`` fittest distinct individuals, best first (ties in population order)."""
    out: list[Node] = []
    seen: set[Node] = set()
    for i in _ranking(fitnesses):
        if len(out) >= k:
            break
        if population[i] not in seen:
            seen.add(population[i])
            out.append(population[i])
    return out


# ---------------------------------------------------------------------------------------------
# Bloat control (DEAP staticLimit)


def static_limit(key: Callable[[Node], int], max_value: int) -> Callable:
    """Decorate a variation operator so that an offspring whose ``key`` exceeds ``max_value``
    is replaced by (a copy of) the corresponding parent (DEAP ``staticLimit``, Koza 1992).
    The operator's first positional arguments are the parents, in offspring order."""

    def decorate(operator: Callable) -> Callable:
        @wraps(operator)
        def limited(*args: Any, **kwargs: Any):
            result = operator(*args, **kwargs)
            if isinstance(result, tuple):
                return tuple(
                    child if key(child) <= max_value else args[i] for i, child in enumerate(result)
                )
            return result if key(result) <= max_value else args[0]

        return limited

    return decorate


def size_limit(max_size: int) -> Callable:
    """:func:`static_limit` on the number of nodes."""
    return static_limit(ast.size, max_size)


def depth_limit(max_depth: int) -> Callable:
    """:func:`static_limit` on the height of the tree."""
    return static_limit(ast.depth, max_depth)
