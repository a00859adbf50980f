"""Fitness evaluation: cache, budget, aggregation over levels, checkpoint preloads."""

from __future__ import annotations

import pytest
from btc.stdlib.learner.fitness import Budget, BudgetSpent, Evaluator, Outcome
from toy import ToyTask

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
