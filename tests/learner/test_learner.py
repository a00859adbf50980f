"""The learner (DESIGN.md §7) on the toy corridor game."""

from __future__ import annotations

import pytest
from btc.stdlib.learner.fitness import Budget, Evaluator
from btc.stdlib.learner.gp_search import GPSettings
from btc.stdlib.learner.learner import Learner, Settings, compose
from toy import ToyTask

from btc import ast
from btc.ast import Fallback, Leaf, Sequence

MAPS = ["...#.....E....#..E....#.", "..E...#...#..E...E..."]


def learn(maps=MAPS, **kw):
    evaluator = Evaluator(ToyTask(maps), budget=kw.pop("budget", None))
    events = []
    result = Learner(evaluator, Settings(**kw), observer=events.append).run()
    return result, evaluator, events


def test_compose_puts_the_new_rule_first_in_a_flat_fallback():
    t = Fallback([Sequence([Leaf("c"), Leaf("x")]), Leaf("right")])
    new = compose([Leaf("d")], Sequence([Leaf("jump"), Leaf("right")]), t)
    assert new == Fallback(
        [
            Sequence([Leaf("d"), Leaf("jump"), Leaf("right")]),
            Sequence([Leaf("c"), Leaf("x")]),
            Leaf("right"),
        ]
    )
    assert compose([Leaf("d")], Leaf("jump"), Leaf("right")) == Fallback(
        [Sequence([Leaf("d"), Leaf("jump")]), Leaf("right")]
    )


def test_the_learner_solves_the_toy_levels():
    result, evaluator, _ = learn(tau=3)
    assert result.fitness == 1.0
    assert result.per_level == [1.0, 1.0]
    assert result.complete
    assert evaluator.fitness([result.tree]) == [1.0]


def test_the_same_seed_gives_the_same_tree_and_counts():
    a, ev_a, _ = learn(seed=5, tau=3)
    b, ev_b, _ = learn(seed=5, tau=3)
    assert a.tree == b.tree
    assert (ev_a.episodes, ev_a.cache_hits) == (ev_b.episodes, ev_b.cache_hits)


def test_anti_bloat_does_not_grow_the_tree_or_lower_fitness():
    bloated, _, _ = learn(tau=3, antibloat=False)
    pruned, _, _ = learn(tau=3)
    assert pruned.size_after <= bloated.size_after
    assert pruned.fitness >= bloated.fitness
    assert pruned.size_before == bloated.size_after


def test_a_spent_budget_returns_the_best_tree_so_far():
    result, evaluator, _ = learn(tau=3, budget=Budget(episodes=8))
    assert result.stopped_by == "budget"
    assert not result.complete
    assert result.tree is not None
    assert evaluator.fitness([result.tree], enforce_budget=False)[0] == result.fitness


def test_every_batch_is_reported_with_the_counters():
    _, evaluator, events = learn(tau=3)
    assert events
    assert {"phase", "rule", "generation", "best", "mean", "episodes", "cache_hits"} <= set(
        events[0]
    )
    assert [e["episodes"] for e in events] == sorted(e["episodes"] for e in events)
    bests = [e["best"] for e in events]
    assert bests == sorted(bests)


@pytest.mark.parametrize("selection", ["naive", "rank", "diversity"])
def test_pure_gp_improves_on_the_empty_tree(selection):
    gp_settings = GPSettings(population=12, generations=6, selection=selection, max_size=12)
    result, evaluator, _ = learn(
        ["..#...E..", "...E..#.."], method="gp", full_gp=gp_settings, budget=Budget(400)
    )
    assert result.fitness > evaluator.fitness([None])[0]
    assert ast.size(result.tree) <= 12


def test_candidates_skipped_as_unchanged_really_play_like_the_tree():
    task = ToyTask(MAPS)
    evaluator = Evaluator(task)
    skipped = []
    plain_same_as = evaluator.same_as

    def same_as(node, like, levels=None):
        if levels is not None:
            skipped.extend((node, like, level) for level in levels)
        plain_same_as(node, like, levels)

    evaluator.same_as = same_as
    result = Learner(evaluator, Settings(tau=3, antibloat=False)).run()
    assert result.fitness == 1.0
    assert skipped
    for node, like, level in skipped:
        a, b = task.trace(node, level), task.trace(like, level)
        assert (a.outcome, a.xs, a.effects) == (b.outcome, b.xs, b.effects)


def test_action_effects_save_episodes_without_changing_the_result():
    class Opaque(ToyTask):
        """The same game, without the effects that skipping and canonical keys need."""

        effect = None
        canonical = None

    fast_result, fast, _ = learn(tau=3)
    slow = Evaluator(Opaque(MAPS))
    slow_result = Learner(slow, Settings(tau=3)).run()
    assert fast_result.tree == slow_result.tree
    assert fast.episodes < slow.episodes


def test_candidates_proved_like_earlier_candidates_really_play_like_them():
    task = ToyTask(MAPS)
    evaluator = Evaluator(task)
    bases, skipped = [], []
    plain_same_as, plain_trace = evaluator.same_as, evaluator.trace

    def same_as(node, like, levels=None):
        if levels is not None:
            skipped.extend((node, like, level) for level in levels)
        plain_same_as(node, like, levels)

    def trace(node, level):
        bases.append(node)
        return plain_trace(node, level)

    class EveryProof(Learner):
        """Makes every proof it can, also for levels whose outcome a candidate already has
        (which the learner skips, as they change nothing)."""

        def _known_levels(self, key):
            return set()

    evaluator.same_as, evaluator.trace = same_as, trace
    EveryProof(evaluator, Settings(tau=3, antibloat=False)).run()
    like_candidates = [(n, like, lv) for n, like, lv in skipped if like not in bases]
    assert like_candidates
    for node, like, level in like_candidates:
        a, b = task.trace(node, level), task.trace(like, level)
        assert (a.outcome, a.xs, a.effects) == (b.outcome, b.xs, b.effects)


def test_skipping_proofs_of_known_outcomes_changes_nothing():
    class EveryProof(Learner):
        def _known_levels(self, key):
            return set()

    plain, every = Evaluator(ToyTask(MAPS)), Evaluator(ToyTask(MAPS))
    a = Learner(plain, Settings(tau=3)).run()
    b = EveryProof(every, Settings(tau=3)).run()
    assert (a.tree, a.fitness, plain.episodes) == (b.tree, b.fitness, every.episodes)


def test_a_tree_played_with_a_trace_is_not_replayed_for_its_trace():
    evaluator = Evaluator(ToyTask(MAPS))
    tree = Fallback([Sequence([Leaf("wall", (1,)), Leaf("jump")]), Leaf("right")])
    evaluator.fitness([tree], trace=True)
    episodes = evaluator.episodes
    kept = evaluator.trace(tree, 0)
    assert evaluator.episodes == episodes
    assert kept == ToyTask(MAPS).trace(tree, 0)


def test_the_learner_widens_its_search_instead_of_stopping_stuck():
    # Walls need jump+right together; with a GP too small to find the pair, the paper's
    # search (single actions) finds nothing; effort 1 tries every set of actions.
    tiny = GPSettings(population=2, generations=1, max_size=1, max_depth=1, init_depth=1)
    result, _, events = learn(["...#...#..."], tau=3, slot_gp=tiny)
    assert result.fitness == 1.0
    assert any(" e1 " in e["phase"] for e in events)


def test_an_unsolvable_level_ends_exhausted_not_in_an_endless_loop():
    # An enemy right behind a wall: nothing the toy allows passes it.
    result, evaluator, _ = learn(["..#E....."], tau=3, max_effort=1)
    assert result.fitness < 1.0
    assert result.stopped_by == "exhausted"
    assert result.stuck and result.stuck[0].startswith("level 1: x ")


def test_a_rule_must_gain_at_least_min_gain():
    strict, _, _ = learn(tau=3, min_gain=0.5, max_effort=0, antibloat=False)
    assert strict.rules == 0


def test_the_widest_efforts_restart_with_whole_tree_gp_and_still_end():
    full = GPSettings(population=4, generations=2, max_depth=3, max_size=8, init_depth=2)
    result, _, events = learn(["..#E....."], tau=3, max_effort=4, full_gp=full)
    assert any("restart gp" in e["phase"] for e in events)
    assert result.stopped_by == "exhausted" or result.fitness < 1.0


def test_the_guard_rejects_rules_that_lower_the_validation_fitness():
    def run(guard: bool):
        evaluator = Evaluator(ToyTask(MAPS))
        settings = Settings(tau=3, guard=guard, max_effort=0, antibloat=False)
        # A validation that prefers small trees: every new rule lowers it.
        return Learner(evaluator, settings, validate=lambda t: -ast.size(t)).run()

    assert run(False).rules > 0
    guarded = run(True)
    assert guarded.rules == 0
    assert guarded.validation == -1  # the single action of T0


def test_with_validation_the_result_is_the_tree_best_there():
    evaluator = Evaluator(ToyTask(MAPS))
    result = Learner(evaluator, Settings(tau=3), validate=lambda t: -ast.size(t)).run()
    assert result.validation == -ast.size(result.tree)
