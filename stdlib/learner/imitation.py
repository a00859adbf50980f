"""A behavior tree that imitates demonstrations: one subtree per action (issue 10, part 4).

The paper ends by proposing to learn the tasks *jump* and *shoot* separately "from training
examples ... of a game played by an user".  This module does that for any agent's recorded play
(a demo file: per tick, the condition values Mario saw and the keys pressed, see
docs/platformer.md "Demo files"), and the learner then refines the result on fitness.

For each key (JUMP, SPEED, RIGHT, LEFT, DOWN — the actions ``jump``, ``shoot``, ``right``,
``left``, ``crouch``) the demonstrations are a set of labelled examples: the 52 condition values
of the tick, and whether the key was down.  A short DNF over the conditions (and their negations)
is induced by sequential covering, the classic rule learner (Michalski's AQ, Clark & Niblett's
CN2, Cohen's RIPPER): a term is grown one literal at a time, each time the literal that most
increases ``covered targets - covered non-targets`` (weighted by how often the tick occurred),
until it covers no non-target or reaches ``max_literals``; its examples are then removed and the
next term grown, up to ``max_terms``.  When the key is down on most ticks (RIGHT, for an agent
that walks right), the DNF describes the *exceptions* — when to let go — so the common case
costs no nodes.

Each key becomes one subtree that always succeeds, and the tree ticks them all, in the order
above, every tick::

    sequence:
        force_success sequence(obstacle(1, 0), can_jump, jump)   # rarely pressed: when
        fallback(sequence(enemy(1, 0), can_shoot), right)        # mostly pressed: unless

Conditions have no side effects, so the subtrees are independent and each key's accuracy is that
of its DNF.  The structure is the same "rule: conditions then action" the greedy learner
composes, so the learner can refine it (``btc learn --demo``).

**DAgger** (Ross, Gordon & Bagnell 2011, "A reduction of imitation learning and structured
prediction to no-regret online learning"): a tree induced from the teacher's own play has only
seen the states the teacher visits; once it errs it is in states nobody labelled.
:func:`dagger` therefore plays the induced tree on the training levels, asks the planner what
it would press in the states the *tree* visits (:func:`relabel`: a search of its own from an
exact copy of each state, ``AStarAgent.advise``), adds those labelled ticks to the
demonstrations and induces again, for a number of rounds (``btc learn --demo ... --dagger N``).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from btc.ast import Decorator, Fallback, Leaf, Node
from btc.ast import Sequence as Seq
from btc.status import SUCCESS, Status

__all__ = [
    "Example",
    "Imitation",
    "induce",
    "imitate",
    "accuracy",
    "relabel",
    "dagger",
    "dagger_lines",
    "Relabelled",
    "DaggerRound",
    "KEY_ORDER",
    "SIZES",
    "DAGGER_BUDGET",
    "DAGGER_EVERY",
]

#: The actions in the order their subtrees are ticked (jump and shoot first: they are the
#: decisions; the walking keys are the default behaviour).
KEY_ORDER = ("jump", "shoot", "right", "left", "crouch")


@dataclass(frozen=True)
class Example:
    """One tick of a demonstration: the conditions' bitmask (bit i = condition i true) and the
    keys pressed (the engine's key bitmask)."""

    mask: int
    keys: int


@dataclass
class Imitation:
    """The induced tree and how well it reproduces the demonstrations (offline)."""

    tree: Node
    #: Fraction of ticks where the tree presses exactly the demonstrated keys.
    exact: float
    #: Per action: the fraction of ticks where the tree agrees with the demo on that key.
    per_key: dict[str, float] = field(default_factory=dict)
    ticks: int = 0


def _literal(conditions: Sequence[Leaf], index: int, positive: bool) -> Node:
    leaf = conditions[index]
    return leaf if positive else Decorator("not", (), leaf)


class _Data:
    """The distinct (mask, keys) examples as a boolean matrix with weights (their counts)."""

    def __init__(self, examples: Iterable[Example], n_conditions: int) -> None:
        counts = Counter((e.mask, e.keys) for e in examples)
        self.n = n_conditions
        items = sorted(counts.items())
        self.weights = np.array([c for _, c in items], dtype=np.float64)
        self.keys = np.array([k for (_, k), _ in items], dtype=np.int64)
        bits = np.zeros((len(items), n_conditions), dtype=bool)
        for row, ((mask, _), _) in enumerate(items):
            for i in range(n_conditions):
                if mask >> i & 1:
                    bits[row, i] = True
        self.bits = bits
        self.masks = [m for (m, _), _ in items]
        self.total = float(self.weights.sum())


def _grow_dnf(
    data: _Data, target: np.ndarray, max_terms: int, max_literals: int, min_cover: float
) -> list[list[tuple[int, bool]]]:
    """Sequential covering: terms (lists of (condition, polarity)) whose union predicts
    ``target``; each term must gain at least ``min_cover`` (weighted ticks) over predicting
    nothing on the examples it covers."""
    w = data.weights
    pos_w = np.where(target, w, 0.0)
    neg_w = np.where(target, 0.0, w)
    remaining = np.ones(len(w), dtype=bool)
    terms: list[list[tuple[int, bool]]] = []
    for _ in range(max_terms):
        covered = remaining.copy()
        term: list[tuple[int, bool]] = []
        for _ in range(max_literals):
            p, q = pos_w[covered], neg_w[covered]
            tp, fp = float(p.sum()), float(q.sum())
            if fp <= 0 or tp <= 0:
                break  # the term is pure (or covers no target any more)
            sub = data.bits[covered]
            # FOIL's information gain (Quinlan 1990) of each literal: the targets it keeps,
            # times the bits of precision it adds.  Unlike "targets - non-targets" it does not
            # prefer a rare literal that happens to cover two targets and nothing else.
            best: tuple[float, int, bool] | None = None
            used = {i for i, _ in term}
            before = np.log2(tp / (tp + fp))
            for polarity, tp_l, fp_l in (
                (True, p @ sub, q @ sub),
                (False, p @ ~sub, q @ ~sub),
            ):
                with np.errstate(divide="ignore", invalid="ignore"):
                    gain = tp_l * (np.log2(tp_l / (tp_l + fp_l)) - before)
                gain = np.nan_to_num(gain, nan=-np.inf)
                for i in used:
                    gain[i] = -np.inf
                i = int(np.argmax(gain))
                if gain[i] > 1e-9 and (best is None or gain[i] > best[0] + 1e-9):
                    best = (float(gain[i]), i, polarity)
            if best is None:
                break
            _, i, polarity = best
            term.append((i, polarity))
            covered &= data.bits[:, i] if polarity else ~data.bits[:, i]
        # Predicting the target on the term's ticks must be right more often than wrong.
        score = float(pos_w[covered].sum() - neg_w[covered].sum())
        if not term or score < min_cover:
            break
        terms.append(term)
        remaining &= ~covered
        if not (pos_w[remaining] > 0).any():
            break
    return terms


def _subtree(
    action: Leaf, terms: list[list[tuple[int, bool]]], default: bool, conditions: Sequence[Leaf]
) -> Node | None:
    def conj(term: list[tuple[int, bool]]) -> Node:
        parts = [_literal(conditions, i, pol) for i, pol in term]
        return parts[0] if len(parts) == 1 else Seq(parts)

    if default:  # pressed unless an exception holds
        if not terms:
            return action
        return Fallback([*(conj(t) for t in terms), action])
    if not terms:
        return None  # never pressed
    # A literal every term shares is tested once, before the alternatives (fewer nodes, the
    # same function): can_jump & (a | b) rather than (can_jump & a) | (can_jump & b).
    common = [lit for lit in terms[0] if all(lit in t for t in terms[1:])]
    rest = [[lit for lit in t if lit not in common] for t in terms]
    parts = [_literal(conditions, i, p) for i, p in common]
    if len(terms) > 1 and all(rest):
        parts.append(Fallback([conj(t) for t in rest]))
    elif len(terms) == 1:
        parts.extend(_literal(conditions, i, p) for i, p in rest[0])
    # (a term holding only the common literals makes the alternatives always true)
    return Decorator("force_success", (), Seq([*parts, action]))


def induce(
    examples: Sequence[Example],
    conditions: Sequence[Leaf],
    actions: Sequence[Leaf],
    *,
    max_terms: int = 2,
    max_literals: int = 2,
    min_support: float = 0.05,
    min_ticks: int = 3,
) -> Node:
    """The imitation tree of ``examples`` (see the module docstring).

    A term must gain at least ``min_support`` of its key's target ticks, and ``min_ticks``
    ticks: rarer patterns are the demonstrator's noise, not behaviour.  The bar is relative to
    the key, not to all ticks, because the rare keys are the decisive ones (a fireball is
    thrown on well under 1% of ticks).  A key pressed (or released) on fewer than
    ``min_ticks`` ticks is always released (or always pressed).
    """
    from btc.stdlib.platformer.vocabulary import ACTION_KEYS as keys

    if not examples:
        raise ValueError("no demonstration ticks to learn from")
    data = _Data(examples, len(conditions))
    by_name = {a.name: a for a in actions}
    parts: list[Node] = []
    for name in KEY_ORDER:
        action = by_name.get(name)
        if action is None:
            continue
        pressed = (data.keys & keys[name]) != 0
        rate = float(data.weights[pressed].sum()) / data.total
        default = rate > 0.5
        target = ~pressed if default else pressed
        targets = float(data.weights[target].sum())
        min_cover = max(float(min_ticks), min_support * targets)
        if targets < min_ticks:
            terms: list[list[tuple[int, bool]]] = []
        else:
            terms = _grow_dnf(data, target, max_terms, max_literals, min_cover)
        part = _subtree(action, terms, default, conditions)
        if part is not None:
            parts.append(part)
    if not parts:
        # The demonstrator pressed nothing (or too rarely to matter): the idle tree would be
        # ``None``, which no file can hold; a never-firing imitation is ``not`` of any action.
        return Decorator("force_failure", (), by_name.get("right", actions[0]))
    return parts[0] if len(parts) == 1 else Seq(parts)


class _Replay:
    """A context that answers the platformer's conditions from a recorded bitmask, so the real
    compiled tree can be ticked offline on demonstration ticks."""

    __slots__ = ("mask", "keys", "_index", "_jump", "_shoot")

    def __init__(self, conditions: Sequence[Leaf]) -> None:
        self.mask = 0
        self.keys = 0
        self._index: dict[tuple[str, tuple], int] = {
            (c.name, tuple(c.args)): i for i, c in enumerate(conditions)
        }

    def _bit(self, name: str, args: tuple) -> bool:
        i = self._index.get((name, args))
        if i is None:
            raise KeyError(f"condition {name}{args} is not among the demonstration's")
        return bool(self.mask >> i & 1)

    def enemy(self, dx: int, dy: int) -> bool:
        return self._bit("enemy", (dx, dy))

    def obstacle(self, dx: int, dy: int) -> bool:
        return self._bit("obstacle", (dx, dy))

    def can_jump(self) -> bool:
        return self._bit("can_jump", ())

    def can_shoot(self) -> bool:
        return self._bit("can_shoot", ())

    def press(self, key: int) -> Status:
        self.keys |= key
        return SUCCESS


def accuracy(tree: Node, examples: Sequence[Example], conditions: Sequence[Leaf]) -> Imitation:
    """Tick the compiled ``tree`` on every demonstration tick (offline: the recorded conditions,
    not a replayed world) and compare the keys it presses with the demonstrator's."""
    from btc.stdlib.platformer import vocabulary
    from btc.stdlib.platformer.vocabulary import ACTION_KEYS as keys

    import btc

    from .fitness import module_importing

    compiled = btc.compile(module_importing(tree), vocabularies=[vocabulary])
    ctx = _Replay(conditions)
    agree = Counter[str]()
    exact = 0
    masks = Counter((e.mask, e.keys) for e in examples)
    for (mask, demo_keys), count in masks.items():
        ctx.mask, ctx.keys = mask, 0
        compiled.reset()
        compiled.tick(ctx)
        if ctx.keys == demo_keys:
            exact += count
        for name, bit in keys.items():
            if (ctx.keys & bit) == (demo_keys & bit):
                agree[name] += count
    n = len(examples)
    return Imitation(
        tree=tree,
        exact=exact / n,
        per_key={name: agree[name] / n for name in keys},
        ticks=n,
    )


#: The (terms, literals) sizes :func:`imitate` tries, smallest first: a DNF of up to ``terms``
#: terms of up to ``literals`` literals per key.
SIZES = ((1, 1), (1, 2), (2, 2), (2, 3), (3, 3), (4, 3))


def imitate(
    examples: Sequence[Example],
    conditions: Sequence[Leaf],
    actions: Sequence[Leaf],
    fitness: Callable[[list[Node]], list[float]],
    *,
    max_nodes: int = 30,
) -> tuple[Node, Imitation, list[tuple[tuple[int, int], int, float, float]]]:
    """Induce the imitation tree at each size of :data:`SIZES` and keep the one that *plays*
    best: ``fitness(trees)`` (the learner's evaluator, on the training levels) decides, not the
    offline accuracy — a rule right on 99% of the demonstrator's ticks can still walk into the
    one gap the other 1% were about.  Ties go to the smaller tree; trees over ``max_nodes``
    are not tried.  Returns the tree, its offline accuracy, and per size tried
    ``(size, nodes, accuracy, fitness)``."""
    from btc import ast

    trees: list[Node] = []
    sizes: list[tuple[int, int]] = []
    for terms, literals in SIZES:
        tree = induce(examples, conditions, actions, max_terms=terms, max_literals=literals)
        if ast.size(tree) <= max_nodes and tree not in trees:
            trees.append(tree)
            sizes.append((terms, literals))
    if not trees:  # even the smallest is too big: keep the smallest
        trees = [induce(examples, conditions, actions, max_terms=1, max_literals=1)]
        sizes = [(1, 1)]
    scores = fitness(trees)
    tried = []
    for size, tree, score in zip(sizes, trees, scores, strict=True):
        tried.append((size, ast.size(tree), accuracy(tree, examples, conditions).exact, score))
    best = max(range(len(trees)), key=lambda i: (scores[i], -ast.size(trees[i]), -i))
    return trees[best], accuracy(trees[best], examples, conditions), tried


#: The teacher's node budget per relabelled state (simulations of a search from that state) and
#: how often the tree's play is relabelled (every ``DAGGER_EVERY``-th tick): half the planner's
#: playing budget, on every other tick, to keep a round within a few seconds a level.
DAGGER_BUDGET = 500
DAGGER_EVERY = 2


@dataclass
class Relabelled:
    """The states a tree visited, labelled with the teacher's keys, and what it cost."""

    examples: list[Example]
    #: Episodes the tree played (one per level) and ticks played in all.
    episodes: int
    ticks: int
    #: The teacher's world simulations (its searches' nodes).
    simulations: int


def relabel(
    tree: Node,
    levels: Sequence[object],
    *,
    budget: int = DAGGER_BUDGET,
    every: int = DAGGER_EVERY,
    stall_ticks: int | None = None,
) -> Relabelled:
    """Play ``tree`` once on each level (``btc.stdlib.platformer`` levels; the episode ends as
    the learner's do: the game over, or ``stall_ticks`` without progress) and, on every
    ``every``-th tick, label the state the tree is in with the keys the planning agent would
    press there (``AStarAgent(budget).advise``, from a copy: the tree's play is not changed).
    Deterministic: the same tree and levels give the same examples."""
    from btc.stdlib.platformer import vocabulary
    from btc.stdlib.platformer.agents.astar import AStarAgent
    from btc.stdlib.platformer.context import observe
    from btc.stdlib.platformer.engine import GAME_RUNNING
    from btc.stdlib.platformer.vocabulary import PlatformerContext

    import btc

    from .fitness import module_importing

    if every < 1:
        raise ValueError("every must be at least 1")
    compiled = btc.compile(module_importing(tree), vocabularies=[vocabulary])
    teacher = AStarAgent(budget)
    examples: list[Example] = []
    ticks = simulations = 0
    for level in levels:
        world = level.world()  # type: ignore[attr-defined]
        radius = level.radius  # type: ignore[attr-defined]
        ctx = PlatformerContext(world)
        compiled.reset()
        best_x, best_tick = world.mario.x, 0
        while world.status == GAME_RUNNING:
            ctx.keys = 0
            if world.tick % every == 0:
                mask = observe(ctx, radius)
                keys = teacher.advise(world)
                simulations += teacher.nodes
                examples.append(Example(mask, keys))
            compiled.tick(ctx)
            world.step(ctx.keys)
            if world.mario.x > best_x:
                best_x, best_tick = world.mario.x, world.tick
            if stall_ticks is not None and world.tick - best_tick >= stall_ticks:
                break
        ticks += world.tick
    return Relabelled(examples, len(levels), ticks, simulations)


@dataclass(frozen=True)
class DaggerRound:
    """One round of :func:`dagger`: 0 is plain imitation of the demonstrations."""

    round: int
    #: Labelled ticks learned from (demonstrated + relabelled so far) and added this round.
    examples: int
    added: int
    #: The induced tree's size and training fitness (``fitness``'s score).
    nodes: int
    fitness: float
    #: The teacher's simulations and the tree's ticks played for this round's relabelling.
    simulations: int = 0
    ticks: int = 0


def dagger(
    examples: Sequence[Example],
    conditions: Sequence[Leaf],
    actions: Sequence[Leaf],
    fitness: Callable[[list[Node]], list[float]],
    label: Callable[[Node], Relabelled],
    rounds: int,
    *,
    max_nodes: int = 30,
) -> tuple[Node, Imitation, list[tuple[tuple[int, int], int, float, float]], list[DaggerRound]]:
    """:func:`imitate` the demonstrations, then ``rounds`` times: ``label(tree)`` (usually
    :func:`relabel` on the training levels) the states the last induced tree visits, add them
    to the examples and :func:`imitate` again.  Returns the tree that played best over all
    rounds (ties to the earlier round: relabelling must earn its place), its accuracy on all
    the examples it was induced from, :func:`imitate`'s sizes tried for it, and the rounds."""
    from btc import ast

    pool = list(examples)
    tree, imitation, tried = imitate(pool, conditions, actions, fitness, max_nodes=max_nodes)
    score = max(t[3] for t in tried)
    best = (score, tree, imitation, tried)
    history = [DaggerRound(0, len(pool), 0, ast.size(tree), score)]
    for r in range(1, rounds + 1):
        labelled = label(tree)
        pool.extend(labelled.examples)
        tree, imitation, tried = imitate(pool, conditions, actions, fitness, max_nodes=max_nodes)
        score = max(t[3] for t in tried)
        history.append(
            DaggerRound(
                r,
                len(pool),
                len(labelled.examples),
                ast.size(tree),
                score,
                labelled.simulations,
                labelled.ticks,
            )
        )
        if score > best[0]:
            best = (score, tree, imitation, tried)
    return best[1], best[2], best[3], history


def dagger_lines(history: Sequence[DaggerRound]) -> list[str]:
    """The learned file's header lines on the DAgger rounds (none without rounds)."""
    if len(history) < 2:
        return []
    added = sum(r.added for r in history)
    simulations = sum(r.simulations for r in history)
    best = max(history, key=lambda r: (r.fitness, -r.round))
    scores = ", ".join(f"{r.fitness:.4f}" for r in history)
    return [
        f"# dagger: {len(history) - 1} rounds, {added:,} states the imitation trees visited "
        f"labelled by astar:{DAGGER_BUDGET} (every {DAGGER_EVERY} ticks, "
        f"{simulations:,} simulations)",
        f"# dagger: training fitness by round {scores} (round 0: the demonstrations alone); "
        f"started from round {best.round} ({best.nodes} nodes)",
    ]
