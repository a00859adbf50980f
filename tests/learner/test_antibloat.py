"""The anti-bloat pass never lowers fitness and only drops what does not matter."""

from __future__ import annotations

import random

from btc.stdlib.learner.antibloat import anti_bloat, plays_like, prune_unused, removals, simplify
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


# -- free removals: usage recorded on every tick ------------------------------------------------

FREE_PRIMS = gp.primitives(ACTIONS + CONDITIONS, decorators=("not",), max_children=4)


def _usage(task, tree):
    total: dict = {}
    for level in range(task.n_levels):
        for address, bits in task.record(tree, level)[1].items():
            total[address] = total.get(address, 0) | bits
    return total


def _episodes(task, tree):
    """Everything an episode shows: per level, the outcome and x and condition values per tick."""
    return [task.trace(tree, level) for level in range(task.n_levels)]


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_free_removals_give_identical_episodes(seed):
    tree = gp.generate(FREE_PRIMS, random.Random(seed), "grow", max_depth=5, max_size=30)
    pruned = simplify(prune_unused(tree, _usage(TASK, tree), TASK.effectful))
    assert ast.size(pruned) <= ast.size(tree)
    assert _episodes(TASK, pruned) == _episodes(TASK, tree)


def test_never_ticked_subtrees_are_removed_and_episodes_stay_identical():
    never = Sequence([Leaf("left"), Leaf("jump")])  # after `right`, which always succeeds
    tree = Fallback(
        [Sequence([Leaf("enemy", (1,)), Leaf("shoot")]), Leaf("right"), never, Leaf("shoot")]
    )
    usage = _usage(TASK, tree)
    assert (2,) not in usage and (3,) not in usage
    pruned = prune_unused(tree, usage, TASK.effectful)
    assert pruned == Fallback([Sequence([Leaf("enemy", (1,)), Leaf("shoot")]), Leaf("right")])
    assert _episodes(TASK, pruned) == _episodes(TASK, tree)


def test_a_condition_that_never_decided_anything_is_removed():
    # No enemy on the map: `not enemy(1)` is ticked on every tick and always succeeds.
    task = ToyTask(["...#....#..."])
    rule = Sequence([Decorator("not", (), Leaf("enemy", (1,))), Leaf("wall", (1,)), Leaf("jump")])
    tree = Fallback([rule, Leaf("right")])
    pruned = prune_unused(tree, _usage(task, tree), task.effectful)
    assert pruned == Fallback([Sequence([Leaf("wall", (1,)), Leaf("jump")]), Leaf("right")])
    assert _episodes(task, pruned) == _episodes(task, tree)


def test_a_ticked_action_is_never_removed_for_free():
    task = ToyTask(["........"])
    tree = Sequence([Leaf("jump"), Leaf("right")])  # jump always succeeds, but presses a key
    assert prune_unused(tree, _usage(task, tree), task.effectful) == tree


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_candidates_that_play_like_a_recorded_tree_give_identical_episodes(seed):
    tree = gp.generate(FREE_PRIMS, random.Random(seed), "full", max_depth=4, max_size=30)
    usage = _usage(TASK, tree)
    reference = _episodes(TASK, tree)
    for candidate in removals(tree):
        if plays_like(candidate, tree, usage, TASK.effectful):
            assert _episodes(TASK, candidate) == reference


def test_the_quick_leaf_check_rejects_no_candidate_the_matcher_accepts():
    from btc.stdlib.learner import antibloat

    calls = {"rejected": 0}
    lacks = antibloat._lacks

    def counting(have, required):
        rejected = lacks(have, required)
        calls["rejected"] += rejected
        return rejected

    accepted = 0
    for seed in range(40):
        rng = random.Random(seed)
        tree = gp.generate(FREE_PRIMS, rng, "full", max_depth=4, max_size=30)
        usage = _usage(TASK, tree)
        candidates = [*removals(tree), simplify(prune_unused(tree, usage, TASK.effectful))]
        candidates += [c2 for c in candidates[:3] for c2 in removals(c)]
        antibloat._lacks = counting
        try:
            checked = [plays_like(c, tree, usage, TASK.effectful, {}) for c in candidates]
            antibloat._lacks = lambda have, required: False  # the matcher alone
            matched = [plays_like(c, tree, usage, TASK.effectful, {}) for c in candidates]
        finally:
            antibloat._lacks = lacks
        assert checked == matched, seed
        accepted += sum(matched)
    assert accepted and calls["rejected"]  # both answers were given


def test_plays_like_accepts_free_pruning_and_rejects_other_trees():
    task = ToyTask(["...#....#..."])
    rule = Sequence([Decorator("not", (), Leaf("enemy", (1,))), Leaf("wall", (1,)), Leaf("jump")])
    tree = Fallback([rule, Leaf("right")])
    usage = _usage(task, tree)
    free = simplify(prune_unused(tree, usage, task.effectful))
    assert plays_like(free, tree, usage, task.effectful)
    assert not plays_like(Leaf("right"), tree, usage, task.effectful)
    assert not plays_like(Fallback([rule, Leaf("left")]), tree, usage, task.effectful)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_anti_bloat_with_free_removals_never_lowers_fitness(seed):
    evaluator = Evaluator(TASK)
    tree = gp.generate(FREE_PRIMS, random.Random(seed), "full", max_depth=4, max_size=24)
    before = evaluator.fitness([tree])[0]
    pruned, after = anti_bloat(
        tree,
        lambda trees: evaluator.fitness(trees, record=True),
        fitness=before,
        usage_of=evaluator.usage,
        effectful=TASK.effectful,
        recorded=evaluator.recorded,
        same_as=evaluator.same_as,
    )
    assert after >= before
    assert ast.size(pruned) <= ast.size(tree)
    assert Evaluator(TASK).fitness([pruned])[0] == after  # a fresh simulation agrees


def test_free_removals_save_episodes_and_reach_the_same_fitness():
    tree = Fallback(
        [
            Sequence([Leaf("enemy", (1,)), Leaf("wall", (1,)), Leaf("left")]),  # never fires
            Sequence([Leaf("enemy", (1,)), Leaf("shoot")]),
            Sequence([Leaf("wall", (1,)), Leaf("jump"), Leaf("right")]),
            Leaf("right"),
            Sequence([Leaf("left"), Leaf("jump")]),  # never ticked
        ]
    )
    plain = Evaluator(TASK)
    _, plain_fitness = anti_bloat(tree, plain.fitness)
    free = Evaluator(TASK)
    _, free_fitness = anti_bloat(
        tree,
        lambda trees: free.fitness(trees, record=True),
        usage_of=free.usage,
        effectful=TASK.effectful,
        recorded=free.recorded,
        same_as=free.same_as,
    )
    assert free_fitness == plain_fitness == 1.0
    assert free.episodes < plain.episodes


def test_platformer_usage_from_the_interpreter_prunes_without_changing_the_episode(tmp_path):
    from btc.stdlib.learner.fitness import module_importing
    from btc.stdlib.platformer import load_level, run_episode, vocabulary
    from btc.stdlib.platformer.task import PlatformerTask

    import btc

    path = tmp_path / "small.yaml"
    path.write_text(
        "name: small\ngenerate: {seed: 1, length: 60, difficulty: 1, enemies: none, gaps: false}"
        "\nmario: {mode: fire}\ntime_limit: 1500\n"
    )
    task = PlatformerTask([str(path)])
    tree = btc.parse_expr(
        "fallback(sequence(enemy(1, 0), shoot), sequence(obstacle(1, 0), can_jump, jump),"
        " right, sequence(left, crouch))"
    )
    outcome, usage = task.record(tree, 0)
    assert outcome == task.run(tree, 0)
    pruned = simplify(prune_unused(tree, usage, task.effectful))
    assert ast.size(pruned) < ast.size(tree)
    assert "left" not in btc.format(pruned)  # behind `right`, never ticked

    def episode(node):
        compiled = btc.compile(module_importing(node), vocabularies=[vocabulary])
        result = run_episode(compiled, load_level(str(path)), trace=True)
        return result.status, result.fitness, result.trace

    assert episode(pruned) == episode(tree)


def test_platformer_usage_is_by_address_for_nodes_past_max_address(tmp_path, monkeypatch):
    # Nodes deeper than btc.names.MAX_ADDRESS are recorded as "main:~N" (preorder numbers);
    # the task gives their usage under their addresses all the same.
    from btc.stdlib.platformer.task import PlatformerTask

    import btc
    from btc import names

    path = tmp_path / "small.yaml"
    path.write_text(
        "name: small\ngenerate: {seed: 1, length: 60, difficulty: 1, enemies: none, gaps: false}"
        "\nmario: {mode: fire}\ntime_limit: 300\n"
    )
    task = PlatformerTask([str(path)])
    tree = btc.parse_expr(
        "fallback(sequence(enemy(1, 0), shoot), sequence(obstacle(1, 0), not not can_jump, jump),"
        " right)"
    )
    expected = task.record(tree, 0)
    monkeypatch.setattr(names, "MAX_ADDRESS", 1)
    outcome, usage = task.record(tree, 0)
    assert (outcome, usage) == expected
    assert (1, 1, 0, 0) in usage  # can_jump, 4 levels down


MANY = ToyTask(
    ["...#....E...#...", "..E..#.....#..E.", ".....#..E.....#.", "..#...E...#....."]
    + ["....E....#..E...", ".#.....#...E...."]
)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 1.0))
def test_fitness_at_least_answers_the_comparison_exactly(seed, threshold):
    tree = gp.generate(PRIMS, random.Random(seed), "full", max_depth=4, max_size=20)
    exact = Evaluator(MANY).fitness([tree])[0]
    bounded = Evaluator(MANY)
    value = bounded.fitness_at_least(tree, threshold)
    if exact >= threshold:
        assert value == exact
    else:
        assert exact <= value < threshold  # an upper bound, below the threshold
    assert bounded.episodes <= MANY.n_levels


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_bounded_anti_bloat_keeps_the_same_tree_in_fewer_episodes(seed):
    tree = gp.generate(PRIMS, random.Random(seed), "full", max_depth=4, max_size=24)
    plain = Evaluator(MANY)
    plain_tree, plain_fitness = anti_bloat(tree, plain.fitness)
    bounded = Evaluator(MANY)
    bounded_tree, bounded_fitness = anti_bloat(
        tree, bounded.fitness, at_least=bounded.fitness_at_least
    )
    assert (bounded_tree, bounded_fitness) == (plain_tree, plain_fitness)
    assert bounded.episodes <= plain.episodes


def test_bounded_anti_bloat_stops_a_refuted_candidate_early():
    useful = [
        Sequence([Leaf("enemy", (1,)), Leaf("shoot")]),
        Sequence([Leaf("wall", (1,)), Leaf("jump"), Leaf("right")]),
        Leaf("right"),
    ]
    tree = Fallback(useful)
    plain = Evaluator(MANY)
    assert plain.fitness([tree])[0] == 1.0
    _, fitness = anti_bloat(tree, plain.fitness, fitness=1.0)
    bounded = Evaluator(MANY)
    bounded.fitness([tree])
    _, same = anti_bloat(tree, bounded.fitness, fitness=1.0, at_least=bounded.fitness_at_least)
    assert same == fitness == 1.0
    # Every removal loses a level; the plain pass plays each candidate on all six levels.
    assert bounded.episodes - MANY.n_levels < (plain.episodes - MANY.n_levels) / 2


def _interpreter_usage(node, level_path):
    """The usage of ``node``'s episode as the reference interpreter records it."""
    from btc.stdlib.learner.fitness import module_importing
    from btc.stdlib.platformer import load_level, run_episode, vocabulary

    from btc.interpreter import Interpreter
    from btc.names import parse_node_id

    interpreter = Interpreter(module_importing(node), [vocabulary], record=True)
    bits = {"success": 1, "failure": 2, "running": 4}
    seen: dict = {}

    def on_tick(world, ctx):
        for name, status in interpreter.last_statuses.items():
            seen[name] = seen.get(name, 0) | bits[status.value]

    result = run_episode(interpreter, load_level(level_path), stall_ticks=60, on_tick=on_tick)
    numbering = ast.Numbering()
    usage = {}
    for name, value in seen.items():
        where = parse_node_id(name)[1]
        usage[numbering.address(node, where) if isinstance(where, int) else where] = value
    return result, usage


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_platformer_record_gives_the_reference_interpreters_usage(tmp_path_factory, seed):
    # Task.record works the statuses out from the engine's condition masks, or plays the
    # compiled tree built with trace=True (issue 22: the interpreter was a third of a learning
    # run); either way every node's statuses are the interpreter's, tick by tick.
    from btc.stdlib.platformer import vocabulary
    from btc.stdlib.platformer.task import PlatformerTask

    path = tmp_path_factory.mktemp("level") / "small.yaml"
    path.write_text(
        "name: small\ngenerate: {seed: 3, length: 80, difficulty: 2, gaps: true}"
        "\nmario: {mode: fire}\ntime_limit: 400\n"
    )
    task = PlatformerTask([str(path)])
    # Conditions of the receptive field (worked out from the engine's masks) and one outside
    # it (the traced tree records those trees).
    outside = ast.Leaf("obstacle", (4, 0))
    prims = gp.primitives(
        vocabulary.instances("action") + task.conditions()[::3] + [outside],
        decorators=("not", "force_success", "force_failure"),
        max_children=4,
    )
    tree = gp.generate(prims, random.Random(seed), "grow", max_depth=5, max_size=30)
    outcome, usage = task.record(tree, 0)
    result, expected = _interpreter_usage(tree, str(path))
    assert usage == expected
    assert (outcome.fitness, outcome.ticks, outcome.status) == (
        result.fitness,
        result.ticks,
        result.status,
    )
