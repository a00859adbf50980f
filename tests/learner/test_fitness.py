"""Fitness evaluation: cache, budget, aggregation over levels, checkpoint preloads."""

from __future__ import annotations

import random

import pytest
from btc.stdlib.learner.fitness import Budget, BudgetSpent, Evaluator, Outcome
from hypothesis import given, settings
from hypothesis import strategies as st
from toy import ACTIONS, CONDITIONS, ToyTask

from btc import gp
from btc.ast import Fallback, Leaf, Sequence

SOLVER = Fallback(
    [
        Sequence([Leaf("enemy", (1,)), Leaf("shoot")]),
        Sequence([Leaf("wall", (1,)), Leaf("jump"), Leaf("right")]),
        Leaf("right"),
    ]
)


def test_a_tree_is_simulated_once_per_level():
    task = ToyTask(["..#..", "...E."])
    evaluator = Evaluator(task)
    evaluator.fitness([Leaf("right"), Leaf("right")])
    evaluator.fitness([Leaf("right")])
    assert task.runs == 2
    assert evaluator.episodes == 2
    assert evaluator.cache_hits == 4


def test_several_levels_aggregate_to_the_mean_and_reach_one_only_when_all_are_won():
    task = ToyTask(["..#....", "...E..."])
    evaluator = Evaluator(task)
    (right,) = evaluator.fitness([Leaf("right")])
    per_level = [o.fitness for o in evaluator.outcomes([Leaf("right")])[0]]
    assert right == pytest.approx(sum(per_level) / 2)
    assert right < 1.0
    assert evaluator.fitness([SOLVER]) == [1.0]


def test_the_episode_budget_stops_before_the_next_batch():
    evaluator = Evaluator(ToyTask(["....."]), budget=Budget(episodes=2))
    evaluator.fitness([Leaf("right"), Leaf("left")])
    with pytest.raises(BudgetSpent):
        evaluator.fitness([Leaf("jump")])
    # Evaluation outside the budget (anti-bloat, final scores) still works.
    evaluator.fitness([Leaf("jump")], enforce_budget=False)


def test_preloaded_results_count_as_episodes_on_first_use_only():
    task = ToyTask(["....."])
    evaluator = Evaluator(task)
    evaluator.preload([(Leaf("right"), 0, Outcome(1.0, True, 4))])
    assert evaluator.fitness([Leaf("right")]) == [1.0]
    evaluator.fitness([Leaf("right")])
    assert task.runs == 0
    assert (evaluator.episodes, evaluator.cache_hits, evaluator.ticks) == (1, 1, 4)


def test_the_empty_tree_can_be_scored():
    evaluator = Evaluator(ToyTask(["....."]))
    assert evaluator.fitness([None]) == [0.0]


def test_trees_equal_after_simplify_share_one_simulation():
    task = ToyTask(["..#.."])
    evaluator = Evaluator(task)
    a = evaluator.fitness([Fallback([Fallback([Leaf("right"), Leaf("jump")]), Leaf("left")])])
    b = evaluator.fitness([Fallback([Leaf("right"), Sequence([Leaf("jump")]), Leaf("left")])])
    assert a == b
    assert (task.runs, evaluator.episodes, evaluator.cache_hits) == (1, 1, 1)


def test_a_proved_equivalent_costs_no_episode_and_is_not_checkpointed():
    task = ToyTask(["..#.."])
    evaluator = Evaluator(task)
    evaluator.fitness([SOLVER])
    evaluator.same_as(Leaf("right"), SOLVER)  # (a deliberate lie, to see it is taken as told)
    assert evaluator.fitness([Leaf("right")]) == evaluator.fitness([SOLVER])
    assert (task.runs, evaluator.episodes) == (1, 1)
    assert [node for node, _, _ in evaluator.entries()] == [evaluator.key(SOLVER)]


def test_recorded_evaluation_counts_each_episode_once_and_keeps_the_usage():
    task = ToyTask(["..#..", "...E."])
    evaluator = Evaluator(task)
    evaluator.fitness([SOLVER], record=True)
    assert evaluator.episodes == 2
    usage = evaluator.usage(SOLVER)  # already recorded: no new episode
    assert evaluator.episodes == 2
    assert usage[()] == 1  # the root only ever succeeded
    assert [tree for tree, _ in evaluator.recorded()] == [SOLVER]


def test_usage_of_a_cached_tree_is_a_new_counted_episode_per_level():
    task = ToyTask(["..#..", "...E."])
    evaluator = Evaluator(task)
    evaluator.fitness([SOLVER])
    evaluator.usage(SOLVER)
    assert (task.runs, evaluator.episodes) == (4, 4)


def test_a_preloaded_result_evaluated_with_recording_is_replayed_but_counted_once():
    task = ToyTask(["....."])
    evaluator = Evaluator(task)
    evaluator.preload([(Leaf("right"), 0, Outcome(0.99, False, 4))])
    evaluator.fitness([Leaf("right")], record=True)
    evaluator.fitness([Leaf("right")], record=True)
    assert (task.runs, evaluator.episodes) == (1, 1)
    assert evaluator.usage(Leaf("right")) == {(): 1}


def test_platformer_actions_press_exactly_the_keys_effect_assumes():
    from btc.stdlib.platformer import vocabulary
    from btc.stdlib.platformer.task import PlatformerTask
    from btc.stdlib.platformer.vocabulary import ACTION_KEYS

    from btc.status import SUCCESS

    class Ctx:
        keys = 0

        def press(self, key):
            self.keys |= key
            return SUCCESS

    task = PlatformerTask([])
    for leaf in vocabulary.instances("action"):
        ctx = Ctx()
        assert vocabulary[leaf.name].function(ctx) is SUCCESS
        assert ctx.keys == ACTION_KEYS[leaf.name] == task.effect(leaf)
    keys = ACTION_KEYS
    jump_right = Sequence([Leaf("jump"), Fallback([Leaf("right"), Leaf("left")])])
    assert task.effect(jump_right) == keys["jump"] | keys["right"]
    assert task.effect(Sequence([Leaf("can_jump"), Leaf("jump")])) is None


def test_action_trees_with_the_same_keys_share_one_simulation():
    task = ToyTask(["..#.."])
    evaluator = Evaluator(task)
    rule = [Leaf("wall", (1,))]
    a = Fallback([Sequence([*rule, Leaf("jump"), Leaf("right")]), Leaf("right")])
    b = Fallback(
        [
            Sequence([*rule, Fallback([Sequence([Leaf("right"), Leaf("jump")]), Leaf("left")])]),
            Leaf("right"),
        ]
    )
    assert evaluator.fitness([a]) == evaluator.fitness([b])
    assert (task.runs, evaluator.episodes) == (1, 1)


def test_platformer_canonical_trees_play_identically(tmp_path):
    from btc.stdlib.platformer.task import PlatformerTask

    import btc

    path = tmp_path / "small.yaml"
    path.write_text(
        "name: small\ngenerate: {seed: 1, length: 60, difficulty: 1, enemies: none, gaps: false}"
        "\nmario: {mode: fire}\ntime_limit: 1500\n"
    )
    task = PlatformerTask([str(path)])
    tree = btc.parse_expr(
        "fallback(sequence(obstacle(1, 0), fallback(sequence(jump, right), left)),"
        " force_success sequence(right, right), sequence(jump, can_jump, shoot, right))"
    )
    canonical = task.canonical(tree)
    assert canonical == btc.parse_expr(
        "fallback(sequence(obstacle(1, 0), sequence(right, jump)), right,"
        " sequence(jump, can_jump, sequence(right, shoot)))"
    )
    a, b = task.trace(tree, 0), task.trace(canonical, 0)
    assert (a.outcome, a.xs, a.effects) == (b.outcome, b.xs, b.effects)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_cache_keys_play_like_the_trees_they_stand_for(seed):
    task = ToyTask(["...#....E...#...", "..E..#.....#..E."])
    evaluator = Evaluator(task)
    prims = gp.primitives(ACTIONS + CONDITIONS, decorators=("not",), max_children=4)
    tree = gp.generate(prims, random.Random(seed), "grow", max_depth=5, max_size=30)
    key = evaluator.key(tree)
    assert evaluator.key(key) == key
    for level in range(task.n_levels):
        a, b = task.trace(tree, level), task.trace(key, level)
        assert (a.outcome, a.xs, a.effects) == (b.outcome, b.xs, b.effects)


def test_the_platformer_task_keeps_its_old_import_path():
    # It moved to the platformer package; the learner's module still names it, on first use.
    import btc.stdlib.learner.fitness as fitness
    from btc.stdlib.platformer.task import PlatformerTask
    from btc.stdlib.platformer.vocabulary import ACTION_KEYS

    assert fitness.PlatformerTask is PlatformerTask
    assert fitness.action_keys() == ACTION_KEYS
    with pytest.raises(AttributeError):
        fitness.NoSuchTask  # noqa: B018


class _CountingPool:
    """A stand-in for the process pool: plays in this process and counts the jobs it got."""

    def __init__(self, task) -> None:
        self.task, self.jobs = task, 0

    def map(self, worker, jobs, chunksize=1):
        self.jobs += len(jobs)
        play = self.task.trace if worker.__name__ == "_worker_trace" else self.task.run
        return [play(node, level) for node, level, _ in jobs]


def _pooled(n_levels: int):
    task = ToyTask(["..#.."] * n_levels)
    evaluator = Evaluator(task, workers=2)
    pool = _CountingPool(task)
    evaluator._get_pool = lambda: pool
    return evaluator, pool


def test_the_pool_plays_a_batch_of_at_least_two_episodes_a_worker():
    evaluator, pool = _pooled(4)
    evaluator.fitness([Leaf("right")])
    assert pool.jobs == 4


def test_a_batch_smaller_than_two_episodes_a_worker_is_played_in_the_parent():
    # Issue 22: the round trips cost more than such batches' episodes.
    evaluator, pool = _pooled(3)
    evaluator.fitness([Leaf("right")])
    assert pool.jobs == 0 and evaluator.episodes == 3


def test_a_traced_batch_below_trace_batch_is_played_in_the_parent():
    evaluator, pool = _pooled(8)
    traced = evaluator.outcomes([Leaf("right")], trace=True)
    assert pool.jobs == 0 and len(traced[0]) == 8
