"""The anti-bloat pass never lowers fitness and only drops what does not matter."""

from __future__ import annotations

import random

from btc.stdlib.learner.antibloat import anti_bloat, removals, simplify
from btc.stdlib.learner.fitness import Evaluator
from hypothesis import given, settings
from hypothesis import strategies as st
from toy import ACTIONS, CONDITIONS, ToyTask, tick

from btc import ast, gp
from btc.ast import Decorator, Fallback, Leaf, Sequence

TASK = ToyTask(["...#....E...#...", "..E..#.....#..E."])
PRIMS = gp.primitives(ACTIONS + CONDITIONS, decorators=("not",))


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_anti_bloat_never_lowers_fitness(seed):
    evaluator = Evaluator(TASK)
    tree = gp.generate(PRIMS, random.Random(seed), "full", max_depth=4, max_size=20)
    before = evaluator.fitness([tree])[0]
    pruned, after = anti_bloat(tree, evaluator.fitness)
    assert after >= before
    assert evaluator.fitness([pruned])[0] == after
    assert ast.size(pruned) <= ast.size(tree)


def test_anti_bloat_drops_rules_that_never_fire():
    useful = Fallback(
        [
            Sequence([Leaf("enemy", (1,)), Leaf("shoot")]),
            Sequence([Leaf("wall", (1,)), Leaf("jump"), Leaf("right")]),
            Leaf("right"),
        ]
    )
    dead_rule = Sequence([Leaf("enemy", (1,)), Leaf("wall", (1,)), Leaf("left")])
    bloated = Fallback([dead_rule, *useful.children])
    evaluator = Evaluator(TASK)
    pruned, fitness = anti_bloat(bloated, evaluator.fitness)
    assert fitness == 1.0
    assert ast.size(pruned) < ast.size(bloated)
    assert all(n != dead_rule for n in ast.walk(pruned))


def test_removals_never_empty_a_control_node():
    tree = Sequence([Fallback([Leaf("a")]), Decorator("not", (), Leaf("b"))])
    for candidate in removals(tree):
        for node in ast.walk(candidate):
            if isinstance(node, Sequence | Fallback):
                assert node.children


def _statuses(node, maps):
    out = []
    for m in maps:
        for x in range(len(m) - 2):
            out.append(tick(node, {"x": x, "map": list(m)}, keys := set()))
            out.append(frozenset(keys))
    return out


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_simplify_preserves_behaviour(seed):
    tree = gp.generate(PRIMS, random.Random(seed), "grow", max_depth=5, max_size=25)
    maps = ["..#.E..#E.#", "E#..##..EE."]
    assert _statuses(simplify(tree), maps) == _statuses(tree, maps)


def test_simplify_flattens_nested_fallbacks_and_single_children():
    a, b, c = Leaf("a"), Leaf("b"), Leaf("c")
    assert simplify(Fallback([Fallback([a, b]), Sequence([c])])) == Fallback([a, b, c])
