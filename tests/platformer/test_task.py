"""The learner's platformer task: candidates played from compiled parts play exactly like the
tree compiled whole (issue 22: T is compiled once per rule search, a rule's conditions once for
all its action sets, instead of each candidate whole)."""

from __future__ import annotations

import random

import pytest
from btc.stdlib.learner.fitness import module_importing
from btc.stdlib.learner.learner import compose
from btc.stdlib.platformer import load_level, run_episode, vocabulary
from btc.stdlib.platformer import task as task_module
from btc.stdlib.platformer.task import PlatformerTask, _Composed
from hypothesis import given, settings
from hypothesis import strategies as st

import btc
from btc import ast, gp
from btc.status import Status

LEVEL = (
    "name: small\ngenerate: {seed: 5, length: 90, difficulty: 2, gaps: true}"
    "\nmario: {mode: fire}\ntime_limit: 400\n"
)


@pytest.fixture(scope="module")
def level_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("level") / "small.yaml"
    path.write_text(LEVEL)
    return str(path)


def _whole(node, path):
    """The episode of ``node`` compiled in one piece, as ``btc run`` plays it."""
    tree = btc.compile(module_importing(node), vocabularies=[vocabulary])
    result = run_episode(tree, load_level(path), trace=True, stall_ticks=60)
    return result.status, result.fitness, result.ticks, result.trace


def _rule(task, rng):
    conditions = task.conditions()
    conds = rng.sample(conditions, rng.randint(1, 3))
    conds = [ast.Decorator("not", (), c) if rng.random() < 0.3 else c for c in conds]
    prims = gp.primitives(vocabulary.instances("action"))
    return conds, gp.generate(prims, rng, "grow", max_depth=3, max_size=5)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_a_rule_candidate_plays_like_the_tree_compiled_whole(level_path, seed):
    rng = random.Random(seed)
    task = PlatformerTask([level_path])
    tree = None
    for _ in range(rng.randint(2, 4)):  # T: a few rules before a default action
        tree = compose(*_rule(task, rng), tree)
    tree = compose([], rng.choice(vocabulary.instances("action")), None) if tree is None else tree
    tree = ast.Fallback([*tree.children, rng.choice(vocabulary.instances("action"))])
    task.trace(tree, 0)  # T is played first, as the learner does
    candidate = compose(*_rule(task, rng), tree)
    played = task.trace(candidate, 0)
    composed = task._tree(candidate)
    assert isinstance(composed, _Composed)  # the rule's code, then T's
    assert isinstance(composed.first, _Composed)  # the rule: its conditions, then its actions
    # field conditions as a closure over their calls, an action tree as one press: no code
    assert isinstance(composed.first.first, task_module._Part)
    kids = candidate.children[0].children
    rest = kids[next(i for i, c in enumerate(kids) if task.effect(c) is not None) :]
    acts = rest[0] if len(rest) == 1 else ast.Sequence(rest)
    assert isinstance(composed.first.then, task_module._Part) == (task.effect(acts) is not None)
    status, fitness, ticks, trace = _whole(candidate, level_path)
    assert (played.outcome.status, played.outcome.fitness, played.outcome.ticks) == (
        status,
        fitness,
        ticks,
    )
    assert played.xs == tuple(trace.xs)
    assert played.effects == tuple(trace.keys)


def test_a_stateful_tree_is_compiled_whole(level_path):
    task = PlatformerTask([level_path])
    tree = btc.parse_expr(
        "fallback(sequence(obstacle(1, 0), jump), sequence*(enemy(1, 0), shoot, right),"
        " sequence(can_jump, jump), right)"
    )
    task.run(ast.Fallback(tree.children[1:]), 0)
    assert not isinstance(task._tree(tree), _Composed)


class _FixedPart:
    """A compiled part that returns a fixed status and counts its ticks."""

    def __init__(self, status):
        self.status, self.ticks = status, 0

    def tick(self, ctx):
        self.ticks += 1
        return self.status

    def reset(self):
        pass


@pytest.mark.parametrize("conditions", list(Status))
@pytest.mark.parametrize("actions", list(Status))
def test_a_composed_rule_before_t_ticks_as_fallback_of_sequence_then_t(conditions, actions):
    from btc.stdlib.platformer.task import _FAILURE, _SUCCESS

    parts = _FixedPart(conditions), _FixedPart(actions), _FixedPart(Status.RUNNING)
    rule = _Composed(parts[0], parts[1], _SUCCESS)
    status = _Composed(rule, parts[2], _FAILURE).tick(None)
    head = actions if conditions is Status.SUCCESS else conditions
    assert status == (Status.RUNNING if head is Status.FAILURE else head)
    assert [p.ticks for p in parts] == [
        1,
        int(conditions is Status.SUCCESS),
        int(head is Status.FAILURE),
    ]


def test_a_new_rest_is_composed_rule_by_rule_then_compiled_whole_when_shared(level_path):
    task = PlatformerTask([level_path])
    rules = [
        "sequence(obstacle(1, 0), jump, right)",
        "sequence(enemy(1, 0), not can_jump, left)",
        "sequence(obstacle(2, -1), right, jump)",
        "sequence(enemy(2, 0), shoot)",
    ]
    rest = btc.parse_expr(f"fallback({', '.join(rules[1:])}, right)")
    first = ast.Fallback([btc.parse_expr(rules[0]), *rest.children])
    played = task.trace(first, 0)
    composed = task._tree(first)
    assert isinstance(composed.then, _Composed)  # its rest, new: composed, not compiled
    status, fitness, ticks, trace = _whole(first, level_path)
    assert (played.outcome.status, played.outcome.fitness, played.xs) == (
        status,
        fitness,
        tuple(trace.xs),
    )
    # Another tree with the same rest: the rest is now compiled in one piece.
    second = ast.Fallback([btc.parse_expr("sequence(can_jump, jump)"), *rest.children])
    again = task.trace(second, 0)
    assert not isinstance(task._tree(second).then, _Composed)
    status, fitness, ticks, trace = _whole(second, level_path)
    assert (again.outcome.status, again.outcome.fitness, again.xs) == (
        status,
        fitness,
        tuple(trace.xs),
    )
