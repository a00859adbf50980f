"""Properties of the GP operators in btc.gp (valid trees, determinism, selection formulas)."""

from __future__ import annotations

import random
from collections import Counter

import pytest
from btc.stdlib.learner.fitness import module_importing
from btc.stdlib.platformer import vocabulary as platformer
from hypothesis import given, settings
from hypothesis import strategies as st

from btc import ast, gp
from btc.ast import Decorator, Fallback, Leaf, Parallel, Sequence
from btc.checker import check
from btc.status import SUCCESS
from btc.vocabulary import Vocabulary

vocab = Vocabulary("toy")


@vocab.action
def right(ctx):
    return SUCCESS


@vocab.action
def jump(ctx):
    return SUCCESS


@vocab.condition(domains={"dx": range(-1, 2), "dy": range(0, 2)})
def enemy(ctx, dx: int, dy: int) -> bool:
    return False


@vocab.condition
def can_jump(ctx) -> bool:
    return True


PRIMS = gp.primitives(
    vocab,
    controls=("sequence", "fallback", "sequence*", "parallel"),
    decorators=("not", "repeat"),
)
ALL_LEAVES = set(PRIMS.all_leaves)


def assert_valid(tree: ast.Node) -> None:
    """Structural validity: what the checker needs from a generated tree."""
    for node in ast.walk(tree):
        if isinstance(node, Leaf):
            assert node in ALL_LEAVES, node
        elif isinstance(node, Parallel):
            assert node.children
            assert 1 <= node.threshold <= len(node.children)
        elif isinstance(node, Sequence | Fallback):
            assert node.children
        elif isinstance(node, Decorator):
            assert (node.name, node.args) in {
                (n, a) for n, dom in PRIMS.decorators.items() for a in dom
            }
        else:
            raise AssertionError(f"unexpected node {node!r}")


seeds = st.integers(min_value=0, max_value=2**32 - 1)


@settings(max_examples=60, deadline=None)
@given(seeds, st.sampled_from(["grow", "full"]), st.integers(1, 5), st.integers(1, 25))
def test_generate_respects_limits_and_is_valid(seed, method, max_depth, max_size):
    tree = gp.generate(PRIMS, random.Random(seed), method, max_depth=max_depth, max_size=max_size)
    assert_valid(tree)
    assert ast.depth(tree) <= max_depth
    assert ast.size(tree) <= max_size


def test_full_method_reaches_the_depth_limit_when_the_budget_allows():
    for seed in range(20):
        tree = gp.generate(PRIMS, random.Random(seed), "full", max_depth=3, max_size=50)
        assert ast.depth(tree) == 3


def test_generate_from_a_plain_leaf_list():
    leaves = [Leaf("a"), Leaf("b"), Leaf("c", (1,))]
    tree = gp.generate(leaves, random.Random(1), "full", max_depth=3, max_size=20)
    assert {n for n in ast.walk(tree) if isinstance(n, Leaf)} <= set(leaves)


@settings(max_examples=40, deadline=None)
@given(seeds)
def test_generate_is_determined_by_the_seed(seed):
    a = gp.generate(PRIMS, random.Random(seed), max_depth=4, max_size=20)
    b = gp.generate(PRIMS, random.Random(seed), max_depth=4, max_size=20)
    assert a == b


def _pair(seed):
    rng = random.Random(seed)
    return (
        gp.generate(PRIMS, rng, "grow", max_depth=4, max_size=15),
        gp.generate(PRIMS, rng, "full", max_depth=3, max_size=15),
    )


@settings(max_examples=60, deadline=None)
@given(seeds, seeds)
def test_crossover_gives_valid_trees_and_conserves_nodes(tree_seed, seed):
    a, b = _pair(tree_seed)
    c, d = gp.crossover(a, b, random.Random(seed))
    assert_valid(c)
    assert_valid(d)
    # Swapping two subtrees moves nodes between the trees, never creates or drops any.
    assert ast.size(c) + ast.size(d) == ast.size(a) + ast.size(b)


@settings(max_examples=40, deadline=None)
@given(seeds, seeds)
def test_crossover_is_determined_by_the_seed(tree_seed, seed):
    a, b = _pair(tree_seed)
    assert gp.crossover(a, b, random.Random(seed)) == gp.crossover(a, b, random.Random(seed))


def test_crossover_can_swap_deep_subtrees():
    a = Sequence([Fallback([Leaf("right"), Sequence([Leaf("jump"), Leaf("right")])]), Leaf("jump")])
    b = Fallback([Leaf("can_jump"), Leaf("enemy", (0, 0))])
    depths = set()
    for seed in range(200):
        c, _ = gp.crossover(a, b, random.Random(seed))
        for address, node in ast.breadth_first(c):
            if node in (Leaf("can_jump"), Leaf("enemy", (0, 0))) and address:
                depths.add(len(address))
    assert 3 in depths  # a leaf of b landed below sequence > fallback > sequence


@settings(max_examples=60, deadline=None)
@given(seeds, seeds, st.integers(1, 6))
def test_mutation_keeps_the_shape_and_validity(tree_seed, seed, n):
    a, _ = _pair(tree_seed)
    m = gp.mutate(a, random.Random(seed), n, PRIMS)
    assert_valid(m)
    shape = [(addr, len(node.children)) for addr, node in ast.breadth_first(a)]
    assert [(addr, len(node.children)) for addr, node in ast.breadth_first(m)] == shape


def test_mutation_replaces_nodes_by_nodes_of_the_same_kind():
    tree = Sequence([Leaf("right"), Decorator("not", (), Leaf("can_jump"))])
    for seed in range(50):
        m = gp.mutate(tree, random.Random(seed), 4, PRIMS)
        assert isinstance(m, Sequence | Fallback | Parallel)
        assert isinstance(m.children[1], Decorator)
        assert isinstance(m.children[0], Leaf) and isinstance(m.children[1].child, Leaf)


def test_leaf_mutation_keeps_the_leaf_group_and_valid_arguments():
    seen = set()
    for seed in range(100):
        new = gp.mutate_node(Leaf("enemy", (0, 0)), PRIMS, random.Random(seed))
        assert new != Leaf("enemy", (0, 0))
        assert new in PRIMS.leaves["condition"]
        seen.add(new)
    assert len(seen) == len(PRIMS.leaves["condition"]) - 1


def test_mutating_n_nodes_changes_at_most_n_nodes():
    tree = gp.generate(PRIMS, random.Random(3), "full", max_depth=4, max_size=30)
    for n in range(1, 5):
        m = gp.mutate(tree, random.Random(n), n, PRIMS)
        changed = sum(
            1
            for (_, x), (_, y) in zip(ast.breadth_first(tree), ast.breadth_first(m), strict=True)
            if x._key != y._key or type(x) is not type(y)
        )
        assert changed <= n


def test_annealing_goes_from_many_mutations_to_one():
    schedule = [gp.annealed_mutations(g, 10, 5) for g in range(10)]
    assert schedule[0] == 5
    assert schedule[-1] == 1
    assert schedule == sorted(schedule, reverse=True)


def test_naive_probabilities_are_proportional_to_fitness():
    assert gp.naive_probabilities([1.0, 3.0, 0.0]) == [0.25, 0.75, 0.0]
    assert gp.naive_probabilities([0.0, 0.0]) == [0.5, 0.5]


def test_rank_probabilities_follow_the_geometric_formula():
    probs = gp.rank_probabilities([0.1, 0.9, 0.5, 0.3], p_c=0.6)
    # ranks: 0.9 -> 1, 0.5 -> 2, 0.3 -> 3, 0.1 -> 4 (last takes the remainder)
    assert probs[1] == pytest.approx(0.6)
    assert probs[2] == pytest.approx(0.4 * 0.6)
    assert probs[3] == pytest.approx(0.4**2 * 0.6)
    assert probs[0] == pytest.approx(0.4**3)
    assert sum(probs) == pytest.approx(1.0)


def _frequencies(selector, fitnesses, draws=20000, **kw):
    population = [Leaf(f"t{i}") for i in range(len(fitnesses))]
    picks = selector(population, fitnesses, random.Random(7), draws, **kw)
    counts = Counter(picks)
    return [counts[t] / draws for t in population]


def test_naive_selection_frequencies_match_the_formula():
    fitnesses = [0.1, 0.4, 0.2, 0.3]
    freq = _frequencies(gp.select_naive, fitnesses)
    for f, p in zip(freq, gp.naive_probabilities(fitnesses), strict=True):
        assert f == pytest.approx(p, abs=0.015)


def test_rank_space_selection_frequencies_match_the_formula():
    fitnesses = [0.1, 0.4, 0.2, 0.3, 0.05]
    freq = _frequencies(gp.select_rank_space, fitnesses, p_c=0.4)
    for f, p in zip(freq, gp.rank_probabilities(fitnesses, 0.4), strict=True):
        assert f == pytest.approx(p, abs=0.015)


def test_subtree_distance_is_a_jaccard_distance():
    a = Sequence([Leaf("right"), Leaf("jump")])
    b = Sequence([Leaf("right"), Leaf("can_jump")])
    assert gp.subtree_distance(a, a) == 0.0
    # S(a) = {a, right, jump}, S(b) = {b, right, can_jump}: 1 shared of 5
    assert gp.subtree_distance(a, b) == pytest.approx(1 - 1 / 5)
    assert gp.subtree_distance(Leaf("x"), Leaf("y")) == 1.0


def test_diversity_rank_first_pick_uses_fitness_rank_alone():
    # Before any pick all diversities are equal, so the combined order is the fitness order and
    # the first pick follows the rank probabilities.
    fitnesses = [0.2, 0.9, 0.5]
    population = [Leaf("a"), Leaf("b"), Leaf("c")]
    counts = Counter(
        gp.select_diversity_rank(population, fitnesses, random.Random(s), 1, p_c=0.5)[0]
        for s in range(6000)
    )
    probs = gp.rank_probabilities(fitnesses, 0.5)
    for tree, p in zip(population, probs, strict=True):
        assert counts[tree] / 6000 == pytest.approx(p, abs=0.03)


def test_diversity_rank_prefers_trees_unlike_those_already_picked():
    same = Sequence([Leaf("right"), Leaf("jump")])
    near = Sequence([Leaf("right"), Leaf("jump"), Leaf("right")])
    far = Fallback([Leaf("can_jump"), Leaf("enemy", (1, 0))])
    population = [same, near, far]
    fitnesses = [0.9, 0.7, 0.8]
    second = Counter()
    for s in range(3000):
        picks = gp.select_diversity_rank(population, fitnesses, random.Random(s), 2, p_c=0.7)
        if picks[0] is same:
            second[picks[1]] += 1
    # After `same` is picked, `far` (no shared subtree) is first in the combined ranking, so it
    # is drawn with P_c instead of its plain fitness-rank probability P_c(1-P_c).
    share = second[far] / sum(second.values())
    assert share == pytest.approx(0.7, abs=0.05)
    assert share > gp.rank_probabilities(fitnesses, 0.7)[2] + 0.3


def test_selection_is_determined_by_the_seed():
    population = [Leaf(f"t{i}") for i in range(6)]
    fitnesses = [0.3, 0.1, 0.6, 0.2, 0.9, 0.0]
    for selector in (gp.select_naive, gp.select_rank_space, gp.select_diversity_rank):
        a = selector(population, fitnesses, random.Random(11), 10)
        b = selector(population, fitnesses, random.Random(11), 10)
        assert a == b


def test_elite_returns_the_best_distinct_trees_best_first():
    a, b, c = Leaf("a"), Leaf("b"), Leaf("c")
    assert gp.elite([a, b, a, c], [0.5, 0.2, 0.5, 0.9], 2) == [c, a]


def test_size_limit_returns_the_parent_when_the_offspring_is_too_big():
    small = Leaf("right")
    big = Sequence([Leaf("right")] * 10)

    @gp.size_limit(5)
    def grow(tree, rng):
        return big

    assert grow(small, random.Random(0)) is small
    limited_cx = gp.size_limit(5)(gp.crossover)
    a = Sequence([Leaf("jump"), big])
    b = Sequence([Leaf("right"), Leaf("jump")])
    for seed in range(30):
        c, d = limited_cx(a, b, random.Random(seed))
        assert ast.size(d) <= 5 or d is b


def test_depth_limit_guards_depth():
    deep = Sequence([Sequence([Sequence([Leaf("right")])])])

    @gp.depth_limit(2)
    def deepen(tree):
        return deep

    leaf = Leaf("jump")
    assert deepen(leaf) is leaf


# -- against the real checker and the platformer vocabulary ------------------------------------


PLATFORMER = gp.primitives(
    platformer, controls=("sequence", "fallback", "fallback*", "parallel"), decorators=("not",)
)


@settings(max_examples=30, deadline=None)
@given(seeds, seeds)
def test_generated_crossed_and_mutated_trees_pass_the_checker(tree_seed, seed):
    rng = random.Random(tree_seed)
    a = gp.generate(PLATFORMER, rng, "grow", max_depth=4, max_size=20)
    b = gp.generate(PLATFORMER, rng, "full", max_depth=3, max_size=20)
    c, d = gp.crossover(a, b, random.Random(seed))
    m = gp.mutate(c, random.Random(seed), 3, PLATFORMER)
    for tree in (a, b, c, d, m):
        report = check(module_importing(tree), [platformer])
        assert report.ok, [x.render() for x in report.diagnostics]
