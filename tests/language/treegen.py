"""Random behaviour trees over a scripted vocabulary, for compiler/interpreter/py_trees tests.

The vocabulary ``scripted`` has conditions ``c(i)`` and actions ``a(i)`` whose outcomes on each
tick come from a table in the context, and which log every call, so two implementations can be
compared on statuses *and* on which leaves they ticked, in which order.

Stateful nodes log their whole lifecycle: ``w(i)`` is a stateful action (its outcome is
``a(i)``'s) that logs start, every tick with the number of ticks of its current run, and halt;
``limit(k)`` is a stateful decorator that fails after ``k`` ticks of one run without ticking its
child (so btc must halt the child) and logs start and halt; ``gate(k)`` is a function decorator
with a state dict.  ``put(i, {k})`` writes to
the blackboard and ``even({k})`` reads it.  Two implementations that share state between
instances, start a run at the wrong time, halt in a different order or read and write the
blackboard differently write different logs.
"""

from __future__ import annotations

import random

from hypothesis import strategies as st

from btc import ast
from btc.runtime import StatefulAction, StatefulDecorator
from btc.status import FAILURE, RUNNING, SUCCESS, Status
from btc.vocabulary import Output, Vocabulary

N_COND = 4
N_ACT = 4

vocab = Vocabulary("scripted")


@vocab.condition
def c(ctx, i: int) -> bool:
    ctx.log.append(("c", i))
    return ctx.conditions[i]


@vocab.action
def a(ctx, i: int) -> Status:
    ctx.log.append(("a", i))
    return ctx.actions[i]


@vocab.decorator
def gate(ctx, child, state, every: int) -> Status:
    """Ticks its child on every ``every``-th tick it is ticked; FAILURE otherwise."""
    state["n"] = state.get("n", 0) + 1
    if state["n"] % every:
        return FAILURE
    return child()


@vocab.action
class w(StatefulAction):
    """A stateful action: its outcome on each tick is ``a(i)``'s."""

    def start(self, ctx, i: int) -> Status:
        self.n = 0
        ctx.log.append(("w-start", i))
        return self.tick(ctx, i)

    def tick(self, ctx, i: int) -> Status:
        self.n += 1
        ctx.log.append(("w", i, self.n))
        return ctx.actions[i]

    def halt(self, ctx) -> None:
        ctx.log.append(("w-halt", self.n))


@vocab.decorator
class limit(StatefulDecorator):
    """Ticks its child for at most ``ticks`` ticks of one run, then FAILURE (a timeout)."""

    def start(self, ctx, child, ticks: int) -> Status:
        self.n = 0
        ctx.log.append(("limit-start", ticks))
        return self.tick(ctx, child, ticks)

    def tick(self, ctx, child, ticks: int) -> Status:
        self.n += 1
        if self.n > ticks:
            ctx.log.append(("limit-out", ticks))
            return FAILURE
        return child()

    def halt(self, ctx) -> None:
        ctx.log.append(("limit-halt", self.n))


@vocab.action
def put(ctx, i: int, slot: Output[int]) -> Status:
    """Writes the length of the log to a blackboard key; outcome as ``a(i)``'s."""
    slot.set(len(ctx.log))
    ctx.log.append(("put", i))
    return ctx.actions[i]


@vocab.condition
def even(ctx, value: int) -> bool:
    """Reads a blackboard key (``even({x})``)."""
    ctx.log.append(("even", value))
    return value % 2 == 0


#: Blackboard keys the random trees use; tests set them before the first tick.
KEYS = ("x", "y")


class Ctx:
    def __init__(self, conditions, actions):
        self.conditions = conditions
        self.actions = actions
        self.log: list = []


def contexts(seed: int, ticks: int, running: bool = True) -> list[Ctx]:
    rng = random.Random(seed)
    outcomes = [SUCCESS, FAILURE, RUNNING] if running else [SUCCESS, FAILURE]
    return [
        Ctx(
            [rng.random() < 0.5 for _ in range(N_COND)],
            [rng.choice(outcomes) for _ in range(N_ACT)],
        )
        for _ in range(ticks)
    ]


leaves = st.one_of(
    st.integers(0, N_COND - 1).map(lambda i: ast.Leaf("c", (i,))),
    st.integers(0, N_ACT - 1).map(lambda i: ast.Leaf("a", (i,))),
)
stateful_leaves = st.one_of(
    leaves,
    st.integers(0, N_ACT - 1).map(lambda i: ast.Leaf("w", (i,))),
    st.tuples(st.integers(0, N_ACT - 1), st.sampled_from(KEYS)).map(
        lambda t: ast.Leaf("put", (t[0], ast.Ref(t[1])))
    ),
    st.sampled_from(KEYS).map(lambda k: ast.Leaf("even", (ast.Ref(k),))),
)


def nodes(memory: bool = True, parallel: bool = True, stateful: bool = True, max_leaves=14):
    """Random trees; ``memory`` with ``parallel`` adds parallel*; ``stateful`` adds repeat,
    retry, repeat*, retry*, gate, limit and the stateful action w."""

    def extend(children):
        kids = st.lists(children, min_size=1, max_size=4)
        options = [
            kids.map(ast.Sequence),
            kids.map(ast.Fallback),
            children.map(lambda n: ast.Decorator("not", (), n)),
            children.map(lambda n: ast.Decorator("force_success", (), n)),
            children.map(lambda n: ast.Decorator("force_failure", (), n)),
        ]
        if memory:
            options += [
                kids.map(lambda k: ast.Sequence(k, memory=True)),
                kids.map(lambda k: ast.Fallback(k, memory=True)),
            ]
        if parallel:
            options.append(
                kids.flatmap(lambda k: st.integers(1, len(k)).map(lambda m: ast.Parallel(m, k)))
            )
        if parallel and memory:  # BehaviorTree.CPP's Parallel
            options.append(
                kids.flatmap(
                    lambda k: st.integers(1, len(k)).map(lambda m: ast.Parallel(m, k, True))
                )
            )
        if stateful:
            options += [
                st.tuples(st.sampled_from(["repeat", "retry"]), st.integers(1, 3), children).map(
                    lambda t: ast.Decorator(t[0], (t[1],), t[2])
                ),
                # BehaviorTree.CPP's Repeat / RetryUntilSuccessful (-1: forever)
                st.tuples(
                    st.sampled_from(["repeat*", "retry*"]),
                    st.sampled_from([-1, 1, 2, 3]),
                    children,
                ).map(lambda t: ast.Decorator(t[0], (t[1],), t[2])),
                st.tuples(st.integers(1, 3), children).map(
                    lambda t: ast.Decorator("gate", (t[0],), t[1])
                ),
                st.tuples(st.integers(1, 3), children).map(
                    lambda t: ast.Decorator("limit", (t[0],), t[1])
                ),
            ]
        return st.one_of(options)

    return st.recursive(stateful_leaves if stateful else leaves, extend, max_leaves=max_leaves)
